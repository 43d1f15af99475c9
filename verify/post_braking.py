"""How much the post-braking vibration amplitude depends on the first-mode frequency (closed form).

Model. In the boom frame the first in-plane mode is an undamped oscillator driven by the base's
angular acceleration (the Euler term -phi_ddot M J r of reference/modal.py, ancf's impulse at a jump):

    q'' + omega^2 q = -g phi_ddot(t) + (slow gravity and moment terms),

w = c q + the quasi-static part. Paper profile: phi_ddot = r delta(t) - r delta(t - T), r = 0.1 rad/s,
T = 5 s. The jump at t = 0 starts a free vibration of tip amplitude a = c g r / omega,
w_1 = -a sin(omega t); the opposite jump at T starts w_2 = +a sin(omega (t - T)). After braking

    w_1 + w_2 = -a [sin(omega t) - sin(omega (t - T))] = -2 a sin(omega T / 2) cos(omega (t - T / 2)),

so the post-braking amplitude is A(f) = 2 a |sin(pi f T)| (f = omega / 2 pi): the braking impulse
meets the vibration started at t = 0, and A depends on where in its cycle it meets it. With a held:

    d ln A / d ln f = pi f T cot(pi f T)                                     (the phase factor)

which is large where f T is near a whole number (near-cancellation). When f changes through the
stiffness (E), a = c g r / omega changes too: d ln a / d ln f = -1, so the stiffness sensitivity is
pi f T cot(pi f T) - 1. The quasi-static part (gravity turned by phi, w_s cos phi) adds a velocity
jump w_s sin(phi(T)) r at braking only (sin phi(0) = 0), of the same sign as the braking impulse's,
so the two free vibrations have amplitudes a and a (1 + rho), rho = |w_s| sin(phi(T)) r / (a omega)
the ratio of that velocity jump to the impulse's: A^2 = a^2 + a^2 (1 + rho)^2 - 2 a^2 (1 + rho)
cos(2 pi f T). rho is of order |w_s| / L, small for this boom; `rho` is a parameter, 0 by default.

Smoothed profile: each jump is spread into a half-sine pulse of phi_ddot of duration t_r with the same
integral r; the stop pulse is the start pulse shifted by T with the opposite sign, so the same
cancellation factor holds and each free vibration is filtered by the pulse's spectrum,

    H(omega) = int_0^t_r (pi / (2 t_r)) sin(pi t / t_r) e^{-i omega t} dt / 1
             = (1 + e^{-i omega t_r}) / (2 (1 - (omega t_r / pi)^2)),
    |H| = |cos(pi f t_r)| / |1 - (2 f t_r)^2|,

A(f) = 2 a |H(omega)| |sin(pi f T)|, and d ln A / d ln f gains d ln |H| / d ln f
= -pi f t_r tan(pi f t_r) + 2 (2 f t_r)^2 / (1 - (2 f t_r)^2).

`measured_sensitivity` checks the closed form against the ANCF model itself: runs with E scaled by
(1 +- eps)^2 (f scaled by 1 +- eps), the post-braking amplitude of each by a least-squares fit of the
first mode over the steady stage, and a central difference in ln f.
"""
from __future__ import annotations

import math

import numpy as np

from ancf import dynamics

from problem import luffing
from ancf.assembly import assemble

from . import ancf_cases

T_BRAKE = luffing.T_STOP          # s, from the first jump to the second


def ramp_filter(f: float, t_r: float) -> float:
    """|H(2 pi f)| of a half-sine acceleration pulse of duration t_r (1 for t_r = 0: an impulse)."""
    if t_r <= 0.0:
        return 1.0
    x = 2.0 * f * t_r
    if abs(1.0 - x * x) < 1e-12:              # the removable point x = 1: |H| -> pi / 4
        return math.pi / 4.0
    return abs(math.cos(math.pi * f * t_r)) / abs(1.0 - x * x)


def amplitude_factor(f: float, T: float = T_BRAKE, t_r: float = 0.0, rho: float = 0.0) -> float:
    """A(f) / a: the post-braking amplitude in units of the amplitude one impulse excites."""
    c = math.cos(2.0 * math.pi * f * T)
    return ramp_filter(f, t_r) * math.sqrt(max(1.0 + (1.0 + rho) ** 2 - 2.0 * (1.0 + rho) * c, 0.0))


def phase_sensitivity(f: float, T: float = T_BRAKE, t_r: float = 0.0, rho: float = 0.0) -> float:
    """d ln A / d ln f with the one-impulse amplitude a held: the phase factor pi f T cot(pi f T)
    (rho = 0), plus the ramp filter's d ln|H| / d ln f for t_r > 0."""
    x = 2.0 * math.pi * f * T
    s = (1.0 + rho) * x * math.sin(x) / (1.0 + (1.0 + rho) ** 2 - 2.0 * (1.0 + rho) * math.cos(x))
    if t_r > 0.0:
        y = 2.0 * f * t_r
        s += -math.pi * f * t_r * math.tan(math.pi * f * t_r) + 2.0 * y * y / (1.0 - y * y)
    return s


def stiffness_sensitivity(f: float, T: float = T_BRAKE, t_r: float = 0.0, rho: float = 0.0) -> float:
    """d ln A / d ln f when f moves through the stiffness: a ~ 1 / omega adds -1."""
    return phase_sensitivity(f, T, t_r, rho) - 1.0


def profile_ramp(profile: str) -> float:
    """t_r of a campaign profile: 0 for the paper's jumps, luffing.T_RAMP for the smoothed one."""
    return 0.0 if profile == "paper" else luffing.T_RAMP


def fitted_amplitude(t, w, f: float, start: float, end: float | None = None) -> float:
    """Amplitude of the f-component of w on [start, end]: least squares on 1, cos, sin(2 pi f t)."""
    t, w = np.asarray(t, dtype=float), np.asarray(w, dtype=float)
    m = (t >= start) & (t <= (t[-1] if end is None else end))
    x = 2.0 * math.pi * f * t[m]
    basis = np.column_stack([np.ones(x.size), np.cos(x), np.sin(x)])
    coef = np.linalg.lstsq(basis, w[m], rcond=None)[0]
    return float(math.hypot(coef[1], coef[2]))


def measured_sensitivity(boom, n_nodes: int = 28, profile: str = "paper", eps: float = 2e-3,
                         dt: float = 1e-3, t_end: float = 8.0, start: float = 5.5) -> dict:
    """d ln A / d ln f of the ANCF model itself: E scaled by (1 +- eps)^2, A fitted on [start, t_end].

    Returns f (the unscaled model's first in-plane frequency, Hz), the measured derivative and the
    closed forms at f (stiffness_sensitivity, phase_sensitivity)."""
    amps, freqs = [], []
    for s in (1.0 - eps, 1.0 + eps):
        model = assemble(boom.with_(youngs_modulus=boom.youngs_modulus * s * s), n_nodes)
        f = ancf_cases.first_in_plane_frequency(model)
        run = dynamics.simulate(model, luffing.PROFILES[profile], dt=dt, t_end=t_end)
        amps.append(fitted_amplitude(run.t, run.tip_deflection, f, start))
        freqs.append(f)
    f0 = ancf_cases.first_in_plane_frequency(assemble(boom, n_nodes))
    t_r = profile_ramp(profile)
    return {"frequency": f0, "measured": math.log(amps[1] / amps[0]) / math.log(freqs[1] / freqs[0]),
            "amplitudes": amps, "frequencies": freqs,
            "stiffness_closed_form": stiffness_sensitivity(f0, t_r=t_r),
            "phase_closed_form": phase_sensitivity(f0, t_r=t_r)}
