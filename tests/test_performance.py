"""docs/performance.md's generator (verify/performance.py, `make benchmark`): campaign figures read from reports,
their verdict judged again, and the solver timed."""
import json

from verify import glance, performance
from verify.report import load_results


def test_a_campaigns_figures_come_from_its_report_judged_again(quick_report, tmp_path):
    _, _, report = quick_report
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "quick").symlink_to(report, target_is_directory=True)
    page = performance.document([tmp_path / "reports"], solver=False)
    results, verdict = load_results(report / "results.json")
    assert f"## Campaign quick (dolfinx {results['provenance']['versions']['dolfinx']}" in page
    assert page.count(f": {verdict['outcome']}\n") == 1
    assert f"| wall time | {results['run']['wall_seconds']:.1f} s" in page
    for row in glance.markdown(glance.rows(verdict, results)):
        assert row in page
    assert "Do not edit by hand" in page.splitlines()[0]


def test_a_report_whose_stored_verdict_was_edited_is_named_not_read(quick_report, tmp_path):
    _, _, report = quick_report
    folder = tmp_path / "reports" / "edited"
    folder.mkdir(parents=True)
    data = json.loads((report / "results.json").read_text())
    data["verdict"]["outcome"] = "PASS" if data["verdict"]["outcome"] != "PASS" else "FAIL"
    (folder / "results.json").write_text(json.dumps(data))
    if (report / "results.npz").exists():                  # its series, as written with it
        (folder / "results.npz").symlink_to(report / "results.npz")
    page = performance.document([tmp_path / "reports"], solver=False)
    assert "## Campaign edited" in page and "| wall time" not in page
    not_read = next(line for line in page.splitlines() if line.startswith("Not read:"))
    assert "verdict" in not_read


def test_without_reports_the_page_says_what_to_run(tmp_path):
    page = performance.document([tmp_path], solver=False)
    assert "No campaign report" in page and "make campaign" in page


def test_the_solver_is_timed_per_method_and_element():
    lines = performance.solver_lines(repeat=1)
    for what in ("static table, newton", "static table, split-iteration", "paper element, frozen-tangent",
                 "assumed-shear element, newton"):
        row = next(line for line in lines if what in line)
        assert float(row.rsplit("|", 2)[1]) > 0.0
