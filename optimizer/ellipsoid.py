"""The dynamic manipulability ellipsoid at one configuration, as numbers (paper §2–§4)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import metrics
from .exceptions import DimensionError
from .mapping import Mapping, torque_mapping
from .quantities import Quantities, evaluate, to_numpy
from .robot import PointOfInterest, Robot
from .weighting import TorqueBounds, Weighting

#: Eigenvalues of A below this fraction of the largest make the ellipsoid singular (flat).
SINGULAR_TOLERANCE = 1e-10


def unit_direction(u: Sequence[float], m: int) -> np.ndarray:
    """``u/|u|`` for a task direction of size ``m``, or :class:`DimensionError`."""
    u = np.asarray(u, dtype=float).ravel()
    if u.shape != (m,):
        raise DimensionError(f"the direction must have {m} entries (the task axes), got {u.size}")
    norm = np.linalg.norm(u)
    if not np.isfinite(norm) or norm == 0:
        raise DimensionError(f"the direction must be a non-zero finite vector, got {u}")
    return u / norm


@dataclass(frozen=True)
class Ellipsoid:
    """``(p̈ − c)ᵀ A⁻¹ (p̈ − c) ≤ 1`` (eq 31) with centre ``c = p̈vg`` (eq 13)."""

    center: np.ndarray
    A: np.ndarray

    @property
    def dimension(self) -> int:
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
        """True when A is rank deficient: the ellipsoid is flat and has no length off its span."""
        eig = np.linalg.eigvalsh(self.A)
        return bool(eig[-1] <= 0 or eig[0] <= SINGULAR_TOLERANCE * eig[-1])

    @property
    def volume(self) -> float:
        """``√det A`` (§4); 0 for a singular ellipsoid."""
        return 0.0 if self.singular else float(np.sqrt(np.linalg.det(self.A)))

    def length(self, u: Sequence[float]) -> float:
        """``d`` along ``u`` (eq 33); 0 when the ellipsoid is singular (see :attr:`singular`)."""
        u = unit_direction(u, self.dimension)
        return 0.0 if self.singular else float(metrics.length(ca.DM(self.A), ca.DM(u)))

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


def state(robot: Robot, point: PointOfInterest, q, v=None) -> State:
    """Evaluate eqs 1–13 numerically at ``(q, v)`` (``v`` defaults to zero)."""
    q, v = robot.check_configuration(q, v)
    robot.point(point.frame, point.axes)  # checks the frame exists in this robot
    x = evaluate(robot, point, ca.DM(q), ca.DM(v))
    return State(robot, point, q, v, x, torque_mapping(x))


def ellipsoid(s: State, weighting: Weighting | None = None) -> Ellipsoid:
    """The dynamic manipulability ellipsoid (eq 17 or 27) at a :class:`State`."""
    weighting = TorqueBounds() if weighting is None else weighting
    A = to_numpy(weighting.manipulability_matrix(s.robot, s.quantities, s.mapping))
    return Ellipsoid(center=to_numpy(s.mapping.pdd_vg).ravel(), A=0.5 * (A + A.T))


def dynamic_manipulability(
    robot: Robot, point: PointOfInterest, q, v=None, weighting: Weighting | None = None
) -> Ellipsoid:
    """The dynamic manipulability ellipsoid of ``point`` at ``(q, v)`` for ``weighting``
    (default :class:`TorqueBounds`, eq 18)."""
    return ellipsoid(state(robot, point, q, v), weighting)


@dataclass(frozen=True)
class MinimumTorques:
    """Eq 15 with ``τ0 = 0``, ``p̈vg = 0``: torques for a unit acceleration along ``u``."""

    torques: np.ndarray
    joint_accelerations: np.ndarray  # Jq τ
    norm: float  # ‖τ‖_Wτ = (τᵀ Wτ τ)^(1/2)


def minimum_torques(s: State, u: Sequence[float], weighting: Weighting) -> MinimumTorques:
    """The ``Wτ``-minimal torques that accelerate the point by one unit along ``u`` (eq 15–16)
    and their ``Wτ`` norm: ``Wτ = I`` gives ``‖τ‖`` of Table 1, ``AccelerationBounds()`` gives
    ``‖τ‖_M⁻¹`` of Table 2 (``Jqᵀ M Jq = M⁻¹`` for a fully actuated robot without contacts)."""
    u = unit_direction(u, s.mapping.Jp.shape[0])
    Wtau_inv = weighting.torque_weight_inverse(s.robot, s.quantities, s.mapping)
    tau = metrics.minimum_torques(s.mapping.Jp, Wtau_inv, ca.DM(u))
    norm = float(np.sqrt(float(ca.dot(tau, ca.solve(Wtau_inv, tau)))))
    return MinimumTorques(
        torques=to_numpy(tau).ravel(),
        joint_accelerations=to_numpy(ca.mtimes(s.mapping.Jq, tau)).ravel(),
        norm=norm,
    )


def manipulability_function(
    robot: Robot,
    point: PointOfInterest,
    weighting: Weighting | None = None,
    reduction: np.ndarray | None = None,
) -> ca.Function:
    """``(q, v) -> (A, p̈vg, position)`` as one symbolic CasADi Function (the optimiser's path).

    For rank-deficient acceleration bounds, ``reduction`` is ``V`` of ``Jqc = Jq V`` (see
    :meth:`AccelerationBounds.reduction`)."""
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
