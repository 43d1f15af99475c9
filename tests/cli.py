"""Running a module's command line from the tests, serially or under mpirun (as root, as in CI)."""
import os
import subprocess
import sys
from pathlib import Path

from verify.solid_process import Launch

ROOT = Path(__file__).resolve().parents[1]


def run_module(module, *args, ranks=None, timeout=900):
    """python -m module args... from the repository root, under `mpirun -n ranks` if ranks is given."""
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    command = [sys.executable, "-m", module, *args]
    if ranks:
        command = Launch(ranks).command(command)          # the campaign's own launcher (verify/solid_process.py)
    return subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def run_job(job: dict, folder, ranks=None, timeout=900, name="job.json"):
    """python -m reference JOB.json (reference/jobs.py) with `job` written to folder/name."""
    import json
    path = Path(folder) / name
    path.write_text(json.dumps(job))
    return run_module("reference", str(path), ranks=ranks, timeout=timeout)
