"""python -m reference JOB.json: one run of the 3D solid, described by a JSON job (reference/jobs.py).

    {"kind": "static", "level": "coarse", "boom": {"tip_mass": 50}, "output": "static.json"}

The result's JSON goes to the job's "output" file (written atomically) and the progress and a short
text table to stdout; without "output" the JSON goes to stdout and the text to stderr. Under
`mpirun -n K` every rank runs the job and rank 0 writes. Exit status: 0 done, 2 bad input (one line
naming the kind, key or boom field), 3 when the file system refuses (the job cannot be read, the
output cannot be written), 130 when interrupted.
"""
from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

from problem.boom import ProblemError
from problem.files import write_json_atomic, write_text_atomic
from reference import jobs

USAGE = "usage: python -m reference JOB.json  (kinds: " + ", ".join(jobs.KINDS) + "; reference/jobs.py)"


def launched_rank() -> int:
    """This process's rank as mpirun announces it in the environment (Open MPI's, MPICH's), 0 alone:
    known before MPI starts, which is the slowest import of a job, so that a bad job is refused first."""
    for name in ("OMPI_COMM_WORLD_RANK", "PMI_RANK"):
        if os.environ.get(name, "").isdigit():
            return int(os.environ[name])
    return 0


MAX_JOB_BYTES = 1 << 20          # a job is a few lines of JSON
WATCH_SECONDS = 0.25


def _printer(stream):
    """print to stream; nothing once the stream's reader has gone (a campaign killed: the job then ends
    by watch_parent, not by a BrokenPipeError in the middle of a solve)."""
    def say(line):
        try:
            print(line, file=stream, flush=True)
        except BrokenPipeError:
            pass
    return say


def watch_parent(job_path: Path) -> None:
    """When the campaign that started this job has gone (kill -9 included: nothing of it can clean up),
    end the job within WATCH_SECONDS: remove its temporary job folder and kill this process's group, which
    is the job's own session (its mpirun and every rank). A daemon thread on every rank; nothing when the
    job was not started by a campaign."""
    import signal
    import threading
    import time
    parent = os.environ.get(jobs.PARENT_ENV, "")
    if not parent.isdigit():
        return
    pid = int(parent)

    def alive() -> bool:
        return jobs.running(pid)

    def end():
        folder = job_path.resolve().parent
        if folder.name.startswith(jobs.JOB_FOLDER_PREFIX):
            import shutil
            shutil.rmtree(folder, ignore_errors=True)
        os.killpg(os.getpgid(0), signal.SIGKILL)

    def watch():
        while alive():
            time.sleep(WATCH_SECONDS)
        end()
    if os.getppid() == pid:
        jobs.die_with_parent()
    threading.Thread(target=watch, name="watch-parent", daemon=True).start()
    # the job may end on its own first, once its campaign has gone: its output pipe broken, say
    import atexit
    atexit.register(lambda: None if alive() else end())


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    rank = launched_rank()
    try:
        if len(argv) != 1 or argv[0].startswith("-"):
            return _fail(rank, USAGE, 2)
        path = Path(argv[0])
        watch_parent(path)
        try:
            if path.is_file() and path.stat().st_size > MAX_JOB_BYTES:
                return _fail(rank, f"error: the job {path} has {path.stat().st_size} bytes; a job is a few lines "
                             f"of JSON, at most {MAX_JOB_BYTES} bytes", 2)
            raw = path.read_bytes()
        except OSError as err:
            return _fail(rank, f"error: cannot read the job {path}: {err.strerror or err}", 3)
        try:
            data = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError as err:
            return _fail(rank, f"error: the job {path} is not UTF-8 text (byte {err.start}: {err.reason})", 2)
        except ValueError as err:
            return _fail(rank, f"error: {path} is not valid JSON: {err}", 2)
        except RecursionError:
            return _fail(rank, f"error: {path} is nested too deeply to be a job (a job is one flat object)", 2)
        try:
            job = jobs.check(data, str(path))
            if job["output"] is not None and job["output"].is_dir():
                raise OSError(f"output {job['output']} is a folder")
            if job["output"] is not None:
                from problem.files import check_can_create
                check_can_create(job["output"])            # before any work: /etc/passwd/x.json, /proc/x
            from mpi4py import MPI
            rank = MPI.COMM_WORLD.rank
            stream = sys.stdout if job["output"] is not None else sys.stderr
            say = _printer(stream) if rank == 0 else (lambda line: None)
            result = jobs.run(job, say)
            if rank == 0:
                for line in summary(job, result):
                    say(line)
                write(job, result, say)
        except ProblemError as err:
            return _fail(rank, f"error: {err}", 2)
        except OSError as err:
            return _fail(rank, f"error: {err}", 3)
    except KeyboardInterrupt:
        return _fail(rank, "interrupted", 130)
    return 0


def _fail(rank: int, line: str, status: int) -> int:
    """One line on stderr (from rank 0), and the exit status."""
    if rank == 0:
        print(line, file=sys.stderr, flush=True)
    return status


def write(job: dict, result: dict, say) -> None:
    """The result's JSON to the job's output (or stdout); a dynamics job's w(t) also as CSV."""
    if job["kind"] == "dynamics" and job["csv"] is not None:
        write_csv(result, job["csv"])
        say(f"wrote {job['csv']}")
    if job["output"] is None:
        json.dump(result, sys.stdout, indent=1, sort_keys=True, default=float)
        print(flush=True)
    else:
        write_json_atomic(job["output"], result)
        say(f"wrote {job['output']}")


def write_csv(r: dict, path) -> None:
    """t, phi, w of a dynamics result as CSV, written atomically (problem/files.py)."""
    lines = [f"# 3D solid, level {r['level']} ({r['dofs']} dofs), support {r['support']}, "
             f"profile {r['profile']}, tip mass {r['tip_mass']:g} kg, dt = {r['dt']:g} s", "t,phi,w"]
    lines += [f"{t:.9g},{phi:.12g},{w:.12e}" for t, phi, w in zip(r["t"], r["phi"], r["w"])]
    write_text_atomic(path, "\n".join(lines) + "\n")


# --- The text tables -------------------------------------------------------------------------------

def summary(job: dict, r: dict) -> list[str]:
    """The lines that say what a result holds (mm, Hz, s)."""
    return SUMMARIES[job["kind"]](r)


def _static(r):
    lines = [f"tip deflection w (mm), level {r['level']}, supports {r['support']!r}: {r['dofs']} dofs, "
             f"{r['wall_time']:.1f} s on {r['ranks']} rank(s)",
             "unit cases (mm): " + ", ".join(f"{name} {1e3 * w:.6f}" for name, w in r["unit"].items()),
             f"{'phi':>5} {'m':>5} {'w':>11}"]
    lines += [f"{c['angle_deg']:5.0f} {c['tip_mass']:5.0f} {1e3 * c['w']:11.5f}" for c in r["deflections"]]
    lines += [f"{f['file']}: w = {1e3 * f['w']:.4f} mm, largest von Mises stress {f['von_mises_max'] / 1e6:.2f} MPa"
              for f in r.get("fields", {}).get("files", [])]
    return lines


def _convergence(r):
    """Each level, the extrapolated value, its order and the campaign level's error, the nonlinear gap."""
    levels, level, nonlinear = r["levels"], r["campaign_level"], r["nonlinear"]
    lines = [f"tip deflection w (mm), supports {r['support']!r}; campaign level {level!r}"]
    head = f"{'phi':>5} {'m':>5} " + " ".join(f"{name:>11}" for name in levels)
    head += f" {'extrap.':>11} {'p':>5} {'err(' + level + ')':>12}"
    if nonlinear:
        head += f" {'lin ' + nonlinear['level']:>13} {'nonlin':>11} {'NL gap':>8}"
    lines.append(head)
    for c in r["cases"]:
        row = f"{c['angle_deg']:5.0f} {c['tip_mass']:5.0f} " + " ".join(f"{1e3 * c['w'][lv]:11.5f}" for lv in levels)
        p = c["order"]
        err = c["error"].get(level, math.nan) if level in levels else math.nan
        err = math.nan if err is None else err
        row += f" {1e3 * c['extrapolated']:11.5f} {'-' if p is None else f'{p:.2f}':>5} {100 * err:11.4f}%"
        if nonlinear:
            wl, wn = c["linear_same_level"], c["nonlinear"]
            row += f" {1e3 * wl:13.5f} {1e3 * wn:11.5f} {100 * (wn - wl) / abs(wl):7.3f}%"
        lines.append(row)
    for run in r["runs"]:
        lines.append(f"level {run['level']}: {run['dofs']} dofs, {run['wall_time']:.1f} s on {run['ranks']} rank(s)")
    if nonlinear:
        lines.append(f"nonlinear ({nonlinear['level']}, stiff-arm): {nonlinear['wall_time']:.1f} s on "
                     f"{nonlinear['ranks']} rank(s); NL gap = (w_nonlinear - w_linear) / |w_linear|, "
                     "same level and supports")
    return lines


def _modal(r):
    return []                       # its progress lines gave each tip mass's frequencies


def _nonlinear(r):
    lines = [f"nonlinear solid, level {r['level']} ({r['dofs']} dofs, {r['support']}, half={r['half']}): "
             f"{r['wall_time']:.1f} s, set-up {r['set_up_seconds']:.1f} s"]
    for c in r["cases"]:
        if c["w"] is None:                      # a limit point (reference/nonlinear.py): a finding
            lines.append(f"  {c['angle_deg']:5g} deg {c['tip_mass']:4g} kg: limit point: {c['limit_point']}")
            continue
        line = (f"  {c['angle_deg']:5g} deg {c['tip_mass']:4g} kg: w = {1e3 * c['w']:.6f} mm, linear "
                f"{1e3 * c['w_linear']:.6f} mm, change {100 * (c['w'] - c['w_linear']) / abs(c['w_linear']):+.4f} %, "
                f"{c['iterations']} iterations, theta {c['theta']:.2e}, {c['seconds']:.1f} s")
        if c.get("w_check") is not None:
            line += f"; check moves w by {abs(c['w_check'] - c['w']) / abs(c['w']):.1e}"
        lines.append(line)
    return lines


def _dynamics(r):
    steps = len(r["t"]) - 1
    mean = sum(r["solves"]) / max(1, len(r["solves"]))
    return [f"{steps} steps: setup {r['setup_time']:.1f} s, loop {r['loop_time']:.1f} s "
            f"({1e3 * r['step_time']:.2f} ms/step, {mean:.3f} solves/step), total {r['wall_time']:.1f} s"]


def _picture(r):
    return [f"the displacement field of the 3D picture in {r['file']}: {r['dofs']} dofs, w = "
            f"{1e3 * r['tip_deflection']:.4f} mm"]


SUMMARIES = {"static": _static, "convergence": _convergence, "modal": _modal,
             "nonlinear": _nonlinear, "picture": _picture, "dynamics": _dynamics}
assert set(SUMMARIES) == set(jobs.KINDS)


if __name__ == "__main__":
    sys.exit(main())
