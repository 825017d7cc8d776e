"""Shared fixtures; hypothesis profiles: ``dev`` (default) and ``ci`` (fewer examples)."""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import problems

settings.register_profile(
    "dev", max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "ci", max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))

_ROBOTS: dict = {}

#: Inputs the fuzz tests tried, and how many reached an error that is not a DynmanipError.
FUZZ: dict = {
    "examples": os.environ.get("DYNMANIP_FUZZ_EXAMPLES", "300"),
    "tried": 0,
    "valid": 0,
    "unexpected": 0,
    "by_kind": {},
}


def pytest_terminal_summary(terminalreporter):
    if FUZZ["tried"]:
        kinds = ", ".join(f"{k}: {n}" for k, n in sorted(FUZZ["by_kind"].items()))
        terminalreporter.write_line(
            f"fuzz: {FUZZ['tried']} inputs tried ({kinds}); {FUZZ['valid']} were valid; "
            f"{FUZZ['unexpected']} reached an error that is not a DynmanipError"
        )


def ready_robot(name: str):
    """Ready robots are built once per test session."""
    if name not in _ROBOTS:
        _ROBOTS[name] = problems.ROBOTS[name]()
    return _ROBOTS[name]


@pytest.fixture
def rng():
    return np.random.default_rng(20190101)


def recheck(problem, result, target=None, tolerance=1e-7):
    """An independent check of an optimal result, written here with numeric pinocchio alone (not
    the library's verify): the task position, orientation, held contacts and joint limits hold
    at result.q, every reported number is finite, and the reported residual is not understated."""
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
