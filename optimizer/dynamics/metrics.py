"""The manipulability matrix and its metrics (paper §2 and §4), on CasADi types.

Numbers or expressions alike.
"""

from __future__ import annotations

import casadi as ca

from .quantities import Matrix


def manipulability_matrix(Jp: Matrix, Wtau_inv: Matrix) -> Matrix:
    """Eqs 17 and 31: ``A = Jp Wτ⁻¹ Jpᵀ``; the ellipsoid is ``(p̈−p̈vg)ᵀ A⁻¹ (p̈−p̈vg) ≤ 1``."""
    return ca.mtimes(ca.mtimes(Jp, Wtau_inv), Jp.T)


def reduced_torque_weight(Jqc: Matrix, Wq: Matrix) -> Matrix:
    """Eq 23: ``Wrq = Jqcᵀ Wq Jqc`` for a full-column-rank factor ``Jq = Jqc Jqr`` (eq 24)."""
    return ca.mtimes(ca.mtimes(Jqc.T, Wq), Jqc)


def reduced_manipulability_matrix(J: Matrix, Jqc: Matrix, Wq: Matrix) -> Matrix:
    """Eqs 27 and 31: ``A = J Jqc Wrq⁻¹ Jqcᵀ Jᵀ`` (bounded joint accelerations).

    With ``Jqc = Jq`` (full column rank) it equals eq 17 with the weighting of eq 22.
    """
    JJqc = ca.mtimes(J, Jqc)
    return ca.mtimes(JJqc, ca.solve(reduced_torque_weight(Jqc, Wq), JJqc.T))


def volume(A: Matrix) -> Matrix:
    """``w = √det A``, the ellipsoid's volume up to the unit ball's (§4)."""
    return ca.sqrt(ca.det(A))


def length(A: Matrix, u: Matrix) -> Matrix:
    """Eq 33: ``d = |u| (uᵀ A⁻¹ u)^(−1/2)``, the ellipsoid's length along ``u``."""
    return ca.norm_2(u) / ca.sqrt(ca.dot(u, ca.solve(A, u)))


def projection(A: Matrix, u: Matrix) -> Matrix:
    """Eq 35: ``s = (uᵀ A u)^(1/2) / |u|``, the ellipsoid's orthogonal projection on ``u``."""
    return ca.sqrt(ca.dot(u, ca.mtimes(A, u))) / ca.norm_2(u)


def log_length(A: Matrix, u: Matrix) -> Matrix:
    """Eq 33 in the form an optimiser takes: ``log d = −½ log(uᵀ A⁻¹ u)`` for a unit ``u``."""
    return -0.5 * ca.log(ca.dot(u, ca.solve(A, u)))


def log_projection(A: Matrix, u: Matrix) -> Matrix:
    """Eq 35 in the form an optimiser takes: ``log s = ½ log(uᵀ A u)`` for a unit ``u``."""
    return 0.5 * ca.log(ca.dot(u, ca.mtimes(A, u)))


def log_volume(A: Matrix) -> Matrix:
    """The volume in the form an optimiser takes: ``log w = ½ log det A`` (§4)."""
    return 0.5 * ca.log(ca.det(A))


def generalized_inverse(Jp: Matrix, Wtau_inv: Matrix) -> Matrix:
    """Eq 16: ``J#p = Wτ⁻¹ Jpᵀ (Jp Wτ⁻¹ Jpᵀ)⁻¹``."""
    WJpT = ca.mtimes(Wtau_inv, Jp.T)
    return ca.solve(ca.mtimes(Jp, WJpT), WJpT.T).T


def minimum_torques(Jp: Matrix, Wtau_inv: Matrix, pdd: Matrix) -> Matrix:
    """Eq 15 with ``τ0 = 0`` and ``p̈vg = 0``: the ``Wτ``-norm-minimal torques ``τ = J#p p̈``."""
    return ca.mtimes(generalized_inverse(Jp, Wtau_inv), pdd)
