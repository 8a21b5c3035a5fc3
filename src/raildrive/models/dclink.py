"""The DC link as a state: line filter (3 kV DC) or four-quadrant converter (AC) into the DC-link capacitor.

3 kV DC, series ``L``, ``R`` from the rectifier's voltage ``u_s(t)`` into ``C``, the inverter a current sink::

    L di_L/dt = u_s(t) - R i_L - u_C,   C du_C/dt = i_L - i_inv,
    u_s = U_0 (1 + a_1 cos(w_1 t) + a_2 cos(w_2 t)),   a_n = 2 s/(n² - 1) at n = p, 2p of the grid (p pulses)

AC (15 kV 16.7 Hz, 25 kV 50 Hz), the 4QC at unity power factor draws ``p(t) = P (1 - cos 2 omega_L t)`` from the
line, i.e. feeds ``C`` with ``i_s = i_m (1 - cos 2 omega_L t)``; its voltage controller sets
``i_m = i_inv + K_p (U_0 - u_C) + x``, ``dx/dt = K_i (U_0 - u_C)``: the inverter's mean current fed forward and a
PI with ``K_p = 2 zeta omega_c C``, ``K_i = omega_c² C`` (zeta = 0.7, omega_c = 2 pi qc_bandwidth: a slow loop, so
that it hardly reacts to the 2 f_L ripple)::

    C du_C/dt = i_s - i_inv

The kernel advances a link at each control sample of a drive on it, from the link's last time to the sample, with
the inverters' mean current over their last interval (each drive's DC power from its energy integral, over
``u_C``) held constant: RK4 in sub-steps no longer than 1/40 of the shortest period of the supply's ripple. The
inverter then uses ``u_C`` at the sample for its interval (sample-and-hold at twice the carrier frequency).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import loop_njit
from .excitations import (
    XP_DC_C,
    XP_DC_L,
    XP_DC_LINK,
    XP_DC_ON,
    XP_DC_QC_KP,
    XP_DC_QC_TI,
    XP_DC_QC_W,
    XP_DC_R,
    XP_DC_RIP_A1,
    XP_DC_RIP_A2,
    XP_DC_RIP_W1,
    XP_DC_RIP_W2,
    XP_DC_SYS,
    XP_DC_U0,
    XS_DC_E,
    XS_DC_I,
    XS_DC_P,
    XS_DC_T,
    XS_DC_TE,
    XS_DC_U,
)

SYS_DC, SYS_AC = 0, 1


@loop_njit(inline="always")
def _rates(t, i_l, u_c, i_inv, xp):
    """``(di_L/dt or dx/dt, du_C/dt)`` of the link at ``t``."""
    if xp[XP_DC_SYS] == SYS_DC:
        u_s = xp[XP_DC_U0] * (1.0 + xp[XP_DC_RIP_A1] * math.cos(xp[XP_DC_RIP_W1] * t)
                              + xp[XP_DC_RIP_A2] * math.cos(xp[XP_DC_RIP_W2] * t))
        return (u_s - xp[XP_DC_R] * i_l - u_c) / xp[XP_DC_L], (i_l - i_inv) / xp[XP_DC_C]
    e = xp[XP_DC_U0] - u_c
    i_m = i_inv + xp[XP_DC_QC_KP] * e + i_l  # the load's mean current fed forward, plus the PI
    i_s = i_m * (1.0 - math.cos(xp[XP_DC_QC_W] * t))
    return xp[XP_DC_QC_TI] * e, (i_s - i_inv) / xp[XP_DC_C]


@loop_njit
def dclink_advance(xp, xs, t1, i_inv):
    """Advance the link held in ``xs`` (its ``XS_DC_*``) from ``xs[XS_DC_T]`` to ``t1`` (s) with the inverters'
    current ``i_inv`` (A) constant; returns ``u_C`` (V) at ``t1``."""
    t0 = xs[XS_DC_T]
    if t1 <= t0:
        return xs[XS_DC_U]
    w_max = max(xp[XP_DC_QC_W], 1.0 / math.sqrt(xp[XP_DC_L] * xp[XP_DC_C]))
    if xp[XP_DC_RIP_A1] > 0.0:  # the rectifier's harmonics set the sub-step only when present
        w_max = max(w_max, xp[XP_DC_RIP_W1])
    if xp[XP_DC_RIP_A2] > 0.0:
        w_max = max(w_max, xp[XP_DC_RIP_W2])
    n = max(1, math.ceil((t1 - t0) * w_max / (2.0 * math.pi / 40.0)))
    h = (t1 - t0) / n
    a = xs[XS_DC_I]
    u = xs[XS_DC_U]
    for k in range(n):
        t = t0 + k * h
        a1, u1 = _rates(t, a, u, i_inv, xp)
        a2, u2 = _rates(t + 0.5 * h, a + 0.5 * h * a1, u + 0.5 * h * u1, i_inv, xp)
        a3, u3 = _rates(t + 0.5 * h, a + 0.5 * h * a2, u + 0.5 * h * u2, i_inv, xp)
        a4, u4 = _rates(t + h, a + h * a3, u + h * u3, i_inv, xp)
        a += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        u += h / 6.0 * (u1 + 2.0 * u2 + 2.0 * u3 + u4)
    xs[XS_DC_I] = a
    xs[XS_DC_U] = u
    xs[XS_DC_T] = t1
    return u


@loop_njit
def dclink_sample(d, t_k, e_dc, xp_all, xs_all, udc_all):
    """Drive ``d``'s control sample at ``t_k`` on its DC link: its mean DC power since its last sample (from its
    energy integral ``e_dc``, J), the link advanced to ``t_k`` with every drive's on it; returns ``u_C`` (V), which
    the drive's inverter holds over its coming interval (``udc_all[d]``)."""
    xs = xs_all[d]
    dt = t_k - xs[XS_DC_TE]
    if dt > 0.0:
        xs[XS_DC_P] = (e_dc - xs[XS_DC_E]) / dt
    xs[XS_DC_E] = e_dc
    xs[XS_DC_TE] = t_k
    link = int(xp_all[d, XP_DC_LINK])
    p_sum = 0.0
    for q in range(xp_all.shape[0]):
        if xp_all[q, XP_DC_ON] > 0.0 and int(xp_all[q, XP_DC_LINK]) == link:
            p_sum += xs_all[q, XS_DC_P]
    u = dclink_advance(xp_all[link], xs_all[link], t_k, p_sum / xs_all[link, XS_DC_U])
    udc_all[d] = u
    return u


def rectifier_harmonics(pulses: int, scale: float) -> tuple[tuple[int, float], tuple[int, float]]:
    """The two lowest harmonics of an ideal ``pulses``-pulse rectifier: ``((n, U_n/U_d0), (2n, U_2n/U_d0))``."""
    return ((pulses, scale * 2.0 / (pulses**2 - 1)), (2 * pulses, scale * 2.0 / ((2 * pulses) ** 2 - 1)))


def pack_dclink(link, xp: np.ndarray, xs: np.ndarray, first: int, n_share: int) -> None:
    """Write the link's parameters into a drive's row ``xp``; the link's state lives in drive ``first``'s ``xs``."""
    from .excitations import XP_DC_FF, XP_DC_NSHARE

    xp[XP_DC_ON] = 1.0
    xp[XP_DC_LINK] = first
    xp[XP_DC_NSHARE] = n_share
    xp[XP_DC_FF] = 1.0 if link.feedforward else 0.0
    xp[XP_DC_U0] = link.U_supply
    xp[XP_DC_L] = link.L
    xp[XP_DC_R] = link.R
    xp[XP_DC_C] = link.C
    if link.system == "dc-3kV":
        xp[XP_DC_SYS] = SYS_DC
        (n1, a1), (n2, a2) = rectifier_harmonics(link.rectifier_pulses, link.ripple_scale)
        xp[XP_DC_RIP_A1], xp[XP_DC_RIP_W1] = a1, 2.0 * math.pi * n1 * link.grid_frequency
        xp[XP_DC_RIP_A2], xp[XP_DC_RIP_W2] = a2, 2.0 * math.pi * n2 * link.grid_frequency
    else:
        xp[XP_DC_SYS] = SYS_AC
        wc = 2.0 * math.pi * link.qc_bandwidth
        xp[XP_DC_QC_KP] = 2.0 * 0.7 * wc * link.C
        xp[XP_DC_QC_TI] = wc * wc * link.C  # K_i
        xp[XP_DC_QC_W] = 2.0 * 2.0 * math.pi * link.line_frequency
    xs[XS_DC_U] = link.U_supply
    xs[XS_DC_I] = 0.0
    xs[XS_DC_T] = 0.0


# ---- closed forms ----------------------------------------------------------------------------------------------


def step_response(L: float, R: float, C: float, dI: float, t: np.ndarray) -> np.ndarray:
    """``u_C(t) - U_0`` (V) of the series RLC filter after a step ``dI`` (A) of a constant-current load at t = 0."""
    alpha = R / (2.0 * L)
    wd = math.sqrt(1.0 / (L * C) - alpha * alpha)
    A = R * dI
    B = (-dI / C + alpha * A) / wd
    return -R * dI + np.exp(-alpha * t) * (A * np.cos(wd * t) + B * np.sin(wd * t))


def cpl_growth_rate(L: float, R: float, C: float, P: float, U: float) -> float:
    """Real part (1/s) of the filter's poles with a constant-power load ``P`` at ``U`` (negative resistance
    ``R_0 = U²/P``): ``L C s² + (R C - L/R_0) s + (1 - R/R_0) = 0``; positive: unstable (R < L/(C R_0))."""
    R0 = U * U / P
    return float(np.max(np.roots([L * C, R * C - L / R0, 1.0 - R / R0]).real))


def qc_ripple(P: float, omega_L: float, C: float, U: float) -> float:
    """Amplitude (V) of the DC-link ripple at 2 omega_L from the 4QC without a 2f filter: ``P/(2 omega_L C U)``."""
    return P / (2.0 * omega_L * C * U)


def ripple_torque_line(pm: np.ndarray, U1: float, omega1: float, omega_el: float, eps: float, Omega: float) -> float:
    """Amplitude (N·m) of the torque line at ``Omega`` of a machine fed ``u = U1 e^{j omega1 t} (1 + eps cos Omega t)``
    (a DC-link ripple ``eps`` without feed-forward) at constant speed ``omega_el`` (electrical, rad/s).

    The voltage has the fundamental and the sidebands ``eps U1/2`` at ``omega1 +- Omega``; the machine is linear at
    constant speed, so each drives its own current and flux (:func:`raildrive.models.pulse_patterns.motor_admittance`)
    and the torque ``3/2 p Im(conj(psi_1) i_1)`` holds at ``Omega`` the products of the fundamental with each
    sideband.
    """
    from .pulse_patterns import motor_admittance

    comp = {omega1: U1, omega1 + Omega: 0.5 * eps * U1, omega1 - Omega: 0.5 * eps * U1}
    I, F = {}, {}
    for w, c in comp.items():
        yi, yp = motor_admittance(pm, w, omega_el)
        I[w], F[w] = c * yi, c * yp
    z_plus = np.conj(F[omega1]) * I[omega1 + Omega] + np.conj(F[omega1 - Omega]) * I[omega1]
    z_minus = np.conj(F[omega1 + Omega]) * I[omega1] + np.conj(F[omega1]) * I[omega1 - Omega]
    return float(1.5 * pm[5] * abs(z_plus - np.conj(z_minus)))


def cpl_step_response(L: float, R: float, C: float, U0: float, P0: float, P1: float, t: np.ndarray) -> np.ndarray:
    """``u_C(t)`` (V) of the line filter fed from ``U0`` after the inverter's power steps from ``P0`` to ``P1`` (W)
    at t = 0: the filter with the constant-power load linearised about the new equilibrium (conductance
    ``-P1/u_f²``), from the old equilibrium: ``x(t) = x_f + e^{A t}(x_0 - x_f)``."""
    def equilibrium(P):
        u = 0.5 * (U0 + math.sqrt(U0 * U0 - 4.0 * R * P))
        return np.array([P / u, u])

    x0, xf = equilibrium(P0), equilibrium(P1)
    G = P1 / xf[1] ** 2
    A = np.array([[-R / L, -1.0 / L], [1.0 / C, G / C]])
    lam, V = np.linalg.eig(A)
    c = np.linalg.solve(V, x0 - xf)
    x = (V[None, :, :] * (c * np.exp(np.outer(t, lam)))[:, None, :]).sum(axis=2).real
    return xf[1] + x[:, 1]
