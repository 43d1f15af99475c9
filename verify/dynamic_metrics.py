"""Stage-by-stage comparison of tip-deflection histories w(t) (BENCHMARK.md sections 4 and 7).

Stages of the luffing motion (the paper's Figs. 7-10 and 12-15): starting 0-0.5 s, luffing 0.5-5 s,
braking 5-5.5 s, steady-state vibration 5.5-10 s. Per stage and model, against the reference:

- max error: max |w - w_ref| over the stage, relative to the reference's amplitude there,
  A_ref = (max w_ref - min w_ref) / 2;
- amplitude error: (A - A_ref) / A_ref;
- frequency: the dominant vibration frequency of w in the stage, from the mean period between
  upward crossings of the stage mean (None when fewer than two periods fit in the stage);
- phase lag: the time shift that best aligns w with w_ref (cross-correlation of the detrended
  signals, refined by a parabola through the peak), in seconds and in degrees of the reference's
  first-mode period;
- errors relative to the reference's swing, swing = max w_ref - min w_ref over the whole run
  (0..t_end): `max_error_swing` = max |w - w_ref| over the stage / swing. The stage amplitude is a
  poor denominator where the reference barely moves (e.g. a near-cancelled post-braking vibration);
  the swing is one scale for every stage;
- phase-aligned error: the max |w(t + tau) - w_ref(t)| over the stage after the time shift tau that
  minimizes it (searched over shifts within half a reference period either way; the same sign
  convention as the phase lag, which it refines from a correlation to the max norm), relative to the stage amplitude
  (`aligned_error`) and to the swing
  (`aligned_error_swing`), with tau as `aligned_shift_s` (positive when w lags). A pure phase error
  leaves it near zero; an amplitude or shape error stays in it. Before t = 0 w is at rest (its
  first value); stage points whose t + tau falls beyond the recorded run are left out (shifts that
  would leave out most of the stage are not considered);
- time-scaled error (when the model's own first-mode frequency f is given): max |w(t f_ref / f) -
  w_ref(t)| over the stage, relative to the swing (`scaled_error_swing`): a vibration started at
  t = 0 with the wrong frequency is aligned over the whole stage, where one shift aligns it at one
  instant only. The slow part of w (phi(t)) is scaled too, which costs of order (f / f_ref - 1) t
  times its rate.
"""
from __future__ import annotations

import math

import numpy as np

INGREDIENTS = ("modes", "mesh", "time")     # of the dynamic reference's own error, in this order (studies/dynamics.py)
STAGES = (("starting", 0.0, 0.5), ("luffing", 0.5, 5.0), ("braking", 5.0, 5.5), ("steady", 5.5, 10.0))


def stage_mask(t, start, end):
    return (t >= start - 1e-12) & (t <= end + 1e-12)


def crossing_frequency(t, w):
    """Hz from upward crossings of the mean (linear interpolation), or None below two periods."""
    d = w - np.mean(w)
    idx = np.nonzero((d[:-1] < 0) & (d[1:] >= 0))[0]
    if idx.size < 3:
        return None
    tc = t[idx] - d[idx] * (t[idx + 1] - t[idx]) / (d[idx + 1] - d[idx])
    return float((idx.size - 1) / (tc[-1] - tc[0]))


def phase_lag(t, w, w_ref, max_lag):
    """Time shift tau (s) with w(t) ~ w_ref(t - tau): positive when w lags the reference."""
    dt = t[1] - t[0]
    a, b = w - w.mean(), w_ref - w_ref.mean()
    n = min(int(round(max_lag / dt)), a.size - 2)
    if n < 1 or not np.any(b):
        return 0.0
    lags = np.arange(-n, n + 1)
    corr = np.array([np.dot(a[max(k, 0):a.size + min(k, 0)], b[max(-k, 0):b.size - max(k, 0)]) for k in lags])
    k = int(np.argmax(corr))
    shift = 0.0
    if 0 < k < corr.size - 1:
        c0, c1, c2 = corr[k - 1:k + 2]
        denom = c0 - 2 * c1 + c2
        shift = 0.5 * (c0 - c2) / denom if denom != 0 else 0.0
    return float((lags[k] + shift) * dt)


def resample(t_from, w_from, t_to):
    return np.interp(t_to, t_from, w_from)


def shifted_error(t, w, ts, rs, tau):
    """max |w(ts + tau) - rs| with w interpolated on its own samples (t, w); before t[0] w is at
    rest (its first value), and points with ts + tau beyond t[-1] are left out (inf when that is
    most of them)."""
    keep = ts + tau <= t[-1] + 1e-12
    if keep.sum() < max(1, ts.size // 2):          # a shift that leaves out most of the stage: refused
        return math.inf
    return float(np.max(np.abs(np.interp(ts[keep] + tau, t, w) - rs[keep])))


def aligned_shift(t, w, ts, rs, start, half_width, samples=81):
    """The shift tau in [start - half_width, start + half_width] that minimizes shifted_error: a
    grid, then a bounded scalar search around its best point. Returns (tau, error)."""
    from scipy.optimize import minimize_scalar
    if half_width <= 0:
        return start, shifted_error(t, w, ts, rs, start)
    grid = start + np.linspace(-half_width, half_width, samples)
    errs = np.array([shifted_error(t, w, ts, rs, tau) for tau in grid])
    k = int(np.argmin(errs))
    step = grid[1] - grid[0]
    if not (0 < k < samples - 1 and np.isfinite(errs[k - 1]) and np.isfinite(errs[k + 1])):
        return float(grid[k]), float(errs[k])
    best = minimize_scalar(lambda tau: shifted_error(t, w, ts, rs, tau), method="bounded",
                           bounds=(grid[k] - step, grid[k] + step), options={"xatol": 1e-7})
    return (float(best.x), float(best.fun)) if best.fun < errs[k] else (float(grid[k]), float(errs[k]))


def stage_metrics(t, w, t_ref, w_ref, reference_frequency, swing=None, stages=STAGES, model_frequency=None):
    """One row per stage for a model's w(t) against the reference (both resampled on t_ref).

    swing: the reference's max - min over the whole run; by default that of the w_ref given (pass it
    when w_ref is a shorter piece of a longer run). stages: (name, start, end) triples.
    model_frequency: the model's first-mode frequency, for the time-scaled error (else None)."""
    t, w_own = np.asarray(t, dtype=float), np.asarray(w, dtype=float)
    t_ref, w_ref = np.asarray(t_ref, dtype=float), np.asarray(w_ref, dtype=float)
    w = resample(t, w_own, t_ref)
    swing = float(np.ptp(w_ref)) if swing is None else float(swing)
    period = 1.0 / reference_frequency if reference_frequency else None
    scale = reference_frequency / model_frequency if reference_frequency and model_frequency else None
    w_scaled = resample(t, w_own, t_ref * scale) if scale else None
    rows = []
    for name, start, end in stages:
        m = stage_mask(t_ref, start, end)
        if m.sum() < 3:
            continue
        ts, ws, rs = t_ref[m], w[m], w_ref[m]
        amp_ref = 0.5 * (rs.max() - rs.min())
        amp = 0.5 * (ws.max() - ws.min())
        f, f_ref = crossing_frequency(ts, ws), crossing_frequency(ts, rs)
        half = 0.5 * period if period else 0.25
        lag = phase_lag(ts, ws, rs, max_lag=half)
        tau, aligned = aligned_shift(t, w_own, ts, rs, 0.0, half)
        max_abs = float(np.max(np.abs(ws - rs)))
        rows.append({
            "stage": name, "start": start, "end": end,
            "max_error": max_abs / amp_ref if amp_ref > 0 else math.nan,
            "max_abs_error": max_abs,
            "amplitude_ref": float(amp_ref),
            "amplitude_error": float((amp - amp_ref) / amp_ref) if amp_ref else math.nan,
            "frequency": f, "frequency_ref": f_ref,
            "frequency_error": (f - f_ref) / f_ref if f and f_ref else None,
            "phase_lag_s": lag, "phase_lag_deg": 360.0 * lag / period if period else None,
            "swing_ref": swing,
            "max_error_swing": max_abs / swing if swing > 0 else math.nan,
            "aligned_shift_s": tau, "aligned_abs_error": aligned,
            "aligned_error": aligned / amp_ref if amp_ref > 0 else math.nan,
            "aligned_error_swing": aligned / swing if swing > 0 else math.nan,
            "scaled_error_swing": float(np.max(np.abs(w_scaled[m] - rs)) / swing) if scale and swing > 0 else None,
        })
    return rows
