"""Numeric pinocchio's quantities at a configuration: the oracle of the objectives' checks.

The solvers' numbers come from the bridge's CasADi expressions; an objective's independent check
(:meth:`~optimizer.objectives.base.ObjectiveKind.check`, :meth:`~.ObjectiveKind.numeric`)
recomputes what it needs here, from pinocchio's numeric algorithms alone.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from ..dynamics.quantities import Quantities, is_free_com
from ..model.points import COM

__all__ = ["numeric_quantities"]


def numeric_quantities(problem, q: np.ndarray) -> tuple[Quantities, dict]:
    """Eq 1–2's quantities at ``(q, 0)`` from numeric pinocchio, and each contact's rotation.

    Not the bridge's expressions: the independent side of the objectives' checks.

    Args:
        problem: the problem (its robot, point and contacts).
        q: the configuration.

    Returns:
        ``(quantities, rotations by contact frame)``.
    """
    robot, model = problem.robot, problem.robot.model
    data = model.createData()
    v = np.zeros(model.nv)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.rnea(model, data, q, v, v)
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    rows = []
    for contact in robot.contacts:
        fid = model.getFrameId(contact.frame)
        rows.append(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[contact.rows])
    Jc = np.vstack(rows) if rows else np.zeros((0, model.nv))
    if problem.point.frame == COM:
        J = pin.jacobianCenterOfMass(model, data, q)[problem.point.rows]
        position = data.com[0]
    else:
        fid = model.getFrameId(problem.point.frame)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[problem.point.rows]
        position = data.oMf[fid].translation
    rotations = {c.frame: data.oMf[model.getFrameId(c.frame)].rotation for c in robot.contacts}
    x = Quantities(
        M=ca.DM(M), Minv=ca.DM(np.linalg.inv(M)), h=ca.DM(h), B=ca.DM(robot.B), Jc=ca.DM(Jc),
        Jc_bias=ca.DM.zeros(Jc.shape[0], 1), J=ca.DM(J), J_bias=ca.DM.zeros(J.shape[0], 1),
        position=ca.DM(position), free_com=is_free_com(robot, problem.point),
    )  # fmt: skip
    return x, rotations
