"""A flight log resampled for the window fit: :class:`LogSeries`, :func:`prepare`, the windows.

The log is resampled on a uniform grid (the PWM as each interval's mean of the
zero-order-held command), angles unwrapped, body rates and vertical speed derived; the
samples where the vehicle is airborne and clear of the firmware's angle jumps are marked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

from ..logs.format import ANGLE_JUMP_DEG, ON_GROUND, FlightLog
from ..logs.segments import sample_kinds
from ..numerics import zoh_interval_mean
from ..validation import ParameterError

__all__ = ["CHANNELS", "CHANNEL_SCALES", "MIN_FIT_ALTITUDE_M", "JUMP_MARGIN_S", "LogSeries", "prepare",
           "window_starts", "measured_windows", "last_sample_index", "trailing_derivative"]

#: Below this altitude the vehicle may touch the ground: no window there. [m]
MIN_FIT_ALTITUDE_M = 0.08
#: Margin kept around a jump of a logged angle (firmware re-referencing). [s]
JUMP_MARGIN_S = 0.3

#: Channels scored, with the log column they come from.
CHANNELS = ("altitude_m", "roll_deg", "pitch_deg", "yaw_deg", "vx_mps", "vy_mps")
#: Residual scale per channel: about a good 0.5 s prediction error of a small quadrotor,
#: so that metres, degrees and metres per second weigh alike. (A channel's spread in the
#: log would not do: yaw barely moves in a hover, and its tiny spread would let it swamp
#: the rest.) [m], [deg], [m s⁻¹]
CHANNEL_SCALES = {"altitude_m": 0.02, "roll_deg": 1.0, "pitch_deg": 1.0, "yaw_deg": 1.0, "vx_mps": 0.05, "vy_mps": 0.05}



@dataclass
class LogSeries:
    """A log resampled on a uniform grid, with the derived states a window needs.

    Angles in rad (unwrapped), rates in rad/s, velocities in m/s (heading frame:
    x forward, y right; ``vz`` up). ``pwm`` is each interval's mean command.
    """

    name: str
    dt: float
    t: np.ndarray
    pwm: np.ndarray
    battery_v: np.ndarray
    measured: dict[str, np.ndarray]
    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    rates: np.ndarray
    vz: np.ndarray
    airborne: np.ndarray
    has_battery: bool = False
    #: Whether ``rates`` and ``vz`` at each sample use only that sample and earlier ones.
    causal: bool = False

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(c for c in CHANNELS if c in self.measured and np.isfinite(self.measured[c]).any())


def _interval_mean(t_src, y_src, edges):
    """Mean of the zero-order-hold signal ``y_src`` over each interval between ``edges``.

    The last sample is held for the median sample step; the signal is 0 before ``t_src[0]``.
    """
    hold = float(np.median(np.diff(t_src)))
    return zoh_interval_mean(t_src, y_src, edges[:-1], edges[1:], hold_last_s=hold)


#: Length of the local polynomial that the rates and the vertical speed are derived from. [s]
DERIVATIVE_WINDOW_S = 0.21
#: The same for the causal (trailing) estimate: chosen by the in-sample skill of the fit
#: flights (``scripts/causal_window_study.py``, docs/validation.md). The onboard attitude is
#: already an estimator's output, so a short window loses little to noise and gains in lag. [s]
CAUSAL_DERIVATIVE_WINDOW_S = 0.11
#: The causal vertical speed's length, chosen the same way on the altitude skill: the logged
#: altitude (sonar, barometer) is noisier than the attitude, so it wants a longer window. [s]
CAUSAL_VZ_WINDOW_S = 0.21


def last_sample_index(t_src: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Index of the last sample of ``t_src`` at or before each time of ``t`` [s] (the first
    sample before ``t_src[0]``): what a causal resampling holds there."""
    return np.clip(np.searchsorted(t_src, t, side="right") - 1, 0, t_src.size - 1)


def logged_columns(s: LogSeries, log, columns) -> np.ndarray | None:
    """The log's ``columns`` on ``s``'s grid, (n, len(columns)), by the series' own rule: on a
    causal series the last logged sample at or before each grid time, else linear interpolation;
    None when a column is missing or has no finite value (an optional sensor not logged)."""
    if not all(c in log.data for c in columns):
        return None
    values = [log.data[c].to_numpy(float) for c in columns]
    if not all(np.isfinite(v).any() for v in values):
        return None
    t_src = log.data["t_s"].to_numpy(float)
    if s.causal:
        last = last_sample_index(t_src, s.t)
        return np.column_stack([v[last] for v in values])
    return np.column_stack([np.interp(s.t, t_src, v) for v in values])


def trailing_derivative(y: np.ndarray, win: int, dt: float) -> np.ndarray:
    """d/dt of ``y`` [unit s⁻¹] at each sample from that sample and the ``win − 1`` before it.

    The slope, at its last point, of the least-squares parabola through the past ``win``
    samples (``scipy.signal.savgol_coeffs(..., pos=win − 1)``): exact for a parabola, so no
    lag for a smooth signal, and about 1.5 times the centred filter's noise (13.8 against
    9.1 for 21 samples). The first ``win − 1`` samples have no such past; there the
    parabola through the first ``win`` samples is used (the log's first 0.2 s, on the ground).
    """
    c = savgol_coeffs(win, 2, deriv=1, delta=dt, pos=win - 1, use="dot")
    out = np.empty_like(y, dtype=float)
    out[win - 1:] = np.lib.stride_tricks.sliding_window_view(y, win) @ c
    head = y[:win]
    for k in range(win - 1):
        out[k] = savgol_coeffs(win, 2, deriv=1, delta=dt, pos=k, use="dot") @ head
    return out


def prepare(log: FlightLog, rate_hz: float = 100.0, battery_v: float = 11.1, name: str = "",
            causal: bool = False) -> LogSeries:
    """Resample ``log`` at ``rate_hz`` [Hz] and derive rates and vertical speed.

    Derivatives come from a Savitzky–Golay filter (cubic, 0.21 s window), which is
    the least-squares derivative of a local polynomial: smooth without phase lag. It is
    centred, so a window's initial rates see 0.1 s past the window's start: right for
    identification, not for a forecast. ``causal=True`` derives them from the past only
    (:func:`trailing_derivative` over :data:`CAUSAL_DERIVATIVE_WINDOW_S`, the vertical speed
    over :data:`CAUSAL_VZ_WINDOW_S`; the measured channels held from the last log sample at
    or before each grid time, gaps held rather than interpolated), as a prediction scored
    against holding the last value must be: the windows then start from what was known at
    their start. The logged commands (PWM) and battery voltage over a window are its inputs.
    """
    d = log.data
    t_src = d["t_s"].to_numpy(float)
    dt = 1.0 / rate_hz
    def samples(length_s):
        return max(5, int(round(length_s * rate_hz)) | 1)

    # The derivatives need their whole window: the longest of them, plus a sample of margin.
    shortest_s = (max(10, samples(DERIVATIVE_WINDOW_S), samples(CAUSAL_VZ_WINDOW_S),
                      samples(CAUSAL_DERIVATIVE_WINDOW_S)) + 2) * dt
    if t_src.size < 2 or t_src[-1] - t_src[0] < shortest_s:
        raise ParameterError(f"log {name or log.meta.get('file', '')!r} is {t_src[-1] - t_src[0] if t_src.size else 0:.3g} s "
                             f"long: allowed at least {shortest_s:g} s at {rate_hz:g} Hz")
    t = np.arange(t_src[0], t_src[-1] - dt, dt)
    edges = np.append(t, t[-1] + dt)
    pwm = np.column_stack([_interval_mean(t_src, d[f"pwm_{i}"].to_numpy(float), edges) for i in range(1, 5)])
    if "battery_v" in d and np.isfinite(d["battery_v"]).any():
        vb = d["battery_v"].to_numpy(float)
        ok = np.isfinite(vb)
        vbat = np.interp(t, t_src[ok], vb[ok])
        has_battery = True
    else:
        vbat = np.full(t.size, battery_v)
        has_battery = False
    missing = [c for c in ("altitude_m", "roll_deg", "pitch_deg", "yaw_deg")
               if c not in d or not np.isfinite(d[c].to_numpy(float)).any()]
    if missing:
        raise ParameterError(f"log {name or log.meta.get('file', '')!r} does not log {', '.join(missing)}: "
                             "the window fit needs altitude and attitude")
    last_sample = last_sample_index(t_src, t)
    measured = {}
    for c in CHANNELS:
        if c in d:
            y = d[c].to_numpy(float)
            if c == "yaw_deg":
                ok = np.isfinite(y)
                y = np.full(y.size, np.nan)
                y[ok] = np.degrees(np.unwrap(np.radians(d[c].to_numpy(float)[ok])))
            # Causal: each grid time holds the last log sample at or before it (linear
            # interpolation would take in part of the next one, after the window's start).
            measured[c] = y[last_sample] if causal else np.interp(t, t_src, y)

    def filled(y):  # derivatives need a gap-free signal; the gaps stay NaN in ``measured``
        ok = np.isfinite(y)
        if ok.all():
            return y
        if causal:  # hold the last finite value: a gap is not filled from after it
            held = np.maximum.accumulate(np.where(ok, np.arange(y.size), 0))
            out = y[held]
            return np.where(np.isfinite(out), out, y[ok][0])  # (before the first finite value: on the ground)
        return np.interp(t, t[ok], y[ok])

    roll = np.radians(filled(measured["roll_deg"]))
    pitch = np.radians(filled(measured["pitch_deg"]))
    yaw = np.radians(filled(measured["yaw_deg"]))
    def derivative(a, causal_length_s=CAUSAL_DERIVATIVE_WINDOW_S):
        if causal:
            return trailing_derivative(a, samples(causal_length_s), dt)
        return savgol_filter(a, samples(DERIVATIVE_WINDOW_S), 3, deriv=1, delta=dt)

    dphi, dtheta, dpsi = (derivative(a) for a in (roll, pitch, yaw))
    # Euler rates to body rates (ZYX).
    p = dphi - dpsi * np.sin(pitch)
    q = dtheta * np.cos(roll) + dpsi * np.sin(roll) * np.cos(pitch)
    r = -dtheta * np.sin(roll) + dpsi * np.cos(roll) * np.cos(pitch)
    vz = derivative(filled(measured["altitude_m"]), CAUSAL_VZ_WINDOW_S)
    # In the air: any phase but on_ground, above the contact zone. Take-off and landing
    # climbs stay in: they hold the low-altitude data that ground effect needs.
    kinds = sample_kinds(log, 0.05)
    in_air = (kinds != ON_GROUND) & (d["altitude_m"].to_numpy(float) > MIN_FIT_ALTITUDE_M)
    # The AR.Drone re-references its angles at lift-off (a jump in one sample): keep
    # windows clear of any jump by a margin.
    for c in ("roll_deg", "pitch_deg", "yaw_deg"):
        y = d[c].to_numpy(float)
        jumps = np.flatnonzero(np.abs((np.diff(y) + 180.0) % 360.0 - 180.0) > ANGLE_JUMP_DEG)
        for j in jumps:
            in_air[np.abs(t_src - t_src[j]) < JUMP_MARGIN_S] = False
    airborne = np.interp(t, t_src, in_air.astype(float)) > 0.999
    if causal:  # the first samples have no full past for the trailing derivatives: no window there
        airborne[:max(samples(CAUSAL_DERIVATIVE_WINDOW_S), samples(CAUSAL_VZ_WINDOW_S)) - 1] = False
    return LogSeries(name or log.meta.get("source", "log"), dt, t, pwm, vbat, measured, roll, pitch, yaw,
                     np.column_stack([p, q, r]), vz, airborne, has_battery, causal)


def window_starts(series: LogSeries, horizon_s: float, stride_s: float | None = None) -> np.ndarray:
    """Indices of windows of ``horizon_s`` [s] lying wholly in airborne, finite data."""
    n = int(round(horizon_s / series.dt))
    stride = max(1, int(round((stride_s or horizon_s) / series.dt)))
    good = series.airborne.copy()
    for c in series.channels:
        good &= np.isfinite(series.measured[c])
    good &= np.isfinite(series.rates).all(axis=1)
    # A window is usable when every sample in it is good: a running minimum.
    bad_cum = np.concatenate([[0], np.cumsum(~good)])
    starts = np.arange(0, series.t.size - n - 1, stride)
    ok = bad_cum[starts + n + 1] - bad_cum[starts] == 0
    return starts[ok]


def measured_windows(s: LogSeries, starts: np.ndarray, n_steps: int) -> np.ndarray:
    """The log's channels aligned with :func:`predict_windows`' output (NaN where absent)."""
    idx = starts[:, None] + np.arange(1, n_steps + 1)[None, :]
    out = np.full((len(starts), n_steps, len(CHANNELS)), np.nan)
    for c_i, c in enumerate(CHANNELS):
        if c in s.channels:
            out[:, :, c_i] = s.measured[c][idx]
    return out
