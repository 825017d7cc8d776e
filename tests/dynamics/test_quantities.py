"""The symbolic quantities and mapping (eqs 1–13) equal the numeric ones, on random states."""

import numpy as np
import pytest
from helpers import ready_robot, seeds
from hypothesis import given

from optimizer import (
    AccelerationBounds,
    TorqueBounds,
    ellipsoid,
    manipulability_function,
    state,
)

SYMBOLIC_CASES = [
    ("planar_rrr", "tip", "xy", TorqueBounds()),
    ("planar_rrr", "tip", "xy", AccelerationBounds()),
    ("planar_quadruped", "middle", "xy", TorqueBounds()),
    ("planar_quadruped", "middle", "xy", AccelerationBounds(norm=2.0)),
    ("panda", "panda_hand", "xyz", AccelerationBounds()),
    ("solo12", "com", "xyz", TorqueBounds()),
]


@pytest.mark.parametrize("name, point, axes, weighting", SYMBOLIC_CASES)
@given(seed=seeds)
def test_symbolic_equals_numeric(name, point, axes, weighting, seed):
    """The optimiser's symbolic A(q), centre and position equal the numeric ones to 1e-9.

    For rank-deficient acceleration bounds through Jqc = Jq V anchored at a nearby configuration.
    """
    robot = ready_robot(name)
    rng = np.random.default_rng(seed)
    p = robot.point(point, axes)
    q = robot.random_configuration(rng)
    v = rng.normal(size=robot.nv)
    s = state(robot, p, q, v)
    reduction = None
    if isinstance(weighting, AccelerationBounds):
        reduction = weighting.reduction(s.mapping.Jq.full())
    A, center, position = manipulability_function(robot, p, weighting, reduction)(q, v)
    e = ellipsoid(s, weighting)
    scale = np.abs(e.A).max()
    np.testing.assert_allclose(A.full(), e.A, atol=1e-9 * scale)
    np.testing.assert_allclose(
        center.full().ravel(), e.center, atol=1e-9 * max(1.0, np.abs(e.center).max())
    )
    np.testing.assert_allclose(
        position.full().ravel(), s.quantities.position.full().ravel(), atol=1e-12
    )
