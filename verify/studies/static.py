"""The static study, the campaign's core: every ANCF case against the 3D solid's levels and beam theory.

Settings ([campaign], [boom], [static], [reference], [acceptance]): the cases (angles, tip masses, node
counts, element formulations, the judged method and p), the solid levels and supports, the gated N,
the tolerance and the targets; the other studies read them from the campaign too.
Run: every ANCF case (verify/ancf_cases.py, each element), each solid level's unit load responses (one
subprocess a level, verify/solid_process.py), the second realization of the supports, beam theory.
Judged (verify/rule.py): at N = gated_nodes, |w_ANCF - w_ref| / |w_ref| + error(w_ref) < tolerance per
angle and mass, the reference and its own error by reference/convergence.py (verify/metrics.py).
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from ancf.split import check_p
from ancf.statics import check_method
from meshes.boom_mesh import WALL_CELLS
from problem.boom import ProblemError, boom_from_dict, boom_record
from problem.checks import angles as angles_of
from problem.checks import flag, fraction, one_of, whole
from problem.checks import masses as masses_of
from problem.checks import node_counts as node_counts_of
from problem.files import write_text_atomic
from reference import SUPPORTS, beam_theory
from reference.convergence import RULES

from .. import ancf_cases, metrics, solid_process
from ..cache import code_digest
from ..config import CampaignError, element_names, levels, slug, text, value
from ..page import (HALF_WIDTH, MIN_FONT_PT, Figure, Section, figures_html, fmt, md_to_html_table, papers_figure, png,
                    pyplot)
from ..rule import bounded, failure, pct
from . import paraview
from .elements import figure_error_vs_nodes

KEY = "static"          # its part of the verdict
SIDE = "solid"          # its units run one after another beside the ANCF-side studies
USES = ()   # the other studies whose results its judge and section need

# The keys it reads, by table (the campaign file's schema is the union of every study's KEYS).
KEYS = {"campaign": ("name", "title"), "boom": None,         # problem.boom.boom_from_dict knows its fields
        "static": ("angles_deg", "tip_masses", "node_counts", "elements", "method", "p", "split_p"),
        "reference": ("solid_levels", "support", "check_support", "check_walls", "judged_by", "ranks",
                      "launcher"),
        "acceptance": ("gated_nodes", "tolerance", "reference_error_target", "support_target"),
        "quick": ("angles_deg", "tip_masses", "node_counts", "solid_levels", "check_support", "check_walls")}

# The paper's figures (Han et al. 2018) that the static figures reproduce: tip mass (kg) -> its figure.
PAPER_STATIC_FIGURES = {0.0: 4, 50.0: 5}


# --- Settings --------------------------------------------------------------------------------------

def load(data: dict, src: str, quick: bool, fields: dict) -> dict:
    """The campaign's core fields from [campaign], [boom], [static], [reference] and [acceptance]; with
    quick, [quick]'s angles_deg, tip_masses, node_counts, solid_levels, check_support and check_walls over them."""
    head, static = data.get("campaign", {}), dict(data.get("static", {}))
    ref, acc = dict(data.get("reference", {})), data.get("acceptance", {})
    if quick:
        overrides = data.get("quick", {})
        for key in ("angles_deg", "tip_masses", "node_counts"):
            static.update({key: overrides[key]} if key in overrides else {})
        for key in ("solid_levels", "check_support", "check_walls"):
            ref.update({key: overrides[key]} if key in overrides else {})
    try:
        boom = boom_from_dict(data.get("boom", {}), source=src)
    except ProblemError as err:
        message = str(err).removeprefix(f"{src}: ")
        raise CampaignError(f"{src}: {'' if '[boom]' in message else '[boom] '}{message}") from None
    node_counts = value(static, "node_counts", src, node_counts_of, name="[static] node_counts")
    angles = value(static, "angles_deg", src, angles_of, name="[static] angles_deg")
    masses = value(static, "tip_masses", src, masses_of, [0.0], "[static] tip_masses")
    solid_levels = levels(ref, "solid_levels", src, "[reference] solid_levels")
    judged_by = ref.get("judged_by", "extrapolated")
    if judged_by != "extrapolated" and judged_by not in solid_levels:
        raise CampaignError(f"{src}: judged_by must be 'extrapolated' or one of solid_levels, got {judged_by!r}")
    try:
        method = check_method(static.get("method", "newton"))
        p = check_p(static.get("p", 0.0))
    except ValueError as err:
        raise CampaignError(f"{src}: [static] {err}") from None
    if "split_p" in static:
        raise CampaignError(f"{src}: [static] split_p is not a setting: p is the paper's splitting parameter in "
                            "[0, 1) (p = 0 the default), and method = \"split-iteration\" selects the paper's method")
    gated = acc.get("gated_nodes", max(node_counts))
    if isinstance(gated, bool) or not isinstance(gated, int) or gated not in node_counts:
        raise CampaignError(f"{src}: [acceptance] gated_nodes = {gated!r} is not among node_counts {node_counts} "
                            "(a whole number)")
    support = value(ref, "support", src, lambda v: one_of(v, SUPPORTS, "support"), "rigid-arm", "[reference] support")
    check_support = value(ref, "check_support", src, lambda v: v if v == "" else one_of(v, SUPPORTS, "support"), "",
                          '[reference] check_support ("" for none)')
    check_walls = value(ref, "check_walls", src, flag, False, "[reference] check_walls")
    if check_walls and boom.section != "box":
        raise CampaignError(f"{src}: [reference] check_walls = true needs [boom] section = \"box\" (it solves a level "
                            "again with more cells through each wall; a solid rectangle has no walls)")
    name = slug(head.get("name", Path(src).stem), src)
    return {"name": name + ("-quick" if quick else ""), "title": text(head.get("title", Path(src).stem), src,
                                                                      "[campaign] title"),
            "source": src, "boom": boom, "angles_deg": angles, "tip_masses": masses, "node_counts": node_counts,
            "method": method, "p": p, "solid_levels": solid_levels, "support": support,
            "check_support": check_support, "check_walls": check_walls, "judged_by": judged_by, "gated_nodes": gated,
            "tolerance": value(acc, "tolerance", src, fraction, 0.01, "[acceptance] tolerance"),
            "reference_error_target": value(acc, "reference_error_target", src, fraction, 0.001,
                                            "[acceptance] reference_error_target"),
            "support_target": value(acc, "support_target", src, fraction, 0.001, "[acceptance] support_target"),
            "ranks": value(ref, "ranks", src, lambda v: whole(v, 1, 64), 1,
                           "[reference] ranks (each solid subprocess runs on this many MPI ranks)"),
            "launcher": value(ref, "launcher", src, solid_process.check_launcher, None,
                              "[reference] launcher (how a solid subprocess starts its ranks)"), "quick": quick,
            "elements": element_names(static, "elements", src, name="[static] elements")}


# --- Run -------------------------------------------------------------------------------------------

def run(c, runner) -> dict:
    """Every ANCF case (each element), the solid levels, the second support realization, beam theory."""
    boom_inputs = boom_record(c.boom)
    ancf_code, solid_code = code_digest(*ancf_cases.CODE), code_digest(*solid_process.STATIC_CODE)
    ancf = []
    for element in c.elements:
        for m in c.tip_masses:
            for n in c.node_counts:
                for a in c.angles_deg:
                    inputs = {"boom": boom_inputs, "tip_mass": m, "n_nodes": n, "angle_deg": a, "p": c.p,
                              "method": c.method, "element": element}
                    record = runner.attempt(f"ANCF N={n:3d} phi={a:4.1f} deg m={m:g} kg {element}", "ancf-static",
                                            inputs, ancf_code,
                                            lambda: ancf_cases.static_case(c.boom.with_(tip_mass=m), n, a, c.method,
                                                                           c.p, element))
                    if record is not None:          # a case that failed costs only itself (Runner.attempt)
                        ancf.append(record)
    solid_levels = {}
    for level in c.solid_levels:
        inputs = {"boom": boom_inputs, "level": level, "support": c.support}
        if level == paraview.fields_level(c):                  # it also writes the ParaView fields
            solid_levels[level] = paraview.solid_unit(c, runner, level, inputs)
            continue
        solid_levels[level] = runner(f"solid {level} ({c.support})", "solid-units", inputs, solid_code,
                                     lambda: solid_process.static_units(c.boom, level, c.support, c.launch))
    support_check = wall_check = None
    check_level = "paper" if "paper" in c.solid_levels else (c.solid_levels or [None])[-1]
    if c.check_support and check_level:
        inputs = {"boom": boom_inputs, "level": check_level, "support": c.check_support}
        support_check = runner(f"solid {check_level} ({c.check_support})", "solid-units", inputs, solid_code,
                               lambda: solid_process.static_units(c.boom, check_level, c.check_support, c.launch))
    if c.check_walls and c.solid_levels:
        # on the coarsest level: what it checks, the walls' resolution, does not depend on the cells in
        # the walls' plane, and four cells through each wall cost k^2 more on every level
        walls, wall_level = 2 * WALL_CELLS, c.solid_levels[0]
        inputs = {"boom": boom_inputs, "level": wall_level, "support": c.support, "wall_cells": walls}
        wall_check = runner(f"solid {wall_level} ({c.support}, {walls} cells through each wall)", "solid-units",
                            inputs, solid_code,
                            lambda: solid_process.static_units(c.boom, wall_level, c.support, c.launch, walls))
    beam = [{"angle_deg": a, "tip_mass": m,
             "euler_bernoulli": beam_theory.tip_deflection(c.boom.with_(tip_mass=m), math.radians(a)),
             "timoshenko": beam_theory.tip_deflection(c.boom.with_(tip_mass=m), math.radians(a), "timoshenko"),
             "timoshenko_ancf": beam_theory.tip_deflection(c.boom.with_(tip_mass=m), math.radians(a),
                                                           "timoshenko", nu=0.0, shear_coefficient=1.0)}
            for a, m in c.cases()]
    return {"ancf": ancf, "solid_levels": solid_levels, "support_check": support_check, "wall_check": wall_check,
            "beam_theory": beam,
            "code": {"ancf": ancf_code, "solid": solid_code}}


# --- Judge -----------------------------------------------------------------------------------------

def judge(results: dict) -> dict:
    """The static gate row: N = gated_nodes against the reference, per angle and tip mass."""
    c = results["campaign"]
    tol = c["tolerance"]
    rows = metrics.comparison(results)
    failing = []
    for r in rows:
        r["passed"], r["error_bound"] = bounded(r["rel_error"], r["ref_error"], tol) if r["gated"] else (None, None)
        if r["gated"] and not r["passed"]:
            failing.append(failure(f"N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg",
                                   r["rel_error"], r["ref_error"], r["error_bound"], tol))
    reference = [{"angle_deg": a, "tip_mass": m, **v} for (a, m), v in metrics.reference_values(results).items()]
    notes = []
    rules = sorted({v["rule"] for v in reference})
    for rule in rules:
        count = sum(v["rule"] == rule for v in reference)
        if rule == "spread":
            notes.append(f"Judged with an unconverged reference: in {count} of {len(reference)} cases the solid "
                         "levels do not converge monotonically, and the reference's own error is taken as the "
                         "spread of the levels.")
        elif rule == "assumed-order":
            notes.append(f"The reference's own error assumes order 2 (two levels; no order observed) in {count} cases.")
        elif rule == "none":
            notes.append("One solid level: the reference's own error is unknown, so it judges nothing.")
    if not reference:
        notes.append("No solid level: the cases are compared with Timoshenko beam theory, whose own error is "
                     "not estimated, so they are not judged.")
    supports = metrics.check_difference(results, "support_check")
    if supports and max(supports.values()) >= c["support_target"]:
        notes.append(f"The two realizations of the supports differ by up to {pct(max(supports.values()))}, above "
                     f"their target {100 * c['support_target']:g} %.")
    walls = metrics.check_difference(results, "wall_check")
    if walls and max(walls.values()) >= c["reference_error_target"]:
        notes.append(f"Twice the cells through each wall move the reference by up to {pct(max(walls.values()))}, above "
                     f"the target of its own error {100 * c['reference_error_target']:g} %: the levels' "
                     f"{WALL_CELLS} cells through the walls are not enough.")
    errors = [v["error"] for v in reference if not math.isnan(v["error"])]
    worst = max(errors, default=math.nan)
    if errors and worst >= c["reference_error_target"]:
        notes.append(f"The reference's largest own error, {pct(worst)}, is above its target "
                     f"{100 * c['reference_error_target']:g} %.")
    return {"tolerance": tol, "gated_nodes": c["gated_nodes"], "rows": rows, "reference": reference,
            "reference_rules": {rule: RULES[rule] for rule in rules}, "reference_error_max": worst,
            "notes": notes, "passed": not failing, "failing": failing}


def headline(part: dict) -> str:
    return f"N = {part['gated_nodes']} within {100 * part['tolerance']:g} % of the static reference"


# --- Section ---------------------------------------------------------------------------------------

def section(results: dict, verdict: dict, out: Path) -> Section:
    """The acceptance table, the static figures, the reference per level, every ANCF case; cases.csv."""
    c, static = results["campaign"], verdict["static"]
    rows = static["rows"]
    ref = {(r["angle_deg"], r["tip_mass"]): r for r in static["reference"]}
    supports, gaps = metrics.check_difference(results, "support_check"), metrics.nonlinear_gap(results)
    walls = metrics.check_difference(results, "wall_check")
    figures = [Figure(f"deflection_m{m:g}.png", figure_deflection_vs_angle(rows, m), _deflection_caption(results, m))
               for m in c["tip_masses"]]
    by_n = figure_error_vs_nodes(results, c["tolerance"])
    if by_n:
        figures.append(Figure("error_vs_nodes.png", by_n, "Relative error of ANCF-FFR against the 3D reference, by "
                              "N (no paper figure: the error behind the paper's Figs. 4 and 5)"))
    convergence = figure_mesh_convergence(results, ref)
    if convergence:
        figures.append(Figure("mesh_convergence.png", convergence, "The 3D reference's mesh convergence (no paper "
                              "figure: the paper used one ABAQUS mesh)"))
    split_diff = max(abs(r["split_minus_newton"] / r["w_newton"]) for r in rows)
    facts = [
        f"Campaign `{c['name']}` from `{Path(c['source']).name}`: {len(rows)} ANCF cases "
        f"(N = {', '.join(map(str, c['node_counts']))}; angles {', '.join(f'{a:g}' for a in c['angles_deg'])} deg; "
        f"tip mass {', '.join(f'{m:g}' for m in c['tip_masses'])} kg).",
        f"Reference: 3D Q2 solid in dolfinx, levels {', '.join(c['solid_levels']) or 'none'}, judged by "
        f"{c['judged_by']}; its largest estimated own error: {fmt(100 * static['reference_error_max'], '.4f')} % "
        f"(target {100 * c['reference_error_target']:g} %), by "
        + "; ".join(static["reference_rules"].values()) + ". A case passes when its error plus the "
        "reference's own error is below the tolerance.",
        f"The paper's split iteration (p = {c['p']:g}) against exact Newton: largest |w_split - w_Newton| / |w| "
        f"= {split_diff:.1e} (its truncation error). The gate judges {c['method']}.",
        f"Supports: {c['support']}; second realization {c['check_support'] or 'not run'}"
        + (f", largest difference {100 * max(supports.values()):.4f} % (target {100 * c['support_target']:g} %)."
           if supports else "."),
    ]
    facts += beam_theory_facts(results, rows, supports)
    if walls:
        facts.append(f"Walls: {WALL_CELLS} cells through each wall on every level; with {2 * WALL_CELLS} on level "
                     f"{results['wall_check']['level']} w moves by up to {100 * max(walls.values()):.4f} % (against "
                     f"the reference's own error target {100 * c['reference_error_target']:g} %).")
    md = [f"## Acceptance: N = {c['gated_nodes']} against the reference (tolerance {100 * c['tolerance']:g} %)", ""]
    md += gated_table(rows) + ["", "## The reference: 3D solid per mesh level, extrapolation, beam theory", ""]
    md += reference_table(results, ref, supports, gaps, walls)
    md += ["", "## Every ANCF case", ""] + all_cases_table(rows)
    page = "".join([
        f"<h2>Acceptance at N = {c['gated_nodes']}</h2>", md_to_html_table(gated_table(rows)),
        "<h2>Static figures</h2>" + figures_html(figures),
        "<h2>The reference</h2>", md_to_html_table(reference_table(results, ref, supports, gaps, walls)),
        "<h2>Every ANCF case</h2>", md_to_html_table(all_cases_table(rows))])
    judged = metrics.judged_element(results)
    others = [r for e in results["campaign"].get("elements", ["paper"]) if e != judged
              for r in metrics.comparison(results, e)]
    write_cases_csv(out / "cases.csv", rows + others)
    return Section(markdown=md, html=page, figures=figures, facts=facts)


def beam_theory_facts(results: dict, rows: list, supports: dict | None) -> list[str]:
    """How far Euler-Bernoulli and Timoshenko are from the reference, and what separates them from it."""
    cases = {(r["angle_deg"], r["tip_mass"]): r for r in rows if r["reference"] == "solid"}
    if not cases:
        return []
    worst = lambda f: max(abs(f(r)) for r in cases.values())
    eb = worst(lambda r: r["w_euler_bernoulli"] / r["w_ref"] - 1)
    timoshenko = worst(lambda r: r["w_timoshenko"] / r["w_ref"] - 1)
    shear = worst(lambda r: (r["w_timoshenko"] - r["w_euler_bernoulli"]) / r["w_ref"])
    boom = results["campaign"]["boom"]
    section = "box" if boom.get("section") == "box" else "rectangle"
    return [f"Beam theory against the reference: Euler-Bernoulli up to {100 * eb:.3f} % from it, Timoshenko (nu and "
            f"Cowper's k of the {section}) up to {100 * timoshenko:.3f} %. Shear is what separates the two "
            f"(Timoshenko's shear term is up to {100 * shear:.3f} % of w); what Timoshenko still misses is the "
            "solid's own: the section's deformation and the local flexibility where the supports and M_B act on it"
            + (f" (how much the supports' realization alone moves w: up to {100 * max(supports.values()):.3f} %, "
               "the support check)." if supports else ".")]


def _deflection_caption(results: dict, m: float) -> str:
    n = PAPER_STATIC_FIGURES.get(float(m))
    return (f"Tip deflection against boom angle, m = {m:g} kg, every N, the 3D reference and Euler-Bernoulli ("
            + (papers_figure(results["campaign"], f"Fig. {n}") if n else "no paper figure: the paper has 0 and 50 kg")
            + ")")


def figure_deflection_vs_angle(rows, mass):
    """The paper's Figs. 4 and 5: w against the boom angle, a line per N, reference and beam theory."""
    fig, ax = pyplot().subplots(figsize=(HALF_WIDTH, 4.2))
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
    return png(fig)


def figure_mesh_convergence(results, ref):
    import matplotlib.ticker
    levels = list(results["campaign"]["solid_levels"])
    if len(levels) < 2:
        return None
    nx = [results["solid_levels"][lv]["cells"][0] for lv in levels]
    fig, ax = pyplot().subplots(figsize=(HALF_WIDTH, 4.2))
    for case, r in sorted(ref.items()):
        d = [abs(r["levels"][lv] - r["w"]) / abs(r["w"]) for lv in levels]
        if all(x > 0 for x in d[:-1]):
            ax.loglog(nx[:len(d)], [max(x, 1e-12) for x in d], marker="o", ms=3, lw=0.8,
                      label=f"{case[0]:g} deg, {case[1]:g} kg")
    target = results["campaign"]["reference_error_target"]
    ax.axhline(target, color="r", ls="--", lw=1, label=f"{100 * target:g} % target")
    ax.set(xlabel="cells along the boom n_x", ylabel="|w_level - w_ref| / |w_ref|",
           title="3D reference: mesh convergence")
    ax.set_xticks(nx, [str(n) for n in nx])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=MIN_FONT_PT, ncol=2)
    return png(fig)


def gated_table(rows):
    """Markdown rows of the N = gated cases: the acceptance table."""
    lines = ["| angle (deg) | tip mass (kg) | w ANCF (mm) | w reference (mm) | reference's own error (%) "
             "| relative error (%) | error + own error (%) | result |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r["gated"]), key=lambda r: (r["tip_mass"], r["angle_deg"])):
        lines.append(f"| {r['angle_deg']:g} | {r['tip_mass']:g} | {1e3 * r['w_ancf']:.3f} | "
                     f"{1e3 * r['w_ref']:.3f} | {fmt(100 * r['ref_error'], '.3f')} | "
                     f"{100 * r['rel_error']:.3f} | {fmt(100 * r['error_bound'], '.3f')} | "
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


def reference_table(results, ref, supports, gaps, walls=None):
    levels = list(results["campaign"]["solid_levels"])
    head = ["angle (deg)", "mass (kg)"] + [f"{lv} (mm)" for lv in levels] + [
        "extrapolated (mm)", "est. error (%)", "order", "Euler-Bernoulli (mm)", "Timoshenko nu=0.3 (mm)",
        "support diff. (%)"] + (["wall check (%)"] if walls else []) + ["nonlinear gap (%)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    beam = {(b["angle_deg"], b["tip_mass"]): b for b in results["beam_theory"]}
    for case, r in sorted(ref.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        b = beam[case]
        cells = [f"{case[0]:g}", f"{case[1]:g}"] + [f"{1e3 * r['levels'][lv]:.4f}" for lv in levels] + [
            f"{1e3 * r['w']:.4f}", fmt(100 * r["error"], ".4f"), fmt(r["order"], ".2f"),
            f"{1e3 * b['euler_bernoulli']:.4f}", f"{1e3 * b['timoshenko']:.4f}",
            fmt(100 * supports[case], ".4f") if supports else "not run"] + (
            [fmt(100 * walls[case], ".4f")] if walls else []) + [
            fmt(100 * gaps[case]["gap"], ".4f") if gaps and case in gaps else "not run"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


CSV_FIELDS = ["element", "n_nodes", "angle_deg", "tip_mass", "method", "w_ancf", "w_newton", "w_split",
              "split_minus_newton", "w_ref", "ref_error", "ref_rule", "rel_error", "error_bound", "gated", "passed",
              "w_euler_bernoulli", "w_timoshenko", "newton_iterations", "split_iterations", "newton_residual",
              "split_residual"]


def write_cases_csv(path, rows):
    """Every ANCF case as CSV (lengths in m, errors as fractions), written atomically."""
    buf = io.StringIO()
    buf.write("# lengths in m, errors as fractions; w is the tip deflection along e_y(phi)\n")
    writer = csv.DictWriter(buf, fieldnames=CSV_FIELDS, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(path, buf.getvalue())

