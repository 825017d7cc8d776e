"""The rigid-body quantities of eqs 1, 2 and 11 at one state, for a robot and a point of interest.

``q`` and ``v`` may be numbers (the result holds ``casadi.DM``) or CasADi symbols (the result holds
expressions the optimiser differentiates): the same code serves both.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.points import COM, PointOfInterest
from ..model.robot import Robot

Matrix = ca.SX | ca.MX | ca.DM


def to_numpy(x) -> np.ndarray:
    """A numeric CasADi matrix (or array-like) as a float numpy array."""
    return x.full() if isinstance(x, ca.DM) else np.asarray(x, dtype=float)


@dataclass(frozen=True)
class Quantities:
    """``M``, ``M⁻¹``, ``h`` and ``B`` of eq 1.

    ``Jc`` and ``J̇c q̇`` of eq 2 (``l`` rows, one per held contact coordinate); ``J`` and ``J̇ q̇``
    of the point of interest (``m`` task rows).
    """

    M: Matrix
    Minv: Matrix
    h: Matrix
    B: Matrix
    Jc: Matrix
    Jc_bias: Matrix
    J: Matrix
    J_bias: Matrix
    position: Matrix
    #: The point is the centre of mass of a floating robot without contacts: by the momentum
    #: theorem no joint torque accelerates it (``Jp = 0`` exactly, not rounding noise).
    free_com: bool = False

    @property
    def n(self) -> int:
        """The number of velocity coordinates, n."""
        return self.M.shape[0]

    @property
    def l(self) -> int:  # noqa: E743 - the paper's name
        """The number of held contact coordinates (rows of ``Jc``), l."""
        return self.Jc.shape[0]


def point_kinematics(robot: Robot, point: PointOfInterest, q: Matrix, v: Matrix):
    """Position, task Jacobian ``J`` (rows = ``point.axes``) and bias ``J̇ q̇`` of a point.

    For a frame, position holds the translation rows among the axes (rotation rows have none).
    """
    if point.frame == COM:
        position, jacobian, bias = robot.symbolic.com(q, v)
    else:
        position, _, jacobian, bias = robot.symbolic.frame(point.frame)(q, v)
    rows = point.rows
    translation_rows = [r for r in rows if r < 3]
    return position[translation_rows, 0], jacobian[rows, :], bias[rows, 0]


def contact_kinematics(robot: Robot, q: Matrix, v: Matrix):
    """The stacked contact Jacobian ``Jc`` and bias ``J̇c q̇`` of eq 2 (0 rows without contacts)."""
    jacobians, biases = [], []
    for contact in robot.contacts:
        _, _, jacobian, bias = robot.symbolic.frame(contact.frame)(q, v)
        jacobians.append(jacobian[contact.rows, :])
        biases.append(bias[contact.rows, 0])
    if not jacobians:
        zero = ca.DM.zeros(0, robot.nv)
        return zero, ca.DM.zeros(0, 1)
    return ca.vertcat(*jacobians), ca.vertcat(*biases)


def is_free_com(robot: Robot, point: PointOfInterest) -> bool:
    """Whether ``point`` is the centre of mass of a floating robot without contacts.

    Which no joint torque can accelerate (the momentum theorem: only external forces move it).
    """
    return point.frame == COM and robot.has_floating_base and not robot.contacts


def evaluate(robot: Robot, point: PointOfInterest, q: Matrix, v: Matrix) -> Quantities:
    """All :class:`Quantities` of ``robot`` and ``point`` at ``(q, v)``."""
    s = robot.symbolic
    Jc, Jc_bias = contact_kinematics(robot, q, v)
    position, J, J_bias = point_kinematics(robot, point, q, v)
    return Quantities(
        M=s.M(q),
        Minv=s.Minv(q),
        h=s.h(q, v),
        B=ca.DM(robot.B),
        Jc=Jc,
        Jc_bias=Jc_bias,
        J=J,
        J_bias=J_bias,
        position=position,
        free_com=is_free_com(robot, point),
    )
