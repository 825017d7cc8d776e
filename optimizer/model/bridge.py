"""Symbolic rigid-body quantities.

Pinocchio's algorithms run on ``casadi::SX`` in the compiled extension
``optimizer.model._bridge`` and come back as CasADi Functions, cached in memory and on disk.

Every function takes the configuration ``q`` (size ``nq``) and, where relevant, the velocity
``v`` (size ``nv``):

- ``M(q)``: joint-space inertia matrix (CRBA, symmetrised), eq 1;
- ``Minv(q)``: its inverse (``computeMinverse``);
- ``h(q, v)``: Coriolis, centrifugal and gravity terms, eq 1;
- ``frame(name)(q, v) -> (position, rotation, jacobian, bias)``: the frame's placement, its
  6×nv Jacobian in ``LOCAL_WORLD_ALIGNED`` (linear rows first) and the classical acceleration
  bias ``J̇ v`` (linear then angular);
- ``com(q, v) -> (position, jacobian, bias)``: centre of mass, its 3×nv Jacobian and ``J̇_com v``;
- ``integrate(q, dq)`` and ``difference(q0, q1)`` on the configuration manifold.

A model with design *slots* (:mod:`optimizer.model.design_slots`) has the slots' values as one
more input, ``p``, last, to every function but ``integrate`` and ``difference``: Pinocchio runs
on a cast of the model whose fields are those symbols.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import re
import tempfile
import threading

import casadi as ca
import pinocchio as pin

from ..caching import LRU, cache_size
from ..exceptions import BridgeError, FrameError
from ..progress import report
from ..validate import accepts
from .design_slots import Slots, slots_key
from .gate import check_model

try:
    from . import _bridge
except ImportError as error:  # pragma: no cover - only without a built extension
    raise BridgeError(
        "the compiled extension optimizer.model._bridge is missing: reinstall dynmanip with "
        "`pip install -e .[test]`"
    ) from error

if _bridge.casadi_version != ca.__version__:  # pragma: no cover - guarded by the pins
    raise BridgeError(
        f"optimizer.model._bridge was built against casadi {_bridge.casadi_version} but casadi "
        f"{ca.__version__} is installed: reinstall dynmanip"
    )
if _bridge.pinocchio_version != pin.__version__:  # pragma: no cover - guarded by the pins
    raise BridgeError(
        f"optimizer.model._bridge was built against pinocchio {_bridge.pinocchio_version} but "
        f"pinocchio {pin.__version__} is installed: reinstall dynmanip"
    )

#: Bump when the C++ side changes what it writes, so old caches are not reused.
BRIDGE_FORMAT = 1
_CORE = ("M", "Minv", "h", "com", "integrate", "difference")

#: Symbolic models kept in memory (least recently used dropped): ``$DYNMANIP_MODEL_CACHE``.
MODEL_CACHE = 16
_lock = threading.Lock()
_memory: LRU[SymbolicModel] = LRU(cache_size("DYNMANIP_MODEL_CACHE", MODEL_CACHE))
_builds = 0


def build_count() -> int:
    """Number of times this process ran the C++ symbolic build (zero when all came from cache).

    Returns:
        The count.
    """
    return _builds


def cache_root() -> pathlib.Path:
    """Folder of the on-disk cache.

    ``$DYNMANIP_CACHE_DIR`` or ``~/.cache/dynmanip``, keyed by the casadi and pinocchio versions
    (serialized Functions load only in the same or a newer casadi).
    """
    base = os.environ.get("DYNMANIP_CACHE_DIR")
    root = pathlib.Path(base) if base else pathlib.Path.home() / ".cache" / "dynmanip"
    return root / f"casadi-{ca.__version__}_pin-{pin.__version__}_format-{BRIDGE_FORMAT}"


def model_key(model: pin.Model) -> str:
    """Content hash of a pinocchio model (its serialization, gravity and inertias included)."""
    return hashlib.sha256(model.saveToString().encode()).hexdigest()[:32]


class SymbolicModel:
    """The CasADi Functions of one pinocchio model; frame functions are built on first use.

    ``slots``: design slots whose values every function but ``integrate`` and ``difference``
    takes as its last input ``p`` (none by default).
    """

    def __init__(self, model: pin.Model, key: str | None = None, slots: Slots = ()) -> None:
        self.model = model
        self.nq, self.nv = model.nq, model.nv
        self.slots = tuple(slots)
        #: The size of ``p`` (0: the functions take no ``p``).
        self.np = len(self.slots)
        self.key = _cache_name(model_key(model) if key is None else key, self.slots)
        self._serialized = _with_identifier_names(model).saveToString()
        self.directory = cache_root() / self.key
        self._functions: dict[str, ca.Function] = {}
        self._ensure(list(_CORE))
        self.M = self._functions["M"]
        self.Minv = self._functions["Minv"]
        self.h = self._functions["h"]
        self.com = self._functions["com"]
        self.integrate = self._functions["integrate"]
        self.difference = self._functions["difference"]

    def frame_id(self, name: str) -> int:
        """Index of the frame ``name``, or :class:`FrameError` listing the frames there are."""
        if not isinstance(name, str) or not self.model.existFrame(name):
            known = ", ".join(f.name for f in self.model.frames)
            raise FrameError(f"unknown frame {name!r}; the model's frames are: {known}")
        return self.model.getFrameId(name)

    def frame(self, name: str) -> ca.Function:
        """``(q, v) -> (position, rotation, jacobian, bias)`` of the frame ``name``."""
        key = f"frame_{self.frame_id(name)}"
        self._ensure([key])
        return self._functions[key]

    def _ensure(self, names: list[str]) -> None:
        with _lock:
            missing = [n for n in names if n not in self._functions]
            to_build = [n for n in missing if not (self.directory / f"{n}.casadi").exists()]
            if to_build:
                self._build(to_build)
            for name in missing:
                self._functions[name] = ca.Function.load(str(self.directory / f"{name}.casadi"))

    def _build(self, names: list[str]) -> None:
        global _builds
        frames = [int(n.removeprefix("frame_")) for n in names if n.startswith("frame_")]
        self.directory.mkdir(parents=True, exist_ok=True)
        what = ", ".join(n for n in names if not n.startswith("frame_"))
        parts = ([what] if what else []) + ([f"{len(frames)} frame(s)"] if frames else [])
        if self.np:
            parts.append(f"{self.np} design slot(s)")
        report("build", f"building the symbolic quantities ({'; '.join(parts)}) of "
               f"{self.model.name or 'the robot'} ({self.model.nv} dofs) with Pinocchio on "
               "casadi::SX")  # fmt: skip
        with tempfile.TemporaryDirectory(dir=self.directory) as scratch:
            try:
                core = any(n in _CORE for n in names)
                slots = [(s.kind, s.index, list(s.data)) for s in self.slots]
                _bridge.build(self._serialized, core, frames, scratch, slots)
            except Exception as error:  # the C++ side reports std exceptions as RuntimeError
                raise BridgeError(f"symbolic build failed: {error}") from error
            _builds += 1
            # Publish atomically, so a concurrent process never loads a half-written file.
            for path in pathlib.Path(scratch).iterdir():
                if path.stem in names:
                    os.replace(path, self.directory / path.name)


def _cache_name(key: str, slots: tuple) -> str:
    """A model's cache name: its key, and with design slots their hash too."""
    return key if not slots else f"{key}_design_{slots_key(slots)}"


def _with_identifier_names(model: pin.Model) -> pin.Model:
    """A copy whose frame names are valid CasADi Function names.

    Letters, digits, single underscores: the C++ side names each frame's Function after its frame.
    Frames are found by index, so the names only have to be legal.
    """
    copy = pin.Model(model)
    for i, frame in enumerate(copy.frames):
        legal = re.sub(r"_+", "_", re.sub(r"\W", "_", frame.name)).strip("_") or "frame"
        if legal != frame.name:
            frame.name = legal if legal[0].isalpha() else f"f_{legal}"
            copy.frames[i] = frame
    return copy


@accepts(model=pin.Model, key=(str, None))
def symbolic_model(model: pin.Model, key: str | None = None, slots: Slots = ()) -> SymbolicModel:
    """The (cached) :class:`SymbolicModel` of ``model``, with design ``slots`` if any.

    ``key``: its :func:`model_key`, when the caller has it.

    Args:
        model: the pinocchio model.
        key: its :func:`model_key`, or ``None``.
        slots: the design slots, if any.

    Returns:
        The :class:`SymbolicModel`.

    Raises:
        BridgeError: the compiled extension is missing or was built against other versions.
    """
    key, slots = model_key(model) if key is None else key, tuple(slots)

    def build() -> SymbolicModel:
        check_model(model)  # before any build: a model of no Robot passes the one gate too
        return SymbolicModel(pin.Model(model), key, slots)

    return _memory.get(_cache_name(key, slots), build)
