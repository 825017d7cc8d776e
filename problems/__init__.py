"""Ready robots and the paper's problems."""

from optimizer.io.schema import RobotDoc
from optimizer.model import Robot
from optimizer.model.loader import example_robot_names
from optimizer.model.loader import load_robot as _load_robot

from .robots import (
    FIG1_CONFIGURATIONS,
    ROBOTS,
    iiwa,
    panda,
    planar_quadruped,
    planar_rrr,
    planar_rrr_design,
    quadruped_configuration,
    solo12,
    talos,
    ur5,
)

__all__ = [
    "FIG1_CONFIGURATIONS",
    "ROBOTS",
    "example_robot_names",
    "iiwa",
    "load_robot",
    "panda",
    "planar_quadruped",
    "planar_rrr",
    "planar_rrr_design",
    "quadruped_configuration",
    "solo12",
    "talos",
    "ur5",
]


def load_robot(entry: str | RobotDoc) -> Robot:
    """The robot a document's ``robot`` entry names or describes.

    With the ready robots of :data:`ROBOTS` (see :func:`optimizer.model.loader.load_robot`).
    """
    return _load_robot(entry, ROBOTS)
