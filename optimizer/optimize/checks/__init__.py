"""The checks: what a solver's answer is held against, with numeric pinocchio and numpy.

The independent verification of a result (:mod:`.verification`: finite numbers, every task
residual, the metric recomputed), the numeric value of a problem's objective and the check that
it is not singular everywhere (:mod:`.objective`), and the reach certificate of a fixed-base
chain (:mod:`.reach`: a target beyond it is infeasible before any start runs).
"""

from .objective import check_objective, configuration_metrics, objective_value
from .reach import beyond_reach, reach_ball
from .verification import VERIFY_TOLERANCE, Verification, verify

__all__ = [
    "VERIFY_TOLERANCE",
    "Verification",
    "beyond_reach",
    "check_objective",
    "configuration_metrics",
    "objective_value",
    "reach_ball",
    "verify",
]
