"""The solvers of one design NLP, cached by the library.

IPOPT on the joint NLP over ``(p, q_1 … q_n)`` and on each task at a fixed design, and the
functions that read a solution: the tasks' configurations, ``log d_ij``, and the sensitivity of
each task's optimum to ``p`` (the envelope theorem: at a local optimum ``x*(p)`` with multipliers
``λ*``, ``d f*/dp = ∂L/∂p (x*, p, λ*)`` with ``L = f + λᵀ g``; here ``f = −log d_i``).

Entries are keyed by the design and the tasks (every number in them), at most
:data:`DESIGN_CACHE` (``$DYNMANIP_DESIGN_CACHE``) and :data:`DESIGN_MEMORY` MiB; the IPOPT calls
on one entry are serialised by its lock (an ``nlpsol`` is not safe to call from two threads).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..caching import LRU, cache_size, resident_bytes
from ..optimize.problem import Problem
from ..optimize.solvers.ipopt import IPOPT_OPTIONS
from ..progress import report
from .design import Design
from .nlp import DesignNLP

__all__ = ["DESIGN_CACHE", "CompiledDesign", "compiled_design"]

DESIGN_CACHE = 8
DESIGN_MEMORY = 1024
#: Above this many operations in the joint NLP's expressions, IPOPT approximates the Hessian
#: (L-BFGS) instead of differentiating twice.
EXACT_HESSIAN_OPERATIONS = 60_000


def _options(exact: bool) -> dict:
    ipopt = dict(IPOPT_OPTIONS, max_iter=1000)
    if not exact:
        ipopt.update(hessian_approximation="limited-memory", tol=1e-9, constr_viol_tol=1e-10)
    return {"ipopt": ipopt, "print_time": 0, "show_eval_warnings": False, "calc_lam_p": False}


class CompiledDesign:
    """A :class:`DesignNLP` and its IPOPT solvers (built once, used under :attr:`lock`)."""

    def __init__(self, design: Design, tasks: Sequence[Problem], objective: str) -> None:
        start, memory = time.perf_counter(), resident_bytes()
        report("design", f"building the design NLP: {len(design.names)} parameters, "
               f"{len(tasks)} tasks, objective {objective}")  # fmt: skip
        self.nlp = nlp = DesignNLP(design, tasks, objective)
        self.lock = threading.Lock()
        problem, self.lbg, self.ubg = nlp.joint_problem()
        operations = ca.Function("size", [problem["x"], problem["p"]], [problem["f"], problem["g"]])
        self.operations = int(operations.n_instructions())
        self.exact = self.operations <= EXACT_HESSIAN_OPERATIONS
        self.joint = ca.nlpsol("design", "ipopt", problem, _options(self.exact))
        self.variables, self.parameters = problem["x"], problem["p"]
        self.tasks, self.sensitivity = [], []
        for i in range(len(nlp.tasks)):
            task, lbg, ubg = nlp.task_problem(i)
            solver = ca.nlpsol(f"task{i}", "ipopt", task, _options(True))
            lam = ca.SX.sym("lam", task["g"].shape[0])
            lagrangian = task["f"] + ca.dot(lam, task["g"])
            gradient = ca.jacobian(lagrangian, nlp.p)
            sens = ca.Function(f"sens{i}", [task["x"], task["p"], lam], [gradient])
            self.tasks.append((solver, lbg, ubg))
            self.sensitivity.append(sens)
        #: ``(w, q_refs) -> q``: every task's configuration at the joint NLP's variables.
        self.configurations = ca.Function("q", [self.variables, ca.vertcat(*nlp.q_ref)],
                                          [ca.vertcat(*nlp.q)])  # fmt: skip
        #: Per task ``(p, q, w) -> log d_ij`` (or α_ij) at ``q`` (the epigraph's start).
        self.logs = [
            ca.Function(f"logs{i}", [nlp.p, q_ref, x, w], [ca.vertcat(*lg)])
            for i, (q_ref, x, w, lg) in enumerate(
                zip(nlp.q_ref, nlp.x, nlp.w, nlp.logs, strict=True)
            )
        ]
        #: Per task with variables of its own ``(p, q) ->`` what its kind screens (their start).
        self.screened = [
            None if sc is None else ca.Function(f"screened{i}", [nlp.p, q_ref, x], [sc])
            for i, (q_ref, x, sc) in enumerate(zip(nlp.q_ref, nlp.x, nlp.screened, strict=True))
        ]
        self.build_time = time.perf_counter() - start
        self.nbytes = max(0, resident_bytes() - memory)
        report("design", f"built the design NLP in {self.build_time:.1f} s "
               f"({self.variables.shape[0]} variables, {self.operations} operations)")  # fmt: skip

    def size(self) -> dict:
        """The joint NLP's size and build time."""
        return {
            "variables": int(self.variables.shape[0]),
            "constraints": int(self.lbg.size),
            "equalities": int(np.sum(self.lbg == 0)),
            "operations": self.operations,
            "exact_hessian": self.exact,
            "build_time": self.build_time,
        }


def _task_key(task: Problem) -> tuple:
    def raw(x):
        return None if x is None else np.asarray(x, dtype=float).tobytes()

    return (task.structure_key(), raw(task.target), repr(task.objective.directions))


_cache: LRU[CompiledDesign] = LRU(
    cache_size("DYNMANIP_DESIGN_CACHE", DESIGN_CACHE),
    max_bytes=cache_size("DYNMANIP_DESIGN_MEMORY", DESIGN_MEMORY) * 2**20,
    weigh=lambda entry: entry.nbytes,
)


def compiled_design(design: Design, tasks: Sequence[Problem], objective: str) -> CompiledDesign:
    """The cached :class:`CompiledDesign` of ``design`` over ``tasks`` (built on first use)."""
    key = (design.key, tuple(_task_key(t) for t in tasks), objective)
    return _cache.get(key, lambda: CompiledDesign(design, tasks, objective))
