"""The symbolic NLP of a :class:`~optimizer.optimize.problem.Problem`.

Decision variable, objective and constraints as CasADi expressions of the bridge's A(q).

The decision variable is a tangent vector ``x`` at a reference configuration, ``q = q_ref ⊕ x``
(pinocchio's ``integrate``): free-flyer quaternions stay normalised, nothing is clamped.
Maximising ``d`` (eq 33) is minimising ``−log d``, and likewise ``−log s`` (eq 35) and
``−log √det A`` (the metrics of :mod:`optimizer.dynamics.metrics`, written once); the worst case
over several directions takes the epigraph form ``min t  s.t.  −log d_i ≤ t``. Logarithms make
the objective scale-free. An objective kind lifts itself into the NLP
(:meth:`~optimizer.objectives.base.ObjectiveKind.lift`): what is minimised, and any variables
``w`` and rows of its own (the capability's torques and α, eq 11 and the cones), so one NLP,
one SQP and one IPOPT path take every kind. Where the objective is not defined (A loses rank),
its evaluations are NaN (:mod:`~optimizer.optimize.solvers.ipopt` and
:mod:`~optimizer.optimize.solvers.sqp` say how each solver copes).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...dynamics.mapping import torque_mapping
from ...dynamics.quantities import evaluate
from ...dynamics.weighting import AccelerationBounds
from ...model.limits import tangent_limits
from ...objectives.base import Site
from ..problem.definition import Problem
from ..problem.parameters import Parameters


def _vee_skew(R: ca.SX) -> ca.SX:
    """The axis part of a rotation error.

    ``vee((R − Rᵀ)/2)``, zero at the identity and at half-turns; :func:`_not_half_turn` rules the
    latter out.
    """
    return ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]) / 2


def _not_half_turn(R: ca.SX) -> ca.SX:
    """``−trace R ≤ 0`` (rotation angle at most 120°).

    Inactive at the identity, so the equality ``vee_skew = 0`` keeps regular constraint gradients
    while half-turns are excluded.
    """
    return -(R[0, 0] + R[1, 1] + R[2, 2])


def task_constraints(p: Problem, q: ca.SX, target: ca.SX, robot=None) -> tuple[list, list]:
    """The task as expressions of ``q``: equalities ``g = 0`` and inequalities ``branch ≤ 0``.

    The position (``target`` a symbol), the orientation and the held contacts; ``branch`` keeps
    orientation errors off the half-turn solutions. ``robot``: what gives the symbolic model
    instead of the problem's robot (a design's, :mod:`optimizer.design`).
    """
    robot = p.robot if robot is None else robot
    nv = robot.nv
    g, branch = [], []
    if p.target is not None:
        position, _, _ = (
            robot.symbolic.com(q, ca.DM.zeros(nv))
            if p.point.frame == "com"
            else robot.symbolic.frame(p.point.frame)(q, ca.DM.zeros(nv))[:3]
        )
        rows = ["xyz".index(a) for a in p.target_axes]
        g.append(position[rows] - target)
    if p.orientation is not None:
        _, R, _, _ = robot.symbolic.frame(p.point.frame)(q, ca.DM.zeros(nv))
        error = ca.mtimes(ca.DM(p.orientation).T, R)
        g.append(_vee_skew(error))
        branch.append(_not_half_turn(error))
    if p.hold is not None:
        for contact in robot.contacts:
            frame = robot.symbolic.frame(contact.frame)
            pos, R, _, _ = frame(q, ca.DM.zeros(nv))
            pos0, R0, _, _ = frame(p.hold, np.zeros(nv))
            rows = [r for r in contact.rows if r < 3]
            g.append(pos[rows] - pos0[rows])
            rot_rows = [r - 3 for r in contact.rows if r >= 3]
            if rot_rows:
                error = ca.mtimes(R0.T, R)
                g.append(_vee_skew(error)[rot_rows])
                branch.append(_not_half_turn(error))
    return g, branch


def _manipulability(p: Problem, xq, m) -> ca.SX:
    """``A`` (eq 31) of the problem's weighting at the symbolic quantities."""
    reduction = None
    if isinstance(p.weighting, AccelerationBounds):
        reduction = p.weighting.reduction_at(p.robot, p.point, p.reference)
    return p.weighting.manipulability_matrix(p.robot, xq, m, reduction)


class ConfigurationNLP:
    """The symbolic NLP of a :class:`Problem`'s structure.

    Expressions only, built once per structure (:mod:`optimizer.optimize.solvers.cache`) and shared
    by every
    problem of that structure, so it reads nothing of the problem's
    :class:`~optimizer.optimize.problem.parameters.Parameters` (the target and the directions are
    NLP
    parameters).
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = p = problem
        robot = p.robot
        nq, nv = robot.nq, robot.nv
        self.kind = kind = p.objective.spec
        self.worst_case = len(p.objective.directions) > 1  # the smallest over the directions
        t = ca.SX.sym("t", 1 if self.worst_case else 0)
        x = ca.SX.sym("x", nv)
        q_ref = ca.SX.sym("q_ref", nq)
        n_dir = max(1, len(p.objective.directions))
        U = ca.SX.sym("U", p.task_dimension, n_dir)
        target = ca.SX.sym("target", len(p.target_axes))
        q = robot.symbolic.integrate(q_ref, x)
        self.configuration = ca.Function("configuration", [q_ref, x], [q])

        g, branch = task_constraints(p, q, target)
        task = ca.vertcat(*g) if g else ca.SX(0, 1)
        #: How many of the equality rows (the last) hold contacts.
        self.n_held = sum(len(c.rows) for c in robot.contacts) if p.hold is not None else 0
        # The objective at (q, 0) (v = 0: the ellipsoid's shape does not depend on the velocity).
        xq = evaluate(robot, p.point, q, ca.DM.zeros(nv))
        m = torque_mapping(xq)
        site = Site(p, q, xq, m, U, lambda: _manipulability(p, xq, m), robot)
        lift = kind.lift(site)
        w = lift.variables
        #: The objective's own variables (none for the ellipsoid's kinds), their bounds and
        #: initial curvature.
        self.n_w = w.shape[0]
        self.w_lower, self.w_upper, self.w_curvature = lift.lower, lift.upper, lift.curvature
        # The equality rows: the objective's first, then the task's, the held contacts' last.
        self.equalities = ca.vertcat(lift.equalities, task)
        self.n_eq, self.n_task = self.equalities.shape[0], task.shape[0]
        minimised = list(lift.minimised)
        f = t if self.worst_case else minimised[0]
        epigraph = [value - t for value in minimised] if self.worst_case else []
        self.minimised = ca.Function("minimised", [q_ref, x, w, U], [ca.vertcat(*minimised)])
        #: The pieces the SQP linearises: tangent x at q_ref, the objective's variables w, the
        #: parameters, the objective (``None`` for the epigraph form), the equality rows (the
        #: objective's, the task's), the task's alone, and the inequality rows ``≤ 0`` the SQP
        #: keeps (the objective's).
        self.symbols = {
            "x": x,
            "w": w,
            "q_ref": q_ref,
            "U": U,
            "target": target,
            "f": None if self.worst_case else f,
            "equalities": self.equalities,
            "task": task,
            "inequalities": lift.inequalities,
            "branch": ca.vertcat(*branch) if branch else ca.SX(0, 1),
            # what the screening ranks samples by, for a kind with variables of its own
            "screened": kind.screened(site) if self.n_w else None,
        }
        self.n_branch = len(branch)
        self.n_rows = lift.inequalities.shape[0]
        self.n_ineq = len(branch) + self.n_rows + len(epigraph)
        #: The NLP of IPOPT: variables ``(x, w, t)``, parameters ``(q_ref, vec U, target)``.
        self.variables = ca.vertcat(x, w, t)
        self.parameter_symbols = ca.vertcat(q_ref, ca.vec(U), target)
        self.objective = f
        self.constraints = ca.vertcat(self.equalities, *branch, lift.inequalities, *epigraph)
        #: The task alone (the feasibility projection's rows): equalities, then branches.
        self.task_constraints = ca.vertcat(task, *branch)
        self.nv = nv
        self.n_t = t.shape[0]
        self.limits = tangent_limits(robot.model, p.lower, p.upper)
        screened = self.symbols["screened"]
        self._screened = (
            None if screened is None else ca.Function("screened", [q_ref, x], [screened])
        )

    def start(self, q: np.ndarray, parameters: Parameters) -> np.ndarray:
        """The objective's own variables for a solve from ``q`` (zeros where not defined)."""
        w = None
        if self._screened is not None:
            numbers = self._screened(q, np.zeros(self.nv)).full().ravel()
            w = self.kind.start(self.problem, numbers, parameters.columns)
        return np.zeros(self.n_w) if w is None else np.clip(w, self.w_lower, self.w_upper)

    def metric(self, minimised: float) -> float:
        """The objective's value from the NLP's (``exp(−f)``, ``−f``, …)."""
        return self.kind.metric(minimised)

    def bounds(self, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on the variables ``(x, w, t)`` at ``q_ref``.

        The joint limits in the tangent space (:class:`~optimizer.model.limits.TangentLimits`),
        the objective's own bounds on ``w``, ``t`` free.
        """
        lbx, ubx = self.limits.at(q_ref)
        free = np.full(self.n_t, np.inf)
        return (np.concatenate([lbx, self.w_lower, -free]),
                np.concatenate([ubx, self.w_upper, free]))  # fmt: skip

    def parameters(self, q_ref: np.ndarray, parameters: Parameters) -> np.ndarray:
        """The NLP's parameter vector for a solve at ``q_ref``."""
        return np.concatenate([q_ref, parameters.columns.ravel(order="F"), parameters.target])

    def violation(self, g: np.ndarray) -> float:
        """Largest violation of ``g`` (equalities first, then inequalities ``≤ 0``)."""
        equalities = np.abs(g[: self.n_eq]).max(initial=0.0)
        return float(max(equalities, np.max(g[self.n_eq :], initial=0.0)))

    def constraint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)``: the equalities at zero, the inequalities at most zero."""
        lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_ineq, -np.inf)])
        ubg = np.zeros(self.n_eq + self.n_ineq)
        return lbg, ubg
