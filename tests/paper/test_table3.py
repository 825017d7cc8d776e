"""Example II of the paper: Table 3, and its optimum found by the multi-start."""

import numpy as np
import pytest
from helpers import EXPECTED, ready_robot, recheck, tip_position

from optimizer import (
    AccelerationBounds,
    TorqueBounds,
    ellipsoid,
    identity_weighting,
    minimum_torques,
    state,
)
from optimizer.optimize.drivers.multistart import optimize_configuration
from problems.optimization import example2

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


@pytest.mark.parametrize("metric", EXPECTED)
def test_example2_table3(metric):
    value, q, second = EXPECTED[metric]
    problem = example2(metric)
    result = optimize_configuration(problem)
    assert result.success, result.message
    recheck(problem, result)
    assert result.value == pytest.approx(value, abs=1e-3)
    np.testing.assert_allclose(result.q, q, atol=2e-3)
    np.testing.assert_allclose(tip_position(problem, result.q), [0.5, 1.5], atol=1e-8)
    assert np.all(result.q >= problem.lower - 1e-8) and np.all(result.q <= problem.upper + 1e-8)
    if metric == "d1":  # q3 sits on its lower limit
        assert result.q[2] == pytest.approx(-np.pi / 2, abs=1e-8)
    values = [o.value for o in result.optima]
    assert values[0] == pytest.approx(value, abs=1e-3)
    assert any(abs(v - second) < 2e-3 for v in values[1:]), values
    metrics = result.metrics
    assert metrics["d1"] * metrics["tau_norm"] == pytest.approx(np.sqrt(3) / 2, rel=1e-8)
    assert metrics["d2"] * metrics["tau_norm_Minv"] == pytest.approx(1.0, rel=1e-8)
    assert result.iterations > 0 and result.wall_time > 0
