"""The ellipsoid in numbers (eqs 31–35).

Singular states, geometry, minimum torques at a singular configuration, bad inputs
(optimizer.dynamics.ellipsoid).
"""

import numpy as np
import pytest
from helpers import ready_robot, run, strict_json, unit

from optimizer import (
    AccelerationBounds,
    DimensionError,
    SingularError,
    TorqueBounds,
    TorqueWeighting,
    WeightingError,
    dynamic_manipulability,
    minimum_torques,
    state,
)
from optimizer.dynamics.batch import BatchMetric


def test_singular_configuration_gives_zero_length_and_a_flag():
    robot = ready_robot("planar_rrr")
    e = dynamic_manipulability(robot, robot.point("tip", "xy"), [0.0, 0.0, 0.0])
    assert e.singular
    assert e.length([1.0, 0.0]) == 0.0  # stretched along x: no acceleration along x at all
    assert e.volume == 0.0
    assert e.projection([0.0, 1.0]) > 0.0
    assert np.isfinite(e.A).all()


def test_metrics_geometry():
    """D ≤ s along any direction, both equal a radius along an axis; volume = Π radii."""
    robot = ready_robot("planar_rrr")
    e = dynamic_manipulability(robot, robot.point("tip", "xy"), [0.4, 0.8, -0.5])
    for angle in np.linspace(0, np.pi, 7):
        u = unit(angle)
        assert e.length(u) <= e.projection(u) + 1e-12
    axis = e.axes[:, 0]
    assert e.length(axis) == pytest.approx(e.radii[0], rel=1e-12)
    assert e.projection(axis) == pytest.approx(e.radii[0], rel=1e-12)
    assert e.volume == pytest.approx(np.prod(e.radii), rel=1e-12)
    assert e.length(3 * axis) == pytest.approx(e.radii[0], rel=1e-12)  # u needs no unit norm


def test_bad_inputs():
    robot = ready_robot("planar_rrr")
    p = robot.point("tip", "xy")
    e = dynamic_manipulability(robot, p, [0.4, 0.8, -0.5])
    with pytest.raises(DimensionError, match="non-zero"):
        e.length([0.0, 0.0])
    with pytest.raises(DimensionError, match="list of 2 numbers"):
        e.length([1.0, 0.0, 0.0])
    with pytest.raises(WeightingError, match="positive-definite"):
        dynamic_manipulability(robot, p, [0.4, 0.8, -0.5], weighting=TorqueWeighting(-np.eye(3)))
    with pytest.raises(DimensionError, match="3×3"):
        dynamic_manipulability(robot, p, [0.4, 0.8, -0.5], weighting=TorqueWeighting(np.eye(2)))
    with pytest.raises(WeightingError, match="norm"):
        AccelerationBounds(norm=0.0)
    quadruped = ready_robot("planar_quadruped")
    s = state(
        quadruped,
        quadruped.point("middle", "xy"),
        quadruped.random_configuration(np.random.default_rng(0)),
    )
    with pytest.raises(WeightingError, match="rank deficient"):
        minimum_torques(s, [1.0, 0.0], AccelerationBounds())


# 3 ------------------------------------------------------------------------------------------
def test_03_flat_ellipse_has_its_extent_along_its_span():
    robot = ready_robot("planar_rrr")
    e = dynamic_manipulability(robot, robot.point("tip", "xy"), [0.0, 0.0, 0.0])
    assert e.singular
    # Stretched along x, the tip accelerates only along y: Jp = [0; 3 2 1]·M⁻¹ … the ellipse is
    # the segment ±√(uᵀAu) along y, so d(y) = s(y) = √A_yy.
    assert e.length([0, 1]) == pytest.approx(np.sqrt(e.A[1, 1]), rel=1e-9)
    assert e.length([0, 1]) == pytest.approx(4.95, abs=5e-3)
    assert e.length([0, -2]) == pytest.approx(e.length([0, 1]), rel=1e-12)
    assert e.length([1, 0]) == 0.0
    assert e.length([1, 1]) == 0.0
    batch = BatchMetric(robot, robot.point("tip", "xy"), "length")
    assert batch(np.zeros((2, 3)), [0, 1]) == pytest.approx([e.length([0, 1])] * 2, rel=1e-9)


# 4 ------------------------------------------------------------------------------------------
def test_04_minimum_torques_at_a_singular_configuration(capsys):
    robot = ready_robot("planar_rrr")
    s = state(robot, robot.point("tip", "xy"), [0.0, 0.0, 0.0])
    along = minimum_torques(s, [0, 1], TorqueBounds())
    assert np.all(np.isfinite(along.torques))
    # The torques do accelerate the tip by one unit along y, and nothing along x.
    pdd = s.mapping.Jp.full() @ along.torques
    np.testing.assert_allclose(pdd, [0.0, 1.0], atol=1e-9)
    with pytest.raises(SingularError, match="direction"):
        minimum_torques(s, [1, 0], TorqueBounds())
    code, out, _ = run(
        capsys, "metrics", "--robot", "planar_rrr", "--point", "tip", "--axes", "xy",
        "--q", 0, 0, 0, "--direction", 1, 0, "--polytope",
    )  # fmt: skip
    assert code == 0
    data = strict_json(out)
    assert data["length"] == 0.0 and data["minimum_torques"] is None
    assert "not defined" in data["minimum_torques_status"] and data["polytope"] is None


def test_d_is_continuous_up_to_an_exact_singularity():
    """Issue 16: d along y stays continuous toward the RRR's singularity.

    Issue 16: on the planar RRR at q = (0, q2, 0), d along y was 4.1777 down to q2 = 1e-4, 0.0 for
    q2 = 1e-5 … 1e-7 and 4.948 below: a relative tolerance turned a well-determined answer into 0.
    From the eigen-decomposition it is continuous over q2 = 1e-1 … 1e-12, equal to eq 33 by a linear
    solve where A is well conditioned; across the arm it shrinks in proportion to q2; only the
    exactly straight arm is flat (its extent along y, 0 across).
    """
    robot = ready_robot("planar_rrr")
    tip = robot.point("tip", "xy")
    along, across = [], []
    for k in range(1, 13):
        e = dynamic_manipulability(robot, tip, [0.0, 10.0**-k, 0.0])
        assert not e.singular
        along.append(e.length([0.0, 1.0]))
        across.append(e.length([1.0, 0.0]) * 10.0**k)
        if k <= 4:  # well conditioned: eq 33 by a linear solve
            A = e.A
            solved = 1 / np.sqrt(np.linalg.solve(A, [0.0, 1.0])[1])
            assert along[-1] == pytest.approx(solved, rel=1e-9)
    np.testing.assert_allclose(along[3:], along[3], rtol=1e-6)  # 4.1777 from q2 = 1e-4 on
    assert along[3] == pytest.approx(4.1777, abs=1e-4)
    np.testing.assert_allclose(across[3:], across[3], rtol=1e-5)
    straight = dynamic_manipulability(robot, tip, [0.0, 0.0, 0.0])
    assert straight.singular and straight.length([1.0, 0.0]) == 0.0
    assert straight.length([0.0, 1.0]) == pytest.approx(4.948, abs=1e-3)


def test_a_free_bodys_centre_of_mass_has_a_flat_ellipsoid():
    """Issue 16: the CoM of a floating robot without contacts has a flat ellipsoid.

    Issue 16: the CoM of a floating robot without contacts gave radii around 1e-12 and
    ``singular: false`` (rounding noise of Jp = J M⁻¹ B, which is exactly 0 by the momentum
    theorem), minimum torques of 1.6e14, and a 69 s optimisation blaming a target never given.
    """
    from optimizer import Problem, ProblemError, SingularError, optimize_configuration
    from problems import load_robot

    robot = load_robot("a1")
    assert robot.has_floating_base and not robot.contacts
    com = robot.point("com", "xyz")
    q = robot.random_configuration(np.random.default_rng(0))
    e = dynamic_manipulability(robot, com, q)
    assert e.singular and np.all(e.radii == 0.0) and e.volume == 0.0
    assert e.length([0.0, 0.0, 1.0]) == 0.0
    with pytest.raises(SingularError):
        minimum_torques(state(robot, com, q), [0.0, 0.0, 1.0], TorqueBounds())
    problem = Problem(robot, com).maximize_length([0.0, 0.0, 1.0])
    with pytest.raises(ProblemError, match="floating robot without contacts"):
        optimize_configuration(problem, starts=2)
    foot = dynamic_manipulability(robot, robot.point(robot.frames[-1], "xyz"), q)
    assert not foot.singular  # a frame of the same free body can be accelerated
