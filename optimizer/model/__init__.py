"""The model: a robot, its points of interest, and the Pinocchio↔CasADi bridge.

The model: a robot (a pinocchio model with its actuation, limits and contacts, eq 1–2), its points
of interest, the Pinocchio↔CasADi bridge that gives its rigid-body quantities on symbols, CasADi
Functions compiled to C, and robots loaded from URDF text or example-robot-data.
"""

from .bridge import SymbolicModel, build_count, symbolic_model
from .points import COM, Contact, PointOfInterest
from .robot import Robot

__all__ = [
    "COM",
    "Contact",
    "PointOfInterest",
    "Robot",
    "SymbolicModel",
    "build_count",
    "symbolic_model",
]
