"""The pictures the CLI writes with ``--png``.

An optimum drawn in 2-D (a planar task: the ellipse and a stick figure) or in 3-D (a spatial point:
:func:`~optimizer.plotting.draw_scene`).
"""

from __future__ import annotations

import numpy as np


def plot_result(problem, q, path) -> None:
    """The picture ``--png`` writes.

    The ellipsoid and the robot at ``q`` (a 3-D picture for a spatial point, the ellipse and a stick
    figure in a plane otherwise).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if sum(a in "xyz" for a in problem.point.axes) == 3:  # a spatial point: a 3-D picture
        _plot_spatial(problem, q, path, plt)
        return

    from ..dynamics.ellipsoid import ellipsoid, state
    from .plotting import draw_direction, draw_ellipse, draw_robot

    # The drawing plane: the two translational task axes the first direction uses most.
    translational = [a for a in problem.point.axes if a in "xyz"] or ["x", "y"]
    if len(translational) > 2 and problem.objective.directions:
        u = dict(zip(problem.point.axes, problem.objective.directions[0], strict=True))
        translational = sorted(sorted(translational, key=lambda a: -abs(u[a]))[:2])
    axes = "".join(translational[:2])
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4.5))
    e = ellipsoid(state(problem.robot, problem.point, q), problem.weighting)
    rows = [problem.point.axes.index(a) for a in axes]
    draw_ellipse(left, e.project(rows), color="k")
    for u in problem.objective.directions:  # an arrow of length d (eq 33) along each direction
        draw_direction(left, e.center[rows], np.array(u)[rows], e.length(u), color="tab:blue")
    left.set_aspect("equal")
    left.set_title("ellipsoid (task-acceleration space)")
    left.set_xlabel(f"p̈{axes[0]} (m/s²)")
    left.set_ylabel(f"p̈{axes[1]} (m/s²)")
    marker = problem.point.frame if problem.point.frame != "com" else None
    draw_robot(right, problem.robot, q, axes=axes, marker=marker)
    right.set_title(f"optimal configuration ({axes} plane)")
    right.set_xlabel(f"{axes[0]} (m)")
    right.set_ylabel(f"{axes[1]} (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_spatial(problem, q, path, plt) -> None:
    from .plotting import draw_scene
    from .scene import build_scene

    u = problem.objective.directions[0] if problem.objective.directions else None
    scene = build_scene(problem.robot, problem.point, q, problem.weighting, u)
    fig = plt.figure(figsize=(7, 6.5))
    ax = fig.add_subplot(projection="3d")
    draw_scene(ax, scene)
    along = f"d = {scene.length:.4g} m/s² along {np.round(u, 3).tolist()}, " if u else ""
    ax.set_title(
        f"{problem.point.frame} at the optimum: {along}\nellipsoid (orange), polytope (blue), "
        f"arrow (red) drawn at 1 m per {1 / scene.scale:.3g} m/s²"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
