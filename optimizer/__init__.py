"""dynmanip: dynamic manipulability of robots (Azad, Babič, Mistry, Autonomous Robots 2019)."""

from .bridge import SymbolicModel, build_count, symbolic_model
from .ellipsoid import (
    Ellipsoid,
    MinimumTorques,
    State,
    dynamic_manipulability,
    ellipsoid,
    manipulability_function,
    minimum_torques,
    state,
)
from .exceptions import (
    BridgeError,
    DimensionError,
    DynmanipError,
    FrameError,
    LimitError,
    ModelError,
    ProblemError,
    WeightingError,
)
from .polytope import Polytope, acceleration_polytope, torque_and_acceleration_region
from .problem import Objective, Problem
from .robot import COM, Contact, PointOfInterest, Robot
from .solver import LocalOptimum, Result, optimize_configuration, track
from .weighting import (
    AccelerationBounds,
    TorqueBounds,
    TorqueWeighting,
    Weighting,
    identity_weighting,
)

__all__ = [
    "COM",
    "AccelerationBounds",
    "BridgeError",
    "Contact",
    "DimensionError",
    "DynmanipError",
    "Ellipsoid",
    "FrameError",
    "LimitError",
    "LocalOptimum",
    "MinimumTorques",
    "ModelError",
    "Objective",
    "PointOfInterest",
    "Polytope",
    "Problem",
    "ProblemError",
    "Result",
    "Robot",
    "State",
    "SymbolicModel",
    "TorqueBounds",
    "TorqueWeighting",
    "Weighting",
    "WeightingError",
    "acceleration_polytope",
    "build_count",
    "dynamic_manipulability",
    "ellipsoid",
    "identity_weighting",
    "manipulability_function",
    "minimum_torques",
    "optimize_configuration",
    "state",
    "symbolic_model",
    "torque_and_acceleration_region",
    "track",
]
