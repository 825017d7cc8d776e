"""A Python client of the service.

The library's calls, run remotely, returning the library's own types (:class:`~optimizer.Ellipsoid`,
:class:`~optimizer.Result`, :class:`~optimizer.Tick`).

    client = Client("http://127.0.0.1:8750")
    result = client.optimize_configuration(example2("d1"))       # a Problem or its document
    with client.resolver(panda_problem()) as resolver:
        tick = resolver.step(target)
"""

from __future__ import annotations

import json

import httpx
import numpy as np

from optimizer import DynmanipError, Ellipsoid, LocalOptimum, Problem, Result, Tick
from optimizer.optimize.problem.parameters import Parameters
from optimizer.optimize.problem.result import StartFailure, Status


class ServiceError(DynmanipError):
    """The service answered with an error (its message and HTTP status)."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(f"{status}: {message}")
        self.status = status


def _document(problem) -> dict:
    return problem.to_dict() if isinstance(problem, Problem) else dict(problem)


def _result(data: dict) -> Result:
    given = data.get("parameters")
    parameters = None
    if given is not None:
        rows = given["directions"]
        directions = np.array(rows, dtype=float).T if rows else np.zeros((0, 0))
        parameters = Parameters(np.array(given["target"], dtype=float), directions)
    return Result(
        status=Status(data["status"]),
        message=data["message"],
        q=np.array(data["q"]),
        value=data["value"],
        metrics=data["metrics"],
        iterations=data["iterations"],
        wall_time=data["wall_time"],
        optima=[LocalOptimum(np.array(o["q"]), o["value"]) for o in data["optima"]],
        starts=data["starts"],
        converged=data["converged"],
        constraint_violation=data["constraint_violation"],
        residuals=data["residuals"],
        warnings=[
            StartFailure(-1, why) for why, n in data["failed_starts"].items() for _ in range(n)
        ],
        parameters=parameters,
        rejections=tuple(data.get("rejections", ())),
    )


class Client:
    """``Client(url, token=None)``: the service at ``url`` (bearer ``token`` if it needs one)."""

    def __init__(self, url: str, token: str | None = None, timeout: float = 120.0) -> None:
        self.url = url.rstrip("/")
        self.token = token
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self._http = httpx.Client(base_url=self.url, headers=headers, timeout=timeout)

    def close(self) -> None:
        """Close the HTTP connection."""
        self._http.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _call(self, method: str, path: str, body: dict | None = None):
        response = self._http.request(method, path, json=body)
        if response.status_code >= 400:
            try:
                detail = response.json().get("detail", response.text)
            except ValueError:
                detail = response.text
            if isinstance(detail, list):  # validation errors: say each field's message
                detail = "; ".join(str(d.get("msg", d)) for d in detail)
            raise ServiceError(json.dumps(detail) if not isinstance(detail, str) else detail,
                               response.status_code)  # fmt: skip
        return response.json()

    def health(self) -> dict:
        """``/v1/health``: status, version, free solve slots."""
        return self._call("GET", "/v1/health")

    def robots(self) -> list[str]:
        """``/v1/robots``: the robot names the service accepts."""
        return self._call("GET", "/v1/robots")

    def robot(self, name: str) -> dict:
        """``/v1/robots/{name}``: a robot's joints, frames and torque limits."""
        return self._call("GET", f"/v1/robots/{name}")

    def metrics(self, robot: str, frame: str, axes: str, q, **options) -> dict:
        """The raw metrics report (see the service's ``/v1/metrics``)."""
        body = {"robot": robot, "point": {"frame": frame, "axes": axes}, "q": list(map(float, q))}
        for key, value in options.items():
            if value is not None:
                body[key] = value if isinstance(value, dict | bool) else list(map(float, value))
        return self._call("POST", "/v1/metrics", body)

    def dynamic_manipulability(self, robot: str, frame: str, axes: str, q, v=None,
                               weighting: dict | None = None) -> Ellipsoid:  # fmt: skip
        """The ellipsoid (``weighting`` as in a problem document, default eq 18)."""
        data = self.metrics(robot, frame, axes, q, v=v, weighting=weighting)
        return Ellipsoid(center=np.array(data["center"]), A=np.array(data["A"]))

    def optimize_configuration(self, problem, starts: int = 32, seed: int = 0, target=None,
                               directions=None, screen: int = 4) -> Result:  # fmt: skip
        """:func:`~optimizer.optimize_configuration`, run by the service."""
        body = {"problem": _document(problem), "starts": starts, "seed": seed, "screen": screen}
        if target is not None:
            body["target"] = list(map(float, target))
        if directions is not None:
            body["directions"] = np.atleast_2d(directions).tolist()
        return _result(self._call("POST", "/v1/optimize", body))

    def track(self, problem, targets=None, directions=None, starts: int = 16) -> list[Result]:
        """:func:`~optimizer.track`, run by the service: one result per target."""
        body = {"problem": _document(problem), "starts": starts}
        if targets is not None:
            body["targets"] = np.atleast_2d(targets).tolist()
        if directions is not None:
            body["directions"] = np.atleast_2d(directions).tolist()
        return [_result(r) for r in self._call("POST", "/v1/track", body)]

    def resolver(self, problem, velocity_limits=None, dt: float | None = None) -> RemoteResolver:
        """A :class:`RemoteResolver` session for ``problem``."""
        return RemoteResolver(self, _document(problem), velocity_limits, dt)


class RemoteResolver:
    """A resolver session over the service's WebSocket.

    :meth:`step` as on :class:`~optimizer.Resolver`. Use it as a context manager (or call
    :meth:`close`).
    """

    def __init__(self, client: Client, document: dict, velocity_limits, dt) -> None:
        from websockets.sync.client import connect

        url = client.url.replace("http://", "ws://").replace("https://", "wss://")
        headers = {"Authorization": f"Bearer {client.token}"} if client.token else None
        self._connection = connect(url + "/v1/resolve", additional_headers=headers)
        self._socket = self._connection.__enter__()
        start = {"problem": document}
        if velocity_limits is not None:
            start["velocity_limits"] = list(map(float, velocity_limits))
        if dt is not None:
            start["dt"] = float(dt)
        try:
            answer = self._exchange(start)
        except BaseException:
            self.close()
            raise
        self.q = np.array(answer["q"])

    def _exchange(self, message: dict) -> dict:
        self._socket.send(json.dumps(message))
        answer = json.loads(self._socket.recv())
        if "error" in answer:
            raise ServiceError(answer["error"], 422)
        return answer

    def step(self, target=None, q=None, direction=None) -> Tick:
        """One tick, as :meth:`optimizer.Resolver.step`."""
        message = {}
        for key, value in (("target", target), ("q", q), ("direction", direction)):
            if value is not None:
                message[key] = list(map(float, value))
        answer = self._exchange(message)
        self.q = np.array(answer["q"])
        torques = answer.get("torques")
        return Tick(q=self.q, value=answer["value"], task_error=answer["task_error"],
                    status=answer["status"],
                    torques=None if torques is None else np.array(torques).T)  # fmt: skip

    def close(self) -> None:
        """Close the WebSocket session."""
        self._connection.__exit__(None, None, None)

    def __enter__(self) -> RemoteResolver:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
