"""Batch d(q, u) on the 7-dof Panda.

Dynmanip's compiled batch metric against a numeric pinocchio + numpy loop and against pycapacity's
acceleration_ellipsoid (same configurations, same numbers), on one thread and on every core. Prints
configurations per second and the ratios, all measured in this run (the loops are single-threaded
Python, as a user would write them).

    python benchmarks/batch.py [--n 200000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from optimizer import TorqueBounds
from optimizer.dynamics.batch import BatchMetric
from problems import panda


def pinocchio_numpy(model, data, frame, Q, u, Wtau_inv):
    out = np.empty(len(Q))
    for i, q in enumerate(Q):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        Jp = J @ np.linalg.inv(M)
        A = Jp @ Wtau_inv @ Jp.T
        out[i] = 1.0 / np.sqrt(u @ np.linalg.solve(A, u))
    return out


def pycapacity_loop(model, data, frame, Q, u, tau):
    import pycapacity.robot as capacity

    out = np.empty(len(Q))
    k = len(tau)
    for i, q in enumerate(Q):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        e = capacity.acceleration_ellipsoid(J, M, tau)  # k = 1 normalisation
        A = e.rotation @ np.diag(e.radii**2) @ e.rotation.T * k  # eq 18's 1/k
        out[i] = 1.0 / np.sqrt(u @ np.linalg.solve(A, u))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200_000)
    parser.add_argument("--n-loop", type=int, default=2_000)
    args = parser.parse_args()
    robot = panda()
    point = robot.point("panda_hand", "xyz")
    rng = np.random.default_rng(0)
    Q = robot.random_configurations(rng, args.n)
    u = np.array([0.0, 0.0, 1.0])
    single = BatchMetric(robot, point, "length", TorqueBounds(), threads=1)
    metric = BatchMetric(robot, point, "length", TorqueBounds())  # every core
    single(Q[:5000], u), metric(Q[:5000], u)  # warm up (library loaded, pages touched)

    def rate(m) -> float:
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            m(Q, u)
            best = min(best, time.perf_counter() - t0)
        return args.n / best

    one, ours = rate(single), rate(metric)
    values = metric(Q, u)
    model, data = robot.model, robot.model.createData()
    frame = model.getFrameId("panda_hand")
    Wtau_inv = np.diag(robot.k * robot.torque_limits**2)
    sub = Q[: args.n_loop]
    t0 = time.perf_counter()
    reference = pinocchio_numpy(model, data, frame, sub, u, Wtau_inv)
    loop = args.n_loop / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    peer = pycapacity_loop(model, data, frame, sub, u, robot.torque_limits)
    capacity = args.n_loop / (time.perf_counter() - t0)
    gap = (
        max(
            np.abs(values[: args.n_loop] - reference).max(),
            np.abs(values[: args.n_loop] - peer).max(),
        )
        / np.abs(reference).max()
    )
    print(f"Panda d(q, u), {args.n} configurations (largest relative gap {gap:.1e})")
    print(f"  dynmanip, 1 thread   : {one:12,.0f} configurations/s ({1e6 / one:.3f} µs each)")
    print(
        f"  dynmanip, {metric.threads} threads  : {ours:12,.0f} configurations/s -> ratio "
        f"{ours / one:.2f}x the single thread"
    )
    print(f"  pinocchio + numpy    : {loop:12,.0f} configurations/s -> ratio {ours / loop:,.0f}x")
    print(
        f"  pycapacity ellipsoid : {capacity:12,.0f} configurations/s -> ratio "
        f"{ours / capacity:,.0f}x"
    )


if __name__ == "__main__":
    main()
