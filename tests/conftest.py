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
