"""The second-order part of a campaign: second-order ANCF-FFR (ancf/geometric.py) against the
geometrically nonlinear 3D solid (reference/nonlinear.py), beside the linear pair.

Units of work, run through the campaign's Runner (cached by their inputs and code):
- "ancf-second-order": w of the second-order ANCF model for every (N, angle, tip mass) of [static];
- "solid-nonlinear-level": the nonlinear solid of one mesh level ([reference] nonlinear_levels), all
  cases on one factorization, in its own process (verify/solid_process.py, like the linear levels);
  on the first (coarsest) level the case the nonlinearity moves most is solved again with the load step
  halved and the Newton tolerance tightened (`check`): the change of its w says whether load stepping and
  tolerance are converged.

The nonlinear reference is estimated over the levels by reference/convergence.estimate (the one rule
for a reference's own error), and so is the linear solid of the same units (same meshes, supports and
loads), so that the change linear -> nonlinear of the solid is compared with that of ANCF-FFR.
`comparison(results)` gives the rows; `judge` judges them (the second gate row: second-order
ANCF at the gated N against the nonlinear solid); `report_lines(results, verdict)` the Markdown.

No dolfinx import here: the solid runs in subprocesses.
"""
from __future__ import annotations

import math
import time

from ancf import statics
from ancf.assembly import assemble
from meshes.boom_mesh import level_cells
from problem.boom import boom_record
from problem.checks import flag, fraction
from reference.convergence import estimate

from .. import metrics, solid_process
from ..cache import code_digest
from ..config import CampaignError, levels, value
from ..page import HALF_WIDTH, Figure, Section, figures_html, md_section_html, percent, png, pyplot
from ..rule import bounded, failure

# The code behind this module's records (verify.cache.code_digest): this module and the model it runs.
ANCF_CODE = ("verify.studies.second_order",)
SOLID_CODE = ("verify.studies.second_order", "verify.solid_process", "reference.__main__", "reference.nonlinear")
STEP_CHECK_TARGET = 1e-4      # [acceptance] step_check_target's default: load step halved, tolerance tightened


def _key(a, m):
    return (float(a), float(m))


# --- The units ---------------------------------------------------------------------------------

def ancf_case(boom, n_nodes: int, angle_deg: float, element: str = "paper") -> dict:
    """w of the second-order and of the linear ANCF-FFR model (Newton) for one case."""
    model = assemble(boom, n_nodes, element)
    phi = math.radians(angle_deg)
    second = statics.second_order_newton(model, phi)
    linear = statics.static_newton(model, phi)
    return {"n_nodes": n_nodes, "angle_deg": angle_deg, "tip_mass": boom.tip_mass,
            "w_second_order": second.tip_deflection, "w_linear": linear.tip_deflection,
            "passes": second.iterations,
            "second_order_seconds": second.seconds, "linear_seconds": linear.seconds}


def solid_level(boom, level: str, angles, masses, launch, check: bool, progress) -> dict:
    """The nonlinear solid of one level in its own process (reference/nonlinear.py)."""
    out = solid_process.nonlinear_units(boom, level, angles, masses, check, launch)
    out["cells"] = list(level_cells(level, boom))
    out["seconds"] = out["wall_time"]
    return out


KEY = "second_order"    # its part of the verdict: the second gate row
SIDE = "solid"          # its units run in the solid's thread (the nonlinear solid is most of it)
USES = ()   # the other studies whose results its judge and section need


KEYS = {"static": ("second_order",), "reference": ("nonlinear_levels", "nonlinear_level"),
        "quick": ("nonlinear_levels",), "acceptance": ("step_check_target",)}


def load(data: dict, src: str, quick: bool, fields: dict) -> dict:
    """[static] second_order (true or false) and [reference] nonlinear_levels ([quick]'s over it)."""
    ref = dict(data.get("reference", {}))
    if quick and "nonlinear_levels" in data.get("quick", {}):
        ref["nonlinear_levels"] = data["quick"]["nonlinear_levels"]
    if "nonlinear_level" in ref:
        raise CampaignError(f"{src}: [reference] nonlinear_level is not a setting: nonlinear_levels = [...] lists "
                            "the levels of the nonlinear solid (Richardson-extrapolated like solid_levels), run when "
                            "[static] second_order = true")
    nonlinear_levels = levels(ref, "nonlinear_levels", src, "[reference] nonlinear_levels")
    second = value(data.get("static", {}), "second_order", src, flag, False, "[static] second_order")
    return {"second_order": second, "nonlinear_levels": nonlinear_levels if second else (),
            # how far w may move when the nonlinear solid's load step is halved and its tolerance tightened
            "step_check_target": value(data.get("acceptance", {}), "step_check_target", src, fraction,
                                       STEP_CHECK_TARGET, "[acceptance] step_check_target")}


def run(c, runner) -> dict:
    """The second-order part of campaign c, or None when [static] second_order is off."""
    return {"second_order": units(c, runner) if c.second_order else None}


def units(c, runner) -> dict:
    """Every unit of the second-order part of campaign c (verify.campaign.Campaign)."""
    boom_inputs = boom_record(c.boom)
    ancf_code = code_digest(*ANCF_CODE)
    ancf = []
    for m in c.tip_masses:
        for n in c.node_counts:
            for a in c.angles_deg:
                inputs = {"boom": boom_inputs, "tip_mass": m, "n_nodes": n, "angle_deg": a, "element": c.element}
                ancf.append(runner(f"ANCF 2nd order N={n:3d} phi={a:4.1f} deg m={m:g} kg", "ancf-second-order",
                                   inputs, ancf_code,
                                   lambda: ancf_case(c.boom.with_(tip_mass=m), n, a, c.element)))
    solid_code = code_digest(*SOLID_CODE)
    levels = {}
    for i, level in enumerate(c.nonlinear_levels):
        check = i == 0
        inputs = {"boom": boom_inputs, "level": level, "angles": list(c.angles_deg),
                  "masses": list(c.tip_masses), "check": check, "ranks": c.ranks}
        levels[level] = runner(f"nonlinear solid {level}" + (" (with the step/tolerance check)" if check else ""),
                               "solid-nonlinear-level", inputs, solid_code,
                               lambda: solid_level(c.boom, level, c.angles_deg, c.tip_masses, c.launch, check,
                                                   runner.progress))
    return {"ancf": ancf, "levels": levels, "nonlinear_levels": list(c.nonlinear_levels),
            "gated_nodes": c.gated_nodes, "tolerance": c.tolerance}


def table_lines(boom, rows: list[dict]) -> list[str]:
    """`python -m verify table --second-order`: w of the second-order model (Newton, ancf/geometric.py)
    for the cases of the linear table's rows, and its change against their linear w_newton; each row
    gains them as w_second_order (m) and second_order_change ((w_2nd - w) / |w|) for the CSV."""
    t0 = time.perf_counter()
    second, seconds = {}, 0.0
    for m in sorted({r["tip_mass"] for r in rows}):
        for n in sorted({r["n_nodes"] for r in rows}):
            model = assemble(boom.with_(tip_mass=m), n, rows[0]["element"])
            for r in (r for r in rows if r["tip_mass"] == m and r["n_nodes"] == n):
                s = statics.second_order_newton(model, math.radians(r["angle_deg"]))
                second[(n, r["angle_deg"], m)] = s.tip_deflection
                seconds += s.seconds
    angles = sorted({r["angle_deg"] for r in rows})
    lines = ["\nsecond-order ANCF-FFR (geometric stiffness of the axial force, ancf/geometric.py): w (mm), "
             "and the largest change against the linear w, max (w_2nd - w) / |w|"]
    for m in sorted({r["tip_mass"] for r in rows}):
        lines.append(f"\ntip mass {m:g} kg\n{'N':>4} " + " ".join(f"{a:>9g} deg" for a in angles)
                     + f"   {'change':>9}")
        for n in sorted({r["n_nodes"] for r in rows}):
            sel = sorted((r for r in rows if r["tip_mass"] == m and r["n_nodes"] == n), key=lambda r: r["angle_deg"])
            w2 = [second[(n, r["angle_deg"], m)] for r in sel]
            for w, r in zip(w2, sel):
                r["w_second_order"], r["second_order_change"] = w, (w - r["w_newton"]) / abs(r["w_newton"])
            change = max(((w - r["w_newton"]) / abs(r["w_newton"]) for w, r in zip(w2, sel)), key=abs)
            lines.append(f"{n:4d} " + " ".join(f"{1e3 * w:13.4f}" for w in w2) + f"   {100 * change:+8.3f}%")
    lines.append(f"\n{len(second)} cases, seconds: second-order Newton {seconds:.3f} (linear Newton "
                 f"{sum(r['newton_seconds'] for r in rows):.3f}); all {time.perf_counter() - t0:.3f} with assembly")
    return lines


# --- The reference: extrapolation and its own error ----------------------------------------------

def solid_reference(part: dict) -> dict:
    """(angle, mass) -> nonlinear and linear solid, extrapolated, with their own errors."""
    names = part["nonlinear_levels"]
    if not names:
        return {}
    levels = [part["levels"][n] for n in names]
    h = [1.0 / lv["cells"][0] for lv in levels]
    per = [{_key(c["angle_deg"], c["tip_mass"]): c for c in lv["cases"]} for lv in levels]
    out = {}
    for case in per[0]:
        stopped = [p[case] for p in per if p[case].get("w") is None]
        if stopped:                           # a limit point (reference/nonlinear.py): a finding, no w
            out[case] = {"limit_point": stopped[0].get("limit_point") or "the nonlinear solid found no equilibrium",
                         "load_factor": min(c.get("load_factor", 0.0) for c in stopped)}
            continue
        nl = estimate(h, [p[case]["w"] for p in per])
        lin = estimate(h, [p[case]["w_linear"] for p in per])
        changes = [(p[case]["w"] - p[case]["w_linear"]) / abs(p[case]["w_linear"]) for p in per]
        out[case] = {"w_nonlinear": nl.value, "error_nonlinear": nl.error, "order_nonlinear": nl.order,
                     "rule_nonlinear": nl.rule, "w_linear": lin.value,
                     "error_linear": lin.error, "order_linear": lin.order,
                     "levels_nonlinear": [p[case]["w"] for p in per], "change_per_level": changes}
    return out


def step_check(part: dict, target: float) -> dict | None:
    """The load-step / tolerance check of the first level: |w_check - w| / |w| of the case it was run on
    (reference/nonlinear.py: the one the nonlinearity moves most), and which case that is, against target
    ([acceptance] step_check_target)."""
    for name in part.get("nonlinear_levels", []):
        lv = part["levels"][name]
        if lv.get("check"):
            c = next((c for c in lv["cases"] if c.get("w_check") is not None and c.get("w") is not None), None)
            if c is None:
                return None
            move = abs(c["w_check"] - c["w"]) / abs(c["w"])
            return {"level": name, "move": move, "angle_deg": c["angle_deg"], "tip_mass": c["tip_mass"],
                    "target": target, "passed": move < target, "tol": lv["tol"],
                    "check_tol": lv["check_tol"], "load_steps": lv["load_steps"]}
    return None


# --- Comparison and gate -----------------------------------------------------------------------

def comparison(results: dict) -> list[dict]:
    """Per angle and mass at the gated N: second-order and linear ANCF against the extrapolated
    nonlinear and linear solid, the errors and the two changes linear -> second order / nonlinear."""
    part = results.get("second_order")
    if not part:
        return []
    ref = solid_reference(part)
    rows = []
    for r in part["ancf"]:
        if r["n_nodes"] != part["gated_nodes"]:
            continue
        case = _key(r["angle_deg"], r["tip_mass"])
        row = {"angle_deg": r["angle_deg"], "tip_mass": r["tip_mass"], "n_nodes": r["n_nodes"],
               "w_second_order": r["w_second_order"], "w_ancf_linear": r["w_linear"],
               "change_ancf": (r["w_second_order"] - r["w_linear"]) / abs(r["w_linear"])}
        if case in ref and "limit_point" in ref[case]:
            row |= {"limit_point": ref[case]["limit_point"], "load_factor": ref[case]["load_factor"]}
        elif case in ref:
            s = ref[case]
            row |= {k: s[k] for k in ("w_nonlinear", "error_nonlinear", "rule_nonlinear", "w_linear", "error_linear")}
            row["w_solid_linear"] = row.pop("w_linear")
            row["error"] = abs(r["w_second_order"] - s["w_nonlinear"]) / abs(s["w_nonlinear"])
            row["error_linear_pair"] = abs(r["w_linear"] - s["w_linear"]) / abs(s["w_linear"])
            row["error_linear_vs_nonlinear"] = abs(r["w_linear"] - s["w_nonlinear"]) / abs(s["w_nonlinear"])
            row["change_solid"] = (s["w_nonlinear"] - s["w_linear"]) / abs(s["w_linear"])
            row["change_difference"] = abs(row["change_ancf"] - row["change_solid"])
        rows.append(row)
    return rows


# --- Report --------------------------------------------------------------------------------------

def report_lines(results: dict, judged: dict | None) -> list[str]:
    """Markdown: the second gate row (judged: verify.verdict's second-order part, None when not
    evaluated), the table per angle and mass (mm, %), the reference's own error, the step/tolerance
    check, the costs."""
    part = results.get("second_order")
    if not part:
        return []
    rows = judged["rows"] if judged else comparison(results)
    tol = part["tolerance"]
    passed, failing = (judged["passed"], judged["failing"]) if judged else (None, [])
    n = part["gated_nodes"]
    lines = ["## Second order: the P-delta effect, ANCF-FFR against the nonlinear 3D solid", ""]
    lines.append("Second-order ANCF-FFR adds the geometric stiffness of the axial force N(x) (ancf/geometric.py; "
                 "not in the paper) to the constant K; the reference is the total-Lagrangian St. Venant-Kirchhoff "
                 "solid (reference/nonlinear.py) on the levels " + (", ".join(part["nonlinear_levels"]) or "none")
                 + ", Richardson-extrapolated like the linear one, beside the linear solid of the same runs.")
    lines.append("")
    if passed is None:
        lines += ["**Second gate row: not evaluated** (no nonlinear solid level in this campaign).", ""]
    else:
        worst = max((r["error_bound"] for r in rows if "error_bound" in r), default=float("nan"))
        lines += [f"**Second gate row: {'PASS' if passed else 'FAIL'}**: second-order ANCF-FFR at N = {n} against "
                  f"the nonlinear solid, largest error plus the reference's own error {100 * worst:.3f} % "
                  f"(criterion {100 * tol:g} %)" + ("" if passed else "; " + "; ".join(failing)) + ".", ""]
    head = ("| phi (deg) | m (kg) | w 2nd-order ANCF (mm) | w linear ANCF (mm) | w nonlinear solid (mm) | "
            "w linear solid (mm) | 2nd vs NL solid (%) | lin. ANCF vs lin. solid (%) | lin. ANCF vs NL solid (%) | "
            "change ANCF (%) | change solid (%) | difference of the changes (% of w) | NL solid own error (%) |")
    lines += [head, "|" + "---|" * (head.count("|") - 1)]
    for r in sorted(rows, key=lambda r: (r["tip_mass"], r["angle_deg"])):
        lines.append(f"| {r['angle_deg']:g} | {r['tip_mass']:g} | {1e3 * r['w_second_order']:.4f} | "
                     f"{1e3 * r['w_ancf_linear']:.4f} | "
                     + (f"{1e3 * r['w_nonlinear']:.4f} | {1e3 * r['w_solid_linear']:.4f} | {percent(r['error'])} | "
                        f"{percent(r['error_linear_pair'])} | {percent(r['error_linear_vs_nonlinear'])} | "
                        if "error" in r else "- | - | - | - | - | ")
                     + f"{percent(r['change_ancf'], '+.3f')} | "
                     + (f"{percent(r['change_solid'], '+.3f')} | {percent(r['change_difference'])} | "
                        f"{percent(r['error_nonlinear'], '.4f')} |" if "error" in r else "- | - | - |"))
    lines.append("")
    for r in comparison(results):
        if "limit_point" in r:
            lines.append(f"Limit point at {r['angle_deg']:g} deg and {r['tip_mass']:g} kg: {r['limit_point']}. "
                         "The second-order model's w there is not verified.")
    lines.append("change = (w_second-order - w_linear) / |w_linear| for ANCF-FFR, "
                 "(w_nonlinear - w_linear) / |w_linear| "
                 "for the solid (negative: further toward the ground); the gate judges 2nd-order ANCF against the "
                 "nonlinear solid (the table's first error column), the changes show how much of w the "
                 "nonlinearity is.")
    judged = [r for r in rows if "error" in r]
    if judged:
        lines.append("Largest |change ANCF - change solid|: "
                     f"{100 * max(r['change_difference'] for r in judged):.4f} % of w. The nonlinear reference's own "
                     f"estimated error: at most {100 * max(r['error_nonlinear'] for r in judged):.4f} %.")
    check = step_check(part, results["campaign"].get("step_check_target", STEP_CHECK_TARGET))
    if check:
        lines.append(f"Load stepping and Newton tolerance ({check['level']} level, on the case the nonlinearity "
                     f"moves most, {check['angle_deg']:g} deg and {check['tip_mass']:g} kg): halving the load step "
                     f"({check['load_steps']} -> {2 * check['load_steps']} steps) and tightening the tolerance "
                     f"({check['tol']:g} -> {check['check_tol']:g}) moves w by {100 * check['move']:.1e} % "
                     f"(target {100 * check['target']:g} %): {'converged' if check['passed'] else 'NOT converged'}.")
    if part["levels"]:
        lines += ["", "Iterations: on the first case's tangent for every case, Anderson-accelerated; a case that "
                  "does not converge on it gets its own (reference/nonlinear.py).", "",
                  "| level | dofs | ranks | wall time (s) | set-up (s) | iterations per case | cases on their own "
                  "tangent |", "|---|---|---|---|---|---|---|"]
        for name in part["nonlinear_levels"]:
            lv = part["levels"][name]
            its = [c["iterations"] for c in lv["cases"]]
            own = sum(c.get("own_tangent", 0) > 0 for c in lv["cases"])
            lines.append(f"| {name} | {lv['dofs']} | {lv['ranks']} | {lv['wall_time']:.1f} | "
                         f"{lv['set_up_seconds']:.1f} | {min(its)}-{max(its)} | {own} of {len(its)} |")
    t2 = sum(r["second_order_seconds"] for r in part["ancf"])
    t1 = sum(r["linear_seconds"] for r in part["ancf"])
    lines += ["", f"ANCF-FFR, {len(part['ancf'])} cases in process: second order {t2:.3f} s, linear (Newton) "
              f"{t1:.3f} s."]
    return lines


def judge(results: dict) -> dict | None:
    """The second gate row: second-order ANCF-FFR against the nonlinear solid; None without one."""
    every = comparison(results)
    rows = [r for r in every if "error" in r]
    stopped = [r for r in every if "limit_point" in r]
    if not rows and not stopped:
        return None
    tol, failing = results["campaign"]["tolerance"], []
    for r in stopped:                        # the model gives a w where the reference finds no equilibrium
        failing.append(f"second order N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg: not "
                       f"verified: {r['limit_point']}")
    for r in rows:
        r["passed"], r["error_bound"] = bounded(r["error"], r["error_nonlinear"], tol)
        if not r["passed"]:
            failing.append(failure(f"second order N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg",
                                   r["error"], r["error_nonlinear"], r["error_bound"], tol,
                                   "the nonlinear reference's own error"))
    check = step_check(results["second_order"], results["campaign"].get("step_check_target", STEP_CHECK_TARGET))
    if check and not check["passed"]:
        failing.append(f"second order: the nonlinear solid is not converged in its load step and tolerance (halving "
                       f"the step moves w by {100 * check['move']:.1e} %, against [acceptance] step_check_target "
                       f"{100 * check['target']:g} %)")
    assumed = sum(r.get("rule_nonlinear") == "assumed-order" for r in rows)
    notes = [f"The nonlinear reference's own error assumes order 2 (two levels) in {assumed} cases."] if assumed else []
    if any(r.get("rule_nonlinear") == "spread" for r in rows):
        notes.append("The second gate row judged with an unconverged nonlinear reference (the spread of its levels).")
    return {"tolerance": tol, "rows": rows, "notes": notes, "passed": not failing, "failing": failing}


def headline(part: dict) -> str:
    return f"second order within {100 * part['tolerance']:g} % of the nonlinear solid"


def section(results: dict, verdict: dict, out) -> Section | None:
    """The second gate row's table, the reference's own error, the step check; the nonlinear gap figure."""
    md = report_lines(results, verdict.get("second_order"))
    gaps = metrics.nonlinear_gap(results)
    figures, facts = [], []
    if gaps:
        figures.append(Figure("nonlinear_gap.png", figure_nonlinear_gap(gaps),
                              "Geometrically nonlinear against linear 3D solid (no paper figure)"))
        (a, m), g = max(gaps.items(), key=lambda kv: abs(kv[1]["gap"]))
        finest = metrics.nonlinear_level(results)
        facts.append(f"Geometric nonlinearity (total-Lagrangian solid, {finest['level']} level, "
                     f"{finest['support']} supports) moves w by up to {100 * g['gap']:+.2f} % "
                     f"(at {a:g} deg, {m:g} kg): what the small-deformation assumption of ANCF-FFR costs. "
                     "The gate judges ANCF-FFR against the linear solid, the same physics.")
    if not md and not figures:
        return None
    return Section(markdown=md, html=md_section_html(md) + figures_html(figures), figures=figures, facts=facts)


def figure_nonlinear_gap(gaps):
    fig, ax = pyplot().subplots(figsize=(HALF_WIDTH, 4.2))
    for mass in sorted({m for _, m in gaps}):
        pts = sorted((a, 100 * g["gap"]) for (a, m), g in gaps.items() if m == mass)
        ax.plot(*zip(*pts), marker="o", label=f"m = {mass:g} kg")
    ax.set(xlabel="boom angle phi (deg)", ylabel="(w_nonlinear - w_linear) / |w_linear| (%)",
           title="What the small-deformation assumption costs (3D solid)")
    ax.grid(alpha=0.3)
    ax.legend()
    return png(fig)
