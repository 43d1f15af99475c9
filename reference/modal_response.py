"""The luffing motion of the solid boom by modal superposition: w(t) from the modal data (numpy only).

The modal data come from reference/modal.py (the notation is its docstring's). With u = Phi q on
the first K modes, M-orthonormal, the equations of motion of reference/modal.py project to

    q'' + Lambda q = sin(phi) f_x + cos(phi) f_y + f_M - phi'' f_E + phi'^2 f_C
                     + (phi'^2 Pm - phi'' G) q - 2 phi' G q',                  Lambda = diag(omega^2),

f_j = Phi^T F_j. A velocity jump D of phi' is an impulse: phi'' holds D delta(t - t_j), so across
the jump q is continuous and

    Delta q' = -D (f_E + G q)                     (the momentum balance M Delta u_t = -D M J (r + u),
                                                   projected on the modes; the supports' impulses drop out)

exactly, with no time step. Between breaks of the profile (problem.luffing.Profile.breaks) where phi' is
constant and phi'' = 0 (all of the paper's profile, the constant parts of the smoothed one), the
equations have constant coefficients and a forcing b0 + b_c cos(Omega tau) + b_s sin(Omega tau)
(phi = phi_a + Omega tau), solved in closed form: x = (q, q') = x_p(tau) + expm(A tau) (x(0) - x_p(0)),
x_p = p0 + p_c cos(Omega tau) + p_s sin(Omega tau) with A p0 = -b0, A p_c - Omega p_s = -b_c,
Omega p_c + A p_s = -b_s. Where phi' varies (the smoothed profile's ramps) the equations are
integrated by scipy's DOP853 at relative tolerance `rtol`.

The tip deflection with the static (mode-acceleration) correction of the truncated modes:

    w = tip . q + sum_j a_j(t) R_j + (phi'^2 r_P - phi'' r_J) . q - 2 phi' r_J . q',
    R_j = static_j - tip . (f_j / omega^2),   r_J = static_J - (tip / omega^2) G,   r_P likewise with Pm,

a_j = sin(phi), cos(phi), 1, -phi'', phi'^2 for j = x, y, M, E, C: the exact static flexibility of the
solid minus the part the K modes already carry. At rest it gives the static reference's w for any K.

`integrator="dop853"` integrates every piece with DOP853 instead (the check of the closed form).

What the truncation leaves out (`mode_bounds`, docs/modal_truncation.md; not in the paper): with the static
correction, mode j adds tip_j e_j to w, e_j = q_j - g_j / omega_j^2 (g_j its forcing above). Uncoupled
(G and Pm dropped, terms of order phi' / omega_j), e'' + omega^2 e = -g'' / omega^2 with e(0) = 0, so

    |e_j(t)| <= sum over jumps |D f_E,j| / omega_j                 (the impulses: a 1 / omega decay)
              + sum over breaks (|Delta g_j| / omega_j^2 + |Delta g_j'| / omega_j^3)
              + integral |g_j''| dt / omega_j^3                    (the smooth forcing: 1 / omega^3),

over (0, t_end), g' taken as 0 before the start. The sum of |tip_j| e_j over the modes left out bounds the
truncation's error in w at every instant; the profile's spectrum sets how fast it decays.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

LOADS = ("gravity_x", "gravity_y", "moment", "euler", "centrifugal")


class Modal:
    """The first K modes of one modal-data record, as arrays."""

    def __init__(self, data: dict, K: int | None = None):
        K = data["count"] if K is None else int(K)
        if not 1 <= K <= data["count"]:
            raise ValueError(f"K = {K} modes: the record has {data['count']}")
        s = slice(0, K)
        self.K = K
        self.omega = np.asarray(data["omega"])[s]
        self.tip = np.asarray(data["tip"])[s]
        self.f = {j: np.asarray(data["load"][j])[s] for j in LOADS}
        self.G = np.asarray(data["G"])[s, s]
        self.Pm = np.asarray(data["Pm"])[s, s]
        self.F = np.array([self.f[j] for j in LOADS])          # the loads' rows, in the order of LOADS
        w2 = self.omega ** 2
        self.R = {j: data["static"][j] - self.tip @ (self.f[j] / w2) for j in LOADS}
        self.r_J = np.asarray(data["static_J"])[s] - (self.tip / w2) @ self.G
        self.r_P = np.asarray(data["static_P"])[s] - (self.tip / w2) @ self.Pm

    def forcing(self, phi, phi_dot, phi_ddot):
        """sin(phi) f_x + cos(phi) f_y + f_M - phi'' f_E + phi'^2 f_C (module doc)."""
        return np.array([math.sin(phi), math.cos(phi), 1.0, -phi_ddot, phi_dot ** 2]) @ self.F

    def acceleration_matrix(self, phi_dot, phi_ddot) -> np.ndarray:
        """The K x 2K matrix that gives q'' from (q, q') (module doc), the forcing aside:
        [-Lambda + phi'^2 Pm - phi'' G,  -2 phi' G]."""
        return np.hstack([-np.diag(self.omega ** 2) + phi_dot ** 2 * self.Pm - phi_ddot * self.G,
                          -2.0 * phi_dot * self.G])

    def static_state(self, phi: float) -> np.ndarray:
        return np.concatenate([self.forcing(phi, 0.0, 0.0) / self.omega ** 2, np.zeros(self.K)])

    def tip_deflection(self, x, phi, phi_dot, phi_ddot) -> float:
        q, v = x[:self.K], x[self.K:]
        R = self.R
        static = (math.sin(phi) * R["gravity_x"] + math.cos(phi) * R["gravity_y"] + R["moment"]
                  - phi_ddot * R["euler"] + phi_dot ** 2 * R["centrifugal"])
        return float(self.tip @ q + static + (phi_dot ** 2 * self.r_P - phi_ddot * self.r_J) @ q
                     - 2.0 * phi_dot * (self.r_J @ v))

    def system_matrix(self, phi_dot: float) -> np.ndarray:
        """A of x' = A x + b for constant phi' and phi'' = 0."""
        K = self.K
        A = np.zeros((2 * K, 2 * K))
        A[:K, K:] = np.eye(K)
        A[K:] = self.acceleration_matrix(phi_dot, 0.0)
        return A


def _pieces(profile, t_end: float):
    breaks = sorted({0.0, t_end, *(b for b in profile.breaks if 0.0 < b < t_end)})
    return list(zip(breaks[:-1], breaks[1:]))


def _constant_rate(profile, a: float, b: float) -> float | None:
    """phi' if it is constant with phi'' = 0 on (a, b), else None."""
    samples = [profile(a, after=True)] + [profile(a + s * (b - a)) for s in (0.25, 0.5, 0.75, 1.0)]
    rates = [p[1] for p in samples]
    if all(p[2] == 0.0 for p in samples) and max(rates) - min(rates) <= 1e-14 * max(1.0, abs(rates[0])):
        return rates[0]
    return None


def _closed_form(modal: Modal, x0, phi_a: float, rate: float, taus: np.ndarray) -> np.ndarray:
    """States at tau = taus (ascending, > 0) of the constant-coefficient piece starting at x0."""
    K = modal.K
    A = modal.system_matrix(rate)
    f = modal.f
    sa, ca = math.sin(phi_a), math.cos(phi_a)
    lift = lambda g: np.concatenate([np.zeros(K), g])
    b0 = lift(f["moment"] + rate ** 2 * f["centrifugal"])
    bc = lift(sa * f["gravity_x"] + ca * f["gravity_y"])     # sin(phi_a + W tau), cos(...) expanded
    bs = lift(ca * f["gravity_x"] - sa * f["gravity_y"])
    if rate == 0.0:
        b0, bc, bs = b0 + bc, 0.0 * bc, 0.0 * bs
    p0 = np.linalg.solve(A, -b0)
    I = np.eye(2 * K)
    big = np.block([[A, -rate * I], [rate * I, A]])
    pc, ps = np.split(np.linalg.solve(big, -np.concatenate([bc, bs])), 2)
    particular = lambda tau: p0 + pc * math.cos(rate * tau) + ps * math.sin(rate * tau)
    y = x0 - particular(0.0)
    out = np.empty((taus.size, 2 * K))
    propagators, previous = {}, 0.0
    for i, tau in enumerate(taus):
        step = tau - previous
        key = round(step, 12)
        if key not in propagators:
            propagators[key] = scipy.linalg.expm(A * step)
        y = propagators[key] @ y
        previous = tau
        out[i] = y + particular(tau)
    return out


def _integrated(modal: Modal, profile, x0, a: float, b: float, times: np.ndarray, rtol: float) -> np.ndarray:
    K = modal.K

    rates = [None, None]                   # (phi', phi'') and their acceleration matrix, kept while constant

    def rhs(t, x):
        phi, phi_dot, phi_ddot = profile(t)
        if rates[0] != (phi_dot, phi_ddot):
            rates[:] = [(phi_dot, phi_ddot), modal.acceleration_matrix(phi_dot, phi_ddot)]
        out = np.empty(2 * K)
        out[:K] = x[K:]
        out[K:] = rates[1] @ x + modal.forcing(phi, phi_dot, phi_ddot)
        return out

    scale = max(np.max(np.abs(x0[:K])), 1e-30)
    atol = np.concatenate([np.full(K, rtol * scale), rtol * scale * modal.omega])
    sol = solve_ivp(rhs, (a, b), x0, method="DOP853", t_eval=times, rtol=rtol, atol=atol, dense_output=False)
    if not sol.success:
        raise RuntimeError(f"DOP853 failed on ({a}, {b}) s: {sol.message}")
    return sol.y.T


def mode_bounds(data: dict, profile, t_end: float, samples: int = 2000) -> np.ndarray:
    """|tip_j| times the bound on |e_j(t)| over (0, t_end) of the module doc, for every mode of the record (m)."""
    modal = Modal(data)
    om = modal.omega

    def g(t, after=False):
        phi, phi_dot, phi_ddot = profile(t, after)
        return modal.forcing(phi, phi_dot, phi_ddot)

    bound = np.zeros(om.size)
    before, slope_before = g(0.0), np.zeros(om.size)          # at rest before the start
    for a, b in _pieces(profile, t_end):
        if a in profile.jumps:
            D = profile(a, after=True)[1] - profile(a)[1]
            bound += abs(D) * np.abs(modal.f["euler"]) / om
        ts = np.linspace(a, b, samples)
        gs = np.array([g(a, after=True)] + [g(t) for t in ts[1:]])
        slope = np.gradient(gs, ts, axis=0)
        bound += np.abs(gs[0] - before) / om ** 2 + np.abs(slope[0] - slope_before) / om ** 3
        bound += np.abs(np.diff(slope, axis=0)).sum(axis=0) / om ** 3      # integral |g''| over the piece
        before, slope_before = gs[-1], slope[-1]
    return np.abs(modal.tip) * bound


def truncation_bound(bounds: np.ndarray, n: int) -> tuple[float, float | None]:
    """What the modes after the first n leave out of w (m): the sum of `bounds` over the modes n + 1 .. of the
    record, and an estimate of the rest beyond the record's last mode, extrapolated geometrically from its last
    two halvings (None when they do not decrease)."""
    count = bounds.size
    within = float(bounds[n:].sum())
    half, quarter = bounds[count // 2:].sum(), bounds[count // 4:count // 2].sum()
    ratio = half / quarter if quarter > 0 else math.inf
    beyond = float(half * ratio / (1.0 - ratio)) if ratio < 1.0 else None
    return within, beyond


def tip_history(data: dict, profile, times, K: int | None = None, integrator: str = "closed-form",
                rtol: float = 1e-11) -> np.ndarray:
    """w at `times` (s, ascending, from 0) of the luffing motion `profile` from the static state at phi(0).

    data: a modal-data record (reference/modal.py); K: the number of modes used (default all);
    integrator: "closed-form" (exact where phi' is constant, DOP853 at rtol elsewhere) or "dop853"."""
    if integrator not in ("closed-form", "dop853"):
        raise ValueError(f"unknown integrator {integrator!r}; use 'closed-form' or 'dop853'")
    modal = Modal(data, K)
    times = np.asarray(times, dtype=float)
    if times.size == 0 or times[0] != 0.0 or np.any(np.diff(times) <= 0.0):
        raise ValueError("times must start at 0 and increase")
    w = np.empty(times.size)
    x = modal.static_state(profile(0.0)[0])
    w[0] = modal.tip_deflection(x, *profile(0.0))
    jumps = set(profile.jumps)
    for a, b in _pieces(profile, times[-1]):
        phi_a, rate_before, _ = profile(a)
        if a in jumps:                                       # the impulse of the velocity jump
            D = profile(a, after=True)[1] - rate_before
            x = x.copy()
            x[modal.K:] -= D * (modal.f["euler"] + modal.G @ x[:modal.K])
        inside = (times > a) & (times <= b)
        ts = np.append(times[inside], b) if not np.any(times == b) else times[inside]
        rate = _constant_rate(profile, a, b) if integrator == "closed-form" else None
        if rate is not None:
            states = _closed_form(modal, x, phi_a, rate, ts - a)
        else:
            states = _integrated(modal, profile, x, a, b, ts, rtol)
        for t, state, k in zip(ts, states, np.nonzero(inside)[0] if inside.any() else []):
            w[k] = modal.tip_deflection(state, *profile(t))
        x = states[-1]
    return w
