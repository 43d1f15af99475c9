"""The 3D solid reference: the boom as a continuum in dolfinx (BENCHMARK.md sec. 6), statics.

Read top to bottom: the mesh, the Q2 function space, the strain and the stress, the loads, the
supports, the solve. Statics in the rigid boom frame at angle phi (x along the neutral axis from A1,
y along the height, z along the width), where the gravity of the global frame, (0, -g, 0), reads

    g_local = R(phi)^T (0, -g, 0) = -g (sin phi, cos phi, 0).

Small-strain linear elasticity, Q2 Lagrange on the Q2 geometry of meshes/boom_mesh.py:

    find u:  a(u, v) = l(v)  for all admissible v,
    a(u, v) = int sigma(u) : eps(v) dx,   sigma = lambda tr(eps) I + 2 mu eps,   eps = sym(grad u),
    l(v)    = int rho g_local . v dx                              (self-weight)
            + int_tip  m g_local / (h w) . v ds                   (tip mass, as its weight)
            + int_A2   -M_B y / I_z v_x dS                        (the moment M_B, eq. 64)

The problem is linear in the loads, so w(phi, m) is a combination of five unit cases
(reference/load_cases.py),

    w = sin(phi) w_gx + cos(phi) w_gy + m (sin(phi) w_tx + cos(phi) w_ty) + w_M,

with w the tip deflection: u_y at the neutral-axis endpoint (L, 0, 0) (BENCHMARK.md sec. 5). A hollow
box has no material there: its w is the mean u_y over the tip section (the displacement of the
section's centroid that a beam's w stands for; not in the paper, whose section is solid).

A box (problem/section.py) is its ring of walls (meshes/boom_mesh.py), and every support acts on that
ring: "rigid-arm" makes the A1 end move as one rigid section with the arm (a rigid end plate welded to
the box) and pins A2 by the mean displacement of its ring section (the pin force spread over the walls
in proportion to their area); "stiff-arm" welds its meshed arm over the whole A1 end (a thick end plate)
and pins A2 on the line x = |A1A2|, y = 0 of the two webs (a pin through the webs). The campaign's
support check measures how much the two differ.

The admissible space is that of the supports (the ANCF constraints of BENCHMARK.md sec. 2), all of
them realized in reference/supports.py: "rigid-arm" (the default: the A1 face moves with a rigid arm
hinged at O = (0, -H, 0), the A2 section pinned by its mean displacement, exact), "stiff-arm" (a
meshed arm of ARM_STIFFNESS E welded to the A1 face and a line pin at A2, plain Dirichlet) and
"clamped" (u = 0 on A1, A2 free: the cantilever of the beam-theory check).

The geometrically nonlinear variant here is total-Lagrangian St. Venant-Kirchhoff with the same dead
loads on the "stiff-arm" supports, by dolfinx's Newton solver (`nonlinear_tip_deflections`); the
campaign's nonlinear solid is reference/nonlinear.py.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI               # before dolfinx and PETSc: reference/fenicsx.py, "MPI first"
from dolfinx import fem
from petsc4py import PETSc

from problem import checks
from problem.boom import PAPER_ANGLES_DEG, PAPER_TIP_MASSES, Boom, ProblemError
from meshes.boom_mesh import A2, ARM, BOOM, TIP, WALL_CELLS, level_cells, mesh_file
from reference import HALF_SUPPORTS, SUPPORTS, fenicsx, supports
from reference.load_cases import check_cases, combine
from reference.supports import Supported

ARM_STIFFNESS = 1000.0                # E_arm / E of the meshed arm
QUADRATURE = {"quadrature_degree": 4}  # exact for Q2 stiffness on box cells; the default is 5x slower


# --- Mesh ------------------------------------------------------------------------------------------

def read_mesh(path: Path):
    """(mesh, cell tags, facet tags) of a .msh file: gmsh reads it on rank 0, dolfinx distributes it."""
    path = Path(path)
    if not path.is_file():
        raise ProblemError(f"mesh file {path} does not exist")
    return fenicsx.read_msh(path, MPI.COMM_WORLD)


# --- Strain and stress -----------------------------------------------------------------------------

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


# --- Loads -----------------------------------------------------------------------------------------

def gravity_local(phi: float, g: float) -> np.ndarray:
    """g_local = R(phi)^T (0, -g, 0) = -g (sin phi, cos phi, 0)."""
    return -g * np.array([math.sin(phi), math.cos(phi), 0.0])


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


# --- The discrete model: mesh, function space, material, measures, load form -------------------------

class Model:
    """Mesh, Q2 space, measures and the load form of one (boom, level, support).

    half=True: the symmetric half z >= 0 with u_z = 0 on z = 0 (meshes/boom_mesh.py, half=True). Every
    load and support (the meshed arm of "stiff-arm" included) is symmetric about z = 0, so the full model's
    solution is symmetric and its half solves this model exactly (same nodes, same Q2 space), at about
    a quarter of the factorization's work. Sections and loads are then halves: area h w / 2, and the
    traction of M_B carries M_B / 2 (check_sections); the response is the full model's. Its modes are
    the symmetric (in-plane) ones only: the antisymmetric ones are not excited by symmetric loads."""

    def __init__(self, boom: Boom, level: str, support: str, half: bool | None = None,
                 wall_cells: int = WALL_CELLS):
        """half: None (the default) for the half model exactly where the support is symmetric
        (HALF_SUPPORTS); False meshes the whole section. wall_cells: a box's cells through each wall."""
        checks.one_of(support, SUPPORTS, "support")
        half = support in HALF_SUPPORTS if half is None else half
        self.boom, self.level, self.support, self.half = boom, level, support, half

        # The mesh
        self.mesh_path = mesh_file(level, boom, arm=support == "stiff-arm", half=half, wall_cells=wall_cells)
        self.mesh, cell_tags, facet_tags = read_mesh(self.mesh_path)
        msh = self.mesh
        self.comm = msh.comm
        self.facet_tags = facet_tags

        # The function space: Q2 Lagrange, three components
        self.V = fenicsx.vector_space(msh, "Lagrange", 2)
        self.dofs = self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs
        self.dx = ufl.Measure("dx", msh, subdomain_data=cell_tags, metadata=QUADRATURE)
        self.ds = ufl.Measure("ds", msh, subdomain_data=facet_tags, metadata=QUADRATURE)
        self.dS = ufl.Measure("dS", msh, subdomain_data=facet_tags, metadata=QUADRATURE)

        # Young's modulus per cell: E in the boom, ARM_STIFFNESS E in the arm.
        Q = fenicsx.scalar_space(msh, "DG", 0)
        self.E = fem.Function(Q)
        self.E.x.array[:] = boom.youngs_modulus
        arm_cells = cell_tags.indices[cell_tags.values == ARM]
        self.E.x.array[fenicsx.cell_dofs(Q)[arm_cells, 0]] = ARM_STIFFNESS * boom.youngs_modulus
        self.E.x.scatter_forward()

        # The load form l(v) with constants, so that one compiled form serves every load case.
        self.body = fem.Constant(msh, PETSc.ScalarType((0.0, 0.0, 0.0)))
        self.tip = fem.Constant(msh, PETSc.ScalarType((0.0, 0.0, 0.0)))
        self.moment = fem.Constant(msh, PETSc.ScalarType(0.0))
        v = ufl.TestFunction(self.V)
        y = ufl.SpatialCoordinate(msh)[1]
        self.l_ufl = (ufl.inner(self.body, v) * self.dx(BOOM)
                      + ufl.inner(self.tip, v) / boom.area * self.ds(TIP)
                      - self.moment * y("+") / boom.second_moment * v("+")[0] * self.dS(A2))
        self.l_form = fem.form(self.l_ufl)
        self.share = 0.5 if half else 1.0                  # the half model carries half of each section
        self.check_sections()

        # The tip: the point (L, 0, 0) and the cell that holds it, on the rank that owns that cell; a box's
        # w is the mean u_y over the tip section instead (module doc).
        self.tip_mean = boom.section == "box"
        self.tip_point, self.tip_cell = None, []
        if not self.tip_mean:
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
        share = self.share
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

    def tip_deflection(self, u, component: int = 1) -> float:
        """w = u_y (or another component) at (L, 0, 0), from the rank that owns the tip cell; a box's: the
        mean over the tip section."""
        if self.tip_mean:
            return self.scalar(u[component] / (self.share * self.boom.area) * self.ds(TIP))
        value = u.eval(self.tip_point, self.tip_cell).reshape(-1)[component] if self.tip_cell else 0.0
        found = self.comm.allgather(bool(self.tip_cell))
        return self.comm.bcast(value, root=found.index(True))

    def tip_functional(self, component: int = 1) -> PETSc.Vec:
        """c with c . u = tip_deflection(u, component) for every u of the Q2 space."""
        V = self.V
        if self.tip_mean:
            v = ufl.TestFunction(V)
            return fenicsx.assemble_vector(fem.form(v[component] / (self.share * self.boom.area) * self.ds(TIP)))
        c = fenicsx.new_vector(V)
        c.set(0.0)
        f = fem.Function(V)                               # collective: on every rank
        if self.tip_cell:
            cell = self.tip_cell[0]
            with c.localForm() as local:
                for node in V.dofmap.cell_dofs(cell):
                    dof = 3 * node + component
                    f.x.array[:] = 0.0
                    f.x.array[dof] = 1.0
                    local.array[dof] = f.eval(self.tip_point, [cell]).reshape(-1)[component]
        c.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        return c


# --- The forms -------------------------------------------------------------------------------------

def stiffness_ufl(model: Model):
    """a(u, v) = int sigma(u) : eps(v) dx, the stiffness of every solid model."""
    u, v = ufl.TrialFunction(model.V), ufl.TestFunction(model.V)
    return ufl.inner(sigma(u, model.E, model.boom.poisson_ratio), epsilon(v)) * model.dx


def load_vector(model: Model, load: Load) -> PETSc.Vec:
    """F_i = l(v_i), assembled without any boundary condition."""
    model.set_load(load)
    return fenicsx.assemble_vector(model.l_form)


# --- Supports and solve: one factorization, many load cases ------------------------------------------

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

    def __init__(self, boom: Boom, level: str, support: str, half: bool | None = None,
                 wall_cells: int = WALL_CELLS):
        self.model = Model(boom, level, support, half=half, wall_cells=wall_cells)
        self.solid = LinearSolid(self.model)

    def response(self, load: Load) -> float:
        return self.model.tip_deflection(self.solid.solve(self.solid.load_vector(load)))


# --- The static cases ------------------------------------------------------------------------------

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


@dataclass(frozen=True)
class UnitSolutions:
    """The displacement of each of the five unit load cases (unit_loads) of one level and support, and the
    solver that made them; their combination (reference/load_cases.py) is every static case's field."""
    solver: StaticSolver
    u: dict                    # unit case -> fem.Function
    seconds: float             # mesh read, assembly, factorization and the five solves


def unit_solutions(boom: Boom, level: str, support: str = "rigid-arm", wall_cells: int = WALL_CELLS) -> UnitSolutions:
    """The five unit cases solved on one factorization. wall_cells: a box's cells through each wall (more
    than WALL_CELLS: the campaign's wall check)."""
    level_cells(level)
    start = time.perf_counter()
    solver = StaticSolver(boom, level, support, wall_cells=wall_cells)
    u = {name: solver.solid.solve(solver.solid.load_vector(load)) for name, load in unit_loads(boom).items()}
    return UnitSolutions(solver, u, time.perf_counter() - start)


def unit_tip_deflections(boom: Boom, level: str, support: str = "rigid-arm",
                         wall_cells: int = WALL_CELLS, units: UnitSolutions | None = None) -> TipDeflections:
    """w of the five unit cases (UNIT_CASES) of one level and support; `deflections` is empty.
    units: their solutions if already solved (`unit_solutions` of the same arguments)."""
    if units is None:
        units = unit_solutions(boom, level, support, wall_cells)
    model = units.solver.model
    unit = {name: model.tip_deflection(u) for name, u in units.u.items()}
    return TipDeflections(level, support, {}, model.dofs, MPI.COMM_WORLD.size, units.seconds, unit,
                          model.mesh_path.name)


def static_tip_deflections(boom: Boom, level: str, angles_deg=PAPER_ANGLES_DEG,
                           tip_masses=PAPER_TIP_MASSES, support: str = "rigid-arm",
                           wall_cells: int = WALL_CELLS, units: UnitSolutions | None = None) -> TipDeflections:
    """Linear tip deflection w (m) for every angle (degrees) and tip mass (kg), one factorization
    (units: the unit solutions if already solved)."""
    angles, masses = check_cases(angles_deg, tip_masses)
    units = unit_tip_deflections(boom, level, support, wall_cells, units)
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

    Newton (a MUMPS factorization each iteration) from the undeformed state, the load applied in `load_steps` steps.
    """
    angles, masses = check_cases(angles_deg, tip_masses)
    start = time.perf_counter()
    model = Model(boom, level, "stiff-arm")
    u, v = fem.Function(model.V), ufl.TestFunction(model.V)
    residual = ufl.inner(first_piola(u, model.E, boom.poisson_ratio), ufl.grad(v)) * model.dx - model.l_ufl
    newton = fenicsx.Newton(model.comm, residual, u, supports.dirichlet(model), ufl.derivative(residual, u),
                            rtol=1e-10, atol=1e-14, max_it=25)        # not converging: a ProblemError below
    supports.direct(newton.krylov_solver)   # Cholesky: a hyperelastic solid under dead loads has a symmetric Jacobian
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
