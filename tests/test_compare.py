"""verify/compare.py: two campaigns' results number by number (what a restructuring must leave alone)."""
import math

from verify.compare import differences, summary


def _tree():
    return {"ancf": [{"w_newton": -0.0905, "newton_seconds": 0.01, "cache_key": "a"}],
            "dynamic": {"runs": {"solid": [{"w": [0.0, -0.01, -0.02], "seconds": 3.0}]}},
            "campaign": {"name": "paper", "source": "/x/paper.toml"}, "nan": math.nan}


def test_the_same_results_agree_and_bookkeeping_is_left_out():
    a, b = _tree(), _tree()
    b["ancf"][0].update(newton_seconds=0.5, cache_key="b")        # run to run: times, cache keys
    b["dynamic"]["runs"]["solid"][0]["seconds"] = 9.0
    b["campaign"]["source"] = "/y/paper.toml"
    assert differences(a, b) == []
    assert summary(a, b)[1].endswith("all agree (rtol 0)")


def test_a_moved_number_a_lost_place_and_a_new_one_are_named():
    a, b = _tree(), _tree()
    b["dynamic"]["runs"]["solid"][0]["w"][2] = -0.0200000001
    del b["ancf"][0]["w_newton"]
    b["extra"] = 1
    found = differences(a, b)
    assert "dynamic.runs.solid.0.w.2: -0.02 -> -0.0200000001" in found
    assert "only in the old results: ancf.0.w_newton" in found and "only in the new results: extra" in found
    assert len(found) == 3


def test_rtol_is_relative():
    a, b = _tree(), _tree()
    b["ancf"][0]["w_newton"] *= 1 + 1e-10
    assert differences(a, b, rtol=1e-9) == [] and len(differences(a, b, rtol=1e-11)) == 1
