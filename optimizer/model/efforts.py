"""Which URDF effort limits are real torque limits, and which are placeholders.

URDFs often carry placeholder efforts: Solo12's 1000 N·m (its actuators give about 2.7 N·m),
Baxter's 50000, the 300 N·m on every joint of pybullet's KUKA iiwa. An effort is taken as a
placeholder when it is at least :data:`PLACEHOLDER_FLOOR` (N·m or N) and more than
:data:`PLACEHOLDER_RATIO` times the largest load the joint meets at rest: its gravity torque plus
its own inertia times :data:`REFERENCE_ACCELERATION`, over :data:`SAMPLES` configurations within
the joint limits (the base fixed). Real actuators are sized within a few tens of that load
(Panda, UR5, Talos, iiwa's datasheet torques: below 80×); placeholders are hundreds to
thousands of times it. The rule applies to revolute joints (N·m): a gripper's real force is many
times its finger's weight. A robot whose efforts are placeholders needs ``torque_limits=``."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .bounds import bounded

__all__ = ["PLACEHOLDER_FLOOR", "PLACEHOLDER_RATIO", "placeholders"]

PLACEHOLDER_FLOOR = 100.0
PLACEHOLDER_RATIO = 200.0
REFERENCE_ACCELERATION = 10.0  # rad/s² or m/s²
SAMPLES = 16


def _revolute(model: pin.Model) -> np.ndarray:
    """Which tangent coordinates belong to revolute joints (efforts in N·m; a prismatic joint's
    are forces, and a gripper's real force is many times its finger's weight)."""
    out = np.zeros(model.nv, dtype=bool)
    for joint in model.joints[1:]:
        kind = joint.shortname().removeprefix("JointModel")
        if joint.nv == 1 and not kind.startswith("P"):
            out[joint.idx_v] = True
    return out


def placeholders(model: pin.Model, columns: np.ndarray, efforts: np.ndarray) -> np.ndarray:
    """Which of ``efforts`` (one per actuated coordinate, the tangent index ``columns``) are
    placeholders by the rule of the module docstring."""
    suspect = (efforts >= PLACEHOLDER_FLOOR) & _revolute(model)[columns]
    if not suspect.any():
        return suspect
    rng = np.random.default_rng(0)
    lower = np.where(bounded(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    upper = np.where(bounded(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    data = model.createData()
    load = np.zeros(len(efforts))
    for _ in range(SAMPLES):
        q = pin.neutral(model)
        for joint in model.joints[1:]:
            if joint.nq == joint.nv and joint.shortname() != "JointModelFreeFlyer":
                iq = slice(joint.idx_q, joint.idx_q + joint.nq)
                q[iq] = rng.uniform(lower[iq], upper[iq])
        gravity = np.abs(pin.computeGeneralizedGravity(model, data, q))[columns]
        inertia = np.diag(pin.crba(model, data, q))[columns]
        load = np.maximum(load, gravity + REFERENCE_ACCELERATION * inertia)
    return suspect & (efforts > PLACEHOLDER_RATIO * load)
