"""What an optimisation returns: :class:`Result` (status, the optimum, its verified residuals, the
failed starts by reason) and :class:`LocalOptimum`."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

__all__ = ["STATUS", "LocalOptimum", "Result"]

#: IPOPT's words, in plain ones.
STATUS = {
    "Solve_Succeeded": "optimal",
    "Solved_To_Acceptable_Level": "optimal (acceptable tolerance)",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "iteration limit reached",
    "Restoration_Failed": "infeasible (restoration failed)",
    "Search_Direction_Becomes_Too_Small": "stalled (search direction too small)",
    "Invalid_Number_Detected": "failed (a NaN or infinity appeared: singular configuration?)",
}


@dataclass(frozen=True)
class LocalOptimum:
    q: np.ndarray
    value: float


@dataclass
class Result:
    """What :func:`optimize_configuration` and each step of :func:`track` return.

    ``status`` is ``"optimal"`` only when IPOPT converged and the independent check
    (:func:`~optimizer.verification.verify`) passed; otherwise it says what failed
    (``"infeasible"``, ``"rejected: position residual ..."``, ...), ``value`` is ``None`` and
    :attr:`success` is false. ``value`` is the objective's metric at ``q`` (d, s, volume, or the
    smallest d);
    ``metrics`` holds d1 (eq 18), d2 (Wq = M), ‖τ‖ and ‖τ‖_M⁻¹ of the minimum torques and their
    q̈ for the first direction (``None`` where a quantity is not defined, e.g. ‖τ‖_M⁻¹ for a
    rank-deficient Jq). ``constraint_violation`` is the largest residual recomputed with
    numeric pinocchio (``residuals`` by constraint); ``warnings`` lists the starts that failed and
    :attr:`failures` counts them by reason."""

    status: str
    message: str
    q: np.ndarray
    value: float | None
    metrics: dict
    iterations: int
    wall_time: float
    optima: list[LocalOptimum] = field(default_factory=list)
    starts: int = 0
    converged: int = 0
    constraint_violation: float = 0.0
    residuals: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    _dual: tuple | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status.startswith("optimal")

    def to_dict(self) -> dict:
        """The result as JSON-ready data (what the CLI prints and the service answers)."""
        from ..io.plain import plain

        return plain(
            {
                "status": self.status,
                "message": self.message,
                "q": self.q,
                "value": self.value,
                "metrics": self.metrics,
                "iterations": self.iterations,
                "wall_time": self.wall_time,
                "starts": self.starts,
                "converged": self.converged,
                "constraint_violation": self.constraint_violation,
                "residuals": self.residuals,
                "failed_starts": self.failures,
                "optima": [{"q": o.q, "value": o.value} for o in self.optima],
            }
        )

    @property
    def failures(self) -> dict[str, int]:
        """The starts that did not converge, counted by reason."""
        return dict(Counter(_reason(w) for w in self.warnings))


def _warning(index: int, reason: str, residual: float | None = None) -> str:
    """``"start i: reason"`` (with the residual where there is one); see :func:`_reason`."""
    tail = "" if residual is None else f" (residual {residual:.3g})"
    return f"start {index}: {reason}{tail}"


def _reason(warning: str) -> str:
    """The reason of a :func:`_warning`."""
    return warning.split(": ", 1)[-1].split(" (residual")[0]


def _plain_status(stats: dict) -> str:
    status = stats.get("return_status", "unknown")
    return STATUS.get(status, status.replace("_", " ").lower())
