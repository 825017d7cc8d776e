"""Where a sweep's points run: a local process pool or a Dask cluster, each safe under faults.

The pool's workers ignore SIGINT (Ctrl-C reaches the parent, which stops them) and die with their
parent (``PR_SET_PDEATHSIG``), so no worker outlives a sweep. On Dask, every result is stored and
released as soon as it arrives, so a worker that dies later costs only its unfinished points; a bad
or unreachable scheduler, or one without workers, is an error within seconds.
"""

from __future__ import annotations

import concurrent.futures
import ctypes
import multiprocessing
import os
import re
import signal
from collections.abc import Callable, Sequence

from ..exceptions import SweepError

#: Seconds to wait for a Dask scheduler to answer, and for it to have a worker.
CONNECT_TIMEOUT = 5.0
_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|inproc|ucx)://[\w.\-\[\]:]+(:\d{1,5})?$")
_PR_SET_PDEATHSIG = 1


def _worker_init() -> None:
    """In each pool worker: ignore Ctrl-C (the parent handles it) and die with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() == 1:  # the parent died before prctl took effect
        os._exit(1)


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def run_on_pool(
    compute: Callable,
    data: dict,
    points: Sequence[dict],
    todo: Sequence[int],
    store: Callable[[int, dict], None],
    workers: int | None,
) -> None:
    """Compute ``points[i]`` for ``i`` in ``todo`` on a fork process pool.

    Storing each result as it arrives. SIGINT or SIGTERM terminates the workers at once and raises
    KeyboardInterrupt.
    """
    # fork (not spawn): user scripts need no __main__ guard; workers inherit the imports.
    context = multiprocessing.get_context("fork")
    pool = concurrent.futures.ProcessPoolExecutor(
        workers, mp_context=context, initializer=_worker_init
    )
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        futures = {pool.submit(compute, data, points[i]): i for i in todo}
        for future in concurrent.futures.as_completed(futures):
            store(futures[future], future.result())
    except BaseException:
        for process in list(getattr(pool, "_processes", {}).values()):
            process.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
    pool.shutdown(wait=True)


def _client(scheduler):
    """A connected ``distributed.Client`` with at least one worker, and whether we own it."""
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    if not isinstance(scheduler, str) or not _ADDRESS.match(scheduler):
        raise SweepError(
            f"scheduler: give a Dask scheduler address such as tcp://127.0.0.1:8786, got "
            f"{scheduler!r}"
        )
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as error:
        raise SweepError(
            f"scheduler: cannot reach the Dask scheduler at {scheduler} within "
            f"{CONNECT_TIMEOUT:g} s ({type(error).__name__}): is it running?"
        ) from None
    return client, True


def run_on_dask(
    compute: Callable,
    data: dict,
    points: Sequence[dict],
    todo: Sequence[int],
    store: Callable[[int, dict], None],
    scheduler,
) -> None:
    """Compute the points on a Dask cluster.

    An address or a ``Client``, storing and releasing each result as it arrives; a client made here
    is closed at the end.
    """
    from distributed import as_completed

    client, owned = _client(scheduler)
    try:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
        except TimeoutError:
            raise SweepError(
                f"scheduler: the Dask cluster has no workers (none joined within "
                f"{CONNECT_TIMEOUT:g} s): start some with dask worker ADDRESS"
            ) from None
        futures = {client.submit(compute, data, points[i], pure=False): i for i in todo}
        for future in as_completed(list(futures)):
            store(futures[future], future.result())
            future.release()  # stored: a worker that dies later does not recompute it
    finally:
        if owned:
            client.close()
