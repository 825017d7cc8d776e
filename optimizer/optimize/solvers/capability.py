"""Maximising the capability c(q, u) over the configuration: one smooth NLP, and its check.

The capability of eq F3 (:mod:`optimizer.dynamics.capability`) is an LP at each configuration.
Its maximisation over ``q`` folds the inner LP into the outer problem: with the torques ``τ`` and
the acceleration ``α`` as variables beside the tangent vector ``x`` (``q = q_ref ⊕ x``),

    ``max α``  s.t.  ``α u = Jp(q) τ + p̈vg(q)``  (eq 11),  ``τ_min ≤ τ ≤ τ_max``,
    ``G(q) τ ≤ h(q)``  (eq F1),  the task constraints and the joint limits,

smooth in ``(x, τ, α)``: at the optimum, ``α`` is c at ``q`` and ``q`` a local maximiser of c.
The NLP keeps eqs 1 and 2 as they stand, with the joint accelerations ``q̈`` and the contact
forces ``fc`` as variables too (at ``q̇ = 0``): ``M(q) q̈ + h(q) = B τ − Jc(q)ᵀ fc``,
``Jc(q) q̈ = 0``, ``α u = J(q) q̈`` and ``C(q)(−fc) ≤ d``. Eqs 3–13 are exactly their solution for
``q̈`` and ``fc`` (``Jc`` of full rank), so the feasible ``(q, τ, α)`` are the same, while the
expressions hold no symbolic ``M⁻¹`` or ``(Jc M⁻¹ Jcᵀ)⁻¹``: on Solo12 they are far smaller and
cheaper to differentiate.
For several directions each gets its own ``τ_i`` and ``α_i``, and the objective is the worst
case in epigraph form: ``max t`` s.t. ``t ≤ α_i``. IPOPT solves it from each start (the compiled
SQP engine is specific to the configuration-only NLPs of :mod:`optimizer.optimize.solvers.nlp`),
each
start's ``τ`` and ``α`` initialised by the LP at that start.

:func:`check_capability` is the independent check of a result: ``M``, ``h``, the Jacobians and
the frames' rotations from numeric pinocchio (not the bridge's expressions), the mapping of eqs
3–13 and the cones of eq F1 on those numbers, the LP solved anew by scipy's HiGHS; the solver's
torques must lie in the box, its reactions in their cones (to :data:`CONE_TOLERANCE`) and its α
equal the LP's (to :data:`VALUE_TOLERANCE`).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ...dynamics.capability import capability as numeric_capability
from ...dynamics.ellipsoid import state
from ...dynamics.friction import contact_cones, reaction_constraints, reactions
from ...dynamics.mapping import (
    contact_acceleration,
    equation_of_motion,
    point_acceleration,
    torque_mapping,
)
from ...dynamics.quantities import Quantities, evaluate, is_free_com
from ...dynamics.weighting import torque_box
from ...model.limits import tangent_limits
from ...model.points import COM
from ..problem.definition import Problem
from ..problem.parameters import Parameters
from ..problem.result import plain_status
from .ipopt import FEASIBLE, IPOPT_OPTIONS, run_ipopt
from .nlp import task_constraints

__all__ = [
    "CONE_TOLERANCE",
    "VALUE_TOLERANCE",
    "CapabilityNLP",
    "CapabilitySolved",
    "capability_value",
    "check_capability",
]

#: IPOPT's options beyond :data:`~optimizer.optimize.solvers.ipopt.IPOPT_OPTIONS`, measured on
#: Solo12
#: (16 starts along z): the exact Hessian with an adaptive barrier and a 1e-8 optimality
#: tolerance took 1.0 s (587 iterations, best c 89.38 m/s²); L-BFGS 1.8 s (1018 iterations,
#: 77.29); the fixed barrier and 1e-10, 2.1 s (911, 77.29). The constraint tolerance stays 1e-10
#: and every result is rechecked (:func:`check_capability`).
CAPABILITY_IPOPT = {"tol": 1e-8, "mu_strategy": "adaptive", "max_iter": 1000}
#: Largest violation of a cone or the torque box (relative to the forces' and torques' size).
CONE_TOLERANCE = 1e-7
#: Largest relative difference between the solver's α and the independent LP's.
VALUE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class CapabilitySolved:
    """One IPOPT solve of the capability NLP: ``q``, the torques and α per direction, and how."""

    q: np.ndarray
    torques: np.ndarray  # k × directions
    alphas: np.ndarray
    value: float
    status: str
    converged: bool
    iterations: int
    violation: float


class CapabilityNLP:
    """The capability NLP of a problem's structure, with its IPOPT solver.

    Variables ``(x, vec τ, α, t)``, parameters ``(q_ref, vec U, target)``. The solver is built on
    first use; calls on one instance are serialised (IPOPT's memory is the solver's).
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = p = problem
        robot = p.robot
        nv, k = robot.nv, robot.k
        self.n_dir = n_dir = len(p.objective.directions)
        m = p.task_dimension
        x = ca.SX.sym("x", nv)
        tau = ca.SX.sym("tau", k, n_dir)
        alpha = ca.SX.sym("alpha", n_dir)
        qdd = ca.SX.sym("qdd", nv, n_dir)  # eq 1's joint accelerations, one set per direction
        self.l = l = sum(len(c.axes) for c in robot.contacts)  # noqa: E741 - the paper's name
        f = ca.SX.sym("f", l, n_dir)  # eq 1's contact forces
        t = ca.SX.sym("t", 1 if n_dir > 1 else 0)
        q_ref = ca.SX.sym("q_ref", robot.nq)
        U = ca.SX.sym("U", m, n_dir)
        target = ca.SX.sym("target", len(p.target_axes))
        q = robot.symbolic.integrate(q_ref, x)
        self.configuration = ca.Function("configuration", [q_ref, x], [q])
        g, branch = task_constraints(p, q, target)
        xq = evaluate(robot, p.point, q, ca.DM.zeros(nv))  # v = 0: the biases J̇ q̇ vanish
        C, d = contact_cones(robot, q)
        motion, cones = [], []
        for i in range(n_dir):
            motion.append(equation_of_motion(xq, qdd[:, i], tau[:, i], f[:, i]))
            if l:
                motion.append(contact_acceleration(xq, qdd[:, i]))
            motion.append(point_acceleration(xq, qdd[:, i]) - alpha[i] * U[:, i])
            if C.shape[0]:
                cones.append(ca.mtimes(C, -f[:, i]) - ca.DM(d))  # the reactions in their cones
        worst = [t - alpha[i] for i in range(n_dir)] if n_dir > 1 else []
        equalities = ca.vertcat(*g, *motion)
        inequalities = ca.vertcat(*branch, *cones, *worst)
        self.n_eq, self.n_ineq = equalities.shape[0], inequalities.shape[0]
        self.n_task = sum(e.shape[0] for e in g)
        self.nv, self.k, self.n_t = nv, k, t.shape[0]
        self.variables = ca.vertcat(x, ca.vec(tau), alpha, t, ca.vec(qdd), ca.vec(f))
        self.parameter_symbols = ca.vertcat(q_ref, ca.vec(U), target)
        self.objective = -(t if n_dir > 1 else alpha[0])
        self.constraints = ca.vertcat(equalities, inequalities)
        self.limits = tangent_limits(robot.model, p.lower, p.upper)
        self.torque_max = torque_box(robot, p.weighting)
        self._solver = None
        self._lock = threading.Lock()

    def _ipopt(self):
        if self._solver is None:
            nlp = {"x": self.variables, "p": self.parameter_symbols, "f": self.objective,
                   "g": self.constraints}  # fmt: skip
            options = {"ipopt": {**IPOPT_OPTIONS, **CAPABILITY_IPOPT}, "print_time": 0,
                       "show_eval_warnings": False}  # fmt: skip
            self._solver = ca.nlpsol("capability", "ipopt", nlp, options)
        return self._solver

    def bounds(self, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint limits in the tangent space at ``q_ref``, the torque box; the rest free."""
        lbx, ubx = self.limits.at(q_ref)
        box = np.tile(self.torque_max, self.n_dir)
        free = np.full(self.n_dir * (1 + self.nv + self.l) + self.n_t, np.inf)
        return np.concatenate([lbx, -box, -free]), np.concatenate([ubx, box, free])

    def initial(self, q: np.ndarray, parameters: Parameters) -> np.ndarray:
        """``(0, τ, α, t, q̈, f)`` at ``q``: each direction's LP and eqs 3–7 there, else zeros."""
        taus, alphas, qdds, forces = [], [], [], []
        s = _state_or_none(self.problem, q)
        for i in range(self.n_dir):
            c = None if s is None else numeric_capability(s, parameters.columns[:, i],
                                                          self.problem.weighting)  # fmt: skip
            ok = c is not None and c.status == "optimal"
            tau = c.torques if ok else np.zeros(self.k)
            taus.append(tau)
            alphas.append(c.value if ok else 0.0)
            if s is None:
                qdds.append(np.zeros(self.nv))
                forces.append(np.zeros(self.l))
            else:
                m = s.mapping
                qdds.append(m.Jq.full() @ tau + m.qdd_vg.full().ravel())
                Jf, fvg = m.Jf.full().reshape(self.l, self.k), m.fvg.full().ravel()
                forces.append(-reactions(Jf, fvg, tau))  # eq 1's contact forces
        t = [min(alphas)] if self.n_t else []
        return np.concatenate([np.zeros(self.nv), *taus, alphas, t, *qdds, *forces])

    def solve(self, q_ref: np.ndarray, parameters: Parameters) -> CapabilitySolved:
        """IPOPT from ``q_ref`` (the tangent origin), its τ and α from the LP there."""
        lbx, ubx = self.bounds(q_ref)
        lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_ineq, -np.inf)])
        ubg = np.zeros(self.n_eq + self.n_ineq)
        p = np.concatenate([q_ref, parameters.columns.ravel(order="F"), parameters.target])
        x0 = np.clip(self.initial(q_ref, parameters), lbx, ubx)
        with self._lock:
            solver = self._ipopt()
            sol, stats = run_ipopt(solver, x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        z = sol["x"].full().ravel()
        g = sol["g"].full().ravel()
        violation = float(max(np.abs(g[: self.n_eq]).max(initial=0.0),
                              g[self.n_eq :].max(initial=0.0)))  # fmt: skip
        nv, k, n = self.nv, self.k, self.n_dir
        q = self.configuration(q_ref, z[:nv]).full().ravel()
        torques = z[nv : nv + k * n].reshape(n, k).T
        alphas = z[nv + k * n : nv + k * n + n]
        converged = bool(stats.get("success", False)) and violation <= FEASIBLE
        return CapabilitySolved(
            q, torques, alphas, float(alphas.min()), plain_status(stats), converged,
            int(stats.get("iter_count", 0)), violation,
        )  # fmt: skip


def _state_or_none(problem: Problem, q: np.ndarray):
    """The numeric state at ``q``, or ``None`` where it is not defined (rank-deficient contacts)."""
    from ...exceptions import DynmanipError

    try:
        return state(problem.robot, problem.point, q)
    except DynmanipError:
        return None


def capability_value(problem: Problem, q: np.ndarray, directions: np.ndarray) -> float | None:
    """The smallest capability over the directions' columns at ``q`` (``None`` where none is)."""
    s = _state_or_none(problem, q)
    if s is None:
        return None
    values = []
    for i in range(directions.shape[1]):
        c = numeric_capability(s, directions[:, i], problem.weighting)
        if c.status != "optimal":
            return None
        values.append(c.value)
    return min(values)


def _numeric_quantities(problem: Problem, q: np.ndarray) -> tuple[Quantities, dict]:
    """Eq 1–2's quantities at ``(q, 0)`` from numeric pinocchio, and each frame's rotation."""
    robot, model = problem.robot, problem.robot.model
    data = model.createData()
    v = np.zeros(model.nv)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.rnea(model, data, q, v, v)
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    rows = []
    for contact in robot.contacts:
        fid = model.getFrameId(contact.frame)
        rows.append(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[contact.rows])
    Jc = np.vstack(rows) if rows else np.zeros((0, model.nv))
    if problem.point.frame == COM:
        J = pin.jacobianCenterOfMass(model, data, q)[problem.point.rows]
        position = data.com[0]
    else:
        fid = model.getFrameId(problem.point.frame)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[problem.point.rows]
        position = data.oMf[fid].translation
    rotations = {c.frame: data.oMf[model.getFrameId(c.frame)].rotation for c in robot.contacts}
    x = Quantities(
        M=ca.DM(M), Minv=ca.DM(np.linalg.inv(M)), h=ca.DM(h), B=ca.DM(robot.B), Jc=ca.DM(Jc),
        Jc_bias=ca.DM.zeros(Jc.shape[0], 1), J=ca.DM(J), J_bias=ca.DM.zeros(J.shape[0], 1),
        position=ca.DM(position), free_com=is_free_com(robot, problem.point),
    )  # fmt: skip
    return x, rotations


def check_capability(
    problem: Problem, q: np.ndarray, torques: np.ndarray, alphas: np.ndarray, U: np.ndarray
) -> tuple[list[str], dict]:
    """The independent check of a capability optimum (module docstring).

    Returns the failures (empty when it passed) and what it measured: each direction's LP value
    (``capability_lp``), the reactions at the solver's torques, and the largest violations.
    """
    x, rotations = _numeric_quantities(problem, q)
    mp = torque_mapping(x)
    Jp, center = mp.Jp.full(), mp.pdd_vg.full().ravel()
    Jf, fvg = mp.Jf.full().reshape(-1, problem.robot.k), mp.fvg.full().ravel()
    C, d = contact_cones(problem.robot, q, rotations)
    G, h = reaction_constraints(C, d, Jf, fvg)
    from scipy.optimize import linprog

    tau_max = torque_box(problem.robot, problem.weighting)
    k = tau_max.size
    failures, lp_values, pushed = [], [], []
    worst_cone = worst_box = worst_motion = 0.0
    for i in range(U.shape[1]):
        tau, alpha, u = torques[:, i], float(alphas[i]), U[:, i]
        size = max(1.0, np.abs(tau).max(), np.abs(fvg).max(initial=0.0))
        worst_box = max(worst_box, float(np.max(np.abs(tau) - tau_max, initial=0.0)) / size)
        if G.size:
            worst_cone = max(worst_cone, float(np.max(G @ tau - h, initial=0.0)) / size)
        motion = Jp @ tau + center - alpha * u
        worst_motion = max(worst_motion, float(np.abs(motion).max()) / max(1.0, abs(alpha)))
        pushed.append(reactions(Jf, fvg, tau))
        lp = linprog(
            np.r_[np.zeros(k), -1.0],
            A_ub=np.hstack([G, np.zeros((len(G), 1))]) if G.size else None,
            b_ub=h if G.size else None,
            A_eq=np.hstack([Jp, -u[:, None]]),
            b_eq=-center,
            bounds=[*zip(-tau_max, tau_max, strict=True), (None, None)],
            method="highs",
        )
        if lp.status != 0:
            failures.append(f"direction {i}: the independent LP finds no capability ({lp.message})")
            lp_values.append(None)
            continue
        lp_values.append(float(-lp.fun))
        if abs(alpha - lp_values[-1]) > VALUE_TOLERANCE * max(1.0, abs(alpha)):
            failures.append(
                f"direction {i}: α = {alpha:.10g} differs from the independent LP's "
                f"{lp_values[-1]:.10g}"
            )
    if worst_box > CONE_TOLERANCE:
        failures.append(f"the torques leave their box by {worst_box:.3g}")
    if worst_cone > CONE_TOLERANCE:
        failures.append(f"the reactions leave their friction cones by {worst_cone:.3g}")
    if worst_motion > CONE_TOLERANCE:
        failures.append(f"α u ≠ Jp τ + p̈vg by {worst_motion:.3g} (eq 11)")
    measured = {
        "capability_lp": lp_values,
        "reactions": [r.tolist() for r in pushed],
        "cone_violation": worst_cone,
        "torque_violation": worst_box,
        "motion_residual": worst_motion,
    }
    return failures, measured
