"""The files shipped with ffdock: its URDFs and its scenarios (no heavy imports here).

In a wheel they sit inside the package (``ffdock/urdf``, ``ffdock/scenarios``); in a
checkout or an editable install, beside ``src/`` (``urdf/``, ``scenarios/``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: Scenarios shipped with ffdock, by name (``scenarios/<name>.toml``).
BUILTIN = (
    "paper",
    "stiff_gripper",
    "stiff_grasp",
    "waypoints",
    "three_arm",
    "reaction_wheel",
    "reaction_wheel_small",
    "capture",
    "dock_3d",
)


def data_path(kind: str, name: str) -> Path:
    """Path of a file shipped with ffdock (``kind`` is ``"urdf"`` or ``"scenarios"``).

    Looks inside the installed package first, then in the source tree (for an
    editable install or a checkout on ``PYTHONPATH``).
    """
    packaged = Path(str(resources.files("ffdock"))) / kind / name
    if packaged.exists():
        return packaged
    return Path(__file__).resolve().parents[2] / kind / name
