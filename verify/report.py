"""The report: the page shell (its verdict, facts, contents, provenance) around the studies' sections.

write_report(results, verdict) writes index.html, summary.md, results.json (its long series in
results.npz beside it: verify/stored.py), each study's figures and files (verify/studies/: section),
into a temporary folder moved into place whole; load_results reads a results.json back and judges it
again (a stored verdict is never trusted).
"""
from __future__ import annotations

import errno
import html
import json
import math
import os
from pathlib import Path

from problem.files import REPORTS, atomic_directory, check_can_create, write_json_atomic, write_text_atomic

from . import glance, stored
from .compare import differences
from .page import STYLE, Section, md_section_html, toc_html, with_anchors
from .studies import STUDIES, study_name
from .verdict import PARTS, blocked, evaluate, headline

# --- The report ----------------------------------------------------------------------------------

class VerdictMismatch(Exception):
    """A stored verdict that its own stored results do not give (verify/verdict.py judged them again)."""


def load_results(path) -> tuple[dict, dict]:
    """(results, verdict) of a results.json that write_report wrote, the verdict judged again from the
    results by the one rule (verify.verdict.evaluate): a stored verdict is never trusted. ValueError
    saying what is wrong with the file; VerdictMismatch when the stored verdict is not the one its
    results give."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} does not exist: give the results.json of a campaign's report directory "
                         "(reports/<name>/results.json)")
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, dict):
            raise TypeError
        data = _with_archive(path, data)
        results, stored_verdict = data["results"], data["verdict"]
        if not isinstance(results, dict) or not isinstance(stored_verdict, dict):
            raise TypeError
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is not valid JSON ({err}); rerun the campaign to write it again") from None
    except RecursionError:
        raise ValueError(f"{path} is nested too deeply to be a campaign's results.json; rerun the campaign to "
                         "write it again") from None
    except (KeyError, TypeError):
        raise ValueError(f"{path} is not a campaign's results.json (it needs 'results' and 'verdict'); "
                         "rerun the campaign with this version to write one") from None
    bad = _not_finite(results, "results")
    if bad:
        raise ValueError(f"{path}: {bad} is not a finite number; a campaign writes none, so the file was changed: "
                         "rerun the campaign to write it again")
    try:
        verdict = evaluate(results)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, ZeroDivisionError) as err:
        what = f"the field {err.args[0]!r} is missing" if isinstance(err, KeyError) else f"{type(err).__name__}: {err}"
        raise ValueError(f"{path}: its results cannot be judged ({what}); rerun the campaign with this version "
                         "to write them again") from None
    differ = _verdict_difference(stored_verdict, verdict)
    if differ:
        raise VerdictMismatch(f"{path}: the stored verdict is not the one its results give ({differ}); the report "
                              "is not rebuilt from it: rerun the campaign")
    return results, verdict


def _with_archive(path: Path, data: dict) -> dict:
    """results.json with its series put back from the archive beside it (verify/stored.py), which must be
    the one written with it (its SHA-256)."""
    archive = data.pop("archive", None)
    if archive is None:
        return data
    if not isinstance(archive, dict) or archive.get("file") != stored.ARCHIVE:
        raise ValueError(f"{path}: its 'archive' entry must name {stored.ARCHIVE}, got {archive!r}")
    blob_path = path.parent / stored.ARCHIVE
    if not blob_path.is_file():
        raise ValueError(f"{path}: its series are in {blob_path}, which is missing: copy the report folder whole")
    blob = blob_path.read_bytes()
    if stored.digest(blob) != archive.get("sha256"):
        raise ValueError(f"{blob_path} is not the archive written with {path} (its SHA-256 differs): copy the "
                         "report folder whole, or rerun the campaign")
    try:
        arrays = stored.read_archive(blob)
    except (OSError, ValueError, KeyError) as err:
        raise ValueError(f"{blob_path} cannot be read ({err}); rerun the campaign") from None
    return stored.join(data, arrays)


def _not_finite(x, where: str) -> str | None:
    """The first path in a results tree to a number that is not finite (NaN, inf), or None."""
    if isinstance(x, float):
        return None if math.isfinite(x) else where
    if isinstance(x, dict):
        return next((b for k, v in x.items() if (b := _not_finite(v, f"{where}.{k}"))), None)
    if isinstance(x, list):
        return next((b for i, v in enumerate(x) if (b := _not_finite(v, f"{where}[{i}]"))), None)
    return None


# A verdict judged again on another machine (another numpy, BLAS or Python) differs from the stored one
# at round-off, some 1e-15 relative; an edited number differs by far more.
VERDICT_RTOL = 1e-9


def _verdict_difference(kept: dict, verdict: dict) -> str | None:
    """What differs between a stored verdict and the one judged again, naming the part; None if they
    agree (every number within VERDICT_RTOL, everything else equal)."""
    same = lambda a, b: not differences({"v": a}, {"v": b}, rtol=VERDICT_RTOL)
    if same(kept, verdict):
        return None
    for part in PARTS:
        a, b = kept.get(part), verdict.get(part)
        if same(a, b):
            continue
        if not isinstance(a, dict) or not isinstance(b, dict):
            return f"{part}: stored {'none' if not a else 'present'}, judged again {'none' if not b else 'present'}"
        if a.get("passed") != b.get("passed"):
            first = (b.get("failing") or a.get("failing") or ["-"])[0]
            return (f"{part}: stored {'PASS' if a.get('passed') else 'FAIL'}, judged again "
                    f"{'PASS' if b.get('passed') else 'FAIL'}: {first}")
        return f"{part}: its numbers differ from those its results give"
    return "its overall verdict or notes differ from those its results give"


VERDICT_CLASS = {"PASS": "pass", "FAIL": "failv", "INCOMPLETE": "incompletev"}     # the verdict line's style
REPORT_MARKER = ".boomcheck-report"     # the file write_report puts into every report folder it writes


def check_report_folder(out: Path, cache: Path | None = None) -> Path:
    """The report folder, checked before any work: a new or empty folder, or one this suite wrote (it
    holds REPORT_MARKER), whose parent can be written; the report replaces it whole, so a folder of anyone
    else's is refused, naming files that would be lost, and so is a results cache inside it. OSError
    (naming the path) when the file system refuses, ValueError when the folder is someone else's."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is a file, not a folder for the report", str(out))
    if out.is_dir() and any(out.iterdir()) and not (out / REPORT_MARKER).is_file():
        names = sorted(p.name for p in out.iterdir())
        raise ValueError(f"--out {out} holds files that this suite did not write ({', '.join(names[:5])}"
                         f"{', ...' if len(names) > 5 else ''}; no {REPORT_MARKER}): a report replaces its folder "
                         "whole, and they would be lost; give a new folder, or move them away")
    if cache is not None and Path(cache).resolve().is_relative_to(out.resolve()):
        raise ValueError(f"--cache {cache} lies inside the report folder {out}, which every report replaces whole: "
                         "give a cache folder outside it")
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is a file, so the report folder cannot be made in it", str(parent))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, "cannot be written, so the report folder cannot be made in it",
                              str(parent))
    check_can_create(out)                 # and something can really be made there (/proc, a read-only mount)
    return out


def write_report(results: dict, verdict: dict, out_dir: Path | None = None) -> Path:
    """Write index.html, summary.md, results.json (+ results.npz) and every study's section, figures and
    files; return the directory. verdict: verify.verdict.evaluate(results), computed once by the caller
    and stored here as it is."""
    c = results["campaign"]
    final = Path(out_dir or REPORTS / c["name"])
    title_line = headline(verdict)
    left_out = blocked(results)
    with atomic_directory(final) as out:           # the report is moved into place whole (problem/files.py)
        sections = [s for s in [incomplete_section(results, left_out)]
                    + [study.section(results, verdict, out) for study in STUDIES
                       if study_name(study) not in left_out] if s]
        figures = [f for s in sections for f in s.figures]
        facts = ([f"Beyond the range of the small-deformation models, as estimated before the run: {n}"
                  for n in c.get("range_notes", [])] + [f for s in sections for f in s.facts] + verdict["notes"])
        if verdict["small_deformation"]:
            facts.append(f"Beyond the small-deformation assumption ({len(verdict['small_deformation'])} cases): "
                         + "; ".join(verdict["small_deformation"][:5])
                         + ("; ..." if len(verdict["small_deformation"]) > 5 else ""))
        if not verdict["passed"]:
            facts += [f"INCOMPLETE {f}" for f in verdict.get("incomplete") or []]
        prov = results["provenance"]
        at_a_glance = glance.markdown(glance.rows(verdict, results))    # the gate's rows; each case in its section
        md = ([f"# {c['title']}", "", f"**{title_line}**", ""] + at_a_glance + ([""] if at_a_glance else [])
              + [f"- {f}" for f in facts] + [""])
        for s in sections:
            md += s.markdown + ([""] if s.markdown else [])
        md += ["## Figures", ""] + [f"![{f.name}]({f.name})" for f in figures]
        md += ["", "## Provenance", "", "```", json.dumps(prov, indent=1, sort_keys=True), "```", ""]
        for f in figures:
            write_text_atomic(out / f.name, f.data, mode="wb")
        skeleton, arrays = stored.split({"results": results, "verdict": verdict})     # verify/stored.py
        blob = stored.archive_bytes(arrays)
        write_text_atomic(out / stored.ARCHIVE, blob, mode="wb")
        write_json_atomic(out / "results.json", {**skeleton, "archive": {"file": stored.ARCHIVE,
                                                                         "sha256": stored.digest(blob)}})
        write_text_atomic(out / "summary.md", "\n".join(md))
        write_text_atomic(out / REPORT_MARKER, "a boomcheck report folder: the next report replaces it whole\n")
        write_text_atomic(out / "index.html", _html(c["title"], title_line, verdict["outcome"], facts,
                                                   [s.html for s in sections], prov, md_section_html(at_a_glance)))
    return final


def incomplete_section(results: dict, left_out: dict):
    """The units of work that could not be computed and the studies left out for them (verify/verdict.py
    blocked), first in the report; None when everything was computed."""
    if not left_out:
        return None
    failed = results.get("incomplete") or []
    md = ["## Incomplete: what could not be computed", "",
          "These units of work failed; every other result of the campaign is in this report. The studies "
          "below are not judged and their sections are left out, so the verdict is not PASS. Rerun after "
          "the cause is removed: every finished unit is cached.", "",
          "| study | unit of work | what went wrong |", "|---|---|---|"]
    md += [f"| {f['study']} | {f['unit']} | {f['error'].replace('|', '/')} |" for f in failed]
    others = [(name, why) for name, why in left_out.items() if name not in {f["study"] for f in failed}]
    if others:
        md += ["", "Left out as well, for they use those results:", "", "| study | why |", "|---|---|"]
        md += [f"| {name} | {why} |" for name, why in others]
    return Section(markdown=md, html=md_section_html(md))


def _html(title: str, verdict_line: str, outcome: str, facts, bodies, prov, glance_html: str = "") -> str:
    """The page: title, verdict, the gate's rows at a glance, facts, the contents, each section, the
    provenance."""
    body, toc = with_anchors("".join(bodies) + "<h2>Provenance</h2><pre>"
                             + html.escape(json.dumps(prov, indent=1, sort_keys=True)) + "</pre>")
    return "".join([
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{STYLE}</style></head><body><h1>{html.escape(title)}</h1>",
        f"<p class='verdict {VERDICT_CLASS[outcome]}'>{html.escape(verdict_line)}</p>{glance_html}<ul>"
        + "".join(f"<li>{html.escape(f)}</li>" for f in facts) + "</ul>",
        toc_html(toc), body, "</body></html>"])
