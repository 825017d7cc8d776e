"""The exported resolver's tick (issue 31), against the same tick from Python and pink's step.

For each robot: ``export`` the resolver, build it with CMake, run its example (a fixed-rate 1 kHz
loop following a target moving on a 5 cm circle, tick times by ``clock_gettime``), then the same
ticks through the Python ``Resolver`` (the interpreter's cost: the same C underneath), and on
Panda pink's ``solve_ik`` step (FrameTask on the hand + ManipulabilityTask, DAQP) on the same
targets. Prints one table row per measurement and the example's histogram.

    python benchmarks/export.py [--ticks 60000] [--robots panda talos]
"""

from __future__ import annotations

import argparse
import pathlib
import re
import shutil
import statistics
import subprocess
import tempfile
import time

import numpy as np
import pinocchio as pin

from optimizer import Resolver
from optimizer.realtime import export
from problems.optimization import PANDA_READY, panda_problem, talos_problem

PROBLEMS = {"panda": panda_problem, "talos": talos_problem}


def circle(centre: np.ndarray, ticks: int) -> list[np.ndarray]:
    """The example's targets: a 5 cm circle in x-y, one turn in 4000 ticks."""
    out = []
    for k in range(ticks):
        phase = 2 * np.pi * k / 4000
        t = centre.copy()
        t[0] += 0.05 * (np.cos(phase) - 1)
        t[1] += 0.05 * np.sin(phase)
        out.append(t)
    return out


def exported(resolver: Resolver, ticks: int, scratch: pathlib.Path) -> str:
    folder = export(resolver, scratch / "export")
    cmake = shutil.which("cmake")
    for command in ([cmake, "-S", str(folder), "-B", str(folder / "build")],
                    [cmake, "--build", str(folder / "build"), "-j2"]):  # fmt: skip
        subprocess.run(command, check=True, capture_output=True)
    done = subprocess.run([str(folder / "build" / "dm_example"), str(ticks)], check=True,
                          capture_output=True, text=True)  # fmt: skip
    return done.stdout


def python_ticks(problem, options, targets) -> list[float]:
    resolver = Resolver(problem, **options)
    times = []
    for target in targets:
        t0 = time.perf_counter()
        resolver.step(target)
        times.append(time.perf_counter() - t0)
    return times


def pink_ticks(problem, targets, dt: float) -> list[float]:
    import pink
    from pink.tasks import FrameTask, ManipulabilityTask

    model = problem.robot.model
    hand = FrameTask("panda_hand", position_cost=1000.0, orientation_cost=0.0)
    manipulability = ManipulabilityTask("panda_hand", model, mask="position")
    configuration = pink.Configuration(model, model.createData(), PANDA_READY.copy())
    times = []
    for target in targets:
        t0 = time.perf_counter()
        hand.set_target(pin.SE3(np.eye(3), target))
        velocity = pink.solve_ik(configuration, [hand, manipulability], dt, solver="daqp")
        configuration.integrate_inplace(velocity, dt)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=60000)
    parser.add_argument("--python-ticks", type=int, default=5000)
    parser.add_argument("--robots", nargs="+", default=["panda", "talos"], choices=PROBLEMS)
    args = parser.parse_args()
    for name in args.robots:
        problem = PROBLEMS[name]()
        options = {}
        if name == "panda":
            options = {"velocity_limits": problem.robot.model.velocityLimit, "dt": 1e-3}
        with tempfile.TemporaryDirectory() as scratch:
            text = exported(Resolver(problem, **options), args.ticks, pathlib.Path(scratch))
        median = float(re.search(r"median ([\d.]+)", text).group(1))
        p999 = float(re.search(r"p99\.9 ([\d.]+)", text).group(1))
        print(f"{name}: exported tick, {args.ticks} ticks at 1 kHz: median {median:.2f} us, "
              f"p99.9 {p999:.2f} us ({p999 / median:.2f}x the median)")  # fmt: skip
        print(text)
        targets = circle(np.asarray(problem.target, dtype=float), args.python_ticks)
        ours = statistics.median(python_ticks(problem, options, targets)) * 1e6
        print(f"{name}: the same ticks from Python: median {ours:.2f} us "
              f"({ours / median:.2f}x the exported tick: the interpreter's cost)")  # fmt: skip
        if name == "panda":
            theirs = statistics.median(pink_ticks(problem, targets, 1e-3)) * 1e6
            print(f"panda: pink solve_ik step, same targets: median {theirs:.2f} us; exported "
                  f"tick / pink = {median / theirs:.3f} (target <= 0.25)")  # fmt: skip


if __name__ == "__main__":
    main()
