"""The dynamic part of a campaign: the luffing motion in ANCF-FFR and in the 3D solid, per stage.

Runs w(t) for every (N, tip mass, profile) with ancf.dynamics and, for the reference, with
reference.solid_dynamics on each listed level (the difference between two levels is reported as the
reference's uncertainty). Every run is one cached unit of work (verify/cache.py).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ancf import dynamics, luffing
from ancf.assembly import assemble
from ancf.problem import Boom, check_nodes

from . import dynamic_metrics
from .config import CampaignError, numbers
from .cache import source_digest

DYNAMIC_SOLID_CODE = ("reference/solid_dynamics.py", "reference/solid.py", "meshes", "ancf/problem.py",
                      "ancf/luffing.py")
RECORD_EVERY = 5          # store every 5th time level (5 ms at dt = 1 ms); metrics use the stored series


@dataclass(frozen=True)
class DynamicCampaign:
    node_counts: tuple
    tip_masses: tuple
    profiles: tuple
    dt: float
    t_end: float
    solid_levels: tuple
    judged_by: str
    compared_nodes: tuple
    uncertainty: dict | None = None   # one shorter run on a finer level: {level, profile, tip_mass, t_end}
    decomposition_nodes: tuple = ()   # verify/ancf_convergence.py: N of the decomposition study (() = off)
    decomposition_limit: int = 400    # the N that stands for the converged ANCF there


def load_dynamic(table: dict, source: str) -> DynamicCampaign | None:
    """The [dynamic] table of a campaign file, checked."""
    if not table:
        return None
    listed = lambda key, kind, default: numbers(table, key, source, kind, default, name=f"dynamic.{key}")
    nodes = listed("node_counts", int, [4, 10, 16, 22, 28])
    for n in nodes:
        try:
            check_nodes(n)
        except ValueError as err:
            raise CampaignError(f"{source}: dynamic.node_counts: {err}") from None
    profiles = tuple(table.get("profiles", ["paper"]))
    for p in profiles:
        if p not in luffing.PROFILES:
            raise CampaignError(f"{source}: dynamic.profiles: unknown profile {p!r}; known: {', '.join(luffing.PROFILES)}")
    dt, t_end = table.get("dt", 1e-3), table.get("t_end", 10.0)
    for key, value in (("dt", dt), ("t_end", t_end)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 or not math.isfinite(value):
            raise CampaignError(f"{source}: dynamic.{key} must be a positive number, got {value!r}")
    levels = tuple(table.get("solid_levels", []))
    from meshes.boom_mesh import LEVELS
    for level in levels:
        if level not in LEVELS:
            raise CampaignError(f"{source}: dynamic.solid_levels: unknown level {level!r}; levels are {', '.join(LEVELS)}")
    judged_by = table.get("judged_by", levels[-1] if levels else "")
    if levels and judged_by not in levels:
        raise CampaignError(f"{source}: dynamic.judged_by must be one of dynamic.solid_levels, got {judged_by!r}")
    compared = tuple(int(n) for n in table.get("compared_nodes", [n for n in nodes if n >= 22]))
    masses = listed("tip_masses", float, [0.0, 50.0])
    unc = table.get("uncertainty") or None
    if unc is not None:
        keys = {"level", "profile", "tip_mass", "t_end"}
        if not isinstance(unc, dict) or set(unc) != keys:
            raise CampaignError(f"{source}: dynamic.uncertainty must give exactly {', '.join(sorted(keys))}")
        if unc["level"] not in LEVELS or unc["profile"] not in profiles or unc["tip_mass"] not in masses \
                or not 0 < unc["t_end"] <= t_end or not levels:
            raise CampaignError(f"{source}: dynamic.uncertainty {unc} must name a level, one of the profiles and "
                        "tip masses of [dynamic], a t_end within it, and solid_levels must not be empty")
    from .ancf_convergence import load_settings
    decomposition_nodes, decomposition_limit = load_settings(table, source)
    return DynamicCampaign(node_counts=nodes, tip_masses=masses,
                           profiles=profiles, dt=float(dt), t_end=float(t_end), solid_levels=levels,
                           judged_by=judged_by, compared_nodes=compared, uncertainty=unc,
                           decomposition_nodes=decomposition_nodes, decomposition_limit=decomposition_limit)


def _series(t, w, phi=None):
    out = {"t": np.asarray(t)[::RECORD_EVERY].tolist(), "w": np.asarray(w)[::RECORD_EVERY].tolist()}
    if phi is not None:
        out["phi"] = np.asarray(phi)[::RECORD_EVERY].tolist()
    return out


def ancf_run(boom: Boom, n_nodes: int, profile: str, dt: float, t_end: float) -> dict:
    model = assemble(boom, n_nodes)
    result = dynamics.simulate(model, luffing.PROFILES[profile], dt=dt, t_end=t_end)
    modes = dynamics.natural_modes(model, 0.0, count=4)
    in_plane = [float(f) for f, share in zip(modes.frequencies, modes.in_plane_fraction) if share > 0.5]
    return {**_series(result.t, result.tip_deflection, result.phi), "seconds": result.seconds,
            "iterations_per_step": float(np.mean(result.iterations[1:])),
            "max_constraint_residual": float(np.max(result.constraint_residual)),
            "frequencies": [float(f) for f in modes.frequencies],
            "in_plane_fraction": [float(x) for x in modes.in_plane_fraction],
            "first_in_plane_frequency": in_plane[0] if in_plane else None}


def solid_run(boom: Boom, level: str, profile: str, dt: float, t_end: float, progress) -> dict:
    from reference import solid_dynamics
    result = solid_dynamics.simulate(boom, level, profile=profile, dt=dt, t_end=t_end, progress=progress)
    freqs = solid_dynamics.natural_frequencies(boom, level, count=4)
    in_plane = [f for f, kind in freqs if kind == "in-plane"]
    return {**_series(result.t, result.w), "seconds": result.wall_time, "dofs": result.dofs,
            "ranks": result.ranks, "level": level,
            "frequencies": [[float(f), kind] for f, kind in freqs],
            "first_in_plane_frequency": float(in_plane[0]) if in_plane else None}


def run_dynamic(d: DynamicCampaign, boom: Boom, runner, progress) -> dict:
    boom_inputs = dataclasses.asdict(boom)
    ancf_code = source_digest("ancf")
    runs = {"ancf": [], "solid": []}
    for profile in d.profiles:
        for m in d.tip_masses:
            b = boom.with_(tip_mass=m)
            for n in d.node_counts:
                inputs = {"boom": boom_inputs, "tip_mass": m, "n_nodes": n, "profile": profile,
                          "dt": d.dt, "t_end": d.t_end, "every": RECORD_EVERY}
                rec = runner(f"ANCF dynamics N={n:3d} m={m:g} kg {profile}", "ancf-dynamic", inputs, ancf_code,
                             lambda: ancf_run(b, n, profile, d.dt, d.t_end))
                runs["ancf"].append({"n_nodes": n, "tip_mass": m, "profile": profile, **rec})
            for level in d.solid_levels:
                inputs = {"boom": boom_inputs, "tip_mass": m, "level": level, "profile": profile,
                          "dt": d.dt, "t_end": d.t_end, "every": RECORD_EVERY}
                rec = runner(f"solid dynamics {level} m={m:g} kg {profile}", "solid-dynamic", inputs,
                             source_digest(*DYNAMIC_SOLID_CODE),
                             lambda: solid_run(b, level, profile, d.dt, d.t_end, progress))
                runs["solid"].append({"tip_mass": m, "profile": profile, **rec})
    if d.uncertainty:
        u = d.uncertainty
        inputs = {"boom": boom_inputs, "tip_mass": u["tip_mass"], "level": u["level"], "profile": u["profile"],
                  "dt": d.dt, "t_end": u["t_end"], "every": RECORD_EVERY}
        rec = runner(f"solid dynamics {u['level']} m={u['tip_mass']:g} kg {u['profile']} to {u['t_end']:g} s "
                     "(the reference's uncertainty)", "solid-dynamic", inputs, source_digest(*DYNAMIC_SOLID_CODE),
                     lambda: solid_run(boom.with_(tip_mass=u["tip_mass"]), u["level"], u["profile"], d.dt,
                                       u["t_end"], progress))
        runs["solid"].append({"tip_mass": u["tip_mass"], "profile": u["profile"], **rec})
    return {"campaign": dataclasses.asdict(d), "runs": runs}


def _reference(dyn: dict, m, profile):
    """The judged level's run of (mass, profile): the longest one, should a shorter one share its level."""
    runs = [r for r in dyn["runs"]["solid"] if r["tip_mass"] == m and r["profile"] == profile
            and r["level"] == dyn["campaign"]["judged_by"]]
    return max(runs, key=lambda r: r["t"][-1]) if runs else None


def comparison(dyn: dict) -> list[dict]:
    """Per (profile, mass, N, stage): the stage metrics against the reference level."""
    rows = []
    for run in dyn["runs"]["ancf"]:
        ref = _reference(dyn, run["tip_mass"], run["profile"])
        if ref is None:
            continue
        f_ref = ref["first_in_plane_frequency"]
        for s in dynamic_metrics.stage_metrics(run["t"], run["w"], ref["t"], ref["w"], f_ref):
            rows.append({"profile": run["profile"], "tip_mass": run["tip_mass"], "n_nodes": run["n_nodes"],
                         "model_frequency": run["first_in_plane_frequency"], "reference_frequency": f_ref, **s})
    return rows


def reference_uncertainty(dyn: dict) -> list[dict]:
    """Stage metrics of each other solid level against the judged one: the reference's uncertainty."""
    rows = []
    judged = dyn["campaign"]["judged_by"]
    for r in dyn["runs"]["solid"]:
        if r["level"] == judged:
            continue
        ref = _reference(dyn, r["tip_mass"], r["profile"])
        if ref is None:
            continue
        t_ref, w_ref = np.asarray(ref["t"]), np.asarray(ref["w"])
        upto = t_ref <= r["t"][-1] + 1e-12                   # a shorter run is compared over its horizon
        for s in dynamic_metrics.stage_metrics(r["t"], r["w"], t_ref[upto], w_ref[upto],
                                               ref["first_in_plane_frequency"]):
            rows.append({"profile": r["profile"], "tip_mass": r["tip_mass"], "level": r["level"],
                         "t_end": float(r["t"][-1]), **s})
    return rows
