"""A new objective in one module: Yoshikawa's √det(J Jᵀ) on the one pipeline (issue 29).

``optimizer/objectives/yoshikawa.py`` is the whole addition (plus its import in the package);
the multi-start, the compiled SQP, ``track``, the ``Resolver``, the schema and the CLI take it
by its name. Oracles: the planar 2R's closed form ``l1 l2 |sin q2|``, a dense grid over Example
II's self-motion, and central finite differences of its log on Panda.
"""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from helpers import run, strict_json

import problems
from optimizer import Problem, Resolver, Robot, optimize_configuration
from optimizer.objectives import objective_kind, objective_names
from optimizer.optimize.checks.objective import objective_value
from optimizer.optimize.solvers.cache import compiled_problem
from problems.paper import EXAMPLE2_POSITION


def planar_2r(l1: float, l2: float) -> Robot:
    model = pin.Model()
    model.name = "planar_2r"
    parent, offset = 0, 0.0
    for i, length in enumerate((l1, l2), start=1):
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i}")
        inertia = pin.Inertia(1.0, np.array([length / 2, 0.0, 0.0]), np.eye(3) * length**2 / 12)
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
        offset = length
    tip = pin.SE3(np.eye(3), np.array([l2, 0.0, 0.0]))
    model.addFrame(pin.Frame("tip", parent, 0, tip, pin.FrameType.OP_FRAME))
    model.lowerPositionLimit, model.upperPositionLimit = np.full(2, -np.pi), np.full(2, np.pi)
    model.effortLimit = np.ones(2)
    return Robot(model, torque_limits=[1.0, 1.0], name="planar_2r")


def test_a_registered_kind_in_its_own_module():
    assert "yoshikawa" in objective_names()
    kind = objective_kind("yoshikawa")
    assert kind.directions == "none" and kind.tracks and kind.realtime and kind.designs


def test_the_2r_index_is_l1_l2_sin_q2_numerically_and_symbolically():
    l1, l2 = np.sqrt(2.0), 1.0
    robot = planar_2r(l1, l2)
    problem = Problem(robot, robot.point("tip", "xy")).maximize("yoshikawa")
    nlp = compiled_problem(problem).nlp
    U = np.zeros((2, 1))
    for q in np.random.default_rng(3).uniform(-3, 3, size=(20, 2)):
        exact = l1 * l2 * abs(np.sin(q[1]))
        assert objective_value(problem, q, U) == pytest.approx(exact, rel=1e-12, abs=1e-15)
        minimised = float(nlp.minimised(q, np.zeros(2), np.zeros(0), U))
        assert minimised == pytest.approx(-np.log(exact), rel=1e-12)
    assert objective_value(problem, np.array([0.3, 0.0]), U) == pytest.approx(0.0, abs=1e-15)


def test_the_2r_optimum_is_the_quarter_turn_elbow():
    robot = planar_2r(np.sqrt(2.0), 1.0)
    problem = Problem(robot, robot.point("tip", "xy")).maximize("yoshikawa")
    result = optimize_configuration(problem, starts=4)
    assert result.status == "optimal", result.message
    assert "(SQP)" in result.message
    assert result.value == pytest.approx(np.sqrt(2.0), rel=1e-10)
    assert abs(result.q[1]) == pytest.approx(np.pi / 2, abs=1e-5)


def _self_motion(robot, target, count=20001):
    """Example II's self-motion: for each tip angle φ, both elbows of the first two links."""
    l1, l2, l3 = 1.0, 1.0, 1.0
    lower, upper = robot.lower, robot.upper
    for phi in np.linspace(-np.pi, np.pi, count):
        wx, wy = target[0] - l3 * np.cos(phi), target[1] - l3 * np.sin(phi)
        c2 = (wx**2 + wy**2 - l1**2 - l2**2) / (2 * l1 * l2)
        if abs(c2) > 1:
            continue
        for q2 in (np.arccos(c2), -np.arccos(c2)):
            q1 = np.arctan2(wy, wx) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
            q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
            q = np.array([q1, q2, (phi - q1 - q2 + np.pi) % (2 * np.pi) - np.pi])
            if np.all(q >= lower) and np.all(q <= upper):
                yield q


def test_example_ii_optimum_is_the_best_of_a_dense_grid_of_its_self_motion():
    robot = problems.planar_rrr()
    problem = Problem(robot, robot.point("tip", "xy")).maximize("yoshikawa")
    problem = problem.reach(EXAMPLE2_POSITION)
    U = np.zeros((2, 1))
    grid = [objective_value(problem, q, U) for q in _self_motion(robot, EXAMPLE2_POSITION)]
    best = max(grid)
    result = optimize_configuration(problem, starts=8)
    assert result.status == "optimal", result.message
    assert result.value >= best * (1 - 1e-12)
    assert result.value == pytest.approx(best, rel=1e-6)


def test_its_log_gradient_matches_central_differences_on_panda():
    from problems.optimization import panda_problem

    problem = panda_problem().maximize("yoshikawa")
    nlp = compiled_problem(problem).nlp
    x = nlp.symbols["x"]
    f = ca.Function("f", [nlp.symbols["q_ref"], x], [nlp.symbols["f"]])
    g = ca.Function("g", [nlp.symbols["q_ref"], x], [ca.gradient(nlp.symbols["f"], x)])
    robot = problem.robot
    lower, upper = np.maximum(robot.lower, -3), np.minimum(robot.upper, 3)
    h, e = 1e-6, np.eye(robot.nv)
    for q in np.random.default_rng(5).uniform(lower, upper, size=(3, robot.nq)):
        central = [(float(f(q, h * e[i])) - float(f(q, -h * e[i]))) / (2 * h)
                   for i in range(robot.nv)]  # fmt: skip
        np.testing.assert_allclose(np.asarray(g(q, np.zeros(robot.nv))).ravel(), central,
                                   rtol=1e-6, atol=1e-7)  # fmt: skip


def test_the_resolver_ascends_it_and_the_cli_takes_it(capsys):
    robot = problems.planar_rrr()
    problem = Problem(robot, robot.point("tip", "xy")).maximize("yoshikawa")
    problem = problem.reach(EXAMPLE2_POSITION)
    best = optimize_configuration(problem, starts=8).value
    resolver = Resolver(problem)
    values = [resolver.step().value for _ in range(60)]
    assert values[0] == 0.0  # the reference (all joints at 0) is singular: the defined value
    assert values[-1] == pytest.approx(best, rel=1e-12)  # the ticks converge to the optimum
    code, out, err = run(capsys, "optimize", "--robot", "planar_rrr", "--point", "tip", "--axes",
                         "xy", "--objective", "yoshikawa", "--target", 0.5, 1.5, "--starts", 4,
                         "--quiet")  # fmt: skip
    assert code == 0, err
    assert strict_json(out)["value"] == pytest.approx(best, rel=1e-9)
