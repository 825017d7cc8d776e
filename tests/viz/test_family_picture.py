"""The velocity and force panels of the planar picture, and ``dynmanip metrics --png`` (issue 30).

Each panel draws the set the analysis functions compute (its vertices are the polygon drawn), in
its own units and labelled; the report's indices are the objectives' own recomputation.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin
import pytest
from helpers import run, strict_json

import problems
from optimizer import Contact, Problem, force_polytope, velocity_polytope
from optimizer.objectives.oracle import numeric_quantities
from optimizer.viz.family_picture import draw_force, draw_velocity
from problems.optimization import example2

Q = np.array([0.3, 1.0, 0.5])


def _filled(ax):
    return {p.get_label(): p.get_xy()[:-1] for p in ax.patches}


def test_the_panels_draw_the_exact_velocity_and_force_polytopes_in_their_units():
    problem = example2("d1")
    fig, (left, right) = plt.subplots(1, 2)
    draw_velocity(left, problem, Q, [0, 1], "xy")
    draw_force(right, problem, Q, [0, 1], "xy")
    J = numeric_quantities(problem, Q)[0].J.full()
    velocity = velocity_polytope(J, np.ones(3)).vertices  # the RRR gives no velocity limits
    tau = problem.robot.torque_limits
    g = pin.computeGeneralizedGravity(problem.robot.model, problem.robot.model.createData(), Q)
    force = force_polytope(J, tau, -tau, g).vertices
    drawn = _filled(left) | _filled(right)
    for label, vertices in (("velocity polytope", velocity),
                            ("force polytope (gravity held)", force)):  # fmt: skip
        assert drawn[label].shape == vertices.shape
        assert np.abs(np.sort(drawn[label], axis=0) - np.sort(vertices, axis=0)).max() < 1e-12
    assert left.get_xlabel() == "vx (m/s)" and right.get_ylabel() == "fy (N)"
    labels = [line.get_label() for line in left.lines + right.lines]
    assert "velocity ellipse" in labels and "force ellipse (no gravity)" in labels
    plt.close(fig)


def test_a_robot_with_contacts_gets_its_velocity_ellipse_and_no_force_panel():
    robot = problems.planar_quadruped(torque_limit=30.0, gravity=True)
    robot = robot.with_contacts([Contact.planar(f"foot_{s}", mu=0.6) for s in ("left", "right")])
    problem = Problem(robot, robot.point("middle", "xy")).hold_contacts()
    q = robot.random_configuration(np.random.default_rng(2))
    fig, (left, right) = plt.subplots(1, 2)
    draw_velocity(left, problem, q, [0, 1], "xy")
    draw_force(right, problem, q, [0, 1], "xy")
    assert [line.get_label() for line in left.lines] == ["velocity ellipse"]
    assert not left.patches  # the contacts cut the box: no zonotope to draw
    assert "every joint is" in right.texts[0].get_text()
    plt.close(fig)


def test_metrics_reports_the_indices_and_draws_the_families(capsys, tmp_path):
    png = tmp_path / "m.png"
    code, out, err = run(capsys, "metrics", "--robot", "planar_rrr", "--point", "tip", "--axes",
                         "xy", "--q", *Q, "--direction", 0.5, 0.866, "--png", str(png))  # fmt: skip
    assert code == 0, err
    assert png.read_bytes()[:4] == b"\x89PNG"
    indices = strict_json(out)["indices"]
    problem = example2("d1")
    for kind, value in indices.items():
        p = problem.maximize(kind)
        assert value == pytest.approx(p.objective.spec.numeric(p, Q, np.zeros((2, 1))), rel=1e-12)
    J = numeric_quantities(problem, Q)[0].J.full()
    assert indices["yoshikawa"] == pytest.approx(abs(np.linalg.det(J @ J.T)) ** 0.5, rel=1e-12)
