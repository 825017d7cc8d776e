"""The velocity and force members of the family as world-frame geometry, for the 3-D view.

Each family is drawn at the point of interest like the acceleration ellipsoid (:mod:`.scene`),
at a scale of its own (its largest extent drawn :data:`~optimizer.viz.scene.DRAWN_RADIUS` times
the robot's size), on the point's translational task axes:

- ``velocity``: the ellipsoid of ``J q̇`` under the model's joint-velocity limits (unit limits
  where it gives none), contacts held, and without contacts the exact polytope (m/s);
- ``force``: the ellipsoid and the exact polytope (gravity held) of the forces the torque box
  exerts at the point, for a robot whose every joint is actuated and that holds no contact (N).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..dynamics.ellipsoid import Ellipsoid
from ..dynamics.force_polytope import force_polytope
from ..dynamics.kinematic import (
    force_ellipsoid,
    model_velocity_limits,
    takes_force_family,
    velocity_ellipsoid,
)
from ..dynamics.polytope import velocity_polytope
from ..exceptions import DynmanipError

__all__ = ["Family", "family_geometry"]


@dataclass(frozen=True)
class Family:
    """One family's drawn ellipsoid and polytope (world frame) and what they show.

    Attributes:
        unit: the unit of its radii.
        ellipsoid_vertices: the ellipsoid's mesh vertices (n × 3).
        ellipsoid_faces: its triangles (f × 3).
        polytope_vertices: the polytope's drawn vertices, or ``None`` (not defined or not drawn).
        polytope_faces: its triangles, or ``None``.
        scale: metres drawn per unit.
        radii: the ellipsoid's semi-axes, largest first (in :attr:`unit`).
        bounds: what bounds it, in words.
    """

    unit: str
    ellipsoid_vertices: np.ndarray
    ellipsoid_faces: np.ndarray
    polytope_vertices: np.ndarray | None
    polytope_faces: np.ndarray | None
    scale: float
    radii: np.ndarray
    bounds: str


def _drawn(mesh, e: Ellipsoid, vertices, draw) -> tuple:
    """The ellipsoid's mesh and the polytope's, through ``draw`` (task values → world points)."""
    sphere, faces = mesh
    local = sphere[:, : e.dimension] @ (e.axes @ np.diag(e.radii)).T
    ellipsoid = draw(local)
    if vertices is None:
        return ellipsoid, faces, None, None
    points = draw(vertices)
    if e.dimension == 2:
        fan = np.array([(0, i, i + 1) for i in range(1, len(points) - 1)])
        return ellipsoid, faces, points, fan
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ellipsoid, faces, points, ConvexHull(vertices).simplices
    except (QhullError, ValueError):
        return ellipsoid, faces, None, None


def family_geometry(robot, J: np.ndarray, Jc: np.ndarray, q, place, drawn: float, mesh) -> dict:
    """The ``velocity`` and ``force`` :class:`Family` s of the point (those defined at ``q``).

    Args:
        robot: the robot.
        J: the point's translational task rows of its Jacobian (2 or 3 × nv).
        Jc: the held contacts' Jacobian (0 rows without contacts).
        q: the configuration.
        place: ``(values, scale) -> world points`` (the point's origin and its task axes).
        drawn: the length (m) a family's largest extent is drawn at.
        mesh: the unit sphere's ``(vertices, faces)``.

    Returns:
        Each family by name.
    """
    out = {}
    limits, words = model_velocity_limits(robot)
    try:
        e = velocity_ellipsoid(J, limits, contacts=Jc if Jc.shape[0] else None)
        polytope = None if Jc.shape[0] else velocity_polytope(J, limits).vertices
        out["velocity"] = _family(e, polytope, place, drawn, mesh, "m/s", words)
    except DynmanipError:
        pass
    if takes_force_family(robot):
        tau = np.asarray(robot.torque_limits, dtype=float)
        gravity = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
        try:
            e = force_ellipsoid(J, tau)
            polytope = force_polytope(J, tau, -tau, gravity).vertices
            out["force"] = _family(e, polytope, place, drawn, mesh, "N",
                                   "the torque box, gravity held")  # fmt: skip
        except DynmanipError:
            pass
    return out


def _family(e: Ellipsoid, polytope, place, drawn: float, mesh, unit: str, words: str) -> Family:
    reach = max(e.radii[0], np.abs(polytope).max() if polytope is not None else 0.0, 1e-12)
    scale = drawn / reach

    def draw(values):
        return place(values, scale)

    ev, ef, pv, pf = _drawn(mesh, e, polytope, draw)
    return Family(unit, ev, ef, pv, pf, float(scale), e.radii, words)
