"""Scenarios and the runner around ``scipy.integrate.solve_ivp``.

A :class:`Scenario` says how the flight starts (trimmed hover, on the ground with the
rotors at rest, in the air with the rotors off, or released in the air with a given
attitude and velocity, :class:`Release`), what the controller is asked to do and when
(piecewise-constant set-points), and the wind. :func:`simulate` integrates plant and
controller together, segment by segment between set-point changes so that the solver
never steps across a discontinuity, and returns a :class:`SimulationResult`.

``simulate`` can also fly a plant that is not the vehicle the controller was designed
for (``true_vehicle``: how real data is made when the model is wrong), on a battery
whose voltage changes (``voltage``) and under an external force and moment
(``external_wrench``); :meth:`SimulationResult.to_flightlog` turns the result into a
flight log as a sensor would record it (``synthetic_log``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from .closed_loop import (CONTROLLER_STATE_NAMES, RateGuardTripped, controller_pwm, design_controller,  # noqa: F401 (re-exported)
                          make_closed_loop_jacobian, make_closed_loop_rhs, make_controller, make_open_loop_rhs,
                          plant_parts)
from .forcing import LinearVoltage, voltage_function  # noqa: F401 (LinearVoltage re-exported)
from .lean_lsoda import LeanLSODA, lean_lsoda_available, sample_dense_output as _sample
from .frames import body_to_world, euler_from_quaternion, euler_from_quaternion_scalar, world_to_body
from .params import Vehicle
from .plant import STATE_NAMES, Wind, hover_rotor_speed, initial_state, mass_properties, rotor_signals
from .validation import ParameterError, check_choice, check_range

START_KINDS = ("hover", "ground", "air_rotors_off", "release")
CHANNELS = ("altitude_m", "roll_deg", "pitch_deg", "yaw_deg")
#: The ``solve_ivp`` methods that use a Jacobian (given one, they do not difference ``f``).
IMPLICIT_METHODS = ("LSODA", "BDF", "Radau")
#: A body rate beyond this is a diverging simulation, not a flight. [rad s⁻¹]
DIVERGENCE_RATE_RADPS = 200.0
#: How far :func:`simulate` with its defaults may be from a tight reference (DOP853, rtol
#: 1e-10, atol 1e-12), as the largest difference over the output samples: position [m],
#: attitude [deg], rotor speed [rad s⁻¹], PWM [counts]. Stated physically, far below what
#: a sensor or the command's own resolution (0-255 from a 9-bit motor board) can tell;
#: ``tests/test_closed_loop.py`` and ``scripts/bench_simulation.py --accuracy`` hold the
#: runner to it.
ACCURACY_TOLERANCE = {"position_m": 1e-4, "attitude_deg": 1e-3, "rotor_radps": 5e-2, "pwm": 5e-2}
#: :func:`simulate`'s absolute tolerance per state, each in the state's unit and about a
#: hundredth of :data:`ACCURACY_TOLERANCE` or less: position and velocity 1e-6 [m, m s⁻¹],
#: quaternion 1e-7 [-] (1e-5°), body rates 1e-6 [rad s⁻¹], rotor speeds 1e-3 [rad s⁻¹],
#: controller states 1e-6 [N, N m, m, rad]. The former single 1e-8 for all asked
#: 1e-8 rad/s of a 300 rad/s rotor and 1e-8 m of a position: over the 17 flights of
#: ``scripts/bench_simulation.py --study`` it took 35 % more right-hand-side calls for
#: errors that both keep within a half of the stated tolerance.
STATE_ATOL = (1e-6,) * 6 + (1e-7,) * 4 + (1e-6,) * 3 + (1e-3,) * 4 + (1e-6,) * len(CONTROLLER_STATE_NAMES)
_LEAN_LSODA = lean_lsoda_available()
#: A gust or segment wind shorter than this many ``max_step`` is made a segment boundary.
CUT_STEPS = 10


class SimulationError(RuntimeError):
    """The integration failed or diverged; the message names the time and the state."""


@dataclass(frozen=True)
class Step:
    """A set-point change: at ``time_s`` [s], ``channel`` becomes ``value`` [channel unit]."""

    time_s: float
    channel: str
    value: float

    def __post_init__(self):
        check_range("Step.time_s", self.time_s, 0.0, 1e6)
        check_choice("Step.channel", self.channel, CHANNELS)
        check_range("Step.value", self.value, -1e4, 1e4)


@dataclass(frozen=True)
class Release:
    """An in-air start: the state the vehicle is let go in.

    Parameters
    ----------
    altitude_m : float
        Height of the drone's CG above the ground. [m]
    roll_deg, pitch_deg, yaw_deg : float
        ZYX attitude at release. [deg]
    velocity_ned_mps : tuple of 3 floats
        Ground velocity at release, north-east-down (world frame). [m s⁻¹]
    rates_dps : tuple of 3 floats
        Body rates p, q, r at release. [deg s⁻¹]
    controlled : bool
        True: the controller flies from the release on, the rotors spinning at the
        plant's hover speed; False: rotors at rest and no controller (a free swing).
    """

    altitude_m: float = 1.0
    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    yaw_deg: float = 0.0
    velocity_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rates_dps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    controlled: bool = True

    def __post_init__(self):
        check_range("Release.altitude_m", self.altitude_m, 0.0, 1e4)
        check_range("Release.roll_deg", self.roll_deg, -180.0, 180.0)
        check_range("Release.pitch_deg", self.pitch_deg, -90.0, 90.0)
        check_range("Release.yaw_deg", self.yaw_deg, -180.0, 180.0)
        for name in ("velocity_ned_mps", "rates_dps"):
            value = getattr(self, name)
            if len(value) != 3:
                raise ParameterError(f"Release.{name} = {value!r}: allowed three numbers")
            for i, x in enumerate(value):
                check_range(f"Release.{name}[{i}]", x, -1e3, 1e3)


@dataclass(frozen=True)
class Scenario:
    """One flight to simulate.

    Parameters
    ----------
    name : str
    duration_s : float
        [s]
    start : str
        ``hover`` (trimmed at ``start_altitude_m``), ``ground`` (resting, rotors at rest),
        ``air_rotors_off`` (released at ``start_altitude_m``, no control) or ``release``
        (the state of ``initial``).
    start_altitude_m : float
        [m]
    altitude_ref_m : float
        Initial altitude set-point. [m]
    steps : tuple of Step
        Set-point changes.
    wind : Wind
    output_rate_hz : float
        Sample rate of the returned time series. [Hz]
    initial : Release or None
        The release state; required with ``start="release"``, refused otherwise.
    """

    name: str
    duration_s: float = 10.0
    start: str = "hover"
    start_altitude_m: float = 1.0
    altitude_ref_m: float = 1.0
    steps: tuple[Step, ...] = ()
    wind: Wind = field(default_factory=Wind)
    output_rate_hz: float = 50.0
    initial: Release | None = None

    def __post_init__(self):
        check_range("Scenario.duration_s", self.duration_s, 0.0, 1e5, lo_open=True)
        check_choice("Scenario.start", self.start, START_KINDS)
        check_range("Scenario.start_altitude_m", self.start_altitude_m, 0.0, 1e4)
        check_range("Scenario.altitude_ref_m", self.altitude_ref_m, 0.0, 1e4)
        check_range("Scenario.output_rate_hz", self.output_rate_hz, 0.0, 1e4, lo_open=True)
        if (self.start == "release") != (self.initial is not None):
            raise ParameterError(f"Scenario.initial = {self.initial!r} with start {self.start!r}: "
                                 "a Release goes with start 'release', and only there")
        if self.initial is not None and not isinstance(self.initial, Release):
            raise ParameterError(f"Scenario.initial must be a Release, got {type(self.initial).__name__}")

    @property
    def controlled(self) -> bool:
        if self.start == "release":
            return self.initial.controlled
        return self.start != "air_rotors_off"

    def with_duration(self, duration_s: float) -> "Scenario":
        return replace(self, duration_s=duration_s)


# --------------------------------------------------------------- the standard scenarios
def hover(duration_s=10.0, altitude_m=1.0) -> Scenario:
    """Trimmed hover at ``altitude_m`` [m]."""
    return Scenario("hover", duration_s, "hover", altitude_m, altitude_m)


def altitude_step(duration_s=10.0, altitude_m=1.0, step_m=1.0, at_s=1.0) -> Scenario:
    """Hover, then the altitude set-point rises by ``step_m`` [m] at ``at_s`` [s]."""
    return Scenario("altitude_step", duration_s, "hover", altitude_m, altitude_m,
                    (Step(at_s, "altitude_m", altitude_m + step_m),))


def takeoff(duration_s=10.0, altitude_m=1.0) -> Scenario:
    """From rest on the ground, rotors spinning up, to ``altitude_m`` [m] (dissertation Fig. 18)."""
    return Scenario("takeoff", duration_s, "ground", 0.0, altitude_m)


def buoyancy_only(duration_s=10.0, altitude_m=1.0) -> Scenario:
    """Released at ``altitude_m`` [m] with the rotors off: buoyancy and gravity only (Fig. 17)."""
    return Scenario("buoyancy_only", duration_s, "air_rotors_off", altitude_m, altitude_m)


def attitude_step(duration_s=10.0, altitude_m=1.0, channel="roll_deg", step_deg=5.0, at_s=1.0) -> Scenario:
    """Hover, then a roll (or pitch) set-point step of ``step_deg`` [deg] at ``at_s`` [s]."""
    return Scenario("attitude_step", duration_s, "hover", altitude_m, altitude_m, (Step(at_s, channel, step_deg),))


def tilt_steps(duration_s=10.0, altitude_m=1.0, step_deg=4.0) -> Scenario:
    """Hover through alternating roll and pitch set-point steps of about ``step_deg`` [deg], back to
    level by 9 s: a tilt that changes within every half second, which a stiffness fit needs (a
    constant tilt's moment is a constant, and the moment observer takes it up)."""
    a = float(step_deg)
    steps = ((2.0, "roll_deg", a), (3.5, "pitch_deg", -a), (5.0, "roll_deg", -0.75 * a),
             (6.5, "pitch_deg", 0.75 * a), (8.0, "roll_deg", 0.0), (9.0, "pitch_deg", 0.0))
    return Scenario("tilt_steps", duration_s, "hover", altitude_m, altitude_m,
                    tuple(Step(t, ch, v) for t, ch, v in steps if t < duration_s))


def gust(duration_s=10.0, altitude_m=1.0, speed_mps=2.0, at_s=2.0, length_s=2.0) -> Scenario:
    """Hover through a 1−cos gust from the north of peak ``speed_mps`` [m/s] (blowing south)."""
    return Scenario("gust", duration_s, "hover", altitude_m, altitude_m,
                    wind=Wind(gust_ned=(-speed_mps, 0.0, 0.0), gust_start_s=at_s, gust_duration_s=length_s))


def release(duration_s=10.0, altitude_m=1.0, roll_deg=0.0, pitch_deg=0.0, yaw_deg=0.0,
            velocity_ned_mps=(0.0, 0.0, 0.0), rates_dps=(0.0, 0.0, 0.0), controlled=True,
            altitude_ref_m=None) -> Scenario:
    """Let go in the air at ``altitude_m`` [m], tilted [deg] and moving [m/s] as given.

    ``controlled`` flies it back to ``altitude_ref_m`` (default the release altitude) and
    level; otherwise the rotors are off and it swings and falls (or rises) freely.
    """
    initial = Release(altitude_m, roll_deg, pitch_deg, yaw_deg, tuple(velocity_ned_mps), tuple(rates_dps),
                      controlled)
    ref = altitude_m if altitude_ref_m is None else altitude_ref_m
    return Scenario("release", duration_s, "release", altitude_m, ref, initial=initial)


SCENARIOS = {
    "hover": hover,
    "altitude_step": altitude_step,
    "takeoff": takeoff,
    "buoyancy_only": buoyancy_only,
    "attitude_step": attitude_step,
    "gust": gust,
}


def get_scenario(name: str, duration_s: float = 10.0) -> Scenario:
    """A standard scenario by name."""
    if name not in SCENARIOS:
        raise ParameterError(f"unknown scenario {name!r}: choose one of {', '.join(SCENARIOS)}")
    return SCENARIOS[name](duration_s=duration_s)


# --------------------------------------------------------------- closed loop
def _segments(scenario: Scenario):
    """Yield ``(t0, t1, refs)`` for each interval of constant set-points."""
    refs = {"altitude_m": scenario.altitude_ref_m, "roll_deg": 0.0, "pitch_deg": 0.0, "yaw_deg": 0.0}
    t0 = 0.0
    for step in sorted(scenario.steps, key=lambda s: s.time_s):
        if step.time_s >= scenario.duration_s:
            break
        if step.time_s > t0:
            yield t0, step.time_s, dict(refs)
            t0 = step.time_s
        refs[step.channel] = step.value
    yield t0, scenario.duration_s, dict(refs)


def _forcing_edges(scenario: Scenario, plant_vehicle: Vehicle, max_step: float) -> list[float]:
    """Times [s] where the forcing starts or stops: the 1−cos gust's start and end, the edges
    of a segment wind (``EffectSettings.wind_window_s``), for each window shorter than
    :data:`CUT_STEPS` steps of ``max_step`` [s].

    A restart costs LSODA more than the kink it removes (``scripts/bench_simulation.py
    --study``: over five gusts of 2 s, a quarter more right-hand-side calls), so a window
    the steps resolve anyway is not cut; with ``max_step=inf`` a quiet hover's steps are seconds long and would
    jump over the gust entirely.
    """
    w = scenario.wind
    windows = [(w.gust_start_s, w.gust_start_s + w.gust_duration_s)] if any(w.gust_ned) else []
    fx = plant_vehicle.effects
    if fx.wind_ne_mps is not None and fx.wind_window_s is not None:
        windows.append(tuple(fx.wind_window_s))
    edges = {t for a, b in windows if max_step * CUT_STEPS > b - a for t in (a, b)}
    return sorted(t for t in edges if 0.0 < t < scenario.duration_s)


def _pieces(scenario: Scenario, edges):
    """:func:`_segments` cut further at ``edges`` [s]: ``(t0, t1, refs)``, refs unchanged across a cut."""
    for t0, t1, refs in _segments(scenario):
        cuts = [t for t in edges if t0 < t < t1]
        for a, b in zip([t0, *cuts], [*cuts, t1]):
            yield a, b, refs


def initial_conditions(vehicle: Vehicle, scenario: Scenario) -> np.ndarray:
    """Full initial state (plant, then controller) for the scenario's start.

    ``vehicle`` is the plant's (the true vehicle when it differs from the controller's):
    the hover trim and the ground's static deflection are physics.
    """
    if scenario.start == "hover":
        omega = hover_rotor_speed(vehicle)
        plant = initial_state(position_ned=(0.0, 0.0, -scenario.start_altitude_m), rotor_speeds=(omega,) * 4)
    elif scenario.start == "ground":
        from .plant import GROUND_FREQUENCY_HZ

        mp = mass_properties(vehicle)
        k = mp.rigid_mass * (2 * math.pi * GROUND_FREQUENCY_HZ) ** 2
        sag = max(vehicle.net_weight_n, 0.0) / k  # static deflection of the contact spring
        plant = initial_state(position_ned=(0.0, 0.0, sag))
    elif scenario.start == "release":
        plant = _release_state(vehicle, scenario.initial)
    else:
        plant = initial_state(position_ned=(0.0, 0.0, -scenario.start_altitude_m))
    if not scenario.controlled:
        return plant
    ctrl = np.zeros(len(CONTROLLER_STATE_NAMES))
    # Each loop's filtered measurement starts at the measurement: no derivative kick.
    roll, pitch, yaw = euler_from_quaternion_scalar(*plant[6:10].tolist())
    ctrl[1] = -plant[2]
    ctrl[3], ctrl[5] = roll, pitch
    ctrl[7] = (yaw + math.pi) % (2.0 * math.pi) - math.pi  # the yaw loop filters ψ − ψ_ref, ψ_ref = 0 at t = 0
    return np.concatenate([plant, ctrl])


def _release_state(vehicle: Vehicle, r: Release) -> np.ndarray:
    """Plant state of an in-air release: attitude, world velocity turned into body axes."""
    euler = tuple(math.radians(a) for a in (r.roll_deg, r.pitch_deg, r.yaw_deg))
    q = initial_state(euler_rad=euler)[6:10].tolist()
    v_body = world_to_body(q, r.velocity_ned_mps)
    omega = hover_rotor_speed(vehicle) if r.controlled else 0.0
    return initial_state(position_ned=(0.0, 0.0, -r.altitude_m), velocity_body=tuple(float(x) for x in v_body),
                         euler_rad=euler, rates=tuple(math.radians(x) for x in r.rates_dps),
                         rotor_speeds=(omega,) * 4)


# --------------------------------------------------------------- result
@dataclass
class SimulationResult:
    """Time series of one simulation, with the vehicle and scenario that made it.

    ``time`` [s] (n,), ``states`` (n, n_states) in the layout of ``state_names``;
    ``pwm`` (n, 4) the commanded motor PWM [0-255]; ``success`` and ``message`` as from
    ``solve_ivp``; ``nfev`` right-hand-side calls. ``vehicle`` is the controller's (the
    model); ``true_vehicle`` the plant that flew (the same unless ``simulate`` was given
    another); ``battery_v`` (n,) the battery voltage at each sample [V]; ``work`` what
    the solver did beyond ``nfev``: the Jacobians it asked for (``njev``), those made
    afresh (``jacobians_made``, the others reused) and the plant and controller calls
    that made them.
    """

    vehicle: Vehicle
    scenario: Scenario
    time: np.ndarray
    states: np.ndarray
    state_names: tuple[str, ...]
    pwm: np.ndarray
    success: bool
    message: str
    nfev: int
    true_vehicle: Vehicle | None = None
    battery_v: np.ndarray | None = None
    work: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.true_vehicle is None:
            self.true_vehicle = self.vehicle
        if self.battery_v is None:
            self.battery_v = np.full(len(self.time), self.true_vehicle.battery.voltage_v)

    def to_dataframe(self) -> pd.DataFrame:
        """Tidy table, one row per output sample, units in the column names."""
        s = self.states
        v = self.true_vehicle  # thrust, current and power are the plant's
        q = (s[:, 6], s[:, 7], s[:, 8], s[:, 9])
        roll, pitch, yaw = euler_from_quaternion(*q)
        vn, ve, vd = body_to_world(q, (s[:, 3], s[:, 4], s[:, 5]))
        omega = s[:, 13:17]
        thrust, current, power = rotor_signals(v, omega, self.pwm, self.battery_v)
        data = {
            "t_s": self.time,
            "x_m": s[:, 0], "y_m": s[:, 1], "altitude_m": -s[:, 2],
            "vn_mps": vn, "ve_mps": ve, "vz_mps": -vd,
            "roll_deg": np.degrees(roll), "pitch_deg": np.degrees(pitch), "yaw_deg": np.degrees(yaw),
            "p_dps": np.degrees(s[:, 10]), "q_dps": np.degrees(s[:, 11]), "r_dps": np.degrees(s[:, 12]),
        }
        for i in range(4):
            data[f"omega_{i + 1}_radps"] = omega[:, i]
        for i in range(4):
            data[f"pwm_{i + 1}"] = self.pwm[:, i]
        data["thrust_N"] = thrust.sum(axis=1)
        data["buoyancy_N"] = np.full(len(self.time), v.buoyancy_n)
        data["motor_current_A"] = current.sum(axis=1)
        data["power_W"] = power.sum(axis=1)
        # What the battery delivers: the motors' electrical power at the battery voltage.
        data["battery_current_A"] = data["power_W"] / self.battery_v
        return pd.DataFrame(data)

    def to_flightlog(self, *, noise: dict | None = None, latency_s: float = 0.0, seed=None,
                     rate_hz: float | None = None, source: str = "aerostat-uav simulator"):
        """The flight as a sensor would log it, in the native format: a ``FlightLog``.

        See :func:`aerostat_uav.synthetic_log.flightlog_from_result` for the channels,
        the noise, the latency and the header (the vehicle and aerostat only, never the
        true plant's effects).
        """
        from .synthetic_log import flightlog_from_result

        return flightlog_from_result(self, noise=noise, latency_s=latency_s, seed=seed, rate_hz=rate_hz,
                                     source=source)


def _raise_failure(sol, what):
    events = [e for e in (sol.t_events or []) if len(e)]
    if events:  # the state where the event fired, not the last output sample before it
        i = next(k for k, e in enumerate(sol.t_events) if len(e))
        t, y = sol.t_events[i][-1], sol.y_events[i][-1]
    else:
        t = sol.t[-1] if sol.t.size else float("nan")
        y = sol.y[:, -1] if sol.y.size else []
    state = ", ".join(f"{n}={x:.4g}" for n, x in zip(STATE_NAMES, y))
    raise SimulationError(f"{what} at t = {t:.4f} s: {sol.message}; state: {state}")


def _crossed(g, direction=0):
    """Whether ``solve_ivp`` would see an event between consecutive samples of ``g``
    (``scipy.integrate._ivp.ivp.find_active_events``: ``direction`` −1 only falling)."""
    g0, g1 = g[:-1], g[1:]
    down = (g0 >= 0) & (g1 <= 0)
    return bool(np.any(down if direction < 0 else down | ((g0 <= 0) & (g1 >= 0))))


def _integrate(make_rhs, t_span, y0, events, options):
    """One segment with ``solve_ivp``, fast: no events, dense output.

    The solver's steps do not depend on the events, so the events are looked for
    afterwards at the step ends, as ``solve_ivp`` does after each step; the right-hand
    side is guarded so that a diverging run stops early. Whenever an event may have
    fired, a state is not finite or the solver failed, the segment is integrated again
    exactly as before, with the terminal events, for the same result or error.
    """
    try:
        sol = solve_ivp(make_rhs(DIVERGENCE_RATE_RADPS * math.sqrt(3.0)), t_span, y0, dense_output=True, **options)
    except RateGuardTripped:
        sol = None
    if sol is not None and sol.success and np.all(np.isfinite(sol.y)):
        y = sol.y
        rate = np.max(np.abs(y[10:13]), axis=0)
        if not _crossed(DIVERGENCE_RATE_RADPS - rate) and not (
                len(events) > 1 and _crossed(1.0 - 2.0 * (y[7] * y[7] + y[8] * y[8]), -1)):
            return sol
    return solve_ivp(make_rhs(None), t_span, y0, dense_output=True, events=events, **options)


def simulate(vehicle: Vehicle, scenario: Scenario, *, true_vehicle: Vehicle | None = None, voltage=None,
             external_wrench=None, method: str = "LSODA", rtol: float = 1e-6, atol=None,
             max_step: float = 0.2, solve_ivp_kwargs: dict | None = None) -> SimulationResult:
    """Simulate ``scenario`` with ``vehicle``.

    Parameters
    ----------
    vehicle : Vehicle
        The model: the controller is designed for it and mixes with it.
    true_vehicle : Vehicle, optional
        The plant that flies, when it differs from the model (other parameters, effects
        switched on): how real data is made when the model is wrong. Default ``vehicle``.
        The start (hover trim, ground deflection) is the true plant's.
    voltage : float or callable, optional
        Battery voltage [V]: a constant, or ``voltage(t) -> V`` (e.g. :class:`LinearVoltage`
        for a sagging pack). Default the true vehicle's nominal ``battery.voltage_v``.
    external_wrench : callable, optional
        ``external_wrench(t, state) -> (fx, fy, fz, mx, my, mz)``: a force [N] and moment
        [N m] in body axes about the body origin, acting on the plant beyond the model's
        (``state`` the full state as a list, the plant's 17 first; the controller does not
        see the wrench).
    method, rtol, atol, max_step
        Passed to ``solve_ivp``. ``atol`` None is :data:`STATE_ATOL`, one absolute
        tolerance per state in its own unit; a float applies to every state. ``max_step``
        [s] bounds the steps of a quiet hover, where LSODA would otherwise take seconds: a
        gust or segment wind shorter than ten of them is made a segment boundary
        (``_forcing_edges``), but an ``external_wrench`` or ``voltage`` profile that changes
        faster than ``max_step`` needs a smaller one. 0.2 s rather than the earlier 0.05 s:
        over the 17 flights of ``scripts/bench_simulation.py --study`` the right-hand-side
        calls fall by 5 % (a hover's by 60 %) and the largest error against the tight
        reference stays at half of :data:`ACCURACY_TOLERANCE`.
    solve_ivp_kwargs : dict, optional
        Further ``solve_ivp`` options.

    Raises
    ------
    SimulationError
        If the solver fails, a state becomes non-finite, or a body rate exceeds
        :data:`DIVERGENCE_RATE_RADPS` (a diverging loop). A vehicle lighter than air
        that rises is physics and is simply returned.
    """
    if not isinstance(vehicle, Vehicle):
        raise ParameterError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    truth = vehicle if true_vehicle is None else true_vehicle
    if not isinstance(truth, Vehicle):
        raise ParameterError(f"true_vehicle must be a Vehicle, got {type(truth).__name__}")
    v_of_t, v_const = voltage_function(voltage, truth)
    kwargs = dict(solve_ivp_kwargs or {})
    y = initial_conditions(truth, scenario)
    if external_wrench is not None and callable(external_wrench):
        w0 = external_wrench(0.0, y.tolist())
        if len(w0) != 6 or not all(math.isfinite(float(x)) for x in w0):
            raise ParameterError(f"external_wrench(0, state) = {w0!r}: allowed six finite numbers "
                                 "(fx, fy, fz [N], mx, my, mz [N m])")
    n_out = int(round(scenario.duration_s * scenario.output_rate_hz)) + 1
    t_out = np.linspace(0.0, scenario.duration_s, n_out)

    def diverged(t, yy):
        return DIVERGENCE_RATE_RADPS - max(abs(yy[10]), abs(yy[11]), abs(yy[12]))

    diverged.terminal = True

    def flipped(t, yy):
        # Body z points up when 1 − 2(qx² + qy²) < 0: a controlled flight has lost attitude.
        return 1.0 - 2.0 * (yy[7] * yy[7] + yy[8] * yy[8])

    flipped.terminal = True
    flipped.direction = -1

    abs_tol = np.array(STATE_ATOL[:y.size]) if atol is None else atol
    # "LSODA" is flown by LeanLSODA: the same steps to the last bit, less Python per step.
    solver = LeanLSODA if method == "LSODA" and _LEAN_LSODA else method
    design = design_controller(vehicle) if scenario.controlled else None
    parts = plant_parts(truth, scenario.wind, voltage, external_wrench)
    events = [diverged, flipped] if scenario.controlled else [diverged]
    times, states, pwms = [], [], []
    nfev = njev = made = plant_calls = controller_calls = 0
    message = "ok"
    # The solver restarts where a gust or a segment wind starts or stops that its steps could
    # jump over (_forcing_edges), as at a set-point change.
    for t0, t1, refs in _pieces(scenario, _forcing_edges(scenario, truth, max_step)):
        last = t1 == scenario.duration_s
        mask = (t_out >= t0) & ((t_out <= t1) if last else (t_out < t1))
        t_eval = t_out[mask]

        def segment_rhs(guard):
            if scenario.controlled:
                return make_closed_loop_rhs(vehicle, refs, true_vehicle=truth, design=design, parts=parts,
                                            rate_guard=guard)[0]
            return make_open_loop_rhs(truth, parts=parts, rate_guard=guard)

        options = dict(method=solver, rtol=rtol, atol=abs_tol, max_step=max_step, **kwargs)
        jac = None
        if scenario.controlled and method in IMPLICIT_METHODS and "jac" not in options:
            jac = options["jac"] = make_closed_loop_jacobian(vehicle, refs, true_vehicle=truth, design=design,
                                                             parts=parts)
        sol = _integrate(segment_rhs, (t0, t1), y, events, options)
        nfev += sol.nfev
        njev += sol.njev
        if jac is not None:
            plant_calls += jac.calls["plant"]
            controller_calls += jac.calls["controller"]
            made += jac.calls["fresh"]
        message = sol.message
        if not sol.success:
            _raise_failure(sol, "integration failed")
        if sol.status == 1 and len(sol.t_events) > 1 and len(sol.t_events[1]):
            _raise_failure(sol, "lost attitude control (the vehicle turned upside down)")
        if sol.status == 1 or not np.all(np.isfinite(sol.y)):
            _raise_failure(sol, f"simulation diverged (a body rate passed {DIVERGENCE_RATE_RADPS:g} rad/s or a state "
                                "became non-finite)")
        # The output samples from the solver's own interpolant (what t_eval would give).
        seg_y = _sample(sol, t_eval)
        times.append(t_eval)
        states.append(seg_y)
        pwms.append(controller_pwm(design, refs, seg_y) if scenario.controlled else np.zeros((t_eval.size, 4)))
        y = sol.y[:, -1].copy()
        if scenario.controlled:
            # Bumpless yaw set-point change: the yaw loop filters ψ − ψ_ref, which jumps with
            # the set-point; shift its filter state by the same jump so no derivative kick.
            nxt = next((r for a, _, r in _segments(scenario) if a == t1), None)
            if nxt is not None:
                y[24] -= math.radians(nxt["yaw_deg"] - refs["yaw_deg"])
    names = STATE_NAMES + (CONTROLLER_STATE_NAMES if scenario.controlled else ())
    time = np.concatenate(times)
    # The voltage at each sample (a profile may return a scalar for a constant).
    battery = np.full(time.size, v_const) if v_of_t is None else np.asarray(v_of_t(time), dtype=float) + np.zeros(time.size)
    return SimulationResult(vehicle, scenario, time, np.vstack(states), names, np.vstack(pwms), True, message, nfev,
                            true_vehicle=truth, battery_v=battery,
                            work={"njev": int(njev), "jacobians_made": made, "jacobian_plant_calls": plant_calls,
                                  "jacobian_controller_calls": controller_calls})
