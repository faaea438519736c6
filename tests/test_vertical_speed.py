"""The window-start vertical speed from the altitude and the accelerometer (``vertical_speed``).

Analytic cases first: the world-up acceleration of a known specific force and attitude (against
an independent rotation, ``scipy.spatial.transform``), held causally from the log. Then the
filter on a planted trajectory (a sinusoidal climb, a quantised and noisy altitude, a biased and
noisy accelerometer): it beats the trailing slope it replaces and removes the bias, a ramping
one too through the bias random walk; it is causal, batched and restarts per valid run; bad
input is refused. Last, the TU Delft flight: the sign
convention pinned by the OptiTrack altitude, the filter's vertical speed closer to the OptiTrack
slope than the series' own, and the grid tuner's choice, scored only where ``scored_on`` lets a
window start.
"""

from __future__ import annotations

import dataclasses
import math
import types
import warnings

import numpy as np
import pytest
from scipy.signal import savgol_filter
from scipy.spatial.transform import Rotation

import aerostat_uav as au
from aerostat_uav import fitting, moment_observer as mo, vertical_speed as vsp
from aerostat_uav.constants import G0
from aerostat_uav.fitting import series as fs
from aerostat_uav.logs import LogWarning
from aerostat_uav.logs.datapaths import load_flight
from aerostat_uav.validation import ParameterError
from sensor_logs import grid_series, sensor_log
from aerostat_uav.vertical_speed import VerticalNoise

DT = 0.01
NOISE = VerticalNoise(1e-4, 1e-2, 1e-4)


def _series(n, *, altitude=None, vz=None, roll=0.0, pitch=0.0, yaw=0.0, airborne=None, causal=True, t=None):
    """A minimal LogSeries on a 100 Hz grid (causal unless told), the altitude measured."""
    return grid_series(n, DT, altitude=altitude, vz=vz, roll=roll, pitch=pitch, yaw=yaw, airborne=airborne,
                       causal=causal, t=t)


_log = sensor_log


# --- world_up_acceleration: analytic ---------------------------------------------------------

def test_level_at_rest_is_zero_and_a_vertical_specific_force_is_its_acceleration():
    n = 50
    s = _series(n)
    at_rest = vsp.world_up_acceleration(s, _log(s.t, 0.0, 0.0, -G0))
    assert at_rest.shape == (n,)
    assert np.max(np.abs(at_rest)) < 1e-12  # one subtraction of g from itself: rounding only
    for a in (1.3, -2.0):
        climbing = vsp.world_up_acceleration(s, _log(s.t, 0.0, 0.0, -(G0 + a)))
        np.testing.assert_allclose(climbing, a, atol=1e-12)


@pytest.mark.parametrize("phi, theta", [(0.2, 0.0), (0.0, -0.25), (0.15, 0.3), (-0.3, 0.1)])
def test_tilted_hover_thrust_along_body_z_has_no_vertical_acceleration(phi, theta):
    """Hover with the thrust along body z: |f| = g / (cos φ cos θ) holds the altitude."""
    s = _series(20, roll=phi, pitch=theta, yaw=1.1)
    a = vsp.world_up_acceleration(s, _log(s.t, 0.0, 0.0, -G0 / (math.cos(phi) * math.cos(theta))))
    np.testing.assert_allclose(a, 0.0, atol=1e-12)  # rounding of a few products of order g


def test_body_x_specific_force_with_pitch_points_up_by_sin_theta():
    """ZYX Euler angles: nose up (θ > 0) tilts body x towards up by sin θ (its NED down
    component is −sin θ), so a specific force f_x alone gives a_up = sin θ f_x − g."""
    theta, fx = 0.3, 2.0
    s = _series(10, pitch=theta)
    a = vsp.world_up_acceleration(s, _log(s.t, fx, 0.0, 0.0))
    np.testing.assert_allclose(a, math.sin(theta) * fx - G0, atol=1e-12)
    assert math.sin(theta) * fx > 0  # the sign the test pins: positive pitch, forward force, up
    # and nose down reverses it
    s_down = _series(10, pitch=-theta)
    np.testing.assert_allclose(vsp.world_up_acceleration(s_down, _log(s.t, fx, 0.0, 0.0)),
                               -math.sin(theta) * fx - G0, atol=1e-12)


def test_matches_an_independent_zyx_rotation_of_a_general_force():
    """A general force and attitude against scipy's rotation (intrinsic Z-Y-X, body to NED):
    a_up = −(R f)_down − g, and yaw does not enter."""
    rng = np.random.default_rng(3)
    n = 40
    roll, pitch, yaw = rng.uniform(-0.6, 0.6, n), rng.uniform(-0.6, 0.6, n), rng.uniform(-3, 3, n)
    f = rng.normal(0.0, 5.0, (n, 3)) + [0.0, 0.0, -G0]
    s = _series(n, roll=roll, pitch=pitch, yaw=yaw)
    a = vsp.world_up_acceleration(s, _log(s.t, f[:, 0], f[:, 1], f[:, 2]))
    ned = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).apply(f)
    np.testing.assert_allclose(a, -ned[:, 2] - G0, atol=1e-12)  # forces of order 10 m s⁻²: rounding


def test_holds_the_last_log_sample_at_or_before_each_grid_time():
    """A 400 Hz log on a 100 Hz grid. Log 1 ms after the grid's phase: a step in f_z at
    t = 0.501 s, just after grid point 50, shows from 51 on (not the nearest or the next
    sample). Log in phase: a step exactly at grid point 60 shows at 60 (the sample at the
    grid time counts), one 2.5 ms later only at 61."""
    t_grid = np.arange(100) * DT
    s = _series(100, t=t_grid)
    t_late = np.arange(400) * (DT / 4) + 1e-3
    fz = np.where(t_late >= 0.501 - 1e-9, -G0 - 1.0, -G0)  # +1 m s⁻² up from log sample 200
    a = vsp.world_up_acceleration(s, _log(t_late, 0.0, 0.0, fz))
    np.testing.assert_allclose(a[:51], 0.0, atol=1e-12)
    np.testing.assert_allclose(a[51:], 1.0, atol=1e-12)
    t_log = np.arange(400) * (DT / 4)
    s = _series(100, t=t_log[::4])  # the same floats: "at" is exact
    fz = np.full(t_log.size, -G0)
    fz[4 * 60:] -= 2.0  # +2 m s⁻² from t = 0.60 s exactly
    fz[4 * 70 + 1:] -= 1.0  # +1 m s⁻² more from t = 0.7025 s
    a = vsp.world_up_acceleration(s, _log(t_log, 0.0, 0.0, fz))
    np.testing.assert_allclose(a[:60], 0.0, atol=1e-12)
    np.testing.assert_allclose(a[60:71], 2.0, atol=1e-12)
    np.testing.assert_allclose(a[71:], 3.0, atol=1e-12)


# --- no accelerometer ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def vehicle():
    return au.presets.get("ardrone2_measured")


def test_no_accelerometer_gives_none_and_the_tuner_refuses(vehicle):
    s = _series(300)
    no_z = types.SimpleNamespace(data=_log(s.t, 0.0, 0.0, -G0).data.drop(columns="acc_z_mps2"))
    all_nan = _log(s.t, 0.0, np.nan, -G0)
    for log in (no_z, all_nan):
        assert vsp.world_up_acceleration(s, log) is None
        assert vsp.with_accelerometer_vz(s, log, NOISE) is None
        with pytest.raises(ValueError, match="no accelerometer"):
            vsp.tune_noise(vehicle, s, log, s.airborne, grid=((1e-4,), (1e-2,), (1e-4,)))
    assert issubclass(ParameterError, ValueError)


# --- the filter on a planted trajectory ------------------------------------------------------

#: The causal series' trailing-slope length in samples, by ``fitting.prepare``'s rule (odd, from
#: the package's CAUSAL_VZ_WINDOW_S): the slope the filter's vertical speed replaces.
VZ_WIN = max(5, int(round(fs.CAUSAL_VZ_WINDOW_S / DT)) | 1)
F_HZ, AMP_M = 0.7, 0.1
BIAS = 0.5  # accelerometer bias [m s⁻²]
T_END = 20.0
BURN_IN_S = 3.0


def _planted(seed=11, bias=BIAS, n=int(T_END / DT)):
    """z = 0.5 + 0.1 sin(2π 0.7 t) [m]: altitude + N(0, 2 mm) quantised to 1 mm; a level
    accelerometer reading the true acceleration + bias + N(0, 0.3 m s⁻²)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    w = 2 * math.pi * F_HZ
    z = 0.5 + AMP_M * np.sin(w * t)
    v = AMP_M * w * np.cos(w * t)
    acc = -AMP_M * w * w * np.sin(w * t)
    z_meas = np.round((z + rng.normal(0.0, 2e-3, n)) / 1e-3) * 1e-3
    a_meas = acc + bias + rng.normal(0.0, 0.3, n)
    vz_own = fs.trailing_derivative(z_meas, VZ_WIN, DT)  # the causal series' own trailing slope
    s = _series(n, altitude=z_meas, vz=vz_own)
    return s, _log(t, 0.0, 0.0, -(G0 + a_meas)), v


@pytest.fixture(scope="module")
def planted():
    return _planted()


def test_planted_climb_beats_the_trailing_slope_and_removes_the_bias(planted):
    s, log, v_true = planted
    a_up = vsp.world_up_acceleration(s, log)
    vz = vsp.accelerometer_vertical_speed(s, a_up, NOISE)
    after = s.t >= BURN_IN_S  # the bias state has converged (its time constant is ~1 s here)
    err, own = vz[after] - v_true[after], s.vz[after] - v_true[after]
    rms, rms_own = np.sqrt(np.mean(err ** 2)), np.sqrt(np.mean(own ** 2))
    # Against the package's 21-sample trailing slope: 0.30-0.35 of its RMS error measured over
    # four seeds (0.013 against 0.036 m/s here); half is asserted.
    assert VZ_WIN == 21
    assert rms < 0.5 * rms_own
    # Unbiased: a filter without the bias state (the same r, q_w) would hold the speed 6.8 cm/s
    # off in steady state (its gain, computed aside); 5 mm/s is under a tenth of that and some
    # five times the 17 s mean's own noise (|mean| at most 0.9 mm/s over four seeds).
    assert abs(np.mean(err)) < 5e-3
    # The same draws without the bias: the estimate after the burn-in moves by < 0.1 mm/s on
    # average (7e-7 m/s measured: what is left of the bias state's convergence).
    s0, log0, _ = _planted(bias=0.0)
    vz0 = vsp.accelerometer_vertical_speed(s0, vsp.world_up_acceleration(s0, log0), NOISE)
    assert abs(np.mean(vz[after] - vz0[after])) < 1e-4


#: A ramping bias: 0 to 0.6 m s⁻² over the 20 s, 0.03 m s⁻³.
RAMP = np.linspace(0.0, 0.6, int(T_END / DT))


def test_a_ramping_bias_is_tracked_by_the_bias_random_walk():
    """With q_d the CLI's (DEFAULT_NOISE, 1e-2) the bias state follows a slow ramp: in steady
    state the filter lags it by a constant, and the speed is off by L_v ḃ / L_b (the filter's
    gains on v and b), 4.3 mm/s here: measured as the difference to the same draws without a
    bias, which is the same for every seed (the filter is linear), and 4.1-4.4 mm/s against the
    truth over four seeds. Without the random walk (q_d × 1e-12) the bias state is a constant
    fitted to the whole past, which falls ever further behind: 2.3 cm/s off on average and
    3.3-3.6 cm/s in the last 5 s. 1 cm/s separates the two."""
    s, log, v_true = _planted(bias=RAMP)
    a_up = vsp.world_up_acceleration(s, log)
    after, late = s.t >= BURN_IN_S, s.t >= T_END - 5.0
    normal = VerticalNoise(NOISE.r, NOISE.q_w, vsp.DEFAULT_NOISE.q_d)
    frozen = normal._replace(q_d=normal.q_d * 1e-12)
    err = {p: vsp.accelerometer_vertical_speed(s, a_up, p) - v_true for p in (normal, frozen)}
    assert abs(np.mean(err[normal][after])) < 1e-2
    assert abs(np.mean(err[normal][late])) < 1e-2  # and it does not grow along the ramp
    assert np.mean(err[frozen][after]) > 2e-2 and np.mean(err[frozen][late]) > 3e-2
    rms = {p: np.sqrt(np.mean(e[after] ** 2)) for p, e in err.items()}
    assert rms[normal] < 0.6 * rms[frozen]  # 0.013 against 0.027 m/s measured


def test_estimate_up_to_k_ignores_the_log_after_k(planted):
    s, log, _ = planted
    k = 700
    base = vsp.with_accelerometer_vz(s, log, NOISE).vz
    rng = np.random.default_rng(5)
    alt = s.measured["altitude_m"].copy()
    alt[k + 1:] += rng.normal(0.0, 0.05, alt.size - k - 1)
    d = log.data.copy()
    later = d["t_s"].to_numpy() > s.t[k]
    d.loc[later, "acc_z_mps2"] += rng.normal(0.0, 3.0, later.sum())
    d.loc[later, "acc_x_mps2"] += 1.0
    s2 = dataclasses.replace(s, measured={"altitude_m": alt})
    moved = vsp.with_accelerometer_vz(s2, types.SimpleNamespace(data=d), NOISE).vz
    np.testing.assert_array_equal(moved[:k + 1], base[:k + 1])
    assert not np.allclose(moved[k + 1:k + 5], base[k + 1:k + 5])  # the change is seen after k
    # The step to sample k uses the acceleration of k − 1: a kick at k first shows at k + 1.
    a_up = vsp.world_up_acceleration(s, log)
    kicked = a_up.copy()
    kicked[k] += 5.0
    before, after = (vsp.accelerometer_vertical_speed(s, a, NOISE) for a in (a_up, kicked))
    np.testing.assert_array_equal(after[:k + 1], before[:k + 1])
    assert after[k + 1] - before[k + 1] > 0.01  # 5 m s⁻² over 10 ms, less the altitude's correction


def test_a_list_of_noises_gives_one_column_each(planted):
    s, log, _ = planted
    a_up = vsp.world_up_acceleration(s, log)
    noises = [NOISE, VerticalNoise(1e-6, 1.0, 1e-3)]
    both = vsp.accelerometer_vertical_speed(s, a_up, noises)
    assert both.shape == (s.t.size, 2)
    for j, p in enumerate(noises):
        np.testing.assert_allclose(both[:, j], vsp.accelerometer_vertical_speed(s, a_up, p),
                                   rtol=1e-12, atol=1e-14)  # the same arithmetic, batched
    assert not np.allclose(both[:, 0], both[:, 1])  # and the noises matter
    # A plain (r, q_w, q_d) is one setting, as a VerticalNoise is (review finding: it was split in three).
    np.testing.assert_array_equal(vsp.accelerometer_vertical_speed(s, a_up, tuple(NOISE)),
                                  vsp.accelerometer_vertical_speed(s, a_up, NOISE))
    with pytest.raises(ValueError, match="allowed a VerticalNoise"):
        vsp.accelerometer_vertical_speed(s, a_up, [(1e-4, 1e-2)])


def test_restarts_at_each_valid_run_and_keeps_the_own_vz_outside(planted):
    s, log, _ = planted
    valid = np.ones(s.t.size, bool)
    gap = slice(800, 900)
    valid[gap] = False
    a_up = vsp.world_up_acceleration(s, log)
    vz = vsp.accelerometer_vertical_speed(s, a_up, NOISE, valid)
    assert np.isnan(vz[gap]).all() and np.isfinite(vz[valid]).all()
    assert vz[900] == s.vz[900]  # a run starts from the series' own vertical speed
    # the second run forgets the first: the log before the gap does not reach past it
    s_before = dataclasses.replace(s, measured={"altitude_m": np.where(np.arange(s.t.size) < 800,
                                                                       0.0, s.measured["altitude_m"])})
    np.testing.assert_array_equal(vsp.accelerometer_vertical_speed(s_before, a_up, NOISE, valid)[900:],
                                  vz[900:])
    out = vsp.with_accelerometer_vz(s, log, NOISE, valid)
    np.testing.assert_array_equal(out.vz[gap], s.vz[gap])
    np.testing.assert_array_equal(out.vz[valid], vz[valid])
    # the default valid is the series' airborne
    s_ground = dataclasses.replace(s, airborne=valid)
    np.testing.assert_array_equal(vsp.accelerometer_vertical_speed(s_ground, a_up, NOISE), vz)


def test_bad_input_is_refused(planted):
    s, log, _ = planted
    a_up = vsp.world_up_acceleration(s, log)
    with pytest.raises(ValueError, match="causal"):
        vsp.accelerometer_vertical_speed(dataclasses.replace(s, causal=False), a_up, NOISE)
    with pytest.raises(ValueError, match="causal"):
        vsp.with_accelerometer_vz(dataclasses.replace(s, causal=False), log, NOISE)
    for bad in (VerticalNoise(0.0, 1e-2, 1e-4), VerticalNoise(1e-4, -1e-2, 1e-4),
                VerticalNoise(1e-4, 1e-2, np.nan), VerticalNoise(1e-4, np.inf, 1e-4)):
        with pytest.raises(ValueError, match="> 0"):
            vsp.accelerometer_vertical_speed(s, a_up, bad)
        with pytest.raises(ValueError, match="> 0"):
            vsp.accelerometer_vertical_speed(s, a_up, [NOISE, bad])  # one bad point in a batch
    with pytest.raises(ValueError, match="no noise"):
        vsp.accelerometer_vertical_speed(s, a_up, [])


# --- the TU Delft flight ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def tud():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LogWarning)
        log = load_flight("tud/exp2020-07-24_3")
    s = fitting.prepare(log, causal=True)
    d = log.data
    zo, t_src = d["altitude_opti_m"].to_numpy(float), d["t_s"].to_numpy(float)
    ok = np.isfinite(zo)
    z_opti = np.interp(s.t, t_src[ok], zo[ok])
    return s, log, z_opti


def test_tud_accelerometer_follows_the_optitrack_acceleration(tud):
    """The sign convention's pin: the world-up acceleration against the OptiTrack altitude's
    second derivative (cubic, 0.41 s centred): r ≈ 0.92 measured; a wrong sign gives r < 0,
    a wrong axis or angle far less."""
    s, log, z_opti = tud
    a_up = vsp.world_up_acceleration(s, log)
    acc_opti = savgol_filter(z_opti, 41, 3, deriv=2, delta=s.dt)
    m = s.airborne & np.isfinite(a_up)
    assert m.sum() > 1000
    assert np.corrcoef(a_up[m], acc_opti[m])[0, 1] > 0.8


def test_tud_filter_vz_is_closer_to_the_optitrack_slope_than_the_trailing_slope(tud):
    """RMS error against the OptiTrack altitude's centred slope (cubic, 0.21 s), airborne:
    measured 0.022 against 0.043 m/s; asserted below 0.85 of the series' own."""
    s, log, z_opti = tud
    v_opti = savgol_filter(z_opti, 21, 3, deriv=1, delta=s.dt)
    out = vsp.with_accelerometer_vz(s, log, NOISE)
    m = s.airborne
    rms = lambda v: np.sqrt(np.mean((v[m] - v_opti[m]) ** 2))  # noqa: E731
    assert np.isfinite(out.vz[m]).all()
    assert rms(out.vz) < 0.85 * rms(s.vz)


def test_tud_tune_noise_picks_the_best_finite_grid_point(vehicle, tud):
    s, log, _ = tud
    grid = ((1e-5, 1e-3), (1e-2,), (1e-4,))
    choice, points = vsp.tune_noise(vehicle, s, log, s.airborne, grid=grid)
    assert [p for p, _ in points] == [VerticalNoise(1e-5, 1e-2, 1e-4), VerticalNoise(1e-3, 1e-2, 1e-4)]
    assert all(isinstance(p, VerticalNoise) for p, _ in points)
    skills = [m for _, m in points]
    assert all(np.isfinite(skills)) and skills[0] != skills[1]
    assert isinstance(choice, VerticalNoise)
    assert choice == points[int(np.argmax(skills))][0]
    # the grid's order does not decide: reversed, the same point and skills come back
    choice_rev, points_rev = vsp.tune_noise(vehicle, s, log, s.airborne, grid=((1e-3, 1e-5), (1e-2,), (1e-4,)))
    assert choice_rev == choice
    assert points_rev == points[::-1]


def test_tud_tune_noise_scores_only_the_windows_scored_on_may_start(vehicle, tud):
    """``scored_on`` without the first half of the airborne samples: each point's mean skill is
    the moment observer's altitude skill with only those samples starting windows (the filter
    and the observer still run on all airborne samples), averaged over the horizons; scored on
    every airborne sample it is another number."""
    s, log, _ = tud
    air = np.flatnonzero(s.airborne)
    scored_on = s.airborne.copy()
    scored_on[air[:air.size // 2]] = False
    horizons = (0.5, 1.0)
    _, points = vsp.tune_noise(vehicle, s, log, scored_on, horizons_s=horizons,
                               grid=((1e-5, 1e-3), (1e-2,), (1e-4,)))

    def mean_skill(sv, starts_on):
        return np.mean([mo.score_observed(vehicle, dataclasses.replace(sv, airborne=starts_on), h,
                                          vertical=True, valid=s.airborne)["channels"]["altitude_m"]["skill"]
                        for h in horizons])

    for p, m in points:
        sv = vsp.with_accelerometer_vz(s, log, p)
        direct, everywhere = mean_skill(sv, scored_on), mean_skill(sv, s.airborne)
        # the tuner runs the filter batched: the same arithmetic up to rounding, hence not exact
        assert m == pytest.approx(direct, rel=1e-9, abs=1e-12)
        # -0.53 and -0.34 against -1.91 and -1.81 measured (the 1 s altitude skill is far lower
        # in the first half): a tuner that ignored scored_on would be off by over 1.4
        assert abs(m - everywhere) > 0.1
