"""Fast batch evaluation of a metric over many configurations.

The symbolic metric is generated as C by CasADi, compiled with the machine's C compiler into a
shared library with a batch loop, cached on disk per model and metric, and called once per batch
through ctypes on numpy buffers (no per-configuration Python work).
"""

from __future__ import annotations

import ctypes
import functools
import os
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np

from ..exceptions import BridgeError, DimensionError
from ..model.bridge import cache_root
from ..model.codegen import compile_library, library_path
from ..model.joints import check_units
from ..model.points import PointOfInterest
from ..model.robot import Robot
from ..validate import real_array
from . import metrics
from .eigen import INDEX_SHAPES, eigen_index, symmetric_eigenvalues
from .kinematic import gram_eigenvalues, velocity_matrix, yoshikawa_index
from .mapping import torque_mapping
from .quantities import evaluate
from .weighting import AccelerationBounds, TorqueBounds, Weighting, identity_weighting

METRICS = ("length", "projection", "volume", "torque_norm")
#: The manipulability family's indices of extreme eigenvalues (:mod:`optimizer.dynamics.kinematic`):
#: compiled whole, ``G = J P Jᵀ`` (``J P_M Jᵀ`` for ``asada``) and its eigenvalues by Jacobi
#: rotations (:func:`~optimizer.dynamics.eigen.symmetric_eigenvalues`). Yoshikawa's ``√det G``.
SPECTRAL = ("minsingular", "invcondition", "asada")
INDICES = ("yoshikawa", *SPECTRAL)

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
    res[0] = out + i * N_OUT;
    if (metric(arg, res, iw, w, 0)) return 2;
  }
  return 0;
}
"""


@functools.cache
def _pool() -> ThreadPoolExecutor:
    return ThreadPoolExecutor(os.cpu_count() or 1, thread_name_prefix="dynmanip-batch")


def batch_loop(function: ca.Function, library) -> ctypes._CFuncPtr:
    """The compiled loop over rows of ``function(q, u)`` (its one output per row), built once.

    Args:
        function: ``metric(q, u) -> out`` (named ``metric``; a column of numbers per row).
        library: the shared library's path (compiled here when it does not exist).

    Returns:
        The loaded ``dynmanip_batch``.
    """
    if not library.exists():
        work = max(1, int(function.sz_w()))
        loop = _LOOP.replace("WORK_SIZE", str(work)).replace("N_OUT", str(function.numel_out(0)))
        compile_library(function, library, loop)
    batch = ctypes.CDLL(str(library)).dynmanip_batch
    pointer, size = ctypes.POINTER(ctypes.c_double), ctypes.c_longlong
    batch.argtypes = [pointer, size, pointer, size, pointer, size]
    batch.restype = ctypes.c_int
    return batch


def run_rows(batch, Q: np.ndarray, U: np.ndarray, stride: int, out: np.ndarray, threads: int):
    """``batch`` over the rows of ``Q`` into ``out`` (rows × outputs), on ``threads`` threads.

    Batches of 4096 rows or more are split across the threads (ctypes releases the GIL).

    Args:
        batch: :func:`batch_loop`'s function.
        Q: the configurations (C-contiguous rows).
        U: the directions (one row, ``stride`` 0, or one per configuration).
        stride: ``U``'s row stride.
        out: the results (C-contiguous, one row per configuration).
        threads: the threads at most.

    Raises:
        BridgeError: the compiled loop failed.
    """
    pointer = ctypes.POINTER(ctypes.c_double)

    def run(job) -> int:
        start, count = job
        return batch(Q[start:].ctypes.data_as(pointer), Q.shape[1],
                     (U[start:] if stride else U).ctypes.data_as(pointer), stride,
                     out[start:].ctypes.data_as(pointer), count)  # fmt: skip

    chunks = np.array_split(np.arange(len(Q)), threads if len(Q) >= 4096 else 1)
    jobs = [(int(c[0]), len(c)) for c in chunks if len(c)]
    statuses = [run(jobs[0])] if len(jobs) == 1 else list(_pool().map(run, jobs))
    if any(statuses):
        raise BridgeError(f"the compiled batch failed (status {max(statuses)})")


def metric_function(
    robot: Robot, point: PointOfInterest, metric: str, weighting: Weighting | None = None
) -> ca.Function:
    """``(q, u) -> value`` of ``metric`` at zero velocity.

    ``(q, u) -> value`` of ``metric`` (d, s, volume, or ``‖τ‖`` of the ``Wτ = I`` minimum torques),
    at zero velocity, from the same formulation as the numeric core.
    """
    if metric not in METRICS + INDICES:
        raise DimensionError(f"unknown metric {metric!r}; choose one of {METRICS + INDICES}")
    weighting = TorqueBounds() if weighting is None else weighting
    q = ca.SX.sym("q", robot.nq)
    u = ca.SX.sym("u", len(point.axes))
    x = evaluate(robot, point, q, ca.DM.zeros(robot.nv))
    m = torque_mapping(x)
    reduction = None
    if isinstance(weighting, AccelerationBounds):
        q0 = robot.random_configuration(np.random.default_rng(0))
        reduction = weighting.reduction_at(robot, point, q0)
    if metric in SPECTRAL:
        shape = INDEX_SHAPES[metric]
        G = velocity_matrix(x.J, x.Minv if shape.inertial else None, x.Jc)
        value = eigen_index(symmetric_eigenvalues(G), shape.ratio, shape.power)
    elif metric == "yoshikawa":
        value = yoshikawa_index(velocity_matrix(x.J, None, x.Jc))
    elif metric == "torque_norm":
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


class BatchMetric:
    """A compiled ``metric(q, u)`` for many configurations at once.

    >>> d = BatchMetric(robot, robot.point("panda_hand"), "length")
    >>> values = d(Q, u)   # Q: N×nq, u: m or N×m

    Batches of 4096 rows or more are split across ``threads`` threads (default: every core).
    """

    def __init__(
        self,
        robot: Robot,
        point: PointOfInterest,
        metric: str = "length",
        weighting: Weighting | None = None,
        threads: int | None = None,
    ) -> None:
        robot.point(point.frame, point.axes)
        self.robot, self.point, self.metric = robot, point, metric
        self.weighting = TorqueBounds() if weighting is None else weighting
        self.threads = max(1, threads if threads is not None else (os.cpu_count() or 1))
        self.function = metric_function(robot, point, metric, weighting)
        self.library = library_path(
            self.function, cache_root() / robot.symbolic.key, f"batch_{metric}"
        )
        self._batch = batch_loop(self.function, self.library)

    def __call__(self, Q: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """The metric at each row of ``Q`` (N×nq, finite) along ``u`` (m, or N×m; non-zero).

        Rows where the compiled formula is not finite (an exactly singular configuration) are
        evaluated by the numeric core instead, with its definitions (a flat ellipsoid's length is
        its extent along its span, 0 off it; its volume is 0).
        """
        m = len(self.point.axes)
        Q = np.ascontiguousarray(real_array(Q, "configurations", (-1, self.robot.nq), copy=False))
        self._check_units(Q)
        if u is None:
            U, stride = np.ones(m), 0
        else:
            U = real_array(u, "direction", [(m,), (len(Q), m)])
            stride = 0 if U.ndim == 1 else m
            U = np.ascontiguousarray(U)
            if self.metric != "volume" and not np.all(np.linalg.norm(U.reshape(-1, m), axis=1) > 0):
                raise DimensionError("direction: give directions with a non-zero entry")
        out = np.empty(len(Q))
        run_rows(self._batch, Q, U, stride, out, self.threads)
        for i in np.flatnonzero(~np.isfinite(out)):
            out[i] = self._core(Q[i], U if stride == 0 else U[i])
        return out

    def _check_units(self, Q: np.ndarray) -> None:
        """Quaternions and (cos, sin) pairs in every row have unit norm."""
        check_units(self.robot.model, Q, "configurations")

    def _core(self, q: np.ndarray, u: np.ndarray) -> float:
        """The metric at one configuration from the numeric core (see :meth:`__call__`)."""
        from .ellipsoid import ellipsoid, minimum_torques, state

        s = state(self.robot, self.point, q)
        if self.metric in INDICES:
            shape, x = INDEX_SHAPES[self.metric], s.quantities
            eig = gram_eigenvalues(x.J.full(), x.Jc.full(), x.M.full() if shape.inertial else None)
            return float(eigen_index(eig, shape.ratio, shape.power))
        if self.metric == "torque_norm":
            return minimum_torques(s, u, identity_weighting(self.robot)).norm
        e = ellipsoid(s, self.weighting)
        return {"length": e.length, "projection": e.projection}.get(
            self.metric, lambda _: e.volume
        )(u)
