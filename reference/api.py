"""The references' public API (README, "From Python"): the 3D solid and beam theory for a problem.boom.Boom.

- solve: any solid job (reference/jobs.py: its kind and keys, checked), run in this process;
- static_deflection: the solid's tip deflection w at one boom angle on one mesh level;
- luffing: the solid's w(t) in a luffing motion by modal superposition (reference/modal_response.py);
- beam_deflection: closed-form Euler-Bernoulli or Timoshenko (reference/beam_theory.py; numpy only).

The solid's functions import dolfinx in this process (a campaign runs the same jobs as `python -m reference
JOB.json` subprocesses instead, verify/solid_process.py); beam_deflection needs only numpy.
"""
from __future__ import annotations

import math

import numpy as np

from problem import checks
from problem import luffing as motions
from problem.boom import PAPER, Boom, boom_record, check_angle_deg

from . import beam_theory, jobs
from .modal_response import tip_history


def solve(job: dict, say=None) -> dict:
    """The result of one solid job (a dict as in a JOB.json file, "boom" a Boom or its fields), checked first
    (problem.boom.ProblemError naming a bad key); `say` takes its progress lines."""
    job = dict(job)
    if isinstance(job.get("boom"), Boom):
        job["boom"] = boom_record(job["boom"])
    return jobs.run(jobs.check(job, "job"), say or (lambda line: None))


def static_deflection(boom: Boom = PAPER, angle_deg: float = 0.0, level: str = "paper",
                      support: str = "rigid-arm") -> float:
    """The linear solid's tip deflection w (m) at the boom angle on one mesh level (meshes/boom_mesh.py LEVELS);
    the campaign extrapolates several levels instead (reference/convergence.py)."""
    result = solve({"kind": "static", "boom": boom, "level": level, "support": support,
                    "angles_deg": [check_angle_deg(angle_deg)], "tip_masses": [boom.tip_mass]})
    return result["deflections"][0]["w"]


def luffing(boom: Boom = PAPER, profile: str = "paper", t_end: float = 10.0, samples: int = 2001,
            level: str = "coarse", modes: int = 40, support: str = "rigid-arm") -> tuple[np.ndarray, np.ndarray]:
    """(t, w): the solid's tip deflection (m) at `samples` equal steps over (0, t_end) of the luffing motion
    `profile` from the static state at phi(0), by its first `modes` modes on one mesh level with the static
    correction for the rest (reference/modal_response.py; the campaign chooses the modes from the boom,
    docs/modal_truncation.md)."""
    checks.keyed("profile", lambda v: checks.one_of(v, motions.PROFILES, "profile"), profile)
    checks.keyed("samples", lambda v: checks.whole(v, 2), samples)
    t_end = motions.check_seconds("t_end", t_end)
    data = solve({"kind": "modal", "boom": boom, "level": level, "support": support,
                  "tip_masses": [boom.tip_mass], "modes": modes})
    t = np.linspace(0.0, t_end, samples)
    return t, tip_history(data["masses"][f"{boom.tip_mass:g}"], motions.PROFILES[profile], t)


def beam_deflection(boom: Boom = PAPER, angle_deg: float = 0.0, theory: str = "timoshenko") -> float:
    """Beam theory's tip deflection w (m): "euler-bernoulli" or "timoshenko" (nu of the boom, Cowper's k)."""
    return beam_theory.tip_deflection(boom, math.radians(check_angle_deg(angle_deg)), theory)
