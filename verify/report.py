"""The campaign's report: a self-contained HTML page, a Markdown summary, CSV and JSON numbers.

Everything goes to reports/<campaign name>/: index.html (figures embedded, opens offline),
summary.md, cases.csv, results.json, and the figures as PNG files.
"""
from __future__ import annotations

import base64
import dataclasses
import csv
import html
import io
import json
import math
import re
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402,F401 (matplotlib.ticker.NullFormatter)

from . import dynamic as dynamic_part  # noqa: E402
from . import elements, metrics, split_study, stored  # noqa: E402
from problem.files import atomic_directory, write_json_atomic, write_text_atomic  # noqa: E402

from .cache import ROOT  # noqa: E402

REPORTS = ROOT / "reports"


# --- Figures -------------------------------------------------------------------------------------

# Legibility at 100 % zoom in a 1400 px window: figures are drawn at DPI and shown at their own pixel
# size (no CSS down-scaling up to CONTENT_WIDTH px), so a font of F points is F * DPI / 72 px on the
# screen; the smallest text is MIN_FONT_PT. Half-width figures are HALF_WIDTH inches wide (two side by
# side), full-width ones FULL_WIDTH inches.
DPI = 100
MIN_FONT_PT = 8.5
CONTENT_WIDTH = 1300                 # px, the report's column (body max-width)
HALF_WIDTH, FULL_WIDTH = 6.2, 12.6   # inches
plt.rcParams.update({"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 9.5,
                     "xtick.labelsize": 10, "ytick.labelsize": 10, "figure.titlesize": 13})


def _smallest_font_px(fig) -> float:
    """The smallest visible text of a figure, in pixels of the saved image."""
    sizes = [t.get_fontsize() for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text()]
    return min(sizes, default=MIN_FONT_PT) * DPI / 72


def _png(fig) -> bytes:
    """The figure as PNG, its smallest font (px) recorded in a tEXt chunk (min_font_px) for the report."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight",
                metadata={"min_font_px": f"{_smallest_font_px(fig):.2f}"})
    plt.close(fig)
    return buf.getvalue()


def png_text(png: bytes) -> dict:
    """The tEXt chunks of a PNG (keyword -> text)."""
    out, pos = {}, 8
    while pos + 8 <= len(png):
        length = int.from_bytes(png[pos:pos + 4], "big")
        kind, data = png[pos + 4:pos + 8], png[pos + 8:pos + 8 + length]
        if kind == b"tEXt" and b"\0" in data:
            key, value = data.split(b"\0", 1)
            out[key.decode("latin-1")] = value.decode("latin-1")
        if kind == b"IEND":
            break
        pos += 12 + length
    return out


def image_size(data: bytes) -> tuple[int, int]:
    """(width, height) in pixels of a PNG or GIF."""
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    if data[:4] == b"GIF8":
        return int.from_bytes(data[6:8], "little"), int.from_bytes(data[8:10], "little")
    raise ValueError("not a PNG or GIF image")


def figure_deflection_vs_angle(rows, mass):
    """The paper's Figs. 4 and 5: w against the boom angle, a line per N, reference and beam theory."""
    fig, ax = plt.subplots(figsize=(HALF_WIDTH, 4.2))
    sel = [r for r in rows if r["tip_mass"] == mass]
    for n in sorted({r["n_nodes"] for r in sel}):
        pts = sorted((r["angle_deg"], 1e3 * r["w_newton"]) for r in sel if r["n_nodes"] == n)
        ax.plot(*zip(*pts), marker="o", ms=3, lw=1, label=f"ANCF N = {n}")
    ref = sorted({(r["angle_deg"], 1e3 * r["w_ref"]) for r in sel})
    label = "3D solid (reference)" if sel[0]["reference"] == "solid" else f"reference: {sel[0]['reference']}"
    ax.plot(*zip(*ref), "k-", lw=2.2, alpha=0.6, label=label)
    eb = sorted({(r["angle_deg"], 1e3 * r["w_euler_bernoulli"]) for r in sel})
    ax.plot(*zip(*eb), "k--", lw=1, label="Euler-Bernoulli")
    ax.set(xlabel="boom angle phi (deg)", ylabel="tip deflection w (mm)",
           title=f"Tip deflection, tip mass {mass:g} kg")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=MIN_FONT_PT + 0.5)
    return _png(fig)


def figure_mesh_convergence(results, ref):
    levels = list(results["campaign"]["solid_levels"])
    if len(levels) < 2:
        return None
    nx = [results["solid_levels"][lv]["cells"][0] for lv in levels]
    fig, ax = plt.subplots(figsize=(HALF_WIDTH, 4.2))
    for case, r in sorted(ref.items()):
        d = [abs(r["levels"][lv] - r["w"]) / abs(r["w"]) for lv in levels]
        if all(x > 0 for x in d[:-1]):
            ax.loglog(nx[:len(d)], [max(x, 1e-12) for x in d], marker="o", ms=3, lw=0.8,
                      label=f"{case[0]:g} deg, {case[1]:g} kg")
    ax.axhline(results["campaign"]["reference_error_target"], color="r", ls="--", lw=1, label="0.1 % target")
    ax.set(xlabel="cells along the boom n_x", ylabel="|w_level - w_ref| / |w_ref|",
           title="3D reference: mesh convergence")
    ax.set_xticks(nx, [str(n) for n in nx])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=MIN_FONT_PT, ncol=2)
    return _png(fig)


def figure_nonlinear_gap(gaps):
    if not gaps:
        return None
    fig, ax = plt.subplots(figsize=(HALF_WIDTH, 4.2))
    for mass in sorted({m for _, m in gaps}):
        pts = sorted((a, 100 * g["gap"]) for (a, m), g in gaps.items() if m == mass)
        ax.plot(*zip(*pts), marker="o", label=f"m = {mass:g} kg")
    ax.set(xlabel="boom angle phi (deg)", ylabel="(w_nonlinear - w_linear) / |w_linear| (%)",
           title="What the small-deformation assumption costs (3D solid)")
    ax.grid(alpha=0.3)
    ax.legend()
    return _png(fig)


# --- Tables --------------------------------------------------------------------------------------

def _fmt(x, spec):
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def gated_table(rows):
    """Markdown rows of the N = gated cases: the acceptance table."""
    lines = ["| angle (deg) | tip mass (kg) | w ANCF (mm) | w reference (mm) | reference's own error (%) "
             "| relative error (%) | error + own error (%) | result |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r["gated"]), key=lambda r: (r["tip_mass"], r["angle_deg"])):
        lines.append(f"| {r['angle_deg']:g} | {r['tip_mass']:g} | {1e3 * r['w_ancf']:.3f} | "
                     f"{1e3 * r['w_ref']:.3f} | {_fmt(100 * r['ref_error'], '.3f')} | "
                     f"{100 * r['rel_error']:.3f} | {_fmt(100 * r['error_bound'], '.3f')} | "
                     f"{'pass' if r['passed'] else 'FAIL'} |")
    return lines


def all_cases_table(rows):
    lines = ["| N | angle (deg) | tip mass (kg) | w Newton (mm) | w split (mm) | split - Newton (mm) "
             "| w reference (mm) | relative error (%) |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["tip_mass"], r["angle_deg"], r["n_nodes"])):
        lines.append(f"| {r['n_nodes']} | {r['angle_deg']:g} | {r['tip_mass']:g} | {1e3 * r['w_newton']:.4f} | "
                     f"{1e3 * r['w_split']:.4f} | {1e3 * r['split_minus_newton']:.1e} | {1e3 * r['w_ref']:.4f} | "
                     f"{100 * r['rel_error']:.3f} |")
    return lines


def reference_table(results, ref, supports, gaps):
    levels = list(results["campaign"]["solid_levels"])
    head = ["angle (deg)", "mass (kg)"] + [f"{lv} (mm)" for lv in levels] + [
        "extrapolated (mm)", "est. error (%)", "order", "Euler-Bernoulli (mm)", "Timoshenko nu=0.3 (mm)",
        "support diff. (%)", "nonlinear gap (%)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    beam = {(b["angle_deg"], b["tip_mass"]): b for b in results["beam_theory"]}
    for case, r in sorted(ref.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        b = beam[case]
        cells = [f"{case[0]:g}", f"{case[1]:g}"] + [f"{1e3 * r['levels'][lv]:.4f}" for lv in levels] + [
            f"{1e3 * r['w']:.4f}", _fmt(100 * r["error"], ".4f"), _fmt(r["order"], ".2f"),
            f"{1e3 * b['euler_bernoulli']:.4f}", f"{1e3 * b['timoshenko']:.4f}",
            _fmt(100 * supports[case], ".4f") if supports else "not run",
            _fmt(100 * gaps[case]["gap"], ".4f") if gaps and case in gaps else "not run"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _md_section_html(lines):
    """Markdown of headings, paragraphs and tables (as report_lines writes them) as HTML."""
    out, table = [], []
    for line in lines + [""]:
        if line.startswith("|"):
            table.append(line)
            continue
        if table:
            out.append(_md_to_html_table(table))
            table = []
        if line.startswith("## "):
            out.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("### "):
            out.append(f"<h3>{html.escape(line[4:])}</h3>")
        elif line:
            out.append("<p>" + re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", html.escape(line)) + "</p>")
    return "".join(out)


def _md_to_html_table(lines):
    rows = [ln.strip("|").split("|") for ln in lines if not ln.startswith("|---")]
    head, body = rows[0], rows[1:]
    th = "".join(f"<th>{html.escape(c.strip())}</th>" for c in head)
    tb = "".join("<tr>" + "".join(
        f"<td class='{'fail' if c.strip() == 'FAIL' else ''}'>{html.escape(c.strip())}</td>" for c in row) + "</tr>"
        for row in body)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{tb}</tbody></table>"


# --- The report ----------------------------------------------------------------------------------

class VerdictMismatch(Exception):
    """A stored verdict that its own stored results do not give (verify/verdict.py judged them again)."""


def load_results(path) -> tuple[dict, dict]:
    """(results, verdict) of a results.json that write_report wrote, the verdict judged again from the
    results by the one rule (verify.verdict.evaluate): a stored verdict is never trusted. ValueError
    saying what is wrong with the file; VerdictMismatch when the stored verdict is not the one its
    results give."""
    from .verdict import evaluate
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
    from .compare import differences
    same = lambda a, b: not differences({"v": a}, {"v": b}, rtol=VERDICT_RTOL)
    if same(kept, verdict):
        return None
    for part in ("static", "dynamic", "second_order", "element"):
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


REPORT_MARKER = "results.json"      # what makes a folder a report's (check_report_folder)


def check_report_folder(out: Path) -> Path:
    """The report folder, checked before any work: a new folder, or a report's (it holds results.json),
    whose parent can be written; the report replaces it whole. OSError (naming the path) when the file
    system refuses, ValueError when the folder is someone else's."""
    import errno
    import os
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is a file, not a folder for the report", str(out))
    if out.is_dir() and any(out.iterdir()) and not (out / REPORT_MARKER).is_file():
        raise ValueError(f"--out {out} is a folder with other files in it and no {REPORT_MARKER}: a report "
                         "replaces its folder whole; give a new folder or a report's")
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is a file, so the report folder cannot be made in it", str(parent))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, "cannot be written, so the report folder cannot be made in it",
                              str(parent))
    return out


def write_report(results: dict, verdict: dict, out_dir: Path | None = None) -> Path:
    """Write index.html, summary.md, cases.csv, results.json and the figures; return the directory.

    verdict: verify.verdict.evaluate(results), computed once by the caller and stored here as it is."""
    from .verdict import headline
    c = results["campaign"]
    out = Path(out_dir or REPORTS / c["name"])
    static = verdict["static"]
    rows = static["rows"]
    ref = {(r["angle_deg"], r["tip_mass"]): r for r in static["reference"]}
    supports, gaps = metrics.support_difference(results), metrics.nonlinear_gap(results)
    passed = verdict["passed"]
    prov = results["provenance"]

    figures = {f"deflection_m{m:g}.png": figure_deflection_vs_angle(rows, m) for m in c["tip_masses"]}
    figures["error_vs_nodes.png"] = elements.figure_error_vs_nodes(results, c["tolerance"], _png, plt, MIN_FONT_PT,
                                                                    FULL_WIDTH)
    figures["mesh_convergence.png"] = figure_mesh_convergence(results, ref)
    figures["nonlinear_gap.png"] = figure_nonlinear_gap(gaps)
    dyn = results.get("dynamic")
    dyn_verdict = verdict["dynamic"]
    dyn_rows, dyn_unc = (dyn_verdict["rows"], dyn_verdict["reference_error"]) if dyn_verdict else ([], [])
    if dyn:
        d = dyn["campaign"]
        for profile in d["profiles"]:
            for m in d["tip_masses"]:
                figures[f"dynamic_{profile}_m{m:g}.png"] = figure_dynamic_history(dyn, profile, m)
                figures[f"dynamic_{profile}_m{m:g}_stages.png"] = figure_dynamic_history(
                    dyn, profile, m, window="stages")
    animation = figure_animation(dyn, c["boom"], c["gated_nodes"]) if dyn else None
    if animation:
        figures["luffing_animation.gif"] = animation[0]
    if results.get("render") and "png_base64" in results["render"]:
        figures["solid_and_ancf_3d.png"] = base64.b64decode(results["render"]["png_base64"])
    figures = {k: v for k, v in figures.items() if v is not None}

    title_line = headline(verdict)
    ref_err = static["reference_error_max"]
    split_diff = max(abs(r["split_minus_newton"] / r["w_newton"]) for r in rows)
    facts = [
        f"Campaign `{c['name']}` from `{Path(c['source']).name}`: {len(rows)} ANCF cases "
        f"(N = {', '.join(map(str, c['node_counts']))}; angles {', '.join(f'{a:g}' for a in c['angles_deg'])} deg; "
        f"tip mass {', '.join(f'{m:g}' for m in c['tip_masses'])} kg).",
        f"Reference: 3D Q2 solid in dolfinx, levels {', '.join(c['solid_levels']) or 'none'}, judged by "
        f"{c['judged_by']}; its largest estimated own error: {_fmt(100 * ref_err, '.4f')} % "
        f"(target {100 * c['reference_error_target']:g} %), by "
        + "; ".join(static["reference_rules"].values()) + ". A case passes when its error plus the "
        "reference's own error is below the tolerance.",
        f"The paper's split iteration (p = {c['p']:g}) against exact Newton: largest |w_split - w_Newton| / |w| "
        f"= {split_diff:.1e} (its truncation error). The gate judges {c['method']}.",
        f"Supports: {c['support']}; second realization {c['check_support'] or 'not run'}"
        + (f", largest difference {100 * max(supports.values()):.4f} % (target {100 * c['support_target']:g} %)."
           if supports else "."),
    ]
    if results.get("render") and "error" in results["render"]:
        facts.append(results["render"]["error"])
    if dyn_verdict:
        tol = dyn_verdict["tolerances"]
        facts.append(f"Dynamic gate, N = {c['gated_nodes']} against the modal 3D reference: "
                     + ("PASS" if dyn_verdict["passed"] else "FAIL (" + "; ".join(dyn_verdict["failing"]) + ")")
                     + f" (first in-plane frequency within {100 * tol['frequency']:g} %, starting stage within "
                     f"{100 * tol['starting']:g} % of the swing, "
                     f"luffing amplitude within {100 * tol['luffing_amplitude']:g} %, "
                     "each with the reference's own error added).")
    if verdict.get("element"):
        e = verdict["element"]
        worst = lambda static: max((k["measured"] for k in e["checks"] if (k["criterion"] == "static") == static),
                                   default=math.nan)
        facts.append(f"Element row, the {e['element']} element (ancf/assumed_shear.py, not the paper's): "
                     + ("PASS" if e["passed"] else "FAIL (" + "; ".join(e["failing"][:3]) + ")")
                     + f"; at N = {e['static_nodes']} its largest static error is {100 * worst(True):.3f} % "
                     f"(tolerance {100 * e['tolerance']:g} %), at N = {e['dynamic_nodes']} its largest stage error "
                     f"{100 * worst(False):.2f} % of the swing (tolerance {100 * e['stages']:g} %), "
                     "the reference's own error added to each (section \"Element formulations side by side\").")
    if dyn_unc:
        worst = max(dyn_unc, key=lambda r: r["total"])
        facts.append(f"The dynamic reference's own estimated error: at most {100 * worst['total']:.3f} % of the swing "
                     f"({worst['profile']} profile, {worst['tip_mass']:g} kg, {worst['stage']}; target "
                     f"{100 * c['reference_error_target']:g} %).")
    if gaps:
        (a, m), g = max(gaps.items(), key=lambda kv: abs(kv[1]["gap"]))
        finest = metrics.nonlinear_level(results)
        facts.append(f"Geometric nonlinearity (total-Lagrangian solid, {finest['level']} level, "
                     f"{finest['support']} supports) moves w by up to {100 * g['gap']:+.2f} % "
                     f"(at {a:g} deg, {m:g} kg): what the small-deformation assumption of ANCF-FFR costs. "
                     "The gate judges ANCF-FFR against the linear solid, the same physics.")
    facts += verdict["notes"]
    if verdict["small_deformation"]:
        facts.append(f"Beyond the small-deformation assumption ({len(verdict['small_deformation'])} cases): "
                     + "; ".join(verdict["small_deformation"][:5])
                     + ("; ..." if len(verdict["small_deformation"]) > 5 else ""))
    if not passed:
        facts += [f"FAIL {f}" for f in verdict["failing"]]
    md = [f"# {c['title']}", "", f"**{title_line}**", ""] + [f"- {f}" for f in facts] + [
        "", f"## Acceptance: N = {c['gated_nodes']} against the reference (tolerance {100 * c['tolerance']:g} %)", ""]
    md += gated_table(rows) + ["", "## The reference: 3D solid per mesh level, extrapolation, beam theory", ""]
    md += reference_table(results, ref, supports, gaps)
    md += ["", "## Every ANCF case", ""] + all_cases_table(rows)
    split_md = split_study.report_lines(results["split_study"]) if results.get("split_study") else []
    md += [""] + split_md
    from . import second_order as second_order_part
    second_md = second_order_part.report_lines(results, verdict.get("second_order"))
    md += [""] + second_md
    element_md = elements.report_lines(results, verdict)
    md += [""] + element_md
    gate_lines = dynamic_acceptance_table(dyn_verdict["checks"]) if dyn_verdict else []
    dyn_md = []
    if dyn:
        dyn_md = ["## Dynamics: the luffing motion", "", DYNAMIC_TEXT, ""] + gate_lines + [""] + frequency_table(dyn)
        dyn_md += ["", f"Per stage against the 3D solid ({dyn['campaign']['judged_by']} level, modal):", ""]
        dyn_md += dynamic_table(dyn_rows, dyn["campaign"]["compared_nodes"]) if dyn_rows else [
            "No dynamic 3D reference was run in this campaign."]
        if dyn_unc:
            dyn_md += ["", "### The dynamic reference's own error", "", REFERENCE_ERROR_TEXT, ""] + \
                reference_error_table(dyn_unc, c["reference_error_target"])
        md += [""] + dyn_md
    decomposition_md = []
    if dyn and dyn.get("decomposition"):
        from . import ancf_convergence
        decomposition_md = ancf_convergence.report_lines(
            ancf_convergence.decomposition(dyn["decomposition"], dyn["runs"]["solid"]), dyn["decomposition"])
        md += [""] + decomposition_md
    md += ["", "## Figures", ""] + [f"![{k}]({k})" for k in figures]
    md += ["", "## Provenance", "", "```", json.dumps(prov, indent=1, sort_keys=True), "```", ""]

    final = out
    with atomic_directory(final) as out:           # the report is moved into place whole (problem/files.py)
        for name, png in figures.items():
            write_text_atomic(out / name, png, mode="wb")
        judged = metrics.judged_element(results)
        _write_csv(out / "cases.csv", rows + [r for e, rs in elements.static_rows(results).items() if e != judged
                                               for r in rs])
        skeleton, arrays = stored.split({"results": results, "verdict": verdict})     # verify/stored.py
        blob = stored.archive_bytes(arrays)
        write_text_atomic(out / stored.ARCHIVE, blob, mode="wb")
        write_json_atomic(out / "results.json", {**skeleton, "archive": {"file": stored.ARCHIVE,
                                                                         "sha256": stored.digest(blob)}})
        from . import paraview
        paraview_files, paraview_notes = paraview.write(results, out / "paraview")
        md += (["## ParaView files", ""] + paraview_lines(paraview_files) + [""] + paraview_notes
               if paraview_files else [])
        write_text_atomic(out / "summary.md", "\n".join(md))
        write_text_atomic(out / "index.html", _html(
            c, title_line, passed, facts, rows, results, ref, supports, gaps, figures, prov, _md_section_html(dyn_md),
            sections=(_md_section_html(element_md), _md_section_html(decomposition_md), _md_section_html(split_md),
                      _md_section_html(second_md), paraview_html(paraview_files, paraview_notes)),
            extra_captions={"luffing_animation.gif": animation[1:]} if animation else None))
    return final


def _write_csv(path, rows):
    fields = ["element", "n_nodes", "angle_deg", "tip_mass", "method",
              "w_ancf", "w_newton", "w_split", "split_minus_newton",
              "w_ref", "ref_error", "ref_rule", "rel_error", "error_bound", "gated", "passed", "w_euler_bernoulli",
              "w_timoshenko", "newton_iterations", "split_iterations", "newton_residual", "split_residual"]
    buf = io.StringIO()
    buf.write("# lengths in m, errors as fractions; w is the tip deflection along e_y(phi)\n")
    writer = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(path, buf.getvalue())


DYNAMIC_TEXT = (
    "The boom starts from its static equilibrium at phi = 0 and luffs at 0.1 rad/s for 5 s (eq. 65 read as "
    "the angular velocity), then holds. The velocity steps at t = 0 and 5 s are impulses: ANCF-FFR solves the "
    "impulsive momentum balance M dv = C_e^T Lambda with C_e (v + dv) = -C_t for the velocity just after each "
    "step, then restarts Newmark (beta = 1/4, gamma = 1/2) from consistent accelerations; the 3D solid, in the "
    "rotating boom frame, takes the impulse of the Euler load -rho dOmega x (X - O) exactly: its reference is a "
    "modal superposition (reference/modal.py, reference/modal_response.py) of the supported solid's first modes "
    "with a static correction for the rest, each mode integrated in closed form between the profile's breaks "
    "(no time step), Coriolis and centrifugal couplings kept as dense modal matrices. The smoothed "
    "profile ramps the velocity over 0.5 s and has no impulse. w(t) is measured against the rigid boom at phi(t).")


def _slug(title: str) -> str:
    return "-".join("".join(ch if ch.isalnum() else " " for ch in title.lower()).split())[:60] or "section"


def _with_anchors(body: str) -> tuple[str, list]:
    """Every <h2>/<h3> of body with an id; the (level, id, title) of each, for the table of contents."""
    import re
    toc, seen = [], set()

    def anchor(match):
        level, title = match.group(1), match.group(2)
        slug = base = _slug(html.unescape(re.sub("<[^>]+>", "", title)))
        k = 2
        while slug in seen:
            slug, k = f"{base}-{k}", k + 1
        seen.add(slug)
        toc.append((int(level), slug, title))
        return f"<h{level} id='{slug}'>{title}</h{level}>"
    return re.sub(r"<h([23])>(.*?)</h\1>", anchor, body), toc


def _toc_html(toc) -> str:
    items, open_sub = [], False
    for level, slug, title in toc:
        if level == 2:
            if open_sub:
                items.append("</ol></li>")
                open_sub = False
            items.append(f"<li><a href='#{slug}'>{title}</a>")
            items.append("<ol>")
            open_sub = True
        else:
            items.append(f"<li><a href='#{slug}'>{title}</a></li>")
    if open_sub:
        items.append("</ol></li>")
    return "<nav id='contents'><h2>Contents</h2><ol>" + "".join(items).replace("<ol></ol>", "") + "</ol></nav>"


def _figure_html(name: str, data: bytes, caption: str, font_px: float | None = None) -> str:
    """An embedded image at its own pixel size (legible at 100 % zoom), with its caption and, for
    matplotlib figures, its smallest font in image pixels (data-min-font-px, checked in a browser)."""
    mime = "image/gif" if name.endswith(".gif") else "image/png"
    width, height = image_size(data)
    font = png_text(data).get("min_font_px") if mime == "image/png" else font_px
    wide = width > CONTENT_WIDTH // 2 - 20
    return (f"<figure class='{'wide' if wide else 'half'}' id='fig-{_slug(name)}' style='width:{width}px'>"
            f"<img src='data:{mime};base64,{base64.b64encode(data).decode()}' width='{width}' height='{height}' "
            + (f"data-min-font-px='{font}' " if font else "")
            + f"alt='{html.escape(caption)}'><figcaption>{html.escape(caption)}</figcaption></figure>")


def captions_for(c, figures, results) -> dict:
    """Each figure's caption, naming the paper's figure it reproduces (or that it has none)."""
    from problem.boom import PAPER
    own = {k: v for k, v in results["campaign"]["boom"].items() if k != "tip_mass"}
    papers_boom = own == {k: v for k, v in dataclasses.asdict(PAPER).items() if k != "tip_mass"}
    which = (lambda label: f"the paper's {label}") if papers_boom else (
        lambda label: f"for this boom what the paper's {label} shows for its own")
    caps = {}
    for m in c["tip_masses"]:
        n = PAPER_STATIC_FIGURES.get(float(m))
        caps[f"deflection_m{m:g}.png"] = (f"Tip deflection against boom angle, m = {m:g} kg, every N, the 3D "
                                          "reference and Euler-Bernoulli ("
                                          + (which(f"Fig. {n}") if n else "no paper figure: the paper has 0 and 50 kg")
                                          + ")")
    caps |= {"error_vs_nodes.png": "Relative error of ANCF-FFR against the 3D reference, by N (no paper figure: "
                                   "the error behind the paper's Figs. 4 and 5)",
             "mesh_convergence.png": "The 3D reference's mesh convergence (no paper figure: the paper used one "
                                     "ABAQUS mesh)",
             "nonlinear_gap.png": "Geometrically nonlinear against linear 3D solid (no paper figure)"}
    if "solid_and_ancf_3d.png" in figures:
        caps["solid_and_ancf_3d.png"] = results["render"]["caption"] + " (no paper figure)"
    for name in figures:
        if name.startswith("dynamic_"):
            _, profile, mass = name.removesuffix(".png").removesuffix("_stages").split("_")
            m = float(mass[1:])
            figs = paper_figures(profile, m)
            stages = name.endswith("_stages.png")
            if figs:
                ref = which(f"Figs. {figs['stages'][0]}-{figs['stages'][-1]}" if stages else f"Fig. {figs['overview']}")
            else:
                ref = ("no paper figure: the smoothed profile is this project's second case" if profile != "paper"
                       else "no paper figure for this tip mass")
            caps[name] = (f"w(t), {profile} profile, m = {m:g} kg" + (", by stage" if stages else ", the whole run")
                          + f" ({ref})")
    return caps


STYLE = ("body{font-family:sans-serif;max-width:%dpx;margin:1.5em auto;padding:0 1em;color:#222;font-size:15px}"
         "table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #bbb;"
         "padding:3px 7px;text-align:right}th{background:#eee}.fail{background:#fbb;font-weight:bold}"
         ".verdict{padding:.6em 1em;font-size:1.2em;border-radius:6px}"
         ".pass{background:#d8f5d0}.failv{background:#f8d0d0}"
         "figure{display:inline-block;vertical-align:top;margin:.5em 0 1em 0;max-width:100%%}"
         "figure.half{margin-right:1em}figure img{display:block;max-width:100%%;height:auto}"
         "figcaption{font-size:14px;max-width:%dpx;margin-top:.3em}"
         "nav#contents{background:#f6f6f6;padding:.4em 1.2em;border-radius:6px}nav#contents ol{margin:.2em 0}"
         "pre{background:#f6f6f6;padding:1em;font-size:12px;overflow-x:auto}") % (CONTENT_WIDTH, CONTENT_WIDTH)


def _html(c, verdict, passed, facts, rows, results, ref, supports, gaps, figures, prov, dyn_html="", sections=(),
          extra_captions=None):
    captions = captions_for(c, figures, results) | {k: v[0] for k, v in (extra_captions or {}).items()}
    fonts = {k: v[1] for k, v in (extra_captions or {}).items()}
    img = lambda name: (_figure_html(name, figures[name], captions.get(name, name), fonts.get(name))
                        if name in figures else "")
    static = [k for k in figures if not k.startswith(("dynamic_", "luffing_"))]
    dynamic = [k for k in figures if k.startswith(("dynamic_", "luffing_"))]
    body = "".join([
        f"<h2>Acceptance at N = {c['gated_nodes']}</h2>", _md_to_html_table(gated_table(rows)),
        "<h2>Static figures</h2>" + "".join(img(k) for k in static),
        "<h2>The reference</h2>", _md_to_html_table(reference_table(results, ref, supports, gaps)),
        "<h2>Every ANCF case</h2>", _md_to_html_table(all_cases_table(rows)), dyn_html,
        ("<h3>Dynamic figures</h3>" + "".join(img(k) for k in dynamic)) if dynamic else "",
        *sections,
        f"<h2>Provenance</h2><pre>{html.escape(json.dumps(prov, indent=1, sort_keys=True))}</pre>"])
    body, toc = _with_anchors(body)
    return "".join([
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(c['title'])}</title>"
        f"<style>{STYLE}</style></head><body><h1>{html.escape(c['title'])}</h1>",
        f"<p class='verdict {'pass' if passed else 'failv'}'>{html.escape(verdict)}</p><ul>"
        + "".join(f"<li>{html.escape(f)}</li>" for f in facts) + "</ul>",
        _toc_html(toc), body, "</body></html>"])


def paraview_lines(listing, folder="paraview") -> list[str]:
    """Markdown rows of the ParaView files, with the numbers that tie each one to the report."""
    lines = ["| file | model | angle (deg) | tip mass (kg) | tip deflection w (mm) | contents |",
             "|---|---|---|---|---|---|"]
    for f in listing:
        lines.append(f"| {folder}/{f['file']} | {f['model']} | "
                     f"{'' if f['angle_deg'] is None else format(f['angle_deg'], 'g')} "
                     f"| {f['tip_mass']:g} | {1e3 * f['w']:.4f}{' (at the end)' if f['angle_deg'] is None else ''} "
                     f"| {f['what']}"
                     + (f"; largest von Mises stress {f['von_mises_max'] / 1e6:.2f} MPa"
                        + (f" ({f['von_mises_max_vertices'] / 1e6:.2f} MPa at the cells' vertices, "
                           "which the file holds)" if 'von_mises_max_vertices' in f else "")
                        if 'von_mises_max' in f else "")
                     + " |")
    return lines


def paraview_html(listing, notes=(), folder="paraview") -> str:
    if not listing:
        return "".join(f"<h2>ParaView files</h2><p>{html.escape(n)}</p>" for n in notes[:1])
    lines = paraview_lines(listing, folder) + ([""] + list(notes) if notes else [])
    return ("<h2>ParaView files</h2><p>" + html.escape(
        f"In {folder}/ beside this page. Open the .xdmf (Xdmf3 reader), .vtu and .pvd files in ParaView; "
        "the solid and the static ANCF lines share the boom frame (x along the neutral axis from A1, y along "
        "the height): Warp By Vector with the same factor on both overlays them; the solid's half model "
        "(z >= 0) shows whole with Reflect (plane Z). The dynamic series are in the fixed frame, hinge O at "
        "the origin.") + "</p>" + _md_section_html(lines))


# --- Dynamics ------------------------------------------------------------------------------------

def _dyn_runs(dyn, profile, mass):
    """The judged element's ANCF runs (by N) and the solid run of (profile, mass)."""
    judged = dyn["campaign"].get("elements", ["paper"])[0]
    ancf = sorted((r for r in dyn["runs"]["ancf"] if r["profile"] == profile and r["tip_mass"] == mass
                   and r.get("element", "paper") == judged), key=lambda r: r["n_nodes"])
    solid = [r for r in dyn["runs"]["solid"] if r["profile"] == profile and r["tip_mass"] == mass]
    return ancf, solid


# The paper's figures (Han et al. 2018) that this report's figures reproduce: one place.
PAPER_STATIC_FIGURES = {0.0: 4, 50.0: 5}                     # tip mass (kg) -> w against phi
PAPER_DYNAMIC_FIGURES = {("paper", 0.0): {"overview": 6, "stages": (7, 8, 9, 10)},
                         ("paper", 50.0): {"overview": 11, "stages": (12, 13, 14, 15)}}


def paper_figures(profile, mass):
    """The paper's dynamic figures of (profile, tip mass): overview and the four stages, or None."""
    return PAPER_DYNAMIC_FIGURES.get((profile, float(mass)))


def figure_dynamic_history(dyn, profile, mass, window=None):
    """w(t) of every N and the reference: the paper's Figs. 6 and 11 (window=None) or a stage zoom."""
    from .dynamic_metrics import STAGES
    ancf, solid = _dyn_runs(dyn, profile, mass)
    if not ancf:
        return None
    figs = paper_figures(profile, mass)
    windows = [(f"0-{dyn['campaign']['t_end']:g} s", 0.0, dyn["campaign"]["t_end"])] if window is None else [
        (f"{name} {a:g}-{b:g} s" + (f" (paper's Fig. {figs['stages'][k]})" if figs else ""), a, b)
        for k, (name, a, b) in enumerate(STAGES)]
    fig, axes = plt.subplots(1 if window is None else 2, 1 if window is None else 2,
                             figsize=(FULL_WIDTH, 4.6) if window is None else (FULL_WIDTH, 8.4), squeeze=False)
    for ax, (title, a, b) in zip(axes.ravel(), windows):
        for r in ancf:
            t = np.asarray(r["t"])
            m = (t >= a) & (t <= b)
            ax.plot(t[m], 1e3 * np.asarray(r["w"])[m], lw=0.9, label=f"ANCF N = {r['n_nodes']}")
        for r in solid:
            t = np.asarray(r["t"])
            m = (t >= a) & (t <= b)
            ax.plot(t[m], 1e3 * np.asarray(r["w"])[m], "k-", lw=1.8, alpha=0.7,
                    label=f"3D solid, {r['level']}, {r['modes']} modes")
        ax.set(title=title, xlabel="t (s)", ylabel="w (mm)")
        ax.grid(alpha=0.3)
    axes.ravel()[0].legend(fontsize=MIN_FONT_PT + 0.5)
    fig.suptitle(f"Tip deflection during luffing, {profile} profile, m = {mass:g} kg"
                 + (f" (paper's Fig. {figs['overview']})" if figs and window is None else ""))
    fig.tight_layout()
    return _png(fig)


ANIMATION_FRAME_S = 0.125      # s between frames (shown at real speed)
ANIMATION_DPI = 90


def animation_run(dyn, n_nodes):
    """(ANCF run, solid run or None) of the animation: the first profile and tip mass at n_nodes (or the
    largest N that kept its shape)."""
    shaped = [r for r in dyn["runs"]["ancf"] if "shape" in r]
    if not shaped:
        return None, None
    first = (dyn["campaign"]["profiles"][0], dyn["campaign"]["tip_masses"][0])
    pick = [r for r in shaped if (r["profile"], r["tip_mass"]) == first] or shaped
    run = next((r for r in pick if r["n_nodes"] == n_nodes), max(pick, key=lambda r: r["n_nodes"]))
    solid = _dyn_runs(dyn, run["profile"], run["tip_mass"])[1]
    return run, solid[0] if solid else None


def magnification_for(boom, w_max):
    """A round factor (1, 2 or 5 x 10^k) that makes the largest deflection up to 15 % of the boom."""
    target = 0.15 * boom["length"] / max(abs(w_max), 1e-12)
    k = math.floor(math.log10(target))
    return max(m * 10 ** k for m in (1, 2, 5) if m * 10 ** k <= target)


def _gif(fig, draw, frames, duration_ms: float, colors: int = 96) -> bytes:
    """An animated GIF of draw(k) for k in frames: one palette for all frames and no dithering, so that
    unchanged parts of a frame stay identical and Pillow stores only what changed."""
    from PIL import Image
    images, palette = [], None
    for k in frames:
        draw(k)
        fig.canvas.draw()
        rgb = Image.frombuffer("RGBA", fig.canvas.get_width_height(), bytes(fig.canvas.buffer_rgba())).convert("RGB")
        if palette is None:
            palette = rgb.quantize(colors=colors, dither=Image.Dither.NONE)
        images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=round(duration_ms), loop=0)
    return buf.getvalue()


def figure_animation(dyn, boom, n_nodes):
    """GIF of the luffing motion: the ANCF centre line and the solid's tip, deflections magnified, with
    w(t) beside it; (gif bytes, caption, smallest font in px) or None when no run kept its shape."""
    from problem import luffing
    run, solid = animation_run(dyn, n_nodes)
    if run is None:
        return None
    from problem.boom import boom_from_dict, frame
    from .ancf_cases import shape_of
    t_shape, r, d = shape_of(run, boom_from_dict(boom))        # positions and deflections, every frame
    step = max(1, round(ANIMATION_FRAME_S / max(np.diff(t_shape).mean(), 1e-12))) if len(t_shape) > 1 else 1
    frames = list(range(0, len(t_shape), step))
    profile = luffing.PROFILES[run["profile"]]
    L = boom["length"]

    w_all = np.asarray(run["w"])
    mag = magnification_for(boom, np.max(np.abs(w_all)))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.6, 4.0), dpi=ANIMATION_DPI, gridspec_kw={"width_ratios": [1.35, 1]})
    ax.set(xlabel="r1 (m)", ylabel="r2 (m)", aspect="equal",
           title=f"deflection from the rigid boom magnified {mag:g}x")
    def shown_at(k):
        """The nodes as drawn at frame k (deflection magnified), the rigid boom's and e_y(phi)."""
        base = (r[k] - d[k])[:, :2]
        return base + mag * d[k][:, :2], base, frame(profile(t_shape[k])[0])[:2, 1]

    reach = np.vstack([np.vstack(shown_at(k)[:2]) for k in frames] + [np.zeros((1, 2))])
    pad = 0.05 * L
    ax.set_xlim(reach[:, 0].min() - pad, reach[:, 0].max() + pad)
    ax.set_ylim(reach[:, 1].min() - pad, reach[:, 1].max() + 3 * pad)
    ax.grid(alpha=0.3)
    ax.plot([0], [0], "ko", ms=5)
    rigid_line, = ax.plot([], [], color="0.6", lw=3, alpha=0.6, label="rigid boom at phi(t)")
    ancf_line, = ax.plot([], [], "C0-", lw=2, label=f"ANCF-FFR N = {run['n_nodes']}")
    solid_dot, = ax.plot([], [], "ko", ms=7, mfc="none", mew=2, label="3D solid tip" if solid else "")
    stamp = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.9), fontsize=9.5)     # the boom never reaches there
    t_w = np.asarray(run["t"])
    bx.plot(t_w, 1e3 * w_all, "C0-", lw=1.2, label=f"ANCF-FFR N = {run['n_nodes']}")
    if solid:
        bx.plot(solid["t"], 1e3 * np.asarray(solid["w"]), "k-", lw=1.6, alpha=0.6, label=f"3D solid, {solid['level']}")
    cursor = bx.axvline(0.0, color="r", lw=1)
    bx.set(xlabel="t (s)", ylabel="tip deflection w (mm)", title="w(t)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=9.5, loc="lower right")
    fig.tight_layout()

    def draw(k):
        t = t_shape[k]
        phi = profile(t)[0]
        shown, base, ey = shown_at(k)
        rigid_line.set_data(base[:, 0], base[:, 1])
        ancf_line.set_data(shown[:, 0], shown[:, 1])
        if solid:
            w_solid = float(np.interp(t, solid["t"], solid["w"]))
            tip = base[-1] + mag * w_solid * ey
            solid_dot.set_data([tip[0]], [tip[1]])
        stamp.set_text(f"t = {t:4.1f} s, phi = {math.degrees(phi):4.1f} deg")
        cursor.set_xdata([t, t])
        return rigid_line, ancf_line, solid_dot, stamp, cursor

    gif = _gif(fig, draw, frames,
               duration_ms=1000 * step * float(np.diff(t_shape).mean()) if len(t_shape) > 1 else 1000)
    font_px = _smallest_font_px(fig) * ANIMATION_DPI / DPI
    plt.close(fig)
    caption = (f"The luffing motion, {run['profile']} profile, m = {run['tip_mass']:g} kg, {t_shape[0]:g}-"
               f"{t_shape[-1]:g} s at real speed: the ANCF-FFR centre line (N = {run['n_nodes']}, through its nodes)"
               + (f" and the 3D solid's tip ({solid['level']} level, modal)" if solid else "")
               + f", their deflections from the rigid boom (grey) magnified {mag:g}x; right: w(t) with the "
               "current time in red. "
               + (f"The motion behind the paper's Figs. {figs['overview']}-{figs['stages'][-1]} (the paper has no "
                  "animation)." if (figs := paper_figures(run["profile"], run["tip_mass"])) else
                  "The paper has no figure of this profile and tip mass."))
    return gif, caption, round(font_px, 2)


REFERENCE_ERROR_TEXT = (
    "Each ingredient of the modal reference's own error is the largest difference over the stage between two "
    "resolutions of it, as a percentage of the reference's swing (max w - min w over the run): modes (2 K against "
    "4 K modes), mesh (the judged level against the check level, K modes on both; the finer of the two is the "
    "more accurate, so this bounds the coarser one's error) and time (the closed-form integration against "
    "DOP853). Total: their sum, judged against the target.")


def reference_error_table(rows, target):
    """Per (profile, mass, stage): each ingredient and the total, % of the swing, against the target."""
    names = [n for n in dynamic_part.INGREDIENTS if any(n in r for r in rows)]
    lines = ["| profile | m (kg) | stage | swing (mm) | " + " | ".join(f"{n} (% of swing)" for n in names)
             + f" | total (%) | below {100 * target:g} % |", "|---|---|---|---|" + "---|" * (len(names) + 2)]
    for r in rows:
        lines.append(f"| {r['profile']} | {r['tip_mass']:g} | {r['stage']} | {1e3 * r['swing']:.2f} | "
                     + " | ".join(_fmt(100 * r[n] if n in r else None, '.4f') for n in names)
                     + f" | {100 * r['total']:.4f} | {'yes' if r['total'] < target else 'FAIL'} |")
    if rows:
        what = rows[0]["what"]
        lines += ["", "Resolutions compared: " + "; ".join(f"{n}: {what[n]}" for n in names if n in what) + "."]
    return lines


def dynamic_acceptance_table(checks):
    """The dynamic gate's criteria as verify/verdict.py judged them: measured + own error against the tolerance."""
    lines = ["| run | criterion | measured error (%) | reference's own error (%) | error + own error (%) "
             "| tolerance (%) | result |", "|---|---|---|---|---|---|---|"]
    for k in checks:
        lines.append(f"| {k['where']} | {k['what']} | {_fmt(100 * k['measured'], '.3f')} | "
                     f"{_fmt(None if k['reference_error'] is None else 100 * k['reference_error'], '.4f')} | "
                     f"{_fmt(100 * k['bound'], '.3f')} | {100 * k['tolerance']:g} | "
                     f"{'pass' if k['passed'] else 'FAIL'} |")
    return lines


def dynamic_table(rows, compared_nodes, model_column="N"):
    lines = [f"| profile | m (kg) | {model_column} | stage | max error / swing (%) | max error / stage amplitude (%) "
             "| amplitude error (%) | frequency model (Hz) | frequency ref. (Hz) | frequency error (%) "
             "| phase lag (ms) | phase lag (deg) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["n_nodes"] not in compared_nodes:
            continue
        fe = r["frequency_error"]
        lines.append(f"| {r['profile']} | {r['tip_mass']:g} | {r['n_nodes']} | {r['stage']} | "
                     f"{_fmt(100 * r['max_error_swing'] if 'max_error_swing' in r else None, '.2f')} | "
                     f"{100 * r['max_error']:.2f} | {100 * r['amplitude_error']:.2f} | {_fmt(r['frequency'], '.3f')} | "
                     f"{_fmt(r['frequency_ref'], '.3f')} | {_fmt(100 * fe if fe is not None else None, '.2f')} | "
                     f"{1e3 * r['phase_lag_s']:.1f} | {_fmt(r['phase_lag_deg'], '.1f')} |")
    return lines


def frequency_table(dyn):
    """One row per model and mass: its first in-plane frequency and all it computed, labelled."""
    models = [(f"ANCF N = {r['n_nodes']}" + ("" if r.get("element", "paper") == "paper" else f" {r['element']}"), r,
               [(f, "in" if share > 0.5 else "out") for f, share in zip(r["frequencies"], r["in_plane_fraction"])])
              for r in dyn["runs"]["ancf"]]
    models += [(f"3D solid {r['level']}", r, [(f, kind.split("-")[0]) for f, kind in r["frequencies"]])
               for r in dyn["runs"]["solid"]]
    lines = ["| model | m (kg) | first in-plane natural frequency (Hz) | all computed (Hz) |", "|---|---|---|---|"]
    seen = set()
    for label, r, freqs in models:
        if (label, r["tip_mass"]) in seen:
            continue
        seen.add((label, r["tip_mass"]))
        lines.append(f"| {label} | {r['tip_mass']:g} | {_fmt(r['first_in_plane_frequency'], '.4f')} | "
                     + ", ".join(f"{f:.3f} ({kind})" for f, kind in freqs) + " |")
    return lines
