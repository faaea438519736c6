"""Benchmark the window forecasts of docs/validation.md §3b on the TU Delft flight (repository data).

Run:  python scripts/bench_forecast.py [--repeat 7] [--horizon 0.5]

Times one prediction of every scored window (windows every 0.25 s, 100 Hz grid, causal series)
with the plain model (``fitting.predict_windows``), the moment observer's disturbance held
(``moment_observer.predict_windows_disturbed``) and reverting to its slow mean
(``disturbance_forecast``, τ 0.25 / 0.1 s), and the cost of estimating the disturbance itself
(``moment_observer.disturbance_acceleration``, 0.5 s and 3 s memories), and the two sensor
models of the headline row: the accelerometer-aided vertical speed over the whole flight
(``vertical_speed.accelerometer_vertical_speed``, one setting and the tuner's grid batched) and
the firmware filter applied to the held prediction (``attitude_estimate.estimated_angles``). Each figure is the
median wall time and the median CPU time of this process over ``--repeat`` runs, after a
warm-up of every path, with the machine and the load (``os.getloadavg`` before and after). Measurements, not
tests: no target is set for them; a forecast that costs more than the held one must say so.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))  # scripts/bench_simulation.py's timer

from aerostat_uav import disturbance_forecast as dfc  # noqa: E402
from aerostat_uav import attitude_estimate as ae, fitting, moment_observer as mo, presets  # noqa: E402
from aerostat_uav import vertical_speed as vsp  # noqa: E402
from aerostat_uav.fitting.scoring import score_windows  # noqa: E402
from aerostat_uav.logs import read_log  # noqa: E402
from bench_simulation import timed  # noqa: E402  (scripts/: the same median wall and CPU timer)

LOG = Path(__file__).resolve().parents[1] / "flightdata" / "ardrone2_tud" / "exp2020-07-24_3.csv"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--horizon", type=float, default=0.5)
    args = ap.parse_args(argv)
    vehicle = presets.get("ardrone2_measured")
    with warnings.catch_warnings():  # the log's one time gap is known (docs/validation.md §1)
        warnings.simplefilter("ignore")
        log = read_log(LOG)
    s = fitting.prepare(log, 100.0, vehicle.battery.voltage_v, name="TUD", causal=True)
    n, starts = score_windows(s, args.horizon, 0.25)
    fast = mo.disturbance_acceleration(vehicle, s, starts)
    slow = dfc.slow_disturbance(vehicle, s, starts, fast, 3.0)
    a_up, tilt = vsp.world_up_acceleration(s, log), ae.accelerometer_tilt(s, log)
    grid = [vsp.VerticalNoise(*p) for p in itertools.product(*vsp.NOISE_GRID)]
    held = mo.predict_windows_disturbed(vehicle, s, starts, n, fast, True)
    print(f"{platform.platform()}, {os.cpu_count()} CPUs; python {platform.python_version()}; "
          f"load {os.getloadavg()[0]:.2f}")
    print(f"{LOG.name}: {starts.size} windows of {n} steps ({args.horizon:g} s at 100 Hz)")
    rows = {
        "plain model": lambda: fitting.predict_windows(vehicle, s, starts, n),
        "observer, held": lambda: mo.predict_windows_disturbed(vehicle, s, starts, n, fast, True),
        "observer, reverting (τ 0.25 / 0.1 s)": lambda: mo.predict_windows_disturbed(
            vehicle, s, starts, n, fast, True, toward=slow, decay_s=(0.25, 0.1)),
        "disturbance estimate, 0.5 s memory": lambda: mo.disturbance_acceleration(vehicle, s, starts),
        "disturbance estimate, 3 s memory": lambda: mo.disturbance_acceleration(vehicle, s, starts, 3.0),
        f"vertical speed filter, whole flight ({s.t.size} samples)": lambda: vsp.accelerometer_vertical_speed(
            s, a_up, vsp.DEFAULT_NOISE),
        f"  the same, {len(grid)} settings batched": lambda: vsp.accelerometer_vertical_speed(s, a_up, grid),
        "firmware filter on the held prediction": lambda: ae.estimated_angles(held, s, starts, tilt, ae.DEFAULT_GAIN),
    }
    for fn in rows.values():  # every path once first: the first calls fill the package's caches
        fn()
    for label, fn in rows.items():
        wall, cpu = timed(fn, args.repeat)
        print(f"  {label:40s} {wall * 1e3:7.1f} ms wall, {cpu * 1e3:7.1f} ms CPU")
    print(f"load after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
