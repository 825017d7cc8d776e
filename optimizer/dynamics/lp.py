"""Small dense linear programs: ``max cᵀx`` s.t. ``lower ≤ x ≤ upper``, ``A x ≤ b``, ``E x = e``.

The capability LP and the projections' support queries are dense and small (tens of variables
and rows) and solved thousands of times, so the solver is chosen by its cost per call. The hot
paths run in C (``optimizer.dynamics._lp``): a dense bounded-variable simplex
(``src/lp/simplex.hpp``), warm-started from query to query, each answer certified by weak
duality on the original data (feasible to 1e-9 of the data's size, and a dual bound within a
stated gap of its value). This module is the checked path they fall back to when an answer
cannot be certified. Measured on Solo12's capability LP (13 variables, 20 cone rows, 3
equalities, one core): the compiled simplex 20 µs cold; DAQP's dual active-set method 33 µs a
solve through its Python package, HiGHS through ``highspy`` 885 µs, scipy's ``linprog`` (HiGHS)
2.9 ms; all agree to 1e-14. DAQP solves an LP by proximal-point iterations on a regularised QP;
each answer is checked here (every bound and row to 1e-9 of the data's size), polished onto its
active set where it is not clean to 1e-10. Should DAQP fail to settle, or find the LP infeasible,
scipy's HiGHS solves it (it confirms an infeasibility before any caller reports an empty set).

Thread safe: each call owns its workspace.
"""

from __future__ import annotations

from dataclasses import dataclass

import daqp
import numpy as np

__all__ = ["DenseLP", "LPSolution", "solve_lp", "solve_lp_highs"]

#: Feasibility tolerance of a solution, relative to the size of the data.
FEASIBILITY = 1e-9
_EQUALITY, _FREE = 5, 1e30
#: DAQP's proximal-point LP: a regularisation of 1e-2 and an outer tolerance of 1e-12. With its
#: default tolerances it stops up to 6e-6 short of the optimum when some costs are tiny (measured
#: on Solo12's support queries); with these it is exact to rounding.
_SETTINGS = {"eps_prox": 1e-2, "eta_prox": 1e-12}
#: A solution violating no row by more than this (relative) is taken as it is, unpolished.
_CLEAN = 1e-10


@dataclass(frozen=True)
class LPSolution:
    """An LP's ``status`` (``"optimal"``, ``"infeasible"``, ``"unbounded"``), ``x``, ``value``."""

    status: str
    x: np.ndarray | None = None
    value: float | None = None

    @property
    def optimal(self) -> bool:
        """Whether the LP was solved."""
        return self.status == "optimal"


def _polish(x: np.ndarray, lam: np.ndarray, K: np.ndarray, bl: np.ndarray, bu: np.ndarray):
    """The point of the active constraints (``lam ≠ 0``) closest to ``x``.

    It removes the proximal regularisation's residual (about 1e-9) from the iterate. ``K`` holds
    the bound rows (the identity) then the constraint rows, ``bl ≤ K x ≤ bu``.
    """
    active = np.flatnonzero(lam)
    if active.size == 0:
        return x
    rows = K[active]
    rhs = np.where(lam[active] > 0, bu[active], bl[active])
    residual = rhs - rows @ x
    try:
        return x + rows.T @ np.linalg.solve(rows @ rows.T, residual)
    except np.linalg.LinAlgError:  # a degenerate vertex: more active rows than independent ones
        return x + np.linalg.lstsq(rows, residual, rcond=None)[0]


def solve_lp_highs(c, lower, upper, A, b, E, e) -> LPSolution:
    """:func:`solve_lp`'s LP by scipy's HiGHS alone.

    The fallback's last resort, and a solver independent of the compiled simplex for checks.

    Args:
        c: the objective (maximised).
        lower: the variables' lower bounds (may be infinite).
        upper: their upper bounds.
        A: the rows of ``A x ≤ b``.
        b: their bounds.
        E: the rows of ``E x = e``.
        e: their values.

    Returns:
        The solution, or the status that says why there is none (``"failed"`` for HiGHS's other
        outcomes).
    """
    from scipy.optimize import linprog

    result = linprog(
        -c,
        A_ub=A if A.size else None,
        b_ub=b if A.size else None,
        A_eq=E if E.size else None,
        b_eq=e if E.size else None,
        bounds=list(zip(lower, upper, strict=True)),
        method="highs",
    )
    if result.status == 2:
        return LPSolution("infeasible")
    if result.status == 3:
        return LPSolution("unbounded")
    if result.status != 0:
        return LPSolution("failed")
    return LPSolution("optimal", result.x, float(c @ result.x))


class DenseLP:
    """The feasible set ``lower ≤ x ≤ upper``, ``A x ≤ b``, ``E x = e``, for many objectives.

    :meth:`maximize` solves ``max cᵀx`` over it, :meth:`maximize_many` one LP per row of ``C``;
    the set's arrays are built once.
    """

    def __init__(self, lower, upper, A, b, E=None, e=None) -> None:
        n = len(lower)
        E = np.zeros((0, n)) if E is None else E
        e = np.zeros(0) if e is None else e
        lower, upper, A, b, E, e = (np.ascontiguousarray(x, dtype=float)
                                    for x in (lower, upper, A, b, E, e))  # fmt: skip
        A, E = A.reshape(-1, n), E.reshape(-1, n)
        self.data = (lower, upper, A, b, E, e)
        self.bu = np.concatenate([np.minimum(upper, _FREE), b, e])
        self.bl = np.concatenate([np.maximum(lower, -_FREE), np.full(len(b), -_FREE), e])
        self.sense = np.zeros(len(self.bu), dtype=np.int32)
        self.sense[n + len(b) :] = _EQUALITY
        self.M = np.vstack([A, E])  # the constraints' rows
        self.K = np.vstack([np.eye(n), self.M])  # the bounds' rows, then the constraints'
        self.H = np.zeros((n, n))  # an LP: no curvature (DAQP leaves it as it is)
        self.scale = max(1.0, np.abs(b).max(initial=0.0), np.abs(e).max(initial=0.0))

    def maximize_many(self, C: np.ndarray) -> list[LPSolution]:
        """``max cᵀx`` over the set for each row ``c`` of ``C`` (see :func:`solve_lp`)."""
        out = []
        for c in np.ascontiguousarray(np.atleast_2d(C), dtype=float):
            x, _, flag, info = daqp.solve(self.H, -c, self.M, self.bu, self.bl, self.sense,
                                          **_SETTINGS)  # fmt: skip
            solution = self._checked(c, x, np.asarray(info["lam"])) if flag == 1 else None
            out.append(solve_lp_highs(c, *self.data) if solution is None else solution)
        return out

    def _slack(self, x: np.ndarray) -> float:
        """The largest violation of any bound or row at ``x``."""
        Kx = self.K @ x
        return float(np.maximum(self.bl - Kx, Kx - self.bu).max())

    def _checked(self, c: np.ndarray, x: np.ndarray, lam: np.ndarray) -> LPSolution | None:
        """DAQP's solution ``x`` if it holds (polished onto its active set where needed)."""
        slack = self._slack(x)
        if slack > _CLEAN * self.scale:
            x = _polish(x, lam, self.K, self.bl, self.bu)
            slack = self._slack(x)
        return LPSolution("optimal", x, float(c @ x)) if slack <= FEASIBILITY * self.scale else None

    def maximize(self, c: np.ndarray) -> LPSolution:
        """``max cᵀx`` over the set (see :func:`solve_lp`)."""
        return self.maximize_many(c)[0]


def solve_lp(
    c: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    E: np.ndarray | None = None,
    e: np.ndarray | None = None,
) -> LPSolution:
    """``max cᵀx`` subject to ``lower ≤ x ≤ upper``, ``A x ≤ b`` and ``E x = e``.

    Bounds may be infinite. The solution is feasible to :data:`FEASIBILITY` relative to the data's
    size, or the status says why there is none.
    """
    return DenseLP(lower, upper, A, b, E, e).maximize(c)
