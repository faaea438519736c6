"""The logged roll and pitch as the firmware's complementary filter (``attitude_estimate``).

Analytic cases first: the accelerometer's tilt of a static specific force, its causal trailing
mean. Then a planted log: a true attitude, a biased noisy gyro, an accelerometer that reads
a fraction of the tilt (as a quadrotor's does in flight) and a logged angle integrated through
θ̇_log = ω + k (θ_acc − θ_log) with a known k: the identification recovers k, the correction of
the rates gives the true rate back. The window filter against its closed-form solution. Last,
the TU Delft flight: with k = 0 the score is the moment observer's own.
"""

from __future__ import annotations

import dataclasses
import math
import types
import warnings

import numpy as np
import pytest

import aerostat_uav as au
from aerostat_uav import attitude_estimate as ae, fitting, moment_observer as mo
from aerostat_uav.constants import G0
from aerostat_uav.logs import LogWarning
from aerostat_uav.logs.datapaths import load_flight
from aerostat_uav.validation import ParameterError
from sensor_logs import grid_series, sensor_log

DT = 0.01
K_TRUE = (0.55, 0.45)  # planted gains, roll and pitch [1/s]
GYRO_BIAS = 0.01  # [rad/s]
M_MEAN = int(round(ae.TILT_MEAN_S / DT))  # samples of the tilt's trailing mean (10)


def _series(n, *, roll=0.0, pitch=0.0, rates=None, airborne=None, t=None):
    """A minimal causal LogSeries on a 100 Hz grid, roll and pitch measured too."""
    return grid_series(n, DT, roll=roll, pitch=pitch, rates=rates, airborne=airborne, t=t, angles_measured=True)


def _static_force(phi, theta):
    """The specific force at rest with roll φ, pitch θ: f = −g·[−sin θ, sin φ cos θ, cos φ cos θ]."""
    return (G0 * np.sin(theta), -G0 * np.sin(phi) * np.cos(theta), -G0 * np.cos(phi) * np.cos(theta))


_log = sensor_log


# --- accelerometer_tilt ----------------------------------------------------------------------

def test_level_at_rest_reads_no_tilt():
    s = _series(40)
    tilt = ae.accelerometer_tilt(s, _log(s.t, *_static_force(0.0, 0.0)))
    assert tilt.shape == (40, 2)
    np.testing.assert_array_equal(tilt, 0.0)  # atan2(±0, g): exactly zero


@pytest.mark.parametrize("phi, theta", [(0.2, 0.0), (0.0, -0.3), (0.15, 0.25), (-0.4, -0.1)])
def test_static_tilt_is_read_back(phi, theta):
    s = _series(30)
    tilt = ae.accelerometer_tilt(s, _log(s.t, *_static_force(phi, theta)))
    np.testing.assert_allclose(tilt[:, 0], phi, rtol=0, atol=1e-12)  # atan2 of exact products: rounding
    np.testing.assert_allclose(tilt[:, 1], theta, rtol=0, atol=1e-12)


def test_trailing_mean_is_causal_and_settles_after_its_length():
    """A step in the log's force just after grid sample k: nothing at ≤ k moves; from
    k + TILT_MEAN_S/dt on the mean holds only new samples, so it is the new tilt."""
    n, k = 200, 80
    s = _series(n)
    t = s.t.copy()
    old, new = _static_force(0.05, -0.02), _static_force(0.2, 0.1)
    later = t > s.t[k]
    f = [np.where(later, b, a) for a, b in zip(old, new)]
    base = ae.accelerometer_tilt(s, _log(t, *old))
    step = ae.accelerometer_tilt(s, _log(t, *f))
    np.testing.assert_array_equal(step[:k + 1], base[:k + 1])
    assert not np.allclose(step[k + 1], base[k + 1])  # seen at once after k, one sample in the mean
    np.testing.assert_allclose(step[k + M_MEAN:], [[0.2, 0.1]] * (n - k - M_MEAN), rtol=0, atol=1e-12)
    # one sample earlier the mean still holds the old sample k: a tenth of the step short
    np.testing.assert_allclose(step[k + M_MEAN - 1], [0.2 - 0.15 / M_MEAN, 0.1 - 0.12 / M_MEAN], atol=1e-12)


def test_no_accelerometer_gives_none():
    s = _series(30)
    full = _log(s.t, *_static_force(0.1, 0.1))
    for drop in ("acc_x_mps2", "acc_y_mps2", "acc_z_mps2"):
        assert ae.accelerometer_tilt(s, types.SimpleNamespace(data=full.data.drop(columns=drop))) is None
    assert ae.accelerometer_tilt(s, _log(s.t, np.nan, np.nan, np.nan)) is None


# --- the planted log -------------------------------------------------------------------------

N_PLANT = 4000  # 40 s
SUB = 10  # Euler substeps per grid step of the planted firmware


def _attitude(t):
    """The true roll and pitch [rad] (three sines each, ~2 deg) and their rates [rad/s]."""
    th, w = np.zeros((t.size, 2)), np.zeros((t.size, 2))
    for ax in range(2):
        for amp_deg, f_hz, ph in ((1.2, 0.13, 0.3 + ax), (0.8, 0.37, 1.1 * ax), (0.5, 0.9, 2.0 - ax)):
            a, om = math.radians(amp_deg), 2 * math.pi * f_hz
            th[:, ax] += a * np.sin(om * t + ph)
            w[:, ax] += a * om * np.cos(om * t + ph)
    return th, w


def _planted(seed=7, gain=K_TRUE, gain_after=None, after_s=np.inf):
    """Series, log and true rate of a planted flight. The accelerometer reads 0.3 of the true
    tilt + N(0, 0.1 deg) per 100 Hz sample; the gyro the true rate + 0.01 rad/s + N(0, 5e-4
    rad/s). The logged angle integrates θ̇_log = ω + k (θ_acc − θ_log) in 1 ms Euler steps
    (the accelerometer sample held, ω exact): close to the continuous filter, so the series'
    centred derivative is its rate at the grid time (10 ms steps would put the filter's
    increment half a step off the centred derivative: k ~10 % low). ``gain_after`` from the
    first grid step after ``after_s`` [s] on."""
    rng = np.random.default_rng(seed)
    t = np.arange(N_PLANT) * DT
    th, w = _attitude(t)
    acc_tilt = 0.3 * th + rng.normal(0.0, math.radians(0.1), th.shape)
    h = DT / SUB
    _, wf = _attitude(np.arange(N_PLANT * SUB) * h)
    k = np.where((t > after_s)[:, None], np.asarray(gain_after if gain_after is not None else gain, float),
                 np.asarray(gain, float))
    logged = np.empty((N_PLANT, 2))
    cur = th[0].copy()
    for i in range(N_PLANT):
        logged[i] = cur
        for j in range(SUB):
            cur = cur + h * (wf[i * SUB + j] + k[i] * (acc_tilt[i] - cur))
    gyro = w + GYRO_BIAS + rng.normal(0.0, 5e-4, w.shape)
    rates = np.zeros((N_PLANT, 3))
    rates[:, :2] = np.gradient(logged, DT, axis=0)
    s = _series(N_PLANT, roll=logged[:, 0], pitch=logged[:, 1], rates=rates)
    log = _log(t, *_static_force(acc_tilt[:, 0], acc_tilt[:, 1]),
               np.degrees(gyro[:, 0]), np.degrees(gyro[:, 1]))
    return s, log, w


@pytest.fixture(scope="module")
def planted():
    return _planted()


def test_identify_gain_recovers_the_planted_gain(planted):
    s, log, _ = planted
    g = ae.identify_gain(s, log)
    assert isinstance(g, ae.EstimatorGain)
    # 5 %: the trailing 0.1 s mean of the tilt lags the raw samples the planted firmware uses
    # by 45 ms, which costs k 2.3 % (measured without any noise); the noise adds < 0.5 % over
    # three seeds. A gain off by the 10 % of a half-step misalignment would fail.
    assert g.roll == pytest.approx(K_TRUE[0], rel=0.05)
    assert g.pitch == pytest.approx(K_TRUE[1], rel=0.05)
    # R² 0.98 measured: what is left is the gyro's white noise (and that lag)
    assert g.r2_roll > 0.95 and g.r2_pitch > 0.95
    assert g.samples == N_PLANT and g.until_s == math.inf


def test_identify_gain_uses_only_the_samples_up_to_until_s(planted):
    s, log, _ = planted
    until = 20.0
    s2, log2, _ = _planted(gain_after=(1.5, 0.1), after_s=until)
    # identical up to until_s, so an identification there is bit-for-bit the same
    early, early2 = ae.identify_gain(s, log, until_s=until), ae.identify_gain(s2, log2, until_s=until)
    assert early == early2
    assert early.until_s == until and early.samples == int(np.sum(s.t - s.t[0] <= until))
    assert early.roll == pytest.approx(K_TRUE[0], rel=0.05)  # the same tolerance as on the whole log
    # the whole second log sees the other gain (the test would not notice an ignored until_s otherwise)
    whole2 = ae.identify_gain(s2, log2)
    assert whole2.roll > 1.3 * K_TRUE[0] and whole2.pitch < 0.7 * K_TRUE[1]
    # valid restricts the same way
    valid = s.t - s.t[0] <= until
    assert ae.identify_gain(s2, log2, valid=valid)[:2] == early2[:2]


def test_identify_gain_refuses_without_gyro_accelerometer_or_samples(planted):
    s, log, _ = planted
    assert issubclass(ParameterError, ValueError)
    with pytest.raises(ParameterError, match="gyro"):
        ae.identify_gain(s, types.SimpleNamespace(data=log.data.drop(columns="gyro_y_dps")))
    with pytest.raises(ParameterError, match="accelerometer"):
        ae.identify_gain(s, types.SimpleNamespace(data=log.data.drop(columns="acc_z_mps2")))
    few = np.zeros(s.t.size, bool)
    few[100:149] = True
    with pytest.raises(ParameterError, match="49 usable samples"):
        ae.identify_gain(s, log, valid=few)
    few[149] = True  # 50 is enough
    assert np.isfinite(ae.identify_gain(s, log, valid=few).roll)
    with pytest.raises(ParameterError, match="usable samples"):
        ae.identify_gain(dataclasses.replace(s, airborne=few & (s.t < 1.45)), log)  # the default is airborne


# --- airframe_rates --------------------------------------------------------------------------

def test_airframe_rates_give_the_true_rate_back(planted):
    s, log, w_true = planted
    tilt = ae.accelerometer_tilt(s, log)
    out = ae.airframe_rates(s, tilt, K_TRUE)
    rms = lambda r: np.sqrt(np.mean((r[:, :2] - w_true) ** 2, axis=0))  # noqa: E731
    # 0.10 of the uncorrected error measured (what is left is the tilt noise the 0.1 s mean
    # leaves out, times k); asserted below a quarter
    assert np.all(rms(out.rates) < 0.25 * rms(s.rates))
    np.testing.assert_array_equal(out.rates[:, 2], s.rates[:, 2])  # yaw rate untouched
    np.testing.assert_array_equal(out.roll, s.roll)
    assert out is not s and not np.shares_memory(out.rates, s.rates)


def test_airframe_rates_keep_the_rate_where_the_tilt_is_nan_and_refuse_bad_gains(planted):
    s, log, _ = planted
    tilt = ae.accelerometer_tilt(s, log).copy()
    tilt[100:200, 0] = np.nan
    out = ae.airframe_rates(s, tilt, K_TRUE)
    np.testing.assert_array_equal(out.rates[100:200, 0], s.rates[100:200, 0])
    assert not np.allclose(out.rates[100:200, 1], s.rates[100:200, 1])  # pitch still corrected
    assert np.isfinite(out.rates).all()
    np.testing.assert_array_equal(ae.airframe_rates(s, tilt, (0.0, 0.0)).rates, s.rates)
    for bad in ((-0.1, 0.45), (0.55, -1e-9), (np.nan, 0.45), (0.55, np.inf)):
        with pytest.raises(ValueError, match=">= 0"):
            ae.airframe_rates(s, tilt, bad)


# --- estimated_angles ------------------------------------------------------------------------

N_WIN = 60


def _windows(seed=2, m=4, n=200):
    rng = np.random.default_rng(seed)
    s = _series(n, roll=rng.normal(0.0, 0.05, n), pitch=rng.normal(0.0, 0.05, n))
    starts = np.array([20, 50, 90, 130])[:m]
    pred = rng.normal(0.0, 3.0, (m, N_WIN, 6))
    tilt = rng.normal(0.0, 0.05, (n, 2))
    return s, starts, pred, tilt


def test_zero_gain_returns_the_prediction_and_other_channels_are_untouched():
    s, starts, pred, tilt = _windows()
    keep = pred.copy()
    np.testing.assert_array_equal(ae.estimated_angles(pred, s, starts, tilt, (0.0, 0.0)), pred)
    out = ae.estimated_angles(pred, s, starts, tilt, K_TRUE)
    np.testing.assert_array_equal(pred, keep)  # a copy: the input is not modified
    assert out is not pred and not np.shares_memory(out, pred)
    for c in (0, 3, 4, 5):
        np.testing.assert_array_equal(out[:, :, c], pred[:, :, c])
    assert not np.allclose(out[:, :, 1], pred[:, :, 1]) and not np.allclose(out[:, :, 2], pred[:, :, 2])
    with pytest.raises(ValueError, match=">= 0"):
        ae.estimated_angles(pred, s, starts, tilt, (0.5, -0.5))


def test_held_angle_and_tilt_follow_the_first_order_solution():
    """Prediction constant at θ0 (the logged angle at the start), tilt held at a: with
    c the logged-minus-airframe offset, c_0 = 0 and c_j = c_{j−1} + k dt (a − θ0 − c_{j−1}),
    so a − θ0 − c_j = (1 − k dt)(a − θ0 − c_{j−1}) and c_j = (a − θ0)(1 − (1 − k dt)^j):
    the j-th sample after the start is θ0 + (a − θ0)(1 − (1 − k dt)^j), exactly for these
    Euler steps."""
    n = 300
    theta0 = np.radians([[1.5, -2.0], [-0.7, 0.4], [3.0, 1.0]])  # per window, roll and pitch
    a = np.radians([[4.0, 1.0], [-3.0, -2.5], [0.5, 6.0]])
    starts = np.array([30, 120, 210])
    roll, pitch = np.zeros(n), np.zeros(n)
    roll[starts], pitch[starts] = theta0[:, 0], theta0[:, 1]
    s = _series(n, roll=roll, pitch=pitch)
    tilt = np.full((n, 2), 0.3)
    tilt[starts] = a
    pred = np.zeros((3, N_WIN, 6))
    pred[:, :, 1] = np.degrees(theta0[:, 0])[:, None]
    pred[:, :, 2] = np.degrees(theta0[:, 1])[:, None]
    k = (0.9, 2.5)
    out = ae.estimated_angles(pred, s, starts, tilt, k)
    j = np.arange(1, N_WIN + 1)
    for ax, col in ((0, 1), (1, 2)):
        th0, aa = np.degrees(theta0[:, ax])[:, None], np.degrees(a[:, ax])[:, None]
        expect = th0 + (aa - th0) * (1.0 - (1.0 - k[ax] * DT) ** j)
        np.testing.assert_allclose(out[:, :, col], expect, rtol=0, atol=1e-12)  # degrees of order 5: rounding
    # and the offset grows: after 60 steps at k = 2.5 it is 1 − 0.975^60 ≈ 0.78 of the way
    assert np.all(np.abs(out[:, -1, 2] - pred[:, -1, 2]) > 0.7 * np.degrees(np.abs(a[:, 1] - theta0[:, 1])))


def test_nan_tilt_at_a_start_leaves_that_window_alone():
    s, starts, pred, tilt = _windows()
    tilt = tilt.copy()
    tilt[starts[1], 0] = np.nan
    tilt[starts[1] + 1:starts[1] + 5, 1] = np.nan  # NaN after the start does not matter: the start's is held
    out = ae.estimated_angles(pred, s, starts, tilt, K_TRUE)
    np.testing.assert_array_equal(out[1, :, 1], pred[1, :, 1])
    assert not np.allclose(out[1, :, 2], pred[1, :, 2])  # the pitch of that window is still filtered
    assert np.isfinite(out).all()
    others = [0, 2, 3]
    ref = ae.estimated_angles(pred[others], s, starts[others], tilt, K_TRUE)
    np.testing.assert_array_equal(out[others], ref)  # windows are independent


# --- the TU Delft flight ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def tud():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LogWarning)
        log = load_flight("tud/exp2020-07-24_3")
    s = fitting.prepare(log, causal=True)
    vehicle = au.presets.get("ardrone2_measured")
    tilt = ae.accelerometer_tilt(s, log)
    return vehicle, s, tilt, mo.score_observed(vehicle, s, 0.5, vertical=True)


def test_tud_zero_gain_is_the_moment_observer_score(tud):
    vehicle, s, tilt, ref = tud
    assert tilt is not None and np.isfinite(tilt[s.airborne]).all()
    got = ae.score_through_filter(vehicle, s, tilt, (0.0, 0.0), 0.5)
    assert got["windows"] == ref["windows"] and got["horizon_s"] == ref["horizon_s"]
    assert got["attitude_estimate_gain"] == (0.0, 0.0)
    assert set(got["channels"]) == set(ref["channels"]) and "roll_deg" in got["channels"]
    for c, m in ref["channels"].items():
        for key, v in m.items():
            assert got["channels"][c][key] == pytest.approx(v, rel=1e-12, nan_ok=True), (c, key)


def test_tud_gain_changes_only_roll_and_pitch(tud):
    vehicle, s, tilt, ref = tud
    got = ae.score_through_filter(vehicle, s, tilt, (0.55, 0.45), 0.5)
    assert got["attitude_estimate_gain"] == (0.55, 0.45)
    for c in ("roll_deg", "pitch_deg"):
        # 10 % (roll) and 9 % (pitch) lower measured; 2 % is far over any rounding
        assert abs(got["channels"][c]["rmse"] - ref["channels"][c]["rmse"]) > 0.02 * ref["channels"][c]["rmse"]
        assert got["channels"][c]["rmse_hold"] == ref["channels"][c]["rmse_hold"]  # the same windows
    for c in set(ref["channels"]) - {"roll_deg", "pitch_deg"}:
        assert got["channels"][c] == ref["channels"][c], c


def test_the_pair_gain_comes_from_the_fit_flights_gyro_else_the_scored_flights_segment():
    """attitude_skill.estimator_gain (docs/validation.md §3b): the fit flight's gyro over all of it
    where it has one; else the scored flight's own samples up to its calibration segment's end,
    less half the centred derivative's window (that rate reads ahead); else None."""
    import dataclasses

    from aerostat_uav.attitude_skill import estimator_gain
    from aerostat_uav.fitting.series import DERIVATIVE_WINDOW_S

    fit_s, fit_log, _ = _planted(seed=3, gain=(0.3, 0.3))
    scored_s, scored_log, _ = _planted(seed=5, gain_after=(1.5, 1.5), after_s=20.0)
    no_gyro = types.SimpleNamespace(data=fit_log.data.drop(columns=["gyro_x_dps", "gyro_y_dps"]))
    series = {"F": fit_s, "S": scored_s}
    segments = {"F": (100, 400), "S": (1500, 1800)}  # the scored one ends at 17.99 s, before the change
    g = estimator_gain("F", "S", series, {"F": fit_log, "S": scored_log}, segments)
    assert g == ae.identify_gain(fit_s, fit_log) and math.isinf(g.until_s)
    assert g.roll == pytest.approx(0.3, rel=0.05)  # the fit flight's own gain, not the scored one's
    g = estimator_gain("F", "S", series, {"F": no_gyro, "S": scored_log}, segments)
    until = scored_s.t[1799] - scored_s.t[0] - DERIVATIVE_WINDOW_S / 2
    assert g.until_s == pytest.approx(until)
    assert g == ae.identify_gain(scored_s, scored_log, until_s=until)
    assert g.roll == pytest.approx(K_TRUE[0], rel=0.05)  # before the change: never the scored windows'
    assert estimator_gain("F", "S", series, {"F": no_gyro, "S": types.SimpleNamespace(
        data=scored_log.data.drop(columns=["gyro_x_dps", "gyro_y_dps"]))}, segments) is None
    assert dataclasses.is_dataclass(scored_s)
