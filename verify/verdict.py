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

A unit of work that could not be computed (results["incomplete"]: verify/campaign.py) costs its study
and the studies that use its results (`blocked`), and nothing else: they are not judged, the rest is,
and the outcome is INCOMPLETE, never PASS. A criterion that was judged and failed makes it FAIL even
then: a failure is a finding, an incomplete part only a gap.
"""
from __future__ import annotations

from . import metrics
from .studies import STUDIES, study_name

JUDGED = [s for s in STUDIES if getattr(s, "KEY", None)]     # the studies with a part of the verdict
PARTS = tuple(s.KEY for s in JUDGED)


def small_deformation_notes(results: dict) -> list[str]:
    """The ANCF cases whose deflection is beyond the small-deformation assumption (ancf's own word); none
    when the static study is incomplete (its cases are not in the results)."""
    if "ancf" not in results:
        return []
    return [f"N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg: {r['small_deformation_warning']}"
            for r in metrics.comparison(results) if r.get("small_deformation_warning")]


# The outcomes and the command line's exit status of each (docs/usage.md, "Exit status").
PASS, FAIL, INCOMPLETE = "PASS", "FAIL", "INCOMPLETE"
EXIT_STATUS = {PASS: 0, FAIL: 1, INCOMPLETE: 4}


def blocked(results: dict) -> dict:
    """{study name: why} of every study left out of the verdict and the report: those with a unit that could
    not be computed, and those that use their results (a study's USES)."""
    failed = {}
    for f in results.get("incomplete") or []:
        if not f.get("partial"):            # a unit whose study went on without it blocks nothing
            failed.setdefault(f["study"], f"{f['unit']} could not be computed: {f['error']}")
    out = dict(failed)
    for s in STUDIES:
        name = study_name(s)
        needs = [u for u in getattr(s, "USES", ()) if u in failed]
        if name not in out and needs:
            out[name] = f"it needs the results of the {needs[0]} study, which is incomplete"
    return out


def evaluate(results: dict) -> dict:
    """The one verdict of a campaign's results (JSON-ready)."""
    left_out = blocked(results)
    parts = {s.KEY: None if study_name(s) in left_out else s.judge(results) for s in JUDGED}
    failing = [f for part in parts.values() if part for f in part["failing"]]
    failed = {f["study"] for f in results.get("incomplete") or [] if not f.get("partial")}
    incomplete = [f"{name}: {why}" for name, why in left_out.items() if name in failed]   # the others: the report
    incomplete += [f"{f['study']}: {f['unit']} could not be computed ({f['error']}); judged without it"
                   for f in results.get("incomplete") or [] if f.get("partial")]
    outcome = FAIL if failing else INCOMPLETE if incomplete else PASS
    return {**parts, "outcome": outcome, "passed": outcome == PASS, "failing": failing, "incomplete": incomplete,
            "notes": [n for part in parts.values() if part for n in part["notes"]],
            "small_deformation": small_deformation_notes(results)}


def headline(verdict: dict) -> str:
    """The verdict in one line, as the report and the command line print it."""
    parts = [s.headline(verdict[s.KEY]) for s in JUDGED if verdict.get(s.KEY)]
    gaps = verdict.get("incomplete") or []
    missing = (f"; {len(gaps)} {'study' if len(gaps) == 1 else 'studies'} incomplete ("
               + ", ".join(g.split(":", 1)[0] for g in gaps) + ")") if gaps else ""
    if verdict["passed"]:
        return "PASS: " + " and ".join(parts) + ", the reference's own error included"
    if not verdict["failing"]:
        return (f"INCOMPLETE: {len(gaps)} {'study' if len(gaps) == 1 else 'studies'} not computed ("
                + ", ".join(g.split(":", 1)[0] for g in gaps) + "): a unit of work failed"
                + ("; what was judged passes: " + " and ".join(parts) if parts else ""))
    count = len(verdict["failing"])
    return (f"FAIL: {count} {'criterion' if count == 1 else 'criteria'} not met (" + "; ".join(parts) + " required)"
            + missing)
