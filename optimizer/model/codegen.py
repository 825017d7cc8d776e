"""CasADi Functions compiled to C and called through ctypes.

The project's one way to run a symbolic function at C speed.

CasADi generates the C code; the machine's C compiler builds it into a shared library cached on
disk (keyed by the Function's serialisation and the casadi version, published atomically). A
:class:`CompiledFunction` is safe from any number of threads: each call checks out a loaded copy
of the library with its own work buffers, so it costs a few microseconds plus the arithmetic.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import pathlib
import queue
import shutil
import subprocess
import tempfile
import threading
import time
import weakref

import casadi as ca
import numpy as np

from ..caching import cache_size
from ..exceptions import BridgeError
from ..progress import report

_POINTER = ctypes.POINTER(ctypes.c_double)


def library_path(
    f: ca.Function, directory: pathlib.Path, tag: str, tolerate: tuple[str, ...] = ()
) -> pathlib.Path:
    """Where the compiled ``f`` lives in ``directory``: a name from its serialisation."""
    text = f.serialize() + ca.__version__ + ",".join(tolerate)
    key = hashlib.sha256(text.encode()).hexdigest()[:24]
    return directory / f"{tag}_{key}.so"


#: How CasADi's generated C ends a QP solver's call that did not succeed.
_QP_FAILURE = "  if (!d_qp.success) {\n    return -1;\n  }\n"


def tolerate_failures(code: str, solvers: tuple[str, ...]) -> str:
    """``code`` with the QP ``solvers`` (conic Functions, by name) returning even when they fail.

    Generated C makes a failed QP fail its whole caller, whatever ``error_on_fail`` says (the VM
    honours it). A caller that checks the answer itself
    (:func:`optimizer.optimize.solvers.sqp.step_qp`
    checks the hard QP's and solves the elastic one instead) needs it to return.
    """
    for name in solvers:
        start = code.find(f"/* {name}:(")
        at = code.find(_QP_FAILURE, start)
        following = code.find("\n/* ", start + 1)
        if start < 0 or at < 0 or (0 <= following < at):
            raise BridgeError(f"generated C: no failure check of the QP {name} to relax")
        code = (
            code[:at]
            + "  /* a failure is checked by the caller */\n"
            + code[at + len(_QP_FAILURE) :]
        )
    return code


#: Generated C above this size (bytes) is compiled at ``-O1``, smaller at ``-O2``. On Talos'
#: compiled SQP (7.4 MB of C) ``-O1`` takes 54.5 s where ``-O2`` takes 101.9 s, and the library
#: runs as fast (550 against 556 ms for 200 SQP iterations) with bit-identical results: without
#: ``-ffast-math`` neither level reorders floating-point arithmetic (x86-64 has no implicit FMA).
#: ``-O2``'s time grows faster than the source: Solo12's compiled SQP (1.86 MB) takes 55.7 s at
#: ``-O2`` and 14 s at ``-O1``, so the line is at 1 MB.
LARGE_SOURCE = 1_000_000

#: Seconds per megabyte of generated C on this project's 2-core machine (``-O2`` below
#: :data:`LARGE_SOURCE`, ``-O1`` above), and the fixed cost of one compiler run (measured on
#: Example II, Panda and Talos; see the README).
COMPILE_SECONDS_PER_MB = {"-O2": 13.8, "-O1": 7.4}
COMPILE_SECONDS = 0.3


def optimisation_level(size: int) -> str:
    """The compiler's optimisation flag for ``size`` bytes of generated C."""
    return "-O1" if size > LARGE_SOURCE else "-O2"


def compile_estimate(size: int) -> float:
    """About how long the compiler takes on ``size`` bytes of CasADi's C (seconds)."""
    return COMPILE_SECONDS + COMPILE_SECONDS_PER_MB[optimisation_level(size)] * size / 1e6


def compiler() -> str:
    """The machine's C compiler (``$CC``, else ``cc`` or ``gcc``).

    Raises:
        BridgeError: where there is none.
    """
    found = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if found is None:
        raise BridgeError("compiled functions need a C compiler (cc or gcc, or $CC)")
    return found


def daqp_flags(code: str) -> list[str]:
    """The compiler flags of casadi's DAQP headers and static library, where ``code`` needs them."""
    if "daqp/api.h" not in code:
        return []
    home = pathlib.Path(ca.__file__).parent
    return [f"-I{home / 'include'}", f"-L{home}", "-l:libdaqpstat.a"]


def build_library(
    sources: dict[str, str], library: pathlib.Path, level: str, flags: list[str], name: str
) -> None:
    """Compile the C ``sources`` (file name to text) into the shared ``library`` with ``cc``.

    ``flags`` follow the sources on the command line (includes, libraries). The library is
    published atomically: concurrent processes never see half of it.

    Raises:
        BridgeError: where the compiler fails (its last messages).
    """
    cc = compiler()
    library.parent.mkdir(parents=True, exist_ok=True)
    size = sum(len(text) for text in sources.values())
    with tempfile.TemporaryDirectory(dir=library.parent) as scratch:
        paths = []
        for file, text in sources.items():
            path = pathlib.Path(scratch) / file
            path.write_text(text)
            if file.endswith(".c"):
                paths.append(str(path))
        report(
            "compile",
            f"compiling {name}: {size / 1e6:.2f} MB of C, about {compile_estimate(size):.0f} s "
            f"(once: later calls and processes reuse {library.parent.parent})",
        )
        t0 = time.perf_counter()
        built = pathlib.Path(scratch) / library.name
        command = [cc, level, "-shared", "-fPIC", f"-I{scratch}", *paths, "-o", str(built)]
        done = subprocess.run([*command, *flags, "-lm"], capture_output=True, text=True)
        if done.returncode != 0:
            raise BridgeError(f"compiling {name} failed: {done.stderr[-2000:]}")
        report("compile", f"compiled {name} in {time.perf_counter() - t0:.1f} s")
        os.replace(built, library)


def compile_library(
    f: ca.Function, library: pathlib.Path, extra: str = "", tolerate: tuple[str, ...] = ()
) -> None:
    """Generate C for ``f`` (plus the C source ``extra``) and build ``library`` with ``cc``.

    The QP solvers named in ``tolerate`` return when they fail (:func:`tolerate_failures`).
    """
    generator = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
    generator.add(f)
    code = tolerate_failures(generator.dump(), tolerate) + extra
    level = optimisation_level(len(code))
    build_library({f"{f.name()}.c": code}, library, level, daqp_flags(code), f.name())


#: Loaded copies of one compiled library at most (the callers beyond it wait for a free one):
#: ``$DYNMANIP_COMPILED_COPIES``, default 8.
MAX_COPIES = 8


class _Instance:
    """One loaded copy of a compiled library with its own work buffers: one caller at a time."""

    def __init__(self, function: ca.Function, library: pathlib.Path) -> None:
        name = function.name()
        self._lib = ctypes.CDLL(str(library))
        self._call = getattr(self._lib, name)
        self._call.restype = ctypes.c_int
        self._memory = 0
        if hasattr(self._lib, f"{name}_checkout"):  # solvers with memory (e.g. daqp)
            getattr(self._lib, f"{name}_incref")()
            self._memory = getattr(self._lib, f"{name}_checkout")()
        self.shapes_in = [function.size_in(i) for i in range(function.n_in())]
        self.outputs = [np.zeros(function.size_out(i), order="F") for i in range(function.n_out())]
        self._inputs = [np.zeros(s, order="F") for s in self.shapes_in]
        sizes = [ctypes.c_longlong() for _ in range(4)]  # the library's own work sizes
        getattr(self._lib, f"{name}_work")(*(ctypes.byref(x) for x in sizes))
        sz_arg, sz_res, sz_iw, sz_w = (max(1, x.value) for x in sizes)
        self._arg = (_POINTER * sz_arg)()
        self._res = (_POINTER * sz_res)()
        self._iw = np.zeros(sz_iw, dtype=np.int64)
        self._w = np.zeros(sz_w)
        for i, x in enumerate(self._inputs):
            self._arg[i] = x.ctypes.data_as(_POINTER)
        for i, y in enumerate(self.outputs):
            self._res[i] = y.ctypes.data_as(_POINTER)
        self._iw_pointer = self._iw.ctypes.data_as(ctypes.POINTER(ctypes.c_longlong))
        self._w_pointer = self._w.ctypes.data_as(_POINTER)

    def __call__(self, inputs) -> int:
        for buffer, value, shape in zip(self._inputs, inputs, self.shapes_in, strict=True):
            buffer[...] = np.reshape(value, shape, order="F")
        return self._call(self._arg, self._res, self._iw_pointer, self._w_pointer, self._memory)


class _Library:
    """Every loaded copy of one compiled library file, shared by all its users in the process.

    A generated solver keeps static memory, shared by every user of one loaded library, so a
    caller checks out a copy of its own for the length of a call: the file itself for the first,
    a copy of the file (loaded as another library) for each further concurrent caller, up to
    :data:`MAX_COPIES`; beyond that callers wait.
    """

    def __init__(self, function: ca.Function, library: pathlib.Path, copies: int) -> None:
        self.function, self.library, self.copies = function, library, copies
        self._free: queue.SimpleQueue[_Instance] = queue.SimpleQueue()
        self._loaded = 0
        self._lock = threading.Lock()

    def checkout(self) -> _Instance:
        try:
            return self._free.get_nowait()
        except queue.Empty:
            pass
        with self._lock:
            index = self._loaded if self._loaded < self.copies else None
            if index is not None:
                self._loaded += 1
        if index is None:  # every copy is in use: wait for one
            return self._free.get()
        try:
            return _Instance(self.function, self._copy(index))
        except BaseException:
            with self._lock:
                self._loaded -= 1
            raise

    def release(self, instance: _Instance) -> None:
        self._free.put(instance)

    def _copy(self, index: int) -> pathlib.Path:
        """The file the ``index``-th copy loads (a library loads once per path)."""
        if index == 0:
            return self.library
        copy = self.library.with_name(f"{self.library.stem}.copy{index}.so")
        if not copy.exists():
            scratch = copy.with_name(f"{copy.name}.{os.getpid()}.{threading.get_ident()}.tmp")
            shutil.copyfile(self.library, scratch)
            os.replace(scratch, copy)
        return copy

    @property
    def loaded(self) -> int:
        """How many copies are loaded."""
        with self._lock:
            return self._loaded


_libraries: weakref.WeakValueDictionary[pathlib.Path, _Library] = weakref.WeakValueDictionary()
_libraries_lock = threading.Lock()


def _library(function: ca.Function, library: pathlib.Path) -> _Library:
    """The process's one :class:`_Library` of the file ``library``."""
    with _libraries_lock:
        found = _libraries.get(library)
        if found is None:
            copies = cache_size("DYNMANIP_COMPILED_COPIES", MAX_COPIES)
            found = _libraries[library] = _Library(function, library, copies)
        return found


def densified(f: ca.Function, name: str | None = None) -> ca.Function:
    """``f`` with dense outputs (named ``name``, default its own), for C callers' plain arrays.

    Raises:
        BridgeError: where an input of ``f`` is sparse.
    """
    for i in range(f.n_in()):
        if not f.sparsity_in(i).is_dense():
            raise BridgeError(f"{f.name()}: input {f.name_in(i)} must be dense")
    inputs = f.mx_in()  # once: an SX Function's mx_in() are new symbols at every call
    outputs = [ca.densify(y) for y in f.call(inputs)]
    return ca.Function(name or f.name(), inputs, outputs, f.name_in(), f.name_out())


class CompiledFunction:
    """``f`` (dense inputs and outputs) compiled to C, called on numpy arrays.

    ``outputs = compiled(*inputs)`` returns new arrays at every call. Safe from any number of
    threads: each call runs on a loaded copy of the library that no other call is using (see
    :class:`_Library`); the compiled call releases the GIL.
    """

    def __init__(
        self, f: ca.Function, directory: pathlib.Path, tag: str, tolerate: tuple[str, ...] = ()
    ) -> None:
        dense = densified(f)
        self.function = dense
        self.library = library_path(dense, directory, tag, tolerate)
        if not self.library.exists():
            compile_library(dense, self.library, tolerate=tolerate)
        self._library = _library(dense, self.library)

    @property
    def copies_loaded(self) -> int:
        """How many copies of the library this process has loaded (one per concurrent caller)."""
        return self._library.loaded

    def __call__(self, *inputs) -> list[np.ndarray]:
        """Call the compiled function on numpy ``inputs``.

        The call runs on a loaded copy no other thread is using.
        """
        library = self._library
        instance = library.checkout()
        try:
            if instance(inputs):
                raise BridgeError(f"the compiled {self.function.name()} failed")
            return [y.copy() for y in instance.outputs]
        finally:
            library.release(instance)
