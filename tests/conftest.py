"""Shared fixtures.

Hypothesis profiles: ``dev`` (default) and ``ci`` (fewer examples); the fuzz tally in the summary.
Helpers the tests import are in :mod:`helpers`.
"""

import os

import numpy as np
import pytest
from helpers import FUZZ
from hypothesis import HealthCheck, settings

settings.register_profile(
    "dev", max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "ci", max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))


def pytest_terminal_summary(terminalreporter):
    if FUZZ["tried"]:
        kinds = ", ".join(f"{k}: {n}" for k, n in sorted(FUZZ["by_kind"].items()))
        terminalreporter.write_line(
            f"fuzz: {FUZZ['tried']} inputs tried ({kinds}); {FUZZ['valid']} were valid; "
            f"{FUZZ['unexpected']} reached an error that is not a DynmanipError"
        )


@pytest.fixture
def rng():
    return np.random.default_rng(20190101)
