"""The service under faults: time limits, a full queue, killed workers, bad WebSocket messages."""

import json
import time

import httpx
import psutil
import pytest
from service_helpers import wait_for_workers

from optimizer.app.service import Client
from optimizer.app.service.client import ServiceError
from problems.optimization import example2

#: Service subprocesses: the slow lane.
pytestmark = pytest.mark.slow


def test_time_limit_and_a_full_queue(tight):
    import concurrent.futures

    from problems.optimization import panda_problem

    slow = {"problem": panda_problem().to_dict(), "starts": 400}
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        first = pool.submit(httpx.post, tight + "/v1/optimize", json=slow, timeout=60)
        time.sleep(0.1)
        second = pool.submit(httpx.post, tight + "/v1/optimize", json=slow, timeout=60)
        answers = sorted([first.result(), second.result()], key=lambda r: r.status_code)
    busy, late = answers[0], answers[1]
    assert busy.status_code == 503 and busy.headers["retry-after"] == "1"
    assert late.status_code == 504 and late.json()["status"] == "timeout"
    time.sleep(1.0)
    fast = httpx.get(tight + "/v1/robots/planar_rrr", timeout=10)
    assert fast.status_code == 200


def test_a_worker_killed_mid_request_is_replaced(server):
    """One worker dies while it solves: that request fails plainly, the others go on."""
    import concurrent.futures

    from problems.optimization import panda_problem

    url, process = server
    workers = [w for w in psutil.Process(process.pid).children() if w.is_running()]
    assert len(workers) >= 2
    slow = {"problem": panda_problem().to_dict(), "starts": 1000}
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        pending = pool.submit(httpx.post, url + "/v1/optimize", json=slow, timeout=120)
        time.sleep(1.0)
        before = {w.pid: w.cpu_times().user for w in workers}
        time.sleep(0.5)
        busy = max(workers, key=lambda w: w.cpu_times().user - before[w.pid])
        busy.kill()
        try:
            answer = pending.result()
            assert answer.status_code >= 500  # the solving worker is gone
        except httpx.HTTPError:
            pass  # the connection was dropped: the client sees a transport error
    answered, deadline = 0, time.time() + 60
    document = example2("d2").to_dict()
    while time.time() < deadline and answered < 4:
        try:
            r = httpx.post(url + "/v1/optimize", json={"problem": document, "starts": 8},
                           timeout=60)  # fmt: skip
        except httpx.HTTPError:
            time.sleep(0.5)
            continue
        assert r.status_code == 200 and r.json()["value"] == pytest.approx(1.7778, abs=1e-3)
        answered += 1
    assert answered == 4
    assert wait_for_workers(process, len(workers))


def test_a_killed_worker_is_replaced(server):
    url, process = server
    workers = psutil.Process(process.pid).children(recursive=True)
    workers = [w for w in workers if "python" in w.name().lower()]
    assert len(workers) >= 2
    document = example2("d2").to_dict()
    for w in workers[:1]:
        w.kill()
    deadline = time.time() + 60
    answered = 0
    while time.time() < deadline and answered < 4:
        try:
            r = httpx.post(url + "/v1/optimize", json={"problem": document, "starts": 8},
                           timeout=60)  # fmt: skip
            if r.status_code == 200:
                answered += 1
                assert r.json()["value"] == pytest.approx(1.7778, abs=1e-3)
        except httpx.HTTPError:
            time.sleep(0.5)
    assert answered == 4
    time.sleep(2)
    alive = [w for w in psutil.Process(process.pid).children(recursive=True) if w.is_running()]
    assert len(alive) >= 2  # the dead worker was replaced


def test_track_and_resolver_bad_messages(server):
    url, _ = server
    with Client(url) as client:
        with pytest.raises(ServiceError, match="422"):
            client.track(example2("d1"), targets=[[0.5, 1.5, 0.0]])
        with pytest.raises(ServiceError):
            with client.resolver(example2("d1").maximize_length([1, 0], [0, 1])):
                pass
    assert json.loads(httpx.get(url + "/v1/health").text)["status"] == "ok"
