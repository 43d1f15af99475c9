"""Issue 36, 3: the verdict at a glance: the report opens with one table of the gate's rows, and the command line
prints the same; a failing row names its likely cause (verify/glance.py)."""
import copy
import re

import pytest

from verify import glance
from verify.report import write_report
from verify.verdict import evaluate


def _table(summary: str) -> list[list[str]]:
    """The rows of the first table of summary.md (the glance table), as cells."""
    lines = summary.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("| gate row |"))
    rows = []
    for ln in lines[start + 2:]:
        if not ln.startswith("|"):
            break
        rows.append([c.strip() for c in ln.strip("|").split("|")])
    return rows


@pytest.mark.solid
def test_a_failing_campaign_opens_with_its_gate_rows_and_their_causes(quick, tmp_path):
    """The quick campaign (its static, second-order and element rows) judged again with a static tolerance it
    cannot meet (0.2 %): the page's first table has the static row failing with its cases passed out of its
    cases and its worst bound, the other rows as judged, and a line naming the static row's likely cause; the
    console's lines are the same rows."""
    _, results = quick
    strict = copy.deepcopy(results)
    strict["campaign"]["tolerance"] = 0.002
    verdict = evaluate(strict)
    out = write_report(strict, verdict, tmp_path / "report")
    summary = (out / "summary.md").read_text()
    assert summary.index("| gate row |") < summary.index("## ")        # before every section
    table = _table(summary)
    static = next(r for r in table if r[0] == "static")
    passed, cases = map(int, re.match(r"(\d+) of (\d+)", static[2]).groups())
    gated = [r for r in verdict["static"]["rows"] if r["gated"]]
    assert (passed, cases) == (sum(r["passed"] for r in gated), len(gated)) and passed < cases
    assert static[-1] == "FAIL" and static[4] == "0.2 %"
    worst = max(r["error_bound"] for r in gated)
    assert static[3].startswith(f"{100 * worst:.3f} %")
    assert re.search(r"^Likely cause, static \(.*\): (element|N|reference|supports)", summary, re.M)
    rows = glance.rows(verdict, strict)
    assert len(table) == len(rows) and [r[0] for r in table] == [r["row"] for r in rows]
    console = glance.console(rows)
    assert any(line.strip().startswith("FAIL  static") for line in console)
    assert any("likely cause:" in line for line in console)
    assert "<table>" in (out / "index.html").read_text().split("<h2")[0]        # the page's top, before sections


@pytest.mark.solid
def test_a_passing_campaign_has_no_cause_lines(quick_report):
    _, results, out = quick_report
    rows = glance.rows(evaluate(results), results)
    assert rows and all(r["cause"] is None for r in rows if r["passed"] == r["cases"])


def test_the_reference_is_the_cause_only_where_the_measured_error_alone_would_pass():
    """A worst case 70.3 % off with 1.65 % of it the reference's (a boom of this session's own making, the paper
    element's luffing stage) is not the reference's fault; 3.42 % with 3.32 % of it (the same boom's luffing
    amplitude, 2 % tolerance) is; an unknown own error is always named."""
    row = lambda worst, own, tol: {"worst": worst, "own": own, "tolerance": tol}
    assert glance._reference_cause(row(0.703, 0.0165, 0.03)) is None
    assert glance._reference_cause(row(0.0342, 0.0332, 0.02)).startswith("reference:")
    assert glance._reference_cause(row(0.01, None, 0.02)).startswith("reference: its own error is unknown")
