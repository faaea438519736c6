"""The plant: state layout, mass properties and the 6-DOF right-hand side.

Assumptions (MODEL.md §1-4): flat, non-rotating Earth; world frame NED (z down),
body frame FRD with its origin at the drone's CG; attitude as a unit quaternion
``(w, x, y, z)`` rotating body to world. The drone, envelope fabric, lifting gas and
payload are rigid masses; the lifting gas translates with the envelope but moves
irrotationally inside it, so it adds only Lamb's reduced inertia about an equatorial axis
(none for a sphere; ``Aerostat.gas_motion``). The envelope's added mass acts at its
centre, and so do its form drag and its boundary-layer damping (:func:`envelope_damping`:
the Stokes layers outside, against the air, and inside, against the gas). The fuselage drag
acts at the origin: quadratic, or, for a blimp's gondola (``Airframe.drag_length_m``), on
the sphere's Reynolds-dependent drag curve. Equations of motion in body axes about the origin,
in Kirchhoff's form (Fossen 2011, eq. 6.43; Li & Nahon 2011):

    M [v̇; ω̇] = τ − [ω × p; ω × h + v × p],   [p; h] = M [v; ω],

with ``M = M_RB + M_A`` the 6×6 generalised mass matrix. Without an aerostat this is
the ordinary rigid quadrotor. The added-mass terms use the ground velocity (the wind
is taken as steady and slow against the vehicle's own motion).

State layout (:data:`STATE_NAMES`): position NED [m], body velocity [m s⁻¹], quaternion
[-], body rates [rad s⁻¹], motor-shaft speeds [rad s⁻¹].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import effects, envelope_shape
from .frames import euler_from_quaternion, quaternion_from_euler_scalar, rotation_matrix  # noqa: F401 (re-exported)
from .memo import frozen_array, per_vehicle
from .params import Vehicle
from .validation import ParameterError, check_finite, check_range

STATE_NAMES = (
    "x_m", "y_m", "z_m",
    "u_mps", "v_mps", "w_mps",
    "qw", "qx", "qy", "qz",
    "p_radps", "q_radps", "r_radps",
    "omega_1_radps", "omega_2_radps", "omega_3_radps", "omega_4_radps",
)
N_STATES = len(STATE_NAMES)
POS, VEL, QUAT, RATES, ROTORS = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13), slice(13, 17)

#: Gain of the constraint term that pulls the quaternion back onto the unit sphere. [s⁻¹]
QUAT_NORM_GAIN = 1.0
#: Natural frequency of the ground contact spring with the rigid mass. [Hz]
GROUND_FREQUENCY_HZ = 5.0
GROUND_DAMPING_RATIO = 0.7


@dataclass(frozen=True)
class Wind:
    """Wind in the world frame: a steady part and a 1−cos gust (FAR 25.341 shape).

    Parameters
    ----------
    steady_ned : tuple of 3 floats
        Steady wind velocity, north-east-down. [m s⁻¹]
    gust_ned : tuple of 3 floats
        Peak gust velocity added to it. [m s⁻¹]
    gust_start_s, gust_duration_s : float
        Gust onset and length. [s]
    """

    steady_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_start_s: float = 0.0
    gust_duration_s: float = 1.0

    def __post_init__(self):
        for i in range(3):
            check_range(f"Wind.steady_ned[{i}]", self.steady_ned[i], -50.0, 50.0)
            check_range(f"Wind.gust_ned[{i}]", self.gust_ned[i], -50.0, 50.0)
        check_range("Wind.gust_start_s", self.gust_start_s, 0.0, 1e6)
        check_range("Wind.gust_duration_s", self.gust_duration_s, 0.0, 1e6, lo_open=True)

    def at(self, t):
        """Wind velocity NED at time ``t`` [s]; floats or arrays. [m s⁻¹]"""
        phase = np.clip((np.asarray(t, dtype=float) - self.gust_start_s) / self.gust_duration_s, 0.0, 1.0)
        shape = 0.5 * (1.0 - np.cos(2.0 * math.pi * phase))
        return tuple(s + g * shape for s, g in zip(self.steady_ned, self.gust_ned))


# ----------------------------------------------------------------- mass properties
def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


@dataclass(frozen=True)
class MassProperties:
    """Mass properties about the body origin (drone CG), body axes.

    ``mass_matrix`` is the 6×6 ``M_RB + M_A``; ``rigid_mass`` [kg]; ``cg_m`` the composite
    CG [m]; ``cb_m`` the centre of buoyancy [m]; ``inertia_origin`` the rigid 3×3
    inertia about the origin [kg m²]; ``added`` the added-mass part of the 6×6.
    """

    mass_matrix: np.ndarray
    rigid_mass: float
    cg_m: np.ndarray
    cb_m: np.ndarray
    inertia_origin: np.ndarray
    added: np.ndarray


@per_vehicle
def mass_properties(vehicle: Vehicle) -> MassProperties:
    """Assemble drone, payload, envelope, gas and added mass into the 6×6 matrix.

    A mass ``m`` at ``r`` contributes ``[[m I, −m S(r)], [m S(r), I_c − m S(r)²]]``; the
    added mass ``A = diag(A_t, A_r)`` at the envelope centre ``r`` contributes ``Hᵀ A H``
    with ``H = [[I, −S(r)], [0, I]]`` (the velocity of the centre is ``v − S(r) ω``).
    Remembered per vehicle (``memo.per_vehicle``); the arrays are read-only.
    """
    af = vehicle.airframe
    m_drone = af.mass_kg + vehicle.payload_kg
    inertia = np.diag(np.array(af.inertia_kg_m2, dtype=float))
    first_moment = np.zeros(3)
    mass = m_drone
    added = np.zeros((6, 6))
    cb = np.zeros(3)
    st = vehicle.aerostat
    if st is not None:
        cb = np.array([0.0, 0.0, -st.centre_height_m])
        a, b = st.semi_axes_m
        m_env = st.envelope_mass_kg
        m_gas = vehicle.gas_mass_kg
        s = _skew(cb)
        if st.shape == "oblate":  # a saucer, axis vertical: the general ellipsoid (issue 12)
            shell_d, gas_d, added_d = envelope_shape.mass_diagonals(st, m_env, m_gas, vehicle.atmosphere.air_density)
        else:
            i_ax, i_tr = effects.spheroid_shell_inertia(m_env, a, b)
            g_ax, g_tr = _gas_inertia(st.gas_motion, m_gas, a, b)
            shell_d, gas_d = (i_ax, i_tr, i_tr), (g_ax, g_tr, g_tr)
            m_x, m_yz, j_x, j_yz = effects.spheroid_added_mass(vehicle.atmosphere.air_density, a, b)
            added_d = (m_x, m_yz, m_yz, j_x, j_yz, j_yz)
        inertia = inertia + np.diag([shell_d[i] + gas_d[i] for i in range(3)]) - (m_env + m_gas) * (s @ s)
        first_moment = first_moment + (m_env + m_gas) * cb
        mass += m_env + m_gas
        a_local = np.diag(added_d)
        h = np.eye(6)
        h[0:3, 3:6] = -s
        added = h.T @ a_local @ h
    cg = first_moment / mass
    s_fm = _skew(first_moment)
    rigid = np.zeros((6, 6))
    rigid[0:3, 0:3] = mass * np.eye(3)
    rigid[0:3, 3:6] = -s_fm
    rigid[3:6, 0:3] = s_fm
    rigid[3:6, 3:6] = inertia
    return MassProperties(frozen_array(rigid + added), mass, frozen_array(cg), frozen_array(cb), frozen_array(inertia),
                          frozen_array(added))


def _gas_inertia(motion: str, m_gas: float, a: float, b: float) -> tuple[float, float]:
    """The lifting gas's own (axial, transverse) inertia about the envelope centre. [kg m²]"""
    if motion == "irrotational":
        return effects.contained_gas_inertia(m_gas, a, b)
    if motion == "rigid":
        return effects.rigid_gas_inertia(m_gas, a, b)
    return 0.0, 0.0  # "point": the gas translates with the envelope and nothing more


#: Frequency of the envelope's boundary layer when the vehicle has no buoyancy pendulum
#: (centre of buoyancy not above the CG) and the aerostat names none. [rad s⁻¹]
FALLBACK_DAMPING_FREQUENCY_RADPS = 1.0


def swing_frequencies(vehicle: Vehicle, mp: MassProperties | None = None) -> tuple[float, float]:
    """Small-angle buoyancy-pendulum frequencies ``(roll, pitch)``, body free to translate. [rad s⁻¹]

    ``ω² = k / (M_rr − M_tr²/M_tt)`` with ``k = (W r_g − B r_b)_z`` the restoring stiffness and
    the 6×6 mass matrix (added mass included); the same formula as
    ``stability.pendulum_frequency``. NaN where ``k ≤ 0`` (no pendulum). The buoyancy pendulum's
    alone: a tilt stiffness (``EffectSettings.tilt_stiffness_nm``), which the plant adds to the same
    arm, is left out (it is no weight or buoyancy; the linearised modes of ``stability`` include it).
    """
    mp = mp if mp is not None else mass_properties(vehicle)
    mm = mp.mass_matrix
    k = float((vehicle.weight_n * mp.cg_m - vehicle.buoyancy_n * mp.cb_m)[2])
    out = []
    for t, r in ((1, 3), (0, 4)):
        i_eff = mm[r, r] - mm[t, r] ** 2 / mm[t, t]
        out.append(math.sqrt(k / i_eff) if k > 0 else math.nan)
    return out[0], out[1]


@dataclass(frozen=True)
class EnvelopeDamping:
    """Linear boundary-layer damping of the envelope, at its centre, body axes.

    ``translation_nspm`` (x, y, z) [N s m⁻¹] acts on the air-relative velocity of the envelope
    centre; ``rotation_nms`` (x, y, z) [N m s] on the body rates; ``frequency_radps`` the
    (x, y, z) frequencies they were evaluated at [rad s⁻¹]. Zero without an aerostat or with
    ``damping_scale = 0``.
    """

    translation_nspm: tuple[float, float, float]
    rotation_nms: tuple[float, float, float]
    frequency_radps: tuple[float, float, float]


@per_vehicle
def envelope_damping(vehicle: Vehicle, mp: MassProperties | None = None) -> EnvelopeDamping:
    """The envelope's Stokes-layer damping coefficients (``effects.envelope_*_damping``).

    Each axis is evaluated at the frequency it swings at: roll rate and sway at the roll
    pendulum, pitch rate and surge at the pitch pendulum, yaw and heave (no pendulum) at the
    slower of the two; ``Aerostat.damping_frequency_radps`` overrides all three. ``mp`` is
    ``mass_properties(vehicle)`` when the caller has it. Remembered per vehicle.
    """
    st = vehicle.aerostat
    if st is None or st.damping_scale == 0.0:
        return EnvelopeDamping((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (math.nan, math.nan, math.nan))
    if st.damping_frequency_radps is not None:
        w_roll = w_pitch = w_other = st.damping_frequency_radps
    else:
        w_roll, w_pitch = swing_frequencies(vehicle, mp)
        live = [w for w in (w_roll, w_pitch) if math.isfinite(w)]
        w_other = min(live) if live else FALLBACK_DAMPING_FREQUENCY_RADPS
        w_roll = w_roll if math.isfinite(w_roll) else w_other
        w_pitch = w_pitch if math.isfinite(w_pitch) else w_other
    atm = vehicle.atmosphere
    rho = atm.air_density
    nu = effects.air_dynamic_viscosity(atm.temperature_K) / rho
    freq = (w_pitch, w_roll, w_other)  # surge swings with pitch, sway with roll
    rot_freq = (w_roll, w_pitch, w_other)
    rho_gas = atm.gas_density(st.gas, st.purity)
    nu_gas = effects.lifting_gas_viscosity(st.gas, atm.temperature_K, st.purity) / rho_gas
    if st.shape != "sphere":  # the exact potential slip of the spheroid (issue 12)
        return EnvelopeDamping(*envelope_shape.stokes_layer_damping(st, freq, rot_freq, (rho, nu), (rho_gas, nu_gas)))
    a, b = st.semi_axes_m
    k1, k2, _ = effects.lamb_coefficients(a / b)
    area, j_ax, j_tr = effects.spheroid_area_moments(a, b)
    shear = [st.damping_scale * effects.stokes_layer_shear_factor(rho, nu, w) for w in freq]
    trans = tuple(effects.envelope_translation_damping(sh, area, k) for sh, k in zip(shear, (k1, k2, k2)))
    # The envelope's wall slides against the outside air and, unless the gas turns with it,
    # against the gas inside (its irrotational core stays put): two Stokes layers.
    inner = 0.0 if st.gas_motion == "rigid" else 1.0
    rot = tuple(effects.envelope_rotation_damping(
        st.damping_scale * (effects.stokes_layer_shear_factor(rho, nu, w)
                            + inner * effects.stokes_layer_shear_factor(rho_gas, nu_gas, w)), j)
        for w, j in zip(rot_freq, (j_ax, j_tr, j_tr)))
    return EnvelopeDamping(trans, rot, freq)


def hover_rotor_speed(vehicle: Vehicle) -> float:
    """Motor-shaft speed at which four rotors carry the net weight; 0 if lighter than air. [rad s⁻¹]"""
    thrust = max(vehicle.net_weight_n, 0.0) / 4.0
    return math.sqrt(thrust / vehicle.propulsion.thrust_coeff)


def steady_pwm(vehicle: Vehicle, omega: float, battery_v: float | None = None) -> float:
    """PWM that holds motor-shaft speed ``omega`` [rad s⁻¹] at steady state. [PWM counts]

    From ``K i = c ω² + b ω`` and ``V = R i + K ω``.
    """
    pr = vehicle.propulsion
    v_bat = vehicle.battery.voltage_v if battery_v is None else battery_v
    current = (pr.load_coeff * omega * omega + pr.friction_nms * omega) / pr.back_emf_constant
    voltage = pr.resistance_ohm * current + pr.back_emf_constant * omega
    return voltage / v_bat * pr.pwm_max


def steady_rotor_speed(vehicle: Vehicle, pwm, battery_v):
    """Motor-shaft speed at which a constant command ``pwm`` holds steady. [rad s⁻¹]

    The positive root of ``c ω² + (K²/R + b) ω − K V / R = 0``, the steady state of
    ``effects.rotor_acceleration`` with the current of ``effects.motor_current``.
    Floats or arrays.
    """
    pr = vehicle.propulsion
    voltage = np.maximum(effects.motor_voltage(pwm, battery_v, pr.pwm_max), 0.0)
    a = pr.load_coeff
    b = pr.back_emf_constant**2 / pr.resistance_ohm + pr.friction_nms
    c = -pr.back_emf_constant * voltage / pr.resistance_ohm
    return (-b + np.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)


# ----------------------------------------------------------------- right-hand side
#: The non-zero entries of the 6×6 mass matrix and of its inverse: the envelope's centre lies
#: on the body z axis and the airframe's inertia is diagonal (:func:`mass_properties`), so
#: only surge–pitch and sway–roll couple.
MASS_PATTERN = ((0, 0), (0, 4), (1, 1), (1, 3), (2, 2), (3, 1), (3, 3), (4, 0), (4, 4), (5, 5))


def check_mass_pattern(mm: np.ndarray, mm_inv: np.ndarray) -> None:
    """Refuse a mass matrix with entries outside :data:`MASS_PATTERN` (the plant would drop them)."""
    outside = np.ones((6, 6), dtype=bool)
    outside[tuple(np.array(MASS_PATTERN).T)] = False
    for name, m in (("mass matrix", mm), ("inverse mass matrix", mm_inv)):
        worst = float(np.max(np.abs(m[outside])))
        if worst > 1e-12 * float(np.max(np.abs(m))):
            raise ParameterError(f"{name} has an entry {worst:.3g} outside plant.MASS_PATTERN: the plant's Kirchhoff "
                             "products assume the envelope centre on the body z axis and a diagonal inertia")


def make_plant_rhs(vehicle: Vehicle, wind: Wind | None = None):
    """Build the open-loop plant right-hand side ``f(t, s, pwm, v_bat) -> ds/dt``.

    ``s`` is a list (or tuple) of the 17 states, ``pwm`` a 4-sequence of motor commands
    [PWM counts], ``v_bat`` the battery voltage [V]; the result is a list. Constants
    are folded into the closure once, and the body is scalar float arithmetic: this
    function runs hundreds of thousands of times in a fit (DESIGN.md, "hot path").
    The body has no branch on the state, so it also evaluates many states at once when
    each entry of ``s``, ``pwm`` and ``v_bat`` is a numpy array of equal length (the
    fit's windows, integrated in lockstep).
    """
    wind = wind or Wind()
    mp = mass_properties(vehicle)
    af, pr = vehicle.airframe, vehicle.propulsion
    st = vehicle.aerostat
    g = effects.G0
    rho = vehicle.atmosphere.air_density
    weight = mp.rigid_mass * g
    buoy = vehicle.buoyancy_n
    # Gravity at the CG and buoyancy at the CB: force (W − B) ĝ, moment (W r_cg − B r_cb) × ĝ.
    net_w = weight - buoy
    # CG and CB lie on the body z axis (checked below): the arm is (0, 0, arm_z), r_cb = (0, 0, cbz).
    arm_z = float(weight * mp.cg_m[2] - buoy * mp.cb_m[2])
    # A tilt stiffness K (tilt_stiffness.tilt_restoring_moment) has the pendulum's form K (ẑ × ĝ):
    # folded into the arm, it costs nothing per call.
    arm_z += vehicle.effects.tilt_stiffness_nm or 0.0
    cbz = float(mp.cb_m[2])
    env_drag = 0.5 * rho * st.drag_coefficient * st.frontal_area_m2 if st is not None else 0.0
    damp = envelope_damping(vehicle)
    (ctx, cty, ctz), (crx, cry, crz) = damp.translation_nspm, damp.rotation_nms
    env_aero = bool(env_drag or ctx or crx)
    cdx, cdy, cdz = af.drag_area_m2
    # A blimp's gondola: Reynolds-dependent drag (Clift & Gauvin), at the body origin (its CG).
    gon_len = af.drag_length_m or 0.0
    gon_k = -0.5 * rho
    nu_air = effects.air_dynamic_viscosity(vehicle.atmosphere.temperature_K) / rho
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = af.rotor_positions_m
    s1, s2, s3, s4 = (float(s) for s in af.spin_directions)
    c_t, c_q = pr.thrust_coeff, pr.torque_coeff
    k_e, res, load, fric, j_rot = pr.back_emf_constant, pr.resistance_ohm, pr.load_coeff, pr.friction_nms, pr.rotor_inertia_kg_m2
    pwm_scale = 1.0 / pr.pwm_max
    inv_res, inv_j = 1.0 / res, 1.0 / j_rot
    kd_x, kd_y, kd_z = (0.5 * rho * c for c in af.drag_area_m2)  # effects.quadratic_drag's ½ ρ C_D A
    h_gyro = pr.propeller_inertia_kg_m2 / pr.gear_ratio  # propeller momentum per motor-shaft speed
    mm = mp.mass_matrix
    # M and M⁻¹ couple only surge with pitch and sway with roll (:data:`MASS_PATTERN`): the
    # Kirchhoff products below use their ten non-zero entries, not all 36.
    mm_inv = np.linalg.inv(mm)
    check_mass_pattern(mm, mm_inv)
    if mp.cg_m[0] or mp.cg_m[1] or mp.cb_m[0] or mp.cb_m[1]:
        raise ParameterError(f"CG {mp.cg_m.tolist()} or CB {mp.cb_m.tolist()} off the body z axis: the plant's "
                             "gravity, buoyancy and envelope terms assume both on it")
    m00, m04, m11, m13, m22, m31, m33, m40, m44, m55 = (float(mm[i, j]) for i, j in MASS_PATTERN)
    i00, i04, i11, i13, i22, i31, i33, i40, i44, i55 = (float(mm_inv[i, j]) for i, j in MASS_PATTERN)
    k_ground = mp.rigid_mass * (2.0 * math.pi * GROUND_FREQUENCY_HZ) ** 2
    c_ground = 2.0 * GROUND_DAMPING_RATIO * math.sqrt(k_ground * mm[2, 2])
    foot = af.foot_half_span_m
    c_rot_ground = c_ground * foot * foot  # the feet's rotational friction [N m s]
    wsx, wsy, wsz = wind.steady_ned
    wgx, wgy, wgz = wind.gust_ned
    g_t0, g_len = wind.gust_start_s, wind.gust_duration_s
    gusty = any(wind.gust_ned)
    # An accelerating air mass pushes the envelope: the pressure gradient that accelerates
    # the air (Froude–Krylov, ρV) plus the added mass it drags along (Fossen 2011, §6.3.4
    # for currents; the same for gusts): F = (M_A,t + ρV) a_air, at the centre of buoyancy.
    if st is not None:
        ma_x, ma_y, ma_z = envelope_shape.translation_added_masses(st, rho)
        fk = rho * st.volume_m3
        gust_kx, gust_kyz, gust_kz = ma_x + fk, ma_y + fk, ma_z + fk
    else:
        gust_kx = gust_kyz = gust_kz = 0.0
    two_pi = 2.0 * math.pi
    kq = QUAT_NORM_GAIN
    cos, sin = math.cos, math.sin
    # Effects beyond the baseline (effect_settings.EffectSettings): each a closure constant, so
    # an effect that is off costs one test of a constant per call.
    ex = vehicle.effects
    ge_gain = ex.ground_effect_gain
    rotor_r = af.rotor_radius_m
    k_rd = ex.rotor_drag_coeff
    k_in = ex.climb_inflow_coeff
    leak = ex.helium_leak_rate if st is not None else None
    if leak is not None:
        # A slack envelope that leaks shrinks: it loses buoyancy and the gas's weight alike,
        # both at the envelope centre, so the net lift falls by (ρ_air − ρ_gas) ΔV g. (The
        # mass matrix keeps the full gas and added mass: their change is second order.)
        net_lift0 = buoy - vehicle.gas_mass_kg * g
    seg_wind = ex.wind_ne_mps
    seg_t0, seg_t1 = ex.wind_window_s or (-math.inf, math.inf)
    bias = ex.moment_bias_nm
    # Rotor effects the attitude sees (issue 10): the rotors' own inflow from the body
    # rates, blade flapping in translation, rotors that differ.
    k_rr = ex.rotor_rate_damping_coeff
    k_fl = ex.flapping_moment_coeff
    if ex.rotor_asymmetry is not None:
        fa1, fa2, fa3, fa4 = effects.rotor_asymmetry_factors(ex.rotor_asymmetry, af.rotor_positions_m,
                                                             af.spin_directions)
    else:
        fa1 = fa2 = fa3 = fa4 = 1.0
    ct1, ct2, ct3, ct4 = c_t * fa1, c_t * fa2, c_t * fa3, c_t * fa4  # each rotor's C_T
    cq1, cq2, cq3, cq4 = c_q * s1 * fa1, c_q * s2 * fa2, c_q * s3 * fa3, c_q * s4 * fa4  # C_Q with its spin sign

    def rhs(t, s, pwm, v_bat):
        _, _, z, u, v, w, qw, qx, qy, qz, p, q, r, w1, w2, w3, w4 = s[:17]
        # Rotation body→world (rows) from the quaternion: frames.rotation_matrix, written out
        # on the ten products of the quaternion's components, each formed once.
        ww, xx, yy, zz = qw * qw, qx * qx, qy * qy, qz * qz
        xy, xz, yz, wx, wy, wz = qx * qy, qx * qz, qy * qz, qw * qx, qw * qy, qw * qz
        r00 = 1.0 - 2.0 * (yy + zz); r01 = 2.0 * (xy - wz); r02 = 2.0 * (xz + wy)
        r10 = 2.0 * (xy + wz); r11 = 1.0 - 2.0 * (xx + zz); r12 = 2.0 * (yz - wx)
        r20 = 2.0 * (xz - wy); r21 = 2.0 * (yz + wx); r22 = 1.0 - 2.0 * (xx + yy)

        # Gravity and buoyancy (ĝ = world down in body axes = third row of R).
        if leak is None:
            nw, az_ = net_w, arm_z
        else:
            lost = net_lift0 - effects.leaking_buoyancy(net_lift0, t, leak)  # net lift lost so far [N]
            nw = net_w + lost
            az_ = arm_z + lost * cbz
        fx = nw * r20; fy = nw * r21; fz = nw * r22
        mx = -az_ * r21; my = az_ * r20; mz = 0.0  # (0, 0, arm_z) × ĝ
        if bias is not None:
            mx += bias[0]; my += bias[1]; mz += bias[2]

        # Rotors: DC motor, thrust C_T ω², reaction torque by spin direction, gyroscopics.
        # effects.motor_current written out: i = (V − K_e ω)/R, clipped at 0 below (no
        # regeneration) as (i + |i|)/2, which is branch-free for arrays too.
        kv = pwm_scale * v_bat
        i1 = (pwm[0] * kv - k_e * w1) * inv_res; i2 = (pwm[1] * kv - k_e * w2) * inv_res
        i3 = (pwm[2] * kv - k_e * w3) * inv_res; i4 = (pwm[3] * kv - k_e * w4) * inv_res
        i1 = 0.5 * (i1 + abs(i1)); i2 = 0.5 * (i2 + abs(i2)); i3 = 0.5 * (i3 + abs(i3)); i4 = 0.5 * (i4 + abs(i4))
        sq1 = w1 * w1; sq2 = w2 * w2; sq3 = w3 * w3; sq4 = w4 * w4
        t1 = ct1 * sq1; t2 = ct2 * sq2; t3 = ct3 * sq3; t4 = ct4 * sq4
        if ge_gain is not None:
            ge = effects.ground_effect_ratio(-z, rotor_r, ge_gain)
            t1 = t1 * ge; t2 = t2 * ge; t3 = t3 * ge; t4 = t4 * ge
        fz -= t1 + t2 + t3 + t4
        mx -= y1 * t1 + y2 * t2 + y3 * t3 + y4 * t4
        my += x1 * t1 + x2 * t2 + x3 * t3 + x4 * t4
        mz -= cq1 * sq1 + cq2 * sq2 + cq3 * sq3 + cq4 * sq4
        h_z = h_gyro * (s1 * w1 + s2 * w2 + s3 * w3 + s4 * w4)
        mx -= q * h_z
        my += p * h_z

        # Airspeed: ground velocity minus wind, in body axes.
        gust_force = False
        if gusty and g_t0 < t < g_t0 + g_len:
            phase = two_pi * (t - g_t0) / g_len
            shape = 0.5 * (1.0 - cos(phase))
            wnx = wsx + wgx * shape; wny = wsy + wgy * shape; wnz = wsz + wgz * shape
            if gust_kx:
                rate = 0.5 * sin(phase) * two_pi / g_len  # d(shape)/dt [s⁻¹]
                anx, any_, anz = wgx * rate, wgy * rate, wgz * rate
                gust_force = True
        else:
            wnx, wny, wnz = wsx, wsy, wsz
        if seg_wind is not None:
            inside = (t >= seg_t0) * (t < seg_t1)  # branch-free: t may be an array of window times
            wnx = wnx + seg_wind[0] * inside; wny = wny + seg_wind[1] * inside
        ua = u - (r00 * wnx + r10 * wny + r20 * wnz)
        va = v - (r01 * wnx + r11 * wny + r21 * wnz)
        wa = w - (r02 * wnx + r12 * wny + r22 * wnz)
        if k_in is not None:
            # Climb inflow: the axial airspeed up through the disc is −w_a; its thrust change
            # acts along −z, hence the moments of the four rotors change too.
            dt1 = effects.climb_inflow_thrust_loss(k_in, w1, -wa); dt2 = effects.climb_inflow_thrust_loss(k_in, w2, -wa)
            dt3 = effects.climb_inflow_thrust_loss(k_in, w3, -wa); dt4 = effects.climb_inflow_thrust_loss(k_in, w4, -wa)
            fz -= dt1 + dt2 + dt3 + dt4
            mx -= y1 * dt1 + y2 * dt2 + y3 * dt3 + y4 * dt4
            my += x1 * dt1 + x2 * dt2 + x3 * dt3 + x4 * dt4
        if k_rd is not None:
            w_sum = w1 + w2 + w3 + w4
            fx += effects.rotor_drag_force(k_rd, w_sum, ua)
            fy += effects.rotor_drag_force(k_rd, w_sum, va)
        if k_rr is not None:
            # Rate damping: each rotor's own axial speed from p, q (its w_a part is climb inflow's).
            dt1 = effects.climb_inflow_thrust_loss(k_rr, w1, effects.rotor_axial_velocity(0.0, p, q, x1, y1))
            dt2 = effects.climb_inflow_thrust_loss(k_rr, w2, effects.rotor_axial_velocity(0.0, p, q, x2, y2))
            dt3 = effects.climb_inflow_thrust_loss(k_rr, w3, effects.rotor_axial_velocity(0.0, p, q, x3, y3))
            dt4 = effects.climb_inflow_thrust_loss(k_rr, w4, effects.rotor_axial_velocity(0.0, p, q, x4, y4))
            fz -= dt1 + dt2 + dt3 + dt4
            mx -= y1 * dt1 + y2 * dt2 + y3 * dt3 + y4 * dt4
            my += x1 * dt1 + x2 * dt2 + x3 * dt3 + x4 * dt4
        if k_fl is not None:
            w_sum = w1 + w2 + w3 + w4
            my += effects.flapping_moment(k_fl, w_sum, ua)
            mx -= effects.flapping_moment(k_fl, w_sum, va)
        if gust_force:
            gfx = gust_kx * (r00 * anx + r10 * any_ + r20 * anz)
            gfy = gust_kyz * (r01 * anx + r11 * any_ + r21 * anz)
            gfz = gust_kz * (r02 * anx + r12 * any_ + r22 * anz)
            fx += gfx; fy += gfy; fz += gfz
            mx -= cbz * gfy; my += cbz * gfx  # r_cb × F with r_cb = (0, 0, cbz)
        if gon_len:
            kd = gon_k * effects.bluff_body_drag_speed((ua * ua + va * va + wa * wa) ** 0.5, gon_len, nu_air)
            fx += kd * cdx * ua; fy += kd * cdy * va; fz += kd * cdz * wa
        else:  # effects.quadratic_drag written out: −½ ρ C_D A |v| v per axis
            fx -= kd_x * abs(ua) * ua; fy -= kd_y * abs(va) * va; fz -= kd_z * abs(wa) * wa
        if env_aero:
            # Envelope form drag (quadratic) and boundary-layer skin friction (linear) at the
            # centre of buoyancy, on its local airspeed v_a + ω × r_cb; the boundary layer's
            # moment about the envelope's own centre opposes the body rates.
            eu = ua + q * cbz; ev = va - p * cbz; ew = wa  # ω × r_cb with r_cb = (0, 0, cbz)
            k = -env_drag * (eu * eu + ev * ev + ew * ew) ** 0.5
            ex = (k - ctx) * eu; ey = (k - cty) * ev; ez = (k - ctz) * ew
            fx += ex; fy += ey; fz += ez
            mx -= cbz * ey + crx * p; my += cbz * ex - cry * q; mz -= crz * r

        # World-frame velocity (also the position derivative).
        xd = r00 * u + r01 * v + r02 * w
        yd = r10 * u + r11 * v + r12 * w
        zd = r20 * u + r21 * v + r22 * w

        # Ground: unilateral spring-damper under the CG, friction, levelling by the feet.
        # Branch-free (zero in the air) so the same code runs on arrays of windows.
        # effects.ground_contact_force written out: max(0, k δ + c δ̇) while δ = z > 0.
        in_contact = z > 0.0
        f_n = (k_ground * z + c_ground * zd) * in_contact
        f_n = 0.5 * (f_n + abs(f_n))
        gx = -c_ground * in_contact * xd; gy = -c_ground * in_contact * yd  # friction; the normal force is −f_n
        fx += r00 * gx + r10 * gy - r20 * f_n
        fy += r01 * gx + r11 * gy - r21 * f_n
        fz += r02 * gx + r12 * gy - r22 * f_n
        lever = f_n * foot
        c_rot = c_rot_ground * in_contact
        mx -= lever * r21 + c_rot * p
        my += lever * r20 - c_rot * q
        mz -= c_rot * r

        # Kirchhoff: momenta [P; H] = M ν, then M ν̇ = τ − [ω×P; ω×H + v×P] (M's ten entries).
        pa = m00 * u + m04 * q
        pb = m11 * v + m13 * p
        pc = m22 * w
        ha = m31 * v + m33 * p
        hb = m40 * u + m44 * q
        hc = m55 * r
        fx -= q * pc - r * pb; fy -= r * pa - p * pc; fz -= p * pb - q * pa
        mx -= q * hc - r * hb + v * pc - w * pb
        my -= r * ha - p * hc + w * pa - u * pc
        mz -= p * hb - q * ha + u * pb - v * pa

        # Quaternion kinematics with a constraint-stabilising term.
        nq = kq * (1.0 - (ww + xx + yy + zz))
        return [
            xd, yd, zd,
            i00 * fx + i04 * my,
            i11 * fy + i13 * mx,
            i22 * fz,
            0.5 * (-qx * p - qy * q - qz * r) + nq * qw,
            0.5 * (qw * p + qy * r - qz * q) + nq * qx,
            0.5 * (qw * q + qz * p - qx * r) + nq * qy,
            0.5 * (qw * r + qx * q - qy * p) + nq * qz,
            i31 * fy + i33 * mx,
            i40 * fx + i44 * my,
            i55 * mz,
            (k_e * i1 - load * sq1 - fric * w1) * inv_j,  # effects.rotor_acceleration
            (k_e * i2 - load * sq2 - fric * w2) * inv_j,
            (k_e * i3 - load * sq3 - fric * w3) * inv_j,
            (k_e * i4 - load * sq4 - fric * w4) * inv_j,
        ]

    return rhs


def rotor_signals(vehicle: Vehicle, omega: np.ndarray, pwm: np.ndarray, battery_v):
    """Per-motor thrust [N], current [A] and electrical power [W] for arrays (n, 4)."""
    pr = vehicle.propulsion
    voltage = effects.motor_voltage(np.asarray(pwm, float), np.asarray(battery_v, float)[..., None]
                                    if np.ndim(battery_v) else battery_v, pr.pwm_max)
    current = effects.motor_current(voltage, omega, pr.back_emf_constant, pr.resistance_ohm)
    thrust = effects.rotor_thrust(pr.thrust_coeff, omega)
    return thrust, current, effects.electrical_power(voltage, current)


def initial_state(position_ned=(0.0, 0.0, 0.0), velocity_body=(0.0, 0.0, 0.0), euler_rad=(0.0, 0.0, 0.0),
                  rates=(0.0, 0.0, 0.0), rotor_speeds=(0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """Pack a state vector; angles ZYX [rad]."""
    for name, value in (("position", position_ned), ("velocity", velocity_body), ("euler", euler_rad),
                        ("rates", rates), ("rotor_speeds", rotor_speeds)):
        for i, x in enumerate(value):
            check_finite(f"initial {name}[{i}]", x)
    return np.array([*position_ned, *velocity_body, *quaternion_from_euler_scalar(*euler_rad), *rates, *rotor_speeds],
                    dtype=float)
