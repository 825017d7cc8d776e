"""Long work says what it is doing (issue 17, item 1).

Events to a callback and to the ``dynmanip`` logger, nothing printed by default, and the command
line's lines on stderr.
"""

import itertools
import json
import logging
import os
import subprocess
import sys
import threading

import numpy as np
import pytest
from helpers import run

from optimizer import optimize_configuration, track
from optimizer.progress import reporting
from problems.optimization import example2


def _starts(events):
    return [(e.done, e.total) for e in events if e.stage == "solve"]


def test_the_library_reports_to_the_caller_s_callback_only(capsys):
    problem = example2("d1")
    optimize_configuration(problem, starts=4)  # built and compiled before
    capsys.readouterr()
    events = []
    with reporting(events.append):
        result = optimize_configuration(problem, starts=12, screen=1)
    assert sorted(_starts(events)) == [(k, 12) for k in range(1, 13)]  # every start, any thread
    assert result.converged == max(int(e.message.split("(")[1].split()[0]) for e in events)
    assert all(b.elapsed >= a.elapsed for a, b in itertools.pairwise(events))
    optimize_configuration(problem, starts=12, screen=1)  # outside the block: not reported
    assert len(_starts(events)) == 12
    assert capsys.readouterr() == ("", "")  # the library prints nothing


def test_concurrent_callers_each_see_their_own_work():
    problem = example2("d2")
    optimize_configuration(problem, starts=4)
    seen = {}

    def solve(starts):
        events = []
        with reporting(events.append):
            optimize_configuration(problem, starts=starts, screen=1)
        seen[starts] = _starts(events)

    threads = [threading.Thread(target=solve, args=(n,)) for n in (8, 16, 24)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for n in (8, 16, 24):
        assert sorted(seen[n]) == [(k, n) for k in range(1, n + 1)]


def test_a_path_reports_its_steps_and_the_logger_gets_every_event(caplog):
    problem = example2("d1")
    events = []
    with caplog.at_level(logging.INFO, logger="dynmanip"), reporting(events.append):
        track(problem, [problem.target + np.array([0.01 * i, 0.0]) for i in range(5)])
    steps = [(e.done, e.total, e.message.split(": ")[1]) for e in events if e.stage == "path"]
    assert steps == [(k, 5, "optimal") for k in range(1, 6)]
    assert [r.getMessage() for r in caplog.records if r.name == "dynmanip"] == [
        e.message for e in events
    ]


def test_the_command_line_says_what_it_does_on_stderr_unless_quiet(capsys):
    code, out, err = run(capsys, "optimize", "example2_d1", "--starts", 8, "--screen", 1)
    assert code == 0 and json.loads(out)["status"] == "optimal"
    assert "dynmanip: start 1 of 8 solved" in err and "dynmanip: start 8 of 8 solved" in err
    code, out, err = run(capsys, "optimize", "example2_d1", "--starts", 8, "--quiet")
    assert code == 0 and err == "" and json.loads(out)["status"] == "optimal"
    code, out, err = run(capsys, "track", "example2_d1", "--end", 0.6, 1.5, "--steps", 3)
    assert code == 0 and "dynmanip: step 3 of 3: optimal" in err


@pytest.mark.slow
def test_a_first_call_says_it_compiles_and_a_second_reuses_the_cache(tmp_path):
    """A cold cache's minutes were silent; now each C file is announced with an estimate."""
    env = {**os.environ, "DYNMANIP_CACHE_DIR": str(tmp_path)}
    command = [sys.executable, "-m", "optimizer.app.cli", "optimize", "example2_d2"]
    first = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr
    assert "dynmanip: building the symbolic quantities" in first.stderr
    lines = first.stderr.splitlines()
    compiling = [line for line in lines if line.startswith("dynmanip: compiling")]
    assert compiling and all("MB of C, about" in line for line in compiling)
    assert all(str(tmp_path) in line for line in compiling)
    assert "later calls and processes reuse" in compiling[0]
    assert "dynmanip: a first call on planar_rrr: building and compiling" in first.stderr
    second = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    assert second.returncode == 0 and "dynmanip: compiling" not in second.stderr
    assert "a first call" not in second.stderr
    assert json.loads(second.stdout)["value"] == pytest.approx(json.loads(first.stdout)["value"])


def test_a_multistart_inside_a_path_step_gives_the_whole_job_s_time_left(monkeypatch):
    """Issue 28, item 6: the line said the current step's time left as if it were the job's."""
    import io

    from optimizer.app import feedback as fb
    from optimizer.progress import Event

    clock = iter(range(0, 10_000, 10))  # every event 10 s after the one before
    monkeypatch.setattr(fb.time, "perf_counter", lambda: float(next(clock)))
    monkeypatch.setattr(fb, "LINE_EVERY", 0.0)
    out = io.StringIO()
    show = fb.Feedback(out, bars=False)
    show(Event("path", "step 1 of 100: optimal", 1, 100))
    for done in (1, 2, 3):
        show(Event("solve", f"start {done} of 4", done, 4))
    last = out.getvalue().strip().splitlines()[-1]
    assert "about 7 s left;" in last  # this step: 20 s for 3 starts, one to go
    # the path: 30 s since its first step ended, 1 step done, 99 to do
    assert "the whole job about 2970 s left" in last


def test_one_cancel_check():
    """The multi-start, the track, the capability's starts and the design stop by one check."""
    import pathlib
    import threading

    from optimizer import CancelledError
    from optimizer.progress import check_cancel

    root = pathlib.Path(__file__).resolve().parents[1] / "optimizer"
    checks = [p.relative_to(root).as_posix() for p in root.rglob("*.py")
              if "cancel.is_set()" in p.read_text()]  # fmt: skip
    assert checks == ["progress.py"]
    check_cancel(None)
    event = threading.Event()
    check_cancel(event, "the track")
    event.set()
    with pytest.raises(CancelledError, match=r"time is up \(the track stopped\)"):
        check_cancel(event, "the track")
