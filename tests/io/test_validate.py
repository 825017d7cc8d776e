"""Numbers from the Python API.

Strings, NaN and bad shapes are typed errors whose messages name the field (optimizer.validate).
"""

import numpy as np
import pytest
from helpers import ready_robot, rrr_problem

from optimizer import (
    DimensionError,
    DynmanipError,
    Problem,
    Robot,
    dynamic_manipulability,
)


# 15 -----------------------------------------------------------------------------------------
def test_15_strings_where_numbers_go_are_typed_errors():
    robot = ready_robot("planar_rrr")
    tip = robot.point("tip", "xy")
    for call in (
        lambda: dynamic_manipulability(robot, tip, ["a", 0, 0]),
        lambda: dynamic_manipulability(robot, tip, [0.1, 0.2, 0.3]).length("xy"),
        lambda: Robot(robot.model, position_limits=("0", "1")),
        lambda: Robot(robot.model, position_limits=[0, 1, 2]),
        lambda: Robot(robot.model, gravity="down"),
        lambda: Robot(robot.model, torque_limits="big"),
        lambda: rrr_problem().reach(["x", 1]),
        lambda: rrr_problem().maximize_length(["1", "0"]),
        lambda: Problem(robot, "tip"),
        lambda: Problem(robot, tip, weighting="torque"),
        lambda: dynamic_manipulability(robot, tip, [0.1, 0.2, 0.3], weighting="torque"),
        lambda: dynamic_manipulability(robot, tip, None),
    ):
        with pytest.raises(DynmanipError):
            call()


# 24 -----------------------------------------------------------------------------------------
def test_24_messages_say_what_is_wrong():
    robot = ready_robot("planar_rrr")
    e = dynamic_manipulability(robot, robot.point("tip", "xy"), [0.3, 0.4, 0.5])
    assert e.length([1e-200, 1e-200]) == pytest.approx(e.length([1, 1]), rel=1e-12)
    with pytest.raises(DimensionError, match="NaN or infinite"):
        e.length([np.nan, 1])
    with pytest.raises(DimensionError, match="q: give a list of 3 numbers, got None"):
        dynamic_manipulability(robot, robot.point("tip", "xy"), None)
