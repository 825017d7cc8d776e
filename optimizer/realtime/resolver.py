"""The real-time resolver: one SQP iteration per control tick, compiled to C.

Each tick linearises the problem at the current configuration ``q`` and solves one convex QP in
the tangent space (DAQP through CasADi, generated as C together with the rigid-body quantities):

    min_δ  ½ δᵀ H δ + ∇f(q)ᵀ δ
    s.t.   J_g(q) δ = −g(q)                         (task position, orientation, held contacts)
           max(q_lo − q, −v_max Δt, −Δ) ≤ δ ≤ min(q_hi − q, v_max Δt, Δ)

and returns ``q ⊕ δ``. ``f`` is the problem's objective (``−log d``, ``−log s`` or
``−log √det A``), so the step tracks the task and ascends the metric in the task's null space.
``H`` is a damped BFGS approximation of the Lagrangian's Hessian, carried from tick to tick (its
spectrum checked, a restart when it degrades), so at
a fixed target the iterations converge (superlinearly) to a KKT point of the converged NLP: the
same local optimum the tracker finds on that branch. The task rows are elastic (an exact ℓ1
penalty on slacks): where the linearised task cannot be met within the bounds (far from the task,
a near-singular task Jacobian, a joint on its limit) the tick moves as close as the bounds allow
(``status="relaxed"``) instead of failing. Where the metric is not defined (an exact singularity)
its gradient is dropped for that tick."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ..exceptions import BridgeError, ProblemError
from ..model.bridge import cache_root
from ..model.codegen import CompiledFunction
from ..model.robot import bounded
from ..optimize.problem import Problem
from ..validate import scalar, vector

#: Largest step of a tick in any tangent coordinate (rad or m) when no velocity limit binds.
TRUST_REGION = 0.2
#: The initial Hessian approximation is ``HESSIAN_SCALE · I``.
HESSIAN_SCALE = 10.0
#: The Hessian approximation's eigenvalues are kept in [MIN_CURVATURE, MAX_CURVATURE]; an update
#: that leaves them restarts it at HESSIAN_SCALE · I.
MIN_CURVATURE, MAX_CURVATURE = 1e-4, 1e8
#: ℓ1 penalty on the task rows the linearised step cannot meet (above any multiplier of a
#: well-posed task), and the small curvature that keeps the QP strictly convex in the slacks.
PENALTY = 1e3
SLACK_CURVATURE = 0.1
#: A converge call gives up once its step is below this while the task is still relaxed.
STUCK_STEP = 1e-8


@dataclass(frozen=True)
class Tick:
    """One tick: the next configuration ``q``, the metric at the configuration the tick started
    from (``value``: d, s or the volume; ``None`` where not defined), the largest task residual
    there, and ``status``: ``"sqp"``, ``"relaxed"`` (the linearised task was out of reach) or
    ``"failed"`` (the QP failed twice; ``q`` is unchanged, ``task_error`` is ``None``)."""

    q: np.ndarray
    value: float | None
    task_error: float | None
    status: str


def damped_bfgs(H: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray | None:
    """Powell's damped BFGS update of ``H`` with step ``s`` and gradient change ``y``, or ``None``
    when the result is not safely positive definite (an eigenvalue below ``MIN_CURVATURE``, a
    trace above ``MAX_CURVATURE``, or not finite). Steps below 1e-6 carry no curvature
    information above the rounding of ``y``: ``H`` is returned as it is."""
    if s @ s <= 1e-12:
        return H
    Hs = H @ s
    sHs, sy = s @ Hs, s @ y
    theta = 1.0 if sy >= 0.2 * sHs else 0.8 * sHs / (sHs - sy)
    r = theta * y + (1.0 - theta) * Hs
    updated = H + (np.outer(r, r) / (s @ r) - np.outer(Hs, Hs) / sHs)
    trace = np.trace(updated)
    if not (np.isfinite(trace) and trace <= MAX_CURVATURE):
        return None
    try:  # positive definite with margin: a Cholesky factorisation exists
        np.linalg.cholesky(updated - MIN_CURVATURE * np.eye(len(s)))
    except np.linalg.LinAlgError:
        return None
    return updated


def _bfgs_graph(H, s, y):
    """:func:`damped_bfgs` on CasADi expressions (no eigenvalue check: a non-finite update or one
    whose trace exceeds ``MAX_CURVATURE`` restarts at ``HESSIAN_SCALE · I``)."""
    Hs = ca.mtimes(H, s)
    sHs, sy = ca.dot(s, Hs), ca.dot(s, y)
    theta = ca.if_else(sy >= 0.2 * sHs, 1.0, 0.8 * sHs / (sHs - sy), True)
    r = theta * y + (1 - theta) * Hs
    updated = H + ca.mtimes(r, r.T) / ca.dot(s, r) - ca.mtimes(Hs, Hs.T) / sHs
    trace = ca.trace(updated)
    sane = ca.logic_and(trace <= MAX_CURVATURE, ca.fabs(trace) < 1e300)
    sane = ca.logic_and(sane, ca.logic_and(sHs > 0, ca.dot(s, r) > 0))
    restart = HESSIAN_SCALE * ca.DM.eye(H.shape[0])
    kept = ca.if_else(sane, updated, restart, True)
    return ca.if_else(ca.dot(s, s) > 1e-12, kept, H, True)


class Resolver:
    """Real-time redundancy resolution of ``problem``: build once, then call :meth:`step` every
    control tick.

    Args:
        problem: a single-direction ``length``, a ``projection`` or a ``volume`` objective, with
            any of ``reach``, ``orient``, ``hold_contacts`` and joint limits.
        velocity_limits: nv limits (rad/s or m/s) on the tangent velocity, used with ``dt``.
        dt: the control period (s); with ``velocity_limits`` it bounds each step.
        trust_region: the largest step of a tick in any coordinate.

    The first call compiles the tick to C (cached on disk per model and problem structure)."""

    def __init__(
        self,
        problem: Problem,
        *,
        velocity_limits=None,
        dt: float | None = None,
        trust_region: float = TRUST_REGION,
    ) -> None:
        from ..optimize.multistart import _nlp_of

        nlp = _nlp_of(problem)
        if nlp.symbols["f"] is None:
            raise ProblemError("resolver: give a single-direction objective (no max-min)")
        robot = problem.robot
        self.problem, self.nlp = problem, nlp
        nv, n_eq = robot.nv, nlp.n_eq
        self.trust_region = scalar(trust_region, "trust_region", low=1e-6, high=10.0)
        self.velocity_limits = (
            None
            if velocity_limits is None
            else vector(velocity_limits, "velocity_limits", nv, magnitude=None)
        )
        if self.velocity_limits is not None and np.any(self.velocity_limits <= 0):
            raise ProblemError("velocity_limits: give positive limits")
        self.dt = None if dt is None else scalar(dt, "dt", low=1e-6, high=10.0)
        self._lower, self._upper, self._select = self._limits()
        self._tick_symbolic = self._tick_function()
        self._tick = CompiledFunction(
            self._tick_symbolic, cache_root() / robot.symbolic.key, "resolver"
        )
        self._converge = None
        self._converged_H = None
        self.iterations = 0
        self.directions = nlp.directions[:, 0]
        self.reset(problem.reference)
        self._n_eq = n_eq

    def _limits(self):
        """Joint limits on the tangent coordinates of the Euclidean joints (±inf elsewhere) and
        the selection of those coordinates from ``q``."""
        p, model = self.problem, self.problem.robot.model
        nv, nq = model.nv, model.nq
        lower, upper = np.full(nv, -np.inf), np.full(nv, np.inf)
        select = np.zeros((nv, nq))
        for joint in model.joints[1:]:
            if joint.nq != joint.nv:
                continue
            for i in range(joint.nq):
                iq, iv = joint.idx_q + i, joint.idx_v + i
                select[iv, iq] = 1.0
                lower[iv] = p.lower[iq] if bounded(p.lower[iq]) else -np.inf
                upper[iv] = p.upper[iq] if bounded(p.upper[iq]) else np.inf
        return lower, upper, select

    def _tick_function(self) -> ca.Function:
        """The whole tick as one CasADi Function (compiled to C)."""
        sym, robot, nlp = self.nlp.symbols, self.problem.robot, self.nlp
        x, q_ref, U, target = sym["x"], sym["q_ref"], sym["U"], sym["target"]
        f, g = sym["f"], sym["equalities"]
        local = ca.Function(
            "local",
            [q_ref, U, target, x],
            [f, ca.gradient(f, x), g, ca.jacobian(g, x)],
        )
        nv, nq, n_eq = robot.nv, robot.nq, nlp.n_eq
        q = ca.MX.sym("q", nq)
        u = ca.MX.sym("u", U.shape[0])
        goal = ca.MX.sym("target", target.shape[0])
        H = ca.MX.sym("H", nv, nv)
        lam_prev = ca.MX.sym("lam_prev", n_eq)
        step = ca.MX.sym("step", nv)  # per-coordinate step bound (velocity × dt, trust region)
        value, grad, residual, Jg = local(q, u, goal, ca.DM.zeros(nv))
        # At a singularity the metric (or its gradient) is NaN or infinite: drop the gradient.
        finite = ca.if_else(ca.fabs(grad) < 1e300, 0, 1)  # comparisons are false for NaN and inf
        broken = ca.sum1(finite) + ca.if_else(ca.fabs(value) < 1e300, 0, 1)
        grad = ca.if_else(broken == 0, grad, ca.DM.zeros(nv), True)
        qv = ca.mtimes(ca.DM(self._select), q)
        lb = ca.fmax(ca.DM(np.maximum(self._lower, -1e20)) - qv, -step)
        ub = ca.fmax(ca.fmin(ca.DM(np.minimum(self._upper, 1e20)) - qv, step), lb)
        # Elastic task rows: Jg δ + σ⁺ − σ⁻ = −g with an exact ℓ1 penalty on σ, so the QP is
        # always feasible and σ = 0 whenever the linearised task can be met within the bounds.
        eye = ca.DM.eye(n_eq)
        Hz = ca.diagcat(H + MIN_CURVATURE * ca.DM.eye(nv), SLACK_CURVATURE * ca.DM.eye(2 * n_eq))
        gz = ca.vertcat(grad, PENALTY * ca.DM.ones(2 * n_eq))
        Az = ca.horzcat(Jg, eye, -eye)
        zero, inf = ca.DM.zeros(2 * n_eq), ca.DM.inf(2 * n_eq)
        sparsity = {"h": ca.Sparsity.dense(nv + 2 * n_eq, nv + 2 * n_eq), "a": Az.sparsity()}
        tolerances = {"primal_tol": 1e-12, "dual_tol": 1e-12, "zero_tol": 1e-14}
        qp = ca.conic("tick_qp", "daqp", sparsity, {"error_on_fail": False, "daqp": tolerances})
        sol = qp(
            h=Hz,
            g=gz,
            a=Az,
            lba=-residual,
            uba=-residual,
            lbx=ca.vertcat(lb, zero),
            ubx=ca.vertcat(ub, inf),
        )
        delta, lam = sol["x"][:nv], sol["lam_a"]
        slack = ca.mmax(sol["x"][nv:]) if n_eq else ca.MX(0)
        task = ca.mmax(ca.fabs(residual)) if n_eq else ca.MX(0)
        return ca.Function(
            "resolver_tick",
            [q, u, goal, H, lam_prev, step],
            [
                robot.symbolic.integrate(q, delta),
                delta,
                lam,
                grad + ca.mtimes(Jg.T, lam_prev),
                grad + ca.mtimes(Jg.T, lam),
                value,
                task,
                slack,
            ],
            ["q", "u", "target", "H", "lam_prev", "step"],
            ["q_next", "delta", "lam", "gradL_prev_lam", "gradL", "f", "task", "slack"],
        )

    def _converge_function(self, iterations: int) -> ca.Function:
        """``iterations`` SQP iterations at a fixed target in one Function (one C call): the tick
        with the damped BFGS update in the graph (an update that is not finite, or whose trace
        exceeds ``MAX_CURVATURE``, restarts at ``HESSIAN_SCALE · I``)."""
        robot, nlp = self.problem.robot, self.nlp
        nv, nq, n_eq = robot.nv, robot.nq, nlp.n_eq
        # One iteration as its own Function: the generated C calls it, it is not inlined.
        xs = ca.MX.sym("q", nq)
        Hs = ca.MX.sym("H", nv, nv)
        lams, ss, Bs = ca.MX.sym("lam", n_eq), ca.MX.sym("s", nv), ca.MX.sym("B", nv)
        u = ca.MX.sym("u", len(self.directions))
        goal = ca.MX.sym("target", len(self.problem.target_axes))
        step = ca.MX.sym("step", nv)
        first = ca.MX.sym("first")  # 1 at the first iteration: no curvature pair yet
        x_next, delta, lam_new, A, B_new, value, task, slack = self._tick_symbolic(
            xs, u, goal, Hs, lams, step
        )
        H_next = ca.if_else(first > 0, Hs, _bfgs_graph(Hs, ss, A - Bs), True)
        carried = [ca.MX.sym(n) for n in ("f", "task", "slack")]
        state = [xs, Hs, lams, ss, Bs, *carried]
        params = [u, goal, step, first]
        iteration = ca.Function(
            "resolver_iteration",
            state + params,
            [x_next, H_next, lam_new, delta, B_new, value, task, slack],
        )
        stay = ca.Function("resolver_stay", state + params, state)
        # Converged iterations are skipped (a conditional in the generated C): an early exit.
        step_or_stay = ca.Function.conditional("resolver_step_or_stay", [stay], iteration)
        q = ca.MX.sym("q0", nq)
        H0 = ca.MX.sym("H0", nv, nv)
        current = [
            q,
            H0,
            ca.MX(ca.DM.zeros(n_eq)),
            ca.MX(ca.DM.zeros(nv)),
            ca.MX(ca.DM.zeros(nv)),
            ca.MX(np.inf),
            ca.MX(np.inf),
            ca.MX(np.inf),
        ]
        done, count = ca.MX(0), ca.MX(0)
        for k in range(iterations):
            more = ca.if_else(done > 0, 0, 1, True)
            count = count + more
            current = step_or_stay(more, *current, u, goal, step, 1.0 if k == 0 else 0.0)
            moved = ca.mmax(ca.fabs(current[3]))
            converged = ca.logic_and(
                ca.logic_and(moved <= 1e-10, current[6] <= 1e-10), current[7] <= 1e-9
            )
            # Stuck: a standstill with the task still relaxed (a point where the ℓ1 penalty is
            # stationary, the task out of reach from here): no later iteration changes that.
            stuck = ca.logic_and(moved <= STUCK_STEP, current[7] > 1e-9)
            done = ca.logic_or(converged, stuck)
        x, value, task, slack = current[0], current[5], current[6], current[7]
        moved = ca.mmax(ca.fabs(current[3]))
        return ca.Function(
            "resolver_converge",
            [q, u, goal, step, H0],
            [x, value, task, slack, moved, count, current[1]],
            ["q0", "u", "target", "step", "H0"],
            ["q", "f", "task", "slack", "step_size", "iterations", "H"],
        )

    def converge(
        self,
        q0,
        target=None,
        direction=None,
        iterations: int = 200,
        warm: bool = False,
        rounds: int = 1,
    ):
        """SQP at a fixed target from ``q0`` to convergence, at most ``iterations`` in one
        compiled call: ``(q, metric)`` once the last step and the task residual are below 1e-10
        (the metric at the configuration before that last, negligible step), or ``None`` (not
        converged in ``iterations``, or stuck where the task is out of reach: the call stops
        early then). The iterations taken are in :attr:`iterations`. ``warm=True`` starts from
        the curvature the last converged call ended with (for a path of nearby targets).
        ``rounds > 1`` goes on from where an unconverged call stopped (its configuration and
        curvature), up to ``rounds`` calls: large robots need more iterations."""
        p = self.problem
        self._compiled_converge(iterations)
        goal = (p.target if p.target is not None else np.zeros(0)) if target is None else target
        u = self.directions if direction is None else direction
        q = np.asarray(q0, dtype=float)
        nv = len(self._step)
        H = self._converged_H if warm and self._converged_H is not None else None
        H = HESSIAN_SCALE * np.eye(nv) if H is None else H
        self.iterations = 0
        for _ in range(rounds):
            try:
                out = self._converge(q, u, goal, self._step, H)
            except BridgeError:
                return None
            q, value, task, slack, moved, count, H = (x.copy() for x in out)
            q = q.ravel()
            self.iterations += int(count.item())
            converged = max(task.item(), moved.item()) <= 1e-10 and slack.item() <= 1e-9
            finite = np.all(np.isfinite(q)) and np.isfinite(value.item())
            stuck = moved.item() <= STUCK_STEP and slack.item() > 1e-9
            if converged or stuck or not finite:
                break
        if not (converged and finite):
            return None
        qv = self._select @ q  # onto the limits (met to the QP's ~1e-12)
        q = q + self._select.T @ (np.clip(qv, self._lower, self._upper) - qv)
        self._converged_H = H
        return q, float(np.exp(-value.item()))

    def _compiled_converge(self, iterations: int = 200) -> CompiledFunction:
        if self._converge is None:
            self._converge = CompiledFunction(
                self._converge_function(iterations),
                cache_root() / self.problem.robot.symbolic.key,
                "resolver_converge",
            )
        return self._converge

    def clone(self, index: int) -> Resolver:
        """A copy for another thread's :meth:`converge` calls (its own loaded library and
        buffers; the curvature of warm calls is not shared)."""
        twin = copy.copy(self)
        twin._converge = self._compiled_converge().clone(index)
        twin._converged_H = None
        return twin

    def reset(self, q=None) -> None:
        """Forget the Hessian approximation; start the next tick from ``q`` (default the last)."""
        nv = self.problem.robot.nv
        if q is not None:
            self.q = self.problem.robot.check_configuration(q)[0]
        self._H = HESSIAN_SCALE * np.eye(nv)
        self._s = np.zeros(nv)
        self._grad = None
        self._lam = np.zeros(self.nlp.n_eq)
        step = np.full(nv, self.trust_region)
        if self.velocity_limits is not None and self.dt is not None:
            step = np.minimum(step, self.velocity_limits * self.dt)
        self._step = step

    def step(self, target=None, q=None, direction=None) -> Tick:
        """One tick toward ``target`` (default the problem's), from ``q`` (default the last
        tick's result), maximising the metric along ``direction`` (default the problem's)."""
        p = self.problem
        if q is not None:
            self.q = p.robot.check_configuration(q)[0]
        goal = (
            (p.target if p.target is not None else np.zeros(0))
            if target is None
            else vector(target, "target", len(p.target_axes))
        )
        u = (
            self.directions
            if direction is None
            else vector(direction, "direction", len(self.directions))
        )
        try:
            out = self._tick(self.q, u, goal, self._H, self._lam, self._step)
        except BridgeError:  # the QP failed (an ill-conditioned state): forget the curvature
            self.reset()
            try:
                out = self._tick(self.q, u, goal, self._H, self._lam, self._step)
            except BridgeError:  # hold still rather than move anywhere unchecked
                return Tick(q=self.q.copy(), value=None, task_error=None, status="failed")
        q_next, delta, lam, grad_old, grad_new, value, task, slack = (x.copy() for x in out)
        delta, q_next = delta.ravel(), q_next.ravel()
        # The QP meets its bounds to its tolerance (~1e-12); limits are limits: clip onto them.
        qv = self._select @ self.q
        lb = np.maximum(self._lower - qv, -self._step)
        ub = np.maximum(np.minimum(self._upper - qv, self._step), lb)
        clipped = np.clip(delta, lb, ub)
        if np.any(clipped != delta):
            delta = clipped
            q_next = pin.integrate(p.robot.model, self.q, delta)
        # BFGS on the step that led here: y = ∇L(q, λ_prev) − ∇L(q_prev, λ_prev).
        if self._grad is not None:
            updated = damped_bfgs(self._H, self._s, grad_old.ravel() - self._grad)
            self._H = HESSIAN_SCALE * np.eye(len(delta)) if updated is None else updated
        self.q, self._s, self._lam, self._grad = q_next, delta, lam.ravel(), grad_new.ravel()
        metric = float(np.exp(-value.item())) if np.isfinite(value.item()) else None
        status = "sqp" if slack.item() <= 1e-9 * max(1.0, task.item()) else "relaxed"
        return Tick(q=self.q.copy(), value=metric, task_error=task.item(), status=status)
