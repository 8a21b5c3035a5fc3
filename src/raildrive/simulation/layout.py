"""Layouts of the compiled kernel: the state vector, the packed arrays, the recorded columns — one place.

A run holds ``D`` wheelset drives (one for a single-wheelset scenario, four for the Bo'Bo' locomotive) on one
vehicle. :func:`build_layout` hands out every offset, the way PyBaMM's discretisation hands out ``y_slices``;
nothing else computes one. Masses, springs and wheels of all drives are numbered globally (drive 0's first),
so one spring table and one wheel table serve every drive.

State vector ``y`` (float64), ``M`` masses in all, ``D`` drives; every index comes from the :class:`Layout`'s
arrays (``psi``, ``ang_of``, ``spd_of``, ``veh_v``, ``veh_x``, ``qpos``, ``qvel``, ``integ``, ``vint``):

==============================  ================================================================
block                           content
==============================  ================================================================
``psi[d] : psi[d] + 4``         psi_1alpha, psi_1beta, psi_2alpha, psi_2beta of drive d (Wb)
drive block d                   the angles (rad), then the angular speeds (rad/s) of drive d's masses
                                (on their own side of the gear), then its tail: its share's speed v_d
                                (``shares``), or its wheelset's position and speed along the track
                                x_wd, dx_wd/dt (``body``), or nothing (``rigid``)
shared vehicle block            the one mass's speed v (``rigid``), or the rest of the body's
                                positions and velocities (``body``)
``veh_x``                       the positions x of the vehicle masses (``rigid``, ``shares``)
``integ[d] + DI_*``             integrals of drive d: E_dc, E_cu, E_em, E_damp, E_slip (J),
                                int u_1alpha dt, int u_1beta dt (V·s)
``vint + VI_*``                 integrals of the vehicle: E_trac, E_res, E_damp_vehicle, E_react, E_rail (J)
==============================  ================================================================

The mechanical part ``z`` (every drive block and the shared vehicle block) is contiguous: the exponential
integrator's operators act on it (:mod:`raildrive.simulation.exponential`), block by block (``etd_blocks``).
A single wheelset is one drive on its own share (``shares`` with D = 1): ``[psi | angles, speeds, v | x |
integrals]``.

Index families: every packed array has its own prefix, and integer data (indices, counts, modes) lives in
integer arrays. ``PG_`` global plant floats ``pg``, ``PD_`` per-drive plant floats ``pd[D, ·]``, ``ID_``
per-drive integers ``idr[D, ·]``, ``WF_`` per-wheel floats ``wf[W, ·]``, ``IW_`` per-wheel integers
``iwh[W, ·]``, ``IG_`` global integers ``ig``, ``SV_`` solver floats ``sv``, ``SI_`` solver integers ``si``,
``DI_`` / ``VI_`` the drive's and the vehicle's integrals, ``ST_`` the kernel's integer status ``st``,
``SF_`` its float status ``sf``, ``OF_`` / ``OI_`` the exponential operators' bookkeeping. The control has its
own families in :mod:`raildrive.control.layout`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..models.gear_mesh import N_GM

# --- global plant floats pg ---------------------------------------------------------------------
(
    PG_LAMBDA0,  # contact eigenvalue bound times speed, max over wheels of r² slope G a b c11 / J (m/s · 1/s)
    PG_VMIN,  # speed floor of the contact step bound (m/s)
    PG_STOP,  # the run ends when v reaches this speed (m/s), 0: never
    PG_ACC_LIMIT,  # rate limit of the shared reference speed (m/s²)
    PG_GX,  # body: g sin(atan(gradient)) (m/s²)
    PG_GZ,  # body: g cos(atan(gradient)) (m/s²)
    PG_AERO,  # body: 1/2 rho c_w A (N·s²/m²), the aerodynamic part of the Davis C term
    N_PG,
) = range(8)

# --- per-drive plant floats pd[d] ---------------------------------------------------------------
(
    PD_RADIUS,  # wheel radius of the drive's wheelset (m)
    PD_HALF_UDC,  # U_dc / 2 (V)
    PD_RIP_A,  # DC ripple amplitude (-)
    PD_RIP_W,  # DC ripple angular frequency (rad/s)
    PD_DEAD,  # dead time (s)
    PD_TS,  # control sample period, half the carrier period (s)
    PD_PHASE,  # carrier offset: the drive samples at PD_PHASE + k PD_TS (s)
    PD_BENCH_SINE,  # 1: ideal sinusoidal supply on the bench
    PD_BENCH_U,  # bench voltage vector amplitude (V)
    PD_BENCH_W,  # bench supply angular frequency (rad/s)
    PD_GEAR,  # gear ratio (-)
    PD_COMP_Q0,  # axle-load compensation: the drive's static axle load Q_0,j (N)
    PD_COMP_G,  # axle-load compensation: its load change per newton of total tractive effort g_j (1/N)
    PD_GM0,  # first of the gear mesh's N_GM floats (raildrive.models.gear_mesh; GM_ON = 0: off)
) = range(14)
N_PD = PD_GM0 + N_GM

# --- per-drive integers idr[d] ------------------------------------------------------------------
(
    ID_PSI,  # state index of psi_1alpha
    ID_ROTOR,  # global mass index of the rotor
    ID_MASS0,  # first global mass of the drive
    ID_NMASS,  # number of masses
    ID_SPRING0,  # first global spring
    ID_NSPRING,  # number of springs
    ID_WHEEL0,  # first global wheel
    ID_NWHEEL,  # number of wheels
    ID_AXLE,  # global spring index of the axle (twist_axle)
    ID_PINION,  # global spring index of the pinion shaft (the fast torque_pinion channel)
    ID_INT,  # state index of the drive's first integral
    ID_COL,  # first recorded column of the drive's channels
    ID_FAST,  # first full-rate column of the drive's channels
    ID_VEH,  # vehicle mass the drive's wheelset rolls on (rigid, shares), or its axle (body)
    ID_V,  # state index of the speed the drive's protection measures (its wheelset's)
    ID_MESH,  # global spring index of the gear mesh (the housing reaction on the body)
    N_ID,
) = range(17)

# --- per-wheel floats wf[w] and integers iwh[w] ---------------------------------------------------
(WF_Q, WF_RADIUS, WF_CREEP, WF_VMIN, N_WF) = range(5)  # load (N), radius (m), G a b c11 (N), v_min (m/s)
(
    IW_MASS,  # global mass of the wheel
    IW_DRIVE,  # its drive
    IW_COL,  # its first recorded column
    IW_VEH,  # the force accumulator its creep force goes to: its vehicle mass, or its axle on the body
    IW_V,  # state index of the speed its creepage refers to (its vehicle mass's, or its wheelset's on the body)
    N_IW,
) = range(6)

# --- global integers ig -------------------------------------------------------------------------
(
    IG_MODE,  # MODE_*
    IG_AVERAGED,  # 1: averaged inverter (or the bench's ideal sine): no switching instants
    IG_D,  # number of drives
    IG_Z0,  # state index of the first component of z
    IG_ZN,  # length of z
    IG_IV,  # state index of the vehicle speed (the first vehicle mass's, or the car body's)
    IG_VINT,  # state index of the vehicle's first integral
    IG_REF,  # reference speed of the standard protection: REF_MEASURED or REF_WHEELSETS
    IG_NV,  # number of vehicle masses V (rigid, shares), or 0 with the body
    IG_VEHICLE,  # VEHICLE_SHARES, VEHICLE_RIGID or VEHICLE_BODY
    IG_NQ,  # body: number of degrees of freedom
    IG_BODY_COL,  # body: first recorded column of the body's channels
    IG_V_TRAIN,  # body: state index of the speed the train's resistance is taken at
    IG_ROUTE,  # 1: the run is on a route (curves, friction by position, irregularity)
    IG_ROUTE_COL,  # route: first recorded column of the route's channels
    IG_COMP,  # 1: axle-load compensation of the torque set-points (locomotive on its body)
    N_IG,
) = range(17)

VEHICLE_SHARES, VEHICLE_RIGID, VEHICLE_BODY = 0, 1, 2
#: The body's recorder table ``rec`` (int): the output row of the coupler force, the DOFs of theta_b, theta_f1,
#: theta_f2, z_b, z_f1, z_f2, x_b, then of each axle's x_w.
(REC_FC, REC_THETA_B, REC_THETA_F1, REC_THETA_F2, REC_Z_B, REC_Z_F1, REC_Z_F2, REC_X_B, REC_X_W) = range(9)

MODE_VEHICLE, MODE_CONSTANT_SPEED, MODE_BENCH = 0, 1, 2
REF_MEASURED, REF_WHEELSETS = 0, 1

# --- solver floats sv and integers si -----------------------------------------------------------
(SV_T_END, SV_H_MAX, SV_STAB, SV_OUT_DT, SV_OUT_START, SV_FAST_DT, N_SV) = range(7)
(
    SI_FAST_ON,  # 1: record the full-rate channels
    SI_N_OUT,  # output samples of the whole run
    SI_N_FAST,  # full-rate samples of the whole run
    SI_EXPONENTIAL,  # 1: the exponential integrator (averaged inverter)
    SI_HARD_STOP,  # 1: a call ends exactly at t_stop, within a half period (the stepper of co-simulation); 0: at
    # the first control sample from t_stop on (chunks of a run)
    N_SI,
) = range(6)

# --- the kernel's status: integers st and floats sf (carried between calls) ------------------------
(
    ST_STATUS,  # 0 ok, 1 diverged
    ST_I_FAIL,  # state index of the first bad component
    ST_N_OUT,  # output samples written
    ST_N_FAST,  # full-rate samples written
    ST_STEPS,  # integration steps
    ST_STOPPED,  # 1 once the stop speed was reached
    ST_OUT_BASE,  # output sample held in row 0 of the chunk buffer
    ST_FAST_BASE,  # full-rate sample held in row 0 of the fast chunk buffer
    ST_FULL,  # 1: the kernel returned early because a chunk buffer is nearly full
    ST_NEED_OPS,  # 1: the kernel returned to ask for exponential operators
    ST_STARTED,  # 1 once the first control sample has run
    N_ST,
) = range(12)
(
    SF_T,  # the kernel's time: every event before it has been applied (s)
    SF_T_FAIL,  # time of divergence (s)
    SF_V_FAIL,  # value of the first bad state component
    N_SF,
) = range(4)

# --- a run on a route: route floats pr, per-wheel curving inputs wk (W, N_WK), per-axle state ak (D, N_AK), and
# the vehicle's route inputs rs -----------------------------------------------------------------------------
(PR_S0, PR_B0, PR_CONICITY, PR_GAMMA0, PR_CQ, N_PR) = range(6)  # start (m), half contact distance (m), conicity,
# tread contact angle (rad), load shift per wheel per unit of unbalanced lateral acceleration (N·s²/m)
(WK_VFAC, WK_R, WK_SY, WK_PHI, WK_DQ, N_WK) = range(6)  # path speed / wheelset speed, rolling radius (m), lateral
# creepage, spin (1/m), load shift (N)
(AK_S, AK_KAPPA, AK_CANT, AK_GRAD, AK_AQ, AK_Y, AK_PSI, AK_RES, AK_FLANGE, N_AK) = range(10)  # position on the
# route (m), curvature (1/m), cant (m), gradient, unbalanced lateral acceleration (m/s²), the attitude's lateral
# position (m) and angle (rad) outwards, its curve resistance and flange force (N)
(RS_GX, RS_GZ, RS_FRES, N_RS) = range(4)  # g sin, g cos of the mean gradient (m/s²), the curves' resistance (N)

# --- the exponential operators' bookkeeping: floats of and integers oi ---------------------------------
(OF_H_OPS, OF_H_REQ, N_OF) = range(3)  # step the operators were computed for, 0: none yet; step asked for (s)
(OI_REFRESHES, N_OI) = range(2)  # how often the operators were computed (reported as operator_refreshes)

# --- integrals --------------------------------------------------------------------------------------
N_DRIVE_INTEGRALS = 7
(DI_DC, DI_CU, DI_EM, DI_DAMP, DI_SLIP, DI_UA, DI_UB) = range(N_DRIVE_INTEGRALS)
N_VEHICLE_INTEGRALS = 5
(VI_TRAC, VI_RES, VI_DAMP, VI_REACT, VI_RAIL) = range(N_VEHICLE_INTEGRALS)

# --- recorded channels --------------------------------------------------------------------------------
#: Channels of the vehicle, in column order (first in the row).
VEHICLE_CHANNELS = ["v", "x", "E_trac", "E_res", "E_kin_vehicle"]
#: Channels of each drive, in column order; each drive's wheel, mass and spring channels follow them.
DRIVE_CHANNELS = [
    "M_e", "M_ref", "M_lim", "i_1d", "i_1q", "i_1alpha", "i_1beta", "u_1alpha", "u_1beta", "psi_2", "f_1", "P_dc",
    "antislip_active", "oscillation_detected", "twist_axle", "E_dc", "E_cu", "E_em", "E_damp", "E_slip", "E_mag",
    "E_kin_chain", "E_pot_chain", "i_1q_envelope", "v_ref", "u_dc",
]
#: Channels of each wheel (``<name>_<wheel>``), in column order.
WHEEL_CHANNELS = ["slip", "creep", "mu", "T", "Q"]
#: Channels of the locomotive body (after the last drive's), in column order; then per axle ``v_ws``, ``T_h``.
BODY_CHANNELS = ["E_pot_vehicle", "E_damp_vehicle", "E_react", "E_rail", "theta_b", "theta_f1", "theta_f2", "z_b",
                 "z_f1", "z_f2", "F_c", "p_x"]
BODY_AXLE_CHANNELS = ["v_ws", "T_h"]
#: Channels of a run on a route (after the body's), per axle, then ``T_y`` per wheel.
ROUTE_AXLE_CHANNELS = ["s_ws", "kappa_ws", "a_q", "y_ws", "psi_ws", "F_flange"]
#: Full-rate channels of each drive, in column order.
FAST_CHANNELS = ["i_1alpha", "i_1beta", "u_1alpha", "u_1beta", "M_e", "torque_pinion"]

(VC_V, VC_X, VC_E_TRAC, VC_E_RES, VC_E_KIN) = (VEHICLE_CHANNELS.index(c) for c in VEHICLE_CHANNELS)
(
    DC_M_E, DC_M_REF, DC_M_LIM, DC_I_1D, DC_I_1Q, DC_I_1ALPHA, DC_I_1BETA, DC_U_1ALPHA, DC_U_1BETA, DC_PSI_2, DC_F_1,
    DC_P_DC, DC_ANTISLIP, DC_DETECTED, DC_TWIST_AXLE, DC_E_DC, DC_E_CU, DC_E_EM, DC_E_DAMP, DC_E_SLIP, DC_E_MAG,
    DC_E_KIN_CHAIN, DC_E_POT_CHAIN, DC_ENVELOPE, DC_V_REF, DC_U_DC,
) = (DRIVE_CHANNELS.index(c) for c in DRIVE_CHANNELS)
(WC_SLIP, WC_CREEP, WC_MU, WC_T, WC_Q) = (WHEEL_CHANNELS.index(c) for c in WHEEL_CHANNELS)
(BC_E_POT, BC_E_DAMP, BC_E_REACT, BC_E_RAIL, BC_THETA_B, BC_THETA_F1, BC_THETA_F2, BC_Z_B, BC_Z_F1, BC_Z_F2, BC_F_C,
 BC_P_X) = (
    BODY_CHANNELS.index(c) for c in BODY_CHANNELS)
N_BODY_CHANNELS = len(BODY_CHANNELS)
(BA_V_WS, BA_T_H) = (BODY_AXLE_CHANNELS.index(c) for c in BODY_AXLE_CHANNELS)
(RA_S, RA_KAPPA, RA_AQ, RA_Y, RA_PSI, RA_FLANGE) = (ROUTE_AXLE_CHANNELS.index(c) for c in ROUTE_AXLE_CHANNELS)
N_ROUTE_AXLE_CHANNELS = len(ROUTE_AXLE_CHANNELS)
(FC_I_1ALPHA, FC_I_1BETA, FC_U_1ALPHA, FC_U_1BETA, FC_M_E, FC_TORQUE_PINION) = (
    FAST_CHANNELS.index(c) for c in FAST_CHANNELS)
N_DRIVE_CHANNELS = len(DRIVE_CHANNELS)
N_FAST_CHANNELS = len(FAST_CHANNELS)

#: Units and descriptions of the kernel's energy channels (integrals from t = 0, or stored energies).
ENERGY_CHANNELS = {
    "E_dc": ("J", "energy drawn from the DC link, integral of 3/2 (u_1alpha i_1alpha + u_1beta i_1beta)"),
    "E_cu": ("J", "copper losses of stator and rotor, integral of 3/2 (R_1 |i_1|² + R_2 |i_2|²)"),
    "E_em": ("J", "mechanical work of the motor torque, integral of M_e omega_R"),
    "E_damp": ("J", "energy dissipated in the chain's dampers"),
    "E_slip": ("J", "energy dissipated by creep in the wheel-rail contacts, integral of sum T_W w_W"),
    "E_trac": ("J", "work of the creep forces on the vehicle, integral of sum T_W v (v: the wheelset's speed)"),
    "E_res": ("J", "work against running resistance (and, on one rigid mass, the gradient)"),
    "E_mag": ("J", "magnetic energy of the machine, 3/4 (psi_1 . i_1 + psi_2 . i_2)"),
    "E_kin_chain": ("J", "kinetic energy of the chain's masses"),
    "E_pot_chain": ("J", "potential energy of the chain's springs"),
    "E_kin_vehicle": ("J", "kinetic energy of the translating vehicle masses (and the body's pitch)"),
    "E_pot_vehicle": ("J", "potential energy of the body: its springs from the static state, and gravity"),
    "E_damp_vehicle": ("J", "energy dissipated in the body's dampers"),
    "E_react": ("J", "work of the drives' housing reactions on the body (not drawn from the drives: the drive "
                "model holds its housing still)"),
    "E_rail": ("J", "work of the rail irregularity on the vehicle: of the contact springs' forces k_c eta on the "
               "wheelsets (and the track masses) since t = 0; zero on smooth rail"),
}


@dataclass(frozen=True)
class DriveNames:
    """Names of one drive's masses, springs and wheels, in the order of its parameter set."""

    masses: list[str]
    springs: list[str]
    wheels: list[str]


@dataclass
class Layout:
    """Every offset of a run: state slices, global numbering, ETD blocks, recorded columns (module docstring).

    Attributes
    ----------
    drives : list of DriveNames
        Per drive, the names of its masses, springs and wheels.
    suffixes : list of str
        Channel-name suffix of each drive: ``""`` for a single wheelset, ``"_1"`` … for a locomotive.
    vehicle : str
        ``"shares"``, ``"rigid"`` or ``"body"``.
    N : int
        Length of the state vector.
    psi, integ : ndarray of int, shape (D,)
        State index of each drive's first flux and first integral.
    ang_of, spd_of : ndarray of int, shape (M,)
        State index of each global mass's angle and speed.
    veh_v, veh_x : ndarray of int, shape (V,)
        State index of each vehicle mass's speed and position (``rigid``: one, ``shares``: one per drive,
        ``body``: none).
    qpos, qvel : ndarray of int, shape (n_q,)
        State index of each body DOF's position and velocity (``body`` only).
    iv : int
        State index of the vehicle speed (the first vehicle mass's, or the car body's).
    vint : int
        State index of the vehicle's first integral.
    z0, z_size : int
        First state index and length of the mechanical part ``z``.
    etd_blocks : list of (int, int)
        ``(start in z, size)`` of each block of the exponential integrator's block-diagonal operator.
    held : ndarray of int
        Rows of ``z`` (within z) that a constant-speed run holds: the vehicle's speeds along the track.
    mass0, spring0, wheel0 : ndarray of int, shape (D,)
        First global mass, spring and wheel of each drive.
    drive_col, wheel_col, mass_col, spring_col : ndarray of int
        Recorded column of each drive's first channel, each wheel's first channel, each global mass's and
        each global spring's channel.
    body_col : int
        First recorded column of the body's channels (``body``), else -1.
    route_col : int
        First recorded column of the route's channels (a run on a route), else -1.
    n_columns, n_fast_columns : int
        Columns of a recorded row and of a full-rate row.
    """

    drives: list[DriveNames]
    suffixes: list[str]
    vehicle: str
    N: int
    psi: np.ndarray
    integ: np.ndarray
    ang_of: np.ndarray
    spd_of: np.ndarray
    veh_v: np.ndarray
    veh_x: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    iv: int
    vint: int
    z0: int
    z_size: int
    etd_blocks: list[tuple[int, int]]
    held: np.ndarray
    mass0: np.ndarray
    spring0: np.ndarray
    wheel0: np.ndarray
    drive_col: np.ndarray
    wheel_col: np.ndarray
    mass_col: np.ndarray
    spring_col: np.ndarray
    body_col: int
    n_columns: int
    n_fast_columns: int
    route_col: int = -1
    body_dofs: list[str] = field(default_factory=list)
    _names: list[str] = field(default_factory=list, repr=False)

    @property
    def D(self) -> int:
        """Number of drives."""
        return len(self.drives)

    @property
    def M(self) -> int:
        """Number of masses of all drives."""
        return sum(len(d.masses) for d in self.drives)

    @property
    def W(self) -> int:
        """Number of wheels of all drives."""
        return sum(len(d.wheels) for d in self.drives)

    @property
    def n_vehicle(self) -> int:
        """Number of vehicle masses (``rigid``: 1, ``shares``: D, ``body``: 0)."""
        return len(self.veh_v)

    def channel_names(self) -> list[str]:
        """Names of the recorded channels in column order."""
        return list(self._names)

    def fast_channel_names(self) -> list[str]:
        """Names of the full-rate channels in column order."""
        return [f"{c}{s}" for s in self.suffixes for c in FAST_CHANNELS]

    def state_names(self) -> list[str]:
        """Names of the state vector's components, for divergence messages."""
        names = [""] * self.N
        j0 = 0
        for d, (dn, s) in enumerate(zip(self.drives, self.suffixes, strict=True)):
            for q, c in enumerate(["psi_1alpha", "psi_1beta", "psi_2alpha", "psi_2beta"]):
                names[self.psi[d] + q] = c + s
            for j, m in enumerate(dn.masses):
                names[self.ang_of[j0 + j]] = f"theta_{m}{s}"
                names[self.spd_of[j0 + j]] = f"omega_{m}{s}"
            j0 += len(dn.masses)
            for q, c in enumerate(["E_dc", "E_cu", "E_em", "E_damp", "E_slip", "int_u_1alpha", "int_u_1beta"]):
                names[self.integ[d] + q] = c + s
        nv = self.n_vehicle
        for b in range(nv):
            s = f"_{b + 1}" if nv > 1 else ""
            names[self.veh_v[b]] = "v" + s
            names[self.veh_x[b]] = "x" + s
        for k, dof in enumerate(self.body_dofs):
            names[self.qpos[k]] = dof
            names[self.qvel[k]] = f"d{dof}/dt"
        for q, c in enumerate(["E_trac", "E_res", "E_damp_vehicle", "E_react", "E_rail"]):
            names[self.vint + q] = c
        return names


def build_layout(drives: list[DriveNames], locomotive: bool, vehicle: str = "shares",
                 body_dofs: list[str] | None = None, route: bool = False) -> Layout:
    """Hand out the state slices, the global numbering, the ETD blocks and the recorded columns of a run.

    ``locomotive`` gives every drive's channels the axle number as suffix (``i_1q_1`` … ``i_1q_4``); a
    single-wheelset run keeps the plain names (``i_1q``). ``vehicle``: ``"shares"`` (each drive on its own share
    of the vehicle; one wheelset), ``"rigid"`` (one vehicle mass) or ``"body"`` (the side-view body whose DOFs are
    ``body_dofs``, with ``x_w<axle>`` the wheelsets'); the recorded ``v`` and ``x`` are the first vehicle mass's,
    or the car body's. ``route`` adds the channels of a run on a route.
    """
    if vehicle not in ("shares", "rigid", "body"):
        raise ValueError(f"unknown vehicle model '{vehicle}'")
    D = len(drives)
    suffixes = [f"_{d + 1}" for d in range(D)] if locomotive else [""] * D
    n_mass = [len(d.masses) for d in drives]
    M = sum(n_mass)
    body_dofs = list(body_dofs or []) if vehicle == "body" else []
    nq = len(body_dofs)
    psi = np.arange(D, dtype=np.int64) * 4
    z0 = 4 * D
    ang_of = np.zeros(M, dtype=np.int64)
    spd_of = np.zeros(M, dtype=np.int64)
    qpos = np.full(nq, -1, dtype=np.int64)
    qvel = np.full(nq, -1, dtype=np.int64)
    veh_v: list[int] = []
    veh_x: list[int] = []
    blocks: list[tuple[int, int]] = []
    held: list[int] = []
    k = z0
    j0 = 0
    for d, n in enumerate(n_mass):
        start = k
        ang_of[j0 : j0 + n] = np.arange(k, k + n)
        spd_of[j0 : j0 + n] = np.arange(k + n, k + 2 * n)
        k += 2 * n
        j0 += n
        if vehicle == "shares":
            veh_v.append(k)
            held.append(k)
            k += 1
        elif vehicle == "body":
            w = body_dofs.index(f"x_w{d + 1}")
            qpos[w], qvel[w] = k, k + 1
            held.append(k + 1)
            k += 2
        blocks.append((start - z0, k - start))
    if vehicle == "rigid":
        veh_v.append(k)
        held.append(k)
        blocks.append((k - z0, 1))
        k += 1
    elif vehicle == "body":
        rest = [i for i in range(nq) if qpos[i] < 0]
        start = k
        qpos[rest] = np.arange(k, k + len(rest))
        qvel[rest] = np.arange(k + len(rest), k + 2 * len(rest))
        held += [int(qvel[i]) for i in rest if body_dofs[i].startswith("x_")]
        k += 2 * len(rest)
        blocks.append((start - z0, k - start))
    z_size = k - z0
    if vehicle == "rigid" and D == 1:
        blocks = [(0, z_size)]
    for _ in veh_v:
        veh_x.append(k)
        k += 1
    integ = k + np.arange(D, dtype=np.int64) * N_DRIVE_INTEGRALS
    vint = k + D * N_DRIVE_INTEGRALS
    N = vint + N_VEHICLE_INTEGRALS
    iv = veh_v[0] if veh_v else int(qvel[body_dofs.index("x_b")])
    mass0 = np.cumsum([0, *n_mass[:-1]]).astype(np.int64)
    spring0 = np.cumsum([0, *[len(d.springs) for d in drives][:-1]]).astype(np.int64)
    wheel0 = np.cumsum([0, *[len(d.wheels) for d in drives][:-1]]).astype(np.int64)
    names: list[str] = list(VEHICLE_CHANNELS)
    drive_col, wheel_col, mass_col, spring_col = [], [], [], []
    for dn, s in zip(drives, suffixes, strict=True):
        drive_col.append(len(names))
        names += [c + s for c in DRIVE_CHANNELS]
        for w in dn.wheels:
            wheel_col.append(len(names))
            names += [f"{c}_{w}{s}" for c in WHEEL_CHANNELS]
        for m in dn.masses:
            mass_col.append(len(names))
            names.append(f"omega_{m}{s}")
        for sp in dn.springs:
            spring_col.append(len(names))
            names.append(f"torque_{sp}{s}")
    body_col = -1
    if vehicle == "body":
        body_col = len(names)
        names += list(BODY_CHANNELS)
        for d in range(D):
            names += [f"{c}_{d + 1}" for c in BODY_AXLE_CHANNELS]
    route_col = -1
    if route:
        route_col = len(names)
        for d in range(D):
            names += [f"{c}_{d + 1}" for c in ROUTE_AXLE_CHANNELS]
        for dn, s in zip(drives, suffixes, strict=True):
            names += [f"T_y_{w}{s}" for w in dn.wheels]
    as_int = lambda x: np.asarray(x, dtype=np.int64)  # noqa: E731
    return Layout(
        drives=drives, suffixes=suffixes, vehicle=vehicle, N=N, psi=psi, integ=integ, ang_of=ang_of, spd_of=spd_of,
        veh_v=as_int(veh_v), veh_x=as_int(veh_x), qpos=qpos, qvel=qvel, iv=iv, vint=vint, z0=z0, z_size=z_size,
        etd_blocks=blocks, held=as_int([h - z0 for h in held]), mass0=mass0, spring0=spring0, wheel0=wheel0,
        drive_col=as_int(drive_col), wheel_col=as_int(wheel_col), mass_col=as_int(mass_col),
        spring_col=as_int(spring_col), body_col=body_col, n_columns=len(names),
        n_fast_columns=D * N_FAST_CHANNELS, route_col=route_col, body_dofs=body_dofs, _names=names,
    )


def state_names(mass_names: list[str]) -> list[str]:
    """Names of the state vector of one wheelset drive whose masses are ``mass_names``."""
    return build_layout([DriveNames(list(mass_names), [], [])], locomotive=False).state_names()
