"""The exact projection of a polytope onto 2 or 3 coordinates, from LP support queries.

The feasible accelerations ``P = {Jp τ + p̈vg : τ ∈ T}`` are the image of a polytope ``T`` under
a linear map. Their support point along ``w``, ``argmax {wᵀ p : p ∈ P}``, is one LP over ``T``;
from support points alone the projection is built exactly:

- **2-D**, the iterative projection of Bretl and Lall ("Testing static equilibrium for legged
  robots", IEEE T-RO 2008): keep the polygon of the support points found so far (inside ``P``);
  for each of its edges not yet confirmed, query the support along the edge's outward normal. A
  support value beyond the edge adds that point between the edge's ends; one on the edge (to the
  tolerance) confirms the edge as a facet of ``P``.
- **3-D**, its counterpart by incremental convex hull: the hull of the support points, each of
  its facets queried along its outward normal; points beyond a facet join the hull, until every
  facet is confirmed.

Both loops run in C (``optimizer.dynamics._lp``, for
:func:`~optimizer.dynamics.capability.feasible_accelerations`): the 3-D one keeps its hull in
qhull's incremental mode, and every support LP is the compiled simplex's, certified. This module's
loops are where they hand over when an LP in them cannot be certified, or the set is flat.

At the end every facet of the inner hull (whose points lie in ``P``) is a supporting plane of ``P``
to the tolerance ``ε``, so the hull and ``P`` are within ``ε`` of each other (Hausdorff): the
result is exact to ``ε``. A polytope has finitely many facets, so the loop ends; it is also
capped at :data:`MAX_QUERIES` support queries.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import DimensionError, NumericalError

if TYPE_CHECKING:
    from scipy.spatial import ConvexHull

__all__ = ["MAX_QUERIES", "project"]

#: Support queries allowed for one projection (a 3-D Solo12 polytope takes a few hundred).
MAX_QUERIES = 20_000

#: ``support(W)``: the support points (rows) of the unit directions ``W`` (rows).
Support = Callable[[np.ndarray], np.ndarray]
#: The first queries' directions are turned off the axes by these (any generic turn will do).
_ANGLE = 0.3141592653589793 / 3
_TURN = np.linalg.qr(np.array([[0.9, 0.3, -0.2], [-0.25, 0.8, 0.4], [0.35, -0.3, 0.85]]))[0]


def _flat() -> DimensionError:
    return DimensionError(
        "the feasible set of the point's acceleration is flat (it has no interior in the task "
        "space): the torques cannot accelerate the point along every task axis here; use fewer "
        "task axes or another configuration"
    )


class _Counter:
    """The support oracle, counting its queries and refusing more than :data:`MAX_QUERIES`."""

    def __init__(self, support: Support) -> None:
        self.support, self.queries = support, 0

    def many(self, W: np.ndarray) -> np.ndarray:
        """The support points of the rows of ``W`` (normalised here), one per row."""
        self.queries += len(W)
        if self.queries > MAX_QUERIES:
            raise NumericalError(
                f"the projection did not close within {MAX_QUERIES} support queries: the "
                "polytope is badly scaled; loosen the tolerance"
            )
        return self.support(W / np.linalg.norm(W, axis=1, keepdims=True))

    def __call__(self, w: np.ndarray) -> np.ndarray:
        return self.many(np.atleast_2d(w))[0]


def _polygon(support: _Counter, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    angles = 2 * np.pi * np.arange(3) / 3 + _ANGLE
    points = [support(np.array([np.cos(a), np.sin(a)])) for a in angles]
    center = np.mean(points, axis=0)
    order = np.argsort([np.arctan2(*(p - center)[::-1]) for p in points])
    ring = [points[i] for i in order]
    if max(np.linalg.norm(p - ring[0]) for p in ring) <= tol:
        raise _flat()
    confirmed: list[bool] = [False] * len(ring)  # edge i runs from ring[i] to ring[i + 1]
    i = 0
    while not all(confirmed):
        if confirmed[i % len(ring)]:
            i += 1
            continue
        i %= len(ring)
        a, b = ring[i], ring[(i + 1) % len(ring)]
        edge = b - a
        if np.linalg.norm(edge) <= tol:  # a repeated point: drop it
            del ring[(i + 1) % len(ring)]
            del confirmed[(i + 1) % len(confirmed)]
            if len(ring) < 2:
                raise _flat()
            continue
        normal = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)
        p = support(normal)
        if normal @ (p - a) > tol:
            ring.insert(i + 1, p)
            confirmed.insert(i + 1, False)
        else:
            confirmed[i] = True
    return _finish_polygon(np.array(ring), tol)


def _finish_polygon(vertices: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(vertices, normals, offsets)`` of a counter-clockwise ring of confirmed support points.

    Points in the middle of an edge (to ``tol``) are dropped; fewer than three corners is flat.
    """
    # drop points in the middle of an edge: within tol of the line through their neighbours
    prev, nxt = np.roll(vertices, 1, axis=0), np.roll(vertices, -1, axis=0)
    edge, arm = nxt - prev, vertices - prev
    cross = edge[:, 0] * arm[:, 1] - edge[:, 1] * arm[:, 0]
    vertices = vertices[np.abs(cross) > tol * np.hypot(edge[:, 0], edge[:, 1])]
    if len(vertices) < 3:
        raise _flat()
    edges = np.roll(vertices, -1, axis=0) - vertices
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.einsum("ij,ij->i", normals, vertices)
    return vertices, normals, offsets


def _hull(points: np.ndarray) -> ConvexHull:
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ConvexHull(points, incremental=True)
    except QhullError:  # all points in a plane (or fewer than 4)
        raise _flat() from None


def _grow(hull: ConvexHull, new: np.ndarray, tol: float) -> ConvexHull:
    """The hull with the ``new`` points added (each once: several facets may find one vertex)."""
    _, first = np.unique(np.round(new / tol), axis=0, return_index=True)
    new = new[np.sort(first)]
    from scipy.spatial import QhullError

    try:
        hull.add_points(new)
        return hull
    except QhullError:  # qhull's incremental step refused: build the hull afresh
        hull.close()
        return _hull(np.vstack([hull.points, new]))


def _keys(normals: np.ndarray) -> np.ndarray:
    """One hashable key a row: the unit normal rounded to 12 digits (``-0.0`` made ``0.0``)."""
    rounded = np.ascontiguousarray(np.round(normals, 12) + 0.0)
    return rounded.view(np.dtype((np.void, rounded.itemsize * 3))).ravel()


def _corners(points: np.ndarray, simplices: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The hull points that are corners: the triangles around them face three independent ways.

    A point inside a facet or an edge (a support query along a facet's normal can return one) is
    not. The smallest singular value of a point's incident normals is that of their Gram matrix.
    """
    gram = np.zeros((len(points), 3, 3))
    count = np.zeros(len(points), dtype=int)
    outer = normals[:, :, None] * normals[:, None, :]
    for column in simplices.T:
        np.add.at(gram, column, outer)
        np.add.at(count, column, 1)
    smallest = np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, 0], 0.0))
    return points[(count >= 3) & (smallest > 1e-9)]


def _polyhedron(support: _Counter, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 3-D loop; ``support`` answers a batch of directions (rows) with a batch of points."""
    # Six directions off the axes, where a robot's symmetry puts facets (a support query along a
    # facet's normal may return any point of it, not a vertex).
    directions = np.vstack([_TURN, -_TURN])
    points = support.many(directions)
    spread = points - points.mean(axis=0)
    if np.linalg.matrix_rank(spread, tol=tol) < 3:
        # The six supports can lie in a plane of a thin set: ask along that plane's normal.
        normal = np.linalg.svd(spread)[2][-1]
        points = np.vstack([points, support.many(np.array([normal, -normal]))])
    hull = _hull(points)
    # Each triangle normal queried (by key), with the support value found along it: a valid
    # half-space of the set whatever the triangle's shape (its plane need not be accurate, its
    # support is).
    known = np.zeros(0, dtype=_keys(np.zeros((1, 3))).dtype)
    values = np.zeros(0)
    while True:
        keys = _keys(hull.equations[:, :3])
        open_ = ~np.isin(keys, known)
        if not open_.any():
            break
        equations = hull.equations[open_]
        found = support.many(equations[:, :3])  # one compiled call for the round's facets
        along = np.einsum("ij,ij->i", equations[:, :3], found)
        beyond = along + equations[:, 3] > tol
        known = np.concatenate([known, keys[open_][~beyond]])
        values = np.concatenate([values, np.maximum(along, -equations[:, 3])[~beyond]])
        if beyond.any():
            hull = _grow(hull, found[beyond], tol)
    hull.close()
    # this hull's facets only (all confirmed), each with the largest support value found
    unique, first = np.unique(keys, return_index=True)
    normals = hull.equations[first, :3]
    offsets = np.full(len(unique), -np.inf)
    current = np.isin(known, unique)
    np.maximum.at(offsets, np.searchsorted(unique, known[current]), values[current])
    vertices = _corners(hull.points, hull.simplices, hull.equations[:, :3])
    return vertices.reshape(-1, 3), normals, offsets


def project(support: Support, dimension: int, tolerance: float) -> tuple[np.ndarray, ...]:
    """``(vertices, normals, offsets, queries)`` of the polytope ``support`` describes.

    ``support(W)`` returns, for each unit row ``w`` of ``W``, a point of the polytope maximising
    ``wᵀp``; ``tolerance`` is absolute. Raises :class:`DimensionError` when the polytope is flat.
    """
    counter = _Counter(support)
    if dimension == 2:
        vertices, normals, offsets = _polygon(counter, tolerance)
    elif dimension == 3:
        vertices, normals, offsets = _polyhedron(counter, tolerance)
    else:
        raise DimensionError(
            f"point: polytopes are computed for 2-D and 3-D task spaces, not {dimension}-D"
        )
    return vertices, normals, offsets, counter.queries
