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
