"""The real-time resolver: one SQP iteration per control tick, in C.

The tick is the resolver's C program (:mod:`optimizer.realtime.program`), the same one
:func:`~optimizer.realtime.export` gives a controller: this class is a thin wrapper over its
``dm_resolver_step``, so the two give the same configurations, bit for bit.

Each tick is one step of the compiled SQP (:mod:`optimizer.optimize.solvers.sqp`): its QP
linearised at
the current configuration ``q`` (the task rows hard, elastic where they cannot be met), with each
tangent coordinate's step bounded by ``Δ = min(trust region, v_max Δt)`` as well as by the joint
limits, then up to three second-order corrections back onto the task within the same bounds
(the task, held contacts included, is met to the square of the step's linearisation error, each
time), and the configuration reached returned. The
damped BFGS approximation of the Lagrangian's Hessian is carried from tick to tick (its spectrum
checked, a restart when it degrades), so at a fixed target the ticks converge (superlinearly) to
a KKT point of the converged NLP: the same local optimum the tracker finds on that branch. Where
the linearised task cannot be met within the bounds (far from the task, a near-singular task
Jacobian, a joint on its limit) the tick moves as close as the bounds allow
(``status="relaxed"``): relaxed are the objective and the task, never the held contacts, which
stay within :data:`HELD` at every tick (a step that would leave them is halved), and toward one
unreachable target the relaxed ticks' trust region shrinks until they settle where the ℓ1 merit
is least, the nearest point they can hold.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

from ..exceptions import DynmanipError, ProblemError
from ..optimize.checks.objective import objective_value
from ..optimize.problem import Problem
from ..optimize.solvers.cache import compiled_problem
from ..optimize.solvers.sqp import TRUST_REGION
from ..validate import accepts, scalar, unit_vector, vector
from .library import START, resolver_library
from .program import HALVINGS, HELD, STATUS

__all__ = ["HALVINGS", "HELD", "Resolver", "Tick", "step_bound"]


@dataclass(frozen=True)
class Tick:
    """One tick: the next configuration and what the tick measured.

    One tick: the next configuration ``q``, the metric at the configuration the tick started from
    (``value``: d, s or the volume; ``None`` where not defined), the largest task residual there,
    and ``status``: ``"sqp"``, ``"relaxed"`` (the linearised task was out of reach) or ``"failed"``
    (the QP failed twice, or no step of :data:`HALVINGS` halvings kept the held contacts; ``q``
    is unchanged, ``task_error`` is ``None``).

    For an objective certified by an LP of its own (the capability), ``value`` is its value at
    the returned ``q`` by that LP (the compiled simplex on eq F2's data there), ``torques`` the
    torques that achieve it (one column per direction; their reactions lie in their cones), and
    ``status="empty"`` says the stance cannot be held at the configuration the tick reached:
    ``q`` is then unchanged.
    """

    q: np.ndarray
    value: float | None
    task_error: float | None
    status: str
    torques: np.ndarray | None = None


def step_bound(nv: int, trust_region: float, velocity_limits, dt) -> np.ndarray:
    """Each tangent coordinate's largest step: ``min(trust region, v_max Δt)``.

    Args:
        nv: the tangent dimension.
        trust_region: the largest step in any coordinate.
        velocity_limits: nv positive limits, or ``None``.
        dt: the control period, or ``None`` (with ``velocity_limits``, both or neither count).

    Returns:
        The nv bounds.
    """
    step = np.full(nv, float(trust_region))
    if velocity_limits is not None and dt is not None:
        step = np.minimum(step, np.asarray(velocity_limits, dtype=float) * dt)
    return step


class Resolver:
    """Real-time redundancy resolution of ``problem``.

    Build once, then call :meth:`step` every control tick. A resolver holds one controller's state
    (the configuration, the curvature): use one per control loop (its compiled tick is shared and
    thread-safe: it keeps no state of its own).

    Args:
        problem: a single-direction objective of a kind the resolver takes (``length``,
            ``projection``, ``volume``, ``capability``: ``ObjectiveKind.realtime``), with any of
            ``reach``, ``orient``, ``hold_contacts`` and joint limits.
        velocity_limits: nv limits (rad/s or m/s) on the tangent velocity, used with ``dt``.
        dt: the control period (s); with ``velocity_limits`` it bounds each step.
        trust_region: the largest step of a tick in any coordinate.

    Raises:
        ProblemError: an objective the resolver does not take, or bad options.

    The first resolver of a problem structure compiles the tick to C (cached on disk).
    """

    @accepts(problem=Problem)
    def __init__(
        self,
        problem: Problem,
        *,
        velocity_limits=None,
        dt: float | None = None,
        trust_region: float = TRUST_REGION,
    ) -> None:
        check_resolvable(problem)
        nv = problem.robot.nv
        self.problem = problem
        self.trust_region = scalar(trust_region, "trust_region", low=1e-6, high=10.0)
        self.velocity_limits = (
            None
            if velocity_limits is None
            else vector(velocity_limits, "velocity_limits", nv, magnitude=None)
        )
        if self.velocity_limits is not None and np.any(self.velocity_limits <= 0):
            raise ProblemError("velocity_limits: give positive limits")
        self.dt = None if dt is None else scalar(dt, "dt", low=1e-6, high=10.0)
        self._nlp = compiled_problem(problem).nlp
        #: The problem's own parameters: the default target and direction of every tick.
        self.parameters = problem.parameters()
        #: Each coordinate's largest step: ``min(trust region, v_max Δt)``.
        self.step_bound = step_bound(nv, self.trust_region, self.velocity_limits, self.dt)
        self._lib = lib = resolver_library(problem)
        self._state = lib.state()
        self._address = self._state.ctypes.data
        self._q = np.ascontiguousarray(problem.reference, dtype=float)
        self._u = np.ascontiguousarray(self.parameters.direction, dtype=float)
        goal = np.ascontiguousarray(self.parameters.target, dtype=float)
        self._check(lib.start(self._address, lib.size, self._q, goal, self._u, self.step_bound))
        self._start = None
        if self._nlp.n_w and not lib.program.has_start:  # started by numbers (an LP) only
            self._start = START(self._start_w)
            self._check(lib.set_start(self._address, self._start, None))
        self.reset(problem.reference)

    def _check(self, status: int) -> None:
        if status < 0:  # the inputs were checked here first: a negative status is a defect
            raise ProblemError(f"resolver: the C tick refused its input (status {status})")

    def _start_w(self, _context, q, w) -> int:
        """The objective's own variables for ``q`` (the C program's start function)."""
        try:
            nq, n_w = self.problem.robot.nq, self._nlp.n_w
            found = self._nlp.start(np.ctypeslib.as_array(q, (nq,)).copy(), self.parameters)
            np.ctypeslib.as_array(w, (n_w,))[:] = found
            return 0
        except Exception:  # an error cannot cross the C tick: it holds still and says so
            return 1

    @property
    def program(self):
        """The C program this resolver ticks (:class:`~optimizer.realtime.program.Program`)."""
        return self._lib.program

    @property
    def q(self) -> np.ndarray:
        """The configuration the next tick starts from."""
        return self._q.copy()

    @property
    def directions(self) -> np.ndarray:
        """The default direction of a tick (the problem's own)."""
        return self.parameters.direction

    def reset(self, q=None) -> None:
        """Forget the Hessian approximation; start the next tick from ``q`` (default the last).

        Args:
            q: a configuration (nq), or ``None``.

        Raises:
            DimensionError: a configuration of the wrong size, not finite or with a non-unit
                quaternion.
        """
        address = None
        if q is not None:
            self._q = np.ascontiguousarray(self.problem.robot.check_configuration(q)[0])
            address = self._q.ctypes.data
        self._check(self._lib.reset(self._address, address))

    def _numeric_value(self, q: np.ndarray, u: np.ndarray) -> float | None:
        """The metric at ``q`` by the numeric core, where the compiled tick has none.

        A flat ellipsoid: d is its extent along its span, 0 off it.
        """
        columns = u[:, None] if self.problem.objective.directions else None
        try:
            value = objective_value(self.problem, q, columns)
        except DynmanipError:
            return None
        return float(value) if np.isfinite(value) else None

    def step(self, target=None, q=None, direction=None) -> Tick:
        """One tick toward ``target`` from ``q``.

        One tick toward ``target`` (default the problem's), from ``q`` (default the last tick's
        result, else a measured configuration, inside the joint limits or not), maximising the
        metric along ``direction`` (default the problem's; normalised: only its direction counts).
        Each coordinate moves at most ``min(trust region, v_max Δt)``, and never beyond a joint
        limit it is inside; a coordinate outside its limits moves back toward them at that rate.

        Args:
            target: the task's target, or ``None``.
            q: the measured configuration, or ``None``.
            direction: the direction, or ``None``.

        Returns:
            The :class:`Tick`.

        Raises:
            DimensionError: a target, configuration or direction of the wrong size or not finite.
        """
        p, lib = self.problem, self._lib
        measured = None if q is None else np.ascontiguousarray(p.robot.check_configuration(q)[0])
        goal = (
            self.parameters.target
            if target is None
            else vector(target, "target", len(p.target_axes))
        )
        u = (
            self.directions
            if direction is None
            else unit_vector(direction, "direction", len(self.directions))
        )
        if not np.array_equal(u, self._u):
            self._u = np.ascontiguousarray(u, dtype=float)
            self._check(lib.set_direction(self._address, self._u))
        start = self._q if measured is None else measured
        certify = self._nlp.symbols["screened"] is not None and not lib.program.has_value
        before = self._state.copy() if certify else None
        out = np.empty(p.robot.nq)
        status = lib.step(self._address, np.ascontiguousarray(goal, dtype=float),
                          None if measured is None else measured.ctypes.data, out)  # fmt: skip
        self._check(status)
        if STATUS[status] == "failed":  # the tick held still
            self._q = out
            return Tick(q=out.copy(), value=None, task_error=None, status="failed")
        torques = None
        if certify:  # the objective's own LP at the configuration reached
            n = self._lib.program.n_screened
            screened = np.ctypeslib.as_array(lib.screened(self._address), (n,)).copy()
            certified = p.objective.spec.certified(p, screened, u[:, None])
            if certified is None:  # the stance cannot be held there: hold still
                self._state[:] = before
                self._q = start.copy()
                return Tick(q=start.copy(), value=None, task_error=None, status="empty")
            value, torques = certified[0], certified[1]["torques"]
        else:
            found = ctypes.c_double()
            value = found.value if lib.value(self._address, ctypes.byref(found)) else None
            if value is None and not lib.program.has_value:  # a singular state: the numeric
                value = self._numeric_value(start, u)  # core's defined value (or None)
        self._q = out
        return Tick(q=out.copy(), value=value, task_error=float(lib.task_error(self._address)),
                    status=STATUS[status], torques=torques)  # fmt: skip


def check_resolvable(problem: Problem) -> None:
    """Refuse a problem the resolver does not take, with the reason and what to give instead.

    Args:
        problem: the problem.

    Raises:
        ProblemError: an objective kind the resolver does not take, or a max-min one.
    """
    if not problem.objective.spec.realtime:
        raise problem.objective.spec.refuse(
            "resolver", "realtime", "resolve d (maximize_length) and score the ticks by "
            "capability()"
        )
    if compiled_problem(problem).nlp.symbols["f"] is None:
        raise ProblemError("resolver: give a single-direction objective (no max-min)")
