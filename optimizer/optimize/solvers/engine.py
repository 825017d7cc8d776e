"""The compiled SQP engine: the configuration NLP's SQP iterated to convergence in C calls.

:class:`SQPEngine` compiles :func:`~optimizer.optimize.solvers.sqp.converge_function` once per
problem
structure (the compiled cache, :mod:`optimizer.optimize.solvers.cache`, builds it); an
:class:`Outcome`
is what one local solve from one start returns, whichever solver ran it
(:mod:`optimizer.optimize.solvers.local`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...exceptions import BridgeError
from ...model.bridge import cache_root
from ...model.codegen import CompiledFunction
from ..problem.parameters import Parameters
from .nlp import ConfigurationNLP
from .qps import tolerated_qps
from .sqp import STUCK_STEP, TRUST_REGION, converge_function, initial_curvature, tick_function

__all__ = ["NOT_CONVERGED", "SQP_ITERATIONS", "Outcome", "SQPEngine"]

#: Iterations of one compiled SQP call.
SQP_ITERATIONS = 200
#: Why a local solve failed (beside IPOPT's own statuses).
NOT_CONVERGED = "SQP did not converge"


@dataclass(frozen=True, eq=False)
class Outcome:
    """One local solve.

    ``q``: where it ended (the local optimum when ``failure`` is ``None``); ``value``: the solver's
    own metric there (d, s, the volume, or the smallest d); ``status``: ``"optimal"`` or IPOPT's
    plain status; ``violation``: the largest task residual where the solver reports one;
    ``curvature`` (SQP) and ``dual`` (IPOPT): what a warm start of the next solve along a path
    takes; ``variables``: the objective's own where it ended (the capability's torques and α).
    """

    q: np.ndarray
    value: float | None
    iterations: int
    failure: str | None = None
    status: str = "optimal"
    violation: float | None = None
    curvature: np.ndarray | None = None
    dual: tuple | None = None
    variables: np.ndarray | None = None

    @property
    def converged(self) -> bool:
        """The solve reached a local optimum."""
        return self.failure is None


class SQPEngine:
    """The compiled SQP of one NLP, iterated to convergence: :meth:`converge`.

    It holds no state between calls, so any number of threads may call it at once.
    """

    def __init__(self, nlp: ConfigurationNLP, iterations: int = SQP_ITERATIONS) -> None:
        self.nlp = nlp
        self.limits = nlp.limits
        tick = tick_function(nlp, nlp.limits)
        directory = cache_root() / nlp.problem.robot.symbolic.key
        self._converge = CompiledFunction(
            converge_function(nlp, tick, iterations),
            directory,
            "resolver_converge",
            tolerate=tolerated_qps(nlp.n_eq, correct=False, n_task=nlp.n_task),
        )
        self._step = np.full(nlp.nv, TRUST_REGION)

    def converge(
        self,
        q0: np.ndarray,
        parameters: Parameters,
        curvature: np.ndarray | None = None,
        rounds: int = 1,
    ) -> Outcome:
        """SQP at a fixed target from ``q0``, at most ``rounds`` compiled calls.

        Each going on from where the last stopped (its configuration and curvature). Converged once
        the last step and the task residual are below 1e-10 (the value is the metric before that
        last, negligible step); a call that stands still with the task still relaxed is stuck (the
        task is out of reach from there) and stops early. ``curvature`` starts from a previous
        solve's Hessian approximation (for a path of nearby targets).
        """
        nlp = self.nlp
        nq = nlp.problem.robot.nq
        q = np.asarray(q0, dtype=float)
        point = np.concatenate([q, nlp.start(q, parameters)])
        H = initial_curvature(nlp) if curvature is None else curvature
        goal, u = parameters.target, parameters.direction
        iterations, converged, finite = 0, False, True
        for _ in range(rounds):
            try:
                out = self._converge(point, u, goal, self._step, H)
            except BridgeError:
                return Outcome(point[:nq], None, iterations, NOT_CONVERGED, "failed")
            point, value, task, slack, moved, count, H = out
            point = point.ravel()
            iterations += int(count.item())
            converged = max(task.item(), moved.item()) <= 1e-10 and slack.item() <= 1e-9
            finite = bool(np.all(np.isfinite(point)) and np.isfinite(value.item()))
            stuck = moved.item() <= STUCK_STEP and slack.item() > 1e-9
            if converged or stuck or not finite:
                break
        q, w = point[:nq], point[nq:]
        if not (converged and finite):
            return Outcome(q, None, iterations, NOT_CONVERGED, "failed", task.item(), variables=w)
        q = self.limits.clip(q)  # onto the limits (met to the QP's ~1e-12)
        return Outcome(q, nlp.metric(value.item()), iterations, curvature=H, violation=0.0,
                       variables=w)  # fmt: skip
