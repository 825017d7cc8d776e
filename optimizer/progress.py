"""Progress of long work: what is being built, compiled and solved.

The library prints nothing. Each long step is reported as an :class:`Event` in two ways:

- to the ``dynmanip`` logger at ``INFO`` (add a handler to see it: ``logging.basicConfig(level=
  logging.INFO)``), from whichever thread does the work;
- to the callback of the innermost :func:`reporting` block of the calling context. A callback is
  carried into the library's own worker threads, so concurrent callers (a service's requests) each
  see only their own work.

Stages: ``"build"`` (symbolic quantities, the NLP), ``"compile"`` (CasADi's C code through the C
compiler: the first call on a problem structure, cached on disk for every later call and process),
``"solve"`` (starts of a multi-start, steps of a path), and ``"load"`` (robots).
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import logging
import signal
import threading
import time
from collections.abc import Callable, Iterator

from .exceptions import CancelledError

__all__ = ["Event", "carry", "report", "reporting"]

_log = logging.getLogger("dynmanip")


@dataclasses.dataclass(frozen=True)
class Event:
    """One step of long work.

    ``stage`` (build, compile, solve or load), a plain-words ``message``, and for countable work
    ``done`` of ``total``; ``elapsed`` is the time in seconds since the :func:`reporting` block
    began (0 without one).
    """

    stage: str
    message: str
    done: int | None = None
    total: int | None = None
    elapsed: float = 0.0


_callback: contextvars.ContextVar[tuple[Callable[[Event], None], float] | None] = (
    contextvars.ContextVar("dynmanip_progress", default=None)
)


def report(stage: str, message: str, done: int | None = None, total: int | None = None) -> None:
    """Report a step to the ``dynmanip`` logger and to the caller's callback, if any."""
    _log.info("%s", message)
    current = _callback.get()
    if current is not None:
        callback, t0 = current
        callback(Event(stage, message, done, total, time.perf_counter() - t0))


@contextlib.contextmanager
def reporting(callback: Callable[[Event], None]) -> Iterator[None]:
    """Within the block, the library's :class:`Event` objects also go to ``callback``.

    The callback is called from the thread doing the work: keep it short and thread-safe.
    """
    token = _callback.set((callback, time.perf_counter()))
    try:
        yield
    finally:
        _callback.reset(token)


def carry(function: Callable, *args) -> Callable[[], object]:
    """``function(*args)`` to run in another thread with the caller's progress callback."""
    context = contextvars.copy_context()
    return lambda: context.run(function, *args)


def check_cancel(cancel, what: str = "the work") -> None:
    """Stop once the caller's ``cancel`` event is set: the project's one cancel check.

    Every long loop (the multi-start's starts, a track's steps, a design's rounds) calls it between
    two pieces of work.

    Args:
        cancel: ``None`` or a :class:`threading.Event` (anything with ``is_set()``).
        what: the work, for the message.

    Raises:
        CancelledError: the event is set.
    """
    if cancel is not None and cancel.is_set():
        raise CancelledError(f"cancelled: the caller's time is up ({what} stopped)")


_interrupt = threading.Event()


def _note_interrupt(signum, frame) -> None:
    _interrupt.set()
    raise KeyboardInterrupt


@contextlib.contextmanager
def catching_interrupts() -> Iterator[None]:
    """Within, Ctrl-C is remembered as well as raised (the CLI runs its commands so).

    A C solver that checks for signals itself (CasADi around IPOPT) may take the
    ``KeyboardInterrupt`` and return as if it had finished; :func:`interrupted` still says it
    came. Only in the main thread (where Python runs signal handlers); the previous handler is
    restored after.

    Yields:
        Nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _interrupt.clear()
    previous = signal.signal(signal.SIGINT, _note_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def interrupted() -> bool:
    """Whether Ctrl-C came within :func:`catching_interrupts` (false outside it)."""
    return _interrupt.is_set()
