"""Synthetic inputs for the sensor-model tests (``vertical_speed``, ``attitude_estimate``).

A minimal causal ``LogSeries`` on a uniform grid, and a stand-in log whose ``data`` holds only
the accelerometer (and, optionally, gyro) columns those modules read.
"""

from __future__ import annotations

import types

import numpy as np
import pandas as pd

from aerostat_uav.fitting import LogSeries


def _full(v, n):
    return np.broadcast_to(np.asarray(v, float), (n,)).copy()


def grid_series(n, dt, *, altitude=None, vz=None, roll=0.0, pitch=0.0, yaw=0.0, rates=None, airborne=None,
                causal=True, t=None, angles_measured=False) -> LogSeries:
    """A LogSeries of ``n`` samples every ``dt`` [s] (angles [rad], scalars broadcast); the
    measured channels are the altitude (default 0.5 m) and, with ``angles_measured``, roll and pitch."""
    t = np.arange(n) * dt if t is None else t
    roll, pitch = _full(roll, n), _full(pitch, n)
    measured = {"altitude_m": np.full(n, 0.5) if altitude is None else np.asarray(altitude, float)}
    if angles_measured:
        measured |= {"roll_deg": np.degrees(roll), "pitch_deg": np.degrees(pitch)}
    return LogSeries(name="synthetic", dt=dt, t=t, pwm=np.zeros((n, 4)), battery_v=np.full(n, 11.1),
                     measured=measured, roll=roll, pitch=pitch, yaw=_full(yaw, n),
                     rates=np.zeros((n, 3)) if rates is None else np.asarray(rates, float),
                     vz=np.zeros(n) if vz is None else np.asarray(vz, float),
                     airborne=np.ones(n, bool) if airborne is None else np.asarray(airborne, bool),
                     has_battery=False, causal=causal)


def sensor_log(t, fx, fy, fz, gyro_x=None, gyro_y=None):
    """A log stand-in: the body specific force [m s⁻²] (and gyro x, y [deg/s]) at times ``t`` [s]."""
    n = len(t)
    cols = {"t_s": t, "acc_x_mps2": _full(fx, n), "acc_y_mps2": _full(fy, n), "acc_z_mps2": _full(fz, n)}
    if gyro_x is not None:
        cols |= {"gyro_x_dps": _full(gyro_x, n), "gyro_y_dps": _full(gyro_y, n)}
    return types.SimpleNamespace(data=pd.DataFrame(cols))
