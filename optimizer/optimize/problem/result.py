"""What an optimisation returns.

:class:`Result` (status, the optimum, the parameters it was solved for, its verified residuals, the
failed starts by reason) and :class:`LocalOptimum`.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ...io.plain import plain
from .parameters import Parameters

__all__ = ["STATUS", "LocalOptimum", "Result", "StartFailure", "Status", "plain_status"]


class Status(StrEnum):
    """What became of a solve. Only the ``OPTIMAL…`` statuses are successes."""

    OPTIMAL = "optimal"
    OPTIMAL_ACCEPTABLE = "optimal (acceptable tolerance)"
    #: No start met the task constraints: the target may be outside the workspace.
    INFEASIBLE = "infeasible"
    #: No local solve converged, though the task was reached (by a start or a probe): not a sign
    #: of infeasibility.
    NOT_CONVERGED = "failed: no start converged"
    #: The solver converged but the independent check failed (:attr:`Result.rejections`).
    REJECTED = "rejected"

    @property
    def success(self) -> bool:
        """Whether this status is an optimum."""
        return self in (Status.OPTIMAL, Status.OPTIMAL_ACCEPTABLE)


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


def plain_status(stats: dict) -> str:
    """IPOPT's return status in plain words."""
    status = stats.get("return_status", "unknown")
    return STATUS.get(status, status.replace("_", " ").lower())


@dataclass(frozen=True)
class LocalOptimum:
    """A distinct local optimum of a multi-start: its configuration and metric value."""
    q: np.ndarray
    value: float


@dataclass(frozen=True)
class StartFailure:
    """A start that gave no local optimum: its index, why, and its residual where known."""

    index: int
    reason: str
    residual: float | None = None

    def __str__(self) -> str:
        tail = "" if self.residual is None else f" (residual {self.residual:.3g})"
        return f"start {self.index}: {self.reason}{tail}"


@dataclass
class Result:
    """What :func:`optimize_configuration` and each step of :func:`track` return.

    ``status`` (a :class:`Status`) is ``optimal`` only when the solver converged and the
    independent check (:func:`~optimizer.optimize.checks.verification.verify`) passed; otherwise it
    says
    what failed (``infeasible``, ``rejected`` with the check's :attr:`rejections`, ...), ``value``
    is ``None`` and :attr:`success` is false. ``parameters`` are the target and directions it was
    solved for. ``value`` is the objective's metric at ``q`` (d, s, volume, or the smallest d);
    ``metrics`` holds d1 (eq 18), d2 (Wq = M), ‖τ‖ and ‖τ‖_M⁻¹ of the minimum torques and their
    q̈ for the first direction (``None`` where a quantity is not defined, e.g. ‖τ‖_M⁻¹ for a
    rank-deficient Jq). ``constraint_violation`` is the largest residual recomputed with
    numeric pinocchio (``residuals`` by constraint); ``warnings`` lists the starts that failed
    (:class:`StartFailure`) and :attr:`failures` counts them by reason.
    """

    status: Status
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
    warnings: list[StartFailure] = field(default_factory=list)
    parameters: Parameters | None = None
    rejections: tuple[str, ...] = ()
    #: What a warm start of the next solve along a path takes (IPOPT's duals, SQP's curvature).
    _dual: tuple | None = field(default=None, repr=False)
    _curvature: np.ndarray | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        """Whether the result is an optimum."""
        return Status(self.status).success

    @classmethod
    def failed(cls, status: Status, message: str, q: np.ndarray, check, **fields) -> Result:
        """A result without an optimum: ``check`` is the verification of ``q``."""
        return cls(
            status=status,
            message=message,
            q=q,
            value=None,
            metrics={},
            constraint_violation=check.violation,
            residuals=check.residuals,
            **{"iterations": 0, "wall_time": 0.0, **fields},
        )

    @classmethod
    def checked(
        cls, q: np.ndarray, value: float, metrics: dict, check, status: Status, **fields
    ) -> Result:
        """A converged solve's result.

        Optimal with ``value`` and ``metrics`` when the independent ``check`` passed, else rejected
        with its failures.
        """
        ok = check.passed
        return cls(
            status=status if ok else Status.REJECTED,
            q=q,
            value=value if ok else None,
            metrics=metrics if ok else {},
            constraint_violation=check.violation,
            residuals=check.residuals,
            rejections=tuple(check.failures),
            **{"iterations": 0, "wall_time": 0.0, "message": "", **fields},
        )

    def to_dict(self) -> dict:
        """The result as JSON-ready data (what the CLI prints and the service answers)."""
        return plain(
            {
                "status": str(self.status),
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
                "rejections": list(self.rejections),
                "failed_starts": self.failures,
                "optima": [{"q": o.q, "value": o.value} for o in self.optima],
                "parameters": None if self.parameters is None else self.parameters.to_dict(),
            }
        )

    @property
    def failures(self) -> dict[str, int]:
        """The starts that did not converge, counted by reason."""
        return dict(Counter(w.reason for w in self.warnings))
