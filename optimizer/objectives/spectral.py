"""The contract of the objectives on a Gram matrix's extreme eigenvalues (the spectral indices).

The minimum singular value, the inverse condition number and Asada's inertia index are functions
of the smallest and largest eigenvalues of a Gram matrix ``G(q) = J P Jᵀ``
(:func:`~optimizer.dynamics.kinematic.velocity_matrix`). Neither has a smooth closed form (and
both are not differentiable where eigenvalues meet, which is where isotropy lies), so the NLP
bounds them by smooth rows instead, a linear matrix inequality written as an equality:

    ``G(q) − t I = L Lᵀ``  (so ``t ≤ λ_min``),   ``s I − G(q) = K Kᵀ``  (so ``s ≥ λ_max``),

with ``L`` and ``K`` lower-triangular variables of the objective, their diagonals ``≥ 0`` (any
such ``L`` makes ``L Lᵀ`` positive semidefinite, and every positive-semidefinite matrix has one:
its Cholesky factor). Maximising
``t`` (or ``t / s``) drives the bounds onto the eigenvalues: at a solution ``t = λ_min`` and
``s = λ_max``, and the value is ``t^p`` (or ``(t / s)^p``). The NLP minimises its log.

Every optimum is rechecked on numbers: numeric pinocchio's Jacobians and inertia, a null-space
basis of the contacts by SVD, and the singular values of the factor
(:func:`~optimizer.dynamics.kinematic.gram_factor`), not the bridge's expressions.
"""

from __future__ import annotations

import functools
from typing import ClassVar

import casadi as ca
import numpy as np

from ..dynamics.eigen import (
    IndexShape,
    eigen_index,
    ldl,
    symmetric_eigen,
    symmetric_eigenvalues,
)
from ..dynamics.kinematic import gram_eigenvalues, velocity_matrix
from ..exceptions import DynmanipError
from .base import Lift, ObjectiveKind, Site
from .oracle import numeric_quantities

__all__ = ["SpectralIndex", "rank_deficient"]

#: Bounds on ``t`` and ``s`` (the eigenvalues' units): far beyond any robot's, above 0 for the logs.
SMALLEST, LARGEST = 1e-12, 1e12


def _factor_rows(S: ca.SX, name: str) -> tuple[ca.SX, ca.SX]:
    """A lower-triangular variable ``L`` and the rows ``vech(S − L Lᵀ)`` (``S ⪰ 0`` iff met)."""
    m = S.shape[0]
    entries = ca.SX.sym(name, m * (m + 1) // 2)
    L, k = ca.SX.zeros(m, m), 0
    for j in range(m):
        for i in range(j, m):
            L[i, j] = entries[k]
            k += 1
    residual = S - ca.mtimes(L, L.T)
    rows = [residual[i, j] for j in range(m) for i in range(j, m)]
    return entries, ca.vertcat(*rows)


def _factor_bounds(m: int) -> tuple[list, list]:
    """Bounds on a factor's entries (column by column): its diagonal ``≥ 0``, the rest free.

    The diagonal's sign is the factor's one freedom (``L Lᵀ = (L D)(L D)ᵀ`` for any diagonal
    ``D = ±1``); fixing it matters: on the RRR's 168-design sweep of ``minsingular`` the task
    solves converge at 98.8 % of the designs with the bound, 78.0 % without.
    """
    lower = []
    for j in range(m):
        lower += [0.0] + [-np.inf] * (m - j - 1)
    return lower, [np.inf] * len(lower)


def _cholesky_vech(S: ca.SX) -> ca.SX:
    """The lower Cholesky factor ``L √D`` of a positive-definite ``S`` (its LDLᵀ), by columns."""
    L, d = ldl(S)
    m = S.shape[0]
    return ca.vertcat(*[L[i][j] * ca.sqrt(ca.fmax(d[j], 0)) for j in range(m) for i in range(j, m)])


def _psd_factor(V: ca.SX, eig: ca.SX) -> ca.SX:
    """``vech`` of the Cholesky factor of ``V diag(max(eig, 0)) Vᵀ + ε I``.

    ``ε = 1e-14 max(1, |eig|)``. The positive-semidefinite part of a symmetric matrix whose
    eigen-decomposition is ``V``, ``eig``, made definite by a rounding-sized ``ε``: a factor
    exists wherever ``eig`` is finite.
    """
    m = V.shape[0]
    kept = ca.fmax(eig, 0)
    S = ca.mtimes(ca.mtimes(V, ca.diag(kept)), V.T)
    scale = 1e-14 * ca.fmax(1.0, ca.mmax(ca.fabs(eig)))
    return _cholesky_vech(S + scale * ca.SX.eye(m))


@functools.lru_cache(maxsize=16)
def start_function(m: int, ratio: bool) -> ca.Function:
    """``vec G ↦ (t, vech L[, s, vech K])``: the variables a solve starts from, on SX.

    ``t = λ_min / 2`` and ``s = 2 λ_max`` (within ``[SMALLEST, LARGEST]``), and the Cholesky
    factors of ``G − t I`` and ``s I − G``'s positive-semidefinite parts, from ``G``'s Jacobi
    eigen-decomposition (:func:`~optimizer.dynamics.eigen.symmetric_eigen`). The numeric start and
    the resolver's C start are this one Function.

    Args:
        m: the task's dimension.
        ratio: the index divides by ``λ_max`` (``s`` and ``K`` too).

    Returns:
        The Function.
    """
    screened = ca.SX.sym("G", m * m)
    G = ca.reshape(screened, m, m)
    eig, V = symmetric_eigen((G + G.T) / 2)
    t = ca.fmin(ca.fmax(ca.mmin(eig) / 2, SMALLEST), LARGEST)
    parts = [t, _psd_factor(V, eig - t)]
    if ratio:
        s = ca.fmin(ca.fmax(2 * ca.mmax(eig), SMALLEST), LARGEST)
        parts += [s, _psd_factor(V, s - eig)]
    return ca.Function("spectral_start", [screened], [ca.vertcat(*parts)])


def rank_deficient(problem, q: np.ndarray, inertial: bool = False) -> bool:
    """Whether ``J P Jᵀ`` is singular at ``q`` (numeric pinocchio, SVD), contacts held."""
    x, _ = numeric_quantities(problem, q)
    try:
        eig = gram_eigenvalues(x.J.full(), x.Jc.full(), x.M.full() if inertial else None)
    except DynmanipError:  # the contacts lose rank here: no value
        return True
    return bool(eig[0] <= 1e-20 * max(eig[-1], 1e-300))  # σ_min ≤ 1e-10 σ_max


class SpectralIndex(ObjectiveKind):
    """An index ``λ_min(G)^p`` (or ``(λ_min / λ_max)^p``) of a Gram matrix (subclass it).

    Attributes:
        shape: its :class:`~optimizer.dynamics.eigen.IndexShape` (whether it divides by
            ``λ_max``, the power ``p``, and whether ``G`` is ``J P_M Jᵀ``, the inverse of the
            task-space inertia, or ``J P Jᵀ`` with the identity metric), the batch's too.
    """

    directions = "none"
    on_ellipsoid = False
    designs = True
    shape: ClassVar[IndexShape]

    @property
    def ratio(self) -> bool:
        """The index divides by ``λ_max``."""
        return bool(self.shape.ratio)

    @property
    def power(self) -> float:
        """The eigenvalues' power ``p``."""
        return self.shape.power

    @property
    def inertial(self) -> bool:
        """``G = J P_M Jᵀ`` (Asada's)."""
        return self.shape.inertial

    def gram(self, site: Site) -> ca.SX:
        """``G(q)`` on the site's symbols (the contacts held, as for the dynamic family)."""
        x = site.quantities
        return velocity_matrix(x.J, x.Minv if self.inertial else None, x.Jc)

    def lift(self, site: Site) -> Lift:
        """``t``, ``L`` (``s``, ``K``) and their rows; ``−p log t`` (``+ p log s``) minimised."""
        G = self.gram(site)
        m = G.shape[0]
        eye = ca.SX.eye(m)
        t = ca.SX.sym("t")
        L, rows = _factor_rows(G - t * eye, "L")
        variables, equalities, minimised = [t, L], [rows], -self.power * ca.log(t)
        low, high = _factor_bounds(m)
        lower, upper = [SMALLEST, *low], [LARGEST, *high]
        if self.ratio:
            s = ca.SX.sym("s")
            K, rows = _factor_rows(s * eye - G, "K")
            variables += [s, K]
            equalities.append(rows)
            minimised += self.power * ca.log(s)
            lower += [SMALLEST, *low]
            upper += [LARGEST, *high]
        n = len(lower)
        return Lift(minimised=[minimised], variables=ca.vertcat(*variables),
                    equalities=ca.vertcat(*equalities), lower=np.array(lower),
                    upper=np.array(upper), curvature=np.ones(n))  # fmt: skip

    def screened(self, site: Site) -> ca.SX:
        """``G(q)``'s entries (column-major)."""
        return ca.vec(self.gram(site))

    def _eigenvalues(self, problem, screened: np.ndarray) -> np.ndarray | None:
        m = problem.task_dimension
        if screened.size != m * m or not np.all(np.isfinite(screened)):
            return None
        G = np.asarray(screened, dtype=float).reshape(m, m, order="F")
        return np.linalg.eigvalsh((G + G.T) / 2)

    def of_eigenvalues(self, eig: np.ndarray) -> float:
        """The index from ``G``'s eigenvalues (ascending; 0 where ``G`` is singular).

        Args:
            eig: the eigenvalues.

        Returns:
            The value (:func:`~optimizer.dynamics.eigen.eigen_index`).
        """
        return float(eigen_index(eig, self.ratio, self.power))

    def certified(self, problem, screened: np.ndarray, U: np.ndarray) -> tuple[float, dict] | None:
        """The index from ``G``'s eigenvalues (numpy); ``None`` where ``G`` is not finite."""
        eig = self._eigenvalues(problem, screened)
        return None if eig is None else (self.of_eigenvalues(eig), {"torques": None})

    def start(self, problem, screened: np.ndarray, U: np.ndarray) -> np.ndarray | None:
        """``t = λ_min / 2`` (``s = 2 λ_max``) and the factors they leave, from ``G``'s numbers.

        :func:`start_function` on the numbers; ``None`` where ``G`` is not finite.
        """
        if self._eigenvalues(problem, screened) is None:
            return None
        function = start_function(problem.task_dimension, self.ratio)
        return np.asarray(function(np.asarray(screened, dtype=float))).ravel()

    def start_graph(self, problem, screened: ca.SX) -> ca.SX:
        """:func:`start_function` on the expressions (the resolver's C start)."""
        return start_function(problem.task_dimension, self.ratio)(screened)

    def value_graph(self, problem, screened: ca.SX) -> ca.SX:
        """The index from ``G``'s Jacobi eigenvalues (the resolver's C value at its ``q``)."""
        m = problem.task_dimension
        G = ca.reshape(screened, m, m)
        return eigen_index(symmetric_eigenvalues((G + G.T) / 2), self.ratio, self.power)

    def flat(self, problem, q: np.ndarray) -> bool:
        """``G`` is singular at ``q`` (the factor's rank is below the task's dimension)."""
        return rank_deficient(problem, q, self.inertial)

    def numeric(self, problem, q: np.ndarray, U: np.ndarray) -> float:
        """The index from :func:`gram_eigenvalues` (an SVD) on numeric pinocchio's data."""
        x, _ = numeric_quantities(problem, q)
        M = x.M.full() if self.inertial else None
        return self.of_eigenvalues(gram_eigenvalues(x.J.full(), x.Jc.full(), M))
