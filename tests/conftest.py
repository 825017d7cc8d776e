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


def ready_robot(name: str):
    """Ready robots are built once per test session."""
    if name not in _ROBOTS:
        _ROBOTS[name] = problems.ROBOTS[name]()
    return _ROBOTS[name]


@pytest.fixture
def rng():
    return np.random.default_rng(20190101)
