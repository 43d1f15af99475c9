"""`boomcheck table`'s records: the ANCF static cases by the one method asked for.

The campaign's records (verify/ancf_cases.py `case_record`) solve every case by all three methods
and compare them; the table computes only what it prints: the asked method, exact Newton as well
when the second-order table needs its w (`with_newton`), and all three on request (`compare`). A
record is the campaign's record of the methods computed, so a table's CSV holds their columns.
Imports only the solver: no campaign, report or plotting.
"""
from __future__ import annotations

import time

from ancf.assembly import DEFAULT_ELEMENT, assemble, check_element
from ancf.split import check_p
from ancf.statics import check_method
from problem.boom import Boom

from .ancf_cases import ALL_METHODS, case_record


def static_table(boom: Boom, node_counts, angles_deg, tip_masses, method: str = "newton", p: float = 0.0,
                 element: str = DEFAULT_ELEMENT, compare: bool = False, with_newton: bool = False) -> list[dict]:
    """Every case, one assembly per (N, tip mass), its time shared out over the angles; by `method`,
    with_newton also by exact Newton, compare by all three (the campaign's record)."""
    method, p, element = check_method(method), check_p(p), check_element(element)
    methods = ALL_METHODS if compare else (method, "newton") if with_newton else (method,)
    rows = []
    for m in tip_masses:
        for n in node_counts:
            t0 = time.perf_counter()
            model = assemble(boom.with_(tip_mass=m), n, element)
            t_asm = (time.perf_counter() - t0) / len(angles_deg)
            rows += [case_record(model, a, method, p, t_asm, methods) for a in angles_deg]
    return rows
