"""Ctrl-C stops long work at once (issue 16, item 1).

A ``track --starts 1000`` ran on for minutes after it, its helper threads still solving.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

#: A CLI subprocess: the slow lane.
pytestmark = pytest.mark.slow


def test_ctrl_c_stops_a_long_track_within_seconds():
    command = [sys.executable, "-m", "optimizer.app.cli", "track", "example2_d1", "--end", "0",
               "-2.5", "--steps", "50", "--starts", "1000"]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)  # fmt: skip
    try:
        time.sleep(4.0)  # under way: steps past y = -2 are outside the limits, 1000 starts each
        assert process.poll() is None, process.communicate()[1][-2000:]
        os.killpg(process.pid, signal.SIGINT)
        t0 = time.perf_counter()
        _, err = process.communicate(timeout=30)
        stopped = time.perf_counter() - t0
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
    assert process.returncode == 130, err[-2000:]
    assert stopped < 5.0, f"it ran on for {stopped:.1f} s after Ctrl-C"
    assert "Traceback" not in err
