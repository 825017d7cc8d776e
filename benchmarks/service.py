"""The service under bounded loopback load, against in-process calls and CLI processes.

The service under bounded loopback load, against in-process calls and one CLI process per call, all
measured in the same run:.

- warm request latency (p50, p99) of ``/v1/metrics`` (planar RRR) and of an Example II
  single-start ``/v1/optimize``, against the same library call in this process, and against
  ``dynmanip optimize`` run as a new process per call;
- throughput of ``/v1/metrics`` with 4 concurrent clients × 200 requests;
- the resolver's WebSocket round trip per tick (Panda).

    python benchmarks/service.py [--workers 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import signal
import socket
import subprocess
import sys
import time

import httpx
import numpy as np

from optimizer import optimize_configuration
from optimizer.app.service import Client
from optimizer.dynamics.report import metrics_report
from problems import planar_rrr
from problems.optimization import example2, panda_problem

Q = [2.325626, -0.963109, -np.pi / 2]
CLI = [sys.executable, "-m", "optimizer.app.cli", "optimize", "example2_d1", "--starts", "1"]
METRICS = {"robot": "planar_rrr", "point": {"frame": "tip", "axes": "xy"}, "q": Q,
           "direction": [0.5, 0.8660254]}  # fmt: skip


def percentiles(seconds: list[float]) -> tuple[float, float]:
    return np.percentile(seconds, 50) * 1e3, np.percentile(seconds, 99) * 1e3


def timed(call, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        call()
        out.append(time.perf_counter() - t0)
    return out


def start_server(workers: int) -> tuple[str, subprocess.Popen]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    process = subprocess.Popen(
        [sys.executable, "-m", "optimizer.app.cli", "serve", "--port", str(port),
         "--workers", str(workers), "--no-access-log"],  # the access log costs a write per request
        start_new_session=True,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    for _ in range(600):
        try:
            if httpx.get(url + "/v1/health", timeout=1).status_code == 200:
                return url, process
        except httpx.HTTPError:
            time.sleep(0.1)
    raise RuntimeError("the server did not start")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--n", type=int, default=200)
    args = parser.parse_args()
    url, process = start_server(args.workers)
    try:
        http = httpx.Client(base_url=url, timeout=60)
        document = {"problem": example2("d1").to_dict(), "starts": 1}
        for _ in range(20):  # warm every worker's caches
            http.post("/v1/metrics", json=METRICS)
            http.post("/v1/optimize", json=document)
        robot = planar_rrr()
        point = robot.point("tip", "xy")
        problem = example2("d1")
        optimize_configuration(problem, starts=1)
        rows = {
            "metrics, service": timed(lambda: http.post("/v1/metrics", json=METRICS), args.n),
            "metrics, in process": timed(
                lambda: metrics_report(robot, point, Q, direction=[0.5, 0.8660254]), args.n
            ),
            "optimize 1 start, service": timed(
                lambda: http.post("/v1/optimize", json=document), args.n
            ),
            "optimize 1 start, in process": timed(
                lambda: optimize_configuration(problem, starts=1), args.n
            ),
            "optimize 1 start, CLI process": timed(
                lambda: subprocess.run(CLI, capture_output=True, check=True), 3
            ),
        }
        for name, seconds in rows.items():
            p50, p99 = percentiles(seconds)
            print(f"{name:32s} p50 {p50:8.2f} ms   p99 {p99:8.2f} ms")
        service = np.median(rows["optimize 1 start, service"])
        local = np.median(rows["optimize 1 start, in process"])
        cli = np.median(rows["optimize 1 start, CLI process"])
        print(f"optimize: service / in process = {service / local:.2f}; CLI / service = "
              f"{cli / service:.0f}")  # fmt: skip

        def client_load(_):
            with httpx.Client(base_url=url, timeout=60) as c:
                for _ in range(200):
                    assert c.post("/v1/metrics", json=METRICS).status_code == 200

        t0 = time.perf_counter()
        with concurrent.futures.ThreadPoolExecutor(4) as pool:
            list(pool.map(client_load, range(4)))
        print(f"throughput, 4 clients × 200 metrics requests: "
              f"{800 / (time.perf_counter() - t0):.0f} requests/s")  # fmt: skip
        with Client(url) as client, client.resolver(panda_problem()) as resolver:
            for _ in range(50):
                resolver.step()
            ticks = timed(resolver.step, 500)
        p50, p99 = percentiles(ticks)
        print(f"resolver WebSocket tick round trip (Panda): p50 {p50:.3f} ms, p99 {p99:.3f} ms")
    finally:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(timeout=30)


if __name__ == "__main__":
    main()
