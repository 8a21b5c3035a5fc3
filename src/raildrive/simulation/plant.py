"""The plant's right-hand side: every drive's motor and chain, the contacts, the vehicle, the energy integrals.

Evaluated at the stages of :func:`raildrive.simulation.integrators.plant_step` (RK4 or the exponential ETDRK4
scheme) and, for the recorder's interpolant, at step ends. Loops, not copies: over the drives (machine, motor
torque), over the global spring table, over the wheels (creep with each wheel's load, radius, friction and the
speed of what it rolls with), then the vehicle: one rigid mass, one share per drive, or the locomotive body
(:func:`body_rates`). The layout of the state and of the packed arrays is :mod:`raildrive.simulation.layout`.
"""

from __future__ import annotations

import math

from .._jit import loop_njit
from ..models.adhesion import creep_force_row
from ..models.body import IN_D_AERO, IN_ETA, IN_F_X, IN_G_X, IN_G_Z, IN_R_RAIL, IN_R_TRAIN, IN_T_H, N_INPUTS
from ..models.creep_combined import polach_combined_row
from ..models.gear_mesh import GM_ON, GM_PINION_B, mesh_torque
from ..models.inverter import clarke_legs
from ..models.motor import R1, R2, flux_derivatives, torque
from ..models.vehicle import GRADE_ACC, M_TOTAL, V_EPS, running_resistance
from .layout import (
    DI_CU,
    DI_DAMP,
    DI_DC,
    DI_EM,
    DI_SLIP,
    DI_UA,
    DI_UB,
    ID_INT,
    ID_MESH,
    ID_NSPRING,
    ID_NWHEEL,
    ID_PSI,
    ID_ROTOR,
    ID_SPRING0,
    ID_WHEEL0,
    IG_D,
    IG_IV,
    IG_MODE,
    IG_NQ,
    IG_NV,
    IG_ROUTE,
    IG_V_TRAIN,
    IG_VEHICLE,
    IG_VINT,
    IW_MASS,
    IW_V,
    IW_VEH,
    MODE_BENCH,
    MODE_VEHICLE,
    PD_BENCH_SINE,
    PD_BENCH_U,
    PD_BENCH_W,
    PD_GEAR,
    PD_GM0,
    PD_RIP_A,
    PD_RIP_W,
    PG_AERO,
    PG_GX,
    PG_GZ,
    RS_FRES,
    RS_GX,
    RS_GZ,
    VEHICLE_BODY,
    VI_DAMP,
    VI_RAIL,
    VI_REACT,
    VI_RES,
    VI_TRAC,
    WF_CREEP,
    WF_RADIUS,
    WF_VMIN,
    WK_DQ,
    WK_PHI,
    WK_R,
    WK_SY,
    WK_VFAC,
)
from .route import irregularity_inputs


@loop_njit(inline="always")
def supply_voltage(t, legs, d, pd, udc):
    """Stator voltage vector (V) of drive ``d`` at time ``t`` for its normalised leg voltages ``legs[d]`` on its
    DC-link voltage ``udc[d]`` (V; ``2 pd[d, PD_HALF_UDC]`` without a DC-link model)."""
    if pd[d, PD_BENCH_SINE] > 0.0:
        w = pd[d, PD_BENCH_W]
        return pd[d, PD_BENCH_U] * math.cos(w * t), pd[d, PD_BENCH_U] * math.sin(w * t)
    half = 0.5 * udc[d]
    if pd[d, PD_RIP_A] > 0.0:
        half *= 1.0 + pd[d, PD_RIP_A] * math.sin(pd[d, PD_RIP_W] * t)
    return clarke_legs(legs[d, 0], legs[d, 1], legs[d, 2], half)


@loop_njit(inline="always")
def excited_mesh_pinion(P, d, r):
    """Global mass of the pinion if spring ``r`` is drive ``d``'s gear mesh with an excitation on (transmission
    error, stiffness variation, backlash: :func:`raildrive.models.gear_mesh.mesh_torque`), else -1: a linear
    spring ``k delta + c delta'``."""
    pd = P.pd
    if r != P.idr[d, ID_MESH] or pd[d, PD_GM0 + GM_ON] == 0.0:
        return -1
    return P.sp_b[r] if pd[d, PD_GM0 + GM_PINION_B] != 0.0 else P.sp_a[r]


@loop_njit(inline="always")
def body_output(y, r, bo):
    """Output ``r`` of the body (:mod:`raildrive.models.body`'s ``output_names``) at state ``y``, without the
    input terms: ``out_c0[r] + sum out_val[r, t] y[out_idx[r, t]]``."""
    s = bo.out_c0[r]
    for t in range(bo.out_n[r]):
        s += bo.out_val[r, t] * y[bo.out_idx[r, t]]
    return s


@loop_njit(inline="always")
def wheel_load(y, j, P, u, route):
    """Normal load of wheel ``j`` (N) on the body: its output (0 ... W-1) with the rail irregularity's term."""
    q = body_output(y, j, P.body)
    if route:
        for d in range(P.ig[IG_D]):
            q += P.body.out_u[j, IN_ETA + d] * u[IN_ETA + d]
    return q


@loop_njit(inline="always")
def body_rates(y, dy, P, W, mode):
    """The body's accelerations into ``dy``; returns its element dissipation and the inputs' power
    ``(p_damp, p_trac, p_react, p_res, p_rail)`` (W): creep forces, housing reactions, running resistance and drag
    (and the work of gravity beyond the potential of the set's constant gradient, on a route), and the rail
    irregularity's contact-spring forces ``k_c eta``."""
    bo = P.body
    nq = P.ig[IG_NQ]
    acc = W.bacc
    for k in range(nq):
        acc[k] = 0.0
    p_damp = 0.0
    for e in range(bo.e_k.shape[0]):
        s = 0.0
        sd = 0.0
        for t in range(4):
            k = bo.e_dof[e, t]
            s += bo.e_b[e, t] * y[bo.qpos[k]]
            sd += bo.e_b[e, t] * y[bo.qvel[k]]
        cd = bo.e_c[e] * sd
        f = bo.e_pre[e] + bo.e_k[e] * (s - bo.e_off[e]) + cd
        p_damp += cd * sd
        for t in range(4):
            acc[bo.e_dof[e, t]] -= bo.e_b[e, t] * f
    u = W.bu
    p_trac = 0.0
    p_react = 0.0
    p_res = 0.0
    p_rail = 0.0
    for i in range(N_INPUTS):
        ui = u[i]
        if ui == 0.0:
            continue
        power = 0.0
        for t in range(bo.in_n[i]):
            k = bo.in_row[i, t]
            acc[k] += bo.in_val[i, t] * ui
            power += bo.in_val[i, t] * y[bo.qvel[k]]
        if i < IN_T_H:
            p_trac += ui * power
        elif i < IN_G_X:
            p_react += ui * power
        elif i == IN_R_RAIL or i == IN_D_AERO or i == IN_R_TRAIN:
            p_res -= ui * power
        elif i == IN_G_X:  # gravity beyond the set gradient's (a route's gradient): work against the gradient
            p_res -= (ui - P.pg[PG_GX]) * power
        elif i == IN_G_Z:
            p_res -= (ui - P.pg[PG_GZ]) * power
        else:  # IN_ETA + d: the irregularity under wheelset d
            p_rail += ui * power
    held = mode != MODE_VEHICLE
    for k in range(nq):
        dy[bo.qpos[k]] = y[bo.qvel[k]]
        dy[bo.qvel[k]] = 0.0 if held and bo.is_x[k] > 0 else acc[k] * bo.minv[k]
    return p_damp, p_trac, p_react, p_res, p_rail


@loop_njit(inline="always")
def wheel_on_route(omega, v, j, P, W):
    """Longitudinal creep force (N) and slip velocity ``r_w omega - v`` (m/s) of wheel ``j`` on a route.

    The wheel rolls at its path speed ``V_w = v (1 - kappa y_w)`` with its rolling radius, lateral creepage, spin
    and load shift of the sample (:mod:`raildrive.simulation.route`) in the combined-creep law; the returned slip
    refers to the wheelset's speed ``v``, so that its power with the force is all the wheel's power but the
    translation work (in a curve it holds the work of the creep forces' yaw moment at the curving rate).
    """
    wk = W.wk[j]
    r_w = wk[WK_R]
    v_path = v * wk[WK_VFAC]
    f, _ = polach_combined_row(r_w * omega - v_path, wk[WK_SY], wk[WK_PHI], v_path, W.qw[j] + wk[WK_DQ],
                               P.route.ct[j], P.wf[j, WF_VMIN], W.cond, j)
    return f, r_w * omega - v


@loop_njit(inline="always")
def _resistance(v, pv, route, W):
    """Running resistance of a vehicle mass (N), with the curves' on a route."""
    r = running_resistance(v, pv)
    if route:
        r += W.rs[RS_FRES] * v / math.sqrt(v * v + V_EPS * V_EPS)
    return r


@loop_njit(inline="always")
def _grade(pv, route, W):
    """Gravity along the track per kg (m/s²): the scenario's gradient, or the route's under the axles."""
    return W.rs[RS_GX] if route else pv[GRADE_ACC]


@loop_njit(inline="always")
def derivatives(t, y, dy, P, W):
    """Right-hand side ``dy = f(t, y)`` of the plant ``P`` (:data:`~raildrive.simulation.bundles.Plant`).

    ``W`` is the work bundle: the leg voltages in force ``W.legs``, the Polach parameters ``W.cond``, the wheel
    loads ``W.qw`` (fixed, or from the body here) and accumulators.
    """
    ig, idr, pd = P.ig, P.idr, P.pd
    ang_of, spd_of = P.ang_of, P.spd_of
    mode = ig[IG_MODE]
    body = ig[IG_VEHICLE] == VEHICLE_BODY
    tq = W.torque
    for j in range(tq.shape[0]):
        tq[j] = 0.0
    # machines: flux derivatives, torque, the electrical energy integrands
    for d in range(ig[IG_D]):
        p0 = idr[d, ID_PSI]
        ie = idr[d, ID_INT]
        pm = P.pm[d]
        ua, ub = supply_voltage(t, W.legs, d, pd, W.udc)
        omega_R = y[spd_of[idr[d, ID_ROTOR]]]
        i1a, i1b, i2a, i2b = flux_derivatives(y[p0], y[p0 + 1], y[p0 + 2], y[p0 + 3], ua, ub, omega_R, pm, dy, p0)
        m_e = torque(y[p0], y[p0 + 1], i1a, i1b, pm)
        tq[idr[d, ID_ROTOR]] = m_e
        W.me[d] = m_e
        dy[ie + DI_DC] = 1.5 * (ua * i1a + ub * i1b)
        dy[ie + DI_CU] = 1.5 * (pm[R1] * (i1a * i1a + i1b * i1b) + pm[R2] * (i2a * i2a + i2b * i2b))
        dy[ie + DI_EM] = m_e * omega_R  # on the bench this work goes into the machine holding the rotor
        dy[ie + DI_UA] = ua
        dy[ie + DI_UB] = ub
    # chains: the spring table of each drive
    sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c = P.sp_a, P.sp_b, P.sp_ba, P.sp_bb, P.sp_k, P.sp_c
    for d in range(ig[IG_D]):
        p_damp = 0.0
        s0 = idr[d, ID_SPRING0]
        for r in range(s0, s0 + idr[d, ID_NSPRING]):
            a = sp_a[r]
            b = sp_b[r]
            dd = sp_ba[r] * y[spd_of[a]] + sp_bb[r] * y[spd_of[b]]
            cd = sp_c[r] * dd
            t_r = sp_k[r] * (sp_ba[r] * y[ang_of[a]] + sp_bb[r] * y[ang_of[b]]) + cd
            p_r = cd * dd
            if r == idr[d, ID_MESH]:
                pin = excited_mesh_pinion(P, d, r)
                if pin >= 0:  # transmission error, stiffness variation, backlash
                    t_r, p_r = mesh_torque(sp_ba[r] * y[ang_of[a]] + sp_bb[r] * y[ang_of[b]], dd, y[ang_of[pin]],
                                           y[spd_of[pin]], sp_k[r], sp_c[r], pd, d, PD_GM0)
                W.tmesh[d] = t_r
            tq[a] -= sp_ba[r] * t_r
            tq[b] -= sp_bb[r] * t_r
            p_damp += p_r
        dy[idr[d, ID_INT] + DI_DAMP] = p_damp if mode != MODE_BENCH else 0.0
    # wheel loads from the body (else fixed), with the rail's irregularity under each wheelset on a route
    route = ig[IG_ROUTE] > 0
    if body:
        u = W.bu
        if route:
            irregularity_inputs(y, P, u, IN_ETA)
        for j in range(W.qw.shape[0]):
            W.qw[j] = wheel_load(y, j, P, u, route)
    # contacts
    wf = P.wf
    fv = W.fveh
    for b in range(fv.shape[0]):
        fv[b] = 0.0
    route = ig[IG_ROUTE] > 0
    for d in range(ig[IG_D]):
        p_slip = 0.0
        w0 = idr[d, ID_WHEEL0]
        for j in range(w0, w0 + idr[d, ID_NWHEEL]):
            wi = P.iwh[j, IW_MASS]
            v = y[P.iwh[j, IW_V]]
            if route:
                f, w = wheel_on_route(y[spd_of[wi]], v, j, P, W)
                r_w = W.wk[j, WK_R]
            else:
                r_w = wf[j, WF_RADIUS]
                w = r_w * y[spd_of[wi]] - v
                f = creep_force_row(w, v, W.qw[j], wf[j, WF_CREEP], wf[j, WF_VMIN], W.cond, j)
            tq[wi] -= f * r_w
            fv[P.iwh[j, IW_VEH]] += f
            p_slip += f * w
        dy[idr[d, ID_INT] + DI_SLIP] = p_slip if mode != MODE_BENCH else 0.0
    # masses
    Jinv = P.Jinv
    for j in range(tq.shape[0]):
        if mode == MODE_BENCH:
            dy[ang_of[j]] = 0.0
            dy[spd_of[j]] = 0.0
        else:
            dy[ang_of[j]] = y[spd_of[j]]
            dy[spd_of[j]] = tq[j] * Jinv[j]
    # the vehicle
    vi = ig[IG_VINT]
    if body:
        u = W.bu
        pg = P.pg
        for d in range(ig[IG_D]):
            u[IN_F_X + d] = fv[d]
            # the housing's reaction in the pitch sense: the stator's -M_e and the mesh forces' couple at the
            # pinion and gear bearings, (1 + i) T_mesh, both in the rotor's sense, which is against the wheel's
            u[IN_T_H + d] = W.me[d] - (1.0 + pd[d, PD_GEAR]) * W.tmesh[d]
        v = y[ig[IG_IV]]
        pv = P.pv[0]
        aero = pg[PG_AERO] * v * abs(v)
        u[IN_R_RAIL] = running_resistance(v, pv) - aero
        if route:
            u[IN_G_X] = W.rs[RS_GX]
            u[IN_G_Z] = W.rs[RS_GZ]
            u[IN_R_RAIL] += W.rs[RS_FRES] * v / math.sqrt(v * v + V_EPS * V_EPS)
        else:
            u[IN_G_X] = pg[PG_GX]
            u[IN_G_Z] = pg[PG_GZ]
        u[IN_D_AERO] = aero
        u[IN_R_TRAIN] = running_resistance(y[ig[IG_V_TRAIN]], P.pv[1])
        p_dv, p_trac, p_react, p_res, p_rail = body_rates(y, dy, P, W, mode)
        dy[vi + VI_TRAC] = p_trac
        dy[vi + VI_RES] = p_res
        dy[vi + VI_DAMP] = p_dv
        dy[vi + VI_REACT] = p_react
        dy[vi + VI_RAIL] = p_rail
        return
    nv = ig[IG_NV]
    if mode == MODE_BENCH:
        for b in range(nv):
            dy[P.veh_v[b]] = 0.0
            dy[P.veh_x[b]] = 0.0
            fv[b] = 0.0
    else:
        for b in range(nv):
            v = y[P.veh_v[b]]
            pv = P.pv[b]
            if mode == MODE_VEHICLE:
                dy[P.veh_v[b]] = (fv[b] - _resistance(v, pv, route, W)) / pv[M_TOTAL] - _grade(pv, route, W)
            else:
                dy[P.veh_v[b]] = 0.0
            dy[P.veh_x[b]] = v
    e_trac = 0.0
    e_res = 0.0
    for b in range(nv):
        v = y[P.veh_v[b]]
        pv = P.pv[b]
        e_trac += fv[b] * v
        if mode == MODE_VEHICLE:
            e_res += (_resistance(v, pv, route, W) + pv[M_TOTAL] * _grade(pv, route, W)) * v
    dy[vi + VI_TRAC] = e_trac
    dy[vi + VI_RES] = e_res
    dy[vi + VI_DAMP] = 0.0
    dy[vi + VI_REACT] = 0.0
    dy[vi + VI_RAIL] = 0.0

