"""The ``dynmanip`` command line.

``robots``, ``metrics``, ``optimize``, ``track``, ``view``, ``sweep``, ``design``, ``reproduce``,
``schema`` and ``serve``. Results go to standard output as JSON; errors to standard error.

Exit codes: 0 success, 1 a library error (bad input: the message says what to fix), 2 a usage
error, 3 an optimisation that found no feasible optimum (the JSON still says why), 4 an internal
error (a bug), 130 interrupted. Output is strict JSON: no NaN or Infinity tokens.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
from collections.abc import Sequence

from ..exceptions import DynmanipError
from ..progress import catching_interrupts, reporting
from .exits import EXIT_ERROR, EXIT_INTERNAL, EXIT_NO_SOLUTION, EXIT_USAGE

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_NO_SOLUTION", "EXIT_USAGE", "main", "parser"]


def _finite_float(text: str) -> float:
    """Argparse type: a finite number (``nan``, ``inf`` are usage errors)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _weighting_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--weighting", choices=["torque", "acceleration"], help="default torque")
    p.add_argument("--norm", type=_finite_float, help="c of Wq = M/c² (acceleration; default 1)")
    p.add_argument(
        "--unit-normalization",
        action="store_true",
        help="k = 1 torque normalisation of the older literature",
    )


def _robot_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", help="a ready or example-robot-data robot")
    p.add_argument("--urdf", help="a URDF file instead of --robot (meshes are not loaded)")
    p.add_argument("--mjcf", help="a MuJoCo MJCF file instead of --robot (no file references)")
    p.add_argument("--floating", action="store_true", help="on a free-flyer root joint")
    p.add_argument(
        "--contact",
        action="append",
        metavar="FRAME:AXES[:mu=M,...]",
        help="a held contact, repeatable; friction keys mu, fmin, edges, normal=x/y/z, sole=lx/ly",
    )
    p.add_argument(
        "--mu",
        type=_finite_float,
        help="friction coefficient of every contact (the robot's own, or --contact's without one)",
    )
    p.add_argument(
        "--sole",
        type=_finite_float,
        nargs=2,
        metavar=("LX", "LY"),
        help="with --mu: the size (m) of the soles of surface contacts (e.g. Talos' feet)",
    )
    p.add_argument(
        "--lock",
        action="append",
        metavar="JOINT",
        help="lock a joint at its neutral position (a shell pattern, e.g. 'LFinger*'); repeatable",
    )
    _numbers(p, "--torque-limits", "torque limits, one per actuated joint or one for all")


def _numbers(p: argparse.ArgumentParser, flag: str, helptext: str, **kw) -> None:
    p.add_argument(flag, type=_finite_float, nargs="+", help=helptext, **kw)


def parser() -> argparse.ArgumentParser:
    """The argument parser of every ``dynmanip`` command."""
    top = argparse.ArgumentParser(prog="dynmanip", description=__doc__.split("\n\n")[0])
    sub = top.add_subparsers(dest="command", required=True)

    p = sub.add_parser("robots", help="list the ready robots and their frames")
    p.add_argument("name", nargs="?", help="one robot only (ready or example-robot-data)")
    p.add_argument("--all", action="store_true", help="every example-robot-data robot too")
    p.set_defaults(run="commands:cmd_robots")

    p = sub.add_parser("schema", help="print the JSON Schema of problem, sweep or design files")
    p.add_argument("name", choices=["problem", "sweep", "design"])
    p.set_defaults(run="commands:cmd_schema")

    p = sub.add_parser("metrics", help="ellipsoid, metrics and polytope at one configuration")
    _robot_flags(p)
    p.add_argument("--point", required=True, help="a frame name or 'com'")
    p.add_argument("--axes", help="task coordinates, e.g. xy (default xyz)")
    _numbers(p, "--q", "configuration (default: a random one)")
    _numbers(p, "--v", "velocity (default zero)")
    _numbers(p, "--direction", "desired direction u")
    _weighting_flags(p)
    p.add_argument("--polytope", action="store_true", help="also the exact polytope")
    p.add_argument("--png", help="also draw the acceleration, velocity and force ellipses and "
                   "polytopes in the plane of two task axes (.png, .svg or .pdf)")  # fmt: skip
    p.set_defaults(run="commands:cmd_metrics")

    for name, helptext, run in (
        ("optimize", "optimise a configuration", "commands:cmd_optimize"),
        ("track", "optimise along a line of task targets", "commands:cmd_track"),
        ("view", "a 3-D view in the browser of a problem, a result or a path", "view:cmd_view"),
    ):
        p = sub.add_parser(name, help=helptext)
        _problem_flags(p)
        p.set_defaults(run=run)
        if name == "view":
            p.add_argument("--result", help="JSON printed by dynmanip optimize or track")
            p.add_argument("--host", default="127.0.0.1", help="loopback only (default 127.0.0.1)")
            p.add_argument("--port", type=int, default=8080, help="default 8080")
            p.add_argument("--png", help="write the picture here instead (.png/.svg/.pdf)")
            continue
        default = 32 if name == "optimize" else 16  # as optimize_configuration() and track()
        p.add_argument(
            "--starts", type=int, default=default, help=f"1 to 1000 (default {default})"
        )
        if name == "optimize":
            p.add_argument("--seed", type=int, default=0)
            p.add_argument(
                "--screen",
                type=int,
                default=4,
                help="samples screened per start, 1 to 64 (default 4; 1: raw random starts)",
            )
            p.add_argument("--png", help="write a picture of the optimum here (.png/.svg/.pdf)")
            p.add_argument(
                "--objective",
                help="with --robot: the objective kind, e.g. length (d, the default), projection "
                "or capability (under friction cones); `dynmanip schema problem` lists them",
            )
        else:
            _numbers(p, "--start", "first target (default the problem's)")
            _numbers(p, "--end", "last target", required=True)
            p.add_argument("--steps", type=int, default=50, help="2 to 10000 (default 50)")
            p.add_argument("--cold", action="store_true", help="no warm start")

    p = sub.add_parser("export", help="the resolver as C for a controller (a CMake project)")
    p.add_argument("what", choices=["resolver"], help="what to export: resolver")
    _problem_flags(p)
    p.add_argument("--objective", help="with --robot: the objective kind (default length)")
    p.add_argument("--out", required=True, help="the folder to write")
    _numbers(p, "--velocity-limits", "nv limits on the tangent velocity (with --dt)")
    p.add_argument("--dt", type=float, help="the control period (s)")
    p.add_argument("--trust-region", type=float, default=0.2,
                   help="the largest step of a tick in any coordinate (default 0.2)")  # fmt: skip
    p.set_defaults(run="export:cmd_export")

    p = sub.add_parser("sweep", help="run a design-space sweep from a spec file")
    p.add_argument("spec", help="sweep spec (.toml or .json)")
    p.add_argument("--out", required=True, help="output .nc or .zarr (resumable)")
    p.add_argument("--scheduler", help="Dask scheduler address, tcp://host:port (default: a pool)")
    p.add_argument("--workers", type=int, default=None, help="pool processes (default: cores)")
    p.add_argument(
        "--allow-module",
        action="append",
        metavar="MODULE",
        help="also allow factories from this module (besides problems); repeatable",
    )
    p.add_argument("--png", help="a plot of one variable over the parameters (.png/.svg/.pdf)")
    p.add_argument("--var", help="the variable --png draws (default the first output)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run="commands:cmd_sweep")

    p = sub.add_parser("design", help="optimise link lengths, masses, gears over tasks")
    p.add_argument("spec", help="design document (.toml or .json; dynmanip schema design)")
    p.add_argument("--starts", type=int, help="joint solves, 1 to 64 (default the document's)")
    p.add_argument("--png", help="d over the two most sensitive parameters (.png/.svg/.pdf)")
    p.set_defaults(run="commands:cmd_design")

    p = sub.add_parser("serve", help="the HTTP/WebSocket service (FastAPI on uvicorn)")
    p.add_argument("--host", default="127.0.0.1", help="default loopback only")
    p.add_argument("--port", type=int, default=8750)
    p.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--token-file", help="a file holding the bearer token clients must send")
    p.add_argument(
        "--log-level",
        choices=["critical", "error", "warning", "info", "debug"],
        default="info",
        help="uvicorn's log level (default info)",
    )
    p.add_argument(
        "--access-log",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="one line per request on standard error, in uvicorn's format (default on)",
    )
    p.set_defaults(run="serve:cmd_serve")

    p = sub.add_parser("reproduce", help="the paper's Tables 1-3 as text and Figs 1-3, 5, 6")
    p.add_argument("--out", default="figures", help="folder for the figures")
    p.add_argument("--format", choices=["png", "svg"], default="png", help="png (200 dpi) or svg")
    p.set_defaults(run="commands:cmd_reproduce")
    for name, command in sub.choices.items():
        if name not in ("schema", "serve", "sweep"):
            command.add_argument(
                "--quiet", action="store_true", help="no progress on standard error"
            )
    return top


def _problem_flags(p: argparse.ArgumentParser) -> None:
    """The problem argument and the flags that build or vary one (optimize, track, view, export)."""
    p.add_argument(
        "problem",
        nargs="?",
        help="a problem file (.json/.toml) or a ready problem: example2_d1, example2_d2, "
        "panda, solo12, talos; or build one with --robot, --point, --direction [--target]",
    )
    _robot_flags(p)
    p.add_argument("--point", help="a frame name or 'com'")
    p.add_argument("--axes", help="task coordinates (default xyz)")
    _numbers(p, "--direction", "maximise d along it")
    _numbers(p, "--target", "hold the point here")
    _numbers(p, "--q", "reference (first start)")
    _weighting_flags(p)


def _command(name: str):
    """The command function ``"module:function"`` names, imported only when it runs.

    ``dynmanip --help`` and argument errors so never import the library.
    """
    module, _, function = name.partition(":")
    return getattr(importlib.import_module(f".{module}", __package__), function)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``dynmanip`` with ``argv`` (default the process's) and return its exit code.

    0 done, 1 failed, 2 bad input, 130 interrupted.
    """
    args = parser().parse_args(argv)
    try:
        run = _command(args.run)
        with catching_interrupts():
            if getattr(args, "quiet", True):
                return run(args)
            from .feedback import Feedback

            with reporting(Feedback()):
                return run(args)
    except DynmanipError as error:
        print(f"dynmanip: error: {error}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("dynmanip: interrupted", file=sys.stderr)
        return 130
    except Exception as error:  # a bug: say so in one line, never a traceback
        print(
            f"dynmanip: internal error (a bug, please report it): {type(error).__name__}: {error}",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
