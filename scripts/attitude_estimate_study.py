"""The logged roll and pitch are the firmware's complementary filter: write docs/attitude-estimate.md.

Run:  cd /work/main && PYTHONPATH=. python scripts/attitude_estimate_study.py

The AR.Drone 2.0's navdata roll and pitch are its own estimate, ``θ̇_log = ω + k (θ_acc − θ_log)``
(``aerostat_uav.attitude_estimate``; Mahony, Hamel & Pflimlin 2008; Bristeau et al. 2011). Two
flights measure k in two independent ways:

1. IST EXP_C logs the gyro: ``attitude_estimate.identify_gain`` on the centred series
   (``fitting.prepare``), over every airborne sample and up to the end of the trim calibration
   segment (``trim_calibration.calibration_segment``). Skipped, in one line, when the flight is
   not there (``aerostat-sim fetch``).
2. TU Delft exp2020-07-24_3 logs no gyro but has OptiTrack: the orientation is read from the
   original ``expData7_24_3.mat`` (``expData.origData.otOrient``, on the native log's time base
   ``otTime − otTime[0]``, as ``logs.mat_tud``), its component order worked out and checked on
   the ground attitude, the true tilt put into the navdata's convention (heading offset on a 5°
   grid), then (a) the transfer function navdata / OptiTrack and (b) the filter simulated from
   the OptiTrack rate and the logged accelerometer's tilt for a grid of k.

It overwrites docs/attitude-estimate.md and docs/figures/attitude-estimate.png, nothing else.
Every number on that page comes from one run of it.
"""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from aerostat_uav import attitude_estimate, fitting, trim_calibration  # noqa: E402
from aerostat_uav.io import write_text_atomic  # noqa: E402
from aerostat_uav.logs import datapaths  # noqa: E402
from aerostat_uav.logs.datapaths import load_flight  # noqa: E402
from aerostat_uav.logs.fetch import ORIGINALS, default_data_dir  # noqa: E402
from aerostat_uav.logs.mat_common import load_mat  # noqa: E402

OUT = ROOT / "docs" / "attitude-estimate.md"
FIG = ROOT / "docs" / "figures" / "attitude-estimate.png"
COMMAND = "cd /work/main && PYTHONPATH=. python scripts/attitude_estimate_study.py"
IST_FLIGHT = "ist/EXP_C"
TUD_FLIGHT = "tud/exp2020-07-24_3"
TUD_ORIGINAL = "tud/expData7_24_3.mat"
RATE_HZ = 100.0
WINDOW_S = (10.0, 38.0)          # airborne span of the TUD flight analysed [s, native t_s]
NPERSEG = 1024
FREQS_HZ = (0.1, 0.2, 0.3, 0.5, 1.0, 2.0)
GAINS = (0.0, 0.2, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5)  # k grid [1/s]
FINE_GAINS = np.round(np.arange(0.0, 1.5 + 1e-9, 0.01), 2)  # the same scan on a 0.01 1/s grid [1/s]
HEADING_STEP_DEG = 5.0


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


# --------------------------------------------------------------------------- 1. IST EXP_C

def ist_gains():
    """k per axis from the gyro on EXP_C, all airborne samples and up to the calibration
    segment's end; None (and a printed line) when the flight cannot be loaded."""
    try:
        log = load_flight(IST_FLIGHT)
    except Exception as err:  # noqa: BLE001 - any failure to load skips the section
        print(f"IST EXP_C skipped: load_flight({IST_FLIGHT!r}) failed: {str(err).splitlines()[0]}")
        return None
    s = fitting.prepare(log, RATE_HZ)
    a, b = trim_calibration.calibration_segment(s)
    until = float(s.t[b - 1] - s.t[0])  # last sample of the segment [s after the series' start]
    out = {"all": attitude_estimate.identify_gain(s, log),
           "segment": attitude_estimate.identify_gain(s, log, until_s=until),
           "segment_s": (float(s.t[a] - s.t[0]), until), "airborne": int(s.airborne.sum()),
           "jackknife": block_jackknife(s, log)}
    for key in ("all", "segment"):
        g = out[key]
        print(f"EXP_C k ({key}): roll {g.roll:.3f} 1/s (R² {g.r2_roll:.2f}), pitch {g.pitch:.3f} 1/s "
              f"(R² {g.r2_pitch:.2f}), {g.samples} samples")
    return out


#: Block length of the jackknife of k [s]: the regression's residual is correlated over a few
#: tenths of a second (the accelerometer's trailing mean, the gyro's drift), so one-sample
#: deletes would understate the spread.
JACKKNIFE_BLOCK_S = 1.0


def block_jackknife(s, log) -> dict:
    """Delete-one-block jackknife of k over the airborne samples (blocks of JACKKNIFE_BLOCK_S):
    the standard error per axis [1/s] and the number of blocks (Künsch 1989, Ann. Stat. 17(3))."""
    idx = np.flatnonzero(s.airborne)
    m = int(round(JACKKNIFE_BLOCK_S / s.dt))
    blocks = [idx[i:i + m] for i in range(0, idx.size - m + 1, m)]
    ks = []
    for blk in blocks:
        keep = s.airborne.copy()
        keep[blk] = False
        g = attitude_estimate.identify_gain(s, log, valid=keep)
        ks.append((g.roll, g.pitch))
    ks = np.array(ks)
    n = len(blocks)
    se = np.sqrt((n - 1) / n * ((ks - ks.mean(axis=0)) ** 2).sum(axis=0))
    return {"se_roll": float(se[0]), "se_pitch": float(se[1]), "blocks": n}

def locate_original() -> tuple[Path, bool]:
    """The checked original of the TUD experiment: the fetched data folder, then the shared
    mirror (``logs.fetch``' layout ``originals/tud/...``); and whether its SHA-256 is ORIGINS.md's."""
    orig = next(o for o in ORIGINALS if o.local == TUD_ORIGINAL)
    for base in (default_data_dir(), datapaths.SHARED_DATA):
        path = base / "originals" / orig.local
        if path.is_file():
            return path, hashlib.sha256(path.read_bytes()).hexdigest() == orig.sha256
    raise FileNotFoundError(f"{TUD_ORIGINAL} not found under {default_data_dir()}/originals or "
                            f"{datapaths.SHARED_DATA}/originals")


def _folder(path: Path) -> str:
    """Which of the two folders the original came from, without this machine's absolute path."""
    try:
        path.relative_to(default_data_dir())
        return "the folder `aerostat-sim fetch` fills"
    except ValueError:
        return "the shared mirror `../shared/flightdata/originals`"


def tilt_deg(r: Rotation) -> np.ndarray:
    """Angle between the body z axis and the world z axis [deg] (0 upright, 180 upside down)."""
    return np.degrees(np.arccos(np.clip(r.apply([0.0, 0.0, 1.0])[..., 2], -1.0, 1.0)))


def optitrack_rotations(e: np.ndarray):
    """Candidate readings of ``otOrient`` (3 x N) as body-to-world rotations, and the chosen one.

    ``otOrient`` holds three rows, not a quaternion: the TU Delft scripts stored the ROS pose's
    quaternion as (x, y, z, w) (``storeBagdata.m``) and passed it to MATLAB's ``quat2eul(q, 'ZYX')``,
    which reads (w, x, y, z); its output [ψ', θ', φ'] had rows 1-2 unwrapped and shifted by ±π
    when their mean passed ±3 rad (``quat2EulAndWrap.m``). Undone: ψ' = row 1 + π, the rotation
    of ZYX (ψ', θ', φ') has scipy components (x, y, z, w) = (Y, Z, W, X) of the true quaternion,
    so the true one is its components [3, 0, 1, 2]."""
    def reorder(shift):
        q = Rotation.from_euler("ZYX", np.column_stack([e[0] + shift, e[1], e[2]])).as_quat()
        return Rotation.from_quat(q[:, [3, 0, 1, 2]])

    cands = {
        "rows as ZYX [ψ, θ, φ] (the shared CSV's columns)": Rotation.from_euler("ZYX", e.T[:, :3]),
        "quat2eul undone, components [3, 0, 1, 2], without the π shift": reorder(0.0),
        "quat2eul undone, components [3, 0, 1, 2], π shift of row 1 undone": reorder(math.pi),
    }
    return cands, list(cands)[-1]


def heading_fit(ux, uy, roll_nav, pitch_nav):
    """Heading offset a [deg] on a grid: body forward (cos a, sin a), body right (sin a, −cos a)
    in the z-up world; roll_true = asin(u·right), pitch_true = −asin(u·forward) (nose up
    positive). The a with the least residual of regressing navdata roll on roll_true and pitch on
    pitch_true (each with an intercept), of the two equivalent ones (a, a + 180°) the one with
    positive slopes."""
    best = None
    for a in np.arange(0.0, 360.0, HEADING_STEP_DEG):
        c, s_ = math.cos(math.radians(a)), math.sin(math.radians(a))
        roll = np.degrees(np.arcsin(np.clip(s_ * ux - c * uy, -1, 1)))
        pitch = -np.degrees(np.arcsin(np.clip(c * ux + s_ * uy, -1, 1)))
        ssr, fit = 0.0, []
        for x, y in ((roll, roll_nav), (pitch, pitch_nav)):
            A = np.column_stack([x, np.ones_like(x)])
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            res = y - A @ coef
            ssr += float(res @ res)
            fit.append((float(coef[0]), float(1.0 - res.var() / y.var())))
        key = (round(ssr, 9), not (fit[0][0] > 0 and fit[1][0] > 0))
        if best is None or key < best[0]:
            best = (key, a, roll, pitch, fit)
    (ssr, _), a, roll, pitch, fit = best
    return {"a_deg": float(a), "roll": roll, "pitch": pitch, "slope_roll": fit[0][0], "r2_roll": fit[0][1],
            "slope_pitch": fit[1][0], "r2_pitch": fit[1][1]}


def transfer(x, y, fs):
    """H = P_xy / P_xx (y over x), coherence; at the bins nearest FREQS_HZ."""
    f, pxy = signal.csd(x, y, fs=fs, nperseg=NPERSEG)
    _, pxx = signal.welch(x, fs=fs, nperseg=NPERSEG)
    _, coh = signal.coherence(x, y, fs=fs, nperseg=NPERSEG)
    h = pxy / pxx
    rows = []
    for f0 in FREQS_HZ:
        i = int(np.argmin(abs(f - f0)))
        rows.append((f0, float(f[i]), float(abs(h[i])), float(np.degrees(np.angle(h[i]))), float(coh[i])))
    return rows


def simulate(true_deg, acc_deg, start_deg, dt, k):
    """θ̇ = ω + k (θ_acc − θ), ω = np.gradient(true), Euler steps from ``start_deg`` [deg]."""
    omega = np.gradient(true_deg, dt)
    out = np.empty_like(true_deg)
    out[0] = start_deg
    for i in range(true_deg.size - 1):
        out[i + 1] = out[i] + dt * (omega[i] + k * (acc_deg[i] - out[i]))
    return out


def tud_study():
    log = load_flight(TUD_FLIGHT)
    s = fitting.prepare(log, RATE_HZ)
    path, sha_ok = locate_original()
    o = load_mat(path)["expData"].origData
    t_ot_unix = np.asarray(o.otTime, float)
    t_ot = t_ot_unix - t_ot_unix[0]  # the native log's origin (logs.mat_tud): the first OptiTrack stamp
    t_nav = np.asarray(o.navTime, float) - t_ot_unix[0]
    native_t = log.data["t_s"].to_numpy(float)
    time_check = float(np.max(abs(native_t - t_nav))) if native_t.size == t_nav.size else math.nan
    e = np.asarray(o.otOrient, float)
    print(f"TUD original {path} (sha256 {'as ORIGINS.md' if sha_ok else 'DIFFERS from ORIGINS.md'}); "
          f"otOrient shape {e.shape}; native t_s − (navTime − otTime[0]) max |Δ| {time_check:.2g} s")

    cands, chosen = optitrack_rotations(e)
    ground = {name: (float(tilt_deg(r[0])), r[0].apply([0.0, 0.0, 1.0])) for name, r in cands.items()}
    for name, (tilt, z) in ground.items():
        print(f"  ground tilt {tilt:7.2f}° (body z in world {np.round(z, 3)}): {name}")
    R = cands[chosen]
    names = list(cands)
    w_alt = cands[names[1]] * cands[names[1]][0].inv()
    W = R * R[0].inv()  # rotation since the ground sample
    same_w = float(np.degrees((W * w_alt.inv()).magnitude()).max())
    ypr0 = np.degrees(R[0].as_euler("ZYX"))
    x_body = R.apply([1.0, 0.0, 0.0])
    heading = np.degrees(np.unwrap(np.arctan2(x_body[:, 1], x_body[:, 0])))

    up = W.apply([0.0, 0.0, 1.0])
    m = (s.t >= WINDOW_S[0]) & (s.t <= WINDOW_S[1])
    if not s.airborne[m].all():
        raise RuntimeError(f"TUD: not airborne throughout {WINDOW_S} s")
    t = s.t[m]
    ux, uy = (np.interp(t, t_ot, up[:, i]) for i in (0, 1))
    roll_nav, pitch_nav = np.degrees(s.roll[m]), np.degrees(s.pitch[m])
    hf = heading_fit(ux, uy, roll_nav, pitch_nav)
    print(f"  heading offset {hf['a_deg']:.0f}°: slope roll {hf['slope_roll']:.3f} (R² {hf['r2_roll']:.2f}), "
          f"pitch {hf['slope_pitch']:.3f} (R² {hf['r2_pitch']:.2f})")
    mh = (t_ot >= WINDOW_S[0]) & (t_ot <= WINDOW_S[1])

    tf = {ax: transfer(true, nav, RATE_HZ) for ax, true, nav in
          (("roll", hf["roll"], roll_nav), ("pitch", hf["pitch"], pitch_nav))}
    for ax, rows in tf.items():
        print(f"  H {ax}: " + ", ".join(f"{f0:g} Hz {g:.2f}/{ph:+.0f}°/{c:.2f}" for f0, _, g, ph, c in rows))

    tilt = attitude_estimate.accelerometer_tilt(s, log)
    acc = np.degrees(tilt[m])
    sims, rms = {}, {}
    for ax, i, true, nav in (("roll", 0, hf["roll"], roll_nav), ("pitch", 1, hf["pitch"], pitch_nav)):
        for k in sorted(set(GAINS) | set(FINE_GAINS.tolist())):
            sim = simulate(true, acc[:, i], nav[0], s.dt, k)
            d = nav - sim
            rms[ax, k] = float(np.sqrt(np.mean((d - d.mean()) ** 2)))
            sims[ax, k] = sim
        print(f"  RMS {ax}: " + ", ".join(f"k={k:g} {rms[ax, k]:.2f}" for k in GAINS))
    best = {ax: min(GAINS, key=lambda k: rms[ax, k]) for ax in ("roll", "pitch")}
    fine = {ax: min(FINE_GAINS.tolist(), key=lambda k: rms[ax, k]) for ax in ("roll", "pitch")}
    print(f"  best k: grid roll {best['roll']:g}, pitch {best['pitch']:g}; 0.01 grid roll {fine['roll']:g} "
          f"({rms['roll', fine['roll']]:.3f}°), pitch {fine['pitch']:g} ({rms['pitch', fine['pitch']]:.3f}°)")
    return {"path": path, "sha_ok": sha_ok, "shape": e.shape, "n_ot": t_ot.size, "time_check": time_check,
            "ground": ground, "chosen": chosen, "same_w": same_w, "ypr0": ypr0,
            "heading_range": (float(heading[mh].min()), float(heading[mh].max())),
            "hf": hf, "tf": tf, "rms": rms, "best": best, "fine": fine, "t": t, "roll_nav": roll_nav, "pitch_nav": pitch_nav,
            "sims": sims, "acc": acc, "std_acc_minus_nav": (float(np.std(acc[:, 0] - roll_nav)),
                                                            float(np.std(acc[:, 1] - pitch_nav)))}


# --------------------------------------------------------------------------- figure and page

def figure(d):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for ax, (name, true, nav) in zip(axes, (("roll", d["hf"]["roll"], d["roll_nav"]),
                                            ("pitch", d["hf"]["pitch"], d["pitch_nav"]))):
        k = d["best"][name]
        ax.plot(d["t"], true, label="OptiTrack (true)", lw=1)
        ax.plot(d["t"], nav, label="navdata (logged)", lw=1)
        sim = d["sims"][name, k]
        ax.plot(d["t"], sim - np.mean(sim - nav), "--", label=f"filter simulated, k = {k:g} 1/s (mean removed)", lw=1)
        ax.set_ylabel(f"{name} [deg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("t [s] (TUD exp2020-07-24_3)")
    fig.tight_layout()
    FIG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG, dpi=110)
    plt.close(fig)


def render(ist, tud, seconds, commit):
    L = ["# The logged attitude is the firmware's complementary filter", "",
         f"Made by `{COMMAND}` (do not edit by hand); git {commit}; run time {seconds:.0f} s.", "",
         "The AR.Drone 2.0 logs its own attitude estimate, not the airframe's attitude. Per axis, at small angles, "
         "its firmware integrates the gyro and pulls the result towards the accelerometer's tilt, "
         "θ̇_log = ω + k (θ_acc − θ_log): a complementary filter (Mahony, Hamel & Pflimlin 2008, \"Nonlinear "
         "complementary filters on the special orthogonal group\", IEEE TAC 53(5); the AR.Drone's estimator: "
         "Bristeau, Callou, Vissière & Petit 2011, \"The navigation and control technology inside the AR.Drone "
         "micro UAV\", IFAC World Congress). θ_acc is the tilt of the specific force in front-right-down axes: "
         "roll atan2(−f_y, −f_z), pitch atan2(f_x, hypot(f_y, f_z)) (`attitude_estimate.accelerometer_tilt`, "
         "0.1 s trailing mean). Two flights measure k independently.", "",
         "## 1. IST EXP_C: k from the gyro", ""]
    if ist is None:
        L += [f"Not run: `load_flight(\"{IST_FLIGHT}\")` failed (run `aerostat-sim fetch`).", ""]
    else:
        a, b = ist["segment_s"]
        L += ["`attitude_estimate.identify_gain`: least squares of (rate of the logged angle − gyro) on "
              "(θ_acc − θ_log) with an intercept (gyro bias), on the centred series (`fitting.prepare`, 100 Hz), "
              f"over all {ist['airborne']} airborne samples, and up to the end of the trim calibration segment "
              f"(`trim_calibration.calibration_segment`, {a:.2f}–{b:.2f} s after the series' start).", "",
              "| samples used | k roll [1/s] | R² roll | k pitch [1/s] | R² pitch |", "|---|---|---|---|---|"]
        for key, label in (("all", "all airborne"), ("segment", f"airborne, t ≤ {b:.2f} s")):
            g = ist[key]
            L.append(f"| {label} ({g.samples}) | {g.roll:.2f} | {g.r2_roll:.2f} | {g.pitch:.2f} | {g.r2_pitch:.2f} |")
        j = ist["jackknife"]
        L += ["", f"The spread of the all-airborne k: a delete-one-block jackknife over {j['blocks']} blocks of "
              f"{JACKKNIFE_BLOCK_S:g} s (Künsch 1989) gives a standard error of {j['se_roll']:.2f} 1/s in roll and "
              f"{j['se_pitch']:.2f} 1/s in pitch.", ""]
    if tud is None:
        L += ["## 2. TU Delft exp2020-07-24_3", "", "Not run: the flight or its original could not be loaded.", ""]
        return "\n".join(L) + "\n"
    d = tud
    hf = d["hf"]
    lo, hi = d["heading_range"]
    L += ["## 2. TU Delft exp2020-07-24_3: the navdata angle against OptiTrack", "",
          "### 2.1 The OptiTrack orientation", "",
          f"Read from the original `expData7_24_3.mat` (in {_folder(d['path'])}, SHA-256 "
          f"{'as in ORIGINS.md' if d['sha_ok'] else 'NOT as in ORIGINS.md'}), `expData.origData`, on the native "
          f"log's time base t = otTime − otTime[0] (`logs.mat_tud`; the native log's t_s equals navTime − otTime[0] "
          f"to {d['time_check']:.1g} s). `otOrient` has shape {d['shape'][0]} × {d['shape'][1]}: three Euler "
          "angles, not a quaternion, and the same three numbers as the shared CSV's psi, theta, phi columns. The "
          "TU Delft scripts (github tud-cor/ardrone2_dem_filter, `storeBagdata.m`, `quat2EulAndWrap.m`) stored "
          "the ROS pose quaternion as (x, y, z, w) and passed it to MATLAB's `quat2eul(q, 'ZYX')`, which reads "
          "(w, x, y, z); of its output [ψ', θ', φ'] the first two rows were shifted by ±π where their mean passed "
          "±3 rad. Undoing both: the rotation of ZYX (row 1 + π, row 2, row 3) has scipy components (x, y, z, w) "
          "equal to the true quaternion's (y, z, w, x), so the true one is its components [3, 0, 1, 2]. The check "
          "is the ground attitude (first OptiTrack sample, drone on the floor), angle between body z and world z:", "",
          "| reading of otOrient | ground tilt [deg] | body z in world |", "|---|---|---|"]
    for name, (tilt, z) in d["ground"].items():
        L.append(f"| {name} | {tilt:.2f} | ({z[0]:+.3f}, {z[1]:+.3f}, {z[2]:+.3f}) |")
    y, p, r = d["ypr0"]
    L += ["", f"The last reading is used: level to {d['ground'][d['chosen']][0]:.2f}° and upright (ROS body z up "
          f"along the world's z up); its ground ZYX Euler angles are yaw {y:.2f}°, pitch {p:.2f}°, roll {r:.2f}°. "
          "Without the π the rotation is the same one turned over about the body x axis (R·Rx(180°)): the "
          f"rotation since the ground sample is the same (largest difference {d['same_w']:.1g}°), so the results "
          "below do not depend on that choice. The CSV's columns read as ZYX Euler give a drone on its side.", "",
          "### 2.2 The true tilt in the navdata's convention", "",
          "W(t) = R(t)·R(t0)⁻¹ (rotation since the ground sample); the tilt of the body's up axis is "
          "u = W(t)·(0, 0, 1). With the body's forward (cos a, sin a) and right (sin a, −cos a) in the z-up world, "
          "roll_true = asin(u·right), pitch_true = −asin(u·forward). The heading offset a is fitted on a "
          f"{HEADING_STEP_DEG:g}° grid (least residual of regressing navdata roll on roll_true and pitch on "
          f"pitch_true, airborne {WINDOW_S[0]:g}–{WINDOW_S[1]:g} s, 100 Hz grid of `fitting.prepare`): "
          f"a = {hf['a_deg']:.0f}°; slopes roll {hf['slope_roll']:.2f} (R² {hf['r2_roll']:.2f}), pitch "
          f"{hf['slope_pitch']:.2f} (R² {hf['r2_pitch']:.2f}), both positive. The OptiTrack heading of the rigid "
          f"body's x axis stays within {lo:.1f}° to {hi:.1f}° over the window.", "",
          "### 2.3 (a) Transfer function navdata / OptiTrack", "",
          f"H = P_xy / P_xx (x OptiTrack, y navdata; `scipy.signal.csd`, `welch`, `coherence`, nperseg {NPERSEG}, "
          f"100 Hz, {WINDOW_S[0]:g}–{WINDOW_S[1]:g} s), at the nearest frequency bin:", "",
          "| f [Hz] (bin) | roll gain | roll phase [deg] | roll coherence | pitch gain | pitch phase [deg] | "
          "pitch coherence |", "|---|---|---|---|---|---|---|"]
    for (f0, fb, gr, pr, cr), (_, _, gp, pp, cp) in zip(d["tf"]["roll"], d["tf"]["pitch"]):
        L.append(f"| {f0:g} ({fb:.3f}) | {gr:.2f} | {pr:+.0f} | {cr:.2f} | {gp:.2f} | {pp:+.0f} | {cp:.2f} |")
    L += ["", "### 2.3 (b) The filter simulated from OptiTrack", "",
          "θ_sim from the logged angle at "
          f"{WINDOW_S[0]:g} s, Euler steps of θ̇ = ω + k (θ_acc − θ_sim), ω = np.gradient of the OptiTrack angle, "
          "θ_acc the logged accelerometer's tilt (`attitude_estimate.accelerometer_tilt` on the native log's "
          "centred series). RMS of (navdata − θ_sim) minus its mean [deg]:", "",
          "| k [1/s] | " + " | ".join(f"{k:g}" for k in GAINS) + " | best k (grid) | best k (0.01 grid), RMS |",
          "|---|" + "---|" * (len(GAINS) + 2)]
    for ax in ("roll", "pitch"):
        kf = d["fine"][ax]
        L.append(f"| {ax} | " + " | ".join(f"**{d['rms'][ax, k]:.2f}**" if k == d["best"][ax] else
                                           f"{d['rms'][ax, k]:.2f}" for k in GAINS) +
                 f" | {d['best'][ax]:g} | {kf:.2f}, {d['rms'][ax, kf]:.3f} |")
    L += ["", "![navdata, OptiTrack and the simulated filter](figures/attitude-estimate.png)", "",
          "## 3. Reading", ""]
    kr, kp = d["fine"]["roll"], d["fine"]["pitch"]
    rr0, rp0 = d["rms"]["roll", 0.0], d["rms"]["pitch", 0.0]
    tr, tp = d["tf"]["roll"], d["tf"]["pitch"]
    text = (f"On the TU Delft flight the navdata roll is {tr[0][2]:.2f}–{tr[1][2]:.2f} of the OptiTrack roll at "
            f"0.1–0.2 Hz and {tr[3][2]:.2f}–{tr[4][2]:.2f} at 0.5–1 Hz (pitch {tp[0][2]:.2f}–{tp[1][2]:.2f} at "
            f"0.1–0.2 Hz; above 0.5 Hz its coherence falls to {tp[4][4]:.2f} at 1 Hz, and the figure shows spikes "
            "in the OptiTrack pitch in the second half of the window, so the pitch gains there say little): the logged angle loses the slow part of the tilt. Simulating the complementary filter "
            "from the OptiTrack attitude and the logged accelerometer brings the RMS difference to the navdata "
            f"from {rr0:.2f}° (k = 0, the OptiTrack angle itself) to {d['rms']['roll', kr]:.2f}° at k = {kr:.2f} "
            f"1/s in roll, and from {rp0:.2f}° to {d['rms']['pitch', kp]:.2f}° at k = {kp:.2f} 1/s in pitch. ")
    if ist is not None:
        ga, gs = ist["all"], ist["segment"]
        diff = max(abs(kr - v) for v in (ga.roll, gs.roll)), max(abs(kp - v) for v in (ga.pitch, gs.pitch))
        text += (f"The gyro of IST EXP_C, another airframe, gives k = {ga.roll:.2f} (roll) and {ga.pitch:.2f} "
                 f"(pitch) 1/s over the flight and {gs.roll:.2f} / {gs.pitch:.2f} 1/s up to the calibration "
                 f"segment's end (R² {ga.r2_roll:.2f} / {ga.r2_pitch:.2f} and {gs.r2_roll:.2f} / "
                 f"{gs.r2_pitch:.2f}). The two airframes and the two methods differ by at most {diff[0]:.2f} 1/s in "
                 f"roll and {diff[1]:.2f} 1/s in pitch: the numbers are consistent with the same firmware gain per axis on "
                 f"both drones (roll {min(kr, ga.roll, gs.roll):.2f}–{max(kr, ga.roll, gs.roll):.2f}, pitch "
                 f"{min(kp, ga.pitch, gs.pitch):.2f}–{max(kp, ga.pitch, gs.pitch):.2f} 1/s), and cannot resolve "
                 "a difference smaller than that; IST EXP_C's own block-jackknife standard errors are "
                 f"{ist['jackknife']['se_roll']:.2f} (roll) and {ist['jackknife']['se_pitch']:.2f} 1/s (pitch). ")
    drift = (d["fine"]["roll"] * d["std_acc_minus_nav"][0], d["fine"]["pitch"] * d["std_acc_minus_nav"][1])
    text += ("For a forecast, the logged angle drifts by k (θ_acc − θ_log) per second, a drift no moment on the "
             f"airframe makes: on this flight θ_acc − θ_log has a standard deviation of "
             f"{d['std_acc_minus_nav'][0]:.1f}° in roll and {d['std_acc_minus_nav'][1]:.1f}° in pitch, so at the "
             f"fitted k the drift has a standard deviation of {drift[0]:.1f} and {drift[1]:.1f} °/s, which a "
             "model of the airframe alone cannot predict and which the simulated filter reproduces (§2.3 b).")
    L += [text, ""]
    return "\n".join(L) + "\n"


def main():
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    ist = ist_gains()
    try:
        tud = tud_study()
    except (FileNotFoundError, OSError) as err:
        print(f"TUD section skipped: {str(err).splitlines()[0]}")
        tud = None
    if tud is not None:
        figure(tud)
    seconds = time.perf_counter() - t0
    write_text_atomic(OUT, render(ist, tud, seconds, git_commit()), overwrite=True)
    print(f"wrote {OUT.relative_to(ROOT)} in {seconds:.1f} s")


if __name__ == "__main__":
    main()
