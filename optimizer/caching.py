"""The library's own caches.

Small, thread-safe, least-recently-used, bounded in count and, where a value says what it weighs, in
memory.

Every cache of compiled or symbolic work the library keeps (symbolic models, one-call report
functions, compiled problems) is one of these, owned by the module that fills it, never by a
user's object. Each value is built once: concurrent callers asking for a missing key wait for
the one build instead of starting their own. Dropped values give their memory back to the
system (glibc's ``malloc_trim``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from concurrent.futures import Future
from typing import Generic, TypeVar

from .exceptions import InputError

__all__ = ["LRU", "cache_size", "release_memory", "resident_bytes"]

V = TypeVar("V")


def cache_size(variable: str, default: int) -> int:
    """The size in the environment variable ``variable`` (a whole number ≥ 1), else ``default``."""
    text = os.environ.get(variable)
    if text is None:
        return default
    try:
        size = int(text)
    except ValueError:
        size = 0
    if size < 1:
        raise InputError(f"{variable}: give a whole number of entries ≥ 1, got {text!r}")
    return size


def resident_bytes() -> int:
    """This process's resident memory (Linux ``/proc/self/statm``; 0 where it cannot be read)."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def release_memory() -> None:
    """Give freed heap memory back to the system (glibc keeps it otherwise)."""
    name = ctypes.util.find_library("c")
    try:
        ctypes.CDLL(name).malloc_trim(0)
    except (OSError, AttributeError, TypeError):
        pass


class LRU(Generic[V]):
    """``LRU(size)``: at most ``size`` values, the least recently used dropped first.

    ``get(key, build)`` returns the value of ``key``, calling ``build()`` (outside the lock) when
    it is missing; a build that raises leaves nothing behind, and the error reaches every caller
    waiting for it. With ``max_bytes``, ``weigh(value)`` says what a value holds in memory and
    the least recently used values are dropped while the total is over ``max_bytes`` (the value
    used last is always kept); values may grow after they are stored (call :meth:`trim`).
    ``on_evict(value)``, when given, is called for each value dropped, and ``on_lookup(hit)`` at
    each :meth:`get` (``hit`` false for the call that builds).
    """

    def __init__(
        self,
        size: int,
        on_evict: Callable[[V], None] | None = None,
        max_bytes: int | None = None,
        weigh: Callable[[V], int] | None = None,
        on_lookup: Callable[[bool], None] | None = None,
    ) -> None:
        self.size, self.max_bytes, self._weigh = size, max_bytes, weigh
        self._items: OrderedDict[Hashable, V] = OrderedDict()
        self._building: dict[Hashable, Future] = {}
        self._lock = threading.Lock()
        self._on_evict = on_evict
        self._on_lookup = on_lookup
        self.hits = self.misses = 0

    def get(self, key: Hashable, build: Callable[[], V]) -> V:
        """The value of ``key``, built by ``build()`` once when missing.

        Concurrent callers of a missing key wait for the one build.
        """
        with self._lock:
            found = key in self._items
            if found:
                self._items.move_to_end(key)
                self.hits += 1
                value = self._items[key]
            else:
                pending = self._building.get(key)
                owner = pending is None
                if owner:
                    self.misses += 1
                    pending = self._building[key] = Future()
        if self._on_lookup is not None:
            self._on_lookup(found or not owner)
        if found:
            return value
        if not owner:
            return pending.result()
        try:
            value = build()
        except BaseException as error:
            with self._lock:
                del self._building[key]
            pending.set_exception(error)
            raise
        with self._lock:
            del self._building[key]
            self._items[key] = value
            self._items.move_to_end(key)
        pending.set_result(value)
        self.trim()
        return value

    def bytes(self) -> int:
        """What the values weigh in all (0 without ``weigh``)."""
        if self._weigh is None:
            return 0
        with self._lock:
            values = list(self._items.values())
        return sum(self._weigh(v) for v in values)

    def trim(self) -> None:
        """Drop the least recently used values until the bounds hold."""
        evicted = []
        with self._lock:
            while len(self._items) > self.size:
                evicted.append(self._items.popitem(last=False)[1])
            if self.max_bytes is not None and self._weigh is not None:
                total = sum(self._weigh(v) for v in self._items.values())
                while total > self.max_bytes and len(self._items) > 1:
                    old = self._items.popitem(last=False)[1]
                    total -= self._weigh(old)
                    evicted.append(old)
        for old in evicted:
            if self._on_evict is not None:
                self._on_evict(old)
        if evicted:
            del old, evicted
            release_memory()

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)

    def clear(self) -> None:
        """Drop every value and give its memory back."""
        with self._lock:
            dropped = list(self._items.values())
            self._items.clear()
        if self._on_evict is not None:
            for old in dropped:
                self._on_evict(old)
