"""The solid's jobs: one schema for every run of the 3D reference, and their dispatch.

A job is a JSON object (`python -m reference JOB.json`, reference/__main__.py; the campaign's
subprocesses, verify/solid_process.py):

    {"kind": KIND, "boom": {Boom fields}, "output": "result.json", ...the kind's own keys...}

"boom" is the one way of giving the boom (problem.boom.Boom's fields; those left out keep the
paper's values; default the paper's boom), "output" the file the result's JSON is written to
(atomically; without it, stdout). KINDS lists every kind with its keys and their defaults. `check`
refuses an unknown kind or key and a bad value with one line naming it (ProblemError), without
importing dolfinx; `run` runs a checked job and returns its result, plain JSON-ready data.
"""
from __future__ import annotations

import ctypes
import math
import os
import signal
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from meshes.boom_mesh import LEVELS, WALL_CELLS, check_level_size, level_cells
from problem import luffing
from problem.boom import PAPER_ANGLES_DEG, PAPER_TIP_MASSES, ProblemError, boom_from_dict, boom_record, check_angle_deg
from problem.checks import (angles, flag, inside, keyed, mass, masses, names, nearest, one_of, optional, path, positive,
                            short_list, whole)
from problem.files import atomic_path
from reference import SUPPORTS
from reference.cache import cached, to_json
from reference.convergence import estimate, level_estimate
from reference.versions import imported_versions

COMMON = ("kind", "boom", "output")


# A job started by a campaign (verify/solid_process.py run_job): the campaign's pid in the environment and
# the prefix of its temporary folder, by which the job ends with the campaign (reference/__main__.py).
PARENT_ENV = "BOOMCHECK_PARENT_PID"
JOB_FOLDER_PREFIX = "boomcheck-job-"


def running(pid: int) -> bool:
    """Whether the process `pid` still runs (one of another user's counts as running)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def die_with_parent() -> None:
    """Linux's PR_SET_PDEATHSIG: the kernel kills this process the moment the one that started it ends (a
    kill -9 of the campaign included), even while a long call into dolfinx, PETSc or VTK holds the GIL and a
    watching thread cannot run (under load that took more than 2 s). A job folder is then left to the next
    campaign, which removes it before its first solid job (verify/solid_process.remove_stale_job_folders)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)     # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):                                               # not Linux: the watcher only
        pass


# The sizes a job may ask for, checked before any work (each named in its refusal with its range).
MAX_CASES = 64            # entries of a list of angles, tip masses or field cases, none repeated
MAX_WALL_CELLS = 16       # a box's cells through each wall (2 by default, 4 in the campaign's wall check)
MAX_MODES = 400
MAX_LOAD_STEPS = 256
MAX_FREQUENCIES = 50


# The values' checks not in problem/checks.py: each returns the value as the runner takes it, or raises ProblemError.
_level = lambda value: one_of(value, LEVELS, "mesh level")
_levels = lambda value: list(names(value, LEVELS, "mesh level", unique=False))      # the order check says repeats
_support = lambda value: one_of(value, SUPPORTS, "support")
_profile = lambda value: one_of(value, luffing.PROFILES, "profile")
_angles = lambda value: list(angles(value, MAX_CASES))
_masses = lambda value: list(masses(value, MAX_CASES))
_newton_tolerance = lambda value: inside(value, 0.0, 1e-3, "a Newton tolerance")


def _field_cases(value) -> list:
    """[angle_deg, tip_mass] pairs for ParaView (empty: none), without repeats."""
    if value == []:
        return []
    if not isinstance(value, list) or any(not isinstance(c, list) or len(c) != 2 for c in value):
        raise ProblemError(f"must be a list of [angle_deg, tip_mass] pairs (empty: none), got {value!r}"[:300])
    return [(check_angle_deg(a), mass(m)) for a, m in short_list(value, "[angle_deg, tip_mass] pairs", MAX_CASES)]


def _whole(least: int, most: int):
    return lambda value: whole(value, least, most)


@dataclass(frozen=True)
class Kind:
    """One kind of job: what it computes and its keys, each (default, check)."""
    what: str
    keys: dict


PAPER_ANGLES, PAPER_MASSES = list(PAPER_ANGLES_DEG), list(PAPER_TIP_MASSES)
KINDS = {
    "static": Kind("w of the five unit load cases of one level and of the static cases combined from them "
                   "(reference/solid.py); the campaign's static unit. With field_cases, also the displacement "
                   "and von Mises stress of those [angle_deg, tip_mass] cases for ParaView, from the same unit "
                   "solutions, written into directory (reference/fields.py)",
                   {"level": ("paper", _level), "support": ("rigid-arm", _support),
                    "angles_deg": (PAPER_ANGLES, _angles), "tip_masses": (PAPER_MASSES, _masses),
                    "wall_cells": (WALL_CELLS, _whole(1, MAX_WALL_CELLS)),       # a box's cells through each wall
                    "field_cases": ([], _field_cases), "directory": (None, optional(path))}),
    "convergence": Kind("the static cases on several levels, their Richardson value and each level's error "
                        "(reference/convergence.py), and the stiff-arm nonlinear solid on one level beside its "
                        "linear one; results kept in reports/cache/solid (reference/cache.py)",
                        {"levels": (list(LEVELS), _levels), "level": ("paper", _level),
                         "support": ("rigid-arm", _support), "nonlinear_level": ("coarse", optional(_level)),
                         "angles_deg": (PAPER_ANGLES, _angles), "tip_masses": (PAPER_MASSES, _masses),
                         "cache": (True, flag)}),
    "modal": Kind("the modes and modal data of one level for each tip mass (reference/modal.py)",
                  {"level": ("coarse", _level), "support": ("rigid-arm", _support),
                   "tip_masses": ([0.0], _masses), "modes": (20, _whole(1, MAX_MODES))}),
    "nonlinear": Kind("the geometrically nonlinear solid of one level, every case (reference/nonlinear.py)",
                      {"level": ("coarse", _level), "angles_deg": (PAPER_ANGLES, _angles),
                       "tip_masses": (PAPER_MASSES, _masses), "load_steps": (1, _whole(1, MAX_LOAD_STEPS)),
                       "tol": (1e-10, _newton_tolerance),     # reference/nonlinear.py TOLERANCE
                       "check": (False, flag)}),
    "picture": Kind("the displacement field of one static case on the whole section (rigid-arm supports) for the "
                    "campaign's 3D picture (verify/studies/picture.py), written into directory as picture.npz",
                    {"level": ("coarse", _level), "angle_deg": (30.0, check_angle_deg), "tip_mass": (0.0, mass),
                     "directory": (".", path)}),
    "dynamics": Kind("the luffing motion of the solid by Newmark, w(t) (reference/solid_dynamics.py)",
                     {"level": ("coarse", _level), "support": ("rigid-arm", _support),
                      "profile": ("paper", _profile), "dt": (1e-3, positive), "t_end": (10.0, positive),
                      "frequencies": (0, _whole(0, MAX_FREQUENCIES)), "csv": (None, optional(path))}),
}


def valid_keys(kind: str) -> tuple[str, ...]:
    return COMMON + tuple(KINDS[kind].keys)


def check(job, source: str = "job") -> dict:
    """The job with every key of its kind, each checked (defaults filled in), "boom" a Boom, "output" a
    Path or None; a ProblemError of one line naming the key for anything else."""
    if not isinstance(job, dict):
        raise ProblemError(f"{source}: a job is a JSON object with a \"kind\", got {type(job).__name__}")
    kinds = ", ".join(KINDS)
    if "kind" not in job:
        raise ProblemError(f"{source}: the job has no \"kind\"; valid kinds are {kinds}")
    try:
        kind = one_of(job["kind"], KINDS, "kind")
    except ProblemError as err:
        raise ProblemError(f"{source}: {err}") from None
    valid = valid_keys(kind)
    for key in job:
        if key not in valid:
            raise ProblemError(f"{source}: unknown key {key!r} in a {kind!r} job{_near(key, valid)}; "
                               f"valid keys are {', '.join(valid)}")
    boom = job.get("boom", {})
    if not isinstance(boom, dict):
        raise ProblemError(f"{source}: boom must be an object of problem.boom.Boom fields, got {boom!r}")
    out = {"kind": kind, "boom": boom_from_dict(boom, source=f"{source}: boom")}
    for key, (default, check_value) in KINDS[kind].keys.items():
        out[key] = keyed(f"{source}: {key}", check_value, job.get(key, default))
    out["output"] = keyed(f"{source}: output", optional(path), job.get("output"))
    if kind == "static" and out["field_cases"] and out["directory"] is None:
        raise ProblemError(f"{source}: field_cases needs a directory to write the fields into")
    if kind == "dynamics":
        try:
            luffing.check_run(out["dt"], out["t_end"])        # the limits of a run (problem/luffing.py)
        except ValueError as err:
            raise ProblemError(f"{source}: {err}") from None
    levels = [out[key] for key in ("level", "nonlinear_level") if out.get(key)] + list(out.get("levels", []))
    for level in dict.fromkeys(levels):
        try:
            check_level_size(level, out["boom"], out.get("wall_cells"))
        except ProblemError as err:
            raise ProblemError(f"{source}: {err}") from None
    if kind == "convergence":
        h = [1.0 / level_cells(level, out["boom"])[0] for level in out["levels"]]
        if h != sorted(h, reverse=True) or len(set(h)) < len(h):
            raise ProblemError(f"{source}: levels must go from coarse to fine without repeats, "
                               f"got {', '.join(out['levels'])}")
    return out


def _near(name, valid) -> str:
    near = nearest(name, valid)
    return f" (did you mean {near!r}?)" if near else ""


# --- The runners: a checked job -> its result (plain data) --------------------------------------------

def run(job: dict, say=lambda text: None) -> dict:
    """The result of a checked job (`check`); `say` takes its progress lines."""
    return RUNNERS[job["kind"]](job, say)


def _static(job, say):
    from reference import solid
    units = solid.unit_solutions(job["boom"], job["level"], job["support"], job["wall_cells"])
    r = solid.static_tip_deflections(job["boom"], job["level"], job["angles_deg"], job["tip_masses"], job["support"],
                                     job["wall_cells"], units)
    out = {**to_json(r), "versions": imported_versions()}
    if job["field_cases"]:
        from reference import fields
        n = len(job["field_cases"])
        say(f"ParaView fields of {n} case{'s' if n != 1 else ''} from the unit solutions")
        out["fields"] = fields.write_fields(units, job["field_cases"], job["directory"])
    return out


def _convergence(job, say):
    from reference import solid
    boom, angles, masses = job["boom"], job["angles_deg"], job["tip_masses"]

    def through_cache(kind, key, compute):
        return cached(kind, boom, key, compute) if job["cache"] else compute()

    def linear(level, support):
        key = {"level": level, "angles": angles, "masses": masses, "support": support}
        return through_cache("linear", key,
                             lambda: solid.static_tip_deflections(boom, level, angles, masses, support))

    levels = job["levels"]
    runs = [linear(level, job["support"]) for level in levels]
    h = [1.0 / level_cells(level, boom)[0] for level in levels]
    nonlinear = linear_stiff = None
    if job["nonlinear_level"] is not None:
        level = job["nonlinear_level"]
        nonlinear = through_cache("nonlinear", {"level": level, "angles": angles, "masses": masses},
                                  lambda: solid.nonlinear_tip_deflections(boom, level, angles, masses))
        linear_stiff = linear(level, "stiff-arm")
    cases = []
    for case in runs[0].deflections:
        f = [r.deflections[case] for r in runs]
        est = estimate(h, f)
        error = [level_estimate(h, f, i).error for i in range(len(levels))]
        cases.append({"angle_deg": case[0], "tip_mass": case[1], "w": dict(zip(levels, f)),
                      "extrapolated": est.value, "order": est.order,
                      "error": {lv: None if math.isnan(e) else e for lv, e in zip(levels, error)},
                      **({"nonlinear": nonlinear[case], "linear_same_level": linear_stiff[case]}
                         if nonlinear else {})})
    return {"boom": boom_record(boom), "campaign_level": job["level"], "levels": levels,
            "support": job["support"], "cases": cases, "runs": [to_json(r) for r in runs],
            "versions": imported_versions(), "nonlinear": to_json(nonlinear) if nonlinear else None}


def _modal(job, say):
    from reference import modal
    return modal.modal_records(job["boom"], job["level"], job["tip_masses"], job["modes"], job["support"],
                               progress=say)


def _nonlinear(job, say):
    from reference import nonlinear
    out = nonlinear.tip_deflections(job["boom"], job["level"], job["angles_deg"], job["tip_masses"],
                                    job["load_steps"], job["tol"], job["check"])
    return {"boom": boom_record(job["boom"]), **out}


def _picture(job, say):
    """(topology, cell types, points in the boom frame, nodal displacements) of one case in directory/picture.npz,
    and its tip deflection w."""

    from reference import fenicsx
    from reference.solid import StaticSolver, case_load
    b = job["boom"].with_(tip_mass=job["tip_mass"])
    solver = StaticSolver(b, job["level"], "rigid-arm", half=False)    # the picture shows the whole section
    u = solver.solid.solve(solver.solid.load_vector(case_load(b, math.radians(job["angle_deg"]), job["tip_mass"])))
    topology, cell_types, points = fenicsx.vtk_mesh(solver.model.V)
    path = Path(job["directory"]) / "picture.npz"
    with atomic_path(path, keep_suffix=True) as tmp:
        np.savez(tmp, topology=topology, cell_types=cell_types, points=points, u=u.x.array.reshape(-1, 3))
    return {"file": path.name, "tip_deflection": solver.model.tip_deflection(u), "dofs": solver.model.dofs}


def _dynamics(job, say):
    from reference import solid_dynamics
    from reference.modal import natural_modes
    boom, level, support = job["boom"], job["level"], job["support"]
    model = solid_dynamics.DynamicSolid(boom, level, support)
    modes = []
    if job["frequencies"]:
        for f, kind, share in natural_modes(boom, level, job["frequencies"], support):
            modes.append({"frequency_hz": f, "kind": kind, "in_plane_share": share})
            say(f"{f:10.5f} Hz  {kind:12s}  in-plane kinetic energy share {share:.3f}")
    say(f"solid dynamics: level {level} ({model.dofs} dofs, {model.comm.size} rank(s)), support {support}, "
        f"profile {job['profile']}, tip mass {boom.tip_mass:g} kg, dt = {job['dt']:g} s, "
        f"t_end = {job['t_end']:g} s")
    r = solid_dynamics.simulate(boom, level, job["profile"], job["dt"], job["t_end"], support, progress=say,
                                model=model)
    return {"level": r.level, "support": r.support, "profile": r.profile, "tip_mass": r.tip_mass, "dt": r.dt,
            "t_end": job["t_end"], "dofs": r.dofs, "ranks": r.ranks, "wall_time": r.wall_time,
            "setup_time": r.setup_time, "loop_time": r.loop_time, "step_time": r.step_time,
            "solves": r.solves.tolist(), "modes": modes,
            "t": r.t.tolist(), "phi": r.phi.tolist(), "w": r.w.tolist()}


RUNNERS = {"static": _static, "convergence": _convergence, "modal": _modal,
           "nonlinear": _nonlinear, "picture": _picture, "dynamics": _dynamics}
