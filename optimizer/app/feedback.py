"""Progress on standard error for the command line (standard output stays strict JSON).

The library's :class:`~optimizer.progress.Event` objects are shown as a progress bar (tqdm) where
standard error is a terminal, and as plain lines otherwise: every build and compile step, and for
counted work (starts, path steps, robots) the first, the last and at most one a second, each with
the time elapsed and an estimate of the time left. ``--quiet`` silences it.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

from ..progress import Event

__all__ = ["Feedback"]

#: Seconds between two plain lines of one counted piece of work.
LINE_EVERY = 1.0


class Feedback:
    """A :func:`~optimizer.progress.reporting` callback that writes to ``stream``."""

    def __init__(self, stream: TextIO | None = None, bars: bool | None = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.bars = self.stream.isatty() if bars is None else bars
        self._lock = threading.Lock()
        self._counted: dict[str, tuple[float, float, object]] = {}  # stage: (start, last, bar)
        self._progress: dict[str, tuple[int, int]] = {}  # stage: (done, total) of its last event

    def _line(self, text: str) -> None:
        if self.bars:
            from tqdm import tqdm

            tqdm.write(f"dynmanip: {text}", file=self.stream)
        else:
            print(f"dynmanip: {text}", file=self.stream, flush=True)

    def __call__(self, event: Event) -> None:
        """Show ``event``."""
        with self._lock:
            if event.total is None or event.done is None:
                self._line(f"{event.message} [{event.elapsed:.1f} s]")
                return
            now = time.perf_counter()
            if event.done <= 1 or event.stage not in self._counted:  # a new piece of work
                self._close(event.stage)
                self._counted[event.stage] = (now, 0.0, None)
            start, last, bar = self._counted[event.stage]
            rate = (now - start) / max(event.done, 1)
            left = rate * (event.total - event.done)
            finished = event.done >= event.total
            if self.bars:
                bar = bar or self._bar(event)
                bar.n = event.done
                bar.set_postfix_str(event.message, refresh=False)
                bar.refresh()
            elif finished or event.done == 1 or now - last >= LINE_EVERY:
                tail = "" if finished or event.done <= 1 else f", about {left:.0f} s left"
                self._line(f"{event.message} [{event.elapsed:.1f} s{tail}{self._job(event, now)}]")
                last = now
            self._counted[event.stage] = (start, last, bar)
            self._progress[event.stage] = (event.done, event.total)
            if finished:
                self._close(event.stage)
                del self._counted[event.stage]
                self._progress.pop(event.stage, None)

    def _job(self, event: Event, now: float) -> str:
        """The whole job's time left, when ``event``'s work is a step of an outer counted job.

        A multi-start inside a path's step says its own time left and the path's: the outer job's
        time per step so far times the steps still to do (its current one included).
        """
        start = self._counted[event.stage][0]
        for stage, (outer_start, _, _) in self._counted.items():
            if stage == event.stage or outer_start >= start or stage not in self._progress:
                continue
            done, total = self._progress[stage]
            if done < 1 or done >= total:
                continue
            per_step = (now - outer_start) / done
            return f"; the whole job about {per_step * (total - done):.0f} s left"
        return ""

    def _bar(self, event: Event):
        from tqdm import tqdm

        names = {"solve": "starts", "path": "steps", "load": "robots"}
        return tqdm(total=event.total, desc=names.get(event.stage, event.stage), file=self.stream,
                    leave=False, dynamic_ncols=True)  # fmt: skip

    def _close(self, stage: str) -> None:
        entry = self._counted.get(stage)
        if entry is not None and entry[2] is not None:
            entry[2].close()
