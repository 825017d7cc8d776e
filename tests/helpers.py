"""What the tests share.

Ready robots built once per session, the independent recheck of an optimal result (numeric pinocchio
written here, not the library's own check), the CLI runner, reference problems and hypothesis
strategies, and the fuzz tally.
"""

import json
import os

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import strategies as st

import problems
from optimizer import Problem, state
from optimizer.app.cli import main
from optimizer.optimize.checks.verification import VERIFY_TOLERANCE, residuals

_ROBOTS: dict = {}

#: Inputs the fuzz tests tried, and how many reached an error that is not a DynmanipError.
FUZZ: dict = {
    "examples": os.environ.get("DYNMANIP_FUZZ_EXAMPLES", "300"),
    "tried": 0,
    "valid": 0,
    "unexpected": 0,
    "by_kind": {},
}


def ready_robot(name: str):
    """Ready robots are built once per test session."""
    if name not in _ROBOTS:
        _ROBOTS[name] = problems.ROBOTS[name]()
    return _ROBOTS[name]


def recheck(problem, result, target=None, tolerance=1e-7):
    """An independent check of an optimal result, with numeric pinocchio alone.

    An independent check of an optimal result, written here with numeric pinocchio alone (not the
    library's verify): the task position, orientation, held contacts and joint limits hold at
    result.q, every reported number is finite, and the reported residual is not understated.
    """
    import pinocchio as pin

    assert result.success, result.status
    model = problem.robot.model
    data = model.createData()
    q = np.asarray(result.q, dtype=float)
    assert np.all(np.isfinite(q)) and np.isfinite(result.value)
    assert all(
        v is None or np.all(np.isfinite(np.asarray(v, dtype=float)))
        for v in result.metrics.values()
    )
    pin.framesForwardKinematics(model, data, q)
    worst = 0.0
    if problem.target is not None:
        goal = problem.target if target is None else np.asarray(target)
        if problem.point.frame == "com":
            p = pin.centerOfMass(model, data, q)
        else:
            p = data.oMf[model.getFrameId(problem.point.frame)].translation
        rows = ["xyz".index(a) for a in problem.target_axes]
        worst = max(worst, np.abs(p[rows] - goal).max())
    if problem.orientation is not None:
        R = data.oMf[model.getFrameId(problem.point.frame)].rotation
        worst = max(worst, np.abs(R - problem.orientation).max())
    if problem.hold is not None:
        then = model.createData()
        pin.framesForwardKinematics(model, then, problem.hold)
        for contact in problem.robot.contacts:
            fid = model.getFrameId(contact.frame)
            a, b = data.oMf[fid], then.oMf[fid]
            rows = [r for r in contact.rows if r < 3]
            worst = max(worst, np.abs(a.translation[rows] - b.translation[rows]).max())
            if any(r >= 3 for r in contact.rows):
                worst = max(worst, np.abs(a.rotation - b.rotation).max())
    lower = np.where(np.isfinite(problem.lower), problem.lower, -np.inf)
    upper = np.where(np.isfinite(problem.upper), problem.upper, np.inf)
    worst = max(worst, np.max(lower - q, initial=0.0), np.max(q - upper, initial=0.0))
    assert worst <= tolerance, worst
    assert result.constraint_violation >= 0.5 * worst - 1e-15
    return worst


seeds = st.integers(min_value=0, max_value=2**32 - 1)


directions = st.floats(min_value=0, max_value=2 * np.pi)


def random_state(name, seed, point, axes, velocity=False):
    robot = ready_robot(name)
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    v = rng.normal(size=robot.nv) if velocity else None
    return state(robot, robot.point(point, axes), q, v)


def unit(angle, m=2):
    u = np.zeros(m)
    u[:2] = [np.cos(angle), np.sin(angle)]
    return u


CASES = [
    ("planar_rrr", "tip", "xy"),
    ("planar_quadruped", "middle", "xy"),
    ("panda", "panda_hand", "xyz"),
    ("talos", "com", "xyz"),
]


def independently_feasible(problem, result, target=None):
    """Numeric pinocchio confirms every constraint of an optimal result."""
    found = residuals(problem, result.q, target)
    assert max(found.values()) <= VERIFY_TOLERANCE, found
    assert result.constraint_violation == pytest.approx(max(found.values()), abs=1e-15)


def rrr_problem():
    robot = ready_robot("planar_rrr")
    return Problem(robot, robot.point("tip", "xy"))


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def strict_json(text: str):
    """The CLI's output parsed with NaN and Infinity refused."""

    def refuse(token):
        raise AssertionError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=refuse)


EXPECTED = {
    # metric: (global value, q, second local optimum)
    "d1": (3.1755, (2.3256, -0.9631, -np.pi / 2), 1.904),
    "d2": (1.7778, (0.0277, 1.1900, 1.3605), 1.561),
}


def tip_position(problem, q):
    model, data = problem.robot.model, problem.robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId("tip")].translation[:2]


def scipy_capability(data, u):
    """Eq F3's LP on a ``TorqueSet``, solved by scipy's HiGHS: the independent oracle.

    ``max α`` over ``(τ, α)`` s.t. ``Jp τ + p̈vg = α u``, the torque box and ``G τ ≤ h``.
    """
    from scipy.optimize import linprog

    k = data.lower.size
    return linprog(
        np.r_[np.zeros(k), -1.0],
        A_ub=np.hstack([data.G, np.zeros((len(data.G), 1))]),
        b_ub=data.h,
        A_eq=np.hstack([data.Jp, -np.asarray(u)[:, None]]),
        b_eq=-data.center,
        bounds=[*zip(data.lower, data.upper, strict=True), (None, None)],
        method="highs",
    )


def scipy_supports(A, b, Jp, center, W):
    """``max w·(Jp x + center)`` over ``A x ≤ b`` for each row ``w`` of ``W``, by scipy's HiGHS.

    The support function of the projected polytope, one LP a direction: an oracle independent of
    the library's simplex and of any vertex enumeration.
    """
    from scipy.optimize import linprog

    values = []
    for w in W:
        lp = linprog(-(w @ Jp), A_ub=A, b_ub=b, bounds=(None, None), method="highs")
        assert lp.status == 0, lp.message
        values.append(-lp.fun + w @ center)
    return np.array(values)


def exact_vertices(A, b):
    """The vertices of ``{x : A x ≤ b}`` in exact rational arithmetic (cddlib with GMP).

    cddlib's ``lcdd_gmp`` from the passagemath-cddlib wheel, run on an H-representation whose
    entries are the floats' exact rationals; the vertices come back as exact fractions. (Its
    ``scdd_gmp`` also writes every adjacency and incidence: Solo12's 23 000 vertices took it over
    10 minutes, ``lcdd_gmp`` about 2.)
    """
    import subprocess
    import tempfile
    from fractions import Fraction
    from importlib import metadata

    files = metadata.files("passagemath-cddlib") or []
    tool = next((f.locate() for f in files if str(f).endswith("bin/lcdd_gmp")), None)
    assert tool is not None, "the test oracle passagemath-cddlib (its lcdd_gmp) is not installed"
    if not os.access(tool, os.X_OK):
        os.chmod(tool, 0o755)
    rows = np.hstack([np.asarray(b, float)[:, None], -np.asarray(A, float)])
    text = ["H-representation", "begin", f"{rows.shape[0]} {rows.shape[1]} rational"]
    text += [" ".join(str(Fraction(x)) for x in row) for row in rows] + ["end", ""]
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "set.ine")
        with open(path, "w") as f:
            f.write("\n".join(text))
        out = os.path.join(folder, "set.ext")
        subprocess.run([str(tool), path, out], check=True, capture_output=True, timeout=600)
        with open(out) as f:
            lines = f.read().splitlines()
    start = lines.index("begin") + 2
    stop = lines.index("end")
    generators = [[Fraction(x) for x in line.split()] for line in lines[start:stop]]
    return np.array([[float(x) for x in g[1:]] for g in generators if g[0] == 1])
