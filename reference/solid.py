"""The 3D solid reference: the boom as a continuum in dolfinx (BENCHMARK.md sec. 6).

Statics in the rigid boom frame at angle phi (x along the neutral axis from A1, y along the height,
z along the width). The gravity of the global frame, (0, -g, 0), reads in the boom frame

    g_local = R(phi)^T (0, -g, 0) = -g (sin phi, cos phi, 0).

Small-strain linear elasticity, Q2 Lagrange on the Q2 geometry of meshes/boom_mesh.py:

    find u:  a(u, v) = l(v)  for all admissible v,
    a(u, v) = int sigma(u) : eps(v) dx,   sigma = lambda tr(eps) I + 2 mu eps,   eps = sym(grad u),
    l(v)    = int rho g_local . v dx                              (self-weight)
            + int_tip  m g_local / (h w) . v ds                   (tip mass, as its weight)
            + int_A2   -M_B y / I_z v_x dS                        (the moment M_B, eq. 64)

The problem is linear in the loads, so w(phi, m) is a combination of five unit cases

    w = sin(phi) w_gx + cos(phi) w_gy + m (sin(phi) w_tx + cos(phi) w_ty) + w_M,

with w the tip deflection: u_y at the neutral-axis endpoint (L, 0, 0) (BENCHMARK.md sec. 5).

Supports (the ANCF constraints of BENCHMARK.md sec. 2), two realizations:
- "rigid-arm": the A1 face moves with a rigid arm hinged at O = (0, -H, 0):
      u = theta e_z x (X - O) = theta (-(y + H), x, 0) = (-theta (y + H), 0, 0) on x = 0,
  theta free (zero moment at the hinge); the A2 section pinned by its mean displacement
  (mean u_x = mean u_y = 0 over the section, rotation and warping free). Both by superposition on the
  cantilever clamped at A1: exact constraints, one factorization (reference/supports.py, the one
  realization of the supports that statics, dynamics and eigenvalues share).
- "stiff-arm": a meshed arm of 1000 E welded to the A1 face, u = 0 on its hinge line O (x = 0, y = -H),
  and A2 as a line pin, u_x = u_y = 0 on the neutral axis line of the section. Plain Dirichlet.
"clamped" (u = 0 on the A1 face, A2 free) is the plain cantilever of the beam-theory check.

The geometrically nonlinear reference is total Lagrangian St. Venant-Kirchhoff, with the same dead
loads and the "stiff-arm" supports (a finite rotation of the arm needs no special treatment there).
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import dolfinx.mesh
import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from problem.files import write_text_atomic
from problem.boom import (PAPER_ANGLES_DEG, PAPER_TIP_MASSES, Boom, ProblemError, boom_from_dict,
                          check_angle_deg, load_boom)
from meshes import boom_mesh
from meshes.boom_mesh import A1, A2, ARM, BOOM, LEVELS, TIP, level_cells, mesh_file
from reference.convergence import estimate, level_estimate
from reference.load_cases import combine
from reference.versions import imported_versions
from reference import convergence as convergence_rule
from reference import fenicsx, load_cases, supports
from reference.supports import Supported

from reference import HALF_SUPPORTS, SUPPORTS  # noqa: E402  (the names, one place)
ARM_STIFFNESS = 1000.0                # E_arm / E of the meshed arm
QUADRATURE = {"quadrature_degree": 4}  # exact for Q2 stiffness on box cells; the default is 5x slower
CACHE = Path(__file__).resolve().parents[1] / "reports" / "cache" / "solid"


# --- Mesh ------------------------------------------------------------------------------------------

def read_mesh(path: Path):
    """(mesh, cell tags, facet tags) of a .msh file: gmsh reads it on rank 0, dolfinx distributes it."""
    path = Path(path)
    if not path.is_file():
        raise ProblemError(f"mesh file {path} does not exist")
    return fenicsx.read_msh(path, MPI.COMM_WORLD)


# --- Material and kinematics -----------------------------------------------------------------------

def lame(E, nu):
    """(lambda, mu) of Young's modulus E and Poisson's ratio nu."""
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def epsilon(u):
    return ufl.sym(ufl.grad(u))


def sigma(u, E, nu):
    """Hooke's law, sigma = lambda tr(eps) I + 2 mu eps."""
    lam, mu = lame(E, nu)
    return lam * ufl.tr(epsilon(u)) * ufl.Identity(3) + 2 * mu * epsilon(u)


def first_piola(u, E, nu):
    """St. Venant-Kirchhoff: P = F S, S = lambda tr(E_GL) I + 2 mu E_GL, E_GL = (F^T F - I) / 2."""
    lam, mu = lame(E, nu)
    F = ufl.Identity(3) + ufl.grad(u)
    green = 0.5 * (F.T * F - ufl.Identity(3))
    return F * (lam * ufl.tr(green) * ufl.Identity(3) + 2 * mu * green)


def gravity_local(phi: float, g: float) -> np.ndarray:
    """g_local = R(phi)^T (0, -g, 0) = -g (sin phi, cos phi, 0)."""
    return -g * np.array([math.sin(phi), math.cos(phi), 0.0])


# --- Loads -----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Load:
    """Body force (N/m^3, boom only), total tip force (N, uniform over the tip face), moment at A2 (N m)."""
    body: tuple = (0.0, 0.0, 0.0)
    tip: tuple = (0.0, 0.0, 0.0)
    moment: float = 0.0

    def scaled(self, s: float) -> "Load":
        return Load(tuple(s * np.array(self.body)), tuple(s * np.array(self.tip)), s * self.moment)


def unit_loads(boom: Boom) -> dict[str, Load]:
    """The five unit cases whose combination (reference/load_cases.py) is every static case."""
    weight = boom.density * boom.gravity
    return {"gravity_x": Load(body=(-weight, 0.0, 0.0)), "gravity_y": Load(body=(0.0, -weight, 0.0)),
            "tip_x": Load(tip=(-boom.gravity, 0.0, 0.0)), "tip_y": Load(tip=(0.0, -boom.gravity, 0.0)),
            "moment": Load(moment=boom.bending_moment)}


def case_load(boom: Boom, phi: float, tip_mass: float) -> Load:
    """The load of one static case, directly: rho g_local, m g_local, M_B."""
    g = gravity_local(phi, boom.gravity)
    return Load(body=tuple(boom.density * g), tip=tuple(tip_mass * g), moment=boom.bending_moment)


# --- The discrete model ----------------------------------------------------------------------------

class Model:
    """Mesh, Q2 space, measures and the load form of one (boom, level, support).

    half=True: the symmetric half z >= 0 with u_z = 0 on z = 0 (meshes/boom_mesh.py, half=True). Every
    load and support of "rigid-arm" and "clamped" is symmetric about z = 0, so the full model's
    solution is symmetric and its half solves this model exactly (same nodes, same Q2 space), at about
    a quarter of the factorization's work. Sections and loads are then halves: area h w / 2, and the
    traction of M_B carries M_B / 2 (check_sections); the response is the full model's. Its modes are
    the symmetric (in-plane) ones only: the antisymmetric ones are not excited by symmetric loads."""

    def __init__(self, boom: Boom, level: str, support: str, half: bool | None = None):
        """half: None (the default) for the half model exactly where the support is symmetric
        (HALF_SUPPORTS); False meshes the whole section."""
        if support not in SUPPORTS:
            raise ProblemError(f"unknown support {support!r}; valid supports are {', '.join(SUPPORTS)}")
        half = support in HALF_SUPPORTS if half is None else half
        if half and support == "stiff-arm":
            raise ProblemError("the stiff-arm support is meshed in full (half=False)")
        self.boom, self.level, self.support, self.half = boom, level, support, half
        self.mesh_path = mesh_file(level, boom, arm=support == "stiff-arm", half=half)
        self.mesh, cell_tags, facet_tags = read_mesh(self.mesh_path)
        msh = self.mesh
        self.comm = msh.comm
        self.V = fenicsx.vector_space(msh, "Lagrange", 2)
        self.dofs = self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs
        self.dx = ufl.Measure("dx", msh, subdomain_data=cell_tags, metadata=QUADRATURE)
        self.ds = ufl.Measure("ds", msh, subdomain_data=facet_tags, metadata=QUADRATURE)
        self.dS = ufl.Measure("dS", msh, subdomain_data=facet_tags, metadata=QUADRATURE)
        self.facet_tags = facet_tags

        # Young's modulus per cell: E in the boom, ARM_STIFFNESS E in the arm.
        Q = fenicsx.scalar_space(msh, "DG", 0)
        self.E = fem.Function(Q)
        self.E.x.array[:] = boom.youngs_modulus
        arm_cells = cell_tags.indices[cell_tags.values == ARM]
        self.E.x.array[fenicsx.cell_dofs(Q)[arm_cells, 0]] = ARM_STIFFNESS * boom.youngs_modulus
        self.E.x.scatter_forward()

        # Load form l(v) with constants, so that one compiled form serves every load case.
        self.body = fem.Constant(msh, PETSc.ScalarType((0.0, 0.0, 0.0)))
        self.tip = fem.Constant(msh, PETSc.ScalarType((0.0, 0.0, 0.0)))
        self.moment = fem.Constant(msh, PETSc.ScalarType(0.0))
        v = ufl.TestFunction(self.V)
        y = ufl.SpatialCoordinate(msh)[1]
        self.l_ufl = (ufl.inner(self.body, v) * self.dx(BOOM)
                      + ufl.inner(self.tip, v) / boom.area * self.ds(TIP)
                      - self.moment * y("+") / boom.second_moment * v("+")[0] * self.dS(A2))
        self.l_form = fem.form(self.l_ufl)
        self.check_sections()

        # The tip point (L, 0, 0): the cell that holds it, on the rank that owns that cell.
        point = np.array([[boom.length, 0.0, 0.0]])
        cells = fenicsx.colliding_cells(msh, point)
        owned = [c for c in cells.links(0) if c < msh.topology.index_map(3).size_local]
        self.tip_point, self.tip_cell = point, owned[:1]
        if self.comm.allreduce(len(self.tip_cell), op=MPI.SUM) == 0:
            raise ProblemError(f"the tip point {point[0]} is not in the mesh of level {level!r}")

    def scalar(self, expr) -> float:
        """A scalar form, summed over the ranks."""
        return self.comm.allreduce(fem.assemble_scalar(fem.form(expr)), op=MPI.SUM)

    def check_sections(self):
        """The tagged faces are where they should be: area h w, and M_B's traction has resultant M_B."""
        boom = self.boom
        share = 0.5 if self.half else 1.0                  # the half model carries half of each section
        y = ufl.SpatialCoordinate(self.mesh)[1]
        one = ufl.as_ufl(1.0)
        checks = {"A2 area": (self.scalar(one * self.dS(A2)), share * boom.area),
                  "tip area": (self.scalar(one * self.ds(TIP)), share * boom.area),
                  # (r x t)_z = -y t_x with t_x = -M_B y / I_z: the resultant moment is M_B
                  "A2 moment per M_B": (self.scalar(y("+") ** 2 / boom.second_moment * self.dS(A2)), share),
                  "A2 force per M_B": (self.scalar(y("+") / boom.second_moment * self.dS(A2)), 0.0)}
        for name, (value, expected) in checks.items():
            if abs(value - expected) > 1e-9 * max(abs(expected), 1.0):
                raise ProblemError(f"mesh of level {self.level!r}: {name} is {value}, expected {expected}")

    def set_load(self, load: Load):
        self.body.value[:] = load.body
        self.tip.value[:] = load.tip
        self.moment.value = load.moment

    def tip_deflection(self, u) -> float:
        """w = u_y at (L, 0, 0), from the rank that owns the tip cell."""
        value = u.eval(self.tip_point, self.tip_cell).reshape(-1)[1] if self.tip_cell else 0.0
        found = self.comm.allgather(bool(self.tip_cell))
        return self.comm.bcast(value, root=found.index(True))

    def line_dofs(self, marker, V):
        """Dofs of V on the mesh edges where marker(x) holds (a line of Q2 nodes)."""
        edges = dolfinx.mesh.locate_entities(self.mesh, 1, marker)
        return fenicsx.locate_dofs_topological(V, 1, edges)

    def dirichlet(self) -> list:
        """Homogeneous Dirichlet conditions of the support (the rigid arm's theta = 0 case)."""
        boom = self.boom
        tol = 1e-8 * boom.length
        zero = PETSc.ScalarType(0.0)
        if self.support == "stiff-arm":
            hinge = lambda x: np.isclose(x[0], 0.0, atol=tol) & np.isclose(x[1], -boom.hinge_offset, atol=tol)
            pin = lambda x: np.isclose(x[0], boom.pin_distance, atol=tol) & np.isclose(x[1], 0.0, atol=tol)
            bcs = [fem.dirichletbc(np.zeros(3, dtype=PETSc.ScalarType), self.line_dofs(hinge, self.V), self.V)]
            bcs += [fem.dirichletbc(zero, self.line_dofs(pin, self.V.sub(i)), self.V.sub(i)) for i in (0, 1)]
        else:
            bcs = [fem.dirichletbc(np.zeros(3, dtype=PETSc.ScalarType), self.a1_dofs(), self.V)]
        bcs += self.symmetry()
        for bc in bcs:
            if self.comm.allreduce(len(bc.dof_indices()[0]), op=MPI.SUM) == 0:
                raise ProblemError(f"support {self.support!r}: a Dirichlet set is empty on level {self.level!r}")
        return bcs

    def symmetry(self) -> list:
        """u_z = 0 on the plane z = 0 of the half model (none for the full one)."""
        if not self.half:
            return []
        tol = 1e-8 * self.boom.length
        facets = dolfinx.mesh.locate_entities_boundary(self.mesh, 2, lambda x: np.isclose(x[2], 0.0, atol=tol))
        dofs = fenicsx.locate_dofs_topological(self.V.sub(2), 2, facets)
        return [fem.dirichletbc(PETSc.ScalarType(0.0), dofs, self.V.sub(2))]

    def a1_dofs(self):
        return fenicsx.locate_dofs_topological(self.V, 2, self.facet_tags.indices[self.facet_tags.values == A1])


# --- Linear statics: one factorization, many load cases --------------------------------------------

def stiffness_ufl(model: Model):
    """a(u, v) = int sigma(u) : eps(v) dx, the stiffness of every solid model."""
    u, v = ufl.TrialFunction(model.V), ufl.TestFunction(model.V)
    return ufl.inner(sigma(u, model.E, model.boom.poisson_ratio), epsilon(v)) * model.dx


def load_vector(model: Model, load: Load) -> PETSc.Vec:
    """F_i = l(v_i), assembled without any boundary condition."""
    model.set_load(load)
    return fenicsx.assemble_vector(model.l_form)


class LinearSolid:
    """K assembled and factorized once with the supports (reference/supports.py); a solve per load."""

    def __init__(self, model: Model):
        self.model = model
        self.a_form = fem.form(stiffness_ufl(model))
        self.supported = Supported(model, self.a_form)

    def load_vector(self, load: Load):
        return load_vector(self.model, load)

    def solve(self, F) -> fem.Function:
        """u with K u = F on the admissible space of the supports."""
        u = fem.Function(self.model.V)
        self.supported.solve(F, fenicsx.petsc_vector(u))
        u.x.scatter_forward()
        return u


class StaticSolver:
    """Tip deflection of any load, with the supports of the model applied (`half` as for Model)."""

    def __init__(self, boom: Boom, level: str, support: str, half: bool | None = None):
        self.model = Model(boom, level, support, half=half)
        self.solid = LinearSolid(self.model)

    def response(self, load: Load) -> float:
        return self.model.tip_deflection(self.solid.solve(self.solid.load_vector(load)))


# --- Public API: static cases ----------------------------------------------------------------------

@dataclass(frozen=True)
class TipDeflections:
    """w (m) per (angle_deg, tip_mass) of one model, with what it cost."""
    level: str
    support: str
    deflections: dict          # (angle_deg, tip_mass) -> w, m
    dofs: int
    ranks: int
    wall_time: float           # s, mesh read, assembly, factorization and all solves
    unit: dict = dataclasses.field(default_factory=dict)  # unit case -> w per unit coefficient (linear)
    mesh: str = ""             # the mesh file's name (meshes/cache/)

    def __getitem__(self, case):
        return self.deflections[case]


def check_cases(angles_deg, tip_masses) -> tuple[tuple[float, ...], tuple[float, ...]]:
    angles = tuple(float(a) for a in angles_deg)
    for a in angles:
        check_angle_deg(a)
    masses = tuple(float(m) for m in tip_masses)
    for m in masses:
        if not (math.isfinite(m) and m >= 0.0):
            raise ProblemError(f"tip mass must be zero or positive, got {m!r}")
    return angles, masses


def unit_tip_deflections(boom: Boom, level: str, support: str = "rigid-arm") -> TipDeflections:
    """w of the five unit cases (UNIT_CASES) of one level and support; `deflections` is empty."""
    level_cells(level)
    start = time.perf_counter()
    solver = StaticSolver(boom, level, support)
    unit = {name: solver.response(load) for name, load in unit_loads(boom).items()}
    return TipDeflections(level, support, {}, solver.model.dofs, MPI.COMM_WORLD.size,
                          time.perf_counter() - start, unit, solver.model.mesh_path.name)


def static_tip_deflections(boom: Boom, level: str, angles_deg=PAPER_ANGLES_DEG,
                           tip_masses=PAPER_TIP_MASSES, support: str = "rigid-arm") -> TipDeflections:
    """Linear tip deflection w (m) for every angle (degrees) and tip mass (kg), one factorization."""
    angles, masses = check_cases(angles_deg, tip_masses)
    units = unit_tip_deflections(boom, level, support)
    cases = {(a, m): combine(units.unit, a, m) for a in angles for m in masses}
    return dataclasses.replace(units, deflections=cases)


def direct_tip_deflection(boom: Boom, level: str, angle_deg: float, tip_mass: float,
                          support: str = "rigid-arm") -> float:
    """w of one case from its own load (rho g_local, m g_local, M_B) in one solve: checks `combine`."""
    check_cases([angle_deg], [tip_mass])
    return StaticSolver(boom, level, support).response(case_load(boom, math.radians(angle_deg), tip_mass))


# --- Geometrically nonlinear statics ---------------------------------------------------------------

def nonlinear_tip_deflections(boom: Boom, level: str, angles_deg=PAPER_ANGLES_DEG,
                              tip_masses=PAPER_TIP_MASSES, load_steps: int = 1) -> TipDeflections:
    """Total-Lagrangian St. Venant-Kirchhoff w (m) per case, "stiff-arm" supports, dead loads: the second
    realization of the nonlinear solid, which cross-checks the campaign's (reference/nonlinear.py:
    rigid-arm supports, a frozen tangent; tests/test_second_order.py).

    Newton (MUMPS LU each iteration) from the undeformed state, the load applied in `load_steps` steps.
    """
    angles, masses = check_cases(angles_deg, tip_masses)
    start = time.perf_counter()
    model = Model(boom, level, "stiff-arm")
    u, v = fem.Function(model.V), ufl.TestFunction(model.V)
    residual = ufl.inner(first_piola(u, model.E, boom.poisson_ratio), ufl.grad(v)) * model.dx - model.l_ufl
    newton = fenicsx.newton_solver(model.comm, residual, u, model.dirichlet(), ufl.derivative(residual, u))
    newton.convergence_criterion = "incremental"
    newton.rtol, newton.atol, newton.max_it = 1e-10, 1e-14, 25
    newton.error_on_nonconvergence = False  # reported below as a ProblemError
    ksp = newton.krylov_solver
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    cases = {}
    for a in angles:
        for m in masses:
            full = case_load(boom, math.radians(a), m)
            u.x.array[:] = 0.0
            for step in range(1, load_steps + 1):
                s = step / load_steps
                model.set_load(full.scaled(s))
                _, converged = newton.solve(u)
                if not converged:
                    raise ProblemError(f"Newton did not converge at {a} deg, {m} kg, step {step}")
            u.x.scatter_forward()
            cases[(a, m)] = model.tip_deflection(u)
    return TipDeflections(level, "stiff-arm", cases, model.dofs, MPI.COMM_WORLD.size,
                          time.perf_counter() - start)


# --- Mesh convergence ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Convergence:
    """Per case: w on each level, the Richardson value, the observed order, each level's estimated error."""
    levels: tuple
    values: dict          # case -> tuple of w per level (m)
    extrapolated: dict    # case -> w (m)
    order: dict           # case -> p or None
    error: dict           # case -> tuple of |w_level - w_extrapolated| / |w_extrapolated| per level
    runs: tuple           # TipDeflections per level (dofs, wall time)


def convergence(boom: Boom, levels=tuple(LEVELS), angles_deg=PAPER_ANGLES_DEG, tip_masses=PAPER_TIP_MASSES,
                support: str = "rigid-arm", run=None) -> Convergence:
    """w on each level and the reference value of reference.convergence.estimate (h = 1 / nx).

    The estimated error of each level is that of the level taken as the reference
    (reference.convergence.level_estimate: its distance to the estimate plus the estimate's own error),
    the rule the campaign applies to a judged level.
    """
    run = run or static_tip_deflections
    levels = tuple(levels)
    h = np.array([1.0 / level_cells(level, boom)[0] for level in levels])
    if list(h) != sorted(h, reverse=True):
        raise ProblemError(f"levels must go from coarse to fine, got {', '.join(levels)}")
    runs = tuple(run(boom, level, angles_deg, tip_masses, support) for level in levels)
    values, extrapolated, order, error = {}, {}, {}, {}
    for case in runs[0].deflections:
        f = np.array([r.deflections[case] for r in runs])
        values[case] = tuple(f)
        est = estimate(h, f)
        extrapolated[case], order[case] = est.value, est.order
        error[case] = tuple(level_estimate(h, f, i).error for i in range(len(levels)))
    return Convergence(levels, values, extrapolated, order, error, runs)


# --- Command line ----------------------------------------------------------------------------------

def cached(kind: str, boom: Boom, args: dict, compute):
    """compute() through a JSON cache keyed by the boom, the arguments and this code's source."""
    comm = MPI.COMM_WORLD
    source = b"".join(Path(m.__file__).read_bytes() for m in (sys.modules[__name__], boom_mesh, supports,
                                                              load_cases, convergence_rule))
    key = hashlib.sha1(json.dumps([kind, dataclasses.asdict(boom), args], sort_keys=True).encode()
                       + source).hexdigest()[:16]
    path = CACHE / f"{kind}-{args.get('level', '')}-{key}.json"
    data = None
    if comm.rank == 0 and path.is_file():
        data = json.loads(path.read_text())
    data = comm.bcast(data, root=0)
    if data is not None:
        return result_from_json(data)
    result = compute()
    if comm.rank == 0:
        write_json(path, result_to_json(result))
    return result


def result_to_json(r: TipDeflections) -> dict:
    return {"level": r.level, "support": r.support, "dofs": r.dofs, "ranks": r.ranks,
            "wall_time": r.wall_time, "unit": r.unit, "mesh": r.mesh,
            "deflections": [{"angle_deg": a, "tip_mass": m, "w": w} for (a, m), w in r.deflections.items()]}


def result_from_json(d: dict) -> TipDeflections:
    return TipDeflections(d["level"], d["support"],
                          {(c["angle_deg"], c["tip_mass"]): c["w"] for c in d["deflections"]},
                          d["dofs"], d["ranks"], d["wall_time"], d["unit"], d.get("mesh", ""))


def write_json(path: Path, data) -> None:
    """Write atomically (problem/files.py)."""
    write_text_atomic(path, json.dumps(data, indent=1))


def report(conv: Convergence, level: str, nonlinear: TipDeflections | None, linear_stiff: TipDeflections | None):
    """The table in mm: each level, extrapolated, its order and the campaign level's error, nonlinear."""
    lines = [f"tip deflection w (mm), supports {conv.runs[0].support!r}; campaign level {level!r}"]
    head = f"{'phi':>5} {'m':>5} " + " ".join(f"{name:>11}" for name in conv.levels)
    head += f" {'extrap.':>11} {'p':>5} {'err(' + level + ')':>12}"
    if nonlinear:
        head += f" {'lin ' + nonlinear.level:>13} {'nonlin':>11} {'NL gap':>8}"
    lines.append(head)
    for case in conv.values:
        a, m = case
        row = f"{a:5.0f} {m:5.0f} " + " ".join(f"{1e3 * w:11.5f}" for w in conv.values[case])
        p = conv.order[case]
        err = conv.error[case][conv.levels.index(level)] if level in conv.levels else float("nan")
        row += f" {1e3 * conv.extrapolated[case]:11.5f} {'-' if p is None else f'{p:.2f}':>5} {100 * err:11.4f}%"
        if nonlinear:
            wl, wn = linear_stiff[case], nonlinear[case]
            row += f" {1e3 * wl:13.5f} {1e3 * wn:11.5f} {100 * (wn - wl) / abs(wl):7.3f}%"
        lines.append(row)
    for r in conv.runs:
        lines.append(f"level {r.level}: {r.dofs} dofs, {r.wall_time:.1f} s on {r.ranks} rank(s)")
    if nonlinear:
        lines.append(f"nonlinear ({nonlinear.level}, stiff-arm): {nonlinear.wall_time:.1f} s on "
                     f"{nonlinear.ranks} rank(s); NL gap = (w_nonlinear - w_linear) / |w_linear|, "
                     "same level and supports")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m reference.solid", description=__doc__.splitlines()[0])
    parser.add_argument("--level", default="paper", help=f"campaign level ({', '.join(LEVELS)})")
    parser.add_argument("--levels", default=",".join(LEVELS), help="comma-separated levels for convergence")
    parser.add_argument("--support", default="rigid-arm", help=f"one of {', '.join(SUPPORTS)}")
    parser.add_argument("--nonlinear-level", default="coarse", help="level of the nonlinear reference, or 'none'")
    parser.add_argument("--angles", default=",".join(f"{a:g}" for a in PAPER_ANGLES_DEG), help="boom angles, deg")
    parser.add_argument("--masses", default=",".join(f"{m:g}" for m in PAPER_TIP_MASSES), help="tip masses, kg")
    parser.add_argument("--boom", help="TOML file with a [boom] table (default: the paper's boom)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="override a Boom field")
    parser.add_argument("--json", help="write the results to this file (atomically)")
    parser.add_argument("--no-cache", action="store_true", help="recompute instead of reading reports/cache/solid")
    args = parser.parse_args(argv)
    rank = MPI.COMM_WORLD.rank
    try:
        boom = load_boom(args.boom) if args.boom else Boom()
        boom = boom_from_dict({**dataclasses.asdict(boom), **dict(_assignment(s) for s in args.set)})
        levels = tuple(s.strip() for s in args.levels.split(",") if s.strip())
        angles, masses = check_cases(_numbers(args.angles, "--angles"), _numbers(args.masses, "--masses"))
        for level in (*levels, args.level) + (() if args.nonlinear_level == "none" else (args.nonlinear_level,)):
            level_cells(level)
        if args.support not in SUPPORTS:
            raise ProblemError(f"unknown support {args.support!r}; valid supports are {', '.join(SUPPORTS)}")

        def run(boom, level, angles, masses, support, fn=static_tip_deflections):
            compute = lambda: fn(boom, level, angles, masses, support)
            key = {"level": level, "angles": list(angles), "masses": list(masses), "support": support}
            return compute() if args.no_cache else cached("linear", boom, key, compute)

        conv = convergence(boom, levels, angles, masses, args.support, run=run)
        nonlinear = linear_stiff = None
        if args.nonlinear_level != "none":
            nl_level = args.nonlinear_level
            compute = lambda: nonlinear_tip_deflections(boom, nl_level, angles, masses)
            key = {"level": nl_level, "angles": list(angles), "masses": list(masses)}
            nonlinear = compute() if args.no_cache else cached("nonlinear", boom, key, compute)
            linear_stiff = run(boom, nl_level, angles, masses, "stiff-arm")
    except ProblemError as err:
        if rank == 0:
            print(f"error: {err}", file=sys.stderr)
        return 2
    if rank == 0:
        print(report(conv, args.level, nonlinear, linear_stiff))
        if args.json:
            write_json(args.json, {
                "boom": dataclasses.asdict(boom), "campaign_level": args.level, "levels": list(conv.levels),
                "support": args.support,
                "cases": [{"angle_deg": a, "tip_mass": m, "w": dict(zip(conv.levels, conv.values[(a, m)])),
                           "extrapolated": conv.extrapolated[(a, m)], "order": conv.order[(a, m)],
                           "error": {lv: None if math.isnan(e) else e
                                     for lv, e in zip(conv.levels, conv.error[(a, m)])},
                           **({"nonlinear": nonlinear[(a, m)], "linear_same_level": linear_stiff[(a, m)]}
                              if nonlinear else {})} for a, m in conv.values],
                "runs": [result_to_json(r) for r in conv.runs], "versions": imported_versions(),
                "nonlinear": result_to_json(nonlinear) if nonlinear else None})
    return 0


def _numbers(text: str, option: str) -> list[float]:
    try:
        return [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ProblemError(f"{option} expects comma-separated numbers, got {text!r}") from None


def _assignment(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        if not sep:
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise ProblemError(f"--set expects NAME=NUMBER, got {text!r}") from None


if __name__ == "__main__":
    sys.exit(main())
