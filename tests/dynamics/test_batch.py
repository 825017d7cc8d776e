"""The compiled batch metric against the numeric core, and the rows it refuses.

Module under test: ``optimizer.dynamics.batch``.
"""

import numpy as np
import pytest
from helpers import ready_robot

from optimizer import (
    AccelerationBounds,
    DimensionError,
    TorqueBounds,
    ellipsoid,
    identity_weighting,
    minimum_torques,
    state,
)
from optimizer.dynamics.batch import METRICS, BatchMetric

CASES = [
    ("planar_rrr", "tip", "xy", [0.5, 0.8]),
    ("panda", "panda_hand", "xyz", [0.3, -0.2, 0.9]),
    ("planar_quadruped", "middle", "xy", [1.0, 0.4]),
]


def core_value(robot, point, q, u, metric, weighting):
    s = state(robot, point, q)
    if metric == "torque_norm":
        return minimum_torques(s, u, identity_weighting(robot)).norm
    e = ellipsoid(s, weighting)
    return (
        {"length": e.length, "projection": e.projection}[metric](u)
        if metric != "volume"
        else e.volume
    )


@pytest.mark.parametrize("name, frame, axes, u", CASES)
@pytest.mark.parametrize("metric", METRICS)
def test_batch_equals_core(name, frame, axes, u, metric):
    robot = ready_robot(name)
    point = robot.point(frame, axes)
    rng = np.random.default_rng(3)
    Q = np.array([robot.random_configuration(rng) for _ in range(40)])
    weightings = [TorqueBounds()]
    if not robot.contacts:
        weightings.append(AccelerationBounds())
    for weighting in weightings:
        values = BatchMetric(robot, point, metric, weighting)(Q, u)
        core = np.array([core_value(robot, point, q, u, metric, weighting) for q in Q])
        np.testing.assert_allclose(values, core, rtol=1e-12, atol=1e-12 * np.abs(core).max())


def test_batch_per_configuration_directions_and_errors():
    robot = ready_robot("planar_rrr")
    point = robot.point("tip", "xy")
    d = BatchMetric(robot, point, "length")
    rng = np.random.default_rng(1)
    Q = np.array([robot.random_configuration(rng) for _ in range(10)])
    U = rng.normal(size=(10, 2))
    np.testing.assert_allclose(
        d(Q, U), [d(q[None], u)[0] for q, u in zip(Q, U, strict=True)], rtol=1e-15
    )
    assert d(np.zeros((1, 3)), [1.0, 0.0])[0] == 0.0  # singular: d = 0, no NaN
    with pytest.raises(DimensionError, match="n×3 array"):
        d(np.zeros((2, 2)), [1.0, 0.0])
    with pytest.raises(DimensionError, match="list of 2 numbers"):
        d(Q, [1.0, 0.0, 0.0])
    with pytest.raises(DimensionError, match="non-zero"):
        d(Q, [0.0, 0.0])
    with pytest.raises(DimensionError, match="unknown metric"):
        BatchMetric(robot, point, "speed")


# 8 ------------------------------------------------------------------------------------------
def test_08_batch_refuses_bad_rows():
    robot = ready_robot("planar_rrr")
    d = BatchMetric(robot, robot.point("tip", "xy"), "length")
    Q = np.full((3, 3), 0.3)
    for bad in (np.nan, np.inf):
        Q[1, 1] = bad
        with pytest.raises(DimensionError, match=r"configurations: .*\[4\]"):
            d(Q, [1, 0])
    with pytest.raises(DimensionError, match="direction"):
        d(np.zeros((1, 3)) + 0.3, [np.inf, 0])
    with pytest.raises(DimensionError, match="configurations"):
        d(np.zeros((2, 3, 3)), [1, 0])
    with pytest.raises(DimensionError, match="real numbers"):
        d(np.zeros((2, 3)) + 1j, [1, 0])


@pytest.mark.parametrize("name, frame, axes, u", CASES)
def test_batch_indices_equal_the_svd_of_numeric_pinocchios_jacobian(name, frame, axes, u):
    """Each index of the family, batched, against the objectives' SVD oracle (issue 30)."""
    from optimizer import Problem
    from optimizer.dynamics.batch import INDICES

    robot = ready_robot(name)
    point = robot.point(frame, axes)
    rng = np.random.default_rng(4)
    Q = np.array([robot.random_configuration(rng) for _ in range(30)])
    for metric in INDICES:
        problem = Problem(robot, point).maximize(metric)
        oracle = np.array([problem.objective.spec.numeric(problem, q, np.zeros((len(axes), 1)))
                           for q in Q])  # fmt: skip
        values = BatchMetric(robot, point, metric)(Q)
        np.testing.assert_allclose(values, oracle, rtol=1e-9, atol=1e-12 * oracle.max())
        assert np.all(np.isfinite(values))
