"""The campaign machinery: campaign files, the cache, resuming after an interruption, the report."""
import json

import pytest

from verify.cache import ResultCache
from verify.config import CampaignError
from verify.campaign import load_campaign, run_campaign
from verify.report import write_report
from verify.verdict import evaluate

ANCF_ONLY = """
[campaign]
name = "small"
title = "ANCF only"
[static]
angles_deg = [0, 45]
tip_masses = [0.0, 50.0]
node_counts = [4, 10]
[reference]
solid_levels = []
[acceptance]
gated_nodes = 10
tolerance = 0.5
"""


SMALL_DYNAMIC = ANCF_ONLY + """
[dynamic]
node_counts = [4, 10]
tip_masses = [0.0]
profiles = ["smoothed"]
dt = 2e-3
t_end = 0.6
"""


def _campaign(tmp_path, text=ANCF_ONLY, quick=False):
    f = tmp_path / "c.toml"
    f.write_text(text)
    return load_campaign(f, quick=quick)


def test_paper_campaign_file_is_valid():
    from verify.campaign import DEFAULT_CAMPAIGN
    full, quick = load_campaign(DEFAULT_CAMPAIGN), load_campaign(DEFAULT_CAMPAIGN, quick=True)
    assert full.node_counts == (4, 10, 16, 22, 28) and full.gated_nodes == 28 and full.tolerance == 0.01
    assert len(full.cases()) == 10 and quick.cases() == full.cases()          # ANCF cases are cheap
    assert set(quick.solid_levels) < set(full.solid_levels)
    assert quick.name.endswith("-quick")


@pytest.mark.parametrize("change,message", [
    (("node_counts = [4, 10]", "node_counts = [1, 10]"), "at least 3"),
    (("node_counts = [4, 10]", "node_counts = [4.5]"), "list of ints"),
    (("angles_deg = [0, 45]", "angles_deg = [0, 95]"), "within"),
    (("solid_levels = []", "solid_levels = [\"huge\"]"), "unknown mesh level"),
    (("gated_nodes = 10", "gated_nodes = 28"), "not among node_counts"),
    (("tolerance = 0.5", "tolerance = 5"), "fraction"),
    (("[static]", "[boom]\nyoungs_modulus = -1\n[static]"), "youngs_modulus must be positive"),
    (("[static]", "[static\n"), "not valid TOML"),
    (("[static]", "[static]\np = 1.0"), r"p must be a number in \[0, 1\)"),
    (("[static]", "[static]\nsplit_p = 1.0"), "split_p is not a setting"),
    (("[static]", "[static]\nmethod = \"split\""), "unknown static method"),
    (("[static]", "[split_study]\np_values = [0.5, 1.2]\n[static]"), r"p_values.*\[0, 1\)"),
])
def test_bad_campaign_files_are_explained(tmp_path, change, message):
    with pytest.raises((CampaignError, ValueError), match=message):
        _campaign(tmp_path, ANCF_ONLY.replace(*change))


def test_missing_campaign_file(tmp_path):
    with pytest.raises(CampaignError, match="does not exist"):
        load_campaign(tmp_path / "none.toml")


def test_rerun_reuses_the_cache_and_force_recomputes(tmp_path):
    c = _campaign(tmp_path)
    cache = ResultCache(tmp_path / "cache")
    first = run_campaign(c, cache=cache, progress=lambda s: None)
    assert first["run"]["reused"] == 0 and first["run"]["steps"] == 8
    second = run_campaign(c, cache=cache, progress=lambda s: None)
    assert second["run"]["reused"] == 8
    assert [r["w_newton"] for r in second["ancf"]] == [r["w_newton"] for r in first["ancf"]]
    forced = run_campaign(c, cache=cache, force=True, progress=lambda s: None)
    assert forced["run"]["reused"] == 0
    assert second["run"]["slowest_steps"] == []                   # nothing computed, nothing slow


def test_the_slowest_steps_are_the_ten_longest_with_their_share(tmp_path):
    """8 computed steps: all listed, longest first, each with its share of their summed time."""
    results = run_campaign(_campaign(tmp_path), cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    slowest = results["run"]["slowest_steps"]
    assert len(slowest) == 8 and sorted(s["step"] for s in slowest) == list(range(1, 9))
    assert [s["seconds"] for s in slowest] == sorted((s["seconds"] for s in slowest), reverse=True)
    assert sum(s["share"] for s in slowest) == pytest.approx(1.0)
    assert all(s["share"] == pytest.approx(s["seconds"] / sum(t["seconds"] for t in slowest)) for s in slowest)


def test_an_interrupted_run_keeps_what_finished(tmp_path):
    c = _campaign(tmp_path)
    cache = ResultCache(tmp_path / "cache")
    lines = []

    def progress(line):
        lines.append(line)
        if sum("done" in x for x in lines) == 3:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        run_campaign(c, cache=cache, progress=progress)
    records = [p for p in (tmp_path / "cache").glob("*.json") if p.name != "timings.json"]   # the records
    assert len(records) == 3 and not list((tmp_path / "cache").glob(".*tmp"))
    resumed = run_campaign(c, cache=cache, progress=lambda s: None)
    assert resumed["run"]["reused"] == 3


def test_report_of_an_ancf_only_campaign(tmp_path):
    c = _campaign(tmp_path)
    results = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    out = write_report(results, evaluate(results), tmp_path / "report")
    for name in ("index.html", "summary.md", "cases.csv", "results.json", "deflection_m0.png",
                 "deflection_m50.png", "error_vs_nodes.png"):
        assert (out / name).stat().st_size > 0, name
    data = json.loads((out / "results.json").read_text())
    # Beam theory has no estimate of its own error: it judges nothing, and the verdict says so.
    verdict = data["verdict"]
    assert len(verdict["static"]["rows"]) == 8 and verdict["passed"] is False
    assert any("not judged" in n for n in verdict["notes"])
    assert all("own error unknown" in f for f in verdict["failing"])
    html = (out / "index.html").read_text()
    assert html.count("data:image/png;base64,") == 3 and "Acceptance at N = 10" in html
    assert results["provenance"]["git_commit"] in html and "FAIL" in html


def test_dynamic_part_of_a_campaign_and_its_report(tmp_path):
    c = _campaign(tmp_path, SMALL_DYNAMIC)
    assert c.dynamic.profiles == ("smoothed",) and c.dynamic.compared_nodes == ()
    results = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    runs = results["dynamic"]["runs"]["ancf"]
    assert [r["n_nodes"] for r in runs] == [4, 10]
    assert runs[0]["t"][-1] == pytest.approx(0.6) and runs[1]["max_constraint_residual"] < 1e-12
    out = write_report(results, evaluate(results), tmp_path / "report")
    assert (out / "dynamic_smoothed_m0.png").stat().st_size > 0
    assert "Dynamics: the luffing motion" in (out / "summary.md").read_text()


@pytest.mark.parametrize("line,message", [
    ('profiles = ["sudden"]', "unknown profile"),
    ("dt = -1", "dynamic.dt: must be a positive number"),
    ("node_counts = [4.5, 10]", "dynamic.node_counts: must be a list of ints"),   # not truncated to 4
    ('levels = ["huge"]', "dynamic.levels: unknown mesh level 'huge'"),
    ('solid_levels = ["coarse"]', "dynamic.solid_levels is not a setting"),
])
def test_bad_dynamic_tables_are_explained(tmp_path, line, message):
    with pytest.raises(CampaignError, match=message):
        _campaign(tmp_path, ANCF_ONLY + "\n[dynamic]\n" + line + "\n")


def test_the_split_study_reaches_the_report(tmp_path):
    text = ANCF_ONLY + """
[split_study]
p_values = [0.0, 0.6]
node_counts = [4, 50]
dynamic_nodes = 4
dynamic_t_end = 0.02
dynamic_profiles = ["paper"]
dynamic_tip_masses = [0.0]
"""
    text = text.replace("[static]", "[static]\nmethod = \"split-iteration\"\np = 0.3", 1)
    c = _campaign(tmp_path, text)
    results = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    assert all(r["w_ancf"] == r["w_split"] != r["w_newton"] for r in results["ancf"])   # the judged method
    study = results["split_study"]
    assert [r["n_nodes"] for r in study["static"]["sweep"]] == [4, 50] and len(study["dynamic"]) == 1
    md = (write_report(results, evaluate(results), tmp_path / "report") / "summary.md").read_text()
    assert "## The paper's split iteration against Newton" in md and "| 0.6 |" in md


def test_the_runner_lists_ten_of_twelve_steps(tmp_path):
    from verify.runner import Runner
    runner = Runner(ResultCache(tmp_path), False, lambda s: None)
    for i in range(12):
        runner(f"step {i}", "test-step", {"i": i}, "code", lambda i=i: {"value": i})
    slowest = runner.slowest()
    listed = {s["step"] for s in slowest}
    assert len(slowest) == 10 and len(runner.computed) == 12
    assert min(s["seconds"] for s in slowest) >= max(s["seconds"] for s in runner.computed if s["step"] not in listed)
    assert 0 < sum(s["share"] for s in slowest) < 1



def _failing_at(monkeypatch, name, nodes):
    """ancf_cases.<name> raising a ConvergenceError for n_nodes == nodes, computing the others."""
    from ancf.statics import ConvergenceError
    from verify import ancf_cases
    real = getattr(ancf_cases, name)

    def failing(boom, n_nodes, *args, **kwargs):
        if n_nodes == nodes:
            raise ConvergenceError(f"N = {n_nodes}: Newton did not converge (a stand-in)")
        return real(boom, n_nodes, *args, **kwargs)
    monkeypatch.setattr(ancf_cases, name, failing)
    return real


def test_a_unit_that_fails_costs_only_its_study(tmp_path, monkeypatch):
    """A dynamic run that cannot be computed: the static part is judged (here it fails: beam theory has no
    own error), the dynamic part is named as incomplete in the verdict and the report."""
    from verify import ancf_cases
    from verify.verdict import headline
    real = _failing_at(monkeypatch, "dynamic_run", 10)
    c = _campaign(tmp_path, SMALL_DYNAMIC)
    lines = []
    results = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lines.append)
    assert "dynamic" not in results and len(results["ancf"]) == 8          # the static part is all there
    [failed] = results["incomplete"]
    assert failed["study"] == "dynamics" and "N= 10" in failed["unit"] and "stand-in" in failed["error"]
    verdict = evaluate(results)
    assert verdict["dynamic"] is None and verdict["static"]["failing"]
    assert verdict["outcome"] == "FAIL" and not verdict["passed"]      # a failed criterion is a finding
    assert any(v.startswith("dynamics: ") and "stand-in" in v for v in verdict["incomplete"])
    assert headline(verdict).endswith("; 1 study incomplete (dynamics)")
    assert any("FAILED" in line and "stand-in" in line for line in lines)
    out = write_report(results, verdict, tmp_path / "report")
    html = (out / "index.html").read_text()
    assert "Incomplete: what could not be computed" in html and "stand-in" in html
    assert "Dynamics: the luffing motion" not in html and "Acceptance at N = 10" in html
    # the unit that failed is computed on a rerun; the 8 static and 1 dynamic units that finished are reused
    monkeypatch.setattr(ancf_cases, "dynamic_run", real)
    again = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    assert not again["incomplete"] and again["run"]["reused"] == 9


def test_incomplete_is_its_own_outcome_and_exit_status(tmp_path, monkeypatch, capsys):
    """The solid level the static study needs cannot be computed, and nothing judged fails: the outcome is
    INCOMPLETE with exit status 4 and a report naming the unit."""
    from verify import solid_process
    from verify.__main__ import main
    from verify.studies import picture

    def fail(*args, **kwargs):
        raise solid_process.SolidFailed("the solid of level 'coarse' failed (exit 134): std::bad_alloc (a stand-in)")
    monkeypatch.setattr(solid_process, "static_units", fail)
    monkeypatch.setattr(picture, "picture", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("no picture here")))
    (tmp_path / "c.toml").write_text(SMALL_DYNAMIC.replace("solid_levels = []", 'solid_levels = ["coarse"]'))
    status = main(["campaign", str(tmp_path / "c.toml"), "--out", str(tmp_path / "report"),
                   "--cache", str(tmp_path / "cache")])
    out = capsys.readouterr().out
    assert status == 4, out
    assert "INCOMPLETE static: solid coarse (rigid-arm)" in out and "bad_alloc" in out
    assert out.rstrip().splitlines()[-1].startswith("INCOMPLETE: 1 study not computed (static)")
    data = json.loads((tmp_path / "report" / "results.json").read_text())
    assert data["verdict"]["outcome"] == "INCOMPLETE" and data["verdict"]["static"] is None
    assert main(["report", str(tmp_path / "report" / "results.json")]) == 4     # judged again, the same


def test_a_static_case_that_fails_costs_only_itself(tmp_path, monkeypatch):
    """One static ANCF case (N = 4 at 45 deg) that cannot be computed: every other case is computed and
    judged, the report says which one is missing, and the outcome is not PASS."""
    from ancf.statics import ConvergenceError
    from verify import ancf_cases
    real = ancf_cases.static_case

    def failing(boom, n_nodes, angle_deg, *args, **kwargs):
        if n_nodes == 4 and angle_deg == 45.0 and boom.tip_mass == 0.0:
            raise ConvergenceError("Newton did not converge (a stand-in)")
        return real(boom, n_nodes, angle_deg, *args, **kwargs)
    monkeypatch.setattr(ancf_cases, "static_case", failing)
    c = _campaign(tmp_path)
    results = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    assert len(results["ancf"]) == 7
    [missing] = results["incomplete"]
    assert missing["partial"] and missing["study"] == "static" and "phi=45.0" in missing["unit"]
    verdict = evaluate(results)
    assert verdict["static"] is not None and len(verdict["static"]["rows"]) == 7
    assert verdict["outcome"] != "PASS" and any("judged without it" in i for i in verdict["incomplete"])
    html = (write_report(results, verdict, tmp_path / "report") / "index.html").read_text()
    assert "stand-in" in html and "Acceptance at N = 10" in html


def test_a_quick_run_may_leave_the_picture_out(tmp_path):
    """[quick] picture = false: a quick campaign without the 3D picture (family.toml's quick members); the full
    campaign keeps it, and anything but true or false is refused with the key named."""
    text = ANCF_ONLY.replace("solid_levels = []", 'solid_levels = ["coarse"]') + "[quick]\npicture = false\n"
    assert _campaign(tmp_path, text, quick=True).picture is False
    assert _campaign(tmp_path, text).picture is True
    with pytest.raises(CampaignError, match=r"\[quick\] picture: must be true or false"):
        _campaign(tmp_path, text.replace("picture = false", "picture = 3"), quick=True)
