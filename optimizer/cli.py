"""The ``dynmanip`` command line: ``robots``, ``metrics``, ``optimize``, ``track``, ``sweep`` and
``reproduce``. Results go to standard output as JSON; errors to standard error.

Exit codes: 0 success, 1 a library error (bad input: the message says what to fix), 2 a usage
error, 3 an optimisation that found no feasible optimum (the JSON still says why)."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
from collections.abc import Sequence

import numpy as np

from .exceptions import DynmanipError

EXIT_ERROR, EXIT_USAGE, EXIT_NO_SOLUTION = 1, 2, 3


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.floating | np.integer):
        return x.item()
    return x


def _print(data) -> None:
    print(json.dumps(_jsonable(data), indent=2))


def _weighting(args):
    from .weighting import AccelerationBounds, TorqueBounds

    if args.weighting == "torque":
        return TorqueBounds(per_actuator=not args.unit_normalization)
    return AccelerationBounds(norm=args.norm)


def _load_robot(name: str):
    from problems import ROBOTS

    if name not in ROBOTS:
        raise DynmanipError(f"unknown robot {name!r}; ready robots: {', '.join(ROBOTS)}")
    return ROBOTS[name]()


def cmd_robots(args) -> int:
    from problems import ROBOTS

    names = [args.name] if args.name else list(ROBOTS)
    out = []
    for name in names:
        robot = _load_robot(name)
        out.append(
            {
                "name": name,
                "nq": robot.nq,
                "nv": robot.nv,
                "actuated": list(robot.actuated),
                "torque_limits": robot.torque_limits,
                "contacts": [c.frame for c in robot.contacts],
                "frames": robot.frames,
            }
        )
    _print(out)
    return 0


def cmd_metrics(args) -> int:
    from .ellipsoid import ellipsoid, minimum_torques, state
    from .polytope import acceleration_polytope
    from .weighting import AccelerationBounds, identity_weighting

    robot = _load_robot(args.robot)
    point = robot.point(args.point, args.axes)
    q = args.q if args.q is not None else robot.random_configuration(np.random.default_rng(0))
    s = state(robot, point, q, args.v)
    e = ellipsoid(s, _weighting(args))
    out = {
        "robot": args.robot,
        "q": s.q,
        "point": point.frame,
        "axes": point.axes,
        "weighting": args.weighting,
        "A": e.A,
        "center": e.center,
        "radii": e.radii,
        "axes_of_ellipsoid": e.axes,
        "volume": e.volume,
        "singular": e.singular,
    }
    if args.direction is not None:
        u = args.direction
        out["length"] = e.length(u)
        out["projection"] = e.projection(u)
        plain = minimum_torques(s, u, identity_weighting(robot))
        out["minimum_torques"] = {
            "tau": plain.torques,
            "norm": plain.norm,
            "qdd": plain.joint_accelerations,
        }
        try:
            out["minimum_torques"]["norm_Minv"] = minimum_torques(s, u, AccelerationBounds()).norm
        except DynmanipError:
            out["minimum_torques"]["norm_Minv"] = None
    if args.polytope and len(point.axes) in (2, 3):
        poly = acceleration_polytope(s.mapping.Jp.full(), robot.torque_limits, e.center)
        out["polytope"] = {
            "vertices": poly.vertices,
            "normals": poly.normals,
            "offsets": poly.offsets,
        }
    _print(out)
    return 0


def _problem(args):
    from problems.optimization import PROBLEMS

    from .problem import Problem

    if args.problem is None:  # built from flags
        if args.robot is None or args.point is None or args.direction is None:
            raise DynmanipError("give a problem file or name, or --robot, --point and --direction")
        robot = _load_robot(args.robot)
        problem = Problem(
            robot, robot.point(args.point, args.axes), _weighting(args), robot_name=args.robot
        )
        if args.q is not None:
            problem.start_from(args.q)
        problem.maximize_length(args.direction)
        if args.target is not None:
            problem.reach(args.target)
        return problem
    if args.problem in PROBLEMS:
        return PROBLEMS[args.problem]()
    return Problem.load(args.problem)


def _result_json(result) -> dict:
    return {
        "status": result.status,
        "message": result.message,
        "q": result.q,
        "value": result.value,
        "metrics": result.metrics,
        "iterations": result.iterations,
        "wall_time": result.wall_time,
        "starts": result.starts,
        "converged": result.converged,
        "constraint_violation": result.constraint_violation,
        "optima": [{"q": o.q, "value": o.value} for o in result.optima],
    }


def _plot_result(problem, q, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .ellipsoid import ellipsoid, state
    from .plotting import draw_direction, draw_ellipse, draw_robot

    # The drawing plane: the two translational task axes the first direction uses most.
    translational = [a for a in problem.point.axes if a in "xyz"] or ["x", "y"]
    if len(translational) > 2 and problem.objective.directions:
        u = dict(zip(problem.point.axes, problem.objective.directions[0], strict=True))
        translational = sorted(sorted(translational, key=lambda a: -abs(u[a]))[:2])
    axes = "".join(translational[:2])
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4.5))
    e = ellipsoid(state(problem.robot, problem.point, q), problem.weighting)
    rows = [problem.point.axes.index(a) for a in axes]
    draw_ellipse(left, e.project(rows), color="k")
    for u in problem.objective.directions:  # an arrow of length d (eq 33) along each direction
        draw_direction(left, e.center[rows], np.array(u)[rows], e.length(u), color="tab:blue")
    left.set_aspect("equal")
    left.set_title("ellipsoid (task-acceleration space)")
    marker = problem.point.frame if problem.point.frame != "com" else None
    draw_robot(right, problem.robot, q, axes=axes, marker=marker)
    right.set_title(f"optimal configuration ({axes} plane)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def cmd_optimize(args) -> int:
    from .solver import optimize_configuration

    problem = _problem(args)
    result = optimize_configuration(problem, starts=args.starts, seed=args.seed)
    _print(_result_json(result))
    if args.png and result.success:
        _plot_result(problem, result.q, args.png)
    return 0 if result.success else EXIT_NO_SOLUTION


def cmd_track(args) -> int:
    from .solver import track

    problem = _problem(args)
    start = np.asarray(args.start if args.start is not None else problem.target, dtype=float)
    end = np.asarray(args.end, dtype=float)
    if start.shape != end.shape:
        raise DynmanipError(f"--start and --end need the same size, got {start.size}, {end.size}")
    targets = np.linspace(start, end, args.steps)
    path = track(problem, targets, warm=not args.cold, starts=args.starts)
    _print([{"target": t, **_result_json(r)} for t, r in zip(targets, path, strict=True)])
    return 0 if all(r.success for r in path) else EXIT_NO_SOLUTION


def cmd_reproduce(args) -> int:
    import problems.paper as paper

    out = pathlib.Path(args.out)
    table3 = paper.table3()
    print("Table 3 (planar RRR, tip at (0.5, 1.5), direction 60°):")
    print(f"{'plot':8}{'d1':>8}{'d2':>8}{'|tau|':>8}{'|tau|_M^-1':>12}  qdd")
    for key in ("top", "bottom"):
        r = table3[key]
        qdd = ", ".join(f"{v:.3f}" for v in r["qdd"])
        print(f"{key:8}{r['d1']:8.4f}{r['d2']:8.4f}{r['tau']:8.4f}{r['tau_Minv']:12.4f}  ({qdd})")
    print("\nTables 1 and 2 (the six Fig-5 configurations chosen by dynmanip):")
    print(f"{'plot':>4}{'dir':>6}{'|tau|':>8}{'d1':>8}{'|tau|_M^-1':>12}{'d2':>8}")
    for r in paper.tables12():
        print(
            f"{r['plot']:4d}{r['direction_deg']:6.0f}{r['tau']:8.2f}{r['d1']:8.2f}"
            f"{r['tau_Minv']:12.2f}{r['d2']:8.2f}"
        )
    paths = paper.reproduce_figures(out)
    print("\nFigures: " + ", ".join(str(p) for p in paths))
    return 0


def cmd_sweep(args) -> int:
    from .sweep import SweepSpec, run_sweep

    spec = SweepSpec.load(args.spec)
    dataset = run_sweep(
        spec, args.out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet
    )
    summary = {
        "output": str(args.out),
        "points": int(np.prod(list(dataset.sizes.values()))),
        "variables": list(dataset.data_vars),
    }
    if args.png:
        from .sweep import plot_sweep

        plot_sweep(dataset, args.png)
        summary["png"] = str(args.png)
    _print(summary)
    return 0


def _weighting_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--weighting", choices=["torque", "acceleration"], default="torque")
    p.add_argument("--norm", type=float, default=1.0, help="c of Wq = M/c² (acceleration)")
    p.add_argument(
        "--unit-normalization",
        action="store_true",
        help="k = 1 torque normalisation of the older literature",
    )


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="dynmanip", description=__doc__.split("\n\n")[0])
    sub = top.add_subparsers(dest="command", required=True)

    p = sub.add_parser("robots", help="list the ready robots and their frames")
    p.add_argument("name", nargs="?", help="one robot only")
    p.set_defaults(run=cmd_robots)

    p = sub.add_parser("metrics", help="ellipsoid, metrics and polytope at one configuration")
    p.add_argument("--robot", required=True)
    p.add_argument("--point", required=True, help="a frame name or 'com'")
    p.add_argument("--axes", default="xyz", help="task coordinates, e.g. xy (default xyz)")
    p.add_argument("--q", type=float, nargs="+", help="configuration (default: a random one)")
    p.add_argument("--v", type=float, nargs="+", help="velocity (default zero)")
    p.add_argument("--direction", type=float, nargs="+", help="desired direction u")
    _weighting_flags(p)
    p.add_argument("--polytope", action="store_true", help="also the exact polytope")
    p.set_defaults(run=cmd_metrics)

    for name, helptext, run in (
        ("optimize", "optimise a configuration", cmd_optimize),
        ("track", "optimise along a line of task targets", cmd_track),
    ):
        p = sub.add_parser(name, help=helptext)
        p.add_argument(
            "problem",
            nargs="?",
            help="a problem file (.json/.toml) or a ready problem: example2_d1, example2_d2, "
            "panda, solo12; or build one with --robot, --point, --direction [--target]",
        )
        p.add_argument("--robot")
        p.add_argument("--point", help="a frame name or 'com'")
        p.add_argument("--axes", default="xyz", help="task coordinates (default xyz)")
        p.add_argument("--direction", type=float, nargs="+", help="maximise d along it")
        p.add_argument("--target", type=float, nargs="+", help="hold the point here")
        p.add_argument("--q", type=float, nargs="+", help="reference (first start)")
        _weighting_flags(p)
        p.add_argument("--starts", type=int, default=16)
        p.set_defaults(run=run)
        if name == "optimize":
            p.add_argument("--seed", type=int, default=0)
            p.add_argument("--png", help="write a picture of the optimum here")
        else:
            p.add_argument(
                "--start", type=float, nargs="+", help="first target (default the problem's)"
            )
            p.add_argument("--end", type=float, nargs="+", required=True, help="last target")
            p.add_argument("--steps", type=int, default=50)
            p.add_argument("--cold", action="store_true", help="no warm start")

    p = sub.add_parser("sweep", help="run a design-space sweep from a spec file")
    p.add_argument("spec", help="sweep spec (.toml or .json)")
    p.add_argument("--out", required=True, help="output .nc or .zarr (resumable)")
    p.add_argument("--scheduler", help="Dask scheduler address (default: local process pool)")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--png", help="summary plot")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_sweep)

    p = sub.add_parser("reproduce", help="the paper's Tables 1-3 as text and Figs 1-3, 5, 6")
    p.add_argument("--out", default="figures", help="folder for the PNG files")
    p.set_defaults(run=cmd_reproduce)
    return top


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except DynmanipError as error:
        print(f"dynmanip: error: {error}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
