"""Packed rows of the electrical excitations of each drive (pulse patterns, DC link, sensors).

Two float rows per drive, carried in the control bundle: ``xp`` (D, N_XP) the parameters and ``xs`` (D, N_XS) the
state. A row of zeros means every excitation is off: the kernel then takes exactly today's paths (asynchronous
carrier, ideal DC link with the inverter's optional fixed ripple, ideal sensors). The blocks:

- pulse patterns (:mod:`raildrive.models.pulse_patterns`): ``XP_PAT_N`` stages (0: off), the hysteresis, then per
  stage ``[mode, pulses, f1_max]`` from ``XP_PAT_STAGE0``;
- DC link (:mod:`raildrive.models.dclink`): ``XP_DC_ON`` and the filter, supply and damping values;
- sensors (:mod:`raildrive.control.sensors`): ``XP_SE_ON``, offsets, gains, noise, ADC, encoder.
"""

from __future__ import annotations

MAX_STAGES = 8

# ---- parameters (xp)
XP_PAT_N = 0  # number of schedule stages (0: carrier PWM only, today's modulator)
XP_PAT_HYST = 1  # relative hysteresis of the stage thresholds (-)
XP_PAT_STAGE0 = 2  # stage s at XP_PAT_STAGE0 + 3 s: mode (PAT_*), pulses P, f1_max (Hz; inf for the last)
_P = XP_PAT_STAGE0 + 3 * MAX_STAGES
(XP_DC_ON, XP_DC_L, XP_DC_R, XP_DC_C, XP_DC_U0, XP_DC_SYS, XP_DC_RIP_A1, XP_DC_RIP_W1, XP_DC_RIP_A2,
 XP_DC_RIP_W2, XP_DC_LINK, XP_DC_NSHARE, XP_DC_FF, XP_DC_QC_KP, XP_DC_QC_TI, XP_DC_QC_W, XP_DC_SPARE) = range(
    _P, _P + 17)
_S = _P + 17
(XP_SE_ON, XP_SE_OFF_A, XP_SE_OFF_B, XP_SE_GAIN_A, XP_SE_GAIN_B, XP_SE_NOISE, XP_SE_LSB, XP_SE_IMAX,
 XP_SE_SEED, XP_SE_ENC_N, XP_SE_ENC_TW) = range(_S, _S + 11)
N_XP = _S + 11

# ---- state (xs)
(XS_PAT_STAGE, XS_PAT_PEND, XS_PHI_NEXT, XS_M_NEXT, XS_W_NEXT, XS_MODE_NEXT, XS_PHI_CUR, XS_M_CUR, XS_W_CUR,
 XS_MODE_CUR, XS_DC_I, XS_DC_U, XS_DC_T, XS_DC_E, XS_DC_P, XS_DC_TE, XS_SE_K, XS_ENC_COUNT, XS_ENC_T, XS_ENC_W,
 XS_ENC_THETA0) = range(21)
N_XS = 21
# XS_DC_I: i_L (DC) or the 4QC integrator x (AC); XS_DC_U: u_C; XS_DC_T: the link's time (in the row of the link's
# first drive); per drive XS_DC_E its DC energy integral at its last sample, XS_DC_TE that sample's time and
# XS_DC_P its mean DC power over the interval before it (W)


def pack_excitations(drives, scenario, pd, theta0=None, omega0=None):
    """The parameter and state rows ``(xp, xs)`` (D, N_XP), (D, N_XS) of the drives' electrical excitations.

    Zeros for a drive without any: its inverter runs the carrier, its DC link is ideal, its sensors exact.
    """
    import math

    import numpy as np

    from ..control.sensors import pack_sensors
    from .dclink import pack_dclink
    from .pulse_patterns import initial_stage, pack_schedule

    D = len(drives)
    xp = np.zeros((D, N_XP))
    xs = np.zeros((D, N_XS))
    for d, p in enumerate(drives):
        pack_schedule(p.inverter, xp[d])
        if scenario.mode == "bench":
            f1 = scenario.bench.frequency
        else:
            f1 = p.motor.pole_pairs * scenario.initial_speed * p.drivetrain.gear_ratio / (
                2.0 * math.pi * p.vehicle.wheel_radius)
        if p.inverter.pulse_schedule:
            s = initial_stage(p.inverter, f1)
            xs[d, XS_PAT_STAGE] = s
            xs[d, XS_MODE_NEXT] = s
            xs[d, XS_MODE_CUR] = s
        link = p.dclink
        if link is not None:
            n = {"drive": 1, "bogie": 2, "locomotive": D}[link.sharing] if D > 1 else 1
            first = (d // n) * n
            pack_dclink(link, xp[d], xs[d], first, min(n, D - first))
        if p.sensors.current is not None or p.sensors.speed is not None:
            pack_sensors(p.sensors, scenario.solver.seed + 7919 * d, xp[d], xs[d],
                         0.0 if theta0 is None else float(theta0[d]), 0.0 if omega0 is None else float(omega0[d]))
    return xp, xs
