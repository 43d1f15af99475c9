"""Benchmark of the static ANCF-FFR solvers: figures printed, ratios measured in one run.

    python -m verify benchmark [--repeat 5] [--json FILE]

Prints assembly and solve time per N (4 ... 28 and up to 400 nodes) for exact Newton, the paper's
split iteration (p = 0) and our partitioned Newton (iterations, time, residual), the cost per node
relative to N = 28, and the time of the whole 50-case paper table per method (assembly included,
best of the repeats, in process). --json writes the same figures, with `table_seconds` per method.

    python -m verify benchmark --elements [--repeat 5]

Times the element formulations against each other as whole processes run in turn (A B A B ...), the
ratio taken pair by pair and its median printed: a 10 s luffing run at N = 28 (`python -m ancf`;
its own in-process seconds too) and the 50-case static table (`boomcheck table`).

    python -m verify benchmark --exudyn [--repeat 5]

The same machinery (`in_turn`, `medians`) for our solver against Exudyn 1.13.6 (verify/exudyn_models.py):
`python -m ancf` against `python -m verify.exudyn_models dynamics` (N = 28, paper profile, 10 s
at dt = 1 ms) and `python -m verify table` against `python -m verify.exudyn_models statics`; exit 2 when
exudyn is not installed.
"""
from __future__ import annotations

import math
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ancf import assembly, statics
from ancf.assembly import ELEMENTS, assemble
from ancf.element import scalar_mass, scalar_weight, stiffness_matrix
from problem.boom import PAPER, PAPER_ANGLES_DEG, PAPER_NODE_COUNTS, PAPER_TIP_MASSES

from .cache import ROOT, write_json_atomic
from .exudyn_models import require_exudyn

METHODS = ("newton", "split-iteration", "partitioned-newton")


def best_of(fn, repeat):
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _cold():
    """Forget every cached element matrix and factorization: a run as a fresh process sees it."""
    for f in (stiffness_matrix, scalar_mass, scalar_weight, assembly._boom_line):
        f.cache_clear()
    statics._CONDENSATIONS.clear()


def per_node_count(node_counts=(4, 10, 16, 22, 28, 50, 100, 200, 400), repeat=5, phi=math.radians(30)):
    """Per N: assembly, and each method's solve with K_R^R factorized afresh (cold) every time."""
    rows = []
    for n in node_counts:
        def cold_assembly():
            _cold()
            return assemble(PAPER, n)
        t_asm, model = best_of(cold_assembly, repeat)
        row = {"n": n, "assembly": t_asm}
        for method in METHODS:
            def solve():
                statics._CONDENSATIONS.clear()
                return statics.METHODS[method](model, phi)
            t, s = best_of(solve, repeat)
            row[method] = {"seconds": t, "iterations": s.iterations, "residual": s.residual,
                           "w": s.tip_deflection}
        for method in METHODS:
            row[method]["relative_to_newton"] = abs(row[method]["w"] / row["newton"]["w"] - 1)
        rows.append(row)
    return rows


def paper_table_time(repeat=5, cold=False):
    """Seconds of the 50-case table (5 N x 5 angles x 2 masses) per method, assembly and the one
    factorization per N included, best of `repeat` runs; element matrices cached from the previous
    run as in one process (as the benchmark measured it before), or computed afresh (cold)."""
    def run(method):
        _cold() if cold else statics._CONDENSATIONS.clear()
        for m in PAPER_TIP_MASSES:
            for n in PAPER_NODE_COUNTS:
                model = assemble(PAPER.with_(tip_mass=m), n)
                for a in PAPER_ANGLES_DEG:
                    statics.METHODS[method](model, math.radians(a))
    return {method: best_of(lambda: run(method), repeat)[0] for method in METHODS}


def in_turn(commands: dict, repeat: int = 5) -> tuple[dict, dict]:
    """Whole processes run in turn (A B A B ...), `repeat` rounds: per label the wall seconds of each run
    and, where its output says "rows, X s", its own in-process seconds. commands: label -> (file -> argv),
    the file a scratch path for the process's output."""
    wall = {label: [] for label in commands}
    inner = {label: [] for label in commands}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat):
            for label, command in commands.items():
                t0 = time.perf_counter()
                done = subprocess.run(command(str(Path(tmp) / f"{label}.csv")), cwd=ROOT, capture_output=True,
                                      text=True, check=True)
                wall[label].append(time.perf_counter() - t0)
                found = re.search(r"rows, ([0-9.]+) s", done.stdout)
                if found:
                    inner[label].append(float(found.group(1)))
    return wall, inner


def medians(wall: dict, inner: dict, base: str) -> dict:
    """Per label: the median wall seconds, the median of the run-by-run ratios to `base`'s run of the same
    round, and the median in-process seconds where there were any."""
    return {label: {"median_seconds": statistics.median(w),
                    f"median_ratio_to_{base}": statistics.median(a / b for a, b in zip(w, wall[base])),
                    **({"median_in_process_seconds": statistics.median(inner[label])} if inner[label] else {})}
            for label, w in wall.items()}


def _print_medians(job, figures, base, repeat, out):
    out(f"{job}, whole process, {repeat} runs in turn: " + "; ".join(
        f"{label} {v['median_seconds']:.2f} s (ratio to {base} {v[f'median_ratio_to_{base}']:.3f}"
        + (f", in process {v['median_in_process_seconds']:.2f} s" if "median_in_process_seconds" in v else "")
        + ")" for label, v in figures.items()))


def element_cost(repeat=5, out=print) -> dict:
    """Whole-process wall seconds of each element formulation, run in turn, and the median ratio of each
    against the paper's element (module doc)."""
    jobs = {"dynamics N = 28, 10 s": lambda e, f: [sys.executable, "-m", "ancf", "--nodes", "28",
                                                    "--element", e, "--output", f],
            "static table, 50 cases": lambda e, f: [sys.executable, "-m", "verify", "table", "--element", e,
                                                     "--csv", f]}
    figures = {}
    for job, command in jobs.items():
        wall, inner = in_turn({e: (lambda f, e=e: command(e, f)) for e in ELEMENTS}, repeat)
        figures[job] = medians(wall, inner, "paper")
        _print_medians(job, figures[job], "paper", repeat, out)
    return figures


def exudyn_cost(repeat=5, out=print) -> dict:
    """Our solver against Exudyn (verify.exudyn_models) as whole processes run in turn, ours first: the
    10 s luffing run at N = 28, dt = 1 ms, and the 50-case static table; medians and the median ratio
    Exudyn / ours. Exudyn must be importable (verify.exudyn_models.require_exudyn)."""
    require_exudyn()
    py = sys.executable
    jobs = {"dynamics N = 28, paper profile, 10 s at 1 ms": {
                "ours": lambda f: [py, "-m", "ancf", "--nodes", "28", "--output", f],
                "exudyn": lambda f: [py, "-m", "verify.exudyn_models", "dynamics", "--nodes", "28", "--output", f]},
            "static table, 50 cases": {
                "ours": lambda f: [py, "-m", "verify", "table", "--csv", f],
                "exudyn": lambda f: [py, "-m", "verify.exudyn_models", "statics"]}}
    figures = {}
    for job, commands in jobs.items():
        figures[job] = medians(*in_turn(commands, repeat), "ours")
        _print_medians(job, figures[job], "ours", repeat, out)
    return figures


def main(repeat=5, json_file=None):
    rows = per_node_count(repeat=repeat)
    ref = next(r for r in rows if r["n"] == 28)
    print("Static ANCF-FFR solvers, phi = 30 deg, m = 0; best of", repeat, "runs, times in ms "
          "(factorization of K_R^R included); |dw/w| against Newton")
    print(f"{'N':>5} {'assembly':>9} {'Newton':>8} {'it':>3} {'split':>8} {'it':>3} {'|dw/w|':>8} "
          f"{'partit.':>8} {'it':>3} {'|dw/w|':>8} {'Newton/node rel. N=28':>22}")
    for r in rows:
        a, b, c = (r[m] for m in METHODS)
        per_node = (a["seconds"] / r["n"]) / (ref["newton"]["seconds"] / ref["n"])
        print(f"{r['n']:5d} {1e3 * r['assembly']:9.2f} {1e3 * a['seconds']:8.2f} {a['iterations']:3d} "
              f"{1e3 * b['seconds']:8.2f} {b['iterations']:3d} {b['relative_to_newton']:8.1e} "
              f"{1e3 * c['seconds']:8.2f} {c['iterations']:3d} {c['relative_to_newton']:8.1e} {per_node:22.2f}")
    table, cold = paper_table_time(repeat), paper_table_time(repeat, cold=True)
    print("\nWhole paper table (50 cases, assembly and factorizations included), in process: "
          + ", ".join(f"{m} {t:.4f} s" for m, t in table.items())
          + "\n  with the element matrices computed afresh: " + ", ".join(f"{m} {t:.4f} s" for m, t in cold.items()))
    if json_file:
        write_json_atomic(json_file, {"table_seconds": table, "table_seconds_cold": cold, "per_node_count": rows,
                                      "repeat": repeat, "units": "seconds; phi = 30 deg, m = 0 for per_node_count"})
        print(f"written {json_file}")
    return rows
