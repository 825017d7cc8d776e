"""The symbolic NLP of a design over its tasks.

Every task ``i`` (a :class:`~optimizer.optimize.problem.Problem` maximising d, s, the volume or the
capability) has its own tangent vector ``x_i`` at its reference, ``q_i = q_ref,i ⊕ x_i``, and the
objective's own variables ``w_i`` where its kind lifts some (the capability's torques, α, q̈ and
forces, with its rows: :meth:`~optimizer.objectives.base.ObjectiveKind.lift`); all share the
design parameters ``p``.
The rigid-body quantities are the bridge's functions of ``(q, E p)``
(:attr:`~optimizer.design.design.Design.selection`), so each task's constraints and
``log d_ij`` (eq 33, one per direction ``j``) are the configuration NLP's, written once
(:func:`~optimizer.optimize.solvers.nlp.task_constraints`, :mod:`optimizer.dynamics.metrics`). A
gear
factor ``g`` scales the torque limits: ``Wτ⁻¹ → G Wτ⁻¹ G``, ``G = diag(g)`` (eq 18).

The objective, in epigraph form (``t_i ≤ log d_ij`` for every direction of task ``i``; for the
capability ``t_i ≤ α_ij``, its value itself):

- ``worst``: ``max t`` with ``t ≤ t_i`` — the smallest d over the tasks;
- ``mean``: ``max log(Σ exp t_i / n)`` — the log of the tasks' mean d.

Budgets are ``Σ wᵢ pᵢ`` (≤ or =) and, for products, ``Σ log pᵢ`` against the bound's log.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..dynamics import metrics
from ..dynamics.mapping import torque_mapping
from ..dynamics.quantities import evaluate
from ..dynamics.weighting import AccelerationBounds
from ..exceptions import DesignError
from ..model.limits import tangent_limits
from ..objectives import objective_kind, objective_names
from ..objectives.base import Lift, Site
from ..optimize.problem import Problem
from ..optimize.solvers.nlp import task_constraints
from ..validate import sequence
from .design import Design

__all__ = [
    "MAX_DESIGN_DOFS",
    "MAX_TASKS",
    "OBJECTIVES",
    "DesignNLP",
    "DesignedRobot",
    "check_objective",
    "check_tasks",
]

OBJECTIVES = ("worst", "mean")
#: Most tasks a design takes, and most configuration coordinates over all its tasks (the joint
#: NLP's build grows with both: 6 Talos tasks, 16 Panda tasks).
MAX_TASKS, MAX_DESIGN_DOFS = 16, 256


class _Bound:
    """A design's symbolic model with its slots' input bound to ``P`` (an expression or numbers).

    A design whose fields set no slot (gears without armature: only the torque limits move)
    has a model without ``p``: its functions are called as they are.
    """

    def __init__(self, symbolic, P) -> None:
        self._s, self._P = symbolic, (P,) if symbolic.np else ()
        self.model, self.nq, self.nv = symbolic.model, symbolic.nq, symbolic.nv
        self.integrate, self.difference = symbolic.integrate, symbolic.difference
        self.frame_id = symbolic.frame_id

    def M(self, q):
        return self._s.M(q, *self._P)

    def Minv(self, q):
        return self._s.Minv(q, *self._P)

    def h(self, q, v):
        return self._s.h(q, v, *self._P)

    def com(self, q, v):
        return self._s.com(q, v, *self._P)

    def frame(self, name: str):
        function = self._s.frame(name)
        return lambda q, v: function(q, v, *self._P)


class DesignedRobot:
    """The design's robot whose symbolic model is a function of ``p`` (everything else its own)."""

    def __init__(self, design: Design, p) -> None:
        self._robot = design.robot
        self.symbolic = _Bound(design.symbolic, ca.mtimes(ca.DM(design.selection), p))

    def __getattr__(self, name: str):
        return getattr(self._robot, name)


def check_objective(objective: str) -> str:
    """``objective`` when it is one of :data:`OBJECTIVES`, else :class:`DesignError`."""
    if objective not in OBJECTIVES:
        raise DesignError(f"objective: give 'worst' or 'mean', got {objective!r}")
    return objective


def check_tasks(design: Design, tasks: Sequence[Problem]) -> tuple[Problem, ...]:
    """The tasks, each a d-maximising problem on the design's robot, or :class:`DesignError`."""
    if not isinstance(design, Design):
        raise DesignError(f"design: give a Design, got {type(design).__name__}")
    if isinstance(tasks, Problem):
        tasks = [tasks]
    tasks = sequence(tasks, "tasks", "Problems (one per task)", DesignError)
    if not 1 <= len(tasks) <= MAX_TASKS:
        raise DesignError(f"tasks: give 1 to {MAX_TASKS} problems, got {len(tasks)}")
    nv = design.robot.nv
    if len(tasks) * nv > MAX_DESIGN_DOFS:
        raise DesignError(
            f"tasks: {len(tasks)} tasks of {nv} dofs make {len(tasks) * nv} configuration "
            f"coordinates; a design takes at most {MAX_DESIGN_DOFS}: give at most "
            f"{MAX_DESIGN_DOFS // nv} tasks"
        )
    gears = any(r.torque_column is not None for r in design.resolved)
    for i, task in enumerate(tasks):
        if not isinstance(task, Problem):
            raise DesignError(f"tasks[{i}]: give a Problem, got {type(task).__name__}")
        if task.robot.key != design.robot.key:
            raise DesignError(f"tasks[{i}]: its robot is not the design's ({design.robot.name!r})")
        if not task.objective.spec.designs:
            raise DesignError(
                f"tasks[{i}].objective: a design takes the objectives "
                f"{[n for n in objective_names() if objective_kind(n).designs]}, not "
                f"{task.objective.kind!r}; e.g. give maximize_length(direction)"
            )
        kind, first = task.objective.spec, tasks[0].objective.spec
        if not (kind is first or (kind.logarithmic and first.logarithmic)):
            raise DesignError(
                f"tasks[{i}].objective: {kind.name!r} cannot be weighed against "
                f"{tasks[0].objective.kind!r} (different units); give every task that kind"
            )
        if gears and not kind.on_ellipsoid:
            raise DesignError(
                f"tasks[{i}].objective: gear(...) scales torque limits, which bound the "
                f"{kind.name} objective's own torques as numbers; drop the gears"
            )
        if gears and isinstance(task.weighting, AccelerationBounds):
            raise DesignError(
                f"tasks[{i}].weighting: gear(...) scales torque limits, which acceleration "
                "bounds do not use; give torque bounds or drop the gears"
            )
    return tasks


def _lift(design: Design, task: Problem, robot: DesignedRobot, q, p) -> tuple[Lift, ca.SX | None]:
    """``task``'s objective lifted at ``q`` and ``p`` (its kind's), the gears in ``A``.

    With what its kind screens at ``q`` (the start of its own variables), or ``None``.
    """
    x = evaluate(robot, task.point, q, ca.DM.zeros(robot.nv))
    m = torque_mapping(x)

    def manipulability():
        if isinstance(task.weighting, AccelerationBounds):
            reduction = task.weighting.reduction_at(task.robot, task.point, task.reference)
            return task.weighting.manipulability_matrix(robot, x, m, reduction)
        G = ca.diag(ca.vertcat(*design.gears(p)))
        winv = task.weighting.torque_weight_inverse(task.robot, x, m)
        return metrics.manipulability_matrix(m.Jp, ca.mtimes([G, winv, G]))

    U = np.array(task.objective.directions, dtype=float).reshape(-1, task.task_dimension).T
    site = Site(task, q, x, m, ca.DM(U), manipulability, robot)
    kind = task.objective.spec
    lift = kind.lift(site)
    return lift, (kind.screened(site) if lift.variables.shape[0] else None)


class DesignNLP:
    """The NLP over ``w = (p, x_1 … x_n, t)`` with parameters ``(q_ref,1 … q_ref,n)``.

    Also, per task, the NLP at fixed ``p`` (:meth:`task_problem`) the sweep, the sensitivities and
    the polish solve.
    """

    def __init__(self, design: Design, tasks: Sequence[Problem], objective: str = "worst") -> None:
        self.design, self.tasks = design, check_tasks(design, tasks)
        self.objective = check_objective(objective)
        if self.objective == "mean" and not self.tasks[0].objective.spec.logarithmic:
            raise DesignError(
                f"objective: 'mean' is the log of the tasks' mean value, for d, s and the "
                f"volume; give 'worst' for {self.tasks[0].objective.kind!r}"
            )
        n_p = len(design.names)
        p = ca.SX.sym("p", n_p)
        robot = DesignedRobot(design, p)
        nq, nv = design.robot.nq, design.robot.nv
        self.p, self.n_p, self.nv = p, n_p, nv
        self.x, self.q_ref, self.t, self.q = [], [], [], []
        self.equalities, self.branches, self.epigraphs, self.logs = [], [], [], []
        self.w, self.lifts, self.screened = [], [], []
        for i, task in enumerate(self.tasks):
            x, q_ref, t = ca.SX.sym(f"x{i}", nv), ca.SX.sym(f"q_ref{i}", nq), ca.SX.sym(f"t{i}")
            q = robot.symbolic.integrate(q_ref, x)
            target = ca.DM(task.target) if task.target is not None else ca.DM(0, 1)
            g, branch = task_constraints(task, q, target, robot=robot)
            lift, screened = _lift(design, task, robot, q, p)
            logs = [-value for value in lift.minimised]  # log d_ij, or the capability's α_ij
            self.x.append(x), self.q_ref.append(q_ref), self.t.append(t), self.q.append(q)
            self.w.append(lift.variables), self.lifts.append(lift), self.screened.append(screened)
            self.equalities.append(ca.vertcat(lift.equalities, *g))
            self.branches.append(ca.vertcat(*branch, lift.inequalities))
            self.epigraphs.append(ca.vertcat(*[t - lg for lg in logs]))
            self.logs.append(logs)
        self.configuration = ca.Function("q", [q_ref, x], [q])
        named = {n: p[j] for j, n in enumerate(design.names)}
        self.budget_eq, self.budget_ineq = [], []
        for b in design.budgets:
            if b.kind == "product":
                value = sum(ca.log(named[n]) for n in b.parameters) - np.log(b.bound)
            else:
                value = b.value(named) - b.bound
            (self.budget_ineq if b.equal is None else self.budget_eq).append(value)
        self.limits = [tangent_limits(t.robot.model, t.lower, t.upper) for t in self.tasks]
        #: The tasks' values are logs (d, s, the volume: ``exp t``) or values themselves (α).
        self.logarithmic = self.tasks[0].objective.spec.logarithmic

    def value(self, t: float) -> float:
        """A task's value from its epigraph variable ``t`` (its kind's metric of ``−t``)."""
        return self.tasks[0].objective.spec.metric(-t)

    # -- the joint NLP ----------------------------------------------------------------------------
    def joint_problem(self) -> tuple[dict, np.ndarray, np.ndarray]:
        """``(nlp, lbg, ubg)`` of the joint NLP for ``nlpsol``: variables ``(p, x…, w…, t…, s)``."""
        s = ca.SX.sym("s")  # the worst case's t, or unused
        t = ca.vertcat(*self.t)
        if self.objective == "worst":
            f = -s
            link = [s - t]
        else:  # s is fixed at 0 by its bounds
            f = -ca.log(ca.sum1(ca.exp(t)) / len(self.tasks))
            link = []
        eq = ca.vertcat(*self.equalities, *self.budget_eq)
        ineq = ca.vertcat(*self.branches, *self.epigraphs, *self.budget_ineq, *link)
        nlp = {
            "x": ca.vertcat(self.p, *self.x, *self.w, t, s),
            "p": ca.vertcat(*self.q_ref),
            "f": f,
            "g": ca.vertcat(eq, ineq),
        }
        lbg = np.concatenate([np.zeros(eq.shape[0]), np.full(ineq.shape[0], -np.inf)])
        return nlp, lbg, np.zeros(eq.shape[0] + ineq.shape[0])

    def joint_bounds(self, q_refs: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on ``(p, x…, w…, t…, s)`` at the tasks' references."""
        lo, hi = [self.design.lower], [self.design.upper]
        for limits, q_ref in zip(self.limits, q_refs, strict=True):
            a, b = limits.at(q_ref)
            lo.append(a), hi.append(b)
        lo += [lift.lower for lift in self.lifts]
        hi += [lift.upper for lift in self.lifts]
        free = np.full(len(self.tasks) + 1, np.inf)
        if self.objective == "mean":
            free[-1] = 0.0
        return np.concatenate([*lo, -free]), np.concatenate([*hi, free])

    # -- one task at a fixed design -------------------------------------------------------------
    def task_problem(self, i: int) -> tuple[dict, np.ndarray, np.ndarray]:
        """``(nlp, lbg, ubg)`` of task ``i`` alone.

        Variables ``(x_i, w_i, t_i)``, parameters ``(p, q_ref,i)``, objective
        ``−t_i = −min_j log d_ij`` (or the smallest α_ij of a capability).
        """
        eq = self.equalities[i]
        ineq = ca.vertcat(self.branches[i], self.epigraphs[i])
        nlp = {
            "x": ca.vertcat(self.x[i], self.w[i], self.t[i]),
            "p": ca.vertcat(self.p, self.q_ref[i]),
            "f": -self.t[i],
            "g": ca.vertcat(eq, ineq),
        }
        lbg = np.concatenate([np.zeros(eq.shape[0]), np.full(ineq.shape[0], -np.inf)])
        return nlp, lbg, np.zeros(eq.shape[0] + ineq.shape[0])

    def task_bounds(self, i: int, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on ``(x_i, w_i, t_i)`` at ``q_ref``."""
        a, b = self.limits[i].at(q_ref)
        lift = self.lifts[i]
        return np.r_[a, lift.lower, -np.inf], np.r_[b, lift.upper, np.inf]
