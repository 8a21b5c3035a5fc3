"""Layouts of the compiled wheelset-drive kernel: plant parameters, solver settings, state, channels.

State vector ``y`` (float64) of a chain with ``n`` masses:

====================  ===========================================================
slice                 content
====================  ===========================================================
``0:4``               psi_1alpha, psi_1beta, psi_2alpha, psi_2beta (Wb)
``4:4+n``             mass angles phi_j on their own gear side (rad)
``4+n:4+2n``          mass speeds omega_j (rad/s)
``4+2n``              vehicle speed v (m/s)
``4+2n+1``            position x (m)
``4+2n+2 : +9``       integrals: E_dc, E_cu, E_em, E_damp, E_slip, E_trac, E_res (J),
                      int u_1alpha dt, int u_1beta dt (V·s)
====================  ===========================================================
"""

from __future__ import annotations

# plant parameters pp
(
    P_MODE,  # 0 vehicle, 1 constant speed, 2 bench
    P_CREEP,  # creep stiffness G a b c11 (N)
    P_VMIN,  # creepage regularisation speed (m/s)
    P_LAMBDA0,  # contact eigenvalue bound times speed (m/s²... 1/s · m/s)
    P_RADIUS,  # wheel radius (m)
    P_HALF_UDC,  # U_dc / 2 (V)
    P_RIP_A,  # DC ripple amplitude (-)
    P_RIP_W,  # DC ripple angular frequency (rad/s)
    P_BENCH_SINE,  # 1: ideal sinusoidal supply
    P_BENCH_U,  # bench voltage vector amplitude (V)
    P_BENCH_W,  # bench supply angular frequency (rad/s)
    P_IROT,  # index of the rotor mass
    P_IAXLE,  # index of the axle spring
    P_IPINION,  # index of the pinion-shaft spring
    P_DEAD,  # dead time (s)
    P_MOD_AVG,  # 1: averaged inverter
    P_STOP,  # the run ends when v reaches this speed (m/s), 0: never
    N_PP,
) = range(18)

MODE_VEHICLE, MODE_CONSTANT_SPEED, MODE_BENCH = 0, 1, 2

# solver settings ps
(
    S_T_END,
    S_H_MAX,
    S_STAB,
    S_OUT_DT,
    S_OUT_START,
    S_FAST_DT,
    S_FAST_ON,
    S_SEED,
    S_N_OUT,  # number of output samples of the whole run
    S_N_FAST,  # number of full-rate samples of the whole run
    S_EXPONENTIAL,  # 1: averaged runs use the exponential integrator (chain and contact exact/linearised)
    N_PS,
) = range(12)

# diagnostics returned by the kernel
(
    D_STATUS,  # 0 ok, 1 diverged
    D_T_FAIL,
    D_I_FAIL,
    D_V_FAIL,
    D_N_OUT,
    D_N_FAST,
    D_STEPS,
    D_AS_FIRST,
    D_DET_FIRST,
    D_K,  # next control sample index (the kernel resumes from it)
    D_STOPPED,  # 1 once the stop speed was reached
    D_OUT_BASE,  # output sample held in row 0 of the chunk buffer
    D_FAST_BASE,  # full-rate sample held in row 0 of the fast chunk buffer
    D_FULL,  # 1: the kernel returned early because a chunk buffer is nearly full
    D_C_LIN1,  # exponential integrator: creep damper of wheel 1 in its linear operator (N·s/m; the kernel
    # reads wheel i at D_C_LIN1 + i and writes its request at D_C_REQ1 + i: keep both pairs adjacent)
    D_C_LIN2,  # ... of wheel 2
    D_H_OPS,  # step the exponential operators were computed for (s), 0: none yet
    D_REFRESHES,  # how often the exponential operators were computed (reported as operator_refreshes)
    D_NEED_OPS,  # 1: the kernel returned to ask for exponential operators (for D_H_REQ, D_C_REQ1, D_C_REQ2)
    D_H_REQ,  # step of the operators asked for (s)
    D_C_REQ1,  # creep damper of wheel 1 asked for (N·s/m)
    D_C_REQ2,  # ... of wheel 2
    N_DIAG,
) = range(23)

N_INTEGRALS = 9
(E_DC, E_CU, E_EM, E_DAMP, E_SLIP, E_TRAC, E_RES, UI_A, UI_B) = range(N_INTEGRALS)

#: Fixed channels, in kernel column order; per-wheel, per-mass and per-spring channels follow.
FIXED_CHANNELS = [
    "v", "x", "M_e", "M_ref", "M_lim", "i_1d", "i_1q", "i_1alpha", "i_1beta", "u_1alpha", "u_1beta",
    "psi_2", "f_1", "P_dc", "antislip_active", "oscillation_detected", "twist_axle",
    "E_dc", "E_cu", "E_em", "E_damp", "E_slip", "E_trac", "E_res", "E_mag", "E_kin_chain", "E_pot_chain",
    "E_kin_vehicle", "i_1q_envelope", "v_ref",
]
N_FIXED = len(FIXED_CHANNELS)
WHEEL_CHANNELS = ["slip", "creep", "mu", "T"]
FAST_CHANNELS = ["i_1alpha", "i_1beta", "u_1alpha", "u_1beta", "M_e", "torque_pinion"]


def state_names(mass_names: list[str]) -> list[str]:
    """Names of the state vector's components, for divergence messages."""
    return (
        ["psi_1alpha", "psi_1beta", "psi_2alpha", "psi_2beta"]
        + [f"theta_{m}" for m in mass_names]
        + [f"omega_{m}" for m in mass_names]
        + ["v", "x", "E_dc", "E_cu", "E_em", "E_damp", "E_slip", "E_trac", "E_res", "int_u_1alpha", "int_u_1beta"]
    )


def channel_names(mass_names: list[str], spring_names: list[str], wheel_names: list[str]) -> list[str]:
    """Names of the recorded channels in kernel column order."""
    names = list(FIXED_CHANNELS)
    for w in wheel_names:
        names += [f"{c}_{w}" for c in WHEEL_CHANNELS]
    names += [f"omega_{m}" for m in mass_names]
    names += [f"torque_{s}" for s in spring_names]
    return names

#: Units and descriptions of the kernel's energy channels (integrals from t = 0, or stored energies).
ENERGY_CHANNELS = {
    "E_dc": ("J", "energy drawn from the DC link, integral of 3/2 (u_1alpha i_1alpha + u_1beta i_1beta)"),
    "E_cu": ("J", "copper losses of stator and rotor, integral of 3/2 (R_1 |i_1|² + R_2 |i_2|²)"),
    "E_em": ("J", "mechanical work of the motor torque, integral of M_e omega_R"),
    "E_damp": ("J", "energy dissipated in the chain's dampers"),
    "E_slip": ("J", "energy dissipated by creep in the wheel-rail contacts, integral of sum T_W w_W"),
    "E_trac": ("J", "work of the creep forces on the vehicle, integral of (T_W1 + T_W2) v"),
    "E_res": ("J", "work against running resistance and gradient"),
    "E_mag": ("J", "magnetic energy of the machine, 3/4 (psi_1 . i_1 + psi_2 . i_2)"),
    "E_kin_chain": ("J", "kinetic energy of the chain's masses"),
    "E_pot_chain": ("J", "potential energy of the chain's springs"),
    "E_kin_vehicle": ("J", "kinetic energy of the translating vehicle mass"),
}
