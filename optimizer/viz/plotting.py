"""Matplotlib drawings.

Ellipses, polygons and a stick figure of the robot (planar robots, or 2-D projections of spatial
ones).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..dynamics.ellipsoid import Ellipsoid
from ..model.points import AXES
from ..model.robot import Robot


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
    """A stick figure.

    A segment from each joint to its parent's joint and to each operational frame it carries;
    ``marker`` names a frame to mark with ⊗.
    """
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


def facet_edges(vertices: np.ndarray, triangles: np.ndarray) -> list[tuple[int, int]]:
    """The polytope's edges: triangle edges between two triangles of different facets.

    A facet triangulated for drawing has diagonals between coplanar triangles; they are left out.
    """
    normals = np.cross(vertices[triangles[:, 1]] - vertices[triangles[:, 0]],
                       vertices[triangles[:, 2]] - vertices[triangles[:, 0]])  # fmt: skip
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    sides: dict[tuple[int, int], list[int]] = {}
    for t, triangle in enumerate(triangles):
        for k in range(3):
            edge = tuple(sorted((int(triangle[k]), int(triangle[(k + 1) % 3]))))
            sides.setdefault(edge, []).append(t)
    return [
        edge
        for edge, faces in sides.items()
        if len(faces) != 2 or abs(float(normals[faces[0]] @ normals[faces[1]])) < 1 - 1e-9
    ]


def draw_scene(ax, scene) -> None:
    """A :class:`~optimizer.viz.scene.Scene` on a matplotlib 3-D axis.

    The robot's skeleton, the ellipsoid's surface, the polytope's edges and the direction arrow,
    with equal axes.
    """
    for a, b in scene.segments:
        ax.plot(*np.stack([a, b]).T, color="k", lw=2.5, solid_capstyle="round")
    joints = scene.segments.reshape(-1, 3)
    ax.scatter(*joints.T, s=14, color="white", edgecolors="k", depthshade=False, zorder=3)
    v, f = scene.ellipsoid_vertices, scene.ellipsoid_faces
    ax.plot_trisurf(*v.T, triangles=f, color="tab:orange", alpha=0.25, linewidth=0, shade=True)
    if scene.polytope_vertices is not None:
        pv, pf = scene.polytope_vertices, scene.polytope_faces
        for i, j in facet_edges(pv, pf):
            ax.plot(*pv[[i, j]].T, color="#1f4fd0", lw=0.9, zorder=5)
    if scene.arrow is not None:
        start, end = scene.arrow
        ax.quiver(*start, *(end - start), color="tab:red", lw=2, arrow_length_ratio=0.15)
    ax.scatter(*scene.point, s=40, color="tab:red", marker="x", depthshade=False)
    points = np.vstack(
        [joints, v] + ([scene.polytope_vertices] if scene.polytope_vertices is not None else [])
    )
    low, high = points.min(axis=0), points.max(axis=0)
    middle, half = (low + high) / 2, max((high - low).max() / 2, 1e-3)
    ax.set_xlim(middle[0] - half, middle[0] + half)
    ax.set_ylim(middle[1] - half, middle[1] + half)
    ax.set_zlim(middle[2] - half, middle[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
