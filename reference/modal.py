"""The solid boom's modes and the modal data of its luffing motion (dolfinx, SLEPc).

The dynamic reference (BENCHMARK.md sec. 6) in the rotating boom frame of reference/solid_dynamics.py:
linear elastodynamics with constant matrices and loads that are fixed vectors times known functions
of phi(t),

    M u_tt + K u = sin(phi) F_x + cos(phi) F_y + F_M                      (gravity turned by phi, M_B)
                 - phi_ddot M J (r + u) + phi_dot^2 M P (r + u)             (Euler, centrifugal)
                 - 2 phi_dot M J u_t                                        (Coriolis)

with r = X - O, J w = e_z x w, P w = (w_x, w_y, 0), F_x, F_y the unit gravity loads (the tip mass's
weight included) and the supports of reference/supports.py. This module reduces it to modal data;
reference/modal_response.py integrates the modal equations and knows nothing of dolfinx.

Modes: K phi_i = omega_i^2 M phi_i on the admissible space (of the symmetric half model for the
luffing: every load is symmetric about z = 0, so only the symmetric, in-plane modes are excited and
only they are computed), the first `count` by SLEPc (Krylov-Schur
on the shift-invert operator T = K_s^{-1} M about 0, K_s^{-1} the supported solve), then a
Rayleigh-Ritz step on the converged vectors (of T in the M inner product, scipy eigh), so that Phi is
M-orthonormal to round-off and omega_i are Ritz values. Modal data, all small dense arrays:

    omega (K,)           rad/s
    tip   (K,)           c . phi_i: the tip deflection w (u_y at (L, 0, 0)) of each mode
    load[j] (K,)         Phi^T F_j for F_j in F_x, F_y, F_M, M J r, M P r
    G, Pm (K, K)         Phi^T M J Phi (skew), Phi^T M P Phi (symmetric)
    static[j]            c . K_s^{-1} F_j: the exact static tip response of each fixed load
    static_J, static_P   c . K_s^{-1} M J Phi, c . K_s^{-1} M P Phi (K,)

The static rows come from one extra solve: K_s^{-1} is symmetric on the admissible space
(reference/supports.py), so c . K_s^{-1} F = z . F with z = K_s^{-1} c, the response to the tip
functional c as a load. They give the static (mode-acceleration) correction of the truncated modes.
"""
from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from problem.boom import Boom, ProblemError
from meshes.boom_mesh import ARM, BOOM, TIP
from reference.solid import Model, load_vector, stiffness_ufl, unit_loads
from reference import fenicsx
from reference.supports import Supported
from reference.versions import imported_versions

EIGEN_TOLERANCE = 1e-12


def cross_ez(w: np.ndarray) -> np.ndarray:
    """e_z x w on interleaved (x, y, z) dof values (the Euler load's direction for a unit dOmega)."""
    out = np.zeros_like(w)
    out[0::3], out[1::3] = -w[1::3], w[0::3]
    return out


def in_plane(w: np.ndarray) -> np.ndarray:
    """-e_z x (e_z x w) = (w_x, w_y, 0): the centrifugal load's direction for a unit Omega^2."""
    out = w.copy()
    out[2::3] = 0.0
    return out


def hinge_vector(model: Model) -> np.ndarray:
    """r = X - O (owned nodal values, interleaved): the position from the hinge O = (0, -H, 0)."""
    r = fem.Function(model.V)
    H = model.boom.hinge_offset
    r.interpolate(lambda x: np.vstack([x[0], x[1] + H, x[2]]))
    return fenicsx.petsc_vector(r).array_r.copy()


def mass_ufl(model: Model):
    """rho in the boom (and in the stiff arm, which has inertia there), m / (h w) on the tip face."""
    boom = model.boom
    u, v = ufl.TrialFunction(model.V), ufl.TestFunction(model.V)
    m = boom.density * ufl.inner(u, v) * model.dx(BOOM)
    if model.support == "stiff-arm":
        m += boom.density * ufl.inner(u, v) * model.dx(ARM)
    if boom.tip_mass > 0.0:
        m += boom.tip_mass / boom.area * ufl.inner(u, v) * model.ds(TIP)
    return m


def point_functional(model: Model, component: int = 1) -> PETSc.Vec:
    """c with c . u = u_component at the tip point (L, 0, 0) for every u of the Q2 space."""
    V = model.V
    c = fenicsx.new_vector(V)
    c.set(0.0)
    f = fem.Function(V)                               # collective: on every rank
    if model.tip_cell:
        cell = model.tip_cell[0]
        with c.localForm() as local:
            for node in V.dofmap.cell_dofs(cell):
                dof = 3 * node + component
                f.x.array[:] = 0.0
                f.x.array[dof] = 1.0
                local.array[dof] = f.eval(model.tip_point, [cell]).reshape(-1)[component]
    c.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    return c


class _ShiftInvert:
    """PETSc shell: y = K_s^{-1} M x."""

    def __init__(self, stiffness: Supported, M: PETSc.Mat):
        self.stiffness, self.M = stiffness, M
        self.Mx = stiffness.new_vector()

    def mult(self, mat, x, y):
        self.M.mult(x, self.Mx)
        self.stiffness.solve(self.Mx, y)


class ModalModel:
    """K, M (with the supports), the fixed loads and the eigen solver of one (boom, level, support)."""

    def __init__(self, boom: Boom, level: str, support: str = "rigid-arm", half: bool | None = None):
        """half: as for reference/solid.py's Model (the symmetric half, whose modes are the in-plane
        ones that the luffing loads excite, by default where the support allows it)."""
        start = time.perf_counter()
        self.level, self.support = level, support
        self.model = model = Model(boom, level, support, half=half)
        self.comm = model.comm
        k_form = fem.form(stiffness_ufl(model))
        self.stiffness = Supported(model, k_form)          # K_s^{-1}: one factorization for every tip mass
        self._x, self._y = self.stiffness.new_vector(), self.stiffness.new_vector()
        self.n_local = self._x.getLocalSize()
        self.r = hinge_vector(model)
        self.unit = {name: load_vector(model, load).array_r.copy() for name, load in unit_loads(boom).items()}
        self.c = point_functional(model)
        z = self.stiffness.new_vector()
        self.stiffness.solve(self.c, z)
        self.z = z.array_r.copy()
        self.M = None
        self.set_tip_mass(boom.tip_mass)
        self.setup_seconds = time.perf_counter() - start

    def set_tip_mass(self, tip_mass: float) -> None:
        """M and the loads of the boom with this tip mass (K and its factorization stay)."""
        model = self.model
        model.boom = self.boom = model.boom.with_(tip_mass=tip_mass)
        if self.M is not None:
            self.M.destroy()
        self.M = fenicsx.assemble_matrix(fem.form(mass_ufl(model)))
        unit, m = self.unit, tip_mass
        self.loads = {"gravity_x": unit["gravity_x"] + m * unit["tip_x"],
                      "gravity_y": unit["gravity_y"] + m * unit["tip_y"],
                      "moment": unit["moment"],
                      "euler": self.mass_times(cross_ez(self.r)), "centrifugal": self.mass_times(in_plane(self.r))}

    @property
    def dofs(self) -> int:
        return self.model.dofs

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        return self.comm.allreduce(float(a @ b), op=MPI.SUM)

    def _times(self, A: PETSc.Mat, x: np.ndarray) -> np.ndarray:
        self._x.array[:] = x
        A.mult(self._x, self._y)
        return self._y.array_r.copy()

    def mass_times(self, x: np.ndarray) -> np.ndarray:
        return self._times(self.M, x)

    def tip_deflection(self, u: np.ndarray) -> float:
        return self.dot(self.c.array_r, u)

    def static_response(self, F: np.ndarray) -> np.ndarray:
        """u = K_s^{-1} F (owned values), the supported static solve."""
        self._x.array[:] = F
        self.stiffness.solve(self._x, self._y)
        return self._y.array_r.copy()

    def eigenvectors(self, count: int) -> np.ndarray:
        """The first `count` converged eigenvectors of T = K_s^{-1} M (columns, owned rows), by SLEPc."""
        from slepc4py import SLEPc
        n = self.n_local
        N = self.comm.allreduce(n, op=MPI.SUM)
        T = PETSc.Mat().createPython([(n, N), (n, N)], comm=self.comm)
        T.setPythonContext(_ShiftInvert(self.stiffness, self.M))
        T.setUp()
        eps = SLEPc.EPS().create(self.comm)
        eps.setOperators(T)
        eps.setProblemType(SLEPc.EPS.ProblemType.NHEP)
        eps.setWhichEigenpairs(SLEPc.EPS.Which.LARGEST_MAGNITUDE)
        eps.setDimensions(count, max(2 * count + 10, 20))
        eps.setTolerances(EIGEN_TOLERANCE, 1000)
        eps.solve()
        found = eps.getConverged()
        if found < count:
            raise ProblemError(f"SLEPc converged {found} of {count} modes of level {self.level!r}; "
                               "ask for fewer modes")
        x = self.stiffness.new_vector()
        X = np.empty((n, found))
        for i in range(found):
            eps.getEigenpair(i, x)
            X[:, i] = x.array_r
        eps.destroy()
        T.destroy()
        return X

    def modes(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """(omega, Phi) of the first `count` modes, ascending, M-orthonormal (Rayleigh-Ritz).

        The Ritz step is on T = K_s^{-1} M in the M inner product, X^T M T X v = mu X^T M X v,
        omega^2 = 1 / mu: through the supported solve, not through products with K, whose round-off
        (K of this slender boom is ill-conditioned) would move the first frequency by ~1e-10."""
        X = self.eigenvectors(count)
        MX = np.column_stack([self.mass_times(x) for x in X.T])
        TX = np.column_stack([self.static_response(m) for m in MX.T])
        Ar = self.comm.allreduce(MX.T @ TX, op=MPI.SUM)
        Br = self.comm.allreduce(X.T @ MX, op=MPI.SUM)
        mu, V = scipy.linalg.eigh(0.5 * (Ar + Ar.T), 0.5 * (Br + Br.T))
        keep = np.argsort(mu)[::-1][:count]                  # the largest mu: the lowest frequencies
        return 1.0 / np.sqrt(mu[keep]), X @ V[:, keep]

    def in_plane_share(self, Phi: np.ndarray) -> np.ndarray:
        """Per mode, the share of its kinetic energy phi^T M phi in u_x and u_y."""
        out = []
        for phi in Phi.T:
            Mphi = self.mass_times(phi)
            z = phi.copy()
            z[0::3] = z[1::3] = 0.0
            out.append(1.0 - self.dot(z, Mphi) / self.dot(phi, Mphi))
        return np.array(out)

    def modal_data(self, count: int) -> dict:
        """The modal data of the module docstring for the first `count` modes (JSON-ready)."""
        start = time.perf_counter()
        omega, Phi = self.modes(count)
        eigen_seconds = time.perf_counter() - start
        proj = lambda F: self.comm.allreduce(Phi.T @ F, op=MPI.SUM)
        MJPhi = np.column_stack([self.mass_times(cross_ez(phi)) for phi in Phi.T])
        MPPhi = np.column_stack([self.mass_times(in_plane(phi)) for phi in Phi.T])
        tip = self.comm.allreduce(self.c.array_r @ Phi, op=MPI.SUM)
        data = {
            "level": self.level, "support": self.support, "dofs": self.dofs, "ranks": self.comm.size,
            "tip_mass": self.boom.tip_mass, "count": count,
            "omega": omega.tolist(), "frequency_hz": (omega / (2 * math.pi)).tolist(),
            "in_plane_share": self.in_plane_share(Phi).tolist(),
            "tip": tip.tolist(),
            "load": {name: proj(F).tolist() for name, F in self.loads.items()},
            "G": proj(MJPhi).tolist(), "Pm": proj(MPPhi).tolist(),
            "static": {name: self.dot(self.z, F) for name, F in self.loads.items()},
            "static_J": self.comm.allreduce(self.z @ MJPhi, op=MPI.SUM).tolist(),
            "static_P": self.comm.allreduce(self.z @ MPPhi, op=MPI.SUM).tolist(),
            "setup_seconds": self.setup_seconds, "eigen_seconds": eigen_seconds,
        }
        return data


def natural_modes(boom: Boom, level: str, count: int = 4, support: str = "rigid-arm",
                  model: ModalModel | None = None):
    """[(Hz, kind, in-plane share)] of the first `count` modes of the supported solid boom at rest,
    in- and out-of-plane (the whole section is meshed)."""
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ProblemError(f"count must be a positive whole number, got {count!r}")
    model = model or ModalModel(boom, level, support, half=False)
    omega, Phi = model.modes(count)
    share = model.in_plane_share(Phi)
    return [(w / (2 * math.pi), "in-plane" if s > 0.5 else "out-of-plane", s) for w, s in zip(omega, share)]


def natural_frequencies(boom: Boom, level: str, count: int = 4, support: str = "rigid-arm",
                        model: ModalModel | None = None) -> list[tuple[float, str]]:
    """The first `count` natural frequencies (Hz), each labelled "in-plane" or "out-of-plane"."""
    return [(f, kind) for f, kind, _ in natural_modes(boom, level, count, support, model)]


# --- The modal data of one level for several tip masses (a "modal" job, reference/jobs.py) ----------

def modal_records(boom: Boom, level: str, masses, count: int, support: str = "rigid-arm", progress=None) -> dict:
    """{"masses": {m: modal data}, ...} of one level: one factorization of K, one eigen solve per mass."""
    say = progress or (lambda text: None)
    start = time.perf_counter()
    model = ModalModel(boom.with_(tip_mass=float(masses[0])), level, support)
    say(f"level {level}: {model.dofs} dofs on {model.comm.size} rank(s), K factorized "
        f"in {model.setup_seconds:.1f} s")
    records = {}
    for m in masses:
        model.set_tip_mass(float(m))
        records[f"{float(m):g}"] = data = model.modal_data(count)
        say(f"level {level}, tip mass {float(m):g} kg: {count} modes in {data['eigen_seconds']:.1f} s, "
            f"{data['frequency_hz'][0]:.4f} .. {data['frequency_hz'][-1]:.1f} Hz")
    return {"level": level, "support": support, "dofs": model.dofs, "ranks": model.comm.size, "count": count,
            "setup_seconds": model.setup_seconds, "seconds": time.perf_counter() - start, "masses": records,
            "mesh": model.model.mesh_path.name, "versions": imported_versions()}
