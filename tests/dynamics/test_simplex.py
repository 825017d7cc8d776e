"""The compiled simplex (``src/lp/simplex.hpp``) against scipy's HiGHS on the same LPs.

Its answers are certified by weak duality; these tests check the certificate's claims from the
outside: a solved LP's value is HiGHS's to 1e-9, an infeasible set is reported as one, and the
warm-started support queries of one set agree with cold solves.
"""

import numpy as np
import pytest
from scipy.optimize import linprog

from optimizer.dynamics import _lp


def random_set(rng, k=12, rows=20, degenerate=False):
    """A box and rows through a point inside it (so the set is not empty)."""
    lower, upper = -rng.uniform(0.5, 3.0, k), rng.uniform(0.5, 3.0, k)
    G = rng.normal(size=(rows, k)) * rng.uniform(0.1, 100.0, (rows, 1))  # badly scaled rows
    inside = rng.uniform(0.3, 0.7, k) * (upper - lower) + lower
    h = G @ inside + (0.0 if degenerate else rng.uniform(0.0, 5.0, rows))
    if degenerate:  # every row through one point: a vertex where 20 rows meet in 12 dimensions
        h = h + np.abs(G).sum(axis=1) * 1e-3
        G = np.vstack([G, G[:5] * 2.0])  # and repeated rows, scaled
        h = np.concatenate([h, h[:5] * 2.0])
    return lower, upper, np.ascontiguousarray(G), np.ascontiguousarray(h)


def highs(c, lower, upper, G, h, E=None, e=None):
    return linprog(-c, A_ub=G, b_ub=h, A_eq=E, b_eq=e, bounds=list(zip(lower, upper, strict=True)),
                   method="highs")  # fmt: skip


@pytest.mark.parametrize("degenerate", [False, True])
@pytest.mark.parametrize("seed", range(10))
def test_support_queries_match_highs(seed, degenerate):
    rng = np.random.default_rng(seed)
    lower, upper, G, h = random_set(rng, degenerate=degenerate)
    k = lower.size
    Jp = np.ascontiguousarray(rng.normal(size=(3, k)))
    center = rng.normal(size=3)
    oracle = _lp.Support(Jp, center, lower, upper, G, h, 1e-10)
    W = rng.normal(size=(40, 3))
    W = np.ascontiguousarray(W / np.linalg.norm(W, axis=1, keepdims=True))
    points, flag = oracle(W)  # one warm-started run over 40 objectives
    assert flag == 1 and points.shape == (40, 3)
    for w, p in zip(W, points, strict=True):
        ref = highs(Jp.T @ w, lower, upper, G, h)
        assert ref.status == 0
        assert w @ (p - center) == pytest.approx(-ref.fun, rel=1e-9, abs=1e-9)
    cold = np.array([_lp.Support(Jp, center, lower, upper, G, h, 1e-10)(W[i : i + 1])[0][0]
                     for i in range(len(W))])  # fmt: skip
    np.testing.assert_allclose(np.einsum("ij,ij->i", W, cold), np.einsum("ij,ij->i", W, points),
                               atol=1e-9)  # fmt: skip


def test_an_empty_set_is_infeasible_not_a_point():
    rng = np.random.default_rng(0)
    lower, upper, G, h = random_set(rng)
    G = np.ascontiguousarray(np.vstack([G, np.ones((1, 12)), -np.ones((1, 12))]))
    h = np.ascontiguousarray(np.concatenate([h, [1.0], [-1.5]]))  # sum x <= 1 and sum x >= 1.5
    points, flag = _lp.Support(np.eye(3, 12), np.zeros(3), lower, upper, G, h, 1e-10)(np.eye(3))
    assert flag == -1 and points.shape == (0, 3)


@pytest.mark.parametrize("seed", range(20))
def test_capability_lp_matches_highs(seed):
    """Max α s.t. Jp τ + c = α u, the box, G τ ≤ h.

    Equality rows, a bounded α, and lines that miss the set (reported as infeasible).
    """
    rng = np.random.default_rng(seed)
    lower, upper, G, h = random_set(rng, degenerate=seed % 3 == 0)
    k = lower.size
    Jp = np.ascontiguousarray(rng.normal(size=(3, k)))
    center = rng.normal(size=3) * (0.5 if seed % 4 else 30.0)  # far off: the line misses the set
    u = rng.normal(size=3)
    u /= np.linalg.norm(u)
    x, flag = _lp.capability(Jp, center, u, lower, upper, G, h)
    E = np.hstack([Jp, -u[:, None]])
    A = np.hstack([G, np.zeros((len(G), 1))])
    ref = highs(np.r_[np.zeros(k), 1.0], np.r_[lower, -1e9], np.r_[upper, 1e9], A, h, E, -center)
    if ref.status == 2:
        assert flag == -1
        return
    assert ref.status == 0 and flag == 1
    assert x[-1] == pytest.approx(ref.x[-1], rel=1e-9, abs=1e-9)
    tau = x[:-1]
    assert np.all(tau >= lower) and np.all(tau <= upper)
    assert np.max(G @ tau - h) <= 1e-9 * max(1.0, np.abs(h).max())
    size = max(1.0, np.abs(center).max())
    np.testing.assert_allclose(Jp @ tau + center, x[-1] * u, atol=1e-9 * size)
