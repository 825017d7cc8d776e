"""What ``dynmanip serve`` says: where it listens, and one access-log line per request."""

import re

import httpx
import pytest
from service_helpers import free_port, start, stop, wait_healthy

#: Service subprocesses: the slow lane.
pytestmark = pytest.mark.slow


@pytest.mark.parametrize("access", ["--access-log", "--no-access-log"])
def test_serve_says_where_it_listens_and_logs_each_request(access):
    port = free_port()
    process = start("--port", str(port), "--workers", "2", access)
    url = f"http://127.0.0.1:{port}"
    try:
        wait_healthy(url, process)
        for path in ("/v1/robots", "/v1/robots/planar_rrr", "/v1/robots/r2d2"):
            httpx.get(url + path, timeout=10)
    finally:
        out, err = stop(process)
    assert out == ""  # standard output stays silent
    announced = [line for line in err.splitlines() if line.startswith("dynmanip serve:")]
    assert announced == [
        f"dynmanip serve: listening on {url} (2 workers, no token (loopback)); API docs at "
        f"{url}/docs; access log {'on' if access == '--access-log' else 'off'}"
    ]
    lines = re.findall(r'"GET (\S+) HTTP/1\.1" (\d{3})', err)
    if access == "--access-log":  # uvicorn's format: client - "METHOD PATH HTTP/1.1" STATUS
        assert ("/v1/robots", "200") in lines and ("/v1/robots/planar_rrr", "200") in lines
        assert ("/v1/robots/r2d2", "422") in lines  # an unknown robot: refused, and logged
    else:
        assert lines == []
