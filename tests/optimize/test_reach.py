"""Targets beyond a chain's reach are infeasible at once (issue 28, item 6)."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import ready_robot

from optimizer import Problem, optimize_configuration, track
from optimizer.optimize.checks.reach import beyond_reach, reach_ball
from problems.optimization import example2, panda_problem


@pytest.mark.parametrize("make", [lambda: example2("d1"), panda_problem])
def test_every_configuration_lies_inside_the_reach_ball(make):
    """The certificate is a theorem: numeric pinocchio's frame positions never leave the ball."""
    problem = make()
    origin, radius = reach_ball(problem)
    robot, model = problem.robot, problem.robot.model
    data = model.createData()
    fid = model.getFrameId(problem.point.frame)
    Q = robot.random_configurations(np.random.default_rng(0), 2000)
    worst = 0.0
    for q in Q:
        pin.framesForwardKinematics(model, data, q)
        worst = max(worst, np.linalg.norm(data.oMf[fid].translation - origin))
    assert worst <= radius + 1e-12
    assert worst > 0.5 * radius  # and the ball is not loose by orders of magnitude


def test_the_rrr_reach_is_the_sum_of_its_links():
    origin, radius = reach_ball(example2("d1"))
    assert radius == pytest.approx(3.0, abs=1e-12) and np.allclose(origin, 0.0)


def test_a_target_beyond_reach_is_infeasible_without_a_start():
    problem = example2("d1")
    result = optimize_configuration(problem, target=[5.0, 5.0], starts=1000)
    assert result.status == "infeasible" and result.starts == 0
    assert "beyond the chain's reach of 3 m" in result.message and result.value is None


def test_a_target_at_the_edge_of_reach_is_left_to_the_solver():
    problem = example2("d1")
    assert beyond_reach(problem, np.array([2.999, 0.0])) is None
    assert beyond_reach(problem, np.array([3.001, 0.0])) is not None
    result = optimize_configuration(problem, target=[2.9, 0.1], starts=4)
    assert result.starts > 0  # solved, not refused


def test_a_track_of_unreachable_targets_ends_at_once():
    """The audit's 10 000-step track at (5, 5)–(5.1, 5.1) with 1000 starts took about 44 h."""
    problem = example2("d1")
    path = track(problem, np.linspace([5.0, 5.0], [5.1, 5.1], 2000), starts=1000)
    assert len(path) == 2000
    assert all(r.status == "infeasible" and r.starts == 0 for r in path)


def test_no_certificate_for_contacts_floating_bases_or_the_com():
    solo = ready_robot("solo12")
    problem = Problem(solo, solo.point("com", "xyz"))
    assert reach_ball(problem) is None
