"""The real-time resolver: one SQP iteration per control tick, compiled to C.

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

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import BridgeError, DynmanipError, ProblemError
from ..optimize.checks.objective import objective_value
from ..optimize.problem import Problem
from ..optimize.solvers.cache import compiled_problem
from ..optimize.solvers.qps import PENALTY
from ..optimize.solvers.sqp import TRUST_REGION, damped_bfgs, initial_curvature, step_bounds
from ..validate import accepts, scalar, unit_vector, vector

__all__ = ["HALVINGS", "HELD", "Resolver", "Tick"]

#: Held contacts stay within this at every tick (m, rad); a step that would leave them is halved,
#: at most HALVINGS times (0.2 → 2e-4 rad), before the tick holds still.
HELD = 1e-8
HALVINGS = 10
#: The smallest trust region of relaxed ticks toward one target, as a fraction of the step bound.
MIN_SCALE = 1e-6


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


class Resolver:
    """Real-time redundancy resolution of ``problem``.

    Build once, then call :meth:`step` every control tick. A resolver holds one controller's state
    (the configuration, the curvature): use one per control loop (its compiled tick is shared and
    thread-safe).

    Args:
        problem: a single-direction objective of a kind the resolver takes (``length``,
            ``projection``, ``volume``, ``capability``: ``ObjectiveKind.realtime``), with any of
            ``reach``, ``orient``, ``hold_contacts`` and joint limits.
        velocity_limits: nv limits (rad/s or m/s) on the tangent velocity, used with ``dt``.
        dt: the control period (s); with ``velocity_limits`` it bounds each step.
        trust_region: the largest step of a tick in any coordinate.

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
        if not problem.objective.spec.realtime:
            raise problem.objective.spec.refuse(
                "resolver", "realtime", "resolve d (maximize_length) and score the ticks by "
                "capability()"
            )
        compiled = compiled_problem(problem)
        if compiled.nlp.symbols["f"] is None:
            raise ProblemError("resolver: give a single-direction objective (no max-min)")
        self._nlp = compiled.nlp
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
        self._limits, self._n_eq = compiled.nlp.limits, compiled.nlp.n_eq
        self._tick = compiled.tick
        #: The problem's own parameters: the default target and direction of every tick.
        self.parameters = problem.parameters()
        step = np.full(nv, self.trust_region)
        if self.velocity_limits is not None and self.dt is not None:
            step = np.minimum(step, self.velocity_limits * self.dt)
        self._step = step
        self._scale, self._merit = 1.0, None  # the relaxed ticks' trust region (see step)
        self.reset(problem.reference)

    @property
    def directions(self) -> np.ndarray:
        """The default direction of a tick (the problem's own)."""
        return self.parameters.direction

    def reset(self, q=None) -> None:
        """Forget the Hessian approximation; start the next tick from ``q`` (default the last)."""
        nlp = self._nlp
        if q is not None:
            self.q = self.problem.robot.check_configuration(q)[0]
            self._w = nlp.start(self.q, self.parameters)  # the objective's own variables
        self._H = initial_curvature(nlp)
        self._s = np.zeros(nlp.nv + nlp.n_w)
        self._grad = None
        self._lam = np.zeros(self._n_eq + nlp.n_rows)
        self._scale, self._merit = 1.0, None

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

    def _run(self, u: np.ndarray, goal: np.ndarray, step: np.ndarray):
        """The compiled tick from the current state; ``None`` when its QP failed twice."""
        try:
            return self._tick(np.r_[self.q, self._w], u, goal, self._H, self._lam, step)
        except BridgeError:  # the QP failed (an ill-conditioned state): forget the curvature,
            self.reset(self.q)  # and take the objective's own variables anew from q
            try:
                return self._tick(np.r_[self.q, self._w], u, goal, self._H, self._lam, step)
            except BridgeError:
                return None

    def _held_tick(self, u: np.ndarray, goal: np.ndarray):
        """A tick whose held contacts stay within :data:`HELD` (a shorter step where not).

        From a state off its contacts (a measured one), a tick that halves their error is taken.
        ``None`` when no step of :data:`HALVINGS` halvings keeps them (or the QP failed): the
        caller holds still. The tick's outputs, then the step bound it used.
        """
        step = self._step * self._scale
        for _ in range(HALVINGS + 1):
            out = self._run(u, goal, step)
            if out is None:
                return None
            before, after = out[8].item(), out[9].item()
            if after <= HELD or after <= 0.5 * before:
                return (*out, step)
            step = 0.5 * step
        return None

    def _adapt(self, status: str, merit: float, goal: np.ndarray, u: np.ndarray) -> None:
        """The trust region of relaxed ticks toward one target: how they settle.

        While the task is out of reach, each tick's ℓ1 merit ``f + PENALTY · |g|`` (at the
        configuration it started from) is compared with the last one's: where it did not fall,
        the region halves (down to :data:`MIN_SCALE` of the step bound), so the ticks settle
        where the merit stops falling: the nearest point they can hold. A tick that meets the
        task, a new target or direction, and a merit that is not finite start again from the
        whole bound.
        """
        key = (goal.tobytes(), u.tobytes())
        if status != "relaxed" or not np.isfinite(merit):
            self._scale, self._merit = 1.0, None
            return
        if self._merit is not None and self._merit[0] == key:
            worse = merit >= self._merit[1] - 1e-12 * abs(self._merit[1])
            if worse:
                self._scale = max(MIN_SCALE, 0.5 * self._scale)
        else:
            self._scale = 1.0
        self._merit = (key, merit)

    def step(self, target=None, q=None, direction=None) -> Tick:
        """One tick toward ``target`` from ``q``.

        One tick toward ``target`` (default the problem's), from ``q`` (default the last tick's
        result, else a measured configuration, inside the joint limits or not), maximising the
        metric along ``direction`` (default the problem's; normalised: only its direction counts).
        Each coordinate moves at most ``min(trust region, v_max Δt)``, and never beyond a joint
        limit it is inside; a coordinate outside its limits moves back toward them at that rate.
        """
        p = self.problem
        if q is not None:
            measured = p.robot.check_configuration(q)[0]
            if not np.array_equal(measured, self.q):  # the objective's own variables follow it
                self._w = self._nlp.start(measured, self.parameters)
            self.q = measured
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
        start = self.q
        out = self._held_tick(u, goal)
        if out is None:  # hold still rather than move anywhere unchecked
            return Tick(q=self.q.copy(), value=None, task_error=None, status="failed")
        point, delta, lam, grad_old, grad_new, value, task, slack = out[:8]
        nq, nv = p.robot.nq, p.robot.nv
        delta, point = delta.ravel(), point.ravel()
        q_next, w_next = point[:nq], point[nq:]
        certified = None
        if self._nlp.symbols["screened"] is not None:  # the objective's own LP at q_next
            certified = p.objective.spec.certified(p, out[11], u[:, None])
            if certified is None:  # the stance cannot be held there: hold still
                return Tick(q=self.q.copy(), value=None, task_error=None, status="empty")
        # The QP meets its bounds to its tolerance (~1e-12); limits are limits: clip onto them.
        lb, ub = step_bounds(*self._limits.at(self.q), out[-1])
        clipped = np.clip(delta[:nv], lb, ub)
        if np.any(clipped != delta[:nv]):  # by the QP's ~1e-12: move by the difference
            q_next = pin.integrate(p.robot.model, q_next, clipped - delta[:nv])
            delta = np.r_[clipped, delta[nv:]]
        # BFGS on the step that led here: y = ∇L(q, λ_prev) − ∇L(q_prev, λ_prev).
        if self._grad is not None:
            updated = damped_bfgs(self._H, self._s, grad_old.ravel() - self._grad)
            self._H = initial_curvature(self._nlp) if updated is None else updated
        self.q, self._w = q_next, w_next
        self._s, self._lam, self._grad = delta, lam.ravel(), grad_new.ravel()
        metric = self._nlp.metric(value.item()) if np.isfinite(value.item()) else None
        if metric is None:  # a singular state: the numeric core's defined value (or None)
            metric = self._numeric_value(start, u)
        torques = None
        if certified is not None:
            metric, torques = certified[0], certified[1]["torques"]
        status = "sqp" if slack.item() <= 1e-9 * max(1.0, task.item()) else "relaxed"
        self._adapt(status, value.item() + PENALTY * task.item(), goal, u)
        return Tick(q=self.q.copy(), value=metric, task_error=out[10].item(), status=status,
                    torques=torques)  # fmt: skip
