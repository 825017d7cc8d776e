"""Exact feasible sets of the point's acceleration (Figs 1–3).

Under box torque limits ``|τ_i| ≤ τ_i,max`` the feasible accelerations ``p̈ = Jp τ + p̈vg``
(eq 11) form a zonotope: the Minkowski sum of the segments ``[−1, 1] τ_i,max Jp[:, i]``. Its
facets are known in closed form (normals orthogonal to m−1 generators), so it is exact for any
number of actuators, contacts included (they are in ``Jp``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..exceptions import DimensionError, LimitError
from ..validate import (
    MAX_NORM,
    MAX_TORQUE,
    MIN_NORM,
    MIN_TORQUE,
    integer,
    real_array,
    scalar,
    vector,
)


@dataclass(frozen=True)
class Polytope:
    """``{x : normals @ x ≤ offsets}`` with its ``vertices`` (counter-clockwise in 2-D)."""

    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray

    def contains(self, points: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        """Which rows of ``points`` satisfy ``normals · p ≤ offsets`` (relative ``tolerance``)."""
        points = np.atleast_2d(points)
        scale = max(1.0, np.abs(self.offsets).max())
        return np.all(points @ self.normals.T <= self.offsets + tolerance * scale, axis=1)


def _facet_normals(G: np.ndarray) -> np.ndarray:
    """Unit normals orthogonal to every (m−1)-subset of independent generators (columns)."""
    m, k = G.shape
    normals = []
    for subset in itertools.combinations(range(k), m - 1):
        if m == 2:
            g = G[:, subset[0]]
            n = np.array([-g[1], g[0]])
        else:
            n = np.cross(G[:, subset[0]], G[:, subset[1]])
        norm = np.linalg.norm(n)
        if norm > 1e-12 * max(1.0, np.abs(G).max() ** (m - 1)):
            normals.append(n / norm)
    return np.array(normals)


def acceleration_polytope(Jp: np.ndarray, torque_limits: np.ndarray, center=None) -> Polytope:
    """The exact set ``{Jp τ + center : |τ_i| ≤ τ_i,max}`` for 2-D or 3-D task spaces.

    Args:
        Jp: the torque-to-acceleration map of eq 11 (``m × k``).
        torque_limits: ``τ_max`` per actuator.
        center: ``p̈vg`` (eq 13), or ``None`` for 0.

    Returns:
        The zonotope as a :class:`Polytope`.

    Raises:
        DimensionError: a bad argument, a task space that is not 2-D or 3-D, or a flat set.
    """
    Jp = real_array(Jp, "Jp", (-1, -1), magnitude=1e12)
    k = Jp.shape[1]
    tau = vector(torque_limits, "torque_limits", k, magnitude=None)
    if np.any(tau < MIN_TORQUE) or np.any(tau > MAX_TORQUE):
        raise DimensionError(
            f"torque_limits: give positive limits in [{MIN_TORQUE:g}, {MAX_TORQUE:g}], got "
            f"{tau.tolist()}"
        )
    c = np.zeros(Jp.shape[0]) if center is None else vector(center, "center", Jp.shape[0],
                                                              magnitude=1e12)  # fmt: skip
    return zonotope(Jp * tau, c, "Jp")


def zonotope(G: np.ndarray, c: np.ndarray, field: str = "G") -> Polytope:
    """The zonotope ``{c + G x : |x_i| ≤ 1}`` (the image of a box) in 2-D or 3-D, exactly.

    Its facets are normal to every ``m − 1`` independent generators (the columns of ``G``).

    Args:
        G: the generators as columns (``m × k``).
        c: the centre.
        field: the name errors give ``G``.

    Returns:
        The :class:`Polytope`.

    Raises:
        DimensionError: ``m`` is not 2 or 3, or the set is flat.
    """
    m = G.shape[0]
    if m not in (2, 3):
        raise DimensionError(f"{field}: polytopes are computed for 2-D and 3-D task spaces, not "
                             f"{m}-D")  # fmt: skip
    normals = _facet_normals(G)
    if normals.size == 0 or np.linalg.matrix_rank(G, tol=1e-10 * np.abs(G).max()) < m:
        raise DimensionError(f"{field}: the map does not span the task space: the set is flat")
    support = np.abs(normals @ G).sum(axis=1)
    normals = np.vstack([normals, -normals])
    offsets = np.concatenate([support, support]) + normals @ c
    # Each facet is c + Σ sign(nᵀg) g over the generators off the facet, plus the box of the
    # generators lying in it; its corners, over all facets, are the zonotope's vertices.
    candidates = []
    for n in normals:
        projections = n @ G
        in_facet = np.abs(projections) <= 1e-9 * np.abs(projections).max()
        base = c + G[:, ~in_facet] @ np.sign(projections[~in_facet])
        for corner in itertools.product((-1.0, 1.0), repeat=int(in_facet.sum())):
            candidates.append(base + G[:, in_facet] @ np.array(corner))
    candidates = np.array(candidates)
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(candidates)
    except QhullError as error:  # a degenerate or badly scaled set
        raise DimensionError(
            f"{field}: the polytope is degenerate at this scale ({error!s:.80})"
        ) from None
    vertices = candidates[hull.vertices]
    return Polytope(vertices=vertices, normals=normals, offsets=offsets)


def velocity_polytope(J: np.ndarray, velocity_max, velocity_min=None) -> Polytope:
    """The exact set ``{J q̇ : q̇_min ≤ q̇ ≤ q̇_max}`` of the point's velocities (2-D or 3-D).

    The image of the joint-velocity box, a zonotope (:func:`zonotope`) centred at
    ``J (q̇_max + q̇_min) / 2``, as pycapacity's ``velocity_polytope``.

    Args:
        J: the task Jacobian (``m × n``).
        velocity_max: ``q̇_max`` per joint.
        velocity_min: ``q̇_min`` per joint, below ``q̇_max``; ``None`` for ``−q̇_max``.

    Returns:
        The :class:`Polytope`.

    Raises:
        DimensionError: a bad ``J``, a task space that is not 2-D or 3-D, or a flat set.
        LimitError: a limit that is not finite, or a box that is empty (naming the joint).
    """
    J = real_array(J, "J", (-1, -1), magnitude=1e12)
    lo, hi = check_box(velocity_max, velocity_min, ("velocity_max", "velocity_min"), J.shape[1],
                       "velocity", 1e6, 1e-12,
                       "give q̇_max > q̇_min, e.g. a positive q̇_max alone")  # fmt: skip
    return zonotope(J * ((hi - lo) / 2), J @ ((hi + lo) / 2), "J")


def check_box(
    maximum, minimum, fields: tuple[str, str], size: int, what: str, bound: float, gap: float,
    hint: str,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """A per-joint box ``[minimum, maximum]`` as ``(lo, hi)``, or a :class:`LimitError`.

    Args:
        maximum: the upper ends.
        minimum: the lower ends, or ``None`` for ``−maximum``.
        fields: the two arguments' names, for the messages.
        size: how many joints.
        what: what the box bounds (``"velocity"``, ``"torque"``), for the message.
        bound: the largest magnitude of an end.
        gap: each box's least width (above it, not at it).
        hint: what to give instead.

    Returns:
        ``(lo, hi)``.

    Raises:
        LimitError: an end that is not finite or beyond ``bound``, or a box narrower than
            ``gap``, naming the first such joint.
        DimensionError: not ``size`` numbers.
    """
    hi = vector(maximum, fields[0], size, magnitude=None, finite=False)
    lo = -hi if minimum is None else vector(minimum, fields[1], size, magnitude=None,
                                            finite=False)  # fmt: skip
    bad = np.flatnonzero(~(np.isfinite(hi) & np.isfinite(lo) & (hi - lo > gap)
                           & (np.abs(hi) <= bound) & (np.abs(lo) <= bound)))  # fmt: skip
    if bad.size:
        i = int(bad[0])
        raise LimitError(
            f"{fields[0]}[{i}]: joint {i}'s {what} box [{lo[i]:g}, {hi[i]:g}] must be finite, "
            f"within ±{bound:g} and not empty ({hint})"
        )
    return lo, hi


def torque_and_acceleration_region(
    Jp: np.ndarray,
    torque_limits: np.ndarray,
    Jq: np.ndarray,
    Wq: np.ndarray,
    norm: float = 1.0,
    offset: np.ndarray | None = None,
    center=None,
    directions: int = 180,
) -> np.ndarray:
    """Boundary points of the 2-D region of Figs 2–3.

    Boundary points of the 2-D set
    ``{Jp τ + center : |τ_i| ≤ τ_i,max, (Jq τ + b)ᵀ Wq (Jq τ + b) ≤ c²}`` (the coloured regions of
    Figs 2–3; ``b`` is the ``−M⁻¹ Jcᵀ fvg`` term of eq 29, zero without gravity and velocity).

    The set is convex; each boundary point maximises ``nᵀ Jp τ`` for one of ``directions`` unit
    vectors ``n`` (a small convex program). Returned counter-clockwise, ``directions × 2``.

    Args:
        Jp: eq 11's torque-to-acceleration map (``2 × k``).
        torque_limits: ``τ_max`` per actuator.
        Jq: eq 7's torque-to-joint-acceleration map (``n × k``).
        Wq: the joint-acceleration weighting (``n × n``).
        norm: the bound ``c``.
        offset: ``b``, or ``None`` for zero.
        center: ``p̈vg``, or ``None`` for zero.
        directions: how many boundary points.

    Returns:
        The boundary points (``directions × 2``), counter-clockwise.

    Raises:
        DimensionError: a bad argument, or an empty region.
    """
    Jp = real_array(Jp, "Jp", (2, -1), magnitude=None)
    directions = integer(directions, "directions", low=3, high=100_000)
    k = Jp.shape[1]
    tau_max = vector(torque_limits, "torque_limits", k, magnitude=None)
    if np.any(tau_max < MIN_TORQUE) or np.any(tau_max > MAX_TORQUE):
        raise DimensionError(
            f"torque_limits: give k = {k} values in [{MIN_TORQUE:g}, {MAX_TORQUE:g}]"
        )
    Jq = real_array(Jq, "Jq", (-1, k), magnitude=None)
    n = Jq.shape[0]
    Wq = real_array(Wq, "Wq", (n, n), magnitude=None)
    norm = scalar(norm, "norm", low=MIN_NORM, high=MAX_NORM)
    b = np.zeros(n) if offset is None else vector(offset, "offset", n, magnitude=None)
    c = np.zeros(2) if center is None else vector(center, "center", 2, magnitude=None)
    H = Jq.T @ Wq @ Jq
    g = Jq.T @ Wq @ b
    r = float(norm) ** 2 - b @ Wq @ b
    if r <= 0:
        raise DimensionError("no torque satisfies the acceleration bound: the region is empty")
    constraint = {
        "type": "ineq",
        "fun": lambda t: r - t @ H @ t - 2 * g @ t,
        "jac": lambda t: -2 * H @ t - 2 * g,
    }
    from scipy.optimize import minimize

    points = []
    start = np.zeros(Jp.shape[1])
    for angle in np.linspace(0.0, 2 * np.pi, directions, endpoint=False):
        w = Jp.T @ np.array([np.cos(angle), np.sin(angle)])
        result = minimize(
            lambda t, w=w: -w @ t,
            start,
            jac=lambda t, w=w: -w,
            method="SLSQP",
            bounds=list(zip(-tau_max, tau_max, strict=True)),
            constraints=[constraint],
            options={"ftol": 1e-12, "maxiter": 200},
        )
        points.append(Jp @ result.x + c)
    return np.array(points)
