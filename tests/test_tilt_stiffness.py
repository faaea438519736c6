"""The tilt stiffness (issue 10): a lumped restoring moment K (ẑ × ĝ), fitted on real flights.

Against closed forms: the moment of ``tilt_stiffness.tilt_restoring_moment`` at a known tilt, the
plant's angular acceleration against moment / inertia, and, with an aerostat (added mass couples
surge and pitch) and a leaking one (the arm changes with time), the plant's generalised force
M Δν̇ against the same moment; then planted logs and the CLI.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import aerostat_uav as au
from aerostat_uav import attitude_skill as ats, fitting, moment_observer as mo, plant, tilt_stiffness, trim_calibration
from aerostat_uav.cli import main
from aerostat_uav.fitting import PARAMETERS, apply_parameters
from aerostat_uav.logs.reader import write_log
from aerostat_uav.params import EffectSettings
from aerostat_uav.scenario import simulate, tilt_steps
from aerostat_uav.validation import ParameterError


def _down_body(roll, pitch):
    """World down in body axes at ZYX Euler angles (yaw 0): the third row of R."""
    return (-math.sin(pitch), math.sin(roll) * math.cos(pitch), math.cos(roll) * math.cos(pitch))


def test_moment_restores_roll_and_pitch():
    k = 0.3
    mx, my, mz = tilt_stiffness.tilt_restoring_moment(k, _down_body(math.radians(5), 0.0))
    assert mx == pytest.approx(-k * math.sin(math.radians(5)))  # right wing down: rolls left
    assert my == 0.0 and mz == 0.0
    mx, my, _ = tilt_stiffness.tilt_restoring_moment(k, _down_body(0.0, math.radians(-4)))
    assert my == pytest.approx(k * math.sin(math.radians(4)))  # nose down: pitches up
    assert mx == pytest.approx(0.0, abs=1e-15)
    assert tilt_stiffness.tilt_restoring_moment(k, (0.0, 0.0, 1.0)) == (0.0, 0.0, 0.0)  # level: none


def _rates_derivative(vehicle, roll, pitch):
    w = plant.hover_rotor_speed(vehicle)
    s = plant.initial_state(position_ned=(0, 0, -1.0), euler_rad=(roll, pitch, 0.3), rotor_speeds=(w,) * 4)
    pwm = (plant.steady_pwm(vehicle, w),) * 4
    d = plant.make_plant_rhs(vehicle)(0.0, list(s), pwm, vehicle.battery.voltage_v)
    return np.array(d[10:13])


@pytest.mark.parametrize("roll_deg, pitch_deg", [(6.0, 0.0), (0.0, -5.0), (4.0, 3.0)])
def test_plant_angular_acceleration_is_moment_over_inertia(roll_deg, pitch_deg):
    base = au.presets.get("ardrone2_measured")
    k = 0.25
    v = base.replace(effects=EffectSettings(tilt_stiffness_nm=k))
    roll, pitch = math.radians(roll_deg), math.radians(pitch_deg)
    delta = _rates_derivative(v, roll, pitch) - _rates_derivative(base, roll, pitch)
    mx, my, _ = tilt_stiffness.tilt_restoring_moment(k, _down_body(roll, pitch))
    i_xx, i_yy, _ = v.airframe.inertia_kg_m2
    # No aerostat: the body's mass matrix is diagonal in rotation, so ṗ = L / I_xx exactly
    # (the gyroscopic terms are the same in both and cancel in the difference).
    assert delta[0] == pytest.approx(mx / i_xx, rel=1e-9, abs=1e-12)
    assert delta[1] == pytest.approx(my / i_yy, rel=1e-9, abs=1e-12)
    assert delta[2] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("leak, t", [(None, 0.0), (0.01, 0.0), (0.01, 50.0)])
def test_with_an_aerostat_and_a_leak_the_generalised_force_is_the_moment(leak, t):
    # gt_mab: the mass matrix couples surge with pitch and sway with roll, so compare M Δν̇ (the
    # six generalised forces) with the moment, at the start of a leak and 50 s into it.
    base = au.presets.get("gt_mab")
    fx = EffectSettings(helium_leak_rate=leak)
    k = 0.02
    with_k = base.replace(effects=dataclasses.replace(fx, tilt_stiffness_nm=k))
    without = base.replace(effects=fx)
    roll, pitch = math.radians(5.0), math.radians(-3.0)
    s = plant.initial_state(position_ned=(0, 0, -1.0), euler_rad=(roll, pitch, 0.2), rates=(0.1, -0.05, 0.02))
    d = [np.array(plant.make_plant_rhs(v)(t, list(s), (100.0,) * 4, v.battery.voltage_v)) for v in (with_k, without)]
    delta = np.concatenate([(d[0] - d[1])[3:6], (d[0] - d[1])[10:13]])
    wrench = plant.mass_properties(with_k).mass_matrix @ delta
    mx, my, mz = tilt_stiffness.tilt_restoring_moment(k, _down_body(roll, pitch))
    np.testing.assert_allclose(wrench, [0.0, 0.0, 0.0, mx, my, mz], atol=1e-12 + 1e-9 * k)


def test_fit_parameter_applies_to_the_effect_and_its_bounds_are_checked():
    base = au.presets.get("ardrone2_measured")
    v = apply_parameters(base, {"tilt_stiffness_nm": 0.31})
    assert v.effects.tilt_stiffness_nm == pytest.approx(0.31)
    p = PARAMETERS["tilt_stiffness_nm"]
    assert p.lower == -p.upper
    # The bound's reasoning (fitting/parameters.py): at the pendulum inertia ±0.5 N m is a natural
    # frequency of 9 rad/s, beyond the attitude loop's bandwidth.
    assert math.sqrt(p.upper / base.airframe.inertia_kg_m2[0]) == pytest.approx(9.2, abs=0.1)
    with pytest.raises(ParameterError, match="tilt_stiffness_nm"):
        EffectSettings(tilt_stiffness_nm=float("nan"))
    with pytest.raises(ParameterError, match="tilt_stiffness_nm"):
        EffectSettings(tilt_stiffness_nm=50.0)


def test_off_by_default_and_zero_changes_nothing():
    base = au.presets.get("ardrone2_measured")
    assert base.effects.tilt_stiffness_nm is None
    zero = base.replace(effects=EffectSettings(tilt_stiffness_nm=0.0))
    np.testing.assert_array_equal(_rates_derivative(zero, 0.1, -0.05), _rates_derivative(base, 0.1, -0.05))


# ------------------------------------------------------------------ planted logs

PLANTED_NM = 0.02  # 3.4 rad/s² per rad on the pendulum roll inertia: the loop still flies it
ATTITUDE = ("roll_deg", "pitch_deg", "yaw_deg")


def _steps_log(model, true_vehicle):
    """The simulator's closed loop through roll and pitch set-point steps (``scenario.tilt_steps``)."""
    r = simulate(model, tilt_steps(), true_vehicle=true_vehicle)
    return fitting.prepare(r.to_flightlog(rate_hz=50.0), 50.0, model.battery.voltage_v, name="tilt_steps")


@pytest.fixture(scope="module")
def model():
    return au.presets.get("ardrone2_measured")


def _fit_k(model, s, observed=False):
    if observed:
        return mo.fit_observed(s, model, ("tilt_stiffness_nm",), channels=ATTITUDE, horizon_s=0.5)
    return fitting.fit(s, model, ("tilt_stiffness_nm",), channels=ATTITUDE, horizon_s=0.5)


@pytest.fixture(scope="module")
def planted(model):
    return _steps_log(model, model.replace(effects=EffectSettings(tilt_stiffness_nm=PLANTED_NM)))


def test_a_planted_stiffness_is_recovered_by_the_fit(model, planted):
    r = _fit_k(model, planted)
    # Within 10 %: the rates are a Savitzky-Golay derivative and the PWM an interval mean, so
    # even the true K leaves 0.16° of window RMSE on this log.
    assert r.values["tilt_stiffness_nm"] == pytest.approx(PLANTED_NM, rel=0.10)
    assert "tilt_stiffness_nm" not in r.at_bound


def test_the_observed_fit_finds_the_planted_stiffness_low(model, planted):
    # The real flights fit K with the moment observer (docs/validation.md §3b). On this log that
    # fit gives 0.72 of the planted K (measured, session 7): the observer, estimated over the
    # 0.5 s before each window from smoothed rates, takes up part of a moment that follows the
    # tilt. So a K fitted with the observer is low rather than high; the test holds it to its
    # sign and to between half and all of the planted value.
    k = _fit_k(model, planted, observed=True).values["tilt_stiffness_nm"]
    assert 0.5 * PLANTED_NM < k < 1.0 * PLANTED_NM


def test_a_clean_log_gives_no_stiffness(model):
    clean = _steps_log(model, None)
    assert abs(_fit_k(model, clean).values["tilt_stiffness_nm"]) < 0.1 * PLANTED_NM
    # With the observer the same log gives −0.27 of the planted K (measured): its bias on a clean log.
    assert abs(_fit_k(model, clean, observed=True).values["tilt_stiffness_nm"]) < 0.5 * PLANTED_NM


def _inertia_scaled(model, factor):
    ixx, iyy, izz = model.airframe.inertia_kg_m2
    return model.replace(airframe=dataclasses.replace(model.airframe,
                                                      inertia_kg_m2=(factor * ixx, factor * iyy, izz)))


def test_the_plain_fit_finds_the_stiffness_in_a_plant_heavier_than_the_model(model):
    # The log's plant differs from the model the fit starts from (issue 10, point 3): +30 % roll
    # and pitch inertia. The plain fit still finds the planted K within a quarter (0.83 of it, measured).
    with_k = _inertia_scaled(model, 1.3).replace(effects=EffectSettings(tilt_stiffness_nm=PLANTED_NM))
    assert _fit_k(model, _steps_log(model, with_k)).values["tilt_stiffness_nm"] == pytest.approx(PLANTED_NM, rel=0.25)


@pytest.mark.parametrize("factor, sign", [(0.7, +1), (1.3, -1)])
def test_with_the_observer_an_inertia_error_reads_as_a_stiffness(model, factor, sign):
    """Nothing planted, the plant's roll and pitch inertia 0.7 or 1.3 times the model's. In a closed
    loop the PWM differences follow the tilt, so a model that answers them too weakly (too much
    inertia: a plant of 0.7) misses a moment that follows the tilt, and the observed fit gives a
    positive K (+0.6 of the planted value, measured); too strongly (1.3) a negative one (−1.2).
    That is how docs/validation.md §3b reads the positive K of the real flights, whose inertia sits
    at three times the pendulum value."""
    k = _fit_k(model, _steps_log(model, _inertia_scaled(model, factor)), observed=True).values["tilt_stiffness_nm"]
    assert sign * k > 0.3 * PLANTED_NM


# ------------------------------------------------------------------ the CLI: fit with the observer


@pytest.fixture(scope="module")
def planted_csv(model, tmp_path_factory):
    truth = model.replace(effects=EffectSettings(tilt_stiffness_nm=PLANTED_NM))
    path = tmp_path_factory.mktemp("tilt") / "tilt_steps.csv"
    write_log(simulate(model, tilt_steps(), true_vehicle=truth).to_flightlog(rate_hz=50.0), path)
    return path


def _fitted_k(text):
    return float(next(line.split()[1] for line in text.splitlines() if line.startswith("tilt_stiffness_nm")))


def test_cli_fits_the_stiffness_with_the_observer_on_the_attitude_channels(planted_csv, tmp_path, capsys):
    args = ["fit", str(planted_csv), "--parameters", "tilt_stiffness_nm", "--channels", "roll_deg,pitch_deg,yaw_deg"]
    assert main(args + ["--out", str(tmp_path / "plain")]) == 0
    plain = _fitted_k(capsys.readouterr().out)
    assert main(args + ["--disturbance", "held", "--out", str(tmp_path / "held")]) == 0
    held = _fitted_k(capsys.readouterr().out)
    # The library's numbers (the tests above): the plain fit within 10 %, the observed one low.
    assert plain == pytest.approx(PLANTED_NM, rel=0.10)
    assert 0.5 * PLANTED_NM < held < PLANTED_NM
    assert "tilt_stiffness_nm = " in (tmp_path / "held" / "fitted-vehicle.toml").read_text()


@pytest.mark.parametrize("extra, message", [
    (["--disturbance", "held"], "--disturbance held needs --parameters"),
    (["--channels", "roll_deg"], "--channels needs --parameters"),
    (["--parameters", "tilt_stiffness_nm", "--channels", "roll_deg,bank"], "unknown channel 'bank'"),
])
def test_cli_fit_refuses_an_observer_or_channels_it_cannot_use_in_one_line(planted_csv, tmp_path, capsys, extra,
                                                                           message):
    code = main(["fit", str(planted_csv), "--out", str(tmp_path / "o")] + extra)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0]
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------ the held-out study's wiring


@pytest.fixture(scope="module")
def small_study(model):
    """attitude_skill.study on two planted logs with different stiffnesses (about 30 s): which flight
    each K is fitted on, and which vehicle the rows of the other flight score."""
    logs = {k: simulate(model, tilt_steps(), true_vehicle=model.replace(
        effects=EffectSettings(tilt_stiffness_nm=kk))).to_flightlog(rate_hz=50.0) for k, kk in (("A", 0.02), ("B", 0.01))}
    centred = {k: fitting.prepare(log, 50.0, model.battery.voltage_v, name=k) for k, log in logs.items()}
    causal = {k: fitting.prepare(log, 50.0, model.battery.voltage_v, name=k, causal=True) for k, log in logs.items()}
    base = {k: fitting.fit(s, model, None, horizon_s=0.5) for k, s in centred.items()}
    return ats.study(centred, base, logs, model, scored=causal), centred, causal


def test_study_fits_each_stiffness_on_its_own_flight(small_study):
    st, centred, _ = small_study
    k_a = st["fits"][("A", ats.TILT_REFIT)].values["tilt_stiffness_nm"]
    k_b = st["fits"][("B", ats.TILT_REFIT)].values["tilt_stiffness_nm"]
    assert k_a > 1.5 * k_b > 0  # planted 0.02 and 0.01: a swap (fitted on the scored flight) reverses them
    for k, kk in (("A", k_a), ("B", k_b)):
        assert st["tilt_vehicles"][k].effects.tilt_stiffness_nm == kk
        assert (k, ats.TILT_JOINT) in st["fits"]


def test_study_scores_the_other_flight_with_the_fit_flights_stiffness(small_study):
    st, centred, causal = small_study
    row = next(r for r in st["rows"] if r["model"] == ats.ALL_TILT and r["fitted_on"] == "A"
               and r["channel"] == "roll_deg" and r["horizon_s"] == pytest.approx(0.5))
    assert row["scored_on"] == "B"
    s_b = trim_calibration.excluding(causal["B"], trim_calibration.calibration_segment(centred["B"]))
    expected = mo.score_observed(st["tilt_vehicles"]["A"], s_b, 0.5, vertical=True, valid=centred["B"].airborne)
    assert row["skill"] == pytest.approx(expected["channels"]["roll_deg"]["skill"], rel=1e-12)
