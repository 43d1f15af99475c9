"""The element formulations side by side: the report's part on them (dolfinx-free).

A campaign runs every element formulation of [static] elements on every static case and of
[dynamic] elements on every luffing run (ancf.assembly.ELEMENTS: "paper", eq. 21 as printed, and
"assumed-shear", ancf/assumed_shear.py). The first is the one the static, second-order and dynamic
rows judge; [acceptance] element_row judges another (`judge` below, the element row). Here: the
static error against N of each, its discretization error against the beam it tends to (closed-form
Timoshenko with that element's own shear modulus: nu = 0, k = 1 for eq. 18 with mu = 0; nu and
Cowper's k for assumed-shear) with the fitted order, the element row's criteria, and the dynamic
stage errors of each.
"""
from __future__ import annotations

import math

import numpy as np

from problem.checks import fraction

from . import dynamics as dynamic_part
from .. import metrics
from ..config import CampaignError, value
from ..page import FULL_WIDTH, MIN_FONT_PT, Section, md_section_html, percent, png, pyplot
from ..rule import bounded, checks

KEY = "element"         # its part of the verdict: the element row
SIDE = "ancf"           # nothing of its own to run (the static and dynamics studies run every element)
USES = ("static", "dynamics")   # the studies whose results it reads: its rows compare the static and dynamic results


# --- Settings --------------------------------------------------------------------------------------

ELEMENT_ROW = {"element": "the element formulation it judges", "static_nodes": "N of its static criterion",
               "dynamic_nodes": "N of its dynamic criterion",
               "stages": "every stage's max error of the swing, a fraction"}


KEYS = {"acceptance": ("element_row",)}


def load(data: dict, src: str, quick: bool, fields: dict) -> dict:
    """[acceptance] element_row = { element, static_nodes, dynamic_nodes, stages }: the gate row of an
    element formulation beside the judged one, checked against [static] and [dynamic]."""
    row = data.get("acceptance", {}).get("element_row")
    if row is None:
        return {"element_row": None}
    elements, node_counts, dynamic = fields["elements"], fields["node_counts"], fields.get("dynamic")
    where = f"{src}: [acceptance] element_row"
    if not isinstance(row, dict) or set(row) != set(ELEMENT_ROW):
        raise CampaignError(f"{where} takes exactly " + ", ".join(f"{k} ({v})" for k, v in ELEMENT_ROW.items())
                            + f"; got {row!r}")
    if row["element"] not in elements[1:]:
        raise CampaignError(f"{where}: element = {row['element']!r} is not among the other elements of "
                            f"[static] elements {list(elements[1:])}")
    if row["static_nodes"] not in node_counts or isinstance(row["static_nodes"], bool):
        raise CampaignError(f"{where}: static_nodes = {row['static_nodes']!r} is not among node_counts {node_counts}")
    nodes = row["dynamic_nodes"]
    if dynamic is not None and (isinstance(nodes, bool) or nodes not in dynamic.node_counts
                                or row["element"] not in dynamic.elements):
        raise CampaignError(f"{where}: dynamic_nodes = {nodes!r} and element {row['element']!r} must be among "
                            f"[dynamic] node_counts {dynamic.node_counts} and elements {dynamic.elements}")
    stages = value(row, "stages", where, fraction)
    return {"element_row": {"element": row["element"], "static_nodes": int(row["static_nodes"]),
                            "dynamic_nodes": int(row["dynamic_nodes"]), "stages": stages}}


def run(c, runner) -> dict:
    """Nothing of its own: the static and dynamics studies run every element formulation."""
    return {}


# --- Judge -----------------------------------------------------------------------------------------

def judge(results: dict) -> dict | None:
    """The element row: another element formulation at its own N, statics and every dynamic stage; None
    without [acceptance] element_row."""
    row = results["campaign"].get("element_row")
    if not row:
        return None
    c, element = results["campaign"], row["element"]
    tol, failing, items = c["tolerance"], [], []
    ref = metrics.reference_values(results)
    static_rows_ = [r for r in metrics.comparison(results, element) if r["n_nodes"] == row["static_nodes"]]
    for r in static_rows_:
        where = f"{element} N={r['n_nodes']} phi={r['angle_deg']:g} deg m={r['tip_mass']:g} kg"
        own = ref.get((float(r["angle_deg"]), float(r["tip_mass"])), {}).get("error")
        items.append((where, "static", "static tip deflection", r["rel_error"], own, tol))
    dyn = results.get("dynamic")
    if dyn and dyn["runs"]["solid"]:
        own_by = {(r["profile"], r["tip_mass"], r["stage"]): r["total"] for r in dynamic_part.reference_error(dyn)}
        for r in dynamic_part.comparison(dyn):
            if r["element"] == element and r["n_nodes"] == row["dynamic_nodes"]:
                where = f"{element} N={r['n_nodes']} {r['profile']} m={r['tip_mass']:g} kg"
                items.append((where, r["stage"], f"{r['stage']} stage, max error of the swing",
                              r["max_error_swing"], own_by.get((r["profile"], r["tip_mass"], r["stage"])),
                              row["stages"]))
    if not static_rows_:
        failing.append(f"{element} N={row['static_nodes']}: no static case of the element row")
    out, failed = checks(items)
    return {"element": element, "static_nodes": row["static_nodes"], "dynamic_nodes": row["dynamic_nodes"],
            "tolerance": tol, "stages": row["stages"], "checks": out, "notes": [],
            "passed": not (failing + failed), "failing": failing + failed}


def headline(part: dict) -> str:
    return (f"the {part['element']} element at N = {part['static_nodes']} within {100 * part['tolerance']:g} % "
            f"(statics) and N = {part['dynamic_nodes']} within {100 * part['stages']:g} % of the swing (every stage)")


# --- Section ---------------------------------------------------------------------------------------

def section(results: dict, verdict: dict, out) -> Section | None:
    md = report_lines(results, verdict)
    facts = []
    e = verdict.get("element")
    if e:
        worst = lambda static: max((k["measured"] for k in e["checks"] if (k["criterion"] == "static") == static),
                                   default=math.nan)
        facts.append(f"Element row, the {e['element']} element (ancf/assumed_shear.py, not the paper's): "
                     + ("PASS" if e["passed"] else "FAIL (" + "; ".join(e["failing"][:3]) + ")")
                     + f"; at N = {e['static_nodes']} its largest static error is {100 * worst(True):.3f} % "
                     f"(tolerance {100 * e['tolerance']:g} %), at N = {e['dynamic_nodes']} its largest stage error "
                     f"{100 * worst(False):.2f} % of the swing (tolerance {100 * e['stages']:g} %), "
                     "the reference's own error added to each (section \"Element formulations side by side\").")
    if not md and not facts:
        return None
    return Section(markdown=md, html=md_section_html(md), facts=facts)

# The closed-form beam (results["beam_theory"] column) each element formulation tends to as N grows.
BEAM_LIMIT = {"paper": "timoshenko_ancf", "assumed-shear": "timoshenko"}
BEAM_LIMIT_TEXT = {"timoshenko_ancf": "Timoshenko, nu = 0, k = 1 (eq. 18 with mu = 0)",
                   "timoshenko": "Timoshenko, nu and Cowper's k"}


def elements_of(results: dict) -> list[str]:
    return list(results["campaign"].get("elements", ["paper"]))


def static_rows(results: dict) -> dict:
    """element -> its comparison rows (verify.metrics.comparison)."""
    return {e: metrics.comparison(results, e) for e in elements_of(results)}


def fitted_order(nodes, errors) -> float | None:
    """-slope of log(error) against log(N), least squares (MOOSE's convergence fit); None below 2 points."""
    pts = [(n, e) for n, e in zip(nodes, errors) if e > 0 and math.isfinite(e)]
    if len(pts) < 2:
        return None
    n, e = np.log(np.array(pts, float)).T
    return float(-np.polyfit(n, e, 1)[0])


def convergence(results: dict) -> list[dict]:
    """Per element and N: the largest error against the reference over the cases, and the largest
    discretization error against the element's own beam limit (BEAM_LIMIT), with the fitted orders."""
    beam = {(float(b["angle_deg"]), float(b["tip_mass"])): b for b in results["beam_theory"]}
    out = []
    for element, rows in static_rows(results).items():
        column = BEAM_LIMIT.get(element)
        nodes = sorted({r["n_nodes"] for r in rows})
        per_n = []
        for n in nodes:
            sel = [r for r in rows if r["n_nodes"] == n]
            disc = ([abs(r["w_ancf"] - beam[(float(r["angle_deg"]), float(r["tip_mass"]))][column])
                     / abs(beam[(float(r["angle_deg"]), float(r["tip_mass"]))][column]) for r in sel]
                    if column and all(column in b for b in beam.values()) else [math.nan])
            per_n.append({"n_nodes": n, "error_max": max(r["rel_error"] for r in sel),
                          "error_min": min(r["rel_error"] for r in sel), "discretization_max": max(disc)})
        ref = [abs(beam[(float(r["angle_deg"]), float(r["tip_mass"]))][column] - r["w_ref"]) / abs(r["w_ref"])
               for r in rows] if column and per_n and not math.isnan(per_n[0]["discretization_max"]) else [math.nan]
        out.append({"element": element, "beam_limit": column, "rows": per_n, "beam_against_reference": max(ref),
                    "order_against_reference": fitted_order(nodes, [p["error_max"] for p in per_n]),
                    "order_against_beam": fitted_order(nodes, [p["discretization_max"] for p in per_n])})
    return out


def figure_error_vs_nodes(results: dict, tolerance: float):
    """|w - w_ref| / |w_ref| against N, a line per element formulation (the worst case over the angles)
    with the band of all angles, per tip mass; the gate's tolerance dashed."""
    rows = static_rows(results)
    beam = {(float(b["angle_deg"]), float(b["tip_mass"])): b for b in results["beam_theory"]}
    masses = sorted({r["tip_mass"] for rs in rows.values() for r in rs})
    plt = pyplot()
    fig, axes = plt.subplots(1, len(masses), figsize=(FULL_WIDTH, 4.6), sharey=True, squeeze=False)
    for ax, mass in zip(axes[0], masses):
        all_nodes = set()
        for k, (element, rs) in enumerate(rows.items()):
            sel = [r for r in rs if r["tip_mass"] == mass]
            nodes = sorted({r["n_nodes"] for r in sel})
            all_nodes |= set(nodes)
            hi = [max(r["rel_error"] for r in sel if r["n_nodes"] == n) for n in nodes]
            lo = [min(r["rel_error"] for r in sel if r["n_nodes"] == n) for n in nodes]
            color = f"C{k}"
            ax.fill_between(nodes, lo, hi, color=color, alpha=0.2, lw=0)
            ax.loglog(nodes, hi, marker="os^"[k % 3], ms=4, color=color,
                      label=f"{element} against the reference (largest over the angles; band: all)")
            column = BEAM_LIMIT.get(element)
            if column and all(column in b for b in beam.values()):
                limit = lambda r: beam[(float(r["angle_deg"]), float(r["tip_mass"]))][column]
                disc = [max(abs(r["w_ancf"] - limit(r)) / abs(limit(r)) for r in sel if r["n_nodes"] == n)
                        for n in nodes]
                ax.loglog(nodes, disc, ls=":", marker="os^"[k % 3], ms=3, mfc="none", color=color,
                          label=f"{element} against its beam limit ({BEAM_LIMIT_TEXT[column]})")
        ax.axhline(tolerance, color="r", lw=1, ls="--", label=f"{100 * tolerance:g} % gate")
        ax.set(xlabel="ANCF nodes N", title=f"m = {mass:g} kg")
        ax.set_xticks(sorted(all_nodes), [str(n) for n in sorted(all_nodes)])
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("relative error of w")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=MIN_FONT_PT + 0.5, loc="upper center", ncol=2, bbox_to_anchor=(0.5, 0.0))
    return png(fig)


def _order(x):
    return "n/a" if x is None else f"{x:.2f}"


def smallest_passing_nodes(results: dict) -> dict:
    """element -> the smallest N of the campaign from which every larger N passes every static case by the
    gate's rule (verify/rule.py: error + the reference's own error < tolerance), or None."""
    tol = results["campaign"]["tolerance"]
    out = {}
    for element, rows in static_rows(results).items():
        nodes = sorted({r["n_nodes"] for r in rows})
        passing = {n: all(bounded(r["rel_error"], r["ref_error"], tol)[0] for r in rows if r["n_nodes"] == n)
                   for n in nodes}
        out[element] = next((n for i, n in enumerate(nodes) if all(passing[m] for m in nodes[i:])), None)
    return out


def static_lines(results: dict) -> list[str]:
    conv = convergence(results)
    nodes = sorted({p["n_nodes"] for c in conv for p in c["rows"]})
    head = ("| element | " + " | ".join(f"N = {n}" for n in nodes)
            + " | fitted order | smallest N within the tolerance |")
    tol = results["campaign"]["tolerance"]
    smallest = smallest_passing_nodes(results)
    lines = ["Largest static error against the reference over every angle and tip mass (%), and the smallest N "
             f"from which every case is within {100 * tol:g} % with the reference's own error added (the gate's "
             "rule):", "", head, "|---|" + "---|" * (len(nodes) + 2)]
    for c in conv:
        by = {p["n_nodes"]: p for p in c["rows"]}
        first = smallest[c["element"]]
        lines.append(f"| {c['element']} | " + " | ".join(percent(by[n]["error_max"]) if n in by else "–" for n in nodes)
                     + f" | {_order(c['order_against_reference'])} | "
                     + (f"N = {first}" if first else f"none up to N = {max(nodes)}") + " |")
    lines += ["", "Largest discretization error against the closed-form beam each element tends to "
              "(reference/beam_theory.py; %), and its fitted order over N. Against the reference an element's "
              "error falls to that beam's own distance from it (in parentheses) and stops there:", "",
              "| element | beam limit | " + " | ".join(f"N = {n}" for n in nodes) + " | fitted order |",
              "|---|---|" + "---|" * (len(nodes) + 1)]
    for c in conv:
        by = {p["n_nodes"]: p for p in c["rows"]}
        lines.append(f"| {c['element']} | {BEAM_LIMIT_TEXT.get(c['beam_limit'], 'n/a')} "
                     f"({percent(c['beam_against_reference'])} % from the reference) | "
                     + " | ".join(percent(by[n]["discretization_max"], ".4f") if n in by else "–" for n in nodes)
                     + f" | {_order(c['order_against_beam'])} |")
    return lines


def dynamic_lines(results: dict, verdict: dict) -> list[str]:
    """Per profile, tip mass and stage: max |w - w_ref| / swing (%) of every element at the compared N
    and the element row's N; the first in-plane frequency of each."""
    dyn = results.get("dynamic")
    if not dyn or not dyn["runs"]["solid"]:
        return []
    rows = dynamic_part.comparison(dyn)
    elements = list(dict.fromkeys(r["element"] for r in rows))
    row = verdict.get("element") or {}
    nodes = sorted(set(dyn["campaign"]["compared_nodes"]) | ({row["dynamic_nodes"]} if row else set()))
    columns = [(e, n) for e in elements for n in nodes if any(r["element"] == e and r["n_nodes"] == n for r in rows)]
    by = {(r["profile"], r["tip_mass"], r["stage"], r["element"], r["n_nodes"]): r for r in rows}
    lines = ["Max |w - w_ref| over each stage, % of the reference's swing, per element formulation and N:", "",
             "| profile | m (kg) | stage | " + " | ".join(f"{e} N = {n}" for e, n in columns) + " |",
             "|---|---|---|" + "---|" * len(columns)]
    keys = list(dict.fromkeys((r["profile"], r["tip_mass"], r["stage"]) for r in rows))
    for p, m, stage in keys:
        cells = [percent(by[(p, m, stage, e, n)]["max_error_swing"], ".2f") if (p, m, stage, e, n) in by else "–"
                 for e, n in columns]
        lines.append(f"| {p} | {m:g} | {stage} | " + " | ".join(cells) + " |")
    freq = {}
    for r in dyn["runs"]["ancf"]:
        freq.setdefault((r.get("element", "paper"), r["n_nodes"]), r["first_in_plane_frequency"])
    f_ref = next((s["first_in_plane_frequency"] for s in dyn["runs"]["solid"] if s["tip_mass"] == 0.0), None)
    if f_ref:
        lines += ["", f"First in-plane natural frequency at 0 kg (Hz; the 3D solid: {f_ref:.4f} Hz), and its "
                  "error (%):", "", "| element | " + " | ".join(f"N = {n}" for n in sorted({n for _, n in freq}))
                  + " |", "|---|" + "---|" * len({n for _, n in freq})]
        first = {(r.get("element", "paper"), r["n_nodes"]): r["first_in_plane_frequency"]
                 for r in dyn["runs"]["ancf"] if r["tip_mass"] == 0.0}
        for e in elements:
            cells = [f"{first[(e, n)]:.4f} ({100 * (first[(e, n)] / f_ref - 1):+.3f})" if first.get((e, n)) else "–"
                     for n in sorted({n for _, n in freq})]
            lines.append(f"| {e} | " + " | ".join(cells) + " |")
        beams = [b for b in dyn["runs"].get("beam", []) if b["tip_mass"] == 0.0]
        if beams:
            lines += ["", "The closed-form beams' first in-plane frequency on the same supports "
                      "(reference/beam_theory.py natural_frequencies), against the 3D solid's: " + "; ".join(
                          f"{b['theory']} {b['first_in_plane_frequency']:.4f} Hz "
                          f"({100 * (b['first_in_plane_frequency'] / f_ref - 1):+.3f} %)" for b in beams) + "."]
    return lines


def row_lines(verdict: dict) -> list[str]:
    row = verdict.get("element")
    if not row:
        return []
    lines = [f"The element row ({'PASS' if row['passed'] else 'FAIL'}): the {row['element']} element at N = "
             f"{row['static_nodes']} in statics (tolerance {100 * row['tolerance']:g} %) and at N = "
             f"{row['dynamic_nodes']} in every stage of the luffing motion (tolerance {100 * row['stages']:g} % of "
             "the swing), each with the reference's own error added:", "",
             "| case | criterion | measured error (%) | reference's own error (%) | error + own error (%) "
             "| tolerance (%) | result |", "|---|---|---|---|---|---|---|"]
    for k in row["checks"]:
        lines.append(f"| {k['where']} | {k['what']} | {percent(k['measured'])} | "
                     f"{percent(k['reference_error'], '.4f')} | "
                     f"{percent(k['bound'])} | {100 * k['tolerance']:g} | {'pass' if k['passed'] else 'FAIL'} |")
    return lines


INTRO = (
    "Two element formulations in the same 12 coordinates per node, with the same mass matrix, loads and "
    "constraints: `paper`, the stiffness of eq. 21 as printed (continuum strains, mu = 0), whose bending is "
    "carried by a section rotation linear along an element (constant curvature) and locks in shear; and "
    "`assumed-shear` (ancf/assumed_shear.py, not the paper's), whose transverse shear strain is tied at the "
    "nodes and whose curvature is that of the section rotation rebuilt from the centre line and that shear. "
    "The paper's element is the one the first gate rows judge; the element row judges the other.")


def report_lines(results: dict, verdict: dict) -> list[str]:
    """The report's section on the element formulations (Markdown), or [] with one formulation."""
    if len(elements_of(results)) < 2:
        return []
    lines = ["## Element formulations side by side", "", INTRO, ""] + static_lines(results)
    dyn = dynamic_lines(results, verdict)
    if dyn:
        lines += [""] + dyn
    rows = row_lines(verdict)
    if rows:
        lines += [""] + rows
    return lines
