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

Contacts are held as for the dynamic family: ``J Jᵀ`` becomes ``J P Jᵀ``, the velocities the
point reaches with the motions the contacts allow
(:func:`~optimizer.dynamics.kinematic.velocity_matrix`); the numeric value is then the product of
the singular values of ``J N``, ``N`` an orthonormal basis of the contacts' null space by SVD.
"""

from __future__ import annotations

import numpy as np

from ..dynamics import metrics
from ..dynamics.eigen import INDEX_SHAPES, eigen_index
from ..dynamics.kinematic import gram_eigenvalues, velocity_matrix
from .base import Lift, ObjectiveKind, Site, register
from .oracle import numeric_quantities
from .spectral import rank_deficient

__all__ = ["Yoshikawa"]


@register
class Yoshikawa(ObjectiveKind):
    """w = √det(J Jᵀ) of the point's task Jacobian (Yoshikawa 1985)."""

    name = "yoshikawa"
    directions = "none"
    units = "(m/s)^m per (rad/s)^m"
    summary = "Yoshikawa's √det(J Jᵀ), the velocity ellipsoid's volume; no direction"
    on_ellipsoid = False
    designs = True

    def lift(self, site: Site) -> Lift:
        """``−½ log det(J P Jᵀ)`` minimised; no variables or rows of its own."""
        x = site.quantities
        return Lift(minimised=[-metrics.log_volume(velocity_matrix(x.J, None, x.Jc))])

    def flat(self, problem, q: np.ndarray) -> bool:
        """``J P Jᵀ`` is singular at ``q``."""
        return rank_deficient(problem, q)

    def numeric(self, problem, q: np.ndarray, U: np.ndarray) -> float:
        """The product of ``J N``'s singular values (numeric pinocchio, numpy SVD; module doc)."""
        x = numeric_quantities(problem, q)[0]
        shape = INDEX_SHAPES[self.name]
        return float(eigen_index(gram_eigenvalues(x.J.full(), x.Jc.full()), shape.ratio,
                                 shape.power))  # fmt: skip
