"""The velocity and force members of the family against pycapacity and closed forms (issue 30).

pycapacity 2.1 (a test oracle) on the same J, M and limits: the ellipsoids' radii and axes to
1e-12, the polytopes' vertices as sets. Its force polytopes' vertices carry its enumeration's own
error (~1e-8, shown below: a half-space misses its plane by that much), so they are compared to
1e-6 and ours are asserted exact to 1e-12 (each vertex on m of its planes). Closed forms: the 2R's
indices, its isotropic configurations, and its force polytope as the image of the torque box
through ``J⁻ᵀ``. Contacts: the restricted inverse against a null-space basis.
"""

import casadi as ca
import numpy as np
import pycapacity.robot as pyc
import pytest

import problems
from optimizer import DynmanipError
from optimizer.dynamics.force_polytope import (
    force_polytope,
    force_polytope_intersection,
    force_polytope_sum,
)
from optimizer.dynamics.kinematic import (
    force_ellipsoid,
    gram_factor,
    inverse_condition,
    minimum_singular_value,
    restricted_inverse,
    velocity_ellipsoid,
    velocity_matrix,
    yoshikawa_index,
)
from optimizer.dynamics.polytope import velocity_polytope
from optimizer.exceptions import DimensionError, LimitError, WeightingError

RNG = np.random.default_rng(30)


def _panda_jacobians(count=4):
    import pinocchio as pin

    robot = problems.load_robot("panda")
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId("panda_hand")
    for _ in range(count):
        q = robot.random_configuration(RNG)
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        yield J, pin.crba(model, data, q), pin.computeGeneralizedGravity(model, data, q)


def _same_set(A, B):
    """The Hausdorff distance between two finite point sets (rows)."""
    d = np.linalg.norm(A[:, None, :] - B[None, :, :], axis=2)
    return max(d.min(axis=1).max(), d.min(axis=0).max())


def _axes_match(ours, theirs):
    """|cos| of each pair of principal axes (sign-free), in the radii's order."""
    return np.abs(np.sum(ours * theirs, axis=0))


def test_velocity_and_force_ellipsoids_are_pycapacitys_to_1e_12_on_panda():
    for J, M, _ in _panda_jacobians():
        dq, tau = RNG.uniform(0.5, 2.5, 7), RNG.uniform(10, 90, 7)
        for ours, theirs in (
            (velocity_ellipsoid(J, dq), pyc.velocity_ellipsoid(J, dq)),
            (force_ellipsoid(J, tau), pyc.force_ellipsoid(J, tau)),
        ):
            order = np.argsort(theirs.radii)[::-1]
            radii, axes = theirs.radii[order], theirs.rotation[:, order]
            np.testing.assert_allclose(ours.radii, radii, rtol=1e-12, atol=1e-12 * radii.max())
            np.testing.assert_allclose(_axes_match(ours.axes, axes), 1.0, atol=1e-12)
        # the acceleration ellipsoid is the paper's (eq 17, Wτ⁻¹ = diag τ²), pycapacity's too
        acc = pyc.acceleration_ellipsoid(J, M, tau)
        A = J @ np.linalg.inv(M) @ np.diag(tau**2) @ np.linalg.inv(M) @ J.T
        np.testing.assert_allclose(np.sort(np.sqrt(np.linalg.eigvalsh(A))), np.sort(acc.radii),
                                   rtol=1e-12)  # fmt: skip


def test_velocity_polytope_is_pycapacitys_on_panda_and_asymmetric_boxes():
    for J, _, _ in _panda_jacobians(3):
        hi = RNG.uniform(0.5, 2.0, 7)
        lo = -RNG.uniform(0.2, 1.5, 7)
        ours = velocity_polytope(J, hi, lo)
        theirs = pyc.velocity_polytope(J, hi, lo)
        scale = np.abs(ours.vertices).max()
        assert len(ours.vertices) == theirs.vertices.shape[1]
        assert _same_set(ours.vertices, theirs.vertices.T) <= 1e-12 * scale
        # every vertex is the image of a corner of the box
        corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(7, -1).T @ J.T
        nearest = [np.linalg.norm(corners - v, axis=1).min() for v in ours.vertices]
        assert max(nearest) <= 1e-12 * scale


def _exact(P, J, lo, hi):
    """Each vertex lies on m of its planes, within its box, to 1e-12 (relative)."""
    values = P.vertices @ J
    scale = max(1.0, np.abs(lo).max(), np.abs(hi).max())
    on = (np.abs(values - lo) <= 1e-12 * scale) | (np.abs(values - hi) <= 1e-12 * scale)
    assert np.all(on.sum(axis=1) >= J.shape[0])
    assert np.all(values >= lo - 1e-12 * scale) and np.all(values <= hi + 1e-12 * scale)


def test_force_polytope_with_gravity_is_pycapacitys_and_exact_on_panda():
    for J, _, g in _panda_jacobians(3):
        tau = np.array([87, 87, 87, 87, 12, 12, 12], dtype=float)
        ours = force_polytope(J, tau, -tau, g)
        theirs = pyc.force_polytope(J, tau, -tau, g)
        assert len(ours.vertices) == theirs.vertices.shape[1]
        assert _same_set(ours.vertices, theirs.vertices.T) <= 1e-6 * np.abs(ours.vertices).max()
        _exact(ours, J, -tau - g, tau - g)
        assert np.all(ours.contains(theirs.vertices.T, tolerance=1e-6))


def test_two_arms_intersection_and_sum_are_pycapacitys():
    for m in (2, 3):
        J1, J2 = RNG.normal(size=(m, 6)), RNG.normal(size=(m, 5))
        t1, t2 = RNG.uniform(5, 40, 6), RNG.uniform(5, 40, 5)
        b1, b2 = RNG.uniform(-1, 1, 6), RNG.uniform(-1, 1, 5)
        inter = force_polytope_intersection(J1, J2, t1, t2, torque_bias1=b1, torque_bias2=b2)
        theirs = pyc.force_polytope_intersection(J1, J2, t1, -t1, t2, -t2, b1, b2)
        scale = np.abs(inter.vertices).max()
        assert _same_set(inter.vertices, theirs.vertices.T) <= 1e-6 * scale
        _exact(inter, np.hstack([J1, J2]), -np.r_[t1, t2] - np.r_[b1, b2],
               np.r_[t1, t2] - np.r_[b1, b2])  # fmt: skip
        total = force_polytope_sum(J1, J2, t1, t2, torque_bias1=b1, torque_bias2=b2)
        theirs = pyc.force_polytope_sum(J1, J2, t1, -t1, t2, -t2, b1, b2)
        assert _same_set(total.vertices, theirs.vertices.T) <= 1e-6 * np.abs(total.vertices).max()
        # each vertex of the sum is a vertex of one plus a vertex of the other
        P1 = force_polytope(J1, t1, None, b1).vertices
        P2 = force_polytope(J2, t2, None, b2).vertices
        sums = (P1[:, None] + P2[None]).reshape(-1, m)
        assert max(np.linalg.norm(sums - v, axis=1).min() for v in total.vertices) <= 1e-12 * scale


def test_the_2r_force_polytope_is_the_torque_box_through_j_inverse_transpose():
    l1, l2, q1, q2 = 1.2, 0.7, 0.4, 1.1
    J = np.array([[-l1 * np.sin(q1) - l2 * np.sin(q1 + q2), -l2 * np.sin(q1 + q2)],
                  [l1 * np.cos(q1) + l2 * np.cos(q1 + q2), l2 * np.cos(q1 + q2)]])  # fmt: skip
    tau = np.array([3.0, 2.0])
    corners = np.array([[a, b] for a in (-3.0, 3.0) for b in (-2.0, 2.0)])
    images = np.linalg.solve(J.T, corners.T).T  # f = J⁻ᵀ τ
    P = force_polytope(J, tau)
    assert _same_set(P.vertices, images) <= 1e-13 * np.abs(images).max()
    a = np.roll(P.vertices, -1, 0) - P.vertices
    b = np.roll(P.vertices, -2, 0) - np.roll(P.vertices, -1, 0)
    assert np.all(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 0)  # counter-clockwise


def _jacobian_2r(l1, l2, q2, q1=0.3):
    return np.array([[-l1 * np.sin(q1) - l2 * np.sin(q1 + q2), -l2 * np.sin(q1 + q2)],
                     [l1 * np.cos(q1) + l2 * np.cos(q1 + q2), l2 * np.cos(q1 + q2)]])  # fmt: skip


def test_the_2r_indices_in_closed_form():
    l1, l2 = 1.3, 0.8
    for q2 in np.linspace(-3.0, 3.0, 13):
        J = _jacobian_2r(l1, l2, q2)
        V = velocity_matrix(ca.DM(J)).full()
        assert float(yoshikawa_index(ca.DM(V))) == pytest.approx(l1 * l2 * abs(np.sin(q2)),
                                                                  rel=1e-12, abs=1e-15)  # fmt: skip
        s = np.linalg.svd(J, compute_uv=False)
        assert minimum_singular_value(J) == pytest.approx(s[-1], rel=1e-14)
        assert inverse_condition(J) == pytest.approx(s[-1] / s[0], rel=1e-14)
    assert minimum_singular_value(_jacobian_2r(l1, l2, 0.0)) == pytest.approx(0.0, abs=1e-15)
    assert inverse_condition(_jacobian_2r(l1, l2, 0.0)) == 0.0  # defined at the singularity


def test_a_2r_with_l1_sqrt2_l2_is_isotropic_at_q2_3pi_4():
    """J Jᵀ = c I needs l1 = √2 l2 and cos q2 = −1/√2 (Salisbury and Craig 1982)."""
    for q2 in (3 * np.pi / 4, -3 * np.pi / 4):
        J = _jacobian_2r(np.sqrt(2.0), 1.0, q2, q1=0.7)
        assert inverse_condition(J) == pytest.approx(1.0, abs=1e-14)
    assert inverse_condition(_jacobian_2r(np.sqrt(2.0), 1.0, np.pi / 2)) < 0.5


def test_contacts_are_held_by_the_restricted_inverse():
    J, Jc = RNG.normal(size=(3, 8)), RNG.normal(size=(2, 8))
    W = RNG.normal(size=(8, 8))
    W = W @ W.T + 8 * np.eye(8)
    P = restricted_inverse(ca.DM(np.linalg.inv(W)), ca.DM(Jc)).full()
    np.testing.assert_allclose(Jc @ P, 0.0, atol=1e-12)  # no motion against the contacts
    F = gram_factor(J, Jc, W)  # by a null-space basis instead
    V = velocity_matrix(ca.DM(J), ca.DM(np.linalg.inv(W)), ca.DM(Jc)).full()
    np.testing.assert_allclose(F @ F.T, V, rtol=1e-12, atol=1e-12)
    E = velocity_ellipsoid(J, weighting=W, contacts=Jc)
    np.testing.assert_allclose(E.A, V, rtol=1e-12, atol=1e-13)


def test_bad_inputs_are_typed_errors_naming_the_field():
    J = RNG.normal(size=(3, 7))
    for bad in ([1.0] * 6 + [0.0], [1.0] * 6 + [-2.0], [1.0] * 6 + [float("nan")]):
        with pytest.raises(LimitError, match=r"velocity_limits\[6\]: joint 6"):
            velocity_ellipsoid(J, bad)
        with pytest.raises(LimitError, match=r"torque_limits\[6\]: joint 6"):
            force_ellipsoid(J, bad)
    with pytest.raises(LimitError, match=r"velocity_max\[2\]"):
        velocity_polytope(J, [1.0, 1.0, float("nan"), 1, 1, 1, 1])
    with pytest.raises(LimitError, match=r"torque_max\[0\]"):
        force_polytope(J, [0.0, 1, 1, 1, 1, 1, 1])
    not_spd = np.eye(7)
    not_spd[0, 0] = -1.0
    with pytest.raises(WeightingError, match="weighting: give a positive-definite matrix"):
        velocity_ellipsoid(J, weighting=not_spd)
    with pytest.raises(WeightingError, match="weighting: give a symmetric matrix"):
        velocity_ellipsoid(J, weighting=np.triu(np.ones((7, 7))) + 7 * np.eye(7))
    with pytest.raises(DimensionError, match="J: the force ellipsoid is unbounded"):
        force_ellipsoid(np.vstack([J[:2], J[:1]]), np.ones(7))
    with pytest.raises(DimensionError, match="J: force polytopes are computed for 2-D and 3-D"):
        force_polytope(RNG.normal(size=(4, 7)), np.ones(7))
    with pytest.raises(DimensionError, match="torque box cannot hold the bias"):
        force_polytope(J, np.ones(7), None, np.full(7, 2.0))
    with pytest.raises(DimensionError, match="J2: give a 3×n array"):
        force_polytope_sum(J, RNG.normal(size=(2, 5)), np.ones(7), np.ones(5))
    with pytest.raises(WeightingError, match="M: the inertia"):
        gram_factor(J, None, np.zeros((7, 7)))
    assert issubclass(LimitError, DynmanipError)


def test_jacobi_eigenvalues_match_lapack_also_where_they_meet():
    from optimizer.dynamics.eigen import symmetric_eigenvalues

    for m in (2, 3, 6):
        G = ca.SX.sym("G", m, m)
        f = ca.Function("eig", [G], [symmetric_eigenvalues(G)])
        Q, _ = np.linalg.qr(RNG.normal(size=(m, m)))
        cases = [RNG.normal(size=(m, 9)) for _ in range(20)]
        cases = [J @ J.T for J in cases] + [2.0 * np.eye(m), np.zeros((m, m)),
                                            Q @ np.diag([1.0] * (m - 1) + [0.0]) @ Q.T]  # fmt: skip
        for S in cases:
            ours = np.sort(np.asarray(f(S)).ravel())
            assert np.all(np.isfinite(ours))
            scale = max(1.0, np.abs(S).max())
            np.testing.assert_allclose(ours, np.linalg.eigvalsh(S), rtol=0, atol=1e-14 * scale)


def test_batch_ellipsoids_are_pycapacitys_on_panda_and_hold_contacts():
    import pinocchio as pin

    from optimizer import Contact
    from optimizer.dynamics.batch_ellipsoid import BatchEllipsoid

    robot = problems.load_robot("panda")
    point = robot.point("panda_hand", "xyz")
    Q = robot.random_configurations(np.random.default_rng(8), 40)
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId("panda_hand")
    dq, tau = np.asarray(model.velocityLimit), robot.torque_limits
    cases = (("velocity", dq, lambda J: pyc.velocity_ellipsoid(J, dq)),
             ("force", tau, lambda J: pyc.force_ellipsoid(J, tau)))  # fmt: skip
    for family, limits, oracle in cases:
        radii, axes = BatchEllipsoid(robot, point, family, limits)(Q)
        for i, q in enumerate(Q):
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
            theirs = oracle(J)
            order = np.argsort(theirs.radii)[::-1]
            np.testing.assert_allclose(radii[i], theirs.radii[order], rtol=1e-12)
            np.testing.assert_allclose(_axes_match(axes[i], theirs.rotation[:, order]), 1.0,
                                       atol=1e-10)  # fmt: skip
    quadruped = problems.planar_quadruped(torque_limit=30.0, gravity=True)
    quadruped = quadruped.with_contacts([Contact.planar(f"foot_{s}") for s in ("left", "right")])
    middle = quadruped.point("middle", "xy")
    Q = quadruped.random_configurations(np.random.default_rng(9), 10)
    radii, _ = BatchEllipsoid(quadruped, middle, "velocity")(Q)
    from optimizer import Problem
    from optimizer.objectives.oracle import numeric_quantities

    problem = Problem(quadruped, middle)
    for i, q in enumerate(Q):
        x, _ = numeric_quantities(problem, q)
        e = velocity_ellipsoid(x.J.full(), contacts=x.Jc.full())
        np.testing.assert_allclose(radii[i], e.radii, rtol=1e-10, atol=1e-12)
    with pytest.raises(DimensionError, match="family: the force ellipsoid needs"):
        BatchEllipsoid(quadruped, middle, "force")
    with pytest.raises(DimensionError, match="family: give one of"):
        BatchEllipsoid(robot, point, "speed")
    with pytest.raises(LimitError, match=r"limits\[3\]: joint 3"):
        BatchEllipsoid(robot, point, "velocity", [1, 1, 1, 0, 1, 1, 1])
