"""A grid (or any list) of designs, each with its tasks solved at their best configurations.

The global check of :func:`~optimizer.design.optimize.optimize_design`: at every design point
``p`` each task is solved alone at fixed ``p`` (the design NLP's task problem, IPOPT) from the
previous point's optimum (the points are walked in order, so neighbours continue each other) and
from ``starts`` draws; the best is the task's value and the objective (the smallest or the mean d)
the point's. On a fork process pool of ``workers``, each taking a contiguous run of points.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..design.design import Design
from ..design.grid import evaluate_points
from ..design.nlp import check_objective, check_tasks
from ..design.optimize import objective_of
from ..design.solvers import compiled_design
from ..exceptions import DesignError
from ..optimize.problem import Problem
from ..progress import report
from ..validate import MAX_DESIGN_STARTS, MAX_SEED, integer, real_array
from .executors import run_on_pool

__all__ = ["DesignSweep", "design_sweep"]

#: Most points a sweep takes.
MAX_POINTS = 100_000
_state: dict = {}


@dataclass(frozen=True)
class DesignSweep:
    """A sweep's designs and values.

    ``points`` (N × parameters, by ``names``), each point's objective ``values`` and the tasks'
    ``task_values`` (N × tasks); ``solved`` says where every task converged (elsewhere the
    values are NaN, never a silent number).
    """

    names: tuple[str, ...]
    points: np.ndarray
    values: np.ndarray
    task_values: np.ndarray
    solved: np.ndarray

    def best(self) -> tuple[np.ndarray, float]:
        """The solved point with the largest objective and its value."""
        if not self.solved.any():
            raise DesignError("the sweep solved no point")
        i = int(np.nanargmax(np.where(self.solved, self.values, -np.inf)))
        return self.points[i], float(self.values[i])


def _run(rows: Sequence[int]) -> dict:
    """The task values of a contiguous run of points (the state came with the fork)."""
    design, tasks, objective, points, starts, seed = (
        _state[k] for k in ("design", "tasks", "objective", "points", "starts", "seed")
    )
    compiled = compiled_design(design, tasks, objective)
    values = evaluate_points(compiled, points[list(rows)], starts, seed + int(rows[0]))
    return {int(row): list(v) for row, v in zip(rows, values, strict=True)}


def design_sweep(
    design: Design,
    tasks: Sequence[Problem],
    points,
    objective: str = "worst",
    starts: int = 4,
    seed: int = 0,
    workers: int | None = None,
) -> DesignSweep:
    """Every design of ``points`` (N × parameters, within the bounds) with its tasks solved.

    ``workers`` processes (default: the CPUs, at most 2 per run of points; 1 runs here).

    Args:
        design: the :class:`~optimizer.design.design.Design`.
        tasks: the tasks.
        points: the designs (N × parameters, within the bounds).
        objective: ``"worst"`` or ``"mean"``.
        starts: starts of each task at each point.
        seed: the seed.
        workers: worker processes, or ``None`` for the CPUs.

    Returns:
        The :class:`DesignSweep`.

    Raises:
        DesignError: bad arguments (naming the field).
    """
    tasks = check_tasks(design, tasks)
    objective = check_objective(objective)
    starts = integer(starts, "starts", low=1, high=MAX_DESIGN_STARTS, error=DesignError)
    seed = integer(seed, "seed", low=0, high=MAX_SEED, error=DesignError)
    if workers is not None:
        workers = integer(workers, "workers", low=1, high=256, error=DesignError)
    points = np.atleast_2d(real_array(points, "points", error=DesignError))
    rows = points.shape[0]
    if points.ndim != 2 or points.shape[1] != len(design.names) or not 1 <= rows <= MAX_POINTS:
        raise DesignError(
            f"points: give 1 to {MAX_POINTS} rows of {len(design.names)} values "
            f"({', '.join(design.names)}), got shape {points.shape}"
        )
    for i, p in enumerate(points):
        design.check(p, f"points[{i}]")
    workers = min(os.cpu_count() or 1, len(points)) if workers is None else workers
    compiled_design(design, tasks, objective)  # built once here: forked workers inherit it
    _state.update(design=design, tasks=tasks, objective=objective, points=points,
                  starts=starts, seed=seed)  # fmt: skip
    runs = [list(r) for r in np.array_split(np.arange(len(points)), workers) if len(r)]
    report("sweep", f"design sweep: {len(points)} points × {len(tasks)} tasks on {workers} "
           "worker(s)")  # fmt: skip
    found: dict[int, list] = {}
    try:
        if workers == 1:
            found.update(_run(runs[0]))
        else:
            run_on_pool(_compute, {}, runs, range(len(runs)), lambda i, r: found.update(r),
                        workers)  # fmt: skip
    finally:
        _state.clear()
    task_values = np.array([found[i] for i in range(len(points))], dtype=float)
    solved = np.isfinite(task_values).all(axis=1)
    values = np.array([objective_of(v, objective) if ok else np.nan
                       for v, ok in zip(task_values, solved, strict=True)])  # fmt: skip
    return DesignSweep(design.names, points, values, task_values, solved)


def _compute(data: dict, rows) -> dict:
    """One worker's run of points (what the pool calls)."""
    return _run(rows)
