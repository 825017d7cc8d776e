"""The friction capability c(q, u): the objective ``capability``.

The largest acceleration of the point along ``u`` that the torque box and the contacts' friction
cones allow (:mod:`optimizer.dynamics.capability`, an LP at each configuration); several
directions: the smallest. Defined wherever the stance can be held (else the LP is empty). Its NLP
carries the torques and α as variables (:mod:`optimizer.optimize.solvers.capability`): it is not a
function of the ellipsoid, and today only the IPOPT multi-start takes it.
"""

from __future__ import annotations

import numpy as np

from .base import ObjectiveKind, register

__all__ = ["Capability"]


@register
class Capability(ObjectiveKind):
    """c(q, u) under the torque box and the friction cones (the smallest over the directions)."""

    name = "capability"
    directions = "some"
    units = "m/s² (or rad/s²)"
    summary = "the largest acceleration along the direction under the torque box and the cones"
    on_ellipsoid = False
    compiled = False
    tracks = False
    realtime = False

    def value(self, ellipsoid, U: np.ndarray) -> float:
        """Not a function of the ellipsoid: the capability LP gives it."""
        raise NotImplementedError("the capability's value is its LP's (dynamics.capability)")
