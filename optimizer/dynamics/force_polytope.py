"""The exact force polytopes of a point: one arm, two arms holding one object, two arms adding up.

The forces ``f`` a point can exert when the torques ``τ = Jᵀ f + τ_bias`` must stay in their box
``τ_min ≤ τ ≤ τ_max`` (``τ_bias`` is gravity's torque, ``g(q)``, the offset the box must also
hold) form the polytope

    ``{f : τ_min − τ_bias ≤ Jᵀ f ≤ τ_max − τ_bias}``,

``2n`` half-spaces in ``m`` dimensions, bounded where ``J`` has full row rank. Its vertices are
the feasible intersections of ``m`` of the planes (at most one of each joint's pair: they are
parallel), enumerated exactly.

Two arms on one point: their **intersection** is the forces both can exert, ``{f : J1ᵀ f and
J2ᵀ f in their boxes}``; their **Minkowski sum** is the forces they exert together, ``f1 + f2``
(as pycapacity's ``force_polytope_intersection`` and ``force_polytope_sum``).
"""

from __future__ import annotations

import functools
import itertools

import numpy as np

from ..exceptions import DimensionError
from ..validate import MAX_TORQUE, real_array, vector
from .polytope import Polytope, check_box

__all__ = ["force_polytope", "force_polytope_intersection", "force_polytope_sum"]

#: A vertex may violate a half-space by this much, relative to the offsets' size.
FEASIBLE = 1e-9


def _box(J: np.ndarray, t_max, t_min, t_bias, suffix: str) -> tuple[np.ndarray, np.ndarray]:
    """The box of ``Jᵀ f``: ``(τ_min − τ_bias, τ_max − τ_bias)``, checked."""
    n = J.shape[1]
    lo, hi = check_box(t_max, t_min, (f"torque_max{suffix}", f"torque_min{suffix}"), n, "torque",
                       MAX_TORQUE, 0.0, "give τ_max > τ_min")  # fmt: skip
    bias = np.zeros(n) if t_bias is None else vector(t_bias, f"torque_bias{suffix}", n,
                                                      magnitude=MAX_TORQUE)  # fmt: skip
    return lo - bias, hi - bias


def _two_arms(J1, J2, box1: tuple, box2: tuple) -> tuple:
    """Two arms' Jacobians (on the same task axes) and their boxes of ``Jᵀ f``, checked."""
    J1 = real_array(J1, "J1", (-1, -1), magnitude=1e12)
    J2 = real_array(J2, "J2", (J1.shape[0], -1), magnitude=1e12)
    return J1, J2, _box(J1, *box1, "1"), _box(J2, *box2, "2")


@functools.lru_cache(maxsize=64)
def _patterns(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Every ``m`` of ``n`` joints, and each of their ``2^m`` choices of ``lo`` or ``hi``."""
    rows = np.array(list(itertools.combinations(range(n), m)))
    corners = np.array(list(itertools.product((0, 1), repeat=m))).T  # (m, 2^m)
    rows.flags.writeable = corners.flags.writeable = False
    return rows, corners


def _halfspace_polytope(A: np.ndarray, lo: np.ndarray, hi: np.ndarray, field: str) -> Polytope:
    """``{f : lo ≤ A f ≤ hi}`` (``A``: ``n × m``, ``m`` = 2 or 3) with its exact vertices."""
    n, m = A.shape
    if m not in (2, 3):
        raise DimensionError(f"{field}: force polytopes are computed for 2-D and 3-D points, "
                             f"not {m}-D")  # fmt: skip
    scale = max(1.0, np.abs(A).max())
    if n < m or np.linalg.matrix_rank(A, tol=1e-10 * scale) < m:
        raise DimensionError(
            f"{field}: the Jacobian loses rank here, so the force polytope is unbounded (a force "
            "along its null space needs no torque)"
        )
    size = max(1.0, np.abs(lo).max(), np.abs(hi).max())
    rows, corners = _patterns(n, m)
    rows = rows[np.abs(np.linalg.det(A[rows])) > 1e-12 * scale**m]  # independent planes
    K = A[rows]  # (C, m, m): each m joints' planes
    bounds = np.stack([lo, hi])  # (2, n)
    sides = bounds[corners[None, :, :], rows[:, :, None]]  # (C, m, 2^m)
    candidates = np.linalg.solve(K, sides).transpose(0, 2, 1).reshape(-1, m)
    values = candidates @ A.T
    tol = FEASIBLE * size
    vertices = candidates[np.all((values >= lo - tol) & (values <= hi + tol), axis=1)]
    if not len(vertices):
        raise DimensionError(f"{field}: the torque box cannot hold the bias here: no force is "
                             "feasible (the polytope is empty)")  # fmt: skip
    # a vertex on more than m planes comes once per m of them: keep one of each
    gap = np.abs(vertices[:, None, :] - vertices[None, :, :]).max(axis=2)
    repeated = np.triu(gap <= FEASIBLE * max(1.0, np.abs(vertices).max()), 1).any(axis=0)
    vertices = vertices[~repeated]
    if m == 2:  # counter-clockwise about the centroid
        d = vertices - vertices.mean(axis=0)
        vertices = vertices[np.argsort(np.arctan2(d[:, 1], d[:, 0]))]
    norms = np.linalg.norm(A, axis=1)
    keep = norms > 0
    normals = np.vstack([A[keep], -A[keep]]) / np.r_[norms[keep], norms[keep]][:, None]
    offsets = np.r_[hi[keep], -lo[keep]] / np.r_[norms[keep], norms[keep]]
    return Polytope(vertices=vertices, normals=normals, offsets=offsets)


def _from_points(points: np.ndarray, field: str) -> Polytope:
    """The convex hull of ``points`` as a :class:`Polytope` (vertices counter-clockwise in 2-D)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except QhullError as error:
        raise DimensionError(f"{field}: the force polytope is flat or degenerate here "
                             f"({error!s:.80})") from None  # fmt: skip
    normals, offsets = hull.equations[:, :-1], -hull.equations[:, -1]
    return Polytope(vertices=points[hull.vertices], normals=normals, offsets=offsets)


def force_polytope(J, torque_max, torque_min=None, torque_bias=None) -> Polytope:
    """The exact force polytope ``{f : τ_min − τ_bias ≤ Jᵀ f ≤ τ_max − τ_bias}``.

    Args:
        J: the task Jacobian (``m × n``, ``m`` = 2 or 3, full row rank).
        torque_max: ``τ_max`` per joint.
        torque_min: ``τ_min`` per joint, or ``None`` for ``−τ_max``.
        torque_bias: the torques the box must also hold (gravity's ``g(q)``), or ``None``.

    Returns:
        The :class:`~optimizer.dynamics.polytope.Polytope` of the forces (N, or N m).

    Raises:
        DimensionError: a bad ``J``, a rank-deficient one (unbounded set), or an empty set.
        LimitError: a torque box that is not finite or is empty (naming the joint).
    """
    J = real_array(J, "J", (-1, -1), magnitude=1e12)
    lo, hi = _box(J, torque_max, torque_min, torque_bias, "")
    return _halfspace_polytope(J.T, lo, hi, "J")


def force_polytope_intersection(
    J1, J2, torque_max1, torque_max2, torque_min1=None, torque_min2=None,
    torque_bias1=None, torque_bias2=None,
) -> Polytope:  # fmt: skip
    """The forces both arms can exert at one point: both boxes hold (two stacked polytopes).

    Args:
        J1: the first arm's task Jacobian (``m × n1``).
        J2: the second arm's (``m × n2``).
        torque_max1: the first arm's ``τ_max``.
        torque_max2: the second arm's.
        torque_min1: the first arm's ``τ_min``, or ``None`` for ``−τ_max``.
        torque_min2: the second arm's.
        torque_bias1: the first arm's bias torques, or ``None``.
        torque_bias2: the second arm's.

    Returns:
        The :class:`~optimizer.dynamics.polytope.Polytope`.

    Raises:
        DimensionError: bad Jacobians (or of different task sizes), or an empty or unbounded set.
        LimitError: a bad torque box (naming the arm's joint).
    """
    boxes = (torque_max1, torque_min1, torque_bias1), (torque_max2, torque_min2, torque_bias2)
    J1, J2, (lo1, hi1), (lo2, hi2) = _two_arms(J1, J2, *boxes)
    A = np.vstack([J1.T, J2.T])
    return _halfspace_polytope(A, np.r_[lo1, lo2], np.r_[hi1, hi2], "J1, J2")


def force_polytope_sum(
    J1, J2, torque_max1, torque_max2, torque_min1=None, torque_min2=None,
    torque_bias1=None, torque_bias2=None,
) -> Polytope:  # fmt: skip
    """The forces two arms exert together at one point: the Minkowski sum of their polytopes.

    Args:
        J1: the first arm's task Jacobian (``m × n1``).
        J2: the second arm's (``m × n2``).
        torque_max1: the first arm's ``τ_max``.
        torque_max2: the second arm's.
        torque_min1: the first arm's ``τ_min``, or ``None`` for ``−τ_max``.
        torque_min2: the second arm's.
        torque_bias1: the first arm's bias torques, or ``None``.
        torque_bias2: the second arm's.

    Returns:
        The :class:`~optimizer.dynamics.polytope.Polytope` (the hull of the vertices' sums).

    Raises:
        DimensionError: bad Jacobians (or of different task sizes), or an empty or unbounded set.
        LimitError: a bad torque box (naming the arm's joint).
    """
    boxes = (torque_max1, torque_min1, torque_bias1), (torque_max2, torque_min2, torque_bias2)
    J1, J2, (lo1, hi1), (lo2, hi2) = _two_arms(J1, J2, *boxes)
    P1 = _halfspace_polytope(J1.T, lo1, hi1, "J1").vertices
    P2 = _halfspace_polytope(J2.T, lo2, hi2, "J2").vertices
    return _from_points((P1[:, None, :] + P2[None, :, :]).reshape(-1, J1.shape[0]), "J1, J2")
