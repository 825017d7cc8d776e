"""The manipulability indices as objectives of the one pipeline (issue 30).

``minsingular`` (σ_min), ``invcondition`` (σ_min/σ_max), ``asada`` (λ_min/λ_max of the task-space
inertia) and ``yoshikawa`` (Π σ_i), contacts held. Oracles: Example II's self-motion by brute force
(a dense grid), the isotropic 2R (l1 = √2 l2), the SVD of numeric pinocchio's Jacobian (and a
null-space basis of the contacts) at every optimum, and central finite differences of the NLP's
symbolic G(q) on Panda and Solo12 (feet held).
"""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from helpers import run, strict_json
from test_yoshikawa import _self_motion, planar_2r

import problems
from optimizer import Contact, Problem, ProblemError, Resolver, optimize_configuration, track
from optimizer.io import ProblemDoc, parse
from optimizer.objectives import objective_kind
from optimizer.optimize.checks.objective import objective_value
from optimizer.optimize.solvers.cache import compiled_problem
from problems.paper import EXAMPLE2_POSITION

INDICES = ("minsingular", "invcondition", "asada", "yoshikawa")
U0 = np.zeros((2, 1))


def _svd_index(kind: str, J: np.ndarray, M: np.ndarray) -> float:
    """The index from numpy's SVD of J (Asada: of J L⁻ᵀ with M = L Lᵀ), by the textbook formula."""
    if kind == "asada":
        s = np.linalg.svd(np.linalg.solve(np.linalg.cholesky(M), J.T).T, compute_uv=False)
        return (s.min() / s.max()) ** 2
    s = np.linalg.svd(J, compute_uv=False)
    return {"minsingular": s.min(), "invcondition": s.min() / s.max(), "yoshikawa": s.prod()}[kind]


def _on_limits(robot, target=EXAMPLE2_POSITION):
    """The self-motion's ends on the last joint's limits, both elbows.

    A 2R's inverse kinematics: link 1 and the rigid pair of links 2 and 3.
    """
    for q3 in (robot.lower[2], robot.upper[2]):
        r = np.array([1.0 + np.cos(q3), np.sin(q3)])  # links 2 and 3 in joint 2's frame
        rho, beta = np.linalg.norm(r), np.arctan2(r[1], r[0])
        c = (np.dot(target, target) - 1.0 - rho**2) / (2 * rho)
        if abs(c) > 1:
            continue
        for elbow in (np.arccos(c), -np.arccos(c)):
            reach = np.arctan2(rho * np.sin(elbow), 1.0 + rho * np.cos(elbow))
            q1 = np.arctan2(target[1], target[0]) - reach
            q = np.array([(q1 + np.pi) % (2 * np.pi) - np.pi, elbow - beta, q3])
            if np.all(q >= robot.lower) and np.all(q <= robot.upper):
                yield q


def _example2(kind: str) -> Problem:
    robot = problems.planar_rrr()
    return Problem(robot, robot.point("tip", "xy")).maximize(kind).reach(EXAMPLE2_POSITION)


def _frame_jacobian(robot, frame: str, q: np.ndarray) -> np.ndarray:
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    return pin.getFrameJacobian(model, data, model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED)


def _jacobian_and_inertia(robot, frame: str, q: np.ndarray):
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    J = pin.getFrameJacobian(model, data, model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED)[:2]
    return J, pin.crba(model, data, q)


@pytest.mark.parametrize("kind", INDICES)
def test_example_ii_optimum_is_the_best_of_a_dense_grid_of_its_self_motion(kind):
    problem = _example2(kind)
    robot = problem.robot
    grid = [objective_value(problem, q, U0)
            for q in [*_self_motion(robot, EXAMPLE2_POSITION), *_on_limits(robot)]]  # fmt: skip
    result = optimize_configuration(problem, starts=8)
    assert result.status == "optimal", result.message
    assert result.value >= max(grid) * (1 - 1e-9)
    assert result.value == pytest.approx(max(grid), rel=1e-6)
    # the independent recomputation: numpy's SVD of numeric pinocchio's Jacobian at the optimum
    J, M = _jacobian_and_inertia(problem.robot, "tip", result.q)
    assert result.value == pytest.approx(_svd_index(kind, J, M), rel=1e-7)
    assert objective_value(problem, result.q, U0) == pytest.approx(_svd_index(kind, J, M),
                                                                   rel=1e-12)  # fmt: skip
    assert result.rejections == ()


def test_the_isotropic_2r_reaches_an_inverse_condition_of_one():
    robot = planar_2r(np.sqrt(2.0), 1.0)
    problem = Problem(robot, robot.point("tip", "xy")).maximize("invcondition")
    result = optimize_configuration(problem, starts=4)
    assert result.status == "optimal", result.message
    assert result.value == pytest.approx(1.0, abs=1e-7)
    assert abs(result.q[1]) == pytest.approx(3 * np.pi / 4, abs=1e-4)


def _g_derivatives(problem, q_of, count=2, seed=7):
    """The NLP's G(q) at tangent x and its Jacobian, against numeric pinocchio and differences."""
    nlp = compiled_problem(problem).nlp
    q_ref, x = nlp.symbols["q_ref"], nlp.symbols["x"]
    G = nlp.symbols["screened"]
    f = ca.Function("G", [q_ref, x], [G])
    jac = ca.Function("dG", [q_ref, x], [ca.jacobian(G, x)])
    kind, m = problem.objective.spec, problem.task_dimension
    h, nv = 1e-6, problem.robot.nv
    for q in q_of(np.random.default_rng(seed), count):
        zero = np.zeros(nv)
        from optimizer.dynamics.kinematic import gram_factor
        from optimizer.objectives.oracle import numeric_quantities

        xq, _ = numeric_quantities(problem, q)
        F = gram_factor(xq.J.full(), xq.Jc.full(), xq.M.full() if kind.inertial else None)
        symbolic = np.asarray(f(q, zero)).reshape(m, m, order="F")
        np.testing.assert_allclose(symbolic, F @ F.T, rtol=1e-9, atol=1e-9 * np.abs(F @ F.T).max())
        e = np.eye(nv)
        central = np.column_stack([(np.asarray(f(q, h * e[i])) - np.asarray(f(q, -h * e[i])))
                                   .ravel() / (2 * h) for i in range(nv)])  # fmt: skip
        exact = np.asarray(jac(q, zero))
        np.testing.assert_allclose(exact, central, rtol=1e-5, atol=1e-6 * np.abs(exact).max())


@pytest.mark.parametrize("kind", ["minsingular", "asada"])
def test_g_and_its_gradient_match_pinocchio_and_central_differences_on_panda(kind):
    from problems.optimization import panda_problem

    problem = panda_problem().maximize(kind)
    robot = problem.robot
    lower, upper = np.maximum(robot.lower, -3), np.minimum(robot.upper, 3)
    _g_derivatives(problem, lambda rng, n: rng.uniform(lower, upper, size=(n, robot.nq)))


@pytest.mark.slow
def test_g_and_its_gradient_match_on_solo12_with_the_feet_held():
    from problems.optimization import SOLO12_STANDING, solo12_friction_problem

    problem = solo12_friction_problem().maximize("asada")
    robot = problem.robot

    def near_standing(rng, n):
        for _ in range(n):
            yield pin.integrate(robot.model, SOLO12_STANDING, rng.uniform(-0.1, 0.1, robot.nv))

    _g_derivatives(problem, near_standing, count=2)


@pytest.mark.parametrize("kind", ["minsingular", "invcondition", "asada"])
def test_the_resolver_and_track_ascend_it_and_the_cli_and_schema_take_it(kind, capsys):
    problem = _example2(kind)
    best = optimize_configuration(problem, starts=8).value
    resolver = Resolver(problem.start_from(np.array([0.3, 0.8, 0.5])))
    values = [resolver.step().value for _ in range(80)]
    assert values[-1] == pytest.approx(best, rel=1e-6)
    assert all(np.isfinite(v) for v in values)
    path = track(problem, [EXAMPLE2_POSITION, EXAMPLE2_POSITION + np.array([0.02, -0.02])],
                 starts=4)  # fmt: skip
    assert [step.status for step in path] == ["optimal", "optimal"]
    assert path[0].value == pytest.approx(best, rel=1e-7)
    code, out, err = run(capsys, "optimize", "--robot", "planar_rrr", "--point", "tip", "--axes",
                         "xy", "--objective", kind, "--target", 0.5, 1.5, "--starts", 8,
                         "--quiet")  # fmt: skip
    assert code == 0, err
    assert strict_json(out)["value"] == pytest.approx(best, rel=1e-7)
    from problems.optimization import example2

    named = example2("d1")  # Example II on the named robot: a document round trip
    named = named.maximize(kind)
    doc = parse(ProblemDoc, named.to_dict(), "problem")
    assert doc.objective.type == kind


def test_a_failed_tick_takes_the_objectives_variables_anew_and_moves_on():
    """From Example II's singular reference (the arm straight up, 1.5 m from the target).

    Asada's third tick's QP failed twice and every later tick held still ("failed", no value)
    while the resolver kept the bounds' factors of the old configuration; taken anew from q, the
    ticks move on. (From a singular state the bounds hold the ticks "relaxed": λ_min cannot fall
    below t, so these ticks approach the target without meeting it; from a regular state the
    ticks converge, above.)
    """
    from problems.optimization import example2

    resolver = Resolver(example2("d1").maximize("asada"))  # from q = (π/2, 0, 0)
    ticks = [resolver.step() for _ in range(30)]
    assert all(t.status in ("sqp", "relaxed") for t in ticks), [t.status for t in ticks]
    assert all(np.isfinite(t.value) for t in ticks)
    assert ticks[-1].task_error < ticks[0].task_error


def test_contacts_are_held_and_a_flat_task_is_refused():
    robot = problems.planar_quadruped(torque_limit=30.0, gravity=True)
    robot = robot.with_contacts([Contact.planar(f"foot_{s}", mu=0.6) for s in ("left", "right")])
    base = Problem(robot, robot.point("middle", "xy")).hold_contacts()
    for kind in ("yoshikawa", "minsingular"):
        result = optimize_configuration(base.maximize(kind), starts=8)
        assert result.status == "optimal", result.message
        # the oracle: J on an SVD basis of the feet's null space, at the optimum
        rows = [_frame_jacobian(robot, c.frame, result.q)[c.rows] for c in robot.contacts]
        J = _frame_jacobian(robot, "middle", result.q)[:2]
        _, s, Vt = np.linalg.svd(np.vstack(rows))
        N = Vt[int(np.sum(s > 1e-10)) :].T
        sv = np.linalg.svd(J @ N, compute_uv=False)
        assert result.value == pytest.approx(sv.prod() if kind == "yoshikawa" else sv.min(),
                                             rel=1e-7)  # fmt: skip
    rrr = problems.planar_rrr()
    flat = Problem(rrr, rrr.point("tip", "xyz")).maximize("asada")
    with pytest.raises(ProblemError, match="asada of 'tip' on axes xyz is 0 at every"):
        optimize_configuration(flat, starts=2)


def test_each_is_a_registered_kind_through_every_interface_flag():
    for kind in INDICES:
        spec = objective_kind(kind)
        assert spec.directions == "none"
        assert spec.tracks and spec.realtime and spec.designs
