"""The verdict of a campaign, computed once from its results: every pass or fail of the suite is here.

`evaluate(results)` gives each study's part (verify/studies/: its rows, the reference values with their
own error, what passed and what failed), judged by the one rule of verify/rule.py: a criterion passes
when the measured error plus the reference's own estimated error, in the same measure, is below its
tolerance. results.json stores the verdict; the report, the command line and the baseline read it from
there, and `boomcheck report` judges the stored results again.

The parts (each study's `judge` says how it measures):
  static        N = gated_nodes against the 3D solid, per angle and tip mass (verify/studies/static.py);
  dynamic       the luffing motion at N = gated_nodes against the modal reference: first in-plane
                frequency, starting stage, luffing amplitude (verify/studies/dynamics.py);
  second_order  second-order ANCF-FFR against the nonlinear solid (verify/studies/second_order.py);
  element       another element formulation at its own N, statics and every dynamic stage
                (verify/studies/elements.py).
The first three judge the campaign's element formulation (the first of [static] elements).
"""
from __future__ import annotations

from . import metrics
from .studies import STUDIES

JUDGED = [s for s in STUDIES if getattr(s, "KEY", None)]     # the studies with a part of the verdict
PARTS = tuple(s.KEY for s in JUDGED)


def small_deformation_notes(results: dict) -> list[str]:
    """The ANCF cases whose deflection is beyond the small-deformation assumption (ancf's own word)."""
    return [f"N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg: {r['small_deformation_warning']}"
            for r in metrics.comparison(results) if r.get("small_deformation_warning")]


def evaluate(results: dict) -> dict:
    """The one verdict of a campaign's results (JSON-ready)."""
    parts = {s.KEY: s.judge(results) for s in JUDGED}
    failing = [f for part in parts.values() if part for f in part["failing"]]
    return {**parts, "passed": not failing, "failing": failing,
            "notes": [n for part in parts.values() if part for n in part["notes"]],
            "small_deformation": small_deformation_notes(results)}


def headline(verdict: dict) -> str:
    """The verdict in one line, as the report and the command line print it."""
    parts = [s.headline(verdict[s.KEY]) for s in JUDGED if verdict.get(s.KEY)]
    if verdict["passed"]:
        return "PASS: " + " and ".join(parts) + ", the reference's own error included"
    count = len(verdict["failing"])
    return f"FAIL: {count} {'criterion' if count == 1 else 'criteria'} not met (" + "; ".join(parts) + " required)"
