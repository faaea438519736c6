"""Validate the model against the measured AR.Drone 2.0 flights and write docs/validation.md.

Run:  cd /work/main && PYTHONPATH=. python scripts/validate_real_flights.py

Reads the real flights in ../shared/flightdata (never copied into the repository): IST
EXP_A, EXP_B, EXP_C; TU Delft exp2020-07-24_3 (navdata + OptiTrack), hover_batA1,
hover_batP1; and the thrust stand and pendulum inertia of ardrone2_bench. It

1. checks every flight (``logs.check_log``) and says which can be fitted;
2. fits the two-stage baseline (``fitting.fit``, horizon 0.5 s) on EXP_C and on the TUD
   flight, from the presets ``ardrone2_measured`` (pendulum inertia) and ``ardrone2`` (CAD);
3. scores preset, fitted and a hold-last-value reference at one sample, 0.5 s and 1 s on
   both flights (cross-validation: fit on one, score on the other); then the skill against
   hold at 0.1, 0.25, 0.5 and 1 s held out, before and after each effect (§3a, §3b);
4. compares the fitted PWM-to-thrust curve with the thrust stand, and the model's hover
   PWM with the hover tests that log no attitude;
5. compares the fitted inertia with the pendulum and CAD values;
6. runs ``diagnosis.diagnose`` on every usable flight and applies each diagnosed vehicle
   to the other flight.

Fit on the centred series, score on the causal one: every fit and the diagnosis use
``fitting.prepare``'s centred rates and vertical speed (identification); every score uses
``prepare(..., causal=True)``, whose rates and vertical speed at a window's start come from the
log up to that start only, so that no forecast is flattered by a look-ahead.

The computing is ``aerostat_uav.realflights.run`` (each step a package function a test can
call); this script renders the page and the figures. It overwrites docs/validation.md and
docs/figures/validation-*.png, nothing else. Every number on that page comes from one run
of it. It prints the time of each step.
"""

from __future__ import annotations

import math
import platform
import subprocess
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import scipy  # noqa: E402

from aerostat_uav import diagnosis, guardrails, fitting, presets, realflights  # noqa: E402
from aerostat_uav.fitting import series as fs  # noqa: E402
from aerostat_uav.io import write_text_atomic  # noqa: E402
from _data import flightdata_dir  # noqa: E402
import _attitude_page  # noqa: E402

DATA = flightdata_dir("ardrone2_ist", "ardrone2_tud", "ardrone2_bench")
OUT = ROOT / "docs" / "validation.md"
FIG_DIR = ROOT / "docs" / "figures"
COMMAND = "cd /work/main && PYTHONPATH=. python scripts/validate_real_flights.py"
HORIZON = 0.5  # fit and diagnosis horizon [s]
RATE = 100.0  # resampling rate of prepare() and diagnose() [Hz]
UNITS = {"altitude_m": "m", "roll_deg": "deg", "pitch_deg": "deg", "yaw_deg": "deg", "vx_mps": "m/s",
         "vy_mps": "m/s"}
MOMENTS = realflights.MOMENTS

TIMES: list[tuple[str, float]] = []


class step:
    """Time a major step: prints its duration and records it for the page."""

    def __init__(self, name):
        self.name = name

    def __enter__(self):
        print(f"[{time.strftime('%H:%M:%S')}] {self.name} ...", flush=True)
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        dt = time.perf_counter() - self.t0
        TIMES.append((self.name, dt))
        print(f"    {self.name}: {dt:.1f} s", flush=True)


# ------------------------------------------------------------------ formatting
def g(x, n=3) -> str:
    """``x`` to ``n`` significant digits; 'n/a' for NaN or None."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    x = float(x)
    if x == 0:
        return "0"
    if abs(x) >= 10 ** n or abs(x) < 1e-3:
        return f"{x:.{n - 1}e}"
    return f"{x:.{max(0, n - 1 - int(math.floor(math.log10(abs(x)))))}f}"


def pm(v, se, n=3) -> str:
    return f"{g(v, n)} ± {g(se, 2)}"


def table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def provenance() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "aerostat_uav"], cwd=ROOT, capture_output=True,
                               text=True, check=True).stdout.split("\n")
        dirty = [line[3:] for line in dirty if line.strip()]
    except (OSError, subprocess.CalledProcessError):
        return "package version unknown (no git)"
    tail = f", with uncommitted changes in {', '.join(dirty)}" if dirty else ""
    return f"package at git {head}{tail}"


def at_bound(name, value):
    """'lower', 'upper' or '' (``fitting.bound_hit``)."""
    hit = fitting.bound_hit(name, value)
    return hit[0] if hit else ""


def context(R, t_start) -> dict:
    """The names the page's sections read: ``realflights.run``'s results and aliases of them."""
    th = R["thrust"]
    scores, fit_keys, other = R["scores"], R["fit_keys"], R["other"]
    pend = np.array(presets.MEASURED_INERTIA_KG_M2)

    def x_pend(veh):
        return float(np.mean(np.array(veh.airframe.inertia_kg_m2) / pend))

    def rm(k, h, m, c):
        return scores[(k, h, m)]["channels"][c]["rmse"]

    fitname = {k: f"fit on {k}" for k in fit_keys}
    ctx = dict(R)
    ctx.update(
        cad=np.array(presets.CAD_INERTIA_KG_M2), pend=pend, x_pend=x_pend, rm=rm, fitname=fitname,
        total=time.perf_counter() - t_start, p_pct=th["p_pct"], pwm_stand=th["pwm"], st_mean=th["mean"],
        runs=th["runs"], thrust_cols=th["curves"], agree=th["agree"], stand_hover_pct=th["hover_pct"],
        hover_rows=[(k, *h["window"], h["per_motor"], h["mean"], h["std"], h["trend_per_10s"], h["altitude_m"])
                    for k, h in R["hover"].items()],
        ub=fitting.PARAMETERS["inertia_scale"].upper,
        diag_x={k: x_pend(R["diags"][k].vehicle) for k in fit_keys},
        best_alt={k: rm(k, 0.5, fitname[k], "altitude_m") for k in fit_keys},
        xval_alt={k: rm(other[k], 0.5, fitname[k], "altitude_m") for k in fit_keys},
        beats={(k, h): [c for c in R["series"][k].channels if rm(k, h, fitname[k], c) < rm(k, h, "hold", c)]
               for k in fit_keys for h in (0.5, 1.0)})
    return ctx


# ------------------------------------------------------------------ the page
def _read_from(flights) -> str:
    """Where each flight was found (the search order of aerostat_uav.logs.datapaths)."""
    parts = []
    for label, log, _, err in flights.values():
        where = log.meta.get("read_from", "?").split(":", 1)[0] if log is not None else "not found"
        parts.append(f"{label}: {where}")
    return "; ".join(parts)


def render_intro(L, *, total, flights, **_):
    """Title and provenance."""
    L += [
        "# Validation against measured flights",
        "",
        f"Made by `{COMMAND}` (do not edit by hand: run it again). **Every number on this page comes from "
        f"that one run**; {provenance()}; Python {platform.python_version()}, numpy {np.__version__}, "
        f"scipy {scipy.__version__}, pandas {pd.__version__}. The flights are found in the one search order of "
        "`aerostat_uav.logs.datapaths` — the repository's `flightdata/` (the TU Delft flights, Apache-2.0), the "
        "folder `aerostat-sim fetch` fills from the authors' originals, then `../shared/flightdata` — and were "
        f"read from: {_read_from(flights)}. Run time {total:.0f} s (steps at the end).",
        "",
        "None of these flights carries an aerostat: they validate the quadrotor part of the model only. EXP_C "
        "(IST, Lisbon) and exp2020-07-24_3 (TU Delft) are different AR.Drone 2.0 airframes, hulls and batteries "
        "flown by different groups; the TUD flight logs no battery voltage. Both are closed-loop flights: the "
        "firmware's 200 Hz controllers made the PWM, and the model replays it open loop over short windows, each "
        "started from the log's state (`fitting` module docstring).",
        "",
        "**Fit on the centred series, score on the causal one.** Every fit (§2, §3a, §3b, §5) and the diagnosis "
        "(§6) run on `fitting.prepare`'s body rates and vertical speed from a centred Savitzky–Golay filter "
        f"({fs.DERIVATIVE_WINDOW_S:g} s), which sees half of it past each sample: right for identification. Every score on this page — RMSE, "
        "fit % and skill against hold, §3 to §7 — runs on `fitting.prepare(..., causal=True)`: the rates and "
        f"vertical speed at a window's start are the slope of a least-squares parabola through the "
        f"{fs.CAUSAL_DERIVATIVE_WINDOW_S:g} s *before* it (that length chosen by the fit flights' in-sample skill, "
        "`scripts/causal_window_study.py`), so a window starts from what was known at its start, as a forecast scored against holding the last "
        "value must (the centred rates would flatter the model, most at 0.1 and 0.25 s). The two series share "
        "the grid, the measured channels and the airborne samples, hence the windows; hold is the same under "
        "both. (The resampling to 100 Hz interpolates linearly between the logged samples around each grid "
        "point: IST EXP_C is logged at 200 Hz on the grid; the TUD navdata is irregular, and a grid value there "
        "may take a fraction of the next logged sample, a few ms ahead.) The standard errors' within-window "
        "correlations (§2) are those of the fit's own residual, on the centred series.",
        "",
    ]


def render_flights(L, *, airborne_s, findings, flights, hover_prepare, noise_floor, usable, **_):
    """§1: the flights and what check_log says."""
    L += ["## 1. The flights and what `check_log` says", ""]
    rows = []
    for k, (label, lg, warns, err) in flights.items():
        if lg is None:
            rows.append((label, "-", "-", f"import failed: {err}", "no"))
            continue
        air = airborne_s[k]
        f = "; ".join(findings[k]) or "none"
        if lg.not_logged:
            verdict = "no: no attitude; hover PWM only (§4)"
        elif usable[k]:
            verdict = "**yes**"
        elif any("no airborne" in x for x in findings[k]):
            verdict = "no: on the ground; noise floor only"
        else:
            verdict = "**refused** (rule of `aerostat-sim fit`)"
        rows.append((label, f"{lg.duration_s:.1f}", f"{air:.1f}", f.replace("|", "/"), verdict))
    L += table(("flight", "length [s]", "airborne [s]", "check_log findings", "usable for fitting"), rows)
    noise = noise_floor
    still = [c for c, v in noise.items() if v == 0]
    L += ["", "The library's `fit`, `score` and `diagnose` do not refuse a log themselves; `aerostat-sim fit` "
          "refuses one whose findings say a motor is saturated, nothing is airborne or the altitude is negative, "
          "and this script applies the same rule. EXP_A (motors off) gives the noise floor: the standard deviation "
          "of one-sample (5 ms) differences is "
          + ", ".join(f"{c} {g(v, 2)} {UNITS[c]}" for c, v in noise.items() if v > 0)
          + (f"; {', '.join(still)} never change on the ground." if still else "."), "",
          f"The hover tests log the four PWMs (batA1 also the sonar altitude) but no attitude and no voltage: "
          f"{hover_prepare}, so they cannot be fitted, scored or diagnosed. What they can check is the steady-hover "
          "PWM in the window their header gives, against the model's hover PWM with the fitted thrust gain (§4).", ""]

    # ---------------------------------------------------------- 2 baseline fit


def render_baseline(L, *, fit_keys, fit_volt, fits, lag_in, n_windows, names, nominal_only, v_c, v_nom, **_):
    """§2: the baseline fit."""
    L += ["## 2. Baseline fit", "",
          f"`fitting.fit(series, preset, None, horizon_s={HORIZON})`: the two stages of `BASELINE_STAGES` (thrust "
          "gain, rotor time constant, vertical drag on altitude; then inertia scale and horizontal drag on attitude "
          "and horizontal velocity), soft-L1 least squares on 0.5 s windows every 0.25 s, residuals divided by "
          "`CHANNEL_SCALES`, all effects off, preset `ardrone2_measured` (0.458 kg, pendulum inertia).", ""]
    rows = []
    for p in fits[fit_keys[0]].values:
        spec = fitting.PARAMETERS[p]
        cells = [f"`{p}` [{spec.unit}]", f"{g(spec.lower)} to {g(spec.upper)}"]
        for k in fit_keys:
            val, se = fits[k].values[p], fits[k].stderr[p]
            b = at_bound(p, val)
            cells.append(pm(val, se) + (f" **at {b} bound**" if b else ""))
        rows.append(cells)
    L += table(("parameter", "bounds", *(f"fit on {names[k]}" for k in fit_keys)), rows)
    n_win = n_windows
    bounded = sorted({p for k in fit_keys for p, v in fits[k].values.items() if at_bound(p, v)})
    L += ["", f"Windows: {', '.join(f'{names[k]} {n_win[k]}' for k in fit_keys)}; both fits converged "
          f"({'; '.join(f'{names[k]}: ' + ('yes' if fits[k].success else 'no') for k in fit_keys)}). At a bound on "
          f"at least one flight: {', '.join(bounded) or 'none'} — the data push them past their range, the fit's "
          "own sign of a missing effect.", "",
          "The standard errors are `s²(JᵀJ)⁻¹` and **optimistic**: they count every sample of every window as an "
          "independent error, but within a window the error is a drift (correlation of consecutive samples' errors "
          "in the EXP_C fit's windows: " + ", ".join(f"{c} {lag_in[c]:.3f}" for c in fitting.CHANNELS)
          + ") and neighbouring windows err alike (lag-1 in §6). Read them as lower bounds, by a factor of several.",
          ""]
    if nominal_only:
        L += [f"The baseline drives the plant at the vehicle's nominal {v_nom:g} V whatever the log says: "
              "`fitting.input_voltage` uses the logged voltage only when the `battery_voltage` effect is on. EXP_C "
              f"flew at {v_c:.2f} V on average (airborne), so its thrust gain is relative to {v_nom:g} V; refitted "
              "with the logged voltage (`battery_voltage_gain` = 1) the thrust stage gives `thrust_scale` = "
              f"{pm(fit_volt.values['thrust_scale'], fit_volt.stderr['thrust_scale'])} instead of "
              f"{g(fits['EXP_C'].values['thrust_scale'])}. Either way the gain also stands for the mass, which the "
              "fit cannot tell from thrust (0.458 kg assumed; the hull and pack of these airframes are unknown).", ""]

    # ---------------------------------------------------------- 3 errors


def render_errors(L, *, fit_keys, fitname, horizons, names, other, rm, scores, series, **_):
    """§3: prediction error, preset vs fitted vs hold."""
    L += ["## 3. Prediction error: preset vs fitted, own flight and held-out flight", "",
          "`fitting.score(vehicle, series, horizon)` on the causal series, windows every max(horizon, 0.25 s). "
          "Cells: RMSE [unit] / "
          "fit % (`100·(1 − ‖y − ŷ‖/‖y − ȳ‖)`: 100 perfect, 0 no better than the mean). *hold* predicts that every "
          "channel keeps its value at the window start (no model): a model earns its keep where it beats it. A fit "
          "scored on the other flight is the cross-validation; *(in-sample)* marks a fit on its own flight.", ""]
    cols = ["hold", "preset", *fitname.values()]
    for k in fit_keys:
        L += [f"**Scored on {names[k]}**", ""]
        head = ["channel [unit]", "horizon"] + [c + (" (in-sample)" if c == fitname[k] else "") for c in cols]
        rows = []
        for h in horizons[k]:
            for c in series[k].channels:
                cells = [f"{c} [{UNITS[c]}]", "1 sample" if h == series[k].dt else f"{h:g} s"]
                for m in cols:
                    mm = scores[(k, h, m)]["channels"][c]
                    cells.append(f"{g(mm['rmse'])} / {mm['fit_pct']:.0f}")
                rows.append(cells)
        L += table(head, rows) + [""]
    dt1 = {k: series[k].dt for k in fit_keys}
    one_beats = {k: [c for c in series[k].channels if rm(k, dt1[k], fitname[k], c) < rm(k, dt1[k], "hold", c)]
                 for k in fit_keys}
    beats = {(k, h): [c for c in series[k].channels if rm(k, h, fitname[k], c) < rm(k, h, "hold", c)]
             for k in fit_keys for h in (0.5, 1.0)}
    xbeats = {k: [c for c in series[k].channels if rm(k, 0.5, fitname[other[k]], c) < rm(k, 0.5, "hold", c)]
              for k in fit_keys}
    xratio = {k: rm(k, 0.5, fitname[other[k]], "altitude_m") / rm(k, 0.5, fitname[k], "altitude_m")
              for k in fit_keys}
    att_worse = all(rm(k, h, m, c) > rm(k, h, "hold", c) for k in fit_keys for h in (0.5, 1.0)
                    for m in fitname.values() for c in ("roll_deg", "pitch_deg"))
    L += ["Reading. At one sample the fitted model beats hold in "
          + "; ".join(f"{names[k]}: {', '.join(one_beats[k]) or 'no channel'}" for k in fit_keys)
          + " (it starts from the logged rates, derived from the log before the window), but every fit % is above "
          "90 there: the log is smooth at 100 Hz. "
          "The preset (pendulum inertia, nothing fitted) diverges in attitude within 0.5 s (roll RMSE "
          + ", ".join(f"{g(rm(k, 0.5, 'preset', 'roll_deg'))} deg on {names[k]}" for k in fit_keys)
          + "); the baseline fit cuts that several-fold. At 0.5 s the in-sample fit beats hold only in "
          + "; ".join(f"{names[k]}: {', '.join(beats[(k, 0.5)]) or 'no channel'}" for k in fit_keys)
          + "; the held-out fit in " + "; ".join(f"{names[k]}: {', '.join(xbeats[k]) or 'no channel'}"
                                                for k in fit_keys) + ". "
          + ("Roll and pitch are predicted worse than by holding them, at 0.5 s and 1 s, on both flights, in- and "
             "out-of-sample. " if att_worse else "")
          + "Cross-validation costs little in attitude (the two fits are alike there) but multiplies the altitude "
          f"error by {min(xratio.values()):.1f}-{max(xratio.values()):.1f} (0.5 s altitude RMSE on EXP_C {g(rm('EXP_C', 0.5, fitname['EXP_C'], 'altitude_m'))} m in-sample, "
          f"{g(rm('EXP_C', 0.5, fitname['TUD'], 'altitude_m'))} m from the TUD fit; on TUD "
          f"{g(rm('TUD', 0.5, fitname['TUD'], 'altitude_m'))} m vs {g(rm('TUD', 0.5, fitname['EXP_C'], 'altitude_m'))}"
          " m): the thrust gain is a property of the airframe, its pack and the voltage.", ""]

    # ---------------------------------------------------------- 4 thrust


#: The issue's targets: (channel, horizon [s]) whose held-out skill must be positive.
SKILL_TARGETS = (("altitude_m", 0.5), ("altitude_m", 1.0), ("roll_deg", 0.25), ("roll_deg", 0.5),
                 ("pitch_deg", 0.25), ("pitch_deg", 0.5))


def render_skill(L, *, skill, names, fit_keys, other, **_):
    """Skill against hold, fitted on one flight and scored on the other, before and after each effect."""
    rows = skill["rows"]
    cell = {(r["fitted_on"], r["model"], r["channel"], round(r["horizon_s"], 3)): r["skill"] for r in rows}
    models = list(dict.fromkeys(r["model"] for r in rows))
    horizons = sorted({round(r["horizon_s"], 3) for r in rows})
    L += ["## 3a. Skill against holding the last value, on the flight the fit did not see", "",
          "`skill.skill_study` (`aerostat_uav/skill.py`): the baseline fitted on one flight, then each effect "
          "refitted there with its baseline stage (on the centred series), all scored on the *other* flight's causal "
          "series with "
          "`fitting.score(..., reference=\"hold\")`: skill = 1 − RMSE/RMSE_hold over the same windows (1 perfect, "
          "0 no better than holding the last value, negative worse). *as carried*: every fitted value taken over; "
          "*hover trim*: the thrust gain and rotor asymmetry (cg moments dropped) read from the scored flight's "
          "mean airborne PWM alone (`skill.hover_trim`: the rotors carry the weight and make no moment; no "
          "window fit, no dynamics) — the trim any new airframe and pack bring with them. Targets (issue 10) in "
          "bold: altitude at 0.5 and 1 s, roll and pitch at 0.25 and 0.5 s.", ""]
    head = [f"{'**' if (c, h) in SKILL_TARGETS else ''}{c.split('_')[0]} {h:g} s{'**' if (c, h) in SKILL_TARGETS else ''}"
            for c in ("altitude_m", "roll_deg", "pitch_deg") for h in horizons]
    for k in fit_keys:
        o = other[k]
        L += [f"**Fitted on {names[k]}, scored on {names[o]}**", ""]
        body = []
        for m in models:
            body.append([m] + [f"{cell.get((k, m, c, h), float('nan')):+.2f}"
                               for c in ("altitude_m", "roll_deg", "pitch_deg") for h in horizons])
        L += table(["model"] + head, body) + [""]
        L += [f"Yaw and horizontal velocity, same models (yaw / vx / vy at {', '.join(f'{h:g}' for h in horizons)} s):", ""]
        body = [[m] + [" / ".join(f"{cell.get((k, m, c, h), float('nan')):+.2f}" for c in ("yaw_deg", "vx_mps", "vy_mps"))
                       for h in horizons] for m in models]
        L += table(["model"] + [f"{h:g} s" for h in horizons], body) + [""]
    met, missed = [], []
    for k in fit_keys:
        for c, h in SKILL_TARGETS:
            best = max(models, key=lambda m: cell.get((k, m, c, h), -np.inf))
            v = cell.get((k, best, c, h), float("nan"))
            (met if v > 0 else missed).append(f"{c} {h:g} s fitted on {names[k]}: best {v:+.2f} ({best})")
    L += ["Targets met: " + ("; ".join(met) or "none") + ".", "",
          "Targets missed: " + ("; ".join(missed) or "none") + ".", ""]
    fits = skill["fits"]
    L += ["The effects' values as fitted (each with its baseline stage refitted; ± the optimistic standard error; "
          "*bound* when at one):", ""]
    body = []
    for (k, name), r in fits.items():
        extra = [p for p in r.values if p not in fitting.BASELINE_STAGES[0][0] + fitting.BASELINE_STAGES[1][0]]
        body.append([names[k], name, ", ".join(f"{p} = {pm(r.values[p], r.stderr.get(p, math.nan))}"
                                               f"{' (' + at_bound(p, r.values[p]) + ' bound)' if at_bound(p, r.values[p]) else ''}"
                                               for p in extra),
                     f"{r.values.get('inertia_scale', math.nan):.3g}{' (bound)' if at_bound('inertia_scale', r.values.get('inertia_scale', 1.0)) else ''}"])
    L += table(["flight", "effect", "parameters", "inertia_scale"], body) + [""]


def render_thrust(L, *, agree, fit_keys, hover_pwm, hover_pwm_nominal_tud, hover_rows, hover_sensitivity,
                  hover_voltages, names, p_pct, pwm_air, pwm_stand, runs, st_mean, stand_hover_pct, stand_quadratic,
                  thrust, thrust_cols, v_c, v_nom, weight_gf, **_):
    """§4: thrust curve vs the stand; hover tests."""
    L += ["## 4. PWM-to-thrust curve vs the thrust stand", "",
          "Stand: `ardrone2_bench/motor_thrust_stand.csv`, static thrust per motor (unit not stated; the magnitudes "
          "match gram-force) against the command in percent of a custom firmware's range, 4 motors × 2 runs. "
          "**Assumed mapping: PWM = percent/100 · 255** (the navdata scale); nothing in the data confirms it. "
          "Model: `C_T·ω²`, `ω = plant.steady_rotor_speed(vehicle, pwm, V)`. *As fitted*: at the "
          f"{v_nom:g} V the baseline assumed (§2), i.e. the thrust the flight had at its own voltage; the logged-V "
          f"column is the voltage-aware EXP_C fit at the flight's {v_c:.2f} V (the two must agree, and do).", ""]
    keep = [i for i, p in enumerate(p_pct) if p in (1, 10, 20, 30, 40, 50, 60, 65, 70, 80, 90, 100)]
    rows = []
    for i in keep:
        rows.append([f"{p_pct[i]:g}", f"{pwm_stand[i]:.0f}", f"{st_mean[i]:.1f}",
                     f"{runs.iloc[i].min():.0f}-{runs.iloc[i].max():.0f}"]
                    + [f"{col[i]:.1f}" for col in thrust_cols.values()])
    L += table(("stand %", "PWM", "stand mean [gf]", "stand range (8 runs)", *thrust_cols), rows)
    lo, hi = thrust["pwm_range"]
    agree = thrust["agree"]
    q = stand_quadratic
    flight_hover = {k: float(pwm_air[k].mean()) for k in fit_keys}
    L += ["", f"Agreement (RMS difference over the stand's 21 points; mean ratio − 1 over the flights' PWM range "
          f"{lo:.0f}-{hi:.0f}, the 1-99 % of airborne samples; mean difference below PWM 60): "
          + "; ".join(f"{lab}: {a:.1f} gf, {100 * b:+.1f} %, {c:+.0f} gf" for lab, (a, b, c) in agree.items())
          + f". The stand's own quadratic (`mass_inertia.csv`) gives {np.polyval(q, 100):.0f} gf at 100 % and "
          f"{np.polyval(q, 65):.0f} gf at 65 %. The stand mean reaches a quarter of 0.458 kg ({weight_gf:.1f} gf) "
          f"at {stand_hover_pct:.1f} % = PWM {stand_hover_pct * 2.55:.0f}; the flights hover at mean PWM "
          + ", ".join(f"{flight_hover[k]:.1f} ({names[k]})" for k in fit_keys) + ".", "",
          "What this can tell: under the assumed mapping the fitted curves lie within a few per cent of the stand "
          "where the flights operate, and the stand's hover command matches the flights' hover PWM, so mapping, "
          "stand and flights are consistent. What it cannot: the flights see only the PWM range above, so the fit "
          "identifies one gain near hover; the curve's shape is the DC-motor model, which the preset builds from "
          "the stand's own 205 gf at full command and a 65.5 % hover (circular there); the model has no thrust "
          "offset and falls below the stand at low command (the stand's ~10 gf at 1 % is a zero offset or a "
          "minimum spin the model lacks); and the stand's firmware scale, battery voltage and static (no inflow) "
          "conditions are unknown or differ from flight.", ""]
    L += ["**Hover tests without attitude**: mean PWM over the header's steady-hover window, against the model's "
          "hover PWM `plant.steady_pwm(v, plant.hover_rotor_speed(v), V)` (0.458 kg).", ""]
    rows = []
    for k, a, b, per, mean, sd, slope, alt in hover_rows:
        rows.append((f"TUD hover_{k}", f"{a:.1f}-{b:.1f} s", " / ".join(f"{x:.1f}" for x in per), f"{mean:.1f}",
                     f"{sd:.1f}", f"{slope:+.2f}", g(alt) if math.isfinite(alt) else "not logged"))
    for k in fit_keys:
        per = pwm_air[k].mean(axis=0)
        rows.append((f"{names[k]} (airborne)", "", " / ".join(f"{x:.1f}" for x in per), f"{per.mean():.1f}",
                     f"{pwm_air[k].mean(axis=1).std():.1f}", "", ""))
    L += table(("log", "window", "mean PWM motors 1/2/3/4", "mean", "std", "trend [PWM/10 s]", "mean altitude [m]"),
               rows)
    vs = hover_voltages
    sens = hover_sensitivity
    L += ["", "Model hover PWM at " + "/".join(f"{v:g}" for v in vs) + " V: "
          + "; ".join(f"{lab} {'/'.join(f'{x:.1f}' for x in values)}" for lab, values in hover_pwm.items())
          + f". The TUD-fitted model at {v_nom:g} V differs from the hover tests by "
          + ", ".join(f"{hover_pwm_nominal_tud - r[4]:+.1f} PWM (hover_{r[0]})" for r in hover_rows)
          + f"; one volt moves the model's hover PWM by about {sens:.0f}, so without the voltage the agreement "
          "cannot be sharpened beyond a few PWM. The trends over the windows are small ("
          + ", ".join(f"{r[6]:+.1f}" for r in hover_rows) + " PWM per 10 s"
          + ("; falling, where a discharging pack would need rising PWM, so no sag shows that would need the voltage"
             if all(r[6] < 0 for r in hover_rows) else "")
          + "), and the per-motor split is each airframe's trim (§6).", ""]

    # ---------------------------------------------------------- 5 inertia
    ub = fitting.PARAMETERS["inertia_scale"].upper


def render_inertia(L, *, cad, cg_moments, diag_x, diags, fit_keys, fitname, fits, fits_cad, inertia, names, pend,
                   rm, ub, x_pend, **_):
    """§5: fitted inertia vs pendulum and CAD."""
    L += ["## 5. Fitted inertia vs pendulum and CAD", "",
          f"Pendulum (`mass_inertia.csv`, indoor hull) {', '.join(f'{x:.4f}' for x in pend)} kg m²; dissertation "
          f"CAD {', '.join(f'{x:.5f}' for x in cad)} kg m²; pendulum/CAD = "
          f"{', '.join(f'{x:.2f}' for x in pend / cad)}. `inertia_scale` multiplies the three moments of the "
          f"vehicle the fit starts from, within {g(fitting.PARAMETERS['inertia_scale'].lower)}-{g(ub)}.", ""]
    rows = []

    def irow(label, flight, veh, r=None, note=""):
        ii = np.array(veh.airframe.inertia_kg_m2)
        sc_ = pm(r.values["inertia_scale"], r.stderr["inertia_scale"]) if r else "-"
        b = at_bound("inertia_scale", r.values["inertia_scale"]) if r else ""
        rows.append((label, names[flight], sc_, ", ".join(f"{x:.4f}" for x in ii), f"{np.mean(ii / cad):.2f}",
                     f"{np.mean(ii / pend):.2f}", note or (f"at {b} bound" if b else "")))

    for k in fit_keys:
        irow("baseline from `ardrone2_measured`", k, fits[k].vehicle, fits[k])
        irow("baseline from `ardrone2` (CAD)", k, fits_cad[k].vehicle, fits_cad[k])
    for k in fit_keys:
        sel = ", ".join(diags[k].selected) or "no effect"
        irow(f"diagnosed vehicle ({sel}) as `diagnose` returns it", k, diags[k].vehicle, None, "no fit of its own")
        irow("that vehicle, inertia refitted on the attitude channels", k, inertia[k]["diag"].vehicle,
             inertia[k]["diag"])
        irow("pendulum inertia + the cg moments, inertia refitted", k, inertia[k]["cg"].vehicle, inertia[k]["cg"])
        irow("pendulum inertia, inertia + 3 moments fitted together", k, inertia[k]["joint"].vehicle,
             inertia[k]["joint"])
    L += table(("fit", "flight", "inertia_scale", "Ixx, Iyy, Izz [kg m²]", "× CAD", "× pendulum", ""), rows)
    jc = inertia["EXP_C"]
    diag_x = {k: x_pend(diags[k].vehicle) for k in fit_keys}
    L += ["", "*The cg moments* are the diagnosis's refitted cg_offset where it selected it, else the moments its "
          "selected rotor asymmetry makes at hover (`realflights.asymmetry_moments`), else its cg_offset "
          "candidate's: " + "; ".join(f"{names[k]} " + ", ".join(g(cg_moments[k].get(m, math.nan)) for m in MOMENTS)
                                       + " N m (roll, pitch, yaw)" for k in fit_keys)
          + ". Fitted together with the inertia from the pendulum value they come out "
          + "; ".join(f"{names[k]} " + ", ".join(pm(inertia[k]['joint'].values[m], inertia[k]['joint'].stderr[m], 2)
                                                  for m in MOMENTS) + " N m" for k in fit_keys)
          + f", and cut the 0.5 s pitch RMSE on EXP_C from {g(rm('EXP_C', 0.5, fitname['EXP_C'], 'pitch_deg'))} deg "
          f"(baseline) to {g(jc['scores']['joint']['channels']['pitch_deg']['rmse'])} deg (hold: "
          f"{g(rm('EXP_C', 0.5, 'hold', 'pitch_deg'))} deg).", ""]
    all_bound = all(at_bound("inertia_scale", r.values["inertia_scale"]) == "upper"
                    for k in fit_keys for r in (fits[k], fits_cad[k], inertia[k]["cg"], inertia[k]["joint"]))
    L += [("Reading: every fit of the inertia, from the pendulum or the CAD value, with or without the constant "
           f"moment, stops at the upper bound ({g(ub)} × its start). " if all_bound else
           "Reading: see the bound column. ")
          + f"`diagnose` returns EXP_C's vehicle with {diag_x['EXP_C']:.0f} × the pendulum inertia"
          + (f" (TUD: {diag_x['TUD']:.0f} ×)" if "TUD" in diag_x else "")
          + ": its stage refits apply the scale to a vehicle that already carries the previous fit's scale, so the "
          "bound compounds (reported as a package issue). Taking the constant moment out cuts the attitude error "
          "but does not bring the inertia down: the fit wants the attitude to respond much less, or later, to the "
          "logged PWM differences than a rigid body with the pendulum inertia and this rotor model. The inertia "
          "scale is therefore no inertia measurement here; it absorbs whatever weakens or delays the moment the "
          "model computes from the PWM (the differential motor dynamics, the PWM-to-moment gain, the timing of the "
          "logged PWM against the motors). The pendulum/CAD ratio of 2.5 can be neither confirmed nor refuted from "
          "these flights; the pendulum value remains the one to use.", ""]

    # ---------------------------------------------------------- 6 diagnosis


def render_diagnosis(L, *, cg_moments, dec, diags, fit_keys, names, other, pwm_air, series, transfer, trim,
                     trim_gap, **_):
    """§6: residual diagnosis, trim, cross-application."""
    L += ["## 6. Residual diagnosis", "",
          f"`diagnosis.diagnose(log, ardrone2_measured, horizon_s={HORIZON}, rate_hz={RATE:g})` on every usable "
          f"flight. It fits the baseline, characterises its residual, fits each candidate effect with the baseline "
          f"stage it resembles on the even windows, and keeps it only if ΔBIC < {diagnosis.BIC_THRESHOLD:g} and the "
          f"odd (held-out) windows gain ≥ {100 * diagnosis.MIN_HELD_OUT_GAIN:.0f} % in some channel with the "
          "stage's channels better on average, and the guardrails find nothing against it: no fitted parameter at a "
          f"bound, no channel's held-out RMSE worse by more than {100 * guardrails.MAX_CHANNEL_WORSENING:.0f} %, a wind "
          "only on a segment the residual marks and no stronger than the vehicle can hold against "
          "(`docs/diagnosis.md`). Every candidate not selected says why.", ""]
    regs = ("time_s", "altitude_m", "vz_mps", "horizontal_speed_mps", "throttle_pwm", "battery_v")
    for k in fit_keys:
        d = diags[k]
        L += [f"### {names[k]}: {d.verdict}", ""]
        if k == fit_keys[0]:
            L += ["Residual of the baseline (`Diagnosis.residual_before`): RMSE over all window samples; lag-1 "
                  "autocorrelation of the window-end error from window to window; correlation of the window-end "
                  "error with regressors at the window start.", ""]
        rows = []
        for c, r in d.residual_before.items():
            rows.append([f"{c} [{UNITS[c]}]", g(r["rmse"]), f"{r['lag1_autocorrelation']:+.2f}"]
                        + [("n/a" if not math.isfinite(r["correlation"][x]) else f"{r['correlation'][x]:+.2f}")
                           for x in regs])
        L += table(("channel", "RMSE", "lag-1", "r(time)", "r(altitude)", "r(vz)", "r(\\|v_h\\|)", "r(throttle)",
                    "r(V_bat)"), rows) + [""]
        rows = []
        for c in d.candidates:
            params = ", ".join(f"{p} = {pm(v, c['stderr'].get(p, math.nan), 3)}" for p, v in c["params"].items()
                               if p in c["stderr"])
            extra = ", ".join(f"{p} = {g(v)}" for p, v in c["params"].items() if p not in c["stderr"])
            rows.append((c["name"], c["round"], f"{c['score']:+.1f}", f"{100 * c['held_out_gain']:.1f}",
                         "yes" if c["own_channels_better"] else "no", "**yes**" if c["name"] in d.selected else "no",
                         params + (f" ({extra})" if extra else ""), c.get("rejected_because") or ""))
        L += table(("candidate", "round", "ΔBIC", "held-out gain [%]", "stage channels better", "selected",
                    "parameters ± stderr (even windows)", "rejected because"), rows) + [""]
        if any(not math.isfinite(v) for c in d.candidates for v in c["stderr"].values()):
            L += ["(± n/a: a parameter held at a bound carries no standard error — `fitting.standard_errors` "
                  "gives NaN there.)", ""]
        if d.selected:
            L += ["Selected, refitted on all windows: " + "; ".join(
                f"{n}: " + ", ".join(f"{p} = {pm(v, d.selected_stderr[n].get(p, math.nan))}"
                                     for p, v in d.selected_params[n].items()) for n in d.selected) + ".", ""]
        L += [f"Structure left: `structured_share` = {d.structured_share:.2f} (the largest fraction of a channel's "
              f"window-end error an AR(5) predicts from the windows before), Ljung–Box `whiteness_p` = "
              f"{d.whiteness_p:.2g}, `unexplained` = {d.unexplained}.", ""]
        if k in dec:
            L += [f"Error before and after on {names[k]} at {HORIZON:g} s (RMSE; `Diagnosis.error_before/after` "
                  "over the diagnosis's windows, on the centred series the diagnosis fits; then `fitting.score` on "
                  "the causal series for the decomposition):", ""]
            chans = list(d.error_before)
            rows = [["`error_before` (baseline)"] + [g(d.error_before[c]) for c in chans],
                    ["`error_after` (diagnosed)"] + [g(d.error_after[c]) for c in chans]]
            rows += [[lab] + [g(sc_["channels"][c]["rmse"]) for c in chans] for lab, sc_ in dec[k].items()]
            L += table(["model", *(f"{c} [{UNITS[c]}]" for c in chans)], rows) + [""]
    # trim moments
    per_c = pwm_air["EXP_C"].mean(axis=0)
    L += ["**The trim the firmware holds.** In EXP_C's airborne phase the motors run at "
          + " / ".join(f"{x:.0f}" for x in per_c) + f" PWM (front pair {per_c[:2].mean():.0f}, rear pair "
          f"{per_c[2:].mean():.0f}): the rear rotors push harder in a steady hover, so the airframe itself supplies "
          "a steady nose-up moment the rotors cancel — a CG behind the rotor centre, or rotors that differ. The "
          "moment the airframe must supply is the negative of the fitted vehicle's rotor moments at the mean PWM "
          "(roll, pitch, yaw; hover tests with the TUD fit): "
          + "; ".join(f"{names.get(k, 'hover_' + k)} {', '.join(f'{x:+.4f}' for x in trim[k])} N m" for k in trim)
          + ". The cg moments the window dynamics give (above) are " + "; ".join(
              f"{names[k]} {', '.join(f'{cg_moments[k][m]:+.4f}' for m in MOMENTS)} N m" for k in fit_keys)
          + f": they differ from the PWM trim by at most {trim_gap:.4f} N m"
          + (", the same moment found two independent ways (the PWM average, the window dynamics)."
             if trim_gap < 0.005 else "."), ""]
    # transfer
    L += [f"**Carried to the other flight** (RMSE at {HORIZON:g} s, `fitting.score` on the causal series): the "
          "other flight's baseline, "
          "with this flight's cg moments or all its selected effects added at the other baseline's inertia, and "
          "this flight's diagnosed vehicle as returned.", ""]
    chans = list(fitting.CHANNELS)
    rows = [[names[other[k]], lab] + [g(sc_["channels"][c]["rmse"]) if c in sc_["channels"] else "-" for c in chans]
            for k, t in transfer.items() for lab, sc_ in t.items()]
    L += table(["scored on", "model", *(f"{c} [{UNITS[c]}]" for c in chans)], rows) + [""]
    summary = []
    for k, t in transfer.items():
        o = other[k]
        base_sum = sum(t[f"{names[o]} baseline"]["channels"][c]["rmse"] / fitting.CHANNEL_SCALES[c]
                       for c in series[o].channels)
        for lab, sc_ in t.items():
            if lab.startswith("+") and "cg" in lab:
                s_ = sum(sc_["channels"][c]["rmse"] / fitting.CHANNEL_SCALES[c] for c in series[o].channels)
                summary.append(f"{names[k]}'s cg moments on {names[o]} change its scaled summed RMSE by "
                               f"{100 * (s_ / base_sum - 1):+.0f} %")
    sel_k = [k for k in fit_keys if diags[k].selected]
    pitch_ratio = max(abs(cg_moments[k]["moment_bias_y_nm"]) for k in fit_keys) / \
        max(min(abs(cg_moments[k]["moment_bias_y_nm"]) for k in fit_keys), 1e-9)
    roll_flip = np.sign(cg_moments["EXP_C"]["moment_bias_x_nm"]) != np.sign(cg_moments["TUD"]["moment_bias_x_nm"])
    L += ["Interpretation. " + ("; ".join(summary) + ". " if summary else "")
          + "A CG offset or motor asymmetry belongs to one airframe with its hull and battery placement: the two "
          f"airframes' pitch trims differ {pitch_ratio:.0f}-fold" + (" and their roll trims in sign" if roll_flip else "")
          + ", and the two TUD hover tests differ again, so a moment fitted on one must not be carried to another; "
          "fit it per airframe (the PWM split of any steady hover gives it directly). Effects of the rotor physics "
          "(inflow, drag) could transfer" + "".join(
              f"; {names[k]}'s selected effects change {names[other[k]]}'s 0.5 s altitude RMSE from "
              f"{g(transfer[k][names[other[k]] + ' baseline']['channels']['altitude_m']['rmse'])} to "
              f"{g(transfer[k]['+ ' + names[k] + chr(39) + 's selected effects']['channels']['altitude_m']['rmse'])} m"
              + (" (worse: not here either)" if transfer[k]['+ ' + names[k] + chr(39) + 's selected effects']['channels']
                 ['altitude_m']['rmse'] > transfer[k][names[other[k]] + ' baseline']['channels']['altitude_m']['rmse']
                 else "")
              for k in sel_k if k in transfer) + ". "
          + " ".join(f"On {names[k]} the diagnosis leaves `structured_share` {diags[k].structured_share:.2f}"
                     f"{' (unexplained)' if diags[k].unexplained else ''}." for k in fit_keys), ""]


def render_user(L, *, beats, best_alt, dec, fit_keys, fitname, names, other, rm, xval_alt, attitude_skill=None, **_):
    """§7: what this means for a user."""
    one_alt = {k: rm(k, 1.0, fitname[k], "altitude_m") for k in fit_keys}
    cell = _attitude_page.skill_cells(attitude_skill["rows"]) if attitude_skill else {}
    head = {(k, c, h): cell.get((k, _attitude_page.HEADLINE, c, h), math.nan) for k in fit_keys
            for c in ("roll_deg", "pitch_deg") for h in (0.25, 0.5)}
    forecast = (
        [f"- **Attitude forecast of a logged flight**: with the moment observer, the rotor effects, the tilt "
         f"stiffness and both sensor models (*{_attitude_page.HEADLINE}*, §3b), the held-out roll and pitch skill "
         f"against hold at 0.25 and 0.5 s is {min(head.values()):+.2f} to {max(head.values()):+.2f} over both pairs"
         f" ({sum(v > 0 for v in head.values())} of {len(head)} above zero), smallest at 0.5 s fitted on "
         f"{names[min(head, key=head.get)[0]]}: a thin margin, on two flights. The tilt stiffness is lumped "
         "(`docs/tilt-stiffness.md`): fit it with `aerostat-sim fit --disturbance held` for forecasts of logged "
         "flights; it does not belong in a closed-loop simulation with the project's controller."]
        if head and all(math.isfinite(v) for v in head.values()) else [])
    d_c = dec.get("EXP_C")
    L += ["## 7. What this means for a user", "",
          "- **Altitude and thrust**: the fitted model predicts vertical motion over 0.5 s to "
          + ", ".join(f"{100 * best_alt[k]:.1f} cm on {names[k]}" for k in fit_keys) + " in-sample, "
          + ", ".join(f"{100 * xval_alt[k]:.1f} cm fitted on {names[k]} and scored on {names[other[k]]}"
                      for k in fit_keys)
          + "; at 1 s " + ", ".join(f"{100 * one_alt[k]:.1f} cm" for k in fit_keys) + " in-sample. Its thrust near "
          "hover agrees with the thrust stand and its hover PWM with the hover tests to a few per cent. Refit the "
          "thrust gain per airframe and pack, with the logged voltage when there is one (the gain also stands for "
          "the mass).",
          "- **Attitude**: do not trust open-loop attitude prediction from logged PWM beyond a few tens of "
          "milliseconds. At 0.5 s the baseline fit predicts roll and pitch worse than holding the last value; the "
          "preset with the pendulum inertia diverges by tens of degrees."
          + (f" The EXP_C diagnosis (cg moments, with the inertia it compounds to) brings 0.5 s pitch to "
             f"{g(d_c['diagnosed vehicle as returned']['channels']['pitch_deg']['rmse'])} deg against hold's "
             f"{g(d_c['hold']['channels']['pitch_deg']['rmse'])} deg"
             + (": near hold, not beyond it." if d_c['diagnosed vehicle as returned']['channels']['pitch_deg']['rmse']
                < 1.1 * d_c['hold']['channels']['pitch_deg']['rmse'] else ": still worse than hold.") if d_c else "")
          + " Closed-loop studies (the simulator with its own controller) do not replay logged PWM, but their "
          "attitude dynamics rest on an inertia and a moment path these flights could not confirm.",
          *forecast,
          "- **Horizontal velocity**: the in-sample fit beats hold at 0.5 s in "
          + "; ".join(f"{names[k]}: {', '.join(c for c in beats[(k, 0.5)] if c.startswith('v')) or 'neither'}"
                      for k in fit_keys) + ".",
          "- **Fitted values**: the thrust gain is well determined (but confounded with mass and voltage); the "
          "inertia scale, drag areas and rotor time constant sit at or near bounds and stand in for missing "
          "dynamics: do not quote them as physical properties. Standard errors are lower bounds.",
          "- **Across airframes**: fitted parameters carry over with a cost (altitude error about doubles); "
          "constant moments (trim, CG) are per airframe and must not be carried over.",
          "- **The logs are the firmware's estimates**: the logged roll and pitch are its complementary filter of "
          "gyro and accelerometer (`attitude_estimate`, `docs/attitude-estimate.md`), and the logged altitude's "
          "slope is a poor vertical speed (`vertical_speed`); model both when scoring a forecast against a log "
          "(`aerostat-sim validate --logged-attitude firmware --start-vz accelerometer`; §3b).",
          "- **Still unexplained**: why the attitude responds so much less to the fast PWM differences than the "
          "model predicts (inertia at its bound with or without a CG moment; the tilt stiffness gives back the "
          "slow, tilt-following part of the answer but does not explain it); the structured residual left after the "
          "diagnosis; and the aerostat itself, of which no flight exists here.", ""]


def render_summary(L, *, agree, best_alt, cg_moments, diag_x, diags, fit_keys, fitname, fits, names, other, rm,
                   stand_hover_pct, thrust_cols, trim, ub, xval_alt, skill, **kw):
    """The summary placed at the top (returned, not appended)."""
    dC = diags["EXP_C"]
    summary = [
        "## Summary", "",
        f"- Usable for fitting: {', '.join(names[k] for k in fit_keys)}. EXP_A never leaves the ground; EXP_B is "
        "refused (motor 1 saturated, negative altitude); the TUD hover tests log no attitude and check only the "
        "hover PWM.",
        "- Thrust: `thrust_scale` " + ", ".join(f"{g(fits[k].values['thrust_scale'])} ({names[k]})" for k in fit_keys)
        + "; near hover the fitted thrust is within "
        + ", ".join(f"{100 * agree[lab][1]:+.1f} %" for lab in thrust_cols if lab.endswith("(as fitted)"))
        + f" of the thrust stand (PWM = %·2.55), and the stand's hover command (PWM {stand_hover_pct * 2.55:.0f}) "
        "matches the flights' hover PWM.",
        "- Altitude over 0.5 s: " + ", ".join(f"{100 * best_alt[k]:.1f} cm in-sample on {names[k]}" for k in fit_keys)
        + "; " + ", ".join(f"{100 * xval_alt[k]:.1f} cm held out on {names[other[k]]}" for k in fit_keys) + ".",
        f"- Attitude: every inertia fit stops at its upper bound ({g(ub)} × the start); at 0.5 s the baseline "
        f"predicts roll and pitch worse than holding the last value (EXP_C pitch "
        f"{g(rm('EXP_C', 0.5, fitname['EXP_C'], 'pitch_deg'))} deg vs {g(rm('EXP_C', 0.5, 'hold', 'pitch_deg'))} deg).",
        f"- Diagnosis of EXP_C: {dC.verdict}; pitch moment "
        f"{pm(cg_moments['EXP_C']['moment_bias_y_nm'], dC.selected_stderr.get('cg_offset', {}).get('moment_bias_y_nm', math.nan))}"
        f" N m against {trim['EXP_C'][1]:+.3f} N m implied by its rear/front PWM split; its vehicle carries "
        f"{diag_x['EXP_C']:.1f} × the pendulum inertia (the baseline's, at its bound). TUD: {diags['TUD'].verdict}.",
        "- Constant moments do not transfer between airframes. Why the attitude answers the PWM differences so "
        "little: their slow part cancels a moment the model lacks (on TUD it follows the velocity as blade flapping "
        "does; `docs/attitude-residual.md`).",
        "- Skill against hold on the flight the fit did not see, each window started from the log before it "
        "(causal rates; §3a): " + skill_summary(skill, names, fit_keys) + ".",
        _attitude_page.summary_line(kw["attitude_skill"], names, fit_keys),
        ""]
    return summary


def skill_summary(skill, names, fit_keys) -> str:
    """Per issue target the best held-out skill over the models of §3a, and which model."""
    cell = {}
    for r in skill["rows"]:
        key = (r["fitted_on"], r["channel"], round(r["horizon_s"], 3))
        if r["skill"] > cell.get(key, (-math.inf, ""))[0]:
            cell[key] = (r["skill"], r["model"])
    parts = []
    for c, h in SKILL_TARGETS:
        vals = [cell.get((k, c, h), (math.nan, ""))[0] for k in fit_keys]
        parts.append(f"{c.split('_')[0]} {h:g} s best " + " / ".join(f"{v:+.2f}" for v in vals))
    return "; ".join(parts) + f" (fitted on {' / '.join(names[k] for k in fit_keys)})"


# ------------------------------------------------------------------ main
def main():
    t_start = time.perf_counter()
    FIG_DIR.mkdir(parents=True, exist_ok=True)
    R = realflights.run(DATA, horizon_s=HORIZON, rate_hz=RATE, step=step)
    with step("figures"):
        figs = make_figures(R["thrust"], R["pwm_air"], R["scored"], R["fits"], R["diags"])
    ctx = context(R, t_start)
    ctx["figs"] = figs
    L: list[str] = []  # the page
    render_intro(L, **ctx)
    summary_at = len(L)
    for render in (render_flights, render_baseline, render_errors, render_skill, _attitude_page.render,
                   render_thrust, render_inertia,
                   render_diagnosis, render_user):
        render(L, **ctx)
    L[summary_at:summary_at] = render_summary(L, **ctx)
    total = ctx["total"]
    L += ["## Figures and timing", ""] + [f"![{cap}](figures/{p.name})" for p, cap in figs] + [""]
    L += table(("step", "time [s]"), [(n, f"{t:.1f}") for n, t in TIMES] + [("total", f"{total:.1f}")]) + [""]
    write_text_atomic(OUT, "\n".join(L).rstrip() + "\n", overwrite=True)
    print(f"wrote {OUT} ({len(L)} lines) in {total:.1f} s")


def make_figures(thrust, pwm_air, series, fits, diags):
    """The two PNG figures (matplotlib here, in the script, until aerostat_uav.reporting exists).

    ``series``: the scored (causal) series; the predictions start from each window's past only."""
    p_pct, runs, st_mean, thrust_cols = thrust["p_pct"], thrust["runs"], thrust["mean"], thrust["curves"]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = []
    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    for c in runs.columns:
        ax.plot(p_pct, runs[c], ".", color="0.7", ms=4)
    ax.plot(p_pct, st_mean, "ko-", ms=3, label="stand, mean of 8 runs (grey: runs)")
    for lab, col in thrust_cols.items():
        ax.plot(p_pct, col, lw=1.4, label=f"model: {lab}")
    allpwm = np.concatenate(list(pwm_air.values()))
    lo, hi = np.percentile(allpwm, (1, 99)) / 2.55
    ax.axvspan(lo, hi, color="tab:green", alpha=0.12, label="PWM range in flight (1-99 %)")
    ax.set_xlabel("command [%] (model: PWM = % · 2.55)")
    ax.set_ylabel("static thrust per motor [gf]")
    ax.legend(fontsize=7)
    ax.set_title("PWM-to-thrust: thrust stand vs model")
    path = FIG_DIR / "validation-thrust.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    out.append((path, "Thrust stand vs model thrust curve"))

    s = series["EXP_C"]
    meas, pred = fitting.prediction_trace(fits["EXP_C"].vehicle, s, 1.0)
    _, pred_d = fitting.prediction_trace(diags["EXP_C"].vehicle, s, 1.0)
    sel = ", ".join(diags["EXP_C"].selected) or "no effect"
    chans = ("altitude_m", "pitch_deg", "roll_deg", "vx_mps")
    fig, axes = plt.subplots(len(chans), 1, figsize=(8, 7), sharex=True, layout="constrained")
    for ax, c in zip(axes, chans):
        ax.plot(meas.t_s, meas[c], "k", lw=0.8, label="measured")
        ax.plot(pred.t_s, pred[c], "tab:red", lw=0.9, label="baseline fit, 1 s windows")
        ax.plot(pred_d.t_s, pred_d[c], "tab:blue", lw=0.9, label=f"diagnosed ({sel}), 1 s windows")
        ax.set_ylabel(f"{c} [{UNITS[c]}]")
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("IST EXP_C: measured vs 1 s open-loop predictions (each window starts from the log)", fontsize=9)
    path = FIG_DIR / "validation-exp_c-prediction.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    out.append((path, "EXP_C measured vs 1 s predictions of the baseline and the diagnosed vehicle"))
    return out


if __name__ == "__main__":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        main()
