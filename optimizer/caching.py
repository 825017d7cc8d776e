"""The library's own caches: small, thread-safe, least-recently-used, bounded in count.

Every cache of compiled or symbolic work the library keeps (symbolic models, one-call report
functions, compiled problems) is one of these, owned by the module that fills it, never by a
user's object. Each value is built once: concurrent callers asking for a missing key wait for
the one build instead of starting their own."""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from concurrent.futures import Future
from typing import Generic, TypeVar

from .exceptions import InputError

__all__ = ["LRU", "cache_size"]

V = TypeVar("V")


def cache_size(variable: str, default: int) -> int:
    """The size set by the environment variable ``variable`` (a whole number ≥ 1), else
    ``default``."""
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


class LRU(Generic[V]):
    """``LRU(size)``: at most ``size`` values, the least recently used dropped first.

    ``get(key, build)`` returns the value of ``key``, calling ``build()`` (outside the lock) when
    it is missing; a build that raises leaves nothing behind, and the error reaches every caller
    waiting for it. ``on_evict(value)``, when given, is called for each value dropped."""

    def __init__(self, size: int, on_evict: Callable[[V], None] | None = None) -> None:
        self.size = size
        self._items: OrderedDict[Hashable, V] = OrderedDict()
        self._building: dict[Hashable, Future] = {}
        self._lock = threading.Lock()
        self._on_evict = on_evict
        self.hits = self.misses = 0

    def get(self, key: Hashable, build: Callable[[], V]) -> V:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                self.hits += 1
                return self._items[key]
            pending = self._building.get(key)
            if pending is None:
                self.misses += 1
                pending = self._building[key] = Future()
                owner = True
            else:
                owner = False
        if not owner:
            return pending.result()
        try:
            value = build()
        except BaseException as error:
            with self._lock:
                del self._building[key]
            pending.set_exception(error)
            raise
        evicted = []
        with self._lock:
            del self._building[key]
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                evicted.append(self._items.popitem(last=False)[1])
        pending.set_result(value)
        if self._on_evict is not None:
            for old in evicted:
                self._on_evict(old)
        return value

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)

    def clear(self) -> None:
        with self._lock:
            dropped = list(self._items.values())
            self._items.clear()
        if self._on_evict is not None:
            for old in dropped:
                self._on_evict(old)
