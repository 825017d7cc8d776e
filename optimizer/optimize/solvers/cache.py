"""The compiled-problem cache.

What the solvers build for one problem structure, owned by the library and shared by every problem
of that structure.

A :class:`CompiledProblem` holds the symbolic NLP and, built on first use, the compiled SQP
engine, the compiled screening and the IPOPT solvers, and the parts higher layers attach
(:meth:`CompiledProblem.part`: the real-time resolver's library). Problems with equal
:meth:`~optimizer.optimize.problem.Problem.structure_key` share one entry; what differs between
them (the target and the directions) is passed to every solve as
:class:`~optimizer.optimize.problem.parameters.Parameters`, never read from the entry. The cache
keeps the
:data:`PROBLEM_CACHE` entries used last (``$DYNMANIP_PROBLEM_CACHE``), and no more than
:data:`CACHE_MEMORY` MiB of them (``$DYNMANIP_CACHE_MEMORY``): an entry weighs the resident memory
its builds added (measured around each build: an estimate, since other threads allocate too);
dropped entries give their memory back to the system.

Safe for concurrent callers: each part is built once under the entry's lock; compiled C
functions check out a loaded copy of their library per call
(:class:`~optimizer.model.codegen.CompiledFunction`), and IPOPT's solver sets one per thread
(:class:`~optimizer.optimize.solvers.ipopt.IpoptPool`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from ...caching import LRU, cache_size, resident_bytes
from ...exceptions import ProblemError
from ...model.gate import check_model
from ...progress import carry, report
from ..problem.definition import Problem
from .engine import SQPEngine
from .ipopt import IpoptPool
from .nlp import ConfigurationNLP

__all__ = ["PROBLEM_CACHE", "CompiledProblem", "compiled_problem", "problem_cache"]

#: Compiled problems kept per process (least recently used dropped), and the memory they may hold
#: (MiB; a Talos problem with every solver built holds about 2 GiB, a planar RRR's about 4 MiB).
PROBLEM_CACHE = 32
CACHE_MEMORY = 4096
T = TypeVar("T")
#: The parts compiled to C (the others run in CasADi's virtual machine).
_COMPILED = ("sqp", "screen", "resolver")


def first_call_estimate(nv: int) -> float:
    """About how long a first solve on a robot of ``nv`` dofs builds and compiles (seconds).

    Fitted on 2 cores to Example II (3 dofs, 6 s), Panda (7, 10 s), Solo12 (18, 40 s) and
    Talos (38, 40 s), with the sources above 1 MB at ``-O1`` and the screening's and the SQP's
    compilers running side by side (Solo12's SQP, 1.9 MB of C, compiles about as long as
    Talos').
    """
    return min(45.0, 5.0 + 0.11 * nv**2)


class CompiledProblem:
    """The compiled work of one problem structure.

    ``problem`` is the first problem of that structure: only its structure is read (robot, point,
    weighting, constraint kinds, limits).
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.key = problem.structure_key()
        before = resident_bytes()
        robot = problem.robot
        report("build", f"building the NLP of {robot.name}'s {problem.objective.kind} objective "
               f"at {problem.point.frame} ({robot.nv} dofs)")  # fmt: skip
        check_model(robot.model, nlp=True, name=robot.name)  # the NLP's memory, before it
        self.nlp = ConfigurationNLP(problem)
        self._bytes = max(0, resident_bytes() - before)
        self._lock = threading.Lock()
        self._locks: dict[str, threading.Lock] = {}  # one a part: parts build side by side
        self._parts: dict[str, object] = {}
        self._checked: set[bytes] = set()
        self._announced = False

    def part(self, name: str, build: Callable[[], T]) -> T:
        """The part ``name`` of this structure, built by ``build`` on first use (once).

        Parts build side by side (a lock each); a higher layer's part (the resolver's library)
        is held here too, bounded with the entry.

        Args:
            name: the part's name.
            build: what builds it.

        Returns:
            The part.
        """
        with self._lock:
            lock = self._locks.setdefault(name, threading.Lock())
            announce = name in _COMPILED and not self._announced
            self._announced |= announce
        if announce:
            robot = self.problem.robot
            folder = robot.symbolic.directory
            if not any(folder.glob("*.so")):  # nothing of this robot is compiled yet
                report("build", f"a first call on {robot.name}: building and compiling its "
                       f"solvers takes about {first_call_estimate(robot.nv):.0f} s on 2 cores; "
                       f"later calls and processes reuse the cache in {folder.parent}")  # fmt: skip
        with lock:
            if name not in self._parts:
                before = resident_bytes()
                part = build()
                with self._lock:
                    self._parts[name] = part
                    self._bytes += max(0, resident_bytes() - before)
            return self._parts[name]  # type: ignore[return-value]

    def prepare(self, *names: str) -> None:
        """Start building the named parts (``"sqp"``, ``"screen"``, …) in background threads.

        Their C compilers then run side by side (on Talos the screening's and the SQP's, 10 and
        52 s, overlap). A part's first user waits for its build; should a background build fail,
        that user builds it again and sees the error.
        """
        for name in names:
            if name not in self._parts:
                threading.Thread(target=carry(self._quietly, name), daemon=True,
                                 name=f"dynmanip-build-{name}").start()  # fmt: skip

    def _quietly(self, name: str) -> None:
        try:
            getattr(self, name)
        except Exception:  # the part's first user builds it again and sees the error
            pass

    @property
    def nbytes(self) -> int:
        """The resident memory this entry's builds added (an estimate)."""
        return self._bytes

    @property
    def sqp(self) -> SQPEngine:
        """The compiled SQP engine (compiled to C on first use, cached on disk)."""
        return self.part("sqp", lambda: SQPEngine(self.nlp))

    @property
    def screen(self):
        """The compiled screening of samples (:class:`~.screening.Screen`)."""
        from .screening import Screen

        return self.part("screen", lambda: Screen(self.nlp))

    @property
    def ipopt(self) -> IpoptPool:
        """IPOPT's solvers of this NLP, one set per thread (:meth:`IpoptPool.checkout`)."""
        return self.part("ipopt", lambda: IpoptPool(self.nlp))

    def check_objective(self, U: np.ndarray) -> None:
        """:func:`~optimizer.optimize.checks.objective.check_objective` for the directions ``U``.

        Once per direction set.
        """
        from ..checks.objective import check_objective
        from .sampling import starts

        key = U.tobytes()
        with self._lock:
            if key in self._checked:
                return
        check_objective(self.problem, U, lambda: starts(self.problem, 8, np.random.default_rng(0)))
        with self._lock:
            self._checked.add(key)


_cache: LRU[CompiledProblem] = LRU(
    cache_size("DYNMANIP_PROBLEM_CACHE", PROBLEM_CACHE),
    max_bytes=cache_size("DYNMANIP_CACHE_MEMORY", CACHE_MEMORY) * 2**20,
    weigh=lambda entry: entry.nbytes,
)


def compiled_problem(problem: Problem) -> CompiledProblem:
    """The :class:`CompiledProblem` of ``problem``'s structure (built on first use)."""
    if not isinstance(problem, Problem):
        raise ProblemError(f"problem: give a Problem, got {type(problem).__name__}")
    entry = _cache.get(problem.structure_key(), lambda: CompiledProblem(problem))
    _cache.trim()  # parts built since the last lookup count now
    return entry


def problem_cache() -> LRU[CompiledProblem]:
    """The process's compiled-problem cache (its size and counters)."""
    return _cache
