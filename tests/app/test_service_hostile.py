"""Requests that must be refused, not obeyed, and work that stops when its time is up.

Requests that must be refused, not obeyed (issue 16, item 2), and work that stops when its caller's
time is up (item 1): real servers on loopback, each started and stopped by process group.
"""

import json
import os
import signal
import time

import httpx
import psutil
import pytest
from service_helpers import free_port, start, stop, wait_for_workers, wait_healthy
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from problems.optimization import example2, panda_problem

#: Service subprocesses: the slow lane.
pytestmark = pytest.mark.slow


def test_a_chunked_body_is_counted_as_it_arrives(server):
    """The 1 MiB limit read only Content-Length.

    A 30 MB body sent chunked was read and parsed whole.
    """
    url, _ = server

    def chunks():
        piece = b" " * 65536
        for _ in range(480):  # 30 MiB
            yield piece

    r = httpx.post(url + "/v1/metrics", content=chunks(), timeout=60,
                   headers={"content-type": "application/json"})  # fmt: skip
    assert r.status_code == 413 and "1048576" in r.json()["detail"]
    metrics = httpx.get(url + "/metrics").text
    assert any(
        line.startswith('dynmanip_refused_total{code="413"}') for line in metrics.split("\n")
    )


def test_a_ragged_override_is_a_422_naming_the_field(server):
    """``"directions": [[1, 0], [1]]`` gave a plain-text 500."""
    url, _ = server
    body = {"problem": example2("d1").to_dict(), "directions": [[1, 0], [1]], "starts": 1}
    r = httpx.post(url + "/v1/optimize", json=body, timeout=30)
    assert r.status_code == 422 and "directions" in r.text
    body = {"problem": example2("d1").to_dict(), "targets": [[0.5, 1.5], [0.5]]}
    r = httpx.post(url + "/v1/track", json=body, timeout=30)
    assert r.status_code == 422 and "targets" in r.text


@pytest.mark.parametrize(
    "message, code",
    [(b"\x00\x01binary", 1003), ("[" * 100_000 + "]" * 100_000, 1003), ("nope", 1003),
     (json.dumps({"problem": {**example2("d1").to_dict(), "robot": "r2d2"}}), 1008)],
)  # fmt: skip
def test_bad_websocket_messages_are_answered_and_closed_with_a_code(server, message, code):
    """Malformed first messages get a close frame with a code.

    A binary frame, a first message nested 100 000 deep and an unknown robot each dropped the
    connection without a close frame (and logged a traceback).
    """
    url, _ = server
    with connect(url.replace("http", "ws") + "/v1/resolve", open_timeout=30) as socket:
        socket.send(message)
        answer = json.loads(socket.recv(timeout=30))
        assert "error" in answer
        with pytest.raises(ConnectionClosed) as closed:
            socket.recv(timeout=30)
    assert closed.value.rcvd is not None and closed.value.rcvd.code == code


def test_the_token_is_read_once_and_guards_every_route(tmp_path):
    """Each worker re-read the token file when it started.

    Emptying the file and killing a worker turned authentication off (38 of 40 unauthenticated
    requests got 200).
    """
    token, token_file = "s3cret-token", tmp_path / "token"
    token_file.write_text(token + "\n")
    token_file.chmod(0o600)
    port = free_port()
    process = start("--port", str(port), "--workers", "2", "--token-file", str(token_file))
    url = f"http://127.0.0.1:{port}"
    try:
        wait_healthy(url, process)
        assert wait_for_workers(process, 2)
        assert httpx.get(url + "/v1/health").status_code == 200
        for path in ("/docs", "/redoc", "/openapi.json", "/metrics", "/v1/robots"):
            assert httpx.get(url + path, timeout=10).status_code == 401, path
        lower = {"Authorization": f"bearer {token}"}  # the scheme in any case
        assert httpx.get(url + "/openapi.json", headers=lower, timeout=10).status_code == 200
        token_file.write_text("")
        for worker in psutil.Process(process.pid).children():
            if worker.name().startswith("python"):
                os.kill(worker.pid, signal.SIGKILL)
                break
        time.sleep(1.0)
        assert wait_for_workers(process, 2, timeout=60)
        wait_healthy(url, process)
        answers = [httpx.get(url + "/v1/robots", timeout=10).status_code for _ in range(40)]
        assert answers == [401] * 40
        with pytest.raises(InvalidStatus) as denied:  # a WebSocket without the token: 401
            connect(url.replace("http", "ws") + "/v1/resolve", open_timeout=30)
        assert denied.value.response.status_code == 401
    finally:
        stop(process)


def test_a_token_file_others_can_read_is_refused(tmp_path):
    path = tmp_path / "token"
    path.write_text("s3cret\n")
    path.chmod(0o644)
    process = start("--port", str(free_port()), "--token-file", str(path))
    _, err = process.communicate(timeout=60)
    assert process.returncode == 1 and "chmod 600" in err


def test_timed_out_work_stops_and_frees_its_slot(tight):
    """A timed-out track gives its slot back.

    With a 0.3 s limit, a track of 50 unreachable targets with starts=1000 answered 504 but kept its
    slot for hours: after it every solve got 503 while /v1/health said 200.
    """
    targets = [[0.01 * i, -2.5] for i in range(50)]  # within reach, not within the limits
    body = {"problem": example2("d1").to_dict(), "targets": targets, "starts": 1000}
    r = httpx.post(tight + "/v1/track", json=body, timeout=60)
    assert r.status_code == 504 and r.json()["status"] == "timeout"
    deadline, health = time.time() + 10, None
    while time.time() < deadline:
        health = httpx.get(tight + "/v1/health", timeout=10)
        if health.status_code == 200:
            break
        assert health.json()["status"] == "busy"  # says so while the slot is taken
        time.sleep(0.1)
    assert health.status_code == 200, "the timed-out work kept its slot"
    quick = {"robot": "planar_rrr", "point": {"frame": "tip", "axes": "xy"}, "q": [0.1, 0.2, 0.3]}
    assert httpx.post(tight + "/v1/metrics", json=quick, timeout=10).status_code == 200


def test_the_openapi_document_lists_the_error_statuses(server):
    url, _ = server
    document = httpx.get(url + "/openapi.json", timeout=10).json()
    responses = document["paths"]["/v1/optimize"]["post"]["responses"]
    assert {"400", "401", "413", "422", "503", "504"} <= set(responses)


def test_metrics_sum_every_worker(server):
    """``/metrics`` with ``--workers 2`` showed one worker's counters per scrape."""
    url, _ = server

    def count() -> float:
        text = httpx.get(url + "/metrics", timeout=10).text
        rows = [
            line
            for line in text.split("\n")
            if line.startswith("dynmanip_requests_total{") and 'path="/v1/robots"' in line
        ]
        return sum(float(line.split()[-1]) for line in rows)

    before = count()
    for _ in range(40):  # a fresh connection each: the workers share them out
        assert httpx.get(url + "/v1/robots", timeout=10).status_code == 200
    assert [count() for _ in range(6)] == [before + 40] * 6  # whichever worker answers


def _session_start(ws_url: str, document: dict):
    """``(socket, answer, None)`` of a session that started, else ``(None, error, close code)``.

    A refused session may be closed before its first message is sent.
    """
    socket = connect(ws_url, open_timeout=30)
    try:
        socket.send(json.dumps({"problem": document}))
        answer = json.loads(socket.recv(timeout=60))
    except ConnectionClosed as closed:
        return None, "", closed.rcvd.code
    if "error" not in answer:
        return socket, answer, None
    with pytest.raises(ConnectionClosed) as closed:
        socket.recv(timeout=30)
    return None, answer["error"], closed.value.rcvd.code


def test_a_resolver_session_holds_a_slot_and_its_build_is_timed(tmp_path):
    """Issue 16: the WebSocket ignored both limits.

    A session started while every slot was taken, and a Talos session's start took 52 s under a
    2 s limit. Here, on a cold cache under a 0.5 s limit with one slot: the first session's build
    (a C compilation) runs over and is closed with 1013, and keeps the slot until it ends; once
    the build is cached a session starts and holds the one slot, so a second is refused with 1013
    and health says busy until it ends.
    """
    port = free_port()
    env = {
        "DYNMANIP_REQUEST_TIMEOUT": "0.5",
        "DYNMANIP_MAX_INFLIGHT": "1",
        "DYNMANIP_CACHE_DIR": str(tmp_path / "cold"),
    }
    process = start("--port", str(port), env=env)
    url = f"http://127.0.0.1:{port}"
    ws_url = f"ws://127.0.0.1:{port}/v1/resolve"
    document = panda_problem().to_dict()  # a cold build takes about 3.4 s
    try:
        wait_healthy(url, process)
        t0 = time.time()
        socket, error, code = _session_start(ws_url, document)
        assert socket is None and code == 1013 and "ran over 0.5 s" in error
        assert time.time() - t0 < 3  # refused at its limit, not after the 3.4 s build
        busy = httpx.get(url + "/v1/health", timeout=10)
        assert busy.status_code == 503  # the build runs on, in the slot
        deadline = time.time() + 300  # the build ends and is cached
        while socket is None and time.time() < deadline:
            time.sleep(0.5)
            socket, answer, code = _session_start(ws_url, document)
            assert socket is not None or code == 1013
        assert socket is not None and answer["ready"], "the build never became cached"
        try:
            other, refused, code = _session_start(ws_url, document)
            assert other is None and code == 1013 and (refused == "" or "busy" in refused)
            health = httpx.get(url + "/v1/health", timeout=10)
            assert health.status_code == 503 and health.json()["status"] == "busy"
            socket.send(json.dumps({}))
            assert "q" in json.loads(socket.recv(timeout=30))  # the held session still ticks
        finally:
            socket.close()
        deadline = time.time() + 10
        while httpx.get(url + "/v1/health", timeout=10).status_code != 200:
            assert time.time() < deadline, "the closed session kept its slot"
            time.sleep(0.1)
    finally:
        stop(process)
