"""The 3D solid's fields for ParaView: displacement and von Mises stress of static load cases.

Written by a "static" job of `python -m reference JOB.json` (reference/jobs.py) that lists them:
{"kind": "static", "level": "fine", "field_cases": [[0, 0], [30, 50]], "directory": DIR, ...}, from the
five unit solutions that job solves anyway (reference/solid.py unit_solutions): no factorization and no
solve of their own. Per case (angle in degrees : tip mass in kg) the Q2 displacement u is the unit
solutions' combination (reference/load_cases.py coefficients; m, boom frame: x along the neutral axis
from A1, y along the height, z across), and the von Mises stress sqrt(3/2 s:s) of the deviatoric stress
s (Pa) of that u is interpolated into the same Q2 space. Each case is kept at the cells' vertices, which
is what the report's ParaView files hold (verify/studies/paraview.py writes them as XDMF): numpy's
DIR/solid_<level>_phi<angle>_m<mass>.npz with the vertices (m), the hexahedra (8 vertices each, VTK's
order) and both fields there, gathered on rank 0. (dolfinx's own XDMF writer would keep all 27 nodes
of a cell, at about a second a field on the fine level, for a file the report thins out again.)
Symmetric supports are solved on the half model z >= 0 (reference/solid.py Model): ParaView's Reflect
filter (plane Z) shows the whole section. The summary lists the files with each case's tip deflection w
(u_y at the neutral-axis end) and largest von Mises stress over all the nodes.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI

from dolfinx import fem

from reference import fenicsx
from reference.load_cases import UNIT_CASES, check_cases, coefficients
from reference.solid import UnitSolutions, sigma


def von_mises(u, model):
    """sqrt(3/2 s:s), s the deviatoric part of sigma(u), as a Q2 Lagrange field (Pa)."""
    S = sigma(u, model.E, model.boom.poisson_ratio)
    s = S - ufl.tr(S) / 3.0 * ufl.Identity(3)
    W = fenicsx.scalar_space(model.mesh, "Lagrange", 2)
    return fenicsx.interpolated(W, ufl.sqrt(1.5 * ufl.inner(s, s)), "von_mises_stress")


def case_name(level: str, angle_deg: float, tip_mass: float) -> str:
    return f"solid_{level}_phi{angle_deg:g}_m{tip_mass:g}.npz"


VTK_HEXAHEDRON = [0, 1, 3, 2, 4, 5, 7, 6]   # a hexahedron's vertices, dolfinx's (lexicographic) in VTK's order


def vertex_fields(mesh, functions: dict):
    """(points, hexahedra, {name: values}) at the vertices of the cells, gathered on rank 0 (None on the
    others): each function is Lagrange of the mesh's geometry degree, so that the first 8 of a cell's
    dofs sit on its first 8 geometry nodes, its vertices. A vertex shared by cells (and by ranks) is one
    point: the same coordinates bit for bit."""
    cells = mesh.topology.index_map(mesh.topology.dim).size_local
    corners = fenicsx.geometry_nodes(mesh)[:cells, :8]
    local = {"x": mesh.geometry.x[corners].reshape(-1, 3)}
    for name, f in functions.items():
        bs = f.function_space.dofmap.index_map_bs
        dofs = fenicsx.cell_dofs(f.function_space)[:cells, :8]
        local[name] = f.x.array.reshape(-1, bs)[dofs].reshape(-1, bs)
    gathered = mesh.comm.gather(local, root=0)
    if mesh.comm.rank != 0:
        return None
    x = np.concatenate([g["x"] for g in gathered])
    points, index = np.unique(x, axis=0, return_inverse=True)
    hexahedra = index.reshape(-1, 8)[:, VTK_HEXAHEDRON]
    values = {}
    for name in functions:
        v = np.empty((points.shape[0], gathered[0][name].shape[1]))
        v[index.ravel()] = np.concatenate([g[name] for g in gathered])
        values[name] = v[:, 0] if v.shape[1] == 1 else v
    return points, hexahedra, values


def case_displacement(units: UnitSolutions, angle_deg: float, tip_mass: float) -> fem.Function:
    """u of one static case: the unit solutions combined (reference/load_cases.py), ghosts included."""
    c = coefficients(math.radians(angle_deg), tip_mass)
    u = fem.Function(units.solver.model.V, name="displacement")
    u.x.array[:] = sum(c[name] * units.u[name].x.array for name in UNIT_CASES)
    return u


def write_fields(units: UnitSolutions, cases, out: Path) -> dict:
    """Write the fields of every (angle_deg, tip_mass) to out, from the unit solutions; a summary of what was
    written."""
    start = time.perf_counter()
    angles, masses = check_cases([a for a, _ in cases], [m for _, m in cases])
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model = units.solver.model
    files = []
    for a, m in zip(angles, masses):
        u = case_displacement(units, a, m)
        vm = von_mises(u, model)
        vm_max = model.comm.allreduce(float(np.max(vm.x.array[:vm.function_space.dofmap.index_map.size_local],
                                                   initial=0.0)), op=MPI.MAX)
        name = case_name(model.level, a, m)
        at_vertices = vertex_fields(model.mesh, {"displacement": u, "von_mises_stress": vm})
        if at_vertices is not None:
            points, hexahedra, values = at_vertices
            np.savez(out / name, points=points, hexahedra=hexahedra, **values)
        files.append({"angle_deg": a, "tip_mass": m, "file": name, "w": model.tip_deflection(u),
                      "von_mises_max": vm_max})
    return {"level": model.level, "support": model.support, "half": model.half, "dofs": model.dofs,
            "mesh": model.mesh_path.name, "ranks": model.comm.size, "files": files,
            "seconds": time.perf_counter() - start}
