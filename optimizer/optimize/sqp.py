"""The compiled SQP of the configuration NLP.

One elastic QP step, its damped BFGS, and whole local solves in one C call. The real-time resolver
(:mod:`optimizer.realtime`) takes one step per control tick; the multi-start and the tracker
(:mod:`optimizer.optimize.local`) iterate it to convergence.

Each step linearises the problem at the current configuration ``q`` and solves one convex QP in
the tangent space (DAQP through CasADi, generated as C together with the rigid-body quantities):

    min_δ  ½ δᵀ H δ + ∇f(q)ᵀ δ
    s.t.   J_g(q) δ = −g(q)                         (task position, orientation, held contacts)
           lb ≤ δ ≤ ub   (:func:`step_bounds`: |δ| ≤ Δ, and toward the joint limits at Δ)

``Δ`` is the per-coordinate step bound (a trust region, or velocity × period), and ``f`` the
objective (``−log d``, ``−log s`` or ``−log √det A``), so a step tracks the task and ascends the
metric in its null space. ``H`` is a damped BFGS approximation of the Lagrangian's Hessian. Where
the linearised task cannot be met within the bounds, the task rows become elastic (an exact ℓ1
penalty on slacks, :func:`step_qp`): the step moves as close as the bounds allow instead of
failing. Where the metric is not defined (an exact singularity) its gradient is dropped for that
step.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.limits import TangentLimits
from .nlp import ConfigurationNLP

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


def damped_bfgs(H: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray | None:
    """Powell's damped BFGS update of ``H``, or ``None`` when not safely positive definite.

    Powell's damped BFGS update of ``H`` with step ``s`` and gradient change ``y``, or ``None`` when
    the result is not safely positive definite (an eigenvalue below ``MIN_CURVATURE``, a trace above
    ``MAX_CURVATURE``, or not finite). Steps below 1e-6 carry no curvature information above the
    rounding of ``y``: ``H`` is returned as it is.
    """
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
    """:func:`damped_bfgs` on CasADi expressions.

    No eigenvalue check: a non-finite update or one whose trace exceeds ``MAX_CURVATURE`` restarts
    at ``HESSIAN_SCALE · I``. The guards are plain ``if_else`` (both sides computed, the other's NaN
    not passed on): a short-circuit one puts its branch in a Function of its own, which recomputes
    whatever the branch reads, here the whole tick.
    """
    Hs = ca.mtimes(H, s)
    sHs, sy = ca.dot(s, Hs), ca.dot(s, y)
    theta = ca.if_else(sy >= 0.2 * sHs, 1.0, 0.8 * sHs / (sHs - sy))
    r = theta * y + (1 - theta) * Hs
    updated = H + ca.mtimes(r, r.T) / ca.dot(s, r) - ca.mtimes(Hs, Hs.T) / sHs
    trace = ca.trace(updated)
    sane = ca.logic_and(trace <= MAX_CURVATURE, ca.fabs(trace) < 1e300)
    sane = ca.logic_and(sane, ca.logic_and(sHs > 0, ca.dot(s, r) > 0))
    restart = HESSIAN_SCALE * ca.DM.eye(H.shape[0])
    kept = ca.if_else(sane, updated, restart)
    return ca.if_else(ca.dot(s, s) > 1e-12, kept, H)


def step_bounds(lower, upper, step, fmin=np.minimum, fmax=np.maximum):
    """Bounds on a step ``δ`` from the joint limits and the step bound ``Δ``.

    Bounds on a step ``δ`` from the joint limits' ``lower − q``, ``upper − q`` and the step bound
    ``Δ`` (trust region, velocity × period): ``|δ| ≤ Δ`` always, and inside the limits where ``q``
    is; from a ``q`` outside its limits the step goes back toward them at ``Δ``:.

        lb = min(max(lower − q, −Δ), Δ),    ub = max(min(upper − q, Δ), lb).
    """
    lb = fmin(fmax(lower, -step), step)
    return lb, fmax(fmin(upper, step), lb)


#: DAQP's tolerances for the step's QPs.
QP_TOLERANCES = {"primal_tol": 1e-12, "dual_tol": 1e-12, "zero_tol": 1e-14}
#: The hard QP's step counts as meeting the linearised task and the bounds within this.
MET = 1e-9
#: The hard QP's name: its compiled C must return when it fails (``tolerate`` of
#: :class:`~optimizer.model.codegen.CompiledFunction`), since :func:`step_qp` checks its answer.
HARD_QP = "tick_qp"
#: The correction's QP (:func:`correction_qp`), compiled the same way; how many corrections a
#: real-time tick makes at most (each squares the task's error: Talos' soles 3e-3 → 4e-5 → 5e-8 →
#: below 1e-12 m after a 0.2 rad step), and the error below which none is made.
CORRECTION_QP = "tick_correction_qp"
CORRECTIONS = 3
CORRECTED = 1e-12
_QP_OPTIONS = {"error_on_fail": False, "daqp": QP_TOLERANCES}


def tolerated_qps(n_eq: int, correct: bool) -> tuple[str, ...]:
    """The QPs of a tick whose compiled C must return when they fail (its answers are checked)."""
    return (HARD_QP, CORRECTION_QP) if correct and n_eq else (HARD_QP,)


def _meets(J, delta, residual, lb, ub):
    """``J δ = −g`` and ``lb ≤ δ ≤ ub`` within :data:`MET` (false for NaN)."""
    miss = ca.vertcat(ca.fabs(ca.mtimes(J, delta) + residual), lb - delta, delta - ub)
    return ca.sum1(ca.if_else(miss <= MET, 0, 1)) == 0  # comparisons are false for NaN


def step_qp(nv: int, n_eq: int, jacobian: ca.Sparsity) -> ca.Function:
    """The step's QP: ``(H, ∇f, J_g, g, lb, ub) -> (δ, λ, largest slack)``.

    First with the task rows as hard equalities (``J_g δ = −g``). Where its answer does not meet
    them and the bounds within :data:`MET` (the linearised task cannot be met within the bounds,
    or ``J_g`` is rank deficient), the elastic QP instead, solved only then:

        min  ½ δᵀ H δ + ∇fᵀ δ + PENALTY · Σ (σ⁺ + σ⁻) + ½ SLACK_CURVATURE · |σ|²
        s.t. J_g δ + σ⁺ − σ⁻ = −g,   lb ≤ δ ≤ ub,   σ⁺, σ⁻ ≥ 0,

    an exact ℓ1 penalty (``PENALTY`` is above the multipliers of a well-posed task), so it moves
    as close to the task as the bounds allow. Both give the same step where the task can be met:
    the elastic one has σ = 0 there, but its 2·n_eq slacks at their bounds cost DAQP an active-set
    change each (on Talos 3-4× the hard QP's time).
    """
    H, grad = ca.MX.sym("H", nv, nv), ca.MX.sym("grad", nv)
    J, residual = ca.MX.sym("J", jacobian), ca.MX.sym("g", n_eq)
    lb, ub = ca.MX.sym("lb", nv), ca.MX.sym("ub", nv)
    hard_qp = ca.conic(HARD_QP, "daqp", {"h": H.sparsity(), "a": jacobian}, _QP_OPTIONS)
    hard = hard_qp(h=H, g=grad, a=J, lba=-residual, uba=-residual, lbx=lb, ubx=ub)
    delta, lam = hard["x"], hard["lam_a"]
    met = _meets(J, delta, residual, lb, ub)
    if not n_eq:  # bounds only: it cannot fail; should it, stand still within them, flagged
        still = ca.fmin(ca.fmax(ca.DM.zeros(nv), lb), ub)
        out = [ca.if_else(met, delta, still), lam, ca.if_else(met, 0, np.inf)]
        return ca.Function("step_qp", [H, grad, J, residual, lb, ub], out)
    eye, zero, inf = ca.DM.eye(n_eq), ca.DM.zeros(2 * n_eq), ca.DM.inf(2 * n_eq)
    Az = ca.horzcat(J, eye, -eye)
    elastic_qp = ca.conic(
        "tick_elastic_qp",
        "daqp",
        {"h": ca.Sparsity.dense(nv + 2 * n_eq, nv + 2 * n_eq), "a": Az.sparsity()},
        _QP_OPTIONS,
    )
    elastic = elastic_qp(
        h=ca.diagcat(H, SLACK_CURVATURE * ca.DM.eye(2 * n_eq)),
        g=ca.vertcat(grad, PENALTY * ca.DM.ones(2 * n_eq)),
        a=Az,
        lba=-residual,
        uba=-residual,
        lbx=ca.vertcat(lb, zero),
        ubx=ca.vertcat(ub, inf),
    )
    d0, l0 = ca.MX.sym("delta", nv), ca.MX.sym("lam", n_eq)
    inputs = [H, grad, J, residual, lb, ub, d0, l0]
    keep = ca.Function("step_hard", inputs, [d0, l0, ca.MX(0)])
    relaxed = ca.Function(
        "step_elastic", inputs, [elastic["x"][:nv], elastic["lam_a"], ca.mmax(elastic["x"][nv:])]
    )
    # A conditional on explicit inputs: the elastic QP runs only when the hard one missed.
    choose = ca.Function.conditional("step_hard_or_elastic", [keep], relaxed)
    out = choose(ca.if_else(met, 0, 1), H, grad, J, residual, lb, ub, delta, lam)
    return ca.Function("step_qp", [H, grad, J, residual, lb, ub], out)


def correction_qp(nv: int, n_eq: int, jacobian: ca.Sparsity) -> ca.Function:
    """A second-order correction: ``(J_g, g, lb, ub) -> δ₂``, back onto the task within the bounds.

    After a step ``δ`` the task is met only to the linearisation's error (``O(|δ|²)``: on Talos,
    steps of 0.2 rad leave the soles millimetres off). At ``q ⊕ δ``, the least step back onto the
    linearised task,

        min ½ |δ₂|²   s.t.   J_g δ₂ = −g,   lb ≤ δ₂ ≤ ub,

    with ``lb, ub`` what the bounds of ``δ`` leave (``δ + δ₂`` stays within them), removes that
    error to its square. Where it cannot be met within the bounds, or the task is met within
    :data:`CORRECTED` already, ``δ₂ = 0``.
    """
    J, residual = ca.MX.sym("J", jacobian), ca.MX.sym("g", n_eq)
    lb, ub = ca.MX.sym("lb", nv), ca.MX.sym("ub", nv)
    sparsity = {"h": ca.Sparsity.dense(nv, nv), "a": jacobian}
    qp = ca.conic(CORRECTION_QP, "daqp", sparsity, _QP_OPTIONS)
    sol = qp(h=ca.DM.eye(nv), g=ca.DM.zeros(nv), a=J, lba=-residual, uba=-residual, lbx=lb, ubx=ub)
    delta = sol["x"]
    met = _meets(J, delta, residual, lb, ub)
    correct = ca.Function("correction", [J, residual, lb, ub], [ca.if_else(met, delta, 0)])
    stay = ca.Function("no_correction", [J, residual, lb, ub], [ca.DM.zeros(nv)])
    # Solved only where the task is off by more than CORRECTED (a conditional on its inputs).
    choose = ca.Function.conditional("correct_if_off", [stay], correct)
    off = ca.if_else(ca.mmax(ca.fabs(residual)) <= CORRECTED, 0, 1)
    return ca.Function("correction_qp", [J, residual, lb, ub], [choose(off, J, residual, lb, ub)])


def tick_function(
    nlp: ConfigurationNLP, limits: TangentLimits, correct: bool = False
) -> ca.Function:
    """One SQP iteration (a control tick) as one CasADi Function.

    The QP of the module docstring at ``q`` (:func:`step_qp`), and ``q ⊕ δ`` with the multipliers
    and the Lagrangian gradients the BFGS update needs. With ``correct`` (the real-time tick), a
    second-order correction follows (:func:`correction_qp`): ``q ⊕ δ ⊕ δ₂``, and ``δ + δ₂`` as the
    step.
    """
    sym, robot = nlp.symbols, nlp.problem.robot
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
    grad = ca.if_else(broken == 0, grad, ca.DM.zeros(nv))  # not short-circuit: see _bfgs_graph
    qv = ca.mtimes(ca.DM(limits.select), q)
    lb, ub = step_bounds(
        ca.DM(np.maximum(limits.lower, -1e20)) - qv,
        ca.DM(np.minimum(limits.upper, 1e20)) - qv,
        step,
        ca.fmin,
        ca.fmax,
    )
    qp = step_qp(nv, n_eq, Jg.sparsity())
    delta, lam, slack = qp(H + MIN_CURVATURE * ca.DM.eye(nv), grad, Jg, residual, lb, ub)
    task = ca.mmax(ca.fabs(residual)) if n_eq else ca.MX(0)
    q_next = robot.symbolic.integrate(q, delta)
    if correct and n_eq:
        equalities = ca.Function("task", [q_ref, target, x], [g, ca.jacobian(g, x)])
        correction = correction_qp(nv, n_eq, Jg.sparsity())
        for _ in range(CORRECTIONS):
            g1, J1 = equalities(q_next, goal, ca.DM.zeros(nv))
            back = correction(J1, g1, lb - delta, ub - delta)
            q_next, delta = robot.symbolic.integrate(q_next, back), delta + back
    return ca.Function(
        "resolver_tick",
        [q, u, goal, H, lam_prev, step],
        [
            q_next,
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


def converge_function(nlp: ConfigurationNLP, tick: ca.Function, iterations: int) -> ca.Function:
    """``iterations`` SQP iterations at a fixed target in one Function (one C call).

    The tick with the damped BFGS update in the graph (an update that is not finite, or whose trace
    exceeds ``MAX_CURVATURE``, restarts at ``HESSIAN_SCALE · I``).
    """
    robot = nlp.problem.robot
    nv, nq, n_eq = robot.nv, robot.nq, nlp.n_eq
    # One iteration as its own Function: the generated C calls it, it is not inlined.
    xs = ca.MX.sym("q", nq)
    Hs = ca.MX.sym("H", nv, nv)
    lams, ss, Bs = ca.MX.sym("lam", n_eq), ca.MX.sym("s", nv), ca.MX.sym("B", nv)
    u = ca.MX.sym("u", nlp.symbols["U"].shape[0])
    goal = ca.MX.sym("target", nlp.symbols["target"].shape[0])
    step = ca.MX.sym("step", nv)
    first = ca.MX.sym("first")  # 1 at the first iteration: no curvature pair yet
    x_next, delta, lam_new, A, B_new, value, task, slack = tick(xs, u, goal, Hs, lams, step)
    H_next = ca.if_else(first > 0, Hs, _bfgs_graph(Hs, ss, A - Bs))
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
