"""Physical effects, one pure function each.

Every function here takes plain floats (the simulator's hot path) and, where the
formula allows, numpy arrays of the same shape (post-processing of results).
Units are SI; each function names its source. Nothing here knows about frames,
state vectors or parameter objects: the plant (``plant.py``) decides where each
force acts and sums them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import trapezoid  # numpy >= 2 only has np.trapezoid; the declared floor is 1.24

from .constants import G0  # noqa: F401 (re-exported: standard gravity [m s⁻²])
from .validation import ParameterError


# --------------------------------------------------------------------------- rotor
def rotor_thrust(thrust_coeff, omega):
    """Static rotor thrust ``T = C_T ω²`` (dissertation eq. 1).

    Parameters
    ----------
    thrust_coeff : float
        Thrust coefficient referred to the motor-shaft speed. [N s² rad⁻²]
    omega : float or ndarray
        Motor-shaft speed. [rad s⁻¹]

    Returns
    -------
    Thrust along the rotor axis. [N]
    """
    return thrust_coeff * omega * omega


def rotor_drag_torque(torque_coeff, omega):
    """Aerodynamic drag torque of the propeller ``Q = C_Q ω²`` (e.g. Bouabdallah 2007).

    ``torque_coeff`` is referred to the motor-shaft speed and gives the torque on the
    propeller shaft, which is also the reaction on the airframe. [N m s² rad⁻²]
    Returns the torque. [N m]
    """
    return torque_coeff * omega * omega


def motor_voltage(pwm, battery_voltage, pwm_max=255.0):
    """Mean motor voltage of a PWM-driven ESC: ``V = (pwm / pwm_max) · V_bat``.

    The AR.Drone's navdata reports 0-255; the motor board's 9-bit command is scaled
    to it by the firmware, so 255 is full duty (MODEL.md section 3). [V]
    """
    return pwm / pwm_max * battery_voltage


def motor_current(voltage, omega, back_emf_constant, resistance):
    """Armature current of a DC motor, electrical time constant neglected.

    ``i = max(0, (V − K_e ω) / R)``. The clip at zero models an ESC that does not
    regenerate (the AR.Drone's controllers do not brake actively): a motor whose
    back-EMF exceeds the supply simply coasts.

    Parameters
    ----------
    voltage : float or ndarray
        Terminal voltage. [V]
    omega : float or ndarray
        Motor-shaft speed. [rad s⁻¹]
    back_emf_constant : float
        ``K_e``, equal to the torque constant ``K_t`` in SI units. [V s rad⁻¹]
    resistance : float
        Winding resistance. [Ω]

    Returns
    -------
    Current. [A]
    """
    i = (voltage - back_emf_constant * omega) / resistance
    # (i + |i|)/2 is max(i, 0) for floats and arrays alike, without a branch.
    return 0.5 * (i + abs(i))


def rotor_acceleration(current, omega, torque_constant, load_coeff, friction, inertia):
    """Motor-shaft acceleration ``J ω̇ = K_t i − c ω² − b ω``.

    ``c = C_Q / N`` is the propeller drag torque seen through the gear of ratio N.
    Inertia is the motor armature plus the propeller reflected through the gear. [rad s⁻²]
    """
    return (torque_constant * current - load_coeff * omega * omega - friction * omega) / inertia


def electrical_power(voltage, current):
    """Electrical power drawn by one motor, ``P = V·i``. [W]"""
    return voltage * current


# ------------------------------------------------------------------- aerodynamics
def quadratic_drag(drag_area, air_density, airspeed):
    """Drag of one axis, ``F = −½ ρ (C_D A) |v| v`` (dissertation eq. 2, per axis).

    Parameters
    ----------
    drag_area : float
        Drag coefficient times reference area, ``C_D·A``. [m²]
    air_density : float
        [kg m⁻³]
    airspeed : float or ndarray
        Air-relative velocity component along the axis. [m s⁻¹]

    Returns
    -------
    Force along the axis, opposing the airspeed. [N]
    """
    return -0.5 * air_density * drag_area * abs(airspeed) * airspeed


def sphere_drag_coefficient():
    """Subcritical sphere drag coefficient, 0.47, valid for 10³ < Re < 3·10⁵.

    Source: Hoerner, *Fluid-Dynamic Drag* (1965), ch. 3; MODEL.md section 4. A 1.24 m
    sphere at 1 m/s has Re ≈ 8·10⁴, well inside the range. [-]
    """
    return 0.47


def gross_buoyancy(air_density, volume, gravity=G0):
    """Archimedes' gross buoyancy ``B = ρ_air V g``, acting up at the centre of buoyancy.

    The lifting gas is a mass of its own (``ρ_gas V``), so the dissertation's net lift
    ``(ρ_air − ρ_gas) V g`` (its eq. 3) follows once gravity on the gas is added. [N]
    """
    return air_density * volume * gravity


def ground_contact_force(penetration, penetration_rate, stiffness, damping):
    """Unilateral spring-damper ground force ``f = max(0, k δ + c δ̇)`` while ``δ > 0``.

    It only pushes and never sticks, and it is zero above the ground (``δ ≤ 0``).
    Written without branches so that it takes floats and arrays alike. [N]
    """
    in_contact = penetration > 0.0
    f = (stiffness * penetration + damping * penetration_rate) * in_contact
    return 0.5 * (f + abs(f))


# --------------------------------------------------------------- added mass
def lamb_coefficients(fineness_ratio):
    """Lamb's inertia coefficients ``(k1, k2, k')`` of a prolate spheroid.

    Lamb, *The inertia coefficients of an ellipsoid moving in fluid*, ARC R&M 623
    (1918); the same closed forms as Fossen's MSS ``imlay61``:

    ``α0 = 2(1−e²)/e³ · (½ ln((1+e)/(1−e)) − e)``,
    ``β0 = 1/e² − (1−e²)/(2e³) · ln((1+e)/(1−e))``,
    ``k1 = α0/(2−α0)``, ``k2 = β0/(2−β0)``,
    ``k' = e⁴(β0−α0) / ((2−e²)(2e² − (2−e²)(β0−α0)))``.

    Parameters
    ----------
    fineness_ratio : float
        Length over diameter ``a/b ≥ 1``; 1 is a sphere (k1 = k2 = ½, k' = 0). [-]

    Returns
    -------
    (k1, k2, k_prime): axial, transverse and rotary coefficients. [-]
    """
    if fineness_ratio < 1.0:
        raise ParameterError(f"fineness_ratio = {fineness_ratio!r} is out of range: allowed >= 1")
    e2 = 1.0 - 1.0 / (fineness_ratio * fineness_ratio)
    if e2 < 1e-6:  # the closed forms cancel catastrophically near the sphere
        return 0.5, 0.5, 0.0
    e = math.sqrt(e2)
    log_term = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e2) / (e2 * e) * (0.5 * log_term - e)
    beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e2 * e) * log_term
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    d = beta0 - alpha0
    k_prime = e2 * e2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d))
    return k1, k2, k_prime


def spheroid_added_mass(air_density, semi_major, semi_minor):
    """Added mass and added inertia of a prolate spheroid about its own centre.

    The axis of symmetry is the body x axis. Uses :func:`lamb_coefficients` with the
    displaced air's mass ``ρ V`` and its transverse moment of inertia
    ``ρ V (a² + b²)/5`` (Fossen, *Handbook of Marine Craft Hydrodynamics*, 2011,
    eq. 6.78 ff.). A sphere gives ``½ ρ V`` in every direction and no added inertia.

    Returns
    -------
    (m_x, m_yz, j_x, j_yz): added masses [kg] and added inertias [kg m²].
    """
    k1, k2, k_prime = lamb_coefficients(semi_major / semi_minor)
    volume = 4.0 / 3.0 * math.pi * semi_major * semi_minor * semi_minor
    m_fluid = air_density * volume
    j_fluid = m_fluid * (semi_major**2 + semi_minor**2) / 5.0
    return k1 * m_fluid, k2 * m_fluid, 0.0, k_prime * j_fluid


# --------------------------------------------------------------- envelope geometry
def spheroid_surface_area(semi_major, semi_minor):
    """Surface area of a prolate spheroid, ``2πb²(1 + a/(b e) · asin e)``; sphere 4πr². [m²]"""
    if semi_major <= semi_minor * (1.0 + 1e-9):
        return 4.0 * math.pi * semi_minor * semi_minor
    e = math.sqrt(1.0 - (semi_minor / semi_major) ** 2)
    return 2.0 * math.pi * semi_minor**2 * (1.0 + semi_major / (semi_minor * e) * math.asin(e))


def spheroid_shell_inertia(mass, semi_major, semi_minor, samples=2001):
    """Moments of inertia of a thin uniform shell shaped as a prolate spheroid.

    Integrated numerically over the surface (axis x = symmetry axis); a sphere gives
    the closed form ``⅔ m r²`` about every axis, which the tests check.

    Returns
    -------
    (I_axial, I_transverse) about the shell's centre. [kg m²]
    """
    t = np.linspace(0.0, math.pi, samples)
    x = semi_major * np.cos(t)
    rho = semi_minor * np.sin(t)
    # Surface element of the body of revolution: 2π ρ ds, ds = |d(x, ρ)/dt| dt.
    ds = np.hypot(semi_major * np.sin(t), semi_minor * np.cos(t))
    weight = 2.0 * math.pi * rho * ds
    area = trapezoid(weight, t)
    axial = trapezoid(weight * rho**2, t) / area
    transverse = trapezoid(weight * (x**2 + 0.5 * rho**2), t) / area
    return mass * float(axial), mass * float(transverse)


# ------------------------------------------------- effects a simple model lacks (MODEL.md §5)
# Each is off in the baseline and switched on by ``effect_settings.EffectSettings``; the
# diagnosis (``diagnosis.py``) fits their parameters to a log's residual.
def ground_effect_ratio(height, rotor_radius, gain=1.0):
    """Thrust in over out of ground effect, Cheeseman & Bennett (ARC R&M 3021, 1955).

    ``T_IGE/T_OGE = 1 / (1 − gain·(R/4z)²)`` at constant power; ``gain = 1`` is the
    textbook image-rotor result. Held at its value at ``z = R/4·√gain·1.2`` below
    that height, where the formula diverges (the rotor is then practically on the floor).

    Parameters
    ----------
    height : float or ndarray
        Rotor height above the ground. [m]
    rotor_radius : float
        [m]
    gain : float
        Empirical multiplier of the image-rotor term. [-]
    """
    # max(gain, 0) written branch-free (exactly: g + g and the halving are exact), so that the
    # fit can stack vehicles of different gains as one array.
    floor = 0.3 * rotor_radius * (0.5 * (gain + abs(gain))) ** 0.5 + 1e-6
    z = 0.5 * (height + floor + abs(height - floor))  # max(height, floor), branch-free
    x = rotor_radius / (4.0 * z)
    return 1.0 / (1.0 - gain * x * x)


def rotor_drag_force(coeff, rotor_speed_sum, airspeed):
    """Rotor drag / blade flapping: ``F = −k_d (Σω) v_a`` on each horizontal body axis.

    Linear in airspeed and in the summed rotor speeds (Faessler et al., RA-L 2018;
    RotorPy's ``k_d``). ``coeff`` [N s² m⁻¹ rad⁻¹] (kg rad⁻¹), speeds [rad s⁻¹],
    airspeed [m s⁻¹]; returns [N].
    """
    return -coeff * rotor_speed_sum * airspeed


def climb_inflow_thrust_loss(coeff, omega, climb_speed):
    """Thrust lost to axial inflow, ``ΔT = −k_z ω V_c`` (linearised momentum theory).

    Climbing (``V_c > 0``) lowers the blade angle of attack and the thrust; descending
    raises it: an extra damping of vertical speed. ``coeff`` [N s² m⁻¹ rad⁻¹]; returns [N].
    """
    return -coeff * omega * climb_speed


def effective_battery_voltage(nominal, logged, gain=1.0):
    """Voltage the motors see when the log's battery voltage is used: ``V0 + g (V − V0)``. [V]"""
    return nominal + gain * (logged - nominal)


def leaking_buoyancy(lift0, time_since_fill, leak_rate):
    """Lift of an envelope losing lifting gas: ``B(t) = B0 (1 − r t)`` (MODEL.md §5). [N]

    ``leak_rate`` r [s⁻¹] is the fractional volume loss per second (``1/τ_leak``). The
    plant applies it to the net lift of the gas, ``(ρ_air − ρ_gas) V g``: a slack envelope
    that leaks shrinks, losing buoyancy and the gas's weight alike.
    """
    return lift0 * (1.0 - leak_rate * time_since_fill)


# ------------------------------------- rotor effects the attitude sees (issue 10)
# Each is off in the baseline and switched on by a field at the end of
# ``effect_settings.EffectSettings``; the diagnosis fits them to a log's residual.
def rotor_axial_velocity(axial_airspeed_down, p, q, x, y):
    """Upward axial airspeed through a rotor at ``(x, y, 0)`` in body axes. [m s⁻¹]

    The rotor hub moves with ``v + ω × r``, whose body-z component is ``w + p y − q x``
    (z down); the air flows up through the disc at its negative. With ``w = 0`` this is
    the part the body rates add: a rolling vehicle's descending side sees more inflow
    from below, hence more thrust (Leishman, *Principles of Helicopter Aerodynamics*,
    2nd ed. 2006, §2.14: thrust falls with the climb velocity). Floats or arrays.

    Parameters
    ----------
    axial_airspeed_down : float or ndarray
        Body-z airspeed of the origin, ``w_a`` (positive down). [m s⁻¹]
    p, q : float or ndarray
        Roll and pitch rates. [rad s⁻¹]
    x, y : float
        Rotor hub position in body axes. [m]
    """
    return -(axial_airspeed_down + p * y - q * x)


def rotor_climb_thrust_derivative(thrust, air_density, rotor_radius, tip_speed, solidity, lift_slope=5.7):
    """``∂T/∂V_c`` of a fixed-pitch rotor at constant speed, about hover (BEMT). [N s m⁻¹]

    Blade element with uniform inflow, ``C_T = σa/2 (θ/3 − λ/2)``, with momentum theory
    ``C_T = 2 λ_i (λ_c + λ_i)``: differentiated at ``λ_c = 0``,
    ``dC_T/dλ_c = −2σaλ_i / (16 λ_i + σa)``, ``λ_i = √(C_T/2)`` (Leishman 2006, §2.14 and
    §3.2, the climb derivative of a rotor at fixed pitch). Then
    ``∂T/∂V_c = ρ A (ΩR) dC_T/dλ_c``, negative: thrust falls in a climb.

    Parameters
    ----------
    thrust : float
        Thrust of the rotor at the operating point. [N]
    air_density : float
        [kg m⁻³]
    rotor_radius : float
        [m]
    tip_speed : float
        ``Ω R`` of the propeller (not the motor shaft). [m s⁻¹]
    solidity : float
        Blade area over disc area ``σ = N_b c / (π R)``. [-]
    lift_slope : float
        Blade-section lift-curve slope ``a``. [rad⁻¹]
    """
    area = math.pi * rotor_radius * rotor_radius
    c_t = thrust / (air_density * area * tip_speed * tip_speed)
    lam_i = math.sqrt(c_t / 2.0)
    sa = solidity * lift_slope
    return air_density * area * tip_speed * (-2.0 * sa * lam_i / (16.0 * lam_i + sa))


def rotor_rate_damping(climb_thrust_derivative, rotor_positions):
    """Roll and pitch damping of the body rates by the rotors' own inflow. [N m s rad⁻¹]

    With :func:`rotor_axial_velocity` a roll rate ``p`` changes rotor i's thrust by
    ``−(∂T/∂V_c) p y_i``, whose moment ``−y_i ΔT_i`` sums to ``(∂T/∂V_c) Σ y_i² p``:
    ``c_roll = −(∂T/∂V_c) Σ y_i²``, likewise ``c_pitch = −(∂T/∂V_c) Σ x_i²``
    (Bristeau, Martin, Salaün & Petit, *The role of propeller aerodynamics in the model
    of a quadrotor UAV*, ECC 2009: the AR.Drone's own designers).
    """
    sx = sum(x * x for x, _ in rotor_positions)
    sy = sum(y * y for _, y in rotor_positions)
    return -climb_thrust_derivative * sy, -climb_thrust_derivative * sx


def flapping_moment(coeff, rotor_speed_sum, airspeed):
    """Moment of blade flapping in translation: ``k_f (Σω) v_a`` about the crossing axis. [N m]

    A rotor moving edgewise flaps its disc back, away from the airspeed (Mahony, Kumar &
    Corke, IEEE RAM 2012, §"Blade flapping"; Hoffmann, Huang, Waslander & Tomlin, AIAA
    GNC 2007): the tilted thrust acts above the CG and the hub stiffness adds a moment
    with it; both are linear in airspeed and in rotor speed. Forward airspeed ``u_a``
    gives a nose-up pitch moment ``+k_f Σω u_a``; rightward ``v_a`` a rolling moment
    ``−k_f Σω v_a`` (left side down). ``coeff`` [kg m rad⁻¹], speeds of the motor shafts
    [rad s⁻¹], airspeed [m s⁻¹].
    """
    return coeff * rotor_speed_sum * airspeed


def rotor_asymmetry_factors(asymmetry, rotor_positions, spin_directions):
    """Per-rotor factors on thrust and torque coefficients from three asymmetry fractions. [-]

    ``f_i = 1 + a_roll ρ_i + a_pitch π_i + a_yaw σ_i`` with ``ρ_i = −sign y_i`` (left rotors
    roll right), ``π_i = sign x_i`` (front rotors pitch up) and ``σ_i`` the spin direction:
    rotors that differ (propeller, motor, ESC), so the moment they make scales with the
    thrust rather than staying constant as a CG offset's does. The factors sum to 4: the
    collective thrust is unchanged.

    Parameters
    ----------
    asymmetry : tuple of 3 floats
        ``(a_roll, a_pitch, a_yaw)``. [-]
    rotor_positions : sequence of 4 (x, y)
        [m]
    spin_directions : sequence of 4 of ±1
    """
    a_r, a_p, a_y = asymmetry
    return tuple(1.0 + a_r * (-math.copysign(1.0, y)) + a_p * math.copysign(1.0, x) + a_y * float(s)
                 for (x, y), s in zip(rotor_positions, spin_directions))

# ------------------------------------------------- envelope damping at low Reynolds number
# A swinging blimp moves its envelope slowly (Re = U L / ν ≈ 10³-10⁴): the flow is a thin
# oscillatory boundary layer (the Stokes layer, thickness δ = √(2ν/ω) ≈ 3 mm at 0.6 Hz) on
# an otherwise potential flow. Its wall shear dissipates energy in proportion to the velocity,
# so, unlike form drag (∝ |v| v), it does not vanish at small amplitude. Stokes (1851), "On the
# effect of the internal friction of fluids on the motion of pendulums", Trans. Camb. Phil.
# Soc. 9, 8; Landau & Lifshitz, *Fluid Mechanics*, 2nd ed. (1987), §24 and its problems 2 and 5.
#: Sutherland's law for air, White, *Viscous Fluid Flow* (3rd ed., 2006), Table 1-2. [Pa s], [K], [K]
SUTHERLAND_MU_REF_PA_S = 1.716e-5
SUTHERLAND_T_REF_K = 273.15
SUTHERLAND_S_K = 110.4


def air_dynamic_viscosity(temperature_k):
    """Dynamic viscosity of air by Sutherland's law, ``μ = μ₀ (T/T₀)^{3/2} (T₀ + S)/(T + S)``.

    White (2006), Table 1-2: ``μ₀ = 1.716e-5 Pa s`` at ``T₀ = 273.15 K``, ``S = 110.4 K``;
    1.81e-5 Pa s at 20 °C. Independent of pressure (kinetic theory). [Pa s]
    """
    t = temperature_k / SUTHERLAND_T_REF_K
    return SUTHERLAND_MU_REF_PA_S * t**1.5 * (SUTHERLAND_T_REF_K + SUTHERLAND_S_K) / (temperature_k + SUTHERLAND_S_K)


#: Dilute-gas viscosities of the lifting gases and their power-law exponents: helium 18.7 µPa s
#: at 273.15 K and 19.9 at 300 K (NIST SRD 134, https://webarchive.library.unt.edu/web/20121007100124/http://www.nist.gov/pml/div685/grp02/srd_134_helium.cfm),
#: hydrogen 6.8 at 200 K and 8.9 at 300 K (CRC Handbook, "Viscosity of gases", Huber & Harvey). [Pa s], [K], [-]
GAS_VISCOSITY = {"helium": (19.9e-6, 300.0, 0.664), "hydrogen": (8.9e-6, 300.0, 0.664)}


def lifting_gas_viscosity(gas, temperature_k, purity=1.0):
    """Dynamic viscosity of the lifting gas, ``μ = μ_ref (T/T_ref)^n``, mixed with air by volume fraction.

    The power law passes through the two tabulated points of :data:`GAS_VISCOSITY`; the
    mixture rule (linear in the volume fraction) is a simplification of Wilke's rule,
    adequate for the purities above 90 % that envelopes hold. [Pa s]
    """
    mu_ref, t_ref, n = GAS_VISCOSITY[gas]
    mu = mu_ref * (temperature_k / t_ref) ** n
    return purity * mu + (1.0 - purity) * air_dynamic_viscosity(temperature_k)


def stokes_layer_shear_factor(air_density, kinematic_viscosity, frequency):
    """Wall shear per unit slip velocity of an oscillatory boundary layer, ``ρ √(ν ω / 2)``.

    The in-phase (dissipative) part of the shear on a plate oscillating tangentially at
    ``ω`` (Stokes' second problem; Landau & Lifshitz §24: ``σ = √(ηρω/2)(1 − i) u``). Valid
    while the layer ``δ = √(2ν/ω)`` is thin against the body. [N s m⁻³]
    """
    return air_density * math.sqrt(0.5 * kinematic_viscosity * frequency)


def spheroid_area_moments(semi_major, semi_minor, samples=2001):
    """Surface area and second moments of area of a prolate spheroid about its centre.

    Returns ``(S, J_axial, J_transverse)``: ``S`` [m²]; ``J_axial = ∫ ρ⊥² dA`` about the
    symmetry axis and ``J_transverse = ∫ (x² + ρ⊥²/2) dA`` about an equatorial axis [m⁴]
    (the shell inertia of :func:`spheroid_shell_inertia` per unit areal density). A sphere
    gives ``J = ⅔ R² · 4πR²`` about every axis.
    """
    area = spheroid_surface_area(semi_major, semi_minor)
    j_ax, j_tr = spheroid_shell_inertia(area, semi_major, semi_minor, samples)
    return area, j_ax, j_tr


def envelope_translation_damping(shear_factor, area, added_mass_coeff):
    """Linear (skin-friction) drag coefficient of an envelope oscillating in translation. [N s m⁻¹]

    ``c = ρ√(νω/2) · (1 + k)² · ⅔ S``: the dissipation of the Stokes layer under the potential
    flow's slip velocity. For a sphere (``k = ½``) this is ``6π R² ρ √(νω/2)``, exactly the
    dissipative high-frequency term of Stokes' oscillating-sphere drag ``6πηR(1 + R/δ)``
    (Landau & Lifshitz §24, problem 5). For a spheroid the slip ``(1 + k) U sin χ`` of the
    sphere is kept with the spheroid's own added-mass coefficient ``k`` (Lamb's k₁ axially,
    k₂ transversely): exact for the sphere, an approximation for a spheroid.

    Parameters
    ----------
    shear_factor : float
        :func:`stokes_layer_shear_factor`. [N s m⁻³]
    area : float
        Envelope surface area. [m²]
    added_mass_coeff : float
        Lamb's coefficient for the direction of motion. [-]
    """
    return shear_factor * (1.0 + added_mass_coeff) ** 2 * (2.0 / 3.0) * area


def envelope_rotation_damping(shear_factor, area_moment):
    """Linear damping moment coefficient of an envelope rotating about its own centre. [N m s]

    ``D = ρ√(νω/2) ∫ ρ⊥² dA``: the Stokes-layer shear of a surface sliding at ``Ω ρ⊥``. Exact
    (thin layer) for a sphere, ``(8π/3) R⁴ ρ √(νω/2)`` (Landau & Lifshitz §24, problem 2:
    rotational oscillations of a sphere, ``δ ≪ R``), and for a body of revolution about its
    axis. About an equatorial axis a spheroid also pushes air normal to its surface; that
    potential flow adds slip which this term leaves out, so it is a lower bound there.

    Parameters
    ----------
    shear_factor : float
        :func:`stokes_layer_shear_factor`. [N s m⁻³]
    area_moment : float
        ``∫ ρ⊥² dA`` about the rotation axis (:func:`spheroid_area_moments`). [m⁴]
    """
    return shear_factor * area_moment


def laminar_skin_friction_coefficient(reynolds):
    """Mean skin-friction coefficient of a laminar flat plate, Blasius ``C_f = 1.328 / √Re``.

    For steady flow (a drift, not a swing), on the wetted area; laminar below Re ≈ 5·10⁵
    (Wegener, *What Makes Airplanes Fly?*, 1991, as quoted at
    https://princeton.edu/~maelabs/hpt/mechanics/mecha_48.htm: ``C_f = 1.33 Re^-0.5``). [-]
    """
    return 1.328 / math.sqrt(reynolds)


def contained_gas_inertia(gas_mass, semi_major, semi_minor):
    """Effective moments of inertia of an inviscid gas filling a rotating spheroidal envelope.

    The gas moves irrotationally: turning the envelope about an equatorial axis only
    reshapes it, and the gas's effective inertia is the rigid one ``m (a² + b²)/5`` times
    ``((a² − b²)/(a² + b²))²`` (Lamb, *Hydrodynamics*, 6th ed. 1932, §110, the liquid in a
    rotating ellipsoidal case; the elliptic-cylinder form of the same result is in Greenhill,
    "Hydromechanics", *Encyclopaedia Britannica* 11th ed., vol. 14,
    https://bitlit.ru/page/en/various/encyclopaedia-britannica-11th-edition-hydromechanics-to-ichnography-volume-14-slice-2/71).
    About the symmetry axis, and for a sphere about any axis, the gas does not turn at all.
    A swing reverses every second or so, far sooner than viscosity could spin the gas up
    (Greenspan & Howard's spin-up time ``R/√(νΩ)`` ≈ 10 s, diffusion ``R²/ν`` ≈ 10 min for
    helium in a 0.3 m envelope): the gas stays irrotational outside a thin wall layer, whose
    dissipation ``plant.envelope_damping`` counts.

    Returns
    -------
    (I_axial, I_transverse): about the envelope centre. [kg m²]
    """
    a2, b2 = semi_major * semi_major, semi_minor * semi_minor
    ratio = (a2 - b2) / (a2 + b2)
    return 0.0, gas_mass * (a2 + b2) / 5.0 * ratio * ratio


def rigid_gas_inertia(gas_mass, semi_major, semi_minor):
    """Moments of inertia of the gas if it turned with the envelope as a solid. [kg m²]

    ``(2/5) m b²`` axially and ``m (a² + b²)/5`` transversely (uniform solid spheroid): the
    upper bound, for comparison with :func:`contained_gas_inertia`.
    """
    return 0.4 * gas_mass * semi_minor * semi_minor, gas_mass * (semi_major**2 + semi_minor**2) / 5.0


# ------------------------------------------------- bluff-body drag at low Reynolds number
# A gondola of a few cm swinging at cm/s sits at Re = |v| L / ν ≈ 10²-10³, where a bluff
# body's drag coefficient is no constant: it rises as 24/Re towards Stokes' linear law. The
# standard drag curve of a sphere in the closed form of Clift & Gauvin (1970) covers the whole
# subcritical range, Re < 2·10⁵, within about 6 % of the data:
#     C_D = 24/Re (1 + 0.15 Re^0.687) + 0.42 / (1 + 4.25·10⁴ Re^-1.16).
# R. Clift & W. H. Gauvin, "The motion of particles in turbulent gas streams", Proc. Chemeca
# '70, vol. 1, p. 14 (1970); as reproduced in Clift, Grace & Weber, *Bubbles, Drops and
# Particles* (1978), Table 5.2, and compared with 408 data points by Turton & Levenspiel,
# "A short note on the drag correlation for spheres", Powder Technol. 47 (1986) 83.
#: Clift & Gauvin's Newton-regime limit of C_D (Re → ∞); the body's ``C_D·A`` is taken there. [-]
CLIFT_GAUVIN_NEWTON_CD = 0.42


def bluff_body_drag_speed(speed, length, kinematic_viscosity):
    """Reynolds-dependent drag of a bluff body, as a speed: ``φ(Re)·|v|`` [m s⁻¹].

    The drag along the airspeed ``v`` of a body of Newton-regime drag area ``C_D·A`` is
    ``F = −½ ρ (C_D·A) φ(Re) |v| v`` with ``φ = C_D(Re)/0.42`` the Clift–Gauvin standard
    drag curve (above) over its high-Re limit and ``Re = |v| L / ν``. Written as ``φ |v|`` it
    has no singularity at rest:

    ``φ |v| = 24 ν (1 + 0.15 Re^0.687) / (0.42 L) + |v| Re^1.16 / (Re^1.16 + 4.25·10⁴)``.

    At rest it is Stokes' law: for a sphere of diameter ``L`` (``C_D·A = 0.42 π L²/4``) the
    force is ``3π μ L v``; at Re ≈ 10⁴ it is the quadratic law (φ = 0.99); in between it is
    larger than the quadratic law (φ = 1.1 at Re = 10³, 2.6 at 10², 10 at 10). Branch-free:
    floats or arrays.

    Parameters
    ----------
    speed : float or ndarray
        Airspeed magnitude ``|v|``. [m s⁻¹]
    length : float
        Reynolds length: the diameter of the equivalent sphere. [m]
    kinematic_viscosity : float
        ``ν`` of the air. [m² s⁻¹]
    """
    re = speed * length / kinematic_viscosity
    re_116 = re**1.16
    return (24.0 * kinematic_viscosity * (1.0 + 0.15 * re**0.687) / (CLIFT_GAUVIN_NEWTON_CD * length)
            + speed * re_116 / (re_116 + 4.25e4))
