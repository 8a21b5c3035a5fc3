"""The compiled time loop of one wheelset drive (numba; no Python objects inside).

Block order per control sample ``t_k = k T_s`` (``T_s`` half the carrier period):
controller sample (measure -> compute; its output is applied one sample later) -> modulator ->
inverter (closed-form switching instants) -> motor -> drivetrain <- adhesion <- vehicle.
Between switching instants the inverter voltage is constant and the plant
(:func:`raildrive.simulation.plant.derivatives`) is integrated with classical RK4 steps no longer
than ``h_max`` and no longer than ``stab / lambda_contact(v)``, the bound that keeps the explicit
scheme stable on the stiff creep contact at low speed. Averaged runs of the drive use the
exponential integrator (:func:`raildrive.simulation.integrators.plant_step`) instead: equal steps of
the control sample within ``h_max`` (by default one), with operators that the caller computes
(:mod:`raildrive.simulation.exponential`) whenever the kernel asks for them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..control.layout import (
    AS_EN,
    C_MOD,
    C_TMAX,
    C_TS,
    D_EN,
    S_AS_ACTIVE,
    S_AS_FIRST,
    S_AS_VREF,
    S_D_ACTIVE,
    S_D_ENV,
    S_D_FIRST,
    S_M_CMD,
    S_M_LIM,
    S_OMEGA1,
    S_T_REQ,
    S_THETA,
)
from ..control.vector import control_step
from ..models.adhesion import creep_force_row, creep_slope_row
from ..models.inverter import averaged_legs, modulate, switching_instants
from ..models.motor import currents, torque
from ..models.vehicle import M_TOTAL
from .exponential import REFRESH_ABS, REFRESH_REL
from .integrators import plant_step
from .layout import (
    D_AS_FIRST,
    D_C_LIN1,
    D_C_REQ1,
    D_DET_FIRST,
    D_FAST_BASE,
    D_FULL,
    D_H_OPS,
    D_H_REQ,
    D_I_FAIL,
    D_K,
    D_N_FAST,
    D_N_OUT,
    D_NEED_OPS,
    D_OUT_BASE,
    D_STATUS,
    D_STEPS,
    D_STOPPED,
    D_T_FAIL,
    D_V_FAIL,
    E_DC,
    MODE_BENCH,
    N_FIXED,
    P_BENCH_SINE,
    P_BENCH_U,
    P_BENCH_W,
    P_CREEP,
    P_DEAD,
    P_HALF_UDC,
    P_IAXLE,
    P_IPINION,
    P_IROT,
    P_LAMBDA0,
    P_MOD_AVG,
    P_MODE,
    P_RADIUS,
    P_RIP_A,
    P_RIP_W,
    P_STOP,
    P_VMIN,
    S_EXPONENTIAL,
    S_FAST_DT,
    S_FAST_ON,
    S_H_MAX,
    S_N_FAST,
    S_N_OUT,
    S_OUT_DT,
    S_OUT_START,
    S_STAB,
    S_T_END,
    UI_A,
    UI_B,
)
from .plant import supply_voltage

SQRT3 = math.sqrt(3.0)
OMEGA_RUNAWAY = 5000.0  # rad/s: no wheelset-drive mass turns this fast (about 48 000 rpm)
FLUX_RUNAWAY = 100.0  # Wb


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True, inline="always")
def interp_condition(t, tab_t, tab_c, count, out):
    """Polach parameters at time ``t`` from a breakpoint table (linear between breakpoints)."""
    if count == 1 or t <= tab_t[0]:
        for q in range(out.shape[0]):
            out[q] = tab_c[0, q]
        return
    for j in range(1, count):
        if t < tab_t[j]:
            span = tab_t[j] - tab_t[j - 1]
            a = (t - tab_t[j - 1]) / span if span > 0.0 else 1.0
            for q in range(out.shape[0]):
                out[q] = tab_c[j - 1, q] + a * (tab_c[j, q] - tab_c[j - 1, q])
            return
    for q in range(out.shape[0]):
        out[q] = tab_c[count - 1, q]


@njit(cache=True, nogil=True)
def step_request(t, tab_t, tab_v):
    """The torque request in force at time ``t`` (piecewise constant)."""
    val = tab_v[0]
    for j in range(tab_t.shape[0]):
        if t >= tab_t[j]:
            val = tab_v[j]
    return val


@njit(cache=True, nogil=True)
def record(t, y, n, row, out, last, pm, pv, pp, pc, cs, t_k, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c,
           Jinv, wheel_idx, wheel_Q, cond):
    """Write the channels of state ``y`` at time ``t`` into ``out[row]``; ``last`` holds the previous row's
    integrals ``[t, int u_alpha, int u_beta, E_dc]`` for interval means."""
    om0 = 4 + n
    iv = 4 + 2 * n
    ie = iv + 2
    i1a, i1b, i2a, i2b = currents(y[0], y[1], y[2], y[3], pm)
    # the controller's angle has already advanced to the next sample: step back by one sample
    th = cs[S_THETA] + cs[S_OMEGA1] * (t - t_k - pc[C_TS])
    c = math.cos(th)
    s = math.sin(th)
    dt = t - last[0]
    o = out[row]
    o[0] = y[iv]
    o[1] = y[iv + 1]
    o[2] = torque(y[0], y[1], i1a, i1b, pm)
    o[3] = cs[S_M_CMD]
    o[4] = min(cs[S_M_LIM], pc[C_TMAX])
    o[5] = c * i1a + s * i1b
    o[6] = -s * i1a + c * i1b
    o[7] = i1a
    o[8] = i1b
    if dt > 0.0 and last[0] >= 0.0:
        o[9] = (y[ie + UI_A] - last[1]) / dt
        o[10] = (y[ie + UI_B] - last[2]) / dt
        o[13] = (y[ie + E_DC] - last[3]) / dt
    else:
        o[9] = math.nan
        o[10] = math.nan
        o[13] = math.nan
    o[11] = math.sqrt(y[2] * y[2] + y[3] * y[3])
    o[12] = cs[S_OMEGA1] / (2.0 * math.pi)
    o[14] = cs[S_AS_ACTIVE]
    o[15] = cs[S_D_ACTIVE]
    ia = int(pp[P_IAXLE])
    o[16] = sp_ba[ia] * y[4 + sp_a[ia]] + sp_bb[ia] * y[4 + sp_b[ia]]
    for q in range(7):
        o[17 + q] = y[ie + q]
    o[24] = 0.75 * (y[0] * i1a + y[1] * i1b + y[2] * i2a + y[3] * i2b)
    ek = 0.0
    for j in range(n):
        ek += 0.5 * y[om0 + j] * y[om0 + j] / Jinv[j]
    o[25] = ek
    ep = 0.0
    col = N_FIXED + 8 + n
    for r in range(sp_a.shape[0]):
        d = sp_ba[r] * y[4 + sp_a[r]] + sp_bb[r] * y[4 + sp_b[r]]
        dd = sp_ba[r] * y[om0 + sp_a[r]] + sp_bb[r] * y[om0 + sp_b[r]]
        ep += 0.5 * sp_k[r] * d * d
        o[col + r] = sp_k[r] * d + sp_c[r] * dd
    o[26] = ep
    o[27] = 0.5 * pv[M_TOTAL] * y[iv] * y[iv]
    # what the protection sees (NaN while it is off): the detector's amplitude envelope, the reference speed
    o[28] = math.sqrt(2.0 * cs[S_D_ENV]) if pc[D_EN] > 0.0 else math.nan
    o[29] = cs[S_AS_VREF] if pc[AS_EN] > 0.0 else math.nan
    v = y[iv]
    r_w = pp[P_RADIUS]
    vv = max(abs(v), pp[P_VMIN])
    for j in range(2):
        w = r_w * y[om0 + wheel_idx[j]] - v
        f = creep_force_row(w, v, wheel_Q[j], pp[P_CREEP], pp[P_VMIN], cond, j)
        base = N_FIXED + 4 * j
        o[base] = w
        o[base + 1] = w / vv
        o[base + 2] = f / wheel_Q[j]
        o[base + 3] = f
    for j in range(n):
        o[N_FIXED + 8 + j] = y[om0 + j]
    last[0] = t
    last[1] = y[ie + UI_A]
    last[2] = y[ie + UI_B]
    last[3] = y[ie + E_DC]


@njit(cache=True, nogil=True)
def record_fast(t, y, n, legs, row, fast, pm, pp, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c):
    """Full-rate electrical channels: currents, instantaneous voltage, torque, pinion torque."""
    i1a, i1b, _, _ = currents(y[0], y[1], y[2], y[3], pm)
    ua, ub = supply_voltage(t, legs, pp)
    o = fast[row]
    o[0] = i1a
    o[1] = i1b
    o[2] = ua
    o[3] = ub
    o[4] = torque(y[0], y[1], i1a, i1b, pm)
    r = int(pp[P_IPINION])
    om0 = 4 + n
    d = sp_ba[r] * y[4 + sp_a[r]] + sp_bb[r] * y[4 + sp_b[r]]
    dd = sp_ba[r] * y[om0 + sp_a[r]] + sp_bb[r] * y[om0 + sp_b[r]]
    o[5] = sp_k[r] * d + sp_c[r] * dd


@njit(cache=True, nogil=True, inline="always")
def check_state(y):
    """Index of the first non-finite or runaway state component, or -1."""
    for j in range(y.shape[0]):
        if not math.isfinite(y[j]):
            return j
    for j in range(4):
        if abs(y[j]) > FLUX_RUNAWAY:
            return j
    return -1


@njit(cache=True, nogil=True)
def run_kernel(y, n, pm, pv, pp, pc, cs, ps, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c,
               wheel_idx, wheel_Q, fr_t, fr_c, fr_n, tq_t, tq_v, out, fast, diag, m_cur, last,
               etd_L, etd_sparse, etd_ops, etd_weights, t_stop):
    """Integrate the drive from the sample ``diag[D_K]`` until ``t_stop`` (at most ``ps[S_T_END]``).

    ``y``, ``cs``, ``m_cur`` (leg references in force), ``last`` and the counters in ``diag`` carry the
    run between calls, so a long run can be done in pieces (for a progress bar) with identical results.
    ``out`` and ``fast`` are row-major chunk buffers: output sample ``j`` goes to row
    ``j - diag[D_OUT_BASE]`` (contiguous writes); when a buffer has no room left for another half
    period the kernel returns early with ``diag[D_FULL] = 1`` and the caller empties it.
    With the exponential integrator, ``etd_*`` are its operators (:class:`.exponential.Operators`):
    when they do not fit the coming sample the kernel returns before it with ``diag[D_NEED_OPS] = 1``
    and the step and creep slopes to compute them for; the caller computes them and calls again.
    """
    k = int(diag[D_K])
    N = y.shape[0]
    om0 = 4 + n
    iv = 4 + 2 * n
    irot = int(pp[P_IROT])
    Ts = pc[C_TS]
    t_end = ps[S_T_END]
    h_max = ps[S_H_MAX]
    mode = int(pp[P_MODE])
    averaged = pp[P_MOD_AVG] > 0.0 or pp[P_BENCH_SINE] > 0.0
    dead = pp[P_DEAD]
    work = np.zeros(n)
    K = np.zeros((5, N))
    k1 = K[0]  # the slope at a step's start, for the recorder's interpolant
    kend = K[4]  # ... and at its end
    ytmp = np.zeros(N)
    y_prev = np.zeros(N)
    y_int = np.zeros(N)
    cond = np.zeros((2, fr_c.shape[2]))
    m_next = np.zeros(3)
    legs = np.zeros(3)
    t_sw = np.zeros(3)
    s_start = np.zeros(3)
    i_abc = np.zeros(3)
    order = np.zeros(3, dtype=np.int64)
    n_out_max = int(ps[S_N_OUT])
    n_fast_max = int(ps[S_N_FAST])
    out_base = int(diag[D_OUT_BASE])
    fast_base = int(diag[D_FAST_BASE])
    out_dt = ps[S_OUT_DT]
    n_out = int(diag[D_N_OUT])
    t_out = ps[S_OUT_START] + n_out * out_dt
    fast_on = ps[S_FAST_ON] > 0.0
    fast_dt = ps[S_FAST_DT]
    n_fast = int(diag[D_N_FAST])
    t_fast = ps[S_OUT_START] + n_fast * fast_dt
    steps = int(diag[D_STEPS])
    first = k == 0
    if first:
        last[0] = -1.0
    t_stop = min(t_stop, t_end)
    room_out = int(Ts / out_dt) + 3  # rows one half period can fill, with margin
    room_fast = int(Ts / fast_dt) + 3
    diag[D_FULL] = 0.0
    diag[D_NEED_OPS] = 0.0
    # exponential integrator of the averaged inverter (.integrators, .exponential)
    use_etd = ps[S_EXPONENTIAL] > 0.0  # decided by assembly.integrator: averaged runs of the drive only
    wz = np.zeros((8, 2 * n + 1))
    r_w = pp[P_RADIUS]
    while True:
        t_k = k * Ts
        if t_k >= t_stop - 1e-12:
            break
        if out.shape[0] - (n_out - out_base) < room_out or (
                fast_on and fast.shape[0] - (n_fast - fast_base) < room_fast):
            diag[D_FULL] = 1.0
            break
        if pp[P_STOP] > 0.0 and y[iv] >= pp[P_STOP]:
            diag[D_STOPPED] = 1.0
            break
        for j in range(2):
            interp_condition(t_k, fr_t[j], fr_c[j], fr_n[j], cond[j])
        if use_etd:
            # do the operators fit this sample: its step, and each wheel's creep slope now?
            n_sub = max(1, math.ceil((min(t_k + Ts, t_end) - t_k) / h_max - 1e-9))
            h_s = (min(t_k + Ts, t_end) - t_k) / n_sub
            refresh = abs(h_s - diag[D_H_OPS]) > 1e-12 * h_s
            for i in range(2):
                wi = wheel_idx[i]
                c_i = creep_slope_row(r_w * y[om0 + wi] - y[iv], y[iv], wheel_Q[i], pp[P_CREEP], pp[P_VMIN],
                                      cond, i)
                s_i = r_w * r_w * Jinv[wi] * h_s
                d_i = abs(c_i - diag[D_C_LIN1 + i]) * s_i
                if d_i > REFRESH_ABS and d_i > REFRESH_REL * abs(diag[D_C_LIN1 + i]) * s_i:
                    refresh = True
                diag[D_C_REQ1 + i] = c_i
            if refresh:
                diag[D_NEED_OPS] = 1.0
                diag[D_H_REQ] = h_s
                break
        # ---- control sample at t_k: measure, compute; output applies from t_{k+1}
        i1a, i1b, _, _ = currents(y[0], y[1], y[2], y[3], pm)
        i_abc[0] = i1a
        i_abc[1] = -0.5 * i1a + 0.5 * SQRT3 * i1b
        i_abc[2] = -0.5 * i1a - 0.5 * SQRT3 * i1b
        if mode == MODE_BENCH:
            th = pp[P_BENCH_W] * (t_k + 1.5 * Ts)
            modulate(pp[P_BENCH_U] * math.cos(th), pp[P_BENCH_U] * math.sin(th), pp[P_HALF_UDC],
                     int(pc[C_MOD]), m_next)
        else:
            cs[S_T_REQ] = step_request(t_k, tq_t, tq_v)
            # the drive measures its DC-link voltage (with the ripple of an AC locomotive's 4QC)
            udc = 2.0 * pp[P_HALF_UDC] * (1.0 + pp[P_RIP_A] * math.sin(pp[P_RIP_W] * t_k))
            control_step(t_k, i1a, i1b, y[om0 + irot], y[iv], udc, pc, cs, m_next)
        if first:
            for x in range(3):
                m_cur[x] = m_next[x]
            first = False
        rising = (k % 2) == 0
        # ---- the half period's voltage pattern
        if averaged:
            averaged_legs(m_cur, rising, Ts, dead, i_abc, legs)
            n_int = 1
            t_sw[0] = Ts
            order[0] = 0
        else:
            switching_instants(m_cur, rising, Ts, dead, i_abc, t_sw, s_start)
            for x in range(3):
                legs[x] = s_start[x]
                order[x] = x
            for a in range(3):  # sort the three instants (insertion sort)
                for b in range(a + 1, 3):
                    if t_sw[order[b]] < t_sw[order[a]]:
                        tmp = order[a]
                        order[a] = order[b]
                        order[b] = tmp
            n_int = 4
        t_a = 0.0
        for q in range(n_int):
            t_b = t_sw[order[q]] if q < 3 and n_int == 4 else Ts
            if n_int == 1:
                t_b = Ts
            t0 = t_k + t_a
            t1 = min(t_k + t_b, t_end)
            if t1 > t0:
                # step bound from the contact's creep stiffness at this speed (the exponential integrator has none)
                h_lim = h_max
                if mode != MODE_BENCH and not use_etd:
                    lam = pp[P_LAMBDA0] / max(abs(y[iv]), pp[P_VMIN])
                    if ps[S_STAB] / lam < h_lim:
                        h_lim = ps[S_STAB] / lam
                n_sub = math.ceil((t1 - t0) / h_lim - 1e-9)
                if n_sub < 1:
                    n_sub = 1
                h = (t1 - t0) / n_sub
                for jj in range(n_sub):
                    ts = t0 + jj * h
                    for j in range(2):
                        if fr_n[j] > 1:
                            interp_condition(ts, fr_t[j], fr_c[j], fr_n[j], cond[j])
                    for j in range(N):
                        y_prev[j] = y[j]
                    te = ts + h
                    need_out = t_out <= te + 1e-12 and n_out < n_out_max
                    need_fast = fast_on and t_fast <= te + 1e-12 and n_fast < n_fast_max
                    # with a sample to record the step also returns the slope at its end (cubic Hermite)
                    plant_step(ts, h, y, n, legs, pm, pv, pp, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c,
                               wheel_idx, wheel_Q, cond, work, K, ytmp, use_etd, need_out or need_fast, etd_L,
                               etd_sparse, etd_ops, etd_weights, wz)
                    steps += 1
                    bad = check_state(y)
                    if bad < 0:
                        for j in range(n):
                            if abs(y[om0 + j]) > OMEGA_RUNAWAY:
                                bad = om0 + j
                                break
                    if bad >= 0:
                        diag[D_STATUS] = 1.0
                        diag[D_T_FAIL] = ts + h
                        diag[D_I_FAIL] = bad
                        diag[D_V_FAIL] = y[bad]
                        diag[D_N_OUT] = n_out
                        diag[D_N_FAST] = n_fast
                        diag[D_STEPS] = steps
                        diag[D_K] = k
                        return
                    while t_out <= te + 1e-12 and n_out < n_out_max:
                        hermite((t_out - ts) / h, h, y_prev, k1, y, kend, y_int)
                        record(t_out, y_int, n, n_out - out_base, out, last, pm, pv, pp, pc, cs, t_k, sp_a, sp_b, sp_ba,
                               sp_bb, sp_k, sp_c, Jinv, wheel_idx, wheel_Q, cond)
                        n_out += 1
                        t_out = ps[S_OUT_START] + n_out * out_dt
                    if fast_on:
                        while t_fast <= te + 1e-12 and n_fast < n_fast_max:
                            hermite((t_fast - ts) / h, h, y_prev, k1, y, kend, y_int)
                            record_fast(t_fast, y_int, n, legs, n_fast - fast_base, fast, pm, pp, sp_a, sp_b,
                                        sp_ba, sp_bb, sp_k, sp_c)
                            n_fast += 1
                            t_fast = ps[S_OUT_START] + n_fast * fast_dt
            if n_int == 4 and q < 3:
                x = order[q]
                legs[x] = -legs[x]
            t_a = t_b
        for x in range(3):
            m_cur[x] = m_next[x]
        k += 1
    diag[D_STATUS] = 0.0
    diag[D_K] = k
    diag[D_N_OUT] = n_out
    diag[D_N_FAST] = n_fast
    diag[D_STEPS] = steps
    diag[D_AS_FIRST] = cs[S_AS_FIRST]
    diag[D_DET_FIRST] = cs[S_D_FIRST]
