"""The supports of the solid boom, written once: x = B^{-1} b on the admissible space.

Every solid model of this package (statics, the modal reference, the Newmark cross-check, the
eigenvalues) solves with a symmetric operator B (the stiffness K, the mass M, or K + c M) restricted
to the displacements that the supports admit (BENCHMARK.md sec. 2 and 6). This module is the only
place where those supports become linear algebra.

"rigid-arm" (the default, reference/solid.py): the A1 face moves with a rigid, massless arm hinged at
O = (0, -H, 0), u = theta e_z x (X - O) = (-theta (y + H), 0, 0) on x = 0 with theta free; the A2
section is pinned by its mean displacement, G_x . u = G_y . u = 0 (G_i . u: the mean of u_i over A2;
a box's G_y over its webs, `pin_functionals`).
Realized exactly by superposition on the problem clamped at A1 (B_c: B with u = 0 on A1):

    u = u_c + theta u_theta + F_x u_Gx + F_y u_Gy,     B_c u_c = b,
    u_theta: the B-harmonic lift of the arm rotation theta = 1,   u_Gi = B_c^{-1} G_i,
    theta u_theta^T B u_theta - F_x G_x . u_theta - F_y G_y . u_theta = b . u_theta   (no moment at O),
    G_x . u = G_y . u = 0                                                            (A2 pinned),

with F_x, F_y the pin forces (N) and b . u_theta the virtual work of the load in the arm rotation.
"stiff-arm" (u = 0 on the hinge line of its meshed arm, u_x = u_y = 0 on the neutral-axis line of A2)
and "clamped" (u = 0 on A1) are homogeneous Dirichlet sets (`dirichlet`); the half model adds
u_z = 0 on its plane of symmetry z = 0 to each (`symmetry`).

The result is the exact solution of B x = b on the admissible space: the operator b -> x is
symmetric (it is Z (Z^T B Z)^{-1} Z^T for a basis Z of that space), which the modal reference uses
to turn a functional into a load (tests/test_modal_reference.py checks it).

One MUMPS factorization (`direct_solver`) per operator, set up once and reused for every solve: Cholesky (LDL^T)
with the QAMD ordering (FACTORIZATION, ORDERING) by default, since every B here is symmetric; one
assembly per operator (B_full, and B from it). `Supported.update` factorizes an operator whose form's
coefficients changed again in the same matrices and KSP.
"""
from __future__ import annotations

import itertools

from mpi4py import MPI               # before dolfinx and PETSc: reference/fenicsx.py, "MPI first"
import dolfinx.mesh
import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from problem.boom import ProblemError
from meshes.boom_mesh import A1, A2
from reference import FACTORIZATION, ORDERING, fenicsx


def dirichlet(model) -> list:
    """The homogeneous Dirichlet conditions of model.support (for "rigid-arm": those of theta = 0,
    the clamped problem that the superposition starts from)."""
    boom = model.boom
    tol = 1e-8 * boom.length
    zero = PETSc.ScalarType(0.0)
    V = model.V
    if model.support == "stiff-arm":
        hinge = lambda x: np.isclose(x[0], 0.0, atol=tol) & np.isclose(x[1], -boom.hinge_offset, atol=tol)
        pin = lambda x: np.isclose(x[0], boom.pin_distance, atol=tol) & np.isclose(x[1], 0.0, atol=tol)
        bcs = [fem.dirichletbc(np.zeros(3, dtype=PETSc.ScalarType), _line_dofs(model, hinge, V), V)]
        bcs += [fem.dirichletbc(zero, _line_dofs(model, pin, V.sub(i)), V.sub(i)) for i in (0, 1)]
    else:
        bcs = [fem.dirichletbc(np.zeros(3, dtype=PETSc.ScalarType), a1_dofs(model), V)]
    bcs += symmetry(model)
    for bc in bcs:
        if model.comm.allreduce(len(bc.dof_indices()[0]), op=MPI.SUM) == 0:
            raise ProblemError(f"support {model.support!r}: a Dirichlet set is empty on level {model.level!r}")
    return bcs


def symmetry(model) -> list:
    """u_z = 0 on the plane z = 0 of the half model (none for the full one)."""
    if not model.half:
        return []
    tol = 1e-8 * model.boom.length
    facets = dolfinx.mesh.locate_entities_boundary(model.mesh, 2, lambda x: np.isclose(x[2], 0.0, atol=tol))
    dofs = fenicsx.locate_dofs_topological(model.V.sub(2), 2, facets)
    return [fem.dirichletbc(PETSc.ScalarType(0.0), dofs, model.V.sub(2))]


def a1_dofs(model):
    """The dofs on the A1 face."""
    tags = model.facet_tags
    return fenicsx.locate_dofs_topological(model.V, 2, tags.indices[tags.values == A1])


def _line_dofs(model, marker, V):
    """Dofs of V on the mesh edges where marker(x) holds (a line of Q2 nodes)."""
    edges = dolfinx.mesh.locate_entities(model.mesh, 1, marker)
    return fenicsx.locate_dofs_topological(V, 1, edges)


# MUMPS's fill-reducing orderings (its ICNTL(7)); this build has no METIS or SCOTCH in MUMPS, so "auto"
# takes PORD. On the boom's tangents the approximate minimum degree orderings need fewer flops than PORD
# (docs/design.md), for the same factor up to round-off.
ORDERINGS = {"auto": 7, "amd": 0, "amf": 2, "scotch": 3, "pord": 4, "metis": 5, "qamd": 6}


_prefixes = itertools.count()


def direct(ksp: PETSc.KSP, factorization: str = FACTORIZATION) -> None:
    """ksp made a direct solve by MUMPS's `factorization` ("cholesky" or "lu"): no Krylov iteration. A KSP
    that another solver sets up (dolfinx's Newton) takes MUMPS's own ordering (direct_solver chooses one)."""
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType(factorization)
    pc.setFactorSolverType("mumps")


def direct_solver(A: PETSc.Mat, comm, factorization: str = FACTORIZATION,
                  ordering: str | None = ORDERING) -> PETSc.KSP:
    """A direct solver for A: MUMPS's `factorization` ("cholesky", LDL^T of a symmetric A, or "lu") in a
    KSP that is set up (factorized) once; `ordering` one of ORDERINGS (None: MUMPS's choice).
    ksp.setOperators(A) and ksp.setUp() after A's values changed (same sparsity) factorize again,
    numerically only: the analysis (ordering, symbolic factorization) is kept."""
    ksp = PETSc.KSP().create(comm)
    ksp.setOperators(A)
    direct(ksp, factorization)
    if ordering is None:
        ksp.setUp()
        return ksp
    if ordering not in ORDERINGS:
        raise ProblemError(f"unknown MUMPS ordering {ordering!r}; valid: {', '.join(ORDERINGS)}")
    # Through the options database under a prefix of this KSP's own: petsc4py 3.18's setMumpsIcntl on
    # the factor before its analysis is overwritten by that analysis. Read at the analysis only, so
    # the option is removed once the KSP is set up.
    prefix = f"boomcheck_supported_{next(_prefixes)}_"
    options = PETSc.Options(prefix)
    options["mat_mumps_icntl_7"] = ORDERINGS[ordering]
    try:
        ksp.setOptionsPrefix(prefix)
        ksp.setFromOptions()
        ksp.setUp()
    finally:
        options.delValue("mat_mumps_icntl_7")
    return ksp


def arm_rotation(model) -> fem.Function:
    """theta = 1 of the rigid arm: e_z x (X - O) = (-(y + H), x, 0), interpolated (exact in Q2)."""
    H = model.boom.hinge_offset
    f = fem.Function(model.V)
    f.interpolate(lambda x: np.vstack([-(x[1] + H), x[0], np.zeros_like(x[1])]))
    return f


def pin_functionals(model) -> list[PETSc.Vec]:
    """G_x, G_y: G_x . u is the mean of u_x over the A2 section (1 N spread uniformly over it), G_y . u
    the mean of u_y over the part of it that carries the section's shear: the whole rectangle, or a
    box's two webs over their full height, |z| >= w/2 - t_w (a pin through the webs: the vertical pin
    force enters the box where its shear flows, not as a transverse load on its flanges)."""
    boom = model.boom
    v = ufl.TestFunction(model.V)
    mean = [v("+")[i] / boom.area for i in (0, 1)]
    if boom.section == "box":
        z = ufl.SpatialCoordinate(model.mesh)[2]
        inner = boom.width / 2 - boom.web_thickness - 1e-9 * boom.width       # the webs' inner faces
        webs = ufl.conditional(ufl.ge(abs(z("+")), inner), 1.0, 0.0)
        mean[1] = webs * v("+")[1] / (2 * boom.web_thickness * boom.height)
    return [fenicsx.assemble_vector(fem.form(m * model.dS(A2))) for m in mean]


class Supported:
    """x = B^{-1} b on the admissible space of model.support, for the bilinear form `form` of B.

    `update()` re-assembles B from the form's current coefficients into the same matrices and factorizes
    it again in the same KSP (numerically only): the nonlinear solid's tangent, when a load step needs its
    own (reference/nonlinear.py)."""

    def __init__(self, model, form, factorization: str = FACTORIZATION, ordering: str | None = ORDERING):
        """factorization: "cholesky" (B symmetric, as every form here is) or "lu"; ordering: MUMPS's
        fill-reducing ordering (ORDERINGS; None: its own choice)."""
        self.model, self.form = model, form
        self.bcs = dirichlet(model)         # rigid-arm: u = 0 on A1 (the clamped problem)
        self.rigid_arm = model.support == "rigid-arm"
        if self.rigid_arm:
            # One assembly: B_full (no boundary conditions, for the energy of the arm's rotation), and B
            # from it with the constrained rows and columns zeroed and 1 on their diagonal, the matrix
            # that assembly with the conditions gives, entry for entry.
            self._constrained = np.unique(np.concatenate(
                [bc.dof_indices()[0][:bc.dof_indices()[1]] for bc in self.bcs])).astype(PETSc.IntType)
            self.B_full = fenicsx.assemble_matrix(form)
            self.B = self.B_full.copy()
            self.B.zeroRowsColumnsLocal(self._constrained, diag=1.0)
        else:
            self.B_full = None
            self.B = fenicsx.assemble_matrix(form, self.bcs)
        self.ksp = direct_solver(self.B, model.comm, factorization, ordering)
        self.work = self.new_vector()
        self._fixed = None                                # the Dirichlet rows' mask (solve_block)
        if self.rigid_arm:
            self._lift_setup()
            self._superposition()

    def new_vector(self) -> PETSc.Vec:
        return fenicsx.new_vector(self.model.V)

    def update(self) -> None:
        """B from the form's current coefficients (same sparsity), factorized again, the superposition
        (u_theta, u_G, the 3 x 3 system) recomputed."""
        if self.rigid_arm:
            fenicsx.reassemble_matrix(self.B_full, self.form)
            self.B_full.copy(self.B, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
            self.B.zeroRowsColumnsLocal(self._constrained, diag=1.0)
        else:
            fenicsx.reassemble_matrix(self.B, self.form, self.bcs)
        self.ksp.setOperators(self.B)
        self.ksp.setUp()
        if self.rigid_arm:
            self._superposition()

    def _lift_setup(self):
        """g: the arm rotation theta = 1 on the A1 dofs, zero elsewhere; the conditions of the lift."""
        model = self.model
        lift = arm_rotation(model)
        self._lift_bcs = [fem.dirichletbc(lift, a1_dofs(model))] + symmetry(model)
        self._g = self.new_vector()
        self._g.set(0.0)
        fenicsx.set_bc(self._g, self._lift_bcs[:1])
        self.G = pin_functionals(model)
        self.u_theta = self.new_vector()
        self.u_G = [self.new_vector() for _ in self.G]
        self._Bu = self.new_vector()

    def _superposition(self):
        # the lifting: b = -B_full g off the conditions' rows, their values on them
        b = self.work
        self.B_full.mult(self._g, b)
        b.scale(-1.0)
        fenicsx.set_bc(b, self._lift_bcs)
        self._clamped_solve(b, self.u_theta)
        self.B_full.mult(self.u_theta, self._Bu)
        for G, uG in zip(self.G, self.u_G):
            self._clamped_solve(G, uG)
        ut, Bu, (Gx, Gy), (uGx, uGy) = self.u_theta, self._Bu, self.G, self.u_G
        self.matrix = np.array([[ut.dot(Bu), -Gx.dot(ut), -Gy.dot(ut)],
                                [Gx.dot(ut), Gx.dot(uGx), Gx.dot(uGy)],
                                [Gy.dot(ut), Gy.dot(uGx), Gy.dot(uGy)]])

    def _clamped_solve(self, b: PETSc.Vec, x: PETSc.Vec) -> None:
        """x = B_c^{-1} b, b's Dirichlet rows already set."""
        self.ksp.solve(b, x)
        reason = self.ksp.getConvergedReason()
        if reason < 0:
            raise ProblemError(f"linear solve failed (KSP reason {reason}); the supports may not hold "
                               "the boom (a rigid-body motion left free)")

    def solve(self, b: PETSc.Vec, x: PETSc.Vec) -> np.ndarray:
        """x = B^{-1} b on the admissible space; b is a full load vector (its A1 rows included).

        Returns the support unknowns (theta, F_x, F_y) of the rigid arm, empty for Dirichlet supports."""
        b.copy(self.work)
        fenicsx.set_bc(self.work, self.bcs)
        self._clamped_solve(self.work, x)
        if not self.rigid_arm:
            return np.zeros(0)
        rhs = np.array([b.dot(self.u_theta), -self.G[0].dot(x), -self.G[1].dot(x)])
        unknowns = np.linalg.solve(self.matrix, rhs)
        x.maxpy(unknowns, [self.u_theta, *self.u_G])
        return unknowns

    def solve_block(self, b: np.ndarray) -> np.ndarray:
        """X = B^{-1} b column by column for the owned rows b (n_local, k): `solve` of each column, the
        k clamped solves in one MUMPS call (MatMatSolve on the factor; several right-hand sides cost
        less per column than one at a time)."""
        b = np.asarray(b, dtype=PETSc.ScalarType)
        if self._fixed is None:                          # the Dirichlet rows (all values 0): set_bc of ones
            ones = self.new_vector()
            ones.set(1.0)
            fenicsx.set_bc(ones, self.bcs)
            self._fixed = ones.array_r == 0.0
            ones.destroy()
        rhs = np.array(b, order="F")
        rhs[self._fixed] = 0.0
        x = self._mat_solve(rhs)
        if not self.rigid_arm:
            return x
        comm = self.model.comm
        ut, (Gx, Gy) = self.u_theta.array_r, (G.array_r for G in self.G)
        rows = comm.allreduce(np.vstack([ut @ b, -(Gx @ x), -(Gy @ x)]), op=MPI.SUM)
        unknowns = np.linalg.solve(self.matrix, rows)
        x += np.column_stack([ut, self.u_G[0].array_r, self.u_G[1].array_r]) @ unknowns
        return x

    def _mat_solve(self, rhs: np.ndarray) -> np.ndarray:
        """B_c^{-1} rhs (owned rows, Dirichlet rows set) for all columns at once."""
        n, k = rhs.shape
        comm = self.model.comm
        N = comm.allreduce(n, op=MPI.SUM)
        B = PETSc.Mat().createDense([(n, N), (PETSc.DECIDE, k)], array=rhs, comm=comm)
        X = PETSc.Mat().createDense([(n, N), (PETSc.DECIDE, k)], comm=comm)
        X.setUp()
        B.assemble()
        X.assemble()
        self.ksp.getPC().getFactorMatrix().matSolve(B, X)
        x = np.array(X.getDenseArray(), order="F", copy=True)
        B.destroy()
        X.destroy()
        if not np.all(np.isfinite(x)):
            raise ProblemError("linear solve failed (not finite); the supports may not hold the boom "
                               "(a rigid-body motion left free)")
        return x

    def destroy(self) -> None:
        """Free the factorization (PETSc memory is not returned by Python's garbage collector alone)."""
        self.ksp.destroy()
        self.B.destroy()
        if self.B_full is not None:
            self.B_full.destroy()
