"""The SQP's graphs: one iteration evaluates the rigid-body quantities once.

A short-circuit ``if_else`` in a CasADi MX graph puts its branches in Functions of their own,
which recompute whatever the branch reads from the inputs. Guarding the gradient that way made
every tick evaluate the objective, its gradient and the task Jacobian twice, and guarding the BFGS
update made every compiled SQP iteration solve its tick (QP included) again: on Talos 2.6 ms an
iteration where 0.75 ms suffice (issue 19). These tests count the evaluations in the graphs.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from optimizer.optimize.solvers.cache import compiled_problem
from optimizer.optimize.solvers.sqp import (
    MAX_CURVATURE,
    MIN_CURVATURE,
    bfgs_function,
    converge_function,
    positive_definite,
    tick_function,
)
from problems.optimization import example2


def evaluations(f: ca.Function, name: str) -> int:
    """At most how many times one call of ``f`` evaluates the Function called ``name``.

    Every call instruction of an MX Function counts with what its callee evaluates; of a switch
    (a conditional) only one branch runs, so it counts as its costliest branch.
    """
    if f.is_a("MXFunction"):
        total = 0
        for k in range(f.n_instructions()):
            if f.instruction_id(k) == ca.OP_CALL:
                callee = f.instruction_MX(k).which_function()
                total += 1 if callee.name() == name else evaluations(callee, name)
        return total
    return max((evaluations(g, name) for g in f.find_functions(1)), default=0)


def test_an_sqp_iteration_evaluates_the_quantities_once():
    nlp = compiled_problem(example2()).nlp
    tick = tick_function(nlp, nlp.limits)
    assert evaluations(tick, "local") == 1  # f, ∇f, the task and its Jacobian: once a tick
    assert evaluations(tick, "tick_qp") == 1
    for iterations in (1, 3):
        converge = converge_function(nlp, tick, iterations)
        assert evaluations(converge, "resolver_tick") == iterations
        assert evaluations(converge, "local") == iterations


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



def test_the_positive_definite_check_is_choleskys():
    """The unrolled LDLᵀ test of A − MIN_CURVATURE·I agrees with numpy's Cholesky factorisation.

    Symmetric matrices around the threshold (shifted by random multiples of I), and a NaN one.
    """
    n = 5
    check = positive_definite(n)
    rng = np.random.default_rng(0)
    outcomes = set()
    for _ in range(300):
        A = rng.normal(size=(n, n))
        A = A + A.T + rng.normal(scale=3.0) * np.eye(n)
        try:
            np.linalg.cholesky(A - MIN_CURVATURE * np.eye(n))
            expected = 1
        except np.linalg.LinAlgError:
            expected = 0
        outcomes.add(expected)
        assert int(check(A)) == expected
    assert outcomes == {0, 1}
    assert int(check(np.full((n, n), np.nan))) == 0


def test_the_checked_bfgs_restarts_where_the_numeric_one_refuses():
    """The resolver's update (:func:`bfgs_function`) is damped_bfgs, its ``None`` the restart.

    An update that would lose positive definiteness (a tiny H with a huge step against a
    negative curvature pair can only be kept by damping; a nearly singular H with a step along
    its small eigenvector loses its margin) restarts at the initial curvature.
    """
    from optimizer.optimize.solvers.cache import compiled_problem
    from optimizer.optimize.solvers.sqp import initial_curvature
    from problems.optimization import example2

    nlp = compiled_problem(example2("d1")).nlp
    n = nlp.nv + nlp.n_w
    update = bfgs_function(nlp)
    rng = np.random.default_rng(4)
    refused = 0
    for _k in range(400):
        A = rng.normal(size=(n, n))
        H0 = A @ A.T + 10.0 ** rng.uniform(-5, 1) * np.eye(n)
        step, change = rng.normal(size=n), rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3)
        expected = damped_bfgs(H0, step, change)
        refused += expected is None
        got = np.asarray(update(H0, step, change))
        if expected is None:
            np.testing.assert_array_equal(got, initial_curvature(nlp))
        else:
            np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)
    assert refused > 0  # the check was exercised


def test_the_graph_bfgs_is_the_numeric_one():
    """The update in the compiled graph (guards without short-circuits) equals damped_bfgs.

    Both the plain and the damped branch (s·y < 0.2 sᵀHs), and the restart at a non-finite
    update; the guards must not let a NaN of the branch not taken through.
    """
    from optimizer.optimize.solvers.sqp import HESSIAN_SCALE, _bfgs_graph

    n = 4
    H, s, y = ca.MX.sym("H", n, n), ca.MX.sym("s", n), ca.MX.sym("y", n)
    update = ca.Function("update", [H, s, y], [_bfgs_graph(H, s, y, HESSIAN_SCALE * ca.DM.eye(n))])
    rng = np.random.default_rng(3)
    A = rng.normal(size=(n, n))
    H0 = A @ A.T + n * np.eye(n)
    for _ in range(20):
        step, change = rng.normal(size=n), rng.normal(size=n)
        expected = damped_bfgs(H0, step, change)
        got = np.asarray(update(H0, step, change))
        assert expected is not None
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    got = np.asarray(update(H0, np.ones(n), np.full(n, np.nan)))
    np.testing.assert_array_equal(got, HESSIAN_SCALE * np.eye(n))
    np.testing.assert_array_equal(np.asarray(update(H0, np.zeros(n), np.ones(n))), H0)


def test_the_step_meets_the_task_or_relaxes_it():
    """Hard rows where the linearised task can be met, the elastic QP where it cannot.

    ``min ½|δ|² + ∇fᵀδ  s.t.  δ₀ + δ₁ = −g,  |δ| ≤ 0.3`` with ∇f = (0.1, −0.2). For g = −0.2 the
    answer is the projection of −∇f onto the line: δ = (−0.05, 0.25), met exactly. For g = −1
    the line is out of reach of the box: the step goes to the corner (0.3, 0.3) nearest to it,
    with slack 0.4.
    """
    from optimizer.optimize.solvers.qps import step_qp

    qp = step_qp(2, 1, ca.Sparsity.dense(1, 2))
    box = np.full(2, 0.3)
    for g, expected, slack in ((-0.2, [-0.05, 0.25], 0.0), (-1.0, [0.3, 0.3], 0.4)):
        gradient, jacobian = ca.DM([0.1, -0.2]), ca.DM([[1.0, 1.0]])
        delta, _, s = qp(np.eye(2), gradient, jacobian, ca.DM([g]), -box, box)
        np.testing.assert_allclose(np.asarray(delta).ravel(), expected, atol=1e-9)
        assert float(s) == pytest.approx(slack, abs=1e-9)
    nothing = step_qp(2, 0, ca.Sparsity(0, 2))  # bounds only
    delta, _, s = nothing(np.eye(2), ca.DM([1.0, -1.0]), ca.DM(0, 2), ca.DM(0, 1), -box, box)
    np.testing.assert_allclose(np.asarray(delta).ravel(), [-0.3, 0.3], atol=1e-12)
    assert float(s) == 0.0


def test_the_closed_form_correction_is_the_least_norm_step():
    """least_norm: −Jᵀ(JJᵀ)⁻¹g is numpy's minimum-norm solution of J δ = −g; NaN on dependent rows.

    The correction takes it where it meets the bounds (the QP's answer when no bound is active).
    """
    from optimizer.optimize.solvers.qps import least_norm

    rng = np.random.default_rng(7)
    J = rng.normal(size=(3, 7))
    J[0, 2] = 0.0  # a structural zero: the sparsity is kept
    sparsity = ca.DM(J).sparsity()
    f = least_norm(sparsity)
    for _ in range(10):
        g = rng.normal(size=3)
        expected = np.linalg.lstsq(J, -g, rcond=None)[0]
        np.testing.assert_allclose(np.asarray(f(J, g)).ravel(), expected, rtol=1e-11, atol=1e-13)
    dependent = J.copy()
    dependent[2] = dependent[0] + dependent[1]
    dependent[0, 2] = 0.0
    assert np.isnan(np.asarray(f(dependent, np.ones(3)))).all()
