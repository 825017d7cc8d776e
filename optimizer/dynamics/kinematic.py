"""The velocity and force members of the manipulability family, and their indices.

The matrices are written once on CasADi types (numbers or symbols alike); the ellipsoids and the
indices in numbers build on them. With ``J`` the point's task Jacobian (``m × n``), ``W`` a
joint-velocity metric and ``Jc`` the held contacts' Jacobian:

- the **velocity ellipsoid** (Yoshikawa, "Manipulability of robotic mechanisms", IJRR 1985):
  ``{J q̇ : q̇ᵀ W q̇ ≤ 1, Jc q̇ = 0} = {v : vᵀ V⁻¹ v ≤ 1}`` with ``V = J P Jᵀ``, where
  ``P = W⁻¹ − W⁻¹ Jcᵀ (Jc W⁻¹ Jcᵀ)⁻¹ Jc W⁻¹`` (:func:`restricted_inverse`) is ``W⁻¹`` on the
  motions the contacts allow (``P = W⁻¹`` without contacts). Joint-velocity limits
  ``|q̇_i| ≤ q̇_i,max`` give ``W⁻¹ = diag(q̇_max)²``;
- the **force ellipsoid** (Yoshikawa 1985; Chiu, "Task compatibility of manipulator postures",
  IJRR 1988): ``{f : ‖T⁻¹ Jᵀ f‖ ≤ 1} = {f : fᵀ F⁻¹ f ≤ 1}`` with ``F = (J T⁻² Jᵀ)⁻¹`` and
  ``T = diag(τ_max)``;
- **Asada's generalized inertia ellipsoid** ("A geometrical representation of manipulator
  dynamics and its application to arm design", 1983): the task-space inertia
  ``Λ = (J P_M Jᵀ)⁻¹``, ``P_M`` the restricted inverse of ``W = M``; its index is
  ``λ_min(Λ) / λ_max(Λ)``, 1 where the point's inertia is isotropic;
- the **indices** of ``V`` with ``W = I`` (the singular values ``σ_i`` of ``J`` on the allowed
  motions): Yoshikawa's ``w = √det V = Π σ_i``, the minimum singular value ``σ_min`` and the
  inverse condition number ``σ_min / σ_max`` (as roboticstoolbox-python's ``manipulability``).

The extreme singular values have no smooth closed form on symbols: :func:`gram_factor` gives the
factor the numbers' SVD reads (the independent recomputation of every optimum), and the
objectives bound them by smooth rows (:mod:`optimizer.objectives.spectral`).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..exceptions import DimensionError, LimitError, WeightingError
from ..validate import MAX_TORQUE, MIN_TORQUE, real_array, vector
from .ellipsoid import Ellipsoid
from .quantities import Matrix
from .weighting import check_positive_definite

__all__ = [
    "check_limits",
    "force_ellipsoid",
    "force_matrix",
    "gram_eigenvalues",
    "gram_factor",
    "inverse_condition",
    "minimum_singular_value",
    "model_velocity_limits",
    "restricted_inverse",
    "singular_values",
    "takes_force_family",
    "velocity_ellipsoid",
    "velocity_matrix",
    "yoshikawa_index",
]

#: Largest joint-velocity limit accepted (rad/s or m/s).
MAX_VELOCITY = 1e6
#: A singular value below this fraction of the largest counts as zero in the indices.
SINGULAR_TOLERANCE = 1e-13


def _numbers(x) -> bool:
    return isinstance(x, np.ndarray)


def _solve(A: Matrix, B: Matrix) -> Matrix:
    return np.linalg.solve(A, B) if _numbers(A) else ca.solve(A, B)


def takes_force_family(robot) -> bool:
    """Whether the force ellipsoid and polytope fit ``robot``: every joint actuated, no contact.

    Args:
        robot: the robot.

    Returns:
        True where ``τ = Jᵀ f`` spans the torques (the force family's premise).
    """
    return robot.k == robot.nv and not robot.contacts


def model_velocity_limits(robot) -> tuple[np.ndarray, str]:
    """The model's joint-velocity limits where they are finite and at most :data:`MAX_VELOCITY`.

    Else unit limits.

    Args:
        robot: the robot.

    Returns:
        The limits, and which they are in words.
    """
    limits = np.asarray(robot.model.velocityLimit, dtype=float)
    if limits.size == robot.nv and np.all((limits > 0) & (limits <= MAX_VELOCITY)):
        return limits, "the model's joint-velocity limits"
    return np.ones(robot.nv), "|q̇_i| ≤ 1"


def restricted_inverse(Winv: Matrix, Jc: Matrix | None = None) -> Matrix:
    """``P = W⁻¹ − W⁻¹ Jcᵀ (Jc W⁻¹ Jcᵀ)⁻¹ Jc W⁻¹``: ``W⁻¹`` on the motions with ``Jc q̇ = 0``.

    On CasADi types or numpy arrays alike (the same formula).

    Args:
        Winv: the inverse metric ``W⁻¹`` (``n × n``, symmetric positive definite).
        Jc: the held contacts' Jacobian (``l × n``, full row rank), or ``None``.

    Returns:
        ``P`` (``W⁻¹`` itself without contacts).
    """
    if Jc is None or Jc.shape[0] == 0:
        return Winv
    WJcT = Winv @ Jc.T
    return Winv - WJcT @ _solve(Jc @ WJcT, WJcT.T)


def velocity_matrix(J: Matrix, Winv: Matrix | None = None, Jc: Matrix | None = None) -> Matrix:
    """``V = J P Jᵀ``, the velocity ellipsoid's matrix ``{v : vᵀ V⁻¹ v ≤ 1}`` (Yoshikawa 1985).

    With ``W = M`` it is the inverse of Asada's task-space inertia ``Λ``. On CasADi types or
    numpy arrays alike.

    Args:
        J: the task Jacobian (``m × n``).
        Winv: the inverse joint-velocity metric (``n × n``); ``None`` for the identity.
        Jc: the held contacts' Jacobian, or ``None``.

    Returns:
        ``V`` (``m × m``).
    """
    if Winv is None:
        Winv = np.eye(J.shape[1]) if _numbers(J) else ca.DM.eye(J.shape[1])
    return J @ restricted_inverse(Winv, Jc) @ J.T


def force_matrix(J: Matrix, torque_limits: Matrix) -> Matrix:
    """``F = (J T⁻² Jᵀ)⁻¹`` with ``T = diag(τ_max)``: the force ellipsoid ``{f : fᵀ F⁻¹ f ≤ 1}``.

    The forces at the point that torques with ``‖T⁻¹ τ‖ ≤ 1`` balance, ``τ = Jᵀ f`` (Yoshikawa
    1985). On CasADi types or numpy arrays alike.

    Args:
        J: the task Jacobian (``m × n``, full row rank).
        torque_limits: ``τ_max`` (``n``).

    Returns:
        ``F`` (``m × m``).
    """
    if _numbers(J):
        JT = J / np.ravel(torque_limits)
        return np.linalg.inv(JT @ JT.T)
    JT = J / ca.repmat(ca.vec(torque_limits).T, J.shape[0], 1)
    return ca.inv(JT @ JT.T)


def yoshikawa_index(V: Matrix) -> Matrix:
    """``w = √det V`` (Yoshikawa 1985): the velocity ellipsoid's volume up to the unit ball's.

    Args:
        V: :func:`velocity_matrix` (numbers or symbols).

    Returns:
        ``w`` (0 where rounding makes ``det V`` negative at a singularity: never NaN).
    """
    return ca.sqrt(ca.fmax(ca.det(V), 0))


def gram_factor(J: np.ndarray, Jc: np.ndarray | None = None, M: np.ndarray | None = None):
    """``F`` with ``F Fᵀ = J P Jᵀ`` in numbers (``W = M``, or the identity), from an SVD basis.

    ``N`` is an orthonormal basis of the null space of ``Jc`` and ``Nᵀ M N = C Cᵀ``; then
    ``F = J N C⁻ᵀ``. Independent of :func:`restricted_inverse`'s formula: the indices' oracle.

    Args:
        J: the task Jacobian (``m × n``).
        Jc: the held contacts' Jacobian, or ``None``.
        M: the joint-space inertia, or ``None`` for the identity metric.

    Returns:
        ``F`` (``m × r``, ``r`` the allowed motions' dimension).

    Raises:
        DimensionError: the contacts lose rank (their null space is not defined).
        WeightingError: ``M`` is not positive definite on the allowed motions.
    """
    n = J.shape[1]
    N = np.eye(n)
    if Jc is not None and Jc.shape[0]:
        _, s, Vt = np.linalg.svd(Jc)
        rank = int(np.sum(s > 1e-10 * max(1.0, s.max(initial=0.0))))
        if rank < Jc.shape[0]:
            raise DimensionError("Jc: the held contacts lose rank here; their motions' null "
                                 "space is not defined")  # fmt: skip
        N = Vt[rank:].T
    if M is None:
        return J @ N
    try:
        C = np.linalg.cholesky(N.T @ M @ N)
    except np.linalg.LinAlgError:
        raise WeightingError("M: the inertia on the allowed motions is not positive definite "
                             "(give every moving body a mass and inertia)") from None
    return np.linalg.solve(C, (J @ N).T).T


def singular_values(F: np.ndarray) -> np.ndarray:
    """``F``'s ``m`` singular values (``m`` its rows; zeros where it has fewer columns), by SVD.

    Args:
        F: a matrix (:func:`gram_factor`).

    Returns:
        The singular values, largest first.
    """
    s = np.linalg.svd(F, compute_uv=False) if F.size else np.zeros(0)
    return np.concatenate([s, np.zeros(max(0, F.shape[0] - s.size))])


def gram_eigenvalues(J: np.ndarray, Jc: np.ndarray | None = None, M: np.ndarray | None = None):
    """The eigenvalues of ``J P Jᵀ`` in numbers, ascending, as the squares of SVD singular values.

    Of :func:`gram_factor`'s factor (``W = M``, or the identity), zeros where it has fewer
    columns than rows: the numbers every index of the family is recomputed from
    (:func:`~optimizer.dynamics.eigen.eigen_index`).

    Args:
        J: the task Jacobian (``m × n``).
        Jc: the held contacts' Jacobian, or ``None``.
        M: the joint-space inertia, or ``None`` for the identity metric.

    Returns:
        The ``m`` eigenvalues, ascending.

    Raises:
        DimensionError: the contacts lose rank.
        WeightingError: ``M`` is not positive definite on the allowed motions.
    """
    return np.sort(singular_values(gram_factor(J, Jc, M)) ** 2)


def minimum_singular_value(F: np.ndarray) -> float:
    """``σ_min`` of ``F`` (its ``m``-th singular value; 0 when it has fewer): defined everywhere.

    Args:
        F: :func:`gram_factor` (``m`` rows).

    Returns:
        ``σ_min``.
    """
    s = singular_values(F)
    return float(s.min()) if s.size else 0.0


def inverse_condition(F: np.ndarray) -> float:
    """``σ_min / σ_max`` of ``F``: 1 where the ellipsoid is a ball, 0 where it is flat.

    Args:
        F: :func:`gram_factor` (``m`` rows).

    Returns:
        The inverse condition number (0 for ``F = 0``).
    """
    s = singular_values(F)
    if not s.size or s.max() == 0.0:
        return 0.0
    smallest = s.min()
    return float(0.0 if smallest <= SINGULAR_TOLERANCE * s.max() else smallest / s.max())


def check_limits(
    values, field: str, size: int, low: float, high: float, unit: str = ""
) -> np.ndarray:
    """Per-joint limits as a float vector, or a :class:`LimitError` naming the first bad joint.

    Args:
        values: the limits.
        field: their name in errors.
        size: how many.
        low: the smallest accepted.
        high: the largest accepted.
        unit: their unit, for the message.

    Returns:
        The limits.

    Raises:
        LimitError: a limit that is not a finite number in ``[low, high]``.
        DimensionError: not ``size`` numbers.
    """
    x = vector(values, field, size, magnitude=None, finite=False)
    bad = np.flatnonzero(~(np.isfinite(x) & (x >= low) & (x <= high)))
    if bad.size:
        i = int(bad[0])
        raise LimitError(
            f"{field}[{i}]: joint {i}'s limit must be a positive number in [{low:g}, {high:g}]"
            f"{' ' + unit if unit else ''}, got {x[i]!r}"
        )
    return x


def velocity_ellipsoid(
    J,
    velocity_limits: Sequence[float] | None = None,
    weighting=None,
    contacts=None,
) -> Ellipsoid:
    """The velocity ellipsoid of ``J`` in numbers, centred at 0 (:func:`velocity_matrix`).

    Args:
        J: the task Jacobian (``m × n``).
        velocity_limits: ``q̇_max`` per joint (``W⁻¹ = diag(q̇_max)²``, as pycapacity's
            ``velocity_ellipsoid``); or ``None``.
        weighting: an ``n × n`` symmetric positive-definite ``W`` instead; or ``None`` (with no
            limits either: ``W = I``).
        contacts: the held contacts' Jacobian ``Jc`` (``l × n``), or ``None``.

    Returns:
        The :class:`~optimizer.dynamics.ellipsoid.Ellipsoid` ``{v : vᵀ V⁻¹ v ≤ 1}``.

    Raises:
        DimensionError: a bad ``J`` or contact Jacobian, or both limits and a weighting.
        LimitError: a limit that is zero, negative or not finite (naming the joint).
        WeightingError: a weighting that is not symmetric positive definite.
    """
    J = real_array(J, "J", (-1, -1), magnitude=1e12)
    n = J.shape[1]
    if velocity_limits is not None and weighting is not None:
        raise DimensionError("weighting: give velocity_limits or a weighting, not both")
    Winv = np.eye(n)
    if velocity_limits is not None:
        Winv = np.diag(check_limits(velocity_limits, "velocity_limits", n, 1e-9, MAX_VELOCITY,
                               "(rad/s or m/s)") ** 2)  # fmt: skip
    elif weighting is not None:
        Winv = np.linalg.inv(check_positive_definite(weighting, n, "weighting"))
    Jc = None if contacts is None else real_array(contacts, "contacts", (-1, n), magnitude=1e12)
    if Jc is not None and Jc.shape[0] and np.linalg.matrix_rank(Jc) < Jc.shape[0]:
        raise DimensionError("contacts: the contact Jacobian has dependent rows; give full rank")
    V = velocity_matrix(J, Winv, Jc)
    return Ellipsoid(center=np.zeros(J.shape[0]), A=(V + V.T) / 2)


def force_ellipsoid(J, torque_limits: Sequence[float]) -> Ellipsoid:
    """The force ellipsoid of ``J`` under ``‖T⁻¹ τ‖ ≤ 1`` in numbers (:func:`force_matrix`).

    Args:
        J: the task Jacobian (``m × n``, full row rank).
        torque_limits: ``τ_max`` per joint.

    Returns:
        The :class:`~optimizer.dynamics.ellipsoid.Ellipsoid` ``{f : fᵀ F⁻¹ f ≤ 1}``.

    Raises:
        DimensionError: a bad ``J``, or ``J`` without full row rank
            (the ellipsoid is unbounded: a direction needs no torque).
        LimitError: a limit that is not a positive number (naming the joint).
    """
    J = real_array(J, "J", (-1, -1), magnitude=1e12)
    tau = check_limits(torque_limits, "torque_limits", J.shape[1], MIN_TORQUE, MAX_TORQUE,
                       "(N m or N)")  # fmt: skip
    scaled = J / tau
    s = np.linalg.svd(scaled, compute_uv=False)
    if s.size < J.shape[0] or s.min() <= 1e-12 * max(s.max(), 1e-300):
        raise DimensionError("J: the force ellipsoid is unbounded here (J loses rank: a force "
                             "along its null space needs no torque)")  # fmt: skip
    F = force_matrix(J, tau)
    if not np.all(np.isfinite(F)):
        raise WeightingError("J: the force ellipsoid's matrix is not finite here")
    return Ellipsoid(center=np.zeros(J.shape[0]), A=(F + F.T) / 2)
