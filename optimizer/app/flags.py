"""Robots and problems from the command line's flags, through the document schema.

``--robot NAME`` / ``--urdf FILE`` / ``--mjcf FILE`` with ``--floating``, ``--torque-limits``,
``--contact`` and ``--lock`` give a robot; with ``--point``, ``--axes``, ``--direction``,
``--target``, ``--q`` and the weighting flags, a problem. A problem file or a ready problem's name
may be varied by ``--direction``, ``--target`` and ``--q``. Messages name the flag to change.
"""

from __future__ import annotations

import re

from ..exceptions import DynmanipError
from ..objectives import objective_kind, objective_names

__all__ = ["problem_from_flags", "robot_from_flags", "weighting_from_flags"]


def _weighting_document(args) -> dict:
    """The ``weighting`` table of a problem document, from the weighting flags."""
    kind = args.weighting or "torque"
    if kind == "torque":
        if args.norm is not None:
            raise DynmanipError("--norm applies to --weighting acceleration only")
        return {"type": "torque_bounds", "per_actuator": not args.unit_normalization}
    if args.unit_normalization:
        raise DynmanipError("--unit-normalization applies to --weighting torque only")
    return {"type": "acceleration_bounds", "norm": 1.0 if args.norm is None else args.norm}


def weighting_from_flags(args):
    """The weighting of ``--weighting``, ``--norm`` and ``--unit-normalization``."""
    from ..dynamics.weighting import weighting_of
    from ..io.parsing import parse
    from ..io.schema import AccelerationBoundsDoc, TorqueBoundsDoc

    doc = _weighting_document(args)
    model = TorqueBoundsDoc if doc["type"] == "torque_bounds" else AccelerationBoundsDoc
    return weighting_of(parse(model, doc, "weighting flags"))


#: The robot document's fields as the command line names them.
_FIELD_FLAGS = {
    "torque_limits": "--torque-limits",
    "contacts": "--contact",
    "floating": "--floating",
    "lock": "--lock",
    "name": "--robot",
    "urdf": "--urdf",
    "mjcf": "--mjcf",
}
#: Advice worded for a document, and for the command line.
_ADVICE = {
    "give torque_limits=": "give --torque-limits",
    "lock = [...] in a robot document": "--lock JOINT, a shell pattern such as 'LFinger*'",
    "give the sole's size (lx, ly) in m, e.g. (0.2, 0.1)": "give --sole LX LY (m), e.g. --sole 0.2 "
    "0.1, or sole=lx/ly in --contact",
}


def _in_flags(error: DynmanipError) -> DynmanipError:
    """``error`` worded for the command line: the flags that set the robot, not its fields."""
    message = str(error)
    field = re.match(r"(?:invalid robot flags: )?(\w+)((?:\[\d+\]|\.\w+)*):", message)
    if field and field.group(1) in _FIELD_FLAGS:
        message = _FIELD_FLAGS[field.group(1)] + field.group(2) + message[field.end(0) - 1 :]
    for document, flags in _ADVICE.items():
        message = message.replace(document, flags)
    return type(error)(message)


def robot_from_flags(args):
    """The robot of ``--robot NAME`` or ``--urdf PATH``, and its document entry.

    Either takes ``--floating``, ``--torque-limits``, ``--contact FRAME:AXES`` and ``--lock JOINT``;
    a message names the flag to change, not the document's field.
    """
    sources = [f for f in ("robot", "urdf", "mjcf") if getattr(args, f) is not None]
    if len(sources) != 1:
        raise DynmanipError("--robot, --urdf and --mjcf: give one of them")
    try:
        return _robot(args)
    except DynmanipError as error:
        raise _in_flags(error) from None


def _robot(args):
    from problems import load_robot

    from ..io.documents import read_text
    from ..io.parsing import parse
    from ..io.schema import RobotDoc
    from ..validate import MAX_URDF_BYTES
    from .robots import find_robot

    mu, sole = getattr(args, "mu", None), getattr(args, "sole", None)
    if sole is not None and mu is None:
        raise DynmanipError(
            "--sole: the sole's size applies to friction contacts only; give --mu too (or drop "
            "--sole)"
        )
    if args.robot is not None and not (
        args.floating or args.contact or args.lock or args.torque_limits or mu is not None
    ):  # a robot by its name alone
        return find_robot(args.robot, "--robot"), args.robot
    contacts = [contact_of(spec) for spec in args.contact or []]
    if mu is not None:
        if not contacts and args.robot is not None:  # the named robot's own contacts
            own = find_robot(args.robot, "--robot").contacts
            contacts = [{"frame": c.frame, "axes": list(c.axes)} for c in own]
        if not contacts:
            raise DynmanipError("--mu: the robot has no contacts; give them with --contact")
        for contact in contacts:
            contact.setdefault("mu", mu)
            if _surface(contact["axes"]) and sole is not None:
                contact.setdefault("sole", sole)
        if sole is not None and not any(_surface(c["axes"]) for c in contacts):
            raise DynmanipError(
                "--sole: no contact holds all six axes (a sole is a surface contact, FRAME:"
                "xyzrxryrz with --contact); drop --sole for point contacts"
            )
    entry: dict = {"floating": args.floating, "contacts": contacts, "lock": args.lock or []}
    if args.torque_limits:
        entry["torque_limits"] = args.torque_limits
    if args.urdf is not None:
        entry["urdf"] = read_text(args.urdf, "--urdf", MAX_URDF_BYTES)
    elif args.mjcf is not None:
        entry["mjcf"] = read_text(args.mjcf, "--mjcf", MAX_URDF_BYTES)
    else:
        entry["name"] = args.robot
    doc = parse(RobotDoc, entry, "robot flags")
    return load_robot(doc), doc


def _surface(axes) -> bool:
    """Whether a contact's axes (``"xyzrxryrz"`` or a list) hold all six."""
    names = re.findall(r"r?[xyz]", axes) if isinstance(axes, str) else list(axes)
    return len(set(names)) == 6


def contact_of(spec: str) -> dict:
    """A ``--contact`` value as a document entry.

    ``FRAME[:AXES[:KEY=VALUE,...]]``: the friction keys are ``mu``, ``fmin``, ``edges``,
    ``normal`` (``x/y/z``) and ``sole`` (``lx/ly``), e.g. ``FL_FOOT:xyz:mu=0.6,fmin=1``.
    """
    frame, _, rest = spec.partition(":")
    axes, _, friction = rest.partition(":")
    entry: dict = {"frame": frame, "axes": axes or "xyz"}
    for item in filter(None, friction.split(",")):
        key, eq, value = item.partition("=")
        if not eq or key not in ("mu", "fmin", "edges", "normal", "sole"):
            raise DynmanipError(
                f"--contact: {item!r} is not KEY=VALUE with KEY one of mu, fmin, edges, normal, "
                "sole (e.g. FL_FOOT:xyz:mu=0.6,fmin=1)"
            )
        try:
            numbers = [float(x) for x in value.split("/")]
        except ValueError:
            raise DynmanipError(f"--contact: {key}={value!r} is not a number") from None
        entry[key] = numbers if key in ("normal", "sole") else numbers[0]
        if key == "edges":
            entry[key] = int(numbers[0]) if numbers[0].is_integer() else numbers[0]
    return entry


_FLAGS = ("robot", "urdf", "mjcf", "point", "axes", "direction", "target", "q", "weighting", "norm")


def problem_from_flags(args, direction_required: bool = True):
    """The problem a command works on.

    A file, a ready problem's name, or one built from flags (without ``--direction`` for an
    ``--objective`` that takes none, or when not required: no arrow to draw).
    """
    from problems import load_robot
    from problems.optimization import PROBLEMS

    from ..optimize.problem import Problem

    if args.problem is None:  # built from flags, through the same schema as problem files
        name = getattr(args, "objective", None)
        undirected = name in objective_names() and objective_kind(name).directions == "none"
        if (
            (args.robot is None and args.urdf is None and args.mjcf is None)
            or args.point is None
            or (args.direction is None and direction_required and not undirected)
        ):
            raise DynmanipError(
                "give a problem file or name, or --robot (or --urdf, --mjcf), --point and "
                "--direction"
            )
        robot, entry = robot_from_flags(args)
        document: dict = {
            "robot": entry if isinstance(entry, str) else entry.model_dump(exclude_none=True),
            "point": {"frame": args.point, "axes": "xyz" if args.axes is None else args.axes},
            "weighting": _weighting_document(args),
            "objective": (
                {"type": name or "volume"}
                if args.direction is None
                else {"type": name or "length", "directions": [args.direction]}
            ),
        }
        if args.q is not None:
            document["reference"] = args.q
        if args.target is not None:
            document["position"] = {"target": args.target}
        return Problem.from_dict(document, lambda _: robot)
    given = [f for f in _FLAGS if f not in _VARIED and getattr(args, f) is not None] + [
        flag
        for flag, on in (
            ("unit-normalization", args.unit_normalization),
            ("floating", args.floating),
            ("contact", args.contact),
            ("torque-limits", args.torque_limits),
            ("lock", args.lock),
            ("mu", getattr(args, "mu", None) is not None),
            ("sole", getattr(args, "sole", None) is not None),
            ("objective", getattr(args, "objective", None) is not None),
        )
        if on
    ]
    if given:
        raise DynmanipError(
            f"--{given[0]}: a problem's robot, point and weighting are its own; with "
            f"{args.problem!r} give only --direction, --target or --q (or drop PROBLEM and build "
            "one with --robot, --point and --direction)"
        )
    if args.problem in PROBLEMS:
        problem = PROBLEMS[args.problem]()
    else:
        problem = Problem.load(args.problem, load_robot)
    return _varied(problem, args)


#: Flags that vary a given problem: its direction, its target, its reference.
_VARIED = ("direction", "target", "q")


def _varied(problem, args):
    """``problem`` with ``--direction``, ``--target`` and ``--q`` in place of its own."""
    kind = problem.objective.spec
    if args.direction is not None:
        if kind.directions == "none" or len(problem.objective.directions) != 1:
            raise DynmanipError(
                f"--direction: the problem's {kind.name} objective "
                + ("takes no direction" if kind.directions == "none" else "has several directions")
            )
        problem = problem.maximize(kind.name, args.direction)
    if args.target is not None:
        problem = problem.reach(args.target)
    if args.q is not None:
        problem = problem.start_from(args.q)
    return problem
