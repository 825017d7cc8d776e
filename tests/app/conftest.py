"""Servers for the service's tests: started once per test module, stopped by process group."""

import pytest
from service_helpers import free_port, start, stop, wait_healthy


@pytest.fixture(scope="module")
def server():
    port = free_port()
    process = start("--port", str(port), "--workers", "2")
    url = f"http://127.0.0.1:{port}"
    wait_healthy(url, process)
    yield url, process
    stop(process)


@pytest.fixture(scope="module")
def guarded(tmp_path_factory):
    """One worker, a bearer token."""
    token_file = tmp_path_factory.mktemp("token") / "token"
    token_file.write_text("s3cret-token\n")
    token_file.chmod(0o600)
    port = free_port()
    process = start("--port", str(port), "--token-file", str(token_file))
    url = f"http://127.0.0.1:{port}"
    wait_healthy(url, process)
    yield url, "s3cret-token", token_file, process
    stop(process)


@pytest.fixture(scope="module")
def tight():
    """One worker, a 0.3 s time limit, one solve at a time."""
    port = free_port()
    env = {"DYNMANIP_REQUEST_TIMEOUT": "0.3", "DYNMANIP_MAX_INFLIGHT": "1"}
    process = start("--port", str(port), env=env)
    url = f"http://127.0.0.1:{port}"
    wait_healthy(url, process)
    yield url
    stop(process)
