"""What a 3-D picture of one state shows, as world-frame geometry (numpy only).

The robot as a skeleton, the ellipsoid (eq 31) and the exact polytope drawn at the point of
interest, and the direction arrow of length d (eq 33); the velocity and force ellipsoids and
polytopes beside them (:mod:`~optimizer.viz.family_scene`). :mod:`optimizer.app.view` puts it in a
browser scene (viser) and :func:`optimizer.viz.plotting.draw_scene` in a matplotlib 3-D picture.

Accelerations (m/s²) are drawn at the point (m) with one scale, ``scale`` metres per m/s²,
chosen so that the ellipsoid's largest radius is :data:`DRAWN_RADIUS` times the robot's size.
A point with two translational task axes (a planar task) is drawn in its plane; rotational task
axes are left out of the picture (the ellipsoid's shadow on the translational ones).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..dynamics.capability import exact_polytope
from ..dynamics.ellipsoid import state
from ..dynamics.snapshot import numbers
from ..dynamics.weighting import Weighting
from ..exceptions import DimensionError, DynmanipError
from ..model.points import AXES, COM, PointOfInterest
from ..model.robot import Robot
from ..validate import accepts
from .family_scene import family_geometry

#: The ellipsoid's largest radius as drawn, as a fraction of the robot's size.
DRAWN_RADIUS = 0.35


@dataclass(frozen=True)
class Scene:
    """World-frame geometry of one state (see the module docstring)."""

    q: np.ndarray
    segments: np.ndarray  # k × 2 × 3: the skeleton, joint to joint and joint to frame
    point: np.ndarray  # 3: the point of interest
    ellipsoid_vertices: np.ndarray  # n × 3
    ellipsoid_faces: np.ndarray  # f × 3 (indices)
    arrow: np.ndarray | None  # 2 × 3: from the ellipsoid's centre, length d along u
    polytope_vertices: np.ndarray | None  # n × 3 (or None: not defined here)
    polytope_faces: np.ndarray | None
    scale: float  # metres drawn per m/s²
    length: float | None  # d along the direction (m/s²)
    radii: np.ndarray  # the ellipsoid's semi-axes (m/s²), largest first
    #: The velocity and force families by name (:mod:`~optimizer.viz.family_scene`), those
    #: defined here, each at its own scale.
    families: dict = field(default_factory=dict)


def skeleton(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Segments from each joint to its parent joint and to each frame it carries (k × 2 × 3)."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    segments = []
    for j in range(1, model.njoints):
        parent = model.parents[j]
        if parent > 0 or (parent == 0 and not robot.has_floating_base):
            segments.append((data.oMi[parent].translation, data.oMi[j].translation))
    for frame in model.frames:
        joint = frame.parentJoint
        if joint > 0 and frame.type in (pin.FrameType.OP_FRAME, pin.FrameType.BODY):
            segments.append(
                (data.oMi[joint].translation, data.oMf[model.getFrameId(frame.name)].translation)
            )
    segments = np.array(segments, dtype=float).reshape(-1, 2, 3)
    return segments[np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1) > 1e-9]


def size_of(segments: np.ndarray) -> float:
    """The robot's size (m): its skeleton's largest extent, at least 0.1."""
    return float(max(np.ptp(segments.reshape(-1, 3), axis=0).max(), 0.1))


def _sphere(resolution: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A unit UV sphere: vertices (n × 3) and triangles (f × 3)."""
    theta = np.linspace(0, np.pi, resolution // 2 + 1)
    phi = np.linspace(0, 2 * np.pi, resolution, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    vertices = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(
        -1, 3
    )
    rows, cols = t.shape
    faces = []
    for i in range(rows - 1):
        for j in range(cols):
            a, b = i * cols + j, i * cols + (j + 1) % cols
            c, d = a + cols, b + cols
            faces += [(a, c, b), (b, c, d)]
    return vertices, np.array(faces)


def _hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Triangles of the convex hull of 3-D points, or ``None`` when it is flat."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return None
    return points, hull.simplices


def _embed(rows: list[int], values: np.ndarray) -> np.ndarray:
    """Task-space rows (the translational ones) as world x, y, z (zeros elsewhere)."""
    out = np.zeros((*values.shape[:-1], 3))
    for k, r in enumerate(rows):
        out[..., r] = values[..., k]
    return out


@accepts(robot=Robot, point=PointOfInterest, weighting=(Weighting, None))
def build_scene(
    robot: Robot,
    point: PointOfInterest,
    q,
    weighting: Weighting | None = None,
    direction=None,
    scale: float | None = None,
) -> Scene:
    """The :class:`Scene` of ``point`` at ``q``.

    ``scale`` fixed, e.g. along a path, or chosen from the robot's size. :class:`DimensionError` for
    a point with fewer than two translational task axes.

    Args:
        robot: the robot.
        point: the point of interest (two or three translational task axes).
        q: the configuration.
        weighting: the weighting, or ``None`` for :class:`TorqueBounds`.
        direction: the direction drawn with its d, or ``None``.
        scale: metres drawn per m/s², or ``None`` to choose it from the robot's size.

    Returns:
        The :class:`Scene`.

    Raises:
        DimensionError: a point with fewer than two translational task axes.
    """
    q = robot.check_configuration(q)[0]
    translational = [i for i, a in enumerate(point.axes) if AXES[a] < 3]
    if len(translational) < 2:
        raise DimensionError(
            "point: a picture needs two or three translational task axes (e.g. 'xyz' or 'xz')"
        )
    world_rows = [AXES[point.axes[i]] for i in translational]
    n = numbers(robot, point, q, None, weighting, direction, full=False)
    e = n.ellipsoid
    shadow = e.project(translational)
    segments = skeleton(robot, q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    if point.frame == COM:
        origin = pin.centerOfMass(robot.model, data, q).copy()
    else:
        origin = data.oMf[robot.model.getFrameId(point.frame)].translation.copy()
    if scale is None:
        scale = DRAWN_RADIUS * size_of(segments) / max(shadow.radii[0], 1e-12)
    sphere, faces = _sphere()
    radii, axes = shadow.radii, shadow.axes
    if len(translational) == 2:  # a planar task: an ellipse in its plane (a flat disc mesh)
        sphere = sphere[:, :2]  # the sphere pressed flat: a disc
    local = sphere @ (axes @ np.diag(radii)).T + shadow.center
    vertices = origin + scale * _embed(world_rows, local)
    arrow, length = None, None
    if direction is not None:
        u = np.asarray(direction, dtype=float)
        length = n.length
        tip = e.center + length * u / np.linalg.norm(u)
        ends = np.stack([e.center[translational], tip[translational]])
        arrow = origin + scale * _embed(world_rows, ends)
    poly_vertices = poly_faces = None
    if len(point.axes) in (2, 3) and len(translational) == len(point.axes):
        try:
            poly = exact_polytope(robot, point, q, weighting, n.Jp, e.center)
            drawn = origin + scale * _embed(world_rows, poly.vertices)
            if len(translational) == 2:
                n = len(drawn)
                poly_vertices, poly_faces = (
                    drawn,
                    np.array([(0, i, i + 1) for i in range(1, n - 1)]),
                )
            else:
                hull = _hull(drawn)
                if hull is not None:
                    poly_vertices, poly_faces = hull
        except DynmanipError:
            pass  # a flat polytope: drawn without it
    quantities = state(robot, point, q).quantities
    J = quantities.J.full()[translational]

    def place(values, scale_of):
        return origin + scale_of * _embed(world_rows, values)

    families = family_geometry(robot, J, quantities.Jc.full(), q, place,
                               DRAWN_RADIUS * size_of(segments), _sphere())  # fmt: skip
    return Scene(
        q=q,
        segments=segments,
        point=origin,
        ellipsoid_vertices=vertices,
        ellipsoid_faces=faces,
        arrow=arrow,
        polytope_vertices=poly_vertices,
        polytope_faces=poly_faces,
        scale=float(scale),
        length=length,
        radii=shadow.radii,
        families=families,
    )
