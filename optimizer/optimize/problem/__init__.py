"""The problem as a value: what to solve, for which parameters, and what came out.

:class:`Problem` (a robot, a point, a weighting, an objective and constraints, built by its
methods and read from documents), its :class:`Parameters` (the target and the directions a
compiled solver takes as inputs), and the :class:`Result` of a solve with its :class:`Status`.
Nothing here solves anything.
"""

from .definition import Objective, Problem
from .parameters import Parameters
from .result import LocalOptimum, Result, Status

__all__ = ["LocalOptimum", "Objective", "Parameters", "Problem", "Result", "Status"]
