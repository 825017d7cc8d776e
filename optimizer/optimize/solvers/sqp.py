"""The compiled SQP of the configuration NLP.

One elastic QP step, its damped BFGS, and whole local solves in one C call. The real-time resolver
(:mod:`optimizer.realtime`) takes one step per control tick; the multi-start and the tracker
(:mod:`optimizer.optimize.solvers.local`) iterate it to convergence.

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

from ...dynamics.eigen import ldl
from ...model.limits import TangentLimits
from .nlp import ConfigurationNLP
from .qps import CORRECTED, CORRECTIONS, correction_qp, step_qp

#: Largest step of a tick in any tangent coordinate (rad or m) when no velocity limit binds.
TRUST_REGION = 0.2
#: The initial Hessian approximation is ``HESSIAN_SCALE · I``.
HESSIAN_SCALE = 10.0
#: The Hessian approximation's eigenvalues are kept in [MIN_CURVATURE, MAX_CURVATURE]; an update
#: that leaves them restarts it at HESSIAN_SCALE · I.
MIN_CURVATURE, MAX_CURVATURE = 1e-4, 1e8
#: A converge call gives up once its step is below this while the task is still relaxed.
STUCK_STEP = 1e-8


def _bfgs_graph(H, s, y, restart, checked=None):
    """Powell's damped BFGS update of ``H`` (step ``s``, gradient change ``y``) on CasADi types.

    A non-finite update or one whose trace exceeds ``MAX_CURVATURE`` restarts at ``restart`` (the
    initial approximation); with ``checked`` (a Function of :func:`positive_definite`), so does
    one with an eigenvalue below ``MIN_CURVATURE``. Steps below 1e-6 carry no curvature
    information above the rounding of ``y``: ``H`` is kept. The guards are
    plain ``if_else`` (both sides computed, the other's NaN not passed on): a short-circuit one
    puts its branch in a Function of its own, which recomputes whatever the branch reads, here
    the whole tick.
    """
    Hs = ca.mtimes(H, s)
    sHs, sy = ca.dot(s, Hs), ca.dot(s, y)
    theta = ca.if_else(sy >= 0.2 * sHs, 1.0, 0.8 * sHs / (sHs - sy))
    r = theta * y + (1 - theta) * Hs
    updated = H + ca.mtimes(r, r.T) / ca.dot(s, r) - ca.mtimes(Hs, Hs.T) / sHs
    trace = ca.trace(updated)
    sane = ca.logic_and(trace <= MAX_CURVATURE, ca.fabs(trace) < 1e300)
    sane = ca.logic_and(sane, ca.logic_and(sHs > 0, ca.dot(s, r) > 0))
    if checked is not None:
        sane = ca.logic_and(sane, checked(updated))
    kept = ca.if_else(sane, updated, restart)
    return ca.if_else(ca.dot(s, s) > 1e-12, kept, H)


def positive_definite(n: int) -> ca.Function:
    """``A ↦ 1`` where ``A − MIN_CURVATURE · I`` (n × n, symmetric) is positive definite, else 0.

    Every pivot of its LDLᵀ factorisation (no pivoting, the Cholesky factorisation's test) is
    positive; a NaN fails the comparisons. Unrolled on SX: about n³/3 operations.
    """
    A = ca.SX.sym("A", n, n)
    _, pivots = ldl(A - MIN_CURVATURE * ca.SX.eye(n))
    ok = ca.SX(1)
    for d in pivots:
        ok = ca.logic_and(ok, d > 0)
    return ca.Function("positive_definite", [A], [ok])


def bfgs_function(nlp: ConfigurationNLP) -> ca.Function:
    """``(H, s, y) ↦ H⁺``: the real-time tick's damped BFGS update, checked.

    Where the update is not safely positive definite (an eigenvalue below ``MIN_CURVATURE``, a
    trace above ``MAX_CURVATURE``, not finite), the restart :func:`initial_curvature`.
    """
    n = nlp.nv + nlp.n_w
    H, s, y = ca.MX.sym("H", n, n), ca.MX.sym("s", n), ca.MX.sym("y", n)
    restart = ca.DM(initial_curvature(nlp))
    updated = _bfgs_graph(H, s, y, restart, positive_definite(n))
    update = ca.Function("dm_bfgs", [H, s, y], [updated], ["H", "s", "y"], ["H_next"])
    return update.expand()  # scalar code: no dense products of MX in the generated C


def initial_curvature(nlp: ConfigurationNLP) -> np.ndarray:
    """The Hessian approximation a solve starts from.

    ``HESSIAN_SCALE`` on the tangent coordinates, the objective's own curvature on its variables.
    """
    return np.diag(np.concatenate([np.full(nlp.nv, HESSIAN_SCALE), nlp.w_curvature]))


def step_bounds(lower, upper, step, fmin=np.minimum, fmax=np.maximum):
    """Bounds on a step ``δ`` from the joint limits and the step bound ``Δ``.

    Bounds on a step ``δ`` from the joint limits' ``lower − q``, ``upper − q`` and the step bound
    ``Δ`` (trust region, velocity × period): ``|δ| ≤ Δ`` always, and inside the limits where ``q``
    is; from a ``q`` outside its limits the step goes back toward them at ``Δ``:.

        lb = min(max(lower − q, −Δ), Δ),    ub = max(min(upper − q, Δ), lb).
    """
    lb = fmin(fmax(lower, -step), step)
    return lb, fmax(fmin(upper, step), lb)


def tangent_bounds(limits: TangentLimits, q, step):
    """:func:`step_bounds` at a configuration ``q`` on CasADi types (the tick's and its clip's).

    The joint limits' ``lower − q``, ``upper − q`` on the Euclidean coordinates (infinite ones
    held at ±1e20, so the generated C holds finite numbers), with the step bound ``step``.

    Args:
        limits: the tangent limits.
        q: the configuration (nq symbols).
        step: the per-coordinate step bound (nv symbols).

    Returns:
        ``(lb, ub)``.
    """
    qv = ca.mtimes(ca.DM(limits.select), q)
    lower = ca.DM(np.maximum(limits.lower, -1e20)) - qv
    upper = ca.DM(np.minimum(limits.upper, 1e20)) - qv
    return step_bounds(lower, upper, step, ca.fmin, ca.fmax)


def _local(nlp: ConfigurationNLP) -> ca.Function:
    """``(q_ref, w, u, target) -> (f, ∇f, rows, J)`` at ``x = 0``, the SQP's linearisation.

    Derivatives in ``z = (x, w)``; ``rows`` stack the equalities and the objective's inequality
    rows.
    """
    sym = nlp.symbols
    x, w = sym["x"], sym["w"]
    z = ca.vertcat(x, w)
    rows = ca.vertcat(sym["equalities"], sym["inequalities"])
    local = ca.Function(
        "local",
        [sym["q_ref"], sym["U"], sym["target"], x, w],
        [sym["f"], ca.gradient(sym["f"], z), rows, ca.jacobian(rows, z)],
    )
    return local


def _correction_function(nlp: ConfigurationNLP, n_held: int) -> ca.Function:
    """One second-order correction of ``(q, δ)`` (:func:`correction_qp`), skipped once done.

    ``(done, q, δ, target, lb, ub) -> (q ⊕ δ₂, δ + δ₂, met)``: at ``done = 0`` the task's rows at
    ``q``, the correction and whether the rows were already met within :data:`CORRECTED` (then
    ``δ₂ = 0``: no later correction can change anything); at ``done = 1`` its inputs back (a
    conditional in the generated C: the rows are not evaluated again).
    """
    sym, robot = nlp.symbols, nlp.problem.robot
    nv, nq, n = robot.nv, robot.nq, nlp.nv + nlp.n_w
    rows_of = ca.Function("task", [sym["q_ref"], sym["target"], sym["x"]],
                          [sym["task"], ca.jacobian(sym["task"], sym["x"])])  # fmt: skip
    correction = correction_qp(nv, nlp.n_task, rows_of.sparsity_out(1), n_held)
    q, delta = ca.MX.sym("q", nq), ca.MX.sym("delta", n)
    goal = ca.MX.sym("target", sym["target"].shape[0])
    lb, ub = ca.MX.sym("lb", nv), ca.MX.sym("ub", nv)
    g1, J1 = rows_of(q, goal, ca.DM.zeros(nv))
    back = correction(J1, g1, lb - delta[:nv], ub - delta[:nv])
    inputs = [q, delta, goal, lb, ub]
    once = ca.Function("tick_correction", inputs, [robot.symbolic.integrate(q, back),
                       ca.vertcat(delta[:nv] + back, delta[nv:]),
                       ca.mmax(ca.fabs(g1)) <= CORRECTED])  # fmt: skip
    stay = ca.Function("tick_corrected", inputs, [q, delta, ca.MX(1)])
    return ca.Function.conditional("tick_correct_unless_done", [once], stay)


def tick_function(
    nlp: ConfigurationNLP, limits: TangentLimits, correct: bool = False
) -> ca.Function:
    """One SQP iteration (a control tick) as one CasADi Function.

    The QP of the module docstring at the SQP's point ``(q, w)`` (:func:`step_qp`; ``w`` the
    objective's own variables, none for the ellipsoid's kinds), and ``(q ⊕ δx, w + δw)`` with the
    multipliers and the Lagrangian gradients the BFGS update needs. With ``correct`` (the
    real-time tick), second-order corrections of ``q`` follow (:func:`correction_qp`), back onto
    the task's rows: ``q ⊕ δx ⊕ δ₂``, and ``δ + δ₂`` as the step.
    """
    sym, robot = nlp.symbols, nlp.problem.robot
    local = _local(nlp)
    nv, nq, n_eq, n_w = robot.nv, robot.nq, nlp.n_eq, nlp.n_w
    n, n_in, n_task = nv + n_w, nlp.n_rows, nlp.n_task
    point = ca.MX.sym("q", nq + n_w)  # the configuration, then the objective's variables
    q, w = point[:nq], point[nq:]
    u = ca.MX.sym("u", sym["U"].shape[0])
    goal = ca.MX.sym("target", sym["target"].shape[0])
    H = ca.MX.sym("H", n, n)
    lam_prev = ca.MX.sym("lam_prev", n_eq + n_in)
    step = ca.MX.sym("step", nv)  # per-coordinate step bound (velocity × dt, trust region)
    value, grad, residual, Jg = local(q, u, goal, ca.DM.zeros(nv), w)
    # At a singularity the metric (or its gradient) is NaN or infinite: drop the gradient.
    finite = ca.if_else(ca.fabs(grad) < 1e300, 0, 1)  # comparisons are false for NaN and inf
    broken = ca.sum1(finite) + ca.if_else(ca.fabs(value) < 1e300, 0, 1)
    grad = ca.if_else(broken == 0, grad, ca.DM.zeros(n))  # not short-circuit: see _bfgs_graph
    lb, ub = tangent_bounds(limits, q, step)
    if n_w:  # the objective's variables: within their own bounds, no trust region
        lb = ca.vertcat(lb, ca.DM(nlp.w_lower) - w)
        ub = ca.vertcat(ub, ca.fmax(ca.DM(nlp.w_upper) - w, lb[nv:]))
    n_held = nlp.n_held if correct else 0  # the real-time tick keeps held contacts hard
    qp = step_qp(n, n_eq, Jg.sparsity(), n_held, n_in)
    delta, lam, slack = qp(H + MIN_CURVATURE * ca.DM.eye(n), grad, Jg, residual, lb, ub)
    rows = [ca.fabs(residual[:n_eq])] if n_eq else []
    rows += [ca.fmax(residual[n_eq:], 0)] if n_in else []
    task = ca.mmax(ca.vertcat(*rows)) if rows else ca.MX(0)
    q_next = robot.symbolic.integrate(q, delta[:nv])
    w_next = w + delta[nv:]
    if correct and n_task:
        step_or_stay = _correction_function(nlp, n_held)
        done = ca.MX(0)  # once the task is met within CORRECTED, the later corrections are skipped
        for _ in range(CORRECTIONS):
            q_next, delta, done = step_or_stay(done, q_next, delta, goal, lb[:nv], ub[:nv])
    outputs = [ca.vertcat(q_next, w_next), delta, lam, grad + ca.mtimes(Jg.T, lam_prev),
               grad + ca.mtimes(Jg.T, lam), value, task, slack]  # fmt: skip
    names = ["q_next", "delta", "lam", "gradL_prev_lam", "gradL", "f", "task", "slack"]
    if correct:  # how far the held contacts are, before the tick and after it
        before, after = ca.MX(0), ca.MX(0)
        if n_held:
            held = ca.Function("held", [sym["q_ref"], sym["target"], sym["x"]],
                               [sym["task"][n_task - n_held :]])  # fmt: skip
            before = ca.mmax(ca.fabs(residual[n_eq - n_held : n_eq]))
            after = ca.mmax(ca.fabs(held(q_next, goal, ca.DM.zeros(nv))))
        own = residual[n_eq - n_task : n_eq]  # the task's rows alone (not the objective's)
        outputs += [before, after, ca.mmax(ca.fabs(own)) if n_task else ca.MX(0)]
        names += ["held_before", "held_after", "task_error"]
        if sym["screened"] is not None:  # what certifies the objective at the tick's q (its LP)
            at = ca.Function("screened", [sym["q_ref"], sym["x"]], [sym["screened"]])
            outputs.append(at(q_next, ca.DM.zeros(nv)))
            names.append("screened")
    return ca.Function(
        "resolver_tick",
        [point, u, goal, H, lam_prev, step],
        outputs,
        ["q", "u", "target", "H", "lam_prev", "step"],
        names,
    )


def _moved(delta, point, nv: int, nq: int):
    """The step's size: the largest tangent coordinate, and the objective's variables relative.

    (a capability's α of 200 m/s² moves by rounding alone more than 1e-10 in absolute terms).
    """
    if point.shape[0] == nq:
        return ca.mmax(ca.fabs(delta))
    relative = ca.fabs(delta[nv:]) / (1 + ca.fabs(point[nq:]))
    return ca.mmax(ca.vertcat(ca.fabs(delta[:nv]), relative))


def converge_function(nlp: ConfigurationNLP, tick: ca.Function, iterations: int) -> ca.Function:
    """``iterations`` SQP iterations at a fixed target in one Function (one C call).

    The tick with the damped BFGS update in the graph (an update that is not finite, or whose trace
    exceeds ``MAX_CURVATURE``, restarts at :func:`initial_curvature`).
    """
    robot = nlp.problem.robot
    nv, nq, n_w = robot.nv, robot.nq, nlp.n_w
    n, n_rows = nv + n_w, nlp.n_eq + nlp.n_rows
    restart = ca.DM(initial_curvature(nlp))
    # One iteration as its own Function: the generated C calls it, it is not inlined.
    xs = ca.MX.sym("q", nq + n_w)
    Hs = ca.MX.sym("H", n, n)
    lams, ss, Bs = ca.MX.sym("lam", n_rows), ca.MX.sym("s", n), ca.MX.sym("B", n)
    u = ca.MX.sym("u", nlp.symbols["U"].shape[0])
    goal = ca.MX.sym("target", nlp.symbols["target"].shape[0])
    step = ca.MX.sym("step", nv)
    first = ca.MX.sym("first")  # 1 at the first iteration: no curvature pair yet
    x_next, delta, lam_new, A, B_new, value, task, slack = tick(xs, u, goal, Hs, lams, step)
    H_next = ca.if_else(first > 0, Hs, _bfgs_graph(Hs, ss, A - Bs, restart))
    carried = [ca.MX.sym(name) for name in ("f", "task", "slack")]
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
    q = ca.MX.sym("q0", nq + n_w)
    H0 = ca.MX.sym("H0", n, n)
    current = [
        q,
        H0,
        ca.MX(ca.DM.zeros(n_rows)),
        ca.MX(ca.DM.zeros(n)),
        ca.MX(ca.DM.zeros(n)),
        ca.MX(np.inf),
        ca.MX(np.inf),
        ca.MX(np.inf),
    ]
    done, count = ca.MX(0), ca.MX(0)
    for k in range(iterations):
        more = ca.if_else(done > 0, 0, 1, True)
        count = count + more
        current = step_or_stay(more, *current, u, goal, step, 1.0 if k == 0 else 0.0)
        moved = _moved(current[3], current[0], nv, nq)
        converged = ca.logic_and(
            ca.logic_and(moved <= 1e-10, current[6] <= 1e-10), current[7] <= 1e-9
        )
        # Stuck: a standstill with the task still relaxed (a point where the ℓ1 penalty is
        # stationary, the task out of reach from here): no later iteration changes that.
        stuck = ca.logic_and(moved <= STUCK_STEP, current[7] > 1e-9)
        done = ca.logic_or(converged, stuck)
    x, value, task, slack = current[0], current[5], current[6], current[7]
    moved = _moved(current[3], current[0], nv, nq)
    return ca.Function(
        "resolver_converge",
        [q, u, goal, step, H0],
        [x, value, task, slack, moved, count, current[1]],
        ["q0", "u", "target", "step", "H0"],
        ["q", "f", "task", "slack", "step_size", "iterations", "H"],
    )
