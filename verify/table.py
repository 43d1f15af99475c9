"""`boomcheck table`'s records: the ANCF static cases by the one method asked for.

The campaign's records (verify/ancf_cases.py `case_record`) solve every case by all three methods
and compare them; the table computes only what it prints: the asked method, exact Newton as well
when the second-order table needs its w (`with_newton`), and all three, the campaign's record as it
is, on request (`compare`). A record names its numbers as the campaign's does (w_newton,
split_iterations, partitioned_seconds, ...; constraint_residual the largest of the exact methods
computed, split_constraint_residual the split iteration's), so a table's CSV holds the columns of
what was computed. The campaign's records and their keys are not this module's: verify.ancf_cases's
code digest does not follow it.
Imports only the solver: no cache, campaign, report or plotting.
"""
from __future__ import annotations

import math
import time

from ancf.assembly import DEFAULT_ELEMENT, assemble, check_element
from ancf.split import check_p
from ancf.statics import METHODS, check_method, small_deformation_warning, split_iteration
from problem.boom import Boom

SHORT = {"newton": "newton", "split-iteration": "split", "partitioned-newton": "partitioned"}  # column prefix


def method_record(model, angle_deg: float, method: str = "newton", p: float = 0.0,
                  assembly_seconds: float = 0.0, with_newton: bool = False) -> dict:
    """One (N, angle, mass) case by `method` (and by exact Newton too with with_newton): w, iterations,
    residuals and times under the campaign record's names, without the comparison columns."""
    phi = math.radians(angle_deg)
    runs = {method: split_iteration(model, phi, p=p) if method == "split-iteration" else METHODS[method](model, phi)}
    if with_newton and method != "newton":
        runs["newton"] = METHODS["newton"](model, phi)
    chosen = runs[method]
    record = {
        "n_nodes": model.n_nodes, "angle_deg": angle_deg, "tip_mass": model.boom.tip_mass,
        "element": model.element, "method": method, "p": p, "w_ancf": chosen.tip_deflection,
        "w_over_length": abs(chosen.tip_deflection) / model.boom.length,
        "small_deformation_warning": small_deformation_warning(model, chosen.e, phi),
        "assembly_seconds": assembly_seconds,
    }
    for name, s in runs.items():
        k = SHORT[name]
        record.update({f"w_{k}": s.tip_deflection, f"{k}_iterations": s.iterations, f"{k}_residual": s.residual,
                       f"{k}_seconds": s.seconds})
        held = "split_constraint_residual" if k == "split" else "constraint_residual"   # the campaign's names
        record[held] = max(record.get(held, 0.0), s.constraint_residual)
    return record


def static_table(boom: Boom, node_counts, angles_deg, tip_masses, method: str = "newton", p: float = 0.0,
                 element: str = DEFAULT_ELEMENT, compare: bool = False, with_newton: bool = False) -> list[dict]:
    """Every case, one assembly per (N, tip mass), its time shared out over the angles; by `method`
    (method_record), or with compare by all three (verify.ancf_cases.case_record, the campaign's record)."""
    method, p, element = check_method(method), check_p(p), check_element(element)
    if compare:
        from .ancf_cases import case_record as record
    else:
        def record(model, a, method, p, t_asm):
            return method_record(model, a, method, p, t_asm, with_newton)
    rows = []
    for m in tip_masses:
        for n in node_counts:
            t0 = time.perf_counter()
            model = assemble(boom.with_(tip_mass=m), n, element)
            t_asm = (time.perf_counter() - t0) / len(angles_deg)
            rows += [record(model, a, method, p, t_asm) for a in angles_deg]
    return rows
