"""The flight-log format v1: its columns, thresholds and rules, and the ``FlightLog`` container.

The format (``flightlog-format.md``): ``# key: value`` header lines, one line of column names,
one row per sample; SI units except angles [deg] and PWM [0-255]. Units and signs are
converted once, in the importers (:mod:`aerostat_uav.logs.importers`); everything downstream
reads native columns only. The reader and writer are :mod:`aerostat_uav.logs.reader`; what
they do with each kind of bad file is tabled there.

Extensions used by this package (header keys other readers keep and ignore):

- ``not_logged`` lists required columns (``altitude_m``, ``roll_deg``, ``pitch_deg``,
  ``yaw_deg``) the source did not record; they stay as empty fields, exempt from the
  finite-value rule. Time and PWM must always be logged.
- ``data_rows`` is written by ``write_log`` as the last header line: the number of data
  rows. It lets ``read_log`` tell a file cut off mid-write (the last line has no line
  end, or rows are missing) from a complete one; ``read_log`` does not return it in ``meta``.
- ``steady_hover_s`` ("start,end" [s]): a steady-hover window the source names (the TU Delft
  hover tests); :func:`aerostat_uav.logs.segments.steady_hover` averages over it.

A ``FlightLog`` is a plain container; the reader, the writer and the importers validate with
:func:`_check` here. This module imports nothing of the package but :mod:`aerostat_uav.io`.

Altitude unit rule. No AR.Drone 2.0 flight here goes near 50 m (the sonar reads to 6 m; the
SDK's ``control:altitude_max`` is 3 m by default, settable to 0.5-5 m or unlimited; every
measured log in ``flightdata`` stays below 1.4 m), so an altitude above :data:`ALTITUDE_LIMIT_M` (50 m) is
not taken as metres. It is read as a column written in millimetres, and divided by 1000
with a warning, when all three hold: (1) the column divided by 1000 stays below 50 m; (2) no
two consecutive samples, both at least 1 cm, differ by a factor between 300 and 3000 (a
switch of units inside the column); (3) the log holds no 1 s of flight at metre scale (mean
PWM above 120, the hover level, with an altitude of 0.1-50 m). Otherwise the log is refused,
naming the first sample above 50 m and which condition failed.
"""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..io import OutputExistsError

FORMAT = "aerostat-uav-log/1"
PWM_COLUMNS = ("pwm_1", "pwm_2", "pwm_3", "pwm_4")
ANGLE_COLUMNS = ("roll_deg", "pitch_deg", "yaw_deg")
REQUIRED_COLUMNS = ("t_s", *PWM_COLUMNS, "altitude_m", *ANGLE_COLUMNS)
#: The inertial sensors, where a log has them (IST navdata: both; TU Delft: accelerometer):
#: body rates [deg s⁻¹] and specific force [m s⁻²] in the drone's native body axes.
IMU_COLUMNS = ("gyro_x_dps", "gyro_y_dps", "gyro_z_dps", "acc_x_mps2", "acc_y_mps2", "acc_z_mps2")
ACCELEROMETER_COLUMNS = IMU_COLUMNS[3:]
OPTIONAL_COLUMNS = ("vx_mps", "vy_mps", "vz_mps", "battery_v", "x_m", "y_m", "altitude_ref_m",
                    "roll_ref_deg", "pitch_ref_deg", "yaw_rate_ref_dps", *IMU_COLUMNS)
#: Columns the importers add beyond the format's: checked like optional columns.
IMPORTER_COLUMNS = ("sat_motor_1", "sat_motor_2", "sat_motor_3", "sat_motor_4", "altitude_opti_m")
KNOWN_COLUMNS = REQUIRED_COLUMNS + OPTIONAL_COLUMNS + IMPORTER_COLUMNS
MAY_BE_NOT_LOGGED = ("altitude_m", *ANGLE_COLUMNS)
NUMERIC_KEYS = ("aerostat_volume_m3", "air_temperature_c", "air_pressure_pa", "gas_purity",
                "envelope_areal_density_kg_m2", "envelope_centre_above_cg_m", "payload_kg")
#: Allowed ranges of the numeric header keys (those of ``params``; air as on Earth's surface).
HEADER_RANGES = {"aerostat_volume_m3": (0.0, 100.0), "air_temperature_c": (-80.0, 60.0),
                 "air_pressure_pa": (1e4, 1.2e5), "gas_purity": (0.0, 1.0),
                 "envelope_areal_density_kg_m2": (0.0, 10.0),
                 "envelope_centre_above_cg_m": (-50.0, 50.0), "payload_kg": (-100.0, 100.0)}
DATA_ROWS_KEY = "data_rows"
PWM_MAX = 255.0
GAP_FACTOR = 5.0  # a step longer than 5 x the median step is a gap (reported, not refused)
# AR.Drone 2.0 PWM in every measured flight: 70-72 is the firmware's idle with the motors
# spinning on the ground, hover needs 150-190. 80 separates idle from a spin-up; 120 (about
# 0.7 x hover) is "enough thrust to fly" where no altitude is logged.
PWM_IDLE_MAX = 80.0
PWM_LIFT = 120.0
CLIMB_FRACTION = 0.8  # take-off ends / landing starts at 80 % of the flight's median altitude
MIN_RUN_S = 0.2       # sonar dropouts and bounces shorter than this do not start a new phase
SAT_FRACTION = 0.01   # PWM at 255 in more than 1 % of airborne samples: a saturated motor
ANGLE_JUMP_DEG = 5.0  # 5 deg in one 5 ms sample is 1000 deg/s: no airframe rate, a reset
ANGLE_JUMP_DPS = 1000.0
UINT32_WRAP_M = 1e5   # drone_z above 100 km is a uint32 wrap (2**32 mm = 4.29e6 m)
#: Altitude above which a value is not metres for this vehicle (module docstring). [m]
ALTITUDE_LIMIT_M = 50.0
MM_STEP_RATIO = (300.0, 3000.0)  # consecutive samples this many times apart: a unit switch
MM_STEP_FLOOR_M = 0.01           # ... when both are at least this far from 0 [m]
METRE_FLIGHT_S = 1.0             # this long at hover PWM and metre-scale altitude: metres [s]
#: One-sample altitude step no sensor makes: more than the sonar's whole 6 m range, faster
#: than 100 m/s (EXP_B's faulty sonar, the worst measured, steps 4 m). Refused. [m], [m s⁻¹]
ALTITUDE_STEP_M = 6.0
ALTITUDE_STEP_MPS = 100.0
#: One-sample altitude step ``check_log`` reports (a sonar glitch or a corrupted value;
#: the clean measured flights step at most 0.28 m). [m]
ALTITUDE_GLITCH_M = 1.0
TIME_LIMIT_S = 1e10   # |t_s| beyond this is no clock (Unix time is 1.7e9 s) [s]
DURATION_LIMIT_S = 86400.0  # a log spans at most a day [s]
#: Plausible ranges of the optional columns: (low, high, unit, the likely unit mistake).
PLAUSIBLE = {
    # AR.Drone 2.0: 5 m/s by default, 11 m/s at most (outdoor hull, firmware limit lifted).
    **{c: (-20.0, 20.0, "m/s", "mm/s in a m/s column?") for c in ("vx_mps", "vy_mps", "vz_mps")},
    "battery_v": (0.0, 30.0, "V", "mV in a V column?"),
    **{c: (-1e4, 1e4, "m", "mm in a m column?") for c in ("x_m", "y_m")},
    **{c: (-ALTITUDE_LIMIT_M, ALTITUDE_LIMIT_M, "m", "mm in a m column?")
       for c in ("altitude_ref_m", "altitude_opti_m")},
    **{c: (-180.0, 180.0, "deg", "mdeg or rad confusion?") for c in ("roll_ref_deg", "pitch_ref_deg")},
    "yaw_rate_ref_dps": (-3600.0, 3600.0, "deg/s", "mdeg/s in a deg/s column?"),
    **{f"sat_motor_{i}": (0.0, PWM_MAX, "PWM", "not a PWM value") for i in range(1, 5)},
    # Sanity limits, not sensor specifications: ten turns a second; 50 g.
    **{c: (-3600.0, 3600.0, "deg/s", "mdeg/s or rad/s confusion?") for c in IMU_COLUMNS[:3]},
    **{c: (-490.3325, 490.3325, "m/s²", "mg in a m/s² column?") for c in IMU_COLUMNS[3:]},
}
#: Text read as a missing value (besides the empty field).
NA_TOKENS = ("", "nan", "NaN", "NAN")
_NUMBER = re.compile(r"\s*\"?\s*[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf|infinity)\s*\"?\s*",
                     re.IGNORECASE)
_BOOL_FIELD = re.compile(rb"(?:^|,)[ \t\"]*(?:true|false)[ \t\"]*(?=,|$)", re.IGNORECASE | re.MULTILINE)
ON_GROUND, TAKEOFF, AIRBORNE, LANDING = "on_ground", "takeoff", "airborne", "landing"


class LogFormatError(ValueError):
    """A log or source file breaks a rule; the message names the rule, column and first row.

    The message is always one line: line breaks in what it quotes become spaces.
    """

    def __init__(self, message: str = ""):
        super().__init__(" ".join(part.strip() for part in str(message).splitlines()).strip())


class LogExistsError(OutputExistsError):
    """``write_log`` would replace an existing file without ``overwrite=True``.

    A ``FileExistsError`` and (as every user mistake the CLI reports in one line) a
    ``ValueError``, through :class:`aerostat_uav.io.OutputExistsError`.
    """


class LogWarning(UserWarning):
    """Something about a log a user should know that does not make it invalid: time gaps,
    and every repair the reader made (dropped rows, a unit converted)."""


def _not_logged(meta: dict[str, str]) -> tuple[str, ...]:
    return tuple(c.strip() for c in meta.get("not_logged", "").split(",") if c.strip())


@dataclass(eq=False)  # DataFrames do not compare to one bool
class FlightLog:
    """A flight log in the native format.

    Parameters
    ----------
    data : pandas.DataFrame
        One row per sample: ``t_s`` [s], ``pwm_1..4`` [0-255], ``altitude_m`` [m],
        ``roll_deg``, ``pitch_deg``, ``yaw_deg`` [deg], optional and unknown columns.
    meta : dict of str to str
        Header keys and values, ``format`` included.
    notes : list of str
        What the reader or importer noticed: time gaps, dropped rows, repairs.
    """

    data: pd.DataFrame
    meta: dict[str, str]
    notes: list[str] = field(default_factory=list)

    @property
    def t(self) -> np.ndarray:
        """Sample times. [s]"""
        return self.data["t_s"].to_numpy(float)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample. [s]"""
        t = self.t
        return float(t[-1] - t[0]) if t.size else 0.0

    @property
    def aerostat_volume_m3(self) -> float:
        """Envelope volume, 0 without aerostat. [m³]"""
        return float(self.meta.get("aerostat_volume_m3") or 0.0)

    @property
    def vehicle(self) -> str:
        """Name of the vehicle preset, '' when the header has none."""
        return self.meta.get("vehicle", "")

    @property
    def not_logged(self) -> tuple[str, ...]:
        """Required columns the source did not record (header key ``not_logged``)."""
        return _not_logged(self.meta)

    @property
    def mean_pwm(self) -> np.ndarray:
        """Mean of the four motor commands per sample. [0-255]"""
        return self.data[list(PWM_COLUMNS)].to_numpy(float).mean(axis=1)


# ------------------------------------------------------------------ validation
def _where(i: int, lines=None) -> str:
    """'data row i+1 (line L)': ``lines`` is the file line of data row 1, or one per row."""
    if lines is None:
        return f"data row {i + 1}"
    line = int(lines[i]) if isinstance(lines, np.ndarray) else int(lines) + i
    return f"data row {i + 1} (line {line})"


def _short(text, n: int = 40) -> str:
    text = str(text)
    return repr(text if len(text) <= n else text[:n] + "…")


def _check_meta(meta: dict[str, str]) -> None:
    if meta.get("format") != FORMAT:
        raise LogFormatError(f"rule 'format header': format is {_short(meta.get('format'))}, "
                             f"expected {FORMAT!r}")
    for key in NUMERIC_KEYS:
        if key not in meta:
            continue
        try:
            value = float(meta[key])
        except (TypeError, ValueError):
            raise LogFormatError(f"rule 'numeric header value': {key} is {_short(meta[key])}, "
                                 "not a number") from None
        lo, hi = HEADER_RANGES[key]
        if not lo <= value <= hi:  # NaN fails too
            raise LogFormatError(f"rule 'numeric header value': {key} is {_short(meta[key])}, "
                                 f"allowed {lo:g} to {hi:g}")
    if meta.get("lifting_gas", "helium") not in ("helium", "hydrogen"):
        raise LogFormatError(f"rule 'lifting_gas': {_short(meta['lifting_gas'])} is neither "
                             "'helium' nor 'hydrogen'")
    for col in _not_logged(meta):
        if col not in MAY_BE_NOT_LOGGED:
            raise LogFormatError(f"rule 'not_logged': column '{col}' must be logged (only "
                                 f"{', '.join(MAY_BE_NOT_LOGGED)} may be declared not logged)")


def _bad_numbers(values: pd.Series) -> np.ndarray:
    """Cells of a text column that are neither a number nor a missing value."""
    text = values.fillna("").astype(str)
    ok = text.str.fullmatch(_NUMBER.pattern, case=False) | text.str.strip().isin(NA_TOKENS)
    return ~ok.to_numpy(bool)


def _numeric(df: pd.DataFrame, lines=None) -> pd.DataFrame:
    """Known columns must hold numbers (empty = NaN); unknown ones are converted if they can.

    The frame is copied only when a column needs converting.
    """
    out = df
    for col in df.columns:
        s = df[col]
        if pd.api.types.is_bool_dtype(s) and col in KNOWN_COLUMNS:
            raise LogFormatError(f"rule 'numeric values': column '{col}' holds True/False, "
                                 "not numbers")
        if pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s):
            continue
        bad = _bad_numbers(s)
        if not bad.any():
            num = pd.to_numeric(s.where(s.notna(), None).astype(str).str.strip().str.strip('"')
                                .replace(dict.fromkeys(NA_TOKENS, None)), errors="coerce")
            if out is df:
                out = df.copy()
            out[col] = num.astype(float)
        elif col in KNOWN_COLUMNS:
            i = int(np.argmax(bad))
            raise LogFormatError(f"rule 'numeric values': column '{col}', {_where(i, lines)}: "
                                 f"{_short(s.iloc[i])} is not a number")
    return out


def _check_time(t: np.ndarray, lines=None) -> None:
    bad = ~(np.diff(t) > 0)
    if bad.any():
        i = int(np.argmax(bad)) + 1
        what = "repeats" if t[i] == t[i - 1] else "goes back from"
        raise LogFormatError(f"rule 'strictly increasing time': column 't_s', "
                             f"{_where(i, lines)}: {t[i]:.9g} s {what} {t[i - 1]:.9g} s")


def _gap_note(t: np.ndarray) -> str | None:
    dt = np.diff(t)
    step = float(np.median(dt)) if dt.size > 1 else np.inf
    gaps = dt > GAP_FACTOR * step
    if not gaps.any():
        return None
    i = int(np.argmax(np.where(gaps, dt, 0)))
    return (f"time gaps: {int(gaps.sum())} step(s) longer than {GAP_FACTOR:g} x the median "
            f"step {step:.4g} s; the largest is {dt[i]:.3g} s after t = {t[i]:.3f} s")


def _drop_duplicate_rows(df: pd.DataFrame, lines, repair: bool):
    """Drop rows that repeat the previous row exactly (time and every value)."""
    t = df["t_s"].to_numpy(float)
    cand = np.flatnonzero(np.diff(t) == 0) + 1
    if cand.size == 0:
        return df, lines, None
    a = df.iloc[cand].reset_index(drop=True)
    b = df.iloc[cand - 1].reset_index(drop=True)
    same = ((a == b) | (a.isna() & b.isna())).all(axis=1).to_numpy(bool)
    dup = cand[same]
    if dup.size == 0:
        return df, lines, None
    if not repair:
        raise LogFormatError(f"rule 'strictly increasing time': column 't_s', {_where(int(dup[0]), lines)}: "
                             f"the row repeats the previous one (t = {t[dup[0]]:.9g} s)")
    keep = np.ones(len(df), bool)
    keep[dup] = False
    where = _where(int(dup[0]), lines)
    if isinstance(lines, np.ndarray):
        lines = lines[keep]
    elif lines is not None:
        lines = int(lines) + np.flatnonzero(keep)
    note = (f"dropped {dup.size} row(s) that repeat the previous row exactly (duplicated "
            f"samples), the first at {where}, t = {t[dup[0]]:.9g} s")
    return df[keep].reset_index(drop=True), lines, note


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index ranges [a, b) where ``mask`` is True."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return list(zip(edges[::2], edges[1::2]))


def _altitude_unit(df: pd.DataFrame, lines, repair: bool):
    """Apply the altitude unit rule (module docstring); return the frame and a note."""
    alt = df["altitude_m"].to_numpy(float)
    with np.errstate(invalid="ignore"):
        over = np.abs(alt) > ALTITUDE_LIMIT_M
    if not over.any():
        return df, None
    i = int(np.argmax(over))
    first = f"column 'altitude_m', {_where(i, lines)}: {alt[i]:.6g} m is above {ALTITUDE_LIMIT_M:g} m"
    top = float(np.nanmax(np.abs(alt)))
    reason = None
    if top > ALTITUDE_LIMIT_M * 1000.0:
        reason = f"its largest value {top:.3g} exceeds {ALTITUDE_LIMIT_M * 1000:g}, so it is not millimetres either"
    if reason is None:
        a, b = np.abs(alt[:-1]), np.abs(alt[1:])
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.maximum(a, b) / np.minimum(a, b)
            step = (np.minimum(a, b) >= MM_STEP_FLOOR_M) & (ratio >= MM_STEP_RATIO[0]) & (ratio <= MM_STEP_RATIO[1])
        if step.any():
            k = int(np.argmax(step))
            reason = (f"it steps by a factor {ratio[k]:.0f} from {alt[k]:.6g} to {alt[k + 1]:.6g} at "
                      f"{_where(k + 1, lines)}: millimetres among metres")
    if reason is None:
        pm = df[list(PWM_COLUMNS)].to_numpy(float).mean(axis=1)
        with np.errstate(invalid="ignore"):
            metre = (pm > PWM_LIFT) & (np.abs(alt) >= 0.1) & (np.abs(alt) <= ALTITUDE_LIMIT_M)
        t = df["t_s"].to_numpy(float)
        for a0, b0 in _runs(metre):
            if t[b0 - 1] - t[a0] >= METRE_FLIGHT_S:
                reason = (f"it also holds {t[b0 - 1] - t[a0]:.1f} s of flight at metre scale from "
                          f"t = {t[a0]:.3f} s (mean PWM above {PWM_LIFT:g}, altitude {alt[a0]:.3g} m): "
                          "millimetres among metres")
                break
    if reason is not None:
        raise LogFormatError(f"rule 'altitude unit': {first} (not plausible for an AR.Drone 2.0) and "
                             f"the column cannot be read as millimetres: {reason}")
    if not repair:
        raise LogFormatError(f"rule 'altitude unit': {first}; the column looks like millimetres "
                             f"(largest {top:.6g}): divide it by 1000")
    out = df.copy()
    out["altitude_m"] = alt / 1000.0
    return out, (f"altitude_m read as millimetres and divided by 1000: it reaches {top:.6g} "
                 f"(above {ALTITUDE_LIMIT_M:g} m, first at {_where(i, lines)}), with no unit switch "
                 "inside the column and no flight at metre scale")


def _check(df: pd.DataFrame, meta: dict[str, str], lines=None, *,
           repair: bool = False) -> tuple[pd.DataFrame, list[str]]:
    """Apply every rule of the format; return the numeric frame and the notes.

    ``lines``: the file line of data row 1, or an array with one per row (messages).
    ``repair``: drop exact duplicate rows and convert a millimetre altitude column (each
    noted); without it (``write_log``) they are refused.
    """
    if len(df) == 0:
        raise LogFormatError("rule 'data rows': the log has no data rows")
    for col in REQUIRED_COLUMNS:
        if col not in df.columns:
            raise LogFormatError(f"rule 'required columns': column '{col}' is missing")
    if len(set(df.columns)) != len(df.columns):
        dup = next(c for k, c in enumerate(df.columns) if c in list(df.columns)[:k])
        raise LogFormatError(f"rule 'column header': column '{dup}' appears twice")
    _check_meta(meta)
    df = _numeric(df, lines)
    notes: list[str] = []
    not_logged = _not_logged(meta)
    for col in REQUIRED_COLUMNS:
        bad = ~np.isfinite(df[col].to_numpy(float))
        if col not in not_logged and bad.any():
            i = int(np.argmax(bad))
            raise LogFormatError(f"rule 'finite required values': column '{col}', "
                                 f"{_where(i, lines)}: {'empty' if np.isnan(df[col].iloc[i]) else df[col].iloc[i]}"
                                 " (must be a finite number)")
    for col in df.columns:
        if col in KNOWN_COLUMNS:
            v = df[col].to_numpy(float)
            bad = np.isinf(v)
            if bad.any():
                i = int(np.argmax(bad))
                raise LogFormatError(f"rule 'finite values': column '{col}', {_where(i, lines)}: "
                                     f"{v[i]} (a value is a finite number or empty)")
    t = df["t_s"].to_numpy(float)
    if np.abs(t).max() > TIME_LIMIT_S:
        i = int(np.argmax(np.abs(t) > TIME_LIMIT_S))
        raise LogFormatError(f"rule 'plausible time': column 't_s', {_where(i, lines)}: {t[i]:.6g} s is "
                             f"beyond ±{TIME_LIMIT_S:g} s")
    df, lines, note = _drop_duplicate_rows(df, lines, repair)
    notes += [note] if note else []
    t = df["t_s"].to_numpy(float)
    _check_time(t, lines)
    if t[-1] - t[0] > DURATION_LIMIT_S:
        i = int(np.argmax(t - t[0] > DURATION_LIMIT_S))
        raise LogFormatError(f"rule 'plausible time': column 't_s', {_where(i, lines)}: {t[i]:.6g} s is "
                             f"more than {DURATION_LIMIT_S:g} s (a day) after the first sample ({t[0]:.6g} s)")
    for cols, lo, hi, rule in ((PWM_COLUMNS, 0.0, PWM_MAX, "PWM within 0-255"),
                               (ANGLE_COLUMNS, -180.0, 180.0, "angles wrap at ±180 deg")):
        for col in cols:
            v = df[col].to_numpy(float)
            bad = (v < lo) | (v > hi)
            if bad.any():
                i = int(np.argmax(bad))
                raise LogFormatError(f"rule '{rule}': column '{col}', {_where(i, lines)}: "
                                     f"{v[i]:g}")
    df, note = _altitude_unit(df, lines, repair)
    notes += [note] if note else []
    alt = df["altitude_m"].to_numpy(float)
    if alt.size > 1:
        step = np.abs(np.diff(alt))
        with np.errstate(invalid="ignore", divide="ignore"):
            bad = (step > ALTITUDE_STEP_M) & (step / np.diff(t) > ALTITUDE_STEP_MPS)
        if bad.any():
            k = int(np.argmax(bad))
            raise LogFormatError(f"rule 'plausible altitude': column 'altitude_m', {_where(k + 1, lines)}: "
                                 f"{alt[k + 1]:.6g} m after {alt[k]:.6g} m {t[k + 1] - t[k]:.3g} s earlier "
                                 f"(a step over {ALTITUDE_STEP_M:g} m at over {ALTITUDE_STEP_MPS:g} m/s: "
                                 "a corrupted value or mm among metres)")
    for col, (lo, hi, unit, hint) in PLAUSIBLE.items():
        if col in df.columns:
            v = df[col].to_numpy(float)
            bad = (v < lo) | (v > hi)
            if bad.any():
                i = int(np.argmax(bad))
                raise LogFormatError(f"rule 'plausible values': column '{col}', {_where(i, lines)}: "
                                     f"{v[i]:.6g} {unit} is outside {lo:g} to {hi:g} {unit} ({hint})")
    note = _gap_note(t)
    return df, notes + ([note] if note else [])


def _finish(df: pd.DataFrame, meta: dict[str, str], notes: list[str], lines=None) -> FlightLog:
    """Validate an imported frame like a read one, warn about repairs and gaps, wrap it.

    ``lines``: the source file's line of the frame's first row, or one per row (messages).
    """
    df, more = _check(df, meta, lines, repair=True)
    for note in more:
        warnings.warn(note, LogWarning, stacklevel=3)
    return FlightLog(df, meta, notes + more)
