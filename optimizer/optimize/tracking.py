"""Converged tracking (redundancy resolution along a path): ``track`` re-solves the problem's NLP
at each target or direction, warm-started from the previous optimum so it stays on its branch."""

from __future__ import annotations

import time

import numpy as np

from ..exceptions import DimensionError, ProblemError
from ..validate import MAX_SEED, MAX_STARTS, MAX_TRACK_STEPS, integer, real_array
from .multistart import (
    LocalOptimum,
    Result,
    _checked,
    _directions,
    _nlp_of,
    _Runner,
    _target,
    optimize_configuration,
    resolver_of,
)
from .problem import Problem

__all__ = ["track"]


def _sqp_step(problem: Problem, q0: np.ndarray, target, U, metrics: bool) -> Result | None:
    """A converged warm step by SQP from ``q0`` (one compiled call, early exit once converged),
    or ``None`` when it does not converge. The result is verified like any other."""
    from .objective import configuration_metrics
    from .verification import verify

    resolver = resolver_of(problem)
    found = resolver.converge(
        q0, target if target.size else None, U[:, 0] if U.size else None, warm=True
    )
    if found is None:
        return None
    q, value = found
    iterations = resolver.iterations
    report = (
        configuration_metrics(problem, q, U[:, 0] if problem.objective.directions else None)
        if metrics
        else {}
    )
    check = verify(problem, q, value, report, target)
    if not check.passed:
        return None
    return Result(
        status="optimal",
        message="",
        q=q,
        value=value,
        metrics=report,
        iterations=iterations,
        wall_time=0.0,
        optima=[LocalOptimum(q, value)],
        starts=1,
        converged=1,
        constraint_violation=check.violation,
        residuals=check.residuals,
    )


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
) -> list[Result]:
    """Redundancy resolution along a path: re-solve for each task target (rows of ``targets``)
    and/or direction (rows of ``directions``), each step started from the previous optimum
    (primal and dual warm start, so IPOPT stays on the branch it is on). The first step, and
    any step after a failed one, is a multi-start solve. ``warm=False`` solves each step cold
    from the previous configuration. ``allow_switch=True`` also runs a multi-start at every step
    and jumps to another branch when it is better (the path may then be discontinuous). At most
    :data:`~optimizer.validate.MAX_TRACK_STEPS` steps. The report's metrics (d1, d2, ‖τ‖, ...) of
    the warm steps are computed only with ``metrics=True``; every step is verified either way.

    ``method``: ``"sqp"`` solves warm steps with the compiled SQP of the real-time resolver,
    iterated to convergence (:meth:`~optimizer.resolver.Resolver.converge`: step and task
    residual below 1e-10 within 200 iterations), falling back to IPOPT when it does not;
    ``"ipopt"`` always uses IPOPT; ``"auto"`` (default) is SQP for single-direction objectives,
    IPOPT otherwise."""
    if method not in ("auto", "sqp", "ipopt"):
        raise ProblemError(f"method: give 'auto', 'sqp' or 'ipopt', got {method!r}")
    starts = integer(starts, "starts", low=1, high=MAX_STARTS)
    seed = integer(seed, "seed", low=0, high=MAX_SEED)
    nlp = _nlp_of(problem)
    runner = _Runner(nlp)
    rows = {}
    for name, seq, width in (
        ("targets", targets, len(problem.target_axes)),
        ("directions", directions, problem.task_dimension),
    ):
        if seq is None:
            continue
        if name == "targets" and problem.target is None:
            raise ProblemError("targets: the problem holds no position; add one with reach(...)")
        if name == "directions" and nlp.directions.shape[1] != 1:
            raise ProblemError("directions: tracking directions needs a single-direction objective")
        array = real_array(seq, name, [(-1, width), (width,)])
        rows[name] = np.atleast_2d(array)
    if not rows:
        raise ProblemError("track needs targets and/or directions")
    steps = {len(r) for r in rows.values()}
    if len(steps) != 1:
        raise DimensionError(f"targets and directions need the same number of rows, got {steps}")
    steps = steps.pop()
    if not 1 <= steps <= MAX_TRACK_STEPS:
        raise DimensionError(f"targets: give 1 to {MAX_TRACK_STEPS} steps, got {steps}")
    if method == "auto":
        method = "sqp" if nlp.symbols["f"] is not None else "ipopt"
    path: list[Result] = []
    for i in range(steps):
        target = _target(problem, rows["targets"][i] if "targets" in rows else None)
        U = (
            nlp.directions
            if "directions" not in rows
            else _directions(problem, nlp, rows["directions"][i])
        )
        if i == 0 or not path[-1].success:  # a failed step is no branch to stay on: restart
            result = optimize_configuration(problem, starts, seed, target, U)
            result.message = f"step {i}: {result.message}"
            path.append(result)
            continue
        t0 = time.perf_counter()
        previous = path[-1]
        if warm and method == "sqp" and not allow_switch:
            lean = _sqp_step(problem, previous.q, target, U, metrics)
            if lean is not None:
                lean.message, lean.wall_time = f"step {i} (SQP)", time.perf_counter() - t0
                path.append(lean)
                continue
        q_ref = runner.project(previous.q, target)[0] if not warm else previous.q
        q, stats, violation, dual, metric = runner.solve(
            q_ref, U, target, previous if warm else None
        )
        fields = _checked(problem, q, stats, violation, metric, target, U, metrics)
        ok = fields["status"].startswith("optimal")
        if allow_switch:
            cold = optimize_configuration(problem, starts, seed, target, U)
            if cold.success and (not ok or cold.value > fields["value"] * (1 + 1e-9)):
                cold.message = f"step {i}: switched to a better branch ({cold.message})"
                path.append(cold)
                continue
        path.append(
            Result(
                message=f"step {i}",
                q=q,
                iterations=int(stats.get("iter_count", 0)),
                wall_time=time.perf_counter() - t0,
                optima=[LocalOptimum(q, fields["value"])] if ok else [],
                starts=1,
                converged=int(ok),
                _dual=dual,
                **fields,
            )
        )
    return path
