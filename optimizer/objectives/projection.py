"""The projection s of the ellipsoid on a direction (eq 35): the objective ``projection``.

Defined wherever the ellipsoid has extent along the direction (``uᵀ A u > 0``).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics import metrics
from .base import ObjectiveKind, register

__all__ = ["Projection"]


@register
class Projection(ObjectiveKind):
    """s (eq 35) along one direction."""

    name = "projection"
    directions = "one"
    units = "m/s² (or rad/s²) per unit of the weighting's norm"
    designs = True
    summary = "s (eq 35), the ellipsoid's projection on the direction"

    def log_values(self, A: ca.SX, U: ca.SX) -> list[ca.SX]:
        """``log s`` along the direction."""
        return [metrics.log_projection(A, U[:, 0])]

    def value(self, ellipsoid, U: np.ndarray) -> float:
        """The projection s along the direction."""
        return ellipsoid.projection(U[:, 0])

    def defined(self, ellipsoid, U: np.ndarray) -> bool:
        """Where the ellipsoid has extent along the direction."""
        return ellipsoid.projection(U[:, 0]) > 0
