"""The length d of the ellipsoid along a direction (eq 33): the objective ``length``.

Several directions: the smallest d over them (a max-min, in epigraph form). Defined wherever the
ellipsoid is not flat (d needs ``A⁻¹``); at a flat ellipsoid the numeric value is its extent
along its span, 0 off it (:meth:`~optimizer.dynamics.ellipsoid.Ellipsoid.length`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics import metrics
from ..dynamics.ellipsoid import ill_conditioned
from .base import ObjectiveKind, register

__all__ = ["Length"]


@register
class Length(ObjectiveKind):
    """d (eq 33), or the smallest d over several directions."""

    name = "length"
    directions = "some"
    units = "m/s² (or rad/s²) per unit of the weighting's norm"
    summary = "d (eq 33) along the direction; several directions: the smallest"
    designs = True

    def log_values(self, A: ca.SX, U: ca.SX) -> list[ca.SX]:
        """``log d`` along each direction."""
        return [metrics.log_length(A, U[:, i]) for i in range(U.shape[1])]

    def value(self, ellipsoid, U: np.ndarray) -> float:
        """The smallest d along the columns of ``U``."""
        return min(ellipsoid.length(U[:, i]) for i in range(U.shape[1]))

    def defined(self, ellipsoid, U: np.ndarray) -> bool:
        """Where the ellipsoid is not flat (d of eq 33 needs ``A⁻¹``)."""
        return not ill_conditioned(ellipsoid.A)
