"""The stage metrics on signals whose answers are known in closed form."""
import numpy as np
import pytest

from verify.dynamic_metrics import crossing_frequency, phase_lag, stage_metrics

T = np.arange(0.0, 10.0 + 5e-4, 1e-3)


def test_crossing_frequency_of_a_sine():
    assert crossing_frequency(T, np.sin(2 * np.pi * 2.037 * T + 0.3)) == pytest.approx(2.037, rel=1e-4)
    assert crossing_frequency(T[:300], np.sin(2 * np.pi * 2.0 * T[:300])) is None   # under two periods


def test_phase_lag_of_a_shifted_sine():
    f, tau = 2.0, 0.0123
    ref = np.sin(2 * np.pi * f * T)
    late = np.sin(2 * np.pi * f * (T - tau))
    assert phase_lag(T, late, ref, 0.25) == pytest.approx(tau, abs=2e-4)
    assert phase_lag(T, ref, late, 0.25) == pytest.approx(-tau, abs=2e-4)


def test_stage_metrics_of_a_scaled_and_shifted_copy():
    f = 2.0
    ref = -0.1 + 0.02 * np.sin(2 * np.pi * f * T)
    model = -0.1 + 0.021 * np.sin(2 * np.pi * f * (T - 0.01))
    rows = {r["stage"]: r for r in stage_metrics(T, model, T, ref, f)}
    steady = rows["steady"]
    assert steady["amplitude_error"] == pytest.approx(0.05, rel=1e-2)
    assert steady["phase_lag_s"] == pytest.approx(0.01, abs=2e-4)
    assert steady["phase_lag_deg"] == pytest.approx(7.2, abs=0.2)
    assert steady["frequency_error"] == pytest.approx(0.0, abs=1e-3)
    assert 0.0 < steady["max_error"] < 0.2
    assert set(rows) == {"starting", "luffing", "braking", "steady"}


# --- errors relative to the swing, and after the phase is aligned -------------------------------------

def test_a_pure_time_shift_is_all_phase():
    f, tau = 2.0, 0.02                       # 14.4 deg of the period: a large plain error
    ref = -0.1 + 0.02 * np.sin(2 * np.pi * f * T)
    model = -0.1 + 0.02 * np.sin(2 * np.pi * f * (T - tau))
    steady = {r["stage"]: r for r in stage_metrics(T, model, T, ref, f)}["steady"]
    # closed form: max |sin(x - d) - sin x| = 2 sin(d / 2), d = 2 pi f tau
    assert steady["max_error"] == pytest.approx(2 * np.sin(np.pi * f * tau), rel=1e-3)
    assert steady["aligned_error"] < 1e-3 * steady["max_error"]
    assert steady["aligned_shift_s"] == pytest.approx(tau, abs=1e-5)
    # swing of the whole reference: 0.04 m; the stage amplitude: 0.02 m
    assert steady["swing_ref"] == pytest.approx(0.04, rel=1e-6)
    assert steady["max_error_swing"] == pytest.approx(steady["max_error"] / 2, rel=1e-9)


def test_a_scaled_amplitude_is_not_phase():
    f = 2.0
    ref = -0.1 + 0.02 * np.sin(2 * np.pi * f * T)
    model = -0.1 + 0.021 * np.sin(2 * np.pi * f * T)
    for r in stage_metrics(T, model, T, ref, f):
        if r["stage"] == "braking" or r["stage"] == "steady":
            # any shift d only adds: |1.05 e^{i d} - 1| >= 0.05
            assert r["aligned_error"] == pytest.approx(r["max_error"], rel=1e-4)   # sampled peaks
            assert r["aligned_error"] == pytest.approx(0.05, rel=1e-3)
            assert abs(r["aligned_shift_s"]) < 1e-4         # a tenth of a sample: the minimum is flat


def test_swing_given_by_the_caller_and_stage_amplitude_are_different_scales():
    f = 2.0
    ref = np.where(T < 5.0, -0.1 * T / 5.0, -0.1) + 0.001 * np.sin(2 * np.pi * f * T)
    model = ref + 1e-4
    rows = {r["stage"]: r for r in stage_metrics(T, model, T, ref, f, swing=0.5)}
    assert rows["steady"]["max_error_swing"] == pytest.approx(1e-4 / 0.5, rel=1e-6)
    assert rows["steady"]["max_error"] == pytest.approx(1e-4 / 0.001, rel=1e-3)


def test_time_scaling_by_the_frequency_ratio_aligns_a_detuned_vibration():
    f_ref, f = 2.0, 2.006                     # 0.3 % off: 8 s later the phase is 17 deg off
    ref = -0.1 + 0.02 * np.sin(2 * np.pi * f_ref * T)
    model = -0.1 + 0.02 * np.sin(2 * np.pi * f * T)
    steady = {r["stage"]: r for r in stage_metrics(T, model, T, ref, f_ref, model_frequency=f)}["steady"]
    assert steady["max_error_swing"] > 0.1
    assert steady["aligned_error_swing"] > 0.02           # one shift cannot align a drifting phase
    assert steady["scaled_error_swing"] < 1e-3
    assert stage_metrics(T, model, T, ref, f_ref)[0]["scaled_error_swing"] is None
