"""The service's door.

A plain ASGI layer in front of every route (Starlette's ``BaseHTTPMiddleware`` costs a task and a
stream per request).

- **The body limit**: a declared ``Content-Length`` over :data:`MAX_BODY_BYTES` is refused at once,
  and the bytes of a body sent without one (``Transfer-Encoding: chunked``) are counted as they
  arrive: past the limit the request is answered 413 and nothing more is read.
- **The token**: with one configured, every HTTP route but ``/v1/health`` (the interactive docs
  and the OpenAPI document included) and every WebSocket needs ``Authorization: Bearer <token>``
  (the scheme in any case); otherwise 401, for a WebSocket too (an HTTP denial response before
  the handshake).
- **Counts**: latency and responses per route, and the 413s and 401s refused here.
"""

from __future__ import annotations

import hmac
import json
import time

#: Requests larger than this are refused (413).
MAX_BODY_BYTES = 1024 * 1024
#: What a route that needs no token is.
OPEN_PATHS = ("/v1/health",)

__all__ = ["MAX_BODY_BYTES", "Guard", "bearer_ok"]


def bearer_ok(header: str, token: str) -> bool:
    """Whether an ``Authorization`` header carries ``token`` as a bearer token.

    The scheme is case-insensitive, the token compared in constant time.
    """
    scheme, _, given = header.strip().partition(" ")
    return scheme.lower() == "bearer" and hmac.compare_digest(
        given.strip().encode(), token.encode()
    )


def _replay(body: bytes, receive):
    """A ``receive`` that gives ``body`` first, then what the client sends next."""
    given = {"done": False}

    async def again():
        if not given["done"]:
            given["done"] = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return again


async def _json(send, status: int, body: dict, headers=()) -> None:
    payload = json.dumps(body).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(payload)).encode()),
                *headers,
            ],
        }
    )
    await send({"type": "http.response.body", "body": payload})


class Guard:
    """The ASGI layer of the module docstring around ``inner``.

    ``observe(path, code, seconds)`` and ``refused(reason)`` count what passes and what is refused.
    """

    def __init__(self, inner, token: str | None, observe, refused) -> None:
        self.inner, self.token = inner, token
        self.observe, self.refused = observe, refused

    def _authorised(self, scope) -> bool:
        if self.token is None or scope.get("path") in OPEN_PATHS:
            return True
        header = dict(scope.get("headers", [])).get(b"authorization", b"").decode("latin-1")
        return bearer_ok(header, self.token)

    async def __call__(self, scope, receive, send) -> None:
        """The ASGI entry point: refuse or pass the request on to the inner app."""
        kind = scope["type"]
        if kind == "websocket":
            if not self._authorised(scope):
                self.refused("401")
                await self._deny_websocket(scope, send)
                return
            await self.inner(scope, receive, send)
            return
        if kind != "http":
            await self.inner(scope, receive, send)
            return
        t0, status = time.perf_counter(), {"code": 500}
        try:
            if not self._authorised(scope):
                self.refused("401")
                status["code"] = 401
                await _json(send, 401, {"detail": "give Authorization: Bearer <token>"},
                            [(b"www-authenticate", b"Bearer")])  # fmt: skip
                return
            length = dict(scope["headers"]).get(b"content-length")
            if length is not None and (not length.isdigit() or int(length) > MAX_BODY_BYTES):
                await self._too_large(send, status)
                return
            await self._pass(scope, receive, send, status)
        finally:
            route = scope.get("route")
            path = route.path if route is not None else "other"
            self.observe(path, str(status["code"]), time.perf_counter() - t0)

    async def _pass(self, scope, receive, send, status) -> None:
        declared = b"content-length" in dict(scope["headers"])
        if not declared:  # chunked (or no body): read it here, counting, before the app does
            body = await self._read_counted(receive)
            if body is None:
                await self._too_large(send, status)
                return
            receive = _replay(body, receive)

        async def sending(message) -> None:
            if message["type"] == "http.response.start":
                status["code"] = message["status"]
            await send(message)

        await self.inner(scope, receive, sending)

    @staticmethod
    async def _read_counted(receive) -> bytes | None:
        """The whole body, or ``None`` as soon as it passes :data:`MAX_BODY_BYTES`."""
        parts, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] != "http.request":
                break
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > MAX_BODY_BYTES:
                return None
            parts.append(chunk)
            more = message.get("more_body", False)
        return b"".join(parts)

    async def _too_large(self, send, status) -> None:
        self.refused("413")
        status["code"] = 413
        await _json(send, 413, {"detail": f"the body exceeds {MAX_BODY_BYTES} bytes"})

    async def _deny_websocket(self, scope, send) -> None:
        """401 before the handshake where the server can send an HTTP denial, else close 1008."""
        if "websocket.http.response" in scope.get("extensions", {}):
            body = json.dumps({"detail": "give Authorization: Bearer <token>"}).encode()
            await send(
                {
                    "type": "websocket.http.response.start",
                    "status": 401,
                    "headers": [
                        (b"content-type", b"application/json"),
                        (b"content-length", str(len(body)).encode()),
                    ],
                }
            )
            await send({"type": "websocket.http.response.body", "body": body})
        else:
            await send({"type": "websocket.close", "code": 1008})
