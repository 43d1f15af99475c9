"""The campaign's report: a self-contained HTML page, a Markdown summary, CSV and JSON numbers.

Everything goes to reports/<campaign name>/: index.html (figures embedded, opens offline),
summary.md, cases.csv, results.json, and the figures as PNG files.
"""
from __future__ import annotations

import base64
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

from . import dynamic as dynamic_part  # noqa: E402
from . import metrics, split_study  # noqa: E402
from ancf.files import write_json_atomic, write_text_atomic  # noqa: E402

from .cache import ROOT  # noqa: E402

REPORTS = ROOT / "reports"


# --- Figures -------------------------------------------------------------------------------------

def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def figure_deflection_vs_angle(rows, mass):
    """The paper's Figs. 4 and 5: w against the boom angle, a line per N, reference and beam theory."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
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
    ax.legend(fontsize=8)
    return _png(fig)


def figure_error_vs_nodes(rows, tolerance):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, mass in zip(axes, sorted({r["tip_mass"] for r in rows})):
        sel = [r for r in rows if r["tip_mass"] == mass]
        for a in sorted({r["angle_deg"] for r in sel}):
            pts = sorted((r["n_nodes"], r["rel_error"]) for r in sel if r["angle_deg"] == a)
            ax.loglog(*zip(*pts), marker="o", ms=3, label=f"phi = {a:g} deg")
        ax.axhline(tolerance, color="r", lw=1, ls="--", label=f"{100 * tolerance:g} % gate")
        ax.set(xlabel="ANCF nodes N", title=f"m = {mass:g} kg")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("|w_ANCF - w_ref| / |w_ref|")
    axes[0].legend(fontsize=8)
    return _png(fig)


def figure_mesh_convergence(results, ref):
    levels = list(results["campaign"]["solid_levels"])
    if len(levels) < 2:
        return None
    nx = [results["solid_levels"][lv]["cells"][0] for lv in levels]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for case, r in sorted(ref.items()):
        d = [abs(r["levels"][lv] - r["w"]) / abs(r["w"]) for lv in levels]
        if all(x > 0 for x in d[:-1]):
            ax.loglog(nx[:len(d)], [max(x, 1e-12) for x in d], marker="o", ms=3, lw=0.8,
                      label=f"{case[0]:g} deg, {case[1]:g} kg")
    ax.axhline(results["campaign"]["reference_error_target"], color="r", ls="--", lw=1, label="0.1 % target")
    ax.set(xlabel="cells along the boom n_x", ylabel="|w_level - w_ref| / |w_ref|",
           title="3D reference: mesh convergence")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, ncol=2)
    return _png(fig)


def figure_nonlinear_gap(gaps):
    if not gaps:
        return None
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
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

def load_results(path) -> tuple[dict, dict]:
    """(results, verdict) of a results.json that write_report wrote; ValueError saying what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} does not exist: give the results.json of a campaign's report directory "
                         "(reports/<name>/results.json)")
    try:
        data = json.loads(path.read_text())
        return data["results"], data["verdict"]
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is not valid JSON ({err}); rerun the campaign to write it again") from None
    except (KeyError, TypeError):
        raise ValueError(f"{path} is not a campaign's results.json (it needs 'results' and 'verdict'); "
                         "rerun the campaign with this version to write one") from None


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
    figures["error_vs_nodes.png"] = figure_error_vs_nodes(rows, c["tolerance"])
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
                figures[f"dynamic_{profile}_m{m:g}_stages.png"] = figure_dynamic_history(dyn, profile, m, window="stages")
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
                     f"{100 * tol['starting']:g} % of the swing, luffing amplitude within {100 * tol['luffing_amplitude']:g} %, "
                     "each with the reference's own error added).")
    if dyn_unc:
        worst = max(dyn_unc, key=lambda r: r["total"])
        facts.append(f"The dynamic reference's own estimated error: at most {100 * worst['total']:.3f} % of the swing "
                     f"({worst['profile']} profile, {worst['tip_mass']:g} kg, {worst['stage']}; target "
                     f"{100 * c['reference_error_target']:g} %).")
    if gaps:
        (a, m), g = max(gaps.items(), key=lambda kv: abs(kv[1]["gap"]))
        facts.append(f"Geometric nonlinearity (total-Lagrangian solid, {results['nonlinear']['level']} level, "
                     f"{results['nonlinear']['support']} supports) moves w by up to {100 * g['gap']:+.2f} % "
                     f"(at {a:g} deg, {m:g} kg): what the small-deformation assumption of ANCF-FFR costs. "
                     "The gate judges ANCF-FFR against the linear solid, the same physics.")
    facts += verdict["notes"]
    if verdict["small_deformation"]:
        facts.append(f"Beyond the small-deformation assumption ({len(verdict['small_deformation'])} cases): "
                     + "; ".join(verdict["small_deformation"][:5]) + ("; ..." if len(verdict["small_deformation"]) > 5 else ""))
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
    if dyn:
        md += ["", "## Dynamics: the luffing motion", "", DYNAMIC_TEXT, ""] + frequency_table(dyn)
        md += ["", f"Per stage against the 3D solid ({dyn['campaign']['judged_by']} level, modal):", ""]
        md += dynamic_table(dyn_rows, dyn["campaign"]["compared_nodes"]) if dyn_rows else [
            "No dynamic 3D reference was run in this campaign."]
        if dyn_unc:
            md += ["", REFERENCE_ERROR_TEXT, ""] + reference_error_table(dyn_unc, c["reference_error_target"])
    decomposition_md = []
    if dyn and dyn.get("decomposition"):
        from . import ancf_convergence
        decomposition_md = ancf_convergence.report_lines(
            ancf_convergence.decomposition(dyn["decomposition"], dyn["runs"]["solid"]), dyn["decomposition"])
        md += [""] + decomposition_md
    md += ["", "## Figures", ""] + [f"![{k}]({k})" for k in figures]
    md += ["", "## Provenance", "", "```", json.dumps(prov, indent=1, sort_keys=True), "```", ""]

    out.mkdir(parents=True, exist_ok=True)
    for name, png in figures.items():
        write_text_atomic(out / name, png, mode="wb")
    _write_csv(out / "cases.csv", rows)
    write_json_atomic(out / "results.json", {"results": results, "verdict": verdict})
    write_text_atomic(out / "summary.md", "\n".join(md))
    dyn_html = ""
    if dyn:
        dyn_html = ("<h2>Dynamics: the luffing motion</h2><p>" + html.escape(DYNAMIC_TEXT) + "</p>"
                    + _md_to_html_table(frequency_table(dyn))
                    + (_md_to_html_table(dynamic_table(dyn_rows, dyn["campaign"]["compared_nodes"])) if dyn_rows
                       else "<p>No dynamic 3D reference was run in this campaign.</p>"))
        if dyn_unc:
            dyn_html += ("<h3>The dynamic reference's own error</h3><p>" + html.escape(REFERENCE_ERROR_TEXT) + "</p>"
                         + _md_to_html_table(reference_error_table(dyn_unc, c["reference_error_target"])))
    write_text_atomic(out / "index.html", _html(c, title_line, passed, facts, rows, results, ref, supports,
                                                gaps, figures, prov, dyn_html + _md_section_html(decomposition_md)
                                                + _md_section_html(split_md) + _md_section_html(second_md)))
    return out


def _write_csv(path, rows):
    fields = ["n_nodes", "angle_deg", "tip_mass", "method", "w_ancf", "w_newton", "w_split", "split_minus_newton",
              "w_ref", "ref_error", "ref_rule", "rel_error", "error_bound", "gated", "passed", "w_euler_bernoulli", "w_timoshenko",
              "newton_iterations", "split_iterations", "newton_residual", "split_residual"]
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


def _html(c, verdict, passed, facts, rows, results, ref, supports, gaps, figures, prov, dyn_html=""):
    img = lambda name, caption: (
        f"<figure class='{'wide' if name.endswith(('_3d.png', '_stages.png')) else ''}'><img src='data:image/png;base64,{base64.b64encode(figures[name]).decode()}' "
        f"alt='{html.escape(caption)}'><figcaption>{html.escape(caption)}</figcaption></figure>"
        if name in figures else "")
    captions = {f"deflection_m{m:g}.png": f"Tip deflection against boom angle, m = {m:g} kg (the paper's "
                f"Fig. {4 if m == 0 else 5})" for m in c["tip_masses"]}
    captions |= {"error_vs_nodes.png": "Relative error of ANCF-FFR against the 3D reference, by N",
                 "mesh_convergence.png": "The 3D reference's mesh convergence",
                 "nonlinear_gap.png": "Geometrically nonlinear against linear 3D solid"}
    if "solid_and_ancf_3d.png" in figures:
        captions["solid_and_ancf_3d.png"] = results["render"]["caption"]
    for name in figures:
        if name.startswith("dynamic_"):
            _, profile, mass = name.removesuffix(".png").removesuffix("_stages").split("_")
            fig_no = {("paper", "m0"): "6 and 7-10", ("paper", "m50"): "11 and 12-15"}.get((profile, mass), "")
            captions[name] = (f"w(t), {profile} profile, {mass.replace('m', 'm = ')} kg"
                              + (", by stage" if name.endswith("_stages.png") else "")
                              + (f" (the paper's Figs. {fig_no})" if fig_no else ""))
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #bbb;"
             "padding:3px 7px;text-align:right}th{background:#eee}.fail{background:#fbb;font-weight:bold}"
             ".verdict{padding:.6em 1em;font-size:1.2em;border-radius:6px}"
             ".pass{background:#d8f5d0}.failv{background:#f8d0d0}figure{display:inline-block;margin:.5em}"
             "img{max-width:520px}.wide img{max-width:1050px}pre{background:#f6f6f6;padding:1em;font-size:12px}")
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(c['title'])}</title>"
             f"<style>{style}</style></head><body><h1>{html.escape(c['title'])}</h1>",
             f"<p class='verdict {'pass' if passed else 'failv'}'>{html.escape(verdict)}</p><ul>"
             + "".join(f"<li>{html.escape(f)}</li>" for f in facts) + "</ul>",
             f"<h2>Acceptance at N = {c['gated_nodes']}</h2>", _md_to_html_table(gated_table(rows)),
             "<h2>Figures</h2>" + "".join(img(k, captions.get(k, k)) for k in figures if not k.startswith("dynamic_")),
             "<h2>The reference</h2>", _md_to_html_table(reference_table(results, ref, supports, gaps)),
             "<h2>Every ANCF case</h2>", _md_to_html_table(all_cases_table(rows)), dyn_html,
             "".join(img(k, captions.get(k, k)) for k in figures if k.startswith("dynamic_")),
             f"<h2>Provenance</h2><pre>{html.escape(json.dumps(prov, indent=1, sort_keys=True))}</pre></body></html>"]
    return "".join(parts)


# --- Dynamics ------------------------------------------------------------------------------------

def _dyn_runs(dyn, profile, mass):
    ancf = sorted((r for r in dyn["runs"]["ancf"] if r["profile"] == profile and r["tip_mass"] == mass),
                  key=lambda r: r["n_nodes"])
    solid = [r for r in dyn["runs"]["solid"] if r["profile"] == profile and r["tip_mass"] == mass]
    return ancf, solid


def figure_dynamic_history(dyn, profile, mass, window=None):
    """w(t) of every N and the reference: the paper's Figs. 6 and 11 (window=None) or a stage zoom."""
    from .dynamic_metrics import STAGES
    ancf, solid = _dyn_runs(dyn, profile, mass)
    if not ancf:
        return None
    windows = [("0-10 s", 0.0, dyn["campaign"]["t_end"])] if window is None else [
        (f"{name} {a:g}-{b:g} s", a, b) for name, a, b in STAGES]
    fig, axes = plt.subplots(1 if window is None else 2, 1 if window is None else 2,
                             figsize=(9, 4) if window is None else (11, 7), squeeze=False)
    for ax, (title, a, b) in zip(axes.ravel(), windows):
        for r in ancf:
            t = np.asarray(r["t"]); m = (t >= a) & (t <= b)
            ax.plot(t[m], 1e3 * np.asarray(r["w"])[m], lw=0.9, label=f"ANCF N = {r['n_nodes']}")
        for r in solid:
            t = np.asarray(r["t"]); m = (t >= a) & (t <= b)
            ax.plot(t[m], 1e3 * np.asarray(r["w"])[m], "k-", lw=1.8, alpha=0.7,
                    label=f"3D solid, {r['level']}, {r['modes']} modes")
        ax.set(title=title, xlabel="t (s)", ylabel="w (mm)")
        ax.grid(alpha=0.3)
    axes.ravel()[0].legend(fontsize=7)
    fig.suptitle(f"Tip deflection during luffing, {profile} profile, m = {mass:g} kg")
    fig.tight_layout()
    return _png(fig)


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
    models = [(f"ANCF N = {r['n_nodes']}", r, [(f, "in" if share > 0.5 else "out")
                                            for f, share in zip(r["frequencies"], r["in_plane_fraction"])])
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