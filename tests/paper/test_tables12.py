"""Example I of the paper: Tables 1 and 2 (identity torque and acceleration bounds)."""

import numpy as np
import pytest
from helpers import CASES, directions, random_state, seeds, unit
from hypothesis import given

from optimizer import (
    AccelerationBounds,
    TorqueBounds,
    TorqueWeighting,
    ellipsoid,
    identity_weighting,
    minimum_torques,
)


@given(seed=seeds, angle=directions)
def test_table1_identity_torque_bounds(seed, angle):
    """d1 · ‖τ‖ = √k τmax for equal limits (Table 1), ‖τ‖ with Wτ = I."""
    s = random_state("planar_rrr", seed, "tip", "xy")
    u = unit(angle)
    d1 = ellipsoid(s, TorqueBounds()).length(u)
    tau = minimum_torques(s, u, identity_weighting(s.robot))
    assert d1 * tau.norm == pytest.approx(np.sqrt(3) * 0.5, rel=1e-9)


@pytest.mark.parametrize(
    "name, point, axes", [("planar_rrr", "tip", "xy"), ("panda", "panda_hand", "xyz")]
)
@given(seed=seeds, angle=directions)
def test_table2_identity_acceleration_bounds(name, point, axes, seed, angle):
    """d2 · ‖τ‖_M⁻¹ = 1 (Table 2) with Wq = M (Wτ = Jqᵀ M Jq = M⁻¹ here)."""
    s = random_state(name, seed, point, axes)
    u = unit(angle, len(axes))
    d2 = ellipsoid(s, AccelerationBounds()).length(u)
    tau = minimum_torques(s, u, AccelerationBounds())
    assert d2 * tau.norm == pytest.approx(1.0, rel=1e-8)
    Minv = s.quantities.Minv.full()
    assert tau.norm == pytest.approx(np.sqrt(tau.torques @ Minv @ tau.torques), rel=1e-8)


@pytest.mark.parametrize("name, point, axes", CASES[:3])
@given(seed=seeds, angle=directions)
def test_table1_identity_unequal_limits(name, point, axes, seed, angle):
    """With unequal limits the Table 1 duality reads d1 · ‖τ‖_W = √k for W = diag(1/τ²_max)."""
    s = random_state(name, seed, point, axes)
    u = unit(angle, len(axes))
    d1 = ellipsoid(s, TorqueBounds()).length(u)
    W = TorqueWeighting(np.diag(1.0 / s.robot.torque_limits**2))
    assert d1 * minimum_torques(s, u, W).norm == pytest.approx(np.sqrt(s.robot.k), rel=1e-8)
