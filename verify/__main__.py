"""Command line of the verification suite: `boomcheck` (or `python -m verify`).

    boomcheck campaign [FILE] [--quick] [--force] [--out DIR] [--cache DIR] [--verbose]
                                                     the campaign and its report
    boomcheck report RESULTS_JSON [--out DIR]        rebuild a report from its results.json (no dolfinx)
    boomcheck family [FILE] [--quick] [--only NAME ...] [--ci] [--out DIR] [--cache DIR]
                     [--jobs N | --scheduler ADDRESS] [--write-campaigns DIR] [--summary-only]
                                                     the family of booms' campaigns and their summary page
    boomcheck table [--csv FILE] [--config FILE] [--method NAME] [--p P] [--element NAME] [--angles DEG ...]
                    [--compare] [--second-order]
                                              the ANCF static table (mm) by one method (--compare: all three)
    boomcheck benchmark [--repeat N] [--json FILE] [--elements | --exudyn]   solver timings
    boomcheck baseline [--write]                                             regression baseline

Exit status: 0 pass (or done), 1 the verdict or the baseline failed (or a stored verdict is not the one
its results give), 2 bad input, 3 the file system refused (a path that cannot be read or written, a full
disk: the message names the path), 4 incomplete (a unit of work could not be computed: the report says
which and why, and judges the rest), 130 interrupted.
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import io
import sys
import time
from pathlib import Path

from ancf.assembly import DEFAULT_ELEMENT, ELEMENTS, check_element
from problem.boom import (PAPER, PAPER_ANGLES_DEG, PAPER_NODE_COUNTS, PAPER_TIP_MASSES, ProblemError,
                          check_angle_deg, load_boom)
from ancf.split import check_p
from ancf.statics import ConvergenceError, check_method

from problem.files import REPORTS, write_text_atomic

from .solid_process import SolidFailed



def _p_value(text) -> float:
    try:
        value = float(text)
    except ValueError:
        value = text
    return check_p(value)


SHOWN_FAILURES = 10        # the console's case-by-case FAIL lines; the report's sections list every one


def _print_verdict(verdict: dict, results: dict | None = None) -> None:
    from . import glance
    from .verdict import headline
    for line in verdict["notes"]:
        print(f"note: {line}")
    for line in verdict["small_deformation"]:
        print(f"warning: {line}")
    for line in verdict["failing"][:SHOWN_FAILURES]:
        print(f"FAIL {line}")
    if len(verdict["failing"]) > SHOWN_FAILURES:
        print(f"FAIL ... and {len(verdict['failing']) - SHOWN_FAILURES} more (the report's sections list them)")
    if results is not None:
        rows = glance.rows(verdict, results)
        if rows:
            print("The gate at a glance:")
            for line in glance.console(rows):
                print(line)
    for line in verdict.get("incomplete") or []:
        print(f"INCOMPLETE {line}")
    print(headline(verdict))


def cmd_campaign(args) -> int:
    from .cache import CACHE_DIR, ResultCache
    from .campaign import DEFAULT_CAMPAIGN, load_campaign, run_campaign
    from .report import check_report_folder, write_report
    from .solid_process import compiler_log
    from .verdict import EXIT_STATUS, evaluate
    args.file, args.cache = args.file or DEFAULT_CAMPAIGN, args.cache or CACHE_DIR
    compiler_log(args.verbose)
    campaign = load_campaign(args.file, quick=args.quick)
    out = check_report_folder(args.out or REPORTS / campaign.name, args.cache)      # before the first step
    print(f"Campaign {campaign.name}: {campaign.title}")
    for note in campaign.range_notes:                 # before any work (verify/campaign.py check_range)
        print(f"warning: {note}")
    t0 = time.perf_counter()
    try:
        results = run_campaign(campaign, force=args.force, progress=lambda s: print(s, flush=True),
                               cache=ResultCache(args.cache))
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"every step that finished is kept in {args.cache}; rerun to resume") from None
    except SolidFailed as err:
        raise SolidFailed(f"{err} (every step that finished is kept in {args.cache})") from None
    verdict = evaluate(results)
    out = write_report(results, verdict, out)
    late = _LateInterrupt()                           # the report is written: the verdict stands
    print(f"\nReport: {out / 'index.html'} (and summary.md, cases.csv, results.json)")
    peak = results["run"]["peak_memory_bytes"]
    print(f"Wall time {time.perf_counter() - t0:.1f} s; {results['run']['reused']} of "
          f"{results['run']['steps']} steps from the cache; peak memory {peak['campaign_process'] / 1e9:.2f} GB "
          f"in the campaign's process, {peak['largest_subprocess'] / 1e9:.2f} GB in its largest solid subprocess")
    slowest = results["run"]["slowest_steps"]
    if slowest:
        print("The slowest computed steps (s; share of the computed steps' total, two threads at once):")
        for s in slowest:
            print(f"  [{s['step']:3d}] {s['seconds']:7.1f} s {100 * s['share']:5.1f} %  {s['label']}")
    _print_verdict(verdict, results)
    late.close()
    return EXIT_STATUS[verdict["outcome"]]


class _LateInterrupt:
    """From the moment the report is written, Ctrl-C stops nothing: there is nothing left to stop, and the
    exit status is the verdict's. A Ctrl-C while the last lines are printed is said in one line on stderr;
    after `close`, SIGINT is ignored to the end of the process, since Python's finalization would give it
    back its default action, which kills the process with no word (exit -2, or 120 from the flush of stdout)
    after a run that is complete."""

    def __init__(self):
        import signal
        import threading
        self.came = False
        self.main = threading.current_thread() is threading.main_thread()
        if self.main:
            signal.signal(signal.SIGINT, self._note)

    def _note(self, signum, frame):
        self.came = True

    def close(self) -> None:
        import signal
        if self.main:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        if self.came:
            print("interrupted after the report was written: the report and the verdict above are complete",
                  file=sys.stderr)


def cmd_family(args) -> int:
    from .cache import CACHE_DIR, ResultCache
    from .family import (FAMILY, check_jobs, exit_status, load_family, run_family, summary_from_reports,
                         write_campaigns)
    jobs = check_jobs(1 if args.jobs is None else args.jobs)
    if args.scheduler is not None and args.jobs is not None:
        raise ValueError("--jobs is the embedded cluster's size; with --scheduler the scheduler's workers run the "
                         "members: give one of them")
    if jobs > 1 or args.scheduler is not None:
        from .cluster import require
        require()                                     # before any work: one line saying what to install
    family = load_family(args.file or FAMILY)
    names = list(args.only or (family["ci"] if args.ci else family["members"]))
    unknown = [n for n in names if n not in family["members"]]
    if unknown:
        raise ValueError(f"--only {unknown[0]}: no such member; the family has {', '.join(family['members'])}")
    if args.write_campaigns:
        for path in write_campaigns(family, names, args.write_campaigns):
            print(f"written {path}")
        return 0
    out = args.out or REPORTS / family["name"]
    if args.summary_only:
        rows = summary_from_reports(family, names, args.quick, out)
        print(f"Family summary: {out / 'index.html'} (from the members' reports)")
    else:
        print(f"Family {family['name']}: {len(names)} of {len(family['members'])} members"
              + (" (--quick)" if args.quick else ""))
        t0 = time.perf_counter()
        try:
            rows = run_family(family, names, args.quick, out, ResultCache(args.cache or CACHE_DIR), args.force,
                              progress=lambda s: print(s, flush=True), jobs=jobs, scheduler=args.scheduler)
        except KeyboardInterrupt:
            raise KeyboardInterrupt(f"every step that finished is kept in {args.cache or CACHE_DIR}; "
                                    "rerun to resume") from None
        print(f"\nFamily summary: {out / 'index.html'}; wall time {time.perf_counter() - t0:.0f} s")
    for r in rows:
        print(f"  {r['name']:16s} {r['outcome']}" + (f": {r['error']}" if r.get("error") else ""))
    return exit_status(rows)


def cmd_report(args) -> int:
    from .report import VerdictMismatch, check_report_folder, load_results, write_report
    from .verdict import EXIT_STATUS
    out = check_report_folder(args.out or args.results.resolve().parent)
    try:
        results, verdict = load_results(args.results)
    except VerdictMismatch as err:
        print(f"FAIL {err}", file=sys.stderr)
        return 1
    try:
        out = write_report(results, verdict, out)
    except (KeyError, TypeError, AttributeError, IndexError) as err:
        raise ValueError(f"{args.results}: its results lack what the report needs ({type(err).__name__}: {err}); "
                         "rerun the campaign with this version to write them again") from None
    print(f"Report: {out / 'index.html'} (rebuilt from {args.results}; the verdict as stored)")
    _print_verdict(verdict, results)
    return EXIT_STATUS[verdict["outcome"]]


def parse_angles(words) -> tuple:
    """Boom angles in degrees from the command line: numbers, separated by spaces or commas."""
    angles = []
    for word in " ".join(words).replace(",", " ").split():
        try:
            a = float(word)
        except ValueError:
            raise ValueError(f"--angles takes numbers of degrees (e.g. --angles 0 45 90), got {word!r}") from None
        angles.append(check_angle_deg(a, "--angles:"))
    if not angles:
        raise ValueError("--angles needs at least one angle in degrees")
    return tuple(angles)


def check_output_file(path: Path) -> Path:
    """A file to write, checked before any work: not a folder, in a folder that exists or can be made and
    can be written (OSError naming the path otherwise)."""
    import errno
    import os
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file to write", str(path))
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, "cannot be written into", str(parent))
    from problem.files import check_can_create
    return check_can_create(path)


def cmd_table(args) -> int:
    from .table import static_table
    if args.csv:
        check_output_file(args.csv)
    if args.config:                  # a [boom] variant or a campaign file: every table and key known
        from .campaign import SCHEMA
        from .config import read_campaign_file
        read_campaign_file(args.config, SCHEMA)
    boom = load_boom(args.config) if args.config else PAPER
    angles = parse_angles(args.angles) if args.angles else PAPER_ANGLES_DEG
    args.method, args.p, args.element = check_method(args.method), _p_value(args.p), check_element(args.element)
    rows = static_table(boom, PAPER_NODE_COUNTS, angles, PAPER_TIP_MASSES, method=args.method, p=args.p,
                        element=args.element, compare=args.compare, with_newton=args.second_order)
    by = f"{args.method} (p = {args.p:g})" if args.method == "split-iteration" else args.method
    print(f"ANCF-FFR tip deflection w (mm), {args.element} element, by {by}" + (
        f"; the last columns: the paper's split iteration (p = {args.p:g}) and our partitioned Newton against "
        "exact Newton, max |dw| / |w|" if args.compare else ""))
    for m in PAPER_TIP_MASSES:
        print(f"\ntip mass {m:g} kg\n{'N':>4} " + " ".join(f"{a:>9g} deg" for a in angles)
              + (f"   {'split-Newton':>12} {'part.-Newton':>12}" if args.compare else ""))
        for n in PAPER_NODE_COUNTS:
            sel = [r for r in rows if r["tip_mass"] == m and r["n_nodes"] == n]
            line = f"{n:4d} " + " ".join(f"{1e3 * r['w_ancf']:12.4f}" + ("!" if r["small_deformation_warning"] else " ")
                                         for r in sel)
            if args.compare:
                split = max(abs(r["split_minus_newton"] / r["w_newton"]) for r in sel)
                part = max(abs(r["partitioned_minus_newton"] / r["w_newton"]) for r in sel)
                line += f"   {split:12.1e} {part:12.1e}"
            print(line.rstrip())
        flagged = [r for r in rows if r["tip_mass"] == m and r["small_deformation_warning"]]
        if flagged:
            worst = max(flagged, key=lambda r: r["w_over_length"])
            print(f"   ! {len(flagged)} of {len(rows) // len(PAPER_TIP_MASSES)} cases; "
                  f"the worst (N = {worst['n_nodes']}, "
                  f"{worst['angle_deg']:g} deg): {worst['small_deformation_warning']}")
    names = {"assembly": "assembly", "newton": "Newton", "split": "split iteration",
             "partitioned": "partitioned Newton"}                        # what was computed, as timed
    print(f"\n{len(rows)} cases, seconds: " + ", ".join(f"{name} {sum(r[f'{k}_seconds'] for r in rows):.3f}"
                                                      for k, name in names.items() if f"{k}_seconds" in rows[0]))
    if args.second_order:
        from .studies.second_order import table_lines
        print("\n".join(table_lines(boom, rows)))
    if args.csv:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        write_text_atomic(Path(args.csv), buf.getvalue())
        print(f"written {args.csv} (lengths in m, times in s)")
    return 0


def cmd_benchmark(args) -> int:
    from .benchmark import element_cost, exudyn_cost, main
    if args.exudyn:
        from .exudyn_models import ExudynMissing
        try:
            exudyn_cost(repeat=args.repeat)
        except ExudynMissing as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
        return 0
    if args.elements:
        element_cost(repeat=args.repeat)
        return 0
    main(repeat=args.repeat, json_file=args.json)
    return 0


def cmd_performance(args) -> int:
    from .performance import DEFAULT_OUT, write
    if not args.repeat >= 1:
        raise ValueError(f"--repeat must be at least 1, got {args.repeat}")
    out = check_output_file(args.out or DEFAULT_OUT)
    out = write(out, args.reports, repeat=args.repeat, solver=not args.campaigns_only)
    print(out.read_text())
    print(f"written {out}")
    return 0


def cmd_baseline(args) -> int:
    from .baseline import main
    return main(write=args.write)


def cmd_decomposition(args) -> int:
    """The ANCF decomposition study of a campaign file against reference records in a JSON file."""
    import json
    from .studies.decomposition import decomposition, report_lines, run_study
    from .cache import CACHE_DIR, ResultCache
    from .campaign import DEFAULT_CAMPAIGN, load_campaign
    from .runner import Runner
    args.campaign, args.cache = args.campaign or DEFAULT_CAMPAIGN, args.cache or CACHE_DIR
    c = load_campaign(args.campaign)
    if c.dynamic is None or not c.dynamic.decomposition_nodes:
        print(f"error: {args.campaign}: no [dynamic] decomposition_nodes: nothing to run", file=sys.stderr)
        return 2
    try:
        references = json.loads(args.reference_json.read_bytes().decode("utf-8"))
    except (ValueError, RecursionError) as err:        # not UTF-8, not JSON, nested too deeply
        raise ValueError(f"{args.reference_json} is not a JSON list of reference records "
                         f"({type(err).__name__})") from None
    runner = Runner(ResultCache(args.cache), False, print)
    study = run_study(c.dynamic, c.boom, runner, print)
    rows = decomposition(study, references)
    if args.rows_json:
        write_text_atomic(args.rows_json, json.dumps(rows, indent=1))
    print("\n".join(report_lines(rows, study)))
    return 0


def cmd_compare(args) -> int:
    from .compare import summary
    from .report import load_results
    if not 0 <= args.rtol < 1:
        raise ValueError(f"--rtol must be a fraction in [0, 1), got {args.rtol}")
    shown, last = summary(load_results(args.old)[0], load_results(args.new)[0], args.rtol)
    print("\n".join(shown + [last]))
    return 1 if shown else 0


def main(argv=None) -> int:
    prog = "boomcheck" if Path(sys.argv[0]).name == "boomcheck" else "python -m verify"
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("campaign", help="run a campaign and write its report",
                       description="Run every model on every case of a campaign file (cached, resumable) and "
                       "write its report; exit 1 when the verdict fails.")
    p.add_argument("file", nargs="?", default=None, type=Path,
                   help="campaign file (TOML; default verify/campaigns/paper.toml)")
    p.add_argument("--quick", action="store_true", help="only the campaign's [quick] subset (what CI gates on)")
    p.add_argument("--force", action="store_true", help="recompute everything, ignoring the cache")
    p.add_argument("--out", type=Path, default=None, help="report directory (default reports/<name>)")
    p.add_argument("--verbose", action="store_true", help="also show FFCx's compiler log")
    p.add_argument("--cache", type=Path, default=None,
                   help="results cache folder (default reports/cache; campaigns may share one, also at once)")
    p.set_defaults(run=cmd_campaign)
    p = sub.add_parser("family", help="run the family of booms' campaigns and write one summary page",
                       description="Run the campaign of every member of a family file (verify/campaigns/family.toml) "
                       "and write the summary page; exit 1 when a member fails, 4 when one is incomplete or refused.")
    p.add_argument("file", nargs="?", default=None, type=Path,
                   help="family file (default verify/campaigns/family.toml)")
    p.add_argument("--only", nargs="+", metavar="NAME", help="only these members")
    p.add_argument("--ci", action="store_true", help="only the members of [family] ci (what CI runs, with --quick)")
    p.add_argument("--quick", action="store_true", help="each member's [quick] subset")
    p.add_argument("--force", action="store_true", help="recompute everything, ignoring the cache")
    p.add_argument("--out", type=Path, default=None, help="summary directory (default reports/<family name>)")
    p.add_argument("--cache", type=Path, default=None, help="results cache folder (default reports/cache)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="run the members as N independent jobs at once, on a dask.distributed LocalCluster of N "
                   "worker processes (default 1: one after another, in this process; needs the extra cluster)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="hand the members to a running dask scheduler (e.g. tcp://host:8786) whose workers, one "
                   "thread each, have this checkout and the same --out and --cache paths")
    p.add_argument("--write-campaigns", type=Path, default=None, metavar="DIR",
                   help="instead: write each member's campaign as DIR/<name>.toml (for boomcheck campaign, e.g. "
                   "one task of a Slurm job array each) and stop")
    p.add_argument("--summary-only", action="store_true",
                   help="instead: write the summary from the members' reports already in --out (<out>/<name>/)")
    p.set_defaults(run=cmd_family)
    p = sub.add_parser("report", help="rebuild a report from its results.json (needs no dolfinx)",
                       description="Rebuild index.html, summary.md, cases.csv and the figures from a stored "
                       "results.json, with the verdict as it was computed; exit 1 when that verdict failed.")
    p.add_argument("results", type=Path, help="a campaign's results.json (reports/<name>/results.json)")
    p.add_argument("--out", type=Path, default=None, help="report directory (default: the file's directory)")
    p.set_defaults(run=cmd_report)
    p = sub.add_parser("table", help="print the ANCF static table (mm) and write it as CSV (m, s)")
    p.add_argument("--csv", type=Path, default=REPORTS / "ancf_static_table.csv",
                   help="CSV file to write (lengths in m, times in s; default reports/ancf_static_table.csv)")
    p.add_argument("--config", type=Path, default=None,
                   help="TOML file with a [boom] variant (SI units: m, Pa, kg/m^3, kg, N m)")
    p.add_argument("--method", default="newton",
                   help="the method the table computes and prints: newton (the default), split-iteration (the "
                   "paper's) or partitioned-newton")
    p.add_argument("--compare", action="store_true",
                   help="also compute the other two methods: the columns split - Newton and partitioned - Newton "
                   "(max |dw| / |w|), and all three methods' columns in the CSV")
    p.add_argument("--p", default="0", help="the paper's splitting parameter in [0, 1) (eqs. 52-56), dimensionless")
    p.add_argument("--element", default=DEFAULT_ELEMENT,
                   help=f"element formulation: {', '.join(ELEMENTS)} (paper: eq. 21 as printed; the default)")
    p.add_argument("--angles", nargs="+", default=None, metavar="DEG",
                   help="boom angles in degrees (default: the paper's 0 15 30 45 60)")
    p.add_argument("--second-order", action="store_true",
                   help="also the second-order model (geometric stiffness of the axial force; not the paper's)")
    p.set_defaults(run=cmd_table)
    p = sub.add_parser("benchmark", help="timings of the static solver (s)")
    p.add_argument("--repeat", type=int, default=5, help="repetitions of each timing (the best is shown)")
    p.add_argument("--json", type=Path, default=None, help="also write the figures (s) to this JSON file")
    p.add_argument("--elements", action="store_true",
                   help="instead: the element formulations' cost against each other, whole processes run in turn")
    p.add_argument("--exudyn", action="store_true",
                   help="instead: our solver against Exudyn 1.13.6 (verify/exudyn_models.py), whole processes run "
                   "in turn (needs: pip install exudyn==1.13.6, or make benchmark-exudyn)")
    p.set_defaults(run=cmd_benchmark)
    p = sub.add_parser("performance", help="write docs/performance.md: the solver timed here, and every campaign "
                       "report under reports/ (its verdict judged again, wall time, memory)")
    p.add_argument("--out", type=Path, default=None, help="the page (default docs/performance.md of this checkout)")
    p.add_argument("--reports", type=Path, nargs="+", default=None,
                   help="folders of campaign reports (default reports/, or $BOOMCHECK_REPORTS)")
    p.add_argument("--repeat", type=int, default=3, help="repetitions of each timing (the best is shown)")
    p.add_argument("--campaigns-only", action="store_true", help="leave the solver's timings out")
    p.set_defaults(run=cmd_performance)
    p = sub.add_parser("baseline",
                       help="compare the quick campaign with (or --write) the committed regression baseline")
    p.add_argument("--write", action="store_true",
                   help="rewrite verify/baseline/paper-quick.json after an intended change")
    p.set_defaults(run=cmd_baseline)
    p = sub.add_parser("decomposition", help="the ANCF decomposition study against reference records (JSON)",
                       description="Run a campaign's ANCF decomposition study (spatial and temporal parts of the "
                       "dynamic gap) against reference records in a JSON file and print its section.")
    p.add_argument("--campaign", type=Path, default=None, help="campaign file (default paper.toml)")
    p.add_argument("--reference-json", type=Path, required=True,
                   help="a list of records with tip_mass, profile, t, w, first_in_plane_frequency")
    p.add_argument("--cache", type=Path, default=None, help="results cache folder (default reports/cache)")
    p.add_argument("--rows-json", type=Path, help="write the decomposition rows here")
    p.set_defaults(run=cmd_decomposition)
    p = sub.add_parser("compare", help="two campaigns' results, number by number (exit 1 when they differ)",
                       description="Compare every number of two results.json files (with their results.npz), "
                       "wall times, cache keys and provenance left out.")
    p.add_argument("old", type=Path, help="the first results.json")
    p.add_argument("new", type=Path, help="the second results.json")
    p.add_argument("--rtol", type=float, default=0.0, help="relative tolerance (default 0: bit for bit)")
    p.set_defaults(run=cmd_compare)
    args = parser.parse_args(argv)
    import signal
    import threading
    before = signal.getsignal(signal.SIGINT) if threading.current_thread() is threading.main_thread() else None
    try:
        with _terminate_as_interrupt():
            return _run(args)
    finally:
        if argv is not None and before is not None:      # called from Python, not as the command: its Ctrl-C back
            signal.signal(signal.SIGINT, before)


def _terminate(signum, frame):
    raise KeyboardInterrupt("terminated (SIGTERM); every step that finished is kept")


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM ends a command as Ctrl-C does (every thread and solid child stopped, what finished kept,
    exit 130), on the main thread, the previous handler restored after."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run(args) -> int:
    try:
        return args.run(args)
    except (ProblemError, ConvergenceError, ValueError, SolidFailed) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        where = err.filename or "a file"
        print(f"error: {where}: {err.strerror or err} (the file system refused it: check the path, its "
              "permissions and the free space)", file=sys.stderr)
        return 3
    except KeyboardInterrupt as err:
        print(f"\ninterrupted: {str(err) or 'nothing half-written is kept'}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
