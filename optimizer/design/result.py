"""What :func:`~optimizer.design.optimize.optimize_design` returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..io.plain import plain
from ..optimize.problem.result import Result, Status

__all__ = ["DesignResult"]


@dataclass
class DesignResult:
    """A design optimum, or why there is none.

    ``status`` is ``optimal`` only when the verification passed: at ``p`` a numeric model was
    rebuilt and every task re-solved by
    :func:`~optimizer.optimize.drivers.multistart.optimize_configuration` (``checks``), each
    matching the
    design's value to 1e-6 with its constraints held. ``p`` (by ``names``), each task's ``q`` and
    ``values`` (d), the objective's ``value`` (the smallest or the mean d), and the
    ``sensitivities`` ``∂d_i/∂p`` (tasks × parameters, the envelope theorem) with the objective's
    own ``gradient`` (the binding task's for the worst case, the tasks' mean for the mean). Where
    no joint solve or no task at ``p`` converged, ``q`` is where they ended and ``values``,
    ``sensitivities`` and ``gradient`` are empty (``None``): there are no numbers to give.
    """

    status: Status
    message: str
    objective: str
    names: tuple[str, ...]
    p: np.ndarray
    q: list[np.ndarray]
    values: list[float]
    value: float | None
    sensitivities: np.ndarray | None
    gradient: np.ndarray | None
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

    def _named(self, row) -> dict | None:
        """A row over the parameters, by name (``None`` stays ``None``)."""
        return None if row is None else dict(zip(self.names, np.asarray(row).tolist(), strict=True))

    def to_dict(self) -> dict:
        """JSON-ready: the design, each task's result, the sensitivities, the checks."""
        unsolved = [None] * len(self.q)
        values = self.values or unsolved
        sensitivities = unsolved if self.sensitivities is None else list(self.sensitivities)
        return plain(
            {
                "status": str(self.status),
                "message": self.message,
                "objective": self.objective,
                "value": self.value,
                "nominal_value": self.nominal_value,
                "parameters": dict(zip(self.names, self.p.tolist(), strict=True)),
                "tasks": [
                    {"q": q, "value": v, "sensitivity": self._named(s)}
                    for q, v, s in zip(self.q, values, sensitivities, strict=True)
                ],
                "gradient": self._named(self.gradient),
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
