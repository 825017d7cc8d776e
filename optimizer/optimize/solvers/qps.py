"""The QPs of one SQP step, as CasADi Functions (DAQP, generated as C with the tick).

- :func:`step_qp`: the step, with the task's equalities hard, and elastic (an exact ℓ1 penalty)
  where the linearised task cannot be met within the bounds. Held contacts stay hard in the
  elastic QP: relaxing it relaxes the objective and the task, not the contacts;
- :func:`correction_qp`: second-order corrections back onto the task, or onto the held contacts
  alone where the whole task cannot be met.

The equality rows are the task's first and the held contacts' last (``n_held`` rows;
:func:`~optimizer.optimize.solvers.nlp.task_constraints`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...dynamics.eigen import ldl

__all__ = ["correction_qp", "step_qp", "tolerated_qps"]

#: ℓ1 penalty on the task rows the linearised step cannot meet (above any multiplier of a
#: well-posed task), and the small curvature that keeps the QP strictly convex in the slacks.
PENALTY = 1e3
SLACK_CURVATURE = 0.1
#: DAQP's tolerances for the step's QPs.
QP_TOLERANCES = {"primal_tol": 1e-12, "dual_tol": 1e-12, "zero_tol": 1e-14}
#: The hard QP's step counts as meeting the linearised task and the bounds within this.
MET = 1e-9
#: The hard QP's name: its compiled C must return when it fails (``tolerate`` of
#: :class:`~optimizer.model.codegen.CompiledFunction`), since :func:`step_qp` checks its answer.
HARD_QP = "tick_qp"
#: The elastic QP that keeps the held contacts hard: checked the same way (where the contacts
#: cannot be met within the bounds, the elastic QP over every row is solved instead).
HELD_ELASTIC_QP = "tick_held_elastic_qp"
#: The correction's QPs (:func:`correction_qp`), compiled the same way; how many corrections a
#: real-time tick makes at most (each squares the task's error: Talos' soles 3e-3 → 4e-5 → 5e-8 →
#: below 1e-12 m after a 0.2 rad step), and the error below which none is made.
CORRECTION_QP = "tick_correction_qp"
HELD_CORRECTION_QP = "tick_held_correction_qp"
CORRECTIONS = 3
CORRECTED = 1e-12
_QP_OPTIONS = {"error_on_fail": False, "daqp": QP_TOLERANCES}


def tolerated_qps(n_eq: int, correct: bool, n_held: int = 0, n_task=None) -> tuple[str, ...]:
    """The QPs of a tick whose compiled C must return when they fail (its answers are checked).

    Args:
        n_eq: the equality rows.
        correct: the tick makes corrections (the real-time tick).
        n_held: of which held contacts' (last).
        n_task: of which the task's (the corrections' rows; default all).

    Returns:
        The QPs' names.
    """
    names = [HARD_QP]
    task = n_eq if n_task is None else n_task
    if _splits(n_eq, n_held):
        names.append(HELD_ELASTIC_QP)
    if correct and task:
        names.append(CORRECTION_QP)
        if _splits(task, n_held):
            names.append(HELD_CORRECTION_QP)
    return tuple(names)


def _splits(n_eq: int, n_held: int) -> bool:
    """Whether the rows are both task and held contacts (0 < n_held < n_eq)."""
    return 0 < n_held < n_eq


def _meets(J, delta, residual, lb, ub, n_in: int = 0):
    """``J δ = −g`` (``≤`` on the last ``n_in`` rows) and ``lb ≤ δ ≤ ub`` within :data:`MET`.

    False for NaN.
    """
    n = J.shape[0] - n_in
    rows = ca.mtimes(J, delta) + residual
    parts = [ca.fabs(rows[:n])] if n else []
    parts += [rows[n:]] if n_in else []
    miss = ca.vertcat(*parts, lb - delta, delta - ub)
    return ca.sum1(ca.if_else(miss <= MET, 0, 1)) == 0  # comparisons are false for NaN


def _lower(residual, n_eq: int, n_in: int):
    """The rows' lower bounds: ``−g`` on the equalities, none on the inequalities."""
    if not n_in:
        return -residual
    parts = [-residual[:n_eq]] if n_eq else []
    return ca.vertcat(*parts, -ca.DM.inf(n_in))


def _elastic(name: str, H, grad, J, residual, lb, ub, relaxed: int, n_in: int = 0):
    """The elastic QP with slacks on the first ``relaxed`` equality rows and every inequality row.

    The last ``n_in`` rows of ``J`` are inequalities ``J δ ≤ −h``. Returns ``(δ, λ, largest
    slack)``.
    """
    nv, n_rows = H.shape[0], J.shape[0]
    n_eq = n_rows - n_in
    n_slack = 2 * relaxed + n_in
    select = ca.DM.eye(n_rows)[:, :relaxed]
    below = ca.vertcat(ca.DM(n_eq, n_in), -ca.DM.eye(n_in))  # J_in δ − ρ ≤ −h, ρ ≥ 0
    Az = ca.horzcat(J, select, -select, below)
    qp = ca.conic(
        name,
        "daqp",
        {"h": ca.Sparsity.dense(nv + n_slack, nv + n_slack), "a": Az.sparsity()},
        _QP_OPTIONS,
    )
    lower = _lower(residual, n_eq, n_in)
    sol = qp(
        h=ca.diagcat(H, SLACK_CURVATURE * ca.DM.eye(n_slack)),
        g=ca.vertcat(grad, PENALTY * ca.DM.ones(n_slack)),
        a=Az,
        lba=lower,
        uba=-residual,
        lbx=ca.vertcat(lb, ca.DM.zeros(n_slack)),
        ubx=ca.vertcat(ub, ca.DM.inf(n_slack)),
    )
    return sol["x"][:nv], sol["lam_a"], ca.mmax(ca.vertcat(sol["x"][nv:], 0))


def step_qp(
    nv: int, n_eq: int, jacobian: ca.Sparsity, n_held: int = 0, n_in: int = 0
) -> ca.Function:
    """The step's QP: ``(H, ∇f, J, g, lb, ub) -> (δ, λ, largest slack)``.

    ``J`` and ``g`` stack the ``n_eq`` equality rows (``J_g δ = −g``) and the ``n_in``
    inequality rows of an objective that has them (``J_h δ ≤ −h``: the capability's cones).
    First with every row hard. Where its answer does not meet them and the bounds within
    :data:`MET` (the linearised task cannot be met within the bounds, or ``J_g`` is rank
    deficient), the elastic QP instead, solved only then:

        min  ½ δᵀ H δ + ∇fᵀ δ + PENALTY · Σ (σ⁺ + σ⁻ + ρ) + ½ SLACK_CURVATURE · |(σ, ρ)|²
        s.t. J_task δ + σ⁺ − σ⁻ = −g_task,   J_held δ = −g_held,   J_h δ − ρ ≤ −h,
             lb ≤ δ ≤ ub,   σ⁺, σ⁻, ρ ≥ 0,

    an exact ℓ1 penalty (``PENALTY`` is above the multipliers of a well-posed task), so it moves
    as close to the task as the bounds allow while the held contacts (the last ``n_held``
    equality rows) stay met. Where even they cannot be met within the bounds, every row is
    elastic. Both QPs give the same step where the task can be met: the elastic one has σ = 0
    there, but its slacks at their bounds cost DAQP an active-set change each (on Talos 3-4× the
    hard QP's time).

    Args:
        nv: the step's dimension.
        n_eq: the equality rows.
        jacobian: the sparsity of ``J`` (equality rows, then inequality rows).
        n_held: how many of the equality rows (the last) are held contacts.
        n_in: the inequality rows.

    Returns:
        The Function.
    """
    n_rows = n_eq + n_in
    H, grad = ca.MX.sym("H", nv, nv), ca.MX.sym("grad", nv)
    J, residual = ca.MX.sym("J", jacobian), ca.MX.sym("g", n_rows)
    lb, ub = ca.MX.sym("lb", nv), ca.MX.sym("ub", nv)
    hard_qp = ca.conic(HARD_QP, "daqp", {"h": H.sparsity(), "a": jacobian}, _QP_OPTIONS)
    lower = _lower(residual, n_eq, n_in)
    hard = hard_qp(h=H, g=grad, a=J, lba=lower, uba=-residual, lbx=lb, ubx=ub)
    delta, lam = hard["x"], hard["lam_a"]
    met = _meets(J, delta, residual, lb, ub, n_in)
    if not n_rows:  # bounds only: it cannot fail; should it, stand still within them, flagged
        still = ca.fmin(ca.fmax(ca.DM.zeros(nv), lb), ub)
        out = [ca.if_else(met, delta, still), lam, ca.if_else(met, 0, np.inf)]
        return ca.Function("step_qp", [H, grad, J, residual, lb, ub], out)
    inputs = [H, grad, J, residual, lb, ub]
    every = ca.Function(
        "step_elastic",
        inputs,
        list(_elastic("tick_elastic_qp", *inputs, relaxed=n_eq, n_in=n_in)),
    )
    if _splits(n_eq, n_held):
        task = n_eq - n_held
        d1, l1, s1 = _elastic(HELD_ELASTIC_QP, *inputs, relaxed=task, n_in=n_in)
        held = _meets(J[task:n_eq, :], d1, residual[task:n_eq], lb, ub)
        d0, l0, s0 = ca.MX.sym("delta", nv), ca.MX.sym("lam", n_rows), ca.MX.sym("slack")
        keep_held = ca.Function("step_held", [*inputs, d0, l0, s0], [d0, l0, s0])
        widen = ca.Function("step_every", [*inputs, d0, l0, s0], every(*inputs))
        choose_held = ca.Function.conditional("step_held_or_every", [keep_held], widen)
        relaxed_out = choose_held(ca.if_else(held, 0, 1), *inputs, d1, l1, s1)
        relaxed = ca.Function("step_relaxed", inputs, relaxed_out)
    else:
        relaxed = every
    d0, l0 = ca.MX.sym("delta", nv), ca.MX.sym("lam", n_rows)
    keep = ca.Function("step_hard", [*inputs, d0, l0], [d0, l0, ca.MX(0)])
    solve_relaxed = ca.Function("step_elastic_all", [*inputs, d0, l0], relaxed(*inputs))
    # A conditional on explicit inputs: the elastic QP runs only when the hard one missed.
    choose = ca.Function.conditional("step_hard_or_elastic", [keep], solve_relaxed)
    out = choose(ca.if_else(met, 0, 1), *inputs, delta, lam)
    return ca.Function("step_qp", inputs, out)


def least_norm(jacobian: ca.Sparsity) -> ca.Function:
    """``(J, g) ↦ −Jᵀ (J Jᵀ)⁻¹ g``: the least step onto ``J δ = −g`` where no bound is active.

    By the LDLᵀ factorisation of ``J Jᵀ`` (:func:`~optimizer.dynamics.eigen.ldl`; the task's rows
    are few); NaN where a pivot is not above ``1e-12 ·`` the largest diagonal (rows dependent to
    rounding), so that the caller's check fails and the QP decides.

    Args:
        jacobian: the sparsity of ``J`` (rows × nv).

    Returns:
        The Function.
    """
    J = ca.SX.sym("J", jacobian)
    m = jacobian.size1()
    g = ca.SX.sym("g", m)
    A = ca.densify(ca.mtimes(J, J.T))
    floor = 1e-12 * ca.mmax(ca.diag(A))
    L, d = ldl(A)
    solvable = ca.SX(1)
    for pivot in d:
        solvable = ca.logic_and(solvable, pivot > floor)
    y = [ca.SX(0)] * m
    for i in range(m):  # L z = g, then D Lᵀ y = z
        y[i] = g[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
    for i in reversed(range(m)):
        y[i] = y[i] / d[i] - sum((L[k][i] * y[k] for k in range(i + 1, m)), ca.SX(0))
    step = -ca.mtimes(J.T, ca.vertcat(*y))
    return ca.Function("least_norm_step", [J, g], [ca.if_else(solvable, step, np.nan)])


def _least_step(name: str, J, residual, lb, ub):
    """The least step back onto ``J δ = −g`` within the bounds, or 0 where it cannot be met.

    The closed form :func:`least_norm` where it meets the bounds (no bound active: the QP's
    answer), else the QP (a conditional: solved only then).
    """
    nv = lb.shape[0]
    Js = ca.MX.sym("J", J.sparsity())
    gs, lo, hi = ca.MX.sym("g", residual.shape[0]), ca.MX.sym("lb", nv), ca.MX.sym("ub", nv)
    inputs, d0 = [Js, gs, lo, hi], ca.MX.sym("free", nv)
    qp = ca.conic(name, "daqp", {"h": ca.Sparsity.dense(nv, nv), "a": J.sparsity()}, _QP_OPTIONS)
    sol = qp(h=ca.DM.eye(nv), g=ca.DM.zeros(nv), a=Js, lba=-gs, uba=-gs, lbx=lo, ubx=hi)
    by_qp = ca.Function(f"{name}_solved", [*inputs, d0], [sol["x"]])
    closed = ca.Function(f"{name}_closed", [*inputs, d0], [d0])
    choose = ca.Function.conditional(f"{name}_closed_or_solved", [by_qp], closed)
    free = least_norm(J.sparsity())(J, residual)
    delta = choose(ca.if_else(_meets(J, free, residual, lb, ub), 1, 0), J, residual, lb, ub, free)
    met = _meets(J, delta, residual, lb, ub)
    return ca.if_else(met, delta, 0), met


def correction_qp(nv: int, n_eq: int, jacobian: ca.Sparsity, n_held: int = 0) -> ca.Function:
    """A second-order correction: ``(J_g, g, lb, ub) -> δ₂``, back onto the task within the bounds.

    After a step ``δ`` the task is met only to the linearisation's error (``O(|δ|²)``: on Talos,
    steps of 0.2 rad leave the soles millimetres off). At ``q ⊕ δ``, the least step back onto the
    linearised task,

        min ½ |δ₂|²   s.t.   J_g δ₂ = −g,   lb ≤ δ₂ ≤ ub,

    with ``lb, ub`` what the bounds of ``δ`` leave (``δ + δ₂`` stays within them), removes that
    error to its square. Where it cannot be met within the bounds (an unreachable task), the least
    step back onto the held contacts alone (the last ``n_held`` rows), solved only then; where
    that cannot be met either, or the task is met within :data:`CORRECTED` already, ``δ₂ = 0``.

    Args:
        nv: the tangent dimension.
        n_eq: the equality rows.
        jacobian: the sparsity of ``J_g``.
        n_held: how many of the rows (the last) are held contacts.

    Returns:
        The Function.
    """
    J, residual = ca.MX.sym("J", jacobian), ca.MX.sym("g", n_eq)
    lb, ub = ca.MX.sym("lb", nv), ca.MX.sym("ub", nv)
    inputs = [J, residual, lb, ub]
    delta, met = _least_step(CORRECTION_QP, *inputs)
    if _splits(n_eq, n_held):
        task = n_eq - n_held
        held, _ = _least_step(HELD_CORRECTION_QP, J[task:, :], residual[task:], lb, ub)
        d0 = ca.MX.sym("delta", nv)
        keep = ca.Function("correction_whole", [*inputs, d0], [d0])
        on_held = ca.Function("correction_held", [*inputs, d0], [held])
        choose_held = ca.Function.conditional("correct_whole_or_held", [keep], on_held)
        delta = choose_held(ca.if_else(met, 0, 1), *inputs, delta)
    correct = ca.Function("correction", inputs, [delta])
    stay = ca.Function("no_correction", inputs, [ca.DM.zeros(nv)])
    # Solved only where the task is off by more than CORRECTED (a conditional on its inputs).
    choose = ca.Function.conditional("correct_if_off", [stay], correct)
    off = ca.if_else(ca.mmax(ca.fabs(residual)) <= CORRECTED, 0, 1)
    return ca.Function("correction_qp", inputs, [choose(off, *inputs)])
