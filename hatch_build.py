"""Hatchling build hook: compile ffdock's Cython extensions (the physics) into the wheel.

``pip install .`` runs it (Cython, setuptools and SciPy are build requirements
in ``pyproject.toml``; a C compiler and the Python headers must be there).
``python hatch_build.py`` builds the extensions in place, into ``src/ffdock/``,
for a checkout used from ``PYTHONPATH=src``; an editable install does the same.

The extensions (each ``src/ffdock/<name>.pyx`` with its ``.pxd``):

- ``ffdock._grasp``: the contact laws and the floating object;
- ``ffdock._impedance``: the controller, the virtual foundation, the closed loop
  and the force-limit laws;
- ``ffdock._system``: the docking system's right-hand side, composed from them.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

PACKAGE = Path("src", "ffdock")
#: The compiled modules, in the order they cimport one another.
EXTENSIONS = ("_grasp", "_impedance", "_system")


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
    """Build the extensions and copy them next to their sources; the paths of the copies."""
    targets = []
    with tempfile.TemporaryDirectory(prefix="ffdock-build-") as tmp:
        for built in build_extensions(root, Path(tmp)):
            target = root / PACKAGE / built.name
            shutil.copyfile(built, target)
            targets.append(target)
    return targets


class CythonBuildHook(BuildHookInterface):
    """Adds the compiled modules to the wheel (or, editable, next to their sources)."""

    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if self.target_name != "wheel":
            return
        build_data["pure_python"] = False
        build_data["infer_tag"] = True
        root = Path(self.root)
        if version == "editable":  # the package is imported from src/, so the modules go there
            build_in_place(root)
            return
        self._tmp = tempfile.TemporaryDirectory(prefix="ffdock-build-")
        for built in build_extensions(root, Path(self._tmp.name)):
            build_data["force_include"][str(built)] = f"ffdock/{built.name}"

    def finalize(self, version: str, build_data: dict, artifact_path: str) -> None:
        if getattr(self, "_tmp", None) is not None:
            self._tmp.cleanup()


if __name__ == "__main__":
    for path in build_in_place(Path(__file__).resolve().parent):
        print(path)
    sys.exit(0)
