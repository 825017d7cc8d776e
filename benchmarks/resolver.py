"""Real-time resolver tick against pink's control step, on the same Panda hand-position task.

dynmanip: ``Resolver.step(target)``: one compiled SQP tick that tracks the hand position and
ascends d (eq 33, along z) in the task's null space. pink (pin-pink, the benchmark-only baseline):
``solve_ik`` with a hand FrameTask (position only) and a PostureTask, DAQP, then
``integrate_inplace``; that is differential IK, which cannot optimise dynamic manipulability.
Both follow the same target, moving 0.3 m along y in ``--steps`` ticks, and the script prints the
median time per tick, the ratio, and each one's final hand error.

    pip install pin-pink daqp    # benchmark-only
    python benchmarks/resolver.py [--steps 1000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

from optimizer import Resolver
from problems.optimization import PANDA_READY, panda_problem


def hand_error(model, q, target) -> float:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return float(np.abs(data.oMf[model.getFrameId("panda_hand")].translation - target).max())


def run_dynmanip(problem, targets, repeats):
    resolver = Resolver(problem)
    for _ in range(50):  # settle on the task before timing
        resolver.step()
    times = []
    for _ in range(repeats):
        resolver.reset(problem.reference)
        for _ in range(50):
            resolver.step()
        for target in targets:
            t0 = time.perf_counter()
            tick = resolver.step(target)
            times.append(time.perf_counter() - t0)
    return times, tick


def run_pink(problem, targets, repeats, dt):
    from pink import Configuration, solve_ik
    from pink.tasks import FrameTask, PostureTask

    model = problem.robot.model
    data = model.createData()
    hand = FrameTask("panda_hand", position_cost=1.0, orientation_cost=0.0)
    posture = PostureTask(cost=1e-3)
    posture.set_target(PANDA_READY)
    times = []
    for _ in range(repeats):
        configuration = Configuration(model, data, PANDA_READY.copy())
        for target in targets:
            t0 = time.perf_counter()
            hand.set_target(pin.SE3(np.eye(3), target))
            velocity = solve_ik(configuration, [hand, posture], dt, solver="daqp")
            configuration.integrate_inplace(velocity, dt)
            times.append(time.perf_counter() - t0)
    return times, configuration.q


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    problem = panda_problem()
    start = problem.target.copy()
    targets = [start + np.array([0.0, 0.3 * i / args.steps, 0.0]) for i in range(1, args.steps + 1)]
    ours, tick = run_dynmanip(problem, targets, args.repeats)
    theirs, q_pink = run_pink(problem, targets, args.repeats, dt=1e-3)
    a, b = statistics.median(ours) * 1e6, statistics.median(theirs) * 1e6
    model = problem.robot.model
    print(f"dynmanip resolver tick: {a:.1f} µs median (d = {tick.value:.3f} at the end, "
          f"hand error {hand_error(model, tick.q, targets[-1]):.2e} m)")  # fmt: skip
    print(f"pink solve_ik step:     {b:.1f} µs median (differential IK, no d; hand error "
          f"{hand_error(model, q_pink, targets[-1]):.2e} m)")  # fmt: skip
    print(f"ratio dynmanip / pink: {a / b:.2f}")


if __name__ == "__main__":
    main()
