"""The quick campaign's report (tests/quick_report.py) as a reader meets it: what it says the verdict judged."""
import json

import pytest

pytestmark = pytest.mark.solid


def test_the_report_lists_the_dynamic_gates_criteria_as_judged(quick_report):
    """Each criterion of the dynamic gate appears in summary.md with its measured error, the reference's
    own error and their sum, as verify/verdict.py judged it (results.json's stored verdict)."""
    campaign, results, out = quick_report
    verdict = json.loads((out / "results.json").read_text())["verdict"]
    checks = verdict["dynamic"]["checks"]
    assert [k["criterion"] for k in checks] == ["frequency", "starting", "luffing_amplitude"]   # paper, 0 kg
    md = (out / "summary.md").read_text()
    for k in checks:
        row = next(line for line in md.splitlines() if line.startswith(f"| {k['where']} | {k['what']} |"))
        assert f"| {100 * k['bound']:.3f} |" in row and row.endswith("| pass |" if k["passed"] else "| FAIL |")
