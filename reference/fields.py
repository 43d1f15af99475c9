"""The 3D solid's fields for ParaView: displacement and von Mises stress of static load cases.

A "fields" job of `python -m reference JOB.json` (reference/jobs.py): {"kind": "fields", "level": "paper",
"cases": [[0, 0], [30, 50]], "directory": DIR, "boom": {...}, "output": FILE}.

One factorization (reference/solid.py, the rigid-arm supports of the campaign), one solve per case
(angle in degrees : tip mass in kg), each case written by dolfinx's XDMF writer to
DIR/solid_<level>_phi<angle>_m<mass>.xdmf (+ .h5): the Q2 displacement u (m, boom frame: x along the
neutral axis from A1, y along the height, z across) and the von Mises stress sqrt(3/2 s:s) of the
deviatoric stress s (Pa), interpolated into the same Q2 space. Symmetric supports are solved on the
half model z >= 0 (reference/solid.py Model): ParaView's Reflect filter (plane Z) shows the whole
section. The displacement is written last, so that readers that take one field per file (meshio's
XDMF time-series reader) get u. The JSON lists the files with each case's tip deflection w
(u_y at the neutral-axis end) and largest von Mises stress.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI

from problem.boom import Boom
from reference import fenicsx
from reference.load_cases import check_cases
from reference.solid import StaticSolver, case_load, sigma


def von_mises(u, model):
    """sqrt(3/2 s:s), s the deviatoric part of sigma(u), as a Q2 Lagrange field (Pa)."""
    S = sigma(u, model.E, model.boom.poisson_ratio)
    s = S - ufl.tr(S) / 3.0 * ufl.Identity(3)
    W = fenicsx.scalar_space(model.mesh, "Lagrange", 2)
    return fenicsx.interpolated(W, ufl.sqrt(1.5 * ufl.inner(s, s)), "von_mises_stress")


def case_name(level: str, angle_deg: float, tip_mass: float) -> str:
    return f"solid_{level}_phi{angle_deg:g}_m{tip_mass:g}.xdmf"


def write_fields(boom: Boom, level: str, cases, out: Path, support: str = "rigid-arm") -> dict:
    """Solve every (angle_deg, tip_mass) and write its fields to out; a summary of what was written."""
    start = time.perf_counter()
    angles, masses = check_cases([a for a, _ in cases], [m for _, m in cases])
    cases = list(zip(angles, masses))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    solver = StaticSolver(boom, level, support)
    model = solver.model
    files = []
    for a, m in cases:
        u = solver.solid.solve(solver.solid.load_vector(case_load(boom.with_(tip_mass=m), math.radians(a), m)))
        u.name = "displacement"
        vm = von_mises(u, model)
        vm_max = model.comm.allreduce(float(np.max(vm.x.array[:vm.function_space.dofmap.index_map.size_local],
                                                   initial=0.0)), op=MPI.MAX)
        name = case_name(level, a, m)
        fenicsx.write_xdmf(model.comm, out / name, model.mesh, [vm, u])   # u last (module doc)
        files.append({"angle_deg": a, "tip_mass": m, "file": name, "w": model.tip_deflection(u),
                      "von_mises_max": vm_max})
    return {"level": level, "support": support, "half": model.half, "dofs": model.dofs,
            "mesh": model.mesh_path.name, "ranks": model.comm.size, "files": files,
            "seconds": time.perf_counter() - start}
