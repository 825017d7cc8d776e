"""Humanoid scale (issue 19): the table of its targets, each with a baseline from the same run.

- Cold first call (a fresh compile cache: build, compile, one start), Talos and Solo12: today's
  code against the compile as it was before issue 19 (every source at ``-O2``, the SQP engine
  built after the screening, not beside it), each in a child process with its own empty cache.
- Warm: Talos 8 starts, Solo12 16 starts (time and optimum), the casadi VM's evaluation of the
  objective ``−log d`` with its gradient and the task Jacobian, and a resolver tick on Talos
  following a moving CoM target (median, with the soles' and the joint limits' worst violation).

    python benchmarks/humanoid.py [--skip-cold]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import casadi as ca
import numpy as np

import optimizer.model.codegen as codegen
import optimizer.optimize.cache as cache
from optimizer import Resolver, optimize_configuration
from optimizer.dynamics import metrics
from optimizer.dynamics.mapping import torque_mapping
from optimizer.dynamics.quantities import evaluate
from problems.optimization import solo12_problem, talos_problem

PROBLEMS = {"talos": talos_problem, "solo12": solo12_problem}


def cold(name: str, baseline: bool) -> float:
    """The first call's seconds (in this process, whose compile cache is empty)."""
    if baseline:
        codegen.LARGE_SOURCE = 10**12  # every source at -O2
        cache.CompiledProblem.prepare = lambda self, *names: None  # the engine built afterwards
    problem = PROBLEMS[name]()
    t = time.perf_counter()
    optimize_configuration(problem, starts=1)
    return time.perf_counter() - t


def cold_row(name: str, baseline: bool) -> float:
    with tempfile.TemporaryDirectory() as scratch:
        env = dict(os.environ, DYNMANIP_CACHE_DIR=scratch)
        command = [sys.executable, __file__, "--cold", name, *(["--baseline"] if baseline else [])]
        done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def evaluation_ms(problem) -> float:
    """The VM's time for ``−log d``, its gradient and the task Jacobian, at the reference."""
    robot = problem.robot
    q = ca.SX.sym("q", robot.nq)
    x = evaluate(robot, problem.point, q, ca.DM.zeros(robot.nv))
    A = problem.weighting.manipulability_matrix(robot, x, torque_mapping(x), None)
    f = -metrics.log_length(A, ca.DM(problem.objective.directions[0]))
    task = ca.vertcat(x.position, ca.vec(x.Jc))
    F = ca.Function("f", [q], [f, ca.gradient(f, q), ca.jacobian(task, q)])
    times = []
    for _ in range(30):
        t = time.perf_counter()
        F(problem.reference)
        times.append(time.perf_counter() - t)
    return 1e3 * min(times), F.n_instructions()


def resolver_row(problem, ticks: int = 300) -> tuple[float, float, float]:
    """Median tick (ms) following the CoM 5 cm along y over ``ticks``.

    With the worst task residual (CoM and soles) and joint-limit violation seen at any tick.
    """
    resolver = Resolver(problem)
    start = np.asarray(problem.target, dtype=float)
    resolver.step(start)  # compiles (cached on disk)
    lower, upper = problem.lower, problem.upper
    times, sole, limits = [], 0.0, 0.0
    for i in range(1, ticks + 1):
        target = start + np.array([0.0, 0.05 * i / ticks, 0.0])
        t = time.perf_counter()
        tick = resolver.step(target)
        times.append(time.perf_counter() - t)
        joints = tick.q[7:]
        limits = max(limits, float(np.max(lower[7:] - joints)), float(np.max(joints - upper[7:])))
        sole = max(sole, tick.task_error or 0.0)
    return 1e3 * statistics.median(times), sole, limits


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-cold", action="store_true")
    parser.add_argument("--cold", choices=PROBLEMS)
    parser.add_argument("--baseline", action="store_true")
    args = parser.parse_args()
    if args.cold:
        print(json.dumps(cold(args.cold, args.baseline)))
        return
    if not args.skip_cold:
        for name in ("talos", "solo12"):
            print(f"cold first call, {name} ...", file=sys.stderr, flush=True)
            before = cold_row(name, baseline=True)
            today = cold_row(name, baseline=False)
            print(f"{name}: cold first call {today:.1f} s (before issue 19's compile: "
                  f"{before:.1f} s, {before / today:.2f}x)")  # fmt: skip
    for name, starts in (("talos", 8), ("solo12", 16)):
        problem = PROBLEMS[name]()
        optimize_configuration(problem, starts=2)
        t = time.perf_counter()
        result = optimize_configuration(problem, starts=starts, seed=1)
        seconds = time.perf_counter() - t
        ms, ops = evaluation_ms(problem)
        print(f"{name}: {starts} starts {seconds:.2f} s, d {result.value:.4f} ({result.status}, "
              f"{result.converged} of {starts} converged); objective + gradient + task Jacobian "
              f"{ops} SX operations, {ms:.3f} ms in the VM")  # fmt: skip
    tick, sole, limits = resolver_row(talos_problem())
    print(f"talos: resolver tick {tick:.3f} ms median (moving CoM target), worst task residual "
          f"{sole:.1e}, worst joint-limit violation {limits:.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
