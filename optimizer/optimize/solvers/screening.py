"""Global screening for the multi-start.

Many sampled configurations, each projected cheaply onto the task and ranked by the objective, so
the local solver starts only from the best distinct ones.

One compiled C call screens a batch of samples. For each sample ``q`` it takes
:data:`PROJECTION_STEPS` damped Gauss–Newton steps onto the task equalities ``g(q) = 0`` (task
position, orientation, held contacts)

    δ = −Jᵀ (J Jᵀ + μ I)⁻¹ g(q),    q ← clip(q ⊕ δ)    (clipped onto the joint limits)

and returns the projected configuration, its largest residual (an orientation error on the
half-turn branch counts as unmet) and the objective ``f`` there
(``−log`` of d, s or the volume). Samples that reach the task within :data:`REACHED` are ranked
by the metric; the best ones at least :data:`SEPARATION` apart (tangent distance) become starts.
The local solver (:mod:`optimizer.optimize.solvers.local`) then meets the task exactly.
"""

from __future__ import annotations

from collections.abc import Iterator

import casadi as ca
import numpy as np
import pinocchio as pin

from ...exceptions import DynmanipError
from ...model.bridge import cache_root
from ...model.codegen import CompiledFunction
from ..problem.parameters import Parameters
from .nlp import ConfigurationNLP

#: Gauss–Newton steps per sample, and their damping μ.
PROJECTION_STEPS = 6
DAMPING = 1e-6
#: Samples screened per compiled call.
BATCH = 64
#: A projected sample counts as on the task when its largest residual is below this.
REACHED = 1e-4
#: Smallest tangent distance between two screened starts.
SEPARATION = 0.1


def _projection_function(nlp: ConfigurationNLP):
    """``(q, u, target) -> (q_projected, residual, f)`` for one sample, as a CasADi Function."""
    robot, sym = nlp.problem.robot, nlp.symbols
    lower, upper = nlp.limits.q_lower, nlp.limits.q_upper
    # An objective with variables of its own is ranked by what it screens (Screen.project).
    f = sym["f"] if sym["screened"] is None else sym["screened"]
    local = ca.Function(
        "screen_local",
        [sym["q_ref"], sym["U"], sym["target"], sym["x"]],
        [f, sym["task"], ca.jacobian(sym["task"], sym["x"]), sym["branch"]],
    )
    q = ca.MX.sym("q", robot.nq)
    u = ca.MX.sym("u", sym["U"].shape[0])
    goal = ca.MX.sym("target", sym["target"].shape[0])
    zero = ca.DM.zeros(robot.nv)
    clip_lo, clip_hi = ca.DM(np.maximum(lower, -1e20)), ca.DM(np.minimum(upper, 1e20))
    current = q
    for _ in range(PROJECTION_STEPS):
        _, g, J, _ = local(current, u, goal, zero)
        if nlp.n_task:
            gram = ca.mtimes(J, J.T) + DAMPING * ca.DM.eye(nlp.n_task)
            delta = -ca.mtimes(J.T, ca.solve(gram, g))
            current = robot.symbolic.integrate(current, delta)
        current = ca.fmin(ca.fmax(current, clip_lo), clip_hi)
    f, g, _, branch = local(current, u, goal, zero)
    # off the half-turn branches of an orientation error (see optimizer.optimize.solvers.nlp)
    residual = ca.mmax(ca.vertcat(ca.fabs(g), ca.fmax(branch, 0), 0))
    return ca.Function("screen", [q, u, goal], [current, residual, f])


class Screen:
    """The compiled screening of one NLP's samples.

    Compiled on first use, cached on disk; thread-safe.
    """

    def __init__(self, nlp: ConfigurationNLP) -> None:
        robot = nlp.problem.robot
        one = _projection_function(nlp)
        q = ca.MX.sym("q", robot.nq, BATCH)
        u, goal = ca.MX.sym("u", one.size1_in(1)), ca.MX.sym("target", one.size1_in(2))
        projected, residual, f = one.map(BATCH)(
            q, ca.repmat(u, 1, BATCH), ca.repmat(goal, 1, BATCH)
        )
        batch = ca.Function("screen_batch", [q, u, goal], [projected, residual, f])
        self._batch = CompiledFunction(batch, cache_root() / robot.symbolic.key, "screen")
        self._problem = nlp.problem
        # ranked by what the objective screens (its LP, …), not by exp(−f)
        self._numeric = nlp.symbols["screened"] is not None

    def project(self, samples: np.ndarray, u: np.ndarray, target: np.ndarray):
        """``(q, residual, metric)`` for ``samples`` (``n × nq``).

        Projected configurations, their largest task residuals and the metric there (the kind's
        value from the NLP's ``f``: ``exp(−f)`` for a log kind; 0 where not defined).
        """
        n, nq = samples.shape
        qs, residuals, metrics = np.empty((n, nq)), np.empty(n), np.empty(n)
        for start in range(0, n, BATCH):
            chunk = samples[start : start + BATCH]
            padded = np.vstack([chunk, np.repeat(chunk[-1:], BATCH - len(chunk), axis=0)])
            q, r, f = self._batch(padded.T, u, target)
            k = len(chunk)
            qs[start : start + k], residuals[start : start + k] = q.T[:k], r.ravel()[:k]
            if self._numeric:
                metric = self._rank(np.asarray(f)[:, :k], r.ravel()[:k], u)
            else:  # the kind's value from what the NLP minimises (exp(−f) for the log kinds)
                kind = self._problem.objective.spec
                with np.errstate(over="ignore", invalid="ignore"):
                    metric = np.array([kind.metric(v) for v in np.asarray(f).ravel()[:k]])
            metrics[start : start + k] = np.where(np.isfinite(metric), metric, 0.0)
        return qs, residuals, metrics

    def _rank(self, screened: np.ndarray, residuals: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The objective's rank of the samples on the task (0 elsewhere, or undefined)."""
        p = self._problem
        metrics = np.zeros(len(residuals))
        for i in np.flatnonzero(residuals <= REACHED):
            try:
                found = p.objective.spec.certified(p, screened[:, i], u[:, None])
                metrics[i] = -np.inf if found is None else found[0]
            except DynmanipError:
                continue
        return np.where(np.isfinite(metrics), metrics, 0.0)


def probe(screen: Screen, samples: np.ndarray, parameters: Parameters) -> float:
    """The smallest task residual of ``samples`` projected onto the task.

    The evidence behind an ``infeasible`` status: a residual within :data:`REACHED` shows the task
    reachable, so starts that all missed it say nothing about the target (give more, or others).
    """
    _, residuals, _ = screen.project(samples, parameters.direction, parameters.target)
    return float(residuals.min())


def distinct(problem, candidates: list, tol: float = 1e-4) -> list:
    """The candidates (anything with ``q`` and ``value``) farther than ``tol`` apart, best first."""
    model = problem.robot.model
    kept: list = []
    for c in sorted(candidates, key=lambda c: -c.value):
        if apart(model, c.q, [k.q for k in kept], tol):
            kept.append(c)
    return kept


def apart(model: pin.Model, q: np.ndarray, kept, distance: float) -> bool:
    """Whether ``q`` lies farther than ``distance`` from every configuration in ``kept``.

    Whether ``q`` lies farther than ``distance`` (the norm of ``pin.difference``, a tangent vector)
    from every configuration in ``kept``.
    """
    return all(np.linalg.norm(pin.difference(model, k, q)) > distance for k in kept)


def screened_starts(
    screen: Screen,
    model: pin.Model,
    samples: Iterator[np.ndarray],
    count: int,
    parameters: Parameters,
) -> list[np.ndarray]:
    """At most ``count`` starts.

    The first sample (the reference) as it is, then the projected samples that reach the task, best
    metric first, each at least :data:`SEPARATION` from those already chosen. Fewer than ``count``
    when fewer samples reach the task distinctly.
    """
    drawn = np.array(list(samples))
    reference, rest = drawn[0], drawn[1:]
    if not len(rest):
        return [reference]
    qs, residuals, metrics = screen.project(rest, parameters.direction, parameters.target)
    order = np.argsort(-np.where(residuals <= REACHED, metrics, -np.inf), kind="stable")
    chosen = [reference]
    for i in order:
        if len(chosen) == count or residuals[i] > REACHED or metrics[i] <= 0:
            break
        if apart(model, qs[i], chosen, SEPARATION):
            chosen.append(qs[i])
    return chosen
