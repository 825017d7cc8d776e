"""The report's quantities at one configuration.

:func:`numbers`, in one CasADi call where it applies (:func:`snapshot`), else by the numeric path.
Every caller (the objective's value, the report, the scene) takes them from :func:`numbers`.

The numeric path (:func:`~optimizer.dynamics.ellipsoid.state` and friends) evaluates each equation
on ``casadi.DM`` numbers, one Python call per matrix product (1.5–2.5 ms for a report). Here the
same equations (eqs 1–17, 22, 31, 15–16) are written once on symbols, as one Function of
``(q, v, u)`` per robot, point and weighting (built on first use, kept in a bounded cache), and
evaluated in a single call (30–50 µs). It covers the regular case only: a robot without held
contacts, whose ellipsoids are not flat and whose numbers are finite. Elsewhere :func:`snapshot`
returns ``None`` and the numeric path, with its singular-state handling and its typed errors,
takes over.
"""

from __future__ import annotations

from dataclasses import dataclass, field, is_dataclass

import casadi as ca
import numpy as np

from ..caching import LRU, cache_size
from ..exceptions import DynmanipError
from ..model.points import PointOfInterest
from ..model.robot import Robot
from . import metrics
from .ellipsoid import (
    Ellipsoid,
    ellipsoid,
    ill_conditioned,
    minimum_torques,
    state,
    unit_direction,
)
from .mapping import torque_mapping
from .quantities import evaluate
from .weighting import (
    AccelerationBounds,
    TorqueBounds,
    Weighting,
    identity_weighting,
    weighting_key,
)

#: One-call report Functions kept (by robot, point and weighting; least recently used dropped):
#: ``$DYNMANIP_REPORT_CACHE``.
CACHE_SIZE = 32
_functions: LRU = LRU(cache_size("DYNMANIP_REPORT_CACHE", CACHE_SIZE))


@dataclass(frozen=True)
class Snapshot:
    """The report's numbers at one state.

    The ellipsoid of the requested weighting with its volume (§4), length d (eq 33) and projection s
    (eq 35) along ``u``; d along ``u`` for eqs 18 (``d1``) and 22 (``d2``); the point's position and
    ``Jp``; the minimum torques along ``u`` for ``Wτ = I`` (τ, its norm, q̈, eq 15) and their
    ``M⁻¹`` norm (Table 2's ‖τ‖_M⁻¹).
    """

    ellipsoid: Ellipsoid
    volume: float
    length: float
    projection: float
    d1: float | None
    d2: float | None
    position: np.ndarray
    Jp: np.ndarray
    tau: np.ndarray | None
    tau_norm: float | None
    qdd: np.ndarray | None
    tau_norm_Minv: float | None  # noqa: N815 - the paper's name
    #: Why a quantity is ``None`` (by field name): it is not defined at this state.
    undefined: dict = field(default_factory=dict)


def report_function(robot: Robot, point: PointOfInterest, weighting: Weighting) -> ca.Function:
    """The report's quantities on symbols, for a robot without held contacts.

    ``(q, v, u) -> (A, center, position, Jp, A1, A2, w, d, s, d1, d2, τ, ‖τ‖, q̈, ‖τ‖_M⁻¹)`` on
    symbols, for a robot without held contacts (``u`` a unit direction).
    """
    q, v = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv)
    u = ca.SX.sym("u", len(point.axes))
    x = evaluate(robot, point, q, v)
    m = torque_mapping(x)
    A = weighting.manipulability_matrix(robot, x, m)
    A1 = TorqueBounds().manipulability_matrix(robot, x, m)
    acceleration = AccelerationBounds()
    A2 = acceleration.manipulability_matrix(robot, x, m)
    identity = identity_weighting(robot).torque_weight_inverse(robot, x, m)
    tau = metrics.minimum_torques(m.Jp, identity, u)
    Wacc_inv = acceleration.torque_weight_inverse(robot, x, m)
    tau_acc = metrics.minimum_torques(m.Jp, Wacc_inv, u)
    norm_acc = ca.sqrt(ca.dot(tau_acc, ca.solve(Wacc_inv, tau_acc)))
    scalars = [
        metrics.volume(A),
        metrics.length(A, u),
        metrics.projection(A, u),
        metrics.length(A1, u),
        metrics.length(A2, u),
    ]
    torques = [tau, ca.norm_2(tau), ca.mtimes(m.Jq, tau), norm_acc]
    outputs = [A, m.pdd_vg, x.position, m.Jp, A1, A2, *scalars, *torques]
    return ca.Function("report", [q, v, u], outputs)


def _flat(report: ca.Function) -> tuple[ca.Function, list[tuple[int, int]]]:
    """``report`` with its inputs and outputs stacked into one vector each.

    One conversion per call instead of one per matrix, and the outputs' shapes.
    """
    z = ca.SX.sym("z", sum(report.numel_in(i) for i in range(report.n_in())))
    parts, start = [], 0
    for i in range(report.n_in()):
        parts.append(z[start : start + report.numel_in(i)])
        start += report.numel_in(i)
    outputs = report(*parts)
    shapes = [report.size_out(i) for i in range(report.n_out())]
    return ca.Function("report_flat", [z], [ca.vertcat(*(ca.vec(y) for y in outputs))]), shapes


def _function(robot: Robot, point: PointOfInterest, weighting: Weighting):
    if not is_dataclass(weighting):  # a weighting of the user's own: no fast path
        return None
    robot.point(point.frame, point.axes)  # the frame exists in this robot
    key = (robot.key, point.frame, tuple(point.axes), weighting_key(weighting))
    return _functions.get(key, lambda: _flat(report_function(robot, point, weighting)))


def snapshot(
    robot: Robot,
    point: PointOfInterest,
    q: np.ndarray,
    v: np.ndarray | None = None,
    weighting: Weighting | None = None,
    u=None,
) -> Snapshot | None:
    """The :class:`Snapshot` at ``(q, v)`` along ``u``, or ``None`` where it does not apply.

    The :class:`Snapshot` at ``(q, v)`` (``q``, ``v`` already checked by
    :meth:`Robot.check_configuration`) along ``u`` (default the first task axis), or ``None``
    outside the regular case (held contacts, a flat ellipsoid, a number not finite).
    """
    weighting = TorqueBounds() if weighting is None else weighting
    kinds = (isinstance(robot, Robot), isinstance(point, PointOfInterest))
    if not (all(kinds) and isinstance(weighting, Weighting)) or robot.contacts:
        return None  # the numeric path raises the typed errors
    function = _function(robot, point, weighting)
    if function is None:
        return None
    m = len(point.axes)
    u = np.eye(m)[0] if u is None else unit_direction(u, m)
    v = np.zeros(robot.nv) if v is None else v
    flat, shapes = function
    values = flat.call([np.concatenate([q, v, u])])[0].full().ravel()
    if not np.all(np.isfinite(values)):
        return None
    out, start = [], 0
    for rows, cols in shapes:
        out.append(values[start : start + rows * cols].reshape((rows, cols), order="F"))
        start += rows * cols
    A, center, position, Jp, A1, A2, w, d, s, d1, d2, tau, tau_norm, qdd, norm_acc = out
    center = center.ravel()
    ellipsoids = [Ellipsoid(center, 0.5 * (X + X.T)) for X in (A, A1, A2, Jp @ Jp.T)]
    if any(ill_conditioned(e.A) for e in ellipsoids):  # the numeric path's eigen-decompositions
        return None
    return Snapshot(
        ellipsoids[0],
        *(float(x.item()) for x in (w, d, s, d1, d2)),
        position=position.ravel(),
        Jp=Jp,
        tau=tau.ravel(),
        tau_norm=float(tau_norm.item()),
        qdd=qdd.ravel(),
        tau_norm_Minv=float(norm_acc.item()),
    )


def numbers(
    robot: Robot,
    point: PointOfInterest,
    q: np.ndarray,
    v: np.ndarray | None = None,
    weighting: Weighting | None = None,
    u=None,
    full: bool = True,
) -> Snapshot:
    """The report's numbers at ``(q, v)``.

    The one-call :func:`snapshot` where it applies, else the numeric path
    (:func:`~optimizer.dynamics.ellipsoid.state`), which handles held contacts and singular states
    and raises the typed errors of a state that has no ellipsoid. There, a quantity that is not
    defined (minimum torques off a flat ellipsoid's span, ``M⁻¹`` norms of a rank-deficient ``Jq``)
    is ``None`` with its reason in :attr:`Snapshot.undefined`; ``full=False`` computes only the
    ellipsoid and its metrics along ``u``.
    """
    weighting = TorqueBounds() if weighting is None else weighting
    if isinstance(robot, Robot):  # else the numeric path raises the typed error
        q, v = robot.check_configuration(q, v)
        fast = snapshot(robot, point, q, v, weighting, u)
        if fast is not None:
            return fast
    s = state(robot, point, q, v)
    e = ellipsoid(s, weighting)
    m = len(point.axes)
    u = np.eye(m)[0] if u is None else unit_direction(u, m)
    undefined: dict[str, str] = {}

    def defined(name: str, compute):
        if not full:
            undefined[name] = "not computed"
            return None
        try:
            return compute()
        except DynmanipError as error:
            undefined[name] = f"not defined: {error}"
            return None

    plain = defined("tau", lambda: minimum_torques(s, u, identity_weighting(robot)))
    return Snapshot(
        e,
        e.volume,
        e.length(u),
        e.projection(u),
        d1=defined("d1", lambda: ellipsoid(s, TorqueBounds()).length(u)),
        d2=defined("d2", lambda: ellipsoid(s, AccelerationBounds()).length(u)),
        position=s.quantities.position.full().ravel(),
        Jp=s.mapping.Jp.full(),
        tau=None if plain is None else plain.torques,
        tau_norm=None if plain is None else plain.norm,
        qdd=None if plain is None else plain.joint_accelerations,
        tau_norm_Minv=defined(
            "tau_norm_Minv", lambda: minimum_torques(s, u, AccelerationBounds()).norm
        ),
        undefined=undefined,
    )
