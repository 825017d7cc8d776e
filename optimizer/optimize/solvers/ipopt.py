"""IPOPT on the configuration NLP.

The cold and the warm-started solver, and the feasibility projection of a start onto the task. Built
once per problem structure (they live in the compiled-problem cache,
:mod:`optimizer.optimize.solvers.cache`).

Where the objective is not defined (A loses rank), IPOPT's evaluations return NaN and it
backtracks; those evaluations print nothing (``show_eval_warnings`` off).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...progress import interrupted
from ..problem.parameters import Parameters
from .nlp import ConfigurationNLP

__all__ = ["IPOPT_OPTIONS", "POOL", "IpoptPool", "IpoptSolvers", "Projection", "Solved"]

#: IPOPT's options: tight tolerances, the joint limits never relaxed.
IPOPT_OPTIONS = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-10,
    "constr_viol_tol": 1e-10,
    "max_iter": 300,
    "honor_original_bounds": "yes",
    "bound_relax_factor": 0.0,
}
_OPTIONS = {"ipopt": IPOPT_OPTIONS, "print_time": 0, "show_eval_warnings": False}
#: IPOPT solver sets one problem structure keeps at most: one per thread solving at once (a
#: caller beyond waits for one to be free).
POOL = 4
#: A cold max-min's ``t`` where a minimised value is not defined at the start (−log 1e-300).
UNDEFINED = 690.0
#: A projection meets the task when its largest residual is below this.
FEASIBLE = 1e-8


@dataclass(frozen=True)
class Projection:
    """A start moved onto the task: ``q``, whether it meets the task, and its residual."""

    q: np.ndarray
    feasible: bool
    violation: float


@dataclass(frozen=True)
class Solved:
    """One IPOPT solve.

    ``q``, IPOPT's ``stats``, the largest constraint ``violation``, the ``dual`` values for a warm
    start ``(lam_x, lam_g, t)``, ``metric``, the solver's own final value of the objective, and
    ``variables``, the objective's own (the capability's torques and α).
    """

    q: np.ndarray
    stats: dict
    violation: float
    dual: tuple
    metric: float
    variables: np.ndarray

    @property
    def converged(self) -> bool:
        """IPOPT succeeded and the task constraints hold to the feasibility tolerance."""
        return bool(self.stats.get("success", False)) and self.violation <= FEASIBLE


#: How IPOPT through CasADi reports a solve that Ctrl-C stopped: CasADi takes the interrupt as an
#: exception of its own and returns, which would let the work run on. The NLPs here are pure
#: SX (no Python callbacks), so nothing else throws inside a solve.
_STOPPED = ("NonIpopt_Exception_Thrown", "User_Requested_Stop")


def run_ipopt(solver: ca.Function, **args) -> tuple[dict, dict]:
    """One IPOPT solve through CasADi: its solution and its stats.

    Ctrl-C becomes :class:`KeyboardInterrupt` however CasADi reports it: a return status of
    :data:`_STOPPED` (CasADi returns as if the solve had finished), or a ``RuntimeError`` naming
    the interrupt (when it arrives in CasADi's own call around IPOPT).

    Args:
        solver: an ``nlpsol`` IPOPT solver.
        **args: its inputs (``x0``, ``p``, ``lbx``, ...).

    Returns:
        ``(solution, stats)``.

    Raises:
        KeyboardInterrupt: Ctrl-C stopped the solve.
    """
    try:
        sol = solver(**args)
    except RuntimeError as error:
        if "KeyboardInterrupt" in str(error) or interrupted():
            raise KeyboardInterrupt from None
        raise
    stats = solver.stats()
    if stats.get("return_status") in _STOPPED or interrupted():
        raise KeyboardInterrupt
    return sol, stats


class IpoptSolvers:
    """The IPOPT solvers of one NLP (CasADi's ``nlpsol``).

    The IPOPT solvers of one NLP (CasADi's ``nlpsol``; calls are serialised by the compiled-problem
    cache).
    """

    def __init__(self, nlp: ConfigurationNLP) -> None:
        self.nlp = nlp
        problem = {
            "x": nlp.variables,
            "p": nlp.parameter_symbols,
            "f": nlp.objective,
            "g": nlp.constraints,
        }
        own = {**IPOPT_OPTIONS, **nlp.kind.ipopt_options}  # the objective's own, if any
        self.cold = ca.nlpsol("configuration", "ipopt", problem, {**_OPTIONS, "ipopt": own})
        warm = dict(
            own,
            warm_start_init_point="yes",
            warm_start_bound_push=1e-9,
            warm_start_mult_bound_push=1e-9,
            mu_init=1e-7,
        )
        self.warm = ca.nlpsol("tracking", "ipopt", problem, {**_OPTIONS, "ipopt": warm})
        # The closest tangent vector to x_start that meets the task constraints.
        x, sym = nlp.symbols["x"], nlp.symbols
        x_start = ca.SX.sym("x_start", nlp.nv)
        feasibility = {
            "x": x,
            "p": ca.vertcat(sym["q_ref"], sym["target"], x_start),
            "f": 0.5 * ca.sumsqr(x - x_start),
            "g": nlp.task_constraints,
        }
        self.projector = (
            ca.nlpsol("projection", "ipopt", feasibility, _OPTIONS) if nlp.n_task else None
        )

    def project(self, q_start: np.ndarray, target: np.ndarray) -> Projection:
        """``q_start`` moved onto the task constraints (unchanged without any)."""
        nlp = self.nlp
        if self.projector is None:
            return Projection(q_start, True, 0.0)
        lbx, ubx = nlp.limits.at(q_start)
        lbg = np.concatenate([np.zeros(nlp.n_task), np.full(nlp.n_branch, -np.inf)])
        sol, _ = run_ipopt(
            self.projector,
            x0=np.zeros(nlp.nv),
            p=np.concatenate([q_start, target, np.zeros(nlp.nv)]),
            lbx=lbx,
            ubx=ubx,
            lbg=lbg,
            ubg=np.zeros(lbg.size),
        )
        x = sol["x"].full().ravel()
        g = sol["g"].full().ravel()
        violation = float(max(np.abs(g[: nlp.n_task]).max(initial=0.0),
                              g[nlp.n_task :].max(initial=0.0)))  # fmt: skip
        q = nlp.configuration(q_start, x).full().ravel()
        return Projection(q, violation <= FEASIBLE, violation)

    def solve(self, q_ref: np.ndarray, parameters: Parameters, warm: tuple | None = None) -> Solved:
        """IPOPT from ``q_ref`` (the tangent origin).

        ``warm``: the ``dual`` of a previous :class:`Solved` to start from. The objective's own
        variables start where it puts them at ``q_ref`` (the capability's LP there); a cold
        max-min starts ``t`` at the largest of its minimised values there.
        """
        nlp = self.nlp
        lbx, ubx = nlp.bounds(q_ref)
        lbg, ubg = nlp.constraint_bounds()
        nv, n_w = nlp.nv, nlp.n_w
        x0 = np.zeros(nv + n_w + nlp.n_t)
        x0[nv : nv + n_w] = w0 = nlp.start(q_ref, parameters)
        args = {
            "x0": x0,
            "p": nlp.parameters(q_ref, parameters),
            "lbx": lbx,
            "ubx": ubx,
            "lbg": lbg,
            "ubg": ubg,
        }
        solver = self.cold
        if warm is not None:
            args["lam_x0"], args["lam_g0"], epigraph = warm
            solver = self.warm
        elif nlp.n_t:
            values = nlp.minimised(q_ref, np.zeros(nv), w0, parameters.columns).full()
            epigraph = float(np.max(np.where(np.isfinite(values), values, UNDEFINED)))
        if nlp.n_t:
            x0[-1] = epigraph
        sol, stats = run_ipopt(solver, **args)
        x = sol["x"].full().ravel()
        q = nlp.configuration(q_ref, x[:nv]).full().ravel()
        violation = nlp.violation(sol["g"].full().ravel())
        dual = (sol["lam_x"].full().ravel(), sol["lam_g"].full().ravel(), x[-1] if nlp.n_t else 0.0)
        metric = nlp.metric(float(sol["f"]))
        return Solved(q, stats, violation, dual, metric, x[nv : nv + n_w])


class IpoptPool:
    """IPOPT's solvers of one NLP, one set per thread solving at once (IPOPT keeps its memory).

    :meth:`checkout` lends a set to one caller; a set is built when none is free, up to
    :data:`POOL`, after which callers wait. Thread-safe.
    """

    def __init__(self, nlp: ConfigurationNLP) -> None:
        self.nlp = nlp
        self._free = [IpoptSolvers(nlp)]
        self._built = 1
        self._ready = threading.Condition()

    @contextmanager
    def checkout(self) -> Iterator[IpoptSolvers]:
        """A solver set for this thread's solves, given back on leaving the block.

        Returns:
            The set (a context manager's value).
        """
        with self._ready:
            while not self._free and self._built >= POOL:
                self._ready.wait()
            solvers = self._free.pop() if self._free else None
            self._built += solvers is None
        if solvers is None:
            try:
                solvers = IpoptSolvers(self.nlp)
            except BaseException:
                with self._ready:
                    self._built -= 1
                    self._ready.notify()
                raise
        try:
            yield solvers
        finally:
            with self._ready:
                self._free.append(solvers)
                self._ready.notify()
