"""Ready robots and the paper's problems."""

from .loader import example_robot_names, load_robot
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
