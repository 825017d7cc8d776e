"""Ready design problems: a robot, its design parameters and the tasks to design it for.

- :func:`rrr_design`: the paper's planar RRR (Section 5) with its three link lengths free within
  ±50 % under a fixed total length of 3, each link stretched with its length (rod CoM at the
  middle, inertia m l²/12), for the Example II task (d1 along 60°, eq 33) at three tip targets.
- :func:`panda_design`: Franka Panda with its upper arm and forearm (the joint-3 and joint-5
  offsets, 0.316 m and 0.384 m, which end links 2 and 4 and carry links 3 and 5) and the gear
  factors of its four large joints within ±20 %, the gears' product at most 1 (no more
  reduction in all), for d along z at four hand targets.
"""

from __future__ import annotations

import numpy as np

from optimizer import Problem
from optimizer.design import Budget, Design

from .paper import EXAMPLE2_DIRECTION, EXAMPLE2_POSITION
from .robots import panda, planar_rrr

__all__ = ["PANDA_TARGETS", "RRR_LENGTHS", "RRR_TARGETS", "panda_design", "rrr_design"]

#: The RRR's length parameters (each link ends at the next joint, the last at the tip).
RRR_LENGTHS = ("length(joint2, stretch)", "length(joint3, stretch)", "length(tip, stretch)")
#: Example II's target and two more across the workspace.
RRR_TARGETS = (tuple(EXAMPLE2_POSITION), (1.0, 1.2), (1.5, 0.5))
#: Hand targets in front of the Panda (m, base frame).
PANDA_TARGETS = ((0.45, 0.0, 0.45), (0.35, 0.25, 0.35), (0.35, -0.25, 0.35), (0.55, 0.0, 0.25))


def rrr_design() -> tuple[Design, list[Problem]]:
    """The planar RRR's lengths within ±50 % (sum 3) and Example II's task at three targets."""
    robot = planar_rrr()
    design = Design(
        robot,
        {name: (0.5, 1.5) for name in RRR_LENGTHS},
        budgets=[Budget(RRR_LENGTHS, equal=3.0)],
    )
    base = Problem(robot, robot.point("tip", "xy")).maximize_length(EXAMPLE2_DIRECTION)
    return design, [base.reach(target) for target in RRR_TARGETS]


def panda_design() -> tuple[Design, list[Problem]]:
    """Panda's upper arm, forearm and four gears within ±20 %, for d along z at four targets."""
    robot = panda()
    gears = tuple(f"gear(panda_joint{j})" for j in (1, 2, 3, 4))
    parameters = {
        "length(panda_joint3, y)": (0.316 * 0.8, 0.316 * 1.2),
        "length(panda_joint5, y)": (0.384 * 0.8, 0.384 * 1.2),
        **{g: (0.8, 1.2) for g in gears},
    }
    design = Design(robot, parameters, budgets=[Budget(gears, kind="product", upper=1.0)])
    base = Problem(robot, robot.point("panda_hand_tcp", "xyz")).maximize_length((0.0, 0.0, 1.0))
    tasks = [base.reach(np.array(target)) for target in PANDA_TARGETS]
    return design, tasks
