"""The pictures the CLI writes with ``--png``, at :data:`DPI` (or as SVG or PDF by the suffix).

An optimum drawn in 2-D (a planar task: the acceleration ellipse, the exact polytope and the
direction, the velocity and force ellipses and polytopes, each in its own units, and a stick
figure) or in 3-D (a spatial point: :func:`~optimizer.viz.plotting.draw_scene`), its
title giving d along the direction; and a tracked path (:func:`plot_path`): the point's path with
the ellipsoids at a few steps, and d along the path.
"""

from __future__ import annotations

import numpy as np

#: Resolution of the PNG pictures (dots per inch).
DPI = 200


def plot_result(problem, q, path, title: str = "optimal configuration") -> None:
    """The picture ``--png`` writes (``title`` names the configuration drawn).

    The ellipsoid and the robot at ``q`` (a 3-D picture for a spatial point, the ellipse and a stick
    figure in a plane otherwise).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    q = np.asarray(q, dtype=float)
    if sum(a in "xyz" for a in problem.point.axes) == 3:  # a spatial point: a 3-D picture
        _plot_spatial(problem, q, path, plt)
        return

    from .family_picture import draw_force, draw_velocity
    from .plotting import draw_robot

    # The drawing plane: the two translational task axes the first direction uses most.
    translational = [a for a in problem.point.axes if a in "xyz"] or ["x", "y"]
    if len(translational) > 2 and problem.objective.directions:
        u = dict(zip(problem.point.axes, problem.objective.directions[0], strict=True))
        translational = sorted(sorted(translational, key=lambda a: -abs(u[a]))[:2])
    axes = "".join(translational[:2])
    rows = [problem.point.axes.index(a) for a in axes]
    fig, panels = plt.subplots(2, 2, figsize=(9, 9))
    _draw_acceleration(panels[0, 0], problem, q, rows, axes)
    draw_velocity(panels[0, 1], problem, q, rows, axes)
    draw_force(panels[1, 0], problem, q, rows, axes)
    marker = problem.point.frame if problem.point.frame != "com" else None
    draw_robot(panels[1, 1], problem.robot, q, axes=axes, marker=marker)
    panels[1, 1].set_title(f"{title} ({axes} plane)")
    panels[1, 1].set_xlabel(f"{axes[0]} (m)")
    panels[1, 1].set_ylabel(f"{axes[1]} (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _draw_acceleration(ax, problem, q, rows: list[int], axes: str) -> None:
    """The acceleration ellipse (eq 31), the exact polytope and d along each direction."""
    from ..dynamics.ellipsoid import ellipsoid, state
    from .plotting import draw_direction, draw_ellipse

    e = ellipsoid(state(problem.robot, problem.point, q), problem.weighting)
    draw_ellipse(ax, e.project(rows), color="tab:orange", lw=1.8, label="ellipsoid (eq 31)")
    polygon = _polygon(problem, q, rows, e.center[rows])
    if polygon is not None:
        ax.fill(*polygon.T, color="tab:blue", alpha=0.15, label="exact polytope")
        ax.plot(*np.vstack([polygon, polygon[:1]]).T, color="tab:blue", lw=1)
    lengths = []
    for u in problem.objective.directions:  # an arrow of length d (eq 33) along each direction
        lengths.append(e.length(u))
        draw_direction(ax, e.center[rows], np.array(u)[rows], lengths[-1], color="tab:red")
    ax.set_aspect("equal")
    ax.legend(loc="lower right", fontsize=7)
    pairs = zip(lengths, problem.objective.directions, strict=True)
    along = "; ".join(f"d = {d:.4g} m/s² along {np.round(u, 3).tolist()}" for d, u in pairs)
    ax.set_title(along or "accelerations (the ellipsoid, eq 31)", fontsize=9)
    ax.set_xlabel(f"p̈{axes[0]} (m/s²)")
    ax.set_ylabel(f"p̈{axes[1]} (m/s²)")


def _polygon(problem, q, rows, center) -> np.ndarray | None:
    """The exact polytope's vertices in the drawing plane (``None`` where it is flat)."""
    from scipy.spatial import ConvexHull

    from ..dynamics.capability import exact_polytope
    from ..dynamics.ellipsoid import state
    from ..dynamics.quantities import to_numpy
    from ..exceptions import DynmanipError

    Jp = to_numpy(state(problem.robot, problem.point, q).mapping.Jp)[rows]
    try:
        vertices = exact_polytope(problem.robot, problem.point, q, problem.weighting, Jp,
                                  center).vertices  # fmt: skip
    except DynmanipError:
        return None
    if vertices.shape[1] != len(rows):  # eq F2's polytope of the point: its shadow on the plane
        vertices = vertices[:, rows]
        vertices = vertices[ConvexHull(vertices).vertices]
    return vertices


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
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


#: Steps of a path drawn with their ellipsoid.
PATH_ELLIPSOIDS = 5


def plot_path(problem, configurations, path) -> None:
    """The picture of a tracked path.

    Left: the point's path in the plane it moves in most (its two translational task axes of
    largest extent), the ellipsoid at :data:`PATH_ELLIPSOIDS` steps (drawn at one scale) and the
    robot at the first and the last step. Right: d along the direction at every step.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    from .plotting import draw_robot
    from .scene import build_scene

    u = problem.objective.directions[0] if problem.objective.directions else None
    first = build_scene(problem.robot, problem.point, configurations[0], problem.weighting, u)
    scenes = [first] + [
        build_scene(problem.robot, problem.point, q, problem.weighting, u, scale=first.scale)
        for q in configurations[1:]
    ]
    points = np.array([s.point for s in scenes])
    extent = points.max(axis=0) - points.min(axis=0)
    translational = [i for i, a in enumerate("xyz") if a in problem.point.axes]
    plane = sorted(sorted(translational, key=lambda i: -extent[i])[:2])
    axes = "".join("xyz"[i] for i in plane)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.5))
    for q, shade in ((configurations[0], "0.75"), (configurations[-1], "0.35")):
        drawn = len(left.lines)
        draw_robot(left, problem.robot, q, axes=axes)
        for line in left.lines[drawn:]:  # this configuration's links and joints
            line.set_color(shade)
    picks = np.unique(np.linspace(0, len(scenes) - 1, PATH_ELLIPSOIDS).round().astype(int))
    for i in picks:
        outline = _outline(scenes[i].ellipsoid_vertices[:, plane])
        left.fill(*outline.T, color="tab:orange", alpha=0.25, lw=0)
        left.plot(*np.vstack([outline, outline[:1]]).T, color="tab:orange", lw=1)
    left.plot(*points[:, plane].T, "-o", color="tab:red", ms=2.5, lw=1.2, label="the point's path")
    left.set_aspect("equal")
    left.legend(loc="best", fontsize=7)
    left.set_xlabel(f"{axes[0]} (m)")
    left.set_ylabel(f"{axes[1]} (m)")
    left.set_title(f"{len(scenes)} steps; ellipsoids at steps "
                   f"{', '.join(str(i + 1) for i in picks)} (1 m per {1 / first.scale:.3g} m/s²)",
                   fontsize=9)  # fmt: skip
    lengths = [s.length if s.length is not None else np.nan for s in scenes]
    steps = np.arange(1, len(scenes) + 1)
    right.plot(steps, lengths, "-o", ms=3, color="tab:blue")
    right.set_xlabel("step")
    right.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    right.set_ylabel("d (m/s²)")
    along = f" along {np.round(u, 3).tolist()}" if u is not None else ""
    right.set_title(f"d{along}: {np.nanmin(lengths):.4g} to {np.nanmax(lengths):.4g} m/s²",
                    fontsize=9)  # fmt: skip
    right.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _outline(points: np.ndarray) -> np.ndarray:
    """The convex outline of 2-D ``points`` (a projected ellipsoid), counter-clockwise."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        return points[ConvexHull(points).vertices]
    except QhullError:  # a flat ellipsoid: its extent as a segment
        along = points[:, 0] + points[:, 1]
        return points[[np.argmin(along), np.argmax(along)]]
