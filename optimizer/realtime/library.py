"""The resolver's C program compiled into a shared library, and its C API called through ctypes.

The library of a problem structure is compiled once (cached on disk by the hash of its sources
and flags, published atomically) and loaded once per process: it keeps no state of its own, so
every resolver in every thread calls the same loaded copy with its own ``dm_resolver`` buffer.
"""

from __future__ import annotations

import ctypes
import hashlib
import pathlib

import casadi as ca
import numpy as np

from ..model.bridge import cache_root
from ..model.codegen import build_library
from ..optimize.problem import Problem
from ..optimize.solvers.cache import compiled_problem
from .program import SOURCES, Program, daqp_archive, program

__all__ = ["FLAGS", "ResolverLibrary", "hand_written", "resolver_library"]

#: Compiler flags of the resolver's C beyond the optimisation level, the same for the library and
#: an export: no contraction into fused multiply-adds, so every build gives the same bits.
FLAGS = ("-std=c11", "-ffp-contract=off")
#: The hand-written C every resolver library compiles.
HAND_WRITTEN = ("dm_resolver.h", "dm_resolver.c", "dm_arena.c")

_DOUBLES = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
START = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_double),
                         ctypes.POINTER(ctypes.c_double))  # fmt: skip


def hand_written() -> dict[str, str]:
    """The hand-written C of the tick (file name to text)."""
    return {name: (SOURCES / name).read_text() for name in HAND_WRITTEN}


class ResolverLibrary:
    """One problem structure's compiled resolver, with the C API's functions bound.

    Attributes:
        program: the generated C and the sizes.
        path: the shared library.
        size: ``sizeof(dm_resolver)``, the bytes of one resolver's state.
    """

    def __init__(self, problem: Problem) -> None:
        self.program: Program = program(problem)
        sources = {**self.program.files, **hand_written()}
        text = "".join(sources[k] for k in sorted(sources)) + self.program.level + "".join(FLAGS)
        key = hashlib.sha256(text.encode()).hexdigest()[:24]
        directory = cache_root() / problem.robot.symbolic.key
        self.path = directory / f"resolver_{key}.so"
        if not self.path.exists():
            directory.mkdir(parents=True, exist_ok=True)
            archive = daqp_archive(directory / f"resolver_{key}_daqp.a")
            flags = [*FLAGS, f"-I{pathlib.Path(ca.__file__).parent / 'include'}", str(archive)]
            try:
                build_library(sources, self.path, self.program.level, flags, "the resolver")
            finally:
                archive.unlink(missing_ok=True)
        self._lib = ctypes.CDLL(str(self.path))
        self._bind()
        self.size = int(self._lib.dm_resolver_size())

    def _bind(self) -> None:
        lib, p, d = self._lib, ctypes.c_void_p, _DOUBLES
        optional = ctypes.c_void_p  # a double* that may be NULL (passed as an address or None)
        signatures = {
            "dm_resolver_size": ([], ctypes.c_size_t),
            "dm_resolver_start": ([p, ctypes.c_size_t, d, d, d, d], ctypes.c_int),
            "dm_resolver_reset": ([p, optional], ctypes.c_int),
            "dm_resolver_step": ([p, d, optional, d], ctypes.c_int),
            "dm_resolver_set_direction": ([p, d], ctypes.c_int),
            "dm_resolver_set_step_bound": ([p, d], ctypes.c_int),
            "dm_resolver_set_start": ([p, START, p], ctypes.c_int),
            "dm_resolver_value": ([p, ctypes.POINTER(ctypes.c_double)], ctypes.c_int),
            "dm_resolver_task_error": ([p], ctypes.c_double),
            "dm_resolver_q": ([p], ctypes.POINTER(ctypes.c_double)),
            "dm_resolver_screened": ([p], ctypes.POINTER(ctypes.c_double)),
        }
        for name, (arguments, result) in signatures.items():
            function = getattr(lib, name)
            function.argtypes, function.restype = arguments, result
            setattr(self, name.removeprefix("dm_resolver_"), function)

    def state(self) -> np.ndarray:
        """A zeroed buffer for one ``dm_resolver`` (8-byte aligned doubles)."""
        return np.zeros(-(-self.size // 8))



def resolver_library(problem: Problem) -> ResolverLibrary:
    """The compiled resolver of ``problem``'s structure (built on first use, then shared).

    Held by the compiled-problem cache's entry of that structure (so bounded with it).

    Raises:
        BridgeError: where the C does not compile.
    """
    return compiled_problem(problem).part("resolver", lambda: ResolverLibrary(problem))
