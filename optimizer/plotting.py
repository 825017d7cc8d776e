"""Matplotlib drawings: ellipses, polygons and a stick figure of the robot (planar robots, or 2-D
projections of spatial ones)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .ellipsoid import Ellipsoid
from .robot import AXES, Robot


def convex_intersection(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Intersection of two convex counter-clockwise polygons (Sutherland–Hodgman clipping)."""
    output = np.asarray(subject, dtype=float)
    clip = np.asarray(clip, dtype=float)
    for a, b in zip(clip, np.roll(clip, -1, axis=0), strict=True):
        edge = b - a
        if output.size == 0:
            break

        def inside(p, a=a, edge=edge):
            return edge[0] * (p[1] - a[1]) - edge[1] * (p[0] - a[0]) >= 0

        points, result = output, []
        for p, r in zip(points, np.roll(points, -1, axis=0), strict=True):
            if inside(p):
                result.append(p)
            if inside(p) != inside(r):
                d = r - p
                t = (edge[0] * (a[1] - p[1]) - edge[1] * (a[0] - p[0])) / (
                    edge[0] * d[1] - edge[1] * d[0]
                )
                result.append(p + t * d)
        output = np.array(result)
    return output


def draw_ellipse(ax, e: Ellipsoid, **style) -> None:
    """The boundary of a 2-D ellipse (project a 3-D one with :meth:`Ellipsoid.project`)."""
    points = e.boundary()
    ax.plot(points[:, 0], points[:, 1], **style)


def draw_region(ax, points: np.ndarray, **style) -> None:
    """A filled polygon."""
    ax.fill(points[:, 0], points[:, 1], **style)


def draw_direction(ax, origin: Sequence[float], u: Sequence[float], length: float, **style):
    """An arrow along ``u`` (nothing when ``u`` has no component in the drawn plane)."""
    norm = np.linalg.norm(u)
    if norm < 1e-12:
        return
    u = np.asarray(u, dtype=float) / norm
    ax.annotate(
        "",
        xy=np.asarray(origin) + length * u,
        xytext=origin,
        annotation_clip=False,
        arrowprops={"arrowstyle": "->", **style},
    )


def draw_robot(ax, robot: Robot, q: Sequence[float], axes: str = "xy", marker=None) -> None:
    """A stick figure: a segment from each joint to its parent's joint and to each operational
    frame it carries; ``marker`` names a frame to mark with ⊗."""
    rows = [AXES[a] for a in axes]
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    for j in range(2, model.njoints):
        parent = model.parents[j]
        if parent == 0:
            continue
        a = data.oMi[parent].translation[rows]
        b = data.oMi[j].translation[rows]
        ax.plot([a[0], b[0]], [a[1], b[1]], "k-", lw=2)
    for frame in model.frames:
        if frame.type == pin.FrameType.OP_FRAME and frame.parentJoint > 0:
            a = data.oMi[frame.parentJoint].translation[rows]
            b = data.oMf[model.getFrameId(frame.name)].translation[rows]
            ax.plot([a[0], b[0]], [a[1], b[1]], "k-", lw=2)
    for j in range(1, model.njoints):
        p = data.oMi[j].translation[rows]
        ax.plot(p[0], p[1], "o", color="white", mec="k", ms=4, zorder=3)
    if marker is not None:
        p = data.oMf[model.getFrameId(marker)].translation[rows]
        ax.plot(p[0], p[1], "x", color="k", ms=7, zorder=4)
        ax.plot(p[0], p[1], "o", mfc="none", mec="k", ms=9, zorder=4)
    ax.set_aspect("equal")
