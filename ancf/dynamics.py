"""Dynamics of the luffing boom (eqs. 58-62): Newmark (eqs. 59, 60), beta = 1/4, gamma = 1/2, no damping.

The equations of motion in fixed-frame coordinates e, with the prescribed angle phi(t) in eqs. 34-35:

    M e_tt + K_g(phi) (e - e0(phi)) = Q_g + Q_M(e) - C_e(e)^T lambda,     C(e, t) = 0

K_g(phi) = P K P^T, P = I (x) R(phi): the strain is measured in the floating frame turning with phi(t).
M commutes with P, so the step matrix A = M / (beta dt^2) + K (K_bar of eq. 62) is constant and
factorized once per step size (`newmark`). Everything nonlinear acts on the 12 local coordinates E
(ancf.constraints), so each step condenses exactly onto 19 equations in (u_E, lambda):

    F = u_E - E^T y - W_g g(u_E, lambda) = 0,   C(e0 + u, t) = 0,   y = A_g^{-1} b,  W_g = E^T A_g^{-1} E,

solved by Newton ("newton", exact tangent), a frozen tangent ("frozen-tangent", ours, linear
convergence) or the paper's split iteration of section 2.5 (ancf.split, an approximation of each
step; ancf/split.c on A split by eq. 40). All three run in a compiled loop, ancf/newmark_loop.c (built
and loaded by ancf.compiled), a whole interval between velocity jumps in one call.
Velocity jumps of phi(t) are impulses (BENCHMARK.md section 4: `impulse`, then `consistent_acceleration`).

The condensation and the three step methods in full: docs/newmark_step.md.
"""
from __future__ import annotations

import argparse
import ctypes
import functools
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import band
from . import constraints as cons
from problem import luffing
from . import compiled, geometric, split, stopping
from problem.files import write_text_atomic
from .assembly import DEFAULT_ELEMENT, ELEMENTS, BoomModel, assemble, node_dofs, rotate, unrotate
from problem.boom import Boom, frame
from .statics import ConvergenceError
from .statics import static_newton
from .statics import second_order_newton

BETA, GAMMA = 0.25, 0.5       # eqs. 59, 60 (and after eq. 61): the trapezoidal rule, no numerical damping
N_LOCAL = cons.N_LOCAL        # A1 r, A1 r_y, A2 r, A2 r_y
CONSTRAINT_TOL = 1e-14        # a step's |C| <= CONSTRAINT_TOL L (and |F| <= tol L)


@dataclass(frozen=True)
class State:
    """The boom at time t: fixed-frame coordinates, their velocity and acceleration, multipliers."""

    t: float
    e: np.ndarray
    v: np.ndarray
    a: np.ndarray
    multipliers: np.ndarray


@dataclass(frozen=True)
class DynamicResult:
    """One simulated run, one entry per time level (the initial state first)."""

    t: np.ndarray                    # s
    phi: np.ndarray                  # rad
    tip_deflection: np.ndarray       # w(t), m, against the rigid boom at phi(t) (section 5)
    constraint_residual: np.ndarray  # max |C_k| at the end of each step
    iterations: np.ndarray           # nonlinear iterations (linear solves) of each step
    multipliers: np.ndarray          # lambda, one row of 7 per time level
    method: str
    profile: str
    n_nodes: int
    dt: float
    seconds: float                   # wall time of the run (static start, factorizations, restarts)
    final: State
    element: str = DEFAULT_ELEMENT   # the element formulation (ancf.assembly.ELEMENTS)


class Newmark:
    """What every step of size dt shares: A = M / (beta dt^2) + K (K_bar of eq. 62) factorized (banded
    Cholesky, ancf.band; A is SPD; L also as the compiled loop sweeps it: its nonzeros below the diagonal
    by rows and by columns, and 1 / L_jj), Z = A^{-1} E, W = E^T Z, and, for the paper's method only, A
    split by eq. 40."""

    def __init__(self, model: BoomModel, dt: float):
        if not dt > 0.0:
            raise ValueError(f"time step must be positive, got {dt!r}")
        self.model, self.dt = model, float(dt)
        self.A = model.mass_band / (BETA * dt * dt) + model.stiffness
        self.cholesky = band.cholesky(self.A, "the Newmark step matrix M / (beta dt^2) + K (eq. 62)")
        self.lower, self.upper, self.inv_diag = self.cholesky.sweeps()
        self.local = cons.local_dofs(model)
        E = np.zeros((model.n_dof, N_LOCAL))
        E[self.local, np.arange(N_LOCAL)] = 1.0
        self.Z = self.cholesky.solve(E)                   # A^{-1} E, 12N x 12
        self.W = 0.5 * (self.Z[self.local] + self.Z[self.local].T)     # E^T A^{-1} E, 12 x 12
        self.e0_bar = model.reference_coordinates(0.0)    # e0(phi) = P e0_bar
        self.constraints = cons.Constraints.of(model.boom)

    @functools.cached_property
    def split(self) -> split.Condensation:
        """A split by eq. 40, A_RR factorized (the paper's method)."""
        return split.condense(self.A, self.model)


def newmark(model: BoomModel, dt: float) -> Newmark:
    """Factorize A = M / (beta dt^2) + K (SPD) once for the step size dt."""
    return Newmark(model, dt)


def _csr(triple: tuple, keep: list) -> compiled.Csr:
    """A Csr of band.csr's (indptr, indices, data), kept alive in keep. The zeros are dropped: those the
    element blocks bring (most of the scalar mass's: r_y and r_z do not couple with r and r_x) and L's band's."""
    keep += triple
    return compiled.Csr(*(a.ctypes.data for a in triple))


class _Loop:
    """The compiled loop (ancf/newmark_loop.c) set up for one Newmark, method and model order: the
    Problem it reads and the arrays behind its pointers (kept alive here). split_p: each step by the
    paper's split iteration with that p (ancf/split.c, on A split by eq. 40: Newmark.split), not Newton."""

    def __init__(self, nm: Newmark, exact: bool, tol: float, max_iter: int, sigma, split_p: float | None = None):
        model, keep = nm.model, []

        def ptr(array, dtype=float):
            array = np.ascontiguousarray(array, dtype=dtype)
            keep.append(array)
            return array.ctypes.data
        zero = compiled.Csr(None, None, None)
        stagnation = stopping.NEWTON if exact else stopping.LINEAR          # ancf.stopping.Stagnation's rules
        self.problem = compiled.Problem(
            n_vec=4 * model.n_nodes, lower=_csr(nm.lower, keep), upper=_csr(nm.upper, keep),
            inv_diag=ptr(nm.inv_diag),
            mass=_csr(band.csr(model.mass_scalar), keep),
            weight=ptr(model.weight_scalar), Z=_csr(band.csr(nm.Z), keep), W=ptr(nm.W), local=ptr(nm.local, np.int64),
            e0_bar=ptr(nm.e0_bar), second_order=int(sigma is not None),
            k_load=_csr(band.csr(sigma.k_load), keep) if sigma is not None else zero,
            k_pin=_csr(band.csr(sigma.k_pin), keep) if sigma is not None else zero,
            gravity=model.boom.gravity, hinge_offset=model.boom.hinge_offset, moment=model.boom.bending_moment,
            length=model.boom.length, h=nm.dt, beta=BETA, gamma=GAMMA, tol=tol, constraint_tol=CONSTRAINT_TOL,
            max_iter=max_iter, exact=int(exact), tip=12 * model.tip_node, stuck=stopping.STUCK, **stagnation)
        if split_p is not None:
            c = nm.split
            p = self.problem
            p.split, p.split_rule, p.split_blocks = 1, split.rule(split_p), c.blocks
            keep.append(c)                                   # the arrays behind c.blocks
            lower, upper, inv_diag = c.rest_factor.sweeps()
            p.rest_lower, p.rest_upper, p.rest_inv_diag = _csr(lower, keep), _csr(upper, keep), ptr(inv_diag)
        self.keep, self.nm, self.exact, self.split_p = keep, nm, exact, split_p
        self.work = np.empty(6 * model.n_dof)
        self.fail = np.zeros(3)
        self.lib = compiled.library()

    def run(self, t, phi, e, v, a, lam, w, residual, iterations, multipliers, sigma_u=None) -> None:
        """Steps from level 0 of t, phi (s, rad) to the last: e, v, a, lam (contiguous, float) updated in
        place; w, residual, iterations (int64), multipliers filled at rows 1 .. len(t) - 1. The C writes
        through these arrays' addresses, so each is checked for its type, layout and size first."""
        n, k = self.nm.model.n_dof, t.size
        arrays = (("t", t, float, k), ("phi", phi, float, k), ("e", e, float, n), ("v", v, float, n),
                  ("a", a, float, n), ("lam", lam, float, cons.N_CONSTRAINTS), ("w", w, float, k),
                  ("residual", residual, float, k), ("iterations", iterations, np.int64, k),
                  ("multipliers", multipliers, float, k * cons.N_CONSTRAINTS), ("sigma_u", sigma_u, float, n))
        for name, x, dtype, size in arrays:
            if x is not None and not (isinstance(x, np.ndarray) and x.dtype == dtype and x.flags.c_contiguous
                                      and x.size == size):
                raise ValueError(f"the compiled loop's {name} must be a contiguous {np.dtype(dtype).name} array "
                                 f"of {size} values")
        levels = [np.cos(phi), np.sin(phi), *self.nm.constraints.pin(phi)]
        lv = compiled.Levels(*(x.ctypes.data for x in levels))
        failed = self.lib.newmark_steps(
            ctypes.byref(self.problem), ctypes.byref(lv), t.size - 1, e.ctypes.data, v.ctypes.data,
            a.ctypes.data, lam.ctypes.data, None if sigma_u is None else sigma_u.ctypes.data, w.ctypes.data,
            residual.ctypes.data, iterations.ctypes.data, multipliers.ctypes.data, self.work.ctypes.data,
            self.fail.ctypes.data)
        if failed:
            code, f_res, c_res = self.fail
            at = f"t = {t[failed]:.9g} s (phi = {phi[failed]:.9g} rad)"
            if code == -2 and self.split_p is not None:
                raise ConvergenceError(f"split-iteration: the linearized e_D row and constraints (eqs. 51, 30-36) "
                                       f"are singular at {at}")
            if code == -2:
                raise ConvergenceError(f"singular step matrix at {at}: a zero pivot")
            if code == -3:
                raise ConvergenceError(f"split-iteration: the fixed point of eq. 56 did not settle at {at} in "
                                       f"{split.PAPER_SPLIT_MAX_ITER} iterations, p = {self.split_p:g}; a p nearer 0 "
                                       "settles faster")
            L = self.nm.model.boom.length
            raise ConvergenceError(
                f"{'newton' if self.exact else 'frozen-tangent'} step did not converge at {at} after "
                f"{self.problem.max_iter} iterations: residual {f_res:.3e} m (tolerance "
                f"{self.problem.tol * L:.1e} m), constraint residual {c_res:.3e} (tolerance {CONSTRAINT_TOL * L:.1e})")


METHODS = ("newton", "frozen-tangent", "split-iteration")


def _loop(nm: Newmark, method: str, tol: float, max_iter: int, sigma, p: float) -> _Loop:
    """The compiled loop of a method: Newton (exact tangent), the frozen tangent, or the paper's split
    iteration with its p. tol and max_iter are Newton's; the split iteration's fixed point has its own
    (ancf.split.rule)."""
    if method == "split-iteration":
        return _Loop(nm, True, tol, max_iter, sigma, split_p=p)
    return _Loop(nm, method == "newton", tol, max_iter, sigma)


def check_method(method) -> str:
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)} "
                         "(split-iteration is the paper's method of section 2.5)")
    return method


def newmark_step(nm: Newmark, state: State, profile: luffing.Profile, method: str = "newton",
                 tol: float = 1e-14, max_iter: int = 50, p: float = 0.0, sigma=None, sigma_displacement=None):
    """One step t -> t + dt (eqs. 59-62). Returns the new State, iterations, max |C|.
    p is the paper's splitting parameter (eqs. 52-56), used by method 'split-iteration' only.
    sigma: the second-order model's ancf.geometric.DynamicSigma (K_sigma u of the last step on the
    right side), or None for the paper's linear model; sigma_displacement: the floating-frame u that
    K_sigma acts on instead of the last step's (newton and frozen-tangent)."""
    t = np.array([state.t, state.t + nm.dt])
    phi = np.array([profile(t[0])[0], profile(t[1])[0]])
    e, v, a, lam = (np.array(x, dtype=float) for x in (state.e, state.v, state.a, state.multipliers))
    w, residual, its, multipliers = np.zeros(2), np.zeros(2), np.zeros(2, dtype=np.int64), np.zeros((2, 7))
    sigma_u = None if sigma_displacement is None else np.ascontiguousarray(sigma_displacement, dtype=float)
    _loop(nm, check_method(method), tol, max_iter, sigma, p).run(t, phi, e, v, a, lam, w, residual, its,
                                                                 multipliers, sigma_u)
    return State(t=float(t[1]), e=e, v=v, a=a, multipliers=lam), int(its[1]), float(residual[1])


def _dense_jacobian(model: BoomModel, e):
    """C_e as a dense 7 x 12N matrix (restarts only)."""
    J = np.zeros((cons.N_CONSTRAINTS, model.n_dof))
    local = cons.local_dofs(model)
    J[:, local] = cons.Constraints.of(model.boom).jacobian(e[local])
    return J


def _mass_solver(model: BoomModel):
    """x -> M^{-1} x for vectors and matrices of 12N rows (M = m (x) I_3)."""
    m = band.cholesky(model.mass_scalar, "the mass matrix (eq. 12)")

    def solve(x):
        shape = x.shape
        return m.solve(x.reshape(model.n_nodes * 4, -1)).reshape(shape)
    return solve


def impulse(model: BoomModel, e, v, phi: float, phi_dot_after: float):
    """Velocity just after a jump of phi_dot: M dv = C_e^T Lambda, C_e (v + dv) = -C_t (after).

    Returns the velocity and the impulses Lambda (N s)."""
    J = _dense_jacobian(model, e)
    M_inv = _mass_solver(model)
    MJ = M_inv(J.T.copy())
    local = cons.local_dofs(model)
    rate = cons.Constraints.of(model.boom).velocity(e[local], v[local], phi, phi_dot_after)   # dC/dt at v
    Lam = np.linalg.solve(J @ MJ, -rate)
    return v + MJ @ Lam, Lam


def consistent_acceleration(model: BoomModel, e, v, phi, phi_dot, phi_ddot, sigma=None, multipliers=None):
    """a and lambda from M a + C_e^T lambda = F(e), C_e a = gamma_c (the index-1 system); with sigma
    (second order, ancf.geometric) F also carries -K_sigma u, N(x) from the given multipliers."""
    R = frame(phi)
    u = e - rotate(model.reference_coordinates(0.0), R)
    local, c = cons.local_dofs(model), cons.Constraints.of(model.boom)
    F = model.gravity_force() - rotate(model.stiffness @ unrotate(u, R), R)
    if sigma is not None:
        F -= sigma.force(u, phi, multipliers)
    F[local] += c.moment_force(e[local])
    J = _dense_jacobian(model, e)
    M_inv = _mass_solver(model)
    MF, MJ = M_inv(F), M_inv(J.T.copy())
    # C_e a = gamma_c makes d^2 C / dt^2 = C_e a - gamma_c vanish: gamma_c is minus its value at a = 0
    gamma = -c.acceleration(e[local], v[local], np.zeros(cons.N_LOCAL), phi, phi_dot, phi_ddot)
    lam = np.linalg.solve(J @ MJ, J @ MF - gamma)
    return MF - MJ @ lam, lam


def restart(model: BoomModel, state: State, profile: luffing.Profile, sigma=None) -> State:
    """At the start and at each velocity jump: the impulse (if phi_dot jumps at state.t), then
    consistent accelerations and multipliers from the state just after."""
    phi, phi_dot, phi_ddot = profile(state.t, after=True)
    v = state.v
    if any(abs(state.t - j) <= 1e-12 for j in profile.jumps):
        v, _ = impulse(model, state.e, v, phi, phi_dot)
    a, lam = consistent_acceleration(model, state.e, v, phi, phi_dot, phi_ddot, sigma, state.multipliers)
    return State(t=state.t, e=state.e, v=v, a=a, multipliers=lam)


def initial_state(model: BoomModel, profile: luffing.Profile, second_order: bool = False) -> State:
    """Static equilibrium at phi(0) (Newton on eq. 37), at rest; second_order: with K_sigma and the axial
    force as the steps take it (rigid tangent, ancf.geometric), so that the start is at rest there too."""
    if second_order:
        static = second_order_newton(model, profile(0.0)[0], deformed=False)
    else:
        static = static_newton(model, profile(0.0)[0])
    zero = np.zeros(model.n_dof)
    return State(t=0.0, e=static.e, v=zero, a=zero, multipliers=static.multipliers)


def tip_deflection(model: BoomModel, e, phi: float) -> float:
    """w (section 5) as BoomModel.tip_deflection, without building e0(phi): the rigid tip
    R(phi) (L, H, 0) has the component H along e_y(phi)."""
    tip = 12 * model.tip_node
    return float(-math.sin(phi) * e[tip] + math.cos(phi) * e[tip + 1] - model.boom.hinge_offset)


def simulate(model: BoomModel, profile: luffing.Profile = luffing.PAPER, dt: float = 1e-3,
             t_end: float = 10.0, method: str = "newton", tol: float = 1e-14, max_iter: int = 50,
             initial: State | None = None, p: float = 0.0, second_order: bool = False,
             observe=None, observe_every: int = 1) -> DynamicResult:
    """Run 0 -> t_end. Each interval between velocity jumps gets a whole number of equal steps of at
    most dt, so that every jump is a time level; Newmark restarts there after the impulse.
    second_order: the geometric stiffness of the axial force (ancf.geometric) with one factorization.
    observe: called as observe(k, state) at every observe_every-th time level k (0 the initial state),
    e.g. to keep the boom's shape now and then; it must not change the state. Every method runs in the
    compiled loop (ancf/newmark_loop.c), from one observed level to the next."""
    check_method(method)
    sigma = None
    if second_order:
        sigma = geometric.DynamicSigma(model)
    p = split.check_p(p)
    for name, value in (("dt", dt), ("t_end", t_end)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be a positive number of seconds, got {value!r}")
    if not (isinstance(observe_every, int) and observe_every >= 1):
        raise ValueError(f"observe_every must be a whole number of time levels >= 1, got {observe_every!r}")
    t0 = time.perf_counter()
    state = initial if initial is not None else initial_state(model, profile, second_order)
    levels = luffing.time_levels(profile, t_end, dt, state.t)
    n = sum(count for _, _, count in levels) + 1
    t, phi = np.empty(n), np.empty(n)
    t[0] = state.t
    k = 0
    for a, b, count in levels:                         # every time level: no drift, jumps hit exactly
        t[k + 1:k + count + 1] = a + (np.arange(count) + 1) * ((b - a) / count)
        t[k + count] = b
        k += count
    phi[:] = [profile(tk)[0] for tk in t.tolist()]    # Python floats: the profile compares them faster than numpy's
    w, res, its = np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64)
    lam = np.zeros((n, cons.N_CONSTRAINTS))
    integrators, loops = {}, {}
    k = 0
    for a, b, count in levels:
        state = restart(model, state, profile, sigma)
        h = (b - a) / count
        nm = integrators.get(h) or integrators.setdefault(h, newmark(model, h))
        if k == 0:
            w[0], lam[0] = tip_deflection(model, state.e, phi[0]), state.multipliers
            res[0] = np.max(np.abs(nm.constraints.value(state.e[nm.local], phi[0])))
            if observe:
                observe(0, state)
        loop = loops.get(h) or loops.setdefault(h, _loop(nm, method, tol, max_iter, sigma, p))
        e, v, acc, mult = (np.array(x, dtype=float) for x in (state.e, state.v, state.a, state.multipliers))
        end = k + count
        while k < end:
            stop = min(end, (k // observe_every + 1) * observe_every) if observe else end
            part = slice(k, stop + 1)
            loop.run(t[part], phi[part], e, v, acc, mult, w[part], res[part], its[part], lam[part])
            k = stop
            state = State(t=t[k], e=e.copy(), v=v.copy(), a=acc.copy(), multipliers=mult.copy())
            if observe and k % observe_every == 0:
                observe(k, state)
    return DynamicResult(t=t, phi=phi, tip_deflection=w, constraint_residual=res, iterations=its,
                         multipliers=lam, method=method, profile=profile.name,
                         n_nodes=model.n_nodes, dt=dt, seconds=time.perf_counter() - t0, final=state,
                         element=model.element)


@dataclass(frozen=True)
class Modes:
    """Natural vibrations about the rigid boom at angle phi."""

    frequencies: np.ndarray          # Hz, ascending
    shapes: np.ndarray               # 12N x count, M-orthonormal, satisfying C_e x = 0
    in_plane_fraction: np.ndarray    # share of the nodes' position motion in the luffing plane


def constraint_null_basis(model: BoomModel, phi: float = 0.0):
    """An orthonormal basis T of the null space of C_e at e0(phi) (scipy csc, 12 N x (12 N - 7)): the
    identity on the coordinates the constraints do not touch, a dense null-space basis of the 7 x 12
    block on the local coordinates."""
    import scipy.linalg as sla           # here, not at the top: a simulation needs no scipy
    import scipy.sparse as sp
    n = model.n_dof
    cdofs = cons.local_dofs(model)
    N9 = sla.null_space(cons.Constraints.of(model.boom).jacobian(model.reference_coordinates(phi)[cdofs]))
    free = np.setdiff1d(np.arange(n), cdofs)
    rows = np.concatenate([free, np.repeat(cdofs, N9.shape[1])])
    cols = np.concatenate([np.arange(free.size), free.size + np.tile(np.arange(N9.shape[1]), cdofs.size)])
    return sp.csc_matrix((np.concatenate([np.ones(free.size), N9.ravel()]), (rows, cols)),
                         shape=(n, free.size + N9.shape[1]))


def natural_modes(model: BoomModel, phi: float = 0.0, count: int = 3) -> Modes:
    """K_g x = omega^2 M x on the null space of C_e at the rigid configuration e0(phi).

    C_e touches only the 12 local coordinates (ancf.constraints); an orthonormal basis T of its null
    space is the identity on all other coordinates and an orthonormal null-space basis of the 7 x 12
    block on those. The
    projected problem T^T K_g T z = omega^2 T^T M T z is solved densely (scipy.linalg.eigh)."""
    import scipy.linalg as sla
    T = constraint_null_basis(model, phi)
    K = (T.T @ model.stiffness_global(phi) @ T).toarray()
    M = (T.T @ model.mass_matrix @ T).toarray()
    omega2, z = sla.eigh(0.5 * (K + K.T), 0.5 * (M + M.T), subset_by_index=[0, count - 1])
    shapes = T @ z
    r = shapes[np.concatenate([node_dofs(i) for i in range(model.n_nodes)])].reshape(-1, 3, count)
    in_plane = np.sum(r[:, :2] ** 2, axis=(0, 1)) / np.sum(r**2, axis=(0, 1))
    return Modes(frequencies=np.sqrt(np.maximum(omega2, 0.0)) / (2 * math.pi), shapes=shapes,
                 in_plane_fraction=in_plane)


def natural_frequencies(model: BoomModel, phi: float = 0.0, count: int = 3) -> np.ndarray:
    """The first `count` natural frequencies, Hz."""
    return natural_modes(model, phi, count).frequencies


def write_csv(result: DynamicResult, path) -> None:
    """w(t) as CSV, written atomically (problem/files.py)."""
    lines = [f"# ANCF-FFR, N = {result.n_nodes}, element {result.element}, profile {result.profile}, "
             f"dt = {result.dt:g} s, {result.method}",
             "t,phi,w,constraint_residual,iterations"]
    columns = (result.t, result.phi, result.tip_deflection, result.constraint_residual, result.iterations)
    lines += ["%.9g,%.12g,%.12e,%.3e,%d" % row for row in zip(*(c.tolist() for c in columns))]
    write_text_atomic(path, "\n".join(lines) + "\n")


def _loop_seconds_per_step(model: BoomModel, steps: int = 1000, repeat: int = 5, sigma=None,
                           method: str = "newton") -> tuple[float, float]:
    """The compiled loop's wall time per step (best of `repeat` runs of the paper profile's first `steps`
    steps at dt = 1 ms, by the method) and the factorization's (newmark: Cholesky of A, Z)."""
    t0 = time.perf_counter()
    nm = newmark(model, 1e-3)
    factorization = time.perf_counter() - t0
    start = restart(model, initial_state(model, luffing.PAPER, sigma is not None), luffing.PAPER, sigma)
    loop = _loop(nm, method, 1e-14, 50, sigma, 0.0)
    t = np.arange(steps + 1) * nm.dt
    phi = np.array([luffing.PAPER(tk)[0] for tk in t])
    best = math.inf
    for _ in range(repeat):
        e, v, a, lam = (np.array(x, dtype=float) for x in (start.e, start.v, start.a, start.multipliers))
        w, res, mult = np.zeros(steps + 1), np.zeros(steps + 1), np.zeros((steps + 1, cons.N_CONSTRAINTS))
        its = np.zeros(steps + 1, dtype=np.int64)
        t1 = time.perf_counter()
        loop.run(t, phi, e, v, a, lam, w, res, its, mult)
        best = min(best, time.perf_counter() - t1)
    return best / steps, factorization


def benchmark(out=sys.stdout) -> None:
    """Wall times of the time loop and the first frequencies (not a test: prints only)."""
    model = assemble(Boom(), 28)
    result = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0)
    print(f"N = 28, paper profile, 10 s at dt = 1 ms ({result.t.size - 1} steps, Newton): "
          f"{result.seconds:.3f} s wall (static start and restarts included), "
          f"{result.iterations[1:].mean():.2f} iterations/step, "
          f"max |C| = {result.constraint_residual.max():.1e}", file=out)
    swing = np.ptp(result.tip_deflection)
    for method in ("frozen-tangent", "split-iteration"):
        other = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0, method=method)
        print(f"{method:>32}: {other.seconds:.3f} s wall, {other.iterations[1:].mean():.2f} iterations/step, "
              f"max |w - w_newton| = {np.max(np.abs(other.tip_deflection - result.tip_deflection)):.1e} m "
              f"({np.max(np.abs(other.tip_deflection - result.tip_deflection)) / swing:.1e} of the swing)",
              file=out)
    second = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0, second_order=True)
    print(f"{'second order (ancf.geometric)':>32}: {second.seconds:.3f} s wall ({second.seconds / result.seconds:.2f} "
          f"x the linear run), max |w - w_linear| = "
          f"{np.max(np.abs(second.tip_deflection - result.tip_deflection)) / swing:.1e} "
          "of the swing", file=out)
    per_step = {method: _loop_seconds_per_step(model, method=method)[0] for method in METHODS}
    print("the compiled loop's time per step at N = 28 (the paper profile's first 1000 steps at dt = 1 ms, best "
          "of 5): " + ", ".join(f"{method} {1e6 * t:.1f} us" for method, t in per_step.items()), file=out)
    print("the compiled loop's time per step against N (Newton, the paper profile's first 1000 steps at "
          "dt = 1 ms, best of 5; linear, second order):", file=out)
    for n_nodes in (4, 10, 16, 22, 28, 50, 100, 200):
        m = assemble(Boom(), n_nodes)
        linear, factorization = _loop_seconds_per_step(m)
        second_order, _ = _loop_seconds_per_step(m, sigma=geometric.DynamicSigma(m))
        print(f"  N = {n_nodes:3d}: {1e6 * linear:7.1f} us/step, {1e6 * second_order:7.1f} us/step "
              f"(factorization and Z: {1e3 * factorization:.1f} ms)", file=out)
    modes = natural_modes(model, 0.0, 3)
    kinds = ["in-plane" if f > 0.5 else "out-of-plane" for f in modes.in_plane_fraction]
    print("first frequencies of the N = 28 boom at phi = 0: "
          + ", ".join(f"{f:.4f} Hz ({k})" for f, k in zip(modes.frequencies, kinds)), file=out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ancf.dynamics", description=__doc__.splitlines()[0])
    parser.add_argument("--benchmark", action="store_true", help="print wall times and frequencies")
    parser.add_argument("--nodes", type=int, default=28)
    parser.add_argument("--tip-mass", type=float, default=0.0, help="kg")
    parser.add_argument("--profile", choices=sorted(luffing.PROFILES), default="paper")
    parser.add_argument("--dt", type=float, default=1e-3, help="s")
    parser.add_argument("--t-end", type=float, default=10.0, help="s")
    parser.add_argument("--method", choices=METHODS, default="newton",
                        help="split-iteration is the paper's method of section 2.5")
    parser.add_argument("--p", type=float, default=0.0,
                        help="the paper's splitting parameter in [0, 1) (eqs. 52-56; split-iteration only)")
    parser.add_argument("--element", default=DEFAULT_ELEMENT,
                        help=f"element formulation: {', '.join(ELEMENTS)} (paper: eq. 21 as printed)")
    parser.add_argument("--output", type=Path, help="CSV file for w(t)")
    parser.add_argument("--second-order", action="store_true",
                        help="with the geometric stiffness of the axial force (ancf.geometric; not the paper's)")
    args = parser.parse_args(argv)
    if args.benchmark:
        benchmark()
        return 0
    if args.output is None:
        parser.error("--output is required unless --benchmark is given")
    if args.output.is_dir():
        print(f"error: {args.output}: is a folder, not a file for w(t)", file=sys.stderr)
        return 3
    try:
        model = assemble(Boom(tip_mass=args.tip_mass), args.nodes, args.element)
        result = simulate(model, luffing.PROFILES[args.profile], dt=args.dt, t_end=args.t_end,
                          method=args.method, p=args.p, second_order=args.second_order)
    except (ValueError, ConvergenceError) as err:      # ProblemError is a ValueError
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        write_csv(result, args.output)
    except OSError as err:
        print(f"error: {err.filename or args.output}: {err.strerror or err} (the file system refused it)",
              file=sys.stderr)
        return 3
    print(f"{args.output}: {result.t.size} rows, {result.seconds:.2f} s, "
          f"max |C| = {result.constraint_residual.max():.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
