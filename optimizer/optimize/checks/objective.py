"""The numeric side of a problem's objective.

Its metric at a configuration, the report's metrics, and the check that the objective is not
singular everywhere.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from ...dynamics.ellipsoid import ellipsoid as numeric_ellipsoid
from ...dynamics.ellipsoid import state
from ...dynamics.quantities import is_free_com
from ...dynamics.snapshot import numbers
from ...exceptions import ModelError, ProblemError, WeightingError
from ..problem.definition import Problem


def objective_value(problem: Problem, q: np.ndarray, directions: np.ndarray | None = None) -> float:
    """The metric the problem maximises, at ``q``: its kind's numeric value (the smallest)."""
    m = problem.task_dimension
    if directions is None:
        directions = np.array(problem.objective.directions, dtype=float).reshape(-1, m).T
    return problem.objective.spec.numeric(problem, q, directions)


def configuration_metrics(problem: Problem, q: np.ndarray, u=None) -> dict:
    """The minimum torques' metrics along ``u``, and the volume and projection.

    D1, d2, ‖τ‖, ‖τ‖_M⁻¹ and q̈ of the minimum torques along ``u`` (default the first direction),
    plus the volume and projection of the problem's weighting. A quantity that is not defined here
    (a rank-deficient Jq, a direction off a flat ellipsoid) is ``None``.
    """
    if u is None and problem.objective.directions:
        u = problem.objective.directions[0]
    n = numbers(problem.robot, problem.point, q, None, problem.weighting, u, full=u is not None)
    out = {"volume": n.volume, "position": n.position.tolist()}
    if u is not None:
        out.update(projection=n.projection, d1=n.d1, d2=n.d2, tau_norm=n.tau_norm)
        out["qdd"] = None if n.qdd is None else n.qdd.tolist()
        out["tau_norm_Minv"] = n.tau_norm_Minv
    return out


def check_objective(
    problem: Problem, U: np.ndarray, starts: Callable[[], Iterator[np.ndarray]]
) -> None:
    """:class:`ProblemError` when the objective is singular at every start.

    :class:`ProblemError` when the objective is singular at every configuration ``starts()`` yields:
    the ellipsoid is flat (d of eq 33 and the volume need ``A⁻¹``), or for the projection has no
    extent along the direction; e.g. ``xyz`` task axes on a planar robot. A contact that holds the
    point of interest raises :class:`~optimizer.exceptions.ModelError`.
    """
    if is_free_com(problem.robot, problem.point):
        raise ProblemError(
            f"point: the centre of mass of {problem.robot.name!r}, a floating robot without "
            "contacts, cannot be accelerated by its joint torques (only external forces move it):"
            " give the robot contacts, or choose a frame as the point of interest"
        )
    kind = problem.objective.spec
    if not kind.on_ellipsoid:  # e.g. the capability, an LP at each q: defined wherever P is,
        first = next(iter(starts()), None)  # unless a contact holds the point (state() checks
        if first is None:  # that for the ellipsoid's kinds, below)
            return
        problem.robot.check_point_free(first, problem.point)
        if not all(kind.flat(problem, q) for q in starts()):
            return
        raise ProblemError(
            f"objective: {kind.name} of {problem.point.frame!r} on axes "
            f"{''.join(problem.point.axes)} is 0 at every configuration tried (the point does "
            "not move along all of them): use task axes the point moves in (e.g. 'xy' for a "
            "planar robot)"
        )
    for i, q in enumerate(starts()):
        try:
            e = numeric_ellipsoid(state(problem.robot, problem.point, q), problem.weighting)
        except WeightingError:
            continue
        except ModelError:
            if i == 0:
                raise
            continue
        if kind.defined(e, U):
            return
    along = f" along {np.round(U[:, 0], 6).tolist()}" if kind.directions == "one" else ""
    raise ProblemError(
        f"objective: the ellipsoid of {problem.point.frame!r} on axes "
        f"{''.join(problem.point.axes)} is flat{along} at every configuration tried, so the "
        "objective is singular (the point cannot accelerate that way): use task axes the point "
        "moves in (e.g. 'xy' for a planar robot) or another direction"
    )
