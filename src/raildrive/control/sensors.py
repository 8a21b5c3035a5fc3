"""The measurement chain of a drive: phase-current sensors with their ADC, and the rotor's pulse counter.

Currents: the two sensed phases ``i_a = i_alpha``, ``i_b = -i_alpha/2 + sqrt(3)/2 i_beta`` are measured as
``(1 + g_x) i_x + o_x + sigma n_k`` (n_k standard normal, counter-based: :mod:`raildrive.control.noise`), quantised
``LSB round(i/LSB)`` with ``LSB = 2 I_fs/2^bits`` and clipped to ``+-I_fs``; ``i_c = -i_a - i_b``; the controller
receives ``i_alpha = i_a``, ``i_beta = (i_a + 2 i_b)/sqrt(3)``.

Speed: the rotor angle ``theta`` gives the edge count ``floor(theta N_e / 2 pi)``; every ``T_w`` the speed is
``2 pi (count - count_prev) / (N_e (t - t_prev))`` (M-method), held until the next window.

Closed forms (rotor-flux orientation, ideal current loop): an offset vector
``dI = (2/sqrt 3) sqrt(o_a² + o_a o_b + o_b²)`` is a stationary error, i.e. a dq ripple at f1, so the torque has a
line at f1 of ``dT/T = dI / i_q``; a gain mismatch is a negative-sequence error ``|g_a - g_b| |i_s| / sqrt 3``,
a torque line at 2 f1 of ``dT/T = |g_a - g_b| |i_s| / (sqrt 3 i_q)`` (``docs/theory/sensors.md``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import loop_njit
from ..models.excitations import (
    XP_SE_ENC_N,
    XP_SE_ENC_TW,
    XP_SE_GAIN_A,
    XP_SE_GAIN_B,
    XP_SE_IMAX,
    XP_SE_LSB,
    XP_SE_NOISE,
    XP_SE_OFF_A,
    XP_SE_OFF_B,
    XP_SE_ON,
    XP_SE_SEED,
    XS_ENC_COUNT,
    XS_ENC_T,
    XS_ENC_W,
    XS_SE_K,
)
from .noise import standard_normal

SQRT3 = math.sqrt(3.0)


@loop_njit(inline="always")
def _adc(i, lsb, i_max):
    if lsb > 0.0:
        i = lsb * math.floor(i / lsb + 0.5)
    return min(i_max, max(-i_max, i))


@loop_njit
def measure_currents(xp, xs, i1a, i1b):
    """The controller's current vector (A) from the true one (A) through the sensors and the ADC."""
    ia = i1a
    ib = -0.5 * i1a + 0.5 * SQRT3 * i1b
    ma = (1.0 + xp[XP_SE_GAIN_A]) * ia + xp[XP_SE_OFF_A]
    mb = (1.0 + xp[XP_SE_GAIN_B]) * ib + xp[XP_SE_OFF_B]
    if xp[XP_SE_NOISE] > 0.0:
        k = int(xs[XS_SE_K])
        seed = int(xp[XP_SE_SEED])
        ma += xp[XP_SE_NOISE] * standard_normal(seed, 2 * k)
        mb += xp[XP_SE_NOISE] * standard_normal(seed, 2 * k + 1)
        xs[XS_SE_K] = k + 1
    i_max = xp[XP_SE_IMAX] if xp[XP_SE_IMAX] > 0.0 else math.inf
    ma = _adc(ma, xp[XP_SE_LSB], i_max)
    mb = _adc(mb, xp[XP_SE_LSB], i_max)
    return ma, (ma + 2.0 * mb) / SQRT3


@loop_njit
def measure_speed(xp, xs, t, theta):
    """The controller's rotor speed (rad/s): the pulse counter's value of the last closed window."""
    n_e = xp[XP_SE_ENC_N]
    count = math.floor(theta * n_e / (2.0 * math.pi))
    dt = t - xs[XS_ENC_T]
    if dt >= xp[XP_SE_ENC_TW] - 1e-9:
        xs[XS_ENC_W] = 2.0 * math.pi * (count - xs[XS_ENC_COUNT]) / (n_e * dt)
        xs[XS_ENC_COUNT] = count
        xs[XS_ENC_T] = t
    return xs[XS_ENC_W]


def pack_sensors(sensors, run_seed: int, xp: np.ndarray, xs: np.ndarray, theta0: float, omega0: float) -> None:
    """Write the drive's sensors into its rows (nothing for exact sensors)."""
    c = sensors.current
    if c is not None:
        xp[XP_SE_ON] = 1.0
        xp[XP_SE_OFF_A], xp[XP_SE_OFF_B] = c.offset_a, c.offset_b
        xp[XP_SE_GAIN_A], xp[XP_SE_GAIN_B] = c.gain_a, c.gain_b
        xp[XP_SE_NOISE] = c.noise_rms
        xp[XP_SE_LSB] = 2.0 * c.full_scale / 2**c.adc_bits if c.adc_bits is not None else 0.0
        xp[XP_SE_IMAX] = c.full_scale
        xp[XP_SE_SEED] = c.seed + run_seed
    s = sensors.speed
    if s is not None:
        xp[XP_SE_ENC_N] = s.teeth * s.edges_per_tooth
        xp[XP_SE_ENC_TW] = s.sampling_period
        xs[XS_ENC_COUNT] = math.floor(theta0 * xp[XP_SE_ENC_N] / (2.0 * math.pi))
        xs[XS_ENC_T] = 0.0
        xs[XS_ENC_W] = omega0


def offset_torque_line(offset_a: float, offset_b: float, i_q: float, torque: float) -> float:
    """Torque line at f1 (N·m) of current-sensor offsets (A) at the torque ``torque`` with ``i_q`` (A)."""
    dI = 2.0 / SQRT3 * math.sqrt(offset_a**2 + offset_a * offset_b + offset_b**2)
    return abs(torque) * dI / abs(i_q)


def gain_torque_line(gain_a: float, gain_b: float, i_s: float, i_q: float, torque: float) -> float:
    """Torque line at 2 f1 (N·m) of a gain mismatch of the two sensors at the current amplitude ``i_s`` (A)."""
    return abs(torque) * abs(gain_a - gain_b) * i_s / (SQRT3 * abs(i_q))


def speed_quantum(teeth: int, edges: int, T_w: float) -> float:
    """The pulse counter's speed resolution (rad/s at the rotor): ``2 pi / (N_e T_w)``."""
    return 2.0 * math.pi / (teeth * edges * T_w)
