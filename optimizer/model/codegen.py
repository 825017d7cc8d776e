"""CasADi Functions compiled to C and called through ctypes: the project's one way to run a
symbolic function at C speed.

CasADi generates the C code; the machine's C compiler builds it into a shared library cached on
disk (keyed by the Function's serialisation and the casadi version, published atomically). A
:class:`CompiledFunction` holds its work buffers and dense numpy output arrays, so a call makes no
allocation and no per-argument conversion: it costs a few microseconds plus the arithmetic."""

from __future__ import annotations

import ctypes
import hashlib
import os
import pathlib
import shutil
import subprocess
import tempfile

import casadi as ca
import numpy as np

from ..exceptions import BridgeError

_POINTER = ctypes.POINTER(ctypes.c_double)


def library_path(f: ca.Function, directory: pathlib.Path, tag: str) -> pathlib.Path:
    """Where the compiled ``f`` lives in ``directory``: a name from its serialisation."""
    key = hashlib.sha256((f.serialize() + ca.__version__).encode()).hexdigest()[:24]
    return directory / f"{tag}_{key}.so"


def compile_library(f: ca.Function, library: pathlib.Path, extra: str = "") -> None:
    """Generate C for ``f`` (plus the C source ``extra``) and build ``library`` with ``cc -O2``."""
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise BridgeError("compiled functions need a C compiler (cc or gcc, or $CC)")
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as scratch:
        source = pathlib.Path(scratch) / f"{f.name()}.c"
        generator = ca.CodeGenerator(source.name, {"with_header": False})
        generator.add(f)
        generator.generate(scratch + "/")
        code = source.read_text()
        source.write_text(code + extra)
        built = pathlib.Path(scratch) / library.name
        command = [compiler, "-O2", "-shared", "-fPIC", str(source), "-o", str(built)]
        if "daqp/api.h" in code:  # the daqp QP solver: headers and static library in casadi
            home = pathlib.Path(ca.__file__).parent
            command += [f"-I{home / 'include'}", f"-L{home}", "-l:libdaqpstat.a"]
        command.append("-lm")
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise BridgeError(f"compiling {f.name()} failed: {done.stderr[-2000:]}")
        os.replace(built, library)  # atomic: concurrent processes never see half a library


class CompiledFunction:
    """``f`` (dense inputs and outputs) compiled to C, called on numpy arrays.

    ``outputs = compiled(*inputs)`` returns the same numpy arrays at every call (overwritten):
    copy what must outlive the next call."""

    def __init__(
        self, f: ca.Function, directory: pathlib.Path, tag: str, library: pathlib.Path | None = None
    ) -> None:
        for i in range(f.n_in()):
            if not f.sparsity_in(i).is_dense():
                raise BridgeError(f"{f.name()}: input {f.name_in(i)} must be dense")
        dense = ca.Function(
            f.name(),
            f.mx_in(),
            [ca.densify(y) for y in f.call(f.mx_in())],
            f.name_in(),
            f.name_out(),
        )
        self.function, self._directory, self._tag = dense, directory, tag
        self.library = library_path(dense, directory, tag) if library is None else library
        if not self.library.exists():
            compile_library(dense, self.library)
        self._lib = ctypes.CDLL(str(self.library))
        self._call = getattr(self._lib, dense.name())
        self._call.restype = ctypes.c_int
        self._memory = 0
        if hasattr(self._lib, f"{dense.name()}_checkout"):  # solvers with memory (e.g. daqp)
            getattr(self._lib, f"{dense.name()}_incref")()
            self._memory = getattr(self._lib, f"{dense.name()}_checkout")()
        self.shapes_in = [dense.size_in(i) for i in range(dense.n_in())]
        self.outputs = [np.zeros(dense.size_out(i), order="F") for i in range(dense.n_out())]
        self._inputs = [np.zeros(s, order="F") for s in self.shapes_in]
        sizes = [ctypes.c_longlong() for _ in range(4)]  # the library's own work sizes
        getattr(self._lib, f"{dense.name()}_work")(*(ctypes.byref(x) for x in sizes))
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

    def clone(self, index: int) -> CompiledFunction:
        """An independent copy for another thread: the library loaded from a copy of its file (a
        generated solver keeps static memory, shared by every user of one loaded library)."""
        copy = self.library.with_name(f"{self.library.stem}.thread{index}.so")
        if not copy.exists():
            scratch = copy.with_name(f"{copy.name}.{os.getpid()}.tmp")
            shutil.copyfile(self.library, scratch)
            os.replace(scratch, copy)
        return CompiledFunction(self.function, self._directory, self._tag, library=copy)

    def __call__(self, *inputs) -> list[np.ndarray]:
        for buffer, value, shape in zip(self._inputs, inputs, self.shapes_in, strict=True):
            buffer[...] = np.reshape(value, shape, order="F")
        if self._call(self._arg, self._res, self._iw_pointer, self._w_pointer, self._memory):
            raise BridgeError(f"the compiled {self.function.name()} failed")
        return self.outputs
