"""The ANCF side of the dynamic gap, decomposed: spatial (N) and temporal (dt) parts, phase and model.

A part of the dynamics study (verify/studies/dynamics.py runs it and puts its section in the report):

    from verify.studies import decomposition
    study = decomposition.run_study(c.dynamic, c.boom, runner, progress)   # cached units; {} if off
    rows = decomposition.decomposition(study, reference_runs)            # solid records, see below
    md += decomposition.report_lines(rows, study)

From the shell, against reference records in a JSON file (a list of such dicts):

    python -m verify decomposition --reference-json refs.json [--campaign FILE] [--cache DIR] [--rows-json rows.json]

`reference_runs`: records shaped like the solid records of verify/studies/dynamics.py, dicts with "tip_mass",
"profile", "t", "w" and "first_in_plane_frequency" (the judged level's runs, or a stand-in). The
campaign's [dynamic] table sets `decomposition_nodes` (paper.toml: [22, 28, 100, 200]; absent or []
the study is off, as [quick] does with dynamic_decomposition_nodes = []) and `decomposition_limit` (400): the
N that stands for the converged ANCF.

What is run, per profile and tip mass of [dynamic], to its t_end: ancf.dynamics.simulate for every
N of decomposition_nodes and for the limit at the campaign's dt, and at dt / FINE_FACTOR (dt / 4) for
the N of TEMPORAL_NODES that are in decomposition_nodes (28 and 200), not every N at both steps: a
10 s run at dt / 4 costs several times one at dt (N = 400 the most). The trapezoidal rule's relative period
error, (omega dt)^2 / 12, is negligible for the first mode at dt = 1 ms and does not depend on N; the
temporal part comes from the higher modes the impulses excite, and the two N show how it varies
with N. The limit runs at dt only. Every run is one cached unit, the same record as the dynamic
campaign's (verify/ancf_cases.dynamic_unit): a run both need is run once.

Per (profile, mass, N, stage), `decomposition` gives (verify/dynamic_metrics.stage_metrics, every
error relative to the reference's swing, max w_ref - min w_ref over its run):

* gap: N at dt against the reference (max error; error after the best time shift, `aligned`);
* spatial part: N against the limit at the same dt;
* temporal part: N at dt against N at dt / 4 (where run);
* the first in-plane frequency of N (ancf.modes.natural_modes' problem at phi = 0, by sparse
  shift-invert in verify/ancf_cases.sparse_modes, in-plane share > 0.5),
  its error against the reference's, and the post-braking amplitude error that this frequency error
  alone predicts (verify/post_braking: A = 2 a |H| |sin(pi f T)|, a ~ 1 / f), beside the measured one.
"""
from __future__ import annotations


import numpy as np

from problem.boom import check_nodes
from problem.checks import node_counts

from .. import ancf_cases, dynamic_metrics, post_braking
from ..config import CampaignError, value
from ..page import fmt, percent

DEFAULT_NODES = (22, 28, 100, 200)
DEFAULT_LIMIT = 400
TEMPORAL_NODES = (28, 200)      # N run at dt / FINE_FACTOR as well (the module docstring says why)
FINE_FACTOR = 4
PAPER_CLAIM = "are almost completely aligned"   # the paper on its 22- and 28-node dynamic results


def load_settings(table: dict, source: str) -> tuple[tuple, int]:
    """decomposition_nodes and decomposition_limit of a [dynamic] table, checked. Without the key
    the study is off (opt-in: a campaign file names its N, as verify/campaigns/paper.toml does)."""
    nodes = value(table, "decomposition_nodes", source, lambda v: node_counts(v, empty=True, unique=False), [],
                  "dynamic.decomposition_nodes")
    limit = value(table, "decomposition_limit", source, check_nodes, DEFAULT_LIMIT, "dynamic.decomposition_limit")
    if nodes and limit <= max(nodes):
        raise CampaignError(f"{source}: dynamic.decomposition_limit = {limit} must exceed every "
                            f"decomposition_nodes entry, got {list(nodes)}")
    return nodes, limit


def planned_runs(nodes, limit, dt, temporal_nodes=TEMPORAL_NODES, fine_factor=FINE_FACTOR):
    """(N, dt) of the study: every N and the limit at dt, the temporal N at dt / fine_factor."""
    runs = [(n, dt) for n in tuple(nodes) + (limit,)]
    return runs + [(n, dt / fine_factor) for n in nodes if n in temporal_nodes]


def run_study(d, boom, runner, progress=print, temporal_nodes=TEMPORAL_NODES,
              fine_factor=FINE_FACTOR) -> dict:
    """All runs of the decomposition for a verify.studies.dynamics.DynamicCampaign d; {} when the study is off.

    d needs profiles, tip_masses, dt, t_end and decomposition_nodes / decomposition_limit (defaults
    DEFAULT_NODES, DEFAULT_LIMIT where d lacks them)."""
    nodes = tuple(getattr(d, "decomposition_nodes", DEFAULT_NODES))
    limit = int(getattr(d, "decomposition_limit", DEFAULT_LIMIT))
    if not nodes:
        return {}
    plan = planned_runs(nodes, limit, d.dt, temporal_nodes, fine_factor)
    runs = []
    for profile in d.profiles:
        for m in d.tip_masses:
            for n, dt in plan:
                rec = ancf_cases.dynamic_unit(runner, boom.with_(tip_mass=m), n, profile, dt, d.t_end,
                                              keep_shape=ancf_cases.keeps_shape(n, dt, d))
                runs.append({"n_nodes": n, "tip_mass": m, "profile": profile, "dt": dt, **rec})
    return {"settings": {"nodes": list(nodes), "limit": limit, "dt": d.dt, "fine_dt": d.dt / fine_factor,
                         "temporal_nodes": [n for n in nodes if n in temporal_nodes], "t_end": d.t_end,
                         "profiles": list(d.profiles), "tip_masses": list(d.tip_masses)},
            "runs": runs}


def _pick(runs, **keys):
    hits = [r for r in runs if all(r[k] == v for k, v in keys.items())]
    return max(hits, key=lambda r: r["t"][-1]) if hits else None


def _stages(a, b, f_ref, swing, on_own_times=False, f_model=None):
    """stage_metrics of run a against run b, by stage name (over b's horizon).

    on_own_times: compare at a's recorded times (b interpolated there), not at b's: for b a run at a
    finer step, whose records include a's times, so that no interpolation of a enters the error."""
    if on_own_times:
        ta = np.asarray(a["t"])
        ta = ta[ta <= b["t"][-1] + 1e-12]
        b = {"t": ta, "w": np.interp(ta, b["t"], b["w"])}
    rows = dynamic_metrics.stage_metrics(a["t"], a["w"], b["t"], b["w"], f_ref, swing=swing,
                                         model_frequency=f_model)
    return {r["stage"]: r for r in rows}


def predicted_amplitude_error(f: float, f_ref: float, profile: str) -> float:
    """(A(f) - A(f_ref)) / A(f_ref) of the post-braking amplitude from the frequency alone, with
    a ~ 1 / f (a frequency moved through the stiffness), verify/post_braking."""
    t_r = post_braking.profile_ramp(profile)
    ratio = post_braking.amplitude_factor(f, t_r=t_r) / post_braking.amplitude_factor(f_ref, t_r=t_r)
    return ratio * f_ref / f - 1.0


def decomposition(ancf_runs, reference_runs) -> list[dict]:
    """Rows per (profile, mass, N, stage), N over the study's nodes and its limit; see the module doc.

    ancf_runs: run_study's dict (or its "runs" list); reference_runs: solid-shaped records."""
    settings = ancf_runs.get("settings", {}) if isinstance(ancf_runs, dict) else {}
    runs = ancf_runs.get("runs", []) if isinstance(ancf_runs, dict) else list(ancf_runs)
    if not runs:
        return []
    dt = settings.get("dt", max(r["dt"] for r in runs))
    limit = settings.get("limit", max(r["n_nodes"] for r in runs))
    rows = []
    for ref in reference_runs:
        profile, m = ref["profile"], ref["tip_mass"]
        if ref is not _pick(reference_runs, profile=profile, tip_mass=m):
            continue                                   # the longest reference of (profile, mass) only
        f_ref = ref["first_in_plane_frequency"]
        swing = float(np.ptp(ref["w"]))
        lim = _pick(runs, profile=profile, tip_mass=m, n_nodes=limit, dt=dt)
        nodes = sorted({r["n_nodes"] for r in runs if r["profile"] == profile and r["tip_mass"] == m})
        for n in nodes:
            run = _pick(runs, profile=profile, tip_mass=m, n_nodes=n, dt=dt)
            if run is None:
                continue
            fine = [r for r in runs if r["profile"] == profile and r["tip_mass"] == m and r["n_nodes"] == n
                    and r["dt"] < dt]
            fine = min(fine, key=lambda r: r["dt"]) if fine else None
            f = run["first_in_plane_frequency"]
            gap = _stages(run, ref, f_ref, swing, f_model=f)
            spatial = (_stages(run, lim, lim["first_in_plane_frequency"], swing, f_model=f)
                       if lim is not None and n != limit else {})
            temporal = _stages(run, fine, f_ref, swing, on_own_times=True) if fine is not None else {}
            for stage, g in gap.items():
                s, tm = spatial.get(stage), temporal.get(stage)
                rows.append({
                    "profile": profile, "tip_mass": m, "n_nodes": n, "stage": stage,
                    "start": g["start"], "end": g["end"], "dt": dt, "fine_dt": fine["dt"] if fine else None,
                    "swing_ref": swing, "amplitude_ref": g["amplitude_ref"],
                    "gap_swing": g["max_error_swing"], "gap_aligned_swing": g["aligned_error_swing"],
                    "gap_scaled_swing": g["scaled_error_swing"],
                    "gap_stage": g["max_error"], "gap_aligned_stage": g["aligned_error"],
                    "amplitude_error": g["amplitude_error"], "phase_lag_deg": g["phase_lag_deg"],
                    "aligned_shift_s": g["aligned_shift_s"],
                    "spatial_swing": s["max_error_swing"] if s else None,
                    "spatial_aligned_swing": s["aligned_error_swing"] if s else None,
                    "spatial_scaled_swing": s["scaled_error_swing"] if s else None,
                    "temporal_swing": tm["max_error_swing"] if tm else None,
                    "temporal_aligned_swing": tm["aligned_error_swing"] if tm else None,
                    "frequency": f, "frequency_ref": f_ref,
                    "frequency_limit": lim["first_in_plane_frequency"] if lim else None,
                    "frequency_error": (f - f_ref) / f_ref if f and f_ref else None,
                    "predicted_amplitude_error": predicted_amplitude_error(f, f_ref, profile)
                    if f and f_ref else None,
                    "sensitivity": post_braking.stiffness_sensitivity(f_ref, t_r=post_braking.profile_ramp(profile))
                    if f_ref else None,
                    "seconds": run["seconds"], "fine_seconds": fine["seconds"] if fine else None,
                })
    return rows


def _table(rows) -> list[str]:
    head = ("| N | f₁ (Hz) | f₁ − f_ref (%) | stage | gap max (% swing) | gap aligned (% swing) | "
            "gap, time scaled by f_ref / f₁ (% swing) | "
            "amplitude error (%) | phase lag (deg) | spatial, N vs limit (% swing) | spatial aligned (% swing) "
            "| temporal, dt vs dt/4 (% swing) | predicted post-braking amplitude error from f₁ (%) |")
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        steady = r["stage"] == "steady"
        lag = r["phase_lag_deg"]
        out.append(f"| {r['n_nodes']} | {r['frequency']:.5f} | {percent(r['frequency_error'], '.3f')} | {r['stage']} "
                   f"| {percent(r['gap_swing'], '.2f')} | {percent(r['gap_aligned_swing'], '.2f')} "
                   f"| {percent(r['gap_scaled_swing'], '.2f')} "
                   f"| {percent(r['amplitude_error'], '.1f')} "
                   f"| {fmt(lag, '.1f')} | {percent(r['spatial_swing'], '.2f')} "
                   f"| {percent(r['spatial_aligned_swing'], '.2f')} | {percent(r['temporal_swing'], '.2f')} "
                   f"| {percent(r['predicted_amplitude_error'], '.1f') if steady else ''} |")
    return out


def _stage_list(stages, keys):
    return ", ".join(f"{st} " + " / ".join(percent(r[k], '.1f') for k in keys) for st, r in stages.items())


def _temporal_note(by_n, settings) -> str:
    """What the largest N run at dt / 4 says of the temporal part after braking."""
    ns = [n for n in settings.get("temporal_nodes", []) if n in by_n and "steady" in by_n[n]]
    if not ns:
        return ""
    r = by_n[max(ns)]["steady"]
    return (f", against a temporal part (N = {max(ns)}, dt against dt / {FINE_FACTOR}) of "
            f"{percent(r['temporal_swing'], '.2f')} % of the swing")


def _text(rows, settings) -> list[str]:
    """The paragraph under a (profile, mass) table, computed from its rows."""
    by_n = {}
    for r in rows:
        by_n.setdefault(r["n_nodes"], {})[r["stage"]] = r
    limit = settings.get("limit", max(by_n))
    first = rows[0]
    f_ref, sens = first["frequency_ref"], first["sensitivity"]
    text = []
    paper_ns = [n for n in (22, 28) if n in by_n]
    if paper_ns:
        text.append(f"The paper says the 22- and 28-node results \"{PAPER_CLAIM}\" with the reference; per stage we "
                    "measure the max gap in % of the swing / after the best time shift / with time scaled by "
                    "the frequency ratio: " + "; ".join(
                        f"N = {n}: " + _stage_list(by_n[n], ("gap_swing", "gap_aligned_swing", "gap_scaled_swing"))
                        for n in paper_ns) + ".")
        n = paper_ns[-1]
        steady = by_n[n].get("steady")
        if steady and steady["predicted_amplitude_error"] is not None:
            measured, predicted = steady["amplitude_error"], steady["predicted_amplitude_error"]
            if abs(measured) < 0.05 and abs(predicted) < 0.05:
                kind = "both small"
            elif abs(measured - predicted) <= 0.3 * abs(measured):
                kind = "phase: its f₁ error explains it"
            else:
                kind = "not only phase: its f₁ error does not explain it"
            text.append(f"Its steady-stage gap of {percent(steady['gap_swing'], '.1f')} % of the swing has a spatial "
                        "part of "
                        f"{percent(steady['spatial_swing'], '.1f')} % (against N = {limit}) and a temporal part of "
                        f"{percent(steady['temporal_swing'], '.1f')} %; its f₁ is "
                        f"{percent(steady['frequency_error'], '.3f')} % off the "
                        "reference's, which predicts a post-braking amplitude error of "
                        f"{percent(predicted, '.1f')} % against "
                        f"the {percent(measured, '.1f')} % measured: {kind}.")
    if limit in by_n:
        lim = by_n[limit]
        st = lim.get("steady")
        any_stage = next(iter(lim.values()))
        text.append(f"The converged ANCF (N = {limit}) has f₁ = {any_stage['frequency']:.5f} Hz, "
                    f"{percent(any_stage['frequency_error'], '.3f')} % from the reference's "
                    f"{'–' if f_ref is None else f'{f_ref:.5f}'} Hz"
                    + (f"; its post-braking gap is {percent(st['gap_swing'], '.2f')} % of the swing, "
                                      f"{percent(st['gap_stage'], '.1f')} % of the post-braking amplitude "
                                      f"({percent(st['gap_aligned_stage'], '.1f')} % once the phase is aligned)"
                                      + _temporal_note(by_n, settings) if st else "") + ".")
    if sens is not None and f_ref:
        text.append(f"Sensitivity: d ln A / d ln f₁ = {sens:.1f} for the post-braking amplitude A "
                    "at the reference's f₁ "
                    f"(f₁ T = {f_ref * post_braking.T_BRAKE:.3f}, T = {post_braking.T_BRAKE:g} s), "
                    "so a 0.3 % frequency "
                    f"error alone moves A by about {abs(sens) * 0.3:.0f} %; a steady-stage amplitude error near the "
                    "predicted column is phase, the rest is model.")
    return [" ".join(text)]


def report_lines(rows, study=None) -> list[str]:
    """Markdown: per profile and tip mass a table (units in the headers) and the text."""
    if not rows:
        return ["The ANCF decomposition study was not run in this campaign (no decomposition_nodes or no reference)."]
    settings = (study or {}).get("settings", {})
    md = ["## The ANCF side, decomposed", "",
          f"Gap to the reference split into the spatial part (N against N = {settings.get('limit', '?')} at the "
          f"same dt = {settings.get('dt', rows[0]['dt']):g} s) and the temporal part (dt against dt / "
          f"{FINE_FACTOR}, run for N = {', '.join(str(n) for n in settings.get('temporal_nodes', [])) or '–'} only; "
          f"N = {settings.get('limit', '?')} at dt only, to keep the study near a minute). Errors are max |Δw| over "
          "the stage relative to the reference's swing (max w − min w over the run); \"aligned\" is the same after "
          "the best time shift (within half a period); \"time scaled\" compares w(t f_ref / f₁) with the reference, "
          "which aligns the vibration started at t = 0 over a whole stage (starting, luffing); after braking two "
          "vibrations started 5 s apart are superposed and no one shift or scaling aligns both, so there the "
          "amplitude error and the predicted column say what the frequency does. The predicted column is the "
          "post-braking amplitude error "
          "that the f₁ error alone causes (verify/post_braking.py).", ""]
    groups = {}
    for r in rows:
        groups.setdefault((r["profile"], r["tip_mass"]), []).append(r)
    for (profile, m), group in groups.items():
        md += [f"### {profile} profile, tip mass {m:g} kg (swing {1e3 * group[0]['swing_ref']:.2f} mm)", ""]
        md += _table(group) + [""] + _text(group, settings) + [""]
    return md
