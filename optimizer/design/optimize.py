"""Design by gradient: the design and the tasks' configurations in one NLP, then verified.

:func:`optimize_design` maximises the worst (or mean) d over the tasks jointly in the design
parameters ``p`` and every task's configuration ``q_i`` (:mod:`optimizer.design.nlp`). The starts:
each task of the nominal design is solved by the configuration multi-start (IPOPT from several
configurations), and the joint NLP is solved by IPOPT from the nominal design and from designs
drawn in the box, each with the tasks at their nominal optima (a task the nominal design cannot
solve is solved alone at the drawn design first). The best joint solve is then:

1. polished task by task at the fixed design ``p*`` (each task's own NLP, from its ``q_i``): the
   worst case leaves the tasks that do not bind anywhere above the worst, and this takes each to
   its own optimum at ``p*``; the multipliers give ``∂d_i/∂p`` (the envelope theorem);
2. verified: a numeric pinocchio model is rebuilt at ``p*``
   (:meth:`~optimizer.design.design.Design.robot_at`) and each task re-solved on it by
   :func:`~optimizer.optimize.drivers.multistart.optimize_configuration` (from ``q_i`` and more
   starts).
   The result is ``optimal`` only if every re-solve is optimal and matches the design's value to
   :data:`MATCH` (relative), d at ``q_i`` recomputed on the rebuilt model equals the NLP's to
   1e-9, and ``p*`` meets its bounds and budgets;
3. where a re-solve found a better configuration of a task at ``p*``, the task takes it; where
   that raises the objective (the joint optimum was local in that configuration) the joint NLP
   is solved again from there; then 1–2 repeat (:data:`ROUNDS` in all, after which a mismatch
   is a rejection).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np

from ..optimize.checks.objective import objective_value
from ..optimize.checks.verification import verify
from ..optimize.drivers.multistart import optimize_configuration
from ..optimize.problem import Problem
from ..optimize.problem.result import Status
from ..optimize.solvers.ipopt import FEASIBLE, run_ipopt
from ..optimize.solvers.sampling import starts as draw_starts
from ..progress import carry, check_cancel, report
from ..validate import MAX_DESIGN_STARTS, MAX_SEED, accepts, cancel_flag, integer
from .design import Design
from .nlp import check_objective, check_tasks
from .result import DesignResult
from .solvers import CompiledDesign, compiled_design

__all__ = ["MATCH", "best_task", "objective_of", "optimize_design"]

#: A re-solved task must match the design's value of d to this (relative).
MATCH = 1e-6
#: Verifications at most: a re-solve that finds a better configuration restarts the joint solve.
ROUNDS = 3
#: Starts of each task at the nominal design.
NOMINAL_STARTS = 4


def _draws(design: Design, tasks, starts: int, seed: int):
    """``(p starts, q draws per task)``.

    The nominal design, then ``p`` uniform in its box; each task's reference, then
    configurations drawn as the configuration multi-start draws them.
    """
    rng = np.random.default_rng(seed)
    qs = [list(draw_starts(task, starts, rng)) for task in tasks]
    ps = [design.nominal] + [rng.uniform(design.lower, design.upper) for _ in range(starts - 1)]
    return ps, qs


def best_task(compiled: CompiledDesign, i: int, p: np.ndarray, candidates):
    """Task ``i`` at ``p`` from each candidate configuration: the best solve, or ``None``."""
    best = None
    for q in candidates:
        solved = _solve_task(compiled, i, p, q)
        if solved is not None and (best is None or solved[0] > best[0]):
            best = solved
    return best


def _own_start(compiled: CompiledDesign, i: int, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Task ``i``'s objective's own variables at ``(p, q)`` (its kind's start; zeros where none)."""
    nlp, lift = compiled.nlp, compiled.nlp.lifts[i]
    if compiled.screened[i] is None:
        return np.zeros(0)
    task = nlp.tasks[i]
    numbers = compiled.screened[i](p, q, np.zeros(nlp.nv)).full().ravel()
    U = np.array(task.objective.directions, dtype=float).reshape(-1, task.task_dimension).T
    w = task.objective.spec.start(task, numbers, U)
    return np.zeros(lift.lower.size) if w is None else np.clip(w, lift.lower, lift.upper)


def _epigraph_start(compiled: CompiledDesign, i: int, p, q, w) -> float:
    """``min_j log d_ij`` (or α_ij) of task ``i`` at ``(p, q, w)`` (a finite start for ``t_i``)."""
    logs = compiled.logs[i](p, q, np.zeros(compiled.nlp.nv), w).full()
    t = float(np.min(logs))
    return t if np.isfinite(t) else -50.0


def _solved(sol, stats: dict, lbg: np.ndarray) -> tuple[np.ndarray, bool, float]:
    """The solution's variables, whether IPOPT succeeded, and the constraints' largest violation.

    Success needs the constraints held to :data:`FEASIBLE` and finite variables.
    """
    x, g = sol["x"].full().ravel(), sol["g"].full().ravel()
    eq = lbg == 0
    violation = max(np.abs(g[eq]).max(initial=0.0), np.max(g[~eq], initial=0.0))
    ok = bool(stats.get("success")) and violation <= FEASIBLE and bool(np.isfinite(x).all())
    return x, ok, float(violation)


class Joint(NamedTuple):
    """A joint solve.

    Its objective's d, the design, the tasks' configurations, whether it converged, and the
    largest constraint violation where it ended.
    """

    value: float
    p: np.ndarray
    qs: list
    converged: bool
    violation: float


def _solve_joint(compiled: CompiledDesign, p0: np.ndarray, q_refs: list[np.ndarray]) -> Joint:
    """One IPOPT solve of the joint NLP from ``p0`` at the tasks' ``q_refs``."""
    nlp = compiled.nlp
    w0 = [_own_start(compiled, i, p0, q) for i, q in enumerate(q_refs)]
    t0 = np.array([_epigraph_start(compiled, i, p0, q, w0[i]) for i, q in enumerate(q_refs)])
    s0 = float(t0.min()) if nlp.objective == "worst" else 0.0
    lbx, ubx = nlp.joint_bounds(q_refs)
    x0 = np.concatenate([p0, np.zeros(nlp.nv * len(q_refs)), *w0, t0, [s0]])
    with compiled.lock:
        sol, stats = run_ipopt(compiled.joint, x0=np.clip(x0, lbx, ubx), p=np.concatenate(q_refs),
                               lbx=lbx, ubx=ubx, lbg=compiled.lbg, ubg=compiled.ubg)  # fmt: skip
        w, converged, violation = _solved(sol, stats, compiled.lbg)
    q = compiled.configurations(w, np.concatenate(q_refs)).full().reshape(len(q_refs), -1)
    value = nlp.value(-float(sol["f"]))
    return Joint(value, w[: nlp.n_p], list(q), converged, violation)


def _solve_task(compiled: CompiledDesign, i: int, p: np.ndarray, q: np.ndarray):
    """Task ``i`` alone at the design ``p`` from ``q``: ``(d, q, ∂d/∂p)`` or ``None``."""
    nlp = compiled.nlp
    solver, lbg, ubg = compiled.tasks[i]
    lbx, ubx = nlp.task_bounds(i, q)
    w0 = _own_start(compiled, i, p, q)
    x0 = np.r_[np.zeros(nlp.nv), w0, _epigraph_start(compiled, i, p, q, w0)]
    with compiled.lock:
        sol, stats = run_ipopt(solver, x0=x0, p=np.concatenate([p, q]), lbx=lbx, ubx=ubx,
                               lbg=lbg, ubg=ubg)  # fmt: skip
        x, ok, _ = _solved(sol, stats, lbg)
    if not ok:
        return None
    d = nlp.value(x[-1])
    q_out = nlp.configuration(q, x[: nlp.nv]).full().ravel()
    lam = sol["lam_g"].full().ravel()
    dL = compiled.sensitivity[i](x, np.concatenate([p, q]), lam).full().ravel()
    # f = −log d: ∂d/∂p = −d ∂f*/∂p (f = −α: ∂α/∂p = −∂f*/∂p)
    return d, q_out, -(d if nlp.logarithmic else 1.0) * dL


def objective_of(values: Sequence[float], objective: str) -> float:
    """The design objective of the tasks' values: their smallest (worst) or their mean."""
    return float(min(values)) if objective == "worst" else float(np.mean(values))


def _recheck(i, task, robot, q, d, seed, starts, cancel):
    """Task ``i`` on the rebuilt robot: its re-solve and what failed."""
    check_cancel(cancel, "the design optimisation")
    rebuilt = dataclasses.replace(task, robot=robot)
    check = verify(rebuilt, q, d, recomputed=objective_value(rebuilt, q))
    failures = [f"task {i}: {f}" for f in check.failures]
    result = optimize_configuration(rebuilt.start_from(q), starts=starts, seed=seed,
                                    method="ipopt", metrics=False, cancel=cancel)  # fmt: skip
    if not result.success:
        failures.append(f"task {i}: the re-solve on the rebuilt model is {result.status}")
    elif abs(result.value - d) > MATCH * max(1.0, abs(d)):
        failures.append(f"task {i}: the re-solve found d = {result.value:.9g}, the design {d:.9g}")
    return result, failures


def _verify(design, tasks, p, qs, values, seed, starts, cancel):
    """The independent checks: the re-solves on the rebuilt robot and the failures found.

    The re-solves run on two threads (each task's solvers are its own).
    """
    failures = []
    if np.any(p < design.lower) or np.any(p > design.upper):
        failures.append("p lies outside the design's bounds")
    for i, budget in enumerate(design.budgets):
        value = budget.value(dict(zip(design.names, p, strict=True)))
        if not budget.holds(value):
            relation = ">" if budget.equal is None else "≠"
            failures.append(f"budget {i}: {value:.9g} {relation} {budget.bound:.9g}")
    robot = design.robot_at(p)
    robot.symbolic  # built once here, not by two threads in turn  # noqa: B018
    with ThreadPoolExecutor(min(2, len(tasks))) as pool:
        runs = [pool.submit(carry(_recheck, i, task, robot, q, d, seed, starts, cancel))
                for i, (task, q, d) in enumerate(zip(tasks, qs, values, strict=True))]  # fmt: skip
        done = [run.result() for run in runs]
    checks = [result for result, _ in done]
    for _, found in done:
        failures += found
    return checks, failures


def _nominal_optima(tasks, seed: int, cancel) -> list:
    """Each task of the nominal design by the configuration multi-start: ``(d, q)`` or ``None``."""
    report("design", f"the nominal design: {len(tasks)} tasks from {NOMINAL_STARTS} starts each")
    found = []
    for task in tasks:
        check_cancel(cancel, "the design optimisation")
        r = optimize_configuration(task, starts=NOMINAL_STARTS, seed=seed, method="ipopt",
                                   metrics=False, cancel=cancel)  # fmt: skip
        found.append((r.value, r.q) if r.success else None)
    return found


def _best_joint(compiled: CompiledDesign, ps, draws, at_nominal, cancel):
    """The joint solves from each design of ``ps``.

    The best converged :class:`Joint` (or ``None``), how many converged, and the smallest
    violation any ended with.

    Each task starts at its nominal optimum (the joint solve moves it with the design); a task
    the nominal design could not solve is solved alone at ``p0`` from its draw first.
    """
    best, converged, closest = None, 0, np.inf
    for k, p0 in enumerate(ps):
        check_cancel(cancel, "the design optimisation")
        report("design", f"joint solve {k + 1} of {len(ps)}", k, len(ps))
        q_refs = []
        for i, q in enumerate(draws):
            if at_nominal[i] is not None:
                q_refs.append(at_nominal[i][1])
                continue
            solved = _solve_task(compiled, i, p0, q[k])
            q_refs.append(q[k] if solved is None else solved[1])
        joint = _solve_joint(compiled, p0, q_refs)
        closest = min(closest, joint.violation)
        if joint.converged:
            converged += 1
            if best is None or joint.value > best.value:
                best = joint
    return best, converged, closest


@accepts(cancel=cancel_flag)
def optimize_design(
    design: Design,
    tasks: Sequence[Problem],
    objective: str = "worst",
    starts: int = 8,
    seed: int = 0,
    verify_starts: int = 4,
    cancel=None,
) -> DesignResult:
    """The design within its bounds and budgets that maximises the worst (or mean) value over tasks.

    ``tasks``: problems on ``design.robot`` maximising d, s, the volume or the capability (each
    its point, weighting, direction(s),
    position target, orientation, held contacts and joint limits); each gets its own
    configuration, all share the design. ``starts`` joint solves: the nominal design, then
    designs drawn in the box (seeded by ``seed``), each with the tasks at their nominal optima;
    ``verify_starts`` starts for each independent re-solve. ``cancel`` (a
    :class:`threading.Event`) stops the work between solves with
    :class:`~optimizer.exceptions.CancelledError`. The module's docstring says how the result is
    checked before it is called optimal.

    Args:
        design: the :class:`~optimizer.design.design.Design` (its parameters, bounds and budgets).
        tasks: the tasks, problems on ``design.robot``.
        objective: ``"worst"`` (the smallest task value) or ``"mean"``.
        starts: joint solves.
        seed: the draws' seed.
        verify_starts: starts of each independent re-solve on the rebuilt model.
        cancel: a :class:`threading.Event` that stops the work between solves, or ``None``.

    Returns:
        The :class:`~optimizer.design.result.DesignResult`: ``optimal`` only after the verification.

    Raises:
        DesignError: bad arguments (naming the field), before any work.
        CancelledError: ``cancel`` was set.
    """
    tasks = check_tasks(design, tasks)
    objective = check_objective(objective)
    starts = integer(starts, "starts", low=1, high=MAX_DESIGN_STARTS)
    verify_starts = integer(verify_starts, "verify_starts", low=1, high=MAX_DESIGN_STARTS)
    seed = integer(seed, "seed", low=0, high=MAX_SEED)
    t0 = time.perf_counter()
    compiled = compiled_design(design, tasks, objective)
    ps, draws = _draws(design, tasks, starts, seed)
    at_nominal = _nominal_optima(tasks, seed, cancel)
    nominal = None
    if all(s is not None for s in at_nominal):
        nominal = objective_of([s[0] for s in at_nominal], objective)
    best, converged, closest = _best_joint(compiled, ps, draws, at_nominal, cancel)
    fields = dict(objective=objective, names=design.names, starts=starts, converged=converged,
                  nlp=compiled.size(), nominal_value=nominal)  # fmt: skip

    def failed(message: str, p, qs, status=Status.NOT_CONVERGED) -> DesignResult:
        return DesignResult(status, message, p=p, q=qs, values=[], value=None,
                            sensitivities=None, gradient=None,
                            wall_time=time.perf_counter() - t0, **fields)  # fmt: skip

    if best is None:
        references = [t.reference for t in tasks]
        if closest > FEASIBLE:  # no start reached the tasks: a target may be out of reach
            return failed(f"no joint solve of {starts} met the tasks' constraints (smallest "
                          f"residual {closest:.3g}): a target may be out of reach of every "
                          "design", design.nominal, references, Status.INFEASIBLE)  # fmt: skip
        return failed(f"none of {starts} joint solves converged", design.nominal, references)
    p, qs = best.p, best.qs
    for attempt in range(ROUNDS):
        p = np.clip(p, design.lower, design.upper)
        polished = [_solve_task(compiled, i, p, q) for i, q in enumerate(qs)]
        if any(s is None for s in polished):
            return failed(f"tasks {[i for i, s in enumerate(polished) if s is None]} did not "
                          "converge at p*", p, qs)  # fmt: skip
        values, qs = [s[0] for s in polished], [s[1] for s in polished]
        sens = np.array([s[2] for s in polished])
        report("design", f"verifying p* on a rebuilt model: {len(tasks)} re-solves")
        checks, failures = _verify(design, tasks, p, qs, values, seed, verify_starts, cancel)
        better = [c.success and c.value > d + MATCH * max(1.0, d)
                  for c, d in zip(checks, values, strict=True)]  # fmt: skip
        if not any(better) or attempt == ROUNDS - 1:
            break
        # A re-solve found a better configuration of a task at p*: the task takes it, and where
        # that raises the objective the joint solve goes on from there (it was local in that
        # task's configuration); then polish and verify again.
        qs = [c.q if b else q for c, b, q in zip(checks, better, qs, strict=True)]
        raised = objective_of([c.value if b else d for c, b, d in zip(checks, better, values,
                                                                   strict=True)], objective)
        if raised > objective_of(values, objective) + MATCH * max(1.0, raised):
            again = _solve_joint(compiled, p, qs)
            if again.converged and again.value >= raised:
                p, qs = again.p, again.qs
    gradient = sens[int(np.argmin(values))] if objective == "worst" else sens.mean(axis=0)
    value = objective_of(values, objective)
    status = Status.OPTIMAL if not failures else Status.REJECTED
    message = (f"{converged} of {starts} joint solves converged; {objective} d {value:.6g}"
               + (f" (nominal {nominal:.6g})" if nominal is not None else "")
               + ("; verified on a rebuilt model" if not failures else "; the check failed")
               + (f" after {attempt} round(s) from the re-solves" if attempt else ""))
    return DesignResult(status, message, p=p, q=qs, values=values,
                        value=value if not failures else None, sensitivities=sens,
                        gradient=gradient, wall_time=time.perf_counter() - t0, checks=checks,
                        rejections=tuple(failures), **fields)  # fmt: skip
