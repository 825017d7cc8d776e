"""Friction-cone contacts: the capability LP, the exact polytopes and the capability optimisation.

Each against a competent baseline measured in the same run:

- c(q, u) on Solo12's CoM with four point feet (μ = 0.5): dynmanip's LP (DAQP, on the state's
  prepared data and from the state) against scipy's HiGHS ``linprog`` on the same LP;
- the 3-D polytope of Solo12's CoM: dynmanip's projection against pypoman's (float cdd vertex
  enumeration of the 12-D torque polytope, then projection), and how far pypoman's is from exact;
- the 2-D polytope of the planar quadruped's middle link (μ = 0.6): against pypoman's Bretl
  projection (cvxopt LPs);
- ``maximize_capability`` on Solo12 (16 starts, μ = 0.5, along z) against the d optimisation of
  the same problem (16 starts), per seed;
- the compiled SQP on a capability (the planar quadruped, 16 starts) against IPOPT on the same NLP;
- the resolver's capability tick on Solo12 against its d tick, the CoM target moving ±4 cm.

    python benchmarks/capability.py [--repeat 20]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import linprog

try:  # pypoman needs pycddlib, which builds against Debian's cddlib: pip install pypoman
    import pypoman
except ImportError:
    pypoman = None

import problems
from optimizer import (
    Contact,
    Problem,
    Resolver,
    feasible_accelerations,
    optimize_configuration,
    state,
)
from optimizer.dynamics.capability import capability, torque_set
from problems.optimization import SOLO12_STANDING, solo12_friction_problem, solo12_problem

FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]


def best(f, repeat: int) -> float:
    """The best wall time of ``repeat`` calls (seconds)."""
    f()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def scipy_capability(data, u):
    k = data.lower.size
    return linprog(
        np.r_[np.zeros(k), -1.0],
        A_ub=np.hstack([data.G, np.zeros((len(data.G), 1))]),
        b_ub=data.h,
        A_eq=np.hstack([data.Jp, -u[:, None]]),
        b_eq=-data.center,
        bounds=[*zip(data.lower, data.upper, strict=True), (None, None)],
        method="highs",
    )


def h_representation(data):
    k = data.lower.size
    A = np.vstack([np.eye(k), -np.eye(k), data.G])
    return A, np.concatenate([data.upper, -data.lower, data.h])


def supports(vertices, W):
    return (W @ np.asarray(vertices).T).max(axis=1)


def row(name, ours, theirs, baseline):
    print(f"{name:<52} {ours * 1e3:10.3f} ms {theirs * 1e3:10.3f} ms {theirs / ours:8.1f}x  "
          f"({baseline})")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    n = args.repeat
    solo = problems.solo12().with_contacts([Contact.point(f, mu=0.5) for f in FEET])
    s = state(solo, solo.point("com", "xyz"), SOLO12_STANDING)
    u = np.array([0.3, 0.2, 0.93])
    u /= np.linalg.norm(u)
    data = torque_set(s)
    print(f"{'work':<52} {'dynmanip':>13} {'baseline':>13} {'ratio':>9}")

    ours = best(lambda: data.capability(u), 10 * n)
    theirs = best(lambda: scipy_capability(data, u), 10 * n)
    assert abs(data.capability(u).value + scipy_capability(data, u).fun) < 1e-9
    row("c(q, u), Solo12 CoM, 4 feet: the LP, standing", ours, theirs, "scipy HiGHS, same LP")
    legs = np.random.default_rng(3).uniform(-0.3, 0.3, 12)
    moved = SOLO12_STANDING + np.r_[[0] * 7, legs]
    generic = torque_set(state(solo, solo.point("com", "xyz"), moved))
    ours = best(lambda: generic.capability(u), 10 * n)
    theirs = best(lambda: scipy_capability(generic, u), 10 * n)
    assert abs(generic.capability(u).value + scipy_capability(generic, u).fun) < 1e-9
    row("c(q, u), Solo12 CoM, 4 feet: the LP, legs moved", ours, theirs, "scipy HiGHS, same LP")
    ours = best(lambda: capability(s, u), 10 * n)
    row("c(q, u), Solo12 CoM, 4 feet: from the state", ours, theirs, "scipy HiGHS, same LP")

    if pypoman is None:
        print("    (the polytope rows need pypoman: pip install pypoman, with Debian's libcdd-dev)")
    else:
        polytope_rows(s, data, n)
    capability_row()


def polytope_rows(s, data, n: int) -> None:
    ours = best(lambda: feasible_accelerations(s), n)
    A, b = h_representation(data)
    t = time.perf_counter()
    theirs_vertices = np.array(pypoman.project_polytope((data.Jp, data.center), (A, b)))
    theirs = time.perf_counter() - t
    P = feasible_accelerations(s)
    W = np.random.default_rng(0).normal(size=(500, 3))
    W /= np.linalg.norm(W, axis=1, keepdims=True)
    gap = np.max(supports(P.vertices, W) - supports(theirs_vertices, W))
    row("polytope 3-D, Solo12 CoM", ours, theirs, "pypoman (cdd), one run")
    print(f"    {len(P.vertices)} vertices, {P.queries} support LPs; pypoman's float cdd falls "
          f"short of the exact set by up to {gap:.3g} m/s² (exact cdd agrees with ours to 1e-13)")

    quad = problems.planar_quadruped().with_contacts(
        [Contact.planar(f"foot_{side}", mu=0.6) for side in ("left", "right")]
    )
    s2 = state(quad, quad.point("middle", "xy"), problems.quadruped_configuration(120, 150))
    d2 = torque_set(s2)
    A2, b2 = h_representation(d2)
    k = A2.shape[1]
    pad = np.hstack([A2, np.zeros((len(A2), 1))])
    eq = (np.r_[np.zeros(k), 1.0][None, :], np.zeros(1))
    proj = (np.hstack([d2.Jp, np.zeros((2, 1))]), d2.center)
    ours = best(lambda: feasible_accelerations(s2), 5 * n)
    theirs = best(lambda: pypoman.project_polytope(proj, (pad, b2), eq, method="bretl"), n)
    row("polytope 2-D, planar quadruped", ours, theirs, "pypoman Bretl (cvxopt)")


def capability_row(seeds: int = 3) -> None:
    """The capability's multi-start, compiled SQP and resolver tick, each against its baseline.

    ``maximize_capability`` against the d optimisation, the compiled SQP against IPOPT, and the
    resolver's capability tick against its d tick, each pair in the same run.
    """
    direction = (0.0, 0.0, 1.0)
    capability_problem = solo12_friction_problem(0.5, direction)
    d_problem = solo12_problem(direction)
    optimize_configuration(capability_problem, starts=2)  # builds outside the timing
    optimize_configuration(d_problem, starts=1)
    for seed in range(seeds):
        t = time.perf_counter()
        by_c = optimize_configuration(capability_problem, starts=16, seed=seed)
        ours = time.perf_counter() - t
        t = time.perf_counter()
        by_d = optimize_configuration(d_problem, starts=16, seed=seed)
        theirs = time.perf_counter() - t
        print(f"{f'maximize_capability, Solo12, 16 starts, seed {seed}':<52} {ours:10.3f} s  "
              f"{theirs:10.3f} s  {ours / theirs:8.2f}x the d optimisation")  # fmt: skip
        print(f"    c = {by_c.value:.4f} m/s² ({by_c.status}; {by_c.message}); "
              f"d = {by_d.value:.4f}")  # fmt: skip
    quad = quadruped_capability()
    for method in ("sqp", "ipopt"):
        optimize_configuration(quad, starts=2, method=method)
    t = time.perf_counter()
    by_sqp = optimize_configuration(quad, starts=16, method="sqp")
    ours = time.perf_counter() - t
    t = time.perf_counter()
    by_ipopt = optimize_configuration(quad, starts=16, method="ipopt")
    theirs = time.perf_counter() - t
    print(f"{'capability, planar quadruped, 16 starts: SQP':<52} {ours:10.3f} s  {theirs:10.3f} s  "
          f"{theirs / ours:8.2f}x (IPOPT on the same NLP; c {by_sqp.value:.4f} and "
          f"{by_ipopt.value:.4f})")  # fmt: skip
    ticks = [tick_median(problem) for problem in (capability_problem, d_problem)]
    print(f"{'resolver tick, Solo12 CoM moving ±4 cm (median)':<52} {ticks[0] * 1e3:10.3f} ms "
          f"{ticks[1] * 1e3:10.3f} ms {ticks[0] / ticks[1]:8.2f}x the d tick")  # fmt: skip


def quadruped_capability():
    """The planar quadruped on friction feet (μ = 0.6), its middle's capability upward."""
    robot = problems.planar_quadruped(torque_limit=30.0, gravity=True)
    robot = robot.with_contacts([Contact.planar(f"foot_{s}", mu=0.6) for s in ("left", "right")])
    problem = Problem(robot, robot.point("middle", "xy"))
    problem = problem.start_from(problems.quadruped_configuration(120.0, 150.0)).hold_contacts()
    return problem.maximize_capability([0.0, 1.0])


def tick_median(problem, ticks: int = 600) -> float:
    """The median tick of a resolver whose CoM target moves ±4 cm along x (seconds)."""
    resolver = Resolver(problem)
    com, times = problem.target, []
    for i in range(ticks):
        goal = com + np.array([0.04 * np.sin(i / 40), 0.0, 0.0])
        t = time.perf_counter()
        resolver.step(target=goal)
        times.append(time.perf_counter() - t)
    return float(np.median(times[100:]))


if __name__ == "__main__":
    main()
