"""A symbolic build lets other Python threads run (issue 16, item 2).

A 300-joint chain's build blocked a server's event loop, and other clients' resolver ticks stalled
for 6–9 s.
"""

import threading
import time

import pinocchio as pin

from optimizer.model import bridge


def test_other_threads_run_while_a_model_is_built(tmp_path, monkeypatch):
    monkeypatch.setenv("DYNMANIP_CACHE_DIR", str(tmp_path))  # a build, not a cache hit
    model = pin.buildSampleModelHumanoid()
    done = threading.Event()
    took = {}

    def build():
        t0 = time.perf_counter()
        bridge.SymbolicModel(model)
        took["seconds"] = time.perf_counter() - t0
        done.set()

    ticks, gaps, last = 0, [], time.perf_counter()
    worker = threading.Thread(target=build)
    worker.start()
    while not done.is_set():
        time.sleep(0.001)  # a control loop's tick
        now = time.perf_counter()
        gaps.append(now - last)
        last, ticks = now, ticks + 1
    worker.join()
    assert took["seconds"] > 0.1, "the build was too quick to tell"
    # holding the GIL, one tick would wait about the whole build
    assert max(gaps) < 0.3 * took["seconds"], f"a tick waited {max(gaps):.2f} s for the build"
