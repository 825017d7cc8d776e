"""Eigenvalues on CasADi types, and the indices of the manipulability family made of them.

:func:`symmetric_eigen` (cyclic Jacobi rotations: numbers or symbols, defined everywhere),
:func:`ldl` (the LDLᵀ factorisation the positive-definiteness tests and the least-norm step
share) and
:func:`eigen_index` (an index of a Gram matrix's eigenvalues, never NaN), with each index's
:class:`IndexShape` by its objective's name (:data:`INDEX_SHAPES`): one table the objectives,
the batch and the report read.
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from .quantities import Matrix

__all__ = [
    "INDEX_SHAPES",
    "IndexShape",
    "eigen_index",
    "ldl",
    "symmetric_eigen",
    "symmetric_eigenvalues",
]


class IndexShape(NamedTuple):
    """An index of ``G``'s eigenvalues: :func:`eigen_index`'s arguments, and which ``G``.

    Attributes:
        ratio: divide by ``λ_max``; ``None`` for the product (Yoshikawa's).
        power: the eigenvalues' power.
        inertial: ``G = J P_M Jᵀ`` (the metric ``M``, Asada's); else the identity metric.
    """

    ratio: bool | None
    power: float
    inertial: bool = False


#: Each index of the family by its objective's name.
INDEX_SHAPES = {
    "yoshikawa": IndexShape(None, 0.5),
    "minsingular": IndexShape(False, 0.5),
    "invcondition": IndexShape(True, 0.5),
    "asada": IndexShape(True, 1.0, inertial=True),
}


def eigen_index(eig: Matrix, ratio: bool | None, power: float) -> Matrix:
    """An index from ``G``'s eigenvalues (a column), on CasADi types; never NaN.

    ``λ_min^p``, ``(λ_min / λ_max)^p`` with ``ratio``, or ``(Π λ_i)^p`` with ``ratio=None``;
    eigenvalues below 0 (rounding at a singularity) count as 0, and so does ``G = 0``.

    Args:
        eig: the eigenvalues (numbers or symbols, any order).
        ratio: divide by ``λ_max``; ``None`` for the product.
        power: ``p``.

    Returns:
        The index.
    """
    eig = ca.fmax(ca.vec(ca.DM(eig) if isinstance(eig, np.ndarray) else eig), 0)
    if ratio is None:
        product = 1
        for i in range(eig.shape[0]):
            product = product * eig[i]
        return product**power
    smallest, largest = ca.mmin(eig), ca.mmax(eig)
    if not ratio:
        return smallest**power
    return ca.if_else(largest > 0, smallest / ca.fmax(largest, 1e-300), 0) ** power


def symmetric_eigen(G: Matrix, sweeps: int | None = None) -> tuple[Matrix, Matrix]:
    """The eigenvalues and eigenvectors of a symmetric ``G`` by cyclic Jacobi rotations.

    On CasADi types. Each rotation zeroes one off-diagonal pair (Rutishauser's form: ``t = tan θ``
    the smaller root of ``t² + 2τt − 1 = 0``, ``τ = (g_qq − g_pp) / 2g_pq``; none where the pair
    is already 0), updating only the rows and columns it touches, and the product of the
    rotations is the eigenvectors. ``m + 1`` sweeps (one for a 2 × 2) take a 2 × 2 to 6 × 6 ``G``
    to its eigenvalues within a few ``ε ‖G‖`` (as LAPACK's). Defined everywhere.

    Args:
        G: a symmetric ``m × m`` matrix (numbers or symbols).
        sweeps: the sweeps; ``None`` for ``m + 1`` (one for a 2 × 2, exact).

    Returns:
        The eigenvalues (a column, unordered) and the eigenvectors as the columns of a matrix,
        in the same order.
    """
    m = G.shape[0]
    A = [[(G[i, j] + G[j, i]) / 2 for j in range(m)] for i in range(m)]
    V = [[1 if i == j else 0 for j in range(m)] for i in range(m)]
    for _ in range((1 if m <= 2 else m + 1) if sweeps is None else sweeps):
        for p in range(m - 1):
            for q in range(p + 1, m):
                b = A[p][q]
                tau = (A[q][q] - A[p][p]) / ca.if_else(b == 0, 1, 2 * b)
                t = ca.if_else(b == 0, 0, ca.sign(tau) / (ca.fabs(tau) + ca.sqrt(1 + tau * tau)))
                t = ca.if_else(tau == 0, ca.if_else(b == 0, 0, 1), t)  # sign(0) = 0
                c = 1 / ca.sqrt(1 + t * t)
                s = t * c
                A[p][p], A[q][q] = A[p][p] - t * b, A[q][q] + t * b
                A[p][q] = A[q][p] = 0
                for r in range(m):
                    if r not in (p, q):
                        rp, rq = A[r][p], A[r][q]
                        A[r][p] = A[p][r] = c * rp - s * rq
                        A[r][q] = A[q][r] = s * rp + c * rq
                    vp, vq = V[r][p], V[r][q]
                    V[r][p], V[r][q] = c * vp - s * vq, s * vp + c * vq
    values = ca.vertcat(*[A[i][i] for i in range(m)])
    return values, ca.vertcat(*[ca.horzcat(*row) for row in V])


def symmetric_eigenvalues(G: Matrix, sweeps: int | None = None) -> Matrix:
    """The eigenvalues of a symmetric ``G`` (:func:`symmetric_eigen`'s, without the vectors).

    Args:
        G: a symmetric ``m × m`` matrix (numbers or symbols).
        sweeps: the sweeps; ``None`` for ``m + 1`` (one for a 2 × 2).

    Returns:
        The eigenvalues (a column, unordered).
    """
    return symmetric_eigen(G, sweeps)[0]


def ldl(A: ca.SX) -> tuple[list[list[ca.SX]], list[ca.SX]]:
    """The LDLᵀ factorisation of a symmetric ``A`` (m × m), unrolled on SX, without pivoting.

    ``A = L D Lᵀ`` with ``L`` unit lower-triangular. ``A`` is positive definite exactly where
    every pivot ``d_j`` is positive (the Cholesky factorisation's test; its factor is
    ``L √D``); a zero pivot makes the entries below it NaN or infinite. About m³/3 operations.

    Args:
        A: a symmetric matrix of symbols.

    Returns:
        ``L`` (rows of entries; the diagonal 1, above it 0) and the pivots ``d``.
    """
    m = A.shape[0]
    L = [[ca.SX(1) if i == j else ca.SX(0) for j in range(m)] for i in range(m)]
    d = [ca.SX(0)] * m
    for j in range(m):
        d[j] = A[j, j] - sum((L[j][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))
        for i in range(j + 1, m):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))) / d[j]
    return L, d
