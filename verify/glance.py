"""The verdict at a glance: one row per criterion of the gate, with its cases passed, its worst error bound,
how much of that is the reference's own error, and for a failing row the likely cause.

    rows = glance.rows(verdict, results)      # verify/verdict.py evaluate's verdict, the campaign's results
    glance.markdown(rows)                     # the report's first table
    glance.console(rows)                      # the same, as the command line prints it

Each row is read from the verdict's part of its study (the rule's bounds, verify/rule.py), nothing judged
again here. The cause of a failing row is taken from what the campaign already computed, in this order:

    reference   its own error is unknown, or without it the worst case would pass;
    supports    the two realizations of the supports (static row) differ by half the tolerance or more;
    N           the same case passes at a larger N of the campaign (static), or the decomposition's
                spatial part (N against the converged N) is the larger part of the gap (dynamic);
    dt          the decomposition's temporal part (dt against dt / 4) is the larger part (dynamic);
    element     what is left: the error stays at the largest N, or the converged ANCF is off too.
"""
from __future__ import annotations

import math

from . import metrics
from .rule import pct
from .studies import decomposition

# What each criterion of verify/rule.checks measures (its stages: "<stage> stage, max error / swing").
LABELS = {"frequency": "first in-plane frequency", "starting": "starting stage, max error / swing",
          "luffing_amplitude": "luffing stage amplitude", "static": "static tip deflection"}


def _num(x) -> float:
    return math.inf if x is None or (isinstance(x, float) and math.isnan(x)) else x


def _row(gate: str, criterion: str, items: list[dict], tolerance: float, cause=None) -> dict:
    """items: {"passed", "bound", "own", "where"} per case of the criterion."""
    worst = max(items, key=lambda k: _num(k["bound"]))
    passed = sum(bool(k["passed"]) for k in items)
    row = {"row": gate, "criterion": criterion, "passed": passed, "cases": len(items), "worst": worst["bound"],
           "own": worst["own"], "where": worst["where"], "tolerance": tolerance}
    row["cause"] = None if passed == len(items) or cause is None else cause(row)
    return row


def _reference_cause(row: dict) -> str | None:
    """The reference, when its own error is unknown, or when without it the worst case would pass (its measured
    error alone is below the tolerance)."""
    own, tol = row["own"], row["tolerance"]
    if own is None or (isinstance(own, float) and math.isnan(own)):
        return "reference: its own error is unknown (one level, or no reference)"
    if row["worst"] - own < tol:
        return (f"reference: its own error {pct(own)} makes the worst case fail; the measured error alone, "
                f"{pct(row['worst'] - own)}, is within the {100 * tol:g} % tolerance")
    return None


def _static_rows(part: dict, results: dict) -> list[dict]:
    tol, n = part["tolerance"], part["gated_nodes"]
    gated = [r for r in part["rows"] if r["gated"]]
    if not gated:
        return []
    items = [{"passed": r["passed"], "bound": r["error_bound"], "own": r["ref_error"],
              "where": f"phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg"} for r in gated]
    every = metrics.comparison(results)

    def cause(row):
        if (why := _reference_cause(row)) is not None:
            return why
        supports = metrics.check_difference(results, "support_check")
        if supports and max(supports.values()) >= tol / 2:
            return f"supports: their two realizations differ by {pct(max(supports.values()))}"
        worst = max(gated, key=lambda r: _num(r["error_bound"]))
        same = [r for r in every if (r["angle_deg"], r["tip_mass"]) == (worst["angle_deg"], worst["tip_mass"])
                and r.get("element", "paper") == worst.get("element", "paper")]
        top = max(same, key=lambda r: r["n_nodes"], default=None)
        if top is not None and top["n_nodes"] > n:
            bound = top["rel_error"] + _num(top["ref_error"])
            if bound < tol:
                return f"N: at N = {top['n_nodes']} the same case is within ({pct(bound)})"
            return f"element: the error stays {pct(top['rel_error'])} at N = {top['n_nodes']}"
        return "element or N: no larger N in the campaign to tell them apart"
    return [_row("static", f"static tip deflection at N = {n}", items, tol, cause)]


def _second_order_rows(part: dict, results: dict) -> list[dict]:
    rows = [r for r in part["rows"] if "error_bound" in r]
    items = [{"passed": r["passed"], "bound": r["error_bound"], "own": r["error_nonlinear"],
              "where": f"phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg"} for r in rows]
    items += [{"passed": False, "bound": None, "own": None, "where": f.split(": ", 1)[0]}
              for f in part["failing"] if "not verified" in f or "step_check_target" in f]
    if not items:
        return []
    n = part.get("gated_nodes", results["campaign"]["gated_nodes"])
    return [_row("second order", f"2nd-order tip deflection at N = {n}", items,
                 part["tolerance"], lambda row: _reference_cause(row) or "element: the second-order model")]


def _decomposition(results: dict) -> list[dict]:
    dyn = results.get("dynamic") or {}
    if not dyn.get("decomposition"):
        return []
    return decomposition.decomposition(dyn["decomposition"], dyn["runs"]["solid"])


def _check_rows(gate: str, part: dict, results: dict, n_of) -> list[dict]:
    """A part judged by verify/rule.checks: one row per criterion."""
    by = {}
    for k in part.get("checks", []):
        by.setdefault(k["criterion"], []).append(k)
    rows, parts = [], _decomposition(results) if gate == "dynamic" else []
    for criterion, checks in by.items():
        items = [{"passed": k["passed"], "bound": k["bound"], "own": k["reference_error"], "where": k["where"]}
                 for k in checks]

        def cause(row, checks=checks, criterion=criterion):
            if (why := _reference_cause(row)) is not None:
                return why
            worst = max(checks, key=lambda k: _num(k["bound"]))
            stage = {"starting": "starting", "luffing_amplitude": "luffing"}.get(criterion, criterion)
            mine = [r for r in parts if r["n_nodes"] == n_of(part) and r["stage"] == stage
                    and f"{r['profile']} m={r['tip_mass']:g} kg" in worst["where"]]
            if criterion == "frequency":
                lim = next((r for r in parts if r["n_nodes"] == max(p["n_nodes"] for p in parts)), None)
                if lim and lim["frequency_error"] is not None and abs(lim["frequency_error"]) < row["tolerance"]:
                    return f"N: the converged ANCF's f1 is within ({pct(abs(lim['frequency_error']))})"
                return "element: its first frequency"
            if mine:
                r = mine[0]
                spatial, temporal = _num(r["spatial_swing"] or 0.0), _num(r["temporal_swing"] or 0.0)
                if temporal > spatial:
                    return f"dt: the time part (dt against dt / 4) is {pct(temporal)} of the swing"
                if spatial > 0.5 * _num(r["gap_swing"]):
                    return f"N: against the converged N, {pct(spatial)} of the swing"
                return "element: the converged ANCF is off too (its spatial and time parts are the smaller)"
            return "element or N: no decomposition in the campaign to tell them apart"
        label = LABELS.get(criterion, f"{criterion} stage, max error / swing")
        rows.append(_row(gate, label, items, checks[0]["tolerance"], cause))
    return rows


def rows(verdict: dict, results: dict) -> list[dict]:
    """The gate's rows of this verdict, in the order of the verdict's parts."""
    out = []
    if verdict.get("static"):
        out += _static_rows(verdict["static"], results)
    if verdict.get("dynamic"):
        out += _check_rows("dynamic", verdict["dynamic"], results, lambda p: p["gated_nodes"])
    if verdict.get("second_order"):
        out += _second_order_rows(verdict["second_order"], results)
    if verdict.get("element"):
        e = verdict["element"]
        for row in _check_rows("element", e, results, lambda p: p["dynamic_nodes"]):
            out.append(row | {"row": f"element ({e['element']})"})
    return out


def _share(row) -> str:
    own, worst = row["own"], row["worst"]
    if own is None or worst is None or any(isinstance(x, float) and math.isnan(x) for x in (own, worst)):
        return "unknown"
    return f"{pct(own)} ({100 * own / worst:.0f} %)" if worst else pct(own)


def markdown(rows: list[dict]) -> list[str]:
    """The table, and under it a line per failing row with its likely cause."""
    if not rows:
        return []
    lines = ["| gate row | criterion | cases passed | worst error + own error | tolerance | "
             "of which the reference's own error | result |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['row']} | {r['criterion']} | {r['passed']} of {r['cases']} | {pct(r['worst'])} "
                     f"({r['where']}) | {100 * r['tolerance']:g} % | {_share(r)} | "
                     f"{'pass' if r['passed'] == r['cases'] else 'FAIL'} |")
    causes = [r for r in rows if r["cause"]]
    if causes:
        lines.append("")
        lines += [f"Likely cause, {r['row']} ({r['criterion']}): {r['cause']}." for r in causes]
    return lines


def console(rows: list[dict]) -> list[str]:
    """The same rows as aligned text lines for the terminal."""
    out = []
    for r in rows:
        mark = "pass" if r["passed"] == r["cases"] else "FAIL"
        out.append(f"  {mark:4s}  {r['row']:22s} {r['passed']:3d} of {r['cases']:3d}  worst {pct(r['worst']):>10s} "
                   f"of {100 * r['tolerance']:g} % (own error {_share(r)})  {r['criterion']}")
        if r["cause"]:
            out.append(f"        likely cause: {r['cause']}")
    return out
