"""What :func:`~optimizer.design.optimize.optimize_design` returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..io.plain import plain
from ..optimize.result import Result, Status

__all__ = ["DesignResult"]


@dataclass
class DesignResult:
    """A design optimum, or why there is none.

    ``status`` is ``optimal`` only when the verification passed: at ``p`` a numeric model was
    rebuilt and every task re-solved by
    :func:`~optimizer.optimize.multistart.optimize_configuration` (``checks``), each matching the
    design's value to 1e-6 with its constraints held. ``p`` (by ``names``), each task's ``q`` and
    ``values`` (d), the objective's ``value`` (the smallest or the mean d), and the
    ``sensitivities`` ``∂d_i/∂p`` (tasks × parameters, the envelope theorem) with the objective's
    own ``gradient`` (the binding task's for the worst case, the tasks' mean for the mean).
    """

    status: Status
    message: str
    objective: str
    names: tuple[str, ...]
    p: np.ndarray
    q: list[np.ndarray]
    values: list[float]
    value: float | None
    sensitivities: np.ndarray
    gradient: np.ndarray
    starts: int = 0
    converged: int = 0
    wall_time: float = 0.0
    nlp: dict = field(default_factory=dict)
    checks: list[Result] = field(default_factory=list)
    rejections: tuple[str, ...] = ()
    #: The nominal design's objective value (from the first start's configurations, re-solved).
    nominal_value: float | None = None

    @property
    def success(self) -> bool:
        """Whether the result is a verified optimum."""
        return Status(self.status).success

    def to_dict(self) -> dict:
        """JSON-ready: the design, each task's result, the sensitivities, the checks."""
        return plain(
            {
                "status": str(self.status),
                "message": self.message,
                "objective": self.objective,
                "value": self.value,
                "nominal_value": self.nominal_value,
                "parameters": dict(zip(self.names, self.p.tolist(), strict=True)),
                "tasks": [
                    {"q": q, "value": v, "sensitivity": dict(zip(self.names, s, strict=True))}
                    for q, v, s in zip(
                        self.q, self.values, self.sensitivities.tolist(), strict=True
                    )
                ],
                "gradient": dict(zip(self.names, self.gradient.tolist(), strict=True)),
                "starts": self.starts,
                "converged": self.converged,
                "wall_time": self.wall_time,
                "nlp": self.nlp,
                "rejections": list(self.rejections),
                "checks": [
                    {"status": str(c.status), "value": c.value, "violation": c.constraint_violation}
                    for c in self.checks
                ],
            }
        )
