"""The dynamic part of a campaign: the luffing motion in ANCF-FFR and in the 3D solid, per stage.

ANCF-FFR: w(t) for every (N, tip mass, profile) with ancf.dynamics (Newmark, dt).

The reference: the 3D solid by modal superposition (reference/modal.py for the modes, on the
symmetric half model, one subprocess per mesh level so that its memory is returned and it can run
under `mpirun -n ranks`; reference/modal_response.py for w(t), exact between the profile's breaks,
impulses exact). `levels` go from coarse to fine; the judged reference is the finest with 4 K modes,
the others have K. K comes from the boom (`modes = "auto"`, the default): the coarsest level's first
PROBE_MODES modes are the probe, and 4 K is the fewest modes whose truncation bound
(reference/modal_response.mode_bounds, docs/modal_truncation.md) is at most TRUNCATION_SHARE of the
reference's own-error target, for every tip mass and profile; a whole number `modes` sets K instead.
Its own error is estimated per stage, ingredient by ingredient:

    modes: the truncation bound of the judged 4 K modes: the probe's modes beyond them, and the rest
           extrapolated (reference/modal_response.truncation_bound),
    mesh:  the two finest levels, K modes on both: factor * max |w_fine - w_next| with the factor
           of reference/convergence.finest_error_bound (the grid convergence index, with the order
           observed in the first in-plane frequency over the three finest levels; 1 with two levels),
    time:  the closed form against DOP853 at `check_rtol` (K modes, the judged level),

each as a fraction of the reference's swing (max w - min w over the run); their sum is the estimate
that [acceptance] reference_error_target judges. Every run is one cached unit of work
(verify/cache.py); the solid's subprocesses run beside the ANCF runs.
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from meshes.boom_mesh import LEVELS, level_cells
from problem import luffing
from problem.boom import Boom, boom_record
from problem.checks import fraction, names, node_counts, numbers, positive, whole
from problem.checks import masses as masses_of
from reference import beam_theory
from reference.convergence import estimate, finest_error_bound

from .. import ancf_cases, dynamic_metrics, metrics, solid_process
from ..cache import code_digest
from ..config import CampaignError, element_names, value
from ..page import Figure, Section, figures_html, md_section_html, papers_figure
from ..rule import checks
from . import decomposition
from . import dynamics_page as page
from .decomposition import load_settings
from .dynamics_page import paper_figures

# The number of modes from the boom (module doc): the probe's modes on the coarsest level, the truncation's
# share of [acceptance] reference_error_target, and the range of K either way.
PROBE_MODES = 96
TRUNCATION_SHARE = 0.1
SWING_MODES = 24            # the probe's swing (the scale of the bound's target) from its first modes
MIN_K, MAX_K = 2, 200

RESPONSE_CODE = ("verify.studies.dynamics", "reference.modal_response")   # behind reference_response's records


@dataclass(frozen=True)
class DynamicCampaign:
    node_counts: tuple
    tip_masses: tuple
    profiles: tuple
    dt: float
    t_end: float
    compared_nodes: tuple
    levels: tuple = ()                # solid levels, coarse to fine; the finest is judged (() = no solid)
    modes: int | str = "auto"         # K (judged with 4 K), or "auto": from the boom (module doc)
    truncation_target: float = 1e-4   # "auto": the judged modes' truncation bound at most this of the swing
    check_rtol: float = 1e-9          # the time ingredient: DOP853 at this tolerance
    ranks: int = 1                    # MPI ranks of each solid subprocess
    launcher: str | None = None       # how they start ([reference] launcher; None: solid_process.default_launcher)
    decomposition_nodes: tuple = ()   # verify/studies/decomposition.py: N of the decomposition study (() = off)
    decomposition_limit: int = 400    # the N that stands for the converged ANCF there
    elements: tuple = ("paper",)      # the element formulations run; the first is judged by the dynamic row

    @property
    def judged_by(self) -> str:
        return self.levels[-1] if self.levels else ""


KEY = "dynamic"         # its part of the verdict: the dynamic gate row
SIDE = "ancf"           # its ANCF runs here, its modal solid in a thread of its own beside them
USES = ()   # the other studies whose results its judge and section need


DYNAMIC_KEYS = ("node_counts", "tip_masses", "profiles", "dt", "t_end", "compared_nodes", "levels", "modes",
                "check_rtol", "decomposition_nodes", "decomposition_limit", "elements",
                "solid_levels", "judged_by", "uncertainty")       # the last three refused with what to write
KEYS = {"dynamic": DYNAMIC_KEYS, "acceptance": ("dynamic",), "quick": tuple(f"dynamic_{k}" for k in DYNAMIC_KEYS)}


def load(data: dict, src: str, quick: bool, fields: dict) -> dict:
    """[dynamic], with [quick]'s dynamic_* keys over it in a quick run (its elements default to [static]'s),
    and [acceptance] dynamic, the dynamic gate's tolerances."""
    table = dict(data.get("dynamic", {}))
    if quick:
        table.update({k[len("dynamic_"):]: v for k, v in data.get("quick", {}).items() if k.startswith("dynamic_")})
    return {"dynamic": load_dynamic(table, src, ranks=fields["ranks"], launcher=fields["launcher"],
                                    elements=fields["elements"],
                                    reference_error_target=fields["reference_error_target"]),
            "dynamic_tolerances": _dynamic_tolerances(data.get("acceptance", {}), src)}


# The dynamic gate's tolerances when [acceptance] dynamic does not set them (judge says how
# each is measured): the first in-plane frequency, the starting stage's max error as a fraction
# of the swing (before phase accumulates), the luffing stage's amplitude.
DYNAMIC_TOLERANCES = {"frequency": 0.005, "starting": 0.02, "luffing_amplitude": 0.02}


def _dynamic_tolerances(acc: dict, src: str) -> dict:
    table = acc.get("dynamic", {})
    if not isinstance(table, dict) or set(table) - set(DYNAMIC_TOLERANCES):
        raise CampaignError(f"{src}: [acceptance] dynamic takes {', '.join(DYNAMIC_TOLERANCES)} (fractions), "
                            f"got {table!r}")
    out = DYNAMIC_TOLERANCES | table
    return {key: value(out, key, src, fraction, name=f"[acceptance] dynamic.{key}") for key in out}




def run(c, runner) -> dict:
    if not c.dynamic:
        return {"dynamic": None}
    started = time.time()
    dynamic = run_dynamic(c.dynamic, c.boom, runner, runner.progress)
    dynamic["wall_seconds"] = time.time() - started
    return {"dynamic": dynamic}


def load_dynamic(table: dict, source: str, ranks: int = 1, launcher: str | None = None, elements: tuple = ("paper",),
                 reference_error_target: float = 0.001) -> DynamicCampaign | None:
    """The [dynamic] table of a campaign file, checked; its elements default to [static] elements."""
    if not table:
        return None
    for old in ("solid_levels", "judged_by", "uncertainty"):
        if old in table:
            raise CampaignError(f"{source}: dynamic.{old} is not a setting: the dynamic reference is modal, set "
                                "levels (coarse to fine, the finest judged) and modes in [dynamic] "
                                "(see verify/campaigns/paper.toml)")
    setting = lambda key, check, default: value(table, key, source, check, default, f"dynamic.{key}")
    nodes = setting("node_counts", node_counts, [4, 10, 16, 22, 28])
    profiles = setting("profiles", lambda v: names(v, luffing.PROFILES, "profile"), ["paper"])
    dt, t_end = setting("dt", positive, 1e-3), setting("t_end", positive, 10.0)
    rtol = setting("check_rtol", positive, 1e-9)
    try:
        luffing.check_run(dt, t_end)                       # the limits of a run (problem/luffing.py)
    except ValueError as err:
        raise CampaignError(f"{source}: dynamic.{err}") from None
    levels = setting("levels", lambda v: names(v, LEVELS, "mesh level", empty=True, unique=False), [])
    cells = [level_cells(lv)[0] for lv in levels]
    if cells != sorted(set(cells)):
        raise CampaignError(f"{source}: dynamic.levels must go from coarse to fine without repeats, got {list(levels)}")
    modes = value(table, "modes", source, lambda v: v if v == "auto" else whole(v, MIN_K, MAX_K), "auto",
                  'dynamic.modes ("auto": from the boom, the default; or K, the reference using 4 K modes)')
    compared = setting("compared_nodes", lambda v: numbers(v, int, "node counts", empty=True),
                       [n for n in nodes if n >= 22])
    if any(n not in nodes for n in compared):
        raise CampaignError(f"{source}: dynamic.compared_nodes {list(compared)} must be among dynamic.node_counts "
                            f"{list(nodes)}")
    masses = setting("tip_masses", masses_of, [0.0, 50.0])
    decomposition_nodes, decomposition_limit = load_settings(table, source)
    run_elements = element_names(table, "elements", source, default=list(elements), name="dynamic.elements")
    if run_elements[0] != elements[0]:
        raise CampaignError(f"{source}: dynamic.elements must begin with the judged element {elements[0]!r} "
                            f"([static] elements' first), got {list(run_elements)}")
    return DynamicCampaign(node_counts=nodes, tip_masses=masses, profiles=profiles, dt=dt,
                           t_end=t_end, compared_nodes=compared, levels=levels,
                           modes=modes, truncation_target=TRUNCATION_SHARE * reference_error_target,
                           check_rtol=rtol, ranks=ranks, launcher=launcher,
                           decomposition_nodes=decomposition_nodes, decomposition_limit=decomposition_limit,
                           elements=run_elements)


def choose_modes(d: DynamicCampaign, probe: dict) -> dict:
    """K from the probe (the coarsest level's modal data, every tip mass; module doc), or d.modes when set.

    Per (tip mass, profile): the probe's swing, and the fewest modes n whose truncation bound is at most
    d.truncation_target of it; K = ceil(n / 4) over all of them, from MIN_K to the probe's count / 4."""
    from reference.modal_response import mode_bounds, tip_history, truncation_bound
    cases = []
    for profile in d.profiles:
        prof = luffing.PROFILES[profile]
        for m in d.tip_masses:
            data = probe["masses"][f"{m:g}"]
            bounds = mode_bounds(data, prof, d.t_end)
            w = tip_history(data, prof, _times(d, profile, max(d.dt, d.t_end / 2000)), min(SWING_MODES, probe["count"]))
            swing = float(w.max() - w.min())
            beyond = truncation_bound(bounds, bounds.size)[1]      # past the probe's last mode: the same for every n
            needed = next((n for n in range(1, bounds.size + 1)
                           if bounds[n:].sum() + (beyond or 0.0) <= d.truncation_target * swing), None)
            cases.append({"tip_mass": m, "profile": profile, "swing": swing, "needed": needed,
                          "beyond_probe": beyond, "bounds": bounds.tolist()})
    most = probe["count"] // 4
    if d.modes != "auto":
        K, rule = d.modes, "set"
    else:
        K = min(max(MIN_K, max(math.ceil((c["needed"] or probe["count"]) / 4) for c in cases)), most)
        rule = "auto"
    return {"rule": rule, "K": K, "judged_modes": 4 * K, "probe_level": probe["level"], "probe_modes": probe["count"],
            "target": d.truncation_target, "cases": cases,
            "reached": all(c["needed"] is not None and c["needed"] <= 4 * K for c in cases)}


def _times(d: DynamicCampaign, profile: str, dt: float | None = None) -> np.ndarray:
    parts = [np.zeros(1)]
    for a, b, count in luffing.time_levels(luffing.PROFILES[profile], d.t_end, dt or d.dt):
        parts.append(a + (b - a) * np.arange(1, count + 1) / count)
    return np.concatenate(parts)


def reference_response(d: DynamicCampaign, boom: Boom, records: list[dict], profile: str, K: int,
                       choice: dict) -> dict:
    """The judged w(t) and its error ingredients for one (profile, tip mass); numpy only.

    records: the modal data of d.levels for this tip mass, coarse to fine (the last judged with its first 4 K
    modes); choice: choose_modes' record, whose case of this (profile, tip mass) holds the probe's per-mode
    bounds behind the modes ingredient."""
    from reference.modal_response import tip_history, truncation_bound
    prof = luffing.PROFILES[profile]
    t = _times(d, profile)
    judged = records[-1]
    w = tip_history(judged, prof, t, 4 * K)
    w_K = tip_history(judged, prof, t, K)
    case = next(c for c in choice["cases"] if c["profile"] == profile and c["tip_mass"] == judged["tip_mass"])
    within, beyond = truncation_bound(np.asarray(case["bounds"]), 4 * K)
    swing = float(w.max() - w.min())
    gaps = {"modes": (f"the truncation bound of {4 * K} modes: the {choice['probe_level']} level's modes {4 * K + 1} "
                      f"to {choice['probe_modes']} ({within / swing:.1e} of the swing) and those beyond, extrapolated ("
                      + (f"{beyond / swing:.1e})" if beyond is not None else "not bounded: the bounds do not "
                         "decrease)"), within + (beyond or 0.0))}
    pairs = {}
    h = [1.0 / level_cells(r["level"], boom)[0] for r in records]
    freqs = [ancf_cases.first_in_plane(r["frequency_hz"], r["in_plane_share"]) for r in records]
    if len(records) > 1:
        factor, order = finest_error_bound(h, freqs)
        how = (f"{factor:.2f} x ({records[-2]['level']} against {judged['level']}), the grid convergence index "
               f"of order {order:.2f} observed in the first in-plane frequency over "
               f"{', '.join(r['level'] for r in records[-3:])}" if order is not None else
               f"{records[-2]['level']} against {judged['level']} (no observed order: the difference itself)")
        pairs["mesh"] = (how + f", {K} modes", factor, tip_history(records[-2], prof, t, K), w_K)
    pairs["time"] = (f"closed form against DOP853 at rtol {d.check_rtol:g}, {K} modes", 1.0, w_K,
                     tip_history(judged, prof, t, K, integrator="dop853", rtol=d.check_rtol))
    ingredients = []
    for stage, start, end in dynamic_metrics.STAGES:
        m = dynamic_metrics.stage_mask(t, start, end)
        if m.sum() < 3:
            continue
        for name, (what, gap) in gaps.items():             # the same bound in every stage: over the whole run
            ingredients.append({"ingredient": name, "what": what, "stage": stage, "max_abs_error": gap,
                                "error_swing": gap / swing})
        for name, (what, factor, a, b) in pairs.items():
            gap = factor * float(np.max(np.abs(a[m] - b[m])))
            ingredients.append({"ingredient": name, "what": what, "stage": stage, "max_abs_error": gap,
                                "error_swing": gap / swing})
    f_est = estimate(h, freqs) if len(records) > 1 and None not in freqs else None
    return {**ancf_cases.series(t, w), "swing": swing, "ingredients": ingredients,
            "level_frequencies": {r["level"]: f for r, f in zip(records, freqs)},
            # the judged first in-plane frequency's own error (reference/convergence.py, the one rule)
            "frequency_error": {"error": f_est.error, "rule": f_est.rule, "order": f_est.order} if f_est else None}


def _modal_unit(d: DynamicCampaign, boom: Boom, runner, progress, level: str, count: int) -> dict:
    inputs = {"boom": boom_record(boom), "level": level, "masses": list(d.tip_masses), "count": count,
              "support": "rigid-arm", "half": True}
    return runner(f"solid modes {level} ({count} modes, m = {', '.join(f'{m:g}' for m in d.tip_masses)} kg)",
                  "solid-modes", inputs, code_digest(*solid_process.MODAL_CODE),
                  lambda: solid_process.modal_units(boom, level, d.tip_masses, count,
                                                            solid_process.Launch(d.ranks, d.launcher), progress))


def run_dynamic(d: DynamicCampaign, boom: Boom, runner, progress) -> dict:
    runs = {"ancf": [], "solid": []}
    modal, choice = {}, {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool, solid_process.stop_all_on_error():
        futures = {}
        if d.levels:
            def solid_units():
                probe_level = d.levels[0]
                fixed = d.modes if d.modes != "auto" else 0
                # "auto" looks for 4 K among the probe's modes; a set K needs modes beyond its 4 K for the bound
                probe_count = PROBE_MODES if not fixed else min(PROBE_MODES, max(16 * fixed, 32))
                probe_count = max(probe_count, 4 * fixed if probe_level == d.judged_by else fixed)
                modal[probe_level] = _modal_unit(d, boom, runner, progress, probe_level, probe_count)
                inputs = {"probe": modal[probe_level]["cache_key"], "modes": d.modes, "target": d.truncation_target,
                          "profiles": list(d.profiles), "tip_masses": list(d.tip_masses), "t_end": d.t_end, "dt": d.dt}
                choice.update(runner(f"the number of modes, from the {probe_level} level's", "solid-modes-choice",
                                     inputs, code_digest(*RESPONSE_CODE),
                                     lambda: choose_modes(d, modal[probe_level])))
                K = choice["K"]
                progress(f"      {4 * K} modes judged ({choice['rule']}: K = {K}, from the {probe_level} level's "
                         f"{probe_count})")
                for level in reversed(d.levels[1:]):              # the judged (longest) first
                    modal[level] = _modal_unit(d, boom, runner, progress, level, 4 * K if level == d.judged_by else K)
            futures["solid"] = pool.submit(solid_units)
        for element in d.elements:                 # the ANCF runs on this core meanwhile
            for profile in d.profiles:
                for m in d.tip_masses:
                    for n in d.node_counts:
                        keep = element == d.elements[0] and ancf_cases.keeps_shape(n, d.dt, d)
                        rec = ancf_cases.dynamic_unit(runner, boom.with_(tip_mass=m), n, profile, d.dt, d.t_end,
                                                      keep_shape=keep, element=element)
                        runs["ancf"].append({"n_nodes": n, "tip_mass": m, "profile": profile, **rec})
        study = decomposition.run_study(d, boom, runner, progress)    # also beside the solid
        for f in futures.values():
            f.result()
    if d.levels:
        K = choice["K"]
        for profile in d.profiles:
            for m in d.tip_masses:
                key = f"{m:g}"
                records = [modal[lv]["masses"][key] for lv in d.levels]
                inputs = {"modal": [modal[lv]["cache_key"] for lv in d.levels], "choice": choice["cache_key"],
                          "K": K, "tip_mass": m, "profile": profile, "dt": d.dt, "t_end": d.t_end,
                          "rtol": d.check_rtol}
                rec = runner(f"solid modal response {d.judged_by} m={m:g} kg {profile}", "solid-response",
                             inputs, code_digest(*RESPONSE_CODE),
                             lambda: reference_response(d, boom, records, profile, K, choice))
                judged = records[-1]
                runs["solid"].append({"tip_mass": m, "profile": profile, "level": d.judged_by,
                                      "modes": 4 * K, "dofs": judged["dofs"], "ranks": judged["ranks"],
                                      "first_in_plane_frequency": ancf_cases.first_in_plane(
                                          judged["frequency_hz"], judged["in_plane_share"]),
                                      "frequencies": [[f, "in-plane" if s > 0.5 else "out-of-plane"] for f, s in
                                                      zip(judged["frequency_hz"][:6], judged["in_plane_share"][:6])],
                                      "cutoff_hz": judged["frequency_hz"][4 * K - 1], **rec})
    runs["beam"] = [{"theory": theory, "tip_mass": m, "frequencies": list(f),
                     "first_in_plane_frequency": float(f[0])}
                    for m in d.tip_masses for theory in beam_theory.THEORIES
                    for f in [beam_theory.natural_frequencies(boom.with_(tip_mass=m), theory)]]
    return {"campaign": dataclasses.asdict(d) | {"judged_by": d.judged_by}, "runs": runs, "decomposition": study,
            "modes": choice or None,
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
        for s in dynamic_metrics.stage_metrics(run["t"], run["w"], ref["t"], ref["w"], f_ref, swing=ref["swing"]):
            rows.append({"profile": run["profile"], "tip_mass": run["tip_mass"], "n_nodes": run["n_nodes"],
                         "element": run.get("element", "paper"), "model_frequency": run["first_in_plane_frequency"],
                         "reference_frequency": f_ref, **s})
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


# --- Judge -----------------------------------------------------------------------------------------

def judge(results: dict) -> dict | None:
    """The luffing motion of N = gated_nodes against the modal reference; None without one:
    first in-plane frequency |f - f_ref| / f_ref + error(f_ref) < frequency; starting stage max |w - w_ref|
    / swing + reference error / swing < starting; luffing stage amplitude |A - A_ref| / A_ref + reference
    error / A_ref < luffing_amplitude; the tolerances of [acceptance] dynamic."""
    dyn = results.get("dynamic")
    if not dyn or not dyn["runs"]["solid"]:
        return None
    c = results["campaign"]
    tol, n = c["dynamic_tolerances"], c["gated_nodes"]
    judged = metrics.judged_element(results)
    rows = [r for r in comparison(dyn) if r["element"] == judged]
    own = reference_error(dyn)
    own_by = {(r["profile"], r["tip_mass"], r["stage"]): r["total"] for r in own}
    f_own = {(r["profile"], r["tip_mass"]): (r.get("frequency_error") or {}).get("error")
             for r in dyn["runs"]["solid"]}
    items = []
    for r in (r for r in rows if r["n_nodes"] == n):
        key, where = (r["profile"], r["tip_mass"]), f"N={n} {r['profile']} m={r['tip_mass']:g} kg"
        ref_own = own_by.get((*key, r["stage"]))
        if r["stage"] == "starting":
            f, f_ref = r["model_frequency"], r["reference_frequency"]
            measured = abs(f - f_ref) / f_ref if f and f_ref else math.nan
            items.append((where, "frequency", f"first in-plane frequency {f or math.nan:.4f} Hz against "
                          f"{f_ref or math.nan:.4f} Hz", measured, f_own.get(key), tol["frequency"]))
            items.append((where, "starting", "starting stage, max error of the swing", r["max_error_swing"], ref_own,
                          tol["starting"]))
        if r["stage"] == "luffing":
            amp_own = (ref_own * r["swing_ref"] / r["amplitude_ref"] if ref_own is not None and r["amplitude_ref"]
                       else None)
            items.append((where, "luffing_amplitude", "luffing stage amplitude", abs(r["amplitude_error"]), amp_own,
                          tol["luffing_amplitude"]))
    out, failing = checks(items)
    if not items:
        failing.append(f"N={n}: no dynamic run of the gated N against the reference (dynamic.node_counts)")
    notes = []
    over = [r for r in own if r["total"] >= c["reference_error_target"]]
    if over:
        worst = max(over, key=lambda r: r["total"])
        notes.append(f"The dynamic reference's own error is above its target {100 * c['reference_error_target']:g} % "
                     f"of the swing in {len(over)} of {len(own)} stages (at most {100 * worst['total']:.3f} %: "
                     f"{worst['profile']} profile, {worst['tip_mass']:g} kg, {worst['stage']}).")
    return {"tolerances": tol, "gated_nodes": n, "rows": rows, "reference_error": own, "checks": out,
            "notes": notes, "passed": not failing, "failing": failing}


def headline(part: dict) -> str:
    return "the luffing motion within its tolerances"


# --- Section ---------------------------------------------------------------------------------------

def section(results: dict, verdict: dict, out) -> Section | None:
    """w(t) by stage against the reference, the gate's table, the frequencies, the reference's own error,
    the figures and the animation, then the ANCF decomposition."""
    dyn = results.get("dynamic")
    if not dyn:
        return None
    c, part = results["campaign"], verdict.get("dynamic")
    rows, own = (part["rows"], part["reference_error"]) if part else ([], [])
    figures = []
    d = dyn["campaign"]
    for profile in d["profiles"]:
        for m in d["tip_masses"]:
            for window, suffix in ((None, ""), ("stages", "_stages")):
                data = page.figure_dynamic_history(dyn, profile, m, window=window)
                if data:
                    figures.append(Figure(f"dynamic_{profile}_m{m:g}{suffix}.png", data,
                                          _caption(c, profile, m, window == "stages")))
    animation = page.figure_animation(dyn, c["boom"], c["gated_nodes"])
    if animation:
        figures.append(Figure("luffing_animation.gif", animation[0], animation[1], animation[2]))
    facts = []
    if part:
        tol = part["tolerances"]
        facts.append(f"Dynamic gate, N = {c['gated_nodes']} against the modal 3D reference: "
                     + ("PASS" if part["passed"] else "FAIL (" + "; ".join(part["failing"]) + ")")
                     + f" (first in-plane frequency within {100 * tol['frequency']:g} %, starting stage within "
                     f"{100 * tol['starting']:g} % of the swing, "
                     f"luffing amplitude within {100 * tol['luffing_amplitude']:g} %, "
                     "each with the reference's own error added).")
    if own:
        worst = max(own, key=lambda r: r["total"])
        facts.append(f"The dynamic reference's own estimated error: at most {100 * worst['total']:.3f} % of the swing "
                     f"({worst['profile']} profile, {worst['tip_mass']:g} kg, {worst['stage']}; target "
                     f"{100 * c['reference_error_target']:g} %).")
    md = ["## Dynamics: the luffing motion", "", page.DYNAMIC_TEXT, ""]
    if dyn.get("modes"):
        md += [modes_line(dyn), ""]
    md += (page.dynamic_acceptance_table(part["checks"]) if part else []) + [""] + page.frequency_table(dyn)
    md += ["", f"Per stage against the 3D solid ({d['judged_by']} level, modal):", ""]
    md += page.dynamic_table(rows, d["compared_nodes"]) if rows else ["No dynamic 3D reference was run in this "
                                                                       "campaign."]
    if own:
        md += ["", "### The dynamic reference's own error", "", page.REFERENCE_ERROR_TEXT, ""]
        md += page.reference_error_table(own, c["reference_error_target"])
    html = md_section_html(md) + ("<h3>Dynamic figures</h3>" + figures_html(figures) if figures else "")
    if dyn.get("decomposition"):
        more = decomposition.report_lines(decomposition.decomposition(dyn["decomposition"], dyn["runs"]["solid"]),
                                          dyn["decomposition"])
        md += [""] + more
        html += md_section_html(more)
    return Section(markdown=md, html=html, figures=figures, facts=facts)


def modes_line(dyn: dict) -> str:
    """How many modes the reference used and why (choose_modes), with the cut-off and the truncation bound."""
    ch, solid = dyn["modes"], dyn["runs"]["solid"]
    cutoff = max((r.get("cutoff_hz") or 0.0 for r in solid), default=0.0)
    how = (f"from the boom: the fewest whose truncation bound (docs/modal_truncation.md) is at most "
           f"{TRUNCATION_SHARE:g} x the reference's own-error target of the swing in every case, by the "
           f"{ch['probe_level']} level's first {ch['probe_modes']} modes" if ch["rule"] == "auto"
           else "set by dynamic.modes (K), an override")
    line = (f"Modes: the reference superposes its first {ch['judged_modes']} modes, up to {cutoff:.0f} Hz, with the "
            f"static correction of the rest ({how}).")
    if not ch["reached"]:
        short = [c for c in ch["cases"] if c["needed"] is None or c["needed"] > ch["judged_modes"]]
        line += (f" In {len(short)} of {len(ch['cases'])} cases the bound stays above that with these modes; "
                 "its figure is the modes ingredient of the reference's own error below.")
    return line


def _caption(c: dict, profile: str, m: float, stages: bool) -> str:
    figs = paper_figures(profile, m)
    if figs:
        label = f"Figs. {figs['stages'][0]}-{figs['stages'][-1]}" if stages else f"Fig. {figs['overview']}"
        ref = papers_figure(c, label)
    else:
        ref = ("no paper figure: the smoothed profile is this project's second case" if profile != "paper"
               else "no paper figure for this tip mass")
    return f"w(t), {profile} profile, m = {m:g} kg" + (", by stage" if stages else ", the whole run") + f" ({ref})"
