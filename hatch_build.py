"""Hatchling build hook: compile ffdock's one Cython extension, :mod:`ffdock._rhs`, into the wheel.

``pip install .`` runs it (Cython, setuptools and SciPy are build requirements
in ``pyproject.toml``; a C compiler and the Python headers must be there).
``python hatch_build.py`` builds the extension in place, into ``src/ffdock/``,
for a checkout used from ``PYTHONPATH=src``; an editable install does the same.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

EXTENSION = "ffdock._rhs"
SOURCE = Path("src", "ffdock", "_rhs.pyx")


def build_extension(root: Path, build_dir: Path) -> Path:
    """Cythonize and compile :data:`SOURCE` under ``build_dir``; the path of the built module."""
    from Cython.Build import cythonize
    from setuptools import Distribution, Extension

    extension = Extension(EXTENSION, [str(root / SOURCE)])
    modules = cythonize([extension], quiet=True, build_dir=str(build_dir / "c"))
    command = Distribution({"ext_modules": modules}).get_command_obj("build_ext")
    command.build_lib, command.build_temp = str(build_dir / "lib"), str(build_dir / "tmp")
    command.ensure_finalized()
    command.run()
    return Path(command.get_ext_fullpath(EXTENSION))


def build_in_place(root: Path) -> Path:
    """Build the extension and copy it next to its source; the path of the copy."""
    with tempfile.TemporaryDirectory(prefix="ffdock-build-") as tmp:
        built = build_extension(root, Path(tmp))
        target = root / SOURCE.parent / built.name
        shutil.copyfile(built, target)
    return target


class CythonBuildHook(BuildHookInterface):
    """Adds the compiled :mod:`ffdock._rhs` to the wheel (or, editable, next to its source)."""

    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if self.target_name != "wheel":
            return
        build_data["pure_python"] = False
        build_data["infer_tag"] = True
        root = Path(self.root)
        if version == "editable":  # the package is imported from src/, so the module goes there
            build_in_place(root)
            return
        self._tmp = tempfile.TemporaryDirectory(prefix="ffdock-build-")
        built = build_extension(root, Path(self._tmp.name))
        build_data["force_include"][str(built)] = f"ffdock/{built.name}"

    def finalize(self, version: str, build_data: dict, artifact_path: str) -> None:
        if getattr(self, "_tmp", None) is not None:
            self._tmp.cleanup()


if __name__ == "__main__":
    print(build_in_place(Path(__file__).resolve().parent))
    sys.exit(0)
