"""The ANCF-FFR side of the static campaign: tip deflections by every static method of ancf.statics.

w_newton is exact Newton, w_split the paper's split iteration of section 2.5 (an approximation; its
p is the paper's), w_partitioned our coordinate-partitioned Newton; w_ancf is the campaign's chosen
method, the one the reference judges.
"""
from __future__ import annotations

import math
import time

from ancf.assembly import assemble
from ancf.problem import Boom
from ancf.split import check_p
from ancf.statics import check_method, newton, partitioned_newton, small_deformation_warning, split_iteration


def case_record(model, angle_deg: float, method: str = "newton", p: float = 0.0,
                assembly_seconds: float = 0.0) -> dict:
    """One (N, angle, mass) case of an assembled model: w by the three methods, their differences,
    iterations, residuals, times."""
    phi = math.radians(angle_deg)
    a = newton(model, phi)
    b = split_iteration(model, phi, p=p)
    c = partitioned_newton(model, phi)
    chosen = {"newton": a, "split-iteration": b, "partitioned-newton": c}[method]
    return {
        "n_nodes": model.n_nodes, "angle_deg": angle_deg, "tip_mass": model.boom.tip_mass,
        "method": method, "p": p, "w_ancf": chosen.tip_deflection,
        "w_over_length": abs(chosen.tip_deflection) / model.boom.length,
        "small_deformation_warning": small_deformation_warning(model, chosen.e, phi),
        "w_newton": a.tip_deflection, "w_split": b.tip_deflection,
        "split_minus_newton": b.tip_deflection - a.tip_deflection,
        "w_partitioned": c.tip_deflection, "partitioned_minus_newton": c.tip_deflection - a.tip_deflection,
        "newton_iterations": a.iterations, "split_iterations": b.iterations,
        "partitioned_iterations": c.iterations,
        "newton_residual": a.residual, "split_residual": b.residual, "partitioned_residual": c.residual,
        "constraint_residual": max(a.constraint_residual, c.constraint_residual),
        "split_constraint_residual": b.constraint_residual,
        "assembly_seconds": assembly_seconds, "newton_seconds": a.seconds, "split_seconds": b.seconds,
        "partitioned_seconds": c.seconds,
    }


def _checked(method, p):
    return check_method(method), check_p(p)


def static_case(boom: Boom, n_nodes: int, angle_deg: float, method: str = "newton", p: float = 0.0) -> dict:
    method, p = _checked(method, p)
    t0 = time.perf_counter()
    model = assemble(boom, n_nodes)
    return case_record(model, angle_deg, method, p, time.perf_counter() - t0)


def static_table(boom: Boom, node_counts, angles_deg, tip_masses, method: str = "newton",
                 p: float = 0.0) -> list[dict]:
    """Every case, one assembly per (N, tip mass); its time is shared out over the angles."""
    method, p = _checked(method, p)
    rows = []
    for m in tip_masses:
        for n in node_counts:
            t0 = time.perf_counter()
            model = assemble(boom.with_(tip_mass=m), n)
            t_asm = (time.perf_counter() - t0) / len(angles_deg)
            rows += [case_record(model, a, method, p, t_asm) for a in angles_deg]
    return rows
