"""The §3b page's row bookkeeping (scripts/_attitude_page.py), on synthetic rows.

A row started from the Kalman filter must count as one (a review found the reverting Kalman row
counted among the rows without the filter); the references and the filter's probes are never a
target's best; an in-sample reference sits in the table of the pair that scores its flight.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from aerostat_uav.attitude_skill import (ALL, IN_SAMPLE, KALMAN_PROBES, MOCAP_START, REFERENCES, REVERTING_KALMAN, VARIANTS,
                                         WINDOW_MEAN)

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.fixture(scope="module")
def page():
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location("_attitude_page", SCRIPTS / "_attitude_page.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod
    finally:
        sys.path.remove(str(SCRIPTS))


def _row(model, skill, fitted_on="A", pair=None, channel="roll_deg", horizon=0.5):
    return {"model": model, "fitted_on": fitted_on, "pair": pair or fitted_on, "scored_on": "B",
            "horizon_s": horizon, "channel": channel, "skill": skill, "rmse": 1.0, "rmse_hold": 1.0, "windows": 10}


def test_every_row_started_from_the_filter_counts_as_a_kalman_row(page):
    started = {m for m in VARIANTS if "Kalman" in m} - set(KALMAN_PROBES)
    assert started == set(page.KALMAN_STARTED)
    assert REVERTING_KALMAN in page.KALMAN_STARTED


def test_references_and_probes_are_never_a_targets_best(page):
    rows = [_row(ALL, 0.1), _row(WINDOW_MEAN, 0.9), _row(IN_SAMPLE, 0.8, fitted_on="B", pair="A"),
            _row(MOCAP_START, 0.85), _row(KALMAN_PROBES[0], 0.7)]
    assert page.best_cells({"rows": rows}, ["A"])[("A", "roll_deg", 0.5)] == (0.1, ALL)
    assert set(REFERENCES) == {MOCAP_START, IN_SAMPLE, WINDOW_MEAN}


def test_an_in_sample_reference_sits_with_the_pair_that_scores_its_flight(page):
    cell = page.skill_cells([_row(IN_SAMPLE, 0.3, fitted_on="B", pair="A")])
    assert cell == {("A", IN_SAMPLE, "roll_deg", 0.5): 0.3}


def test_the_firmware_filter_paragraph_prints_its_own_rows_numbers(page):
    """_attitude_sensor: each number in its place (a swapped row key or pair would print another
    row's skill), the gains' sources, the met count and the default gain's check."""
    from aerostat_uav.attitude_estimate import DEFAULT_GAIN, EstimatorGain
    from aerostat_uav.attitude_skill import ALL_ACCEL, ALL_SENSORS, ATTITUDE_PROBES

    names = {"EXP_C": "IST EXP_C", "TUD": "TUD flight"}
    fit_keys, other = ["EXP_C", "TUD"], {"EXP_C": "TUD", "TUD": "EXP_C"}
    cell = {}
    for i, k in enumerate(fit_keys):
        for j, (c, h) in enumerate((("roll_deg", 0.25), ("roll_deg", 0.5), ("pitch_deg", 0.25), ("pitch_deg", 0.5),
                                    ("altitude_m", 0.5), ("altitude_m", 1.0))):
            cell[(k, ALL_ACCEL, c, h)] = 0.10 + 0.01 * j + 0.1 * i
            cell[(k, ALL_SENSORS, c, h)] = -0.20 + 0.05 * j + 0.3 * i
            for p_i, p in enumerate(ATTITUDE_PROBES):
                cell[(k, p, c, h)] = 0.61 + 0.01 * p_i if (k, c, h) == ("TUD", "pitch_deg", 0.5) else -0.9
    st = {"estimator_gains": {("EXP_C", "TUD"): EstimatorGain(*DEFAULT_GAIN[:2], 0.2, 0.3, 2009),
                              ("TUD", "EXP_C"): EstimatorGain(0.61, 0.45, 0.4, 0.7, 409, 10.9)}}
    text = "\n".join(page._attitude_sensor(st, cell, names, fit_keys, other))
    # roll 0.5 s fitted on EXP_C: ALL_SENSORS -0.15 against ALL_ACCEL +0.11
    assert "0.5 s fitted on IST EXP_C -0.15 against +0.11" in text
    assert "pitch 0.25 s fitted on IST EXP_C -0.10 against +0.12; fitted on TUD flight +0.20 against +0.22" in text
    assert "k = 0.61 s⁻¹ (roll, R² 0.40), 0.45 s⁻¹ (pitch, R² 0.70) from IST EXP_C's own gyro" in text
    assert f"k = {DEFAULT_GAIN.roll:.2f} s⁻¹ (roll, R² 0.20)" in text and "from IST EXP_C's gyro, all" in text
    # met: the ALL_SENSORS cells above 0 among the twelve targets (j = 4 gives 0.00 on EXP_C: not met)
    met = sum(v > 0 for (k, m, c, h), v in cell.items() if m == ALL_SENSORS
              and (c, h) in {("altitude_m", 0.5), ("altitude_m", 1.0), ("roll_deg", 0.25), ("roll_deg", 0.5),
                             ("pitch_deg", 0.25), ("pitch_deg", 0.5)})
    assert f"it meets {met} of 12" in text
    assert "on 1 of the four 0.5 s attitude cells, meeting 1 of them" in text  # only TUD pitch's probe is high
    assert "IST EXP_C's in this run" in text or "the choice on IST EXP_C in this run" in text


def test_the_tilt_stiffness_paragraph_prints_its_own_rows_numbers(page):
    """_tilt_stiffness: the fitted K per flight, its natural frequency at the vehicle's inertia,
    each pair's cell against the row without K, and the met count of the new headline."""
    from types import SimpleNamespace

    import aerostat_uav as au
    from aerostat_uav.attitude_skill import ALL, ALL_SENSORS, ALL_SENSORS_TILT, ALL_TILT, TILT_JOINT, TILT_REFIT

    names = {"EXP_C": "IST EXP_C", "TUD": "TUD flight"}
    fit_keys, other = ["EXP_C", "TUD"], {"EXP_C": "TUD", "TUD": "EXP_C"}
    targets = (("roll_deg", 0.25), ("roll_deg", 0.5), ("pitch_deg", 0.25), ("pitch_deg", 0.5),
               ("altitude_m", 0.5), ("altitude_m", 1.0))
    cell = {}
    for i, k in enumerate(fit_keys):
        for j, (c, h) in enumerate(targets):
            cell[(k, ALL_SENSORS, c, h)] = -0.10 + 0.01 * j + 0.1 * i
            cell[(k, ALL_SENSORS_TILT, c, h)] = 0.05 + 0.02 * j - 0.2 * i  # TUD's: -0.15 .. -0.05
            cell[(k, ALL, c, h)] = 0.0
            cell[(k, ALL_TILT, c, h)] = 0.01
            cell[(k, TILT_JOINT, c, h)] = 0.02
            cell[(k, "observer + rate_damping + flapping", c, h)] = 0.0

    def result(values, stderr=None, at_bound=None):
        return SimpleNamespace(values=values, stderr=stderr or {}, at_bound=at_bound or {})

    vehicle = au.presets.get("ardrone2_measured")
    fits = {("EXP_C", TILT_REFIT): result({"tilt_stiffness_nm": 0.30}, {"tilt_stiffness_nm": 0.004}),
            ("TUD", TILT_REFIT): result({"tilt_stiffness_nm": 0.33}, {"tilt_stiffness_nm": 0.01}),
            ("EXP_C", TILT_JOINT): result({"flapping_moment_coeff": 2e-5, "tilt_stiffness_nm": 0.4}),
            ("TUD", TILT_JOINT): result({"flapping_moment_coeff": 4e-6, "tilt_stiffness_nm": 0.5},
                                        at_bound={"tilt_stiffness_nm": ("upper", 0.5)}),
            ("EXP_C", "observer + rate_damping + flapping"): result({"flapping_moment_coeff": 4e-6}),
            ("TUD", "observer + rate_damping + flapping"): result({"flapping_moment_coeff": 5e-6})}
    residual = {("EXP_C", "TUD"): {"roll_deg": {"angle at start": 0.6}, "pitch_deg": {"angle at start": 0.5}},
                ("TUD", "EXP_C"): {"roll_deg": {"angle at start": 0.4}, "pitch_deg": {"angle at start": 0.1}}}
    st = {"fits": fits, "tilt_vehicles": {"EXP_C": vehicle, "TUD": vehicle}, "residual": residual}
    text = "\n".join(page._tilt_stiffness(st, cell, names, fit_keys, other))
    assert "IST EXP_C 0.3 ± 0.004 N m; TUD flight 0.33 ± 0.01 N m" in text
    assert "within 10 % of each other" in text  # |0.30 − 0.33| / 0.315
    w = (0.30 / vehicle.airframe.inertia_kg_m2[0]) ** 0.5
    assert f"IST EXP_C {w:.1f} / " in text
    # roll 0.5 s: j = 1; EXP_C 0.07 against -0.09, TUD -0.13 against +0.01
    assert "0.5 s fitted on IST EXP_C +0.07 against -0.09; fitted on TUD flight -0.13 against +0.01" in text
    # met: EXP_C's six cells (0.05 .. 0.15) only
    assert "it meets 6 of 12 with the sensors" in text
    assert ("5.0 times its value without K on IST EXP_C and 0.8 times its value without K on TUD flight" in text
            and "tilt_stiffness_nm end at a bound" in text)
    i_xx, i_yy, _ = vehicle.airframe.inertia_kg_m2
    assert f"IST EXP_C {(0.30 / i_xx) ** 0.5:.1f} / {(0.30 / i_yy) ** 0.5:.1f} rad/s" in text
    assert f"{0.33 / vehicle.weight_n * 100:.1f} cm of equivalent pendulum arm" in text
    # with the sensors: EXP_C +0.15..+0.18, TUD −0.15..−0.12; without: ALL_TILT 0.01 over ALL 0.0 everywhere
    assert "by -0.15 to +0.18 (better in 4 of 8) with the sensors, by +0.01 to +0.01 (better in 8 of 8)" in text
    assert "12 without" in text
    # No inertia at its bound in these fits: the reading that rests on it is left out.
    assert "too heavy for the loop" not in text and "agreement is of K/I" not in text
    fits[("EXP_C", "observer + rate_damping + flapping")].at_bound["inertia_scale"] = ("upper", 3.0)
    fits[("TUD", "observer + rate_damping + flapping")].at_bound["inertia_scale"] = ("upper", 3.0)
    text = "\n".join(page._tilt_stiffness(st, cell, names, fit_keys, other))
    assert "too heavy for the loop" in text and "agreement is of K/I" in text
    assert "tilt_stiffness_nm = 0.5 ± n/a **upper bound**" in text
    assert "IST EXP_C → TUD flight roll +0.60" in text and "TUD flight → IST EXP_C pitch +0.10" in text
