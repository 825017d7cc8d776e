"""The exact feasible accelerations under the torque box and the friction cones, and the capability.

With the torque box ``τ_min ≤ τ ≤ τ_max`` and the cones of eq F1 (``G τ ≤ h``,
:mod:`optimizer.dynamics.friction`), the point's feasible accelerations are the polytope

    ``P = {Jp τ + p̈vg : τ_min ≤ τ ≤ τ_max, G τ ≤ h}``                               (F2)

(eq 11's image of a polytope), computed exactly by projection
(:mod:`optimizer.dynamics.projection`): :func:`feasible_accelerations`. Without friction
contacts ``G`` is empty and ``P`` is the torque box's zonotope of
:func:`~optimizer.dynamics.polytope.acceleration_polytope`. The capability along a unit
direction ``u`` is the largest acceleration along it that ``P`` holds,

    ``c(q, u) = max {α : α u ∈ P}``,                                                (F3)

one LP in ``(τ, α)``: :func:`capability`. ``P`` is empty when no torque in the box holds every
contact in its cone: the stance cannot be held within the limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import DimensionError, NumericalError
from ..validate import accepts
from . import _lp
from .ellipsoid import State, state, unit_direction
from .friction import contact_cones, has_friction, reaction_constraints, reactions
from .lp import DenseLP, LPSolution, solve_lp
from .polytope import Polytope, acceleration_polytope
from .projection import _ANGLE as ANGLE
from .projection import _TURN, MAX_QUERIES, project
from .quantities import to_numpy
from .weighting import Weighting, torque_box

__all__ = [
    "TOLERANCE",
    "Capability",
    "FeasibleAccelerations",
    "TorqueSet",
    "capability",
    "exact_polytope",
    "feasible_accelerations",
    "lp_pieces",
    "torque_set",
    "torque_set_of",
]

#: The projection's tolerance, relative to the polytope's size (at least 1, and at least a bound on
#: its extent: the zonotope's, ``max_i Σ_j |Jp_ij| τ_max,j``, or the centre's size).
TOLERANCE = 1e-9
#: The 3-D loop's first queries: six directions off the axes (as the Python loop's).
FIRST = np.ascontiguousarray(np.vstack([_TURN, -_TURN]))


@dataclass(frozen=True)
class TorqueSet:
    """Eq F2's data at a state: the box, ``G τ ≤ h``, and the map ``p̈ = Jp τ + p̈vg``.

    ``Jf`` and ``fvg`` give the contact forces (eq 3); the reactions are their negatives.
    """

    lower: np.ndarray
    upper: np.ndarray
    G: np.ndarray
    h: np.ndarray
    Jp: np.ndarray
    center: np.ndarray
    Jf: np.ndarray
    fvg: np.ndarray

    def support(
        self, w: np.ndarray, lp: DenseLP | None = None
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(p̈, τ)`` maximising ``wᵀ p̈`` over eq F2, or ``None`` when the set is empty.

        ``lp``: this set's :class:`~optimizer.dynamics.lp.DenseLP`, for a caller that asks many.
        """
        lp = DenseLP(self.lower, self.upper, self.G, self.h) if lp is None else lp
        solution = lp.maximize(self.Jp.T @ w)
        if solution.status == "infeasible":
            return None
        if not solution.optimal:
            raise NumericalError(f"the support LP failed ({solution.status})")
        return self.Jp @ solution.x + self.center, solution.x

    def _compiled(self, u: np.ndarray) -> np.ndarray | None:
        """Eq F3's LP by the compiled simplex: ``(τ, α)``, or None when it could not certify it.

        Certified means: every bound and row holds to 1e-9 of the data's size, and a dual point
        bounds the optimum within 1e-10 of the set's extent (``src/lp/simplex.hpp``).
        """
        x, flag = _lp.capability(self.Jp, self.center, u, self.lower, self.upper, self.G, self.h)
        return x if flag == 1 else None

    def capability_lp(self, u: np.ndarray) -> tuple[np.ndarray, ...]:
        """Eq F3 along ``u`` as ``max cᵀx`` over ``x = (τ, α)``, in :func:`solve_lp`'s form.

        Args:
            u: the unit direction.

        Returns:
            ``(c, lower, upper, A, b, E, e)``: the torque box (α free), ``G τ ≤ h`` and
            ``Jp τ − α u = −p̈vg``.
        """
        k = self.lower.size
        c = np.zeros(k + 1)
        c[-1] = 1.0
        lower, upper = np.append(self.lower, -np.inf), np.append(self.upper, np.inf)
        A = np.hstack([self.G, np.zeros((self.G.shape[0], 1))])
        E = np.hstack([self.Jp, -u[:, None]])
        return c, lower, upper, A, self.h, E, -self.center

    def capability(self, u: np.ndarray) -> Capability:
        """Eq F3 along the unit direction ``u`` (see :func:`capability`)."""
        k, m = self.lower.size, self.Jp.shape[0]
        x = self._compiled(u)
        if x is not None:
            solution = LPSolution("optimal", x, float(x[-1]))
        else:  # the checked Python path (DAQP's package, then HiGHS)
            solution = solve_lp(*self.capability_lp(u))
        if solution.status == "infeasible":
            empty = self.support(np.eye(m)[0]) is None
            return Capability(u, "empty" if empty else "unreachable")
        if not solution.optimal:
            raise NumericalError(f"the capability LP failed ({solution.status})")
        tau, alpha = solution.x[:k], float(solution.x[k])
        return Capability(
            direction=u,
            status="optimal",
            value=alpha,
            torques=tau,
            reactions=self.reactions(tau),
            acceleration=self.Jp @ tau + self.center,
        )

    def reactions(self, tau: np.ndarray) -> np.ndarray:
        """The ground's reactions ``−(Jf τ + fvg)`` (eq 3), one row per held contact coordinate."""
        return reactions(self.Jf, self.fvg, np.asarray(tau, dtype=float))


def lp_pieces(robot, q, mapping, rotations: dict | None = None) -> list:
    """Eq F2's data ``[Jp, p̈vg, G, h, Jf, fvg]`` at ``q``, assembled once for every solver.

    Numbers at a numeric state, expressions at a symbolic one (the compiled screening's and the
    resolver's); ``rotations``: the soles' rotations from elsewhere (the independent check's
    numeric pinocchio, :func:`~optimizer.objectives.capability.check_capability`).

    Args:
        robot: the robot (its contacts).
        q: the configuration (numbers or a symbol).
        mapping: eqs 3–13 at ``q`` (:class:`~optimizer.dynamics.mapping.Mapping`).
        rotations: the soles' rotations by frame, or ``None`` to compute them.

    Returns:
        The pieces.
    """
    C, d = contact_cones(robot, q, rotations)
    G, h = reaction_constraints(C, d, mapping.Jf, mapping.fvg)
    return [mapping.Jp, mapping.pdd_vg, G, h, mapping.Jf, mapping.fvg]


def torque_set_of(pieces: Sequence, tau: np.ndarray) -> TorqueSet:
    """The :class:`TorqueSet` of :func:`lp_pieces`' numbers and the torque box ``±tau``.

    Args:
        pieces: ``[Jp, p̈vg, G, h, Jf, fvg]`` as numbers (``G`` and ``Jf`` may be flat).
        tau: the torque limits.

    Returns:
        The set.
    """
    Jp, center, G, h, Jf, fvg = (to_numpy(x) for x in pieces)
    k = tau.size
    return TorqueSet(
        lower=-tau,
        upper=tau,
        G=np.ascontiguousarray(G.reshape(-1, k)),
        h=np.ascontiguousarray(h.ravel(), dtype=float),
        Jp=np.ascontiguousarray(Jp.reshape(-1, k)),
        center=center.ravel(),
        Jf=Jf.reshape(-1, k),
        fvg=fvg.ravel(),
    )


@accepts(s=State, weighting=(Weighting, None))
def torque_set(s: State, weighting: Weighting | None = None) -> TorqueSet:
    """Eq F2's data at the state ``s``: the torque box of ``weighting`` (default the robot's)."""
    return torque_set_of(lp_pieces(s.robot, s.q, s.mapping), torque_box(s.robot, weighting))


@dataclass(frozen=True)
class FeasibleAccelerations(Polytope):
    """Eq F2 as vertices and half-spaces, with how exact it is and whether it is empty.

    ``status``: ``"exact"`` (every facet a supporting plane of the set to ``tolerance``, every
    vertex in it: the two are within ``tolerance`` of each other) or ``"empty"`` (no torque in
    the box holds the contacts in their cones; ``vertices`` and ``normals`` have no rows).
    ``queries``: the support LPs solved. ``vertices`` are the final hull's: every corner, and
    possibly a support point in the middle of an edge (harmless, and never one outside the set).
    """

    status: str = "exact"
    tolerance: float = 0.0
    queries: int = 0

    @property
    def empty(self) -> bool:
        """Whether the stance cannot be held within the limits (the set is empty)."""
        return self.status == "empty"


@accepts(s=State, weighting=(Weighting, None), tolerance=float)
def feasible_accelerations(
    s: State, weighting: Weighting | None = None, tolerance: float = TOLERANCE
) -> FeasibleAccelerations:
    """The exact polytope of eq F2 for a 2-D or 3-D point, by LP projection.

    ``tolerance`` is relative to the polytope's size; the result's is absolute. A flat set raises
    :class:`~optimizer.exceptions.DimensionError`.

    Args:
        s: the :class:`~optimizer.dynamics.ellipsoid.State` (a point with 2 or 3 task axes).
        weighting: the torque box's weighting, or ``None`` for the robot's torque limits.
        tolerance: the projection's tolerance, relative to the polytope's size.

    Returns:
        The :class:`FeasibleAccelerations` (``status`` ``"exact"``, or ``"empty"`` when the stance
        cannot be held).

    Raises:
        DimensionError: a point that is not 2-D or 3-D, or a flat set.
    """
    m = s.mapping.Jp.shape[0]
    if m not in (2, 3):
        raise DimensionError(
            f"point: polytopes are computed for 2-D and 3-D task spaces, not {m}-D "
            f"({''.join(s.point.axes)}): give two or three task axes"
        )
    if not 0 < tolerance <= 1e-3:
        raise DimensionError(f"tolerance: give a number in (0, 1e-3], got {tolerance!r}")
    data = torque_set(s, weighting)
    # the size the tolerance is relative to: a bound on the set's extent (the zonotope's)
    scale = max(1.0, np.abs(data.center).max(), (np.abs(data.Jp) @ data.upper).max())
    tol = tolerance * scale
    # The whole loop in one compiled call (Bretl-Lall in 2-D, qhull's incremental hull in 3-D),
    # when every LP in it is certified.
    arrays = (data.Jp, data.center, data.lower, data.upper, data.G, data.h)
    if m == 2:
        compiled = _lp.polygon(*arrays, tol, MAX_QUERIES, ANGLE)
    else:
        compiled = _lp.polyhedron(*arrays, FIRST, tol, MAX_QUERIES)
    corners, normals, offsets, queries, flag = compiled
    if flag == 1:
        return FeasibleAccelerations(corners, normals, offsets, "exact", tol, queries)
    # The loop in Python: one compiled simplex for every query, warm-started from the last
    # answer; a batch it cannot certify goes to the checked Python LPs (and so does an apparently
    # empty set, which HiGHS confirms).
    oracle = _lp.Support(*arrays, 0.01 * tol)
    lp = DenseLP(data.lower, data.upper, data.G, data.h)  # built once, used only if needed
    _, flag = oracle(np.eye(m)[:1])
    if flag != 1 and data.support(np.eye(m)[0], lp) is None:
        return FeasibleAccelerations(
            np.zeros((0, m)), np.zeros((0, m)), np.zeros(0), "empty", 0.0, 1
        )

    def support(W: np.ndarray) -> np.ndarray:
        points, flag = oracle(np.ascontiguousarray(W))
        if flag == 1:
            return points
        solutions = lp.maximize_many(W @ data.Jp)
        if not all(s.optimal for s in solutions):  # the set was not empty a moment ago
            raise NumericalError("a support LP of a non-empty set found it empty")
        return np.array([s.x for s in solutions]) @ data.Jp.T + data.center

    vertices, normals, offsets, queries = project(support, m, tol)
    return FeasibleAccelerations(vertices, normals, offsets, "exact", tol, queries + 1)


def exact_polytope(
    robot, point, q, weighting: Weighting | None, Jp: np.ndarray, center: np.ndarray, v=None
) -> Polytope:
    """The exact feasible accelerations of ``point`` at ``(q, v)``, for reports and pictures.

    Under friction cones eq F2's polytope (:func:`feasible_accelerations`, in the point's task
    space); otherwise the torque box's zonotope of the given ``Jp`` and ``center`` (any rows of
    the point's). :class:`DimensionError` when the set is empty or flat.
    """
    if has_friction(robot):
        P = feasible_accelerations(state(robot, point, q, v), weighting)
        if P.empty:
            raise DimensionError("the stance cannot be held within the limits (the set is empty)")
        return P
    return acceleration_polytope(Jp, torque_box(robot, weighting), center)


@dataclass(frozen=True)
class Capability:
    """Eq F3 at a state: ``value`` = c(q, u) with the torques and reactions that achieve it.

    ``status``: ``"optimal"``; ``"empty"`` (the stance cannot be held within the limits) or
    ``"unreachable"`` (no acceleration along ``u``, not even a negative one, is feasible: the
    line through the origin along ``u`` misses the set); then ``value`` and the rest are
    ``None``. ``reactions``: the ground's reaction on the robot at each held contact coordinate
    (eq 2's rows, world axes).
    """

    direction: np.ndarray
    status: str
    value: float | None = None
    torques: np.ndarray | None = None
    reactions: np.ndarray | None = None
    acceleration: np.ndarray | None = None


@accepts(s=State, weighting=(Weighting, None))
def capability(
    s: State, direction: Sequence[float], weighting: Weighting | None = None
) -> Capability:
    """Eq F3: ``max α`` s.t. ``α u = Jp τ + p̈vg``, the torque box and the cones (one LP).

    For many directions at one state, :meth:`TorqueSet.capability` on :func:`torque_set`'s data.

    Args:
        s: the :class:`~optimizer.dynamics.ellipsoid.State`.
        direction: ``u``, the direction of the point's acceleration (non-zero).
        weighting: the torque box's weighting, or ``None`` for the robot's torque limits.

    Returns:
        The :class:`Capability` (its value, the torques and reactions achieving it, its status).

    Raises:
        DimensionError: a bad direction.
    """
    u = unit_direction(direction, s.mapping.Jp.shape[0])
    return torque_set(s, weighting).capability(u)
