"""The real-time resolver over a WebSocket (``/v1/resolve``).

A :class:`ResolveStart` first, then one :class:`ResolveTick` per control tick, each answered by a
:class:`TickOut`.

A session holds one of its worker's solve slots for its lifetime, and its resolver's build
(compiling the tick, on first use of a structure) counts against the request time limit. Every
message that cannot be served is answered ``{"error": ...}`` and the socket closed with a code:
1003 for a frame that is not JSON text (binary, unparsable, nested too deep), 1008 for a message
the schema or the library refuses (an unknown robot, a bad problem), 1013 when every slot is
taken or the build ran over its time, 1011 for anything else (one line, never a traceback).
"""

from __future__ import annotations

import asyncio
import json
import logging

from fastapi import FastAPI, HTTPException, WebSocket, WebSocketDisconnect
from pydantic import ValidationError

from optimizer import DynmanipError, Resolver

from .models import ResolveStart, ResolveTick, TickOut

__all__ = ["resolver_session"]

_log = logging.getLogger("dynmanip.service")
#: Close codes (RFC 6455).
UNSUPPORTED, POLICY, TRY_LATER, INTERNAL = 1003, 1008, 1013, 1011


class _RefusedError(Exception):
    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code


async def _message(socket: WebSocket) -> dict:
    """The next message as a JSON object, or :class:`_RefusedError`."""
    message = await socket.receive()
    if message["type"] == "websocket.disconnect":
        raise WebSocketDisconnect(message.get("code", 1000))
    text = message.get("text")
    if text is None:
        raise _RefusedError(UNSUPPORTED, "give JSON text frames, not binary ones")
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        raise _RefusedError(
            UNSUPPORTED, "a message is not valid JSON (or nests too deep)"
        ) from None
    if not isinstance(data, dict):
        raise _RefusedError(UNSUPPORTED, "a message is a JSON object")
    return data


def resolver_session(app: FastAPI, problem, timeout: float, take_slot, free_slot, sessions):
    """Add ``/v1/resolve`` to ``app``.

    ``problem(doc)`` reads a document, ``take_slot`` / ``free_slot`` hold a solve slot, ``sessions``
    counts the sessions opened.
    """

    @app.websocket("/v1/resolve")
    async def resolve(socket: WebSocket):
        await socket.accept()
        held = False
        try:
            try:
                take_slot()
            except HTTPException:
                raise _RefusedError(TRY_LATER, "the service is busy: try again later") from None
            held = True
            sessions.inc()
            start = ResolveStart.model_validate(await _message(socket))

            def build():
                p = problem(start.problem)  # its own document's target and direction
                return Resolver(p, velocity_limits=start.velocity_limits, dt=start.dt)

            task = asyncio.ensure_future(asyncio.to_thread(build))
            try:
                resolver = await asyncio.wait_for(asyncio.shield(task), timeout)
            except TimeoutError:
                # A build cannot be stopped half-way: it keeps the slot until it ends, and what
                # it built is cached for the next session of that structure.
                held = False
                task.add_done_callback(_release(free_slot))
                raise _RefusedError(
                    TRY_LATER, f"the resolver's build ran over {timeout:g} s"
                ) from None
            await socket.send_json({"ready": True, "q": resolver.q.tolist()})
            while True:
                tick = ResolveTick.model_validate(await _message(socket))
                out = resolver.step(tick.target, tick.q, tick.direction)
                torques = None if out.torques is None else out.torques.T.tolist()
                answer = TickOut(q=out.q.tolist(), value=out.value, task_error=out.task_error,
                                 status=out.status, torques=torques)  # fmt: skip
                await socket.send_json(answer.model_dump())
        except WebSocketDisconnect:
            return
        except _RefusedError as error:
            await _close(socket, error.code, str(error))
        except HTTPException as error:
            await _close(socket, POLICY, json.dumps(error.detail)[:2000])
        except (ValidationError, DynmanipError, ValueError) as error:
            await _close(socket, POLICY, str(error))
        except Exception as error:  # a bug: one line in the log and to the client
            _log.error("resolver session failed: %s: %s", type(error).__name__, error)
            await _close(socket, INTERNAL, f"internal error: {type(error).__name__}")
        finally:
            if held:
                free_slot()


def _release(free_slot):
    """A done-callback that frees the slot of a build that ran over (its error is dropped)."""

    def done(task: asyncio.Future) -> None:
        if not task.cancelled():
            task.exception()  # retrieved: a late build's error has no one to go to
        free_slot()

    return done


async def _close(socket: WebSocket, code: int, message: str) -> None:
    try:
        await socket.send_json({"error": message[:2000]})
        await socket.close(code=code)
    except (WebSocketDisconnect, RuntimeError):
        pass  # the client has gone
