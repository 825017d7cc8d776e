"""Converged tracking (redundancy resolution along a path).

``track`` re-solves the problem at each target or direction, warm-started from the previous optimum
so it stays on its branch.
"""

from __future__ import annotations

import time

import numpy as np

from ...exceptions import DimensionError, ProblemError
from ...progress import check_cancel, report
from ...validate import (
    MAX_SEED,
    MAX_STARTS,
    MAX_TRACK_STEPS,
    accepts,
    cancel_flag,
    integer,
    real_array,
)
from ..checks.objective import configuration_metrics, objective_value
from ..checks.verification import check_optimum, verify
from ..problem.definition import Problem
from ..problem.parameters import Parameters
from ..problem.result import LocalOptimum, Result, Status
from ..solvers.cache import CompiledProblem, compiled_problem
from ..solvers.ipopt import FEASIBLE
from ..solvers.local import LOCAL_SOLVERS, Outcome
from .multistart import optimize_configuration

__all__ = ["track"]

#: IPOPT's plain statuses that say the task could not be met.
_INFEASIBLE = ("infeasible", "infeasible (restoration failed)")


def _report(problem: Problem, q: np.ndarray, parameters: Parameters, metrics: bool) -> dict:
    return configuration_metrics(problem, q, parameters.first) if metrics else {}


def _hint(previous: Result) -> Outcome:
    """The previous step's optimum as a warm start: its curvature (SQP) or its duals (IPOPT)."""
    return Outcome(previous.q, previous.value, 0, curvature=previous._curvature,
                   dual=previous._dual)  # fmt: skip


def _sqp_step(
    problem: Problem, compiled: CompiledProblem, previous: Result, parameters, metrics: bool
) -> Result | None:
    """A converged warm step by SQP from the previous optimum, or ``None``.

    A converged warm step by SQP from the previous optimum and its curvature (one compiled call,
    early exit once converged), or ``None`` when it does not converge or the independent check
    fails.
    """
    found = LOCAL_SOLVERS["sqp"](compiled, previous.q, parameters, warm=_hint(previous))
    if not found.converged:
        return None
    report = _report(problem, found.q, parameters, metrics)
    check = check_optimum(problem, found.q, found.value, report, parameters, found.variables)
    if not check.passed:
        return None
    return Result.checked(
        found.q,
        found.value,
        report,
        check,
        Status.OPTIMAL,
        iterations=found.iterations,
        optima=[LocalOptimum(found.q, found.value)],
        starts=1,
        converged=1,
        parameters=parameters,
        _curvature=found.curvature,
    )


def _ipopt_step(
    problem: Problem, compiled: CompiledProblem, previous: Result, parameters, warm, metrics
) -> Result:
    """A step by IPOPT from the previous optimum.

    With its duals when it has them, or with ``warm=False`` cold from the previous optimum's
    projection onto the new task.
    """
    hint = _hint(previous) if warm else None
    solved = LOCAL_SOLVERS["ipopt"](compiled, previous.q, parameters, warm=hint)
    said = solved.status
    if not solved.converged:
        infeasible = said in _INFEASIBLE or (solved.violation or 0.0) > FEASIBLE
        return Result.failed(
            Status.INFEASIBLE if infeasible else Status.NOT_CONVERGED,
            f"IPOPT: {solved.failure} (residual {solved.violation:.3g})",
            solved.q,
            verify(problem, solved.q, None, target=parameters.target),
            iterations=solved.iterations,
            starts=1,
            parameters=parameters,
        )
    value = objective_value(problem, solved.q, parameters.columns)
    report = _report(problem, solved.q, parameters, metrics)
    check = check_optimum(problem, solved.q, value, report, parameters, solved.variables,
                          recomputed=solved.value)  # fmt: skip
    result = Result.checked(
        solved.q,
        value,
        report,
        check,
        Status(said),
        iterations=solved.iterations,
        starts=1,
        parameters=parameters,
        _dual=solved.dual,
    )
    if result.success:
        result.optima, result.converged = [LocalOptimum(solved.q, value)], 1
    return result


def _rows(problem: Problem, compiled: CompiledProblem, targets, directions) -> dict:
    """The path's rows of targets and/or directions, checked."""
    rows = {}
    for name, seq, width in (
        ("targets", targets, len(problem.target_axes)),
        ("directions", directions, problem.task_dimension),
    ):
        if seq is None:
            continue
        if name == "targets" and problem.target is None:
            raise ProblemError("targets: the problem holds no position; add one with reach(...)")
        if name == "directions" and len(problem.objective.directions) != 1:
            raise ProblemError("directions: tracking directions needs a single-direction objective")
        rows[name] = np.atleast_2d(real_array(seq, name, [(-1, width), (width,)]))
    if not rows:
        raise ProblemError("track needs targets and/or directions")
    steps = {len(r) for r in rows.values()}
    if len(steps) != 1:
        raise DimensionError(f"targets and directions need the same number of rows, got {steps}")
    count = steps.pop()
    if not 1 <= count <= MAX_TRACK_STEPS:
        raise DimensionError(f"targets: give 1 to {MAX_TRACK_STEPS} steps, got {count}")
    return rows


@accepts(problem=Problem, warm=bool, cancel=cancel_flag)
def track(
    problem: Problem,
    targets=None,
    directions=None,
    warm: bool = True,
    starts: int = 16,
    seed: int = 0,
    allow_switch: bool = False,
    metrics: bool = False,
    method: str = "auto",
    cancel=None,
) -> list[Result]:
    """Redundancy resolution along a path.

    Re-solve for each task target (rows of ``targets``) and/or direction (rows of ``directions``),
    each step started from the previous optimum (primal and dual warm start, so the solver stays on
    the branch it is on). The first step, any step after a failed one, and any step whose warm solve
    fails, is a multi-start solve: a failed step's status says whether no start met the task
    (``infeasible``) or none converged. ``warm=False`` solves each step cold from the previous
    configuration. ``allow_switch=True`` also runs a multi-start at every step and jumps to another
    branch when it is better (the path may then be discontinuous). At most
    :data:`~optimizer.validate.MAX_TRACK_STEPS` steps. The report's metrics (d1, d2, ‖τ‖, ...) of
    the warm steps are computed only with ``metrics=True``; every step is verified either way, and
    each records the parameters it was solved for.

    ``method``: ``"sqp"`` solves warm steps with the compiled SQP, iterated to convergence
    (step and task residual below 1e-10 within 200 iterations), falling back to IPOPT when it
    does not; ``"ipopt"`` always uses IPOPT; ``"auto"`` (default) is the objective kind's first
    local solver (SQP for d, s and the volume; IPOPT for the capability and any max-min).
    ``cancel`` (a :class:`threading.Event`): once set, the work stops before its next step or
    start and raises :class:`~optimizer.exceptions.CancelledError`.

    Args:
        problem: the problem.
        targets: the targets, one row per step, or ``None``.
        directions: the directions, one row per step, or ``None``.
        warm: start each step from the previous optimum's primal and dual values.
        starts: the multi-start's starts.
        seed: the draws' seed.
        allow_switch: also multi-start at every step and take a better branch.
        metrics: compute the report's metrics of the warm steps.
        method: ``"auto"``, ``"sqp"`` or ``"ipopt"``.
        cancel: a :class:`threading.Event` that stops the work, or ``None``.

    Returns:
        One :class:`Result` per step.

    Raises:
        DimensionError: targets and directions of different lengths, or too many steps.
        ProblemError: bad arguments, or an objective the tracker does not take.
        CancelledError: ``cancel`` was set.
    """
    if method not in ("auto", "sqp", "ipopt"):
        raise ProblemError(f"method: give 'auto', 'sqp' or 'ipopt', got {method!r}")
    starts = integer(starts, "starts", low=1, high=MAX_STARTS)
    seed = integer(seed, "seed", low=0, high=MAX_SEED)
    if not problem.objective.spec.tracks:
        raise problem.objective.spec.refuse(
            "track", "tracks", "optimise each target with optimize_configuration(problem, "
            "target=...), or track d (maximize_length) and score the path by capability()"
        )
    compiled = compiled_problem(problem)
    rows = _rows(problem, compiled, targets, directions)
    if method == "auto":  # the kind's first local solver; the max-min's epigraph form is IPOPT's
        first = problem.objective.spec.local_solvers[0]
        method = first if compiled.nlp.symbols["f"] is not None else "ipopt"
    path: list[Result] = []
    steps = len(next(iter(rows.values())))
    for i in range(steps):
        if path:
            _said(path, steps)
        parameters = problem.parameters(
            rows["targets"][i] if "targets" in rows else None,
            rows["directions"][i] if "directions" in rows else None,
        )
        check_cancel(cancel, "the track")
        if i == 0 or not path[-1].success:  # a failed step is no branch to stay on: restart
            result = optimize_configuration(
                problem, starts, seed, parameters=parameters, cancel=cancel
            )
            result.message = f"step {i}: {result.message}"
            path.append(result)
            continue
        t0 = time.perf_counter()
        previous = path[-1]
        if warm and method == "sqp" and not allow_switch:
            lean = _sqp_step(problem, compiled, previous, parameters, metrics)
            if lean is not None:
                lean.message, lean.wall_time = f"step {i} (SQP)", time.perf_counter() - t0
                path.append(lean)
                continue
        result = _ipopt_step(problem, compiled, previous, parameters, warm, metrics)
        if allow_switch or not result.success:  # a failed warm step is re-solved from scratch
            cold = optimize_configuration(
                problem, starts, seed, parameters=parameters, cancel=cancel
            )
            if cold.success and (not result.success or cold.value > result.value * (1 + 1e-9)):
                why = "switched to a better branch" if result.success else "the warm step failed"
                cold.message = f"step {i}: {why} ({result.message}); a multi-start: {cold.message}"
                path.append(cold)
                continue
            if not result.success:  # the multi-start says why: infeasible or not converged
                cold.message = f"step {i}: the warm step failed; {cold.message}"
                path.append(cold)
                continue
        result.message = f"step {i}" + (f": {result.message}" if result.message else "")
        result.wall_time = time.perf_counter() - t0
        path.append(result)
    _said(path, steps)
    return path


def _said(path: list[Result], steps: int) -> None:
    """Report the path's last step (:mod:`optimizer.progress`)."""
    report("path", f"step {len(path)} of {steps}: {path[-1].status}", len(path), steps)
