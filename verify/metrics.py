"""From a campaign's raw results to what it is judged by: reference values, errors, pass or fail."""
from __future__ import annotations

import math

ASSUMED_ORDER = 2.0     # for an error estimate from two levels only (no observed order)


def _key(angle, mass):
    return (float(angle), float(mass))


def solid_cases(results: dict) -> dict:
    """level -> {(angle, mass): w} from the cached unit load cases (the static problem is linear)."""
    from reference.solid import combine
    cases = [_key(a, m) for a, m in _campaign_cases(results)]
    return {level: {case: combine(rec["unit"], *case) for case in cases}
            for level, rec in results["solid_levels"].items()}


def _campaign_cases(results):
    c = results["campaign"]
    return [(a, m) for m in c["tip_masses"] for a in c["angles_deg"]]


def reference_values(results: dict) -> dict:
    """(angle, mass) -> {w, error, order, levels}: the truth each ANCF case is judged by.

    'extrapolated': Richardson from the three finest levels (reference.convergence.richardson, mesh size
    h = 1 / n_x); its error estimate is the distance of the finest level to it (conservative: the
    extrapolated value is closer than that). With two levels, the finest level is the reference and
    its error is estimated by assuming order 2.
    """
    c = results["campaign"]
    levels = list(c["solid_levels"])
    if not levels:
        return {}
    from reference.convergence import richardson
    per_level = solid_cases(results)
    h = [1.0 / results["solid_levels"][lv]["cells"][0] for lv in levels]
    out = {}
    for case in per_level[levels[0]]:
        f = [per_level[lv][case] for lv in levels]
        order = None
        if c["judged_by"] != "extrapolated":
            w = per_level[c["judged_by"]][case]
            error = abs(w - f[-1]) / abs(f[-1]) if c["judged_by"] != levels[-1] else math.nan
        elif len(levels) >= 3:
            w, order = richardson(h[-3:], f[-3:])
            error = abs(f[-1] - w) / abs(w)
        elif len(levels) == 2:
            w = f[-1]
            error = abs(f[1] - f[0]) / ((h[0] / h[1]) ** ASSUMED_ORDER - 1) / abs(w)
        else:
            w, error = f[-1], math.nan
        out[case] = {"w": w, "error": error, "order": order, "levels": dict(zip(levels, f))}
    return out


def comparison(results: dict) -> list[dict]:
    """Every ANCF case against the reference and beam theory, with its relative error."""
    ref = reference_values(results)
    beam = {_key(b["angle_deg"], b["tip_mass"]): b for b in results["beam_theory"]}
    c = results["campaign"]
    rows = []
    for r in results["ancf"]:
        case = _key(r["angle_deg"], r["tip_mass"])
        w_ref = ref[case]["w"] if case in ref else beam[case]["timoshenko"]
        error = abs(r["w_ancf"] - w_ref) / abs(w_ref)
        gated = r["n_nodes"] == c["gated_nodes"]
        rows.append({**r, "w_ref": w_ref, "ref_error": ref.get(case, {}).get("error", math.nan),
                     "reference": "solid" if case in ref else "timoshenko (no solid level)",
                     "rel_error": error, "gated": gated,
                     "passed": (error < c["tolerance"]) if gated else None,
                     "w_euler_bernoulli": beam[case]["euler_bernoulli"],
                     "w_timoshenko": beam[case]["timoshenko"]})
    return rows


def support_difference(results: dict) -> dict | None:
    """(angle, mass) -> relative difference of the two support realizations on the check level."""
    check = results.get("support_check")
    if not check:
        return None
    from reference.solid import combine
    main = results["solid_levels"][check["level"]]
    return {_key(a, m): abs(combine(check["unit"], a, m) / combine(main["unit"], a, m) - 1)
            for a, m in _campaign_cases(results)}


def nonlinear_gap(results: dict) -> dict | None:
    """(angle, mass) -> (w_nonlinear - w_linear) / |w_linear|, same level and supports."""
    nl = results.get("nonlinear")
    if not nl:
        return None
    return {_key(a, m): {"w_nonlinear": w, "w_linear": w_lin, "gap": (w - w_lin) / abs(w_lin)}
            for a, m, w, w_lin in nl["cases"]}


def gate(rows: list[dict]) -> tuple[bool, list[dict]]:
    """(passed, failing rows): every gated (N = gated_nodes) case below the tolerance."""
    failing = [r for r in rows if r["gated"] and not r["passed"]]
    return not failing, failing
