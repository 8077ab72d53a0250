"""Hatchling build hook: compile ffdock's Cython extensions (the physics) into the wheel.

``pip install .`` runs it (a C compiler and the Python headers must be there; the hook
asks pip for Cython, setuptools and SciPy when it compiles).
``python hatch_build.py`` builds the extensions in place, into ``src/ffdock/``,
for a checkout used from ``PYTHONPATH=src``; an editable install does the same.

The extensions (each ``src/ffdock/<name>.pyx`` with its ``.pxd``):

- ``ffdock._rotation``: a free-flying body's rotation vector (its matrix, quaternion, rate);
- ``ffdock._grasp``: the contact laws and the floating object;
- ``ffdock._limits``: each arm's force sensor and the force-limit laws;
- ``ffdock._arm``: one arm's controller and virtual foundation; ``ffdock._impedance``: the
  closed loop;
  ``ffdock._transpose``: the transposed-Jacobian controller's loop;
- ``ffdock._system``: the blocks' interface and the parts' blocks, composed from them;
  ``ffdock._object3``: the object as a rigid body in space (its dynamics Pinocchio's);
  ``ffdock._kernel``: the kernel that runs them (the docking system's right-hand side);
  ``ffdock._forces``: the wrenches other parts put on the robot, and the impulse;
  ``ffdock._contact3``: a tip against a plane face of an object in space;
- ``ffdock._paths``: the docking paths' blocks; ``ffdock._attitude``: the attitude law's.

Built once per source: the built modules are kept in the checkout, under
``build/ffdock-ext/<key>/`` (git-ignored), keyed by a hash of the ``.pyx`` and ``.pxd``
sources, this file, the Python ABI and platform, and the compiler's environment variables.
A second ``pip install .`` of the same sources (the README's second command, in the same
``.venv``) or ``python hatch_build.py`` after it copies them instead of compiling again,
and pip is not even asked for Cython, setuptools and SciPy: :meth:`CythonBuildHook.dependencies`
names them only when there is nothing to reuse. The Cython version is not in the key, since
the key must be known before Cython is installed; what it generates from the same sources
behaves the same. The :data:`KEEP` builds made or reused last are kept.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import sysconfig
import tempfile
from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

PACKAGE = Path("src", "ffdock")
#: The compiled modules, in the order they cimport one another.
EXTENSIONS = (
    "_rotation", "_grasp", "_limits", "_arm", "_impedance", "_transpose", "_system", "_object3",
    "_contact3", "_kernel", "_forces", "_paths", "_paths3",
    "_attitude",
)  # fmt: skip
#: What compiling them needs (Cython; setuptools' build_ext; SciPy's cython_lapack.pxd), asked
#: of pip only when no cached build fits.
COMPILE_REQUIRES = ["cython>=3.0", "setuptools>=68", "scipy>=1.10"]
#: Where the built modules are kept, under the checkout, one folder per key.
CACHE = Path("build", "ffdock-ext")
#: How many cached builds are kept (the newest).
KEEP = 3
#: The compiler's environment: a change to one of these is a new build.
COMPILER_ENV = ("CC", "CFLAGS", "CPPFLAGS", "LDFLAGS", "LDSHARED")


def cache_key(root: Path) -> str:
    """The hash that names a build: the sources, this file, the Python ABI, the compiler's env."""
    digest = hashlib.sha256()
    sources = sorted((root / PACKAGE).glob("*.pyx")) + sorted((root / PACKAGE).glob("*.pxd"))
    for path in [*sources, root / "hatch_build.py"]:
        digest.update(f"{path.name}\0{path.stat().st_size}\0".encode())
        digest.update(path.read_bytes())
    abi = (sys.implementation.cache_tag, sysconfig.get_config_var("EXT_SUFFIX"))
    for part in (*abi, sysconfig.get_platform(), *(os.environ.get(v, "") for v in COMPILER_ENV)):
        digest.update(f"\0{part}".encode())
    return digest.hexdigest()[:20]


def _module_names() -> list[str]:
    return [f"{name}{sysconfig.get_config_var('EXT_SUFFIX')}" for name in EXTENSIONS]


def cached_build(root: Path) -> Path | None:
    """The folder of a finished build of these sources for this Python, or None."""
    folder = root / CACHE / cache_key(root)
    return folder if all((folder / n).is_file() for n in _module_names()) else None


def build_cached(root: Path) -> Path:
    """The folder holding the built modules: the cached build, else a new one stored there.

    A checkout that cannot be written to builds in the system's temporary folder instead.
    """
    found = cached_build(root)
    if found is not None:
        os.utime(found)  # the newest use: kept by _prune
        return found
    cache = root / CACHE
    try:
        cache.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix="building-", dir=cache))
    except OSError:  # a read-only checkout: build without keeping it
        work = Path(tempfile.mkdtemp(prefix="ffdock-build-"))
        built = build_extensions(root, work)
        return built[0].parent
    try:
        built = build_extensions(root, work / "tree")
        (work / "out").mkdir()
        for path in built:
            shutil.copyfile(path, work / "out" / path.name)
        target = cache / cache_key(root)
        try:
            (work / "out").rename(target)  # whole or not at all
        except OSError:  # a build of the same key finished first: use it
            if cached_build(root) is None:
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
    _prune(cache)
    return target


def _prune(cache: Path) -> None:
    """Remove all but the :data:`KEEP` builds made or reused last."""
    builds = sorted(
        (p for p in cache.iterdir() if p.is_dir() and not p.name.startswith("building-")),
        key=lambda p: p.stat().st_mtime,
        reverse=True,
    )
    for old in builds[KEEP:]:
        shutil.rmtree(old, ignore_errors=True)


def build_extensions(root: Path, build_dir: Path) -> list[Path]:
    """Cythonize and compile :data:`EXTENSIONS` under ``build_dir``; the built modules' paths."""
    from Cython.Build import cythonize
    from setuptools import Distribution, Extension

    extensions = [
        Extension(f"ffdock.{name}", [str(root / PACKAGE / f"{name}.pyx")]) for name in EXTENSIONS
    ]
    modules = cythonize(
        extensions,
        quiet=True,
        build_dir=str(build_dir / "c"),
        include_path=[str(root / "src")],  # so that `from ffdock._grasp cimport ...` resolves
    )
    command = Distribution({"ext_modules": modules}).get_command_obj("build_ext")
    command.build_lib, command.build_temp = str(build_dir / "lib"), str(build_dir / "tmp")
    command.parallel = 2
    command.ensure_finalized()
    command.run()
    return [Path(command.get_ext_fullpath(f"ffdock.{name}")) for name in EXTENSIONS]


def build_in_place(root: Path) -> list[Path]:
    """Build the extensions (or reuse the cached build) and copy them next to their sources.

    The paths of the copies; a copy is newer than its sources, as ``ffdock._ext`` checks.
    """
    folder = build_cached(root)
    targets = []
    for name in _module_names():
        target = root / PACKAGE / name
        shutil.copyfile(folder / name, target)
        targets.append(target)
    return targets


class CythonBuildHook(BuildHookInterface):
    """Adds the compiled modules to the wheel (or, editable, next to their sources)."""

    PLUGIN_NAME = "custom"

    def dependencies(self) -> list[str]:
        """What pip installs before the build: nothing when a cached build fits."""
        if self.target_name == "wheel" and cached_build(Path(self.root)) is None:
            return list(COMPILE_REQUIRES)
        return []

    def initialize(self, version: str, build_data: dict) -> None:
        if self.target_name != "wheel":
            return
        build_data["pure_python"] = False
        build_data["infer_tag"] = True
        root = Path(self.root)
        if version == "editable":  # the package is imported from src/, so the modules go there
            build_in_place(root)
            return
        folder = build_cached(root)
        for name in _module_names():
            build_data["force_include"][str(folder / name)] = f"ffdock/{name}"


if __name__ == "__main__":
    for path in build_in_place(Path(__file__).resolve().parent):
        print(path)
    sys.exit(0)
