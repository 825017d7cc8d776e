"""The resolver exported for a controller: a self-contained CMake project of its C program.

:func:`export` writes the C the Python :class:`~optimizer.realtime.Resolver` runs (the generated
tick, the hand-written step, the arena), the problem's header (the robot, its joints, the limits
the tick enforces, the defaults), casadi's DAQP (headers and its archive, its allocator renamed
to the arena's), a C++ wrapper, a 1 kHz example, the C tests, and a ``CMakeLists.txt`` building
a static and a shared library and a CMake package ``dynmanip_<name>``.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import re
import shutil
import subprocess

import casadi as ca
import numpy as np

from ..exceptions import BridgeError, ProblemError
from ..progress import report
from .library import FLAGS, hand_written
from .program import SOURCES, c_array, daqp_archive
from .resolver import Resolver

__all__ = ["export"]

#: The files of the export beyond the generated ones and the hand-written tick.
EXTRAS = ("dm_resolver.hpp", "example.cpp", "test_resolver.c", "count_alloc.c", "replay.c")


def _name(robot_name: str) -> str:
    """A C and CMake identifier from the robot's name."""
    name = re.sub(r"[^0-9A-Za-z_]", "_", robot_name).strip("_").lower() or "robot"
    return name if not name[0].isdigit() else f"r_{name}"


def _string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _problem_header(resolver: Resolver, name: str) -> str:
    """``dm_problem.h``: the robot, the joints in order, the limits and the problem's defaults."""
    p = resolver.problem
    model = p.robot.model
    joints = [model.names[i] for i in range(1, model.njoints)]
    lower = np.where(np.isfinite(p.lower), p.lower, -np.inf)
    upper = np.where(np.isfinite(p.upper), p.upper, np.inf)
    lines = [
        "/* The exported problem: written by `dynmanip export resolver`, do not edit. */",
        "#ifndef DM_PROBLEM_H", "#define DM_PROBLEM_H", '#include "dm_resolver.h"',
        f"#define DM_ROBOT {_string(p.robot.name)}",
        f"#define DM_PACKAGE {_string('dynmanip_' + name)}",
        f"#define DM_POINT {_string(str(p.point.frame))}",
        f"#define DM_OBJECTIVE {_string(p.objective.kind)}",
        f"#define DM_STRUCTURE_KEY {_string(structure_digest(p))}",
        f"#define DM_N_JOINTS {len(joints)}",
        f"#define DM_DT {resolver.dt if resolver.dt is not None else 0.0!r}",
        "static const char *const DM_JOINT_NAMES[DM_LEN(DM_N_JOINTS)] = {"
        + ", ".join(_string(j) for j in joints) + "};",
    ]  # fmt: skip
    text = "\n".join(lines) + "\n"
    text += "/* The limits the tick enforces (nq; +-INFINITY where none), its step bound (nv). */\n"
    text += c_array("DM_Q_LOWER", lower) + c_array("DM_Q_UPPER", upper)
    text += c_array("DM_STEP_BOUND", resolver.step_bound)
    text += "/* The problem's defaults: where a resolver starts, toward what, along what. */\n"
    text += c_array("DM_Q_REFERENCE", p.reference)
    text += c_array("DM_TARGET", resolver.parameters.target)
    text += c_array("DM_DIRECTION", resolver.parameters.direction)
    text += (
        "/* A resolver at the problem's reference configuration, toward its target. */\n"
        "static inline int dm_resolver_init(dm_resolver *r) {\n"
        "  return dm_resolver_start(r, sizeof(dm_resolver), DM_Q_REFERENCE, DM_TARGET,\n"
        "                           DM_DIRECTION, DM_STEP_BOUND);\n}\n#endif\n"
    )
    return text


def structure_digest(problem) -> str:
    """A short hash of ``problem``'s structure key (the same for every problem it compiles for).

    Args:
        problem: the problem.

    Returns:
        24 hexadecimal digits.
    """
    return hashlib.sha256(repr(problem.structure_key()).encode()).hexdigest()[:24]


def _cmake(name: str, level: str) -> str:
    template = (SOURCES / "CMakeLists.txt.in").read_text()
    return template.replace("@NAME@", name).replace("@LEVEL@", level).replace(
        "@FLAGS@", " ".join(FLAGS)
    )


def export(resolver: Resolver, directory) -> pathlib.Path:
    """Write ``resolver``'s C program as a CMake project in ``directory``.

    The project builds ``dynmanip_<name>`` (static and shared), its CMake package, the example
    ``dm_example`` (a 1 kHz loop) and the C tests; its ``dm_resolver_step`` gives the
    configurations the Python ``resolver`` gives, bit for bit.

    Args:
        resolver: the resolver (its problem and options: velocity limits, dt, trust region).
        directory: the folder to write (created; files of the same names are replaced).

    Returns:
        The folder.

    Raises:
        ProblemError: an objective whose tick needs Python (the capability: its own variables
            start by an LP in Python), or a directory that is not a folder's path.
    """
    if not isinstance(resolver, Resolver):
        raise ProblemError(f"resolver: give a Resolver, got {type(resolver).__name__}")
    p, built = resolver.problem, resolver.program
    if (built.n_w and not built.has_start) or (built.n_screened and not built.has_value):
        raise ProblemError(
            f"export: the {p.objective.kind!r} objective's tick starts its own variables by an "
            "LP solved in Python (and certifies its value by it), so it cannot run without "
            "Python; export a resolver of any other kind (length, projection, volume, "
            "yoshikawa, minsingular, invcondition, asada) and score its ticks by capability()"
        )
    if not isinstance(directory, str | os.PathLike) or not str(directory):
        raise ProblemError(f"directory: give a folder's path, got {directory!r}")
    out = pathlib.Path(directory)
    if out.exists() and not out.is_dir():
        raise ProblemError(f"directory: {str(out)!r} is a file; give a folder (new or existing)")
    name = _name(p.robot.name)
    report("export", f"writing the resolver of {p.robot.name} ({p.objective.kind} at "
           f"{p.point.frame}) to {out}")  # fmt: skip
    (out / "include" / "daqp").mkdir(parents=True, exist_ok=True)
    (out / "lib").mkdir(exist_ok=True)
    files = {**built.files, **hand_written(), "dm_problem.h": _problem_header(resolver, name),
             "CMakeLists.txt": _cmake(name, built.level)}  # fmt: skip
    files.update({extra: (SOURCES / extra).read_text() for extra in EXTRAS})
    files["README.md"] = (SOURCES / "README.md.in").read_text().replace("@NAME@", name)
    for file, text in files.items():
        (out / file).write_text(text)
    home = pathlib.Path(ca.__file__).parent
    for header in (home / "include" / "daqp").glob("*.h"):
        shutil.copyfile(header, out / "include" / "daqp" / header.name)
    licence = home / "include" / "licenses" / "daqp-external"
    if licence.is_dir():
        shutil.copytree(licence, out / "include" / "daqp" / "licence", dirs_exist_ok=True)
    objects = out / "lib" / "daqp"
    objects.mkdir(exist_ok=True)
    archive = daqp_archive(objects / "libdm_daqp.a")
    ar = shutil.which("ar")
    if ar is None:
        raise BridgeError("export: the resolver's C needs ar (binutils, installed with gcc)")
    done = subprocess.run([ar, "x", archive.name], cwd=objects, capture_output=True, text=True)
    archive.unlink()
    (objects / "codegen.c.o").unlink(missing_ok=True)  # DAQP's own code generator: not linked
    if done.returncode != 0:
        raise BridgeError(f"export: extracting DAQP's objects failed: {done.stderr[-1000:]}")
    return out
