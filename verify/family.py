"""The family of booms: one campaign per member of verify/campaigns/family.toml, and one summary page.

`load_family(path)` reads the table: [family] (name, title, ci: the members CI runs), [template] (the
tables every member's campaign starts from) and each [[member]] (name, title, and the campaign tables it
gives over the template's, key by key). `run_family` runs the chosen members' campaigns (run_member, the
job of one member) one after another, or as independent jobs on dask.distributed (verify/cluster.py:
--jobs N, --scheduler ADDRESS), each into its own report folder (<out>/<name>/) on one results cache,
and writes the summary
(<out>/index.html, summary.md, family.json): per member its proportions, each gate row's worst error
bound against its tolerance and its verdict, the references' own errors, wall time and peak memory.

A member is a unit of the family as a unit of work is of a campaign: one that is refused (its loads far
beyond the models' range) or whose campaign cannot finish costs only itself; its row says why.

`write_campaigns` writes the members' campaigns as campaign files (for `boomcheck campaign`, one job of a
Slurm array each), and `summary_from_reports` the summary from their reports' results.json.
"""
from __future__ import annotations

import contextlib
import html
import json
import re
import time
from pathlib import Path

from problem.boom import ProblemError, read_toml
from problem.checks import names
from problem.files import write_json_atomic, write_text_atomic

from . import cluster
from .cache import ResultCache
from .campaign import campaign_from_data, run_campaign
from .config import CampaignError, slug, text, toml_text, value
from .page import STYLE, md_section_html
from .report import VerdictMismatch, check_report_folder, load_results, write_report
from .studies import study_name
from .verdict import JUDGED, blocked, evaluate, headline

FAMILY = Path(__file__).resolve().parent / "campaigns" / "family.toml"
FAMILY_KEYS = ("name", "title", "ci")
MEMBER_KEYS = ("name", "title")                 # and the campaign tables it gives over the template's
TEMPLATE_TABLES = ("static", "reference", "acceptance", "dynamic", "quick", "split_study")
MAX_MEMBERS = 64


def load_family(path=FAMILY) -> dict:
    """{name, title, ci, members: {name: campaign tables}} of a family file, every member's campaign
    checked (verify.campaign.campaign_from_data) before any work; CampaignError naming file, member and key."""
    src = str(path)
    try:
        data = read_toml(path, "family file")
    except ProblemError as err:
        raise CampaignError(str(err)) from None
    unknown = set(data) - {"family", "template", "member"}
    if unknown:
        raise CampaignError(f"{src}: unknown table [{sorted(unknown)[0]}]; a family file has [family], [template] "
                            "and [[member]]")
    head, template, members = data.get("family", {}), data.get("template", {}), data.get("member", [])
    if not isinstance(head, dict) or not isinstance(template, dict) or not isinstance(members, list):
        raise CampaignError(f"{src}: [family] and [template] are tables, [[member]] an array of tables")
    for key in head:
        if key not in FAMILY_KEYS:
            raise CampaignError(f"{src}: unknown key {key!r} in [family]; it takes {', '.join(FAMILY_KEYS)}")
    for table in template:
        if table not in TEMPLATE_TABLES:
            raise CampaignError(f"{src}: unknown table [template.{table}]; the template takes "
                                f"{', '.join(TEMPLATE_TABLES)} (a member gives its own [boom] and name)")
    if not 1 <= len(members) <= MAX_MEMBERS:
        raise CampaignError(f"{src}: a family has 1 to {MAX_MEMBERS} [[member]] tables, got {len(members)}")
    out = {}
    for i, member in enumerate(members):
        where = f"{src}: [[member]] {i + 1}"
        if not isinstance(member, dict):
            raise CampaignError(f"{where} must be a table")
        name = slug(member.get("name"), where, "name")
        if name in out:
            raise CampaignError(f"{where}: the name {name!r} is given twice")
        where = f"{src}: member {name!r}"
        tables = {"campaign": {"name": name, "title": text(member.get("title", name), where, "title")}}
        for table, keys in template.items():
            tables[table] = dict(keys)
        for table, keys in member.items():
            if table in MEMBER_KEYS:
                continue
            if not isinstance(keys, dict):
                raise CampaignError(f"{where}: {table} must be a table of the campaign's [{table}] keys, got {keys!r}")
            tables[table] = tables.get(table, {}) | keys
        campaign_from_data(tables, where)             # every member checked before any work
        out[name] = tables
    ci = value(head, "ci", src, lambda v: names(v, out, "member", empty=True, unique=False), [], "[family] ci")
    return {"name": slug(head.get("name", "family"), src), "title": text(head.get("title", "A family of booms"),
                                                                          src, "[family] title"),
            "ci": list(ci), "members": out, "source": src}


def proportions(boom) -> dict:
    """What puts a boom in the family: L/h, the section, the walls' h/t, the pin's share of L, its mass."""
    walls = (boom.height / boom.flange_thickness, boom.width / boom.web_thickness) if boom.section == "box" else None
    return {"L_over_h": boom.length / boom.height, "section": boom.section,
            "h_over_t": max(walls) if walls else None, "pin_over_L": boom.pin_distance / boom.length,
            "boom_mass": boom.density * boom.area * boom.length}


def member_row(name: str, campaign, results: dict | None, verdict: dict | None, seconds: float,
               error: str | None = None) -> dict:
    """One member's line of the summary: its proportions, the gate rows (worst bound, tolerance, verdict),
    the references' own errors, wall time and peak memory (the family process and its largest child so far)."""
    row = {"name": name, "title": campaign.title if campaign else name, "seconds": seconds, "error": error}
    if campaign is not None:
        row |= proportions(campaign.boom) | {"tip_masses": list(campaign.tip_masses),
                                             "angles_deg": list(campaign.angles_deg)}
    if verdict is None:
        row["outcome"] = "INCOMPLETE" if campaign is not None else "REFUSED"
        return row
    row["outcome"] = verdict["outcome"]
    row["incomplete"] = verdict.get("incomplete") or []
    rows = {}
    for s in JUDGED:
        part = verdict.get(s.KEY)
        if not part:
            if study_name(s) in blocked(results):
                rows[s.KEY] = {"verdict": "INCOMPLETE"}
            continue
        bound, tolerance = _worst(part)
        rows[s.KEY] = {"verdict": "FAIL" if part["failing"] else "PASS", "worst_bound": bound,
                       "tolerance": tolerance, "reference_error": _reference_error(part)}
    row["gate"] = rows
    peak = results["run"]["peak_memory_bytes"]
    row["peak_memory_bytes"] = max(peak["campaign_process"], peak["largest_subprocess"])
    return row


def _worst(part: dict) -> tuple[float | None, float | None]:
    """(bound, tolerance) of the criterion of a part of the verdict nearest its tolerance or furthest past
    it (the largest bound / tolerance; a bound is the measured error plus the reference's own, and each
    criterion has its tolerance, the part's by default), whatever the part's layout."""
    worst = (None, None)
    for r in part.get("rows", []) + part.get("checks", []):
        b, tol = r.get("error_bound", r.get("bound")), r.get("tolerance", part.get("tolerance"))
        if isinstance(b, (int, float)) and isinstance(tol, (int, float)) and tol > 0:
            if worst[0] is None or b / tol > worst[0] / worst[1]:
                worst = (float(b), float(tol))
    return worst


def _reference_error(part: dict) -> float | None:
    """The largest own error of the reference a part of the verdict holds."""
    own = [r.get("ref_error", r.get("reference_error", r.get("error_nonlinear")))
           for r in part.get("rows", []) + part.get("checks", [])]
    own = [float(x) for x in own if isinstance(x, (int, float))]
    return max(own) if own else None


def run_member(name: str, tables: dict, source: str, quick: bool, out: Path, cache_dir: Path, force: bool = False,
               progress=None) -> dict:
    """One member's campaign (its tables, from load_family) into out/<name>/, its report as `boomcheck
    campaign` writes it, on the results cache in cache_dir; its row of the summary (member_row). A member
    refused or whose campaign cannot be built costs only itself: its row says why. The job of a member,
    run in this process one after another or by an engine as independent jobs (verify/cluster.py): a
    top-level function of plain data. progress: where its lines go; None: into out/<name>.log (a job
    beside others, whose lines would mix with its own)."""
    if progress is None:
        out.mkdir(parents=True, exist_ok=True)
        with open(out / f"{name}.log", "w") as log, contextlib.redirect_stdout(log):
            return run_member(name, tables, source, quick, out, cache_dir, force, lambda s: print(s, flush=True))
    t0, campaign = time.perf_counter(), None
    try:
        campaign = campaign_from_data(tables, f"{source}: member {name!r}", quick)
        for note in campaign.range_notes:
            progress(f"warning: {note}")
        target = check_report_folder(out / name, cache_dir)
        results = run_campaign(campaign, force=force, progress=progress, cache=ResultCache(cache_dir))
        verdict = evaluate(results)
        write_report(results, verdict, target)
        progress(headline(verdict))
        return member_row(name, campaign, results, verdict, time.perf_counter() - t0)
    except (CampaignError, ProblemError) as err:
        progress(f"member {name} refused: {err}")
        return member_row(name, campaign, None, None, time.perf_counter() - t0, str(err))


def run_family(family: dict, names, quick: bool, out: Path, cache, force: bool = False, progress=print,
               jobs: int = 1, scheduler: str | None = None) -> list[dict]:
    """Each named member's campaign into out/<name>/ (run_member), then the summary; the rows of the
    summary, in the order of names. jobs 1 and no scheduler: one member after another in this process;
    else as independent jobs on dask.distributed (verify/cluster.py), each member's lines in out/<name>.log.
    The summary is written here after each member ends, its rows always in the family's order."""
    jobs = check_jobs(jobs)
    directory = Path(getattr(cache, "directory", cache))
    for name in names:                          # every report folder checked before any work
        check_report_folder(out / name, directory)
    calls = {name: (name, family["members"][name], family["source"], quick, out, directory, force) for name in names}
    rows: dict = {}

    def done(name: str, row: dict | None, lost: str | None = None) -> None:
        if row is None:                         # its job's worker was lost: the member is incomplete
            row = member_row(name, campaign_from_data(family["members"][name], name, quick), None, None, 0.0, lost)
        rows[name] = row
        write_summary(family, with_earlier(family, [rows[n] for n in names if n in rows], out, quick), out, quick)

    if jobs == 1 and scheduler is None:
        for k, name in enumerate(names, 1):
            progress(f"\n=== family member {k} of {len(names)}: {name} ===")
            done(name, run_member(*calls[name], progress=progress))
        return [rows[n] for n in names]
    with cluster.engine(jobs, scheduler) as client:
        progress(f"{len(names)} members as independent jobs {cluster.where(client, scheduler)}; each member's "
                 f"lines in {out}/<name>.log")

        def ended(name: str, row: dict | None, lost: str | None) -> None:
            done(name, row, lost)
            progress(f"member {name}: {rows[name]['outcome']} ({rows[name]['seconds']:.0f} s)"
                     + (f": {rows[name]['error']}" if rows[name].get("error") else ""))

        cluster.run_jobs(client, run_member, calls, ended)
    return [rows[n] for n in names]


def check_jobs(jobs) -> int:
    """--jobs: a whole number of at least 1 (ValueError otherwise)."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"--jobs must be a whole number of at least 1, got {jobs!r}")
    return jobs


def write_campaigns(family: dict, names, folder: Path) -> list[Path]:
    """Each named member's campaign (the template's tables with its own over them) as folder/<name>.toml,
    a campaign file of its own: `boomcheck campaign folder/<name>.toml --out <out>/<name>`, one job of a
    Slurm array each, then `boomcheck family --summary-only --out <out>` (summary_from_reports). The files."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names:
        path = folder / f"{name}.toml"
        write_text_atomic(path, f"# {family['source']}: member {name!r}, its campaign as run by boomcheck family\n"
                          + toml_text(family["members"][name]))
        written.append(path)
    return written


def summary_from_reports(family: dict, names, quick: bool, out: Path) -> list[dict]:
    """The summary of the named members from their reports (out/<name>/results.json, written by
    `boomcheck campaign` or by run_family), each judged again (verify/report.py load_results); a member
    without a report, or whose report cannot be read, is INCOMPLETE and its row says why. The rows."""
    rows = []
    for name in names:
        campaign = campaign_from_data(family["members"][name], f"{family['source']}: member {name!r}", quick)
        try:
            results, verdict = load_results(out / name / "results.json")
        except (ValueError, VerdictMismatch) as err:     # missing, damaged, its stored verdict not its results'
            rows.append(member_row(name, campaign, None, None, 0.0, str(err)))
            continue
        rows.append(member_row(name, campaign, results, verdict, float(results["run"]["wall_seconds"])))
    write_summary(family, with_earlier(family, rows, out, quick), out, quick)
    return rows


def with_earlier(family: dict, rows: list[dict], out: Path, quick: bool) -> list[dict]:
    """rows with those of the family's other members from an earlier run into the same folder (its
    family.json, the same family and --quick, each row's report folder still there), in the family's
    order: a run of some members (--only) updates their rows and keeps the rest. A damaged or foreign
    family.json is ignored."""
    try:
        earlier = json.loads((out / "family.json").read_text())
        kept = earlier["members"] if earlier.get("family") == family["name"] and earlier.get("quick") == quick else []
        kept = [r for r in kept if isinstance(r, dict) and r.get("name") in family["members"]
                and r.get("gate") is not None and (out / r["name"] / "results.json").is_file()]
    except (OSError, ValueError, RecursionError, KeyError, TypeError, AttributeError):
        kept = []
    by_name = {r["name"]: r for r in kept} | {r["name"]: r for r in rows}
    return [by_name[n] for n in family["members"] if n in by_name]


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.3f} %"


GATE_NAMES = {"static": "static, N = 28", "dynamic": "dynamic", "second_order": "second order",
              "element": "element row"}


def summary_lines(family: dict, rows: list[dict], quick: bool) -> list[str]:
    """The summary as Markdown: one line per member."""
    keys = [k for k in GATE_NAMES if any(k in (r.get("gate") or {}) for r in rows)]
    head = ["member", "L/h", "section", "h/t", "pin / L", "tip masses (kg)", "angles (deg)"]
    head += [f"{GATE_NAMES[k]}: bound / tol. (ref. own)" for k in keys] + ["verdict", "wall (s)", "peak so far (GB)"]
    md = [f"# {family['title']}", "", f"{len(rows)} members{' (--quick)' if quick else ''}; each member's report "
          "is in its own folder. A gate row's figure is its worst error bound (the measured error plus the "
          "reference's own, verify/rule.py) against its tolerance, with the reference's largest own error. "
          "Peak memory is that of the process that ran the member, so far (the largest of it and its solid "
          "subprocesses when the member ended): a process runs its members one after another (one for the "
          "family; one per worker with --jobs).", "",
          "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        line = [f"[{r['name']}]({r['name']}/index.html)" if r.get("gate") is not None else r["name"]]
        line += [f"{r['L_over_h']:.0f}", r["section"], "-" if r["h_over_t"] is None else f"{r['h_over_t']:.0f}",
                 f"{r['pin_over_L']:.2f}", ", ".join(f"{m:g}" for m in r["tip_masses"]),
                 ", ".join(f"{a:g}" for a in r["angles_deg"])] if "L_over_h" in r else ["-"] * 6
        for k in keys:
            g = (r.get("gate") or {}).get(k)
            line.append("-" if not g else g["verdict"] if g["verdict"] == "INCOMPLETE" else
                        f"{g['verdict']} {_pct(g['worst_bound'])} / {_pct(g['tolerance'])} "
                        f"({_pct(g['reference_error'])})")
        peak = r.get("peak_memory_bytes")
        line += [r["outcome"], f"{r['seconds']:.0f}", "-" if peak is None else f"{peak / 1e9:.2f}"]
        md.append("| " + " | ".join(line) + " |")
    notes = [f"- {r['name']}: {r['error']}" for r in rows if r.get("error")]
    notes += [f"- {r['name']}: incomplete: {i}" for r in rows for i in r.get("incomplete") or []]
    return md + ([""] + notes if notes else [])


def write_summary(family: dict, rows: list[dict], out: Path, quick: bool) -> None:
    """index.html, summary.md and family.json in out (each member's report folder beside them)."""
    md = summary_lines(family, rows, quick)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "summary.md", "\n".join(md) + "\n")
    write_json_atomic(out / "family.json", {"family": family["name"], "quick": quick, "members": rows})
    body = re.sub(r"\[([A-Za-z0-9_-]+)\]\(([A-Za-z0-9_-]+)/index\.html\)", r"<a href='\2/index.html'>\1</a>",
                  md_section_html(md[1:]))
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(family['title'])}</title>"
            f"<style>{STYLE}</style></head><body><h1>{html.escape(family['title'])}</h1>{body}</body></html>")
    write_text_atomic(out / "index.html", page)


def exit_status(rows: list[dict]) -> int:
    """1 when a member's verdict failed, else 4 when one is incomplete or refused, else 0."""
    outcomes = {r["outcome"] for r in rows}
    return 1 if "FAIL" in outcomes else 4 if outcomes - {"PASS"} else 0
