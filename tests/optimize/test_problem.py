"""The problem as a value.

Builders return new problems, checked as they are built; parameters checked against the problem;
files round trip (optimizer.optimize.problem).
"""

import dataclasses

import numpy as np
import pytest
from helpers import ready_robot, rrr_problem

from optimizer import (
    DimensionError,
    FrameError,
    LimitError,
    Problem,
    ProblemError,
    optimize_configuration,
)
from problems import ROBOTS
from problems.optimization import example2, solo12_problem


def test_a_problem_is_a_value():
    problem = example2("d1")
    with pytest.raises(dataclasses.FrozenInstanceError):
        problem.target = np.array([0.6, 1.4])
    with pytest.raises(ValueError, match="read-only"):
        problem.target[0] = 0.6
    with pytest.raises(ValueError, match="read-only"):
        problem.lower[0] = -10.0
    with pytest.raises(AttributeError, match="value"):
        problem.robot.torque_limits = np.ones(3)
    moved = problem.reach([0.6, 1.4])
    assert moved is not problem and list(problem.target) == [0.5, 1.5]
    assert moved.structure_key() == problem.structure_key()
    assert problem.limit_joints([0, -1, -1], [3, 1, 1]).structure_key() != problem.structure_key()


# 2 ------------------------------------------------------------------------------------------
def test_02_reflection_is_not_a_rotation():
    problem = Problem(ready_robot("panda"), ready_robot("panda").point("panda_hand"))
    with pytest.raises(DimensionError, match=r"orientation: .*reflection"):
        problem.orient(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(DimensionError, match="orientation"):
        problem.orient(np.diag([1.0, 1.0, 1.01]))


# 12 -----------------------------------------------------------------------------------------
def test_12_targets_are_checked():
    with pytest.raises(DimensionError, match="target: give a list of 2 numbers"):
        optimize_configuration(example2("d1"), target=[0.5, 1.5, 0.0])
    with pytest.raises(ProblemError, match="target: the problem holds no position"):
        optimize_configuration(rrr_problem().maximize_length([1, 0]), target=[0.5, 1.5])


def test_bad_problems_raise_at_build_time():
    problem = example2("d1")
    with pytest.raises(DimensionError, match="non-zero"):
        problem.maximize_length([0.0, 0.0])
    with pytest.raises(DimensionError, match="list of 2 numbers"):
        problem.maximize_length([1.0, 0.0, 0.0])
    with pytest.raises(LimitError, match="lower limit above upper"):
        problem.limit_joints([1, 0, 0], [0, 1, 1])
    with pytest.raises(DimensionError, match="list of 3 numbers"):
        problem.limit_joints([0, 0], [1, 1])
    with pytest.raises(FrameError, match="unknown frame"):
        Problem(problem.robot, problem.robot.point("hand", "xy"))
    with pytest.raises(DimensionError, match="list of 2 numbers"):
        problem.reach([0.5])
    with pytest.raises(ProblemError, match="no contacts"):
        problem.hold_contacts()
    with pytest.raises(ProblemError, match="unknown robot"):
        Problem.from_dict(
            {"robot": "r2d2", "point": {"frame": "tip"}, "objective": {"directions": [[1, 0]]}},
            ROBOTS,
        )


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_problem_files_round_trip(tmp_path, suffix):
    problem = solo12_problem() if suffix == ".toml" else example2("d2")
    path = problem.save(tmp_path / f"problem{suffix}")
    loaded = Problem.load(path, ROBOTS)
    assert loaded.to_dict() == problem.to_dict()
    if suffix == ".json":
        assert optimize_configuration(loaded).value == pytest.approx(1.7778, abs=1e-3)
    with pytest.raises(ProblemError, match="cannot parse"):
        bad = tmp_path / f"bad{suffix}"
        bad.write_text("{ not valid")
        Problem.load(bad, ROBOTS)
