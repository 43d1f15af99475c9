"""docs/performance.md: the measured figures of this machine, written by a command, never by hand.

    make benchmark            (python -m verify performance --out docs/performance.md)

Two parts, each stamped with its date, machine and versions:
- the solver, timed here and now in this process (best of `repeat`): the 50-case static table per method
  (verify/benchmark.py), and a 10 s luffing run per method and element (ancf.luffing);
- every campaign whose report lies under reports/ (or --reports DIR): its verdict judged again from its
  results (verify/report.py load_results), the gate at a glance (verify/glance.py), its wall time, how much of
  it came from the cache, its peak memory and the versions that computed it (its provenance).
A campaign run with a warm cache is named so: its wall time is then that of reading the cache.
"""
from __future__ import annotations

import datetime
import os
import platform
from pathlib import Path

import ancf
from problem.boom import PAPER
from problem.files import REPORTS, write_text_atomic

from . import glance
from .benchmark import best_of, paper_table_time
from .provenance import git_commit
from .report import VerdictMismatch, load_results

HEADER = ("<!-- Written by `make benchmark` (python -m verify performance, verify/performance.py) on {date}. "
          "Do not edit by hand: run it again. -->")
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "performance.md"
RUN_METHODS = ("newton", "frozen-tangent", "split-iteration")


def solver_lines(repeat: int = 3) -> list[str]:
    """The solver's timings, as markdown."""
    table = paper_table_time(repeat)
    lines = ["## The solver (timed by this command, in one process)", "",
             f"Best of {repeat} runs. The static table: the paper's 50 cases (5 node counts x 5 angles x 2 tip "
             "masses), assembly and factorizations included.", "",
             "| what | seconds |", "|---|---|"]
    lines += [f"| static table, {method} | {seconds:.4f} |" for method, seconds in table.items()]
    for element in ("paper", "assumed-shear"):
        for method in RUN_METHODS if element == "paper" else ("newton",):
            seconds = best_of(lambda: ancf.luffing(PAPER, 28, "paper", 1e-3, 10.0, element, method), repeat)[0]
            lines.append(f"| 10 s luffing run, N = 28, dt = 1 ms, {element} element, {method} | {seconds:.3f} |")
    return lines + [""]


def campaign_lines(results_json: Path) -> list[str]:
    """One campaign's figures from its results.json, the verdict judged again; a line saying why when it cannot."""
    name = results_json.parent.name
    try:
        results, verdict = load_results(results_json)
    except (ValueError, VerdictMismatch) as err:
        return [f"## Campaign {name}", "", f"Not read: {err}", ""]
    prov, run = results["provenance"], results["run"]
    steps, reused = run["steps"], run["reused"]
    memory = prov.get("peak_memory_gb", {})
    warm = (f"{reused} of {steps} units of work read from the cache, those that studies share included" if reused
            else "nothing from the cache")
    stack = f"dolfinx {prov['versions'].get('dolfinx', '?')}, Python {prov['python']}"
    lines = [f"## Campaign {name} ({stack}): {verdict['outcome']}", "",
             f"Run on {prov['date']} at commit {prov['git_commit']}, Python {prov['python']}; "
             f"{', '.join(f'{k} {v}' for k, v in sorted(prov['versions'].items()))}.", "",
             "| figure | value |", "|---|---|",
             f"| wall time | {run['wall_seconds']:.1f} s ({warm}) |",
             f"| peak memory, largest solid process | {memory.get('largest_subprocess', 0):.2f} GiB |",
             f"| peak memory, campaign process | {memory.get('campaign_process', 0):.2f} GiB |"]
    for level, rec in (prov.get("dynamic_reference") or {}).items():
        lines.append(f"| dynamic reference, level {level} | {rec['modes']} modes, {rec['dofs']} dofs, "
                     f"{rec['seconds']:.1f} s |")
    slowest = run.get("slowest_steps") or []
    if slowest:
        lines.append("| slowest units | " + "; ".join(f"{s['label']} {s['seconds']:.1f} s" for s in slowest[:5]) + " |")
    rows = glance.rows(verdict, results)
    if rows:
        lines += ["", "The gate at a glance:", ""] + glance.markdown(rows)
    return lines + [""]


def document(reports=None, repeat: int = 3, solver: bool = True) -> str:
    """The whole page (reports: the folders of campaign reports, default problem.files.REPORTS)."""
    folders = [Path(r) for r in (reports or [REPORTS])]
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [HEADER.format(date=date), "", "# Performance: measured on this machine", "",
             f"{date}, commit {git_commit()}, {os.cpu_count()} cores, {platform.machine()}, Python "
             f"{platform.python_version()}. Timings on a shared machine are noisy: compare ratios within one run "
             "(`farm-bench`, `boomcheck benchmark --elements`).", ""]
    if solver:
        lines += solver_lines(repeat)
    found = [path for folder in folders for path in sorted(folder.glob("*/results.json"))]
    if not found:
        lines += ["## Campaigns", "", f"No campaign report under {', '.join(map(str, folders))}: run `make campaign` "
                  "first.", ""]
    for path in found:
        lines += campaign_lines(path)
    return "\n".join(lines)


def write(out: Path, reports=None, repeat: int = 3, solver: bool = True) -> Path:
    write_text_atomic(Path(out), document(reports, repeat, solver))
    return Path(out)
