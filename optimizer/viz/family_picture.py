"""The velocity and force members of the family in a planar picture, beside the acceleration ones.

Each panel is in its own units and says what bounds it: the velocity ellipse and polytope of the
drawn task axes under the model's joint-velocity limits (unit limits where the model gives none),
contacts held; the force ellipse and polytope under the torque box with gravity's offset, for a
robot whose every joint is actuated (the forces ``f`` in the drawn plane balance ``τ = Jᵀ f``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..dynamics.force_polytope import force_polytope
from ..dynamics.kinematic import (
    force_ellipsoid,
    model_velocity_limits,
    takes_force_family,
    velocity_ellipsoid,
)
from ..dynamics.polytope import velocity_polytope
from ..exceptions import DynmanipError
from ..objectives.oracle import numeric_quantities
from .plotting import draw_ellipse

__all__ = ["draw_force", "draw_velocity"]


def _outline(ax, vertices: np.ndarray, color: str, label: str) -> None:
    ax.fill(*vertices.T, color=color, alpha=0.15, label=label)
    ax.plot(*np.vstack([vertices, vertices[:1]]).T, color=color, lw=1)


def _finish(ax, title: str, symbol: str, unit: str, axes: str) -> None:
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower right", fontsize=7)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(f"{symbol}{axes[0]} ({unit})")
    ax.set_ylabel(f"{symbol}{axes[1]} ({unit})")


def draw_velocity(ax, problem, q: np.ndarray, rows: list[int], axes: str) -> None:
    """The velocity ellipse and (without contacts) the exact polytope of the drawn rows.

    Args:
        ax: the matplotlib axes.
        problem: the problem (its robot, point and contacts).
        q: the configuration.
        rows: the task rows drawn.
        axes: their names.
    """
    x, _ = numeric_quantities(problem, q)
    J, Jc = x.J.full()[rows], x.Jc.full()
    limits, words = model_velocity_limits(problem.robot)
    try:
        e = velocity_ellipsoid(J, limits, contacts=Jc if Jc.shape[0] else None)
        draw_ellipse(ax, e, color="tab:green", lw=1.8, label="velocity ellipse")
        if not Jc.shape[0]:
            _outline(ax, velocity_polytope(J, limits).vertices, "tab:green", "velocity polytope")
    except DynmanipError as error:
        ax.text(0.5, 0.5, f"not drawn: {error}", ha="center", fontsize=6, wrap=True,
                transform=ax.transAxes)  # fmt: skip
    _finish(ax, f"velocities under {words}", "v", "m/s", axes)


def draw_force(ax, problem, q: np.ndarray, rows: list[int], axes: str) -> None:
    """The force ellipse and exact polytope (gravity's offset) of a fully actuated robot.

    Args:
        ax: the matplotlib axes.
        problem: the problem (its robot and point).
        q: the configuration.
        rows: the task rows drawn.
        axes: their names.
    """
    robot = problem.robot
    if not takes_force_family(robot):
        ax.text(0.5, 0.5, "force ellipse and polytope: drawn for robots whose every joint is "
                "actuated, without contacts", ha="center", fontsize=7, wrap=True,
                transform=ax.transAxes)  # fmt: skip
        ax.set_axis_off()
        return
    x, _ = numeric_quantities(problem, q)
    J = x.J.full()[rows]
    tau = np.asarray(robot.torque_limits, dtype=float)
    gravity = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    try:
        draw_ellipse(ax, force_ellipsoid(J, tau), color="tab:purple", lw=1.8,
                     label="force ellipse (no gravity)")  # fmt: skip
        _outline(ax, force_polytope(J, tau, -tau, gravity).vertices, "tab:purple",
                 "force polytope (gravity held)")  # fmt: skip
    except DynmanipError as error:
        ax.text(0.5, 0.5, f"not drawn: {error}", ha="center", fontsize=6, wrap=True,
                transform=ax.transAxes)  # fmt: skip
    _finish(ax, "forces the torque box exerts at the point", "f", "N", axes)
