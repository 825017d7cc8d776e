"""The minimum singular value σ_min of the point's task Jacobian: the objective ``minsingular``.

The smallest velocity the point reaches, over all directions, with unit joint velocities (the
velocity ellipsoid's shortest semi-axis; Klein and Blaho, "Dexterity measures for the design and
control of kinematically redundant manipulators", IJRR 1987; roboticstoolbox-python's
``manipulability(method="minsingular")``). Contacts are held: ``σ_min`` of ``J`` on the motions
they allow. 0 at a singularity, continuous through it. Bounded in the NLP by
:class:`~optimizer.objectives.spectral.SpectralIndex`'s rows.
"""

from __future__ import annotations

from ..dynamics.eigen import INDEX_SHAPES
from .base import register
from .spectral import SpectralIndex

__all__ = ["MinimumSingularValue"]


@register
class MinimumSingularValue(SpectralIndex):
    """σ_min(J) on the allowed motions (the velocity ellipsoid's shortest semi-axis)."""

    name = "minsingular"
    units = "m/s (or rad/s) per rad/s"
    summary = "the smallest singular value of the task Jacobian (shortest velocity semi-axis)"
    shape = INDEX_SHAPES["minsingular"]
