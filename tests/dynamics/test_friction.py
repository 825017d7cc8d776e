"""Friction-cone contacts: the exact feasible accelerations and the capability.

The bilateral limit (the torque box's zonotope), containment and monotonicity in μ, the theorem
c = μ g, the sole's closed-form cone against its corner forces, and independent oracles
(exact rational cdd vertex enumeration, support functions by scipy's HiGHS).
"""

import itertools

import numpy as np
import pinocchio as pin
import pytest
from helpers import exact_vertices, ready_robot, scipy_capability, scipy_supports
from scipy.optimize import linprog

import problems
from optimizer import Contact, DimensionError, ModelError, acceleration_polytope, state
from optimizer.dynamics.capability import capability, feasible_accelerations, torque_set
from optimizer.dynamics.friction import point_cone, sole_cone
from problems.optimization import SOLO12_STANDING

FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]


def solo12(mu=None, **kw):
    robot = ready_robot("solo12")
    return (
        robot if mu is None else robot.with_contacts([Contact.point(f, mu=mu, **kw) for f in FEET])
    )


def quadruped(mu=None, **kw):
    robot = problems.planar_quadruped(**kw)
    if mu is None:
        return robot
    return robot.with_contacts([Contact.planar(f"foot_{s}", mu=mu) for s in ("left", "right")])


def solo_stance(rng=None):
    q = pin.neutral(ready_robot("solo12").model)
    q[2] = 0.24
    legs = np.array([0.0, 0.8, -1.6] * 4)
    if rng is not None:
        legs = legs + rng.uniform(-0.3, 0.3, 12)
    q[7:] = legs
    return q


def quadruped_stance(rng=None):
    if rng is None:
        return problems.quadruped_configuration(120.0, 150.0)
    return problems.quadruped_configuration(rng.uniform(95, 135), rng.uniform(110, 160))


def supports(vertices, W):
    return (W @ np.asarray(vertices).T).max(axis=1)


def directions(m, n=300, seed=0):
    W = np.random.default_rng(seed).normal(size=(n, m))
    return W / np.linalg.norm(W, axis=1, keepdims=True)


# -- the contact model --------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: Contact.point("f", mu=0.0), "mu"),
        (lambda: Contact.point("f", mu=-0.5), "mu"),
        (lambda: Contact.point("f", mu=float("nan")), "mu"),
        (lambda: Contact.point("f", mu=0.5, normal=(0, 0, 0)), "normal"),
        (lambda: Contact.point("f", normal=(0, 0, 1)), "normal"),
        (lambda: Contact.point("f", fmin=2.0), "fmin"),
        (lambda: Contact.point("f", mu=0.5, fmin=-1.0), "fmin"),
        (lambda: Contact.point("f", mu=0.5, edges=2), "edges"),
        (lambda: Contact.surface("f", mu=0.5, sole=(0.0, 0.1)), "sole"),
        (lambda: Contact.surface("f", mu=0.5), "sole"),
        (lambda: Contact.surface("f", sole=(0.2, 0.1)), "sole"),
        (lambda: Contact("f", "xz", mu=0.5, sole=(0.2, 0.1)), "sole"),
        (lambda: Contact("f", "x", mu=0.5), "mu"),
    ],
)
def test_bad_friction_values_are_typed_errors_naming_the_field(make, field):
    with pytest.raises(ModelError) as error:
        make()
    assert str(error.value).startswith(f"{field}:")


def test_bilateral_stays_the_default_and_friction_changes_the_robot_key():
    assert not Contact.point("f").friction
    assert Contact.point("f") == Contact("f", "xyz")
    robot = solo12()
    assert all(not c.friction for c in robot.contacts)
    assert solo12(0.5).key != robot.key != solo12(0.6).key


def test_pyramid_edges_lie_on_its_facets_and_inside_the_coulomb_cone():
    for edges in (3, 4, 7):
        contact = Contact.point("f", mu=0.7, normal=(0.2, -0.1, 1.0), edges=edges)
        C, _ = point_cone(contact)
        n = np.array(contact.normal)
        t1 = np.array([1.0, 0, 0]) - n[0] * n
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        for i in range(edges):
            theta = 2 * np.pi * i / edges
            edge = n + 0.7 * (np.cos(theta) * t1 + np.sin(theta) * t2)
            values = C[:-1] @ edge
            assert values.max() <= 1e-12  # inside every facet
            assert np.sum(np.abs(values) <= 1e-12) == 2  # on the two facets beside it


def test_sole_cone_is_the_span_of_its_corner_forces():
    """The closed-form wrench cone equals what corner forces in their pyramids produce (an LP)."""
    contact = Contact.surface("f", mu=0.6, sole=(0.24, 0.1))
    H, _ = sole_cone(contact)
    X, Y, mu = 0.12, 0.05, 0.6
    corners = [np.array([sx * X, sy * Y, 0.0]) for sx in (1, -1) for sy in (1, -1)]
    # wrench = Σ (f_i, p_i × f_i), each f_i in |fx|, |fy| ≤ μ fz
    G = np.hstack([np.vstack([np.eye(3), pin.skew(p)]) for p in corners])
    A_ub = np.vstack([np.kron(np.eye(4), row) for row in ([1, 0, -mu], [-1, 0, -mu],
                                                           [0, 1, -mu], [0, -1, -mu])])  # fmt: skip
    rng = np.random.default_rng(3)
    agree = 0
    for _ in range(300):
        w = rng.normal(size=6) * [1, 1, 1, 0.1, 0.1, 0.05]
        w[2] = abs(w[2]) * 3
        inside = H[:-1] @ w <= 1e-12
        lp = linprog(np.zeros(12), A_ub=A_ub, b_ub=np.zeros(len(A_ub)), A_eq=G, b_eq=w,
                     bounds=[(None, None)] * 12, method="highs")  # fmt: skip
        assert inside.all() == (lp.status == 0)
        agree += inside.all()
    assert 20 < agree < 280  # both kinds of wrench were tried


# -- the polytope -------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["solo12", "quadruped"])
def test_bilateral_limit_is_the_torque_box_zonotope(name):
    robot, q, point = (
        (solo12(), solo_stance(), ("com", "xyz"))
        if name == "solo12"
        else (quadruped(), quadruped_stance(), ("middle", "xy"))
    )
    s = state(robot, robot.point(*point), q)
    P = feasible_accelerations(s)
    Z = acceleration_polytope(
        s.mapping.Jp.full(), robot.torque_limits, s.mapping.pdd_vg.full().ravel()
    )
    W = directions(len(point[1]))
    np.testing.assert_allclose(supports(P.vertices, W), supports(Z.vertices, W), atol=1e-9)
    bound = (np.abs(s.mapping.Jp.full()) @ robot.torque_limits).max()  # the zonotope's extent
    size = max(1, bound, np.abs(s.mapping.pdd_vg.full()).max())
    assert P.status == "exact" and 0 < P.tolerance <= 1e-9 * size * (1 + 1e-9)
    assert P.contains(Z.vertices).all() and Z.contains(P.vertices).all()
    for u in W[:20]:  # c(q, u) is the support of the zonotope along u from its centre... when 0 ∈ Z
        c = capability(s, u)
        alpha = c.value
        assert Z.contains(alpha * u[None, :])[0]
        assert not Z.contains((alpha + 1e-6 * max(1, abs(alpha))) * u[None, :])[0]


def test_bilateral_capability_is_the_support_along_u_for_a_centred_set():
    robot = quadruped()  # no gravity: the zonotope is centred at 0, so c(q, u) = h_Z(u)
    s = state(robot, robot.point("middle", "xy"), quadruped_stance())
    Z = acceleration_polytope(s.mapping.Jp.full(), robot.torque_limits)
    for u in directions(2, 30):
        h = np.abs(u @ s.mapping.Jp.full() * robot.torque_limits).sum()
        assert capability(s, u).value <= h + 1e-9
        # along a vertex direction the capability reaches the support
    for v in Z.vertices:
        u = v / np.linalg.norm(v)
        assert capability(s, u).value == pytest.approx(np.linalg.norm(v), rel=1e-9)


def test_friction_polytope_is_inside_the_bilateral_one_and_shrinks_with_mu():
    q = solo_stance()
    previous = None
    bilateral = feasible_accelerations(state(solo12(), solo12().point("com", "xyz"), q))
    for mu in (1.0, 0.6, 0.3):
        robot = solo12(mu)
        P = feasible_accelerations(state(robot, robot.point("com", "xyz"), q))
        assert P.status == "exact"
        assert bilateral.contains(P.vertices).all()
        if previous is not None:
            assert previous.contains(P.vertices).all()
            assert len(P.vertices) and not P.contains(previous.vertices).all()  # strictly smaller
        previous = P


def test_quadruped_friction_polytopes_nest():
    q = quadruped_stance()
    sets = [feasible_accelerations(state(r, r.point("middle", "xy"), q))
            for r in (quadruped(), quadruped(1.0), quadruped(0.6), quadruped(0.3))]  # fmt: skip
    for outer, inner in itertools.pairwise(sets):
        assert outer.contains(inner.vertices).all()


# -- the theorem: c = μ g for the CoM with unbounded torques ------------------------------------
@pytest.mark.parametrize("mu", [0.3, 0.7])
def test_com_capability_along_x_is_mu_g_planar_quadruped(mu):
    robot = quadruped(mu, torque_limit=1e5, gravity=True)
    s = state(robot, robot.point("com", "xy"), quadruped_stance())
    c = capability(s, [1.0, 0.0])
    assert c.value == pytest.approx(mu * 9.81, rel=1e-6)
    total = c.reactions.reshape(2, 2).sum(axis=0)  # Newton: Σλ = m (c − g)
    mass = pin.computeTotalMass(robot.model)
    np.testing.assert_allclose(total, mass * np.array([c.value, 9.81]), rtol=1e-6)


def test_com_capability_along_x_is_mu_g_solo12():
    robot = ready_robot("solo12").with_contacts([Contact.point(f, mu=0.5) for f in FEET])
    big = type(robot)(robot.model, torque_limits=[1e5] * 12, contacts=robot.contacts)
    s = state(big, big.point("com", "xyz"), solo_stance())
    c = capability(s, [1.0, 0.0, 0.0])
    assert c.value == pytest.approx(0.5 * 9.81, rel=1e-6)
    reactions = c.reactions.reshape(4, 3)
    assert np.all(reactions[:, 2] >= -1e-9)  # feet push, never pull
    assert np.all(np.abs(reactions[:, 0]) + np.abs(reactions[:, 1]) <= 0.5 * reactions[:, 2] + 1e-7)


def test_minimum_normal_force_and_an_empty_stance():
    robot = solo12(0.5, fmin=2.0)
    s = state(robot, robot.point("com", "xyz"), solo_stance())
    c = capability(s, [0.0, 0.0, 1.0])
    assert c.status == "optimal" and np.all(c.reactions.reshape(4, 3)[:, 2] >= 2.0 - 1e-7)
    heavy = solo12(
        0.5, fmin=50.0
    )  # four feet pushing 50 N each on a 2.5 kg robot: no torque does it
    s = state(heavy, heavy.point("com", "xyz"), solo_stance())
    assert feasible_accelerations(s).empty
    assert capability(s, [1.0, 0.0, 0.0]).status == "empty"


def test_flat_and_high_dimensional_sets_are_refused():
    robot = quadruped(0.5)
    s = state(robot, robot.point("middle", "x"), quadruped_stance())
    with pytest.raises(DimensionError, match="2-D and 3-D"):
        feasible_accelerations(s)
    s = state(robot, robot.point("middle", "xyz"), quadruped_stance())  # z: nothing moves it
    with pytest.raises(DimensionError, match="flat"):
        feasible_accelerations(s)


# -- independent oracles --------------------------------------------------------------------------
def _h_representation(data):
    k = data.lower.size
    A = np.vstack([np.eye(k), -np.eye(k), data.G])
    b = np.concatenate([data.upper, -data.lower, data.h])
    return A, b


@pytest.mark.parametrize("seed", range(20))
def test_quadruped_polytope_matches_highs_and_exact_cdd(seed):
    rng = np.random.default_rng(seed)
    robot = quadruped(rng.choice([0.3, 0.6, 1.0]))
    s = state(robot, robot.point(rng.choice(["middle", "com"]), "xy"), quadruped_stance(rng))
    P = feasible_accelerations(s)
    data = torque_set(s)
    A, b = _h_representation(data)
    W = directions(2, 200, seed)
    cdd_vertices = exact_vertices(A, b) @ data.Jp.T + data.center
    scale = max(1.0, np.abs(P.vertices).max())
    np.testing.assert_allclose(
        supports(P.vertices, W), supports(cdd_vertices, W), atol=1e-9 * scale
    )
    theirs = scipy_supports(A, b, data.Jp, data.center, W)
    np.testing.assert_allclose(supports(P.vertices, W), theirs, atol=1e-6 * scale)


@pytest.mark.parametrize("seed", range(20))
def test_solo12_polytope_matches_highs(seed):
    """Solo12's CoM in x-y: every support value against an LP solved by scipy's HiGHS."""
    rng = np.random.default_rng(100 + seed)
    robot = solo12(rng.choice([0.4, 0.7, 1.0]))
    s = state(robot, robot.point("com", "xy"), solo_stance(rng))
    P = feasible_accelerations(s)
    data = torque_set(s)
    A, b = _h_representation(data)
    W = directions(2, 200, seed)
    theirs = scipy_supports(A, b, data.Jp, data.center, W)
    scale = max(1.0, np.abs(P.vertices).max())
    np.testing.assert_allclose(supports(P.vertices, W), theirs, atol=1e-6 * scale)
    for u in W[:5]:  # and the capability against scipy's HiGHS on the same LP
        c = capability(s, u)
        lp = scipy_capability(data, u)
        assert (c.status == "optimal") == (lp.status == 0)
        if lp.status == 0:
            assert c.value == pytest.approx(-lp.fun, rel=1e-6, abs=1e-9)


@pytest.mark.slow
def test_solo12_3d_polytope_matches_exact_cdd():
    """Exact (rational) cdd on Solo12's 12-D torque polytope: about 23 000 vertices, 2 minutes."""
    robot = solo12(0.5)
    s = state(robot, robot.point("com", "xyz"), solo_stance())
    P = feasible_accelerations(s)
    data = torque_set(s)
    vertices = exact_vertices(*_h_representation(data)) @ data.Jp.T + data.center
    W = directions(3, 500)
    np.testing.assert_allclose(supports(P.vertices, W), supports(vertices, W), atol=1e-9 * 30)


@pytest.mark.parametrize("seed", range(6))
def test_compiled_and_python_polygons_agree(seed, monkeypatch):
    """The 2-D loop in C, and the Python loop it falls back to when an LP in it is not clean."""
    import sys

    module = sys.modules["optimizer.dynamics.capability"]  # the package's name is the function

    rng = np.random.default_rng(seed)
    robot = quadruped(rng.choice([0.3, 0.6, 1.0])) if seed % 2 else solo12(0.6)
    point = ("middle", "xy") if seed % 2 else ("com", "xy")
    s = state(robot, robot.point(*point), quadruped_stance(rng) if seed % 2 else solo_stance(rng))
    compiled = feasible_accelerations(s)
    monkeypatch.setattr(module._lp, "polygon", lambda *a: (None,) * 4 + (-4,))
    python = feasible_accelerations(s)
    W = directions(2, 200, seed)
    np.testing.assert_allclose(supports(compiled.vertices, W), supports(python.vertices, W),
                               atol=1e-9 * max(1.0, np.abs(python.vertices).max()))  # fmt: skip


@pytest.mark.parametrize("seed", range(6))
def test_compiled_and_python_polyhedra_agree(seed, monkeypatch):
    """The 3-D loop in C (qhull's incremental hull), and the Python loop it falls back to."""
    import sys

    module = sys.modules["optimizer.dynamics.capability"]
    rng = np.random.default_rng(seed)
    robot = solo12(rng.choice([0.3, 0.6, 1.0]))
    s = state(robot, robot.point("com", "xyz"), solo_stance(rng) if seed else SOLO12_STANDING)
    compiled = feasible_accelerations(s)
    calls = []
    monkeypatch.setattr(module._lp, "polyhedron", lambda *a: calls.append(a) or (None,) * 4 + (-7,))
    python = feasible_accelerations(s)
    assert calls and compiled.status == python.status == "exact"
    W = directions(3, 500, seed)
    scale = max(1.0, np.abs(python.vertices).max())
    np.testing.assert_allclose(supports(compiled.vertices, W), supports(python.vertices, W),
                               atol=1e-9 * scale)  # fmt: skip
    # every compiled facet touches the polytope and holds every vertex (the H- and V-forms agree)
    heights = compiled.normals @ compiled.vertices.T - compiled.offsets[:, None]
    assert heights.max() <= compiled.tolerance
    assert np.abs(heights.max(axis=1)).max() <= compiled.tolerance


def test_compiled_and_python_capability_agree(monkeypatch):
    """The capability LP in C, and the checked Python path it falls back to."""
    import sys

    module = sys.modules["optimizer.dynamics.capability"]
    rng = np.random.default_rng(7)
    robot = solo12(0.6)
    data = torque_set(state(robot, robot.point("com", "xyz"), solo_stance(rng)))
    U = directions(3, 20, 7)
    compiled = [data.capability(u) for u in U]
    monkeypatch.setattr(module._lp, "capability", lambda *a: (np.zeros(13), -4))
    python = [data.capability(u) for u in U]
    for a, b in zip(compiled, python, strict=True):
        assert a.status == b.status
        if a.status == "optimal":
            assert a.value == pytest.approx(b.value, rel=1e-9, abs=1e-9)


def test_polytopes_and_capabilities_from_many_threads_match_one():
    from concurrent.futures import ThreadPoolExecutor

    robot = solo12(0.6)
    states = [state(robot, robot.point("com", "xyz"), solo_stance(np.random.default_rng(i)))
              for i in range(6)]  # fmt: skip

    def work(s):
        P = feasible_accelerations(s)
        return P.vertices, capability(s, [0.0, 0.0, 1.0]).value

    alone = [work(s) for s in states]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(work, states * 2))
    for (v, c), (v0, c0) in zip(together, alone * 2, strict=True):
        np.testing.assert_array_equal(v, v0)
        assert c == c0


def test_the_reactions_are_pinocchios_contact_forces():
    """``−(Jf τ + fvg)`` (eq 3, written once) equals the λ of pinocchio's constrained dynamics.

    Pinocchio solves ``M q̈ + h = τ + Jcᵀ λ`` with ``Jc q̈ + J̇c q̇ = 0``; eq 1 writes ``− Jcᵀ fc``,
    so the reactions ``−fc`` are λ. Solo12 on its four feet, at rest and moving.
    """
    from optimizer import state
    from optimizer.dynamics.friction import reactions
    from problems.optimization import SOLO12_STANDING
    from problems.robots import solo12

    robot = solo12()
    rng = np.random.default_rng(3)
    model, data = robot.model, robot.model.createData()
    for v in (np.zeros(robot.nv), rng.normal(size=robot.nv)):
        s = state(robot, robot.point("com", "xyz"), SOLO12_STANDING, v)
        tau = rng.uniform(-2.7, 2.7, robot.k)
        Jf, fvg = s.mapping.Jf.full().reshape(-1, robot.k), s.mapping.fvg.full().ravel()
        pin.computeJointJacobians(model, data, SOLO12_STANDING)
        Jc = np.vstack([pin.getFrameJacobian(model, data, model.getFrameId(c.frame),
                                             pin.LOCAL_WORLD_ALIGNED)[:3] for c in robot.contacts])
        pin.forwardKinematics(model, data, SOLO12_STANDING, v, np.zeros(robot.nv))
        drift = np.concatenate([pin.getFrameClassicalAcceleration(
            model, data, model.getFrameId(c.frame), pin.LOCAL_WORLD_ALIGNED).linear
            for c in robot.contacts])  # fmt: skip
        pin.forwardDynamics(model, data, SOLO12_STANDING, v, robot.B @ tau, Jc, drift)
        np.testing.assert_allclose(reactions(Jf, fvg, tau), data.lambda_c, atol=1e-9)
