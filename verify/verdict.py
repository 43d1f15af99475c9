"""The verdict of a campaign, computed once from its results: every pass or fail of the suite is here.

`evaluate(results)` gives the rows, the reference values with their own error, what passed and what
failed; results.json stores it, and the report, the command line and the baseline read it from there.

One rule for every criterion: it passes when the measured error plus the reference's own estimated
error, in the same measure, is below its tolerance, so that the true error is below the tolerance as
far as the reference can tell. A reference whose own error is unknown judges nothing: the criterion
fails and says why. The reference's own error comes from reference/convergence.py (static and
frequency) and from verify/dynamic.py's ingredients (w(t)); a reference that did not converge
monotonically is judged with the spread of its levels, and the verdict says so.

Static (N = gated_nodes): |w_ANCF - w_ref| / |w_ref| + error(w_ref) < tolerance, per angle and mass.
Second order (N = gated_nodes, when the campaign runs the nonlinear solid; verify/second_order.py):
  |w_2nd - w_NL| / |w_NL| + error(w_NL) < tolerance, per angle and mass, the second gate row.
Dynamic (N = gated_nodes, per profile and tip mass, against the modal reference):
  first in-plane frequency: |f - f_ref| / f_ref + error(f_ref) < frequency,
  starting stage: max |w - w_ref| / swing + reference error / swing < starting,
  luffing stage amplitude: |A - A_ref| / A_ref + reference error / A_ref < luffing_amplitude,
with the tolerances of the campaign's [acceptance] (verify/campaign.py).
These three rows judge the campaign's element formulation (the first of [static] elements, the paper's).
Element row ([acceptance] element_row: another element formulation, e.g. assumed-shear):
  statics at N = static_nodes: |w - w_ref| / |w_ref| + error(w_ref) < tolerance, per angle and mass;
  dynamics at N = dynamic_nodes, every stage, profile and tip mass:
  max |w - w_ref| / swing + reference error / swing < stages.
"""
from __future__ import annotations

import math

from reference.convergence import RULES

from . import metrics

DYNAMIC_CRITERIA = ("frequency", "starting", "luffing_amplitude")


def _bounded(measured: float, own: float | None, tolerance: float) -> tuple[bool, float]:
    """(passed, bound) of the one rule; an unknown own error (None or NaN) fails."""
    bound = measured + (math.nan if own is None else own)
    return bool(bound < tolerance), bound       # NaN < x is False


def _pct(x) -> str:
    return "unknown" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.3f} %"


def static_verdict(results: dict) -> dict:
    c = results["campaign"]
    tol = c["tolerance"]
    rows = metrics.comparison(results)
    failing = []
    for r in rows:
        r["passed"], r["error_bound"] = (_bounded(r["rel_error"], r["ref_error"], tol) if r["gated"]
                                         else (None, None))
        if r["gated"] and not r["passed"]:
            failing.append(f"N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg: error "
                           f"{_pct(r['rel_error'])} + the reference's own error {_pct(r['ref_error'])} "
                           f"= {_pct(r['error_bound'])}, not below {100 * tol:g} %")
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
    supports = metrics.support_difference(results)
    if supports and max(supports.values()) >= c["support_target"]:
        notes.append(f"The two realizations of the supports differ by up to {_pct(max(supports.values()))}, above "
                     f"their target {100 * c['support_target']:g} %.")
    errors = [v["error"] for v in reference if not math.isnan(v["error"])]
    worst = max(errors, default=math.nan)
    if errors and worst >= c["reference_error_target"]:
        notes.append(f"The reference's largest own error, {_pct(worst)}, is above its target "
                     f"{100 * c['reference_error_target']:g} %.")
    return {"tolerance": tol, "gated_nodes": c["gated_nodes"], "rows": rows, "reference": reference,
            "reference_rules": {rule: RULES[rule] for rule in rules}, "reference_error_max": worst,
            "notes": notes, "passed": not failing, "failing": failing}


def dynamic_verdict(results: dict) -> dict | None:
    """The luffing motion of N = gated_nodes against the modal reference; None without one."""
    from . import dynamic
    dyn = results.get("dynamic")
    if not dyn or not dyn["runs"]["solid"]:
        return None
    c = results["campaign"]
    tol, n = c["dynamic_tolerances"], c["gated_nodes"]
    judged = metrics.judged_element(results)
    rows = [r for r in dynamic.comparison(dyn) if r["element"] == judged]
    own = dynamic.reference_error(dyn)
    own_by = {(r["profile"], r["tip_mass"], r["stage"]): r["total"] for r in own}
    f_own = {(r["profile"], r["tip_mass"]): (r.get("frequency_error") or {}).get("error")
             for r in dyn["runs"]["solid"]}
    failing, checks = [], []
    for r in (r for r in rows if r["n_nodes"] == n):
        key, where = (r["profile"], r["tip_mass"]), f"N={n} {r['profile']} m={r['tip_mass']:g} kg"
        ref_own = own_by.get((*key, r["stage"]))
        if r["stage"] == "starting":
            f, f_ref = r["model_frequency"], r["reference_frequency"]
            measured = abs(f - f_ref) / f_ref if f and f_ref else math.nan
            checks.append((where, "frequency", f"first in-plane frequency {f or math.nan:.4f} Hz against "
                           f"{f_ref or math.nan:.4f} Hz", measured, f_own.get(key)))
            checks.append((where, "starting", "starting stage, max error of the swing", r["max_error_swing"], ref_own))
        if r["stage"] == "luffing":
            amp_own = (ref_own * r["swing_ref"] / r["amplitude_ref"] if ref_own is not None and r["amplitude_ref"]
                       else None)
            checks.append((where, "luffing_amplitude", "luffing stage amplitude", abs(r["amplitude_error"]), amp_own))
    results_rows = []
    for where, criterion, what, measured, ref_own in checks:
        passed, bound = _bounded(measured, ref_own, tol[criterion])
        results_rows.append({"where": where, "criterion": criterion, "what": what, "measured": measured,
                             "reference_error": ref_own, "bound": bound, "tolerance": tol[criterion], "passed": passed})
        if not passed:
            failing.append(f"{where}: {what}: error {_pct(measured)} + the reference's own error {_pct(ref_own)} "
                           f"= {_pct(bound)}, not below {100 * tol[criterion]:g} %")
    if not checks:
        failing.append(f"N={n}: no dynamic run of the gated N against the reference (dynamic.node_counts)")
    notes = []
    over = [r for r in own if r["total"] >= c["reference_error_target"]]
    if over:
        worst = max(over, key=lambda r: r["total"])
        notes.append(f"The dynamic reference's own error is above its target {100 * c['reference_error_target']:g} % "
                     f"of the swing in {len(over)} of {len(own)} stages (at most {_pct(worst['total'])}: "
                     f"{worst['profile']} profile, {worst['tip_mass']:g} kg, {worst['stage']}).")
    return {"tolerances": tol, "gated_nodes": n, "rows": rows, "reference_error": own, "checks": results_rows,
            "notes": notes, "passed": not failing, "failing": failing}


def second_order_verdict(results: dict) -> dict | None:
    """The second gate row: second-order ANCF-FFR against the nonlinear solid; None without one."""
    from . import second_order
    rows = [r for r in second_order.comparison(results) if "error" in r]
    if not rows:
        return None
    tol, failing = results["campaign"]["tolerance"], []
    for r in rows:
        r["passed"], r["error_bound"] = _bounded(r["error"], r["error_nonlinear"], tol)
        if not r["passed"]:
            failing.append(f"second order N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg: "
                           f"error {_pct(r['error'])} + the nonlinear reference's own error "
                           f"{_pct(r['error_nonlinear'])} = {_pct(r['error_bound'])}, not below {100 * tol:g} %")
    assumed = sum(r.get("rule_nonlinear") == "assumed-order" for r in rows)
    notes = [f"The nonlinear reference's own error assumes order 2 (two levels) in {assumed} cases."] if assumed else []
    if any(r.get("rule_nonlinear") == "spread" for r in rows):
        notes.append("The second gate row judged with an unconverged nonlinear reference (the spread of its levels).")
    return {"tolerance": tol, "rows": rows, "notes": notes, "passed": not failing, "failing": failing}


def element_verdict(results: dict) -> dict | None:
    """The element row: another element formulation at its own N, statics and every dynamic stage; None
    without [acceptance] element_row."""
    from . import dynamic
    row = results["campaign"].get("element_row")
    if not row:
        return None
    c, element = results["campaign"], row["element"]
    tol, failing, checks = c["tolerance"], [], []
    ref = metrics.reference_values(results)
    static_rows = [r for r in metrics.comparison(results, element) if r["n_nodes"] == row["static_nodes"]]
    for r in static_rows:
        where = f"{element} N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg"
        own = ref.get((float(r["angle_deg"]), float(r["tip_mass"])), {}).get("error")
        checks.append((where, "static", "static tip deflection", r["rel_error"], own, tol))
    dyn = results.get("dynamic")
    if dyn and dyn["runs"]["solid"]:
        own_by = {(r["profile"], r["tip_mass"], r["stage"]): r["total"] for r in dynamic.reference_error(dyn)}
        for r in dynamic.comparison(dyn):
            if r["element"] == element and r["n_nodes"] == row["dynamic_nodes"]:
                where = f"{element} N={r['n_nodes']} {r['profile']} m={r['tip_mass']:g} kg"
                checks.append((where, r["stage"], f"{r['stage']} stage, max error of the swing",
                               r["max_error_swing"], own_by.get((r["profile"], r["tip_mass"], r["stage"])),
                               row["stages"]))
    if not static_rows:
        failing.append(f"{element} N={row['static_nodes']}: no static case of the element row")
    out = []
    for where, criterion, what, measured, own, limit in checks:
        passed, bound = _bounded(measured, own, limit)
        out.append({"where": where, "criterion": criterion, "what": what, "measured": measured,
                    "reference_error": own, "bound": bound, "tolerance": limit, "passed": passed})
        if not passed:
            failing.append(f"{where}: {what}: error {_pct(measured)} + the reference's own error {_pct(own)} "
                           f"= {_pct(bound)}, not below {100 * limit:g} %")
    return {"element": element, "static_nodes": row["static_nodes"], "dynamic_nodes": row["dynamic_nodes"],
            "tolerance": tol, "stages": row["stages"], "checks": out, "notes": [],
            "passed": not failing, "failing": failing}


def small_deformation_notes(results: dict) -> list[str]:
    """The ANCF cases whose deflection is beyond the small-deformation assumption (ancf's own word)."""
    return [f"N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg: {r['small_deformation_warning']}"
            for r in metrics.comparison(results) if r.get("small_deformation_warning")]


def evaluate(results: dict) -> dict:
    """The one verdict of a campaign's results (JSON-ready)."""
    parts = {"static": static_verdict(results), "dynamic": dynamic_verdict(results),
             "second_order": second_order_verdict(results), "element": element_verdict(results)}
    failing = [f for part in parts.values() if part for f in part["failing"]]
    return {**parts, "passed": not failing, "failing": failing,
            "notes": [n for part in parts.values() if part for n in part["notes"]],
            "small_deformation": small_deformation_notes(results)}


def headline(verdict: dict) -> str:
    """The verdict in one line, as the report and the command line print it."""
    s = verdict["static"]
    parts = [f"N = {s['gated_nodes']} within {100 * s['tolerance']:g} % of the static reference"]
    if verdict["dynamic"]:
        parts.append("the luffing motion within its tolerances")
    if verdict.get("second_order"):
        parts.append(f"second order within {100 * s['tolerance']:g} % of the nonlinear solid")
    if verdict.get("element"):
        e = verdict["element"]
        parts.append(f"the {e['element']} element at N = {e['static_nodes']} within {100 * e['tolerance']:g} % "
                     f"(statics) and N = {e['dynamic_nodes']} within {100 * e['stages']:g} % of the swing "
                     "(every stage)")
    if verdict["passed"]:
        return "PASS: " + " and ".join(parts) + ", the reference's own error included"
    count = len(verdict["failing"])
    return f"FAIL: {count} {'criterion' if count == 1 else 'criteria'} not met (" + "; ".join(parts) + " required)"
