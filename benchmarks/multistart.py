"""Multi-start and converged tracking, each against a baseline measured in the same run.

- Example II (both metrics): dynmanip's multi-start (compiled SQP per start) against what a
  competent user would write: scipy SLSQP on numeric pinocchio (``computeMinverse``, the frame
  Jacobian as the constraint's exact Jacobian, finite differences for d) from the same 16 starts;
  and against dynmanip's own IPOPT path. Global optimum found, over ``--seeds`` seeds.
- Panda hand problem: hits of the best known optimum (169.764) over the seeds, and wall time, for
  the default multi-start (32 SQP starts) against 16 IPOPT starts (the previous default).
- Converged warm tracking step, Panda (hand 0.3 m along y) and the planar RRR: SQP against IPOPT.
- Solo12 and Talos problems (CoM, feet held): build and solve times.

    python benchmarks/multistart.py [--seeds 20]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from optimizer import optimize_configuration, track
from optimizer.optimize.solvers.sampling import starts as draw_starts
from problems.optimization import example2, panda_problem, solo12_problem, talos_problem

GLOBAL = {"d1": 3.1755, "d2": 1.7778}
PANDA_BEST = 169.764


def slsqp_multistart(problem, metric, starts):
    """The lean baseline: SLSQP on numeric pinocchio, exact constraint Jacobian, FD objective."""
    model, data = problem.robot.model, problem.robot.model.createData()
    tip = model.getFrameId("tip")
    u = np.array(problem.objective.directions[0])
    Wi = 3 * 0.25 * np.eye(3)  # Wτ⁻¹ of eq 18 with τmax = 0.5, k = 3

    def length(q):
        Minv = pin.computeMinverse(model, data, q)
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)[:2]
        JM = J @ Minv
        A = JM @ Wi @ JM.T if metric == "d1" else JM @ J.T
        try:
            return 1.0 / np.sqrt(u @ np.linalg.solve(A, u))
        except np.linalg.LinAlgError:  # the start is singular (e.g. the arm straight)
            return 0.0

    def position(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[tip].translation[:2] - problem.target

    def position_jacobian(q):
        return pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)[:2]

    best = -np.inf
    for q0 in starts:
        r = minimize(
            lambda q: -length(q),
            q0,
            method="SLSQP",
            bounds=list(zip(problem.lower, problem.upper, strict=True)),
            constraints=[{"type": "eq", "fun": position, "jac": position_jacobian}],
            options={"ftol": 1e-10, "maxiter": 200},
        )
        if r.success and np.abs(position(r.x)).max() < 1e-8:
            best = max(best, -r.fun)
    return best


def timed(call, *args, **kwargs):
    t0 = time.perf_counter()
    out = call(*args, **kwargs)
    return out, time.perf_counter() - t0


RUNS = {
    "sqp16": lambda p, metric, seed: optimize_configuration(p, 16, seed).value,
    "sqp16raw": lambda p, metric, seed: optimize_configuration(p, 16, seed, screen=1).value,
    "sqp32": lambda p, metric, seed: optimize_configuration(p, 32, seed).value,
    "ipopt16": lambda p, metric, seed: optimize_configuration(p, 16, seed, method="ipopt").value,
    "slsqp16": lambda p, metric, seed: slsqp_multistart(
        p, metric, list(draw_starts(p, 16, np.random.default_rng(seed)))
    ),
}


def example2_rows(seeds: int) -> None:
    print(f"Example II, {seeds} seeds per metric (median time per multi-start)")
    for metric in ("d1", "d2"):
        problem = example2(metric)
        optimize_configuration(problem, starts=2)  # build and compile once, outside the timing
        optimize_configuration(problem, starts=2, method="ipopt")
        rows = {"sqp16": [], "sqp16raw": [], "sqp32": [], "ipopt16": [], "slsqp16": []}
        hits = dict.fromkeys(rows, 0)
        for seed in range(seeds):
            for name, run in RUNS.items():
                value, seconds = timed(run, problem, metric, seed)
                rows[name].append(seconds)
                hits[name] += abs(value - GLOBAL[metric]) < 1e-3
        median = {k: np.median(v) * 1e3 for k, v in rows.items()}
        print(
            f"  {metric}: "
            + "; ".join(f"{k} {median[k]:.1f} ms, global {hits[k]}/{seeds}" for k in rows)
        )
        print(
            f"      ratio SLSQP(16)/SQP(16) = {median['slsqp16'] / median['sqp16']:.1f}, "
            f"SLSQP(16)/SQP(32) = {median['slsqp16'] / median['sqp32']:.1f}, "
            f"IPOPT(16)/SQP(16) = {median['ipopt16'] / median['sqp16']:.1f}"
        )


def panda_rows(seeds: int) -> None:
    problem = panda_problem()
    optimize_configuration(problem, starts=2)
    optimize_configuration(problem, starts=2, method="ipopt")
    for label, kwargs in (
        ("SQP, 32 screened starts (default)", {}),
        ("SQP, 16 screened starts", {"starts": 16}),
        ("SQP, 32 raw starts (screen=1)", {"screen": 1}),
        ("IPOPT, 16 starts", {"starts": 16, "method": "ipopt"}),
    ):
        times, hits = [], 0
        for seed in range(seeds):
            result, seconds = timed(optimize_configuration, problem, seed=seed, **kwargs)
            times.append(seconds)
            hits += result.value > PANDA_BEST - 1e-3
        print(f"Panda, {label}: best known {hits}/{seeds} seeds, {np.median(times) * 1e3:.0f} ms")


def legged_rows() -> None:
    """Solo12 and Talos (CoM, feet held).

    The first call (NLP build and C compilation, cached on disk afterwards) and the solves after it.
    """
    for name, make in (("Solo12", solo12_problem), ("Talos", talos_problem)):
        t0 = time.perf_counter()
        problem = make()
        result, first = timed(optimize_configuration, problem, starts=2)
        print(f"{name}: problem {time.perf_counter() - t0 - first:.1f} s, first call {first:.1f} s")
        for starts in (8, 16):
            result, seconds = timed(optimize_configuration, problem, starts=starts, seed=1)
            print(
                f"  {starts} starts: {seconds:.2f} s, {result.status}, d {result.value:.4g}, "
                f"{result.converged} of {result.starts} converged"
            )


def tracking_rows() -> None:
    for name, problem, offset in (
        ("Panda", panda_problem(), np.array([0.0, 0.3, 0.0])),
        ("planar RRR", example2("d1"), np.array([0.4, -0.3])),
    ):
        targets = [problem.target + offset * i / 100 for i in range(101)]
        track(problem, targets[:3])
        track(problem, targets[:3], method="ipopt")
        medians = {}
        for method in ("sqp", "ipopt"):
            path = track(problem, targets, method=method)
            medians[method] = np.median([r.wall_time for r in path[1:]]) * 1e3
        print(
            f"Warm track step, {name}: SQP {medians['sqp']:.2f} ms, IPOPT "
            f"{medians['ipopt']:.2f} ms; ratio {medians['ipopt'] / medians['sqp']:.1f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    example2_rows(args.seeds)
    panda_rows(args.seeds)
    tracking_rows()
    legged_rows()


if __name__ == "__main__":
    main()
