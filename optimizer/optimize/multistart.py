"""``optimize_configuration``: the multi-start. Samples screened onto the task
(:mod:`optimizer.screening`), the compiled SQP (:meth:`~optimizer.resolver.Resolver.converge`)
from the best distinct ones, shared among the cores, IPOPT on the problem's NLP
(:mod:`optimizer.nlp`) as the fallback; the best optimum checked independently
(:mod:`optimizer.verification`) before it is called optimal."""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..exceptions import DimensionError, ProblemError
from ..model.robot import bounded
from ..validate import MAX_SCREEN, MAX_SEED, MAX_STARTS, integer, real_array, vector
from .nlp import ConfigurationNLP
from .objective import check_objective, configuration_metrics, objective_value
from .problem import Problem
from .result import LocalOptimum, Result, _plain_status, _warning
from .screening import apart, screened_starts
from .verification import residuals, verify


def _sampling_box(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Where starts are drawn, per coordinate: the joint limits, a side left unbounded replaced
    by the other side ∓ 2π (or the reference ± π when both are unbounded)."""
    lo, hi, ref = problem.lower, problem.upper, problem.reference
    low = np.where(bounded(lo), lo, np.where(bounded(hi), hi - 2 * np.pi, ref - np.pi))
    high = np.where(bounded(hi), hi, np.where(bounded(lo), lo + 2 * np.pi, ref + np.pi))
    return low, high


def _starts(problem: Problem, count: int, rng: np.random.Generator) -> Iterator[np.ndarray]:
    """The reference first, then ``count − 1`` configurations drawn (lazily) within the problem's
    joint limits (for a floating base: the reference's base with the joints drawn near the
    stance, so the contacts stay reachable)."""
    robot, model = problem.robot, problem.robot.model
    low, high = _sampling_box(problem)
    yield problem.reference.copy()
    if not robot.has_floating_base and model.nq == model.nv:  # the same draws, in one call
        yield from rng.uniform(low, high, size=(count - 1, model.nq))
        return
    for _ in range(count - 1):
        q = problem.reference.copy()
        for joint in model.joints[1:]:
            iq = slice(joint.idx_q, joint.idx_q + joint.nq)
            if robot.has_floating_base and joint.id == 1:
                continue
            if joint.nq == joint.nv:
                if robot.has_floating_base:  # stay near the stance: contacts must be reachable
                    draw = q[iq] + rng.normal(scale=0.3, size=joint.nq)
                    q[iq] = np.clip(draw, problem.lower[iq], problem.upper[iq])
                else:
                    q[iq] = rng.uniform(low[iq], high[iq])
            elif joint.nq == 2:  # unbounded revolute (cos, sin)
                angle = rng.uniform(-np.pi, np.pi)
                q[iq] = [np.cos(angle), np.sin(angle)]
        yield q


class _Runner:
    """Runs the NLP from one start: projection onto the equalities, then the optimisation."""

    def __init__(self, nlp: ConfigurationNLP) -> None:
        self.nlp = nlp
        self.problem = nlp.problem

    def project(self, q_start: np.ndarray, target: np.ndarray):
        """``(q, feasible, violation)``: the start moved onto the task constraints."""
        nlp = self.nlp
        if nlp.projector is None:
            return q_start, True, 0.0
        lbx, ubx = nlp.bounds(q_start)
        lbg, ubg = nlp.constraint_bounds()
        sol = nlp.projector(
            x0=np.zeros(nlp.nv),
            p=np.concatenate([q_start, target, np.zeros(nlp.nv)]),
            lbx=lbx[: nlp.nv],
            ubx=ubx[: nlp.nv],
            lbg=lbg[: nlp.n_eq + nlp.n_branch],
            ubg=ubg[: nlp.n_eq + nlp.n_branch],
        )
        x = sol["x"].full().ravel()
        violation = nlp.violation(sol["g"].full().ravel())
        q = nlp.configuration(q_start, x).full().ravel()
        return q, violation <= 1e-8, violation

    def solve(self, q_ref, directions, target, warm: Result | None = None):
        """``(q, stats, violation, dual, metric)``: ``metric`` is the solver's own final value
        of the metric, ``exp(−f)``, which the independent check compares with the numeric one."""
        nlp = self.nlp
        params = nlp.parameters(q_ref, directions, target)
        lbx, ubx = nlp.bounds(q_ref)
        lbg, ubg = nlp.constraint_bounds()
        x0 = np.zeros(nlp.nv + nlp.n_t)
        args = {"x0": x0, "p": params, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        solver = nlp.solver
        if warm is not None and warm._dual is not None:
            args["lam_x0"], args["lam_g0"], epigraph = warm._dual
            if nlp.n_t:
                x0[-1] = epigraph
            solver = nlp.warm_solver
        elif nlp.n_t:  # the epigraph variable t = max ½ log(uᵀA⁻¹u) = −log(min d) at the start
            x0[-1] = -np.log(max(objective_value(self.problem, q_ref, directions), 1e-300))
        sol = solver(**args)
        stats = solver.stats()
        x = sol["x"].full().ravel()
        q = nlp.configuration(q_ref, x[: nlp.nv]).full().ravel()
        g = sol["g"].full().ravel()
        violation = nlp.violation(g)
        dual = (sol["lam_x"].full().ravel(), sol["lam_g"].full().ravel(), x[-1] if nlp.n_t else 0.0)
        with np.errstate(over="ignore"):
            metric = float(np.exp(-float(sol["f"])))
        return q, stats, violation, dual, metric


def _distinct(problem: Problem, candidates: list[LocalOptimum], tol: float = 1e-4):
    model = problem.robot.model
    kept: list[LocalOptimum] = []
    for c in sorted(candidates, key=lambda c: -c.value):
        if apart(model, c.q, [k.q for k in kept], tol):
            kept.append(c)
    return kept


def _nlp_of(problem: Problem) -> ConfigurationNLP:
    """The problem's NLP, built on first use and kept until the problem changes."""
    if not isinstance(problem, Problem):
        raise ProblemError(f"problem: give a Problem, got {type(problem).__name__}")
    if problem.nlp is None:
        problem.nlp = ConfigurationNLP(problem)
    return problem.nlp


def _target(problem: Problem, target) -> np.ndarray:
    if target is None:
        return problem.target if problem.target is not None else np.zeros(0)
    if problem.target is None:
        raise ProblemError("target: the problem holds no position; add one with reach(...)")
    return vector(target, "target", len(problem.target_axes))


def _directions(problem: Problem, nlp: ConfigurationNLP, directions) -> np.ndarray:
    if directions is None:
        return nlp.directions
    if not problem.objective.directions:
        raise ProblemError("directions: a volume objective takes no direction")
    m, n = nlp.directions.shape
    U = real_array(directions, "directions", [(m, n), (m,)] if n == 1 else [(m, n)])
    U = U.reshape(m, n, order="F")
    norms = np.linalg.norm(U, axis=0)
    if np.any(norms == 0):
        raise DimensionError("directions: give directions with a non-zero entry")
    return U / norms


def _checked(problem, q, stats, violation, metric, target, U, metrics=True) -> dict:
    """The fields of a :class:`Result` for the solver's answer ``q``: status, value and
    metrics when IPOPT converged and the independent check passed, else the failure."""
    converged = bool(stats.get("success", False)) and violation <= 1e-8
    value = objective_value(problem, q, U) if converged else None
    report = (
        configuration_metrics(problem, q, U[:, 0] if problem.objective.directions else None)
        if converged and metrics
        else {}
    )
    check = verify(problem, q, value, report, target, recomputed=metric if converged else None)
    if not converged:
        status = _plain_status(stats)
        status = "infeasible" if status.startswith("optimal") else status
    elif check.passed:
        status = _plain_status(stats)
    else:
        status = "rejected: " + "; ".join(check.failures)
    ok = status.startswith("optimal")
    return {
        "status": status,
        "value": value if ok else None,
        "metrics": report if ok else {},
        "constraint_violation": check.violation,
        "residuals": check.residuals,
    }


def resolver_of(problem: Problem):
    """The problem's compiled SQP (:class:`~optimizer.resolver.Resolver`), built on first use and
    kept with its NLP."""
    from ..realtime.resolver import Resolver

    nlp = _nlp_of(problem)
    if getattr(nlp, "resolver", None) is None:
        nlp.resolver = Resolver(problem)
    return nlp.resolver


def _check_objective_once(problem: Problem, nlp: ConfigurationNLP, U: np.ndarray) -> None:
    """:func:`check_objective`, remembered per direction set with the NLP."""
    checked = nlp.__dict__.setdefault("checked_directions", set())
    key = U.tobytes()
    if key not in checked:
        check_objective(problem, U, lambda: _starts(problem, 8, np.random.default_rng(0)))
        checked.add(key)


#: Threads for the multi-start's local solves (the compiled calls release the GIL), used from
#: :data:`PARALLEL_FROM` starts on.
THREADS = min(os.cpu_count() or 1, 8)
PARALLEL_FROM = 8
#: A start gets one more compiled call of SQP iterations per this many dofs (Talos, 38 dofs,
#: needs about 1000 iterations where Panda needs 20).
DOFS_PER_ROUND = 6


@functools.cache
def _pool() -> ThreadPoolExecutor:
    return ThreadPoolExecutor(THREADS - 1, thread_name_prefix="dynmanip-start")


def _converge_all(resolver, chosen: list[np.ndarray], target: np.ndarray, u: np.ndarray):
    """``(found, iterations)`` of :meth:`Resolver.converge` from each start, in order; the starts
    are shared out among :data:`THREADS` threads, each with its own copy of the compiled SQP."""
    goal = target if target.size else None
    rounds = 1 + resolver.problem.robot.nv // DOFS_PER_ROUND
    out: list = [None] * len(chosen)

    def run(solver, indices) -> None:
        for i in indices:
            found = solver.converge(chosen[i], goal, u, rounds=rounds)
            out[i] = (found, solver.iterations)

    if THREADS < 2 or len(chosen) < PARALLEL_FROM:
        run(resolver, range(len(chosen)))
        return out
    twins = resolver.nlp.__dict__.setdefault("resolver_twins", [])
    while len(twins) < THREADS - 1:
        twins.append(resolver.clone(len(twins) + 1))
    shares = [range(k, len(chosen), THREADS) for k in range(THREADS)]
    helpers = zip(twins[: THREADS - 1], shares[1:], strict=True)
    pending = [_pool().submit(run, s, share) for s, share in helpers]
    run(resolver, shares[0])
    for job in pending:
        job.result()
    return out


def _sqp_candidates(problem, starts, rng, target, U, screen):
    """Local optima by the compiled SQP from each start: ``(candidates, warnings, iterations,
    solves)``. With ``screen > 1`` the starts are the best of ``screen × starts`` samples
    (:func:`~optimizer.screening.screened_starts`)."""
    resolver = resolver_of(problem)
    candidates, warnings, iterations = [], [], 0
    if screen > 1:
        drawn = _starts(problem, screen * starts, rng)
        chosen = screened_starts(problem, resolver.nlp, drawn, starts, U[:, 0], target)
    else:
        chosen = list(_starts(problem, starts, rng))
    for i, (found, taken) in enumerate(_converge_all(resolver, chosen, target, U[:, 0])):
        iterations += taken
        if found is None:
            warnings.append(_warning(i, "SQP did not converge"))
        elif resolver.nlp.n_branch and max(residuals(problem, found[0], target).values()) > 1e-7:
            warnings.append(_warning(i, "SQP converged on a half-turn orientation branch"))
        else:
            candidates.append(LocalOptimum(*found))
    return candidates, warnings, iterations, len(chosen)


def optimize_configuration(
    problem: Problem,
    starts: int = 32,
    seed: int = 0,
    target=None,
    directions=None,
    method: str = "auto",
    metrics: bool = True,
    screen: int = 4,
) -> Result:
    """Solve ``problem`` from ``starts`` deterministic starts (the reference and ``starts − 1``
    draws seeded by ``seed``; at most :data:`~optimizer.validate.MAX_STARTS`), each first
    projected onto the task constraints, and return the best optimum with the list of distinct
    local optima. The best is checked independently (:func:`~optimizer.verification.verify`) before
    it is called optimal.

    ``target`` and ``directions`` override the problem's (as in :func:`track`). A target that no
    start can reach gives ``status == "infeasible"`` with the smallest residual in the message.
    A singular objective raises :class:`~optimizer.exceptions.ProblemError`.

    ``method``: ``"sqp"`` solves each start with the compiled SQP of the real-time resolver
    (one C call per start, about 0.2 ms on the planar RRR, 2 ms on Panda) and falls back to IPOPT
    when no start converges; ``"ipopt"`` uses IPOPT for every start (with a feasibility projection
    first); ``"auto"`` (default) is SQP for single-direction objectives. ``metrics=False`` leaves
    the report's extra metrics out (``Result.metrics`` is then empty).

    ``screen`` (SQP only): draw ``screen × starts`` samples, project each onto the task and rank
    them by the metric (:mod:`optimizer.screening`); the SQP starts from the reference and the
    best distinct ones (up to ``starts`` in all). ``screen=1`` starts from the raw draws."""
    starts = integer(starts, "starts", low=1, high=MAX_STARTS)
    seed = integer(seed, "seed", low=0, high=MAX_SEED)
    screen = integer(screen, "screen", low=1, high=MAX_SCREEN)
    if method not in ("auto", "sqp", "ipopt"):
        raise ProblemError(f"method: give 'auto', 'sqp' or 'ipopt', got {method!r}")
    nlp = _nlp_of(problem)
    target = _target(problem, target)
    U = _directions(problem, nlp, directions)
    _check_objective_once(problem, nlp, U)
    t0 = time.perf_counter()
    if method == "sqp" or (method == "auto" and nlp.symbols["f"] is not None):
        candidates, warnings, iterations, solves = _sqp_candidates(
            problem, starts, np.random.default_rng(seed), target, U, screen
        )
        if candidates:
            result = _sqp_result(problem, candidates, warnings, solves, target, U, metrics, t0)
            if screen > 1:
                result.message += f"; the starts: the best distinct of {screen * starts} samples"
            result.iterations = iterations
            return result
    runner = _Runner(nlp)
    rng = np.random.default_rng(seed)
    candidates, iterations, warnings = [], 0, []
    best, closest = None, (np.inf, problem.reference.copy())
    for i, q_start in enumerate(_starts(problem, starts, rng)):
        q_proj, feasible, violation = runner.project(q_start, target)
        if not feasible:
            warnings.append(_warning(i, "no feasible projection", violation))
            closest = min(closest, (violation, q_proj), key=lambda c: c[0])
            continue
        q, stats, violation, dual, metric = runner.solve(q_proj, U, target)
        iterations += int(stats.get("iter_count", 0))
        if not stats.get("success", False) or violation > 1e-8:
            warnings.append(_warning(i, _plain_status(stats), violation))
            closest = min(closest, (violation, q), key=lambda c: c[0])
            continue
        value = objective_value(problem, q, U)
        candidates.append(LocalOptimum(q, value))
        if best is None or value > best[0]:
            best = (value, q, stats, violation, dual, metric)
    if best is None:
        q = closest[1]
        residual = verify(problem, q, None, target=target).violation
        what = "met the constraints" if nlp.n_eq else "converged"
        return Result(
            status="infeasible" if nlp.n_eq else "failed: no start converged",
            message=(
                f"no start {what} (smallest residual {residual:.3g}): the target may be outside "
                "the workspace or the limits too tight"
            ),
            q=q,
            value=None,
            metrics={},
            iterations=iterations,
            wall_time=time.perf_counter() - t0,
            starts=starts,
            constraint_violation=residual,
            residuals=residuals(problem, q, target),
            warnings=warnings,
        )
    value, q, stats, violation, dual, metric = best
    optima = _distinct(problem, candidates)
    fields = _checked(problem, q, stats, violation, metric, target, U, metrics)
    return Result(
        message=f"{len(candidates)} of {starts} starts converged; "
        f"{len(optima)} distinct local optima",
        q=q,
        iterations=iterations,
        wall_time=time.perf_counter() - t0,
        optima=optima,
        starts=starts,
        converged=len(candidates),
        warnings=warnings,
        _dual=dual,
        **fields,
    )


def _sqp_result(problem, candidates, warnings, starts, target, U, metrics, t0) -> Result:
    """The best SQP optimum, checked independently: constraints by numeric pinocchio, and the
    SQP's value against the numeric core's (which is the value reported)."""
    optima = _distinct(problem, candidates)
    best = optima[0]
    u = U[:, 0] if problem.objective.directions else None
    report = configuration_metrics(problem, best.q, u) if metrics else {}
    numeric = objective_value(problem, best.q, U)
    check = verify(problem, best.q, best.value, report, target, recomputed=numeric)
    ok = check.passed
    return Result(
        status="optimal" if ok else "rejected: " + "; ".join(check.failures),
        message=f"{len(candidates)} of {starts} starts converged (SQP); "
        f"{len(optima)} distinct local optima",
        q=best.q,
        value=numeric if ok else None,
        metrics=report if ok else {},
        iterations=0,
        wall_time=time.perf_counter() - t0,
        optima=optima,
        starts=starts,
        converged=len(candidates),
        constraint_violation=check.violation,
        residuals=check.residuals,
        warnings=warnings,
    )
