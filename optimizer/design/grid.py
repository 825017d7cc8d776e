"""Designs on a grid: each task solved at its best configuration, point after point.

:func:`evaluate_points` solves every task alone at each design (the design NLP's task problem)
from the previous point's optimum and from ``starts`` draws; the sweep
(:mod:`optimizer.sweep.design`) runs it on a pool and the picture
(:mod:`optimizer.viz.design_picture`) on the plane of :func:`plane`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..optimize.solvers.sampling import starts as draw_starts
from .design import Design
from .optimize import best_task
from .solvers import CompiledDesign

__all__ = ["Plane", "evaluate_points", "plane"]


def evaluate_points(
    compiled: CompiledDesign, points: np.ndarray, starts: int = 4, seed: int = 0
) -> np.ndarray:
    """Each task's d at each design of ``points`` (rows), NaN where its solves all failed.

    Each task starts from its optimum at the nearest design solved before (a grid walked row
    by row continues from the row below) and from ``starts`` draws.
    """
    tasks = compiled.nlp.tasks
    rng = np.random.default_rng(seed)
    draws = [list(draw_starts(t, starts, rng)) for t in tasks]
    scale = np.maximum(np.ptp(points, axis=0), 1e-12) if len(points) else None
    solved_at: list[list] = [[] for _ in tasks]  # (design, q) of each task's solved designs
    out = np.full((len(points), len(tasks)), np.nan)
    for row, p in enumerate(points):
        for i in range(len(tasks)):
            candidates = list(draws[i])
            if solved_at[i]:
                near = min(solved_at[i], key=lambda s: float(np.sum(((s[0] - p) / scale) ** 2)))
                candidates.insert(0, near[1])
            solved = best_task(compiled, i, p, candidates)
            if solved is not None:
                out[row, i] = solved[0]
                solved_at[i].append((p, solved[1]))
    return out


class Plane:
    """A grid over two parameters around a design, the others held or moved to keep budgets.

    ``axes`` the two parameters' indices, ``a`` and ``b`` their values, ``points`` the designs
    (``len(b) × len(a)`` rows, ``b`` slowest) and ``inside`` where a design meets its bounds and
    budgets (an equality budget moves a parameter it names outside the plane: the RRR's third
    length is set by the total).
    """

    def __init__(self, design: Design, p: np.ndarray, axes: Sequence[int], size: int) -> None:
        self.axes = tuple(axes)
        lo, hi = design.lower, design.upper
        self.a, self.b = (np.linspace(lo[j], hi[j], size) for j in self.axes)
        names = design.names
        absorbers = {}
        for budget in design.budgets:
            if budget.equal is None:
                continue
            free = [names.index(n) for n in budget.parameters if names.index(n) not in self.axes]
            if free:
                absorbers[free[0]] = budget
        rows, inside = [], []
        for vb in self.b:
            for va in self.a:
                x = p.copy()
                x[self.axes[0]], x[self.axes[1]] = va, vb
                for j, budget in absorbers.items():
                    x[j] = _absorb(budget, names, x, j)
                ok = bool(np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12))
                named = dict(zip(names, x, strict=True))
                ok &= all(budget.holds(budget.value(named)) for budget in design.budgets)
                rows.append(x)
                inside.append(ok)
        self.points, self.inside = np.array(rows), np.array(inside)


def _absorb(budget, names, x, j) -> float:
    """The value of parameter ``j`` that meets the equality ``budget`` with the others at ``x``."""
    named = dict(zip(names, x, strict=True))
    if budget.kind == "product":
        named[names[j]] = 1.0
        return budget.bound / budget.value(named)
    weights = budget.weights or (1.0,) * len(budget.parameters)
    w = weights[budget.parameters.index(names[j])]
    named[names[j]] = 0.0
    return (budget.bound - budget.value(named)) / w


def plane(design: Design, p: np.ndarray, axes: Sequence[int], size: int = 21) -> Plane:
    """The :class:`Plane` of ``axes`` through ``p``."""
    return Plane(design, np.asarray(p, dtype=float), axes, size)
