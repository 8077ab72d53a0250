"""ffdock's compiled extensions, imported with a clear error when they are missing or stale.

The physics is compiled from Cython when pip builds ffdock (``hatch_build.py``):
:mod:`ffdock._rotation`, :mod:`ffdock._grasp`, :mod:`ffdock._limits`, :mod:`ffdock._arm`,
:mod:`ffdock._impedance`, :mod:`ffdock._transpose`, :mod:`ffdock._system`,
:mod:`ffdock._object3`, :mod:`ffdock._contact3`, :mod:`ffdock._paths` and
:mod:`ffdock._attitude`. A
checkout used from ``PYTHONPATH=src`` must build them in place first
(``python hatch_build.py``) and again after editing a ``.pyx`` or ``.pxd``;
:func:`load` says so instead of running an old build.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

from .errors import InstallError

__all__ = ["load"]

_HOW = (
    "install ffdock with pip (it needs a C compiler), or run `python hatch_build.py` in a checkout"
)


def load(name: str) -> ModuleType:
    """The compiled module ``ffdock.<name>``, checked against its sources where they are present.

    Raises
    ------
    InstallError
        The module is not built, or (in a checkout, where the sources sit beside it)
        it is older than its ``.pyx`` or ``.pxd``.
    """
    try:
        module = importlib.import_module(f"{__package__}.{name}")
    except ImportError as exc:
        raise InstallError(f"ffdock's compiled {name} is not built ({exc}); {_HOW}") from None
    built = Path(module.__file__)
    source = built.with_name(f"{name}.pyx")
    if source.exists():  # a checkout: wheels leave the .pyx out
        newer = [
            p.name
            for p in (source, source.with_suffix(".pxd"))
            if p.exists() and p.stat().st_mtime > built.stat().st_mtime
        ]
        if newer:
            raise InstallError(
                f"{built.name} is older than {', '.join(newer)}: rebuild it with `python hatch_build.py`"
            )
    return module
