"""The resolver's C program: the generated functions of a problem and the hand-written tick.

One program runs every tick, from Python and from a controller: the CasADi-generated
``dm_tick`` (the SQP step, the corrections, the integration on the configuration manifold),
``dm_clip`` (the clip onto the limits), ``dm_bfgs`` (the damped BFGS update, its positive
definiteness checked) and, for an objective with variables of its own, ``dm_start`` and
``dm_value`` (the spectral indices' start and value at a configuration), driven by the
hand-written ``dm_resolver.c`` (the halvings, the retry after a failed QP, the trust region of
relaxed ticks) against the sizes and constants of ``dm_config.h``. The generated code keeps no
memory between calls (:func:`per_call_memory`) and DAQP's allocations come from the resolver's
own arena (``dm_arena.c``).
"""

from __future__ import annotations

import pathlib
import re
import shutil
import subprocess
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..exceptions import BridgeError
from ..model.codegen import densified, optimisation_level, tolerate_failures
from ..model.joints import joint_layouts
from ..optimize.problem import Problem
from ..optimize.solvers.cache import compiled_problem
from ..optimize.solvers.nlp import ConfigurationNLP
from ..optimize.solvers.qps import PENALTY, tolerated_qps
from ..optimize.solvers.sqp import bfgs_function, initial_curvature, tangent_bounds, tick_function
from ..validate import MAX_MAGNITUDE, UNIT_TOLERANCE

__all__ = ["HALVINGS", "HELD", "MIN_SCALE", "Program", "daqp_archive", "program"]

#: Held contacts stay within this at every tick (m, rad); a step that would leave them is halved,
#: at most HALVINGS times (0.2 → 2e-4 rad), before the tick holds still.
HELD = 1e-8
HALVINGS = 10
#: The smallest trust region of relaxed ticks toward one target, as a fraction of the step bound.
MIN_SCALE = 1e-6
#: The hand-written C: the tick, the arena, the API, the C++ wrapper, the example and the tests.
SOURCES = pathlib.Path(__file__).parent / "c"
#: The statuses of ``dm_resolver_step`` (``enum dm_status`` in ``dm_resolver.h``) as Tick.status.
STATUS = {0: "sqp", 1: "relaxed", 2: "failed"}


@dataclass(frozen=True)
class Program:
    """The C of one problem structure's tick: file names to text, and what the build needs.

    Attributes:
        files: ``dm_generated.c`` and ``dm_config.h``; the hand-written files are in
            :data:`SOURCES`.
        level: the compiler's optimisation flag (the same for the library and an export: the
            results are bit-identical).
        n_w: the objective's own variables.
        n_screened: the numbers the objective is certified by at the tick's ``q``.
        has_start: the objective's own variables start in C (``dm_start``); else from a start
            function the caller gives (the capability's LP, from Python).
        has_value: the value at the tick's ``q`` is computed in C (``dm_value``, the spectral
            indices); else from what the tick minimised, or by the caller (the capability).
    """

    files: dict[str, str]
    level: str
    n_w: int
    n_screened: int
    has_start: bool
    has_value: bool


def clip_function(nlp: ConfigurationNLP) -> ca.Function:
    """``(q, q⁺, δ, Δ) ↦ (q⁺', δ')``: the tick's step clipped onto its bounds at ``q``.

    The QP meets its bounds to its tolerance (~1e-12); limits are limits: where the step's
    tangent part ``δ`` leaves :func:`~optimizer.optimize.solvers.sqp.tangent_bounds` at ``q``,
    ``q⁺`` moves by the difference (on the manifold) and ``δ`` is the clipped step.
    """
    robot = nlp.problem.robot
    nq, nv = robot.nq, robot.nv
    q, q_next = ca.MX.sym("q", nq), ca.MX.sym("q_next", nq)
    delta, bound = ca.MX.sym("delta", nv), ca.MX.sym("bound", nv)
    lb, ub = tangent_bounds(nlp.limits, q, bound)
    clipped = ca.fmin(ca.fmax(delta, lb), ub)
    changed = ca.sum1(ca.if_else(clipped != delta, 1, 0))
    at, by = ca.MX.sym("q", nq), ca.MX.sym("difference", nv)
    keep = ca.Function("dm_clip_keep", [at, by], [at])
    move = ca.Function("dm_clip_move", [at, by], [robot.symbolic.integrate(at, by)])
    moved = ca.Function.conditional("dm_clip_if_changed", [keep], move)  # integrated only then
    return ca.Function(
        "dm_clip",
        [q, q_next, delta, bound],
        [moved(ca.if_else(changed > 0, 1, 0), q_next, clipped - delta), clipped],
        ["q", "q_next", "delta", "bound"],
        ["q_clipped", "delta_clipped"],
    )


def start_function(nlp: ConfigurationNLP) -> ca.Function | None:
    """``q ↦ w``: the objective's own variables a tick starts from, as the numeric start gives.

    The kind's :meth:`~optimizer.objectives.base.ObjectiveKind.start_graph` on its screened
    expressions at ``q``, zeros where those are not finite, within the variables' bounds; ``None``
    for a kind without variables or without a start on CasADi types (the capability's LP).
    """
    sym = nlp.symbols
    if not nlp.n_w or sym["screened"] is None:
        return None
    q = ca.MX.sym("q", nlp.problem.robot.nq)
    at = ca.Function("dm_screened", [sym["q_ref"], sym["x"]], [sym["screened"]])
    screened = ca.SX.sym("screened", sym["screened"].shape[0])
    graph = nlp.kind.start_graph(nlp.problem, screened)
    if graph is None:
        return None
    finite = ca.logic_and(1, ca.sum1(ca.if_else(ca.fabs(screened) < 1e300, 0, 1)) == 0)
    w = ca.if_else(finite, graph, ca.DM.zeros(nlp.n_w))
    lower, upper = np.maximum(nlp.w_lower, -1e300), np.minimum(nlp.w_upper, 1e300)
    w = ca.fmin(ca.fmax(w, ca.DM(lower)), ca.DM(upper))
    start = ca.Function("dm_start_of_screened", [screened], [w])
    return ca.Function("dm_start", [q], [start(at(q, ca.DM.zeros(nlp.nv)))], ["q"], ["w"])


def value_function(nlp: ConfigurationNLP) -> ca.Function | None:
    """``screened ↦ value``: the objective's value at the tick's ``q`` from its screened numbers.

    The kind's :meth:`~optimizer.objectives.base.ObjectiveKind.value_graph`; ``None`` for a kind
    without screened numbers or certified by numbers only (the capability's LP).
    """
    if nlp.symbols["screened"] is None:
        return None
    screened = ca.SX.sym("screened", nlp.symbols["screened"].shape[0])
    graph = nlp.kind.value_graph(nlp.problem, screened)
    if graph is None:
        return None
    return ca.Function("dm_value", [screened], [graph], ["screened"], ["value"])


def per_call_memory(code: str) -> str:
    """``code`` (CasADi's C) with every QP solver's memory on the caller's stack.

    CasADi's generated solvers keep their data in static arrays handed out by a checkout
    counter: state shared by every caller in the process. Their data is rebuilt at every call,
    so each call gets its own on the stack instead, and the static arrays and counters go.

    Raises:
        BridgeError: where the generated code is not of the expected form.
    """
    pattern = r"struct casadi_daqp_data\* d=&(casadi_f\d+)_mem\[mem\];"
    solvers = sorted(set(re.findall(pattern, code)))
    for name in solvers:
        code = code.replace(
            f"struct casadi_daqp_data* d=&{name}_mem[mem];",
            "struct casadi_daqp_data d_call;\n  struct casadi_daqp_data* d=&d_call;\n  (void) mem;",
        )
        code, count = re.subn(rf"^static [^\n]*\b{name}_(mem_counter|unused_stack_counter|"
                              rf"unused_stack|mem|ref_counter)\b[^\n]*;\n", "", code,
                              flags=re.M)  # fmt: skip
        if count != 5:
            raise BridgeError(f"generated C: {name}'s static memory is not of the expected form")
        for part, body in (("alloc_mem", "return 0;"), ("init_mem", "(void) mem;\n  return 0;"),
                           ("free_mem", "(void) mem;"), ("checkout", "return 0;"),
                           ("release", "(void) mem;"), ("incref", ""), ("decref", "")):  # fmt: skip
            code, count = re.subn(rf"^((?:int|void) {name}_{part}\((?:void|int mem)\) \{{\n)"
                                  rf".*?^\}}\n", lambda m, b=body: f"{m.group(1)}  {b}\n}}\n",
                                  code, flags=re.M | re.S)  # fmt: skip
            if count != 1:
                raise BridgeError(f"generated C: no {name}_{part} to make per call")
    return code


def _qp_sizes(code: str) -> list[tuple[int, int]]:
    """``(variables, linear rows)`` of every QP in the generated ``code`` (from its comments)."""
    found = re.findall(r"/\* \w+:\(h\[(\d+)x\d+[^\]]*\],g\[\d+\],a\[(\d+)x\d+", code)
    return [(int(n), int(m)) for n, m in found]


def arena_bytes(code: str) -> int:
    """The arena DAQP's workspace fits in, for the largest QP of ``code`` (bytes).

    DAQP holds a few dense arrays of its problem's size: ``M`` (rows × variables), the
    triangular inverse factor and the LDLᵀ factor of the working set (variables² each), and
    vectors of variables and rows. Twice that, plus rounding for every block: the peak use is
    checked against it by the tests.
    """
    largest = 0
    for n, na in _qp_sizes(code):
        m = n + na
        doubles = m * n + 2 * (n + 2) ** 2 + 16 * (n + m)
        largest = max(largest, 8 * doubles)
    return 2 * largest + 64 * 32


def c_array(name: str, values, kind: str = "double") -> str:
    """``static const kind name[n] = {...};`` (at least one element; ±INFINITY spelled out).

    Args:
        name: the C name.
        values: the numbers.
        kind: ``"double"`` or ``"int"``.

    Returns:
        The C declaration.
    """
    values = list(values)
    if kind == "double":
        text = ", ".join("-INFINITY" if v == -np.inf else "INFINITY" if v == np.inf
                         else repr(float(v)) for v in values) or "0"  # fmt: skip
    else:
        text = ", ".join(str(int(v)) for v in values) or "0"
    return f"static const {kind} {name}[{max(1, len(values))}] = {{{text}}};\n"


def _screened_size(tick: ca.Function) -> int:
    """How many screened numbers the tick returns (its last output, where it has one)."""
    return tick.size1_out(11) if tick.n_out() > 11 else 0


def _config(
    nlp: ConfigurationNLP, tick: ca.Function, functions, arena: int, start: bool, value: bool
) -> str:
    """``dm_config.h``: the structure's sizes and constants (nothing of one problem's values)."""
    robot = nlp.problem.robot
    nq, nv, n_w = robot.nq, robot.nv, nlp.n_w
    n_screened = _screened_size(tick)
    sizes = {
        "DM_NQ": nq, "DM_NV": nv, "DM_NW": n_w, "DM_N": nv + n_w,
        "DM_NLAM": nlp.n_eq + nlp.n_rows, "DM_NU": nlp.symbols["U"].shape[0],
        "DM_NT": nlp.symbols["target"].shape[0], "DM_NSCREENED": n_screened,
        "DM_NOUT": sum(tick.numel_out(i) for i in range(tick.n_out())),
        "DM_SZ_ARG": max(f.sz_arg() for f in functions),
        "DM_SZ_RES": max(12, *(f.sz_res() for f in functions)),
        "DM_SZ_IW": max(1, *(f.sz_iw() for f in functions)),
        "DM_SZ_W": max(1, *(f.sz_w() for f in functions)),
        "DM_ARENA_BYTES": arena,
        "DM_LOGARITHMIC": int(nlp.kind.logarithmic), "DM_HALVINGS": HALVINGS,
        "DM_DIRECTED": int(nlp.kind.directions != "none"),
        "DM_HAS_START": int(start), "DM_HAS_VALUE": int(value),
    }  # fmt: skip
    reals = {"DM_HELD": HELD, "DM_MIN_SCALE": MIN_SCALE, "DM_PENALTY": PENALTY,
             "DM_MAX_MAGNITUDE": MAX_MAGNITUDE, "DM_UNIT_TOLERANCE": UNIT_TOLERANCE}  # fmt: skip
    units = [layout.unit for layout in joint_layouts(robot.model) if layout.unit_kind]
    lines = ["/* The resolver's sizes and constants: written by dynmanip, do not edit. */",
             "#ifndef DM_CONFIG_H", "#define DM_CONFIG_H", "#include <math.h>"]  # fmt: skip
    lines += [f"#define {k} {v}" for k, v in sizes.items()]
    lines += [f"#define {k} {float(v)!r}" for k, v in reals.items()]
    lines.append(f"#define DM_N_UNITS {len(units)}")
    text = "\n".join(lines) + "\n"
    text += c_array("DM_UNIT_START", [u.start for u in units], "int")
    text += c_array("DM_UNIT_SIZE", [u.stop - u.start for u in units], "int")
    text += c_array("DM_CURVATURE", np.diag(initial_curvature(nlp)))
    return text + "#endif\n"


def program(problem: Problem) -> Program:
    """The C program of ``problem``'s structure (the compiled cache's NLP; generated once a call).

    Args:
        problem: a problem the :class:`~optimizer.realtime.Resolver` takes.

    Returns:
        The generated files and the sizes.

    Raises:
        BridgeError: where CasADi's C is not of the form the program needs.
    """
    nlp = compiled_problem(problem).nlp
    tick = densified(tick_function(nlp, nlp.limits, correct=True), "dm_tick")
    functions = [tick, densified(clip_function(nlp)), densified(bfgs_function(nlp))]
    start, value = start_function(nlp), value_function(nlp)
    functions += [densified(f) for f in (start, value) if f is not None]
    generator = ca.CodeGenerator("dm_generated.c", {"with_header": False})
    for f in functions:
        generator.add(f)
    code = generator.dump()
    tolerate = tolerated_qps(nlp.n_eq, True, nlp.n_held, nlp.n_task)
    code = per_call_memory(tolerate_failures(code, tolerate))
    size = len(code)
    config = _config(nlp, tick, functions, arena_bytes(code), start is not None, value is not None)
    return Program(
        files={"dm_generated.c": code, "dm_config.h": config},
        level=optimisation_level(size),
        n_w=nlp.n_w,
        n_screened=_screened_size(tick),
        has_start=start is not None,
        has_value=value is not None,
    )


def daqp_archive(destination: pathlib.Path) -> pathlib.Path:
    """Casadi's DAQP archive with its ``malloc`` and ``free`` renamed to the arena's.

    ``objcopy --redefine-sym`` on ``libdaqpstat.a``, written to ``destination``.

    Raises:
        BridgeError: without objcopy (binutils, beside the C compiler).
    """
    objcopy = shutil.which("objcopy")
    if objcopy is None:
        raise BridgeError("the resolver's C needs objcopy (binutils, installed with gcc)")
    source = pathlib.Path(ca.__file__).parent / "libdaqpstat.a"
    command = [objcopy, "--redefine-sym", "malloc=dm_daqp_malloc",
               "--redefine-sym", "free=dm_daqp_free", str(source), str(destination)]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise BridgeError(f"objcopy on DAQP's archive failed: {done.stderr[-1000:]}")
    return destination
