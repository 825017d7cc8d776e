"""Example II multi-start: dynmanip (IPOPT, exact derivatives of the symbolic A(q)) against what a
user would otherwise write — scipy SLSQP on numeric pinocchio + numpy with finite-difference
gradients — from the same starts; and warm vs cold tracking time per step. Prints ratios measured
in this run.

    python benchmarks/multistart.py [--seeds 10]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from optimizer import optimize_configuration, track
from optimizer.solver import _starts
from problems.optimization import example2

GLOBAL = {"d1": 3.1755, "d2": 1.7778}


def numpy_length(model, data, tip, q, u, metric):
    """d(q) along u with numeric pinocchio: A = J M⁻¹ Wτ⁻¹ M⁻ᵀ Jᵀ (d1) or J M⁻¹ Jᵀ (d2)."""
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)[:2]
    Minv = np.linalg.inv(M)
    A = J @ Minv @ (3 * 0.25 * np.eye(3)) @ Minv @ J.T if metric == "d1" else J @ Minv @ J.T
    try:
        value = u @ np.linalg.solve(A, u)
    except np.linalg.LinAlgError:  # singular configuration: no length along u
        return 0.0
    return 1.0 / np.sqrt(value) if value > 0 else 0.0


def slsqp_multistart(problem, metric, starts):
    model, data = problem.robot.model, problem.robot.model.createData()
    tip = model.getFrameId("tip")
    u = np.array(problem.objective.directions[0])

    def position(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[tip].translation[:2] - problem.target

    best = -np.inf
    for q0 in starts:
        r = minimize(
            lambda q: -numpy_length(model, data, tip, q, u, metric),
            q0,
            method="SLSQP",
            bounds=list(zip(problem.lower, problem.upper, strict=True)),
            constraints=[{"type": "eq", "fun": position}],
            options={"ftol": 1e-10, "maxiter": 300},
        )
        if r.success and np.abs(position(r.x)).max() < 1e-8:
            best = max(best, -r.fun)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--starts", type=int, default=16)
    args = parser.parse_args()
    print(f"Example II, {args.starts} starts, {args.seeds} seeds per metric")
    for metric in ("d1", "d2"):
        problem = example2(metric)
        optimize_configuration(problem, starts=1)  # build the NLP once, outside the timing
        ours_t, theirs_t, ours_ok, theirs_ok = 0.0, 0.0, 0, 0
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            ours = optimize_configuration(problem, starts=args.starts, seed=seed)
            ours_t += time.perf_counter() - t0
            ours_ok += abs(ours.value - GLOBAL[metric]) < 1e-3
            starts = list(_starts(problem, args.starts, np.random.default_rng(seed)))
            t0 = time.perf_counter()
            theirs = slsqp_multistart(problem, metric, starts)
            theirs_t += time.perf_counter() - t0
            theirs_ok += abs(theirs - GLOBAL[metric]) < 1e-3
        n = args.seeds
        print(
            f"  {metric}: dynmanip {ours_t / n * 1e3:7.1f} ms per multi-start, global found "
            f"{ours_ok}/{n}; SLSQP+FD {theirs_t / n * 1e3:7.1f} ms, global found {theirs_ok}/{n};"
            f" speed ratio SLSQP/dynmanip = {theirs_t / ours_t:.2f}"
        )
    problem = example2("d1")
    targets = np.column_stack([np.linspace(0.5, 0.9, 50), np.linspace(1.5, 1.2, 50)])
    track(problem, targets[:2])
    warm = track(problem, targets, warm=True)
    cold = track(problem, targets, warm=False)
    warm_t = np.mean([r.wall_time for r in warm[1:]])
    cold_t = np.mean([r.wall_time for r in cold[1:]])
    cold_multi = []
    for target in targets[::10]:
        t0 = time.perf_counter()
        optimize_configuration(problem, starts=args.starts, target=target)
        cold_multi.append(time.perf_counter() - t0)
    print(
        f"Tracking 50 targets: warm {warm_t * 1e3:.2f} ms/step "
        f"({np.mean([r.iterations for r in warm[1:]]):.1f} it), cold single start "
        f"{cold_t * 1e3:.2f} ms/step ({np.mean([r.iterations for r in cold[1:]]):.1f} it), "
        f"cold multi-start {np.mean(cold_multi) * 1e3:.1f} ms/step; ratio cold/warm = "
        f"{cold_t / warm_t:.2f}, multi-start/warm = {np.mean(cold_multi) / warm_t:.1f}"
    )


if __name__ == "__main__":
    main()
