"""The one place where the dolfinx versions this project runs on differ: 0.5.2 (Debian 12, numpy 1.24,
Python 3.11), 0.9.x (Debian 13, numpy 2, Python 3.13) and 0.11 (pip's wheels, Python 3.12 or newer), the same
code on all three (docs/usage.md "Supported
dolfinx versions"; `make test`, `make test-debian13`).

Every difference between them that reference/, meshes/ and verify/studies/picture.py meet is a function here,
its comment naming the dolfinx version that introduced it; the code tests the version where the
newer call did not exist before it, nothing else (no third-party compatibility layer). What these
modules call from dolfinx directly is the same in both: fem.form, fem.Function (x.array,
x.scatter_forward, interpolate, eval), fem.Constant, fem.dirichletbc, DirichletBC.dof_indices,
fem.assemble_scalar, fem.Expression, mesh.locate_entities(_boundary), index maps, io.XDMFFile.

Not dolfinx, and the same for the calls used here on both sides: petsc4py 3.18 / 3.22 (KSP, PC with
MUMPS, Vec and Mat, Mat.createPython, IS.createStride), slepc4py 3.18 / 3.22 (EPS: setOperators,
setProblemType, setWhichEigenpairs, setDimensions, setTolerances, solve, getConverged, getEigenpair),
mpi4py 3.1 / 4.0 (COMM_WORLD, allreduce, bcast, allgather of Python objects; mesh.comm is an mpi4py
communicator in both dolfinx versions, and KSP/EPS/Mat take it as it is), gmsh 4.8 / 4.13 (the calls
of meshes/boom_mesh.py).
"""
from __future__ import annotations

import contextlib
import signal
import threading

# MPI first: pip's dolfinx wheels link libmpi.so.12, which lies in the mpich wheel's lib/ in the venv, off the
# loader's path; mpi4py loads it from there, and dolfinx's and PETSc's extensions then find it loaded (no
# LD_LIBRARY_PATH). Debian's stacks need no such order, and it does no harm there. Every module that imports
# dolfinx or petsc4py imports mpi4py before them.
from mpi4py import MPI  # noqa: F401, I001

import dolfinx
import numpy as np
from dolfinx import fem, geometry, la
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from meshes.boom_mesh import gmsh_session
from meshes.gmsh_import import import_gmsh

VERSION = tuple(int(part) for part in dolfinx.__version__.split(".")[:2])   # (0, 5), (0, 9) or (0, 11)

import_gmsh()                   # before dolfinx's gmsh module imports it: Ctrl-C kept (meshes.gmsh_import)
if VERSION >= (0, 10):          # 0.10 renamed dolfinx.io.gmshio to dolfinx.io.gmsh
    from dolfinx.io import gmsh as gmshio
else:                           # a submodule: `import dolfinx.io` alone does not load it in 0.5.2
    from dolfinx.io import gmshio


def _python_sigpipe() -> None:
    """SIGPIPE back to Python's own (ignored: a write to a closed pipe raises BrokenPipeError). PETSc's
    initialization installs a handler that aborts the process on it, so a solid job whose campaign was
    killed died at its next line of output, before it could remove its job folder
    (reference/__main__.py watch_parent). Only the main thread may set a handler."""
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_IGN)


_python_sigpipe()


# --- Function spaces -------------------------------------------------------------------------------

def vector_space(mesh, family: str = "Lagrange", degree: int = 2, components: int = 3):
    """A vector-valued space. 0.7 added fem.functionspace(mesh, (family, degree, shape)) and deprecated
    fem.VectorFunctionSpace(mesh, (family, degree)); 0.8 removed the latter."""
    if VERSION >= (0, 7):
        return fem.functionspace(mesh, (family, degree, (components,)))
    return fem.VectorFunctionSpace(mesh, (family, degree), dim=components)


def scalar_space(mesh, family: str, degree: int):
    """A scalar space. 0.7 added fem.functionspace(mesh, (family, degree)); the call
    fem.FunctionSpace(mesh, (family, degree)) of 0.5 was deprecated in 0.7 and is gone in 0.8 (there
    FunctionSpace is the class that functionspace builds)."""
    if VERSION >= (0, 7):
        return fem.functionspace(mesh, (family, degree))
    return fem.FunctionSpace(mesh, (family, degree))


def cell_dofs(V) -> np.ndarray:
    """V's dofs per cell, an array (cells, dofs per cell): dofmap.list is that array since 0.7, an
    AdjacencyList (flat .array) in 0.5."""
    dofs = V.dofmap.list
    if VERSION >= (0, 7):
        return np.asarray(dofs)
    return dofs.array.reshape(dofs.num_nodes, -1)


def geometry_nodes(mesh) -> np.ndarray:
    """The mesh's geometry nodes per cell, an array (cells, nodes per cell): geometry.dofmap is that
    array since 0.7, an AdjacencyList in 0.5."""
    nodes = mesh.geometry.dofmap
    if VERSION >= (0, 7):
        return np.asarray(nodes).reshape(nodes.shape[0], -1)
    return nodes.array.reshape(nodes.num_nodes, -1)


def locate_dofs_topological(V, dim: int, entities):
    """fem.locate_dofs_topological: from 0.8 on it needs the connectivities entity -> cell and cell ->
    entity computed beforehand (0.5 computed them itself); computing them twice costs nothing."""
    topology = V.mesh.topology
    topology.create_connectivity(dim, topology.dim)
    topology.create_connectivity(topology.dim, dim)
    return fem.locate_dofs_topological(V, dim, entities)


# --- gmsh input ------------------------------------------------------------------------------------

def read_msh(path, comm):
    """(mesh, cell tags, facet tags) of a .msh file: gmsh reads it on rank 0 of comm, dolfinx distributes it.

    gmshio.model_to_mesh(gmsh.model, comm, rank, gdim=3) returns that triple in 0.5 and 0.9; from 0.10 (as
    dolfinx.io.gmsh) a MeshData, a named tuple that begins with the same three. gmshio.read_from_msh would
    do all of it from 0.9, but Debian 12's 0.5.2 fails in it (a NameError of its packaging), so every version
    takes this way.
    gmsh itself through meshes.boom_mesh.gmsh_session (which keeps Ctrl-C working under gmsh 4.13)."""

    gmsh = import_gmsh()

    with gmsh_session() if comm.rank == 0 else contextlib.nullcontext():
        if comm.rank == 0:
            gmsh.merge(str(path))
        mesh, cell_tags, facet_tags = gmshio.model_to_mesh(gmsh.model, comm, 0, gdim=3)[:3]
    return mesh, cell_tags, facet_tags


# --- PETSc vectors, assembly and solvers (dolfinx.fem.petsc) ----------------------------------------

def petsc_vector(u) -> PETSc.Vec:
    """The PETSc vector that shares the values of the Function u (owned and ghosts): u.x.petsc_vec since
    0.8, u.vector before (deprecated in 0.8, removed in 0.9)."""
    return u.x.petsc_vec if VERSION >= (0, 8) else u.vector


def new_vector(V) -> PETSc.Vec:
    """A ghosted PETSc vector with V's parallel layout: la.create_petsc_vector(index map, block size) in
    0.5 and 0.9; from 0.10 la.petsc.create_vector([(index map, block size)])."""
    if VERSION >= (0, 10):
        from dolfinx.la import petsc as la_petsc        # a submodule that `from dolfinx import la` does not load
        return la_petsc.create_vector([(V.dofmap.index_map, V.dofmap.index_map_bs)])
    return la.create_petsc_vector(V.dofmap.index_map, V.dofmap.index_map_bs)


_DIAGONAL = "diag" if VERSION >= (0, 10) else "diagonal"     # assemble_matrix's keyword for the Dirichlet diagonal


def assemble_matrix(form, bcs=(), diagonal: float = 1.0) -> PETSc.Mat:
    """A bilinear form's matrix, finalized, Dirichlet rows and columns zero with `diagonal` on the
    diagonal: fem.petsc.assemble_matrix(form, bcs=, diagonal=) in 0.5 and 0.9; 0.10 renamed diagonal to
    diag."""
    A = fem_petsc.assemble_matrix(form, bcs=list(bcs), **{_DIAGONAL: diagonal})
    A.assemble()
    return A


def reassemble_matrix(A: PETSc.Mat, form, bcs=(), diagonal: float = 1.0) -> None:
    """A's values replaced by the bilinear form's, its sparsity kept, Dirichlet rows and columns as in
    assemble_matrix: fem.petsc.assemble_matrix(A, form, bcs=, diagonal=) into an existing matrix, the same
    in 0.5 and 0.9, diag= from 0.10 (assemble_matrix)."""
    A.zeroEntries()
    fem_petsc.assemble_matrix(A, form, bcs=list(bcs), **{_DIAGONAL: diagonal})
    A.assemble()


def assemble_vector(form) -> PETSc.Vec:
    """A linear form's vector, the ghosts' contributions added to their owners: fem.petsc.assemble_vector
    and ghostUpdate, the same in 0.5 and 0.9."""
    b = fem_petsc.assemble_vector(form)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    return b


def apply_lifting(b: PETSc.Vec, form, bcs) -> None:
    """b -= A g for the Dirichlet values g of bcs on the bilinear form A, then b = g on their rows:
    fem.petsc.apply_lifting(b, [form], [bcs]) and set_bc(b, bcs) in 0.5 and 0.9 (0.9 renamed their
    keyword scale to alpha, which is not used here)."""
    fem_petsc.apply_lifting(b, [form], [list(bcs)])
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    fem_petsc.set_bc(b, list(bcs))


def set_bc(b: PETSc.Vec, bcs) -> None:
    """b = the Dirichlet values on their rows: fem.petsc.set_bc(b, bcs), the same in 0.5 and 0.9."""
    fem_petsc.set_bc(b, list(bcs))


class Newton:
    """Newton's method for residual(u) = 0 with the Jacobian `jacobian`, stopped on the increment: ||du|| <= rtol
    ||u|| or ||du|| <= atol, at most max_it iterations, no line search. `krylov_solver` is its linear solver's
    KSP (to be made direct); solve(u) -> (iterations, converged), u updated in place.

    0.5 and 0.9: fem.petsc.NonlinearProblem(F, u, bcs, J=) with nls.petsc.NewtonSolver(comm, problem) and its
    "incremental" criterion. 0.10 deprecated that pair (the problem class renamed NewtonSolverNonlinearProblem)
    for fem.petsc.NonlinearProblem over PETSc's SNES: newtonls without a line search, with NewtonSolver's
    increment test as its convergence test (SNES's own tests on the residual left out)."""

    def __init__(self, comm, residual, u, bcs, jacobian, rtol: float, atol: float, max_it: int):
        if VERSION >= (0, 10):
            options = {"snes_type": "newtonls", "snes_linesearch_type": "basic", "snes_max_it": max_it,
                       "snes_error_if_not_converged": False}
            self._problem = fem_petsc.NonlinearProblem(residual, u, bcs=list(bcs), J=jacobian, petsc_options=options,
                                                       petsc_options_prefix=f"boomcheck_newton_{id(self)}_")
            self._atol = atol
            self.krylov_solver = self._problem.solver.getKSP()
            self._problem.solver.setConvergenceTest(self._increment_test)
        else:
            from dolfinx.nls import petsc as nls_petsc              # a submodule `import dolfinx` does not load
            self._newton = nls_petsc.NewtonSolver(comm, fem_petsc.NonlinearProblem(residual, u, list(bcs), J=jacobian))
            self._newton.convergence_criterion = "incremental"
            self._newton.rtol, self._newton.atol, self._newton.max_it = rtol, atol, max_it
            self._newton.error_on_nonconvergence = False
            self.krylov_solver = self._newton.krylov_solver
        self.rtol, self.max_it = rtol, max_it

    def _increment_test(self, snes, its, norms):
        """SNES's test as NewtonSolver's "incremental" one: the increment's norm against rtol ||u|| and atol."""
        if its == 0:
            return PETSc.SNES.ConvergedReason.ITERATING
        _, du_norm, _ = norms                                       # (||u||, ||du||, ||F||)
        u_norm = snes.getSolution().norm()
        if du_norm <= self._atol or du_norm <= self.rtol * u_norm:
            return PETSc.SNES.ConvergedReason.CONVERGED_SNORM_RELATIVE
        if its >= self.max_it:
            return PETSc.SNES.ConvergedReason.DIVERGED_MAX_IT
        return PETSc.SNES.ConvergedReason.ITERATING

    def solve(self, u) -> tuple[int, bool]:
        if VERSION >= (0, 10):
            self._problem.solve()
            snes = self._problem.solver
            return snes.getIterationNumber(), snes.getConvergedReason() > 0
        return self._newton.solve(u)


# --- Expressions, interpolation, point evaluation ----------------------------------------------------

def interpolation_points(V) -> np.ndarray:
    """The reference points at which fem.Expression is evaluated to interpolate into V: the element's
    interpolation_points() is a method in 0.5 and 0.9, a property from 0.10."""
    points = V.element.interpolation_points
    return points() if callable(points) else points


def interpolated(V, expr, name: str):
    """A Function of V named `name` holding the UFL expression expr (fem.Expression, the same call in
    0.5 and 0.9)."""
    f = fem.Function(V, name=name)
    f.interpolate(fem.Expression(expr, interpolation_points(V)))
    return f


def colliding_cells(mesh, points: np.ndarray):
    """The cells (owned and ghosts) that hold each point (n x 3), an AdjacencyList. 0.7 replaced the
    constructor geometry.BoundingBoxTree(mesh, dim) by geometry.bb_tree(mesh, dim) and renamed
    compute_collisions(tree, points) to compute_collisions_points; compute_colliding_cells is the same."""
    dim = mesh.topology.dim
    if VERSION >= (0, 7):
        candidates = geometry.compute_collisions_points(geometry.bb_tree(mesh, dim), points)
    else:
        candidates = geometry.compute_collisions(geometry.BoundingBoxTree(mesh, dim), points)
    return geometry.compute_colliding_cells(mesh, candidates, points)


# --- Output ----------------------------------------------------------------------------------------

def vtk_mesh(V):
    """(topology, cell types, points) of V's dofs for pyvista: plot.vtk_mesh since 0.7,
    plot.create_vtk_mesh before."""
    from dolfinx import plot

    if VERSION >= (0, 7):
        return plot.vtk_mesh(V)
    return plot.create_vtk_mesh(V)
