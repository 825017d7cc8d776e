"""Design by gradient (issue 20) against sweeps, in the same run.

Each row runs in child processes (a fresh interpreter; the on-disk caches warm):

- RRR: ``optimize_design`` on the ready RRR design (lengths ±50 %, total 3, Example II at three
  targets) against the 15 × 15 grid sweep of two lengths (the third set by the total) on a fork
  pool of 2 workers, each design's tasks solved from the nearest solved design and 4 draws
  (:func:`optimizer.sweep.design.design_sweep`); the ratio of wall times, and whether the design
  is at least the grid's best. Also the sweep as one would write it without design parameters:
  each grid design rebuilt by its factory and each task solved by ``optimize_configuration``
  (timed on a few designs with an empty compile cache, as every design of a sweep is new, then
  scaled to the grid on 2 workers);
- Panda: ``optimize_design`` on the ready Panda design (arm lengths and four gears ±20 %,
  product ≤ 1, four hand targets) against a random sweep of the 6 parameters on 2 workers given
  the same wall time;
- the NLPs' sizes and build times.

    python benchmarks/design.py [--row rrr|rrr-sweep|rrr-rebuilt|panda|panda-random]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

GRID = 15


def _rrr_points():
    grid = np.linspace(0.5, 1.5, GRID)
    return np.array([(a, b, 3 - a - b) for a in grid for b in grid if 0.5 <= 3 - a - b <= 1.5])


def row_rrr() -> dict:
    from optimizer.design import optimize_design
    from problems.design import rrr_design

    t0 = time.perf_counter()
    design, tasks = rrr_design()
    result = optimize_design(design, tasks)
    return {"seconds": time.perf_counter() - t0, "value": result.value, "p": result.p.tolist(),
            "status": str(result.status), "nlp": result.nlp}  # fmt: skip


def row_rrr_sweep() -> dict:
    from optimizer.sweep.design import design_sweep
    from problems.design import rrr_design

    t0 = time.perf_counter()
    design, tasks = rrr_design()
    sweep = design_sweep(design, tasks, _rrr_points(), workers=2)
    p, value = sweep.best()
    return {"seconds": time.perf_counter() - t0, "value": value, "p": p.tolist(),
            "points": len(sweep.points), "solved": int(sweep.solved.sum())}  # fmt: skip


def row_rrr_rebuilt(count: int = 4) -> dict:
    """The sweep without design parameters: rebuild, then optimize_configuration per task."""
    from optimizer import Problem, optimize_configuration
    from problems.design import RRR_TARGETS
    from problems.paper import EXAMPLE2_DIRECTION
    from problems.robots import planar_rrr

    points = _rrr_points()
    chosen = points[np.linspace(0, len(points) - 1, count).astype(int)]
    t0 = time.perf_counter()
    for p in chosen:
        robot = planar_rrr(tuple(p))
        base = Problem(robot, robot.point("tip", "xy")).maximize_length(EXAMPLE2_DIRECTION)
        for target in RRR_TARGETS:
            optimize_configuration(base.reach(target), starts=4, metrics=False)
    per_point = (time.perf_counter() - t0) / count
    return {"seconds_per_point": per_point, "points": len(points),
            "estimate_2_workers": per_point * len(points) / 2}  # fmt: skip


def row_panda() -> dict:
    from optimizer.design import optimize_design
    from problems.design import panda_design

    t0 = time.perf_counter()
    design, tasks = panda_design()
    result = optimize_design(design, tasks)
    return {"seconds": time.perf_counter() - t0, "value": result.value, "p": result.p.tolist(),
            "status": str(result.status), "nlp": result.nlp,
            "nominal": result.nominal_value}  # fmt: skip


_STATE: dict = {}


def _random_worker(seed: int) -> tuple[float, list, int]:
    from optimizer.design.grid import evaluate_points
    from optimizer.design.optimize import objective_of

    design, compiled, deadline = _STATE["design"], _STATE["compiled"], _STATE["deadline"]
    rng = np.random.default_rng(seed)
    best, best_p, count = -np.inf, None, 0
    while time.perf_counter() < deadline:
        p = rng.uniform(design.lower, design.upper)
        named = dict(zip(design.names, p, strict=True))
        if any(b.value(named) > b.bound for b in design.budgets):
            continue
        values = evaluate_points(compiled, p[None, :], starts=4, seed=seed + count)[0]
        count += 1
        if np.isfinite(values).all() and objective_of(values, "worst") > best:
            best, best_p = objective_of(values, "worst"), p.tolist()
    return best, best_p, count


def row_panda_random(seconds: float) -> dict:
    from optimizer.design.solvers import compiled_design
    from problems.design import panda_design

    t0 = time.perf_counter()
    design, tasks = panda_design()
    compiled = compiled_design(design, tasks, "worst")  # its build counts in the budget
    _STATE.update(design=design, compiled=compiled, deadline=t0 + seconds)
    with multiprocessing.get_context("fork").Pool(2) as pool:
        found = pool.map(_random_worker, [11, 12])
    best = max(found, key=lambda f: f[0])
    return {"seconds": time.perf_counter() - t0, "value": best[0], "p": best[1],
            "designs": sum(f[2] for f in found)}  # fmt: skip


def _child(row: str, *extra: str, cache: str | None = None) -> dict:
    env = dict(os.environ, **({"DYNMANIP_CACHE_DIR": cache} if cache else {}))
    out = subprocess.run([sys.executable, "-X", "faulthandler", __file__, "--row", row, *extra],
                         capture_output=True, text=True, env=env)  # fmt: skip
    if out.returncode != 0:
        lines = [line for line in out.stderr.splitlines() if "WARNING" not in line]
        sys.exit(f"row {row} failed ({out.returncode}); its output:\n{out.stdout[-2000:]}\n"
                 + "\n".join(lines[-40:]))  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--row", choices=["rrr", "rrr-sweep", "rrr-rebuilt", "panda",
                                          "panda-random"])  # fmt: skip
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3, help="RRR runs of each side")
    args = parser.parse_args()
    rows = {"rrr": row_rrr, "rrr-sweep": row_rrr_sweep, "rrr-rebuilt": row_rrr_rebuilt,
            "panda": row_panda}  # fmt: skip
    if args.row == "panda-random":
        print(json.dumps(row_panda_random(args.seconds)))
        return
    if args.row:
        print(json.dumps(rows[args.row]()))
        return
    _child("rrr"), _child("panda")  # warm the on-disk caches
    designs, sweeps = [], []
    for _ in range(args.repeat):  # alternated, so both see the same load
        designs.append(_child("rrr"))
        sweeps.append(_child("rrr-sweep"))
    design = sorted(designs, key=lambda r: r["seconds"])[len(designs) // 2]
    sweep = sorted(sweeps, key=lambda r: r["seconds"])[len(sweeps) // 2]
    ratios = sorted(s["seconds"] / d["seconds"] for d, s in zip(designs, sweeps, strict=True))
    with tempfile.TemporaryDirectory() as cache:  # every design is new to a sweep
        rebuilt = _child("rrr-rebuilt", cache=cache)
    design_times = ", ".join(f"{d['seconds']:.2f}" for d in designs)
    sweep_times = ", ".join(f"{s['seconds']:.2f}" for s in sweeps)
    print(f"RRR, 3 lengths (total 3), Example II at 3 targets: optimize_design "
          f"{design['seconds']:.2f} s (median of {args.repeat}; "
          f"{design_times}), worst d {design['value']:.6g} at "
          f"{np.round(design['p'], 4).tolist()} ({design['status']})")  # fmt: skip
    print(f"  15 x 15 sweep ({sweep['points']} designs in the bounds, {sweep['solved']} solved), "
          f"pool of 2: {sweep['seconds']:.2f} s (median; "
          f"{sweep_times}), best {sweep['value']:.6g} at "
          f"{np.round(sweep['p'], 4).tolist()}: ratio {ratios[len(ratios) // 2]:.1f}x (pairs "
          f"{ratios[0]:.1f}-{ratios[-1]:.1f}x); design >= grid best: "
          f"{design['value'] >= sweep['value'] - 1e-9}")  # fmt: skip
    print(f"  rebuilt robots + optimize_configuration: {rebuilt['seconds_per_point']:.2f} s a "
          f"design, so about {rebuilt['estimate_2_workers']:.0f} s for the grid on 2 workers "
          f"(ratio about {rebuilt['estimate_2_workers'] / design['seconds']:.0f}x)")  # fmt: skip
    panda = _child("panda")
    random = _child("panda-random", "--seconds", f"{panda['seconds']:.3f}")
    print(f"Panda, 2 lengths + 4 gears (product <= 1), 4 targets: optimize_design "
          f"{panda['seconds']:.2f} s, worst d {panda['value']:.6g} (nominal {panda['nominal']:.6g},"
          f" {panda['status']})")  # fmt: skip
    print(f"  random sweep, same wall time on 2 workers: {random['designs']} designs, best "
          f"{random['value']:.6g}; design better: {panda['value'] > random['value']}")
    for name, row in (("RRR", design), ("Panda", panda)):
        n = row["nlp"]
        print(f"NLP {name}: {n['variables']} variables, {n['constraints']} constraints "
              f"({n['equalities']} equalities), {n['operations']} operations, built in "
              f"{n['build_time']:.2f} s, exact Hessian: {n['exact_hessian']}")  # fmt: skip


if __name__ == "__main__":
    main()
