"""Pulse patterns of a traction inverter by speed: asynchronous carrier, synchronous PWM, six-step.

The modulation follows a schedule of stages in the fundamental frequency f1 (Hz): typically the asynchronous
carrier at low f1, synchronous PWM with P pulses per fundamental period at mid f1 (P stepping down as f1 rises, so
that ``P f1 <= f_carrier``), and six-step (square wave) at the top of field weakening. Stage ``s`` is left upwards
when f1 exceeds its ``f1_max`` and downwards when f1 falls below ``(1 - h) f1_max`` of the stage below (relative
hysteresis ``h``). A stage change is applied angle-synchronously: at the first control sample after the voltage
angle has passed a multiple of pi/3 (a boundary of every pattern's half carrier period in angle for P a multiple
of 3, and an edge of six-step), so that a change never cuts a pulse of the new pattern.

Synchronous PWM (regular-sampled, carrier locked to the fundamental): in the voltage angle ``phi`` the carrier is a
triangle with P periods per revolution, at its valley at ``phi = 0``. Half period ``j`` spans
``[j pi/P, (j+1) pi/P)``; the three references are sampled at its middle ``(j + 1/2) pi/P`` (the modulator of
:func:`raildrive.models.inverter.modulate`, with the chosen zero-sequence method), and leg ``x`` switches once in
it, at ``j pi/P + (pi/P)(1 + m_x)/2`` from +1 to -1 (rising carrier, j even) or at ``j pi/P + (pi/P)(1 - m_x)/2``
from -1 to +1 (falling carrier, j odd). With P an odd multiple of 3 the pattern has three-phase symmetry (a shift
of 2 pi/3 is 2P/3 half periods, an even number) and half-wave symmetry (a shift of pi is P half periods, odd: the
carrier and the references both change sign), so the voltage holds only the harmonics n = 6k +- 1 of f1 and the
torque only 6k f1. Six-step: leg x is +1 while ``cos(phi - 2 pi x/3) > 0``, fundamental ``(2/pi) U_dc``.

In the time loop the control samples stay on the carrier's grid (``T_s = 1/(2 f_carrier)``); in a pattern stage the
kernel lays out each half period's edges from the angle ``phi(t) = phi_mid + omega_1 (t - t_mid)`` of the voltage
the controller asked for. With ``P f1 <= f_carrier`` a half period of the pattern (in time ``1/(2 P f1)``) is never
shorter than ``T_s``, so a leg has at most two edges per sample interval. Dead time is not modelled in the pattern
stages. ``docs/theory/inverter.md`` has the closed forms.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import loop_njit
from .excitations import (
    MAX_STAGES,
    N_XP,
    XP_PAT_HYST,
    XP_PAT_N,
    XP_PAT_STAGE0,
    XS_M_CUR,
    XS_M_NEXT,
    XS_MODE_CUR,
    XS_MODE_NEXT,
    XS_PAT_PEND,
    XS_PAT_STAGE,
    XS_PHI_CUR,
    XS_PHI_NEXT,
    XS_W_CUR,
    XS_W_NEXT,
)
from .inverter import modulate

PAT_ASYNC, PAT_SYNC, PAT_SIX = 0, 1, 2
TWO_PI = 2.0 * math.pi
NEVER = math.inf


def pack_schedule(inverter, xp: np.ndarray) -> None:
    """Write the inverter's ``pulse_schedule`` into the drive's parameter row ``xp`` (nothing if it is empty)."""
    st = inverter.pulse_schedule
    if len(xp) != N_XP or len(st) > MAX_STAGES:
        raise ValueError("parameter row or schedule of the wrong size")
    xp[XP_PAT_N] = len(st)
    xp[XP_PAT_HYST] = inverter.schedule_hysteresis
    for k, s in enumerate(st):
        xp[XP_PAT_STAGE0 + 3 * k] = {"async": PAT_ASYNC, "sync": PAT_SYNC, "six-step": PAT_SIX}[s.mode]
        xp[XP_PAT_STAGE0 + 3 * k + 1] = s.pulses or 0
        xp[XP_PAT_STAGE0 + 3 * k + 2] = s.f1_max if s.f1_max is not None else math.inf


def initial_stage(inverter, f1: float) -> int:
    """The stage of the schedule a run starting at the fundamental frequency ``f1`` (Hz) begins in."""
    s = 0
    st = inverter.pulse_schedule
    while s < len(st) - 1 and f1 > st[s].f1_max:
        s += 1
    return s


@loop_njit
def pattern_next(xp, xs, phi_mid, m_amp, omega, first):
    """Record the voltage the controller asked for the coming interval and move the schedule (control sample).

    ``phi_mid`` (rad) the voltage angle at the interval's middle, ``m_amp`` its amplitude over half the measured
    DC-link voltage (-), ``omega`` its angular frequency (rad/s). ``first``: the run's first sample (no pending
    wait for the angle). The previous request becomes the one in force (``*_CUR``).
    """
    xs[XS_PHI_CUR] = xs[XS_PHI_NEXT]
    xs[XS_M_CUR] = xs[XS_M_NEXT]
    xs[XS_W_CUR] = xs[XS_W_NEXT]
    xs[XS_MODE_CUR] = xs[XS_MODE_NEXT]
    phi = phi_mid % TWO_PI
    prev = xs[XS_PHI_NEXT] if not first else phi
    if first:
        xs[XS_PAT_PEND] = -1.0
    xs[XS_MODE_NEXT] = schedule_update(xp, xs, omega / TWO_PI, prev, phi)
    xs[XS_PHI_NEXT] = phi
    xs[XS_M_NEXT] = m_amp
    xs[XS_W_NEXT] = omega
    if first:
        xs[XS_PHI_CUR] = phi
        xs[XS_M_CUR] = m_amp
        xs[XS_W_CUR] = omega
        xs[XS_MODE_CUR] = xs[XS_MODE_NEXT]


@loop_njit
def pattern_layout(xp, xs, t0, Ts, method, legs, t_sw, t_sw2, m3):
    """Lay out the interval ``[t0, t0 + Ts]`` with the pattern in force; False for the carrier (async stage)."""
    stage = int(xs[XS_MODE_CUR])
    mode = int(xp[XP_PAT_STAGE0 + 3 * stage])
    omega = xs[XS_W_CUR]
    if mode == PAT_ASYNC or omega <= 0.0:
        return False
    P = xp[XP_PAT_STAGE0 + 3 * stage + 1]
    if mode == PAT_SYNC and P < 3.0:
        return False
    pattern_half_period(mode, int(P) if mode == PAT_SYNC else 1, t0, Ts, xs[XS_PHI_CUR], omega, xs[XS_M_CUR], 1.0,
                        method, legs, t_sw, t_sw2, m3)
    return True


@loop_njit
def schedule_update(xp, xs, f1, phi_prev, phi_now):
    """Move the schedule's stage with the fundamental frequency ``f1`` (Hz); returns the stage in force.

    A change is pending until the voltage angle passes a multiple of pi/3 between ``phi_prev`` and ``phi_now``
    (rad, ``phi_now`` ahead of ``phi_prev`` by less than pi/3).
    """
    n = int(xp[XP_PAT_N])
    h = xp[XP_PAT_HYST]
    s = int(xs[XS_PAT_STAGE])
    target = s
    while target < n - 1 and f1 > xp[XP_PAT_STAGE0 + 3 * target + 2]:
        target += 1
    while target > 0 and f1 < (1.0 - h) * xp[XP_PAT_STAGE0 + 3 * (target - 1) + 2]:
        target -= 1
    if target != s:
        sector_prev = math.floor(phi_prev / (math.pi / 3.0))
        sector_now = math.floor(phi_now / (math.pi / 3.0))
        if sector_now != sector_prev or xs[XS_PAT_PEND] < 0.0:
            xs[XS_PAT_STAGE] = target
            s = target
            xs[XS_PAT_PEND] = 0.0
        else:
            xs[XS_PAT_PEND] = 1.0
    return s


@loop_njit(inline="always")
def _sync_edge(j, P, U, half_udc, method, x, m3):
    """Edge angle (rad) of leg ``x`` in half period ``j`` of synchronous PWM with P pulses, and its state before it."""
    w = math.pi / P
    ph = (j + 0.5) * w
    modulate(U * math.cos(ph), U * math.sin(ph), half_udc, method, m3)
    m = m3[x]
    if j % 2 == 0:
        return j * w + w * 0.5 * (1.0 + m), 1.0
    return j * w + w * 0.5 * (1.0 - m), -1.0


@loop_njit
def pattern_half_period(mode, P, t0, Ts, phi_mid, omega, U, half_udc, method, legs, t_sw, t_sw2, m3):
    """Lay out one control interval ``[t0, t0 + Ts]`` of a pattern stage: leg states at ``t0`` and edges (s).

    ``phi_mid`` is the voltage angle at the interval's middle (rad), ``omega`` its rate (rad/s, > 0), ``U`` the
    voltage vector's amplitude (V). ``legs`` (3) receives the states at ``t0``, ``t_sw`` / ``t_sw2`` (3) the first
    and second edge of each leg (absolute times, inf for none). ``m3`` (3) is work space.
    """
    phi0 = phi_mid - 0.5 * omega * Ts
    phi1 = phi0 + omega * Ts
    base = math.floor(phi0 / TWO_PI) * TWO_PI  # patterns are 2 pi periodic: work in [0, 2 pi) + whole turns
    a0 = phi0 - base
    a1 = phi1 - base
    for x in range(3):
        t_sw[x] = NEVER
        t_sw2[x] = NEVER
        if mode == PAT_SIX:
            sh = TWO_PI * x / 3.0
            psi = (a0 - sh) % TWO_PI  # in [0, 2 pi)
            on = psi < 0.5 * math.pi or psi >= 1.5 * math.pi
            legs[x] = 1.0 if on else -1.0
            if psi < 0.5 * math.pi:
                e = 0.5 * math.pi
            elif psi < 1.5 * math.pi:
                e = 1.5 * math.pi
            else:
                e = 2.5 * math.pi
            ea = a0 + (e - psi)
            if ea <= a1:
                t_sw[x] = t0 + (ea - a0) / omega
        else:
            w = math.pi / P
            j = math.floor(a0 / w)
            e, before = _sync_edge(j, P, U, half_udc, method, x, m3)
            if a0 < e:
                legs[x] = before
                if e <= a1:
                    t_sw[x] = t0 + (e - a0) / omega
                    e2, _ = _sync_edge(j + 1, P, U, half_udc, method, x, m3)
                    if e2 <= a1:
                        t_sw2[x] = t0 + (e2 - a0) / omega
            else:
                legs[x] = -before
                e2, _ = _sync_edge(j + 1, P, U, half_udc, method, x, m3)
                if e2 <= a1:
                    t_sw[x] = t0 + (e2 - a0) / omega


# ---- off-line closed forms ------------------------------------------------------------------------------------


def leg_edges(mode: int, P: int, U: float, half_udc: float, method: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each leg's pattern over one revolution of the voltage angle: ``(angles, states)`` (rad, -).

    ``states[i]`` holds from ``angles[i]`` to ``angles[i+1]`` (the last to ``2 pi``); ``angles[0] = 0``.
    """
    out = []
    m3 = np.zeros(3)
    for x in range(3):
        if mode == PAT_SIX:
            sh = TWO_PI * x / 3.0
            pts = sorted({(0.5 * math.pi + sh) % TWO_PI, (1.5 * math.pi + sh) % TWO_PI})
            ang = np.array([0.0, *pts])
            st = np.sign(np.cos(ang + 1e-9 - sh))
        else:
            ang, st = [], []
            w = math.pi / P
            for j in range(2 * P):
                e, before = _sync_edge(j, P, U, half_udc, method, x, m3)
                ang += [j * w, e]
                st += [before, -before]
            ang, st = np.array(ang), np.array(st)
        out.append((ang, st))
    return out


def voltage_harmonics(mode: int, P: int, U: float, half_udc: float, method: int, n_max: int) -> dict[int, complex]:
    """Space-vector Fourier coefficients ``c_n`` (V), ``u(phi) = sum c_n e^{j n phi}``, ``|n| <= n_max``.

    Exact integrals of the piecewise-constant legs: ``c_n = (1/2 pi) int u(phi) e^{-j n phi} dphi``; the vector
    of the legs is their amplitude-invariant Clarke transform (the zero sequence drops out).
    """
    legs = leg_edges(mode, P, U, half_udc, method)
    coef = {}
    a = np.exp(2j * math.pi / 3.0)
    for n in range(-n_max, n_max + 1):
        c = 0j
        for x, (ang, st) in enumerate(legs):
            hi = np.append(ang[1:], TWO_PI)
            if n == 0:
                integral = np.sum(st * (hi - ang))
            else:
                integral = np.sum(st * (np.exp(-1j * n * hi) - np.exp(-1j * n * ang)) / (-1j * n))
            c += (2.0 / 3.0) * half_udc * a**x * integral / TWO_PI
        coef[n] = c
    return coef


def motor_admittance(pm: np.ndarray, Omega: float, omega_el: float) -> tuple[complex, complex]:
    """Stator current and flux per volt of a voltage vector at angular frequency ``Omega`` (rad/s, signed) in the
    stator frame, rotor at electrical speed ``omega_el = p omega_m`` (rad/s): ``(I/U, Psi_1/U)``.

    From Eq. 1-8 in steady state: ``j Omega psi_1 = u - R_1 i_1``, ``j (Omega - omega_el) psi_2 = -R_2 i_2``.
    """
    R1, R2, L1, L2, Lh = pm[0], pm[1], pm[2], pm[3], pm[4]
    ws = Omega - omega_el
    k2 = -1j * ws * Lh / (R2 + 1j * ws * L2)  # i_2 = k2 i_1
    z = R1 + 1j * Omega * (L1 + Lh * k2)
    i1 = 1.0 / z
    return i1, (L1 + Lh * k2) * i1


def steady_lines(pm: np.ndarray, coef: dict[int, complex], omega1: float, omega_el: float):
    """Closed-form steady state of the motor at constant speed under the periodic voltage ``coef``.

    Returns ``(I, T)``: ``I[n]`` the stator current vector's coefficient (A) at ``n f1``; ``T[m]`` the amplitude of
    the torque line at ``m f1`` (N·m, m >= 1) and ``T[0]`` the mean, from ``M = 3/2 p Im(conj(psi_1) i_1)`` with
    every pair of harmonics (the machine is linear at constant speed; the torque is bilinear).
    """
    I, Psi = {}, {}
    for n, c in coef.items():
        if abs(c) == 0.0 or n == 0:
            continue
        yi, yp = motor_admittance(pm, n * omega1, omega_el)
        I[n], Psi[n] = c * yi, c * yp
    Z: dict[int, complex] = {}
    for n, psi in Psi.items():
        for n2, i2 in I.items():
            Z[n2 - n] = Z.get(n2 - n, 0j) + np.conj(psi) * i2
    pp = pm[5]
    T = {0: 1.5 * pp * float(np.imag(Z.get(0, 0j)))}
    for m in range(1, max(Z) + 1):
        T[m] = 1.5 * pp * abs(Z.get(m, 0j) - np.conj(Z.get(-m, 0j)))
    return I, T


def pattern_voltage(mode: int, P: int, U: float, half_udc: float, method: int, phi: np.ndarray) -> np.ndarray:
    """Voltage vector (V) of the pattern at the angles ``phi`` (rad), from the leg states (for tests and plots)."""
    legs = leg_edges(mode, P, U, half_udc, method)
    s = []
    for ang, st in legs:
        k = np.searchsorted(ang, np.mod(phi, TWO_PI), side="right") - 1
        s.append(st[k])
    ua = half_udc * (2.0 / 3.0) * (s[0] - 0.5 * (s[1] + s[2]))
    ub = half_udc * (s[1] - s[2]) / math.sqrt(3.0)
    return ua + 1j * ub
