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
only they are computed), the first `count` by Lanczos on the shift-invert operator T = K_s^{-1} M
about 0 (K_s^{-1} the supported solve, one MUMPS factorization), which is self-adjoint in the M inner
product: an M-orthonormal Krylov basis Q with full reorthogonalization, M Q kept, and the
Rayleigh-Ritz step on the whole basis (Q^T M T Q s = mu Q^T M Q s, scipy eigh) after every
application, until the first `count` Ritz pairs have ||T phi - mu phi||_M <= 1e-12 mu by the Lanczos
relation (ModalModel.lanczos; one solve per basis vector and none after it; a thick restart on the
best Ritz vectors when the basis reaches LANCZOS_COLUMNS_PER_MODE vectors per mode), so that Phi is
M-orthonormal to round-off and omega_i = mu_i^(-1/2) are Ritz values. SLEPc's Krylov-Schur with a
Ritz step on its converged vectors (ModalModel.modes(method="slepc")) is kept as the cross-check.
M = M_0 + m M_tip is assembled once per part; a tip mass changes only M. Modal data, all small dense
arrays:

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
from mpi4py import MPI               # before dolfinx and PETSc: reference/fenicsx.py, "MPI first"
from dolfinx import fem
from petsc4py import PETSc

from problem.boom import Boom, ProblemError
from meshes.boom_mesh import ARM, BOOM, TIP
from reference.solid import Model, load_vector, stiffness_ufl, unit_loads
from reference import fenicsx
from reference.supports import Supported
from reference.versions import imported_versions

EIGEN_TOLERANCE = 1e-12
# Block Lanczos's block: one column per supported solve. Blocks of 4 (one multi-column MUMPS solve) took
# less time on the paper's boom but needed about half as many vectors again, and on the box example
# (the thin walls' denser spectrum) they ran out of the basis budget (max_columns) at 500 kg.
LANCZOS_BLOCK = 1
# The basis of block Lanczos, in vectors per mode: the memory it holds is 2 x dofs x this x modes doubles
# (Q and M Q). The paper's boom needs 2 to 3 a mode and never restarts; a thin-walled box about 5, and
# then restarts once or twice, for a few seconds more, where 12 a mode held 1.2 GB on box-100's paper
# level (260 k dofs, 48 modes) and took its job past the 6 GB budget.
LANCZOS_COLUMNS_PER_MODE = 4
# Block Lanczos restarts (thick, ModalModel.lanczos) when its basis is full (max_columns): this many
# restarts at most, then it gives up (with the default basis, 50 x 2.5 solves per mode, some 25 times
# what a boom needs without restarts).
LANCZOS_MAX_RESTARTS = 50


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
    """rho in the boom (and in the stiff arm, which has inertia there), m / A on the tip face."""
    body, tip = mass_parts_ufl(model)
    return body + model.boom.tip_mass * tip if model.boom.tip_mass > 0.0 else body


def mass_parts_ufl(model):
    """(the mass of the boom and arm, that of a unit tip mass): mass_ufl(model) = the first + m the second."""
    boom = model.boom
    u, v = ufl.TrialFunction(model.V), ufl.TestFunction(model.V)
    m = boom.density * ufl.inner(u, v) * model.dx(BOOM)
    if model.support == "stiff-arm":
        m += boom.density * ufl.inner(u, v) * model.dx(ARM)
    return m, 1.0 / boom.area * ufl.inner(u, v) * model.ds(TIP)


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
        self.c = model.tip_functional()
        z = self.stiffness.new_vector()
        self.stiffness.solve(self.c, z)
        self.z = z.array_r.copy()
        self.M, self._mass_parts = None, None
        self.set_tip_mass(boom.tip_mass)
        self.setup_seconds = time.perf_counter() - start

    def set_tip_mass(self, tip_mass: float) -> None:
        """M and the loads of the boom with this tip mass (K and its factorization stay).

        M = M_0 + m M_tip: the boom's (and arm's) mass and that of a unit tip mass on the tip face,
        each assembled once; nothing is done again for the tip mass M already has."""
        model = self.model
        if self.M is not None and tip_mass == self.boom.tip_mass:
            return
        model.boom = self.boom = model.boom.with_(tip_mass=tip_mass)
        if self.M is not None:
            self.M.destroy()
        if self._mass_parts is None:
            self._mass_parts = [fenicsx.assemble_matrix(fem.form(form)) for form in mass_parts_ufl(model)]
        body, tip = self._mass_parts
        self.M = body.copy()
        if tip_mass > 0.0:
            self.M.axpy(tip_mass, tip, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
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
            iterations, (_, ncv, _) = eps.getIterationNumber(), eps.getDimensions()
            eps.destroy()
            T.destroy()
            raise ProblemError(f"SLEPc Krylov-Schur: {found} of {count} modes of level {self.level!r} converged "
                               f"after {iterations} iterations with a {ncv}-vector basis; ask for fewer modes")
        x = self.stiffness.new_vector()
        X = np.empty((n, found))
        for i in range(found):
            eps.getEigenpair(i, x)
            X[:, i] = x.array_r
        eps.destroy()
        T.destroy()
        return X

    def mass_block(self, X: np.ndarray) -> np.ndarray:
        """M X for a block of columns (owned rows): one sparse-dense product, M read once for all."""
        n, k = X.shape
        D = PETSc.Mat().createDense([(n, PETSc.DECIDE), (PETSc.DECIDE, k)], array=np.asfortranarray(X),
                                    comm=self.comm)
        D.assemble()
        C = self.M.matMult(D)
        out = np.array(C.getDenseArray(), copy=True)
        C.destroy()
        D.destroy()
        return out

    def _gram(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """A^T B over all ranks."""
        return self.comm.allreduce(A.T @ B, op=MPI.SUM)

    def _orthonormal(self, W: np.ndarray, Q: np.ndarray, MQ: np.ndarray, first: np.ndarray | None = None):
        """(V, MV, R): W made M-orthogonal to the M-orthonormal Q (classical Gram-Schmidt twice,
        first = MQ^T W if known) and M-orthonormal by the eigen-decomposition of its Gram matrix, so
        that W - Q (..) = V R; directions of W numerically in span(Q) are dropped (V has fewer columns).
        Columns of W nearly dependent among themselves (a block) get the whole step once more."""
        R = None
        for attempt in range(2):
            W = W - Q @ (self._gram(MQ, W) if first is None or attempt else first)
            W = W - Q @ self._gram(MQ, W)
            MW = self.mass_block(W)
            g, U = np.linalg.eigh(0.5 * (self._gram(W, MW) + self._gram(MW, W)))
            keep = g > 1e-26 * g.max() if g.size and g.max() > 0 else np.zeros(g.size, bool)
            spread = g[keep].min() / g.max() if keep.any() else 1.0
            g, U = g[keep], U[:, keep]
            scale = U / np.sqrt(g)
            W, MW = W @ scale, MW @ scale
            step = np.sqrt(g)[:, None] * U.T
            R = step if R is None else step @ R
            if spread > 1e-8:
                break
        return W, MW, R

    def lanczos(self, count: int, block: int = LANCZOS_BLOCK, start: np.ndarray | None = None,
                tolerance: float = EIGEN_TOLERANCE, max_columns: int | None = None,
                max_restarts: int = LANCZOS_MAX_RESTARTS, keep: int | None = None):
        """(mu, Phi, applications) of the `count` largest eigenvalues mu = 1 / omega^2 of T = K_s^{-1} M,
        by block Lanczos in the M inner product with full reorthogonalization:

            T Q_j = Q_1 H_1j + .. + Q_j H_jj + Q_{j+1} R_j,   Q^T M Q = I,

        each block's T Q_j by one multi-column supported solve, Rayleigh-Ritz on the whole space
        (X^T M T X s = mu X^T M X s with X = [Q_1 .. Q_j], X^T M T X from M Q and each new T Q_j, which is
        not kept: its part is in A), stopped
        when the first `count` Ritz pairs have ||T phi - mu phi||_M = ||R_j s_j|| <= tolerance mu (phi
        M-normalized, s_j its coefficients on Q_j). start: the first block (e.g. the modes of a
        neighbouring problem), `block` random (seeded) columns by default.

        When the basis would exceed max_columns (LANCZOS_COLUMNS_PER_MODE vectors per mode by default), a
        thick restart (Wu and Simon): the basis becomes its best `keep` Ritz vectors Y = X S_keep (the
        `count` wanted and half the room past them, at most count / 2 more, by default), M Y, A and B their images
        (S_keep^T A S_keep = Theta, S_keep^T B S_keep = I to round-off), and the expansion goes on from
        the block Q_{j+1} already made M-orthogonal to X, hence to Y. The relation then reads

            T Y = Y Theta + Q_{j+1} C^T,   C = R_j S_j,keep  (s_j,keep: Y's coefficients on Q_j),

        so T y lies in span(Y, Q_{j+1}) like T q of every later column but the last block's, and the
        estimate ||R_j s_j|| on the last block holds after any number of restarts. For that, Y's rows of
        A are the relation's: C for the block Q_{j+1}, 0 for later blocks, not the computed
        (M Y)^T T Q_l. These differ by the M-asymmetry of the computed solve (K's round-off, ~1e-9
        relative on a thin-walled box), which the Gram-Schmidt step still removes from T Q_l; with the
        computed values each restart put that asymmetry back into Y's Ritz pairs and their estimates
        stalled near 1e-10. A basis that never fills (the paper's boom, 2 to 3 vectors per mode) takes
        the path without restarts, bit for bit. After max_restarts restarts (LANCZOS_MAX_RESTARTS) a
        ProblemError names the level, how many of the `count` modes converged and the largest residual
        estimates; so does a max_columns with no room past `count` (keep >= the basis). The restart
        count is left in self.last_restarts, the solves in self.last_applications."""
        n = self.n_local
        N = self.comm.allreduce(n, op=MPI.SUM)
        max_columns = min(N, max_columns or max(LANCZOS_COLUMNS_PER_MODE * count, 100))
        if start is None:
            start = np.random.default_rng(1 + self.comm.rank).standard_normal((n, block))
        capacity = min(max_columns, 3 * count + 2 * block + 2 * np.shape(start)[1])
        Q, MQ = (np.empty((n, capacity), order="F") for _ in range(2))     # T Q is not kept: A holds its part
        A, B = np.empty((capacity, capacity)), np.empty((capacity, capacity))
        V, MV, _ = self._orthonormal(np.asarray(start, dtype=float), Q[:, :0], MQ[:, :0])
        m = applications = restarts = ritz = 0                 # ritz: the restarted basis's leading Ritz vectors
        estimate = coupling = None
        while True:
            k = V.shape[1]
            if m + k > capacity:                              # grow the basis storage
                capacity = min(max_columns, 2 * capacity + k)
                Q, MQ = (np.asfortranarray(np.hstack([X[:, :m], np.empty((n, capacity - m))])) for X in (Q, MQ))
                A, B = (np.pad(X[:m, :m], ((0, capacity - m), (0, capacity - m))) for X in (A, B))
            W = self.stiffness.solve_block(MV)
            applications += k
            Q[:, m:m + k], MQ[:, m:m + k] = V, MV
            m += k
            first = self._gram(MQ[:, :m], W)                  # (M Q)^T T Q_j: a column block of A
            A[:m, m - k:m] = first
            if ritz:                                          # after a restart: Y's rows by the relation
                A[:ritz, m - k:m] = coupling if coupling is not None and coupling.shape[1] == k else 0.0
                coupling = None
            A[m - k:m, :m - k] = A[:m - k, m - k:m].T
            B[:m, m - k:m] = self._gram(Q[:, :m], MV)
            B[m - k:m, :m - k] = B[:m - k, m - k:m].T
            Am, Bm = 0.5 * (A[:m, :m] + A[:m, :m].T), 0.5 * (B[:m, :m] + B[:m, :m].T)
            mu, S = scipy.linalg.eigh(Am, Bm)
            mu, S = mu[::-1], S[:, ::-1]                      # the largest mu: the lowest frequencies
            V, MV, R = self._orthonormal(W, Q[:, :m], MQ[:, :m], first)
            if m >= count:
                estimate = np.linalg.norm(R @ S[m - k:m, :count], axis=0) / mu[:count]
                if np.all(estimate <= tolerance):
                    break
            if m + (V.shape[1] or block) > max_columns:      # the basis is full: a thick restart
                kept = self._restart_size(count, block, max_columns) if keep is None else keep
                if restarts >= max_restarts or not count <= kept < m:
                    raise self._unconverged(count, estimate, tolerance, applications, restarts, max_columns,
                                            kept, m)
                coupling = (R @ S[m - k:m, :kept]).T           # T Y = Y Theta + V coupling^T
                S = S[:, :kept]
                for X in (Q, MQ):
                    X[:, :kept] = X[:, :m] @ S
                A[:kept, :kept], B[:kept, :kept] = S.T @ Am @ S, S.T @ Bm @ S
                m = ritz = kept
                restarts += 1
            if V.shape[1] == 0:                                # an invariant subspace: start afresh
                fresh = np.random.default_rng(m + self.comm.rank).standard_normal((n, block))
                V, MV, _ = self._orthonormal(fresh, Q[:, :m], MQ[:, :m])
        self.last_applications, self.last_restarts = applications, restarts
        return mu[:count], Q[:, :m] @ S[:, :count], applications

    @staticmethod
    def _restart_size(count: int, block: int, max_columns: int) -> int:
        """The Ritz vectors a thick restart keeps: the `count` wanted and half the room past them, at most
        max(count / 2, block) more, so that the next cycle adds at least a block where there is room."""
        room = max_columns - count
        return count + min(max(count // 2, block), (room - block) // 2)

    def _unconverged(self, count, estimate, tolerance, applications, restarts, max_columns, kept, m):
        """The error of a Lanczos run that gives up: level, converged count, the largest residuals."""
        if estimate is None:
            done, worst = 0, "no Ritz pairs to judge yet"
        else:
            done = int(np.sum(estimate <= tolerance))
            order = np.argsort(estimate)[::-1][:3]
            worst = "the largest residuals ||T phi - mu phi||_M / mu are " + ", ".join(
                f"{estimate[i]:.1e} (mode {i + 1})" for i in order) + f" (tolerance {tolerance:g})"
        plural = lambda number, word: f"{number} {word}" + ("" if number == 1 else "s")
        if count <= kept < m:
            why = f"the bound of {plural(restarts, 'restart')}"
        else:
            why = f"a basis of {max_columns} vectors leaves no room to restart on {kept} Ritz vectors"
        return ProblemError(
            f"block Lanczos: {done} of {count} modes of level {self.level!r} converged after "
            f"{plural(applications, 'solve')} and {plural(restarts, 'restart')} ({why}); {worst}; "
            "ask for fewer modes")

    def modes(self, count: int, method: str = "lanczos", start: np.ndarray | None = None):
        """(omega, Phi) of the first `count` modes, ascending, M-orthonormal (Rayleigh-Ritz).

        "lanczos" (the default): the Ritz pairs of self.lanczos. "slepc": SLEPc's Krylov-Schur
        (self.eigenvectors), then the Ritz step on its converged vectors X, X^T M T X v = mu X^T M X v,
        omega^2 = 1 / mu. Both Ritz steps are on T = K_s^{-1} M in the M inner product: through the
        supported solve, not through products with K, whose round-off (K of this slender boom is
        ill-conditioned) would move the first frequency by ~1e-10."""
        if method == "lanczos":
            mu, Phi, _ = self.lanczos(count, start=start)
            return 1.0 / np.sqrt(mu), Phi
        if method != "slepc":
            raise ProblemError(f"unknown eigen method {method!r}")
        X = self.eigenvectors(count)
        MX = self.mass_block(X)
        TX = self.stiffness.solve_block(MX)
        Ar = self._gram(MX, TX)
        Br = self._gram(X, MX)
        mu, V = scipy.linalg.eigh(0.5 * (Ar + Ar.T), 0.5 * (Br + Br.T))
        keep = np.argsort(mu)[::-1][:count]
        return 1.0 / np.sqrt(mu[keep]), X @ V[:, keep]

    def in_plane_share(self, Phi: np.ndarray, MPhi: np.ndarray | None = None) -> np.ndarray:
        """Per mode, the share of its kinetic energy phi^T M phi in u_x and u_y (MPhi = M Phi if known)."""
        MPhi = self.mass_block(Phi) if MPhi is None else MPhi
        Z = Phi.copy()
        Z[0::3] = Z[1::3] = 0.0
        out_of_plane = self.comm.allreduce(np.einsum("ij,ij->j", Z, MPhi), op=MPI.SUM)
        return 1.0 - out_of_plane / self.comm.allreduce(np.einsum("ij,ij->j", Phi, MPhi), op=MPI.SUM)

    def modal_data(self, count: int) -> dict:
        """The modal data of the module docstring for the first `count` modes (JSON-ready)."""
        start = time.perf_counter()
        omega, Phi = self.modes(count)
        eigen_seconds = time.perf_counter() - start
        proj = lambda F: self.comm.allreduce(Phi.T @ F, op=MPI.SUM)
        MPhi = self.mass_block(Phi)
        MJPhi = self.mass_block(np.column_stack([cross_ez(phi) for phi in Phi.T]))
        MPPhi = self.mass_block(np.column_stack([in_plane(phi) for phi in Phi.T]))
        tip = self.comm.allreduce(self.c.array_r @ Phi, op=MPI.SUM)
        data = {
            "level": self.level, "support": self.support, "dofs": self.dofs, "ranks": self.comm.size,
            "tip_mass": self.boom.tip_mass, "count": count,
            "omega": omega.tolist(), "frequency_hz": (omega / (2 * math.pi)).tolist(),
            "in_plane_share": self.in_plane_share(Phi, MPhi).tolist(),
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
        say(f"level {level}, tip mass {float(m):g} kg: {count} modes in {data['eigen_seconds']:.1f} s "
            f"({model.last_applications} solves), "
            f"{data['frequency_hz'][0]:.4f} .. {data['frequency_hz'][-1]:.1f} Hz")
    return {"level": level, "support": support, "dofs": model.dofs, "ranks": model.comm.size, "count": count,
            "setup_seconds": model.setup_seconds, "seconds": time.perf_counter() - start, "masses": records,
            "mesh": model.model.mesh_path.name, "versions": imported_versions()}
