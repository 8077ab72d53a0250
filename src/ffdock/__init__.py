"""ffdock: a free-floating dual-arm space robot that grasps a floating object and docks it.

Exact free-floating dynamics come from Pinocchio (:mod:`ffdock.dynamics`); on top of
them sit the impedance controller with a virtual foundation (:mod:`ffdock.impedance`),
the tip-object contact (:mod:`ffdock.grasp`), the paper's scenario
(:mod:`ffdock.scenario`) and its simulation (:mod:`ffdock.simulate`).
"""

from .dynamics import Robot, load_robot
from .errors import (
    FfdockError,
    InputError,
    ModelError,
    ScenarioError,
    SimulationError,
    SimulationInterrupted,
)

__all__ = [
    "FfdockError",
    "InputError",
    "ModelError",
    "Robot",
    "ScenarioError",
    "SimulationError",
    "SimulationInterrupted",
    "load_robot",
]

__version__ = "0.1.0"
