"""The plant's right-hand side: motor, chain, contact, vehicle and the energy integrals (numba).

Evaluated at the stages of :func:`raildrive.simulation.integrators.plant_step` (RK4 or the exponential
ETDRK4 scheme) and, for the recorder's interpolant, at step ends. The state layout is that of
:mod:`raildrive.simulation.layout`.
"""

from __future__ import annotations

import math

from numba import njit

from ..models.adhesion import creep_force_row
from ..models.inverter import clarke_legs
from ..models.motor import R1, R2, flux_derivatives, torque
from ..models.vehicle import GRADE_ACC, M_TOTAL, running_resistance
from .layout import (
    E_CU,
    E_DAMP,
    E_DC,
    E_EM,
    E_RES,
    E_SLIP,
    E_TRAC,
    MODE_BENCH,
    MODE_VEHICLE,
    P_BENCH_SINE,
    P_BENCH_U,
    P_BENCH_W,
    P_CREEP,
    P_HALF_UDC,
    P_IROT,
    P_MODE,
    P_RADIUS,
    P_RIP_A,
    P_RIP_W,
    P_VMIN,
    UI_A,
    UI_B,
)


@njit(cache=True, nogil=True, inline="always")
def supply_voltage(t, legs, pp):
    """Stator voltage vector (V) at time ``t`` for normalised leg voltages ``legs``."""
    if pp[P_BENCH_SINE] > 0.0:
        w = pp[P_BENCH_W]
        return pp[P_BENCH_U] * math.cos(w * t), pp[P_BENCH_U] * math.sin(w * t)
    half = pp[P_HALF_UDC]
    if pp[P_RIP_A] > 0.0:
        half *= 1.0 + pp[P_RIP_A] * math.sin(pp[P_RIP_W] * t)
    return clarke_legs(legs[0], legs[1], legs[2], half)


@njit(cache=True, nogil=True, inline="always")
def derivatives(t, y, dy, n, legs, pm, pv, pp, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c,
                wheel_idx, wheel_Q, cond, work):
    """Right-hand side of the plant: motor, chain, contact, vehicle and the energy integrals."""
    om0 = 4 + n
    iv = 4 + 2 * n
    ie = iv + 2
    mode = int(pp[P_MODE])
    irot = int(pp[P_IROT])
    ua, ub = supply_voltage(t, legs, pp)
    omega_R = y[om0 + irot]
    i1a, i1b, i2a, i2b = flux_derivatives(y[0], y[1], y[2], y[3], ua, ub, omega_R, pm, dy, 0)
    m_e = torque(y[0], y[1], i1a, i1b, pm)
    for j in range(n):
        work[j] = 0.0
    work[irot] = m_e
    p_damp = 0.0
    for r in range(sp_a.shape[0]):
        a = sp_a[r]
        b = sp_b[r]
        d = sp_ba[r] * y[4 + a] + sp_bb[r] * y[4 + b]
        dd = sp_ba[r] * y[om0 + a] + sp_bb[r] * y[om0 + b]
        cd = sp_c[r] * dd
        tq = sp_k[r] * d + cd
        work[a] -= sp_ba[r] * tq
        work[b] -= sp_bb[r] * tq
        p_damp += cd * dd
    v = y[iv]
    r_w = pp[P_RADIUS]
    f_tot = 0.0
    p_slip = 0.0
    for j in range(2):
        wi = wheel_idx[j]
        w = r_w * y[om0 + wi] - v
        f = creep_force_row(w, v, wheel_Q[j], pp[P_CREEP], pp[P_VMIN], cond, j)
        work[wi] -= f * r_w
        f_tot += f
        p_slip += f * w
    if mode == MODE_BENCH:
        for j in range(2 * n + 2):
            dy[4 + j] = 0.0
        f_tot = 0.0
        p_slip = 0.0
        p_damp = 0.0
    else:
        for j in range(n):
            dy[4 + j] = y[om0 + j]
            dy[om0 + j] = work[j] * Jinv[j]
        if mode == MODE_VEHICLE:
            dy[iv] = (f_tot - running_resistance(v, pv)) / pv[M_TOTAL] - pv[GRADE_ACC]
        else:
            dy[iv] = 0.0
        dy[iv + 1] = v
    dy[ie + E_DC] = 1.5 * (ua * i1a + ub * i1b)
    dy[ie + E_CU] = 1.5 * (pm[R1] * (i1a * i1a + i1b * i1b) + pm[R2] * (i2a * i2a + i2b * i2b))
    dy[ie + E_EM] = m_e * omega_R  # on the bench this work goes into the machine holding the rotor
    dy[ie + E_DAMP] = p_damp
    dy[ie + E_SLIP] = p_slip
    dy[ie + E_TRAC] = f_tot * v
    if mode == MODE_VEHICLE:
        dy[ie + E_RES] = (running_resistance(v, pv) + pv[M_TOTAL] * pv[GRADE_ACC]) * v
    else:
        dy[ie + E_RES] = 0.0
    dy[ie + UI_A] = ua
    dy[ie + UI_B] = ub

