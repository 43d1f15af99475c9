"""The dynamic 3D reference: the prescribed luffing motion of the solid boom in dolfinx, by Newmark.

Linear elastodynamics in the boom frame turning with phi(t) about the hinge O: M u_tt + K u =
F_g(phi) + M s(u, u_t, t), the inertial loads s of the turning frame as M times nodal fields, the
supports of reference/supports.py, Newmark (beta = 1/4, gamma = 1/2) on the ANCF model's time levels
with the velocity terms as a fixed point per step, the velocity jumps of the paper's profile as
impulses, from the static equilibrium at phi(0) (reference/solid.py). w(t) is u_y at (L, 0, 0).
The derivation: docs/solid_dynamics.md. The cross-check of the modal reference
(reference/modal_response.py, tests/test_modal_reference.py); a "dynamics" job of `python -m reference`.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from mpi4py import MPI               # before dolfinx and PETSc: reference/fenicsx.py, "MPI first"
from dolfinx import fem
from petsc4py import PETSc

from problem import checks, luffing
from problem.boom import Boom, ProblemError
from meshes.boom_mesh import level_cells
from reference.modal import cross_ez, hinge_vector, in_plane, mass_ufl
from reference.solid import SUPPORTS, LinearSolid, Model, case_load, stiffness_ufl, unit_loads
from reference import fenicsx
from reference.supports import Supported

BETA, GAMMA = 0.25, 0.5                  # Newmark, the trapezoidal rule (as ancf.dynamics)
DEFAULT_SUPPORT = "rigid-arm"           # the static reference's default (reference/solid.py)
DEFAULT_TOL = 1e-10                      # fixed-point tolerance of a step, times L (m)
MAX_FIXED_POINT = 20
PROGRESS_EVERY = 0.5                     # s of simulated time between progress reports
GEOMETRY = ("length", "height", "width", "pin_distance", "hinge_offset")


def _profile(profile) -> luffing.Profile:
    if isinstance(profile, luffing.Profile):
        return profile
    return luffing.PROFILES[checks.one_of(profile, luffing.PROFILES, "profile")]


# --- The dynamic model -----------------------------------------------------------------------------

@dataclass
class State:
    """u, u_t, u_tt (owned dof values, boom frame) at time t."""
    t: float
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray


class DynamicSolid:
    """The discrete model of one (boom, level, support): K, M, loads, supported solves, Newmark steps."""

    def __init__(self, boom: Boom, level: str, support: str = DEFAULT_SUPPORT):
        checks.one_of(support, SUPPORTS, "support")
        level_cells(level)
        self.boom, self.level, self.support = boom, level, support
        self.model = model = Model(boom, level, support)   # the half model where the statics use it
        self.comm = model.comm
        mesh, V = model.mesh, model.V
        self.static = LinearSolid(model)                       # K factorized: the static start

        self.k_ufl = stiffness_ufl(model)
        self.m_ufl = m_ufl = mass_ufl(model)
        self.m_form = fem.form(m_ufl)
        self.K = fenicsx.assemble_matrix(fem.form(self.k_ufl))
        self.M = fenicsx.assemble_matrix(self.m_form)
        # M = M_1 (x) I_3 on the interleaved dofs: one component's block, 1/9 of the entries, for the
        # products with M of every step
        first, last = self.M.getOwnershipRange()
        rows = PETSc.IS().createStride((last - first) // 3, first=first, step=3, comm=self.comm)
        self.M1 = self.M.createSubMatrix(rows, rows)
        self.s1, self.b1 = self.M1.createVecs()
        self.c0 = fem.Constant(mesh, PETSc.ScalarType(0.0))
        self.a_eff_form = fem.form(self.k_ufl + self.c0 * m_ufl)
        self._mass_op = None
        self._effective = {}

        # work vectors, the nodal fields r = X - O, J r, P r
        self.s_vec, self.b_vec, self.x_vec, self.tmp = (fenicsx.new_vector(self.model.V) for _ in range(4))
        self.r = hinge_vector(model)
        self.Jr, self.Pr = self.cross_ez(self.r), self.in_plane(self.r)
        self.u_fun = fem.Function(V)

        # F_g(phi) = sin(phi) F_x + cos(phi) F_y + F_M, from the static reference's unit loads
        unit = {name: self.static.load_vector(load) for name, load in unit_loads(boom).items()}
        m = boom.tip_mass
        self.F_x = unit["gravity_x"].copy()
        self.F_x.axpy(m, unit["tip_x"])
        self.F_y = unit["gravity_y"].copy()
        self.F_y.axpy(m, unit["tip_y"])
        self.F_M = unit["moment"]
        self.n_local = self.r.size

    # --- small helpers ---
    cross_ez = staticmethod(cross_ez)   # J w = e_z x w on dof values (reference/modal.py)
    in_plane = staticmethod(in_plane)   # P w = -e_z x (e_z x w) = (w_x, w_y, 0)

    def max_abs(self, x: np.ndarray) -> float:
        return self.comm.allreduce(float(np.max(np.abs(x))) if x.size else 0.0, op=MPI.MAX)

    @property
    def dofs(self) -> int:
        return self.model.dofs

    @property
    def mass_operator(self) -> Supported:
        """M^{-1} with the supports (impulses, consistent accelerations); factorized on first use."""
        if self._mass_op is None:
            self._mass_op = Supported(self.model, self.m_form)
        return self._mass_op

    def effective_operator(self, h: float) -> Supported:
        """(K + M / (beta h^2))^{-1} with the supports, one assembly and factorization per step size."""
        for key, op in self._effective.items():
            if abs(key - h) <= 1e-12 * h:
                return op
        self.c0.value = 1.0 / (BETA * h * h)
        op = self._effective[h] = Supported(self.model, self.a_eff_form)
        return op

    def mass_times(self, s: np.ndarray) -> PETSc.Vec:
        """b_vec = M s, one component at a time with M_1."""
        out = self.b_vec.array
        for c in range(3):
            self.s1.array[:] = s[c::3]
            self.M1.mult(self.s1, self.b1)
            out[c::3] = self.b1.array_r
        return self.b_vec

    def gravity_load(self, phi: float, b: PETSc.Vec) -> None:
        """b += F_g(phi)."""
        b.axpy(math.sin(phi), self.F_x)
        b.axpy(math.cos(phi), self.F_y)
        b.axpy(1.0, self.F_M)

    def inertia_field(self, u, v, phi_dot, phi_ddot) -> np.ndarray:
        """s(u, u_t, t) = -phi_ddot J (r + u) + phi_dot^2 P (r + u) - 2 phi_dot J u_t."""
        return (-phi_ddot * (self.Jr + self.cross_ez(u)) + phi_dot ** 2 * (self.Pr + self.in_plane(u))
                - 2.0 * phi_dot * self.cross_ez(v))

    def tip_deflection(self, u: np.ndarray, component: int = 1) -> float:
        """u_y (or another component) at the neutral-axis tip point (L, 0, 0) (a box: over its tip section)."""
        fenicsx.petsc_vector(self.u_fun).array[:] = u
        self.u_fun.x.scatter_forward()
        return self.model.tip_deflection(self.u_fun, component)

    def point_values(self, u: np.ndarray, points: np.ndarray) -> np.ndarray:
        """u at points (n x 3, boom frame), each from the rank that owns its cell (for checks)."""
        fenicsx.petsc_vector(self.u_fun).array[:] = u
        self.u_fun.x.scatter_forward()
        mesh = self.model.mesh
        cells = fenicsx.colliding_cells(mesh, points)
        size = mesh.topology.index_map(3).size_local
        out = np.zeros((len(points), 3))
        have = np.zeros(len(points))
        for i in range(len(points)):
            owned = [c for c in cells.links(i) if c < size]
            if owned:
                out[i] = self.u_fun.eval(points[i], owned[:1]).reshape(-1)
                have[i] = 1.0
        total = self.comm.allreduce(out, op=MPI.SUM)
        count = self.comm.allreduce(have, op=MPI.SUM)
        if np.any(count == 0):
            raise ProblemError("a point is outside the mesh")
        return total / count[:, None]

    # --- states ---
    def static_state(self, phi: float, loads: Boom | None = None) -> State:
        """Static equilibrium at phi with the supports (reference/solid.py's solver), at rest.

        `loads`: the Boom whose gravity, tip-mass weight and M_B are applied (default: this boom)."""
        loads = self.boom if loads is None else loads
        if any(getattr(loads, f) != getattr(self.boom, f) for f in GEOMETRY):
            raise ProblemError(f"the loads' boom must have the same geometry ({', '.join(GEOMETRY)})")
        u = self.static.solve(self.static.load_vector(case_load(loads, phi, loads.tip_mass)))
        zero = np.zeros(self.n_local)
        return State(0.0, fenicsx.petsc_vector(u).array_r.copy(), zero, zero.copy())

    def impulse(self, state: State, jump: float) -> np.ndarray:
        """Delta u_t of a jump `jump` of phi_dot: M Delta u_t = -jump M J (r + u), with the supports."""
        b = self.mass_times(-jump * (self.Jr + self.cross_ez(state.u)))
        self.mass_operator.solve(b, self.x_vec)
        return self.x_vec.array_r.copy()

    def consistent_acceleration(self, t: float, u, v, phi, phi_dot, phi_ddot) -> np.ndarray:
        """a with M a = F_g(phi) + M s(u, v, t) - K u, with the supports."""
        b = self.mass_times(self.inertia_field(u, v, phi_dot, phi_ddot))
        self.gravity_load(phi, b)
        self.s_vec.array[:] = u
        self.K.mult(self.s_vec, self.tmp)
        b.axpy(-1.0, self.tmp)
        self.mass_operator.solve(b, self.x_vec)
        return self.x_vec.array_r.copy()

    def restart(self, state: State, profile: luffing.Profile) -> State:
        """At the start and at each velocity jump: the impulse (if phi_dot jumps at state.t), then
        consistent accelerations from the state just after."""
        t = state.t
        phi, phi_dot, phi_ddot = profile(t, after=True)
        v = state.v
        if any(abs(t - j) <= 1e-12 for j in profile.jumps):
            v = v + self.impulse(state, phi_dot - profile(t)[1])
        a = self.consistent_acceleration(t, state.u, v, phi, phi_dot, phi_ddot)
        return State(t, state.u, v, a)

    def step(self, state: State, h: float, profile: luffing.Profile, a_previous=None,
             tol: float | None = None) -> tuple[State, int]:
        """One Newmark step t -> t + h; returns the new state and the number of solves."""
        tol = DEFAULT_TOL * self.boom.length if tol is None else tol
        op = self.effective_operator(h)
        t1 = state.t + h
        phi, phi_dot, phi_ddot = profile(t1)
        c0, c1, c2 = 1.0 / (BETA * h * h), 1.0 / (BETA * h), 1.0 / (2 * BETA) - 1.0
        u, v, a = state.u, state.v, state.a
        history = c0 * u + c1 * v + c2 * a + (-phi_ddot * self.Jr + phi_dot ** 2 * self.Pr)
        a1 = a if a_previous is None else 2.0 * a - a_previous       # predictor
        u1 = u + h * v + h * h * ((0.5 - BETA) * a + BETA * a1)
        v1 = v + h * ((1 - GAMMA) * a + GAMMA * a1)
        small = self.inertia_field(u1, v1, phi_dot, phi_ddot) - (-phi_ddot * self.Jr + phi_dot ** 2 * self.Pr)
        moving = phi_dot != 0.0 or phi_ddot != 0.0
        for solves in range(1, MAX_FIXED_POINT + 1):
            b = self.mass_times(history + small)
            self.gravity_load(phi, b)
            op.solve(b, self.x_vec)
            u1 = self.x_vec.array_r.copy()
            a1 = c0 * (u1 - u) - c1 * v - c2 * a
            v1 = v + h * ((1 - GAMMA) * a + GAMMA * a1)
            if not moving:
                break
            new = self.inertia_field(u1, v1, phi_dot, phi_ddot) - (-phi_ddot * self.Jr + phi_dot ** 2 * self.Pr)
            change = BETA * h * h * self.max_abs(new - small)
            small = new
            if change <= tol:
                break
        else:
            raise ProblemError(f"the step's fixed point did not converge at t = {t1:.6g} s "
                               f"(change {change:.2e} m after {MAX_FIXED_POINT} solves)")
        return State(t1, u1, v1, a1), solves


# --- Public API: a run ---------------------------------------------------------------------------

@dataclass(frozen=True)
class DynamicSolidResult:
    """One run of the solid, one entry per time level (the initial state first)."""
    t: np.ndarray                  # s
    phi: np.ndarray                # rad
    w: np.ndarray                  # m: u_y at (L, 0, 0), against the rigid boom at phi(t)
    dofs: int
    ranks: int
    wall_time: float               # s: mesh, assembly, factorizations, static start, time loop
    level: str
    dt: float
    profile: str = ""
    support: str = DEFAULT_SUPPORT
    tip_mass: float = 0.0
    solves: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # per step
    setup_time: float = 0.0        # s before the time loop
    loop_time: float = 0.0         # s in the time loop (restarts included)

    @property
    def step_time(self) -> float:
        """Mean wall time of one step (s)."""
        return self.loop_time / max(1, self.t.size - 1)


def simulate(boom: Boom, level: str, profile="paper", dt: float = 1e-3, t_end: float = 10.0,
             support: str = DEFAULT_SUPPORT, progress=None, tol: float | None = None,
             start_loads: Boom | None = None, model: DynamicSolid | None = None) -> DynamicSolidResult:
    """Run the prescribed luffing 0 -> t_end from the static equilibrium at phi(0), at rest.

    profile: "paper", "smoothed" or an problem.luffing.Profile (e.g. luffing.held(0.0)).
    progress: optional callable taking a short string, called about every 0.5 s of simulated time.
    start_loads: the Boom whose loads the initial static equilibrium carries (default: boom), e.g. the
    boom with gravity for a free vibration of the boom without it. model: a DynamicSolid to reuse."""
    start = time.perf_counter()
    prof = _profile(profile)
    dt, t_end = luffing.check_seconds("dt", dt), luffing.check_seconds("t_end", t_end)
    model = model or DynamicSolid(boom, level, support)
    if (model.boom, model.level, model.support) != (boom, level, support):
        raise ProblemError("the given DynamicSolid is not the model of (boom, level, support)")
    intervals = luffing.time_levels(prof, t_end, dt)
    phi0 = prof(0.0)[0]
    state = model.static_state(phi0, start_loads)
    for a, b, count in intervals:
        model.effective_operator((b - a) / count)
    model.mass_operator
    setup = time.perf_counter() - start
    n = sum(c for _, _, c in intervals) + 1
    t, phi, w = np.empty(n), np.empty(n), np.empty(n)
    solves = np.zeros(n - 1, dtype=int)
    t[0], phi[0], w[0] = 0.0, phi0, model.tip_deflection(state.u)
    k, next_report = 0, PROGRESS_EVERY
    loop_start = time.perf_counter()
    for a, b, count in intervals:
        state = model.restart(state, prof)
        h = (b - a) / count
        a_previous = None
        for i in range(count):
            new, solves[k] = model.step(state, h, prof, a_previous, tol)
            a_previous = state.a
            new.t = b if i == count - 1 else a + (i + 1) * h      # no drift: the jumps are hit exactly
            state = new
            k += 1
            t[k], phi[k], w[k] = state.t, prof(state.t)[0], model.tip_deflection(state.u)
            if progress is not None and (state.t >= next_report - 1e-9 or k == n - 1):
                progress(f"t = {state.t:7.3f} s  phi = {phi[k]:.4f} rad  w = {1e3 * w[k]:9.4f} mm  "
                         f"({time.perf_counter() - start:6.1f} s wall)")
                while next_report <= state.t + 1e-9:
                    next_report += PROGRESS_EVERY
    end = time.perf_counter()
    return DynamicSolidResult(t=t, phi=phi, w=w, dofs=model.dofs, ranks=model.comm.size,
                              wall_time=end - start, level=level, dt=dt, profile=prof.name,
                              support=support, tip_mass=boom.tip_mass, solves=solves,
                              setup_time=setup, loop_time=end - loop_start)
