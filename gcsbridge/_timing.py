"""A small recorder of time and counts per named stage, kept outside the algorithms' loops.

An algorithm's driver reads like its pseudocode when the bookkeeping lives elsewhere::

    clock = StageClock()
    with clock("rrt"):            # Algorithm 2: the time goes to stage "rrt", and its count goes up by one
        path = connect(...)
    clock.seconds("rrt"), clock.count("rrt"), clock.elapsed()

A stage may be entered many times (the seconds add up) and stages may nest (each accumulates its own wall
time). The clock measures wall time with :func:`time.perf_counter`.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

__all__ = ["StageClock"]


class StageClock:
    """Accumulated wall seconds and entry counts per stage name, and the time since construction."""

    def __init__(self) -> None:
        self._t0 = time.perf_counter()
        self._seconds: dict[str, float] = {}
        self._counts: dict[str, int] = {}

    @contextlib.contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        t = time.perf_counter()
        try:
            yield
        finally:
            self._seconds[stage] = self._seconds.get(stage, 0.0) + (time.perf_counter() - t)
            self._counts[stage] = self._counts.get(stage, 0) + 1

    def add(self, stage: str, seconds: float = 0.0, count: int = 1) -> None:
        """Add time measured elsewhere (e.g. by a worker) to a stage."""
        self._seconds[stage] = self._seconds.get(stage, 0.0) + float(seconds)
        self._counts[stage] = self._counts.get(stage, 0) + int(count)

    def seconds(self, stage: str) -> float:
        """Total wall seconds spent in ``stage`` (0 if never entered)."""
        return self._seconds.get(stage, 0.0)

    def count(self, stage: str) -> int:
        """How many times ``stage`` was entered (or added to)."""
        return self._counts.get(stage, 0)

    def elapsed(self) -> float:
        """Wall seconds since the clock was made."""
        return time.perf_counter() - self._t0

    def __repr__(self) -> str:
        stages = ", ".join(f"{k}={v:.3g}s×{self._counts[k]}" for k, v in self._seconds.items())
        return f"StageClock(elapsed={self.elapsed():.3g}s{', ' + stages if stages else ''})"
