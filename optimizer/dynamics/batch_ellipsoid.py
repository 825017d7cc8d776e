"""The velocity and force ellipsoids of many configurations at once, compiled.

``V = J P Jᵀ`` (velocity, under joint-velocity limits, contacts held) or ``J T⁻² Jᵀ`` (force,
under the torque box: its radii are the inverse square roots) and their eigen-decompositions by
Jacobi rotations (:func:`~optimizer.dynamics.eigen.symmetric_eigen`) are generated as C and
run over the rows by :func:`~optimizer.dynamics.batch.batch_loop`, as the batch metric is.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..exceptions import DimensionError
from ..model.bridge import cache_root
from ..model.codegen import library_path
from ..model.joints import check_units
from ..model.points import PointOfInterest
from ..model.robot import Robot
from ..validate import MAX_TORQUE, MIN_TORQUE, real_array
from .batch import batch_loop, run_rows
from .eigen import symmetric_eigen
from .kinematic import MAX_VELOCITY, check_limits, takes_force_family, velocity_matrix
from .quantities import evaluate

__all__ = ["BatchEllipsoid"]

#: The families a batch ellipsoid computes.
FAMILIES = ("velocity", "force")


class BatchEllipsoid:
    """Compiled velocity or force ellipsoids (radii and axes) for many configurations.

    >>> e = BatchEllipsoid(robot, robot.point("panda_hand"), "velocity", limits)
    >>> radii, axes = e(Q)   # N × m (largest first) and N × m × m (axes as columns)

    Args:
        robot: the robot (a force ellipsoid needs every joint actuated and no contact).
        point: the point of interest.
        family: ``"velocity"`` or ``"force"``.
        limits: the joint-velocity limits (velocity) or the torque limits (force); ``None`` for
            unit velocity limits or the robot's torque limits.
        threads: threads for batches of 4096 rows or more (default: every core).

    Raises:
        DimensionError: an unknown family, or a force ellipsoid of a robot it does not fit.
        LimitError: a limit that is zero, negative or not finite (naming the joint).
    """

    def __init__(
        self,
        robot: Robot,
        point: PointOfInterest,
        family: str = "velocity",
        limits: Sequence[float] | None = None,
        threads: int | None = None,
    ) -> None:
        robot.point(point.frame, point.axes)
        if family not in FAMILIES:
            raise DimensionError(f"family: give one of {FAMILIES}, got {family!r}")
        if family == "force" and not takes_force_family(robot):
            raise DimensionError("family: the force ellipsoid needs a robot whose every joint is "
                                 "actuated and that holds no contact")  # fmt: skip
        if limits is None:
            limits = np.ones(robot.nv) if family == "velocity" else robot.torque_limits
        low, high = (1e-9, MAX_VELOCITY) if family == "velocity" else (MIN_TORQUE, MAX_TORQUE)
        self.limits = check_limits(limits, "limits", robot.nv, low, high)
        self.robot, self.point, self.family = robot, point, family
        self.threads = max(1, threads if threads is not None else (os.cpu_count() or 1))
        q = ca.SX.sym("q", robot.nq)
        x = evaluate(robot, point, q, ca.DM.zeros(robot.nv))
        scaled = ca.DM(self.limits**2 if family == "velocity" else self.limits**-2.0)
        G = velocity_matrix(x.J, ca.diag(scaled), x.Jc if family == "velocity" else None)
        values, vectors = symmetric_eigen(G)
        self.function = ca.Function("metric", [q, ca.SX.sym("u", 1)],
                                    [ca.vertcat(values, ca.vec(vectors))])  # fmt: skip
        self.library = library_path(self.function, cache_root() / robot.symbolic.key,
                                    f"batch_{family}_ellipsoid")  # fmt: skip
        self._batch = batch_loop(self.function, self.library)

    def __call__(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """The radii (largest first) and the axes (as columns) at each row of ``Q``.

        Args:
            Q: configurations (N × nq).

        Returns:
            ``(radii N × m, axes N × m × m)``; a force ellipsoid's radius along a direction its
            torques cannot push is ``inf`` (J loses rank there).

        Raises:
            DimensionError: bad configurations.
        """
        m = len(self.point.axes)
        Q = np.ascontiguousarray(real_array(Q, "configurations", (-1, self.robot.nq), copy=False))
        check_units(self.robot.model, Q, "configurations")
        out = np.empty((len(Q), m + m * m))
        run_rows(self._batch, Q, np.zeros(1), 0, out, self.threads)
        eig = np.clip(out[:, :m], 0.0, None)
        axes = out[:, m:].reshape(len(Q), m, m).transpose(0, 2, 1)  # column-major vec
        with np.errstate(divide="ignore"):
            radii = np.sqrt(eig) if self.family == "velocity" else 1.0 / np.sqrt(eig)
        order = np.argsort(-radii, axis=1)
        radii = np.take_along_axis(radii, order, axis=1)
        axes = np.take_along_axis(axes, order[:, None, :], axis=2)
        return radii, axes
