"""The friction capability c(q, u): the objective ``capability``.

The largest acceleration of the point along ``u`` that the torque box and the contacts' friction
cones allow (eq F3, :mod:`optimizer.dynamics.capability`, an LP at each configuration); several
directions: the smallest. Defined wherever the stance can be held (else the LP is empty).

Its maximisation over ``q`` folds the inner LP into the configuration NLP: the torques ``τ_i``
and the acceleration ``α_i`` of each direction become variables beside the configuration, with
eqs 1 and 2 as they stand (the joint accelerations ``q̈_i`` and the contact forces ``f_i`` as
variables too, at ``q̇ = 0``):

    ``M(q) q̈_i + h(q) = B τ_i − Jc(q)ᵀ f_i``,   ``Jc(q) q̈_i = 0``,   ``J(q) q̈_i = α_i u_i``,
    ``C(q)(−f_i) ≤ d``  (eq F1),   ``τ_min ≤ τ_i ≤ τ_max``,   minimised ``−α_i``.

Eqs 3–13 are exactly their solution for ``q̈`` and ``f`` (``Jc`` of full rank), so the feasible
``(q, τ, α)`` are eq F3's, while the rows hold no symbolic ``M⁻¹``: on Solo12 their Jacobian is
28 k instructions, against 1.1 M for eq 11's ``Jp(q) τ`` (40× the C, minutes of compiling).
At a solution, ``α`` is c at ``q`` and ``q`` a local maximiser of c.
The compiled SQP takes the rows as they are (its QP has the cone rows as inequalities), IPOPT
too; each start's ``τ`` and ``α`` come from the LP at the start (:meth:`Capability.start`).

:func:`check_capability` is the independent check of an optimum: ``M``, ``h``, the Jacobians and
the soles' rotations from numeric pinocchio (not the bridge's expressions), the mapping of eqs
3–13 and the cones of eq F1 on those numbers, and the LP solved anew by another solver (scipy's
HiGHS; the NLP's LPs are the compiled simplex's). The solver's torques must lie in the box, its
reactions in their cones (to :data:`CONE_TOLERANCE`), and its α equal the LP's (to
:data:`VALUE_TOLERANCE`).
"""

from __future__ import annotations

from typing import ClassVar

import casadi as ca
import numpy as np

from ..dynamics.capability import lp_pieces, torque_set, torque_set_of
from ..dynamics.ellipsoid import state
from ..dynamics.friction import contact_cones, reactions
from ..dynamics.lp import solve_lp_highs
from ..dynamics.mapping import (
    contact_acceleration,
    equation_of_motion,
    point_acceleration,
    torque_mapping,
)
from ..dynamics.weighting import torque_box
from ..exceptions import DynmanipError, ProblemError
from .base import Lift, ObjectiveKind, Site, register
from .oracle import numeric_quantities

__all__ = ["ALPHA_BOUND", "CONE_TOLERANCE", "VALUE_TOLERANCE", "Capability", "check_capability"]

#: Largest violation of a cone or the torque box (relative to the forces' and torques' size).
CONE_TOLERANCE = 1e-7
#: Largest relative difference between the solver's α and the independent LP's.
VALUE_TOLERANCE = 1e-6

#: Bound on α in the NLP (m/s²): far above any robot's, it keeps the QP's variables boxed.
ALPHA_BOUND = 1e6
#: The initial Hessian approximation on τ and α: nearly flat (the rows are linear in them), so a
#: first step solves the linearised LP rather than a short step toward it.
FLAT = 1e-3


@register
class Capability(ObjectiveKind):
    """c(q, u) under the torque box and the friction cones (the smallest over the directions)."""

    name = "capability"
    directions = "some"
    units = "m/s² (or rad/s²)"
    summary = "the largest acceleration along the direction under the torque box and the cones"
    on_ellipsoid = False
    #: IPOPT first: on Solo12 (16 screened starts along z) it converges in 0.8 s where the
    #: compiled SQP's ridge-following steps (a few mrad each) do not converge in 800 iterations.
    local_solvers = ("ipopt", "sqp")
    #: An adaptive barrier and a 1e-8 optimality tolerance (the constraints' stays 1e-10): on
    #: Solo12 along z (16 screened starts, seeds 0 and 1) the best optimum is 83.46–89.38 m/s²,
    #: where the monotone barrier at 1e-10 ends at 77.29 from every start.
    ipopt_options: ClassVar[dict] = {"tol": 1e-8, "mu_strategy": "adaptive", "max_iter": 1000}
    #: IPOPT from the seeded draws themselves, neither screened nor projected onto the task: on
    #: Solo12 along z (16 starts, seeds 0–5) the best optima are 89.38–97.53 m/s² in 0.67–1.23 s,
    #: against 77.29–97.52 from projected draws and 77.29–89.38 from screened ones.
    screens = False
    projects_starts = False
    logarithmic = False
    designs = True

    def lift(self, site: Site) -> Lift:
        """τ, α, q̈ and the contact forces per direction; eqs 1, 2 and 11 and the cones (F1)."""
        p, x, U = site.problem, site.quantities, site.U
        nv, k, n = p.robot.nv, p.robot.k, U.shape[1]
        l = sum(len(c.axes) for c in p.robot.contacts)  # noqa: E741 - the paper's name
        tau, alpha = ca.SX.sym("tau", k, n), ca.SX.sym("alpha", n)
        qdd, forces = ca.SX.sym("qdd", nv, n), ca.SX.sym("f", l, n)
        C, d = contact_cones(site.robot, site.q)
        rows, cones = [], []
        for i in range(n):
            rows.append(equation_of_motion(x, qdd[:, i], tau[:, i], forces[:, i]))
            if l:
                rows.append(contact_acceleration(x, qdd[:, i]))
            rows.append(point_acceleration(x, qdd[:, i]) - alpha[i] * U[:, i])
            if C.shape[0]:  # the reactions −f in their cones
                cones.append(ca.mtimes(C, -forces[:, i]) - ca.DM(d))
        box, free = torque_box(p.robot, p.weighting), np.full(n * (1 + nv + l), ALPHA_BOUND)
        return Lift(
            minimised=[-alpha[i] for i in range(n)],
            variables=ca.vertcat(ca.vec(tau), alpha, ca.vec(qdd), ca.vec(forces)),
            equalities=ca.vertcat(*rows),
            inequalities=ca.vertcat(*cones) if cones else ca.SX(0, 1),
            lower=np.concatenate([np.tile(-box, n), -free]),
            upper=np.concatenate([np.tile(box, n), free]),
            curvature=np.full(n * (k + 1 + nv + l), FLAT),
        )

    def screened(self, site: Site) -> ca.SX:
        """Eq F2's data at ``q``, then eq 7's ``Jq`` and ``q̈vg``, each flattened row-major.

        (:func:`~optimizer.dynamics.capability.lp_pieces`.)
        """
        m = site.mapping
        pieces = [*lp_pieces(site.robot, site.q, m), m.Jq, m.qdd_vg]
        return ca.vertcat(*(ca.vec(ca.SX(piece).T) for piece in pieces))

    def _solved(self, problem, screened: np.ndarray, U: np.ndarray):
        """Each direction's LP on :meth:`screened`'s numbers, with ``Jq`` and ``q̈vg``.

        ``None`` where an LP has no optimum, or where the data are not finite (the contacts lose
        rank there: eqs 3–13 are not defined).
        """
        if not np.all(np.isfinite(screened)):
            return None
        robot, m = problem.robot, problem.task_dimension
        k, nv = robot.k, robot.nv
        l = sum(len(c.axes) for c in robot.contacts)  # noqa: E741
        rows = screened.size // (k + 1) - m - l - nv
        sizes = np.cumsum([m * k, m, rows * k, rows, l * k, l, nv * k])
        *pieces, Jq, qdd_vg = np.split(np.asarray(screened, dtype=float).ravel(), sizes)
        found = _optimal(torque_set_of(pieces, torque_box(robot, problem.weighting)), U)
        return None if found is None else (found, Jq.reshape(nv, k), qdd_vg)

    def certified(self, problem, screened: np.ndarray, U: np.ndarray) -> tuple[float, dict] | None:
        """The smallest capability over ``U``'s columns from :meth:`screened`'s numbers.

        The compiled simplex (with its checked fallback) on that data: the value, and each
        direction's torques and reactions; ``None`` where an LP has no optimum.
        """
        solved = self._solved(problem, screened, U)
        if solved is None:
            return None
        found = solved[0]
        achieved = {"torques": np.array([c.torques for c in found]).T,
                    "reactions": [c.reactions for c in found]}  # fmt: skip
        return min(c.value for c in found), achieved

    def start(self, problem, screened: np.ndarray, U: np.ndarray) -> np.ndarray | None:
        """Each direction's LP solution at ``q``, and its q̈ and forces (eqs 3 and 7).

        ``None`` where the LP has no optimum (the stance cannot be held there).
        """
        solved = self._solved(problem, screened, U)
        if solved is None:
            return None
        found, Jq, qdd_vg = solved
        torques = [c.torques for c in found]
        qdds = [Jq @ tau + qdd_vg for tau in torques]
        forces = [-c.reactions for c in found]  # eq 1's forces: the reactions' negative
        return np.concatenate([*torques, [c.value for c in found], *qdds, *forces])

    def _solutions(self, problem, q: np.ndarray, U: np.ndarray):
        """Each direction's LP at ``q`` by the numeric state; ``None`` where one has no optimum."""
        try:
            s = state(problem.robot, problem.point, q)
        except DynmanipError:
            return None
        return _optimal(torque_set(s, problem.weighting), U)

    def numeric(self, problem, q: np.ndarray, U: np.ndarray) -> float:
        """The smallest capability over ``U``'s columns, by the LP at ``q``.

        Raises:
            ProblemError: the stance cannot be held at ``q`` (the LP is empty).
        """
        solutions = self._solutions(problem, q, U)
        if solutions is None:
            raise ProblemError("objective: the capability is not defined here (the stance "
                               "cannot be held within the torque box and the cones)")  # fmt: skip
        return min(c.value for c in solutions)

    def check(
        self, problem, q: np.ndarray, variables: np.ndarray | None, U: np.ndarray
    ) -> tuple[list[str], dict]:
        """:func:`check_capability` on the solver's torques and α."""
        k, n = problem.robot.k, U.shape[1]
        if variables is None or variables.size < k * n + n:
            return ["the solver gave no torques to check"], {}
        torques, alphas = variables[: k * n].reshape(n, k).T, variables[k * n : k * n + n]
        failures, measured = check_capability(problem, q, torques, alphas, U)
        found = {"capability": float(alphas.min()), "capabilities": alphas.tolist(),
                 "torques": torques.T.tolist()}  # fmt: skip
        return failures, {**found, **measured}

    def value(self, ellipsoid, U: np.ndarray) -> float:
        """Not a function of the ellipsoid: the capability LP gives it (:meth:`numeric`)."""
        raise NotImplementedError("the capability's value is its LP's (dynamics.capability)")


def _optimal(data, U: np.ndarray) -> list | None:
    """Eq F3 on ``data`` along each column of ``U``; ``None`` where one LP has no optimum."""
    found = [data.capability(U[:, i]) for i in range(U.shape[1])]
    return None if any(c.status != "optimal" for c in found) else found


def check_capability(
    problem, q: np.ndarray, torques: np.ndarray, alphas: np.ndarray, U: np.ndarray
) -> tuple[list[str], dict]:
    """The independent check of a capability optimum (module docstring).

    Returns the failures (empty when it passed) and what it measured: each direction's LP value
    (``capability_lp``), the reactions at the solver's torques, and the largest violations.
    """
    x, rotations = numeric_quantities(problem, q)
    tau_max = torque_box(problem.robot, problem.weighting)
    data = torque_set_of(lp_pieces(problem.robot, q, torque_mapping(x), rotations), tau_max)
    Jp, center, Jf, fvg, G, h = data.Jp, data.center, data.Jf, data.fvg, data.G, data.h
    if not all(np.all(np.isfinite(a)) for a in (Jp, center, Jf, fvg, G, h)):
        return ["the LP's data at q are not finite (the contacts lose rank there)"], {}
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
        lp = solve_lp_highs(*data.capability_lp(u))  # not the compiled simplex the NLP used
        if not lp.optimal:
            failures.append(f"direction {i}: the independent LP finds no capability ({lp.status})")
            lp_values.append(None)
            continue
        lp_values.append(float(lp.value))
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
