"""The HTTP and WebSocket API (FastAPI).

Versioned under ``/v1``; OpenAPI at ``/openapi.json``, interactive docs at ``/docs``; Prometheus
metrics at ``/metrics``; ``/v1/health``.

Each worker process keeps its own least-recently-used caches (:data:`ROBOT_CACHE` robots,
:data:`PROBLEM_CACHE` documents read as problems) beside the library's compiled-problem cache
(:mod:`optimizer.optimize.solvers.cache`: problems of one structure share their compiled solvers,
and each
request is solved for its own document's target and directions). No request depends on state
another request left, so replicas scale behind any HTTP load balancer.

Limits: the body (:mod:`~optimizer.app.service.guard`), a wall time per request (504 and
``status: "timeout"`` past it; the work itself stops at its next start or step, so its slot is
freed), :data:`MAX_INFLIGHT` solves and resolver sessions at once per worker (503 with
``Retry-After`` beyond; ``/v1/health`` says ``busy`` with 503 then). With a token configured,
every route but ``/v1/health`` needs ``Authorization: Bearer <token>`` (401 otherwise). No
CORS.
"""

from __future__ import annotations

import asyncio
import json
import os
import threading
from collections.abc import Callable

import numpy as np
from fastapi import FastAPI, HTTPException, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, PlainTextResponse
from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, generate_latest

from optimizer import DynmanipError, InputError, ModelError, Problem, SingularError
from optimizer.caching import LRU
from optimizer.dynamics.weighting import weighting_of
from optimizer.io.plain import plain
from optimizer.io.schema import DesignDoc, ProblemDoc
from optimizer.model.bridge import cache_root
from optimizer.model.gate import check_model
from optimizer.model.loader import contacts_from
from optimizer.optimize.solvers.cache import problem_cache
from problems import load_robot

from ..robots import describe, find_robot, robot_names
from .guard import Guard
from .models import (
    DesignOut,
    Health,
    MetricsOut,
    MetricsRequest,
    OptimizeRequest,
    ResultOut,
    RobotOut,
    TrackRequest,
)
from .session import resolver_session

#: Cache sizes per worker process (least recently used entries are dropped).
ROBOT_CACHE, PROBLEM_CACHE = 16, 32
#: Solves and resolver sessions running at once per worker; more answer 503 with Retry-After.
MAX_INFLIGHT = 4
#: Default wall-time limit of a request, in seconds.
REQUEST_TIMEOUT = 60.0
VERSION = "1"
#: The error statuses every route may answer, as the OpenAPI document lists them.
ERRORS = {
    400: {"description": "A request the server cannot read"},
    401: {"description": "The bearer token is missing or wrong"},
    413: {"description": "The body exceeds 1 MiB"},
    422: {"description": "A field is missing or wrong; the message names it"},
    503: {"description": "Every solve slot of this worker is taken (Retry-After)"},
    504: {"description": "The request ran over its time limit"},
}


def unprocessable(message: str) -> list[dict]:
    """A 422 body in FastAPI's own shape.

    ``detail`` a list of ``loc``/``msg``/``type``, the field taken from the message's ``field: ...``
    prefix.
    """
    field, _, rest = message.partition(": ")
    loc = ["body", field] if rest and " " not in field else ["body"]
    return [{"loc": loc, "msg": message, "type": "value_error"}]


def _registry() -> tuple[CollectorRegistry, CollectorRegistry | None]:
    """``(exposed, owned)``.

    With ``PROMETHEUS_MULTIPROC_DIR`` (set by ``dynmanip serve``) every worker's counters are summed
    at each scrape; else this process's own registry.
    """
    if os.environ.get("PROMETHEUS_MULTIPROC_DIR"):
        from prometheus_client import multiprocess

        exposed = CollectorRegistry()
        multiprocess.MultiProcessCollector(exposed)
        return exposed, None
    owned = CollectorRegistry()
    return owned, owned


def create_app(
    token: str | None = None,
    timeout: float = REQUEST_TIMEOUT,
    max_inflight: int = MAX_INFLIGHT,
) -> FastAPI:
    """The service's ASGI application."""
    exposed, owned = _registry()
    requests = Counter("dynmanip_requests", "Requests", ["path", "code"], registry=owned)
    latency = Histogram("dynmanip_latency_seconds", "Latency", ["path"], registry=owned)
    caches = Counter("dynmanip_cache", "Cache lookups", ["cache", "outcome"], registry=owned)
    statuses = Counter("dynmanip_solver_status", "Solver statuses", ["status"], registry=owned)
    refused = Counter("dynmanip_refused", "Requests refused at the door", ["code"], registry=owned)
    sessions = Counter("dynmanip_resolver_sessions", "Resolver sessions opened", registry=owned)
    compiled = Gauge(
        "dynmanip_compiled_cache", "Compiled-problem cache lookups (this worker's, summed)",
        ["cache", "outcome"], registry=owned, multiprocess_mode="livesum",
    )  # fmt: skip
    def counted(name: str):
        return lambda hit: caches.labels(cache=name, outcome="hit" if hit else "miss").inc()

    robots = LRU(ROBOT_CACHE, on_lookup=counted("robots"))
    documents = LRU(PROBLEM_CACHE, on_lookup=counted("documents"))
    inflight = {"solves": 0}  # solves and sessions in this worker (touched on the event loop)
    app = FastAPI(
        title="dynmanip",
        version=VERSION,
        description="Dynamic manipulability (Azad, Babič, Mistry 2019): ellipsoids, metrics, "
        "configuration optimisation and real-time redundancy resolution.",
        responses=ERRORS,
    )

    def observe(path: str, code: str, seconds: float) -> None:
        latency.labels(path=path).observe(seconds)
        requests.labels(path=path, code=code).inc()

    app.add_middleware(
        Guard, token=token, observe=observe, refused=lambda code: refused.labels(code=code).inc()
    )

    def robot(name: str):
        """A ready robot or one of example-robot-data's, by name (cached)."""
        try:
            return robots.get(name, lambda: find_robot(name))
        except ModelError as error:
            raise HTTPException(422, unprocessable(str(error))) from None

    def loader(entry):
        found = robot(entry) if isinstance(entry, str) else load_robot(entry)
        return within_time(found)

    def within_time(found):
        """``found``, when a first build of its NLP fits in the request's time (ModelError)."""
        if not (cache_root() / found.model_key).is_dir():  # built before: nothing to estimate
            check_model(found.model, nlp=True, seconds=timeout, name=found.name)
        return found

    def problem(doc: ProblemDoc) -> Problem:
        """The document's problem (a value: documents read before are kept).

        Its compiled solvers come from the library's cache, shared by every problem of its
        structure.
        """
        data = doc.model_dump(exclude_none=True)
        key = json.dumps(data, sort_keys=True)
        return documents.get(key, lambda: Problem.from_dict(data, loader))

    def count_compiled() -> None:
        cache = problem_cache()
        compiled.labels(cache="problems", outcome="hit").set(cache.hits)
        compiled.labels(cache="problems", outcome="miss").set(cache.misses)

    @app.exception_handler(RequestValidationError)
    async def invalid_request(request: Request, error: RequestValidationError):
        """422 naming each field and what is wrong.

        Never echoing the input back: it may hold NaN, which strict JSON cannot carry.
        """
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

    def take_slot() -> None:
        if inflight["solves"] >= max_inflight:
            raise HTTPException(503, "the service is busy", headers={"Retry-After": "1"})
        inflight["solves"] += 1

    def free_slot(*_) -> None:
        inflight["solves"] -= 1

    async def solve(call: Callable[[threading.Event], object]):
        """Run a blocking solve within the limits.

        503 when ``max_inflight`` are running, 504 past the time limit, at which the solve's
        ``cancel`` event is set: it stops at its next start or step, and its slot is free once it
        has.
        """
        take_slot()
        cancel = threading.Event()
        task = asyncio.ensure_future(asyncio.to_thread(call, cancel))

        def finished(done: asyncio.Future) -> None:
            free_slot()
            if not done.cancelled():
                done.exception()  # retrieved: a timed-out solve raises CancelledError

        task.add_done_callback(finished)
        try:
            return await asyncio.wait_for(asyncio.shield(task), timeout)
        except TimeoutError:
            cancel.set()
            statuses.labels(status="timeout").inc()
            return JSONResponse(
                {"status": "timeout", "detail": f"the request ran over {timeout:g} s"}, 504
            )

    @app.get("/v1/health", response_model=Health, responses={503: {"model": Health}})
    def health():
        if inflight["solves"] >= max_inflight:
            return JSONResponse({"status": "busy", "version": VERSION}, 503)
        return {"status": "ok", "version": VERSION}

    @app.get("/v1/robots", response_model=list[str])
    def list_robots() -> list[str]:
        return robot_names(every=True)

    @app.get("/v1/robots/{name}", response_model=RobotOut)
    def describe_robot(name: str) -> dict:
        return describe(name, robot(name))

    @app.post("/v1/metrics", response_model=MetricsOut)
    async def metrics(body: MetricsRequest):
        from optimizer.dynamics.report import metrics_report

        weighting = weighting_of(body.weighting)

        def run(cancel):
            r = robot(body.robot)
            if body.contacts is not None:
                r = r.with_contacts(contacts_from(body.contacts))
            point = r.point(body.point.frame, body.point.axes)
            report = metrics_report(r, point, body.q, body.v, weighting, body.direction,
                                    body.polytope)  # fmt: skip
            return plain(report)

        return await solve(run)

    @app.post("/v1/optimize", response_model=ResultOut)
    async def optimize(body: OptimizeRequest):
        from optimizer import optimize_configuration

        def run(cancel):
            p = problem(body.problem)  # in the worker thread: building takes a while
            directions = None if body.directions is None else np.array(body.directions).T
            out = optimize_configuration(
                p, body.starts, body.seed, body.target, directions, screen=body.screen,
                cancel=cancel,
            )  # fmt: skip
            statuses.labels(status=out.status.split(":")[0]).inc()
            count_compiled()
            return out.to_dict()

        return await solve(run)

    @app.post("/v1/track", response_model=list[ResultOut])
    async def track_path(body: TrackRequest):
        from optimizer import track

        def run(cancel):
            # Each step takes the document's own target or direction where the request has none.
            p = problem(body.problem)
            path = track(p, body.targets, body.directions, starts=body.starts, cancel=cancel)
            for r in path:
                statuses.labels(status=r.status.split(":")[0]).inc()
            count_compiled()
            return [r.to_dict() for r in path]

        return await solve(run)

    @app.post("/v1/design", response_model=DesignOut)
    async def design(body: DesignDoc):
        from optimizer.design import optimize_design
        from optimizer.design.document import read_design

        def run(cancel):
            spec = read_design(body.model_dump(exclude_none=True), loader)
            out = optimize_design(spec.design, spec.tasks, spec.objective, spec.starts, spec.seed,
                                  cancel=cancel)  # fmt: skip
            statuses.labels(status=out.status.split(":")[0]).inc()
            return out.to_dict()

        return await solve(run)

    @app.get("/metrics", response_class=PlainTextResponse)
    def prometheus() -> str:
        return generate_latest(exposed).decode()

    resolver_session(app, problem, timeout, take_slot, free_slot, sessions)
    return app


def app_from_environment() -> FastAPI:
    """The app ``dynmanip serve`` runs in each worker.

    The token its parent read once (``DYNMANIP_TOKEN``), the limits from
    ``DYNMANIP_REQUEST_TIMEOUT`` (s) and ``DYNMANIP_MAX_INFLIGHT``.
    """
    token = os.environ.get("DYNMANIP_TOKEN") or None
    timeout = float(os.environ.get("DYNMANIP_REQUEST_TIMEOUT", REQUEST_TIMEOUT))
    inflight = int(os.environ.get("DYNMANIP_MAX_INFLIGHT", MAX_INFLIGHT))
    return create_app(token=token, timeout=timeout, max_inflight=inflight)


__all__ = ["app_from_environment", "create_app"]
