"""The element row of the verdict: the assumed-shear element judged at N = 4 (statics) and N = 10 (every
stage of the luffing motion) against the quick campaign's references (the paper level judged, its own
error from the coarse and paper levels; the modal solid, paper level, 8 modes x 4), and what the campaign
file may say about it."""
import copy

import pytest

from ancf import assembly, statics
from verify import metrics
from verify.ancf_cases import dynamic_run, static_case
from verify.config import CampaignError
from verify.verdict import evaluate
from problem.boom import PAPER
from tests.test_campaign import ANCF_ONLY, _campaign

NEW = "assumed-shear"


@pytest.mark.solid
def test_the_element_row_passes_and_meets_the_issues_targets(quick_report):
    campaign, results, _ = quick_report
    verdict = evaluate(results)
    row = verdict["element"]
    assert row["element"] == NEW and row["passed"], "; ".join(row["failing"])
    static = [k for k in row["checks"] if k["criterion"] == "static"]
    dynamic = [k for k in row["checks"] if k["criterion"] != "static"]
    assert len(static) == 10 and {k["criterion"] for k in dynamic} == {"starting", "luffing", "braking", "steady"}
    # the element issue's targets against the reference: N = 4 within 0.5 %, N = 10 within 0.1 %
    rows = metrics.comparison(results, NEW)
    for n, target in ((4, 0.005), (10, 0.001)):
        worst = max(r["rel_error"] for r in rows if r["n_nodes"] == n)
        print(f"\n{NEW} N = {n}: largest static error {100 * worst:.4f} %")
        assert worst < target
    # the paper element's rows are the ones the first gate row judges, unchanged in number
    assert len([r for r in verdict["static"]["rows"] if r["gated"]]) == 10
    assert {r["element"] for r in verdict["static"]["rows"]} == {"paper"}


def _scaled(monkeypatch, factor):
    """The new element's stiffness times factor, with statics' condensations of K forgotten around it."""
    stiffness = assembly.ELEMENTS[NEW]
    monkeypatch.setitem(assembly.ELEMENTS, NEW, lambda l, b: factor * stiffness(l, b))
    monkeypatch.setattr(statics, "_CONDENSATIONS", {})


@pytest.mark.solid
@pytest.mark.parametrize("factor", [1.02, 0.98])
def test_the_element_row_fails_when_its_stiffness_is_off_by_two_percent(quick_report, monkeypatch, factor):
    campaign, results, _ = quick_report
    _scaled(monkeypatch, factor)
    perturbed = copy.deepcopy(results)
    row = campaign.element_row
    perturbed["ancf"] = [static_case(PAPER.with_(tip_mass=r["tip_mass"]), r["n_nodes"], r["angle_deg"],
                                     element=NEW) if r["element"] == NEW and r["n_nodes"] == row["static_nodes"]
                         else r for r in results["ancf"]]
    d = campaign.dynamic
    for run in perturbed["dynamic"]["runs"]["ancf"]:
        if run["element"] == NEW and run["n_nodes"] == row["dynamic_nodes"]:
            run.update(dynamic_run(PAPER.with_(tip_mass=run["tip_mass"]), run["n_nodes"], run["profile"], d.dt,
                                   d.t_end, element=NEW))
    verdict = evaluate(perturbed)
    element = verdict["element"]
    assert not element["passed"] and not verdict["passed"]
    failed = [k for k in element["checks"] if not k["passed"]]
    assert sum(k["criterion"] == "static" for k in failed) == 10
    assert any(k["criterion"] != "static" for k in failed)
    # the paper element's rows are untouched by it
    assert verdict["static"]["passed"]


ROW = '\nelement_row = { element = "assumed-shear", static_nodes = 4, dynamic_nodes = 10, stages = 0.03 }\n'
TWO = ANCF_ONLY.replace("[static]", '[static]\nelements = ["paper", "assumed-shear"]')


def test_elements_and_row_are_read(tmp_path):
    c = _campaign(tmp_path, TWO + ROW)
    assert c.elements == ("paper", NEW) and c.element == "paper"
    assert c.element_row == {"element": NEW, "static_nodes": 4, "dynamic_nodes": 10, "stages": 0.03}
    assert _campaign(tmp_path).elements == ("paper",) and _campaign(tmp_path).element_row is None


@pytest.mark.parametrize("text,message", [
    (ANCF_ONLY.replace("[static]", '[static]\nelements = ["paper", "bogus"]'), "unknown element formulation 'bogus'"),
    (ANCF_ONLY.replace("[static]", '[static]\nelements = ["paper", "paper"]'), "element formulations with repeats"),
    (ANCF_ONLY.replace("[static]", '[static]\nelements = []'), "non-empty list"),
    (ANCF_ONLY + ROW, "not among the other elements"),
    (TWO + ROW.replace("static_nodes = 4", "static_nodes = 28"), "static_nodes = 28 is not among"),
    (TWO + ROW.replace("stages = 0.03", "stages = 3"), "stages: must be a fraction"),
    (TWO + ROW.replace("stages = 0.03", "stage = 0.03"), "takes exactly"),
    (TWO + ROW + "\n[dynamic]\nnode_counts = [4, 28]\n", "dynamic_nodes = 10 and element"),
    (TWO + "\n[dynamic]\nelements = [\"assumed-shear\"]\n", "must begin with the judged element"),
])
def test_bad_element_settings_are_explained(tmp_path, text, message):
    with pytest.raises(CampaignError, match=message):
        _campaign(tmp_path, text)
