"""Weightings (section 3).

Eq 27 invariant to the factorisation, Gauss's inequality (optimizer.dynamics.weighting).
"""

import casadi as ca
import numpy as np
import pytest
from helpers import random_state, ready_robot, seeds
from hypothesis import given
from hypothesis import strategies as st

from optimizer import (
    AccelerationBounds,
    Robot,
    ellipsoid,
    state,
)
from optimizer.dynamics.metrics import reduced_manipulability_matrix
from optimizer.dynamics.weighting import full_rank_factorization


@given(seed=seeds, data=st.data())
def test_eq27_invariant_to_factorization(seed, data):
    """Appendix II: any full-rank factorization Jq = (Jqc R)(R⁻¹ Jqr) gives the same A."""
    s = random_state("planar_quadruped", seed, "middle", "xy")
    Jq = s.mapping.Jq.full()
    Jqc, Jqr = full_rank_factorization(Jq)
    assert Jqc.shape[1] == 3 < s.robot.k  # contacts make Jq lose rank (7 dof, 4 held coords)
    np.testing.assert_allclose(Jqc @ Jqr, Jq, atol=1e-10 * np.abs(Jq).max())
    rng = np.random.default_rng(data.draw(seeds))
    # Any full-rank R; built well conditioned (singular values in [0.5, 2]) so that rounding,
    # amplified by cond(R)², stays far below the tolerance.
    U_, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V_, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R = U_ @ np.diag(rng.uniform(0.5, 2.0, 3)) @ V_
    J, M = s.quantities.J.full(), s.quantities.M.full()
    A = reduced_manipulability_matrix(ca.DM(J), ca.DM(Jqc), ca.DM(M)).full()
    A_R = reduced_manipulability_matrix(ca.DM(J), ca.DM(Jqc @ R), ca.DM(M)).full()
    np.testing.assert_allclose(A_R, A, rtol=1e-9, atol=1e-12 * np.abs(A).max())
    np.testing.assert_allclose(ellipsoid(s, AccelerationBounds()).A, A, rtol=1e-9)


@pytest.mark.parametrize(
    "name, point, axes", [("planar_quadruped", "middle", "xy"), ("planar_rrr", "tip", "xy")]
)
@given(seed=seeds, data=st.data())
def test_gauss_inequality(name, point, axes, seed, data):
    """Eq 30 / Appendix III with gravity and velocity on.

    For every torque, (q̈ − q̈u)ᵀ M (q̈ − q̈u) ≥ τᵀ Jqᵀ M Jq τ.
    """
    base = ready_robot(name)
    robot = Robot(
        base.model,
        actuated=base.actuated,
        torque_limits=base.torque_limits,
        gravity=[0.0, -9.81, 0.0],
        contacts=base.contacts,
    )
    rng = np.random.default_rng(seed)
    s = state(
        robot, robot.point(point, axes), robot.random_configuration(rng), rng.normal(size=robot.nv)
    )
    M, Minv, h = (x.full() for x in (s.quantities.M, s.quantities.Minv, s.quantities.h))
    Jq, qdd_vg = s.mapping.Jq.full(), s.mapping.qdd_vg.full().ravel()
    for _ in range(5):
        tau = rng.normal(size=robot.k) * data.draw(st.floats(0.01, 100))
        qdd = Jq @ tau + qdd_vg  # eq 7
        qdd_u = -Minv @ h.ravel()  # eq 28
        lhs = (qdd - qdd_u) @ M @ (qdd - qdd_u)
        rhs = tau @ Jq.T @ M @ Jq @ tau
        assert lhs >= rhs - 1e-9 * max(1.0, lhs)


def test_a_joint_acceleration_map_that_is_not_finite_is_a_typed_error():
    """Issue 16: an SVD that does not converge is a typed error.

    Issue 16: ``numpy.linalg.LinAlgError: SVD did not converge`` reached the caller of an
    ``AccelerationBounds`` problem whose held contacts were rank deficient at the reference (the map
    Jq had NaN entries).
    """
    from optimizer import SingularError
    from optimizer.dynamics.weighting import full_rank_factorization

    with pytest.raises(SingularError, match="Jq"):
        full_rank_factorization(np.array([[np.nan, 1.0], [0.0, 1.0]]))
    Jqc, Jqr = full_rank_factorization(np.array([[1.0, 2.0], [2.0, 4.0]]))  # rank 1
    np.testing.assert_allclose(Jqc @ Jqr, [[1.0, 2.0], [2.0, 4.0]], atol=1e-12)
    assert Jqr.shape == (1, 2)
