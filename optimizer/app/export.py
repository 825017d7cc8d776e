"""``dynmanip export resolver``: the resolver of a problem as a CMake project for a controller."""

from __future__ import annotations

import sys

from ..exceptions import DynmanipError
from .flags import problem_from_flags

__all__ = ["cmd_export"]


def cmd_export(args) -> int:
    """Write the resolver of the problem the flags give to ``--out``; say how to build it.

    Args:
        args: the parsed command line.

    Returns:
        The exit code (0).

    Raises:
        DynmanipError: a problem the resolver does not take, or bad options.
    """
    from ..realtime import Resolver, export

    problem = problem_from_flags(args)
    if (args.velocity_limits is None) != (args.dt is None):
        raise DynmanipError("--velocity-limits and --dt: give both (or neither)")
    resolver = Resolver(problem, velocity_limits=args.velocity_limits, dt=args.dt,
                        trust_region=args.trust_region)  # fmt: skip
    out = export(resolver, args.out)
    print(out)
    print(f"build: cmake -S {out} -B {out}/build && cmake --build {out}/build; "
          f"run: {out}/build/dm_example", file=sys.stderr)  # fmt: skip
    return 0
