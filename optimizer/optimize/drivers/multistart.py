"""``optimize_configuration``: the multi-start.

Samples screened onto the task (:mod:`optimizer.optimize.solvers.screening`), a local solver
(:mod:`optimizer.optimize.solvers.local`: the compiled SQP, IPOPT as the fallback) from the best
distinct
ones, shared among the cores; the best optimum checked independently
(:mod:`optimizer.optimize.checks.verification`) before it is called optimal.
"""

from __future__ import annotations

import functools
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ...exceptions import ProblemError
from ...progress import carry, check_cancel, report
from ...validate import MAX_SCREEN, MAX_SEED, MAX_STARTS, accepts, cancel_flag, integer
from ..checks.objective import configuration_metrics, objective_value
from ..checks.reach import beyond_reach
from ..checks.verification import check_optimum, residuals, verify
from ..problem.definition import Problem
from ..problem.parameters import Parameters
from ..problem.result import LocalOptimum, Result, StartFailure, Status
from ..solvers.cache import CompiledProblem, compiled_problem
from ..solvers.local import LOCAL_SOLVERS, Outcome
from ..solvers.sampling import starts as draw_starts
from ..solvers.screening import REACHED, distinct, probe, screened_starts

__all__ = ["METHODS", "optimize_configuration"]

#: Threads for the multi-start's local solves (the compiled calls release the GIL), used from
#: :data:`PARALLEL_FROM` starts on.
THREADS = min(os.cpu_count() or 1, 8)
PARALLEL_FROM = 8
#: The local solvers each ``method`` tries in turn (the next only when no start converged);
#: ``"auto"``: the objective kind's own (``ObjectiveKind.local_solvers``), IPOPT alone for a
#: max-min.
METHODS = {"auto": None, "sqp": ("sqp", "ipopt"), "ipopt": ("ipopt",)}
HALF_TURN = "SQP converged on a half-turn orientation branch"


@functools.cache
def _pool() -> ThreadPoolExecutor:
    return ThreadPoolExecutor(THREADS - 1, thread_name_prefix="dynmanip-start")


def _solve_all(name: str, compiled: CompiledProblem, chosen, parameters: Parameters, cancel):
    """The local solver ``name`` from each start, in order.

    The starts are shared out among :data:`THREADS` threads (the compiled SQP's calls release the
    GIL, and each thread's IPOPT solves on a solver set of its own). Between two starts the work
    stops when ``cancel`` is set, or when the caller's thread is interrupted (Ctrl-C): no helper
    thread runs on.
    """
    solve = LOCAL_SOLVERS[name]
    out: list[Outcome | None] = [None] * len(chosen)
    halt = threading.Event()
    count, counting = [0, 0], threading.Lock()

    def run(indices) -> None:
        for i in indices:
            if halt.is_set():
                return
            check_cancel(cancel, "the multi-start")
            out[i] = solve(compiled, chosen[i], parameters)
            with counting:
                count[0] += 1
                count[1] += out[i].converged
                done, converged = count
            report("solve", f"start {done} of {len(chosen)} solved ({converged} converged, "
                   f"{name.upper()})", done, len(chosen))  # fmt: skip

    if THREADS < 2 or len(chosen) < PARALLEL_FROM:
        run(range(len(chosen)))
        return out
    shares = [range(k, len(chosen), THREADS) for k in range(THREADS)]
    pending = [_pool().submit(carry(run, share)) for share in shares[1:]]
    try:
        run(shares[0])
        for job in pending:
            job.result()
    except BaseException:
        halt.set()  # the helpers stop at their next start
        raise
    return out


#: Configurations projected onto the task before a solve with no feasible start is called
#: infeasible.
PROBES = 64


def _starts(problem, compiled, name, starts, seed, screen, parameters) -> tuple[list, str]:
    """The starts of the local solver ``name`` and where they came from."""
    rng = np.random.default_rng(seed)
    if screen > 1:
        compiled.prepare(name)  # built while the screening is compiled and run
        drawn = draw_starts(problem, screen * starts, rng)
        model = problem.robot.model
        chosen = screened_starts(compiled.screen, model, drawn, starts, parameters)
        return chosen, f"; the starts: the best distinct of {screen * starts} samples"
    return list(draw_starts(problem, starts, rng)), ""


@accepts(problem=Problem, method=str, metrics=bool, cancel=cancel_flag)
def optimize_configuration(
    problem: Problem,
    starts: int = 32,
    seed: int = 0,
    target=None,
    directions=None,
    method: str = "auto",
    metrics: bool = True,
    screen: int = 4,
    parameters: Parameters | None = None,
    cancel=None,
) -> Result:
    """Solve ``problem`` from ``starts`` deterministic starts.

    The starts are the reference and ``starts − 1`` draws seeded by ``seed`` (at most
    :data:`~optimizer.validate.MAX_STARTS`). Returns the best optimum with the list of distinct
    local optima. The best is checked independently
    (:func:`~optimizer.optimize.checks.verification.verify`) before it is called optimal.

    ``target`` and ``directions`` override the problem's own parameters (as in :func:`track`),
    or ``parameters`` gives them whole (:meth:`Problem.parameters`); the result records the
    parameters it was solved for. A target that no start can reach gives
    ``status == "infeasible"`` with the smallest residual in the message; starts that reach the
    task but converge nowhere give ``"failed: no start converged"``. A singular objective raises
    :class:`~optimizer.exceptions.ProblemError`.

    ``method``: ``"sqp"`` solves each start with the compiled SQP (one C call per start, about
    0.2 ms on the planar RRR, 2 ms on Panda) and falls back to IPOPT when no start converges;
    ``"ipopt"`` uses IPOPT for every start (with a feasibility projection first); ``"auto"``
    (default) is SQP for single-direction objectives. ``metrics=False`` leaves the report's extra
    metrics out (``Result.metrics`` is then empty).

    ``screen`` (SQP only): draw ``screen × starts`` samples, project each onto the task and rank
    them by the metric (:mod:`optimizer.optimize.solvers.screening`); the SQP starts from the
    reference
    and the best distinct ones (up to ``starts`` in all). ``screen=1`` starts from the raw
    draws.

    ``cancel`` (a :class:`threading.Event`): once set, the work stops before its next start and
    raises :class:`~optimizer.exceptions.CancelledError`.

    Args:
        problem: the problem.
        starts: the starts (the reference and seeded draws).
        seed: the draws' seed.
        target: a target overriding the problem's, or ``None``.
        directions: directions overriding the problem's, or ``None``.
        method: ``"auto"``, ``"sqp"`` or ``"ipopt"``.
        metrics: compute the report's metrics.
        screen: samples screened per start (SQP).
        parameters: :class:`Parameters` in place of ``target`` and ``directions``, or ``None``.
        cancel: a :class:`threading.Event` that stops the work, or ``None``.

    Returns:
        The :class:`Result`.

    Raises:
        ProblemError: bad arguments, or an objective singular at every start.
        CancelledError: ``cancel`` was set.
    """
    starts = integer(starts, "starts", low=1, high=MAX_STARTS)
    seed = integer(seed, "seed", low=0, high=MAX_SEED)
    screen = integer(screen, "screen", low=1, high=MAX_SCREEN)
    if method not in METHODS:
        raise ProblemError(f"method: give 'auto', 'sqp' or 'ipopt', got {method!r}")
    compiled = compiled_problem(problem)
    if parameters is not None:
        if not isinstance(parameters, Parameters) or target is not None or directions is not None:
            raise ProblemError(
                "parameters: give Parameters (problem.parameters(...)) and no target or "
                "directions beside them"
            )
        target, directions = _given(problem, parameters)
    parameters = problem.parameters(target, directions)  # checked against this problem
    compiled.check_objective(parameters.columns)
    beyond = beyond_reach(problem, parameters.target)
    if beyond is not None:  # certain before any start: no multi-start to run
        check = verify(problem, problem.reference, None, target=parameters.target)
        return Result.failed(Status.INFEASIBLE, beyond, problem.reference.copy(), check,
                             starts=0, parameters=parameters)  # fmt: skip
    t0 = time.perf_counter()
    names = METHODS[method]
    if names is None:  # "auto"
        max_min = compiled.nlp.symbols["f"] is None  # the epigraph form is IPOPT's
        names = ("ipopt",) if max_min else problem.objective.spec.local_solvers
    iterations, failures, closest = 0, [], []
    for name in names:
        kind = problem.objective.spec
        first = name == "sqp" or (method == "auto" and name == names[0] and kind.screens)
        screened = screen if first and compiled.nlp.symbols["f"] is not None else 1
        chosen, origin = _starts(problem, compiled, name, starts, seed, screened, parameters)
        outcomes = _solve_all(name, compiled, chosen, parameters, cancel)
        found: list[tuple[LocalOptimum, Outcome]] = []
        failures = []
        for i, outcome in enumerate(outcomes):
            iterations += outcome.iterations
            if outcome.converged and compiled.nlp.n_branch:
                if max(residuals(problem, outcome.q, parameters.target).values()) > 1e-7:
                    outcome = Outcome(outcome.q, None, outcome.iterations, HALF_TURN)
            if outcome.converged:
                found.append((LocalOptimum(outcome.q, outcome.value), outcome))
                continue
            failures.append(StartFailure(i, outcome.failure, _residual(name, outcome)))
            violation = np.inf if outcome.violation is None else outcome.violation
            closest.append((violation, outcome.q))
        if found:
            tag = f" ({name.upper()})"
            result, note = _best(problem, found, parameters, metrics)
            result.message = (
                f"{len(found)} of {len(chosen)} starts converged{tag}; "
                f"{len(result.optima)} distinct local optima{origin}{note}"
            )
            result.iterations, result.wall_time = iterations, time.perf_counter() - t0
            result.starts, result.converged, result.warnings = len(chosen), len(found), failures
            return result
    return _no_optimum(
        problem, compiled, parameters, closest, failures, iterations, starts, seed, t0
    )


def _given(problem: Problem, parameters: Parameters):
    """``(target, directions)`` of ``parameters`` to check against ``problem``.

    ``None`` where neither has one.
    """
    target = parameters.target
    directions = parameters.directions
    none = problem.target is None and not target.size
    return (None if none else target), (None if not directions.shape[1] else directions)


def _residual(name: str, outcome: Outcome) -> float | None:
    """The residual a failed start reports (IPOPT's; the SQP's are not informative)."""
    return outcome.violation if name == "ipopt" else None


def _best(
    problem, found: list[tuple[LocalOptimum, Outcome]], parameters, metrics
) -> tuple[Result, str]:
    """The best of the distinct optima that passes the independent check.

    Constraints by numeric pinocchio, the objective's own check, and the solver's own value
    against the numeric core's (which is the value reported). Optima are checked best first; one
    that fails (e.g. a free-flyer's base carried outside its box by the tangent bounds'
    linearisation) is passed over, and the returned note says so. When none passes, the best
    is reported ``rejected`` with its failures.
    """
    optima = distinct(problem, [optimum for optimum, _ in found])
    passed_over, first = [], None
    for best in optima:
        outcome = next(o for optimum, o in found if optimum is best)
        report = configuration_metrics(problem, best.q, parameters.first) if metrics else {}
        numeric = objective_value(problem, best.q, parameters.columns)
        check = check_optimum(problem, best.q, best.value, report, parameters, outcome.variables,
                              recomputed=numeric)  # fmt: skip
        result = Result.checked(best.q, numeric, report, check, Status(outcome.status),
                                optima=optima, parameters=parameters, _dual=outcome.dual,
                                _curvature=outcome.curvature)  # fmt: skip
        if result.success:
            break
        first = first or result
        passed_over.append(f"{best.value:.6g} ({'; '.join(check.failures)})")
    else:
        return first, ""
    note = "; ".join(f"a better optimum, {p}, failed its check" for p in passed_over)
    return result, (f"; {note}" if note else "")


def _no_optimum(problem, compiled, parameters, closest, failures, iterations, starts, seed, t0):
    """No start converged: ``infeasible`` only where the task was not reached at all.

    Starts that all missed the task are not evidence that it is out of reach: :data:`PROBES`
    sampled configurations are projected onto it (:func:`~.screening.probe`), and if one reaches
    it the status is ``not converged``, saying so.
    """
    _, q = min(closest, key=lambda c: c[0], default=(np.inf, problem.reference.copy()))
    check = verify(problem, q, None, target=parameters.target)
    reached = compiled.nlp.n_eq == 0 or check.violation <= 1e-7
    probed = np.inf
    if not reached and compiled.nlp.symbols["f"] is not None:  # the screen needs one objective
        samples = np.array(list(draw_starts(problem, PROBES, np.random.default_rng(seed))))
        probed = probe(compiled.screen, samples, parameters)
    if reached:
        status = Status.NOT_CONVERGED
        message = f"no start converged (smallest residual {check.violation:.3g})"
    elif probed <= REACHED:
        status = Status.NOT_CONVERGED
        missed = "the one start" if starts == 1 else f"all {starts} starts"
        message = (
            f"no start converged: {missed} missed the task (smallest residual "
            f"{check.violation:.3g}), though it is reachable (a projection of {PROBES} sampled "
            f"configurations reached it, residual {probed:.1g}); give more starts"
        )
    else:
        status = Status.INFEASIBLE
        tried = "" if probed == np.inf else f" or {PROBES} configurations projected onto the task"
        message = (
            f"no start{tried} met the constraints (smallest residual {check.violation:.3g}): the "
            "target may be outside the workspace or the limits too tight"
        )
    return Result.failed(
        status,
        message,
        q,
        check,
        iterations=iterations,
        wall_time=time.perf_counter() - t0,
        starts=starts,
        warnings=failures,
        parameters=parameters,
    )
