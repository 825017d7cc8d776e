"""A certificate that a position target is out of reach, before any solve.

For a fixed-base chain of revolute joints, every position of a frame lies within
``R = Σ ‖pᵢ‖ + ‖p_frame‖`` of the first joint's origin (``pᵢ`` each joint's placement in its
parent joint, ``p_frame`` the frame's in its joint): a revolute joint rotates about its own origin.
A target whose distance from that origin, on the target's axes, exceeds ``R`` is met by no
configuration, whatever the joint limits; the multi-start and :func:`~optimizer.track` then
answer ``infeasible`` at once instead of running every start. Robots with contacts, a floating
base, prismatic joints, or a CoM point get no certificate (the solvers decide).
"""

from __future__ import annotations

import numpy as np

from ...model.points import COM
from ..problem.definition import Problem

__all__ = ["beyond_reach", "reach_ball"]

_REVOLUTE = ("JointModelR", "JointModelRevolute")  # RX/RY/RZ, unaligned, and unbounded ones


def reach_ball(problem: Problem) -> tuple[np.ndarray, float] | None:
    """``(origin, radius)``: a ball every position of the problem's point lies in, or ``None``.

    Args:
        problem: the problem (its robot and point).

    Returns:
        The first joint's origin in the world and the chain's reach, or ``None`` where no such
        certificate holds (see the module docstring).
    """
    robot, frame = problem.robot, problem.point.frame
    if frame == COM or robot.contacts or robot.has_floating_base:
        return None
    model = robot.model
    placement = model.frames[model.getFrameId(frame)]
    joint = placement.parentJoint
    if joint == 0:
        return None
    chain = list(model.supports[joint])[1:]
    if not all(model.joints[j].shortname().startswith(_REVOLUTE) for j in chain):
        return None
    origin = np.array(model.jointPlacements[chain[0]].translation)
    radius = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in chain[1:])
    return origin, radius + float(np.linalg.norm(placement.placement.translation))


def beyond_reach(problem: Problem, target: np.ndarray) -> str | None:
    """Why ``target`` (on ``problem.target_axes``) is out of reach, or ``None`` if it may not be.

    Args:
        problem: the problem.
        target: the position target on the problem's target axes (empty for none).

    Returns:
        A message giving the distance and the reach, or ``None``.
    """
    if not problem.target_axes or not np.size(target):
        return None
    ball = reach_ball(problem)
    if ball is None:
        return None
    origin, radius = ball
    axes = ["xyz".index(a) for a in problem.target_axes]
    gap = float(np.linalg.norm(np.asarray(target, dtype=float) - origin[axes]))
    if gap <= radius * (1 + 1e-9) + 1e-12:
        return None
    return (
        f"the target is {gap:.6g} m from the first joint's axis origin, beyond the chain's reach "
        f"of {radius:.6g} m (the sum of its link lengths): no configuration meets it; give a "
        "target within reach"
    )
