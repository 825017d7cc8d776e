"""The metrics report at one configuration, as plain data (numpy arrays and numbers): the
ellipsoid (eq 31), its radii, axes and volume, and along a direction d (eq 33), s (eq 35), the
minimum torques (eqs 15–16) and the exact polytope. Shared by the CLI and the service.

A quantity that is not defined at this state (a direction off a flat ellipsoid, a flat polytope)
is ``None`` beside ``<name>_status`` saying why: never NaN."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..exceptions import DimensionError, DynmanipError
from ..model.points import PointOfInterest
from ..model.robot import Robot
from .ellipsoid import ellipsoid, minimum_torques, state
from .polytope import acceleration_polytope
from .snapshot import snapshot
from .weighting import AccelerationBounds, Weighting, identity_weighting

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
    fast = None
    if isinstance(robot, Robot):  # else the numeric path raises the typed error
        q, v = robot.check_configuration(q, v)
        fast = snapshot(robot, point, q, v, weighting, direction)
    if fast is None:
        return _numeric_report(robot, point, q, v, weighting, direction, polytope)
    e = fast.ellipsoid
    out = _ellipsoid_fields(q, e)
    if direction is not None:
        out["length"], out["projection"] = fast.length, fast.projection
        out["minimum_torques"] = {
            "tau": fast.tau,
            "norm": fast.tau_norm,
            "qdd": fast.qdd,
            "norm_Minv": fast.tau_norm_Minv,
        }
    if polytope:
        _polytope(out, robot, point, fast.Jp, e.center)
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


def _polytope(out: dict, robot: Robot, point: PointOfInterest, Jp, center) -> None:
    if len(point.axes) not in (2, 3):
        raise DimensionError("polytope: give a point with 2 or 3 task axes (e.g. 'xy')")

    def zonotope() -> dict:
        poly = acceleration_polytope(Jp, robot.torque_limits, center)
        return {"vertices": poly.vertices, "normals": poly.normals, "offsets": poly.offsets}

    _defined(out, "polytope", zonotope)


def _numeric_report(robot, point, q, v, weighting, direction, polytope) -> dict:
    """The report by the numeric path (held contacts, flat ellipsoids: see
    :mod:`optimizer.snapshot`)."""
    s = state(robot, point, q, v)
    e = ellipsoid(s, weighting)
    out = _ellipsoid_fields(s.q, e)
    if direction is not None:
        u = direction
        out["length"] = e.length(u)
        out["projection"] = e.projection(u)

        def torques() -> dict:
            plain = minimum_torques(s, u, identity_weighting(robot))
            return {"tau": plain.torques, "norm": plain.norm, "qdd": plain.joint_accelerations}

        _defined(out, "minimum_torques", torques)
        if out["minimum_torques"] is not None:
            try:
                norm = minimum_torques(s, u, AccelerationBounds()).norm
            except DynmanipError:
                norm = None  # Jqᵀ M Jq singular (contacts), or u off a flat ellipsoid
            out["minimum_torques"]["norm_Minv"] = norm
    if polytope:
        _polytope(out, robot, point, s.mapping.Jp.full(), e.center)
    return out
