"""The exact projection of a polytope onto 2 or 3 coordinates, from LP support queries.

The feasible accelerations ``P = {Jp τ + p̈vg : τ ∈ T}`` are the image of a polytope ``T`` under
a linear map. Their support point along ``w``, ``argmax {wᵀ p : p ∈ P}``, is one LP over ``T``;
from support points alone the projection is built exactly:

- **2-D**, the iterative projection of Bretl and Lall ("Testing static equilibrium for legged
  robots", IEEE T-RO 2008): keep the polygon of the support points found so far (inside ``P``);
  for each of its edges not yet confirmed, query the support along the edge's outward normal. A
  support value beyond the edge adds that point between the edge's ends; one on the edge (to the
  tolerance) confirms the edge as a facet of ``P``. The same loop runs in C
  (``optimizer.dynamics._lp``, for
  :func:`~optimizer.dynamics.capability.feasible_accelerations`; :func:`finish_polygon` finishes
  its ring); where one of its LPs is not clean it hands the polygon back to this module's loop.
- **3-D**, its counterpart by incremental convex hull: the hull of the support points, each of
  its facets queried along its outward normal; points beyond a facet join the hull, which is
  rebuilt, until every facet is confirmed.

At the end every facet of the inner hull (whose points lie in ``P``) is a supporting plane of ``P``
to the tolerance ``ε``, so the hull and ``P`` are within ``ε`` of each other (Hausdorff): the
result is exact to ``ε``. A polytope has finitely many facets, so the loop ends; it is also
capped at :data:`MAX_QUERIES` support queries.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..exceptions import DimensionError, NumericalError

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
    return finish_polygon(np.array(ring), tol)


def finish_polygon(vertices: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(vertices, normals, offsets)`` of a counter-clockwise ring of confirmed support points.

    Points in the middle of an edge (to ``tol``) are dropped; fewer than three corners is flat.
    """
    keep = []
    for j in range(len(vertices)):  # drop points in the middle of an edge
        prev, nxt = vertices[j - 1], vertices[(j + 1) % len(vertices)]
        edge = nxt - prev
        cross = edge[0] * (vertices[j] - prev)[1] - edge[1] * (vertices[j] - prev)[0]
        if abs(cross) > tol * np.linalg.norm(edge):
            keep.append(j)
    vertices = vertices[keep]
    if len(vertices) < 3:
        raise _flat()
    edges = np.roll(vertices, -1, axis=0) - vertices
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.einsum("ij,ij->i", normals, vertices)
    return vertices, normals, offsets


def _hull(points: np.ndarray) -> ConvexHull:
    try:
        return ConvexHull(points, incremental=True)
    except QhullError:  # all points in a plane (or fewer than 4)
        raise _flat() from None


def _grow(hull: ConvexHull, new: np.ndarray, tol: float) -> ConvexHull:
    """The hull with the ``new`` points added (each once: several facets may find one vertex)."""
    _, first = np.unique(np.round(new / tol), axis=0, return_index=True)
    new = new[np.sort(first)]
    try:
        hull.add_points(new)
        return hull
    except QhullError:  # qhull's incremental step refused: build the hull afresh
        hull.close()
        return _hull(np.vstack([hull.points, new]))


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
    #: Each triangle normal queried, with the support value found along it: a valid half-space of
    #: the set whatever the triangle's shape (its plane need not be accurate, its support is).
    confirmed: dict[tuple, float] = {}
    while True:
        keys = [tuple(k) for k in np.round(hull.equations[:, :3], 12)]
        open_ = [i for i, key in enumerate(keys) if key not in confirmed]
        if not open_:
            break
        equations = hull.equations[open_]
        found = support.many(equations[:, :3])  # one compiled call for the round's facets
        beyond = np.einsum("ij,ij->i", equations[:, :3], found) + equations[:, 3] > tol
        for i, far, p in zip(open_, beyond, found, strict=True):
            if not far:
                confirmed[keys[i]] = max(float(hull.equations[i, :3] @ p), -hull.equations[i, 3])
        if not beyond.any():
            continue
        hull = _grow(hull, found[beyond], tol)
    hull.close()
    keys = list(map(tuple, np.round(hull.equations[:, :3], 12)))
    unique = {k: confirmed[k] for k in keys}  # this hull's facets only (all confirmed)
    normals = np.array(list(unique))
    offsets = np.array(list(unique.values()))
    # A hull point is a corner when the triangles around it face three independent ways; a point
    # inside a facet or an edge (a support query along a facet's normal can return one) is not.
    incident: dict[int, list[int]] = {}
    for t, simplex in enumerate(hull.simplices):
        for i in simplex:
            incident.setdefault(int(i), []).append(t)
    vertices = [
        hull.points[i]
        for i, triangles in sorted(incident.items())
        if np.linalg.svd(hull.equations[triangles, :3], compute_uv=False)[-1] > 1e-9
        and len(triangles) >= 3
    ]
    return np.array(vertices).reshape(-1, 3), normals, offsets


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
