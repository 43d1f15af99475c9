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

import functools
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from . import band
from . import constraints as cons
from problem import luffing
from . import geometric, split
from .loop import BETA, METHODS, loop as _loop      # Newmark's beta (eqs. 59, 60) lives with the loop that steps
from .assembly import DEFAULT_ELEMENT, BoomModel, rotate, unrotate
from problem.boom import frame
from .statics import static_newton
from .statics import second_order_newton

N_LOCAL = cons.N_LOCAL        # A1 r, A1 r_y, A2 r, A2 r_y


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
    dt, t_end = luffing.check_seconds("dt", dt), luffing.check_seconds("t_end", t_end)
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


if __name__ == "__main__":                  # the command line moved: ancf/__main__.py
    sys.exit("the solver's command line is python -m ancf (python -m ancf --help)")
