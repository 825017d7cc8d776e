"""The ellipsoid's volume √det A (§4): the objective ``volume``.

No direction. Defined wherever the ellipsoid is not flat; 0 at a flat one.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics import metrics
from ..dynamics.ellipsoid import ill_conditioned
from .base import ObjectiveKind, register

__all__ = ["Volume"]


@register
class Volume(ObjectiveKind):
    """√det A (§4), the volume up to the unit ball's."""

    name = "volume"
    directions = "none"
    units = "(m/s²)^m per unit of the weighting's norm"
    designs = True
    summary = "√det A (§4), the ellipsoid's volume; no direction"

    def log_values(self, A: ca.SX, U: ca.SX) -> list[ca.SX]:
        """``log √det A``."""
        return [metrics.log_volume(A)]

    def value(self, ellipsoid, U: np.ndarray) -> float:
        """√det A."""
        return ellipsoid.volume

    def defined(self, ellipsoid, U: np.ndarray) -> bool:
        """Where the ellipsoid is not flat."""
        return not ill_conditioned(ellipsoid.A)
