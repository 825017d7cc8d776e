"""Local solvers.

From one start to a local optimum of the configuration NLP, all with one signature and chosen by
name from :data:`LOCAL_SOLVERS`.

- ``"sqp"``: the compiled SQP (:mod:`optimizer.optimize.sqp`) iterated to convergence in one C
  call per round of iterations;
- ``"ipopt"``: a feasibility projection onto the task, then IPOPT
  (:mod:`optimizer.optimize.ipopt`).

Each returns an :class:`Outcome`: the configuration reached, the solver's own value of the metric
there, the iterations, and why it failed when it did.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import BridgeError
from ..model.bridge import cache_root
from ..model.codegen import CompiledFunction
from .nlp import ConfigurationNLP
from .parameters import Parameters
from .qps import tolerated_qps
from .result import plain_status
from .sqp import (
    HESSIAN_SCALE,
    STUCK_STEP,
    TRUST_REGION,
    converge_function,
    tick_function,
)

if TYPE_CHECKING:
    from .cache import CompiledProblem

__all__ = ["LOCAL_SOLVERS", "SQP_ITERATIONS", "Outcome", "SQPEngine", "local_solver"]

#: Iterations of one compiled SQP call.
SQP_ITERATIONS = 200
#: A start gets one more compiled call of SQP iterations per this many dofs (Talos, 38 dofs,
#: needs about 1000 iterations where Panda needs 20).
DOFS_PER_ROUND = 6
#: Why a local solve failed (beside IPOPT's own statuses).
NOT_CONVERGED = "SQP did not converge"
NO_PROJECTION = "no feasible projection"


@dataclass(frozen=True, eq=False)
class Outcome:
    """One local solve.

    ``q``: where it ended (the local optimum when ``failure`` is ``None``); ``value``: the solver's
    own metric there (d, s, the volume, or the smallest d); ``status``: ``"optimal"`` or IPOPT's
    plain status; ``violation``: the largest task residual where the solver reports one;
    ``curvature`` (SQP) and ``dual`` (IPOPT): what a warm start of the next solve along a path
    takes.
    """

    q: np.ndarray
    value: float | None
    iterations: int
    failure: str | None = None
    status: str = "optimal"
    violation: float | None = None
    curvature: np.ndarray | None = None
    dual: tuple | None = None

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
            tolerate=tolerated_qps(nlp.n_eq, correct=False),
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
        nv = self.nlp.nv
        q = np.asarray(q0, dtype=float)
        H = HESSIAN_SCALE * np.eye(nv) if curvature is None else curvature
        goal, u = parameters.target, parameters.direction
        iterations, converged, finite = 0, False, True
        for _ in range(rounds):
            try:
                out = self._converge(q, u, goal, self._step, H)
            except BridgeError:
                return Outcome(q, None, iterations, NOT_CONVERGED, "failed")
            q, value, task, slack, moved, count, H = out
            q = q.ravel()
            iterations += int(count.item())
            converged = max(task.item(), moved.item()) <= 1e-10 and slack.item() <= 1e-9
            finite = bool(np.all(np.isfinite(q)) and np.isfinite(value.item()))
            stuck = moved.item() <= STUCK_STEP and slack.item() > 1e-9
            if converged or stuck or not finite:
                break
        if not (converged and finite):
            return Outcome(q, None, iterations, NOT_CONVERGED, "failed", task.item())
        q = self.limits.clip(q)  # onto the limits (met to the QP's ~1e-12)
        return Outcome(q, float(np.exp(-value.item())), iterations, curvature=H, violation=0.0)


def _sqp(compiled: CompiledProblem, q0: np.ndarray, parameters: Parameters) -> Outcome:
    rounds = 1 + compiled.nlp.nv // DOFS_PER_ROUND
    return compiled.sqp.converge(q0, parameters, rounds=rounds)


def _ipopt(compiled: CompiledProblem, q0: np.ndarray, parameters: Parameters) -> Outcome:
    with compiled.ipopt_lock:
        projection = compiled.ipopt.project(q0, parameters.target)
    if not projection.feasible:
        return Outcome(projection.q, None, 0, NO_PROJECTION, "failed", projection.violation)
    with compiled.ipopt_lock:
        solved = compiled.ipopt.solve(projection.q, parameters)
    iterations = int(solved.stats.get("iter_count", 0))
    status = plain_status(solved.stats)
    if not solved.converged:
        return Outcome(solved.q, None, iterations, status, status, solved.violation)
    return Outcome(
        solved.q, solved.metric, iterations, None, status, solved.violation, dual=solved.dual
    )


#: The local solvers by name: ``solver(compiled, q0, parameters) -> Outcome``.
LOCAL_SOLVERS: dict[str, Callable[[CompiledProblem, np.ndarray, Parameters], Outcome]] = {
    "sqp": _sqp,
    "ipopt": _ipopt,
}


def local_solver(name: str) -> Callable[[CompiledProblem, np.ndarray, Parameters], Outcome]:
    """The local solver registered as ``name``."""
    from ..exceptions import ProblemError

    if name not in LOCAL_SOLVERS:
        raise ProblemError(f"method: give one of {sorted(LOCAL_SOLVERS)} or 'auto', got {name!r}")
    return LOCAL_SOLVERS[name]
