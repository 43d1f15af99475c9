"""Dynamics of the luffing boom (eqs. 58-62): Newmark (eqs. 59, 60), beta = 1/4, gamma = 1/2, no damping.

The equations of motion in fixed-frame coordinates e, with the prescribed angle phi(t) in eqs. 34-35:

    M e_tt + K_g(phi) (e - e0(phi)) = Q_g + Q_M(e) - C_e(e)^T lambda,     C(e, t) = 0

K_g(phi) = P K P^T, P = I (x) R(phi): the strain is measured in the floating frame turning with phi(t).
M commutes with P, so the step matrix A = M / (beta dt^2) + K (K_bar of eq. 62) is constant and
factorized once per step size (`newmark`). Everything nonlinear acts on the 12 local coordinates E
(ancf.constraints), so each step condenses exactly onto 19 equations in (u_E, lambda) (`StepEquations`):

    F = u_E - E^T y - W_g g(u_E, lambda) = 0,   C(e0 + u, t) = 0,   y = A_g^{-1} b,  W_g = E^T A_g^{-1} E,

solved by `step_newton` (exact tangent), `frozen_tangent` (ours, linear convergence) or the paper's
split iteration of section 2.5 (ancf.split, an approximation of each step). Velocity jumps of phi(t)
are impulses (BENCHMARK.md section 4: `impulse`, then `consistent_acceleration`).

The condensation and the three step methods in full: docs/newmark_step.md.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

from . import constraints as cons
from problem import luffing
from . import geometric, split, stopping
from problem.files import write_text_atomic
from .assembly import DEFAULT_ELEMENT, ELEMENTS, BoomModel, assemble, node_dofs, rotate, unrotate
from problem.boom import Boom, frame
from .statics import ConvergenceError
from .statics import static_newton
from .statics import second_order_newton

BETA, GAMMA = 0.25, 0.5       # eqs. 59, 60 (and after eq. 61): the trapezoidal rule, no numerical damping
N_LOCAL = cons.N_LOCAL        # A1 r, A1 r_y, A2 r, A2 r_y
_I_LOCAL = np.eye(N_LOCAL)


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


@dataclass(frozen=True)
class Newmark:
    """What every step of size dt shares: A = M / (beta dt^2) + K (K_bar of eq. 62) factorized, Z, W,
    and A split by eq. 40 for the paper's method."""

    model: BoomModel
    dt: float
    solve: object            # A^{-1}, floating frame
    Z: np.ndarray            # A^{-1} E, 12N x 12
    W: np.ndarray            # E^T A^{-1} E, 12 x 12
    local: np.ndarray        # E as indices
    e0_bar: np.ndarray       # e0(0): the rigid boom in the floating frame, e0(phi) = P e0_bar
    gravity: np.ndarray      # g as a fixed-frame vector
    split: split.Condensation  # A split by eq. 40, A_RR factorized (the paper's method)
    constraints: cons.Constraints


def newmark(model: BoomModel, dt: float) -> Newmark:
    """Factorize A = M / (beta dt^2) + K (SPD) once for the step size dt."""
    if not dt > 0.0:
        raise ValueError(f"time step must be positive, got {dt!r}")
    A = (model.mass_matrix / (BETA * dt * dt) + model.stiffness).tocsc()
    lu = spla.splu(A, permc_spec="NATURAL")      # banded in the natural order: no fill beyond it
    local = cons.local_dofs(model)
    E = np.zeros((model.n_dof, N_LOCAL))
    E[local, np.arange(N_LOCAL)] = 1.0
    Z = lu.solve(E)
    W = Z[local]
    return Newmark(model=model, dt=float(dt), solve=lu.solve, Z=Z, W=0.5 * (W + W.T), local=local,
                   e0_bar=model.reference_coordinates(0.0),
                   gravity=np.array([0.0, -model.boom.gravity, 0.0]), split=split.condense(A, model),
                   constraints=cons.Constraints.of(model.boom))


@dataclass
class StepEquations:
    """The condensed equations of one step: F = u_E - y_E - W_g g(u_E, lambda) = 0, C(e, t) = 0."""

    t: float
    phi: float
    x0: np.ndarray           # E^T e0(phi): the rigid configuration's local coordinates
    y_local: np.ndarray      # E^T A_g^{-1} b: the local displacement without local forces
    W_g: np.ndarray          # E^T A_g^{-1} E = R_b W R_b^T (12 x 12)
    constraints: cons.Constraints
    length: float            # for the tolerances


def _iterate(eq: StepEquations, u_local, lam, tol, max_iter, exact):
    """Newton (exact = True) or the frozen-tangent Newton on the condensed step equations. It stops at
    |F| <= tol L and |C| <= 1e-14 L, or once both have stopped falling below STUCK L (their round-off
    floor; ancf.stopping)."""
    tol_u, tol_c = tol * eq.length, 1e-14 * eq.length
    u_local, lam = u_local.copy(), lam.copy()
    matrix = np.zeros((N_LOCAL + cons.N_CONSTRAINTS,) * 2)
    stagnant = stopping.Stagnation(**stopping.NEWTON) if exact else stopping.Stagnation()
    for it in range(max_iter + 1):
        C, J, g, G = eq.constraints.terms(eq.x0 + u_local, lam, eq.phi, exact)
        F = u_local - eq.y_local - eq.W_g @ g
        f_res, c_res = np.abs(F).max(), np.abs(C).max()
        if f_res <= tol_u and c_res <= tol_c:
            return u_local, lam, g, it, c_res
        measure = max(f_res, c_res) / eq.length
        if stagnant(measure) and measure <= stopping.STUCK:
            return u_local, lam, g, it, c_res
        if it == max_iter:
            break
        # d(F, C)/d(u_E, lambda); the frozen tangent drops dg/du_E (curvature, moment stiffness)
        matrix[:N_LOCAL, :N_LOCAL] = _I_LOCAL - eq.W_g @ G if exact else _I_LOCAL
        matrix[:N_LOCAL, N_LOCAL:] = eq.W_g @ J.T
        matrix[N_LOCAL:, :N_LOCAL] = J
        step, info = lapack.dgesv(matrix, -np.concatenate([F, C]))[2:]
        if info != 0:
            raise ConvergenceError(f"singular step matrix at t = {eq.t:.9g} s (LAPACK info {info})")
        u_local += step[:N_LOCAL]
        lam += step[N_LOCAL:]
    raise ConvergenceError(
        f"{'newton' if exact else 'frozen-tangent'} step did not converge at t = {eq.t:.9g} s "
        f"(phi = {eq.phi:.9g} rad) after {max_iter} iterations: residual {f_res:.3e} m "
        f"(tolerance {tol_u:.1e} m), constraint residual {c_res:.3e} (tolerance {tol_c:.1e})")


def step_newton(eq: StepEquations, u_local, lam, tol=1e-14, max_iter=50):
    """Full Newton on the condensed equations of one Newmark step (eq. 62): exact tangent, quadratic
    convergence.

    Returns u_E, lambda, g, the iterations (linear solves) and max |C| at the solution."""
    return _iterate(eq, u_local, lam, tol, max_iter, exact=True)


def frozen_tangent(eq: StepEquations, u_local, lam, tol=1e-14, max_iter=50):
    """A frozen-tangent Newton on a step, ours and not the paper's: each iteration solves the
    constraints linearized at the previous iterate, C + C_e de = 0, with the moment force of eq. 29
    taken there; curvature and moment stiffness are left out, so convergence is linear.
    Returns as `step_newton`."""
    return _iterate(eq, u_local, lam, tol, max_iter, exact=False)


METHODS = ("newton", "frozen-tangent", "split-iteration")
_ITERATIONS = {"newton": step_newton, "frozen-tangent": frozen_tangent}


def check_method(method) -> str:
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)} "
                         "(split-iteration is the paper's method of section 2.5)")
    return method


def _paper_step(nm: Newmark, eq: StepEquations, R, b_bar, p):
    """Eq. 62 by the paper's split iteration (ancf.split.paper_split): u = e - e0 (fixed frame),
    lambda, the iterations of eq. 56 and max |C| at the result (what the linearization leaves)."""
    q = split.at_angle(nm.split, R, eq.x0, b_bar, eq.phi, nm.model.boom)
    u_D, X, lam, f_X, iterations, settled = split.paper_split(q, p)
    if not settled:
        raise ConvergenceError(f"split-iteration: the fixed point of eq. 56 did not settle at t = {eq.t:.9g} s "
                               f"(p = {p:g}); a p nearer 0 settles faster")
    u = rotate(split.displacement(nm.split, q, u_D, f_X), R)
    C = eq.constraints.value(eq.x0 + u[nm.local], eq.phi)
    return u, lam, iterations, float(np.abs(C).max())


def newmark_step(nm: Newmark, state: State, profile: luffing.Profile, method: str = "newton",
                 tol: float = 1e-14, max_iter: int = 50, p: float = 0.0, sigma=None):
    """One step t -> t + dt (eqs. 59-62). Returns the new State, iterations, max |C|.
    p is the paper's splitting parameter (eqs. 52-56), used by method 'split-iteration' only.
    sigma: the second-order model's ancf.geometric.DynamicSigma (K_sigma u of the last step on the
    right side), or None for the paper's linear model."""
    model, dt = nm.model, nm.dt
    t = state.t + dt
    phi = profile(t)[0]
    R = frame(phi)
    e0 = rotate(nm.e0_bar, R)
    c0 = 1.0 / (BETA * dt * dt)
    d_hat = state.e + dt * state.v + (0.5 - BETA) * dt * dt * state.a - e0      # eq. 60 predictor
    # b = M (e_hat - e0) / (beta dt^2) + Q_g, turned into the floating frame (M commutes with P)
    b = c0 * (model.mass_scalar @ (d_hat.reshape(-1, 3) @ R)) + np.outer(model.weight_scalar,
                                                                        R.T @ nm.gravity)
    if sigma is not None:     # second order: A u = b - K_sigma u_n (ancf.geometric, one factorization)
        u_n = state.e.reshape(-1, 3) @ frame(profile(state.t)[0]) - nm.e0_bar.reshape(-1, 3)   # floating frame
        b = b - sigma.force(u_n, phi, state.multipliers)
    R_b = np.zeros((N_LOCAL, N_LOCAL))
    for i in range(0, N_LOCAL, 3):
        R_b[i:i + 3, i:i + 3] = R
    y = nm.solve(b.ravel()) if method != "split-iteration" else np.zeros(model.n_dof)   # floating
    eq = StepEquations(t=t, phi=phi, x0=e0[nm.local], y_local=rotate(y[nm.local], R),
                       W_g=R_b @ nm.W @ R_b.T, constraints=nm.constraints, length=model.boom.length)
    if method == "split-iteration":
        u, lam, iterations, residual = _paper_step(nm, eq, R, b.ravel(), p)
    else:
        guess = d_hat[nm.local] + BETA * dt * dt * state.a[nm.local]             # a_{n+1} = a_n
        u_local, lam, g, iterations, residual = _ITERATIONS[method](eq, guess, state.multipliers, tol,
                                                                    max_iter)
        u = rotate(y + nm.Z @ unrotate(g, R), R)                               # e - e0(phi)
        u[nm.local] = u_local         # the same up to the tolerance; keeps e on C = 0 exactly
    a = c0 * (u - d_hat)                                                         # eq. 60 solved for a
    v = state.v + dt * ((1 - GAMMA) * state.a + GAMMA * a)                       # eq. 59
    return State(t=t, e=e0 + u, v=v, a=a, multipliers=lam), iterations, float(residual)


def _dense_jacobian(model: BoomModel, e):
    """C_e as a dense 7 x 12N matrix (restarts only)."""
    J = np.zeros((cons.N_CONSTRAINTS, model.n_dof))
    local = cons.local_dofs(model)
    J[:, local] = cons.Constraints.of(model.boom).jacobian(e[local])
    return J


def _mass_solver(model: BoomModel):
    """x -> M^{-1} x for vectors and matrices of 12N rows (M = m (x) I_3)."""
    lu = spla.splu(model.mass_scalar.tocsc())

    def solve(x):
        shape = x.shape
        return lu.solve(x.reshape(model.n_nodes * 4, -1)).reshape(shape)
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
             observe=None) -> DynamicResult:
    """Run 0 -> t_end. Each interval between velocity jumps gets a whole number of equal steps of at
    most dt, so that every jump is a time level; Newmark restarts there after the impulse.
    second_order: the geometric stiffness of the axial force (ancf.geometric) with one factorization.
    observe: called as observe(k, state) at every time level k (0 the initial state), e.g. to keep
    the boom's shape now and then; it must not change the state."""
    check_method(method)
    sigma = None
    if second_order:
        sigma = geometric.DynamicSigma(model)
    p = split.check_p(p)
    for name, value in (("dt", dt), ("t_end", t_end)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be a positive number of seconds, got {value!r}")
    t0 = time.perf_counter()
    state = initial if initial is not None else initial_state(model, profile, second_order)
    levels = luffing.time_levels(profile, t_end, dt, state.t)
    n = sum(count for _, _, count in levels) + 1
    t, phi, w, res = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    its, lam = np.zeros(n, dtype=int), np.empty((n, cons.N_CONSTRAINTS))
    integrators = {}
    k = 0
    for a, b, count in levels:
        state = restart(model, state, profile, sigma)
        h = (b - a) / count
        nm = integrators.get(h) or integrators.setdefault(h, newmark(model, h))
        if k == 0:
            t[0], phi[0] = state.t, profile(state.t)[0]
            w[0], lam[0] = tip_deflection(model, state.e, phi[0]), state.multipliers
            res[0] = np.max(np.abs(nm.constraints.value(state.e[nm.local], phi[0])))
            if observe:
                observe(0, state)
        for i in range(count):
            state, its[k + 1], res[k + 1] = newmark_step(nm, state, profile, method, tol, max_iter, p, sigma)
            t_exact = b if i == count - 1 else a + (i + 1) * h     # no drift; jumps hit exactly
            state = State(t=t_exact, e=state.e, v=state.v, a=state.a, multipliers=state.multipliers)
            k += 1
            t[k], phi[k] = state.t, profile(state.t)[0]
            w[k], lam[k] = tip_deflection(model, state.e, phi[k]), state.multipliers
            if observe:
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


def constraint_null_basis(model: BoomModel, phi: float = 0.0) -> sp.csc_matrix:
    """An orthonormal basis T of the null space of C_e at e0(phi) (sparse, 12 N x (12 N - 7)): the
    identity on the coordinates the constraints do not touch, a dense null-space basis of the 7 x 12
    block on the local coordinates."""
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
    lines += [f"{row[0]:.9g},{row[1]:.12g},{row[2]:.12e},{row[3]:.3e},{row[4]:d}"
              for row in zip(result.t, result.phi, result.tip_deflection, result.constraint_residual,
                             result.iterations)]
    write_text_atomic(path, "\n".join(lines) + "\n")


def benchmark(out=sys.stdout) -> None:
    """Wall times of the time loop and the first frequencies (not a test: prints only)."""
    model = assemble(Boom(), 28)
    result = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0)
    print(f"N = 28, paper profile, 10 s at dt = 1 ms ({result.t.size - 1} steps, Newton): "
          f"{result.seconds:.2f} s wall, {result.iterations[1:].mean():.2f} iterations/step, "
          f"max |C| = {result.constraint_residual.max():.1e}", file=out)
    swing = np.ptp(result.tip_deflection)
    for method in ("frozen-tangent", "split-iteration"):
        other = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0, method=method)
        print(f"{method:>32}: {other.seconds:.2f} s wall, {other.iterations[1:].mean():.2f} iterations/step, "
              f"max |w - w_newton| = {np.max(np.abs(other.tip_deflection - result.tip_deflection)):.1e} m "
              f"({np.max(np.abs(other.tip_deflection - result.tip_deflection)) / swing:.1e} of the swing)",
              file=out)
    second = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0, second_order=True)
    print(f"{'second order (ancf.geometric)':>32}: {second.seconds:.2f} s wall ({second.seconds / result.seconds:.2f} "
          f"x the linear run), max |w - w_linear| = "
          f"{np.max(np.abs(second.tip_deflection - result.tip_deflection)) / swing:.1e} "
          "of the swing", file=out)
    print("time per step against N (Newton, paper profile, the first 1000 steps at dt = 1 ms; linear, "
          "second order):", file=out)
    for n_nodes in (4, 10, 16, 22, 28, 50, 100, 200):
        m = assemble(Boom(), n_nodes)
        state = restart(m, initial_state(m, luffing.PAPER), luffing.PAPER)
        t_start = time.perf_counter()
        nm = newmark(m, 1e-3)
        t_loop = time.perf_counter()
        start = state
        for _ in range(1000):
            state = newmark_step(nm, state, luffing.PAPER)[0]
        t_done = time.perf_counter()
        sigma, state = geometric.DynamicSigma(m), start
        t_second = time.perf_counter()
        for _ in range(1000):
            state = newmark_step(nm, state, luffing.PAPER, sigma=sigma)[0]
        t_second_done = time.perf_counter()
        print(f"  N = {n_nodes:3d}: {1e3 * (t_done - t_loop):7.1f} us/step, {1e3 * (t_second_done - t_second):7.1f} "
              f"us/step (factorization and Z: {1e3 * (t_loop - t_start):.1f} ms)", file=out)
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
