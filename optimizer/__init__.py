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
    InputError,
    LimitError,
    ModelError,
    NumericalError,
    ProblemError,
    SchemaError,
    SingularError,
    SweepError,
    WeightingError,
)
from .polytope import Polytope, acceleration_polytope, torque_and_acceleration_region
from .problem import Objective, Problem
from .resolver import Resolver, Tick
from .result import LocalOptimum, Result
from .robot import COM, Contact, PointOfInterest, Robot
from .scene import Scene, build_scene
from .schema import ProblemDoc, SweepDoc, json_schema
from .solver import optimize_configuration
from .tracking import track
from .verification import VERIFY_TOLERANCE, Verification, verify
from .weighting import (
    AccelerationBounds,
    TorqueBounds,
    TorqueWeighting,
    Weighting,
    identity_weighting,
)

__all__ = [
    "COM",
    "VERIFY_TOLERANCE",
    "AccelerationBounds",
    "BridgeError",
    "Contact",
    "DimensionError",
    "DynmanipError",
    "Ellipsoid",
    "FrameError",
    "InputError",
    "LimitError",
    "LocalOptimum",
    "MinimumTorques",
    "ModelError",
    "NumericalError",
    "Objective",
    "PointOfInterest",
    "Polytope",
    "Problem",
    "ProblemDoc",
    "ProblemError",
    "Resolver",
    "Result",
    "Robot",
    "Scene",
    "SchemaError",
    "SingularError",
    "State",
    "SweepDoc",
    "SweepError",
    "SymbolicModel",
    "Tick",
    "TorqueBounds",
    "TorqueWeighting",
    "Verification",
    "Weighting",
    "WeightingError",
    "acceleration_polytope",
    "build_count",
    "build_scene",
    "dynamic_manipulability",
    "ellipsoid",
    "identity_weighting",
    "json_schema",
    "manipulability_function",
    "minimum_torques",
    "optimize_configuration",
    "state",
    "symbolic_model",
    "torque_and_acceleration_region",
    "track",
    "verify",
]
