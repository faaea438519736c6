"""The tilt stiffness on real and planted flights: write docs/tilt-stiffness.md.

Run:  cd /work/main && PYTHONPATH=. python scripts/tilt_stiffness_study.py

docs/validation.md §3b adds a tilt stiffness K (``tilt_stiffness.tilt_restoring_moment``) to the
*all* model because its held-out residual follows the tilt at each window's start. This script
checks what K is and is not, with the package's own functions and nothing tuned on a flight
scored:

1. K fitted alone on each flight's *all* vehicle (``attitude_skill.all_vehicle``,
   ``attitude_skill.fit_tilt_stiffness``: the recipe of §3b), and the fit flight's own in-sample
   skill on a grid of fixed K around it (where the fitted value sits on the fit flight);
2. held out against the navdata attitude (the observer rows *all* and *all + tilt_stiffness*,
   the same windows as §3b) and against the TU Delft flight's motion-capture attitude, which no
   onboard estimator makes (the OptiTrack orientation of the original ``expData7_24_3.mat``,
   its quaternion reordered as ``scripts/attitude_estimate_study.py`` explains);
3. planted logs of the simulator's closed loop (``scenario.tilt_steps``): K planted and
   recovered, nothing planted, and nothing planted with the plant's roll and pitch inertia 0.7
   and 1.3 times the model's: how an inertia error reads as a stiffness.

It overwrites docs/tilt-stiffness.md, nothing else; every number on that page comes from one
run of it. It needs the shared flight data and, for the motion capture, the TU Delft original
(``aerostat-sim fetch`` or the shared mirror); without it that section is left out.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import numpy as np  # noqa: E402

from aerostat_uav import fitting, presets, trim_calibration  # noqa: E402
from aerostat_uav import attitude_skill as ats  # noqa: E402
from aerostat_uav import moment_observer as mo  # noqa: E402
from aerostat_uav.fitting import apply_parameters  # noqa: E402
from aerostat_uav.io import write_text_atomic  # noqa: E402
from aerostat_uav.logs.datapaths import load_flight  # noqa: E402
from aerostat_uav.logs.mat_common import load_mat  # noqa: E402
from aerostat_uav.params import EffectSettings  # noqa: E402
from aerostat_uav.scenario import simulate, tilt_steps  # noqa: E402
import attitude_estimate_study as aes  # noqa: E402

OUT = ROOT / "docs" / "tilt-stiffness.md"
COMMAND = "cd /work/main && PYTHONPATH=. python scripts/tilt_stiffness_study.py"
FLIGHTS = {"EXP_C": "ist/EXP_C", "TUD": "tud/exp2020-07-24_3"}
NAMES = {"EXP_C": "IST EXP_C", "TUD": "TUD exp2020-07-24_3"}
HORIZONS_S = (0.25, 0.5, 1.0)
K_GRID_NM = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)  # fixed K for the in-sample profile [N m]
PLANTED_NM = 0.02  # as tests/test_tilt_stiffness.py [N m]
PLANTED_RATE_HZ = 50.0
#: The real fits' regime for the second set of planted logs: K and the inertia scale they end at.
REAL_PLANTED_NM, REAL_INERTIA_SCALE = 0.3, 3.0
ATTITUDE = ("roll_deg", "pitch_deg", "yaw_deg")


def observed_skill(vehicle, s, valid, horizons=HORIZONS_S) -> dict:
    """{(channel, horizon): skill} of the observer's prediction (vertical too), roll and pitch."""
    out = {}
    for h in horizons:
        ch = mo.score_observed(vehicle, s, h, vertical=True, valid=valid)["channels"]
        for c in ("roll_deg", "pitch_deg"):
            out[(c, h)] = ch[c]["skill"]
    return out


def mocap_attitude_log(log):
    """A copy of the TU Delft log with its roll and pitch from the motion capture, or None without
    the original: the body's up axis from the reordered OptiTrack quaternion (relative to the first,
    on-ground sample), expressed in the navdata heading by ``attitude_estimate_study.heading_fit``."""
    try:
        path, sha_ok = aes.locate_original()
    except FileNotFoundError as err:
        print(f"motion capture skipped: {err}")
        return None, None
    o = load_mat(path)["expData"].origData
    t_ot_unix = np.asarray(o.otTime, float)
    t_ot = t_ot_unix - t_ot_unix[0]
    cands, chosen = aes.optitrack_rotations(np.asarray(o.otOrient, float))
    rot = cands[chosen]
    up = (rot * rot[0].inv()).apply([0.0, 0.0, 1.0])
    s = fitting.prepare(log, aes.RATE_HZ)
    m = (s.t >= aes.WINDOW_S[0]) & (s.t <= aes.WINDOW_S[1])
    hf = aes.heading_fit(np.interp(s.t[m], t_ot, up[:, 0]), np.interp(s.t[m], t_ot, up[:, 1]),
                         np.degrees(s.roll[m]), np.degrees(s.pitch[m]))
    a = math.radians(hf["a_deg"])
    t = log.data["t_s"].to_numpy(float)
    ux, uy = np.interp(t, t_ot, up[:, 0]), np.interp(t, t_ot, up[:, 1])
    out = copy.deepcopy(log)
    out.data["roll_deg"] = np.degrees(np.arcsin(np.clip(math.sin(a) * ux - math.cos(a) * uy, -1, 1)))
    out.data["pitch_deg"] = -np.degrees(np.arcsin(np.clip(math.cos(a) * ux + math.sin(a) * uy, -1, 1)))
    return out, {"path": path, "sha_ok": sha_ok, "heading_deg": hf["a_deg"], "slope_roll": hf["slope_roll"],
                 "slope_pitch": hf["slope_pitch"]}


def real_flights() -> dict:
    preset = presets.get("ardrone2_measured")
    logs = {k: load_flight(p) for k, p in FLIGHTS.items()}
    centred = {k: fitting.prepare(l, name=k) for k, l in logs.items()}
    causal = {k: fitting.prepare(l, name=k, causal=True) for k, l in logs.items()}
    segments = {k: trim_calibration.calibration_segment(s) for k, s in centred.items()}
    scored = {k: trim_calibration.excluding(s, segments[k]) for k, s in causal.items()}
    every, tilt_fit, tilted, profile, own_residual, inertia_bound = {}, {}, {}, {}, {}, {}
    for k, s in centred.items():
        base = fitting.fit(s, preset, None, horizon_s=0.5)
        every[k], att, _ = ats.all_vehicle(s, preset, base)
        inertia_bound[k] = att.at_bound.get("inertia_scale", ("",))[0] == "upper"
        tilt_fit[k] = ats.fit_tilt_stiffness(s, every[k])
        tilted[k] = apply_parameters(every[k], tilt_fit[k].values)
        # In sample: the fit flight's own windows after its calibration segment, K fixed on a grid.
        profile[k] = {kk: observed_skill(apply_parameters(every[k], {"tilt_stiffness_nm": kk}), scored[k],
                                         centred[k].airborne, (0.25, 0.5)) for kk in K_GRID_NM}
        # The residual's tilt correlation on the fit flight's own windows: the candidate seen without the other flight.
        own_residual[k] = ats.residual_correlations(every[k], scored[k], centred[k].airborne)
        print(f"{k}: K = {tilt_fit[k].values['tilt_stiffness_nm']:.4f} N m", flush=True)
    held = {}
    for k in FLIGHTS:
        o = next(x for x in FLIGHTS if x != k)
        for label, v in (("all", every[k]), ("all + tilt_stiffness", tilted[k])):
            held[(k, label, "navdata")] = observed_skill(v, scored[o], centred[o].airborne)
    mocap_log, mocap = mocap_attitude_log(logs["TUD"])
    if mocap_log is not None:
        c_ot = fitting.prepare(mocap_log, name="TUD, OptiTrack attitude", causal=True)
        s_ot = trim_calibration.excluding(c_ot, segments["TUD"])
        for k in FLIGHTS:  # the TUD-fitted vehicle scored on its own flight: in sample, labelled so
            for label, v in (("all", every[k]), ("all + tilt_stiffness", tilted[k])):
                held[(k, label, "mocap" if k != "TUD" else "mocap, in sample")] = observed_skill(
                    v, s_ot, centred["TUD"].airborne)
    return {"every": every, "tilt_fit": tilt_fit, "tilted": tilted, "profile": profile, "held": held,
            "own_residual": own_residual, "inertia_bound": inertia_bound,
            "mocap": mocap, "segments": {k: (float(centred[k].t[a] - centred[k].t[0]),
                                            float(centred[k].t[b - 1] - centred[k].t[0]))
                                        for k, (a, b) in segments.items()}}


def _planted_series(model, truth):
    r = simulate(model, tilt_steps(), true_vehicle=truth)
    return fitting.prepare(r.to_flightlog(rate_hz=PLANTED_RATE_HZ), PLANTED_RATE_HZ, model.battery.voltage_v,
                           name="tilt_steps")


def planted() -> list[dict]:
    """K fitted plain and with the observer on the simulator's closed-loop logs."""
    model = presets.get("ardrone2_measured")
    ixx, iyy, izz = model.airframe.inertia_kg_m2

    def scaled(f):
        return model.replace(airframe=dataclasses.replace(model.airframe, inertia_kg_m2=(f * ixx, f * iyy, izz)))

    heavy = scaled(REAL_INERTIA_SCALE)  # the real fits' regime: three times the pendulum inertia, K near 0.3 N m

    def heavy_scaled(f):
        return heavy.replace(airframe=dataclasses.replace(heavy.airframe, inertia_kg_m2=(
            f * REAL_INERTIA_SCALE * ixx, f * REAL_INERTIA_SCALE * iyy, REAL_INERTIA_SCALE * izz)))

    real = tuple((f"K = {REAL_PLANTED_NM:g} N m planted, model at {REAL_INERTIA_SCALE:g} × the pendulum inertia, "
                  f"plant inertia × {f:g}", heavy,
                  heavy_scaled(f).replace(effects=EffectSettings(tilt_stiffness_nm=REAL_PLANTED_NM)), REAL_PLANTED_NM)
                 for f in (1.0, 0.7, 1.3))
    cases = (("K planted, same inertia", model.replace(effects=EffectSettings(tilt_stiffness_nm=PLANTED_NM)), PLANTED_NM),
             ("nothing planted, same inertia", None, 0.0),
             ("K planted, plant inertia × 1.3", scaled(1.3).replace(effects=EffectSettings(tilt_stiffness_nm=PLANTED_NM)),
              PLANTED_NM),
             ("nothing planted, plant inertia × 0.7", scaled(0.7), 0.0),
             ("nothing planted, plant inertia × 1.3", scaled(1.3), 0.0))
    rows = []
    for label, start, truth, k_true in tuple((c[0], model, c[1], c[2]) for c in cases) + real:
        s = _planted_series(start, truth)
        plain = fitting.fit(s, start, ("tilt_stiffness_nm",), channels=ATTITUDE, horizon_s=0.5)
        obs = mo.fit_observed(s, start, ("tilt_stiffness_nm",), channels=ATTITUDE, horizon_s=0.5)
        rows.append({"case": label, "planted": k_true, "plain": plain.values["tilt_stiffness_nm"],
                     "observed": obs.values["tilt_stiffness_nm"]})
        print(f"planted: {label}: plain {rows[-1]['plain']:+.4f}, observed {rows[-1]['observed']:+.4f}", flush=True)
    return rows


def _sk(v) -> str:
    return f"{v:+.2f}"


def render(r, rows, seconds, commit) -> str:
    P = "tilt_stiffness_nm"
    keys = list(FLIGHTS)
    L = ["# The tilt stiffness: what the fitted K is", "",
         f"Made by `scripts/tilt_stiffness_study.py` (`{COMMAND}`) at commit `{commit}` in {seconds:.0f} s. "
         "docs/validation.md §3b adds to the *all* model a tilt stiffness K, a roll and pitch moment "
         "K (ẑ × ĝ) (`tilt_stiffness.tilt_restoring_moment`; −K sin φ cos θ, −K sin θ), fitted alone on the fit "
         "flight with the *all* vehicle held, because the held-out residual follows the tilt at each window's start. "
         "This page checks it three ways: where the fitted K sits on the fit flight, whether it holds against an "
         "attitude no onboard estimator makes, and what a fitted K means on logs whose physics is known.", "",
         "## 1. The fit, and the fit flight's own skill around it", "",
         "K fitted on each flight (`attitude_skill.fit_tilt_stiffness`: the attitude stage's objective with the "
         "moment observer, centred series; ± the optimistic standard error), and the fit flight's in-sample skill "
         "with K fixed on a grid (its causal series after its calibration segment, the observer's prediction, "
         "vertical too; roll / pitch):", ""]
    head = ["fit flight", "fitted K [N m]"] + [f"K = {kk:g}: 0.25 s" for kk in K_GRID_NM] + [
        f"K = {kk:g}: 0.5 s" for kk in K_GRID_NM]
    body = []
    for k in keys:
        f = r["tilt_fit"][k]
        fitted = f"{f.values[P]:.3f} ± {f.stderr.get(P, math.nan):.2g}" + (" (bound)" if P in f.at_bound else "")
        prof = r["profile"][k]
        body.append([NAMES[k], fitted] + [f"{_sk(prof[kk][('roll_deg', h)])} / {_sk(prof[kk][('pitch_deg', h)])}"
                                          for h in (0.25, 0.5) for kk in K_GRID_NM])
    L += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(map(str, b)) + " |"
                                                                        for b in body] + [""]
    best = {k: max(K_GRID_NM, key=lambda kk: np.mean([r["profile"][k][kk][(c, h)] for c in ("roll_deg", "pitch_deg")
                                                        for h in (0.25, 0.5)])) for k in keys}
    fitted_k = {k: r["tilt_fit"][k].values[P] for k in keys}
    below = all(fitted_k[k] < best[k] for k in keys)
    own = r["own_residual"]
    L += ["The grid's best in-sample K (mean of the four roll and pitch cells): " + "; ".join(
        f"{NAMES[k]} {best[k]:g} N m against the fitted {fitted_k[k]:.3f}" for k in keys)
        + ". The fit minimises the window error of every attitude channel (yaw too) on the centred series, not "
        "this skill" + ("; on both flights the fitted K lies below the grid's best." if below else "."), "",
        "The candidate seen on the fit flight alone: the correlation of *all*'s 0.5 s window-end error with the "
        "angle at the window's start, on each flight's own windows after its calibration segment "
        "(`attitude_skill.residual_correlations`, as docs/validation.md §3b's held-out table): " + "; ".join(
            f"{NAMES[k]} roll {own[k]['roll_deg']['angle at start']:+.2f}, pitch "
            f"{own[k]['pitch_deg']['angle at start']:+.2f} ({own[k]['windows']} windows)" for k in keys)
        + ". " + " ".join(
            f"On {NAMES[k]} it is positive on both axes: that flight's own residual points to the candidate without "
            "the other flight." if all(own[k][c]["angle at start"] > 0 for c in ("roll_deg", "pitch_deg")) else
            f"On {NAMES[k]} it is not positive on both axes: there the candidate is not visible in sample, and K "
            "fitted there carries what the fit finds, not what its residual table shows." for k in keys),
        "",
        "## 2. Held out: navdata attitude and motion-capture attitude", "",
        "Skill against holding the last value, roll / pitch, fitted on one flight and scored on the other after "
        "its calibration segment (the observer's prediction, vertical too: §3b's rows *all* and *all + "
        "tilt_stiffness*; without the sensor models of §3b's headline)."]
    mocap = r["mocap"]
    if mocap is not None:
        L[-1] += (f" Against the motion capture: the TU Delft flight's roll and pitch replaced by the OptiTrack "
              f"attitude (original `{Path(mocap['path']).name}`, SHA-256 {'as' if mocap['sha_ok'] else 'NOT as'} "
              f"ORIGINS.md; body up axis relative to the on-ground sample, in the navdata heading, offset "
              f"{mocap['heading_deg']:.0f}°), its rates from that attitude's trailing derivative, the model and "
              "the windows unchanged. The navdata angle is "
              f"{mocap['slope_roll']:.2f} (roll) / {mocap['slope_pitch']:.2f} (pitch) times the motion capture's "
              "in a least-squares fit over the airborne span (the firmware's filter at low frequency, "
              "docs/attitude-estimate.md), and the model was fitted to the navdata angle, so its absolute skill "
              "against the motion capture is low; what this shows is what K changes there.")
    L += [""]
    head = ["fitted on → scored on", "attitude", "model"] + [f"{h:g} s" for h in HORIZONS_S]
    body = []
    for (k, label, src), sk in r["held"].items():
        o = next(x for x in keys if x != k)
        scored_on = "TUD" if src.startswith("mocap") else o
        body.append([f"{NAMES[k]} → {NAMES[scored_on]}", {"navdata": "navdata", "mocap": "motion capture",
                                                           "mocap, in sample": "motion capture (in sample)"}[src], label]
                    + [f"{_sk(sk[('roll_deg', h)])} / {_sk(sk[('pitch_deg', h)])}" for h in HORIZONS_S])
    L += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(b) + " |" for b in body]
    L += [""]
    diffs = {src: [r["held"][(k, "all + tilt_stiffness", src)][(c, h)] - r["held"][(k, "all", src)][(c, h)]
                   for k in keys if (k, "all", src) in r["held"] for c in ("roll_deg", "pitch_deg") for h in HORIZONS_S]
             for src in ("navdata", "mocap")}
    text = ("K changes the held-out skill against the navdata attitude by "
            f"{min(diffs['navdata']):+.2f} to {max(diffs['navdata']):+.2f} "
            f"(better in {sum(d > 0 for d in diffs['navdata'])} of {len(diffs['navdata'])} cells)")
    if diffs["mocap"]:
        text += (f"; against the motion capture, held out (fitted on {NAMES['EXP_C']}), by "
                 f"{min(diffs['mocap']):+.2f} to {max(diffs['mocap']):+.2f} (better in "
                 f"{sum(d > 0 for d in diffs['mocap'])} of {len(diffs['mocap'])})"
                 + (". The return towards level that K adds is then in the airframe's motion, measured outside the "
                    "drone, not only in the firmware's estimate of it" if all(d > 0 for d in diffs["mocap"]) else ""))
        below_hold = [f"{c.split('_')[0]} {h:g} s" for c in ("roll_deg", "pitch_deg") for h in HORIZONS_S
                      if r["held"][("EXP_C", "all + tilt_stiffness", "mocap")][(c, h)] <= 0]
        text += ("; with K the absolute skill against the motion capture is still at or below hold at "
                 + ", ".join(below_hold) + " (the angle scale above)" if below_hold else "")
    L += [text + ". The rows marked in sample score the TU Delft-fitted vehicle on its own flight's motion "
          "capture: no held-out result, shown for the change K makes there.", "",
          "## 3. Planted logs: what a fitted K means", "",
          f"The simulator's closed loop (its own PID controller, `scenario.tilt_steps`: roll and pitch set-point "
          f"steps of 3-4°), logged at {PLANTED_RATE_HZ:g} Hz, fitted with K alone on the attitude channels (0.5 s "
          f"windows), plain and with the moment observer: from `ardrone2_measured` with K = {PLANTED_NM:g} N m "
          f"planted (the logs of `tests/test_tilt_stiffness.py`), and from that vehicle at {REAL_INERTIA_SCALE:g} "
          f"times its inertia with {REAL_PLANTED_NM:g} N m planted, the real fits' regime:", "",
          "| log | planted K [N m] | fitted, plain | fitted, with the observer |", "|---|---|---|---|"]
    L += [f"| {x['case']} | {x['planted']:g} | {x['plain']:+.4f} | {x['observed']:+.4f} |" for x in rows]
    by = {x["case"]: x for x in rows}
    same = by["K planted, same inertia"]
    light, heavy = by["nothing planted, plant inertia × 0.7"], by["nothing planted, plant inertia × 1.3"]
    both = by["K planted, plant inertia × 1.3"]
    real = [x for x in rows if x["case"].startswith(f"K = {REAL_PLANTED_NM:g} N m planted")]
    ratios = [x["observed"] / x["planted"] for x in real]
    sign = light["observed"] > 0 > heavy["observed"]
    L += ["", f"The plain fit recovers the small planted K to {abs(same['plain'] / PLANTED_NM - 1) * 100:.0f} %; "
          f"with the observer, as on the real flights, it gives {same['observed'] / PLANTED_NM:.2f} of it (the "
          "observer, estimated over the 0.5 s before each window from smoothed rates, takes up part of a moment "
          f"that follows the tilt). In the real fits' regime ({REAL_PLANTED_NM:g} N m with {REAL_INERTIA_SCALE:g} "
          f"times the pendulum inertia) the observed fit gives {ratios[0]:.2f} of the planted K with the plant's "
          f"inertia the model's, {min(ratios[1:]):.2f} to {max(ratios[1:]):.2f} with it 0.7 or 1.3 times the "
          "model's. With nothing planted, an inertia error alone makes a stiffness: a plant with 0.7 of the model's "
          f"roll and pitch inertia gives {light['observed']:+.4f} N m with the observer, one with 1.3 of it "
          f"{heavy['observed']:+.4f} N m, and with 1.3 of it and K planted the observed fit gives "
          f"{both['observed']:+.4f} N m for a planted {PLANTED_NM:g}. So a fitted K mixes a stiffness with the "
          "inertia's error and these fits cannot tell them apart"
          + (": a model that answers the loop's tilt-following PWM differences too weakly (too much inertia) "
             "misses a moment that follows the tilt, and K makes it up; one too strong, the opposite" if sign else "")
          + ". The real flights' K is "
          + ("positive on both" if all(r["tilt_fit"][k].values[P] > 0 for k in keys) else "not positive on both")
          + ", with the inertia of the *all* vehicle "
          + ("at its upper bound on both" if all(r["inertia_bound"].values()) else "not at its upper bound on both")
          + " (docs/validation.md §5). One reading fits that, and these flights do not test it further: the fit "
          "needs that inertia to weaken the model's answer to the fast PWM differences, and K gives back its "
          "answer to the slow, tilt-following ones. Read K as the slow part of the airframe's answer to its "
          "firmware's PWM, which this rigid body and rotor map with one inertia cannot give at both frequencies, "
          "not as a moment of the air or the structure. It belongs in forecasts of logged flights (whose PWM "
          "carries the firmware's loop) and not in a closed-loop simulation with the project's own controller, "
          "so no preset sets it.", ""]
    return "\n".join(L)


def main():
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    r = real_flights()
    rows = planted()
    seconds = time.perf_counter() - t0
    write_text_atomic(OUT, render(r, rows, seconds, aes.git_commit()), overwrite=True)
    print(f"wrote {OUT.relative_to(ROOT)} in {seconds:.1f} s")


if __name__ == "__main__":
    main()
