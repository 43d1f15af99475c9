"""The problem description: the paper's defaults, TOML variants, and clear errors for bad input."""
import pytest

from problem.boom import PAPER, Boom, ProblemError, load_boom


def test_paper_defaults():
    # BENCHMARK.md section 1
    assert (PAPER.length, PAPER.height, PAPER.width) == (7.791, 0.1, 0.1)
    assert PAPER.overhang == pytest.approx(6.0)
    assert PAPER.second_moment == pytest.approx(0.1**4 / 12)


@pytest.mark.parametrize("field,value,message", [
    ("youngs_modulus", -2.1e11, "youngs_modulus must be positive"),
    ("density", 0.0, "density must be positive"),
    ("tip_mass", -1.0, "tip_mass must be zero or positive"),
    ("poisson_ratio", 0.5, "poisson_ratio"),
    ("length", float("nan"), "length must be a finite number"),
    ("height", "0.1", "height must be a number"),
    ("pin_distance", 9.0, "pin_distance"),
])
def test_bad_values_name_the_field(field, value, message):
    with pytest.raises(ProblemError, match=message):
        Boom(**{field: value})


def test_toml_variant(tmp_path):
    f = tmp_path / "variant.toml"
    f.write_text("[boom]\ntip_mass = 50.0\nlength = 8\n")
    boom = load_boom(f)
    assert boom.tip_mass == 50.0 and boom.length == 8.0 and boom.height == PAPER.height


@pytest.mark.parametrize("text,message", [
    ("[boom\n", "not valid TOML"),
    ("[boom]\nyoung = 3\n", "unknown field.*young"),
    ("[boom]\nyoungs_modulus = -1\n", "youngs_modulus must be positive"),
    ("boom = 3\n", r"\[boom\] must be a table"),
])
def test_broken_config_files_are_explained(tmp_path, text, message):
    f = tmp_path / "broken.toml"
    f.write_text(text)
    with pytest.raises(ProblemError, match=message):
        load_boom(f)


def test_missing_config_file(tmp_path):
    with pytest.raises(ProblemError, match="does not exist"):
        load_boom(tmp_path / "nope.toml")


def test_one_angle_range_for_radians_degrees_and_the_command_line(tmp_path):
    import math

    from problem.boom import ANGLE_LIMIT_DEG, check_angle, check_angle_deg
    from tests.cli import run_module
    limit = math.radians(ANGLE_LIMIT_DEG)
    assert check_angle(limit) == limit and check_angle(-limit) == -limit          # upright is allowed
    assert check_angle_deg(ANGLE_LIMIT_DEG) == ANGLE_LIMIT_DEG
    for bad in (math.nextafter(limit, 4.0), 2.0):
        with pytest.raises(ProblemError, match="outside"):
            check_angle(bad)
    with pytest.raises(ProblemError, match="not within"):
        check_angle_deg(math.nextafter(ANGLE_LIMIT_DEG, 100.0))
    # the command line refuses what the solver would refuse, in one line and before any work
    result = run_module("verify", "table", "--angles", "0", str(ANGLE_LIMIT_DEG + 1), "--csv", str(tmp_path / "x.csv"))
    assert result.returncode == 2 and "not within" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "x.csv").exists()


def _at_limits():
    """Booms at each limit of ancf.problem, and the field that a step beyond it breaks."""
    from problem.boom import HINGE_RATIO, MAX_SLENDERNESS, MIN_PIN_RATIO, MIN_SLENDERNESS
    L = PAPER.length
    stiff = PAPER.with_(youngs_modulus=1e15)       # keeps the slenderest boom's deflection small
    return [
        (stiff.with_(height=L / MAX_SLENDERNESS, width=L / MAX_SLENDERNESS), "height", L / MAX_SLENDERNESS / 1.01),
        (PAPER.with_(height=L / MIN_SLENDERNESS, width=L / MIN_SLENDERNESS), "width", L / MIN_SLENDERNESS * 1.01),
        (PAPER.with_(hinge_offset=L * HINGE_RATIO[0]), "hinge_offset", L * HINGE_RATIO[0] / 1.01),
        (PAPER.with_(hinge_offset=L * HINGE_RATIO[1]), "hinge_offset", L * HINGE_RATIO[1] * 1.01),
        (PAPER.with_(pin_distance=L * MIN_PIN_RATIO), "pin_distance", L * MIN_PIN_RATIO / 1.01),
        (PAPER.with_(pin_distance=L * (1 - MIN_PIN_RATIO)), "pin_distance", L * (1 - MIN_PIN_RATIO / 1.01)),
    ]


@pytest.mark.parametrize("boom, field, beyond", _at_limits())
def test_at_each_limit_the_solvers_work_and_beyond_it_the_field_is_named(boom, field, beyond):
    import math

    from ancf.assembly import assemble
    from ancf.statics import METHODS
    for n in (4, 28):
        model = assemble(boom, n)
        for method in METHODS.values():
            s = method(model, math.radians(30.0))
            assert math.isfinite(s.tip_deflection)
    with pytest.raises(ProblemError, match=field):
        assemble(boom.with_(**{field: beyond}), 4)


@pytest.mark.parametrize("field, value", [
    ("length", 1e300), ("height", 1e-300), ("youngs_modulus", 1e300), ("density", 1e-30),
    ("gravity", 1e30), ("tip_mass", 1e30), ("bending_moment", -1e30), ("hinge_offset", 1e-12),
    ("pin_distance", float("inf")), ("width", -0.1),
])
def test_absurd_magnitudes_are_refused_naming_the_field(field, value):
    from ancf.assembly import assemble
    from problem.boom import boom_from_dict
    with pytest.raises(ProblemError, match=rf"^configuration: {field}") as err:
        boom_from_dict({field: value})                   # a configuration file: at once
    assert "\n" not in str(err.value)
    try:
        boom = Boom(**{field: value})                    # the API: Boom refuses what no model can take,
    except ProblemError as err:
        assert str(err).startswith(field)
        return
    with pytest.raises(ProblemError, match=rf"^{field}"):
        assemble(boom, 4)                                # and an ANCF model what float64 cannot solve


BAD_BOOMS = [
    ("length = 1e300", "length"),
    ("height = 1e-5", "height"),
    ("youngs_modulus = nan", "youngs_modulus"),
    ("density = -1.0", "density"),
    ("pin_distance = 9.0", "pin_distance"),
    ("hinge_offset = 0.0", "hinge_offset"),
    ("bending_moment = 1e40", "bending_moment"),
    ("tip_mass = \"heavy\"", "tip_mass"),
]


@pytest.mark.parametrize("line, field", BAD_BOOMS)
def test_a_bad_boom_stops_the_table_and_the_campaign_in_one_line(tmp_path, line, field):
    from tests.cli import run_module
    config, table = tmp_path / "boom.toml", tmp_path / "table.csv"
    config.write_text(f"[boom]\n{line}\n")
    result = run_module("verify", "table", "--config", str(config), "--csv", str(table))
    assert result.returncode == 2, result.stderr
    assert field in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not table.exists()
    campaign, out = tmp_path / "campaign.toml", tmp_path / "report"
    campaign.write_text(f"[campaign]\nname = \"bad\"\ntitle = \"bad\"\n[boom]\n{line}\n[static]\nangles_deg = [0]\n"
                        "tip_masses = [0.0]\nnode_counts = [4]\n[reference]\nsolid_levels = []\n"
                        "[acceptance]\ngated_nodes = 4\ntolerance = 0.5\n")
    from verify.campaign import load_campaign
    good = tmp_path / "good.toml"
    good.write_text(campaign.read_text().replace(line, ""))
    assert load_campaign(good).boom == PAPER                 # the file is refused for its boom alone
    result = run_module("verify", "campaign", str(campaign), "--out", str(out))
    assert result.returncode == 2, result.stderr
    assert field in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not out.exists()
