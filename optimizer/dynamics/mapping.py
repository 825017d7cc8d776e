"""The mapping from joint torques to accelerations, eqs 3–13 of the paper.

Each function is one equation, written once on CasADi types: it takes ``casadi.DM`` numbers or
``casadi.SX``/``MX`` expressions alike. Without contacts (``l = 0``) the contact terms vanish.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .quantities import Matrix, Quantities


def inertia_weighted_pseudo_inverse(Minv: Matrix, Jc: Matrix) -> Matrix:
    """Eq 6: ``J#cM = M⁻¹ Jcᵀ (Jc M⁻¹ Jcᵀ)⁻¹`` (n×l)."""
    MinvJcT = ca.mtimes(Minv, Jc.T)
    return ca.solve(ca.mtimes(Jc, MinvJcT), MinvJcT.T).T


def contact_force_map(Jc_pinv: Matrix, B: Matrix) -> Matrix:
    """Eq 4: ``Jf = J#cMᵀ B`` (l×k), from joint torques to contact forces."""
    return ca.mtimes(Jc_pinv.T, B)


def contact_force_bias(
    Jc_pinv: Matrix, Jc: Matrix, Minv: Matrix, h: Matrix, Jc_bias: Matrix
) -> Matrix:
    """Eq 5: the contact forces due to gravity and velocity.

    Eq 5: ``fvg = −J#cMᵀ h + (Jc M⁻¹ Jcᵀ)⁻¹ J̇c q̇``, the contact forces due to gravity and
    velocity.
    """
    return -ca.mtimes(Jc_pinv.T, h) + ca.solve(ca.mtimes(ca.mtimes(Jc, Minv), Jc.T), Jc_bias)


def joint_acceleration_bias(Minv: Matrix, h: Matrix, Jc: Matrix, fvg: Matrix) -> Matrix:
    """Eq 8: ``q̈vg = −M⁻¹ (h + Jcᵀ fvg)``."""
    return -ca.mtimes(Minv, h + ca.mtimes(Jc.T, fvg))


def joint_acceleration_map(Minv: Matrix, B: Matrix, Jc: Matrix, Jf: Matrix) -> Matrix:
    """Eq 9: ``Jq = M⁻¹ B − M⁻¹ Jcᵀ Jf`` (n×k), from joint torques to joint accelerations."""
    return ca.mtimes(Minv, B - ca.mtimes(Jc.T, Jf))


def solve_positive_definite(A: Matrix, b: Matrix) -> Matrix:
    """``A⁻¹ b`` for a symmetric positive definite ``A``, by its sparse LDLᵀ (CasADi's ``ldl``).

    The factor keeps ``A``'s structural zeros: for a joint-space inertia matrix those of the
    kinematic tree (Talos' M has 682 of 38² entries, its factor 329), so on symbols it costs far
    fewer operations than a dense inverse. MX (which has no ``ldl``) is solved densely.
    """
    if isinstance(A, ca.MX) or isinstance(b, ca.MX):
        return ca.solve(A, b)
    D, LT, p = ca.ldl(ca.sparsify(A), True)
    return ca.ldl_solve(b, D, LT, p)


def task_acceleration_map(J: Matrix, M: Matrix, B: Matrix, Jc: Matrix) -> Matrix:
    """Eq 12 with eqs 4, 6 and 9: ``Jp = J Jq`` (m×k), torques to the point's acceleration.

    With ``Jq = M⁻¹ (B − Jcᵀ Jf)`` (eq 9), ``Jf = Λ⁻¹ Jc M⁻¹ B`` (eqs 4 and 6) and
    ``Λ = Jc M⁻¹ Jcᵀ``, and writing ``[X_J  X_c] = M⁻¹ [Jᵀ  Jcᵀ]``:

        Jp = (X_J − X_c Λ⁻¹ (J X_c)ᵀ)ᵀ B,    Λ = Jc X_c.

    ``M⁻¹ [Jᵀ Jcᵀ]`` and ``Λ⁻¹`` come from sparse LDLᵀ factorisations
    (:func:`solve_positive_definite`), never from a dense ``M⁻¹``: on symbols Talos' objective
    costs 37 k operations instead of 82 k, and its gradient 111 k instead of 246 k.
    """
    m = J.shape[0]
    X = solve_positive_definite(M, ca.horzcat(J.T, Jc.T))
    XJ, Xc = X[:, :m], X[:, m:]
    if Jc.shape[0] == 0:
        return ca.mtimes(XJ.T, B)
    Lam = ca.mtimes(Jc, Xc)
    K = solve_positive_definite(0.5 * (Lam + Lam.T), ca.mtimes(J, Xc).T)  # Λ⁻¹ (J X_c)ᵀ
    return ca.mtimes((XJ - ca.mtimes(Xc, K)).T, B)


def task_acceleration_bias(J: Matrix, qdd_vg: Matrix, J_bias: Matrix) -> Matrix:
    """Eq 13: ``p̈vg = J q̈vg + J̇ q̇``, the ellipsoid's centre."""
    return ca.mtimes(J, qdd_vg) + J_bias


def equation_of_motion(x: Quantities, qdd: Matrix, tau: Matrix, fc: Matrix) -> Matrix:
    """Eq 1 as a residual: ``M q̈ + h − B τ + Jcᵀ fc`` (zero on the robot's motions)."""
    residual = ca.mtimes(x.M, qdd) + x.h - ca.mtimes(x.B, tau)
    return residual if x.l == 0 else residual + ca.mtimes(x.Jc.T, fc)


def contact_acceleration(x: Quantities, qdd: Matrix) -> Matrix:
    """Eq 2 as a residual: ``Jc q̈ + J̇c q̇`` (zero while the contacts hold)."""
    return ca.mtimes(x.Jc, qdd) + x.Jc_bias


def point_acceleration(x: Quantities, qdd: Matrix) -> Matrix:
    """The point's acceleration ``p̈ = J q̈ + J̇ q̇`` (eqs 11–13 before ``q̈`` is eliminated)."""
    return ca.mtimes(x.J, qdd) + x.J_bias


@dataclass(frozen=True)
class Mapping:
    """Eqs 7 and 11: ``q̈ = Jq τ + q̈vg`` and ``p̈ = Jp τ + p̈vg``; ``fc = Jf τ + fvg`` (eq 3)."""

    Jf: Matrix
    fvg: Matrix
    Jq: Matrix
    qdd_vg: Matrix
    Jp: Matrix
    pdd_vg: Matrix


def torque_mapping(x: Quantities) -> Mapping:
    """Eqs 3–13 from the quantities of eqs 1 and 2."""
    if x.l == 0:
        Jf = ca.DM.zeros(0, x.B.shape[1])
        fvg = ca.DM.zeros(0, 1)
        Jq = ca.mtimes(x.Minv, x.B)
        qdd_vg = -ca.mtimes(x.Minv, x.h)
    else:
        Jc_pinv = inertia_weighted_pseudo_inverse(x.Minv, x.Jc)
        Jf = contact_force_map(Jc_pinv, x.B)
        fvg = contact_force_bias(Jc_pinv, x.Jc, x.Minv, x.h, x.Jc_bias)
        Jq = joint_acceleration_map(x.Minv, x.B, x.Jc, Jf)
        qdd_vg = joint_acceleration_bias(x.Minv, x.h, x.Jc, fvg)
    Jp = task_acceleration_map(x.J, x.M, x.B, x.Jc)
    if x.free_com:  # no internal torque accelerates a free body's centre of mass
        Jp = ca.DM.zeros(*Jp.shape)
    pdd_vg = task_acceleration_bias(x.J, qdd_vg, x.J_bias)
    return Mapping(Jf=Jf, fvg=fvg, Jq=Jq, qdd_vg=qdd_vg, Jp=Jp, pdd_vg=pdd_vg)
