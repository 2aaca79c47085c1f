"""Progress display and stage logging: what ``plan(progress=True)`` and the ``gcsbridge`` command show while
they run.

Logging
-------
Every long stage logs through a named logger, so ``logging.basicConfig(level=logging.INFO)`` (or a handler on
the ``"gcsbridge"`` logger) shows what is happening:

=========================  ===================================================================================
logger                     messages (INFO)
=========================  ===================================================================================
``gcsbridge.inflate``      start/end of the initial map; one heartbeat per region inflated (``k/n``, elapsed,
                           budget)
``gcsbridge.bridge``       start/end of GCS-Bridging; one heartbeat per candidate pair (pairs tried, regions
                           added, current component count, elapsed / budget) and per inflation batch
``gcsbridge.trajopt``      start/end of the GCS trajectory optimization (regions, edges, cost, time)
``gcsbridge.plan``         the pipeline's stage boundaries, budgets and the final status
=========================  ===================================================================================

The module loggers (``gcsbridge.iris.zo``, ``gcsbridge.gcs.trajopt``, ...) remain for details and warnings.

Live display
------------
:class:`Progress` is a small stderr renderer (no dependency): on a terminal one line redrawn in place, ``desc
[#####-----] k/n elapsed eta note``, refreshed by a ticker thread so the elapsed time moves during long steps;
on a file or pipe (CI logs, ``2> log``) a plain line every 10 % and every ``interval`` seconds. Its note is
the latest INFO message of a ``gcsbridge.*`` logger (:class:`ProgressLogHandler`), which is the heartbeat
inside long steps. We did not add tqdm or rich: the renderer is 100 lines, the heartbeat has to come from the
stages' log records anyway (tqdm would need its logging redirect, rich its own console), and non-terminal
output should be plain lines, not carriage-return redraws written to a log file.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import threading
import time
from collections.abc import Iterator
from typing import TextIO

__all__ = [
    "Progress",
    "ProgressLogHandler",
    "show_progress",
    "heartbeat",
    "STAGE_LOGGERS",
    "stage_logger",
    "hms",
]

_ACTIVE: list = []  # the displays shown by show_progress, innermost last


def heartbeat(message: str) -> None:
    """Show ``message`` as the note of the active progress display(s), if any (no logging; nearly free
    otherwise).

    For steps too fine-grained to log (an IRIS-ZO round inside one region inflation): the live line keeps
    moving.
    """
    if _ACTIVE:
        for bar in list(_ACTIVE):
            bar.heartbeat(message)

STAGE_LOGGERS = ("gcsbridge.plan", "gcsbridge.inflate", "gcsbridge.bridge", "gcsbridge.trajopt")
"""Names of the stage loggers (see the module docstring)."""


def stage_logger(stage: str) -> logging.Logger:
    """The logger of a pipeline stage: ``"plan"``, ``"inflate"``, ``"bridge"`` or ``"trajopt"``."""
    name = f"gcsbridge.{stage}"
    if name not in STAGE_LOGGERS:
        raise ValueError(
            f"stage_logger: unknown stage {stage!r}; expected one of {[s[10:] for s in STAGE_LOGGERS]}"
        )
    return logging.getLogger(name)


def hms(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss``) of a duration in seconds."""
    s = int(max(seconds, 0.0))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """A tiny progress display on ``stream`` (default stderr): ``desc [#####-----] k/n  elapsed  eta  note``.

    Parameters
    ----------
    total : int or None
        Number of steps; ``None`` (or 0 with ``indeterminate``) shows no bar, only the elapsed time and the
        note.
    desc : str
        Label in front of the bar.
    stream : text stream, optional
        Default ``sys.stderr``.
    enabled : bool
        ``False`` makes it silent (nothing is ever written).
    width : int
        Bar width in characters.
    interval : float
        Non-terminal streams: at most one line per ``interval`` seconds besides the 10 % steps (and the final
        line).
    tick : float or None
        Terminal streams: redraw every ``tick`` seconds from a daemon thread so the elapsed time moves during
        long steps (``None``: redraw only on updates).
    """

    def __init__(self, total: int | None, desc: str = "", *, stream: TextIO | None = None,
                 enabled: bool = True, width: int = 24, interval: float = 30.0,
                 tick: float | None = 1.0) -> None:
        self.total = None if total is None else max(int(total), 0)
        self.desc = desc
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.width = width
        self.interval = float(interval)
        self.n = 0
        self.note = ""
        self.t0 = time.perf_counter()
        self._last = -1e9
        self._last_frac = -1.0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._lock = threading.RLock()
        self._closed = False
        self._dirty = False
        self._stop = threading.Event()
        self._thread = None
        if enabled and self._tty and tick:
            self._thread = threading.Thread(target=self._ticker, args=(float(tick),), daemon=True)
            self._thread.start()

    # ------------------------------------------------------------------ text
    def text(self) -> str:
        """The current line (without a newline)."""
        el = time.perf_counter() - self.t0
        note = f"  {self.note}" if self.note else ""
        if not self.total:
            if self.total is None:
                return f"{self.desc} {hms(el)}{note}"
        frac = 1.0 if self.total == 0 else self.n / self.total
        fill = int(round(min(frac, 1.0) * self.width))
        eta = (
            "" if self.n == 0 or self.n >= self.total else f" eta {hms(el / self.n * (self.total - self.n))}"
        )
        bar = "#" * fill + "-" * (self.width - fill)
        return f"{self.desc} [{bar}] {self.n}/{self.total} {hms(el)}{eta}{note}"

    # ------------------------------------------------------------------ updates
    def update(self, k: int = 1, note: str | None = None) -> None:
        """Advance by ``k`` steps (and replace the note)."""
        with self._lock:
            self.n += k
            if note is not None:
                self.note = note
            self._draw()

    def heartbeat(self, note: str) -> None:
        """Replace the note without advancing (drawn at most every 0.2 s on a terminal, every ``interval`` s
        else)."""
        with self._lock:
            self.note = note
            self._draw()

    def start(self) -> None:
        """Draw the initial line (``0/n``) right away, so that something shows before the first step ends."""
        with self._lock:
            self._draw(force=True)

    def _ticker(self, tick: float) -> None:
        while not self._stop.wait(tick):
            with self._lock:
                if not self._closed:
                    self._draw(force=True)

    def _draw(self, force: bool = False) -> None:
        if not self.enabled or self._closed:
            return
        now = time.perf_counter()
        frac = 0.0 if not self.total else self.n / self.total
        done = self.total is not None and self.n >= self.total
        self._dirty = True
        if self._tty:
            if force or now - self._last >= 0.2 or done:
                self.stream.write("\r" + self.text() + "\x1b[K")
                self.stream.flush()
                self._last, self._dirty = now, False
        elif force or frac - self._last_frac >= 0.1 or now - self._last >= self.interval or (
                done and frac > self._last_frac):
            self.stream.write(self.text() + "\n")
            self.stream.flush()
            self._last, self._last_frac, self._dirty = now, frac, False

    def clear_line(self) -> None:
        """Terminal: erase the bar's line, so that other output can be written there (redrawn at the next
        tick)."""
        with self._lock:
            if self.enabled and self._tty and not self._closed:
                self.stream.write("\r\x1b[K")
                self.stream.flush()
                self._last = -1e9

    def close(self) -> None:
        """Stop the ticker; end the line (terminal), or write the last state if it is not written yet
        (others)."""
        with self._lock:
            if self._closed:
                return
            if self.enabled and self._tty:
                self.stream.write("\r" + self.text() + "\x1b[K\n")
                self.stream.flush()
            elif self.enabled and self._dirty:  # the last state was not written yet
                self.stream.write(self.text() + "\n")
                self.stream.flush()
            self._closed = True
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)


class _GuardedStdout:
    """``sys.stdout`` stand-in while a terminal progress line is shown: each write first erases the line."""

    def __init__(self, real: TextIO, bar: Progress) -> None:
        self._real, self._bar = real, bar

    def write(self, text: str) -> int:
        if text:
            self._bar.clear_line()
        return self._real.write(text)

    def __getattr__(self, name: str):
        return getattr(self._real, name)


class ProgressLogHandler(logging.Handler):
    """Forward INFO (and higher) records of the ``gcsbridge`` loggers to a :class:`Progress` as its note."""

    def __init__(self, progress: Progress, level: int = logging.INFO) -> None:
        super().__init__(level)
        self.progress = progress

    def emit(self, record: logging.LogRecord) -> None:
        try:
            name = record.name[len("gcsbridge."):] if record.name.startswith("gcsbridge.") else record.name
            msg = record.getMessage().splitlines()[0] if record.getMessage() else ""
            self.progress.heartbeat(f"{name}: {msg}"[:160])
        except Exception:  # pragma: no cover - never let the display break the computation
            self.handleError(record)


@contextlib.contextmanager
def show_progress(desc: str, total: int | None = None, *, enabled: bool = True, stream: TextIO | None = None,
                  interval: float = 10.0, tick: float | None = 1.0) -> Iterator[Progress]:
    """A :class:`Progress` whose note follows the ``gcsbridge`` loggers' INFO messages while the block runs.

    The ``gcsbridge`` logger's level is lowered to INFO for the duration (restored afterwards) and the records
    are *not* re-printed elsewhere by this function; other handlers keep their own levels. On a terminal,
    ``sys.stdout`` is wrapped so that a ``print`` first erases the progress line (no garbled lines).
    """
    bar = Progress(total, desc, stream=stream, enabled=enabled, interval=interval, tick=tick)
    root = logging.getLogger("gcsbridge")
    handler = ProgressLogHandler(bar)
    old = root.level
    real_stdout = sys.stdout
    if enabled:
        root.addHandler(handler)
        if root.getEffectiveLevel() > logging.INFO:
            root.setLevel(logging.INFO)
        if bar._tty:
            sys.stdout = _GuardedStdout(real_stdout, bar)  # type: ignore[assignment]
        _ACTIVE.append(bar)
        bar.start()
    try:
        yield bar
    finally:
        if enabled:
            if bar in _ACTIVE:
                _ACTIVE.remove(bar)
            root.removeHandler(handler)
            root.setLevel(old)
            if isinstance(sys.stdout, _GuardedStdout):
                sys.stdout = real_stdout
        bar.close()
