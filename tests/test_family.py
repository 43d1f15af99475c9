"""The family of booms (verify/campaigns/family.toml, verify/family.py): what it spans, its checks before
any work, and CI's subset run through its campaigns, so that a regression on a boom other than the
paper's fails CI."""
import json

import pytest

from verify.config import CampaignError
from verify.family import FAMILY, exit_status, load_family, run_family


@pytest.fixture(scope="module")
def family():
    return load_family(FAMILY)


def test_the_family_spans_the_booms_users_bring(family):
    """The committed family covers what issue 30 asks of it: L/h from 20 to 150, rectangles and boxes with
    walls to h/t = 50, the pin at 10-40 % of L, angles to 75 deg, both luffing profiles, and tip masses
    to about 5 % of L in linear tip deflection (Euler-Bernoulli, reference/beam_theory.py)."""
    from reference.beam_theory import tip_deflection
    from verify.campaign import campaign_from_data
    campaigns = [campaign_from_data(t, name) for name, t in family["members"].items()]
    assert len(campaigns) >= 8
    slender = [c.boom.length / c.boom.height for c in campaigns]
    assert min(slender) <= 20 and max(slender) >= 150
    boxes = [c.boom for c in campaigns if c.boom.section == "box"]
    assert len(boxes) >= 2 and len(boxes) < len(campaigns)
    assert max(max(b.height / b.flange_thickness, b.width / b.web_thickness) for b in boxes) >= 50
    pins = [c.boom.pin_distance / c.boom.length for c in campaigns]
    assert min(pins) <= 0.1 + 1e-9 and max(pins) >= 0.4 - 1e-9
    assert max(max(c.angles_deg) for c in campaigns) >= 75
    assert {p for c in campaigns for p in c.dynamic.profiles} == {"paper", "smoothed"}
    reach = [abs(tip_deflection(c.boom.with_(tip_mass=max(c.tip_masses)), 0.0)) / c.boom.length for c in campaigns]
    assert min(reach) < 0.01 and 0.04 <= max(reach) <= 0.06


@pytest.mark.parametrize("change,message", [
    ('[[member]]\nname = "x"\nbom = {}\n', r"unknown table \[bom\] \(did you mean boom\?\)"),
    ('[[member]]\nname = "x"\nboom = { lenght = 3.0 }\n', "lenght"),
    ('[[member]]\nname = "x"\nboom = { length = 3.0, height = 0.02, width = 0.02, pin_distance = 1.0, '
     'hinge_offset = 0.1 }\nstatic = { tip_masses = [0.0, 1e4] }\n', "far beyond the range of the models"),
    ('[[member]]\nname = "../x"\n', "name"),
    ('[family]\nci = ["nobody"]\n[[member]]\nname = "x"\n', r"\[family\] ci: unknown member 'nobody'"),
])
def test_a_bad_member_is_refused_before_any_work(tmp_path, change, message):
    f = tmp_path / "family.toml"
    f.write_text('[template.static]\nnode_counts = [4]\nangles_deg = [0]\n[template.reference]\nsolid_levels = []\n'
                 '[template.acceptance]\ngated_nodes = 4\n' + change)
    with pytest.raises(CampaignError, match=message):
        load_family(f)


def test_cis_members_complete_their_quick_campaigns(tmp_path, family):
    """CI's members (family.toml [family] ci) through their --quick campaigns: each completes (no unit
    fails), its static gate row at N = 28 passes against the solid with the reference's own error, and
    the summary names every member."""
    lines = []
    rows = run_family(family, family["ci"], True, tmp_path / "family", cache=_cache(tmp_path),
                      progress=lines.append)
    assert [r["name"] for r in rows] == family["ci"]
    for r in rows:
        assert r["outcome"] in ("PASS", "FAIL") and not r["incomplete"], (r["name"], r.get("incomplete"))
        static = r["gate"]["static"]
        assert static["verdict"] == "PASS", (r["name"], static)
        assert static["reference_error"] < 0.001 and static["worst_bound"] < static["tolerance"]
        assert (tmp_path / "family" / r["name"] / "index.html").is_file()
    page = (tmp_path / "family" / "index.html").read_text()
    assert all(f"href='{name}/index.html'" in page for name in family["ci"])
    stored = json.loads((tmp_path / "family" / "family.json").read_text())
    assert [m["name"] for m in stored["members"]] == family["ci"]
    assert exit_status(rows) in (0, 1)


def _cache(tmp_path):
    from verify.cache import ResultCache
    return ResultCache(tmp_path / "cache")


def test_a_run_of_some_members_keeps_the_others_rows(tmp_path, family):
    """The summary of `family --only X` keeps the rows an earlier run into the same folder wrote for the
    other members (their reports still there), in the family's order; a foreign family.json is ignored."""
    from verify.family import with_earlier
    first, second = list(family["members"])[:2]
    (tmp_path / first).mkdir()
    (tmp_path / first / "results.json").write_text("{}")
    row = lambda name: {"name": name, "outcome": "PASS", "gate": {}}
    (tmp_path / "family.json").write_text(json.dumps({"family": family["name"], "quick": True,
                                                      "members": [row(first)]}))
    assert [r["name"] for r in with_earlier(family, [row(second)], tmp_path, True)] == [first, second]
    assert [r["name"] for r in with_earlier(family, [row(second)], tmp_path, False)] == [second]  # not --quick's
    (tmp_path / "family.json").write_text("[" * 100000)
    assert [r["name"] for r in with_earlier(family, [row(second)], tmp_path, True)] == [second]
