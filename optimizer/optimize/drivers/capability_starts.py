"""The multi-start of a capability objective (:meth:`Problem.maximize_capability`).

The same starts as :func:`~optimizer.optimize.drivers.multistart.optimize_configuration` (the
reference,
then seeded draws), IPOPT on the capability NLP from each
(:mod:`optimizer.optimize.solvers.capability`),
the distinct optima ranked, and the best checked twice before it is called optimal: the task
residuals by numeric pinocchio (:func:`~optimizer.optimize.checks.verification.verify`) and the
capability by the independent LP (:func:`~optimizer.optimize.solvers.capability.check_capability`).
"""

from __future__ import annotations

import time

import numpy as np

from ...progress import check_cancel, report
from ..checks.verification import verify
from ..problem.definition import Problem
from ..problem.parameters import Parameters
from ..problem.result import LocalOptimum, Result, StartFailure, Status
from ..solvers.cache import CompiledProblem
from ..solvers.capability import capability_value, check_capability
from ..solvers.sampling import starts as draw_starts
from ..solvers.screening import distinct

__all__ = ["optimize_capability"]


def optimize_capability(
    problem: Problem,
    compiled: CompiledProblem,
    parameters: Parameters,
    starts: int,
    seed: int,
    cancel=None,
) -> Result:
    """The best capability optimum over ``starts`` starts, checked (module docstring)."""
    t0 = time.perf_counter()
    nlp = compiled.nlp
    chosen = list(draw_starts(problem, starts, np.random.default_rng(seed)))
    found, failures, closest, iterations = [], [], [], 0
    for i, q0 in enumerate(chosen):
        check_cancel(cancel, "the multi-start")
        solved = nlp.solve(q0, parameters)
        iterations += solved.iterations
        if solved.converged:
            found.append(solved)
        else:
            failures.append(StartFailure(i, solved.status, solved.violation))
            closest.append((solved.violation, solved.q))
        report("solve", f"start {i + 1} of {len(chosen)} solved ({len(found)} converged, "
               "IPOPT on the capability NLP)", i + 1, len(chosen))  # fmt: skip
    if not found:  # where the starts ended, the closest to the task first
        _, best_q = min(closest, key=lambda c: c[0])
        check = verify(problem, best_q, None, target=parameters.target)
        reached = check.violation <= 1e-7
        return Result.failed(
            Status.NOT_CONVERGED if reached else Status.INFEASIBLE,
            f"no start converged ({len(chosen)} tried; smallest task residual "
            f"{check.violation:.3g}" + ("" if reached else ": no start met the task") + ")",
            best_q,
            check,
            iterations=iterations,
            wall_time=time.perf_counter() - t0,
            starts=len(chosen),
            warnings=failures,
            parameters=parameters,
        )
    kept = distinct(problem, found)
    best = kept[0]
    U = parameters.columns
    numeric = capability_value(problem, best.q, U)
    check = verify(problem, best.q, best.value, None, parameters.target, recomputed=None)
    rejected, measured = check_capability(problem, best.q, best.torques, best.alphas, U)
    if numeric is None or abs(numeric - best.value) > 1e-6 * max(1.0, abs(best.value)):
        rejected.append(f"the capability at q is {numeric}, the solver's {best.value:.10g}")
    metrics = {
        "capability": best.value,
        "capabilities": best.alphas.tolist(),
        "torques": best.torques.T.tolist(),
        **measured,
    }
    if rejected:
        check = type(check)(check.residuals, (*check.failures, *rejected))
    result = Result.checked(
        best.q,
        best.value,
        metrics,
        check,
        Status.OPTIMAL if best.status == "optimal" else Status.OPTIMAL_ACCEPTABLE,
        optima=[LocalOptimum(s.q, s.value) for s in kept],
        parameters=parameters,
    )
    result.message = (
        f"{len(found)} of {len(chosen)} starts converged (IPOPT, capability NLP); "
        f"{len(kept)} distinct local optima"
    )
    result.iterations, result.wall_time = iterations, time.perf_counter() - t0
    result.starts, result.converged, result.warnings = len(chosen), len(found), failures
    return result
