"""The symbolic NLP of a :class:`~optimizer.problem.Problem`: decision variable, objective and
constraints as CasADi expressions of the bridge's A(q), with IPOPT solvers built once.

The decision variable is a tangent vector ``x`` at a reference configuration, ``q = q_ref ⊕ x``
(pinocchio's ``integrate``): free-flyer quaternions stay normalised, nothing is clamped. Maximising
``d`` is minimising ``½ log(uᵀ A⁻¹ u)`` (eq 33), ``s`` is ``−½ log(uᵀ A u)`` (eq 35), the volume
``−½ log det A``; the worst case over several directions takes the epigraph form
``min t  s.t.  ½ log(u_iᵀ A⁻¹ u_i) ≤ t``. Logarithms make the objective scale-free. Where the
objective is not defined (A loses rank), IPOPT's evaluations return NaN and it backtracks; those
evaluations print nothing (``show_eval_warnings`` off)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics.mapping import torque_mapping
from ..dynamics.quantities import evaluate
from ..dynamics.weighting import AccelerationBounds
from ..model.robot import bounded
from .problem import Problem

_IPOPT = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-10,
    "constr_viol_tol": 1e-10,
    "max_iter": 300,
    "honor_original_bounds": "yes",
    "bound_relax_factor": 0.0,
}
_OPTIONS = {"ipopt": _IPOPT, "print_time": 0, "show_eval_warnings": False}


def _vee_skew(R: ca.SX) -> ca.SX:
    """The axis part of a rotation error: ``vee((R − Rᵀ)/2)``, zero at the identity and at
    half-turns; :func:`_not_half_turn` rules the latter out."""
    return ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]) / 2


def _not_half_turn(R: ca.SX) -> ca.SX:
    """``−trace R ≤ 0`` (rotation angle at most 120°): inactive at the identity, so the
    equality ``vee_skew = 0`` keeps regular constraint gradients while half-turns are excluded."""
    return -(R[0, 0] + R[1, 1] + R[2, 2])


class ConfigurationNLP:
    """The symbolic NLP of a :class:`Problem`; solvers are built once and reused across starts,
    targets and directions (those are NLP parameters)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = p = problem
        robot = p.robot
        nq, nv = robot.nq, robot.nv
        self.worst_case = p.objective.kind == "length" and len(p.objective.directions) > 1
        x = ca.SX.sym("x", nv)
        t = ca.SX.sym("t", 1 if self.worst_case else 0)
        q_ref = ca.SX.sym("q_ref", nq)
        n_dir = max(1, len(p.objective.directions))
        U = ca.SX.sym("U", p.task_dimension, n_dir)
        target = ca.SX.sym("target", len(p.target_axes))
        q = robot.symbolic.integrate(q_ref, x)
        self.configuration = ca.Function("configuration", [q_ref, x], [q])

        # Task position, orientation and held contacts: equalities ``g``, plus inequalities
        # ``branch`` that keep orientation errors off the half-turn solutions.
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
        self.equalities = ca.vertcat(*g) if g else ca.SX(0, 1)
        n_eq = self.equalities.shape[0]
        task_constraints = ca.vertcat(self.equalities, *branch)

        # The objective on A(q) (v = 0: the ellipsoid's shape does not depend on the velocity).
        xq = evaluate(robot, p.point, q, ca.DM.zeros(nv))
        m = torque_mapping(xq)
        reduction = None
        if isinstance(p.weighting, AccelerationBounds):
            reduction = p.weighting.reduction_at(robot, p.point, p.reference)
        A = p.weighting.manipulability_matrix(robot, xq, m, reduction)
        inequalities = []
        kind = p.objective.kind
        if kind == "length":
            logs = [0.5 * ca.log(ca.dot(U[:, i], ca.solve(A, U[:, i]))) for i in range(n_dir)]
            if self.worst_case:
                f = t
                inequalities = [lg - t for lg in logs]
            else:
                f = logs[0]
        elif kind == "projection":
            f = -0.5 * ca.log(ca.dot(U[:, 0], ca.mtimes(A, U[:, 0])))
        else:
            f = -0.5 * ca.log(ca.det(A))
        #: The pieces the real-time resolver linearises: tangent x at q_ref, parameters, the
        #: objective (``None`` for the epigraph form) and the task equalities.
        self.symbols = {
            "x": x,
            "q_ref": q_ref,
            "U": U,
            "target": target,
            "f": None if self.worst_case else f,
            "equalities": self.equalities,
            "branch": ca.vertcat(*branch) if branch else ca.SX(0, 1),
        }
        self.n_eq = n_eq
        self.n_branch = len(branch)
        self.n_ineq = len(branch) + len(inequalities)
        variables = ca.vertcat(x, t)
        params = ca.vertcat(q_ref, ca.vec(U), target)
        constraints = ca.vertcat(task_constraints, *inequalities)
        nlp = {"x": variables, "p": params, "f": f, "g": constraints}
        self.solver = ca.nlpsol("configuration", "ipopt", nlp, _OPTIONS)
        warm = dict(
            _IPOPT,
            warm_start_init_point="yes",
            warm_start_bound_push=1e-9,
            warm_start_mult_bound_push=1e-9,
            mu_init=1e-7,
        )
        self.warm_solver = ca.nlpsol("tracking", "ipopt", nlp, {**_OPTIONS, "ipopt": warm})
        # Feasibility projection of a start: the closest tangent vector meeting the equalities.
        x_start = ca.SX.sym("x_start", nv)
        feasibility = {
            "x": x,
            "p": ca.vertcat(q_ref, target, x_start),
            "f": 0.5 * ca.sumsqr(x - x_start),
            "g": task_constraints,
        }
        self.projector = ca.nlpsol("projection", "ipopt", feasibility, _OPTIONS) if n_eq else None
        self.nv = nv
        self.n_t = t.shape[0]
        self.directions = (
            np.array(p.objective.directions).T
            if p.objective.directions
            else np.zeros((p.task_dimension, 1))
        )

    def bounds(self, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tangent-space bounds from joint limits of the Euclidean joints (q = q_ref + x there)."""
        p, model = self.problem, self.problem.robot.model
        lbx, ubx = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for joint in model.joints[1:]:
            if joint.nq != joint.nv:
                continue
            iq, iv = (
                slice(joint.idx_q, joint.idx_q + joint.nq),
                slice(joint.idx_v, joint.idx_v + joint.nv),
            )
            lower, upper = p.lower[iq], p.upper[iq]  # each side on its own: one-sided limits
            lbx[iv] = np.where(bounded(lower), lower - q_ref[iq], -np.inf)
            ubx[iv] = np.where(bounded(upper), upper - q_ref[iq], np.inf)
        return (
            np.concatenate([lbx, np.full(self.n_t, -np.inf)]),
            np.concatenate([ubx, np.full(self.n_t, np.inf)]),
        )

    def parameters(self, q_ref, directions, target) -> np.ndarray:
        return np.concatenate([q_ref, np.asarray(directions).ravel(order="F"), target])

    def violation(self, g: np.ndarray) -> float:
        """Largest violation of ``g`` (equalities first, then inequalities ``≤ 0``)."""
        equalities = np.abs(g[: self.n_eq]).max(initial=0.0)
        return float(max(equalities, np.max(g[self.n_eq :], initial=0.0)))

    def constraint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_ineq, -np.inf)])
        ubg = np.zeros(self.n_eq + self.n_ineq)
        return lbg, ubg
