"""Progress of the campaign's long steps: elapsed time and an estimate of what remains.

On a terminal the running steps are one bar, redrawn in place below the campaign's lines; when the
output is not a terminal (CI, a pipe, a log file) a running step adds a plain line now and then
instead. The estimate of a step is its duration the last time a step of the same kind and label
finished (kept in a small JSON file beside the results cache); without one only the elapsed time is
shown. The tracker is thread-safe: the solid's subprocesses run in a thread beside the ANCF runs.
"""
from __future__ import annotations

import fcntl
import json
import sys
import threading
import time
from pathlib import Path

from .cache import write_json_atomic

BAR_WIDTH = 24
TERMINAL_INTERVAL = 0.5       # s between redraws of the bar
PLAIN_INTERVAL = 15.0         # s between the plain lines of a running step
PLAIN_AFTER = 10.0            # s: a step shorter than this gets no plain progress line


def _seconds(s: float) -> str:
    s = max(0.0, s)
    return f"{s:.0f} s" if s < 90 else f"{int(s // 60)} min {int(s % 60):02d} s"


def describe(label: str, elapsed: float, estimate: float | None) -> str:
    """'label: 31 s elapsed, about 29 s left' (or without an estimate, or past it)."""
    if estimate is None:
        return f"{label}: {_seconds(elapsed)} elapsed (no earlier run to estimate the rest from)"
    if elapsed <= estimate:
        return f"{label}: {_seconds(elapsed)} elapsed, about {_seconds(estimate - elapsed)} left"
    return f"{label}: {_seconds(elapsed)} elapsed, past the {_seconds(estimate)} of the last run"


def bar(fraction: float | None, width: int = BAR_WIDTH) -> str:
    if fraction is None:
        return "[" + " " * width + "]"
    filled = round(width * min(max(fraction, 0.0), 1.0))
    return "[" + "#" * filled + "." * (width - filled) + f"] {100 * min(fraction, 1.0):3.0f} %"


class Timings:
    """The last duration of each (kind, label), in a JSON file (None: kept in memory only)."""

    def __init__(self, path: Path | None):
        self.path = Path(path) if path else None
        self.data = {}
        if self.path and self.path.is_file():
            self.data = self._read()     # a damaged file only costs the estimates

    def _read(self) -> dict:
        """The stored durations, or {} when the file is not a JSON object (damaged, foreign, too deep)."""
        try:
            stored = json.loads(self.path.read_text())
        except (OSError, ValueError, RecursionError):       # JSONDecodeError and UnicodeDecodeError among them
            return {}
        return stored if isinstance(stored, dict) else {}

    def get(self, kind: str, label: str) -> float | None:
        value = self.data.get(f"{kind}|{label}")
        return float(value) if isinstance(value, (int, float)) else None

    def put(self, kind: str, label: str, seconds: float) -> None:
        """Record one duration; the file is merged with what other campaigns on the cache wrote meanwhile."""
        self.data[f"{kind}|{label}"] = round(float(seconds), 3)
        if self.path:
            try:
                with open(self.path.with_suffix(".lock"), "a") as lock:
                    fcntl.flock(lock, fcntl.LOCK_EX)
                    stored = self._read() if self.path.is_file() else {}
                    self.data = {**stored, **self.data}
                    write_json_atomic(self.path, self.data)
            except OSError:
                pass                     # estimates are a convenience, never a reason to stop


class Progress:
    """Lines of the campaign (`line`) and its running steps (`start`, `finish`).

    emit: where lines go (print by default). tty: draw a bar (default: when `stream` is a terminal).
    stream: where the bar is drawn (standard output). clock: the time in seconds that elapsed times
    are measured on (time.monotonic; a test passes its own). ticker: whether a background thread calls
    `tick` every `interval` seconds while a step runs (False: only the caller does, as a test does)."""

    def __init__(self, emit=print, tty: bool | None = None, stream=None, timings: Timings | None = None,
                 interval: float | None = None, plain_after: float = PLAIN_AFTER, clock=time.monotonic,
                 ticker: bool = True):
        self.emit = emit
        self.stream = stream or sys.stdout
        if tty is None:
            tty = getattr(self.stream, "isatty", lambda: False)()
        self.tty = tty
        self.timings = timings or Timings(None)
        self.interval = interval if interval is not None else (TERMINAL_INTERVAL if tty else PLAIN_INTERVAL)
        self.plain_after = plain_after
        self.clock = clock
        self.ticker = ticker
        self._lock = threading.RLock()
        self._running = {}               # token -> (label, kind, start, estimate, last plain line)
        self._next = 0
        self._shown = False
        self._stop = threading.Event()
        self._thread = None

    # -- lines ---------------------------------------------------------------------------------
    def line(self, text: str) -> None:
        with self._lock:
            self._clear()
            self.emit(text)
            self._draw()

    # -- steps ---------------------------------------------------------------------------------
    def start(self, label: str, kind: str = "") -> int:
        with self._lock:
            token = self._next
            self._next += 1
            now = self.clock()
            self._running[token] = [label, kind, now, self.timings.get(kind, label), now]
            if self.ticker and self._thread is None:
                self._thread = threading.Thread(target=self._tick, daemon=True)
                self._thread.start()
            return token

    def finish(self, token: int, record_time: bool = True) -> float:
        with self._lock:
            label, kind, start, _, _ = self._running.pop(token)
            seconds = self.clock() - start
            if record_time and seconds >= 1.0:      # short steps need no estimate
                self.timings.put(kind, label, seconds)
            self._clear()
            self._draw()
            return seconds

    def close(self) -> None:
        self._stop.set()
        with self._lock:
            self._clear()

    def status(self) -> str:
        """The bar's text: the longest-running step, and how many others run beside it."""
        with self._lock:
            if not self._running:
                return ""
            now = self.clock()
            label, _, start, estimate, _ = min(self._running.values(), key=lambda r: r[2])
            elapsed = now - start
            more = len(self._running) - 1
            return (bar(elapsed / estimate if estimate else None) + " " + describe(label, elapsed, estimate)
                    + (f" (+{more} more running)" if more else ""))

    # -- drawing -------------------------------------------------------------------------------
    def _clear(self):
        if self.tty and self._shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._shown = False

    def _draw(self):
        if self.tty and self._running:
            self.stream.write("\r\x1b[K" + self.status()[:200])
            self.stream.flush()
            self._shown = True

    def tick(self) -> bool:
        """One update of the running steps: the bar redrawn on a terminal; otherwise a plain line for
        each step that has run `plain_after` seconds and had none for `interval` seconds. False when
        no step runs."""
        with self._lock:
            if not self._running:
                return False
            if self.tty:
                self._draw()
                return True
            now = self.clock()
            for r in self._running.values():
                label, _, start, estimate, last = r
                if now - start >= self.plain_after and now - last >= self.interval:
                    r[4] = now
                    self.emit("      ... " + describe(label, now - start, estimate))
            return True

    def _tick(self):
        while not self._stop.wait(self.interval):
            with self._lock:
                if not self.tick():          # nothing runs: the next start begins a new ticker
                    self._thread = None
                    return
