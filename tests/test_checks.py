"""The one set of value checks (problem/checks.py): each validator takes good values and refuses bad ones with a
short fragment, and a solid job and a campaign file refuse the same bad value with that same fragment."""
import math
from pathlib import Path

import pytest

from problem import checks
from problem.boom import ProblemError
from reference import jobs
from verify.campaign import load_campaign
from verify.config import CampaignError
from tests.test_campaign import ANCF_ONLY

LEVELS = ("coarse", "paper", "fine")


def refusal(check, *args, **kwargs) -> str:
    with pytest.raises(ProblemError) as err:
        check(*args, **kwargs)
    return str(err.value)


def test_flag():
    assert checks.flag(True) is True and checks.flag(False) is False
    assert refusal(checks.flag, 3) == "must be true or false, got 3"
    refusal(checks.flag, "true")


@pytest.mark.parametrize("bad", [True, "1", None, math.nan, math.inf, -math.inf, [1.0]])
def test_number_is_finite_and_no_bool(bad):
    assert "must be a finite number" in refusal(checks.number, bad)


def test_number_positive_fraction_inside():
    assert checks.number(3) == 3.0 and isinstance(checks.number(3), float) and checks.number(-2.5) == -2.5
    assert checks.positive(1e-300) == 1e-300
    assert refusal(checks.positive, 0) == "must be a positive number, got 0"
    assert "finite" in refusal(checks.positive, math.inf)
    assert checks.fraction(0.5) == 0.5
    for bad in (0, 1, 1.5, -0.1, math.nan, math.inf, True, "0.5"):
        assert refusal(checks.fraction, bad).startswith("must be a fraction in (0, 1), got")
    assert checks.inside(1e-9, 0.0, 1e-3) == 1e-9
    assert refusal(checks.inside, 0.5, 0.0, 1e-3, "a tolerance") == "must be a tolerance in (0, 0.001), got 0.5"


def test_whole():
    assert checks.whole(3, 1) == 3 and checks.whole(16, 1, 16) == 16
    assert refusal(checks.whole, 17, 1, 16) == "must be a whole number from 1 to 16, got 17"
    assert refusal(checks.whole, 0, 1) == "must be a whole number of at least 1, got 0"
    for bad in (True, 2.0, "2", None):
        refusal(checks.whole, bad, 1)


def test_one_of_suggests_the_nearest_name():
    assert checks.one_of("paper", LEVELS, "mesh level") == "paper"
    assert refusal(checks.one_of, "coarsest", LEVELS, "mesh level") == (
        "unknown mesh level 'coarsest' (did you mean 'coarse'?); valid levels are coarse, paper, fine")
    assert refusal(checks.one_of, "xyz", LEVELS, "mesh level") == (
        "unknown mesh level 'xyz'; valid levels are coarse, paper, fine")
    assert "unknown profile [1]" in refusal(checks.one_of, [1], {"paper": 0}, "profile")     # unhashable: no crash


def test_names():
    assert checks.names(["fine", "coarse"], LEVELS, "mesh level") == ("fine", "coarse")
    assert checks.names([], LEVELS, "mesh level", empty=True) == ()
    assert refusal(checks.names, [], LEVELS, "mesh level") == (
        "must be a non-empty list of mesh levels (coarse, paper, fine), got []")
    assert "did you mean 'fine'" in refusal(checks.names, ["paper", "fin"], LEVELS, "mesh level")
    assert refusal(checks.names, ["paper", "paper"], LEVELS, "mesh level") == (
        "lists mesh levels with repeats ('paper'): give each once")
    assert checks.names(["paper", "paper"], LEVELS, "mesh level", unique=False) == ("paper", "paper")
    assert "must be a list" in refusal(checks.names, "paper", LEVELS, "mesh level", empty=True)
    assert "unknown mesh level [1]" in refusal(checks.names, [[1]], LEVELS, "mesh level")


def test_numbers():
    assert checks.numbers([1, 2.5]) == (1.0, 2.5) and checks.numbers([4, 10], int) == (4, 10)
    assert refusal(checks.numbers, [4.5], int) == "must be a list of ints, got [4.5]"
    assert refusal(checks.numbers, [1, True]) == "must be a list of floats, got [1, True]"
    assert refusal(checks.numbers, ["abc"]) == "must be a list of floats, got ['abc']"
    assert refusal(checks.numbers, [1.0, math.nan]) == "must be finite numbers, got [1.0, nan]"
    assert "finite" in refusal(checks.numbers, [math.inf])
    assert refusal(checks.numbers, []) == "must be a non-empty list of numbers, got []"
    assert refusal(checks.numbers, [45, 45.0]) == "lists numbers with repeats (45.0): give each once"
    assert checks.numbers([], int, empty=True) == () and checks.numbers([4, 4], int, unique=False) == (4, 4)
    assert refusal(checks.numbers, [0.0] * 5, most=4) == "must list at most 4 numbers, got 5"


def test_short_list():
    assert checks.short_list([[0, 0], [0, 50]], "pairs", 64) == [[0, 0], [0, 50]]
    assert refusal(checks.short_list, [[0, 0], [0.0, 0]], "pairs") == (
        "lists pairs with repeats ([0.0, 0]): give each once")
    assert refusal(checks.short_list, [], "pairs") == "must be a non-empty list of pairs, got []"
    assert refusal(checks.short_list, [1, 2, 3], "pairs", 2) == "must list at most 2 pairs, got 3"


def test_mass_masses_angles_node_counts():
    assert checks.mass(0) == 0.0 and checks.mass(50) == 50.0
    for bad in (-1, -1e-300, math.nan, math.inf, True, "50"):
        assert refusal(checks.mass, bad).startswith("a tip mass must be zero or positive kg, got")
    assert checks.masses([0, 50]) == (0.0, 50.0)
    assert refusal(checks.masses, [0, -1]) == "a tip mass must be zero or positive kg, got -1.0"
    assert "repeats" in refusal(checks.masses, [50, 50.0])
    assert checks.angles([0, 45]) == (0.0, 45.0)
    assert "boom angle 95.0 deg is not within" in refusal(checks.angles, [0, 95])
    assert checks.node_counts([4, 10]) == (4, 10)
    assert "at least 3" in refusal(checks.node_counts, [2])
    assert checks.node_counts([], empty=True) == ()


def test_path_and_optional():
    assert checks.path("out/x.json") == Path("out/x.json")
    for bad in ("", "  ", 3, None):
        assert refusal(checks.path, bad).startswith("must be a file or folder name")
    assert checks.optional(checks.path)(None) is None and checks.optional(checks.path)("a") == Path("a")


# --- one validator, two inputs: a job and a campaign file refuse the same bad value alike ----------------------

def _campaign_refusal(tmp_path, text) -> str:
    f = tmp_path / "c.toml"
    f.write_text(text)
    with pytest.raises(CampaignError) as err:
        load_campaign(f)
    assert str(f) in str(err.value)
    return str(err.value)


def _job_refusal(job) -> str:
    with pytest.raises(ProblemError) as err:
        jobs.check(job)
    return str(err.value)


_DYNAMIC = "\n[dynamic]\nnode_counts = [4]\ntip_masses = [0.0]\n"


@pytest.mark.parametrize("job, campaign, fragment", [
    ({"kind": "modal", "tip_masses": [-1]}, ANCF_ONLY.replace("tip_masses = [0.0, 50.0]", "tip_masses = [-1]"),
     refusal(checks.masses, [-1])),
    ({"kind": "modal", "level": "coarsest"}, ANCF_ONLY.replace("solid_levels = []", 'solid_levels = ["coarsest"]'),
     refusal(checks.one_of, "coarsest", LEVELS, "mesh level")),
    ({"kind": "dynamics", "profile": "smooth"}, ANCF_ONLY + _DYNAMIC + 'profiles = ["smooth"]\n',
     refusal(checks.one_of, "smooth", ("paper", "smoothed"), "profile")),
    ({"kind": "dynamics", "dt": True}, ANCF_ONLY + _DYNAMIC + "dt = true\n", refusal(checks.positive, True)),
])
def test_a_job_and_a_campaign_file_refuse_a_value_with_the_same_fragment(tmp_path, job, campaign, fragment):
    from_job, from_campaign = _job_refusal(job), _campaign_refusal(tmp_path, campaign)
    assert from_job.endswith(fragment) and from_campaign.endswith(fragment), (from_job, from_campaign)
    key = next(k for k in job if k != "kind")
    assert from_job == f"job: {key}: {fragment}"                     # the source and the key, then the fragment


def test_the_checks_import_nothing_above_problem():
    """problem/ is below every other package: problem/checks.py imports the standard library and problem.* only."""
    import ast
    import sys
    tree = ast.parse(Path(checks.__file__).read_text())
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert imported - {"problem", "__future__"} <= set(sys.stdlib_module_names), imported
