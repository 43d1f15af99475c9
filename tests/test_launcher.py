"""How the solid's subprocesses start (verify/solid_process.py Launch, [reference] launcher): the default launcher,
a launcher given as a command line, and its refusals."""
import sys
from pathlib import Path

import pytest

from problem.boom import PAPER, ProblemError
from verify import solid_process
from verify.campaign import DEFAULT_CAMPAIGN, SCHEMA, campaign_from_data
from verify.config import read_campaign_file


def test_one_rank_without_a_launcher_runs_the_interpreter_itself():
    assert solid_process.SERIAL.command(["python"]) == ["python"]


def test_the_default_launcher_is_this_interpreters_mpi():
    """pip's mpich wheel puts mpiexec beside the venv's python: the default is that one; else mpirun on PATH."""
    own = Path(sys.executable).parent / "mpiexec"
    words = solid_process.Launch(3).command(["python"])
    assert words[0] == (str(own) if own.exists() else "mpirun") and words[1:4] == ["-n", "3", "python"]


def test_a_given_launcher_runs_every_job_even_on_one_rank():
    launch = solid_process.Launch(1, "srun --ntasks={ranks} --cpus-per-task=1")
    assert launch.command(["python", "-m", "reference", "job.json"]) == [
        "srun", "--ntasks=1", "--cpus-per-task=1", "python", "-m", "reference", "job.json"]


@pytest.mark.parametrize("launcher, words", [
    ("mpirun -n 4", "with {ranks} in it"), (3, "with {ranks} in it"), ("mpirun -n {ranks} '", "cannot be read"),
    ("{ranks}{oops}", "cannot be read")])
def test_a_bad_launcher_is_refused_in_one_line(launcher, words):
    with pytest.raises(ProblemError, match=words.replace("{", r"\{").replace("}", r"\}")) as err:
        solid_process.check_launcher(launcher)
    assert "\n" not in str(err.value)


def test_a_campaign_file_gives_its_launcher(tmp_path):
    data = read_campaign_file(DEFAULT_CAMPAIGN, SCHEMA)
    data["reference"] = {**data["reference"], "ranks": 4, "launcher": "srun -n {ranks}"}
    c = campaign_from_data(data, "paper.toml")
    assert c.launch == solid_process.Launch(4, "srun -n {ranks}") and c.dynamic.launcher == "srun -n {ranks}"
    data["reference"]["launcher"] = "srun -n 4"
    with pytest.raises(ValueError, match=r"paper.toml: \[reference\] launcher .*\{ranks\}"):
        campaign_from_data(data, "paper.toml")


@pytest.mark.mpi
@pytest.mark.solid
def test_two_ranks_through_a_given_launcher_give_the_serial_w():
    """Issue 35: the same w as one rank within 1e-9 relative, with a launcher given as a command line (`env` in
    front of this interpreter's MPI launcher, so that the given words, not the default, start the ranks)."""
    serial = solid_process.static_units(PAPER, "coarse", "rigid-arm", solid_process.SERIAL)
    launcher = "env BOOMCHECK_LAUNCHER_TEST=1 " + solid_process.default_launcher()
    parallel = solid_process.static_units(PAPER, "coarse", "rigid-arm", solid_process.Launch(2, launcher))
    assert parallel["ranks"] == 2 and serial["ranks"] == 1
    for case, w in serial["unit"].items():
        assert parallel["unit"][case] == pytest.approx(w, rel=1e-9, abs=1e-12), case
