"""The solid's units of work in their own processes: `python -m reference JOB.json` (reference/jobs.py:
one job schema, the boom given as its fields), under `mpirun -n ranks` when the campaign's [reference]
ranks asks for more than one, and the records the campaign caches from them (`static_units`,
`modal_units`, `nonlinear_units`).

A subprocess returns its memory (PETSc's and MUMPS's are not given back to the system by a Python
process that goes on), keeps dolfinx's MPI out of the campaign process, and lets one setting spread
the solid over ranks. The job is checked here before a child starts (reference.jobs.check, without
dolfinx) and written with the child's result file into a temporary folder. The child's lines are
passed on as progress; FFCx's compiler log (the C compiler's command lines, logged as INFO by the
JIT) is left out unless VERBOSE (the command line's --verbose).
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from meshes.boom_mesh import level_cells
from problem.boom import ProblemError, boom_record
from reference import jobs
from reference.jobs import JOB_FOLDER_PREFIX, PARENT_ENV, running

from .cache import ROOT

# The code behind each kind of record (verify.cache.code_digest): this module (which imports the job
# schema and its runners, reference.jobs), the child's entry (reference/__main__.py) and the solid it runs.
ENTRY = "reference"                          # python -m reference JOB.json
STATIC_CODE = ("verify.solid_process", "reference.__main__", "reference.solid")
MODAL_CODE = ("verify.solid_process", "reference.__main__", "reference.modal")
VERBOSE = False


def compiler_log(verbose: bool) -> None:
    """Show FFCx's compiler log (in this process and the subprocesses) only when verbose."""
    global VERBOSE
    VERBOSE = verbose
    root = logging.getLogger()
    for f in [f for f in root.filters if isinstance(f, _CompilerLog)]:
        root.removeFilter(f)
    if not verbose:
        root.addFilter(_CompilerLog())


class _CompilerLog(logging.Filter):
    """Drops the INFO records of the root logger: the compiler command lines that the JIT logs."""

    def filter(self, record):
        return record.levelno > logging.INFO


# Ctrl-C: the campaign's threads and children stop together (stop_all). A child runs in its own session,
# so that a Ctrl-C to the terminal's process group reaches the campaign alone, which ends its children
# (and their MPI ranks) itself instead of each printing its own traceback.
STOPPING = threading.Event()
_CHILDREN: set = set()
_CHILDREN_LOCK = threading.Lock()


class Stopped(KeyboardInterrupt):
    """Raised in a campaign thread once the campaign is stopping."""


class SolidFailed(RuntimeError):
    """A solid job refused its input or ended with an error: its message names the job and its last lines."""


class UnitFailed(Exception):
    """A unit of work of a campaign could not be computed (verify/runner.py): it costs only itself and the
    parts of the verdict that need it, which are then INCOMPLETE (verify/verdict.py). label and kind name the
    unit, message says why."""

    def __init__(self, label: str, kind: str, message: str):
        super().__init__(f"{label}: {message}")
        self.label, self.kind, self.message = label, kind, message


def check_not_stopping() -> None:
    if STOPPING.is_set():
        raise Stopped("the campaign is stopping")


def stop_all(grace: float = 1.0) -> None:
    """Stop the campaign: no new step starts, every running child is ended (SIGTERM to its process group,
    SIGKILL after `grace` seconds)."""
    STOPPING.set()
    with _CHILDREN_LOCK:
        children = list(_CHILDREN)
    for proc in children:
        _signal(proc, signal.SIGTERM)
    for proc in children:
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            _signal(proc, signal.SIGKILL)
            proc.wait()


@contextlib.contextmanager
def stop_all_on_error():
    """Around work that runs threads beside it: any exception, Ctrl-C above all, stops every thread's
    next step and every child (stop_all) before the threads are waited for; but a unit that could not be
    computed (UnitFailed) costs only itself: the others go on."""
    try:
        yield
    except UnitFailed:
        raise
    except BaseException:
        stop_all()
        raise


def _signal(proc, sig) -> None:
    try:
        os.killpg(proc.pid, sig)
    except ProcessLookupError:
        pass


def default_launcher() -> str:
    """The MPI launcher of this interpreter's MPI: the mpiexec beside it where pip's mpich wheel put one in the
    venv's bin/ (another MPI's mpirun would start lone singletons), else mpirun on PATH (Debian's Open MPI)."""
    own = Path(sys.executable).parent / "mpiexec"
    return f"{shlex.quote(str(own))} -n {{ranks}}" if own.exists() else "mpirun -n {ranks}"


def check_launcher(value) -> str | None:
    """A launcher command line with {ranks} ("mpiexec -n {ranks}", "srun -n {ranks}", "mpirun -n {ranks}
    --hostfile hosts"), or None for default_launcher; a ProblemError saying what is wrong."""
    if value is None:
        return None
    if not isinstance(value, str) or "{ranks}" not in value:
        raise ProblemError(f"must be a command line with {{ranks}} in it (\"mpiexec -n {{ranks}}\", \"srun -n "
                           f"{{ranks}}\"), got {value!r}")
    try:
        words = shlex.split(value.format(ranks=1))
    except (ValueError, KeyError, IndexError) as err:
        raise ProblemError(f"cannot be read as a command line ({err}): {value!r}") from None
    if not words:
        raise ProblemError(f"names no command: {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class Launch:
    """How a solid job's processes start: `ranks` MPI ranks by `launcher` (a command line with {ranks}; None:
    default_launcher, and a single rank then runs without any)."""
    ranks: int = 1
    launcher: str | None = None

    def command(self, cmd: list[str]) -> list[str]:
        if self.launcher is None and self.ranks == 1:
            return cmd
        return shlex.split((self.launcher or default_launcher()).format(ranks=self.ranks)) + cmd


SERIAL = Launch()


def command(job_file: Path, launch: Launch = SERIAL, entry: str = ENTRY) -> list[str]:
    return launch.command([sys.executable, "-m", entry, str(job_file)])


def remove_stale_job_folders(folder: Path | None = None) -> list[Path]:
    """Remove the job folders (reference.jobs.JOB_FOLDER_PREFIX<pid>-..., in the temporary folder) of
    campaigns that are no longer running: one killed with -9 between its job's end and its own cleanup
    left its folder behind (a running job removes its own: reference/__main__.py watch_parent). The
    folders removed."""
    removed = []
    for path in Path(folder or tempfile.gettempdir()).glob(f"{JOB_FOLDER_PREFIX}*"):
        match = re.fullmatch(re.escape(JOB_FOLDER_PREFIX) + r"(\d+)-.*", path.name)
        if not match or not path.is_dir() or running(int(match.group(1))):
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def run_job(job: dict, launch: Launch, progress, what: str, entry: str = ENTRY) -> dict:
    """The result of a job (reference/jobs.py) run as `python -m reference JOB.json`; SolidFailed naming
    `what` if it fails. The job's "output" is set here (a file beside the job, in a temporary folder).
    entry: the module run with `-m` (a stand-in in the tests)."""
    if entry == ENTRY:
        try:
            jobs.check(job, "the job")           # a bad job is refused before any process starts
        except ProblemError as err:
            raise SolidFailed(f"{what} failed: {err}") from None
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", **{PARENT_ENV: str(os.getpid())})
    # the child watches this process and ends with it, removing this folder (reference/__main__.py
    # watch_parent), so that a campaign killed with -9 leaves no solid running and no folder behind
    remove_stale_job_folders()                 # those of campaigns killed with -9 (their pid ended)
    with tempfile.TemporaryDirectory(prefix=f"{JOB_FOLDER_PREFIX}{os.getpid()}-") as tmp:
        out, job_file = Path(tmp) / "result.json", Path(tmp) / "job.json"
        job_file.write_text(json.dumps({**job, "output": str(out)}, indent=1))
        with _CHILDREN_LOCK:
            check_not_stopping()
            proc = subprocess.Popen(command(job_file, launch, entry), cwd=ROOT, env=env, stdin=subprocess.DEVNULL,
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                    start_new_session=True)
            _CHILDREN.add(proc)
        try:
            lines = []
            for line in proc.stdout:
                line = line.rstrip()
                if line.startswith("INFO:") and not VERBOSE:          # FFCx's compiler log
                    continue
                lines.append(line)
                progress(f"      {line}")
            proc.wait()
        except BaseException:
            _signal(proc, signal.SIGKILL)
            proc.wait()
            raise
        finally:
            with _CHILDREN_LOCK:
                _CHILDREN.discard(proc)
        check_not_stopping()
        if proc.returncode != 0 or not out.is_file():
            raise SolidFailed(f"{what} failed (exit {proc.returncode}): " + " / ".join(lines[-3:]))
        return json.loads(out.read_text())


def static_units(boom, level: str, support: str, launch: Launch, wall_cells: int | None = None,
                 field_cases=(), directory: Path | None = None) -> dict:
    """The record of one level's five unit load cases (reference/solid.py), from a subprocess; wall_cells:
    a box's cells through each wall, when not the level's own (the wall check); field_cases: the
    (angle_deg, tip_mass) whose ParaView fields the same job writes into `directory` from its unit
    solutions (reference/fields.py), their summary in the record's "fields"."""
    job = {"kind": "static", "boom": boom_record(boom), "level": level, "support": support}
    job |= {"wall_cells": wall_cells} if wall_cells is not None else {}
    if field_cases:
        job |= {"field_cases": [[float(a), float(m)] for a, m in field_cases], "directory": str(directory)}
    out = run_job(job, launch, lambda s: None, f"the solid of level {level!r}")
    return ({"level": level, "support": support, "unit": out["unit"], "dofs": out["dofs"], "ranks": out["ranks"],
             "seconds": out["wall_time"], "cells": list(level_cells(level, boom)), "mesh": out["mesh"],
             "versions": out.get("versions", {})} | ({"wall_cells": wall_cells} if wall_cells is not None else {})
            | ({"fields": out["fields"]} if field_cases else {}))


def modal_units(boom, level: str, masses, count: int, launch: Launch, progress) -> dict:
    """The modal data of one level for every tip mass (reference/modal.py), from a subprocess."""
    job = {"kind": "modal", "boom": boom_record(boom), "level": level,
           "tip_masses": [float(m) for m in masses], "modes": count}
    return run_job(job, launch, progress, f"the modal solid of level {level!r}")


def picture_unit(boom, level: str, angle_deg: float, tip_mass: float, folder, launch: Launch = SERIAL) -> dict:
    """The 3D picture's displacement field (reference/jobs.py "picture"), written into folder, from a subprocess."""
    job = {"kind": "picture", "boom": boom_record(boom), "level": level, "angle_deg": float(angle_deg),
           "tip_mass": float(tip_mass), "directory": str(folder)}
    return run_job(job, Launch(1, launch.launcher), lambda s: None, f"the 3D picture's solid on level {level!r}")


def nonlinear_units(boom, level: str, angles, masses, check: bool, launch: Launch) -> dict:
    """The nonlinear solid of one level, every case (reference/nonlinear.py), from a subprocess."""
    job = {"kind": "nonlinear", "boom": boom_record(boom), "level": level,
           "angles_deg": [float(a) for a in angles], "tip_masses": [float(m) for m in masses], "check": check}
    return run_job(job, launch, lambda s: None, f"the nonlinear solid of level {level!r}")
