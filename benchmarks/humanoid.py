"""Humanoid scale (issue 19): the table of its targets, each with a baseline from the same run.

Every row runs twice in child processes: on this tree ("today") and on the code before issue 19
("before": :data:`BASELINE`, checked out with ``git worktree`` beside this repository and run with
this install's compiled extension modules, whose C++ issue 19 did not change).

- Cold first call (an empty compile cache: build, compile, one start), Talos and Solo12.
- Warm: Talos 8 starts, Solo12 16 starts (time, optimum, starts converged); ``−log d`` with its
  gradient and the task Jacobian at the reference, compiled to C as the solvers run it and in the
  casadi VM, with its SX operations; a resolver tick on Talos following a moving CoM target
  (median, with the worst sole residual and joint-limit violation by numeric pinocchio).

    python benchmarks/humanoid.py [--skip-cold] [--baseline COMMIT]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import casadi as ca
import numpy as np

#: The code before issue 19's changes (its last commit before them).
BASELINE = "f37488f"
ROOT = pathlib.Path(__file__).resolve().parent.parent
#: Run in the baseline's children: drop this install's editable finder, so that ``optimizer``
#: and ``problems`` come from the baseline's tree on ``PYTHONPATH``.
SHIM = (
    "import sys\n"
    "sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f).lower()\n"
    "                    and 'editable' not in type(f).__module__.lower()]\n"
)


def _problem(name: str):
    from problems.optimization import solo12_problem, talos_problem

    return {"talos": talos_problem, "solo12": solo12_problem}[name]()


def _best_ms(call, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        call()
        times.append(time.perf_counter() - t)
    return 1e3 * min(times)


def cold(name: str) -> dict:
    """The first call's seconds (in this process, whose compile cache is empty)."""
    from optimizer import optimize_configuration

    problem = _problem(name)
    t = time.perf_counter()
    optimize_configuration(problem, starts=1)
    return {"seconds": time.perf_counter() - t}


def warm(name: str, starts: int) -> dict:
    """A warm multi-start: seconds, the optimum and how many starts converged."""
    from optimizer import optimize_configuration

    problem = _problem(name)
    optimize_configuration(problem, starts=2)  # compiles (cached on disk)
    t = time.perf_counter()
    result = optimize_configuration(problem, starts=starts, seed=1)
    seconds = time.perf_counter() - t
    return {"seconds": seconds, "d": result.value, "status": str(result.status),
            "converged": result.converged}  # fmt: skip


def evaluation(name: str) -> dict:
    """``−log d``, its gradient and the task Jacobian at the reference, compiled and in the VM.

    Compiled as the solvers run it (the same Function, cached on disk); the best of 3000 calls
    (300 in the VM), and its SX operations.
    """
    from optimizer.dynamics import metrics
    from optimizer.dynamics.mapping import torque_mapping
    from optimizer.dynamics.quantities import evaluate
    from optimizer.model.bridge import cache_root
    from optimizer.model.codegen import CompiledFunction

    problem = _problem(name)
    robot = problem.robot
    q = ca.SX.sym("q", robot.nq)
    x = evaluate(robot, problem.point, q, ca.DM.zeros(robot.nv))
    A = problem.weighting.manipulability_matrix(robot, x, torque_mapping(x), None)
    f = -metrics.log_length(A, ca.DM(problem.objective.directions[0]))
    task = ca.vertcat(x.position, ca.vec(x.Jc))
    F = ca.Function("evaluation", [q], [f, ca.gradient(f, q), ca.jacobian(task, q)])
    operations = F.n_instructions()
    inputs = F.mx_in()  # an MX wrapper: the baseline's CompiledFunction takes MX Functions only
    F = ca.Function("evaluation", inputs, F.call(inputs))
    compiled = CompiledFunction(F, cache_root() / robot.symbolic.key, "evaluation")
    q0 = problem.reference
    for out, expected in zip(compiled(q0), F(q0), strict=True):  # the same numbers
        assert np.allclose(out, np.asarray(expected), rtol=1e-12, atol=1e-12)
    return {"compiled_ms": _best_ms(lambda: compiled(q0), 3000),
            "vm_ms": _best_ms(lambda: F(q0), 300), "ops": operations}  # fmt: skip


def resolver(name: str, ticks: int = 300) -> dict:
    """Median tick (ms) following the CoM 5 cm along y over ``ticks``.

    With the worst sole residual (numeric pinocchio, every tick) and joint-limit violation.
    """
    from optimizer import Resolver
    from optimizer.optimize.checks.verification import residuals

    problem = _problem(name)
    resolver = Resolver(problem)
    start = np.asarray(problem.target, dtype=float)
    resolver.step(start)  # compiles (cached on disk)
    lower, upper = problem.lower, problem.upper
    times, reached = [], []
    for i in range(1, ticks + 1):
        target = start + np.array([0.0, 0.05 * i / ticks, 0.0])
        t = time.perf_counter()
        tick = resolver.step(target)
        times.append(time.perf_counter() - t)
        reached.append((tick.q, target))
    sole, limits, com = 0.0, 0.0, 0.0
    for q, target in reached:  # checked after the timed loop
        joints = q[7:]
        limits = max(limits, float(np.max(lower[7:] - joints)), float(np.max(joints - upper[7:])))
        found = residuals(problem, q, target)
        sole = max(sole, found.get("contacts", 0.0))
        com = max(com, found.get("position", 0.0))
    return {"tick_ms": 1e3 * statistics.median(times), "sole": sole, "limits": limits,
            "com": com}  # fmt: skip


ROWS = {"cold": cold, "warm": warm, "evaluation": evaluation, "resolver": resolver}


@contextlib.contextmanager
def baseline_tree(commit: str):
    """A worktree of ``commit`` with this install's compiled extension modules, and its shim."""
    import optimizer.dynamics._lp as lp
    import optimizer.model._bridge as bridge

    with tempfile.TemporaryDirectory() as scratch:
        tree = pathlib.Path(scratch) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(tree),
                        commit], check=True, capture_output=True)  # fmt: skip
        try:
            for module, folder in ((bridge, "model"), (lp, "dynamics")):
                found = pathlib.Path(module.__file__)
                (tree / "optimizer" / folder / found.name).write_bytes(found.read_bytes())
            (pathlib.Path(scratch) / "sitecustomize.py").write_text(SHIM)
            yield f"{scratch}{os.pathsep}{tree}"
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           check=False, capture_output=True)  # fmt: skip


def child(row: str, args: list[str], path: str | None, cache: str | None) -> dict:
    """One row in a child process: on the baseline's tree when ``path`` is given."""
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = path
    if cache is not None:
        env["DYNMANIP_CACHE_DIR"] = cache
    command = [sys.executable, __file__, "--row", row, *args]
    done = subprocess.run(
        command, env=env, capture_output=True, text=True, cwd=tempfile.gettempdir()
    )
    if done.returncode != 0:
        raise RuntimeError(f"{row} {args}: {done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def both(row: str, args: list[str], path: str, fresh_cache: bool = False) -> tuple[dict, dict]:
    """``row`` before (the baseline) and today, each in a child process."""
    out = []
    for where in (path, None):
        with tempfile.TemporaryDirectory() as scratch:
            out.append(child(row, args, where, scratch if fresh_cache else None))
    return out[0], out[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-cold", action="store_true")
    parser.add_argument("--baseline", default=BASELINE, help="the commit of the 'before' column")
    parser.add_argument("--row", nargs="+", help=argparse.SUPPRESS)  # a child's one row
    args = parser.parse_args()
    if args.row:
        name, *rest = args.row
        print(json.dumps(ROWS[name](*[int(a) if a.isdigit() else a for a in rest])))
        return
    with baseline_tree(args.baseline) as path:
        def report(label, before, today, key, unit, fmt=".2f"):
            ratio = before[key] / today[key]
            print(f"{label}: {today[key]:{fmt}} {unit} (before: {before[key]:{fmt}} {unit}, "
                  f"{ratio:.1f}x)", flush=True)  # fmt: skip

        if not args.skip_cold:
            for name in ("talos", "solo12"):
                before, today = both("cold", [name], path, fresh_cache=True)
                report(f"{name} cold first call", before, today, "seconds", "s", ".1f")
        for name, starts in (("talos", 8), ("solo12", 16)):
            before, today = both("warm", [name, str(starts)], path)
            report(f"{name} {starts} starts", before, today, "seconds", "s")
            for label, r in (("before", before), ("today", today)):
                print(f"    {label}: d {r['d']:.4f} ({r['status']}, {r['converged']} of {starts} "
                      "converged)")  # fmt: skip
            before, today = both("evaluation", [name], path)
            report(f"{name} objective + gradient + task Jacobian, compiled", before, today,
                   "compiled_ms", "ms", ".3f")  # fmt: skip
            report(f"{name}   the same in the casadi VM", before, today, "vm_ms", "ms", ".3f")
            print(f"    SX operations: {before['ops']} before, {today['ops']} today")
        before, today = both("resolver", ["talos"], path)
        report("talos resolver tick (median, moving CoM target)", before, today, "tick_ms", "ms",
               ".3f")  # fmt: skip
        for label, r in (("before", before), ("today", today)):
            print(f"    {label}: worst sole residual {r['sole']:.1e} m, CoM off target "
                  f"{r['com']:.1e} m, "
                  f"worst joint-limit violation {r['limits']:.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
