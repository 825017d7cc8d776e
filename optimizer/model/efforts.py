"""Which URDF effort limits are real torque limits, and which are placeholders.

URDFs often carry placeholder efforts: Solo12's 1000 N·m (its actuators give about 2.7 N·m),
Baxter's 50000, the 300 N·m on every joint of pybullet's KUKA iiwa. The rule, for revolute joints
(N·m; a gripper's real force is many times its finger's weight, so prismatic joints are left
alone):

- on a fixed base, an effort is a placeholder when it is at least :data:`PLACEHOLDER_FLOOR` and
  more than :data:`PLACEHOLDER_RATIO` times the largest load the joint meets at rest: its gravity
  torque plus its own inertia times :data:`REFERENCE_ACCELERATION`, over :data:`SAMPLES`
  configurations within the joint limits. Real actuators are sized within a few tens of that
  load (Panda, UR5, the iiwa datasheet: below 80×); placeholders are hundreds to thousands of
  times it;
- on a floating base that load says little (a leg carries the whole robot in stance, not its own
  weight: a human ankle's 185 N·m is real), so only round values of at least
  :data:`ROUND_FLOOR` (1, 2 or 5 × 10ⁿ: Solo's and Bolt's 1000) are placeholders.

A robot whose efforts are placeholders needs ``torque_limits=``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .bounds import bounded

__all__ = ["PLACEHOLDER_FLOOR", "PLACEHOLDER_RATIO", "placeholders"]

PLACEHOLDER_FLOOR = 100.0
ROUND_FLOOR = 1000.0
PLACEHOLDER_RATIO = 200.0
REFERENCE_ACCELERATION = 10.0  # rad/s² or m/s²
SAMPLES = 16


def _revolute(model: pin.Model) -> np.ndarray:
    """Which tangent coordinates belong to revolute joints.

    Efforts in N·m; a prismatic joint's are forces, and a gripper's real force is many times its
    finger's weight.
    """
    out = np.zeros(model.nv, dtype=bool)
    for joint in model.joints[1:]:
        kind = joint.shortname().removeprefix("JointModel")
        if joint.nv == 1 and not kind.startswith("P"):
            out[joint.idx_v] = True
    return out


def _round(values: np.ndarray) -> np.ndarray:
    """Which values are 1, 2 or 5 × 10ⁿ."""
    scale = 10.0 ** np.floor(np.log10(values))
    return np.isin(np.round(values / scale, 9), (1.0, 2.0, 5.0))


def placeholders(model: pin.Model, columns: np.ndarray, efforts: np.ndarray) -> np.ndarray:
    """Which of ``efforts`` are placeholders by the rule of the module docstring.

    Which of ``efforts`` (one per actuated coordinate, the tangent index ``columns``) are
    placeholders by the rule of the module docstring.
    """
    suspect = (efforts >= PLACEHOLDER_FLOOR) & _revolute(model)[columns]
    if not suspect.any():
        return suspect
    if model.joints[1].shortname() in ("JointModelFreeFlyer", "JointModelPlanar"):
        return suspect & (efforts >= ROUND_FLOOR) & _round(efforts)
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
