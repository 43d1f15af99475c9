"""Issue 36, 1: every criterion the report states is a value of the campaign's [acceptance] (what verify/rule.py
judges), and no percentage of a criterion is written as a literal in the code that writes the report.

A stated criterion is a percentage after "tolerance", "target", "criterion", "within" or "below" (the report's
words for what it judges); a measured figure is after "at most", "is", "of" and the like, and is not one.
"""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CRITERION = re.compile(r"\b(?:tolerance|target|criterion|within|below)\s+(?:of\s+)?(\d+(?:\.\d+)?(?:e-?\d+)?)\s*%")


def acceptance_values(campaign: dict) -> set[float]:
    """Every tolerance and target of the campaign's [acceptance], as the percentages the report writes."""
    values = [campaign["tolerance"], campaign["reference_error_target"], campaign["support_target"],
              campaign.get("step_check_target"), *campaign.get("dynamic_tolerances", {}).values()]
    row = campaign.get("element_row") or {}
    values += [row.get("stages"), campaign["tolerance"]]
    return {round(100 * v, 10) for v in values if isinstance(v, (int, float))}


def stated_criteria(text: str) -> list[float]:
    return [float(m) for m in CRITERION.findall(text)]


def test_the_pattern_finds_criteria_and_leaves_measurements():
    text = ("within 1 % of the static reference; the luffing amplitude within 2 %; (target 0.1 %); below 0.1 % | "
            "its own error: at most 0.062 % of the swing; error 0.27 %")
    assert stated_criteria(text) == [1.0, 2.0, 0.1, 0.1]


@pytest.mark.solid
def test_every_criterion_the_report_states_is_one_of_acceptance(quick_report):
    """The quick campaign's summary.md, every line: each stated criterion is a value of its [acceptance]."""
    _, results, out = quick_report
    allowed = acceptance_values(results["campaign"])
    stated = []
    for line in (out / "summary.md").read_text().splitlines():
        stated += [(value, line[:160]) for value in stated_criteria(line)]
    assert stated, "no criterion found in the report: the pattern no longer matches its words"
    strays = [(v, line) for v, line in stated if round(v, 10) not in allowed]
    assert not strays, strays


def test_no_criterion_is_a_literal_in_the_reports_code():
    """No string in verify/ states a criterion's percentage as a literal ("within 0.6 %", "0.1 % target"): the
    report writes each from the campaign's [acceptance]. Docstrings and comments may cite numbers."""
    literal = re.compile(r"(?:\b(?:tolerance|target|criterion|within|below)\s+(?:of\s+)?\d+(?:\.\d+)?\s*%)"
                         r"|(?:\d+(?:\.\d+)?\s*%\s*(?:target|tolerance))")
    found = []
    for path in sorted((ROOT / "verify").rglob("*.py")):
        tree = ast.parse(path.read_text())
        docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                      if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef))
                      and n.body and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
        for node in ast.walk(tree):
            if (isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings
                    and literal.search(node.value)):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value[:100]!r}")
    assert not found, found
