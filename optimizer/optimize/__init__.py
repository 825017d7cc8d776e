"""Configuration optimisation (eq 36 and beyond).

The problem as a value, its parameters, the symbolic NLP, the compiled-problem cache, screening, the
local solvers (compiled SQP, IPOPT), the multi-start, tracking along a path, the independent
verification and the result.
"""

from .multistart import optimize_configuration
from .problem import Objective, Problem
from .result import LocalOptimum, Result
from .tracking import track
from .verification import VERIFY_TOLERANCE, Verification, verify

__all__ = [
    "VERIFY_TOLERANCE",
    "LocalOptimum",
    "Objective",
    "Problem",
    "Result",
    "Verification",
    "optimize_configuration",
    "track",
    "verify",
]
