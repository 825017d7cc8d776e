"""Joint position limits on the configuration manifold, written once.

Which coordinates they bound, their tangent-space form at a configuration, and a configuration kept
inside them.

Only Euclidean joints (``nq == nv``: revolute with limits, prismatic, the translation of a
floating base) have limits in their coordinates; a limit at or beyond
:data:`~optimizer.model.bounds.UNBOUNDED` in magnitude is no limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .bounds import bounded

__all__ = ["TangentLimits", "inside_limits", "tangent_limits"]


def _euclidean(model: pin.Model):
    """``(iq, iv)`` index pairs of the coordinates of Euclidean joints."""
    for joint in model.joints[1:]:
        if joint.nq == joint.nv:
            for i in range(joint.nq):
                yield joint.idx_q + i, joint.idx_v + i


@dataclass(frozen=True, eq=False)
class TangentLimits:
    """Limits on the tangent coordinates.

    ``lower ≤ select q ≤ upper`` (nv each; ±inf where a coordinate is unbounded or not Euclidean),
    ``select`` the nv × nq matrix that picks each Euclidean coordinate of ``q`` (zero rows
    elsewhere), and the same limits on the nq coordinates of ``q`` (``q_lower``, ``q_upper``; ±inf
    where unbounded).
    """

    lower: np.ndarray
    upper: np.ndarray
    select: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray

    def at(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on a tangent step ``δ`` at ``q`` (``q ⊕ δ`` stays inside).

        ``lower − q`` and ``upper − q`` on the Euclidean coordinates, ±inf elsewhere.
        """
        qv = self.select @ q
        return self.lower - qv, self.upper - qv

    def clip(self, q: np.ndarray) -> np.ndarray:
        """``q`` with its bounded Euclidean coordinates clipped onto the limits."""
        qv = self.select @ q
        return q + self.select.T @ (np.clip(qv, self.lower, self.upper) - qv)


def tangent_limits(model: pin.Model, lower: np.ndarray, upper: np.ndarray) -> TangentLimits:
    """The :class:`TangentLimits` of position limits ``lower``, ``upper`` (nq each)."""
    nv, nq = model.nv, model.nq
    lo, hi, select = np.full(nv, -np.inf), np.full(nv, np.inf), np.zeros((nv, nq))
    for iq, iv in _euclidean(model):
        select[iv, iq] = 1.0
        lo[iv] = lower[iq] if bounded(lower[iq]) else -np.inf  # each side on its own
        hi[iv] = upper[iq] if bounded(upper[iq]) else np.inf
    q_lower = np.where(bounded(lower), lower, -np.inf)
    q_upper = np.where(bounded(upper), upper, np.inf)
    arrays = [lo, hi, select, q_lower, q_upper]
    for a in arrays:
        a.flags.writeable = False
    return TangentLimits(*arrays)


def inside_limits(model: pin.Model, q, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """``q`` with its Euclidean coordinates clipped into the joint limits."""
    q = np.array(q, dtype=float)
    for iq, _ in _euclidean(model):
        q[iq] = np.clip(q[iq], lower[iq], upper[iq])
    return q
