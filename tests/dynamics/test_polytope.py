"""The exact acceleration polytope.

Inside eq 18's ellipsoid, vertices the images of the torque box's, against pycapacity, and its
inputs checked (optimizer.dynamics.polytope).
"""

import numpy as np
import pycapacity.robot as capacity
import pytest
from helpers import CASES, random_state, ready_robot, seeds
from hypothesis import given
from hypothesis import strategies as st

from optimizer import (
    AccelerationBounds,
    DimensionError,
    TorqueBounds,
    acceleration_polytope,
    ellipsoid,
    state,
    torque_and_acceleration_region,
)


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


@pytest.mark.parametrize("name, point, axes", CASES)
@given(seed=seeds)
def test_polytope_inside_eq18_ellipsoid(name, point, axes, seed):
    """Every vertex of the exact torque-box image lies inside the eq-18 ellipsoid (Fig 1).

    And the k = 1 normalisation's ellipsoid is √k times smaller.
    """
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
    """The zonotope's vertices are images of torque-box corners.

    And every corner image lies in the polytope (brute force over the 2^k corners).
    """
    s = random_state("planar_quadruped", seed, "middle", "xy")
    Jp, tau = s.mapping.Jp.full(), s.robot.torque_limits
    corners = np.array(np.meshgrid(*[[-1, 1]] * len(tau))).reshape(len(tau), -1).T * tau
    images = corners @ Jp.T
    poly = acceleration_polytope(Jp, tau)
    assert poly.contains(images).all()
    for vertex in poly.vertices:
        assert np.min(np.linalg.norm(images - vertex, axis=1)) < 1e-9


@given(seed=seeds)
def test_torque_and_acceleration_region(seed):
    """The Fig 2–3 region lies in the torque polygon and in the Wq = M/c² ellipse.

    And each boundary point is the region's support point along its direction: no feasible torque
    (box and eq-30 bound, sampled) maps further along it.
    """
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


# 23 -----------------------------------------------------------------------------------------
def test_23_polytope_inputs():
    Jp = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 1.0]])
    with pytest.raises(DimensionError, match="torque_limits"):
        acceleration_polytope(Jp, [np.nan, 1, 1])
    with pytest.raises(DimensionError, match="center"):
        acceleration_polytope(Jp, [1, 1, 1], center=[0, 0, 0])
    with pytest.raises(DimensionError, match="positive"):
        acceleration_polytope(Jp, [1, -1, 1])
    box = acceleration_polytope(Jp, [1, 1, 1])
    assert box.contains(Jp @ np.array([1.0, -1.0, 1.0])).all()
