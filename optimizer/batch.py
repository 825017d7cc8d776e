"""Fast batch evaluation of a metric over many configurations: the symbolic metric is generated as
C by CasADi, compiled with the machine's C compiler into a shared library with a batch loop, cached
on disk per model and metric, and called once per batch through ctypes on numpy buffers (no
per-configuration Python work)."""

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

from . import metrics
from .bridge import cache_root
from .exceptions import BridgeError, DimensionError
from .mapping import torque_mapping
from .quantities import evaluate
from .robot import PointOfInterest, Robot
from .weighting import AccelerationBounds, TorqueBounds, Weighting, identity_weighting

METRICS = ("length", "projection", "volume", "torque_norm")

_LOOP = r"""
/* dynmanip: evaluate the generated function over n configurations. */
int dynmanip_batch(const casadi_real* q, long long q_stride, const casadi_real* u,
                   long long u_stride, casadi_real* out, long long n) {
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  const casadi_real* arg[64];
  casadi_real* res[64];
  casadi_int iw[1024];
  casadi_real w[WORK_SIZE];
  long long i;
  metric_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  if (sz_arg > 64 || sz_res > 64 || sz_iw > 1024 || sz_w > WORK_SIZE) return 1;
  for (i = 0; i < n; ++i) {
    arg[0] = q + i * q_stride;
    arg[1] = u + i * u_stride;
    res[0] = out + i;
    if (metric(arg, res, iw, w, 0)) return 2;
  }
  return 0;
}
"""


def metric_function(
    robot: Robot, point: PointOfInterest, metric: str, weighting: Weighting | None = None
) -> ca.Function:
    """``(q, u) -> value`` of ``metric`` (d, s, volume, or ``‖τ‖`` of the ``Wτ = I`` minimum
    torques), at zero velocity, from the same formulation as the numeric core."""
    if metric not in METRICS:
        raise DimensionError(f"unknown metric {metric!r}; choose one of {METRICS}")
    weighting = TorqueBounds() if weighting is None else weighting
    q = ca.SX.sym("q", robot.nq)
    u = ca.SX.sym("u", len(point.axes))
    x = evaluate(robot, point, q, ca.DM.zeros(robot.nv))
    m = torque_mapping(x)
    reduction = None
    if isinstance(weighting, AccelerationBounds):
        q0 = robot.random_configuration(np.random.default_rng(0))
        reduction = weighting.reduction_at(robot, point, q0)
    if metric == "torque_norm":
        Wi = identity_weighting(robot).torque_weight_inverse(robot, x, m)
        tau = metrics.minimum_torques(m.Jp, Wi, u / ca.norm_2(u))
        value = ca.norm_2(tau)
    else:
        A = weighting.manipulability_matrix(robot, x, m, reduction)
        value = {
            "length": lambda: metrics.length(A, u),
            "projection": lambda: metrics.projection(A, u),
            "volume": lambda: metrics.volume(A),
        }[metric]()
    return ca.Function("metric", [q, u], [value], ["q", "u"], [metric])


def _compile(f: ca.Function, library: pathlib.Path) -> None:
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise BridgeError("batch evaluation needs a C compiler (cc or gcc, or $CC)")
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as scratch:
        source = pathlib.Path(scratch) / "metric.c"
        cg = ca.CodeGenerator("metric.c", {"with_header": False})
        cg.add(f)
        cg.generate(scratch + "/")
        work = max(1, int(f.sz_w()))
        source.write_text(source.read_text() + _LOOP.replace("WORK_SIZE", str(work)))
        built = pathlib.Path(scratch) / library.name
        command = [compiler, "-O2", "-shared", "-fPIC", str(source), "-o", str(built), "-lm"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise BridgeError(f"compiling the batch metric failed: {done.stderr[-2000:]}")
        os.replace(built, library)  # atomic: concurrent processes never see half a library


class BatchMetric:
    """A compiled ``metric(q, u)`` for many configurations at once.

    >>> d = BatchMetric(robot, robot.point("panda_hand"), "length")
    >>> values = d(Q, u)   # Q: N×nq, u: m or N×m

    Non-finite values (singular configurations, where the core reports ``d = 0``) are 0."""

    def __init__(
        self,
        robot: Robot,
        point: PointOfInterest,
        metric: str = "length",
        weighting: Weighting | None = None,
    ) -> None:
        robot.point(point.frame, point.axes)
        self.robot, self.point, self.metric = robot, point, metric
        self.function = metric_function(robot, point, metric, weighting)
        key = hashlib.sha256((self.function.serialize() + ca.__version__).encode()).hexdigest()[:24]
        self.library = cache_root() / robot.symbolic.key / f"batch_{metric}_{key}.so"
        if not self.library.exists():
            _compile(self.function, self.library)
        self._lib = ctypes.CDLL(str(self.library))
        self._batch = self._lib.dynmanip_batch
        pointer = ctypes.POINTER(ctypes.c_double)
        self._batch.argtypes = [
            pointer,
            ctypes.c_longlong,
            pointer,
            ctypes.c_longlong,
            pointer,
            ctypes.c_longlong,
        ]
        self._batch.restype = ctypes.c_int

    def __call__(self, Q: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        Q = np.ascontiguousarray(np.atleast_2d(Q), dtype=float)
        m = len(self.point.axes)
        if Q.shape[1] != self.robot.nq:
            raise DimensionError(f"configurations need {self.robot.nq} columns, got {Q.shape[1]}")
        u = np.ones(m) if u is None else np.asarray(u, dtype=float)
        if u.ndim == 1:
            if u.shape != (m,):
                raise DimensionError(f"the direction must have {m} entries, got {u.size}")
            U, stride = np.ascontiguousarray(u), 0
        else:
            if u.shape != (len(Q), m):
                raise DimensionError(f"directions must be {len(Q)}×{m}, got {u.shape}")
            U, stride = np.ascontiguousarray(u), m
        if self.metric != "volume" and not np.all(np.linalg.norm(U.reshape(-1, m), axis=1) > 0):
            raise DimensionError("directions must be non-zero")
        out = np.empty(len(Q))
        pointer = ctypes.POINTER(ctypes.c_double)
        status = self._batch(
            Q.ctypes.data_as(pointer),
            self.robot.nq,
            U.ctypes.data_as(pointer),
            stride,
            out.ctypes.data_as(pointer),
            len(Q),
        )
        if status:
            raise BridgeError(f"the compiled batch metric failed (status {status})")
        out[~np.isfinite(out)] = 0.0
        return out
