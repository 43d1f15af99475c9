"""The prescribed boom angle phi(t) of the dynamic case (eq. 65, BENCHMARK.md section 4).

A motion is a function t -> (phi, phi_dot, phi_ddot). At a velocity jump phi_dot is discontinuous:
the function returns the value just before the jump, or just after it with `after=True`, and
phi_ddot there is the regular part only (the Dirac pulse of the jump is the impulse the integrator
treats separately, ancf.dynamics.impulse). A `Profile` bundles a motion with its jump instants.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from problem import checks
from problem.boom import ProblemError

RATE = 0.1          # dphi/dt while luffing, rad/s (eq. 65)
T_STOP = 5.0        # end of the luffing, s: phi goes 0 -> RATE * T_STOP = 0.5 rad
T_RAMP = 0.5        # t_r of the smoothed profile, s


def paper_motion(t: float, after: bool = False) -> tuple[float, float, float]:
    """Eq. 65 read as the angular velocity: dphi/dt = 0.1 rad/s on (0, 5], 0 elsewhere.

    phi is continuous and piecewise linear, 0 -> 0.5 rad; phi_dot jumps at t = 0 and t = 5 s.
    """
    if t < 0.0 or (t == 0.0 and not after):
        return 0.0, 0.0, 0.0
    if t < T_STOP or (t == T_STOP and not after):
        return RATE * t, RATE, 0.0
    return RATE * T_STOP, 0.0, 0.0


def smoothed_motion(t: float, after: bool = False, t_r: float = T_RAMP) -> tuple[float, float, float]:
    """The same 0.5 rad with cosine ramps of the velocity over t_r at start and stop (C^1, no jumps).

    dphi/dt = 0.05 (1 - cos(pi t / t_r)) on (0, t_r), 0.1 up to 5 s, 0.05 (1 + cos(pi (t - 5) / t_r))
    on (5, 5 + t_r), then 0. `after` is accepted for a common signature; nothing jumps.
    """
    half, k = RATE / 2, math.pi / t_r
    phi_stop = RATE * T_STOP - half * t_r                   # phi(5): the start ramp lost half * t_r
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t < t_r:
        return (half * (t - math.sin(k * t) / k), half * (1 - math.cos(k * t)),
                half * k * math.sin(k * t))
    if t <= T_STOP:
        return RATE * t - half * t_r, RATE, 0.0
    if t < T_STOP + t_r:
        s = t - T_STOP
        return (phi_stop + half * (s + math.sin(k * s) / k), half * (1 + math.cos(k * s)),
                -half * k * math.sin(k * s))
    return RATE * T_STOP, 0.0, 0.0


@dataclass(frozen=True)
class Profile:
    """A prescribed motion phi(t) with the instants where phi_dot jumps."""

    name: str
    motion: Callable[..., tuple[float, float, float]]
    jumps: tuple[float, ...]
    breaks: tuple[float, ...] = ()    # where the motion changes its formula (the jumps among them)

    def __call__(self, t: float, after: bool = False) -> tuple[float, float, float]:
        return self.motion(t, after)


PAPER = Profile("paper", paper_motion, (0.0, T_STOP), (0.0, T_STOP))
SMOOTHED = Profile("smoothed", smoothed_motion, (), (0.0, T_RAMP, T_STOP, T_STOP + T_RAMP))
PROFILES = {p.name: p for p in (PAPER, SMOOTHED)}


def held(phi: float) -> Profile:
    """The boom held at a constant angle phi (no luffing): for free vibration."""
    return Profile(f"held at {phi:g} rad", lambda t, after=False: (phi, 0.0, 0.0), ())


# The limits of a run, for every model of the suite (a campaign's [dynamic], a solid job): a time step the loop can
# still resolve in float64 next to t_end, and a length whose stored series stay in memory.
MIN_DT = 1e-7               # s
MAX_T_END = 1000.0          # s
MAX_STEPS = 2e7             # t_end / dt


def check_seconds(name: str, value) -> float:
    """value, a positive finite number of seconds, or a ProblemError naming `name` (problem.checks.positive)."""
    try:
        return checks.positive(value)
    except ProblemError:
        raise ProblemError(f"{name}: must be a positive number of seconds, got {value!r}") from None


def check_run(dt: float, t_end: float) -> None:
    """A ValueError naming the limit that dt or t_end (positive numbers, s) is outside; the caller names the key's
    place (its message starts with "dt" or "t_end")."""
    check_seconds("dt", dt), check_seconds("t_end", t_end)
    if not MIN_DT <= dt <= t_end:
        raise ValueError(f"dt must lie in [{MIN_DT:g} s, t_end = {t_end:g} s], got {dt!r}")
    if t_end > MAX_T_END or t_end / dt > MAX_STEPS:
        raise ValueError(f"t_end / dt = {t_end:g} s / {dt:g} s is {t_end / dt:.3g} time steps; a run takes t_end <= "
                         f"{MAX_T_END:g} s and at most {MAX_STEPS:.0e} steps (the stored series grow with them): "
                         "shorten t_end or lengthen dt")


def time_levels(profile: Profile, t_end: float, dt: float, t0: float = 0.0) -> list[tuple[float, float, int]]:
    """(start, end, steps) of each interval between velocity jumps: whole numbers of equal steps of at
    most dt, so that every jump is a time level (every model of the suite steps on these levels)."""
    breaks = [t0] + sorted(j for j in profile.jumps if t0 < j < t_end) + [t_end]
    return [(a, b, max(1, math.ceil((b - a) / dt - 1e-9))) for a, b in zip(breaks[:-1], breaks[1:])]
