"""Example II of the paper (§5.2, Table 3) at its two optimal configurations, direction 60°.

The paper's own Table 3 is not self-consistent: its ‖τ‖_M⁻¹ column (0.63 bottom, 0.32 top)
contradicts d2 = 1/‖τ‖_M⁻¹ (the maths gives 0.6407 and 0.5625), and the first component of its
q̈_top lost its sign. These tests assert what the maths gives."""

import numpy as np
import pytest
from conftest import ready_robot

from optimizer import (
    AccelerationBounds,
    TorqueBounds,
    ellipsoid,
    identity_weighting,
    minimum_torques,
    state,
)

U = [np.cos(np.pi / 3), np.sin(np.pi / 3)]
CASES = {
    # q: (d1, d2, ‖τ‖, ‖τ‖_M⁻¹, M⁻¹τ)
    "bottom": (
        (2.325626, -0.963109, -np.pi / 2),
        3.1755,
        1.5608,
        0.2727,
        0.6407,
        (0.527, -1.138, 1.994),
    ),
    "top": (
        (0.027659, 1.190008, 1.360542),
        1.7976,
        1.7778,
        0.4818,
        0.5625,
        (-0.119, 0.228, -1.230),
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_table3(case):
    q, d1, d2, tau_norm, tau_norm_minv, qdd = CASES[case]
    robot = ready_robot("planar_rrr")
    s = state(robot, robot.point("tip", "xy"), q)
    np.testing.assert_allclose(s.quantities.position.full().ravel(), [0.5, 1.5], atol=1e-5)
    assert ellipsoid(s, TorqueBounds()).length(U) == pytest.approx(d1, abs=0.005)
    assert ellipsoid(s, AccelerationBounds()).length(U) == pytest.approx(d2, abs=0.005)
    plain = minimum_torques(s, U, identity_weighting(robot))
    assert plain.norm == pytest.approx(tau_norm, abs=0.005)
    np.testing.assert_allclose(plain.joint_accelerations, qdd, atol=0.005)
    assert np.linalg.norm(plain.torques) == pytest.approx(plain.norm, rel=1e-12)
    gauss = minimum_torques(s, U, AccelerationBounds())
    assert gauss.norm == pytest.approx(tau_norm_minv, abs=0.005)
    M_inv = s.quantities.Minv.full()
    assert gauss.norm == pytest.approx(np.sqrt(gauss.torques @ M_inv @ gauss.torques), rel=1e-12)
