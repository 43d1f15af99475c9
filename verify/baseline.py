"""The regression baseline: the campaign's numbers, committed, held against every new run.

    python -m verify baseline            compare the quick campaign with verify/baseline/paper-quick.json
    python -m verify baseline --write    (re)write that file after an intended change

The snapshot holds every ANCF static tip deflection, each solid level's unit load responses (from
which every static solid case follows linearly), and w(t) samples of one short ANCF luffing run.
A difference beyond the tolerances names the quantity and by how much it moved.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from ancf import dynamics
from ancf.assembly import assemble
from problem import luffing
from problem.files import write_json_atomic

from .cache import ROOT
from .campaign import DEFAULT_CAMPAIGN, load_campaign, run_campaign
from .metrics import judged_element
from .verdict import evaluate

BASELINE = ROOT / "verify" / "baseline" / "paper-quick.json"
# Tolerances: ANCF is deterministic numpy/scipy (differences are round-off, ~1e-12); the solid goes
# through MUMPS, whose pivoting may differ slightly between builds and rank counts (~1e-9).
RTOL = {"ancf": 1e-8, "ancf_elements": 1e-8, "solid": 1e-6, "ancf_dynamic": 1e-6}
DYNAMIC_CASE = {"n_nodes": 28, "tip_mass": 0.0, "profile": "paper", "dt": 1e-3, "t_end": 1.0}


def dynamic_samples(boom) -> dict:
    """w at every 0.05 s of a 1 s ANCF luffing run (N = 28, paper profile): about 1 s of CPU."""
    d = DYNAMIC_CASE
    r = dynamics.simulate(assemble(boom.with_(tip_mass=d["tip_mass"]), d["n_nodes"]),
                          luffing.PROFILES[d["profile"]], dt=d["dt"], t_end=d["t_end"])
    every = int(round(0.05 / d["dt"]))
    return {f"t={t:.2f}": float(w) for t, w in zip(r.t[::every], r.tip_deflection[::every])}


def snapshot(results: dict, verdict: dict, boom) -> dict:
    """The numbers held against the baseline: the judged ANCF w of every case (from the verdict's rows),
    that of every other element formulation, the solid's unit responses, an ANCF luffing history."""
    judged = judged_element(results)
    return {
        "ancf": {f"N={r['n_nodes']} phi={r['angle_deg']:g} m={r['tip_mass']:g}": r["w_ancf"]
                 for r in verdict["static"]["rows"]},
        "ancf_elements": {f"{r['element']} N={r['n_nodes']} phi={r['angle_deg']:g} m={r['tip_mass']:g}": r["w_ancf"]
                          for r in results["ancf"] if r.get("element", "paper") != judged},
        "solid": {f"{level} {name}": value for level, rec in results["solid_levels"].items()
                  for name, value in rec["unit"].items()},
        "ancf_dynamic": dynamic_samples(boom),
        "about": {"campaign": results["campaign"]["name"], "dynamic_case": DYNAMIC_CASE,
                  "units": "m (tip deflections; solid entries per unit load coefficient)"},
    }


def differences(new: dict, old: dict) -> list[str]:
    """Every quantity that moved beyond its tolerance, or appeared, or disappeared."""
    moved = []
    for part, rtol in RTOL.items():
        a, b = new.get(part, {}), old.get(part, {})
        # A quantity a million times smaller than the part's largest (the solid's tip response to an
        # axial tip force, ~1e-10 m/N against ~0.1 m) carries the round-off of the largest: it is
        # judged on that scale, not on its own.
        floor = 1e-6 * max((abs(v) for v in b.values()), default=0.0)
        for key in sorted(set(a) | set(b)):
            if key not in b:
                moved.append(f"{part} {key}: new quantity {a[key]:.9e} (not in the baseline)")
            elif key not in a:
                moved.append(f"{part} {key}: in the baseline ({b[key]:.9e}) but no longer computed")
            else:
                scale = max(abs(b[key]), floor, 1e-12)
                if not math.isclose(a[key], b[key], rel_tol=rtol, abs_tol=rtol * scale):
                    moved.append(f"{part} {key}: {b[key]:.9e} -> {a[key]:.9e} "
                                 f"(relative change {(a[key] - b[key]) / scale:+.2e}, tolerance {rtol:.0e})")
    return moved


def quick_results(progress=print, cache=None):
    """(campaign, results) of the quick campaign without its dynamic part; cache: a verify.cache.ResultCache
    (default the tree's reports/cache)."""
    c = load_campaign(DEFAULT_CAMPAIGN, quick=True).with_(dynamic=None)
    return c, run_campaign(c, progress=progress, cache=cache)


def main(write: bool = False) -> int:
    c, results = quick_results()
    snap = snapshot(results, evaluate(results), c.boom)
    if write:
        write_json_atomic(BASELINE, snap)
        print(f"written {BASELINE}")
        return 0
    moved = differences(snap, json.loads(Path(BASELINE).read_text()))
    for line in moved:
        print(line)
    print("baseline: no change" if not moved else f"baseline: {len(moved)} quantities moved")
    return 1 if moved else 0
