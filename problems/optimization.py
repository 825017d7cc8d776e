"""Ready optimisation problems.

Example II of the paper (§5.2, both metrics), a Panda problem and two floating-base problems (Solo12
and Talos: the CoM with the feet held).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from optimizer import AccelerationBounds, Contact, Problem, ProblemError, TorqueBounds
from optimizer.io.schema import RobotDoc

from .paper import EXAMPLE2_DIRECTION, EXAMPLE2_POSITION
from .robots import SOLO12_TORQUE, _load, panda, planar_rrr, solo12, talos

#: A comfortable Panda configuration (the usual "ready" pose).
PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
#: Solo12 standing: base at 0.24 m, each leg (hip, thigh, knee) = (0, 0.8, −1.6).
SOLO12_STANDING = np.concatenate([[0, 0, 0.24, 0, 0, 0, 1], np.tile([0.0, 0.8, -1.6], 4)])


def example2(metric: str = "d1") -> Problem:
    """Example II (eq 36).

    The planar RRR's tip held at (0.5, 1.5), maximise the ellipse's length along 60° — ``"d1"`` with
    bounded torques (eq 18), ``"d2"`` with bounded joint accelerations, Wq = M (eq 30). Joint limits
    q1 ∈ [0, π], q2, q3 ∈ [−π/2, π/2].
    """
    weightings = {"d1": TorqueBounds(), "d2": AccelerationBounds()}
    if metric not in weightings:
        raise ProblemError(f"metric must be 'd1' or 'd2', got {metric!r}")
    robot = planar_rrr()
    problem = Problem(robot, robot.point("tip", "xy"), weightings[metric], robot_name="planar_rrr")
    return (
        problem.start_from([np.pi / 2, 0.0, 0.0])
        .maximize_length(EXAMPLE2_DIRECTION)
        .reach(EXAMPLE2_POSITION)
    )


def panda_problem(direction=(0.0, 0.0, 1.0)) -> Problem:
    """Panda: maximise the hand's acceleration ability along ``direction``.

    Bounded torques from the URDF's effort limits, with the hand held where it is in
    :data:`PANDA_READY`.
    """
    robot = panda()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, PANDA_READY)
    position = data.oMf[robot.model.getFrameId("panda_hand")].translation.copy()
    problem = Problem(robot, robot.point("panda_hand", "xyz"), TorqueBounds(), robot_name="panda")
    return problem.start_from(PANDA_READY).maximize_length(direction).reach(position)


def solo12_problem(direction=(1.0, 0.0, 0.0)) -> Problem:
    """Solo12 on its four feet.

    Maximise the CoM's acceleration ability along ``direction`` with the feet held where they stand
    in :data:`SOLO12_STANDING` and the CoM kept where it is. The URDF's limits are placeholders (±10
    rad, 1000 N m): the problem uses the robot's knee/hip range ±π and 2.7 N m, roughly the real
    actuators' peak torque.
    """
    robot = solo12()
    data = robot.model.createData()
    pin.centerOfMass(robot.model, data, SOLO12_STANDING)
    com = data.com[0].copy()
    lower, upper = robot.lower.copy(), robot.upper.copy()
    lower[7:], upper[7:] = -np.pi, np.pi
    problem = Problem(
        robot,
        robot.point("com", "xyz"),
        TorqueBounds(limits=(SOLO12_TORQUE,) * 12),
        robot_name="solo12",
    )
    problem = problem.start_from(SOLO12_STANDING).limit_joints(lower, upper)
    return problem.hold_contacts().maximize_length(direction).reach(com)


def solo12_friction_problem(mu: float = 0.5, direction=(1.0, 0.0, 0.0)) -> Problem:
    """:func:`solo12_problem` on feet that push but cannot pull (friction ``mu``, 4-edge pyramids).

    Maximise the CoM's capability c(q, u) along ``direction`` (the largest acceleration the torque
    box and the friction cones allow), the feet and the CoM held as in :func:`solo12_problem`.
    """
    problem = solo12_problem(direction)
    robot = problem.robot.with_contacts(
        [Contact.point(c.frame, mu=mu) for c in problem.robot.contacts]
    )
    contacts = [{"frame": c.frame, "mu": mu} for c in robot.contacts]
    document = RobotDoc(name="solo12", contacts=contacts)
    problem = replace(problem, robot=robot, robot_name=None, robot_document=document)
    return problem.maximize_capability(direction)


def talos_problem(direction=(1.0, 0.0, 0.0)) -> Problem:
    """Talos standing on both soles (example-robot-data's half-sitting pose).

    Maximise the CoM's acceleration ability along ``direction`` (the URDF's effort limits) with both
    soles held where they stand (6-D surface contacts) and the CoM kept where it is.
    """
    robot = talos()
    standing = _load("talos").q0.copy()
    data = robot.model.createData()
    pin.centerOfMass(robot.model, data, standing)
    com = data.com[0].copy()
    problem = Problem(robot, robot.point("com", "xyz"), TorqueBounds(), robot_name="talos")
    lower, upper = robot.lower.copy(), robot.upper.copy()
    lower[:3], upper[:3] = standing[:3] - 1.0, standing[:3] + 1.0  # the URDF's base box is ±1 m
    problem = problem.limit_joints(lower, upper).start_from(standing)
    return problem.hold_contacts().maximize_length(direction).reach(com)


PROBLEMS = {
    "example2_d1": lambda: example2("d1"),
    "example2_d2": lambda: example2("d2"),
    "panda": panda_problem,
    "solo12": solo12_problem,
    "talos": talos_problem,
    "solo12_friction": solo12_friction_problem,
}
