"""Weighting matrices of the torque bound ``τᵀ Wτ τ ≤ 1`` (eq 14), paper §3.

A weighting gives the manipulability matrix ``A`` (eq 31) and the torque weight ``Wτ`` used by the
minimum-torque solution (eqs 15–16).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, fields, is_dataclass

import casadi as ca
import numpy as np

from ..exceptions import DimensionError, SingularError, WeightingError
from ..io.schema import AccelerationBoundsDoc, TorqueBoundsDoc
from ..model.points import PointOfInterest
from ..model.robot import Robot
from ..validate import MAX_NORM, MAX_TORQUE, MIN_NORM, MIN_TORQUE, accepts, real_array, scalar
from .mapping import Mapping, torque_mapping
from .metrics import manipulability_matrix, reduced_manipulability_matrix
from .quantities import Matrix, Quantities, evaluate, to_numpy

#: Singular values below this fraction of the largest count as zero (rank of ``Jq``).
RANK_TOLERANCE = 1e-9


def _is_numeric(x: Matrix) -> bool:
    return isinstance(x, ca.DM)


def check_positive_definite(W: np.ndarray, size: int, what: str) -> np.ndarray:
    """``W`` as a float array, or :class:`WeightingError` if not a symmetric PD ``size×size``."""
    W = real_array(W, what, (size, size), magnitude=None)
    if not np.allclose(W, W.T, rtol=1e-10, atol=1e-12):
        raise WeightingError(f"{what}: give a symmetric matrix")
    eig = np.linalg.eigvalsh(W)
    if not eig[0] > 1e-12 * abs(eig[-1]):
        raise WeightingError(
            f"{what}: give a positive-definite matrix (smallest eigenvalue {eig[0]:g})"
        )
    return W


class Weighting(ABC):
    """A choice of ``Wτ`` (eq 14)."""

    @abstractmethod
    def torque_weight_inverse(self, robot: Robot, x: Quantities, m: Mapping) -> Matrix:
        """``Wτ⁻¹`` (k×k) at the state of ``x``."""

    def manipulability_matrix(
        self, robot: Robot, x: Quantities, m: Mapping, reduction: np.ndarray | None = None
    ) -> Matrix:
        """``A`` of eq 31; ``reduction`` is used only by rank-deficient acceleration bounds."""
        return manipulability_matrix(m.Jp, self.torque_weight_inverse(robot, x, m))


@dataclass(frozen=True)
class TorqueBounds(Weighting):
    """First choice (§3.1), bounded joint torques, eq 18: ``Wτ = (1/k) diag(1/τ²_i,max)``.

    Args:
        limits: the k torque limits; default the robot's.
        per_actuator: ``True`` for the paper's ``1/k`` factor, which makes the ellipsoid enclose
            the whole torque box (eq 19); ``False`` for the ``k = 1`` normalisation of the older
            literature (``Wτ = diag(1/τ²)``), whose ellipsoid misses most of the box.
    """

    limits: tuple[float, ...] | None = None
    per_actuator: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.per_actuator, bool):
            raise WeightingError(f"per_actuator: give true or false, got {self.per_actuator!r}")
        if self.limits is not None:
            tau = real_array(self.limits, "limits", (-1,), magnitude=None, error=WeightingError)
            if np.any(tau < MIN_TORQUE) or np.any(tau > MAX_TORQUE):
                raise WeightingError(
                    f"limits: give torque limits in [{MIN_TORQUE:g}, {MAX_TORQUE:g}], got {tau}"
                )
            object.__setattr__(self, "limits", tuple(tau.tolist()))

    def limits_of(self, robot: Robot) -> np.ndarray:
        """The torque limits ``τ_max`` (N·m), this weighting's or else the robot's."""
        if self.limits is None:
            return robot.torque_limits
        tau = np.asarray(self.limits, dtype=float)
        if tau.shape != (robot.k,):
            raise DimensionError(
                f"limits: give {robot.k} torque limits (one per actuated coordinate), got "
                f"{tau.size}"
            )
        return tau

    def torque_weight(self, robot: Robot) -> np.ndarray:
        """Eq 18."""
        k = robot.k if self.per_actuator else 1
        return np.diag(1.0 / self.limits_of(robot) ** 2) / k

    def torque_weight_inverse(self, robot: Robot, x: Quantities, m: Mapping) -> Matrix:
        """``Wτ⁻¹ = k diag(τ_max²)`` of eq 18 (``k = 1`` when not per actuator)."""
        k = robot.k if self.per_actuator else 1
        return ca.DM(np.diag(k * self.limits_of(robot) ** 2))


@dataclass(frozen=True)
class TorqueWeighting(Weighting):
    """Any constant symmetric positive-definite ``Wτ`` (k×k) the user gives, e.g. identity."""

    matrix: np.ndarray

    def torque_weight_inverse(self, robot: Robot, x: Quantities, m: Mapping) -> Matrix:
        """``Wτ⁻¹`` of a given positive-definite ``Wτ``."""
        W = check_positive_definite(self.matrix, robot.k, "Wτ")
        return ca.DM(np.linalg.inv(W))


@accepts(robot=Robot)
def identity_weighting(robot: Robot) -> TorqueWeighting:
    """``Wτ = I``: the plain torque norm ``‖τ‖`` of Table 1.

    Args:
        robot: the robot.

    Returns:
        The :class:`TorqueWeighting`.
    """
    return TorqueWeighting(np.eye(robot.k))


@dataclass(frozen=True)
class AccelerationBounds(Weighting):
    """Second choice (§3.2), bounded joint accelerations (eqs 20 and 22).

    Second choice (§3.2), bounded joint accelerations ``(q̈−q̈vg)ᵀ Wq (q̈−q̈vg) ≤ 1`` (eq 20), i.e.
    ``Wτ = Jqᵀ Wq Jq`` (eq 22); with contacts that make ``Jq`` rank deficient, the reduced form of
    eqs 23–27.

    Args:
        Wq: a constant symmetric positive-definite n×n matrix; default ``None`` means the inertia
            matrix ``M(q)`` (Gauss' principle, eq 30).
        norm: ``c`` in ``Wq/c²``: the norm of the inequality in eq 30 (1, 2, 3 in Fig 2).
    """

    Wq: np.ndarray | None = None
    norm: float = 1.0

    def __post_init__(self) -> None:
        norm = scalar(self.norm, "norm", low=MIN_NORM, high=MAX_NORM, error=WeightingError)
        object.__setattr__(self, "norm", norm)

    def joint_weight(self, robot: Robot, x: Quantities) -> Matrix:
        """``Wq / c²`` (``M / c²`` by default)."""
        if self.Wq is None:
            return x.M / self.norm**2
        return ca.DM(check_positive_definite(self.Wq, robot.nv, "Wq")) / self.norm**2

    def torque_weight(self, robot: Robot, x: Quantities, m: Mapping) -> Matrix:
        """Eq 22: ``Wτ = Jqᵀ Wq Jq`` (positive definite only when ``Jq`` has full column rank)."""
        return ca.mtimes(ca.mtimes(m.Jq.T, self.joint_weight(robot, x)), m.Jq)

    def torque_weight_inverse(self, robot: Robot, x: Quantities, m: Mapping) -> Matrix:
        """``Wτ⁻¹`` of eq 22; a typed error when ``Jq`` is rank deficient (use eq 27 instead)."""
        if _is_numeric(m.Jq) and rank(to_numpy(m.Jq)) < robot.k:
            raise WeightingError(
                "Jq is rank deficient (contacts cancel some torques): Wτ = Jqᵀ Wq Jq is singular, "
                "so the minimum-torque solution of eq 16 is not defined for this weighting"
            )
        return ca.inv(self.torque_weight(robot, x, m))

    def reduction(self, Jq: np.ndarray) -> np.ndarray | None:
        """The k×r matrix ``V1`` of the SVD ``Jq = U1 Σ1 V1ᵀ`` (Appendix II).

        Or ``None`` when ``Jq`` has full column rank. ``Jqc = Jq V1`` is then a full-rank factor (eq
        24) near the configuration where ``Jq`` was evaluated: it is smooth in q, so the optimiser
        can use it.
        """
        _, Jqr = full_rank_factorization(Jq)
        return None if Jqr.shape[0] == Jq.shape[1] else Jqr.T

    def reduction_at(self, robot: Robot, point: PointOfInterest, q: np.ndarray):
        """:meth:`reduction` of ``Jq`` evaluated at the configuration ``q`` (zero velocity)."""
        x = evaluate(robot, point, ca.DM(q), ca.DM.zeros(robot.nv))
        return self.reduction(to_numpy(torque_mapping(x).Jq))

    def manipulability_matrix(
        self, robot: Robot, x: Quantities, m: Mapping, reduction: np.ndarray | None = None
    ) -> Matrix:
        """Eq 27 with a full-rank factor ``Jqc`` of ``Jq``.

        Eq 27 with ``Jqc`` from the SVD of ``Jq`` (numeric) or ``Jqc = Jq V`` (symbolic, with ``V``
        the given ``reduction``; ``None`` means ``Jq`` has full column rank, ``Jqc = Jq``).
        """
        if _is_numeric(m.Jq):
            Jqc = ca.DM(full_rank_factorization(to_numpy(m.Jq))[0])
        else:
            Jqc = m.Jq if reduction is None else ca.mtimes(m.Jq, ca.DM(reduction))
        return reduced_manipulability_matrix(x.J, Jqc, self.joint_weight(robot, x))


def torque_box(robot: Robot, weighting: Weighting | None) -> np.ndarray:
    """The torque limits that bound the exact polytope for ``weighting``.

    A :class:`TorqueBounds`' own limits (a problem may replace a URDF's placeholder efforts with
    real ones), else the robot's.
    """
    if isinstance(weighting, TorqueBounds):
        return weighting.limits_of(robot)
    return robot.torque_limits


def weighting_of(doc: TorqueBoundsDoc | AccelerationBoundsDoc) -> Weighting:
    """The :class:`Weighting` a document's ``weighting`` table describes.

    Args:
        doc: the table, as read by the schema.

    Returns:
        The weighting.
    """
    if isinstance(doc, TorqueBoundsDoc):
        return TorqueBounds(doc.limits, doc.per_actuator)
    return AccelerationBounds(norm=doc.norm)


def weighting_key(weighting: Weighting) -> tuple:
    """What identifies ``weighting`` for a compiled function.

    Its type and field values, or, for a weighting of the user's own that is not a dataclass, the
    object itself (by identity).
    """
    if not is_dataclass(weighting):
        return ("object", weighting)
    values = []
    for item in fields(weighting):
        value = getattr(weighting, item.name)
        values.append(None if value is None else np.asarray(value, dtype=float).tobytes())
    return (type(weighting).__name__, *values)


def full_rank_factorization(Jq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Appendix II, eq 24.

    ``Jq = Jqc Jqr`` with ``Jqc = U1 Σ1`` (n×r, full column rank) and ``Jqr = V1ᵀ`` (r×k, full row
    rank) from the SVD, ``r`` the numerical rank of ``Jq``.
    """
    Jq = np.asarray(Jq, dtype=float)
    if not np.all(np.isfinite(Jq)):
        raise SingularError(
            "Jq: the joint-acceleration map is not finite at this configuration (the held "
            "contacts are rank deficient here?): choose another configuration or reference"
        )
    try:
        U, sigma, Vt = np.linalg.svd(Jq, full_matrices=False)
    except np.linalg.LinAlgError as error:
        raise SingularError(
            f"Jq: its SVD did not converge ({error}) at this configuration"
        ) from None
    r = int(np.sum(sigma > RANK_TOLERANCE * sigma[0])) if sigma.size else 0
    return U[:, :r] * sigma[:r], Vt[:r]


def rank(matrix: np.ndarray) -> int:
    """Numerical rank with :data:`RANK_TOLERANCE`."""
    return full_rank_factorization(matrix)[1].shape[0]
