"""Cross-check against a peer: pycapacity's acceleration ellipsoid and polytope on Panda equal ours
with the k = 1 normalisation (pycapacity bounds ‖diag(τmax)⁻¹ τ‖ ≤ 1) and the exact torque box."""

import numpy as np
import pycapacity.robot as capacity
from conftest import ready_robot
from hypothesis import given
from hypothesis import strategies as st

from optimizer import TorqueBounds, acceleration_polytope, ellipsoid, state


@given(seed=st.integers(0, 2**32 - 1))
def test_panda_matches_pycapacity(seed):
    robot = ready_robot("panda")
    q = robot.random_configuration(np.random.default_rng(seed))
    s = state(robot, robot.point("panda_hand", "xyz"), q)
    J, M = s.quantities.J.full(), s.quantities.M.full()
    tau = robot.torque_limits

    ours = ellipsoid(s, TorqueBounds(per_actuator=False))
    theirs = capacity.acceleration_ellipsoid(J, M, tau)
    A_theirs = theirs.rotation @ np.diag(theirs.radii**2) @ theirs.rotation.T
    np.testing.assert_allclose(ours.A, A_theirs, rtol=1e-7, atol=1e-9 * np.abs(ours.A).max())
    np.testing.assert_allclose(ours.radii, np.sort(theirs.radii)[::-1], rtol=1e-7)

    poly = acceleration_polytope(s.mapping.Jp.full(), tau)
    peer = capacity.acceleration_polytope(J, M, tau, -tau).vertices.T
    scale = np.abs(peer).max()
    # Same vertex sets: each of theirs is one of ours and vice versa.
    for a, b in ((peer, poly.vertices), (poly.vertices, peer)):
        gaps = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2).min(axis=1)
        assert gaps.max() <= 1e-6 * scale
