"""From a campaign's raw results to the numbers it is judged by: reference values and errors
(dolfinx-free; verify/verdict.py decides pass or fail)."""
from __future__ import annotations

import math

from reference.convergence import estimate, level_estimate
from reference.load_cases import combine


def _key(angle, mass):
    return (float(angle), float(mass))


def solid_cases(results: dict) -> dict:
    """level -> {(angle, mass): w} from the cached unit load cases (the static problem is linear)."""
    cases = [_key(a, m) for a, m in _campaign_cases(results)]
    return {level: {case: combine(rec["unit"], *case) for case in cases}
            for level, rec in results["solid_levels"].items()}


def _campaign_cases(results):
    c = results["campaign"]
    return [(a, m) for m in c["tip_masses"] for a in c["angles_deg"]]


def reference_values(results: dict) -> dict:
    """(angle, mass) -> {w, error, order, rule, levels}: the truth each ANCF case is judged by.

    judged_by 'extrapolated': reference.convergence.estimate over the levels (mesh size h = 1 / n_x);
    a level name: that level, its error its distance to the estimate plus the estimate's own error
    (reference.convergence.level_estimate). The rule for the error is reference/convergence.py's.
    """
    c = results["campaign"]
    levels = list(c["solid_levels"])
    if not levels:
        return {}
    per_level = solid_cases(results)
    h = [1.0 / results["solid_levels"][lv]["cells"][0] for lv in levels]
    out = {}
    for case in per_level[levels[0]]:
        f = [per_level[lv][case] for lv in levels]
        est = (estimate(h, f) if c["judged_by"] == "extrapolated"
               else level_estimate(h, f, levels.index(c["judged_by"])))
        out[case] = {"w": est.value, "error": est.error, "order": est.order, "rule": est.rule,
                     "levels": dict(zip(levels, f))}
    return out


def judged_element(results: dict) -> str:
    """The element formulation the static, second-order and dynamic rows judge (campaign elements' first)."""
    return results["campaign"].get("elements", ["paper"])[0]


def comparison(results: dict, element: str | None = None) -> list[dict]:
    """Every ANCF case of one element formulation (default: the judged one) against the reference and
    beam theory, with its relative error; gated: the judged element's N = gated_nodes."""
    judged = judged_element(results)
    element = element or judged
    ref = reference_values(results)
    beam = {_key(b["angle_deg"], b["tip_mass"]): b for b in results["beam_theory"]}
    c = results["campaign"]
    rows = []
    for r in (r for r in results["ancf"] if r.get("element", "paper") == element):
        case = _key(r["angle_deg"], r["tip_mass"])
        w_ref = ref[case]["w"] if case in ref else beam[case]["timoshenko"]
        rows.append({**r, "w_ref": w_ref, "ref_error": ref.get(case, {}).get("error", math.nan),
                     "ref_rule": ref.get(case, {}).get("rule", "none"),
                     "reference": "solid" if case in ref else "timoshenko (no solid level)",
                     "rel_error": abs(r["w_ancf"] - w_ref) / abs(w_ref),
                     "gated": element == judged and r["n_nodes"] == c["gated_nodes"],
                     "w_euler_bernoulli": beam[case]["euler_bernoulli"],
                     "w_timoshenko": beam[case]["timoshenko"]})
    return rows


def check_difference(results: dict, key: str) -> dict | None:
    """(angle, mass) -> relative difference of a check's solid (results[key]: "support_check", the second
    realization of the supports; "wall_check", a box with more cells through each wall) from the level it
    checks."""
    check = results.get(key)
    if not check:
        return None
    main = results["solid_levels"][check["level"]]
    return {_key(a, m): abs(combine(check["unit"], a, m) / combine(main["unit"], a, m) - 1)
            for a, m in _campaign_cases(results)}


def nonlinear_level(results: dict) -> dict | None:
    """The finest level of the nonlinear solid (verify/studies/second_order.py), or None when it did not run."""
    part = results.get("second_order")
    if not part or not part["nonlinear_levels"]:
        return None
    return part["levels"][part["nonlinear_levels"][-1]]


def nonlinear_gap(results: dict) -> dict | None:
    """(angle, mass) -> (w_nonlinear - w_linear) / |w_linear| on the nonlinear solid's finest level
    (its linear solve: the same mesh and supports)."""
    level = nonlinear_level(results)
    if not level:
        return None
    return {_key(c["angle_deg"], c["tip_mass"]): {"w_nonlinear": c["w"], "w_linear": c["w_linear"],
                                                   "gap": (c["w"] - c["w_linear"]) / abs(c["w_linear"])}
            for c in level["cases"] if c.get("w") is not None}          # not at a limit point
