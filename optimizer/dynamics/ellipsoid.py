"""The dynamic manipulability ellipsoid at one configuration, as numbers (paper §2–§4)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..exceptions import DimensionError, SingularError
from ..model.points import PointOfInterest
from ..model.robot import Robot
from ..validate import accepts, check_finite, unit_vector
from . import metrics
from .mapping import Mapping, torque_mapping
from .quantities import Quantities, evaluate, to_numpy
from .weighting import TorqueBounds, Weighting

#: An ellipsoid whose smallest eigenvalue is below this fraction of its largest is ill-conditioned:
#: the one-call report and the NLP leave it to the numeric path (eigen-decompositions), and an
#: objective flat to this degree at every configuration tried is singular everywhere.
SINGULAR_TOLERANCE = 1e-10
#: A direction lies in a flat ellipsoid's span when its unit vector has a component below this
#: off the span; off the span the length is 0 (no acceleration along it is possible).
SPAN_TOLERANCE = 1e-8
#: Rounding of float64 arithmetic (unit roundoff, times a small factor for the products that
#: form A).
_ROUNDING = 8 * np.finfo(float).eps


def unit_direction(u: Sequence[float], m: int, field: str = "direction") -> np.ndarray:
    """``u/|u|`` for a task direction of size ``m``, or :class:`DimensionError`."""
    return unit_vector(u, field, m)


def eigen(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(λ, V, flat)``.

    The eigenvalues of ``A`` (ascending), their unit eigenvectors as columns, and which eigenvalues
    are zero to the rounding of ``A``: ``λ_i ≤ c ε |v_i|ᵀ|A||v_i|``, below the rounding error of
    ``v_iᵀ A v_i`` itself (a non-positive one always is). A tiny eigenvalue that ``A``'s entries
    determine is not flat: d stays continuous up to an exact singularity.
    """
    eig, vectors = np.linalg.eigh(A)
    magnitude = np.einsum("ji,jk,ki->i", np.abs(vectors), np.abs(A), np.abs(vectors))
    flat = (eig <= _ROUNDING * magnitude) | (eig <= 0)
    return eig, vectors, flat


def span(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(λ, V)``: the eigenvalues of ``A`` that are not zero to its rounding.

    With their unit eigenvectors as columns: the subspace a flat ellipsoid spans (see
    :func:`eigen`).
    """
    eig, vectors, flat = eigen(A)
    return eig[~flat], vectors[:, ~flat]


def in_span(A: np.ndarray, u: np.ndarray) -> bool:
    """Whether the unit direction ``u`` lies in the span of ``A`` (see :data:`SPAN_TOLERANCE`)."""
    _, V = span(A)
    return bool(np.linalg.norm(u - V @ (V.T @ u)) <= SPAN_TOLERANCE)


def ill_conditioned(A: np.ndarray) -> bool:
    """Whether ``A``'s smallest eigenvalue is below :data:`SINGULAR_TOLERANCE` of its largest."""
    eig = np.linalg.eigvalsh(A)
    return bool(eig[-1] <= 0 or eig[0] <= SINGULAR_TOLERANCE * eig[-1])


@dataclass(frozen=True)
class Ellipsoid:
    """``(p̈ − c)ᵀ A⁻¹ (p̈ − c) ≤ 1`` (eq 31) with centre ``c = p̈vg`` (eq 13)."""

    center: np.ndarray
    A: np.ndarray

    @property
    def dimension(self) -> int:
        """The dimension of the task space, m."""
        return self.A.shape[0]

    @property
    def radii(self) -> np.ndarray:
        """Semi-axis lengths, largest first (square roots of A's eigenvalues)."""
        return np.sqrt(np.clip(np.linalg.eigvalsh(self.A)[::-1], 0.0, None))

    @property
    def axes(self) -> np.ndarray:
        """Unit principal axes as columns, in the order of :attr:`radii`."""
        return np.linalg.eigh(self.A)[1][:, ::-1]

    @property
    def singular(self) -> bool:
        """True when A is rank deficient to its rounding (:func:`eigen`).

        The ellipsoid is flat and has no length off its span.
        """
        return bool(eigen(self.A)[2].any())

    @property
    def volume(self) -> float:
        """``√det A`` (§4); 0 for a singular ellipsoid."""
        eig, _, flat = eigen(self.A)
        return 0.0 if flat.any() else float(np.sqrt(np.prod(eig)))

    def length(self, u: Sequence[float]) -> float:
        """``d`` along ``u`` (eq 33), from the eigen-decomposition ``A = V Λ Vᵀ``.

        ``d = (Σ_i (v_iᵀ u)² / λ_i)^(−1/2)``, continuous up to an exact singularity. A flat
        ellipsoid (an eigenvalue zero to A's rounding) has, along a direction in its span, its
        extent ``(uᵀ A⁺ u)^(−1/2)`` (the sum over the span), and 0 along any other direction (see
        :data:`SPAN_TOLERANCE`).
        """
        u = unit_direction(u, self.dimension)
        eig, V, flat = eigen(self.A)
        c = V.T @ u
        if flat.all() or np.linalg.norm(c[flat]) > SPAN_TOLERANCE:
            return 0.0
        return float(1.0 / np.sqrt(np.sum(c[~flat] ** 2 / eig[~flat])))

    def projection(self, u: Sequence[float]) -> float:
        """``s`` along ``u`` (eq 35)."""
        u = unit_direction(u, self.dimension)
        return float(metrics.projection(ca.DM(self.A), ca.DM(u)))

    def contains(self, points: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        """Which rows of ``points`` satisfy eq 31 (to ``tolerance``)."""
        delta = np.atleast_2d(points) - self.center
        values = np.einsum("ij,ij->i", delta, np.linalg.lstsq(self.A, delta.T, rcond=None)[0].T)
        return values <= 1.0 + tolerance

    def boundary(self, samples: int = 200) -> np.ndarray:
        """Points on the surface of a 2-D ellipse (``samples × 2``)."""
        if self.dimension != 2:
            raise DimensionError("boundary() draws 2-D ellipses; project a 3-D one first")
        t = np.linspace(0.0, 2 * np.pi, samples)
        circle = np.stack([np.cos(t), np.sin(t)])
        return (self.axes @ np.diag(self.radii) @ circle).T + self.center

    def project(self, rows: Sequence[int]) -> Ellipsoid:
        """The shadow of the ellipsoid on some task coordinates (for 2-D plots of 3-D ones)."""
        rows = list(rows)
        return Ellipsoid(self.center[rows], self.A[np.ix_(rows, rows)])


@dataclass(frozen=True)
class State:
    """Robot, point of interest and numeric quantities and mapping at one ``(q, v)``."""

    robot: Robot
    point: PointOfInterest
    q: np.ndarray
    v: np.ndarray
    quantities: Quantities
    mapping: Mapping


@accepts(robot=Robot, point=PointOfInterest)
def state(robot: Robot, point: PointOfInterest, q, v=None) -> State:
    """Evaluate eqs 1–13 numerically at ``(q, v)`` (``v`` defaults to zero).

    Raises :class:`~optimizer.exceptions.ModelError` naming the contact when the contacts are
    rank deficient at ``q`` or one of them holds the point of interest, and
    :class:`~optimizer.exceptions.NumericalError` when a quantity overflows.

    Args:
        robot: the robot.
        point: the point of interest.
        q: the configuration.
        v: the velocity, or ``None`` for zero.

    Returns:
        The :class:`State`.

    Raises:
        ModelError: the contacts are rank deficient at ``q``, or one holds the point.
        NumericalError: a quantity overflows.
    """
    if not isinstance(robot, Robot) or not isinstance(point, PointOfInterest):
        raise DimensionError("give a Robot and a point of interest from robot.point(frame, axes)")
    q, v = robot.check_configuration(q, v)
    robot.point(point.frame, point.axes)  # checks the frame exists in this robot
    robot.check_contacts(q, point)
    x = evaluate(robot, point, ca.DM(q), ca.DM(v))
    m = torque_mapping(x)
    check_finite({"M": x.M, "h": x.h, "Jp": m.Jp, "p̈vg": m.pdd_vg}, "the state")
    return State(robot, point, q, v, x, m)


@accepts(s=State, weighting=(Weighting, None))
def ellipsoid(s: State, weighting: Weighting | None = None) -> Ellipsoid:
    """The dynamic manipulability ellipsoid (eq 17 or 27) at a :class:`State`.

    Args:
        s: the :class:`State`.
        weighting: the weighting, or ``None`` for :class:`TorqueBounds`.

    Returns:
        The :class:`Ellipsoid`.

    Raises:
        WeightingError: the weighting does not fit the robot.
    """
    weighting = TorqueBounds() if weighting is None else weighting
    if not isinstance(weighting, Weighting):
        raise DimensionError(
            f"weighting: give TorqueBounds(), AccelerationBounds() or TorqueWeighting(W), got "
            f"{weighting!r}"
        )
    A = to_numpy(weighting.manipulability_matrix(s.robot, s.quantities, s.mapping))
    check_finite({"A": A}, "the ellipsoid")
    return Ellipsoid(center=to_numpy(s.mapping.pdd_vg).ravel(), A=0.5 * (A + A.T))


@accepts(robot=Robot, point=PointOfInterest, weighting=(Weighting, None))
def dynamic_manipulability(
    robot: Robot, point: PointOfInterest, q, v=None, weighting: Weighting | None = None
) -> Ellipsoid:
    """The dynamic manipulability ellipsoid of ``point`` at ``(q, v)`` for ``weighting``.

    Default :class:`TorqueBounds`, eq 18.

    Args:
        robot: the robot.
        point: the point of interest.
        q: the configuration.
        v: the velocity, or ``None`` for zero.
        weighting: the weighting, or ``None`` for :class:`TorqueBounds`.

    Returns:
        The :class:`Ellipsoid`.

    Raises:
        ModelError: the contacts are rank deficient at ``q``, or one holds the point.
        WeightingError: the weighting does not fit the robot.
    """
    return ellipsoid(state(robot, point, q, v), weighting)


@dataclass(frozen=True)
class MinimumTorques:
    """Eq 15 with ``τ0 = 0``, ``p̈vg = 0``: torques for a unit acceleration along ``u``."""

    torques: np.ndarray
    joint_accelerations: np.ndarray  # Jq τ
    norm: float  # ‖τ‖_Wτ = (τᵀ Wτ τ)^(1/2)


@accepts(s=State, weighting=Weighting)
def minimum_torques(s: State, u: Sequence[float], weighting: Weighting) -> MinimumTorques:
    """The ``Wτ``-minimal torques that accelerate the point by one unit along ``u`` (eqs 15–16).

    The ``Wτ``-minimal torques that accelerate the point by one unit along ``u`` (eq 15–16) and
    their ``Wτ`` norm: ``Wτ = I`` gives ``‖τ‖`` of Table 1, ``AccelerationBounds()`` gives
    ``‖τ‖_M⁻¹`` of Table 2 (``Jqᵀ M Jq = M⁻¹`` for a fully actuated robot without contacts).

    Args:
        s: the :class:`State`.
        u: the direction (non-zero).
        weighting: ``Wτ``'s weighting.

    Returns:
        The :class:`MinimumTorques`.

    Raises:
        DimensionError: a bad direction.
        SingularError: the direction is off a flat ellipsoid.
    """
    u = unit_direction(u, s.mapping.Jp.shape[0])
    Wtau_inv = weighting.torque_weight_inverse(s.robot, s.quantities, s.mapping)
    Jp = s.mapping.Jp
    A = to_numpy(metrics.manipulability_matrix(Jp, Wtau_inv))
    if not ill_conditioned(0.5 * (A + A.T)):
        tau = to_numpy(metrics.minimum_torques(Jp, Wtau_inv, ca.DM(u))).ravel()
    elif in_span(A, u):  # eq 16 on the span: (Jp Wτ⁻¹ Jpᵀ)⁻¹ becomes the pseudo-inverse
        eig, V = span(A)
        tau = to_numpy(Wtau_inv) @ to_numpy(Jp).T @ (V @ ((V.T @ u) / eig))
    else:
        raise SingularError(
            f"direction: no torque accelerates {s.point.frame!r} along {np.round(u, 6).tolist()} "
            "at this configuration (the ellipsoid is flat and the direction is off its span): "
            "choose a direction in its span or another configuration"
        )
    norm = float(np.sqrt(tau @ np.linalg.solve(to_numpy(Wtau_inv), tau)))
    qdd = to_numpy(s.mapping.Jq) @ tau
    check_finite({"τ": tau, "q̈": qdd}, "the minimum torques")
    return MinimumTorques(torques=tau, joint_accelerations=qdd, norm=norm)


@accepts(robot=Robot, point=PointOfInterest, weighting=(Weighting, None))
def manipulability_function(
    robot: Robot,
    point: PointOfInterest,
    weighting: Weighting | None = None,
    reduction: np.ndarray | None = None,
) -> ca.Function:
    """``(q, v) -> (A, p̈vg, position)`` as one symbolic CasADi Function (the optimiser's path).

    For rank-deficient acceleration bounds, ``reduction`` is ``V`` of ``Jqc = Jq V`` (see
    :meth:`AccelerationBounds.reduction`).

    Args:
        robot: the robot.
        point: the point of interest.
        weighting: the weighting, or ``None`` for :class:`TorqueBounds`.
        reduction: ``V`` for rank-deficient acceleration bounds, or ``None``.

    Returns:
        The CasADi Function.
    """
    weighting = TorqueBounds() if weighting is None else weighting
    q = ca.SX.sym("q", robot.nq)
    v = ca.SX.sym("v", robot.nv)
    x = evaluate(robot, point, q, v)
    m = torque_mapping(x)
    A = weighting.manipulability_matrix(robot, x, m, reduction)
    return ca.Function(
        "manipulability",
        [q, v],
        [A, m.pdd_vg, x.position],
        ["q", "v"],
        ["A", "center", "position"],
    )
