"""The registry of fittable parameters: bounds, meaning, and how each is applied to a vehicle.

Only parameters common to the four motors are fitted; asymmetries are candidate effects
for ``diagnosis``. The effect parameters (off in the baseline) go into
``effect_settings.EffectSettings``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .. import blimp
from ..params import Vehicle
from ..validation import ParameterError

__all__ = ["Parameter", "PARAMETERS", "apply_parameters", "current_value", "bound_hit", "check_names",
           "BOUND_RTOL"]


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: initial value, bounds and meaning."""

    name: str
    initial: float
    lower: float
    upper: float
    unit: str
    meaning: str


PARAMETERS = {
    p.name: p
    for p in (
        Parameter("thrust_scale", 1.0, 0.3, 3.0, "-", "multiplies C_T: the PWM-to-thrust gain at a given rotor speed"),
        Parameter("rotor_time_scale", 1.0, 0.1, 10.0, "-", "multiplies the rotor inertia, hence the motor time constant"),
        Parameter("drag_area_xy_m2", 0.0151, 0.0, 0.5, "m²", "fuselage C_D·A along body x and y"),
        Parameter("drag_area_z_m2", 0.05, 0.0, 1.0, "m²", "fuselage C_D·A along body z"),
        # Bounds: the inertia is measured (pendulum) or computed (CAD, 2.5 times smaller), so a
        # scale beyond 0.5-3 is no inertia but a missing effect being absorbed.
        Parameter("inertia_scale", 1.0, 0.5, 3.0, "-", "multiplies the three principal moments of inertia"),
        # Effects (effect_settings.EffectSettings), off in the baseline; the diagnosis fits them.
        Parameter("ground_effect_gain", 1.0, 0.0, 5.0, "-", "multiplier of Cheeseman–Bennett's image term"),
        Parameter("rotor_drag_coeff", 2e-5, 0.0, 5e-4, "kg/rad", "rotor drag k_d: F = −k_d Σω v_a (horizontal)"),
        Parameter("climb_inflow_coeff", 2e-5, 0.0, 5e-4, "kg/rad", "climb inflow k_z: ΔT = −k_z ω V_climb per rotor"),
        Parameter("battery_voltage_gain", 1.0, 0.0, 3.0, "-", "weight of the logged voltage's deviation from nominal"),
        Parameter("helium_leak_rate", 1e-3, -0.01, 0.05, "1/s", "fractional loss of the gas's net lift per second"),
        Parameter("wind_n_mps", 0.0, -10.0, 10.0, "m/s", "steady wind from the south (blowing north) over the window"),
        Parameter("wind_e_mps", 0.0, -10.0, 10.0, "m/s", "steady wind blowing east over the window"),
        Parameter("moment_bias_x_nm", 0.0, -0.3, 0.3, "N m", "constant roll moment (CG offset, motor asymmetry)"),
        Parameter("moment_bias_y_nm", 0.0, -0.3, 0.3, "N m", "constant pitch moment"),
        Parameter("moment_bias_z_nm", 0.0, -0.1, 0.1, "N m", "constant yaw moment"),
        Parameter("sensor_latency_s", 0.02, 0.0, 0.2, "s", "delay of the measured channels behind the motor commands"),
        # Rotor effects the attitude sees (issue 10). Rate damping: momentum theory gives
        # 3-8e-5 (docs/attitude-residual.md §2); 2e-3 is 25 times that, a bound no rotor reaches.
        Parameter("rotor_rate_damping_coeff", 1e-4, 0.0, 2e-3, "kg/rad",
                  "rate damping k_r: ΔT_i = −k_r ω_i V_i, V_i the climb speed the body rates give rotor i"),
        # Flapping: k_f = h k_d for rotor drag k_d ≈ 6e-5 acting h above the CG, plus the hub's
        # stiffness; ±5e-5 allows h up to 0.8 m either way.
        Parameter("flapping_moment_coeff", 0.0, -5e-5, 5e-5, "kg m/rad",
                  "blade flapping k_f: M = k_f Σω u_a, L = −k_f Σω v_a"),
        Parameter("rotor_asymmetry_roll", 0.0, -0.25, 0.25, "-", "left rotors' C_T, C_Q factor over the right ones' (±)"),
        Parameter("rotor_asymmetry_pitch", 0.0, -0.25, 0.25, "-", "front rotors' C_T, C_Q factor over the rear ones' (±)"),
        Parameter("rotor_asymmetry_yaw", 0.0, -0.25, 0.25, "-", "clockwise rotors' C_T, C_Q factor over the others' (±)"),
        # Differential motor dynamics (issue 10; motor_lag.py): 0 is none; the motors' own time constant is
        # ~0.03 s (tuning.motor_time_constant) and the attitude's 1.5-6 Hz phase allows a few hundredths
        # more. 0.3 s would put the moment's corner at 0.5 Hz, below the attitude loop itself: no ESC
        # lags that much, and a fit there absorbs something else.
        Parameter("differential_lag_s", 0.02, 0.0, 0.3, "s",
                  "first-order lag of the motors' command differences (the collective untouched)"),
        # A lumped tilt stiffness (issue 10; tilt_stiffness.tilt_restoring_moment): ±0.5 N m is a
        # natural frequency of 9 rad/s at the pendulum inertia, 5 rad/s at three times it:
        # beyond the attitude loop's own bandwidth, so a fit there absorbs something else.
        Parameter("tilt_stiffness_nm", 0.0, -0.5, 0.5, "N m",
                  "tilt stiffness K: roll and pitch moment K (ẑ × ĝ), ĝ world down in body axes"),
        # The envelope's boundary-layer damping (issue 12; blimp.py): a scale, absolute on the aerostat.
        Parameter(*blimp.ENVELOPE_DAMPING_PARAMETER),
    )
}
#: Effect parameters and where they go in ``EffectSettings`` (field, index in a tuple).
_EFFECT_TARGETS = {
    "ground_effect_gain": ("ground_effect_gain", None),
    "rotor_drag_coeff": ("rotor_drag_coeff", None),
    "climb_inflow_coeff": ("climb_inflow_coeff", None),
    "battery_voltage_gain": ("battery_voltage_gain", None),
    "helium_leak_rate": ("helium_leak_rate", None),
    "wind_n_mps": ("wind_ne_mps", 0),
    "wind_e_mps": ("wind_ne_mps", 1),
    "moment_bias_x_nm": ("moment_bias_nm", 0),
    "moment_bias_y_nm": ("moment_bias_nm", 1),
    "moment_bias_z_nm": ("moment_bias_nm", 2),
    "sensor_latency_s": ("sensor_latency_s", None),
    "rotor_rate_damping_coeff": ("rotor_rate_damping_coeff", None),
    "flapping_moment_coeff": ("flapping_moment_coeff", None),
    "rotor_asymmetry_roll": ("rotor_asymmetry", 0),
    "rotor_asymmetry_pitch": ("rotor_asymmetry", 1),
    "rotor_asymmetry_yaw": ("rotor_asymmetry", 2),
    "differential_lag_s": ("differential_lag_s", None),
    "tilt_stiffness_nm": ("tilt_stiffness_nm", None),
}
_TUPLE_SIZES = {"wind_ne_mps": 2, "moment_bias_nm": 3, "rotor_asymmetry": 3}

#: Relative tolerance within which a fitted value counts as sitting at its bound [-]
#: (with an absolute floor of 1e-9 for bounds at zero).
BOUND_RTOL = 1e-3


def check_names(names) -> None:
    """Raise :class:`ParameterError` on a name not in :data:`PARAMETERS`."""
    for name in names:
        if name not in PARAMETERS:
            raise ParameterError(f"unknown fit parameter {name!r}: allowed {', '.join(PARAMETERS)}")


def apply_parameters(vehicle: Vehicle, values: dict) -> Vehicle:
    """A copy of ``vehicle`` with fitted parameter ``values`` applied (absolute or scale)."""
    check_names(sorted(set(values) - set(PARAMETERS)))
    pr, af = vehicle.propulsion, vehicle.airframe
    if "thrust_scale" in values:
        pr = replace(pr, thrust_coeff=pr.thrust_coeff * values["thrust_scale"])
    if "rotor_time_scale" in values:
        pr = replace(pr, rotor_inertia_kg_m2=pr.rotor_inertia_kg_m2 * values["rotor_time_scale"])
    drag = list(af.drag_area_m2)
    if "drag_area_xy_m2" in values:
        drag[0] = drag[1] = values["drag_area_xy_m2"]
    if "drag_area_z_m2" in values:
        drag[2] = values["drag_area_z_m2"]
    inertia = af.inertia_kg_m2
    if "inertia_scale" in values:
        inertia = tuple(i * values["inertia_scale"] for i in inertia)
    af = replace(af, drag_area_m2=tuple(drag), inertia_kg_m2=inertia)
    fx = {}
    for name, value in values.items():
        if name in _EFFECT_TARGETS:
            target, index = _EFFECT_TARGETS[name]
            if index is None:
                fx[target] = float(value)
            else:
                current = list(fx.get(target) or getattr(vehicle.effects, target) or (0.0,) * _TUPLE_SIZES[target])
                current[index] = float(value)
                fx[target] = tuple(current)
    effects_ = replace(vehicle.effects, **fx) if fx else vehicle.effects
    return blimp.apply_envelope_damping(vehicle.replace(propulsion=pr, airframe=af, effects=effects_), values)


def current_value(vehicle: Vehicle, name: str) -> float:
    """Start value: the vehicle's own for absolute parameters, 1 for scales."""
    if name in _EFFECT_TARGETS:
        target, index = _EFFECT_TARGETS[name]
        value = getattr(vehicle.effects, target)
        if value is not None:
            return float(value if index is None else value[index])
        return PARAMETERS[name].initial
    if name == "envelope_damping_scale" and vehicle.aerostat is not None:
        return vehicle.aerostat.damping_scale
    if name == "drag_area_xy_m2":
        return vehicle.airframe.drag_area_m2[0]
    if name == "drag_area_z_m2":
        return vehicle.airframe.drag_area_m2[2]
    return PARAMETERS[name].initial


def bound_hit(name: str, value: float, rtol: float = BOUND_RTOL) -> tuple[str, float] | None:
    """``("lower" | "upper", bound)`` if ``value`` sits at a bound of parameter ``name``, else None.

    "At" means within ``rtol`` of the bound, relative (absolute 1e-9 for a bound at 0). A
    fitted value there is a finding, not a result: the data push the parameter past its
    physical range, typically because it absorbs an effect the model lacks.
    """
    p = PARAMETERS[name]
    for side, bound in (("lower", p.lower), ("upper", p.upper)):
        if math.isclose(float(value), bound, rel_tol=rtol, abs_tol=1e-9):
            return side, bound
    return None
