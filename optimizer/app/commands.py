"""The ``dynmanip`` commands.

Each takes the parsed arguments, builds library objects through the document schema, runs, and
prints strict JSON (no NaN or Infinity tokens) to standard output. Bad input raises
:class:`~optimizer.exceptions.DynmanipError`; :mod:`optimizer.app.cli` turns it into a one-line
message and an exit code.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np

from ..exceptions import DynmanipError
from ..progress import report
from ..viz.pictures import plot_result
from .exits import EXIT_NO_SOLUTION
from .flags import problem_from_flags, robot_from_flags, weighting_from_flags

PICTURES = (".png", ".svg", ".pdf")


def _print(data) -> None:
    from ..io.plain import plain

    print(json.dumps(plain(data), indent=2, allow_nan=False))


def _output_path(path: str | None, flag: str, suffixes: tuple[str, ...]) -> pathlib.Path | None:
    """Check an output path before any work: a known suffix, an existing folder."""
    if path is None:
        return None
    out = pathlib.Path(path)
    if out.suffix.lower() not in suffixes:
        raise DynmanipError(f"{flag}: give a file ending in {' or '.join(suffixes)}, got {path!r}")
    if not out.parent.is_dir():
        raise DynmanipError(f"{flag}: the folder {str(out.parent)!r} does not exist")
    if out.is_dir():
        raise DynmanipError(f"{flag}: {path!r} is a folder; give a file name")
    return out


def cmd_robots(args) -> int:
    """Ready robots (and with ``--all`` every example-robot-data robot).

    Their joints, frames, torque limits, and whether those limits are usable (else the error saying
    what to give).
    """
    from problems import ROBOTS

    from .robots import describe, find_robot, robot_names

    names = [args.name] if args.name is not None else robot_names(args.all)
    out = []
    for i, name in enumerate(names):
        report("load", f"robot {i + 1} of {len(names)}: {name}", i + 1, len(names))
        entry = {"name": name, "source": "ready" if name in ROBOTS else "example-robot-data"}
        try:
            robot = find_robot(name, "robots NAME")
        except DynmanipError as error:
            if args.name is not None:
                raise
            out.append({**entry, "usable_limits": False, "error": str(error)})
            continue
        out.append({**entry, "usable_limits": True, **describe(name, robot)})
    _print(out)
    return 0


def cmd_schema(args) -> int:
    """``dynmanip schema``: the JSON schema of problem documents."""
    from ..io.schema import json_schema

    _print(json_schema(args.name))
    return 0


def cmd_metrics(args) -> int:
    """``dynmanip metrics``: the report at one configuration.

    The ellipsoid, d, s, the volume and the minimum torques.
    """
    from ..dynamics.report import metrics_report
    from ..optimize.problem import Problem

    png = _output_path(args.png, "--png", PICTURES)
    robot, _ = robot_from_flags(args)
    point = robot.point(args.point, "xyz" if args.axes is None else args.axes)
    q = args.q if args.q is not None else robot.random_configuration(np.random.default_rng(0))
    problem = Problem(robot, point, weighting_from_flags(args))
    if args.direction is not None:
        problem = problem.maximize_length(args.direction)
    if png is not None:
        _plot_plane(problem)
    report = metrics_report(
        robot, point, q, args.v, weighting_from_flags(args), args.direction, args.polytope
    )
    axes = report.pop("axes")
    out = {
        "robot": args.robot or robot.name,
        "point": point.frame,
        "axes": point.axes,
        "weighting": args.weighting or "torque",
        **report,
        "axes_of_ellipsoid": axes,
    }
    _print(out)
    if png is not None:
        try:
            plot_result(problem, robot.check_configuration(q, None)[0], png, "configuration")
        except OSError as error:
            raise DynmanipError(f"--png: cannot write {str(png)!r}: {error.strerror}") from None
    return 0


def _plot_plane(problem) -> str:
    """The plane ``--png`` draws in, or an error before any solving."""
    translational = [a for a in problem.point.axes if a in "xyz"]
    if len(translational) < 2:
        raise DynmanipError(
            "--png: the picture needs a point with two translational task axes (e.g. --axes xy)"
        )
    return "".join(translational)


def cmd_optimize(args) -> int:
    """``dynmanip optimize``: the multi-start's result, independently checked."""
    from ..optimize.drivers.multistart import optimize_configuration

    png = _output_path(args.png, "--png", PICTURES)
    problem = problem_from_flags(args)
    if png is not None:
        _plot_plane(problem)
    result = optimize_configuration(problem, starts=args.starts, seed=args.seed, screen=args.screen)
    _print(result.to_dict())
    if png is not None and result.success:
        try:
            plot_result(problem, result.q, png)
        except OSError as error:
            raise DynmanipError(f"--png: cannot write {str(png)!r}: {error.strerror}") from None
    return 0 if result.success else EXIT_NO_SOLUTION


def cmd_track(args) -> int:
    """``dynmanip track``: one result per target along a path."""
    from ..optimize.drivers.tracking import track
    from ..validate import MAX_TRACK_STEPS, integer

    problem = problem_from_flags(args)
    if problem.target is None:
        raise DynmanipError(
            "track: the problem holds no position: give --target (or a file with one)"
        )
    steps = integer(args.steps, "--steps", low=2, high=MAX_TRACK_STEPS)
    start = np.asarray(args.start if args.start is not None else problem.target, dtype=float)
    end = np.asarray(args.end, dtype=float)
    if start.shape != end.shape or end.shape != problem.target.shape:
        raise DynmanipError(
            f"--start and --end: give {problem.target.size} values each (axes "
            f"{''.join(problem.target_axes)}), got {start.size} and {end.size}"
        )
    targets = np.linspace(start, end, steps)
    path = track(problem, targets, warm=not args.cold, starts=args.starts, metrics=True)
    _print([{"target": t, **r.to_dict()} for t, r in zip(targets, path, strict=True)])
    return 0 if all(r.success for r in path) else EXIT_NO_SOLUTION


def _cell(c: dict, digits: int) -> str:
    """``name paper | dynmanip | Δ`` of a report cell; ``(!)`` where the paper contradicts it."""
    from problems.report import NAMES

    flag = " (!)" if c["contradiction"] else ""
    return (
        f"{NAMES.get(c['column'], c['column'])} {c['paper']:.2f} | {c['dynmanip']:.{digits}f} | "
        f"{c['difference']:+.{digits}f}{flag}"
    )


def cmd_reproduce(args) -> int:
    """Tables 1–3 as paper | dynmanip | Δ, the figures, and the report (``report.json``/``.md``)."""
    import problems.paper as paper
    from problems.report import NAMES, cells, worst, write

    out = pathlib.Path(args.out)
    if out.exists() and not out.is_dir():
        raise DynmanipError(f"--out: {args.out!r} is a file; give a folder for the figures")
    rows = cells()
    print("Table 3 (planar RRR, tip at (0.5, 1.5), direction 60°): paper | dynmanip | Δ")
    for row in ("top", "bottom"):
        line = [c for c in rows if c["table"] == "3" and c["row"] == row]
        print(f"{row:8}" + "  ".join(_cell(c, 4) for c in line))
    print("\nTables 1 and 2 (configurations recovered from the tables): paper | dynmanip | Δ")
    for label in dict.fromkeys(c["row"] for c in rows if c["table"] in "12"):
        line = [c for c in rows if c["row"] == label]
        print(f"{label:16}" + "  ".join(_cell(c, 3) for c in line))
    w = worst(rows)
    print(f"\n(!) the paper contradicts its own equations there (see report.md). Worst other "
          f"cell: Table {w['table']}, {w['row']}, {NAMES.get(w['column'], w['column'])} "
          f"{w['relative']:+.1%}")  # fmt: skip
    try:
        paths = write(out) + paper.reproduce_figures(out, args.format)
    except OSError as error:
        raise DynmanipError(f"--out: cannot write into {args.out!r}: {error.strerror}") from None
    print("\nWritten: " + ", ".join(str(p) for p in paths))
    return 0


def cmd_design(args) -> int:
    """``dynmanip design SPEC``: the design that maximises d over its tasks, verified."""
    from problems import load_robot

    from ..design.document import read_design
    from ..design.optimize import optimize_design
    from ..validate import MAX_DESIGN_STARTS, integer

    png = _output_path(args.png, "--png", PICTURES)
    spec = read_design(args.spec, load_robot)
    starts = spec.starts
    if args.starts is not None:
        starts = integer(args.starts, "--starts", low=1, high=MAX_DESIGN_STARTS)
    if png is not None and len(spec.design.names) < 2:  # before the solve, not after it
        raise DynmanipError(
            f"--png: the picture draws d over two parameters and {args.spec!r} has "
            f"{len(spec.design.names)} ({', '.join(spec.design.names)}); drop --png or add a "
            "parameter"
        )
    result = optimize_design(spec.design, spec.tasks, spec.objective, starts, spec.seed)
    out = result.to_dict()
    if png is not None and result.success:
        from ..viz.design_picture import plot_design

        report("picture", f"drawing {result.objective} d over the two most sensitive parameters")
        plot_design(spec.design, spec.tasks, result, png)
        out["png"] = str(png)
    _print(out)
    return 0 if result.success else EXIT_NO_SOLUTION


def cmd_sweep(args) -> int:
    """``dynmanip sweep``: run (or resume) a sweep spec and write its dataset."""
    from ..sweep.run import SweepSpec, plotted, run_sweep
    from ..validate import integer

    png = _output_path(args.png, "--png", PICTURES)
    out = _output_path(args.out, "--out", (".nc", ".zarr"))
    workers = None if args.workers is None else integer(args.workers, "--workers", low=1, high=256)
    spec = SweepSpec.load(args.spec, allow=args.allow_module or ())
    if args.var is not None and args.var not in plotted(spec):  # before any point runs
        raise DynmanipError(f"--var: give one of {plotted(spec)}, got {args.var!r}")
    if args.var is not None and png is None:
        raise DynmanipError("--var: it names the variable --png draws; give --png too")
    dataset = run_sweep(
        spec, out, scheduler=args.scheduler, workers=workers, progress=not args.quiet
    )
    summary = {
        "output": str(out),
        "points": int(dataset["error"].size),
        "failed": int((dataset["error"] != "").sum()),
        "variables": [v for v in dataset.data_vars if v != "error"],
    }
    if png is not None:
        from ..sweep.run import plot_sweep

        plot_sweep(dataset, png, args.var)
        summary["png"] = str(png)
    _print(summary)
    if summary["points"] and summary["failed"] == summary["points"]:
        raise DynmanipError(
            f"sweep: every one of the {summary['points']} points failed (their messages are in "
            f"the output's error variable, e.g. {str(dataset['error'].values.ravel()[0])!r})"
        )
    return 0
