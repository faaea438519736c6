"""A window's start vertical speed from the altitude and the logged accelerometer (causal).

A window started from the log needs the vertical speed at its first sample, and the causal
series gives it as the trailing slope of the logged altitude (``fitting.prepare(...,
causal=True)``). That altitude is the firmware's estimate, in 1 mm steps and some tens of
milliseconds late, so its slope over the last 0.21 s is noisy and late; over a one-second window
a start error of 2 cm/s is 2 cm at the end, as much as holding the altitude misses. The series'
vertical speed also feeds the vertical moment observer (its change over the observer's memory).
The TU Delft flight shows what a better one is worth: with the vertical speed from the OptiTrack
altitude's trailing slope instead, the *all* model's 1 s altitude forecast beats hold, scored
against the navdata altitude as before (docs/validation.md §3b, with the split between the
start state and the observer).

Both AR.Drone logs carry the body accelerometer, an onboard sensor that sees the vertical
acceleration directly. This module fuses it with the altitude in the complementary form of
inertial navigation aiding (Groves 2013, *Principles of GNSS, Inertial, and Multisensor
Integrated Navigation Systems*, 2nd ed., Artech House, ch. 14; the filter of
``state_estimator.kalman_filter``, one axis):

    state       [z, v, b]: altitude [m], vertical speed up [m s⁻¹], the accelerometer's bias
                and scale error along the vertical [m s⁻²] (a random walk)
    dynamics    ż = v,   v̇ = a_up + b + white noise (q_w),   ḃ = white noise (q_d)
    measured    z, the logged altitude (variance r)

``a_up`` is the world-up acceleration the accelerometer gives: with the body specific force
``f`` (front-right-down, what the importers write as ``acc_*_mps2``) and the ZYX Euler angles,
``a_up = −(−sinθ f_x + sinφ cosθ f_y + cosφ cosθ f_z) − g``. The filter is causal: the
accelerometer and angles at each grid time are the last logged samples at or before it (the
causal series' own rule), and the step to sample k uses the acceleration of k − 1. Only the
vertical speed replaces the series' own; the window still starts from the logged altitude.

**The variances.** The altitude's error is not white (quantised, filtered by the firmware,
late), so the one-step innovation likelihood is the wrong judge of a filter whose output
starts a one-second forecast. :func:`tune_noise` chooses ``(r, q_w, q_d)`` on a fixed
log-spaced grid by the fit flight's own in-sample altitude skill at the target horizons,
after its calibration segment, with the model that the rows score: the same kind of rule as
``state_estimator.tune_noise``'s "skill" step. Never on a flight that is scored held out.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import NamedTuple

import numpy as np

from . import moment_observer as mo
from .constants import G0
from .fitting import LogSeries, score_against_hold
from .fitting.series import logged_columns
from .logs.format import ACCELEROMETER_COLUMNS
from .plant import make_plant_rhs
from .state_estimator import kalman_filter
from .validation import ParameterError

__all__ = ["ACCELEROMETER_COLUMNS", "VerticalNoise", "NOISE_GRID", "DEFAULT_NOISE", "score_split", "world_up_acceleration",
           "accelerometer_vertical_speed", "with_accelerometer_vz", "tune_noise"]


class VerticalNoise(NamedTuple):
    """Variances of the vertical filter: altitude measurement ``r`` [m²], the acceleration's
    white noise ``q_w`` [m² s⁻³] and the bias random walk ``q_d`` [m² s⁻⁵]."""

    r: float
    q_w: float
    q_d: float


#: The grid :func:`tune_noise` searches: r from 0.3 mm to 10 cm (sd), q_w over four decades
#: and q_d over five. Widened once, r up to 1e-2 m² from 1e-3 m², after a first held-out run
#: on the narrower grid (docs/validation.md §3b's disclosure); not changed since.
NOISE_GRID = (tuple(np.logspace(-7, -2, 6)), tuple(np.logspace(-3, 1, 5)), tuple(np.logspace(-6, -1, 6)))


#: The variances the CLI uses (``aerostat-sim validate --start-vz accelerometer``): the choice of
#: :func:`tune_noise` on IST EXP_C with the *all* model (docs/validation.md §3b says whether a
#: rerun still chooses it).
DEFAULT_NOISE = VerticalNoise(1e-2, 1e-2, 1e-2)


def world_up_acceleration(s: LogSeries, log) -> np.ndarray | None:
    """The accelerometer's world-up acceleration on ``s``'s grid [m s⁻²], or None if ``log`` has none.

    The log's samples by the series' rule (``fitting.series.logged_columns``: on a causal series
    the last one at or before each grid time), rotated by the series' roll and pitch [rad];
    gravity removed with g = 9.80665 m s⁻². NaN where a column is.
    """
    f = logged_columns(s, log, ACCELEROMETER_COLUMNS)
    if f is None:
        return None
    fx, fy, fz = f.T
    phi, theta = s.roll, s.pitch
    down = -np.sin(theta) * fx + np.sin(phi) * np.cos(theta) * fy + np.cos(phi) * np.cos(theta) * fz
    return -down - G0


def accelerometer_vertical_speed(s: LogSeries, a_up: np.ndarray, noise, valid=None) -> np.ndarray:
    """The filter's vertical speed [m s⁻¹] at every sample, (n,) for one :class:`VerticalNoise`
    or (n, B) for a sequence of B of them; NaN outside the ``valid`` runs (default airborne).

    ``noise``: a :class:`VerticalNoise` (or a plain ``(r, q_w, q_d)``) or a list of them. Each
    run of valid samples restarts the filter from the altitude there, the series' own vertical
    speed and zero bias. A NaN acceleration is taken as zero with the usual q_w, i.e. as a level
    hover (not as "no information"); the flights here have none in the air.
    """
    if not s.causal:
        raise ParameterError("accelerometer_vertical_speed needs a causal series "
                             "(fitting.prepare(..., causal=True)): it starts forecast windows")
    single = isinstance(noise, tuple) and len(noise) == 3 and all(np.isscalar(v) for v in noise)
    grid = [noise] if single else list(noise)
    if not all(np.ndim(g) == 1 and len(g) == 3 for g in grid):
        raise ParameterError("vertical filter noise: allowed a VerticalNoise (r, q_w, q_d) or a list of them")
    if not grid:
        raise ParameterError("accelerometer_vertical_speed: no noise given")
    for g in grid:
        if not all(np.isfinite(v) and v > 0 for v in g):
            raise ParameterError(f"vertical filter variances must be finite and > 0, got {tuple(g)}")
    r, q_w, q_d = (np.array(col, float) for col in zip(*grid))
    b = len(grid)
    z = np.repeat(s.measured["altitude_m"][:, None], b, axis=1)
    u = np.repeat(np.nan_to_num(a_up)[:, None], b, axis=1)
    valid = s.airborne if valid is None else valid
    est = kalman_filter(z, u, s.dt, r, q_w, q_d, valid=valid, w_start=np.nan_to_num(s.vz))
    return est.rate[:, 0] if single else est.rate


def with_accelerometer_vz(s: LogSeries, log, noise: VerticalNoise, valid=None) -> LogSeries | None:
    """``s`` (causal) with its vertical speed from :func:`accelerometer_vertical_speed`, or None
    when ``log`` logs no accelerometer. Outside the valid runs the series' own is kept."""
    a_up = world_up_acceleration(s, log)
    if a_up is None:
        return None
    vz = accelerometer_vertical_speed(s, a_up, noise, valid)
    return dataclasses.replace(s, vz=np.where(np.isfinite(vz), vz, s.vz))


def tune_noise(vehicle, s: LogSeries, log, scored_on, horizons_s=(0.5, 1.0), grid=NOISE_GRID,
               valid=None) -> tuple[VerticalNoise, list[tuple[VerticalNoise, float]]]:
    """The :class:`VerticalNoise` of ``grid`` (r, q_w, q_d values) with the best mean in-sample
    altitude skill of ``vehicle`` (observer, vertical too) at ``horizons_s`` [s].

    ``s``: the fit flight's whole causal series (the filter runs from take-off); ``scored_on``
    (samples, bool): the samples that may start a scored window, e.g. airborne after the
    calibration segment (``trim_calibration.excluding(s, seg).airborne``). Returns the choice
    and every grid point with its mean skill, in grid order; ties go to the first. Raises
    ``ParameterError`` when ``log`` has no accelerometer or no grid point scores.
    """
    a_up = world_up_acceleration(s, log)
    if a_up is None:
        raise ParameterError(f"log {s.name!r} logs no accelerometer ({', '.join(ACCELEROMETER_COLUMNS)})")
    points = [VerticalNoise(*map(float, p)) for p in itertools.product(*grid)]
    vz = accelerometer_vertical_speed(s, a_up, points, valid)
    valid = s.airborne if valid is None else valid
    out = []
    for j, p in enumerate(points):
        sj = dataclasses.replace(s, vz=np.where(np.isfinite(vz[:, j]), vz[:, j], s.vz), airborne=scored_on)
        sk = [mo.score_observed(vehicle, sj, h, vertical=True, valid=valid)["channels"]["altitude_m"]["skill"]
              for h in horizons_s]
        out.append((p, float(np.mean(sk))))
    finite = [m for _, m in out if np.isfinite(m)]
    if not finite:
        raise ParameterError(f"tune_noise: no grid point gives a finite altitude skill on {s.name!r}")
    best = max(finite)
    return next(p for p, m in out if m == best), out


def score_split(vehicle, plain: LogSeries, aided: LogSeries, horizon_s: float, part: str, valid=None) -> dict:
    """The *all*-model score (observer, vertical too) with the aided vertical speed in one place only.

    ``part`` "start": the observer reads ``plain`` and the windows start from ``aided``;
    "observer": the observer reads ``aided`` and the windows start from ``plain``. Both series
    are the same log's (same grid, windows and measurements); scored against hold on ``plain``.
    """
    if part not in ("start", "observer"):
        raise ParameterError(f"part {part!r}: allowed 'start' or 'observer'")
    observer, start = (plain, aided) if part == "start" else (aided, plain)

    def predict(starts, n):
        rhs = make_plant_rhs(vehicle)
        a_d = mo.disturbance_acceleration(vehicle, observer, starts, rhs=rhs, valid=valid)
        return mo.predict_windows_disturbed(vehicle, start, starts, n, a_d, vertical=True, rhs=rhs)

    return score_against_hold(plain, horizon_s, None, predict, vertical_speed_in=part)
