"""The HTTP and WebSocket API (FastAPI). Versioned under ``/v1``; OpenAPI at ``/openapi.json``,
interactive docs at ``/docs``; Prometheus metrics at ``/metrics``; ``/v1/health``.

Each worker process keeps its own least-recently-used caches (:data:`ROBOT_CACHE` robots,
:data:`PROBLEM_CACHE` documents read as problems) beside the library's compiled-problem cache
(:mod:`optimizer.optimize.cache`: problems of one structure share their compiled solvers, and each
request is solved for its own document's target and directions). No request depends on state
another request left, so replicas scale behind any HTTP load balancer. Each request has a
wall-time limit (504 and ``status: "timeout"`` past it); more than :data:`MAX_INFLIGHT` solves at
once answer 503 with ``Retry-After``. With a token configured, every route but ``/v1/health`` needs
``Authorization: Bearer <token>`` (401 otherwise). No CORS."""

from __future__ import annotations

import asyncio
import hmac
import json
import os
import pathlib
import threading
import time
from collections import OrderedDict
from collections.abc import Callable

import numpy as np
from fastapi import Depends, FastAPI, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, PlainTextResponse
from prometheus_client import CollectorRegistry, Counter, Histogram, generate_latest
from pydantic import ValidationError

from optimizer import (
    DynmanipError,
    InputError,
    ModelError,
    Problem,
    Resolver,
    SingularError,
)
from optimizer.io.plain import plain
from optimizer.io.schema import ProblemDoc
from optimizer.optimize.cache import problem_cache
from optimizer.optimize.problem import weighting_of
from problems import load_robot

from ..robots import describe, find_robot, robot_names
from .models import (
    Health,
    MetricsOut,
    MetricsRequest,
    OptimizeRequest,
    ResolveStart,
    ResolveTick,
    ResultOut,
    RobotOut,
    TickOut,
    TrackRequest,
)

#: Cache sizes per worker process (least recently used entries are dropped).
ROBOT_CACHE, PROBLEM_CACHE = 16, 32
#: Requests larger than this are refused (413).
MAX_BODY_BYTES = 1024 * 1024
#: Solves running at once per worker; more answer 503 with Retry-After.
MAX_INFLIGHT = 4
#: Default wall-time limit of a request, in seconds.
REQUEST_TIMEOUT = 60.0
VERSION = "1"


class LRU:
    """A small thread-safe least-recently-used cache with hit and miss counters."""

    def __init__(self, size: int, counter: Counter, name: str) -> None:
        self.size, self._items, self._lock = size, OrderedDict(), threading.Lock()
        self._hits = counter.labels(cache=name, outcome="hit")
        self._misses = counter.labels(cache=name, outcome="miss")

    def get(self, key, build: Callable):
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                self._hits.inc()
                return self._items[key]
        value = build()  # outside the lock: building a solver takes a while
        with self._lock:
            self._misses.inc()
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        return value


def unprocessable(message: str) -> list[dict]:
    """A 422 body in FastAPI's own shape (``detail`` a list of ``loc``/``msg``/``type``), the field
    taken from the message's ``field: ...`` prefix."""
    field, _, rest = message.partition(": ")
    loc = ["body", field] if rest and " " not in field else ["body"]
    return [{"loc": loc, "msg": message, "type": "value_error"}]


class _CompiledCaches:
    """Prometheus counters of the library's compiled-problem cache (hits and misses)."""

    def collect(self):
        from prometheus_client.core import CounterMetricFamily

        cache = problem_cache()
        family = CounterMetricFamily(
            "dynmanip_compiled_cache", "Compiled-problem cache lookups", labels=["cache", "outcome"]
        )
        family.add_metric(["problems", "hit"], cache.hits)
        family.add_metric(["problems", "miss"], cache.misses)
        yield family


def create_app(
    token: str | None = None,
    timeout: float = REQUEST_TIMEOUT,
    max_inflight: int = MAX_INFLIGHT,
) -> FastAPI:
    """The service's ASGI application."""
    registry = CollectorRegistry()
    requests = Counter("dynmanip_requests", "Requests", ["path", "code"], registry=registry)
    latency = Histogram("dynmanip_latency_seconds", "Latency", ["path"], registry=registry)
    caches = Counter("dynmanip_cache", "Cache lookups", ["cache", "outcome"], registry=registry)
    statuses = Counter("dynmanip_solver_status", "Solver statuses", ["status"], registry=registry)
    registry.register(_CompiledCaches())
    robots = LRU(ROBOT_CACHE, caches, "robots")
    documents = LRU(PROBLEM_CACHE, caches, "documents")
    inflight = {"solves": 0}  # solves running in this worker (touched on the event loop only)
    app = FastAPI(
        title="dynmanip",
        version=VERSION,
        description="Dynamic manipulability (Azad, Babič, Mistry 2019): ellipsoids, metrics, "
        "configuration optimisation and real-time redundancy resolution.",
    )

    def robot(name: str):
        """A ready robot or one of example-robot-data's, by name (cached)."""
        try:
            return robots.get(name, lambda: find_robot(name))
        except ModelError as error:
            raise HTTPException(422, unprocessable(str(error))) from None

    def loader(entry):
        return robot(entry) if isinstance(entry, str) else load_robot(entry)

    def problem(doc: ProblemDoc) -> Problem:
        """The document's problem (a value: documents read before are kept). Its compiled
        solvers come from the library's cache, shared by every problem of its structure."""
        data = doc.model_dump(exclude_none=True)
        key = json.dumps(data, sort_keys=True)
        return documents.get(key, lambda: Problem.from_dict(data, loader))

    async def authorised(request: Request) -> None:  # async: no thread hop per request
        if token is None:
            return
        given = request.headers.get("authorization", "")
        if not hmac.compare_digest(given.encode(), f"Bearer {token}".encode()):
            raise HTTPException(401, "give Authorization: Bearer <token>")

    class Observe:
        """The body-size limit, and latency and counts per route: a plain ASGI layer (Starlette's
        ``BaseHTTPMiddleware`` costs a task and a stream per request)."""

        def __init__(self, inner) -> None:
            self.inner = inner

        async def __call__(self, scope, receive, send) -> None:
            if scope["type"] != "http":
                await self.inner(scope, receive, send)
                return
            length = dict(scope["headers"]).get(b"content-length")
            if length is not None and (not length.isdigit() or int(length) > MAX_BODY_BYTES):
                too_large = {"detail": f"the body exceeds {MAX_BODY_BYTES} bytes"}
                await JSONResponse(too_large, 413)(scope, receive, send)
                return
            t0, status = time.perf_counter(), {"code": 500}

            async def sending(message) -> None:
                if message["type"] == "http.response.start":
                    status["code"] = message["status"]
                await send(message)

            try:
                await self.inner(scope, receive, sending)
            finally:
                route = scope.get("route")
                path = route.path if route is not None else "other"
                latency.labels(path=path).observe(time.perf_counter() - t0)
                requests.labels(path=path, code=str(status["code"])).inc()

    app.add_middleware(Observe)

    @app.exception_handler(RequestValidationError)
    async def invalid_request(request: Request, error: RequestValidationError):
        """422 naming each field and what is wrong (never echoing the input back: it may hold
        NaN, which strict JSON cannot carry)."""
        detail = [
            {"loc": [str(p) for p in e["loc"]], "msg": str(e["msg"]), "type": str(e["type"])}
            for e in error.errors()
        ]
        return JSONResponse({"detail": detail}, 422)

    @app.exception_handler(DynmanipError)
    async def library_error(request: Request, error: DynmanipError):
        if isinstance(error, InputError | SingularError):
            return JSONResponse({"detail": unprocessable(str(error))}, 422)
        return JSONResponse({"detail": str(error)}, 500)

    async def solve(call: Callable):
        """Run a blocking solve within the limits: 503 when ``max_inflight`` solves are running
        (a timed-out solve counts until its thread ends), 504 past the time limit."""
        if inflight["solves"] >= max_inflight:
            raise HTTPException(503, "the service is busy", headers={"Retry-After": "1"})
        inflight["solves"] += 1
        task = asyncio.ensure_future(asyncio.to_thread(call))

        def finished(done: asyncio.Future) -> None:
            inflight["solves"] -= 1
            if not done.cancelled():
                done.exception()  # retrieved: a solve that ran over may still fail later

        task.add_done_callback(finished)
        try:
            return await asyncio.wait_for(asyncio.shield(task), timeout)
        except TimeoutError:
            statuses.labels(status="timeout").inc()
            return JSONResponse(
                {"status": "timeout", "detail": f"the request ran over {timeout:g} s"}, 504
            )

    @app.get("/v1/health", response_model=Health)
    def health() -> dict:
        return {"status": "ok", "version": VERSION}

    @app.get("/v1/robots", response_model=list[str], dependencies=[Depends(authorised)])
    def list_robots() -> list[str]:
        return robot_names(every=True)

    @app.get("/v1/robots/{name}", response_model=RobotOut, dependencies=[Depends(authorised)])
    def describe_robot(name: str) -> dict:
        return describe(name, robot(name))

    @app.post("/v1/metrics", response_model=MetricsOut, dependencies=[Depends(authorised)])
    async def metrics(body: MetricsRequest):
        from optimizer.dynamics.report import metrics_report

        weighting = weighting_of(body.weighting)

        def run():
            r = robot(body.robot)
            point = r.point(body.point.frame, body.point.axes)
            report = metrics_report(r, point, body.q, body.v, weighting, body.direction,
                                    body.polytope)  # fmt: skip
            return plain(report)

        return await solve(run)

    @app.post("/v1/optimize", response_model=ResultOut, dependencies=[Depends(authorised)])
    async def optimize(body: OptimizeRequest):
        from optimizer import optimize_configuration

        def run():
            p = problem(body.problem)  # in the worker thread: building takes a while
            directions = None if body.directions is None else np.array(body.directions).T
            out = optimize_configuration(
                p, body.starts, body.seed, body.target, directions, screen=body.screen
            )
            statuses.labels(status=out.status.split(":")[0]).inc()
            return out.to_dict()

        return await solve(run)

    @app.post("/v1/track", response_model=list[ResultOut], dependencies=[Depends(authorised)])
    async def track_path(body: TrackRequest):
        from optimizer import track

        def run():
            # Each step takes the document's own target or direction where the request has none.
            path = track(problem(body.problem), body.targets, body.directions, starts=body.starts)
            for r in path:
                statuses.labels(status=r.status.split(":")[0]).inc()
            return [r.to_dict() for r in path]

        return await solve(run)

    @app.get("/metrics", response_class=PlainTextResponse, dependencies=[Depends(authorised)])
    def prometheus() -> str:
        return generate_latest(registry).decode()

    @app.websocket("/v1/resolve")
    async def resolve(socket: WebSocket):
        """A real-time resolver session: send a :class:`ResolveStart`, then one
        :class:`ResolveTick` per control tick; each answer is a :class:`TickOut`."""
        if token is not None and not hmac.compare_digest(
            socket.headers.get("authorization", "").encode(), f"Bearer {token}".encode()
        ):
            await socket.close(code=1008, reason="give Authorization: Bearer <token>")
            return
        await socket.accept()
        try:
            start = ResolveStart.model_validate(await socket.receive_json())

            def build():
                p = problem(start.problem)
                return Resolver(p, velocity_limits=start.velocity_limits, dt=start.dt)

            resolver = await asyncio.to_thread(build)  # its own document's target and direction
            await socket.send_json({"ready": True, "q": resolver.q.tolist()})
            while True:
                tick = ResolveTick.model_validate(await socket.receive_json())
                out = resolver.step(tick.target, tick.q, tick.direction)
                answer = TickOut(
                    q=out.q.tolist(), value=out.value, task_error=out.task_error, status=out.status
                )
                await socket.send_json(answer.model_dump())
        except WebSocketDisconnect:
            return
        except (ValidationError, DynmanipError, ValueError) as error:
            await socket.send_json({"error": str(error)[:2000]})
            await socket.close(code=1003)

    return app


def app_from_environment() -> FastAPI:
    """The app ``dynmanip serve`` runs in each worker: the token from ``DYNMANIP_TOKEN_FILE``, the
    limits from ``DYNMANIP_REQUEST_TIMEOUT`` (s) and ``DYNMANIP_MAX_INFLIGHT``."""
    path = os.environ.get("DYNMANIP_TOKEN_FILE")
    token = pathlib.Path(path).read_text().strip() if path else None
    timeout = float(os.environ.get("DYNMANIP_REQUEST_TIMEOUT", REQUEST_TIMEOUT))
    inflight = int(os.environ.get("DYNMANIP_MAX_INFLIGHT", MAX_INFLIGHT))
    return create_app(token=token or None, timeout=timeout, max_inflight=inflight)


__all__ = ["app_from_environment", "create_app"]
