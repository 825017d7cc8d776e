"""The service's test servers.

Real ``dynmanip serve`` processes on free loopback ports, started and stopped by process group.
"""

import os
import signal
import socket
import subprocess
import sys
import time

import httpx
import numpy as np
import psutil

U60 = [0.5, np.sqrt(3) / 2]


TABLE3_BOTTOM = [2.325626, -0.963109, -np.pi / 2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(*args, env=None):
    """``dynmanip serve`` with ``args``, without an access log unless ``args`` ask for one.

    The tests read standard error only at the end, and a pipe that fills up would stall the server.
    """
    if not any(a.endswith("access-log") for a in args):
        args = (*args, "--no-access-log")
    return subprocess.Popen(
        [sys.executable, "-m", "optimizer.app.cli", "serve", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, **(env or {})},
    )


def wait_healthy(url: str, process, timeout: float = 120.0) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"the server exited: {process.communicate()[1][-2000:]}")
        try:
            if httpx.get(url + "/v1/health", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            time.sleep(0.2)
    raise RuntimeError("the server did not become healthy")


def stop(process) -> tuple[str, str]:
    """Stop the server's process group; what it wrote, ``(stdout, stderr)``."""
    os.killpg(process.pid, signal.SIGTERM)
    try:
        return process.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        return process.communicate()


def wait_for_workers(process, count: int, timeout: float = 30.0) -> bool:
    deadline = time.time() + timeout
    while time.time() < deadline:
        alive = [w for w in psutil.Process(process.pid).children() if w.is_running()]
        if len([w for w in alive if w.status() != "zombie"]) >= count:
            return True
        time.sleep(0.3)
    return False
