"""``aerostat-sim validate --horizons``: skill against hold at several horizons; the skill module."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import aerostat_uav as au
from aerostat_uav import effects, fitting, skill
from aerostat_uav.cli import main
from aerostat_uav.logs import read_log

PLANTED = Path(__file__).parent / "data" / "planted"


def test_validate_horizons_prints_skill_per_channel_and_horizon(capsys):
    log = str(PLANTED / "none.csv")
    assert main(["validate", log, "--horizons", "0.25,0.5", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["reference"] == "hold" and [h["horizon_s"] for h in obj["horizons"]] == pytest.approx([0.25, 0.5])
    for h in obj["horizons"]:
        for m in h["channels"].values():
            assert m["skill"] == pytest.approx(1.0 - m["rmse"] / m["rmse_hold"])
    assert main(["validate", log, "--horizons", "0.1,1"]) == 0
    assert "skill = 1 - rmse/rmse_hold" in capsys.readouterr().out


def test_a_bad_horizon_list_exits_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["validate", str(PLANTED / "none.csv"), "--horizons", "0.5,abc"])
    assert e.value.code == 2


def test_hover_trim_balances_thrust_and_moments_at_the_mean_pwm():
    v = au.presets.get("ardrone2_measured")
    s = fitting.prepare(read_log(PLANTED / "cg_offset.csv"), 50.0, v.battery.voltage_v)
    trim = skill.hover_trim(v, s)
    trimmed = fitting.apply_parameters(v, trim)
    pwm = s.pwm[s.airborne].mean(axis=0)
    vb = s.battery_v[s.airborne].mean() if s.has_battery else v.battery.voltage_v  # as hover_trim reads it
    w = au.plant.steady_rotor_speed(trimmed, pwm, vb)
    af = trimmed.airframe
    f = np.array(effects.rotor_asymmetry_factors(trimmed.effects.rotor_asymmetry, af.rotor_positions_m,
                                                  af.spin_directions))
    t = trimmed.propulsion.thrust_coeff * f * w * w
    q = trimmed.propulsion.torque_coeff * f * w * w
    xs, ys = np.array(af.rotor_positions_m).T
    assert t.sum() == pytest.approx(v.net_weight_n, rel=1e-9)
    assert -(ys * t).sum() == pytest.approx(0.0, abs=1e-9)
    assert (xs * t).sum() == pytest.approx(0.0, abs=1e-9)
    assert (np.array(af.spin_directions) * q).sum() == pytest.approx(0.0, abs=1e-12)


def test_validate_with_the_disturbance_forecast_matches_the_library(capsys):
    from aerostat_uav import disturbance_forecast as dfc, moment_observer as mo

    path = PLANTED / "cg_offset.csv"
    v = au.presets.get("ardrone2_measured")
    s = fitting.prepare(read_log(path), battery_v=v.battery.voltage_v, causal=True)
    assert main(["validate", str(path), "--horizons", "0.5", "--disturbance", "held", "--json"]) == 0
    held = json.loads(capsys.readouterr().out)
    assert held["disturbance"] == {"forecast": "held"}
    lib = mo.score_observed(v, s, 0.5, vertical=True)["channels"]
    got = held["horizons"][0]["channels"]
    assert got["roll_deg"]["skill"] == pytest.approx(lib["roll_deg"]["skill"], rel=1e-12)
    # The vertical estimate is on too (the altitude differs from the observer without it).
    assert got["altitude_m"]["rmse"] == pytest.approx(lib["altitude_m"]["rmse"], rel=1e-12)
    flat = mo.score_observed(v, s, 0.5, vertical=False)["channels"]["altitude_m"]["rmse"]
    assert got["altitude_m"]["rmse"] != pytest.approx(flat, rel=1e-6)
    assert main(["validate", str(path), "--horizon", "0.5", "--disturbance", "reverting", "--reversion",
                 "0.3,inf,4", "--json"]) == 0
    text = capsys.readouterr().out
    assert "Infinity" not in text  # strict JSON: a held part is null
    rev = json.loads(text)
    assert rev["disturbance"] == {"forecast": "reverting", "attitude_decay_s": 0.3, "vertical_decay_s": None,
                                  "slow_memory_s": 4.0}
    lib = dfc.score_reverting(v, s, 0.5, dfc.Reversion(0.3, math.inf, 4.0))["channels"]
    assert rev["channels"]["pitch_deg"]["rmse"] == pytest.approx(lib["pitch_deg"]["rmse"], rel=1e-12)
    assert rev["channels"]["pitch_deg"]["rmse"] != pytest.approx(held["horizons"][0]["channels"]["pitch_deg"]["rmse"])


@pytest.mark.parametrize("argv, message", [
    (["--reversion", "0.3,0.1,3"], "--reversion needs --disturbance reverting"),
    (["--disturbance", "reverting", "--reversion", "0.3,0.1"], "has 2 values"),
    (["--disturbance", "reverting", "--reversion", "0,0.1,3"], "attitude_decay_s = 0.0 is out of range"),
    (["--disturbance", "reverting", "--reversion", "0.3,0.1,100"], "slow_memory_s = 100.0 is out of range"),
])
def test_a_bad_disturbance_option_is_one_line_and_exits_2(capsys, argv, message):
    try:
        code = main(["validate", str(PLANTED / "none.csv"), *argv])
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_score_against_hold_scores_any_predictor_as_score_does():
    """The shared scorer of the observer, filter and reverting forecasts: the hold predictor
    itself scores skill 0 with rmse = rmse_hold, the measurement skill 1 with rmse 0, and the
    plain model exactly what ``fitting.score(..., reference="hold")`` gives."""
    from aerostat_uav.fitting import hold_windows, measured_windows, predict_windows, score_against_hold

    v = au.presets.get("ardrone2_measured")
    s = fitting.prepare(read_log(PLANTED / "cg_offset.csv"), 50.0, v.battery.voltage_v, causal=True)
    hold = score_against_hold(s, 0.5, None, lambda st, n: hold_windows(s, st, n), what="hold")
    assert hold["reference"] == "hold" and hold["what"] == "hold"
    for m in hold["channels"].values():
        assert m["skill"] == 0.0 and m["rmse"] == m["rmse_hold"]
    exact = score_against_hold(s, 0.5, None, lambda st, n: measured_windows(s, st, n))
    for m in exact["channels"].values():
        assert m["rmse"] == 0.0 and m["skill"] == 1.0
    plain = score_against_hold(s, 0.5, None, lambda st, n: predict_windows(v, s, st, n))
    assert plain == fitting.score(v, s, 0.5, reference="hold")


TUD_LOG = Path(__file__).resolve().parents[1] / "flightdata" / "ardrone2_tud" / "exp2020-07-24_3.csv"


def _tud_and_cli(argv):
    """The repository's TU Delft flight (log, causal series with the preset's voltage) and the exit
    status of ``validate`` on it with ``argv``; the log's known time-gap warning silenced."""
    import warnings

    from aerostat_uav.logs.datapaths import load_flight

    v = au.presets.get("ardrone2_measured")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = load_flight("tud/exp2020-07-24_3")
        s = fitting.prepare(log, battery_v=v.battery.voltage_v, causal=True)
        code = main(["validate", str(TUD_LOG), *argv])
    return v, log, s, code


def test_validate_with_the_accelerometer_start_matches_the_library(capsys):
    from aerostat_uav import vertical_speed as vsp

    v, log, s, code = _tud_and_cli(["--horizon", "1", "--start-vz", "accelerometer", "--json"])
    assert code == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["start_vertical_speed"] == {"source": "accelerometer", **vsp.DEFAULT_NOISE._asdict()}
    aided = vsp.with_accelerometer_vz(s, log, vsp.DEFAULT_NOISE)
    lib = fitting.score(v, aided, 1.0)["channels"]["altitude_m"]["rmse"]
    plain = fitting.score(v, s, 1.0)["channels"]["altitude_m"]["rmse"]
    assert obj["channels"]["altitude_m"]["rmse"] == pytest.approx(lib, rel=1e-12)
    assert lib != pytest.approx(plain, rel=1e-6)  # the option changes the start, hence the altitude


def test_the_accelerometer_start_on_a_log_without_one_is_one_line_and_exits_2(capsys):
    code = main(["validate", str(PLANTED / "none.csv"), "--start-vz", "accelerometer"])
    err = capsys.readouterr().err
    assert code == 2 and "logs no accelerometer" in err and len(err.strip().splitlines()) == 1


def test_validate_with_the_firmware_attitude_matches_the_library(capsys):
    from aerostat_uav import attitude_estimate as ae, moment_observer as mo

    v, log, s, code = _tud_and_cli(["--horizons", "0.5", "--disturbance", "held", "--logged-attitude", "firmware",
                                    "--json"])
    assert code == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["logged_attitude"] == {"model": "firmware", "gain_roll": ae.DEFAULT_GAIN.roll,
                                      "gain_pitch": ae.DEFAULT_GAIN.pitch}
    tilt = ae.accelerometer_tilt(s, log)
    lib = ae.score_through_filter(v, ae.airframe_rates(s, tilt, ae.DEFAULT_GAIN), tilt, ae.DEFAULT_GAIN, 0.5)["channels"]
    got = obj["horizons"][0]["channels"]
    for c in ("roll_deg", "pitch_deg", "altitude_m"):
        assert got[c]["rmse"] == pytest.approx(lib[c]["rmse"], rel=1e-12)
    held = mo.score_observed(v, s, 0.5, vertical=True)["channels"]
    assert got["roll_deg"]["rmse"] != pytest.approx(held["roll_deg"]["rmse"], rel=1e-6)  # the option acts
    # Without the observer: the plain model seen through the filter.
    _, _, _, code = _tud_and_cli(["--horizon", "0.5", "--logged-attitude", "firmware", "--json"])
    assert code == 0
    plain = json.loads(capsys.readouterr().out)["channels"]
    lib = ae.score_through_filter(v, ae.airframe_rates(s, tilt, ae.DEFAULT_GAIN), tilt, ae.DEFAULT_GAIN, 0.5,
                                  observer=False)["channels"]
    assert plain["pitch_deg"]["rmse"] == pytest.approx(lib["pitch_deg"]["rmse"], rel=1e-12)
    assert plain["pitch_deg"]["rmse"] != pytest.approx(got["pitch_deg"]["rmse"], rel=1e-6)


@pytest.mark.parametrize("argv, message", [
    (["--logged-attitude", "firmware", "--disturbance", "reverting"], "not reverting"),
    (["--logged-attitude", "firmware"], "logs no accelerometer"),
])
def test_a_bad_logged_attitude_option_is_one_line_and_exits_2(capsys, argv, message):
    code = main(["validate", str(PLANTED / "none.csv"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
