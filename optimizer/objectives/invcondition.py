"""The inverse condition number σ_min / σ_max of the task Jacobian: the objective ``invcondition``.

The velocity ellipsoid's isotropy: 1 where it is a ball (an isotropic configuration), 0 where it
is flat (Salisbury and Craig, "Articulated hands: force control and kinematic issues", IJRR 1982;
roboticstoolbox-python's ``manipulability(method="invcondition")``). Unitless; contacts held.
Bounded in the NLP by :class:`~optimizer.objectives.spectral.SpectralIndex`'s two rows.
"""

from __future__ import annotations

from ..dynamics.eigen import INDEX_SHAPES
from .base import register
from .spectral import SpectralIndex

__all__ = ["InverseCondition"]


@register
class InverseCondition(SpectralIndex):
    """σ_min(J) / σ_max(J) on the allowed motions (1: isotropic)."""

    name = "invcondition"
    units = "1"
    summary = "the task Jacobian's inverse condition number σ_min/σ_max (1: isotropic)"
    shape = INDEX_SHAPES["invcondition"]
