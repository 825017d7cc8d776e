"""The metrics report at one configuration, as plain data (numpy arrays and numbers).

The ellipsoid (eq 31), its radii, axes and volume, and along a direction d (eq 33), s (eq 35), the
minimum torques (eqs 15–16), the capability c(q, u) (eq F3), the exact polytope (the torque box's
zonotope, or with friction contacts eq F2's polytope) and the kinematic family's indices
(Yoshikawa's, σ_min, σ_min/σ_max and Asada's, contacts held). Shared by the CLI and the service.

A quantity that is not defined at this state (a direction off a flat ellipsoid, a flat polytope)
is ``None`` beside ``<name>_status`` saying why: never NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..exceptions import DimensionError, DynmanipError
from ..model.points import PointOfInterest
from ..model.robot import Robot
from .capability import FeasibleAccelerations, capability, exact_polytope
from .eigen import INDEX_SHAPES, eigen_index
from .ellipsoid import state
from .kinematic import gram_eigenvalues
from .snapshot import numbers
from .weighting import Weighting

__all__ = ["metrics_report"]


def _defined(out: dict, key: str, compute: Callable[[], dict]) -> None:
    try:
        out[key] = compute()
    except DynmanipError as error:
        out[key] = None
        out[f"{key}_status"] = f"not defined: {error}"


def metrics_report(
    robot: Robot,
    point: PointOfInterest,
    q: Sequence[float],
    v: Sequence[float] | None = None,
    weighting: Weighting | None = None,
    direction: Sequence[float] | None = None,
    polytope: bool = False,
) -> dict:
    """The report at ``(q, v)`` for ``weighting`` (default eq 18's)."""
    n = numbers(robot, point, q, v, weighting, direction, full=direction is not None)
    e = n.ellipsoid
    out = _ellipsoid_fields(robot.check_configuration(q, v)[0], e)
    if direction is not None:
        out["length"], out["projection"] = n.length, n.projection
        if n.tau is None:
            out["minimum_torques"] = None
            out["minimum_torques_status"] = n.undefined["tau"]
        else:
            out["minimum_torques"] = {
                "tau": n.tau,
                "norm": n.tau_norm,
                "qdd": n.qdd,
                "norm_Minv": n.tau_norm_Minv,
            }
        _defined(out, "capability", lambda: _capability(robot, point, q, v, weighting, direction))
    if polytope:
        _polytope(out, robot, point, q, v, weighting, n.Jp, e.center)
    _defined(out, "indices", lambda: _indices(robot, point, q))
    return out


def _indices(robot: Robot, point: PointOfInterest, q) -> dict:
    """The kinematic family's indices at ``q`` (contacts held), by SVD (module kinematic)."""
    x = state(robot, point, q).quantities
    J, Jc = x.J.full(), x.Jc.full()
    eig = {inertial: gram_eigenvalues(J, Jc, x.M.full() if inertial else None)
           for inertial in (False, True)}  # fmt: skip
    return {name: float(eigen_index(eig[shape.inertial], shape.ratio, shape.power))
            for name, shape in INDEX_SHAPES.items()}  # fmt: skip


def _capability(robot, point, q, v, weighting, direction) -> dict:
    c = capability(state(robot, point, q, v), direction, weighting)
    if c.status != "optimal":
        raise DimensionError(
            "the stance cannot be held within the limits (the feasible set is empty)"
            if c.status == "empty"
            else "no acceleration along the direction is feasible (the line misses the set)"
        )
    return {"value": c.value, "torques": c.torques, "reactions": c.reactions}


def _ellipsoid_fields(q, e) -> dict:
    return {
        "q": q,
        "A": e.A,
        "center": e.center,
        "radii": e.radii,
        "axes": e.axes,
        "volume": e.volume,
        "singular": e.singular,
    }


def _polytope(out: dict, robot: Robot, point: PointOfInterest, q, v, weighting, Jp, center) -> None:
    if len(point.axes) not in (2, 3):
        raise DimensionError("polytope: give a point with 2 or 3 task axes (e.g. 'xy')")

    def exact() -> dict:
        P = exact_polytope(robot, point, q, weighting, Jp, center, v)
        fields = {"vertices": P.vertices, "normals": P.normals, "offsets": P.offsets}
        if isinstance(P, FeasibleAccelerations):  # under friction cones, exact to its tolerance
            fields.update(tolerance=P.tolerance, friction=True)
        return fields

    _defined(out, "polytope", exact)
