"""The progress line of a whole study on a terminal: cases done, running, failed, time left.

Quiet when stderr is not a terminal (CI, a log file): the runner then prints only its
closing line on stdout.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO


def clock(seconds: float) -> str:
    """``75.2`` -> ``1:15``, ``3725`` -> ``1:02:05``."""
    seconds = int(round(max(seconds, 0.0)))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class StudyProgress:
    """Counts of one study invocation, redrawn at most every ``interval`` seconds."""

    def __init__(self, total: int, skipped: int, slots: int, stream: TextIO | None = None,
                 interval: float = 0.5, enabled: bool | None = None):
        self.total = total
        self.skipped = skipped
        """Cases already finished before this invocation (not rerun)."""
        self.slots = max(1, slots)
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.interval = interval
        self.start = time.perf_counter()
        self.done = 0
        self.failed = 0
        self.case_seconds: list[float] = []
        self._finished_at = self.start
        self._drawn_at = -float("inf")
        self._width = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        if self.enabled:
            # Cases take seconds to minutes: tick the clock between them too.
            threading.Thread(target=self._tick, daemon=True, name="lagbench-progress").start()

    def _tick(self) -> None:
        while not self._stop.wait(1.0):
            self.draw()

    @property
    def to_run(self) -> int:
        return self.total - self.skipped

    def running(self) -> int:
        return min(self.slots, self.to_run - self.done)

    def time_left(self) -> float | None:
        """Mean case time so far times the cases left, spread over the workers; None until a
        case has finished (the first cases are all that can be known)."""
        if not self.case_seconds:
            return None
        mean = sum(self.case_seconds) / len(self.case_seconds)
        # Counted down between finishes, so the clock moves while long cases run.
        since = time.perf_counter() - self._finished_at
        return max(0.0, mean * (self.to_run - self.done) / self.slots - since)

    def finished(self, ok: bool, seconds: float) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        self._finished_at = time.perf_counter()
        if seconds == seconds:  # not NaN
            self.case_seconds.append(seconds)
        self.draw()

    def text(self) -> str:
        left = self.time_left()
        parts = [
            f"cases {self.skipped + self.done}/{self.total} done"
            + (f" ({self.skipped} earlier)" if self.skipped else ""),
            f"{self.running()} running",
            f"{self.failed} failed",
            f"elapsed {clock(time.perf_counter() - self.start)}",
            f"left ~{clock(left)}" if left is not None else "left ?",
        ]
        return ", ".join(parts)

    def draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        with self._lock:
            now = time.perf_counter()
            if force or now - self._drawn_at >= self.interval:
                text = self.text()
                self.stream.write("\r" + text.ljust(self._width))
                self.stream.flush()
                self._width = len(text)
                self._drawn_at = now

    def close(self) -> None:
        self._stop.set()
        if self.enabled:
            self.draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
