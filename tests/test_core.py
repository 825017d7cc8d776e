"""Identities and theorems of the paper as property tests on the ready robots."""

import casadi as ca
import numpy as np
import pytest
from conftest import ready_robot
from hypothesis import given
from hypothesis import strategies as st

from optimizer import (
    AccelerationBounds,
    DimensionError,
    Robot,
    TorqueBounds,
    TorqueWeighting,
    WeightingError,
    acceleration_polytope,
    dynamic_manipulability,
    ellipsoid,
    identity_weighting,
    manipulability_function,
    minimum_torques,
    state,
    torque_and_acceleration_region,
)
from optimizer.dynamics.metrics import reduced_manipulability_matrix
from optimizer.dynamics.weighting import full_rank_factorization

seeds = st.integers(min_value=0, max_value=2**32 - 1)
directions = st.floats(min_value=0, max_value=2 * np.pi)


def random_state(name, seed, point, axes, velocity=False):
    robot = ready_robot(name)
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    v = rng.normal(size=robot.nv) if velocity else None
    return state(robot, robot.point(point, axes), q, v)


def unit(angle, m=2):
    u = np.zeros(m)
    u[:2] = [np.cos(angle), np.sin(angle)]
    return u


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


CASES = [
    ("planar_rrr", "tip", "xy"),
    ("planar_quadruped", "middle", "xy"),
    ("panda", "panda_hand", "xyz"),
    ("talos", "com", "xyz"),
]


@pytest.mark.parametrize("name, point, axes", CASES)
@given(seed=seeds)
def test_polytope_inside_eq18_ellipsoid(name, point, axes, seed):
    """Every vertex of the exact torque-box image lies inside the eq-18 ellipsoid (Fig 1), and
    the k = 1 normalisation's ellipsoid is √k times smaller."""
    s = random_state(name, seed, point, axes, velocity=True)
    e = ellipsoid(s, TorqueBounds())
    limits = s.robot.torque_limits
    poly = acceleration_polytope(s.mapping.Jp.full(), limits, e.center)
    assert e.contains(poly.vertices, tolerance=1e-8).all()
    assert poly.contains(e.center[None, :]).all()
    old = ellipsoid(s, TorqueBounds(per_actuator=False))
    np.testing.assert_allclose(old.radii * np.sqrt(s.robot.k), e.radii, rtol=1e-9)


@given(seed=seeds)
def test_polytope_vertices_are_torque_box_images(seed):
    """The zonotope's vertices are images of torque-box corners, and every corner image lies in
    the polytope (brute force over the 2^k corners)."""
    s = random_state("planar_quadruped", seed, "middle", "xy")
    Jp, tau = s.mapping.Jp.full(), s.robot.torque_limits
    corners = np.array(np.meshgrid(*[[-1, 1]] * len(tau))).reshape(len(tau), -1).T * tau
    images = corners @ Jp.T
    poly = acceleration_polytope(Jp, tau)
    assert poly.contains(images).all()
    for vertex in poly.vertices:
        assert np.min(np.linalg.norm(images - vertex, axis=1)) < 1e-9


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
    """Eq 30 / Appendix III with gravity and velocity on: for every torque,
    (q̈ − q̈u)ᵀ M (q̈ − q̈u) ≥ τᵀ Jqᵀ M Jq τ."""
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
    """The optimiser's symbolic A(q), centre and position equal the numeric ones to 1e-9; for
    rank-deficient acceleration bounds through Jqc = Jq V anchored at a nearby configuration."""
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


def test_singular_configuration_gives_zero_length_and_a_flag():
    robot = ready_robot("planar_rrr")
    e = dynamic_manipulability(robot, robot.point("tip", "xy"), [0.0, 0.0, 0.0])
    assert e.singular
    assert e.length([1.0, 0.0]) == 0.0  # stretched along x: no acceleration along x at all
    assert e.volume == 0.0
    assert e.projection([0.0, 1.0]) > 0.0
    assert np.isfinite(e.A).all()


def test_metrics_geometry():
    """d ≤ s along any direction, both equal a radius along an axis; volume = Π radii."""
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


@pytest.mark.parametrize("name, point, axes", CASES[:3])
@given(seed=seeds, angle=directions)
def test_table1_identity_unequal_limits(name, point, axes, seed, angle):
    """With unequal limits the Table 1 duality reads d1 · ‖τ‖_W = √k for W = diag(1/τ²_max)."""
    s = random_state(name, seed, point, axes)
    u = unit(angle, len(axes))
    d1 = ellipsoid(s, TorqueBounds()).length(u)
    W = TorqueWeighting(np.diag(1.0 / s.robot.torque_limits**2))
    assert d1 * minimum_torques(s, u, W).norm == pytest.approx(np.sqrt(s.robot.k), rel=1e-8)


@given(seed=seeds)
def test_torque_and_acceleration_region(seed):
    """The Fig 2–3 region lies in the torque polygon and in the Wq = M/c² ellipse, and each
    boundary point is the region's support point along its direction: no feasible torque (box
    and eq-30 bound, sampled) maps further along it."""
    s = random_state("planar_quadruped", seed, "middle", "xy")
    Jp, Jq, M = s.mapping.Jp.full(), s.mapping.Jq.full(), s.quantities.M.full()
    limits = s.robot.torque_limits
    poly = acceleration_polytope(Jp, limits)
    rng = np.random.default_rng(seed)
    taus = rng.uniform(-1, 1, size=(20000, len(limits))) * limits
    H = Jq.T @ M @ Jq
    angles = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    normals = np.column_stack([np.cos(angles), np.sin(angles)])
    for c in (1.0, 3.0):
        region = torque_and_acceleration_region(Jp, limits, Jq, M, norm=c, directions=48)
        e = ellipsoid(s, AccelerationBounds(norm=c))
        assert poly.contains(region, tolerance=1e-6).all()
        assert e.contains(region, tolerance=1e-6).all()
        feasible = taus[np.einsum("ij,jk,ik->i", taus, H, taus) <= c**2] @ Jp.T
        assert len(feasible) > 10
        support = np.einsum("ij,ij->i", normals, region)
        scale = np.abs(region).max()
        assert np.all((feasible @ normals.T).max(axis=0) <= support + 1e-6 * scale)
