"""The effects beyond the baseline model a vehicle carries, each off unless set (MODEL.md §5).

One frozen, validated dataclass; each field is one effect's parameter, applied by the plant
(``plant.make_plant_rhs``) or by the window predictions (``fitting.windows``: the measurement
latency and the differential motor lag). The physics of each is one function in ``effects``
(or ``motor_lag``); ``docs/model.md`` lists them with their sources.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .validation import check_range, check_vector

__all__ = ["EffectSettings"]


@dataclass(frozen=True)
class EffectSettings:
    """Effects beyond the baseline model, each off (``None``) unless set (MODEL.md §5).

    Parameters
    ----------
    ground_effect_gain : float or None
        Multiplier of Cheeseman–Bennett's image term (1 = textbook). [-]
    rotor_drag_coeff : float or None
        ``k_d`` of the horizontal rotor drag ``−k_d Σω v_a``. [kg rad⁻¹]
    climb_inflow_coeff : float or None
        ``k_z`` of the per-rotor thrust loss ``−k_z ω V_climb``. [kg rad⁻¹]
    battery_voltage_gain : float or None
        Use the logged battery voltage, ``V0 + g (V_log − V0)``; a plant fed a constant one ignores it. [-]
    helium_leak_rate : float or None
        Fractional loss of envelope volume (so of the gas's net lift) per second since the record's start. [s⁻¹]
    wind_ne_mps : tuple of 2 floats or None
        Steady wind north and east over ``wind_window_s``. [m s⁻¹]
    wind_window_s : tuple of 2 floats or None
        Start and end of the wind, log time; ``None`` with a wind means always. [s]
    moment_bias_nm : tuple of 3 floats or None
        Constant body moment (CG offset, motor asymmetry, bent arm). [N m]
    sensor_latency_s : float or None
        Delay of the measured channels behind the true ones (measurement model only). [s]
    rotor_rate_damping_coeff : float or None
        ``k_r`` of the thrust change ``−k_r ω_i V_i``, ``V_i`` rotor i's upward speed from the body
        rates (``effects.rotor_axial_velocity``, ``w_a = 0``): the rotors' rate damping. [kg rad⁻¹]
    flapping_moment_coeff : float or None
        ``k_f`` of flapping: ``M = k_f Σω u_a``, ``L = −k_f Σω v_a`` (``effects.flapping_moment``). [kg m rad⁻¹]
    rotor_asymmetry : tuple of 3 floats or None
        ``(a_roll, a_pitch, a_yaw)`` of the per-rotor factors on thrust and torque
        coefficients (``effects.rotor_asymmetry_factors``). [-]
    differential_lag_s : float or None
        Time constant of a first-order lag on the motors' command differences, the collective
        untouched (``motor_lag.differential_command_lag``, applied by ``fitting.windows``). [s]
    tilt_stiffness_nm : float or None
        ``K`` of a moment that restores the tilt, ``K (ẑ × ĝ)`` (``tilt_stiffness.tilt_restoring_moment``):
        lumped, of no identified physical source. [N m]
    """

    ground_effect_gain: float | None = None
    rotor_drag_coeff: float | None = None
    climb_inflow_coeff: float | None = None
    battery_voltage_gain: float | None = None
    helium_leak_rate: float | None = None
    wind_ne_mps: tuple[float, float] | None = None
    wind_window_s: tuple[float, float] | None = None
    moment_bias_nm: tuple[float, float, float] | None = None
    sensor_latency_s: float | None = None
    rotor_rate_damping_coeff: float | None = None
    flapping_moment_coeff: float | None = None
    rotor_asymmetry: tuple[float, float, float] | None = None
    differential_lag_s: float | None = None
    tilt_stiffness_nm: float | None = None

    def __post_init__(self):
        for name, lo, hi in (("ground_effect_gain", 0.0, 10.0), ("rotor_drag_coeff", -1.0, 1.0),
                             ("climb_inflow_coeff", -1.0, 1.0), ("battery_voltage_gain", -5.0, 5.0),
                             ("helium_leak_rate", -1.0, 1.0), ("sensor_latency_s", 0.0, 1.0),
                             ("rotor_rate_damping_coeff", -1.0, 1.0), ("flapping_moment_coeff", -1.0, 1.0),
                             ("differential_lag_s", 0.0, 1.0), ("tilt_stiffness_nm", -5.0, 5.0)):
            if getattr(self, name) is not None:
                check_range(f"EffectSettings.{name}", getattr(self, name), lo, hi)
        if self.wind_ne_mps is not None:
            check_vector("EffectSettings.wind_ne_mps", self.wind_ne_mps, 2, -50.0, 50.0)
        if self.wind_window_s is not None:
            check_vector("EffectSettings.wind_window_s", self.wind_window_s, 2, -1e6, 1e6)
        if self.moment_bias_nm is not None:
            check_vector("EffectSettings.moment_bias_nm", self.moment_bias_nm, 3, -10.0, 10.0)
        if self.rotor_asymmetry is not None:  # each factor 1 ± three fractions must stay positive
            check_vector("EffectSettings.rotor_asymmetry", self.rotor_asymmetry, 3, -0.3, 0.3)

    @property
    def active(self) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(self) if getattr(self, f.name) is not None)
