"""Local solvers.

From one start to a local optimum of the configuration NLP, all with one signature and chosen by
name from :data:`LOCAL_SOLVERS`.

- ``"sqp"``: the compiled SQP (:mod:`optimizer.optimize.solvers.sqp`) iterated to convergence in
one C
  call per round of iterations;
- ``"ipopt"``: a feasibility projection onto the task, then IPOPT
  (:mod:`optimizer.optimize.solvers.ipopt`).

Each returns an :class:`Outcome`: the configuration reached, the solver's own value of the metric
there, the iterations, and why it failed when it did.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...exceptions import ProblemError
from ..problem.parameters import Parameters
from ..problem.result import plain_status
from .cache import CompiledProblem
from .engine import Outcome

__all__ = ["LOCAL_SOLVERS", "LocalSolver", "Outcome", "local_solver"]

#: A start gets one more compiled call of SQP iterations per this many dofs (Talos, 38 dofs,
#: needs about 1000 iterations where Panda needs 20).
DOFS_PER_ROUND = 6
#: Why an IPOPT local solve failed before IPOPT ran.
NO_PROJECTION = "no feasible projection"


def _sqp(
    compiled: CompiledProblem, q0: np.ndarray, parameters: Parameters, warm: Outcome | None = None
) -> Outcome:
    if warm is not None:  # a step along a path: one compiled call from the last curvature
        return compiled.sqp.converge(q0, parameters, curvature=warm.curvature)
    rounds = 1 + compiled.nlp.nv // DOFS_PER_ROUND
    return compiled.sqp.converge(q0, parameters, rounds=rounds)


def _ipopt(
    compiled: CompiledProblem, q0: np.ndarray, parameters: Parameters, warm: Outcome | None = None
) -> Outcome:
    q_ref, dual = q0, None if warm is None else warm.dual
    with compiled.ipopt.checkout() as solvers:
        if warm is None and compiled.nlp.kind.projects_starts:  # cold: from its projection
            projection = solvers.project(q0, parameters.target)
            if not projection.feasible:
                return Outcome(projection.q, None, 0, NO_PROJECTION, "failed",
                               projection.violation)  # fmt: skip
            q_ref = projection.q
        solved = solvers.solve(q_ref, parameters, dual)
    iterations = int(solved.stats.get("iter_count", 0))
    status = plain_status(solved.stats)
    if not solved.converged:
        return Outcome(solved.q, None, iterations, status, status, solved.violation)
    return Outcome(solved.q, solved.metric, iterations, None, status, solved.violation,
                   dual=solved.dual, variables=solved.variables)  # fmt: skip


#: A local solver: ``solver(compiled, q0, parameters, warm=None) -> Outcome``; ``warm``, the
#: outcome of the last step along a path, warm-starts it (its curvature or its duals, and no
#: projection first).
LocalSolver = Callable[..., Outcome]
#: The local solvers by name, for the multi-start, ``track`` and the design.
LOCAL_SOLVERS: dict[str, LocalSolver] = {"sqp": _sqp, "ipopt": _ipopt}


def local_solver(name: str) -> LocalSolver:
    """The local solver registered as ``name``.

    Args:
        name: ``"sqp"`` or ``"ipopt"``.

    Returns:
        ``solver(compiled, q0, parameters, warm=None) -> Outcome``.

    Raises:
        ProblemError: another name, naming the solvers there are.
    """
    if name not in LOCAL_SOLVERS:
        raise ProblemError(f"method: give one of {sorted(LOCAL_SOLVERS)} or 'auto', got {name!r}")
    return LOCAL_SOLVERS[name]
