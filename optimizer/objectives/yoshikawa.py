"""Yoshikawa's manipulability index w = √det(J Jᵀ): the objective ``yoshikawa``.

The velocity manipulability of the point of interest (Yoshikawa, "Manipulability of robotic
mechanisms", IJRR 1985): the volume, up to the unit ball's, of the ellipsoid of task velocities
``J q̇`` that unit joint velocities ``|q̇| ≤ 1`` reach, on the task axes of the point. No
direction, no weighting: it reads the kinematics alone.

The NLP maximises ``log w = ½ log det(J Jᵀ)`` (:func:`~optimizer.dynamics.metrics.log_volume`
on ``J Jᵀ``, the one function of that equation). At a singularity ``w`` is 0, its log is not
defined and the solvers drop its gradient for the step (:mod:`optimizer.optimize.solvers.sqp`);
the numeric value (:meth:`Yoshikawa.numeric`) is the product of ``J``'s singular values from
numeric pinocchio and numpy's SVD, continuous through the singularity and 0 on it, the
independent recomputation every optimum is checked against.

Robots with held contacts are refused: their task velocities live in the contacts' null space,
which this index does not project onto yet.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics import metrics
from ..exceptions import ProblemError
from .base import Lift, ObjectiveKind, Site, register
from .oracle import numeric_quantities

__all__ = ["Yoshikawa"]


@register
class Yoshikawa(ObjectiveKind):
    """w = √det(J Jᵀ) of the point's task Jacobian (Yoshikawa 1985)."""

    name = "yoshikawa"
    directions = "none"
    units = "(m/s)^m per (rad/s)^m"
    summary = "Yoshikawa's √det(J Jᵀ), the velocity ellipsoid's volume; no direction"
    on_ellipsoid = False

    def lift(self, site: Site) -> Lift:
        """``−½ log det(J Jᵀ)`` minimised; no variables or rows of its own.

        Raises:
            ProblemError: the robot holds contacts.
        """
        robot = site.problem.robot
        if robot.contacts:
            raise ProblemError(
                f"objective: yoshikawa takes robots without contacts ({robot.name!r} holds "
                f"{len(robot.contacts)}); maximise length, projection, volume or capability, "
                "which hold them"
            )
        J = site.quantities.J
        return Lift(minimised=[-metrics.log_volume(ca.mtimes(J, J.T))])

    def numeric(self, problem, q: np.ndarray, U: np.ndarray) -> float:
        """The product of the task Jacobian's singular values (numeric pinocchio, numpy SVD)."""
        J = numeric_quantities(problem, q)[0].J.full()
        return float(np.prod(np.linalg.svd(J, compute_uv=False)))
