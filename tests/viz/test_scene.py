"""The scene's polytope is the problem's own (issue 16, item 5).

Solo12's URDF efforts are 1000 N·m placeholders, and the problem bounds the torques at 2.7 N·m, so a
polytope drawn from the robot's URDF limits was about 370 times too large.
"""

import numpy as np

from optimizer import Robot, TorqueBounds, acceleration_polytope, build_scene, state
from problems.optimization import solo12_problem


def test_the_polytope_is_drawn_from_the_problems_torque_limits():
    problem = solo12_problem()
    assert isinstance(problem.weighting, TorqueBounds) and problem.weighting.limits is not None
    # the robot as its URDF has it: 1000 N·m on every joint
    robot = Robot(problem.robot.model, torque_limits=[1000.0] * 12,
                  contacts=problem.robot.contacts)  # fmt: skip
    limits = problem.weighting.limits_of(robot)
    assert np.all(limits < 0.01 * robot.torque_limits)
    q = problem.reference
    scene = build_scene(robot, problem.point, q, problem.weighting)
    assert scene.polytope_vertices is not None
    drawn = (scene.polytope_vertices - scene.point) / scene.scale
    s = state(robot, problem.point, q)
    exact = acceleration_polytope(s.mapping.Jp.full(), limits, np.zeros(3))
    center = s.mapping.pdd_vg.full().ravel()
    extent = np.abs(exact.vertices).max(axis=0)
    np.testing.assert_allclose(np.abs(drawn - center).max(axis=0), extent, rtol=1e-6)
    too_large = acceleration_polytope(s.mapping.Jp.full(), robot.torque_limits)
    assert np.abs(too_large.vertices).max() > 300 * extent.max()


def test_the_view_draws_the_friction_polytope_of_friction_feet(tmp_path):
    from optimizer import Contact, feasible_accelerations
    from optimizer.viz.pictures import plot_result
    from problems.optimization import solo12_friction_problem

    problem = solo12_friction_problem(0.5)
    robot, q = problem.robot, problem.reference
    scene = build_scene(robot, problem.point, q, problem.weighting)
    drawn = (scene.polytope_vertices - scene.point) / scene.scale
    exact = feasible_accelerations(state(robot, problem.point, q), problem.weighting)
    np.testing.assert_allclose(np.sort(drawn, axis=0), np.sort(exact.vertices, axis=0), atol=1e-9)
    bilateral = robot.with_contacts([Contact.point(c.frame) for c in robot.contacts])
    outer = build_scene(bilateral, problem.point, q, problem.weighting)
    s = state(bilateral, problem.point, q)
    limits = problem.weighting.limits_of(robot)
    wider = acceleration_polytope(s.mapping.Jp.full(), limits, s.mapping.pdd_vg.full().ravel())
    assert wider.contains(drawn).all() and not exact.contains(wider.vertices).all()
    assert len(outer.polytope_vertices) != len(scene.polytope_vertices)
    plot_result(problem, q, tmp_path / "solo.png")
    assert (tmp_path / "solo.png").stat().st_size > 10_000
