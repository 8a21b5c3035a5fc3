"""The recorder of the compiled kernel: channels of a state at an output time, by column name.

Columns come from :mod:`raildrive.simulation.layout`: the vehicle's channels first (``VC_*``), then per drive
its channels at ``idr[d, ID_COL] + DC_*``, its wheels' at ``iwh[w, IW_COL] + WC_*``, and one column per mass
(``B.mass_col``) and per spring (``B.spring_col``).
"""

from __future__ import annotations

import math

from .._jit import loop_njit
from ..control.layout import (
    AS_EN,
    C_TMAX,
    C_TS,
    D_EN,
    S_AS_ACTIVE,
    S_AS_VREF,
    S_D_ACTIVE,
    S_D_ENV,
    S_M_CMD,
    S_M_LIM,
    S_OMEGA1,
    S_THETA,
)
from ..models.adhesion import creep_force_row
from ..models.body import IN_ETA, IN_G_X, IN_G_Z, IN_R_TRAIN
from ..models.creep_combined import polach_combined_row
from ..models.gear_mesh import mesh_potential, mesh_torque
from ..models.motor import currents, torque
from ..models.vehicle import M_TOTAL, running_resistance
from .layout import (
    AK_AQ,
    AK_FLANGE,
    AK_KAPPA,
    AK_PSI,
    AK_S,
    AK_Y,
    BA_T_H,
    BA_V_WS,
    BC_E_DAMP,
    BC_E_POT,
    BC_E_RAIL,
    BC_E_REACT,
    BC_F_C,
    BC_P_X,
    BC_THETA_B,
    BC_THETA_F1,
    BC_THETA_F2,
    BC_Z_B,
    BC_Z_F1,
    BC_Z_F2,
    DC_ANTISLIP,
    DC_DETECTED,
    DC_E_CU,
    DC_E_DAMP,
    DC_E_DC,
    DC_E_EM,
    DC_E_KIN_CHAIN,
    DC_E_MAG,
    DC_E_POT_CHAIN,
    DC_E_SLIP,
    DC_ENVELOPE,
    DC_F_1,
    DC_I_1ALPHA,
    DC_I_1BETA,
    DC_I_1D,
    DC_I_1Q,
    DC_M_E,
    DC_M_LIM,
    DC_M_REF,
    DC_P_DC,
    DC_PSI_2,
    DC_TWIST_AXLE,
    DC_U_1ALPHA,
    DC_U_1BETA,
    DC_U_DC,
    DC_V_REF,
    DI_CU,
    DI_DAMP,
    DI_DC,
    DI_EM,
    DI_SLIP,
    DI_UA,
    DI_UB,
    FC_I_1ALPHA,
    FC_I_1BETA,
    FC_M_E,
    FC_TORQUE_PINION,
    FC_U_1ALPHA,
    FC_U_1BETA,
    ID_AXLE,
    ID_COL,
    ID_FAST,
    ID_INT,
    ID_MASS0,
    ID_MESH,
    ID_NMASS,
    ID_NSPRING,
    ID_NWHEEL,
    ID_PINION,
    ID_PSI,
    ID_SPRING0,
    ID_WHEEL0,
    IG_BODY_COL,
    IG_D,
    IG_IV,
    IG_NQ,
    IG_NV,
    IG_ROUTE,
    IG_ROUTE_COL,
    IG_V_TRAIN,
    IG_VEHICLE,
    IG_VINT,
    IW_COL,
    IW_MASS,
    IW_V,
    N_BODY_CHANNELS,
    N_ROUTE_AXLE_CHANNELS,
    PD_GEAR,
    PD_GM0,
    PG_GX,
    PG_GZ,
    RA_AQ,
    RA_FLANGE,
    RA_KAPPA,
    RA_PSI,
    RA_S,
    RA_Y,
    REC_FC,
    REC_THETA_B,
    REC_THETA_F1,
    REC_THETA_F2,
    REC_X_B,
    REC_X_W,
    REC_Z_B,
    REC_Z_F1,
    REC_Z_F2,
    VC_E_KIN,
    VC_E_RES,
    VC_E_TRAC,
    VC_V,
    VC_X,
    VEHICLE_BODY,
    VI_DAMP,
    VI_RAIL,
    VI_REACT,
    VI_RES,
    VI_TRAC,
    WC_CREEP,
    WC_MU,
    WC_Q,
    WC_SLIP,
    WC_T,
    WF_CREEP,
    WF_RADIUS,
    WF_VMIN,
    WK_DQ,
    WK_PHI,
    WK_R,
    WK_SY,
    WK_VFAC,
)
from .plant import body_output, excited_mesh_pinion, supply_voltage, wheel_load
from .route import irregularity_inputs


@loop_njit(inline="always")
def hermite(a, h, y0, f0, y1, f1, out):
    """Cubic Hermite interpolant at ``t0 + a h`` from the values and slopes at both step ends.

    Fourth-order accurate like the RK4 step itself, so a recorded sample between step ends loses no
    accuracy (linear interpolation would lose ``(omega h)²/12`` of an oscillation's amplitude).
    """
    a2 = a * a
    a3 = a2 * a
    h01 = -2.0 * a3 + 3.0 * a2  # h00 = 1 - h01: written as y0 + h01 (y1 - y0), exact for constant states
    h10 = (a3 - 2.0 * a2 + a) * h
    h11 = (a3 - a2) * h
    for j in range(out.shape[0]):
        out[j] = y0[j] + h01 * (y1[j] - y0[j]) + h10 * f0[j] + h11 * f1[j]


@loop_njit(inline="always")
def _spring_twist(y, index, P, r):
    """Twist (``index`` = the angles' state indices) or twist rate (the speeds') of global spring ``r``."""
    return P.sp_ba[r] * y[index[P.sp_a[r]]] + P.sp_bb[r] * y[index[P.sp_b[r]]]


@loop_njit(inline="always")
def _spring_torque(y, P, d, r):
    """Torque of global spring ``r`` of drive ``d`` on its own side; the gear mesh's with its excitations."""
    tw = _spring_twist(y, P.ang_of, P, r)
    tw_dot = _spring_twist(y, P.spd_of, P, r)
    pin = excited_mesh_pinion(P, d, r)
    if pin >= 0:
        t, _ = mesh_torque(tw, tw_dot, y[P.ang_of[pin]], y[P.spd_of[pin]], P.sp_k[r], P.sp_c[r], P.pd, d, PD_GM0)
        return t
    return P.sp_k[r] * tw + P.sp_c[r] * tw_dot


@loop_njit
def _record_body(y, o, P, C, B, W):
    """The body's channels (``BC_*`` from ``IG_BODY_COL``, then per axle ``BA_*``) and its wheels' loads."""
    ig, idr, pd = P.ig, P.idr, P.pd
    bo = P.body
    rec = bo.rec
    c0 = ig[IG_BODY_COL]
    nq = ig[IG_NQ]
    vi = ig[IG_VINT]
    # potential energy: the elements' from the static state, gravity's (and the gradient's)
    e_pot = 0.0
    for e in range(bo.e_k.shape[0]):
        s = -bo.e_off[e]
        for t in range(4):
            s += bo.e_b[e, t] * y[bo.qpos[bo.e_dof[e, t]]]
        e_pot += bo.e_pre[e] * s + 0.5 * bo.e_k[e] * s * s
    for i, g in ((IN_G_X, P.pg[PG_GX]), (IN_G_Z, P.pg[PG_GZ])):
        for t in range(bo.in_n[i]):
            k = bo.in_row[i, t]
            e_pot -= bo.in_val[i, t] * g * (y[bo.qpos[k]] - bo.q_ref[k])
    o[c0 + BC_E_POT] = e_pot
    o[c0 + BC_E_DAMP] = y[vi + VI_DAMP]
    o[c0 + BC_E_REACT] = y[vi + VI_REACT]
    o[c0 + BC_E_RAIL] = y[vi + VI_RAIL]
    o[c0 + BC_THETA_B] = y[bo.qpos[rec[REC_THETA_B]]]
    o[c0 + BC_THETA_F1] = y[bo.qpos[rec[REC_THETA_F1]]]
    o[c0 + BC_THETA_F2] = y[bo.qpos[rec[REC_THETA_F2]]]
    o[c0 + BC_Z_B] = y[bo.qpos[rec[REC_Z_B]]]
    o[c0 + BC_Z_F1] = y[bo.qpos[rec[REC_Z_F1]]]
    o[c0 + BC_Z_F2] = y[bo.qpos[rec[REC_Z_F2]]]
    r_fc = rec[REC_FC]
    o[c0 + BC_F_C] = body_output(y, r_fc, bo) + bo.out_u[r_fc, IN_R_TRAIN] * running_resistance(
        y[ig[IG_V_TRAIN]], P.pv[1])
    a0 = c0 + N_BODY_CHANNELS
    for d in range(ig[IG_D]):
        p0 = idr[d, ID_PSI]
        i1a, i1b, _, _ = currents(y[p0], y[p0 + 1], y[p0 + 2], y[p0 + 3], P.pm[d])
        m_e = torque(y[p0], y[p0 + 1], i1a, i1b, P.pm[d])
        r = idr[d, ID_MESH]
        t_mesh = _spring_torque(y, P, d, r)
        base = a0 + 2 * d
        o[base + BA_V_WS] = y[bo.qvel[rec[REC_X_W + d]]]
        o[base + BA_T_H] = m_e - (1.0 + pd[d, PD_GEAR]) * t_mesh
    e_kin = 0.0
    p_x = 0.0
    for k in range(nq):
        e_kin += 0.5 * y[bo.qvel[k]] * y[bo.qvel[k]] / bo.minv[k]
        if bo.is_x[k] > 0:
            p_x += y[bo.qvel[k]] / bo.minv[k]
    o[c0 + BC_P_X] = p_x
    return e_kin


@loop_njit
def record(t, y, row, P, C, B, W):
    """Write the channels of state ``y`` at time ``t`` into ``B.out[row]``.

    ``B.last[d]`` holds drive ``d``'s previous row's integrals ``[t, int u_alpha, int u_beta, E_dc]`` for
    interval means; ``B.mass_col``, ``B.spring_col`` are the columns of each global mass and spring.
    """
    ig, idr, pc, cs = P.ig, P.idr, C.pc, C.cs
    ang, spd = P.ang_of, P.spd_of
    vi = ig[IG_VINT]
    o = B.out[row]
    mass_col, spring_col = B.mass_col, B.spring_col
    body = ig[IG_VEHICLE] == VEHICLE_BODY
    route = ig[IG_ROUTE] > 0
    o[VC_V] = y[ig[IG_IV]]
    o[VC_E_TRAC] = y[vi + VI_TRAC]
    o[VC_E_RES] = y[vi + VI_RES]
    if body:
        x_b = P.body.rec[REC_X_B]  # the distance travelled: the car body's position from where it started
        o[VC_X] = y[P.body.qpos[x_b]] - P.body.q_ref[x_b]
        o[VC_E_KIN] = _record_body(y, o, P, C, B, W)
    else:
        o[VC_X] = y[P.veh_x[0]]
        e_kin = 0.0
        for b in range(ig[IG_NV]):
            e_kin += 0.5 * P.pv[b, M_TOTAL] * y[P.veh_v[b]] * y[P.veh_v[b]]
        o[VC_E_KIN] = e_kin
    for d in range(ig[IG_D]):
        pm = P.pm[d]
        p0 = idr[d, ID_PSI]
        ie = idr[d, ID_INT]
        c0 = idr[d, ID_COL]
        last = B.last[d]
        i1a, i1b, i2a, i2b = currents(y[p0], y[p0 + 1], y[p0 + 2], y[p0 + 3], pm)
        # the controller's angle has already advanced to the next sample: step back by one sample
        th = cs[d, S_THETA] + cs[d, S_OMEGA1] * (t - W.t_hp[d] - pc[d, C_TS])
        c = math.cos(th)
        s = math.sin(th)
        dt = t - last[0]
        o[c0 + DC_M_E] = torque(y[p0], y[p0 + 1], i1a, i1b, pm)
        o[c0 + DC_M_REF] = cs[d, S_M_CMD]
        o[c0 + DC_M_LIM] = min(cs[d, S_M_LIM], pc[d, C_TMAX])
        o[c0 + DC_I_1D] = c * i1a + s * i1b
        o[c0 + DC_I_1Q] = -s * i1a + c * i1b
        o[c0 + DC_I_1ALPHA] = i1a
        o[c0 + DC_I_1BETA] = i1b
        if dt > 0.0 and last[0] >= 0.0:
            o[c0 + DC_U_1ALPHA] = (y[ie + DI_UA] - last[1]) / dt
            o[c0 + DC_U_1BETA] = (y[ie + DI_UB] - last[2]) / dt
            o[c0 + DC_P_DC] = (y[ie + DI_DC] - last[3]) / dt
        else:
            o[c0 + DC_U_1ALPHA] = math.nan
            o[c0 + DC_U_1BETA] = math.nan
            o[c0 + DC_P_DC] = math.nan
        o[c0 + DC_PSI_2] = math.sqrt(y[p0 + 2] * y[p0 + 2] + y[p0 + 3] * y[p0 + 3])
        o[c0 + DC_F_1] = cs[d, S_OMEGA1] / (2.0 * math.pi)
        o[c0 + DC_ANTISLIP] = cs[d, S_AS_ACTIVE]
        o[c0 + DC_DETECTED] = cs[d, S_D_ACTIVE]
        o[c0 + DC_TWIST_AXLE] = _spring_twist(y, ang, P, idr[d, ID_AXLE])
        o[c0 + DC_E_DC] = y[ie + DI_DC]
        o[c0 + DC_U_DC] = W.udc[d]
        o[c0 + DC_E_CU] = y[ie + DI_CU]
        o[c0 + DC_E_EM] = y[ie + DI_EM]
        o[c0 + DC_E_DAMP] = y[ie + DI_DAMP]
        o[c0 + DC_E_SLIP] = y[ie + DI_SLIP]
        o[c0 + DC_E_MAG] = 0.75 * (y[p0] * i1a + y[p0 + 1] * i1b + y[p0 + 2] * i2a + y[p0 + 3] * i2b)
        ek = 0.0
        m0 = idr[d, ID_MASS0]
        for j in range(m0, m0 + idr[d, ID_NMASS]):
            ek += 0.5 * y[spd[j]] * y[spd[j]] / P.Jinv[j]
            o[mass_col[j]] = y[spd[j]]
        o[c0 + DC_E_KIN_CHAIN] = ek
        ep = 0.0
        s0 = idr[d, ID_SPRING0]
        for r in range(s0, s0 + idr[d, ID_NSPRING]):
            tw = _spring_twist(y, ang, P, r)
            pin = excited_mesh_pinion(P, d, r)
            if pin >= 0:  # the gear mesh with its excitations
                ep += mesh_potential(tw, y[ang[pin]], P.sp_k[r], P.pd, d, PD_GM0)
            else:
                ep += 0.5 * P.sp_k[r] * tw * tw
            o[spring_col[r]] = _spring_torque(y, P, d, r)
        o[c0 + DC_E_POT_CHAIN] = ep
        # what the protection sees (NaN while it is off): the detector's amplitude envelope, the reference speed
        o[c0 + DC_ENVELOPE] = math.sqrt(2.0 * cs[d, S_D_ENV]) if pc[d, D_EN] > 0.0 else math.nan
        o[c0 + DC_V_REF] = cs[d, S_AS_VREF] if pc[d, AS_EN] > 0.0 else math.nan
        w0 = idr[d, ID_WHEEL0]
        for j in range(w0, w0 + idr[d, ID_NWHEEL]):
            wf = P.wf
            v = y[P.iwh[j, IW_V]]
            q = W.qw[j]
            if body:  # the body's outputs 0 ... W-1 are the loads, with the rail irregularity's term on a route
                if route:
                    irregularity_inputs(y, P, W.bu, IN_ETA)
                q = wheel_load(y, j, P, W.bu, route)
            omega = y[spd[P.iwh[j, IW_MASS]]]
            base = P.iwh[j, IW_COL]
            if route:
                wk = W.wk[j]
                q += wk[WK_DQ]
                v_path = v * wk[WK_VFAC]
                w = wk[WK_R] * omega - v_path
                f, f_y = polach_combined_row(w, wk[WK_SY], wk[WK_PHI], v_path, q, P.route.ct[j], wf[j, WF_VMIN],
                                             W.cond, j)
                o[ig[IG_ROUTE_COL] + N_ROUTE_AXLE_CHANNELS * ig[IG_D] + j] = f_y
                v = v_path
            else:
                w = wf[j, WF_RADIUS] * omega - v
                f = creep_force_row(w, v, q, wf[j, WF_CREEP], wf[j, WF_VMIN], W.cond, j)
            o[base + WC_SLIP] = w
            o[base + WC_CREEP] = w / max(abs(v), wf[j, WF_VMIN])
            o[base + WC_MU] = f / q
            o[base + WC_T] = f
            o[base + WC_Q] = q
        if route:
            rc = ig[IG_ROUTE_COL] + N_ROUTE_AXLE_CHANNELS * d
            ak = W.ak[d]
            o[rc + RA_S] = ak[AK_S]
            o[rc + RA_KAPPA] = ak[AK_KAPPA]
            o[rc + RA_AQ] = ak[AK_AQ]
            o[rc + RA_Y] = ak[AK_Y]
            o[rc + RA_PSI] = ak[AK_PSI]
            o[rc + RA_FLANGE] = ak[AK_FLANGE]
        last[0] = t
        last[1] = y[ie + DI_UA]
        last[2] = y[ie + DI_UB]
        last[3] = y[ie + DI_DC]


@loop_njit
def record_fast(t, y, row, P, B, W):
    """Full-rate electrical channels of every drive: currents, instantaneous voltage, torque, pinion torque."""
    ig, idr = P.ig, P.idr
    o = B.fast[row]
    for d in range(ig[IG_D]):
        pm = P.pm[d]
        p0 = idr[d, ID_PSI]
        c0 = idr[d, ID_FAST]
        i1a, i1b, _, _ = currents(y[p0], y[p0 + 1], y[p0 + 2], y[p0 + 3], pm)
        ua, ub = supply_voltage(t, W.legs, d, P.pd, W.udc)
        o[c0 + FC_I_1ALPHA] = i1a
        o[c0 + FC_I_1BETA] = i1b
        o[c0 + FC_U_1ALPHA] = ua
        o[c0 + FC_U_1BETA] = ub
        o[c0 + FC_M_E] = torque(y[p0], y[p0 + 1], i1a, i1b, pm)
        r = idr[d, ID_PINION]
        o[c0 + FC_TORQUE_PINION] = P.sp_k[r] * _spring_twist(y, P.ang_of, P, r) + P.sp_c[r] * _spring_twist(
            y, P.spd_of, P, r)

