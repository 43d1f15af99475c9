"""The dynamic part of a campaign: the luffing motion in ANCF-FFR and in the 3D solid, per stage.

ANCF-FFR: w(t) for every (N, tip mass, profile) with ancf.dynamics (Newmark, dt).

The reference: the 3D solid by modal superposition (reference/modal.py for the modes, one
subprocess per mesh level so that its memory is returned and it can run under `mpirun -n ranks`;
reference/modal_response.py for w(t), exact between the profile's breaks, impulses exact). The
judged reference is `reference_level` with 4 K modes (K = `modes`). Its own error is estimated per
stage, ingredient by ingredient, each from two resolutions:

    modes: 2 K against 4 K modes (same level),
    mesh:  `reference_level` against `check_level` (K modes on both),
    time:  the closed form against DOP853 at `check_rtol` (K modes, the judged level),

each as max |w_a - w_b| over the stage relative to the reference's swing (max w - min w over the
run); their sum is the estimate that [acceptance] reference_error_target judges. Every run is one
cached unit of work (verify/cache.py); the solid's subprocesses run beside the ANCF runs.
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ancf import dynamics, luffing
from ancf.assembly import assemble
from ancf.problem import Boom, check_nodes

from . import dynamic_metrics
from .config import CampaignError, numbers
from .cache import ROOT, source_digest

MODAL_CODE = ("reference/modal.py", "reference/supports.py", "reference/solid.py", "meshes", "ancf/problem.py")
RESPONSE_CODE = ("reference/modal_response.py", "ancf/luffing.py", "verify/dynamic.py")
RECORD_EVERY = 5          # store every 5th time level (5 ms at dt = 1 ms); metrics use the stored series
INGREDIENTS = ("modes", "mesh", "time")


@dataclass(frozen=True)
class DynamicCampaign:
    node_counts: tuple
    tip_masses: tuple
    profiles: tuple
    dt: float
    t_end: float
    compared_nodes: tuple
    reference_level: str = ""         # the judged modal reference ("" = no solid)
    check_level: str = ""             # the mesh ingredient of its error
    modes: int = 16                   # K: judged with 4 K, modes ingredient 2 K against 4 K
    check_rtol: float = 1e-9          # the time ingredient: DOP853 at this tolerance
    ranks: int = 1                    # MPI ranks of each solid subprocess
    decomposition_nodes: tuple = ()   # verify/ancf_convergence.py: N of the decomposition study (() = off)
    decomposition_limit: int = 400    # the N that stands for the converged ANCF there

    @property
    def judged_by(self) -> str:
        return self.reference_level


def load_dynamic(table: dict, source: str, ranks: int = 1) -> DynamicCampaign | None:
    """The [dynamic] table of a campaign file, checked."""
    if not table:
        return None
    from meshes.boom_mesh import LEVELS
    for old in ("solid_levels", "judged_by", "uncertainty"):
        if old in table:
            raise CampaignError(f"{source}: dynamic.{old} is gone: the dynamic reference is modal, set "
                                "reference_level, check_level and modes in [dynamic] (see verify/campaigns/paper.toml)")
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
    dt, t_end, rtol = table.get("dt", 1e-3), table.get("t_end", 10.0), table.get("check_rtol", 1e-9)
    for key, value in (("dt", dt), ("t_end", t_end), ("check_rtol", rtol)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 or not math.isfinite(value):
            raise CampaignError(f"{source}: dynamic.{key} must be a positive number, got {value!r}")
    level, check = table.get("reference_level", ""), table.get("check_level", "")
    for key, value in (("reference_level", level), ("check_level", check)):
        if value and value not in LEVELS:
            raise CampaignError(f"{source}: dynamic.{key}: unknown level {value!r}; levels are {', '.join(LEVELS)}")
    if check and not level:
        raise CampaignError(f"{source}: dynamic.check_level needs a dynamic.reference_level")
    if level and check == level:
        raise CampaignError(f"{source}: dynamic.check_level must differ from reference_level ({level!r}): "
                            "the mesh ingredient of the reference's error compares two levels")
    modes = table.get("modes", 16)
    if isinstance(modes, bool) or not isinstance(modes, int) or not 2 <= modes <= 200:
        raise CampaignError(f"{source}: dynamic.modes must be a whole number from 2 to 200 (K: the reference "
                            f"uses 4 K modes), got {modes!r}")
    compared = tuple(int(n) for n in table.get("compared_nodes", [n for n in nodes if n >= 22]))
    masses = listed("tip_masses", float, [0.0, 50.0])
    from .ancf_convergence import load_settings
    decomposition_nodes, decomposition_limit = load_settings(table, source)
    return DynamicCampaign(node_counts=nodes, tip_masses=masses, profiles=profiles, dt=float(dt),
                           t_end=float(t_end), compared_nodes=compared, reference_level=level,
                           check_level=check, modes=modes, check_rtol=float(rtol), ranks=ranks,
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


def modal_command(boom: Boom, level: str, masses, count: int, ranks: int, out: Path) -> list[str]:
    cmd = [sys.executable, "-m", "reference.modal", "--level", level, "--masses", ",".join(f"{m:g}" for m in masses),
           "--modes", str(count), "--boom", json.dumps(dataclasses.asdict(boom)), "--json", str(out)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
    return cmd


def modal_run(boom: Boom, level: str, masses, count: int, ranks: int, progress) -> dict:
    """The modal data of one level for every tip mass, computed in a subprocess (its memory returns)."""
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "modal.json"
        proc = subprocess.Popen(modal_command(boom, level, masses, count, ranks, out), cwd=ROOT, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        lines = []
        for line in proc.stdout:
            line = line.rstrip()
            if line.startswith("INFO:"):          # FFCx's compiler log
                continue
            lines.append(line)
            progress(f"      {line}")
        if proc.wait() != 0 or not out.is_file():
            raise RuntimeError(f"the modal solid of level {level!r} failed (exit {proc.returncode}): "
                               + " / ".join(lines[-3:]))
        record = json.loads(out.read_text())
    import resource
    record["peak_memory_bytes"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    return record


def _first_in_plane(data: dict) -> float | None:
    return next((f for f, s in zip(data["frequency_hz"], data["in_plane_share"]) if s > 0.5), None)


def _times(d: DynamicCampaign, profile: str) -> np.ndarray:
    parts = [np.zeros(1)]
    for a, b, count in luffing.time_levels(luffing.PROFILES[profile], d.t_end, d.dt):
        parts.append(a + (b - a) * np.arange(1, count + 1) / count)
    return np.concatenate(parts)


def reference_response(d: DynamicCampaign, judged: dict, check: dict | None, profile: str) -> dict:
    """The judged w(t) and its error ingredients for one (profile, tip mass); numpy only."""
    from reference.modal_response import tip_history
    prof = luffing.PROFILES[profile]
    t = _times(d, profile)
    K = judged["count"] // 4
    w = tip_history(judged, prof, t)                                   # 4 K modes
    pairs = {"modes": (f"{2 * K} against {4 * K} modes", tip_history(judged, prof, t, 2 * K), w)}
    w_K = tip_history(judged, prof, t, K)
    if check is not None:
        pairs["mesh"] = (f"{judged['level']} against {check['level']} level, {K} modes",
                         w_K, tip_history(check, prof, t, K))
    pairs["time"] = (f"closed form against DOP853 at rtol {d.check_rtol:g}, {K} modes", w_K,
                     tip_history(judged, prof, t, K, integrator="dop853", rtol=d.check_rtol))
    swing = float(w.max() - w.min())
    ingredients = []
    for name, (what, a, b) in pairs.items():
        for stage, start, end in dynamic_metrics.STAGES:
            m = dynamic_metrics.stage_mask(t, start, end)
            if m.sum() < 3:
                continue
            gap = float(np.max(np.abs(a[m] - b[m])))
            ingredients.append({"ingredient": name, "what": what, "stage": stage, "max_abs_error": gap,
                                "error_swing": gap / swing})
    return {**_series(t, w), "swing": swing, "ingredients": ingredients}


def run_dynamic(d: DynamicCampaign, boom: Boom, runner, progress) -> dict:
    boom_inputs = dataclasses.asdict(boom)
    ancf_code = source_digest("ancf")
    runs = {"ancf": [], "solid": []}
    modal = {}
    K = d.modes
    levels = [(d.reference_level, 4 * K)] + ([(d.check_level, K)] if d.check_level else [])
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool:
        futures = {}
        if d.reference_level:
            def solid_units():
                for level, count in levels:
                    inputs = {"boom": boom_inputs, "level": level, "masses": list(d.tip_masses), "count": count,
                              "support": "rigid-arm"}
                    modal[level] = runner(f"solid modes {level} ({count} modes, m = "
                                          f"{', '.join(f'{m:g}' for m in d.tip_masses)} kg)", "solid-modes",
                                          inputs, source_digest(*MODAL_CODE),
                                          lambda: modal_run(boom, level, d.tip_masses, count, d.ranks, progress))
            futures["solid"] = pool.submit(solid_units)
        for profile in d.profiles:                 # the ANCF runs on this core meanwhile
            for m in d.tip_masses:
                b = boom.with_(tip_mass=m)
                for n in d.node_counts:
                    inputs = {"boom": boom_inputs, "tip_mass": m, "n_nodes": n, "profile": profile,
                              "dt": d.dt, "t_end": d.t_end, "every": RECORD_EVERY}
                    rec = runner(f"ANCF dynamics N={n:3d} m={m:g} kg {profile}", "ancf-dynamic", inputs,
                                 ancf_code, lambda: ancf_run(b, n, profile, d.dt, d.t_end))
                    runs["ancf"].append({"n_nodes": n, "tip_mass": m, "profile": profile, **rec})
        from . import ancf_convergence
        study = ancf_convergence.run_study(d, boom, runner, progress)    # also beside the solid
        for f in futures.values():
            f.result()
    if d.reference_level:
        judged_level = modal[d.reference_level]
        for profile in d.profiles:
            for m in d.tip_masses:
                key = f"{m:g}"
                judged = judged_level["masses"][key]
                check = modal[d.check_level]["masses"][key] if d.check_level else None
                inputs = {"judged": judged_level["cache_key"], "check": modal.get(d.check_level, {}).get("cache_key"),
                          "tip_mass": m, "profile": profile, "dt": d.dt, "t_end": d.t_end,
                          "rtol": d.check_rtol, "every": RECORD_EVERY}
                rec = runner(f"solid modal response {d.reference_level} m={m:g} kg {profile}", "solid-response",
                             inputs, source_digest(*RESPONSE_CODE),
                             lambda: reference_response(d, judged, check, profile))
                runs["solid"].append({"tip_mass": m, "profile": profile, "level": d.reference_level,
                                      "modes": judged["count"], "dofs": judged["dofs"], "ranks": judged["ranks"],
                                      "first_in_plane_frequency": _first_in_plane(judged),
                                      "frequencies": [[f, "in-plane" if s > 0.5 else "out-of-plane"] for f, s in
                                                      zip(judged["frequency_hz"][:6], judged["in_plane_share"][:6])],
                                      **rec})
    return {"campaign": dataclasses.asdict(d) | {"judged_by": d.judged_by}, "runs": runs, "decomposition": study,
            "modal": {level: {k: v for k, v in rec.items() if k != "masses"} for level, rec in modal.items()}}


def _reference(dyn: dict, m, profile):
    """The judged reference run of (mass, profile)."""
    runs = [r for r in dyn["runs"]["solid"] if r["tip_mass"] == m and r["profile"] == profile]
    return runs[0] if runs else None


def comparison(dyn: dict) -> list[dict]:
    """Per (profile, mass, N, stage): the stage metrics against the reference."""
    rows = []
    for run in dyn["runs"]["ancf"]:
        ref = _reference(dyn, run["tip_mass"], run["profile"])
        if ref is None:
            continue
        f_ref = ref["first_in_plane_frequency"]
        for s in dynamic_metrics.stage_metrics(run["t"], run["w"], ref["t"], ref["w"], f_ref):
            rows.append({"profile": run["profile"], "tip_mass": run["tip_mass"], "n_nodes": run["n_nodes"],
                         "model_frequency": run["first_in_plane_frequency"], "reference_frequency": f_ref,
                         "max_error_swing": s["max_abs_error"] / ref["swing"], **s})
    return rows


def reference_error(dyn: dict) -> list[dict]:
    """Per (profile, mass, stage): the reference's own error, per ingredient and their sum (of the swing)."""
    rows = []
    for ref in dyn["runs"]["solid"]:
        stages = {}
        for r in ref["ingredients"]:
            stages.setdefault(r["stage"], {})[r["ingredient"]] = r
        for stage, parts in stages.items():
            rows.append({"profile": ref["profile"], "tip_mass": ref["tip_mass"], "stage": stage,
                         **{name: parts[name]["error_swing"] for name in parts},
                         "what": {name: parts[name]["what"] for name in parts},
                         "total": sum(p["error_swing"] for p in parts.values()), "swing": ref["swing"]})
    return rows


# The dynamic gate: the luffing motion of the gated N against the modal reference. Tolerances (the
# campaign's [acceptance] table may override them): the first in-plane frequency, the largest error of
# the starting stage (before phase accumulates) as a fraction of the swing, and the amplitude while luffing.
DYNAMIC_TOLERANCES = {"frequency": 0.005, "starting": 0.02, "luffing_amplitude": 0.02}


def dynamic_gate(rows: list[dict], n_nodes: int, tolerances: dict = DYNAMIC_TOLERANCES) -> tuple[bool, list[str]]:
    """(passed, what failed) of the dynamic criteria for N = n_nodes over every profile and mass."""
    failing = []
    for r in (r for r in rows if r["n_nodes"] == n_nodes):
        where = f"N={n_nodes} {r['profile']} m={r['tip_mass']:g} kg {r['stage']}"
        f, f_ref = r["model_frequency"], r["reference_frequency"]
        if r["stage"] == "starting":
            if f and f_ref and abs(f - f_ref) / f_ref >= tolerances["frequency"]:
                failing.append(f"{where}: first in-plane frequency {f:.4f} Hz against {f_ref:.4f} Hz "
                               f"({100 * (f - f_ref) / f_ref:+.2f} %, tolerance {100 * tolerances['frequency']:g} %)")
            if r["max_error_swing"] >= tolerances["starting"]:
                failing.append(f"{where}: max error {100 * r['max_error_swing']:.2f} % of the swing "
                               f"(tolerance {100 * tolerances['starting']:g} %)")
        if r["stage"] == "luffing" and abs(r["amplitude_error"]) >= tolerances["luffing_amplitude"]:
            failing.append(f"{where}: amplitude error {100 * r['amplitude_error']:+.2f} % "
                           f"(tolerance {100 * tolerances['luffing_amplitude']:g} %)")
    return not failing, failing
