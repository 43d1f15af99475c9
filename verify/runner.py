"""The campaign's runner: each unit of work through the cache, with progress lines and their times.

A unit is (label, kind, inputs, code, compute): its key is a hash of kind, inputs and the digest of the
code behind it (verify/cache.py); a cached record is reused, a missing or damaged one computed under
the key's lock (another campaign on the same cache may be computing it) and stored atomically.

A unit whose computation raises (a solver that does not converge, a solid job that fails, a bug) is
not stored: the runner raises UnitFailed naming it, and the campaign goes on without the study that
needed it (verify/campaign.py). An interrupt (Ctrl-C, the campaign stopping), the file system's
refusals (OSError: exit 3) and a missing C compiler (ancf.compiled.CompilerError: every unit would fail
alike) are not a unit's failure and end the campaign as before.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path

from . import solid_process
from .solid_process import UnitFailed
from ancf.compiled import CompilerError
from .cache import ResultCache, case_key, library_versions
from .progress import Progress, Timings


class Runner:
    """Runs units of work through the cache, with progress lines and their times (thread-safe: the
    solid's subprocesses run in a thread beside the ANCF runs)."""

    def __init__(self, cache: ResultCache, force: bool, progress):
        self.cache, self.force = cache, force
        library_versions()      # part of every key, read on the thread that builds the runner: importing gmsh
                                # sets a signal handler, which only the main thread may; the units run in threads
        self.steps, self.reused = 0, 0
        self.computed: list[dict] = []          # each computed step: its number, label and wall time (s)
        self.partial: list[dict] = []           # the units `attempt` could not compute (their studies went on)
        self._lock = threading.Lock()
        self._study = threading.local()         # the study whose units this thread runs (in_study)
        # lines, and the running steps' elapsed time and estimate (a bar on a terminal): verify/progress.py
        self.tracker = Progress(progress, timings=Timings(Path(cache.directory) / "timings.json"))

    def progress(self, text: str) -> None:
        self.tracker.line(text)

    def __call__(self, label: str, kind: str, inputs: dict, code: str, compute):
        key = case_key(kind, inputs, code)
        solid_process.check_not_stopping()
        with self._lock:
            self.steps += 1
            step = self.steps
        record, state = (None, "forced") if self.force else self.cache.load(key)
        if record is None:
            with self.cache.lock(key):         # another campaign on this cache may be computing it
                if not self.force:
                    record, state = self.cache.load(key)
                if record is None:
                    return self._compute(step, label, kind, key, state, compute)
        with self._lock:
            self.reused += 1
        self.progress(f"[{step:3d}] {label}: cached")
        return record

    def _compute(self, step, label, kind, key, state, compute):
        if state == "damaged":
            self.progress(f"[{step:3d}] {label}: the cached record {key}.json is damaged; recomputed ...")
        else:
            self.progress(f"[{step:3d}] {label} ...")
        t0 = time.perf_counter()
        token = self.tracker.start(label, kind)
        try:
            record = compute()
        except (UnitFailed, OSError, CompilerError, solid_process.Stopped):     # the machine's, not the unit's
            self.tracker.finish(token, record_time=False)
            raise
        except Exception as err:
            self.tracker.finish(token, record_time=False)
            message = str(err) or type(err).__name__
            if not isinstance(err, (ValueError, RuntimeError, ArithmeticError)):
                message = f"{type(err).__name__}: {message}"      # what a bug or the machine raised
            self.progress(f"      [{step:3d}] FAILED: {message}")
            raise UnitFailed(label, kind, message) from None
        except BaseException:
            self.tracker.finish(token, record_time=False)
            raise
        self.tracker.finish(token)
        record["seconds"] = record.get("seconds", time.perf_counter() - t0)
        record = self.cache.put(key, record)
        seconds = time.perf_counter() - t0
        with self._lock:
            self.computed.append({"step": step, "label": label, "seconds": seconds})
        self.progress(f"      [{step:3d}] done in {seconds:.1f} s")
        return record

    def attempt(self, label: str, kind: str, inputs: dict, code: str, compute):
        """The record as __call__ gives it, or None when its unit could not be computed: then the failure is
        kept in `partial` (the study, the unit, why) and the study goes on without it. For a study whose
        units are independent cases (the static ANCF cases): one that fails costs only itself, and the
        verdict is then INCOMPLETE (verify/verdict.py), never PASS."""
        try:
            return self(label, kind, inputs, code, compute)
        except UnitFailed as err:
            with self._lock:
                self.partial.append({"study": getattr(self._study, "name", "?"), "unit": err.label,
                                     "kind": err.kind, "error": err.message, "partial": True})
            return None

    def in_study(self, name: str):
        """Name the study whose units this thread runs next (the campaign's threads each run studies)."""
        self._study.name = name

    def slowest(self, count: int = 10) -> list[dict]:
        """The `count` slowest computed steps, each with its share of all computed steps' time."""
        total = sum(s["seconds"] for s in self.computed)
        top = sorted(self.computed, key=lambda s: -s["seconds"])[:count]
        return [{**s, "share": s["seconds"] / total if total else 0.0} for s in top]
