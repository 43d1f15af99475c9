"""The problem description: the paper's defaults, TOML variants, and clear errors for bad input."""
import pytest

from ancf.problem import PAPER, Boom, ProblemError, load_boom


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


def test_one_angle_range_for_radians_degrees_and_the_command_line():
    import math

    from ancf.problem import ANGLE_LIMIT_DEG, check_angle, check_angle_deg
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
    result = run_module("verify", "table", "--angles", "0", str(ANGLE_LIMIT_DEG + 1), "--csv", "/nonexistent/x.csv")
    assert result.returncode == 2 and "not within" in result.stderr and "Traceback" not in result.stderr
