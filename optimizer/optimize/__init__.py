"""Configuration optimisation (eq 36 and beyond), laid out by role.

- :mod:`.problem`: the problem as a value, its parameters and the result;
- :mod:`.solvers`: the NLPs, the compiled SQP, IPOPT, the screening, the compiled-problem cache
  and the one registry of local solvers;
- :mod:`.drivers`: the multi-start and tracking along a path;
- :mod:`.checks`: the independent verification, the numeric objective and the reach certificate.

Each imports only the roles listed after it.
"""

from .checks.verification import VERIFY_TOLERANCE, Verification, verify
from .drivers.multistart import optimize_configuration
from .drivers.tracking import track
from .problem import LocalOptimum, Objective, Problem, Result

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
