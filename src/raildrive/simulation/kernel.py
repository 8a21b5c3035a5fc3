"""The compiled time loop of ``D`` wheelset drives on one vehicle (numba; no Python objects inside).

The loop runs from event to event. An event is a drive's control sample (at ``PD_PHASE + k PD_TS``, twice per
carrier period, each inverter with its own carrier) or a leg's switching instant; between two events every
inverter's voltage is constant and the plant (:func:`raildrive.simulation.plant.derivatives`) is integrated with
classical RK4 steps no longer than ``h_max`` and no longer than ``stab / lambda_contact(v)``, the bound that keeps
the explicit scheme stable on the stiff creep contact at low speed. So the switching instants of all inverters are
merged into one step sequence. At a control sample the block order is: the reference speed across the wheelsets
(locomotive) -> each due drive's controller (measure -> compute; its output is applied one sample later) ->
modulator -> the half period's closed-form switching instants. Averaged runs use the exponential integrator
(:func:`raildrive.simulation.integrators.plant_step`) instead: equal steps of the control sample within
``h_max`` (by default one), with operators that the caller computes (:mod:`raildrive.simulation.exponential`)
whenever the kernel asks for them; all their drives sample together.
"""

from __future__ import annotations

import math

from .._jit import loop_njit
from ..control.layout import C_GEAR, C_MOD, C_RADIUS, CG_T, CG_VREF, S_M_CMD, S_OMEGA1, S_T_REQ, S_THETA, S_UD, S_UQ
from ..control.protection import wheelset_reference
from ..control.sensors import measure_currents, measure_speed
from ..control.vector import control_step
from ..models.adhesion import creep_slope_row
from ..models.dclink import dclink_sample
from ..models.excitations import XP_DC_FF, XP_DC_ON, XP_PAT_N, XP_SE_ENC_N, XP_SE_ON
from ..models.inverter import averaged_legs, modulate, switching_instants
from ..models.motor import currents
from ..models.pulse_patterns import pattern_layout, pattern_next
from .events import interp_condition, step_request
from .exponential import REFRESH_ABS, REFRESH_REL
from .integrators import plant_step
from .layout import (
    DI_DC,
    ID_INT,
    ID_PSI,
    ID_ROTOR,
    ID_V,
    IG_AVERAGED,
    IG_COMP,
    IG_D,
    IG_IV,
    IG_MODE,
    IG_REF,
    IG_ROUTE,
    IW_MASS,
    IW_V,
    MODE_BENCH,
    OF_H_OPS,
    OF_H_REQ,
    PD_BENCH_U,
    PD_BENCH_W,
    PD_COMP_G,
    PD_COMP_Q0,
    PD_DEAD,
    PD_HALF_UDC,
    PD_PHASE,
    PD_RIP_A,
    PD_RIP_W,
    PD_TS,
    PG_ACC_LIMIT,
    PG_LAMBDA0,
    PG_STOP,
    PG_VMIN,
    REF_WHEELSETS,
    SF_T,
    SF_T_FAIL,
    SF_V_FAIL,
    SI_EXPONENTIAL,
    SI_FAST_ON,
    SI_HARD_STOP,
    SI_N_FAST,
    SI_N_OUT,
    ST_FAST_BASE,
    ST_FULL,
    ST_I_FAIL,
    ST_N_FAST,
    ST_N_OUT,
    ST_NEED_OPS,
    ST_OUT_BASE,
    ST_STARTED,
    ST_STATUS,
    ST_STEPS,
    ST_STOPPED,
    SV_FAST_DT,
    SV_H_MAX,
    SV_OUT_DT,
    SV_OUT_START,
    SV_STAB,
    SV_T_END,
    WF_CREEP,
    WF_RADIUS,
    WF_VMIN,
)
from .recorder import hermite, record, record_fast
from .route import route_update

SQRT3 = math.sqrt(3.0)
OMEGA_RUNAWAY = 5000.0  # rad/s: no wheelset-drive mass turns this fast (about 48 000 rpm)
FLUX_RUNAWAY = 100.0  # Wb
NEVER = math.inf


@loop_njit(inline="always")
def check_state(y, P):
    """Index of the first non-finite or runaway state component, or -1."""
    for j in range(y.shape[0]):
        if not math.isfinite(y[j]):
            return j
    for d in range(P.ig[IG_D]):
        p0 = P.idr[d, ID_PSI]
        for j in range(p0, p0 + 4):
            if abs(y[j]) > FLUX_RUNAWAY:
                return j
    for j in range(P.Jinv.shape[0]):
        if abs(y[P.spd_of[j]]) > OMEGA_RUNAWAY:
            return P.spd_of[j]
    return -1


@loop_njit(inline="always")
def sample_time(k, Ts, phase):
    """Time of control sample ``k`` of a drive (s): ``k T_s + phase``; sample -1 of a drive whose carrier is offset
    (``phase > 0``) is its start-up sample at 0 (a half period's end ``t_k + T_s`` is the next sample to a bit,
    so the kernel always takes the time from here)."""
    return k * Ts + phase if k >= 0 else 0.0


@loop_njit
def _operators_fit(t_k, Ts, y, P, S, W, O):
    """Do the exponential operators fit the coming sample: its step, and each wheel's creep slope now?

    Writes the wheels' creep slopes into ``O.c_req`` and the sample's step into ``O.of[OF_H_REQ]``.
    """
    t_end = S.sv[SV_T_END]
    n_sub = max(1, math.ceil((min(t_k + Ts, t_end) - t_k) / S.sv[SV_H_MAX] - 1e-9))
    h_s = (min(t_k + Ts, t_end) - t_k) / n_sub
    fit = not abs(h_s - O.of[OF_H_OPS]) > 1e-12 * h_s
    wf = P.wf
    for j in range(wf.shape[0]):
        wi = P.iwh[j, IW_MASS]
        v = y[P.iwh[j, IW_V]]
        q = W.qw[j]  # the loads of the last evaluation (the body's at the step's end)
        r_w = wf[j, WF_RADIUS]
        c_j = creep_slope_row(r_w * y[P.spd_of[wi]] - v, v, q, wf[j, WF_CREEP], wf[j, WF_VMIN], W.cond, j)
        s_j = r_w * r_w * P.Jinv[wi] * h_s
        d_j = abs(c_j - O.c_lin[j]) * s_j
        if d_j > REFRESH_ABS and d_j > REFRESH_REL * abs(O.c_lin[j]) * s_j:
            fit = False
        O.c_req[j] = c_j
    O.of[OF_H_REQ] = h_s
    return fit


@loop_njit
def axle_load_share(d, P, C):
    """Axle-load compensation: drive ``d``'s share of the locomotive's torque request, relative to an equal share.

    ``D Q_0,d (1 + g_d F_act) / sum_k Q_0,k (1 + g_k F_act)`` with ``F_act = sum_k i_k T_k / r_k`` the actual
    tractive effort from every drive's latest torque command (docs/theory/vehicle.md, "Axle-load compensation").
    """
    D = P.ig[IG_D]
    pd, pc, cs = P.pd, C.pc, C.cs
    f_act = 0.0
    for k in range(D):
        f_act += cs[k, S_M_CMD] * pc[k, C_GEAR] / pc[k, C_RADIUS]
    total = 0.0
    for k in range(D):
        total += pd[k, PD_COMP_Q0] * (1.0 + pd[k, PD_COMP_G] * f_act)
    return D * pd[d, PD_COMP_Q0] * (1.0 + pd[d, PD_COMP_G] * f_act) / total


@loop_njit
def _control_sample(d, t_k, y, P, C, E, W):
    """Drive ``d``'s control sample at ``t_k``: measure, compute, and lay out its coming half period."""
    ig, idr, pd = P.ig, P.idr, P.pd
    pc = C.pc[d]
    cs = C.cs[d]
    m_next = W.m_next[d]
    i_abc = W.i_abc[d]
    p0 = idr[d, ID_PSI]
    Ts = pd[d, PD_TS]
    i1a, i1b, _, _ = currents(y[p0], y[p0 + 1], y[p0 + 2], y[p0 + 3], P.pm[d])
    i_abc[0] = i1a
    i_abc[1] = -0.5 * i1a + 0.5 * SQRT3 * i1b
    i_abc[2] = -0.5 * i1a - 0.5 * SQRT3 * i1b
    if ig[IG_MODE] == MODE_BENCH:
        if C.xp[d, XP_DC_ON] > 0.0:  # the bench's open-loop modulator has no DC-voltage feed-forward
            dclink_sample(d, t_k, y[idr[d, ID_INT] + DI_DC], C.xp, C.xs, W.udc)
        th = pd[d, PD_BENCH_W] * (t_k + 1.5 * Ts)
        modulate(pd[d, PD_BENCH_U] * math.cos(th), pd[d, PD_BENCH_U] * math.sin(th), pd[d, PD_HALF_UDC],
                 int(pc[C_MOD]), m_next)
    else:
        cs[S_T_REQ] = step_request(t_k, E.tq_t[d], E.tq_v[d], E.tq_n[d])
        if ig[IG_COMP] > 0:
            cs[S_T_REQ] *= axle_load_share(d, P, C)
        # the drive measures its DC-link voltage (with the ripple of an AC locomotive's 4QC)
        udc = 2.0 * pd[d, PD_HALF_UDC] * (1.0 + pd[d, PD_RIP_A] * math.sin(pd[d, PD_RIP_W] * t_k))
        if C.xp[d, XP_DC_ON] > 0.0:  # the DC link as a state (models/dclink.py): advanced to this sample
            u_c = dclink_sample(d, t_k, y[idr[d, ID_INT] + DI_DC], C.xp, C.xs, W.udc)
            if C.xp[d, XP_DC_FF] > 0.0:
                udc = u_c
        # the standard protection compares with the reference across the wheelsets, or measures v itself
        v_in = C.cg[CG_VREF] if ig[IG_REF] == REF_WHEELSETS else y[idr[d, ID_V]]
        w_r = y[P.spd_of[idr[d, ID_ROTOR]]]
        if C.xp[d, XP_SE_ON] > 0.0 or C.xp[d, XP_SE_ENC_N] > 0.0:  # the measurement chain (control/sensors.py)
            if C.xp[d, XP_SE_ON] > 0.0:
                i1a, i1b = measure_currents(C.xp[d], C.xs[d], i1a, i1b)
            if C.xp[d, XP_SE_ENC_N] > 0.0:
                w_r = measure_speed(C.xp[d], C.xs[d], t_k, y[P.ang_of[idr[d, ID_ROTOR]]])
        control_step(t_k, i1a, i1b, w_r, v_in, udc, pc, cs, m_next)
    xp = C.xp[d]
    pattern = xp[XP_PAT_N] > 0.0
    if pattern:  # the pulse-pattern schedule (models/pulse_patterns.py): the voltage asked for the next interval
        if ig[IG_MODE] == MODE_BENCH:
            pattern_next(xp, C.xs[d], pd[d, PD_BENCH_W] * (t_k + 1.5 * Ts), pd[d, PD_BENCH_U] / pd[d, PD_HALF_UDC],
                         pd[d, PD_BENCH_W], W.k_next[d] <= 0)
        else:
            pattern_next(xp, C.xs[d], cs[S_THETA] + 0.5 * cs[S_OMEGA1] * Ts + math.atan2(cs[S_UQ], cs[S_UD]),
                         math.sqrt(cs[S_UD] ** 2 + cs[S_UQ] ** 2) / (0.5 * udc), cs[S_OMEGA1], W.k_next[d] <= 0)
    m_cur = W.m_cur[d]
    if W.k_next[d] <= 0:
        for x in range(3):
            m_cur[x] = m_next[x]
    rising = (W.k_next[d] % 2) == 0
    legs = W.legs[d]
    t_sw = W.t_sw[d]
    if W.k_next[d] < 0:
        # start-up sample of an offset carrier: the mean voltage until the carrier's first sample, which comes
        # after the offset, not after T_s: the controller's angle advances by that time (an indirect
        # rotor-flux-oriented control never corrects an angle error)
        averaged_legs(m_cur, rising, Ts, 0.0, i_abc, legs)
        for x in range(3):
            t_sw[x] = NEVER
        cs[S_THETA] = (cs[S_THETA] + cs[S_OMEGA1] * (pd[d, PD_PHASE] - Ts)) % (2.0 * math.pi)
    elif ig[IG_AVERAGED] > 0:
        averaged_legs(m_cur, rising, Ts, pd[d, PD_DEAD], i_abc, legs)
        for x in range(3):
            t_sw[x] = NEVER
    elif not (pattern and pattern_layout(xp, C.xs[d], t_k, Ts, int(pc[C_MOD]), legs, t_sw, W.t_sw2[d], W.m3)):
        switching_instants(m_cur, rising, Ts, pd[d, PD_DEAD], i_abc, t_sw, W.s_start[d])
        for x in range(3):
            legs[x] = W.s_start[d, x]
            t_sw[x] = t_k + t_sw[x]
    for x in range(3):
        m_cur[x] = m_next[x]
    W.t_hp[d] = t_k
    W.t_sample[d] = t_k + Ts if W.k_next[d] >= 0 else pd[d, PD_PHASE]
    W.k_next[d] += 1


@loop_njit
def run_kernel(y, P, C, E, S, B, W, O, T, t_stop):
    """Integrate the run from where ``T`` left it until ``t_stop`` (at most the end of the run).

    ``y``, the controller state ``C.cs``, ``C.cg``, the inverters' state in ``W``, ``B.last`` and the status
    ``T`` carry the run between calls, so a long run can be done in pieces (for a progress bar) with identical
    results. ``B.out`` and ``B.fast`` are row-major chunk buffers: output sample ``j`` goes to row
    ``j - T.st[ST_OUT_BASE]`` (contiguous writes); when a buffer has no room left for another half period the
    kernel returns early with ``T.st[ST_FULL] = 1`` and the caller empties it. With the exponential integrator,
    when the operators ``O`` do not fit the coming sample the kernel returns before it with
    ``T.st[ST_NEED_OPS] = 1`` and the step and creep slopes to compute them for (``O.of``, ``O.c_req``); the
    caller computes them and calls again.
    """
    ig, pd, pg = P.ig, P.pd, P.pg
    sv, si = S.sv, S.si
    st, sf = T.st, T.sf
    D = ig[IG_D]
    N = y.shape[0]
    iv = ig[IG_IV]
    t_end = sv[SV_T_END]
    h_max = sv[SV_H_MAX]
    mode = ig[IG_MODE]
    use_etd = si[SI_EXPONENTIAL] > 0
    out, fast = B.out, B.fast
    n_out_max = si[SI_N_OUT]
    n_fast_max = si[SI_N_FAST]
    out_base = st[ST_OUT_BASE]
    fast_base = st[ST_FAST_BASE]
    out_dt = sv[SV_OUT_DT]
    n_out = st[ST_N_OUT]
    t_out = sv[SV_OUT_START] + n_out * out_dt
    fast_on = si[SI_FAST_ON] > 0
    fast_dt = sv[SV_FAST_DT]
    n_fast = st[ST_N_FAST]
    t_fast = sv[SV_OUT_START] + n_fast * fast_dt
    steps = st[ST_STEPS]
    if st[ST_STARTED] == 0:
        for d in range(D):
            B.last[d, 0] = -1.0
    t_stop = min(t_stop, t_end)
    ts_min = pd[0, PD_TS]
    for d in range(1, D):
        ts_min = min(ts_min, pd[d, PD_TS])
    room_out = int(ts_min / out_dt) + 3  # rows one half period can fill, with margin
    room_fast = int(ts_min / fast_dt) + 3
    st[ST_FULL] = 0
    st[ST_NEED_OPS] = 0
    K = W.K
    k1 = K[0]  # the slope at a step's start, for the recorder's interpolant
    kend = K[4]  # ... and at its end
    y_prev, y_int = W.y_prev, W.y_int
    n_wheels = P.wf.shape[0]
    t = sf[SF_T]
    hard_stop = si[SI_HARD_STOP] > 0
    while True:
        # ---- the next event: a control sample or a switching instant of any drive (or a hard stop)
        t_ev = t_stop if hard_stop else t_end
        for d in range(D):
            t_ev = min(t_ev, W.t_sample[d])
            for x in range(3):
                t_ev = min(t_ev, W.t_sw[d, x])
        if t_ev > t:
            # ---- integrate up to it with every inverter's voltage constant
            t0 = t
            t1 = t_ev
            h_lim = h_max
            if mode != MODE_BENCH and not use_etd:  # the contact's step bound (the exponential step has none)
                v_lo = abs(y[P.iwh[0, IW_V]])
                for j in range(1, n_wheels):
                    v_lo = min(v_lo, abs(y[P.iwh[j, IW_V]]))
                lam = pg[PG_LAMBDA0] / max(v_lo, pg[PG_VMIN])
                if sv[SV_STAB] / lam < h_lim:
                    h_lim = sv[SV_STAB] / lam
            n_sub = math.ceil((t1 - t0) / h_lim - 1e-9)
            if n_sub < 1:
                n_sub = 1
            h = (t1 - t0) / n_sub
            for jj in range(n_sub):
                ts = t0 + jj * h
                for j in range(n_wheels):
                    if E.fr_n[j] > 1:
                        interp_condition(ts, E.fr_t[j], E.fr_c[j], E.fr_n[j], W.cond[j])
                for j in range(N):
                    y_prev[j] = y[j]
                te = ts + h
                need_out = t_out <= te + 1e-12 and n_out < n_out_max
                need_fast = fast_on and t_fast <= te + 1e-12 and n_fast < n_fast_max
                # with a sample to record the step also returns the slope at its end (cubic Hermite)
                plant_step(ts, h, y, P, W, O, use_etd, need_out or need_fast)
                steps += 1
                bad = check_state(y, P)
                if bad >= 0:
                    st[ST_STATUS] = 1
                    sf[SF_T_FAIL] = ts + h
                    st[ST_I_FAIL] = bad
                    sf[SF_V_FAIL] = y[bad]
                    st[ST_N_OUT] = n_out
                    st[ST_N_FAST] = n_fast
                    st[ST_STEPS] = steps
                    return
                while t_out <= te + 1e-12 and n_out < n_out_max:
                    hermite((t_out - ts) / h, h, y_prev, k1, y, kend, y_int)
                    record(t_out, y_int, n_out - out_base, P, C, B, W)
                    n_out += 1
                    t_out = sv[SV_OUT_START] + n_out * out_dt
                if fast_on:
                    while t_fast <= te + 1e-12 and n_fast < n_fast_max:
                        hermite((t_fast - ts) / h, h, y_prev, k1, y, kend, y_int)
                        record_fast(t_fast, y_int, n_fast - fast_base, P, B, W)
                        n_fast += 1
                        t_fast = sv[SV_OUT_START] + n_fast * fast_dt
            t = t1
            sf[SF_T] = t
        # ---- switching instants that have come
        for d in range(D):
            for x in range(3):
                if W.t_sw[d, x] <= t:
                    W.legs[d, x] = -W.legs[d, x]
                    W.t_sw[d, x] = W.t_sw2[d, x]  # a pulse pattern's second edge in the interval (else inf)
                    W.t_sw2[d, x] = NEVER
        if hard_stop and t >= t_stop and st[ST_STARTED] > 0:
            break
        # ---- control samples that have come
        t_due = t
        d0 = -1
        for d in range(D):
            if W.t_sample[d] <= t_due:
                if d0 < 0:
                    d0 = d
                W.t_sample[d] = sample_time(W.k_next[d], pd[d, PD_TS], pd[d, PD_PHASE])
        if d0 < 0:
            if t >= t_end:
                break
            continue
        t_k = W.t_sample[d0]
        t = t_k
        sf[SF_T] = t
        if t_k >= t_stop - 1e-12:
            break
        if out.shape[0] - (n_out - out_base) < room_out or (
                fast_on and fast.shape[0] - (n_fast - fast_base) < room_fast):
            st[ST_FULL] = 1
            break
        if pg[PG_STOP] > 0.0 and y[iv] >= pg[PG_STOP]:
            st[ST_STOPPED] = 1
            break
        for j in range(n_wheels):
            interp_condition(t_k, E.fr_t[j], E.fr_c[j], E.fr_n[j], W.cond[j])
        if ig[IG_ROUTE] > 0:
            route_update(y, P, C, W)
        if use_etd and not _operators_fit(t_k, pd[d0, PD_TS], y, P, S, W, O):
            st[ST_NEED_OPS] = 1
            break
        st[ST_STARTED] = 1
        if ig[IG_REF] == REF_WHEELSETS:
            cg, pc = C.cg, C.pc
            for d in range(D):
                W.vw[d] = y[P.spd_of[P.idr[d, ID_ROTOR]]] * pc[d, C_RADIUS] / pc[d, C_GEAR]
            dt_ref = t_k - cg[CG_T] if cg[CG_T] >= 0.0 else pd[d0, PD_TS]
            cg[CG_VREF] = wheelset_reference(W.vw, cg[CG_VREF], True, pg[PG_ACC_LIMIT], dt_ref)
            cg[CG_T] = t_k
        t_due = max(t_due, t_k)
        for d in range(D):
            if W.t_sample[d] <= t_due:
                _control_sample(d, W.t_sample[d], y, P, C, E, W)
    st[ST_STATUS] = 0
    st[ST_N_OUT] = n_out
    st[ST_N_FAST] = n_fast
    st[ST_STEPS] = steps
