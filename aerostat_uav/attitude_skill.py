"""Held-out attitude skill, before and after each remedy: docs/validation.md §3b.

Fitted on one flight, scored on the other against holding the last value
(``skill = 1 − RMSE/RMSE_hold``) at :data:`skill.HORIZONS_S`. Every model is scored on the
same windows: the scored flight's airborne samples after its trim-calibration segment
(``trim_calibration``), so that a trim read from that segment is never graded on its own
data. Nothing is tuned on the scored flight: its segment gives only the trim variants'
thrust gain and rotor factors, from its PWM alone. Fitted on the centred series, scored on the
causal one (``fitting.prepare(..., causal=True)``): a window's initial rates and vertical speed,
and the observer's estimate, then use only the log up to the window's start.

The variants (:data:`VARIANTS`, in the page's order):

* the baseline as fitted, and with the fit flight's rotor asymmetry carried over (an
  airframe's asymmetry is its own: this cannot work, and the page shows it);
* the baseline with the scored flight's segment trim;
* the moment observer (``moment_observer``): the unmodelled angular acceleration estimated
  from the log before each window and held over it; with the vertical one too;
* the observer with the rotors' rate damping, blade flapping, both, and the damping at the
  pendulum inertia, each refitted with the attitude stage on the fit flight with the observer;
* a probe of differential motor dynamics: PWM differences (not the collective) through a
  first-order lag of :data:`DIFFERENTIAL_LAG_S` (:func:`differential_lag`), refitted;
* the observer and damping started from the logged gyro rates where the scored log has them;
* the ``ardrone2_flight`` preset's rate damping and flapping without the observer (baseline refitted);
* all together: the observer, vertical too, with climb inflow (thrust stage refitted with the
  vertical observer), rate damping and flapping;
* the Kalman rows (``state_estimator``): the same vehicles as the baseline's observer rows, the
  *observer + rate_damping + flapping* and *all* rows, each window started from the causal Kalman
  filter's rates and vertical speed with its disturbance held in place of the observer's α_d
  (fusing the logged gyro where the scored log has one); the filter's process variances tuned on
  the fit flight with that vehicle (``state_estimator.tune_noise``: likelihood, then q_d by the fit
  flight's in-sample skill after its calibration segment), never on the scored one; and once with
  the likelihood's variances alone (:data:`LIKELIHOOD_ONLY`), and without the gyro where the
  scored log has one (:data:`NO_GYRO`);
* the *all* model and its Kalman row with the disturbance forecast reverting to its slow mean
  (``disturbance_forecast``: a Gauss–Markov disturbance, its correlation time and memory chosen
  on the fit flight's in-sample skill), instead of held;
* the *all* model with each window's start vertical speed from the altitude and the logged
  accelerometer (``vertical_speed``; the filter's variances chosen on the fit flight's in-sample
  altitude skill), :data:`ALL_ACCEL`, with the two :data:`VERTICAL_PROBES` that split it; and
  that with the logged roll and pitch modelled as the firmware's complementary filter
  (``attitude_estimate``), :data:`ALL_SENSORS`, with the :data:`ATTITUDE_PROBES` of what its
  gain rests on;
* a tilt stiffness (``tilt_stiffness.tilt_restoring_moment``, the residual's correlation with the tilt at
  the window's start): fitted with the whole attitude stage (:data:`TILT_JOINT`), and alone on the
  *all* vehicle (:data:`TILT_REFIT`), scored with the observer (:data:`ALL_TILT`) and with every
  onboard sensor as :data:`ALL_SENSORS` (:data:`ALL_SENSORS_TILT`);
* references, no forecasts (:data:`REFERENCES`): the *all* model with the start vertical speed
  from a motion capture where the scored log has one (:data:`MOCAP_START`), the *all* model
  fitted on the flight scored itself (in sample), and the *all* model given each window's own
  mean disturbance (which reads the window).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.signal import lfilter

from . import attitude_estimate as ae
from . import disturbance_forecast as dfc
from . import moment_observer as mo
from . import presets, trim_calibration
from . import state_estimator as se
from . import vertical_speed as vs
from .fitting import (BASELINE_STAGES, LogSeries, apply_parameters, fit, measured_windows, prepare, score,
                      window_starts)
from .fitting.series import DERIVATIVE_WINDOW_S, logged_columns
from .skill import HORIZONS_S, TRIM_PARAMETERS
from .validation import ParameterError

__all__ = ["DIFFERENTIAL_LAG_S", "VARIANTS", "TARGETS", "KALMAN_ROWS", "ALL", "ALL_KALMAN", "LIKELIHOOD_ONLY",
           "NO_GYRO", "KALMAN_PROBES", "REVERTING", "REVERTING_KALMAN", "IN_SAMPLE", "WINDOW_MEAN", "REFERENCES", "ALL_ACCEL", "ALL_SENSORS", "TILT_REFIT", "ALL_TILT", "ALL_SENSORS_TILT", "TILT_JOINT", "VERTICAL_PROBES", "ATTITUDE_PROBES", "MOCAP_START", "estimator_gain", "mocap_vertical_speed", "all_vehicle", "fit_tilt_stiffness", "differential_lag", "with_gyro_rates", "residual_correlations", "study"]

#: Time constant of the differential-lag probe [s]: within the 0.03-0.1 s that the 1.5-6 Hz
#: phase of docs/attitude-residual.md §1 would allow.
DIFFERENTIAL_LAG_S = 0.05
ATTITUDE_STAGE = BASELINE_STAGES[1]
ASYMMETRY = ("rotor_asymmetry_roll", "rotor_asymmetry_pitch", "rotor_asymmetry_yaw")
#: Refits on the fit flight: label → (extra parameters of the attitude stage, inertia fitted?, observed?, lag).
REFITS = {
    "rotor_asymmetry carried": (ASYMMETRY, True, False, 0.0),
    "observer + rate_damping": (("rotor_rate_damping_coeff",), True, True, 0.0),
    "observer + flapping": (("flapping_moment_coeff",), True, True, 0.0),
    "observer + rate_damping + flapping": (("rotor_rate_damping_coeff", "flapping_moment_coeff"), True, True, 0.0),
    "observer + rate_damping, pendulum inertia": (("rotor_rate_damping_coeff",), False, True, 0.0),
    "observer + rate_damping, differential lag": (("rotor_rate_damping_coeff",), True, True, DIFFERENTIAL_LAG_S),
    # The effect (fitting parameter differential_lag_s, motor_lag.py): its time constant fitted.
    "observer + rate_damping + differential_lag fitted": (("rotor_rate_damping_coeff", "differential_lag_s"), True, True, 0.0),
    # The tilt stiffness (tilt_stiffness.tilt_restoring_moment) fitted with the whole attitude stage:
    # what it trades against when the other attitude effects are free too.
    "observer + rate_damping + flapping + tilt_stiffness": (("rotor_rate_damping_coeff", "flapping_moment_coeff",
                                                            "tilt_stiffness_nm"), True, True, 0.0),
}
VARIANTS = ("baseline", "rotor_asymmetry carried", "baseline + segment trim", "observer", "observer, vertical too",
            "observer + rate_damping", "observer + flapping", "observer + rate_damping + flapping",
            "observer + rate_damping, pendulum inertia", "observer + rate_damping, differential lag",
            "observer + rate_damping + differential_lag fitted", "observer + rate_damping, gyro rates", "ardrone2_flight preset, no observer",
            "all: observer (vertical too) + climb_inflow + rate_damping + flapping",
            "Kalman start state", "Kalman start state, vertical too", "Kalman + rate_damping + flapping",
            "all, Kalman start state (vertical too) + climb_inflow + rate_damping + flapping",
            "Kalman + rate_damping + flapping, likelihood-tuned q_d",
            "Kalman + rate_damping + flapping, angles only (gyro not fused)",
            "all, reverting disturbance", "all, Kalman start state + reverting disturbance",
            "all, accelerometer-aided start vertical speed",
            "all, accelerometer start + the firmware's attitude estimate",
            "observer + rate_damping + flapping + tilt_stiffness",
            "all + tilt_stiffness",
            "all + tilt_stiffness, accelerometer start + the firmware's attitude estimate",
            "probe: all, accelerometer vertical speed in the start state only",
            "probe: all, accelerometer vertical speed in the vertical observer only",
            "probe: the firmware filter with a level tilt (θ_acc = 0)",
            "probe: the firmware filter on the prediction only (logged rates kept)",
            "probe: the firmware filter at twice its gain",
            "probe: the firmware filter at four times its gain",
            "reference: all, start vertical speed from the motion capture",
            "reference: all, fitted on the flight scored (in sample)",
            "reference: all, each window's own mean disturbance (reads the window)")
ALL = "all: observer (vertical too) + climb_inflow + rate_damping + flapping"
ALL_KALMAN = "all, Kalman start state (vertical too) + climb_inflow + rate_damping + flapping"
#: The Kalman row whose variances are the likelihood's alone (``state_estimator.tune_noise(...,
#: rule="likelihood")``): what the in-sample skill rule for q_d changes.
LIKELIHOOD_ONLY = "Kalman + rate_damping + flapping, likelihood-tuned q_d"
#: The Kalman row without the gyro, on a scored log that has one: what fusing it is worth.
NO_GYRO = "Kalman + rate_damping + flapping, angles only (gyro not fused)"
#: The *all* rows with the disturbance reverting (``disturbance_forecast``), observer and Kalman.
REVERTING, REVERTING_KALMAN = "all, reverting disturbance", "all, Kalman start state + reverting disturbance"
#: Rows that are no forecast of a flight the fit did not see: never a target's best or a headline.
#: The first is fitted on the flight scored (its rows say ``fitted_on`` = that flight, and sit in
#: the table of the pair that scores it); the second reads each window's own disturbance.
IN_SAMPLE, WINDOW_MEAN = VARIANTS[-2], VARIANTS[-1]
#: The *all* model with each window's start vertical speed from the altitude and the logged
#: accelerometer (``vertical_speed``), its filter's variances chosen on the fit flight.
ALL_ACCEL = "all, accelerometer-aided start vertical speed"
#: *all* with every onboard sensor both logs carry: the accelerometer start and the logged roll
#: and pitch modelled as the firmware's complementary filter (``attitude_estimate``): the plant
#: starts from the airframe's rates and its predicted attitude is seen through the filter.
ALL_SENSORS = "all, accelerometer start + the firmware's attitude estimate"
#: The tilt stiffness (``tilt_stiffness.tilt_restoring_moment``) fitted alone on the fit flight with the
#: *all* vehicle held (the candidate refitted on the current model, as the diagnosis refits one):
#: the fit's label (:data:`TILT_REFIT`), its rows with the observer (:data:`ALL_TILT`) and with
#: every onboard sensor as :data:`ALL_SENSORS` (:data:`ALL_SENSORS_TILT`).
TILT_REFIT = "all + tilt_stiffness (K alone, the all vehicle held)"
ALL_TILT = "all + tilt_stiffness"
ALL_SENSORS_TILT = "all + tilt_stiffness, accelerometer start + the firmware's attitude estimate"
TILT_JOINT = "observer + rate_damping + flapping + tilt_stiffness"
#: The accelerometer's vertical speed in one of its two uses only (``vertical_speed.score_split``):
#: what each is worth. Probes, never a target's best.
VERTICAL_PROBES = ("probe: all, accelerometer vertical speed in the start state only",
                   "probe: all, accelerometer vertical speed in the vertical observer only")
#: What the :data:`ALL_SENSORS` row's gain over :data:`ALL_ACCEL` rests on (review finding): the
#: accelerometer's tilt replaced by level, the filter on the prediction without the airframe's
#: rates, and the gain doubled and quadrupled (a pull towards level stronger than the firmware's,
#: which no sensor explains). Probes on the scored flight, never a target's best.
ATTITUDE_PROBES = ("probe: the firmware filter with a level tilt (θ_acc = 0)",
                   "probe: the firmware filter on the prediction only (logged rates kept)",
                   "probe: the firmware filter at twice its gain",
                   "probe: the firmware filter at four times its gain")
#: A reference where the scored log has a motion capture (TU Delft): the *all* model with the
#: start vertical speed from the tracker's altitude (trailing slope), scored as every row on
#: the navdata altitude. An external sensor, no onboard forecast: it shows what the start
#: vertical speed is worth.
MOCAP_START = "reference: all, start vertical speed from the motion capture"
REFERENCES = (MOCAP_START, IN_SAMPLE, WINDOW_MEAN)
#: Rows that show what one choice of the filter changes: no candidates for a target's best.
KALMAN_PROBES = (LIKELIHOOD_ONLY, NO_GYRO)
#: Kalman row → (the observer row whose vehicle and vertical setting it takes, vertical?).
KALMAN_ROWS = {"Kalman start state": ("observer", False),
               "Kalman start state, vertical too": ("observer, vertical too", True),
               "Kalman + rate_damping + flapping": ("observer + rate_damping + flapping", False),
               ALL_KALMAN: (ALL, True),
               LIKELIHOOD_ONLY: ("observer + rate_damping + flapping", False)}
#: The log on the ground whose noise floor gives the filter's angle variances, and the flight
#: (never fitted or scored: refused for motor saturation) whose running motors give the gyro's.
GROUND_KEY, GYRO_NOISE_KEY = "EXP_A", "EXP_B"
VERTICAL_REFIT = "thrust stage + climb_inflow, vertical observer"
#: Issue 10's targets: channel → horizons [s] at which held-out skill must be > 0.
TARGETS = {"altitude_m": (0.5, 1.0), "roll_deg": (0.25, 0.5), "pitch_deg": (0.25, 0.5)}


def differential_lag(s: LogSeries, tau_s: float) -> LogSeries:
    """``s`` with the PWM differences from the four-motor mean through a first-order lag ``tau_s`` [s].

    The collective is untouched; the lag starts settled at the first sample. A probe of
    differential motor dynamics (an ESC or rotor lag that the collective fit does not see),
    applied to the commands before the plant.
    """
    mean = s.pwm.mean(axis=1, keepdims=True)
    d = s.pwm - mean
    a = float(np.exp(-s.dt / tau_s))
    lagged, _ = lfilter([1.0 - a], [1.0, -a], d, axis=0, zi=a * d[:1])
    return dataclasses.replace(s, pwm=mean + lagged)


def with_gyro_rates(s: LogSeries, log) -> LogSeries | None:
    """``s`` with its body rates from the log's gyro columns (``gyro_*_dps``), or None without them."""
    cols = [f"gyro_{a}_dps" for a in "xyz"]
    if not all(c in log.data for c in cols) or not np.isfinite(log.data[cols].to_numpy(float)).all():
        return None  # a gyro with gaps would start windows from NaN rates
    return dataclasses.replace(s, rates=np.radians(logged_columns(s, log, cols)))


def _refit(s: LogSeries, start, extra, inertia: bool, observed: bool):
    params = (("inertia_scale",) if inertia else ()) + ("drag_area_xy_m2",) + tuple(extra)
    if observed:
        return mo.fit_observed(s, start, params, channels=ATTITUDE_STAGE[1], horizon_s=0.5)
    return fit(s, start, params, channels=ATTITUDE_STAGE[1], horizon_s=0.5, max_nfev=60)


def _rows(label, fitted_on, vehicle, s, valid, observed=False, vertical=False, kalman=None, reversion=None,
          window_mean=False, pair=None, scorer=None):
    """The rows of one model at every horizon; ``kalman``: a ``state_estimator.StateEstimate`` on
    ``s`` to start the windows from (its disturbance held, the vertical one with ``vertical``);
    ``reversion``: the disturbance forecast reverting (``disturbance_forecast``, vertical too);
    ``window_mean``: each window given its own mean disturbance (no forecast). Each row's ``pair``
    is the fit flight of the held-out pair whose table it belongs to (default ``fitted_on``; an
    in-sample row sits with the pair that scores its flight); ``scorer(horizon_s)``: any other
    score of ``s``'s windows against hold (``s`` then only names the scored flight)."""
    out = []
    for h in HORIZONS_S:
        if scorer is not None:
            r = scorer(h)
        elif reversion is not None:
            r = dfc.score_reverting(vehicle, s, h, reversion, est=kalman, valid=valid)
        elif window_mean:
            r = dfc.score_window_mean(vehicle, s, h, valid)
        elif kalman is not None:
            r = se.score_estimated(vehicle, s, kalman, h, vertical=vertical)
        elif observed:
            r = mo.score_observed(vehicle, s, h, vertical=vertical, valid=valid)
        else:
            r = score(vehicle, s, h, reference="hold")
        for c, m in r["channels"].items():
            out.append({"model": label, "fitted_on": fitted_on, "pair": fitted_on if pair is None else pair,
                        "scored_on": s.name, "horizon_s": r["horizon_s"],
                        "channel": c, "rmse": m["rmse"], "rmse_hold": m["rmse_hold"], "skill": m["skill"],
                        "windows": r["windows"]})
    return out


def _thrust_stage(preset, baseline):
    """``preset`` with ``baseline``'s thrust-stage values only: where every attitude refit starts."""
    return apply_parameters(preset, {p: v for p, v in baseline.values.items() if p in BASELINE_STAGES[0][0]})


def _vertical_refit(s: LogSeries, preset):
    """:data:`VERTICAL_REFIT`: the thrust stage with climb inflow, the vertical observer on (altitude only)."""
    return mo.fit_observed(s, preset, BASELINE_STAGES[0][0] + ("climb_inflow_coeff",), channels=BASELINE_STAGES[0][1],
                           horizon_s=0.5, vertical=True)


def _all_of(preset, vert, att):
    """The *all* vehicle: ``preset`` with the vertical refit's and the attitude refit's values."""
    return apply_parameters(preset, {**vert.values, **att.values})


def all_vehicle(s: LogSeries, preset, baseline):
    """The *all* vehicle fitted on ``s`` as :func:`study` fits it: the attitude stage with rate damping
    and flapping (observer) on ``baseline``'s thrust stage, and the thrust stage with climb inflow
    (vertical observer) from ``preset``. Returns ``(vehicle, attitude FitResult, thrust FitResult)``."""
    att = _refit(s, _thrust_stage(preset, baseline), *REFITS["observer + rate_damping + flapping"][:3])
    vert = _vertical_refit(s, preset)
    return _all_of(preset, vert, att), att, vert


def fit_tilt_stiffness(s: LogSeries, vehicle):
    """:data:`TILT_REFIT`: the tilt stiffness alone fitted on ``s`` with ``vehicle``'s other parameters
    held, with the moment observer, on the attitude stage's channels and horizon (a ``FitResult``)."""
    return mo.fit_observed(s, vehicle, ("tilt_stiffness_nm",), channels=ATTITUDE_STAGE[1], horizon_s=0.5)


#: Regressors at a window's start (or over it) that the residual is correlated with.
REGRESSORS = ("angle at start", "rate at start", "velocity at start (vx for pitch, vy for roll)",
              "observer α_d", "measured mean angular acceleration over the window")


def residual_correlations(vehicle, s: LogSeries, valid, horizon_s: float = 0.5, kalman=None) -> dict:
    """Correlation of the window-end roll and pitch errors of the observed prediction with
    :data:`REGRESSORS`: ``{"roll_deg" | "pitch_deg": {regressor: r}, "windows": n}``.

    The error is predicted minus measured at the window's last sample; windows every 0.25 s.
    With ``kalman`` (a ``state_estimator.StateEstimate`` on ``s``) the prediction starts from the
    filter's state, and the start rate and α_d regressors are the filter's; the measured mean
    acceleration is the same either way (from the series' rates).
    """
    n = max(1, int(round(horizon_s / s.dt)))
    starts = window_starts(s, n * s.dt, 0.25)
    if kalman is None:
        pred = mo.predict_windows_observed(vehicle, s, starts, n, vertical=True, valid=valid)
        a_d, start_rates = mo.disturbance_acceleration(vehicle, s, starts, valid=valid), s.rates[starts]
    else:
        pred = se.predict_windows_estimated(vehicle, s, kalman, starts, n, vertical=True)
        a_d, start_rates = kalman.disturbance[starts], se.start_series(s, kalman).rates[starts]
    err = pred[:, -1] - measured_windows(s, starts, n)[:, -1]
    acc = (s.rates[starts + n] - s.rates[starts]) / (n * s.dt)
    out = {"windows": int(starts.size)}
    for ax, c, angle, vel in ((0, "roll_deg", s.roll, "vy_mps"), (1, "pitch_deg", s.pitch, "vx_mps")):
        e = err[:, 1 + ax]
        xs = (angle[starts], start_rates[:, ax], s.measured[vel][starts], a_d[:, ax], acc[:, ax])
        out[c] = {name: float(np.corrcoef(x, e)[0, 1]) for name, x in zip(REGRESSORS, xs)}
    return out



def estimator_gain(k, o, series: dict, logs: dict, segments: dict):
    """The firmware filter's gain for the pair fitted on ``k``, scored on ``o``: identified on the
    fit flight where it logs a gyro (all its airborne samples), else on the scored flight's own
    samples up to the end of its calibration segment (calibrate, then forecast: what a user
    would do with a drone whose firmware is the same), else None."""
    # The centred rates at a sample read half their window ahead: stop that much before the segment's end.
    end = float(series[o].t[segments[o][1] - 1] - series[o].t[0]) - DERIVATIVE_WINDOW_S / 2
    for key, until in ((k, None), (o, end)):
        try:
            return ae.identify_gain(series[key], logs[key], until_s=until)
        except ParameterError:  # no gyro or accelerometer there, or too few samples
            continue
    return None


def mocap_vertical_speed(s: LogSeries, log) -> LogSeries | None:
    """``s`` (causal) with its vertical speed from the log's motion-capture altitude
    (``altitude_opti_m``, the TU Delft OptiTrack) by the same trailing slope, or None without one.
    The altitude itself stays the navdata's; the vertical speed series changes, so both the
    windows' start state and the vertical observer read the tracker's."""
    if "altitude_opti_m" not in log.data or not np.isfinite(log.data["altitude_opti_m"].to_numpy(float)).any():
        return None
    tracked = dataclasses.replace(log, data=log.data.assign(altitude_m=log.data["altitude_opti_m"]))
    vz = prepare(tracked, rate_hz=round(1.0 / s.dt, 9), name=s.name, causal=s.causal).vz
    if vz.shape != s.vz.shape:
        raise ValueError(f"{s.name}: the motion-capture series has {vz.size} samples, the log's {s.vz.size}")
    return dataclasses.replace(s, vz=np.where(np.isfinite(vz), vz, s.vz))


def _pair_rows(k, o, s_o, series, baselines, preset, segments, fits, flight_fits, logs, every_of,
               kalman=None, reversions=None, references=False, vertical_start=None, tilt_of=None) -> list[dict]:
    """The rows of every variant fitted on ``k``, scored on ``s_o`` (flight ``o``, segment excluded);
    ``every_of``: flight → its *all* vehicle; the Kalman rows with ``kalman``: (k, observer row) →
    the ``FilterNoise`` tuned on ``k``; the reverting rows with ``reversions``: (k, row) → the
    ``disturbance_forecast.Reversion`` chosen on ``k``; the :data:`REFERENCES` with ``references``;
    :data:`ALL_ACCEL` and the :data:`VERTICAL_PROBES` with ``vertical_start``: ``(noise, s_full,
    gain)``, the ``vertical_speed.VerticalNoise`` chosen on ``k``, the scored flight's whole causal
    series (the filters run from take-off) and the firmware filter's ``attitude_estimate.EstimatorGain``
    for this pair (:func:`estimator_gain`; :data:`ALL_SENSORS` needs it, None leaves it out);
    ``tilt_of``: flight → its *all* vehicle with the tilt stiffness (:data:`TILT_REFIT`), for
    :data:`ALL_TILT` and :data:`ALL_SENSORS_TILT`.
    Returns the rows and the *all* model's filter estimate on ``s_o`` (None without ``kalman``)."""
    rows, est_all = [], None
    every = every_of[k]
    valid = series[o].airborne
    base = baselines[k].vehicle
    physical = apply_parameters(preset, {p: v for p, v in baselines[k].values.items() if p not in TRIM_PARAMETERS})
    trimmed = apply_parameters(physical, trim_calibration.segment_trim(physical, series[o], segments[o]))
    rows += _rows("baseline", k, base, s_o, valid)
    rows += _rows("rotor_asymmetry carried", k, fits[(k, "rotor_asymmetry carried")].vehicle, s_o, valid)
    rows += _rows("baseline + segment trim", k, trimmed, s_o, valid)
    rows += _rows("observer", k, base, s_o, valid, observed=True)
    rows += _rows("observer, vertical too", k, base, s_o, valid, observed=True, vertical=True)
    for label in ("observer + rate_damping", "observer + flapping", "observer + rate_damping + flapping",
                  "observer + rate_damping, pendulum inertia", "observer + rate_damping + differential_lag fitted",
                  TILT_JOINT):
        rows += _rows(label, k, fits[(k, label)].vehicle, s_o, valid, observed=True)
    lagged = differential_lag(s_o, DIFFERENTIAL_LAG_S)
    rows += _rows("observer + rate_damping, differential lag", k,
                  fits[(k, "observer + rate_damping, differential lag")].vehicle, lagged, valid, observed=True)
    gyro = with_gyro_rates(s_o, logs[o])
    if gyro is not None:
        rows += _rows("observer + rate_damping, gyro rates", k, fits[(k, "observer + rate_damping")].vehicle,
                      gyro, valid, observed=True)
    rows += _rows("ardrone2_flight preset, no observer", k, flight_fits[k].vehicle, s_o, valid)
    rows += _rows(ALL, k, every, s_o, valid, observed=True, vertical=True)
    tilted = tilt_of.get(k) if tilt_of else None
    if tilted is not None:
        rows += _rows(ALL_TILT, k, tilted, s_o, valid, observed=True, vertical=True)
    if kalman:
        vehicles = _row_vehicles(k, base, fits, every)
        gyro_rates = gyro.rates if gyro is not None else None
        for label, (like, vertical) in KALMAN_ROWS.items():
            est = se.estimate(vehicles[like], s_o, kalman[(k, LIKELIHOOD_ONLY if label == LIKELIHOOD_ONLY else like)],
                              gyro_rates, valid)
            rows += _rows(label, k, vehicles[like], s_o, valid, vertical=vertical, kalman=est)
            if label == ALL_KALMAN:
                est_all = est  # the all model's filter on s_o: the reverting row and the residual start from it
        if gyro_rates is not None:
            like = "observer + rate_damping + flapping"
            est = se.estimate(vehicles[like], s_o, kalman[(k, like)], None, valid)
            rows += _rows(NO_GYRO, k, vehicles[like], s_o, valid, kalman=est)
    if reversions and (k, REVERTING) in reversions:
        rows += _rows(REVERTING, k, every, s_o, valid, reversion=reversions[(k, REVERTING)])
        if (k, REVERTING_KALMAN) in reversions:
            rows += _rows(REVERTING_KALMAN, k, every, s_o, valid, kalman=est_all,
                          reversion=reversions[(k, REVERTING_KALMAN)])
    if vertical_start is not None:
        noise, s_full, gain = vertical_start
        s_acc = vs.with_accelerometer_vz(s_full, logs[o], noise, valid)
        if s_acc is not None:
            aided = trim_calibration.excluding(s_acc, segments[o])
            rows += _rows(ALL_ACCEL, k, every, aided, valid, observed=True, vertical=True)
            for label, part in zip(VERTICAL_PROBES, ("start", "observer")):
                rows += _rows(label, k, every, s_o, valid,
                              scorer=lambda h, part=part: vs.score_split(every, s_o, aided, h, part, valid))
            tilt = ae.accelerometer_tilt(s_full, logs[o])
            if gain is not None and tilt is not None:
                sensed = trim_calibration.excluding(ae.airframe_rates(s_acc, tilt, gain), segments[o])
                rows += _rows(ALL_SENSORS, k, every, sensed, valid,
                              scorer=lambda h: ae.score_through_filter(every, sensed, tilt, gain, h, valid=valid))
                if tilted is not None:
                    rows += _rows(ALL_SENSORS_TILT, k, tilted, sensed, valid, scorer=lambda h: ae.score_through_filter(
                        tilted, sensed, tilt, gain, h, valid=valid))
                level = np.zeros_like(tilt)
                flat = trim_calibration.excluding(ae.airframe_rates(s_acc, level, gain), segments[o])
                probes = [(flat, level, gain), (aided, tilt, gain)] + [
                    (trim_calibration.excluding(ae.airframe_rates(s_acc, tilt, g), segments[o]), tilt, g)
                    for g in ((2 * gain[0], 2 * gain[1]), (4 * gain[0], 4 * gain[1]))]
                for label, (s_p, t_p, g_p) in zip(ATTITUDE_PROBES, probes):
                    rows += _rows(label, k, every, s_p, valid, scorer=lambda h, s_p=s_p, t_p=t_p, g_p=g_p:
                                  ae.score_through_filter(every, s_p, t_p, g_p, h, valid=valid))
    if references:  # the motion capture's start speed; the scored flight's own all-model; each window's own disturbance
        s_mocap = mocap_vertical_speed(s_o, logs[o]) if s_o.causal else None
        if s_mocap is not None:
            rows += _rows(MOCAP_START, k, every, s_mocap, valid, observed=True, vertical=True)
        rows += _rows(IN_SAMPLE, o, every_of[o], s_o, valid, observed=True, vertical=True, pair=k)
        rows += _rows(WINDOW_MEAN, k, every, s_o, valid, window_mean=True)
    return rows, est_all


def _row_vehicles(k, base, fits, every) -> dict:
    """The vehicles of the observer rows the Kalman rows copy (:data:`KALMAN_ROWS`), fitted on ``k``."""
    return {"observer": base, "observer, vertical too": base,
            "observer + rate_damping + flapping": fits[(k, "observer + rate_damping + flapping")].vehicle, ALL: every}


def study(series: dict, baselines: dict, logs: dict, preset, scored: dict | None = None,
          compare_centred: bool = False, ground_key: str = GROUND_KEY,
          gyro_noise_key: str = GYRO_NOISE_KEY) -> dict:
    """Every variant fitted on each flight of ``series`` and scored on each other one.

    ``series``: key → :class:`LogSeries` fitted on; ``scored``: key → the series of the same log
    scored on (default ``series``; for a forecast against hold the causal one,
    ``fitting.prepare(..., causal=True)``: same grid, samples and windows). The calibration
    segments are chosen on ``series``. ``baselines``: key → baseline ``FitResult`` (from
    ``preset``); ``logs``: key → ``FlightLog`` (for the gyro columns). Returns ``{"rows",
    "fits": {(key, label): FitResult}, "segments": {key: (t0, t1) [s]}, "flight_preset_fits",
    "residual": {(fit key, scored key): residual_correlations of the *all* model}, "rows_centred"}``;
    ``rows_centred`` (empty unless ``compare_centred``) are the same rows scored on ``series``
    itself, whose centred rates see 0.1 s past each window's start (without the Kalman rows: the
    filter is causal by construction). The Kalman rows need ``logs[ground_key]``, a log on the
    ground (the sensors' noise floor, ``state_estimator.sensor_floor_variances``; the gyro's from
    ``logs[gyro_noise_key]`` in flight where present), and a causal
    ``scored``; without them they are left out. ``"kalman_noise"``: (key, observer row) → the
    ``FilterNoise`` tuned on that fit flight's causal series with that row's vehicle;
    ``"kalman_floor"``: the measurement variances; ``"residual_kalman"``: as ``"residual"``, of the
    *all* model started from the filter; ``"reversions"``: (key, reverting row) → the
    ``disturbance_forecast.Reversion`` chosen on that fit flight, ``"reversion_grids"`` its grid;
    ``"persistence"``: (fit key, scored key) → ``disturbance_forecast.persistence`` of the *all*
    model at 0.5 s on the scored windows; ``"vertical_noise"``: fit key → the
    ``vertical_speed.VerticalNoise`` of :data:`ALL_ACCEL`, chosen on that flight's causal series
    (``vertical_speed.tune_noise``), and ``"vertical_grids"`` its grid with each point's skill;
    ``"estimator_gains"``: (fit key, scored key) → the ``attitude_estimate.EstimatorGain`` of
    :data:`ALL_SENSORS` (:func:`estimator_gain`), or None; ``"tilt_vehicles"``: fit key → the *all*
    vehicle with its tilt stiffness (:data:`TILT_REFIT`, in ``"fits"``).
    """
    segments = {k: trim_calibration.calibration_segment(s) for k, s in series.items()}
    causal_full = {k: s for k, s in (scored or {}).items() if s.causal}
    ground = logs.get(ground_key)
    floor = (se.sensor_floor_variances(ground, logs.get(gyro_noise_key)) if ground is not None and causal_full
             else None)
    scored = {k: trim_calibration.excluding(s, segments[k]) for k, s in (scored or series).items()}
    flight_preset = presets.get("ardrone2_flight")
    flight_fits = {k: fit(s, flight_preset, None, horizon_s=0.5) for k, s in series.items()}
    fits, rows, rows_centred, residual, kalman, residual_kalman = {}, [], [], {}, {}, {}
    every_of, reversions, reversion_grids, vertical_noise, vertical_grids, tilt_of = {}, {}, {}, {}, {}, {}
    # The same rows on the centred series too (same fits, same windows): what the look-ahead was worth.
    centred = ({k: trim_calibration.excluding(s, segments[k]) for k, s in series.items()}
               if compare_centred else None)
    for k, s in series.items():  # every fit first: the in-sample reference needs the scored flight's own
        thrust_only = _thrust_stage(preset, baselines[k])
        for label, (extra, inertia, observed, lag) in REFITS.items():
            fits[(k, label)] = _refit(differential_lag(s, lag) if lag else s, thrust_only, extra, inertia, observed)
        fits[(k, VERTICAL_REFIT)] = _vertical_refit(s, preset)
        every = _all_of(preset, fits[(k, VERTICAL_REFIT)], fits[(k, "observer + rate_damping + flapping")])
        if floor is not None and k in causal_full:  # the filter's variances: on the fit flight only
            gyro = with_gyro_rates(causal_full[k], logs[k])
            gyro = gyro.rates if gyro is not None else None
            for like, v in _row_vehicles(k, baselines[k].vehicle, fits, every).items():
                if like == "observer, vertical too":  # the same vehicle as "observer": the same variances
                    kalman[(k, like)] = kalman[(k, "observer")]
                    continue
                # The skill rule scores the windows a score of this flight would use: after its segment.
                kalman[(k, like)] = se.tune_noise(v, causal_full[k], floor, gyro, score_on=scored[k])
            kalman[(k, LIKELIHOOD_ONLY)] = se.tune_noise(fits[(k, "observer + rate_damping + flapping")].vehicle,
                                                         causal_full[k], floor, gyro, rule="likelihood")
        every_of[k] = every
        # The tilt stiffness alone on the all vehicle (its other parameters held), with the observer.
        fits[(k, TILT_REFIT)] = fit_tilt_stiffness(s, every)
        tilt_of[k] = apply_parameters(every, fits[(k, TILT_REFIT)].values)
        if k not in scored:
            continue
        if k in causal_full and vs.world_up_acceleration(causal_full[k], logs[k]) is not None:
            # The vertical filter's variances: the fit flight's in-sample altitude skill after its segment.
            vertical_noise[k], vertical_grids[k] = vs.tune_noise(every, causal_full[k], logs[k], scored[k].airborne,
                                                                 valid=series[k].airborne)
        # The disturbance forecast's correlation times and memory: on the fit flight's scored windows.
        reversions[(k, REVERTING)], reversion_grids[(k, REVERTING)] = dfc.tune_reversion(
            every, scored[k], valid=series[k].airborne)
        if (k, ALL) in kalman:
            est_k = se.estimate(every, scored[k], kalman[(k, ALL)], gyro, series[k].airborne)
            reversions[(k, REVERTING_KALMAN)], reversion_grids[(k, REVERTING_KALMAN)] = dfc.tune_reversion(
                every, scored[k], est=est_k, valid=series[k].airborne)
    gains = {(k, o): estimator_gain(k, o, series, logs, segments) for k in series for o in scored if o != k}
    for k in series:
        every = every_of[k]
        for o, s_o in scored.items():
            if o == k:
                continue
            pair_rows, est_all = _pair_rows(k, o, s_o, series, baselines, preset, segments, fits, flight_fits, logs,
                                            every_of, kalman if floor is not None else None, reversions,
                                            references=True,
                                            vertical_start=(vertical_noise[k], causal_full[o], gains.get((k, o)))
                                            if k in vertical_noise and o in causal_full else None,
                                            tilt_of=tilt_of)
            rows += pair_rows
            if centred is not None:
                rows_centred += _pair_rows(k, o, centred[o], series, baselines, preset, segments, fits, flight_fits,
                                           logs, every_of)[0]
            residual[(k, o)] = residual_correlations(every, s_o, series[o].airborne)
            if est_all is not None:
                residual_kalman[(k, o)] = residual_correlations(every, s_o, series[o].airborne, kalman=est_all)
    seg_s = {k: (float(series[k].t[a] - series[k].t[0]), float(series[k].t[b - 1] - series[k].t[0]))
             for k, (a, b) in segments.items()}
    persistence = {(k, o): dfc.persistence(every_of[k], s_o, 0.5, series[o].airborne)
                   for k in series for o, s_o in scored.items() if o != k}
    return {"rows": rows, "rows_centred": rows_centred, "fits": fits, "segments": seg_s,
            "flight_preset_fits": flight_fits, "residual": residual, "kalman_noise": kalman, "kalman_floor": floor,
            "residual_kalman": residual_kalman, "reversions": reversions, "reversion_grids": reversion_grids,
            "persistence": persistence, "vertical_noise": vertical_noise, "vertical_grids": vertical_grids,
            "estimator_gains": gains, "tilt_vehicles": tilt_of}
