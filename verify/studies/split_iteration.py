"""The paper's split iteration (section 2.5) against exact Newton: truncation error, iterations, time.

The paper's second conclusion: its low-order Taylor approximations lose little accuracy and save much
time. Measured here, statics and dynamics, against Newton on the same model (ancf.statics.static_newton,
ancf.dynamics with method "newton"), which solves eq. 37 and each eq. 62 to round-off:

* statics: for every case of the campaign, |w_split - w_newton| / |w_newton| (the truncation error)
  and the residuals of eqs. 37 and 30-36 that the truncation leaves; the same against N up to 400;
  iterations of eq. 56 and solver time for several p.
* dynamics: the luffing runs by both methods; max over t of |w_split - w_newton| relative to the
  swing of w_newton (max - min), the constraint residual, iterations per step and wall times.

Times are of the run that computed the record (the campaign caches it): figures, not assertions.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ancf import dynamics

from problem import luffing
from ancf.assembly import assemble
from problem.boom import boom_record, check_nodes
from problem.checks import masses, names, node_counts, numbers, positive
from ancf.split import check_p
from ancf.statics import split_iteration, static_newton

from ..cache import code_digest
from ..config import CampaignError, value
from ..page import Section, md_section_html

DEFAULTS = {"p_values": [0.0, 0.3, 0.6, 0.9], "node_counts": [4, 10, 16, 22, 28, 50, 100, 200, 400],
            "dynamic_nodes": 28, "dynamic_t_end": 10.0, "dynamic_dt": 1e-3,
            "dynamic_profiles": ["paper", "smoothed"], "dynamic_tip_masses": [0.0, 50.0]}


def load_study(table: dict, source: str) -> dict:
    """The [split_study] table of a campaign file, checked; missing keys take DEFAULTS."""
    unknown = sorted(set(table) - set(DEFAULTS))
    if unknown:
        raise CampaignError(f"{source}: unknown key(s) {', '.join(unknown)} in [split_study]; known: "
                            f"{', '.join(DEFAULTS)}")
    s = {**DEFAULTS, **table}
    setting = lambda key, check: value(s, key, source, check, name=f"[split_study] {key}")
    p_values = setting("p_values", numbers)
    try:
        p_values = [check_p(p) for p in p_values]
    except ValueError as err:
        raise CampaignError(f"{source}: [split_study] p_values: {err}") from None
    # the profiles may be none (no luffing runs) or repeat, as this table has always allowed
    profiles = setting("dynamic_profiles", lambda v: names(v, luffing.PROFILES, "profile", empty=True, unique=False))
    return {"p_values": p_values, "node_counts": list(setting("node_counts", node_counts)),
            "dynamic_nodes": setting("dynamic_nodes", check_nodes), "dynamic_t_end": setting("dynamic_t_end", positive),
            "dynamic_dt": setting("dynamic_dt", positive), "dynamic_profiles": list(profiles),
            "dynamic_tip_masses": list(setting("dynamic_tip_masses", masses))}


def _pair(model, phi, p=0.0) -> dict:
    a, b = static_newton(model, phi), split_iteration(model, phi, p=p)
    return {"truncation_error": abs(b.tip_deflection - a.tip_deflection) / abs(a.tip_deflection),
            "w_newton": a.tip_deflection, "w_split": b.tip_deflection,
            "force_residual": b.residual, "constraint_residual": b.constraint_residual,
            "split_iterations": b.iterations, "newton_iterations": a.iterations,
            "split_seconds": b.seconds, "newton_seconds": a.seconds}


def static_study(boom, node_counts, angles_deg, tip_masses, sweep_nodes, p_values) -> dict:
    """The campaign's cases, the N sweep (every angle and mass) and the p study (the campaign's cases)."""
    models = {(m, n): assemble(boom.with_(tip_mass=m), n) for m in tip_masses
              for n in sorted(set(node_counts) | set(sweep_nodes))}
    cases = [{"n_nodes": n, "angle_deg": a, "tip_mass": m, **_pair(models[m, n], math.radians(a))}
             for m in tip_masses for n in node_counts for a in angles_deg]
    sweep = []
    for n in sweep_nodes:
        pairs = [_pair(models[m, n], math.radians(a)) for m in tip_masses for a in angles_deg]
        sweep.append({"n_nodes": n, "max_truncation_error": max(r["truncation_error"] for r in pairs),
                      "max_constraint_residual": max(r["constraint_residual"] for r in pairs),
                      "max_force_residual": max(r["force_residual"] for r in pairs),
                      "max_deflection_over_length": max(abs(r["w_newton"]) for r in pairs) / boom.length})
    by_p = []
    for p in p_values:
        w, its, t0 = [], [], time.perf_counter()
        for m in tip_masses:
            for n in node_counts:
                for a in angles_deg:
                    s = split_iteration(models[m, n], math.radians(a), p=p)
                    w.append(s.tip_deflection)
                    its.append(s.iterations)
        by_p.append({"p": p, "seconds": time.perf_counter() - t0, "mean_iterations": float(np.mean(its)),
                     "max_iterations": int(max(its)), "w": w})
    t0 = time.perf_counter()
    for m in tip_masses:
        for n in node_counts:
            for a in angles_deg:
                static_newton(models[m, n], math.radians(a))
    newton_seconds = time.perf_counter() - t0
    w0 = np.array(by_p[0]["w"])
    for r in by_p:                    # the fixed point does not depend on p: same w to this spread
        r["max_relative_spread"] = float(np.max(np.abs(np.array(r.pop("w")) / w0 - 1)))
    return {"cases": cases, "sweep": sweep, "by_p": by_p, "newton_seconds": newton_seconds}


def dynamic_run(boom, n_nodes, profile, tip_mass, dt, t_end, p=0.0) -> dict:
    """One luffing run by Newton per step and by the paper's split iteration per step."""
    model = assemble(boom.with_(tip_mass=tip_mass), n_nodes)
    prof = luffing.PROFILES[profile]
    a = dynamics.simulate(model, prof, dt=dt, t_end=t_end, method="newton")
    b = dynamics.simulate(model, prof, dt=dt, t_end=t_end, method="split-iteration", p=p)
    swing = float(np.ptp(a.tip_deflection))
    diff = np.abs(b.tip_deflection - a.tip_deflection)
    return {"n_nodes": n_nodes, "profile": profile, "tip_mass": tip_mass, "dt": dt, "t_end": t_end,
            "swing": swing, "max_difference": float(diff.max()), "relative_to_swing": float(diff.max() / swing),
            "t_of_max": float(a.t[int(diff.argmax())]),
            "split_constraint_residual": float(b.constraint_residual.max()),
            "newton_iterations": float(a.iterations[1:].mean()), "split_iterations": float(b.iterations[1:].mean()),
            "newton_seconds": a.seconds, "split_seconds": b.seconds}


SIDE = "ancf"           # its units run beside the solid's thread
USES = ()   # the other studies whose results its judge and section need


SPLIT_STUDY_KEYS = ("p_values", "node_counts", "dynamic_nodes", "dynamic_t_end", "dynamic_dt", "dynamic_profiles",
                    "dynamic_tip_masses")
KEYS = {"split_study": SPLIT_STUDY_KEYS, "quick": tuple(f"split_study_{k}" for k in SPLIT_STUDY_KEYS)}


def load(data: dict, src: str, quick: bool, fields: dict) -> dict:
    """[split_study], with [quick]'s split_study_* keys over it in a quick run; None without the table."""
    if "split_study" not in data:
        return {"split_study": None}
    table = dict(data["split_study"])
    if quick:
        table.update({k[len("split_study_"):]: v for k, v in data.get("quick", {}).items()
                      if k.startswith("split_study_")})
    return {"split_study": load_study(table, src)}


def run(c, runner) -> dict:
    if not c.split_study:
        return {"split_study": None}
    return {"split_study": run_study(c.split_study, c, runner, boom_record(c.boom),
                                     code_digest("verify.studies.split_iteration"))}


def section(results: dict, verdict: dict, out) -> Section | None:
    if not results.get("split_study"):
        return None
    md = report_lines(results["split_study"])
    return Section(markdown=md, html=md_section_html(md))


def run_study(study: dict, campaign, runner, boom_inputs, code) -> dict:
    """The study's cached units of work: one static, one per dynamic run."""
    inputs = {"boom": boom_inputs, "cases": [campaign.node_counts, campaign.angles_deg, campaign.tip_masses],
              "sweep": study["node_counts"], "p_values": study["p_values"]}
    static = runner("split iteration against Newton, statics", "split-study-static", inputs, code,
                    lambda: static_study(campaign.boom, campaign.node_counts, campaign.angles_deg,
                                         campaign.tip_masses, study["node_counts"], study["p_values"]))
    runs = []
    for profile in study["dynamic_profiles"]:
        for m in study["dynamic_tip_masses"]:
            args = (study["dynamic_nodes"], profile, m, study["dynamic_dt"], study["dynamic_t_end"])
            inputs = {"boom": boom_inputs, "run": list(args)}
            runs.append(runner(f"split iteration against Newton, {profile} m={m:g} kg, {args[-1]:g} s",
                               "split-study-dynamic", inputs, code,
                               lambda: dynamic_run(campaign.boom, *args)))
    return {"static": static, "dynamic": runs, "settings": study}


def report_lines(study: dict) -> list[str]:
    """The report section 'The paper's split iteration against Newton' as markdown lines."""
    s, d = study["static"], study["dynamic"]
    worst = max(s["cases"], key=lambda r: r["truncation_error"])
    out = ["## The paper's split iteration against Newton", "",
           "The paper (section 2.5, conclusion 2) solves eq. 37 and each Newmark step (eq. 62) by a split "
           "iteration with Taylor truncations at the rigid configuration, and claims they lose little accuracy "
           "and save much time. Here its method as printed (ancf/split.py, p = 0) against exact Newton on the "
           "same model, which solves the equations to round-off. Truncation error = |w_split - w_Newton| / "
           "|w_Newton|; residuals are those the truncation leaves in eq. 37 (relative to the loads) and in "
           "eqs. 30-36 (m or m^2).", "",
           f"Statics, the campaign's {len(s['cases'])} cases: largest truncation error {worst['truncation_error']:.2e} "
           f"(N = {worst['n_nodes']}, {worst['angle_deg']:g} deg, {worst['tip_mass']:g} kg).", "",
           "| N | angle (deg) | tip mass (kg) | truncation error | eq. 37 residual | max abs C |",
           "|---|---|---|---|---|---|"]
    out += [f"| {r['n_nodes']} | {r['angle_deg']:g} | {r['tip_mass']:g} | {r['truncation_error']:.2e} | "
            f"{r['force_residual']:.1e} | {r['constraint_residual']:.1e} |" for r in s["cases"]]
    out += ["", "Against N (largest over the campaign's angles and masses):", "",
            "| N | truncation error | eq. 37 residual | max abs C | max abs w / L |", "|---|---|---|---|---|"]
    out += [f"| {r['n_nodes']} | {r['max_truncation_error']:.2e} | {r['max_force_residual']:.1e} | "
            f"{r['max_constraint_residual']:.1e} | {r['max_deflection_over_length']:.2e} |" for r in s["sweep"]]
    out += ["", f"Iterations of eq. 56 and solver time over the campaign's cases against p (Newton: "
            f"{1e3 * s['newton_seconds']:.1f} ms in all):", "",
            "| p | mean iterations | max iterations | seconds | max abs (w_p / w_0 - 1) |", "|---|---|---|---|---|"]
    out += [f"| {r['p']:g} | {r['mean_iterations']:.1f} | {r['max_iterations']} | {r['seconds']:.3f} | "
            f"{r['max_relative_spread']:.1e} |" for r in s["by_p"]]
    if d:
        out += ["", "Dynamics (each Newmark step by the paper's method against Newton per step): the largest "
                "difference in w over the run, relative to the swing max w - min w of the Newton run.", "",
                "| N | profile | tip mass (kg) | t_end (s) | max abs dw (mm) | / swing | at t (s) | max abs C | "
                "iterations/step split, Newton | wall s split | wall s Newton |",
                "|---|---|---|---|---|---|---|---|---|---|---|"]
        out += [f"| {r['n_nodes']} | {r['profile']} | {r['tip_mass']:g} | {r['t_end']:g} | "
                f"{1e3 * r['max_difference']:.2e} | {r['relative_to_swing']:.1e} | {r['t_of_max']:.3f} | "
                f"{r['split_constraint_residual']:.1e} | {r['split_iterations']:.2f}, {r['newton_iterations']:.2f} | "
                f"{r['split_seconds']:.2f} | {r['newton_seconds']:.2f} |" for r in d]
    return out
