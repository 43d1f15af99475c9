"""The solid's one entry, `python -m reference JOB.json` (reference/__main__.py, reference/jobs.py).

Run: cd /work/main && .venv/bin/python -m pytest tests/test_reference_jobs.py
"""
import json

import pytest

from problem.boom import Boom, ProblemError
from reference import jobs
from tests.cli import run_job

pytestmark = pytest.mark.solid


def error_lines(result):
    return [ln for ln in result.stderr.splitlines() if not ln.startswith("INFO")]


def test_a_static_job_gives_the_solids_numbers(tmp_path):
    """A "static" job on the coarse level writes the JSON of reference/solid.static_tip_deflections
    (the same numbers as the function in this process, to round-off) and a table with it on stdout;
    without "output" the JSON goes to stdout and the table to stderr."""
    from reference import solid
    boom = {"tip_mass": 10.0, "bending_moment": 500.0}
    out = tmp_path / "out" / "static.json"
    job = {"kind": "static", "level": "coarse", "boom": boom, "angles_deg": [0, 45], "tip_masses": [0, 50],
           "output": str(out)}
    result = run_job(job, tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads(out.read_text())
    expected = solid.static_tip_deflections(Boom(**boom), "coarse", [0, 45], [0, 50])
    assert data["dofs"] == expected.dofs and data["mesh"] == expected.mesh
    for name, w in expected.unit.items():
        assert data["unit"][name] == pytest.approx(w, rel=1e-12, abs=1e-15)
    assert [(c["angle_deg"], c["tip_mass"]) for c in data["deflections"]] == list(expected.deflections)
    assert "dolfinx" in data["versions"]
    assert "unit cases (mm)" in result.stdout and f"wrote {out}" in result.stdout
    assert not list(out.parent.glob(".*.tmp"))

    del job["output"]
    result = run_job(job, tmp_path)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["unit"] == data["unit"]
    assert "unit cases (mm)" in result.stderr


@pytest.mark.parametrize("job, words", [
    ({"kind": "statics"}, "unknown kind 'statics' (did you mean 'static'?); valid kinds are static, convergence, "
                          "modal, nonlinear, picture, dynamics"),
    ({"level": "coarse"}, "has no \"kind\"; valid kinds are static"),
    ({"kind": "static", "levle": "coarse"}, "unknown key 'levle' in a 'static' job (did you mean 'level'?); "
                                            "valid keys are kind, boom, output, level, support"),
    ({"kind": "modal", "masses": [0]}, "unknown key 'masses' in a 'modal' job"),
    ({"kind": "static", "boom": {"youngs_modulus": -2.1e11}}, "youngs_modulus must be positive"),
    ({"kind": "static", "boom": {"tip_mass": "heavy"}}, "tip_mass must be a number"),
    ({"kind": "static", "boom": {"lenght": 7.0}}, "unknown field(s) lenght"),
    ({"kind": "static", "boom": [1, 2]}, "boom must be an object of problem.boom.Boom fields"),
    ({"kind": "static", "level": "nope"}, "level: unknown mesh level 'nope'; valid levels are coarse, paper, fine"),
    ({"kind": "static", "support": "glued"}, "valid supports are rigid-arm, stiff-arm, clamped"),
    ({"kind": "static", "angles_deg": [120]}, "angles_deg: boom angle 120.0 deg is not within"),
    ({"kind": "static", "field_cases": [[0, 0]]}, "field_cases needs a directory to write the fields into"),
    ({"kind": "static", "field_cases": [[0, -5]]}, "field_cases: a tip mass must be zero or positive"),
    ({"kind": "modal", "modes": 2.5}, "modes: must be a whole number from 1 to 400"),
    # issue 32, 6 and 8: sizes checked before any work, each with its range
    ({"kind": "static", "level": "coarse", "wall_cells": 100000}, "wall_cells: must be a whole number from 1 to 16"),
    ({"kind": "modal", "modes": 100000000}, "modes: must be a whole number from 1 to 400"),
    ({"kind": "static", "angles_deg": [0.0] * 100}, "angles_deg: must list at most 64"),
    ({"kind": "static", "angles_deg": [0, 30, 0]}, "angles_deg: lists boom angles in degrees with repeats (0)"),
    ({"kind": "nonlinear", "load_steps": 10 ** 6}, "load_steps: must be a whole number from 1 to 256"),
    ({"kind": "dynamics", "dt": 1e-300}, "dt must lie in [1e-07 s, t_end = 10 s]"),
    ({"kind": "dynamics", "t_end": 1e300}, "t_end <= 1000 s"),
    ({"kind": "dynamics", "profile": [1]}, "profile: unknown profile [1]"),
    ({"kind": "static", "level": "fine", "boom": {"length": 100.0, "height": 0.1, "width": 0.1, "pin_distance": 10.0}},
     "level 'fine' of this boom has 5058 x 6 x 6 = 182088 cells"),
    ({"kind": "convergence", "levels": ["paper", "coarse"]}, "levels must go from coarse to fine"),
])
def test_bad_jobs_are_one_line_and_exit_2(tmp_path, job, words):
    result = run_job(job, tmp_path, timeout=120)
    assert result.returncode == 2, result.stderr
    lines = error_lines(result)
    assert len(lines) == 1 and words in lines[0] and str(tmp_path / "job.json") in lines[0], result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""


def test_a_job_that_is_not_json_or_not_there(tmp_path):
    (tmp_path / "broken.json").write_text("{\"kind\": ")
    from tests.cli import run_module
    for args, status, words in (([str(tmp_path / "broken.json")], 2, "is not valid JSON"),
                                ([str(tmp_path / "missing.json")], 3, "cannot read the job"),
                                ([], 2, "usage: python -m reference JOB.json")):
        result = run_module("reference", *args, timeout=120)
        assert result.returncode == status and len(error_lines(result)) == 1, result.stderr
        assert words in result.stderr
    result = run_job({"kind": "static", "output": str(tmp_path)}, tmp_path, timeout=120)
    assert result.returncode == 3 and error_lines(result) == [f"error: output {tmp_path} is a folder"]


def test_every_kind_checks_its_defaults():
    """Each kind's defaults pass its own checks (the job is the kind alone)."""
    for kind in jobs.KINDS:
        job = jobs.check({"kind": kind})
        assert set(job) == set(jobs.valid_keys(kind)) and job["boom"] == Boom()
    with pytest.raises(ProblemError, match=r"job: tol: must be a Newton tolerance in \(0, 0.001\)"):
        jobs.check({"kind": "nonlinear", "tol": 0.5})
