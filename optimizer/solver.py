"""``optimize_configuration``: the problem as a smooth NLP on CasADi expressions of the bridge's
symbolic A(q), solved by IPOPT with exact first and second derivatives, from several starts.

The decision variable is a tangent vector ``x`` at a reference configuration, ``q = q_ref ⊕ x``
(pinocchio's ``integrate``): free-flyer quaternions stay normalised, nothing is clamped. Maximising
``d`` is minimising ``½ log(uᵀ A⁻¹ u)`` (eq 33), ``s`` is ``−½ log(uᵀ A u)`` (eq 35), the volume
``−½ log det A``; the worst case over several directions takes the epigraph form
``min t  s.t.  ½ log(u_iᵀ A⁻¹ u_i) ≤ t``. Logarithms make the objective scale-free."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .ellipsoid import ellipsoid as numeric_ellipsoid
from .ellipsoid import minimum_torques, state, unit_direction
from .exceptions import DynmanipError, WeightingError
from .mapping import torque_mapping
from .problem import Problem
from .quantities import evaluate
from .robot import bounded
from .weighting import AccelerationBounds, TorqueBounds, identity_weighting

#: IPOPT's words, in plain ones.
STATUS = {
    "Solve_Succeeded": "optimal",
    "Solved_To_Acceptable_Level": "optimal (acceptable tolerance)",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "iteration limit reached",
    "Restoration_Failed": "infeasible (restoration failed)",
    "Search_Direction_Becomes_Too_Small": "stalled (search direction too small)",
    "Invalid_Number_Detected": "failed (a NaN or infinity appeared: singular configuration?)",
}
_IPOPT = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-10,
    "constr_viol_tol": 1e-10,
    "max_iter": 300,
    "honor_original_bounds": "yes",
    "bound_relax_factor": 0.0,
}


@dataclass(frozen=True)
class LocalOptimum:
    q: np.ndarray
    value: float


@dataclass
class Result:
    """What :func:`optimize_configuration` returns.

    ``value`` is the objective's metric at ``q`` (d, s, volume, or the smallest d); ``metrics``
    holds d1 (eq 18), d2 (Wq = M), ‖τ‖ and ‖τ‖_M⁻¹ of the minimum torques and their q̈ for the
    first direction (``None`` where a weighting is not defined, e.g. rank-deficient Jq)."""

    status: str
    message: str
    q: np.ndarray
    value: float
    metrics: dict
    iterations: int
    wall_time: float
    optima: list[LocalOptimum] = field(default_factory=list)
    starts: int = 0
    converged: int = 0
    constraint_violation: float = 0.0
    _dual: tuple | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status.startswith("optimal")


def _vee_skew(R: ca.SX) -> ca.SX:
    """The axis part of a rotation error: ``vee((R − Rᵀ)/2)``, zero at the identity and at
    half-turns; :func:`_not_half_turn` rules the latter out."""
    return ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]) / 2


def _not_half_turn(R: ca.SX) -> ca.SX:
    """``−trace R ≤ 0`` (rotation angle at most 120°): inactive at the identity, so the
    equality ``vee_skew = 0`` keeps regular constraint gradients while half-turns are excluded."""
    return -(R[0, 0] + R[1, 1] + R[2, 2])


class ConfigurationNLP:
    """The symbolic NLP of a :class:`Problem`; solvers are built once and reused across starts,
    targets and directions (those are NLP parameters)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = p = problem
        robot = p.robot
        nq, nv = robot.nq, robot.nv
        self.worst_case = p.objective.kind == "length" and len(p.objective.directions) > 1
        x = ca.SX.sym("x", nv)
        t = ca.SX.sym("t", 1 if self.worst_case else 0)
        q_ref = ca.SX.sym("q_ref", nq)
        n_dir = max(1, len(p.objective.directions))
        U = ca.SX.sym("U", p.task_dimension, n_dir)
        target = ca.SX.sym("target", len(p.target_axes))
        q = robot.symbolic.integrate(q_ref, x)
        self.configuration = ca.Function("configuration", [q_ref, x], [q])

        # Task position, orientation and held contacts: equalities ``g``, plus inequalities
        # ``branch`` that keep orientation errors off the half-turn solutions.
        g, branch = [], []
        if p.target is not None:
            position, _, _ = (
                robot.symbolic.com(q, ca.DM.zeros(nv))
                if p.point.frame == "com"
                else robot.symbolic.frame(p.point.frame)(q, ca.DM.zeros(nv))[:3]
            )
            rows = ["xyz".index(a) for a in p.target_axes]
            g.append(position[rows] - target)
        if p.orientation is not None:
            _, R, _, _ = robot.symbolic.frame(p.point.frame)(q, ca.DM.zeros(nv))
            error = ca.mtimes(ca.DM(p.orientation).T, R)
            g.append(_vee_skew(error))
            branch.append(_not_half_turn(error))
        if p.hold is not None:
            for contact in robot.contacts:
                frame = robot.symbolic.frame(contact.frame)
                pos, R, _, _ = frame(q, ca.DM.zeros(nv))
                pos0, R0, _, _ = frame(p.hold, np.zeros(nv))
                rows = [r for r in contact.rows if r < 3]
                g.append(pos[rows] - pos0[rows])
                rot_rows = [r - 3 for r in contact.rows if r >= 3]
                if rot_rows:
                    error = ca.mtimes(R0.T, R)
                    g.append(_vee_skew(error)[rot_rows])
                    branch.append(_not_half_turn(error))
        self.equalities = ca.vertcat(*g) if g else ca.SX(0, 1)
        n_eq = self.equalities.shape[0]
        task_constraints = ca.vertcat(self.equalities, *branch)

        # The objective on A(q) (v = 0: the ellipsoid's shape does not depend on the velocity).
        xq = evaluate(robot, p.point, q, ca.DM.zeros(nv))
        m = torque_mapping(xq)
        reduction = None
        if isinstance(p.weighting, AccelerationBounds):
            reduction = p.weighting.reduction_at(robot, p.point, p.reference)
        A = p.weighting.manipulability_matrix(robot, xq, m, reduction)
        inequalities = []
        kind = p.objective.kind
        if kind == "length":
            logs = [0.5 * ca.log(ca.dot(U[:, i], ca.solve(A, U[:, i]))) for i in range(n_dir)]
            if self.worst_case:
                f = t
                inequalities = [lg - t for lg in logs]
            else:
                f = logs[0]
        elif kind == "projection":
            f = -0.5 * ca.log(ca.dot(U[:, 0], ca.mtimes(A, U[:, 0])))
        else:
            f = -0.5 * ca.log(ca.det(A))
        self.n_eq = n_eq
        self.n_branch = len(branch)
        self.n_ineq = len(branch) + len(inequalities)
        variables = ca.vertcat(x, t)
        params = ca.vertcat(q_ref, ca.vec(U), target)
        constraints = ca.vertcat(task_constraints, *inequalities)
        nlp = {"x": variables, "p": params, "f": f, "g": constraints}
        self.solver = ca.nlpsol("configuration", "ipopt", nlp, {"ipopt": _IPOPT, "print_time": 0})
        warm = dict(
            _IPOPT,
            warm_start_init_point="yes",
            warm_start_bound_push=1e-9,
            warm_start_mult_bound_push=1e-9,
            mu_init=1e-7,
        )
        self.warm_solver = ca.nlpsol("tracking", "ipopt", nlp, {"ipopt": warm, "print_time": 0})
        # Feasibility projection of a start: the closest tangent vector meeting the equalities.
        x_start = ca.SX.sym("x_start", nv)
        feasibility = {
            "x": x,
            "p": ca.vertcat(q_ref, target, x_start),
            "f": 0.5 * ca.sumsqr(x - x_start),
            "g": task_constraints,
        }
        self.projector = (
            ca.nlpsol("projection", "ipopt", feasibility, {"ipopt": _IPOPT, "print_time": 0})
            if n_eq
            else None
        )
        self.nv = nv
        self.n_t = t.shape[0]
        self.directions = (
            np.array(p.objective.directions).T
            if p.objective.directions
            else np.zeros((p.task_dimension, 1))
        )

    def bounds(self, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tangent-space bounds from joint limits of the Euclidean joints (q = q_ref + x there)."""
        p, model = self.problem, self.problem.robot.model
        lbx, ubx = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for joint in model.joints[1:]:
            if joint.nq != joint.nv:
                continue
            iq, iv = (
                slice(joint.idx_q, joint.idx_q + joint.nq),
                slice(joint.idx_v, joint.idx_v + joint.nv),
            )
            lower, upper = p.lower[iq], p.upper[iq]
            finite = bounded(lower) & bounded(upper)
            lbx[iv] = np.where(finite, lower - q_ref[iq], -np.inf)
            ubx[iv] = np.where(finite, upper - q_ref[iq], np.inf)
        return (
            np.concatenate([lbx, np.full(self.n_t, -np.inf)]),
            np.concatenate([ubx, np.full(self.n_t, np.inf)]),
        )

    def parameters(self, q_ref, directions, target) -> np.ndarray:
        return np.concatenate([q_ref, np.asarray(directions).ravel(order="F"), target])

    def violation(self, g: np.ndarray) -> float:
        """Largest violation of ``g`` (equalities first, then inequalities ``≤ 0``)."""
        equalities = np.abs(g[: self.n_eq]).max(initial=0.0)
        return float(max(equalities, np.max(g[self.n_eq :], initial=0.0)))

    def constraint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_ineq, -np.inf)])
        ubg = np.zeros(self.n_eq + self.n_ineq)
        return lbg, ubg


def _plain_status(stats: dict) -> str:
    status = stats.get("return_status", "unknown")
    return STATUS.get(status, status.replace("_", " ").lower())


def _sample_starts(problem: Problem, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """The reference first, then configurations drawn within the problem's joint limits (for a
    floating base: the reference's base with the joints drawn, so contacts are reachable)."""
    robot, model = problem.robot, problem.robot.model
    starts = [problem.reference.copy()]
    for _ in range(count - 1):
        q = problem.reference.copy()
        for joint in model.joints[1:]:
            iq = slice(joint.idx_q, joint.idx_q + joint.nq)
            if robot.has_floating_base and joint.id == 1:
                continue
            if joint.nq == joint.nv:
                lower, upper = problem.lower[iq], problem.upper[iq]
                finite = bounded(lower) & bounded(upper)
                centre = q[iq]
                if robot.has_floating_base:  # stay near the stance: contacts must be reachable
                    draw = centre + rng.normal(scale=0.3, size=joint.nq)
                    q[iq] = np.clip(draw, lower, upper) if finite.all() else draw
                else:
                    q[iq] = np.where(
                        finite,
                        rng.uniform(np.where(finite, lower, 0), np.where(finite, upper, 0)),
                        centre,
                    )
            elif joint.nq == 2:  # unbounded revolute (cos, sin)
                angle = rng.uniform(-np.pi, np.pi)
                q[iq] = [np.cos(angle), np.sin(angle)]
        starts.append(q)
    return starts


class _Runner:
    """Runs the NLP from one start: projection onto the equalities, then the optimisation."""

    def __init__(self, nlp: ConfigurationNLP) -> None:
        self.nlp = nlp
        self.problem = nlp.problem

    def target(self, target=None) -> np.ndarray:
        if target is not None:
            return np.asarray(target, dtype=float)
        return self.problem.target if self.problem.target is not None else np.zeros(0)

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
        return q, stats, violation, dual


def objective_value(problem: Problem, q: np.ndarray, directions: np.ndarray | None = None) -> float:
    """The metric the problem maximises, at ``q``: d (or the smallest d), s, or the volume."""
    s = state(problem.robot, problem.point, q)
    e = numeric_ellipsoid(s, problem.weighting)
    directions = np.array(problem.objective.directions).T if directions is None else directions
    if problem.objective.kind == "length":
        return min(e.length(directions[:, i]) for i in range(directions.shape[1]))
    if problem.objective.kind == "projection":
        return e.projection(directions[:, 0])
    return e.volume


def configuration_metrics(problem: Problem, q: np.ndarray, u=None) -> dict:
    """d1, d2, ‖τ‖, ‖τ‖_M⁻¹ and q̈ of the minimum torques along ``u`` (default the first
    direction), plus the volume and projection of the problem's weighting."""
    robot = problem.robot
    s = state(robot, problem.point, q)
    e = numeric_ellipsoid(s, problem.weighting)
    out: dict = {"volume": e.volume, "position": s.quantities.position.full().ravel().tolist()}
    if u is None:
        if not problem.objective.directions:
            return out
        u = problem.objective.directions[0]
    out["projection"] = e.projection(u)
    out["d1"] = numeric_ellipsoid(s, TorqueBounds()).length(u)
    out["d2"] = numeric_ellipsoid(s, AccelerationBounds()).length(u)
    plain = minimum_torques(s, u, identity_weighting(robot))
    out["tau_norm"] = plain.norm
    out["qdd"] = plain.joint_accelerations.tolist()
    try:
        out["tau_norm_Minv"] = minimum_torques(s, u, AccelerationBounds()).norm
    except WeightingError:
        out["tau_norm_Minv"] = None  # Jqᵀ M Jq is singular: rank-deficient Jq (contacts)
    return out


def _distinct(problem: Problem, candidates: list[LocalOptimum], tol: float = 1e-4):
    difference = problem.robot.symbolic.difference
    kept: list[LocalOptimum] = []
    for c in sorted(candidates, key=lambda c: -c.value):
        if all(np.linalg.norm(difference(k.q, c.q).full()) > tol for k in kept):
            kept.append(c)
    return kept


def _nlp_of(problem: Problem) -> ConfigurationNLP:
    """The problem's NLP, built on first use and kept until the problem changes."""
    if problem.nlp is None:
        problem.nlp = ConfigurationNLP(problem)
    return problem.nlp


def optimize_configuration(
    problem: Problem, starts: int = 16, seed: int = 0, target=None, directions=None
) -> Result:
    """Solve ``problem`` from ``starts`` deterministic starts (the reference and ``starts − 1``
    draws seeded by ``seed``), each first projected onto the task constraints, and return the
    best optimum with the list of distinct local optima.

    ``target`` and ``directions`` override the problem's (as in :func:`track`). A target that no
    start can reach gives ``status == "infeasible"`` with the smallest residual in the message."""
    if starts < 1:
        raise DynmanipError(f"starts must be at least 1, got {starts}")
    t0 = time.perf_counter()
    nlp = _nlp_of(problem)
    runner = _Runner(nlp)
    target = runner.target(target)
    U = (
        nlp.directions
        if directions is None
        else np.asarray(directions, dtype=float).reshape(nlp.directions.shape, order="F")
    )
    rng = np.random.default_rng(seed)
    candidates, iterations, best_violation, best = [], 0, np.inf, None
    for q_start in _sample_starts(problem, starts, rng):
        q_proj, feasible, violation = runner.project(q_start, target)
        if not feasible:
            best_violation = min(best_violation, violation)
            continue
        q, stats, violation, dual = runner.solve(q_proj, U, target)
        iterations += int(stats.get("iter_count", 0))
        if not stats.get("success", False) or violation > 1e-8:
            best_violation = min(best_violation, violation)
            continue
        value = objective_value(problem, q, U)
        candidates.append(LocalOptimum(q, value))
        if best is None or value > best[0]:
            best = (value, q, stats, violation, dual)
    wall = time.perf_counter() - t0
    if best is None:
        return Result(
            status="infeasible",
            message=(
                f"no start met the constraints (smallest residual {best_violation:.3g}): the "
                "target may be outside the workspace or the limits too tight"
            ),
            q=problem.reference.copy(),
            value=0.0,
            metrics={},
            iterations=iterations,
            wall_time=wall,
            starts=starts,
            converged=0,
            constraint_violation=best_violation,
        )
    value, q, stats, violation, dual = best
    optima = _distinct(problem, candidates)
    return Result(
        status=_plain_status(stats),
        message=f"{len(candidates)} of {starts} starts converged; "
        f"{len(optima)} distinct local optima",
        q=q,
        value=value,
        metrics=configuration_metrics(
            problem, q, U[:, 0] if problem.objective.directions else None
        ),
        iterations=iterations,
        wall_time=wall,
        optima=optima,
        starts=starts,
        converged=len(candidates),
        constraint_violation=violation,
        _dual=dual,
    )


def track(
    problem: Problem,
    targets=None,
    directions=None,
    warm: bool = True,
    starts: int = 16,
    seed: int = 0,
    allow_switch: bool = False,
) -> list[Result]:
    """Redundancy resolution along a path: re-solve for each task target (rows of ``targets``)
    and/or direction (rows of ``directions``), each step started from the previous optimum
    (primal and dual warm start, so IPOPT stays on the branch it is on). The first step is a
    multi-start solve. ``warm=False`` solves each step cold from the previous configuration.
    ``allow_switch=True`` also runs a multi-start at every step and jumps to another branch when
    it is better (the path may then be discontinuous)."""
    nlp = _nlp_of(problem)
    runner = _Runner(nlp)
    targets = None if targets is None else np.atleast_2d(np.asarray(targets, dtype=float))
    directions = None if directions is None else np.atleast_2d(np.asarray(directions, dtype=float))
    steps = (
        len(targets) if targets is not None else len(directions) if directions is not None else 0
    )
    if steps == 0:
        raise DynmanipError("track needs targets and/or directions")
    for name, seq in (("targets", targets), ("directions", directions)):
        if seq is not None and len(seq) != steps:
            raise DynmanipError(f"{name} has {len(seq)} rows, expected {steps}")
    if directions is not None:
        if nlp.directions.shape[1] != 1:
            raise DynmanipError("tracking directions needs a single-direction objective")
        directions = np.array([unit_direction(u, problem.task_dimension) for u in directions])
    path: list[Result] = []
    for i in range(steps):
        target = runner.target(None if targets is None else targets[i])
        U = nlp.directions if directions is None else directions[i][:, None]
        if i == 0:
            path.append(optimize_configuration(problem, starts, seed, target, U))
            continue
        t0 = time.perf_counter()
        previous = path[-1]
        q_ref, _, violation = (
            runner.project(previous.q, target) if not warm else (previous.q, True, 0.0)
        )
        q, stats, violation, dual = runner.solve(q_ref, U, target, previous if warm else None)
        ok = stats.get("success", False) and violation <= 1e-8
        value = objective_value(problem, q, U) if ok else 0.0
        if allow_switch:
            cold = optimize_configuration(problem, starts, seed, target, U)
            if cold.success and (not ok or cold.value > value * (1 + 1e-9)):
                cold.message = f"step {i}: switched to a better branch ({cold.message})"
                path.append(cold)
                continue
        path.append(
            Result(
                status=_plain_status(stats) if ok else "infeasible",
                message=f"step {i}",
                q=q,
                value=value,
                metrics=configuration_metrics(problem, q, U[:, 0]) if ok else {},
                iterations=int(stats.get("iter_count", 0)),
                wall_time=time.perf_counter() - t0,
                optima=[LocalOptimum(q, value)] if ok else [],
                starts=1,
                converged=int(ok),
                constraint_violation=violation,
                _dual=dual,
            )
        )
    return path
