"""Asada's inertia index λ_min(Λ) / λ_max(Λ): the objective ``asada``.

``Λ = (J P_M Jᵀ)⁻¹`` is the point's task-space inertia, the generalized inertia ellipsoid of
Asada ("A geometrical representation of manipulator dynamics and its application to arm design",
J. Dyn. Sys. Meas. Control 1983), with the contacts held (``P_M``: ``M⁻¹`` on the motions they
allow, :func:`~optimizer.dynamics.kinematic.restricted_inverse`). The index is 1 where the point
feels the same inertia in every direction. For a square ``J`` it is roboticstoolbox-python's
``manipulability(method="asada")``, ``eig(J⁻ᵀ M J⁻¹)``'s ratio; for a redundant robot ``Λ`` is
the dynamically consistent inertia rather than RTB's pseudo-inverse form. The eigenvalue ratio of
``Λ`` equals that of ``Λ⁻¹ = J P_M Jᵀ``, which the NLP bounds
(:class:`~optimizer.objectives.spectral.SpectralIndex`).
"""

from __future__ import annotations

from ..dynamics.eigen import INDEX_SHAPES
from .base import register
from .spectral import SpectralIndex

__all__ = ["AsadaIndex"]


@register
class AsadaIndex(SpectralIndex):
    """λ_min(Λ) / λ_max(Λ) of the task-space inertia (1: isotropic inertia)."""

    name = "asada"
    units = "1"
    summary = "Asada's inertia isotropy λ_min/λ_max of the task-space inertia (1: isotropic)"
    shape = INDEX_SHAPES["asada"]
