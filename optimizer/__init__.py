"""dynmanip: dynamic manipulability of robots (Azad, Babič, Mistry, Autonomous Robots 2019)."""

from .bridge import SymbolicModel, build_count, symbolic_model
from .exceptions import (
    BridgeError,
    DimensionError,
    DynmanipError,
    FrameError,
    LimitError,
    ModelError,
    WeightingError,
)
from .robot import COM, Contact, PointOfInterest, Robot

__all__ = [
    "COM",
    "BridgeError",
    "Contact",
    "DimensionError",
    "DynmanipError",
    "FrameError",
    "LimitError",
    "ModelError",
    "PointOfInterest",
    "Robot",
    "SymbolicModel",
    "WeightingError",
    "build_count",
    "symbolic_model",
]
