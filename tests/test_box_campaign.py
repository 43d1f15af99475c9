"""A small box boom's campaign end to end (issue 20): its file read, its solid run through the job
subprocesses on two levels with the wall check, judged by the gate's rule, and the report's answers."""
import pytest

from verify import metrics
from verify.cache import ResultCache
from verify.campaign import load_campaign, run_campaign
from verify.report import write_report
from verify.verdict import evaluate

pytestmark = pytest.mark.solid

BOX = """
[campaign]
name = "small-box"
title = "A small box boom"
paraview = false
[boom]
length = 3.0
height = 0.3
width = 0.2
section = "box"
web_thickness = 0.008
flange_thickness = 0.012
pin_distance = 0.8
hinge_offset = 0.4
bending_moment = 300.0
[static]
angles_deg = [0, 60]
tip_masses = [0.0, 100.0]
node_counts = [4, 10, 28]
elements = ["paper", "assumed-shear"]
[reference]
solid_levels = ["coarse", "paper"]
check_walls = true
[acceptance]
gated_nodes = 28
tolerance = 0.05
"""


@pytest.fixture(scope="module")
def box_campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("box")
    (folder / "box.toml").write_text(BOX)
    c = load_campaign(folder / "box.toml")
    results = run_campaign(c, cache=ResultCache(folder / "cache"), progress=lambda s: None)
    verdict = evaluate(results)
    return results, verdict, write_report(results, verdict, folder / "report")


def test_the_box_campaign_runs_its_wall_check_and_judges_by_the_gates_rule(box_campaign):
    results, verdict, _ = box_campaign
    assert results["campaign"]["boom"]["section"] == "box"
    wall = results["wall_check"]
    assert wall["wall_cells"] == 4 and wall["level"] == "coarse" and "box" in wall["mesh"]
    # four cells through each wall instead of two: far below the levels' own difference
    main = results["solid_levels"]["coarse"]["unit"]
    assert all(abs(wall["unit"][k] / main[k] - 1) < 1e-4 for k in ("gravity_y", "tip_y", "moment"))
    rows = [r for r in verdict["static"]["rows"] if r["gated"]]
    assert len(rows) == 4 and all(r["ref_rule"] == "assumed-order" for r in rows)
    # the paper's element on a thin-walled box (L / h = 10): stiff by its shear, G A with G = E / 2 over
    # the whole section (docs/box_sections.md), beyond the 5 % tolerance, so the gate fails it; the
    # assumed-shear element, with the box's k G A, is several times closer
    assert all(0.02 < r["rel_error"] < 0.2 for r in rows) and not verdict["static"]["passed"]
    other = {(r["angle_deg"], r["tip_mass"]): r["rel_error"] for r in metrics.comparison(results, "assumed-shear")
             if r["n_nodes"] == 28}
    assert all(other[(r["angle_deg"], r["tip_mass"])] < 0.3 * r["rel_error"] for r in rows)


def test_the_box_report_answers_the_issues_questions(box_campaign):
    _, _, out = box_campaign
    summary = (out / "summary.md").read_text()
    assert "Beam theory against the reference: Euler-Bernoulli up to" in summary
    assert "Cowper's k of the box" in summary
    assert "with 4 on level coarse w moves by up to" in summary
    assert "smallest N within the tolerance" in summary and "| assumed-shear |" in summary
    assert "wall check (%)" in summary
