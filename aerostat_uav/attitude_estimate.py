"""The logged roll and pitch are the firmware's estimate: a complementary filter of gyro and accelerometer.

The AR.Drone's navdata angles are not the airframe's attitude. Its firmware integrates the
gyro and pulls the result towards the tilt the accelerometer reads, a complementary filter
(Mahony, Hamel & Pflimlin 2008, "Nonlinear complementary filters on the special orthogonal
group", IEEE TAC 53(5), doi 10.1109/TAC.2008.923738; the AR.Drone's own, with its
accelerometer and vision: Bristeau, Callou, Vissière & Petit 2011, "The navigation and control
technology inside the AR.Drone micro UAV", IFAC World Congress). Per axis, at small angles:

    θ̇_log = ω + k (θ_acc − θ_log)

with ω the body rate (p for roll, q for pitch) and θ_acc the tilt of the specific force the
accelerometer measures (front-right-down: roll atan2(−f_y, −f_z), pitch atan2(f_x, √(f_y² +
f_z²))). In flight a quadrotor's specific force stays close to its own z axis (thrust), so
θ_acc is not the tilt, and the correction pulls the logged angle away from the true one: on the
TU Delft flight the navdata roll and pitch are 0.5-0.6 times the OptiTrack angles below 0.2 Hz
(``scripts/attitude_estimate_study.py``). Over a window the correction moves the logged angle
by k (θ_acc − θ_log) per second, a drift no moment in the plant makes, which an open-loop
forecast of the airframe's attitude misses and a fit absorbs elsewhere.

This module models the logged angle as a sensor. :func:`identify_gain` finds k per axis where
a gyro is logged (IST EXP_C), by least squares of θ̇_log − ω_gyro on θ_acc − θ_log (plus a
gyro bias). :func:`airframe_rates` removes the correction from a series' rates (the rates
the plant starts from, and the moment observer's input); :func:`estimated_angles` passes a
window's predicted attitude through the filter from the logged angle at its start, holding the
accelerometer's tilt at its start value (its mean over :data:`TILT_MEAN_S` before it). Both
are causal on a causal series.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from . import moment_observer as mo
from .fitting import LogSeries, predict_windows, score_against_hold
from .fitting.series import logged_columns
from .logs.format import ACCELEROMETER_COLUMNS
from .validation import ParameterError

__all__ = ["TILT_MEAN_S", "EstimatorGain", "DEFAULT_GAIN", "accelerometer_tilt", "identify_gain", "airframe_rates",
           "estimated_angles", "score_through_filter"]

#: Length of the trailing mean of the accelerometer's tilt [s]: the accelerometer shakes with the
#: rotors (tenths of g from sample to sample); a tenth of a second averages that out at a lag
#: the filter's time constant (1/k ≈ 2 s) does not notice.
TILT_MEAN_S = 0.1
_GYRO = ("gyro_x_dps", "gyro_y_dps")


class EstimatorGain(NamedTuple):
    """The complementary filter's gain per axis [s⁻¹] (``roll``, ``pitch``), the fit's R² per axis,
    the samples it used (the fewer of the two axes') and the span of the log [s] they came from."""

    roll: float
    pitch: float
    r2_roll: float = float("nan")
    r2_pitch: float = float("nan")
    samples: int = 0
    until_s: float = float("inf")


#: The gain the CLI uses (``aerostat-sim validate --logged-attitude firmware``) [s⁻¹]: IST EXP_C's,
#: from its gyro over all its airborne samples, to two digits (docs/validation.md §3b says whether
#: a rerun still finds it).
DEFAULT_GAIN = EstimatorGain(0.65, 0.49)


def accelerometer_tilt(s: LogSeries, log) -> np.ndarray | None:
    """The accelerometer's roll and pitch tilt on ``s``'s grid [rad], (n, 2), or None without an
    accelerometer: the log's samples by the series' rule (``fitting.series.logged_columns``: on a
    causal series the last one at or before each grid time), then a trailing mean over
    :data:`TILT_MEAN_S`."""
    f = logged_columns(s, log, ACCELEROMETER_COLUMNS)
    if f is None:
        return None
    fx, fy, fz = f.T
    tilt = np.column_stack([np.arctan2(-fy, -fz), np.arctan2(fx, np.hypot(fy, fz))])
    if not np.isfinite(tilt).any():
        return None
    m = max(1, int(round(TILT_MEAN_S / s.dt)))
    filled = np.where(np.isfinite(tilt), tilt, 0.0)
    count = np.isfinite(tilt).astype(float)
    csum, ccount = np.cumsum(filled, axis=0), np.cumsum(count, axis=0)
    csum[m:], ccount[m:] = csum[m:] - csum[:-m], ccount[m:] - ccount[:-m]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ccount > 0, csum / ccount, np.nan)


def identify_gain(s: LogSeries, log, until_s: float | None = None, valid=None) -> EstimatorGain:
    """k per axis [s⁻¹] from a log with a gyro: least squares of (rate of the logged angle − gyro)
    on (accelerometer tilt − logged angle) with an intercept (the gyro's bias), over the ``valid``
    samples (default airborne) at times ≤ ``until_s`` [s after the series' start] (default all).

    ``s``: the log's series (its rates are the logged angles' derivative; the centred series is
    the identification's, as every fit's). Raises ``ParameterError`` without a gyro, an
    accelerometer or enough samples.
    """
    gyro = logged_columns(s, log, _GYRO)
    if gyro is None:
        raise ParameterError(f"log {s.name!r} logs no gyro ({', '.join(_GYRO)}): k needs one")
    gyro = np.radians(gyro)
    tilt = accelerometer_tilt(s, log)
    if tilt is None:
        raise ParameterError(f"log {s.name!r} logs no accelerometer ({', '.join(ACCELEROMETER_COLUMNS)})")
    use = (s.airborne if valid is None else np.asarray(valid, bool)).copy()
    if until_s is not None:
        use &= (s.t - s.t[0]) <= until_s
    out, r2, used = [], [], []
    for ax, angle in enumerate((s.roll, s.pitch)):
        y, x = s.rates[:, ax] - gyro[:, ax], tilt[:, ax] - angle
        ok = use & np.isfinite(x) & np.isfinite(y)
        if ok.sum() < 50:
            raise ParameterError(f"log {s.name!r}: {int(ok.sum())} usable samples to identify k: allowed >= 50")
        a = np.column_stack([x[ok], np.ones(ok.sum())])
        coef, *_ = np.linalg.lstsq(a, y[ok], rcond=None)
        res = y[ok] - a @ coef
        out.append(float(coef[0]))
        used.append(int(ok.sum()))
        r2.append(float(1.0 - res.var() / y[ok].var()))
    return EstimatorGain(out[0], out[1], r2[0], r2[1], min(used),
                         float("inf") if until_s is None else float(until_s))


def _check_gain(gain) -> tuple[float, float]:
    k = (float(gain[0]), float(gain[1]))
    if not all(np.isfinite(v) and v >= 0.0 for v in k):
        raise ParameterError(f"complementary filter gain {k}: allowed finite and >= 0 [1/s]")
    return k


def airframe_rates(s: LogSeries, tilt: np.ndarray, gain) -> LogSeries:
    """``s`` with the filter's correction taken out of its roll and pitch rates:
    ``ω = θ̇_log − k (θ_acc − θ_log)`` (body rates at small angles; the tilts here stay within
    ±10°). Where the tilt is NaN the rates are kept."""
    k = _check_gain(gain)
    rates = s.rates.copy()
    for ax, angle in enumerate((s.roll, s.pitch)):
        corr = k[ax] * (tilt[:, ax] - angle)
        rates[:, ax] = np.where(np.isfinite(corr), rates[:, ax] - corr, rates[:, ax])
    return dataclasses.replace(s, rates=rates)


def estimated_angles(pred: np.ndarray, s: LogSeries, starts, tilt: np.ndarray, gain) -> np.ndarray:
    """Window predictions (``fitting.predict_windows``' layout, roll and pitch in deg at the
    samples after each start) with the airframe's predicted roll and pitch passed through the
    firmware's filter: the logged angle at the start, then Euler steps of
    ``θ̇_log = ω + k (θ_acc − θ_log)`` with ω the prediction's own rate and θ_acc held at its
    start value. A copy; the other channels unchanged."""
    k = _check_gain(gain)
    out = np.array(pred, float, copy=True)
    starts = np.asarray(starts)
    for ax, (col, angle) in enumerate(((1, s.roll), (2, s.pitch))):
        known = np.isfinite(tilt[starts, ax])  # no tilt at the start: no correction in that window
        held = np.degrees(np.where(known, tilt[starts, ax], 0.0))
        gain_ax = np.where(known, k[ax], 0.0)
        prev_model = np.degrees(angle[starts])  # the plant starts from the logged angle
        c = np.zeros(starts.size)  # logged minus airframe angle, 0 at the start
        for j in range(out.shape[1]):
            c = c + s.dt * gain_ax * (held - prev_model - c)
            prev_model = pred[:, j, col]
            out[:, j, col] = pred[:, j, col] + c
    return out


def score_through_filter(vehicle, s: LogSeries, tilt: np.ndarray, gain, horizon_s: float, observer: bool = True,
                         valid=None) -> dict:
    """``fitting.score(..., reference="hold")`` of the prediction seen through the firmware's
    filter: the moment observer's (vertical too; ``valid`` as its), or with ``observer=False`` the
    plain model's. ``s`` should carry the airframe's rates (:func:`airframe_rates`); each
    window's roll and pitch are :func:`estimated_angles`."""
    def predict(starts, n):
        pred = (mo.predict_windows_observed(vehicle, s, starts, n, vertical=True, valid=valid) if observer
                else predict_windows(vehicle, s, starts, n))
        return estimated_angles(pred, s, starts, tilt, gain)

    return score_against_hold(s, horizon_s, None, predict, attitude_estimate_gain=tuple(float(g) for g in gain[:2]))
