"""Eq 12 through sparse LDLᵀ factors equals the dense formula on numeric pinocchio.

``Jp = J M⁻¹ (B − Jcᵀ Jf)``, ``Jf = (Jc M⁻¹ Jcᵀ)⁻¹ Jc M⁻¹ B`` (eqs 4, 6, 9 and 12) with M⁻¹ from
pinocchio's ``computeMinverse`` and M, the Jacobians from numeric pinocchio, against
:func:`~optimizer.dynamics.mapping.task_acceleration_map` (which never forms M⁻¹) on CasADi
symbols and on numbers, at random configurations of Talos (both soles held, 6-D contacts) and
Solo12 (four point feet).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from optimizer.dynamics.mapping import solve_positive_definite, task_acceleration_map
from optimizer.dynamics.quantities import evaluate
from problems.optimization import solo12_problem, talos_problem


@pytest.mark.parametrize("make", [talos_problem, solo12_problem], ids=["talos", "solo12"])
def test_factored_eq12_equals_the_dense_formula(make):
    problem = make()
    robot = problem.robot
    model = robot.model
    q = ca.SX.sym("q", robot.nq)
    x = evaluate(robot, problem.point, q, ca.DM.zeros(robot.nv))
    symbolic = ca.Function("Jp", [q], [task_acceleration_map(x.J, x.M, x.B, x.Jc)])
    rng = np.random.default_rng(7)
    for _ in range(5):
        qi = pin.randomConfiguration(model, problem.lower, problem.upper)
        qi[:3] = rng.uniform(-1, 1, 3)
        numeric = evaluate(robot, problem.point, ca.DM(qi), ca.DM.zeros(robot.nv))
        data = model.createData()
        Minv = pin.computeMinverse(model, data, qi)
        Minv = np.triu(Minv) + np.triu(Minv, 1).T  # pinocchio fills the upper triangle
        J, Jc, B = (np.asarray(m) for m in (numeric.J, numeric.Jc, numeric.B))
        Jf = np.linalg.solve(Jc @ Minv @ Jc.T, Jc @ Minv @ B)
        expected = J @ Minv @ (B - Jc.T @ Jf)
        scale = np.abs(expected).max()
        assert scale > 0
        got_symbolic = np.asarray(symbolic(qi))
        got_numeric = np.asarray(task_acceleration_map(numeric.J, numeric.M, numeric.B, numeric.Jc))
        assert np.abs(got_symbolic - expected).max() <= 1e-9 * scale
        assert np.abs(got_numeric - expected).max() <= 1e-9 * scale


def test_the_ldl_solve_is_a_solve():
    """On a random sparse SPD matrix with a tree's pattern, and densely on MX."""
    rng = np.random.default_rng(2)
    n = 9
    parent = [-1, 0, 1, 1, 3, 0, 5, 6, 6]  # a kinematic tree: A[i, j] ≠ 0 on a root path only
    pattern = np.eye(n, dtype=bool)
    for i in range(n):
        j = parent[i]
        while j >= 0:
            pattern[i, j] = pattern[j, i] = True
            j = parent[j]
    R = rng.normal(size=(n, n))
    A = np.where(pattern, R + R.T, 0.0)
    A += (np.abs(A).sum(axis=1).max() + 1.0) * np.eye(n)  # diagonally dominant: SPD
    b = rng.normal(size=(n, 3))
    np.testing.assert_allclose(np.asarray(solve_positive_definite(ca.DM(A), ca.DM(b))),
                               np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)  # fmt: skip
    M = ca.MX.sym("A", n, n)
    dense = ca.Function("s", [M], [solve_positive_definite(M, ca.DM(b))])
    np.testing.assert_allclose(np.asarray(dense(A)), np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
