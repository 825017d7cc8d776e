"""The picture of a design optimum: the objective over its two most sensitive parameters.

A grid over the two parameters whose gradient (per unit of their range) is largest at ``p*``,
the others held at ``p*`` (or moved to keep an equality budget), each design's tasks solved at
their best configurations (:func:`optimizer.design.grid.evaluate_points`); designs outside the
bounds or budgets are left blank, and ``p*`` is marked.
"""

from __future__ import annotations

import numpy as np

from ..design.grid import evaluate_points, plane
from ..design.optimize import objective_of
from ..design.result import DesignResult
from ..design.solvers import compiled_design
from ..exceptions import DesignError
from .pictures import DPI

__all__ = ["plot_design", "sensitive_axes"]


def sensitive_axes(result: DesignResult, design) -> tuple[int, int]:
    """The two parameters that move the objective most over their ranges."""
    if len(result.names) < 2:
        raise DesignError("the picture needs a design with two parameters or more")
    weight = np.abs(result.gradient) * (design.upper - design.lower)
    first, second = np.argsort(-weight)[:2]
    return int(first), int(second)


def plot_design(design, tasks, result: DesignResult, path, size: int = 13) -> None:
    """Draw the objective over the two most sensitive parameters around ``result.p``.

    ``size × size`` designs, each task from its optimum at the nearest design solved before and
    two draws.
    """
    if result.value is None:
        raise DesignError(f"the design result is {result.status}: there is no optimum to draw")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = sensitive_axes(result, design)
    grid = plane(design, result.p, axes, size)
    compiled = compiled_design(design, tasks, result.objective)
    values = np.full(len(grid.points), np.nan)
    inside = np.flatnonzero(grid.inside)
    if inside.size:
        found = evaluate_points(compiled, grid.points[inside], starts=2)
        values[inside] = [objective_of(v, result.objective) if np.isfinite(v).all() else np.nan
                          for v in found]  # fmt: skip
    image = values.reshape(len(grid.b), len(grid.a))
    fig, ax = plt.subplots(figsize=(6, 4.8))
    mesh = ax.pcolormesh(grid.a, grid.b, np.ma.masked_invalid(image), shading="nearest",
                         cmap="viridis")  # fmt: skip
    fig.colorbar(mesh, ax=ax, label=f"{result.objective} d over the tasks (m/s²)")
    ax.plot(result.p[axes[0]], result.p[axes[1]], marker="*", color="tab:red", markersize=16,
            markeredgecolor="white", label=f"p*: d = {result.value:.4g}")  # fmt: skip
    ax.set_xlabel(result.names[axes[0]])
    ax.set_ylabel(result.names[axes[1]])
    held = [n for j, n in enumerate(result.names) if j not in axes]
    rest = f" ({', '.join(held)}: at p*, or set by a budget)" if held else ""
    ax.set_title(f"the design optimum{rest}\nblank: a task out of reach, or outside the bounds "
                 "or budgets", fontsize=8)  # fmt: skip
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
