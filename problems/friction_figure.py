"""An extension of the paper's Fig 1: the planar quadruped's feet on friction cones.

Fig 1's six postures, each with the eq-18 ellipse (black), the bilateral eq-30 region (the torque
box's zonotope, light gray: the feet may pull) and the exact feasible accelerations when the feet
can only push within a friction cone, for μ = 1.0, 0.6 and 0.3 (eq F2,
:func:`optimizer.feasible_accelerations`). As in Fig 1 there is no gravity, so the cones bound
the direction of the feet's forces, not their size: the friction polytopes nest inside the
bilateral region and shrink as μ does.
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from optimizer import Contact, TorqueBounds, acceleration_polytope, ellipsoid, state
from optimizer import feasible_accelerations as exact_polytope
from optimizer.viz.plotting import draw_ellipse, draw_region, draw_robot

from .robots import FIG1_CONFIGURATIONS, planar_quadruped, quadruped_configuration

__all__ = ["FRICTION_COEFFICIENTS", "figure_friction"]

#: The friction coefficients drawn, and their colours (outer to inner).
FRICTION_COEFFICIENTS = (1.0, 0.6, 0.3)
COLORS = ("tab:green", "tab:orange", "tab:red")


def _panel(ax, q) -> None:
    bilateral = planar_quadruped()
    point = bilateral.point("middle", "xy")
    s = state(bilateral, point, q)
    black = ellipsoid(s, TorqueBounds())
    zonotope = acceleration_polytope(s.mapping.Jp.full(), bilateral.torque_limits, black.center)
    draw_region(ax, zonotope.vertices, color="0.85", zorder=0)
    for mu, color in zip(FRICTION_COEFFICIENTS, COLORS, strict=True):
        robot = bilateral.with_contacts(
            [Contact.planar(f"foot_{side}", mu=mu) for side in ("left", "right")]
        )
        P = exact_polytope(state(robot, robot.point("middle", "xy"), q))
        if P.empty:
            continue
        draw_region(ax, P.vertices, color=color, alpha=0.35, zorder=1)
        closed = np.vstack([P.vertices, P.vertices[:1]])
        ax.plot(*closed.T, color=color, lw=1.0, zorder=2)
    draw_ellipse(ax, black, color="k", lw=1.2, zorder=3)
    inset = ax.inset_axes([0.0, 0.0, 0.36, 0.36])
    draw_robot(inset, bilateral, q, marker="middle")
    inset.margins(0.25)
    inset.axis("off")


def figure_friction(path) -> pathlib.Path:
    """The figure (module docstring) at ``path`` (.png at 200 dpi, .svg, .pdf)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(3, 2, figsize=(7, 9.6), sharex=True, sharey=True)
    for ax, (hip, knee, knees) in zip(axes.ravel(), FIG1_CONFIGURATIONS, strict=True):
        _panel(ax, quadruped_configuration(hip, knee, knees))
        ax.set_title(f"hip {hip:.0f}°, knee {knee:.0f}°", fontsize=9)
        ax.set_aspect("equal")
    for ax in axes.ravel():
        ax.set_xlabel("p̈x (m/s²)", fontsize=8)
        ax.set_ylabel("p̈y (m/s²)", fontsize=8)
        ax.label_outer()
    handles = [
        Line2D([], [], color="k", lw=1.5, label="bounded torques, eq 18"),
        Patch(color="0.85", label="bilateral contacts (eq 30): feet may pull"),
        *[
            Patch(color=color, alpha=0.6, label=f"friction cones, μ = {mu}: feet only push")
            for mu, color in zip(FRICTION_COEFFICIENTS, COLORS, strict=True)
        ],
    ]
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle("Fig 1 with friction: the exact feasible accelerations of the middle link",
                 fontsize=10)  # fmt: skip
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=200)
    plt.close(fig)
    return path
