"""The manipulability family on Panda (issue 30), each row against a baseline in the same run.

Batch indices, the ellipsoids, the force polytope, the resolver against pink's
ManipulabilityTask, and each index's optimisation over seeds.

Every row measures dynmanip and its baseline in the same run:

- batch Yoshikawa (and σ_min, σ_min/σ_max), and batch velocity and force ellipsoids (radii and
  axes), over ``--n`` configurations: ``BatchMetric`` against a
  numeric pinocchio + numpy SVD loop and against pycapacity's ``velocity_ellipsoid`` (its radii's
  product) on pinocchio's Jacobian, per configuration;
- the velocity and force ellipsoids per configuration from J: ours against pycapacity's;
- the force polytope (7 torques, 3-D, gravity's offset): ours against pycapacity's
  ``force_polytope``, the same vertices;
- the resolver's tick on Yoshikawa against pink's ``solve_ik`` with a hand FrameTask and a
  ManipulabilityTask (DAQP), the same hand target, and the index both reach after 200 ticks;
- each index's optimisation with the default starts over ``--seeds`` seeds against the best
  optimum of one 300-start run.

    python benchmarks/family.py [--n 50000] [--seeds 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

from optimizer import (
    Resolver,
    force_ellipsoid,
    force_polytope,
    optimize_configuration,
    velocity_ellipsoid,
)
from optimizer.dynamics.batch import BatchMetric
from problems.optimization import PANDA_READY, panda_problem

HAND = "panda_hand"


def _jacobians(model, Q):
    data = model.createData()
    fid = model.getFrameId(HAND)
    for q in Q:
        yield pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3], data, q


def batch_rows(robot, n: int) -> None:
    import pycapacity.robot as pyc

    point = robot.point(HAND, "xyz")
    Q = robot.random_configurations(np.random.default_rng(0), n)
    loop_n = min(n, 2000)
    for metric in ("yoshikawa", "minsingular", "invcondition"):
        batch = BatchMetric(robot, point, metric)
        batch(Q[:10])
        t0 = time.perf_counter()
        ours = batch(Q)
        t_ours = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        loop = [np.linalg.svd(J, compute_uv=False)
                for J, _, _ in _jacobians(robot.model, Q[:loop_n])]  # fmt: skip
        t_loop = (time.perf_counter() - t0) / loop_n
        t0 = time.perf_counter()
        theirs = [pyc.velocity_ellipsoid(J, np.ones(7)).radii
                  for J, _, _ in _jacobians(robot.model, Q[:loop_n])]  # fmt: skip
        t_pyc = (time.perf_counter() - t0) / loop_n
        index = {"yoshikawa": np.prod, "minsingular": np.min,
                 "invcondition": lambda s: s.min() / s.max()}[metric]  # fmt: skip
        error = max(abs(ours[i] - index(s)) / max(abs(index(s)), 1e-300)
                    for i, s in enumerate(theirs[:200]))  # fmt: skip
        print(f"batch {metric:12s}: {t_ours * 1e6:7.2f} µs/config; pinocchio+numpy "
              f"{t_loop * 1e6:7.1f} µs ({t_loop / t_ours:5.0f}×); pycapacity {t_pyc * 1e6:7.1f} µs "
              f"({t_pyc / t_ours:5.0f}×); largest relative difference {error:.1e}")  # fmt: skip
        assert len(loop) == loop_n


def batch_ellipsoid_rows(robot, n: int) -> None:
    import pycapacity.robot as pyc

    from optimizer.dynamics.batch_ellipsoid import BatchEllipsoid

    point = robot.point(HAND, "xyz")
    Q = robot.random_configurations(np.random.default_rng(2), n)
    dq, tau = np.asarray(robot.model.velocityLimit), robot.torque_limits
    loop_n = min(n, 2000)
    cases = (("velocity", dq, lambda J: pyc.velocity_ellipsoid(J, dq)),
             ("force", tau, lambda J: pyc.force_ellipsoid(J, tau)))  # fmt: skip
    for family, limits, oracle in cases:
        batch = BatchEllipsoid(robot, point, family, limits)
        batch(Q[:10])
        t0 = time.perf_counter()
        batch(Q)
        t_ours = (time.perf_counter() - t0) / n
        scale = np.diag(dq) if family == "velocity" else np.diag(1 / tau)
        t0 = time.perf_counter()
        for J, _, _ in _jacobians(robot.model, Q[:loop_n]):
            np.linalg.svd(J @ scale)
        t_loop = (time.perf_counter() - t0) / loop_n
        t0 = time.perf_counter()
        for J, _, _ in _jacobians(robot.model, Q[:loop_n]):
            oracle(J)
        t_pyc = (time.perf_counter() - t0) / loop_n
        print(f"batch {family} ellipsoid: {t_ours * 1e6:6.2f} µs/config (radii and axes); "
              f"pinocchio+numpy SVD {t_loop * 1e6:6.1f} µs ({t_loop / t_ours:4.0f}×); "
              f"pycapacity {t_pyc * 1e6:6.1f} µs ({t_pyc / t_ours:4.0f}×)")  # fmt: skip


def ellipsoid_and_polytope_rows(robot) -> None:
    import pycapacity.robot as pyc

    Q = robot.random_configurations(np.random.default_rng(1), 200)
    tau = robot.torque_limits
    rows = list(_jacobians(robot.model, Q))
    for name, mine, theirs in (
        ("velocity ellipsoid", lambda J: velocity_ellipsoid(J, np.ones(7)).radii,
         lambda J: pyc.velocity_ellipsoid(J, np.ones(7)).radii),
        ("force ellipsoid", lambda J: force_ellipsoid(J, tau).radii,
         lambda J: pyc.force_ellipsoid(J, tau).radii),
    ):  # fmt: skip
        a = _per_call([lambda J=J, f=mine: f(J) for J, _, _ in rows])
        b = _per_call([lambda J=J, f=theirs: f(J) for J, _, _ in rows])
        print(f"{name:18s} from J: {a * 1e6:6.1f} µs; pycapacity {b * 1e6:6.1f} µs "
              f"({b / a:.2f}×)")  # fmt: skip
    gravity = [pin.computeGeneralizedGravity(robot.model, d, q) for _, d, q in rows[:50]]
    a = _per_call([lambda J=J, g=g: force_polytope(J, tau, -tau, g)
                   for (J, _, _), g in zip(rows[:50], gravity, strict=True)])  # fmt: skip
    b = _per_call([lambda J=J, g=g: pyc.force_polytope(J, tau, -tau, g)
                   for (J, _, _), g in zip(rows[:50], gravity, strict=True)])  # fmt: skip
    J, _, _ = rows[0]
    mine, theirs = force_polytope(J, tau, -tau, gravity[0]), pyc.force_polytope(J, tau, -tau,
                                                                                 gravity[0])
    d = np.linalg.norm(mine.vertices[:, None] - theirs.vertices.T[None], axis=2)
    print(f"force polytope (3-D, 7 torques, gravity): {a * 1e3:.2f} ms; pycapacity "
          f"{b * 1e3:.2f} ms ({b / a:.1f}×); {len(mine.vertices)} vs {theirs.vertices.shape[1]} "
          f"vertices, Hausdorff {max(d.min(0).max(), d.min(1).max()):.1e} N")  # fmt: skip


def _per_call(calls) -> float:
    t0 = time.perf_counter()
    for call in calls:
        call()
    return (time.perf_counter() - t0) / len(calls)


def resolver_row(ticks: int = 200, dt: float = 0.01) -> None:
    import pink
    from pink.tasks import FrameTask, ManipulabilityTask

    problem = panda_problem().maximize("yoshikawa")
    model = problem.robot.model
    hand = FrameTask(HAND, position_cost=1000.0, orientation_cost=0.0)
    hand.set_target(pin.SE3(np.eye(3), problem.target))
    task = ManipulabilityTask(HAND, model, mask="position")
    configuration = pink.Configuration(model, model.createData(), PANDA_READY.copy())
    theirs = []
    for _ in range(ticks):
        t0 = time.perf_counter()
        velocity = pink.solve_ik(configuration, [hand, task], dt, solver="daqp")
        configuration.integrate_inplace(velocity, dt)
        theirs.append(time.perf_counter() - t0)
    resolver = Resolver(problem, velocity_limits=model.velocityLimit, dt=dt)
    resolver.step()
    resolver.reset(PANDA_READY)
    ours = []
    for _ in range(ticks):
        t0 = time.perf_counter()
        tick = resolver.step()
        ours.append(time.perf_counter() - t0)
    spec = problem.objective.spec
    theirs_value = spec.numeric(problem, configuration.q, np.zeros((3, 1)))
    a, b = statistics.median(ours) * 1e6, statistics.median(theirs) * 1e6
    print(f"resolver tick on yoshikawa: {a:.1f} µs median (index {tick.value:.10f} after {ticks}); "
          f"pink ManipulabilityTask + FrameTask {b:.1f} µs (index {theirs_value:.10f}); "
          f"ratio {a / b:.2f}")  # fmt: skip


def optimisation_rows(seeds: int) -> None:
    for kind in ("yoshikawa", "minsingular", "invcondition", "asada"):
        problem = panda_problem().maximize(kind)
        t0 = time.perf_counter()
        best = optimize_configuration(problem, starts=300, seed=1000).value
        t_best = time.perf_counter() - t0
        hits, times = 0, []
        for seed in range(seeds):
            t0 = time.perf_counter()
            result = optimize_configuration(problem, seed=seed)
            times.append(time.perf_counter() - t0)
            hits += bool(result.success and result.value >= best * (1 - 1e-6))
        print(f"optimise {kind:12s}: best of 300 starts {best:.8g} ({t_best:.1f} s); default "
              f"starts reach it in {hits}/{seeds} seeds, median {statistics.median(times):.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=50_000)
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    robot = panda_problem().robot
    batch_rows(robot, args.n)
    batch_ellipsoid_rows(robot, args.n)
    ellipsoid_and_polytope_rows(robot)
    resolver_row()
    optimisation_rows(args.seeds)


if __name__ == "__main__":
    main()
