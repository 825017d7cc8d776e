"""The metrics report at one configuration, as plain data (numpy arrays and numbers).

The ellipsoid (eq 31), its radii, axes and volume, and along a direction d (eq 33), s (eq 35), the
minimum torques (eqs 15–16) and the exact polytope. Shared by the CLI and the service.

A quantity that is not defined at this state (a direction off a flat ellipsoid, a flat polytope)
is ``None`` beside ``<name>_status`` saying why: never NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..exceptions import DimensionError, DynmanipError
from ..model.points import PointOfInterest
from ..model.robot import Robot
from .polytope import acceleration_polytope
from .snapshot import numbers
from .weighting import Weighting, torque_box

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
    if polytope:
        _polytope(out, robot, point, n.Jp, e.center, torque_box(robot, weighting))
    return out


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


def _polytope(out: dict, robot: Robot, point: PointOfInterest, Jp, center, limits) -> None:
    if len(point.axes) not in (2, 3):
        raise DimensionError("polytope: give a point with 2 or 3 task axes (e.g. 'xy')")

    def zonotope() -> dict:
        poly = acceleration_polytope(Jp, limits, center)
        return {"vertices": poly.vertices, "normals": poly.normals, "offsets": poly.offsets}

    _defined(out, "polytope", zonotope)
