"""Quasi-static single-mode estimate of the resonant torque when an excitation line sweeps past a mode.

The motor torque ``M_e`` acts on the rotor. In modal coordinates (mass-normalised shapes ``phi_j``
on the motor side) a line of amplitude ``M`` at angular frequency ``omega`` drives mode ``j`` with
``phi_j[R]·M``; the torque of spring ``s`` (on its own side, twist ``(B phi_j)_s``) is then

    T_s = |k_s (B phi_j)_s phi_j[R]| · M / |omega_j² - omega² + 2 i zeta_j omega_j omega|

When the line sweeps slowly (the sweep rate ``d omega/dt`` far below ``(zeta_j omega_j)²``) the
oscillation follows this steady-state amplitude, so its largest value over a run is the maximum of
``T_s`` along the line's path: at the crossing ``omega = omega_j`` if there is one, else at the closest
approach. ``M`` along the path comes from measured line magnitudes (constant-speed runs, linear in
speed between them). Only mode ``j`` is kept: the other modes are far from the line.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis.campbell import ExcitationLine, supply_frequency
from ..analysis.modal import modal_analysis
from ..models.drivetrain import chain_matrices
from ..parameters import DriveParams

__all__ = ["QuasiStaticPeak", "modal_gain", "quasi_static_peak", "transmission_error_response"]


def modal_gain(params: DriveParams, spring: str, mode: int) -> tuple[float, float, float]:
    """``(|k_s (B phi)_s phi[R]|, f_j, zeta_j)`` of mode ``mode`` (1 = rigid rotation) for spring ``spring``.

    The gain (s⁻²) turns a rotor torque amplitude into the spring's torque amplitude once divided by
    ``|omega_j² - omega² + 2i zeta omega_j omega|`` (s⁻²).
    """
    m = modal_analysis(params, side="motor")
    mats = chain_matrices(params.drivetrain, "motor")
    j = mode - 1
    phi = m.phi[:, j]
    s = mats.spring_names.index(spring)
    r = mats.mass_names.index(params.drivetrain.rotor)
    gain = abs(mats.k[s] * float(mats.B[s] @ phi) * phi[r])
    return float(gain), float(m.frequency_hz[j]), float(m.damping_ratio[j])


@dataclass(frozen=True)
class QuasiStaticPeak:
    """Largest steady-state amplitude along the line's path.

    Attributes
    ----------
    amplitude : float
        Spring torque amplitude (N·m).
    speed : float
        Where it occurs (m/s).
    line_hz : float
        Line frequency there (Hz).
    eigenfrequency_hz, zeta : float
        Of the mode.
    excitation : float
        Line magnitude in the motor torque there (N·m).
    sweep_ratio : float
        ``(d omega/dt) / (zeta omega_j)²`` at the closest approach for ``acceleration`` (-); the estimate
        holds for values well below 1. NaN without an acceleration.
    """

    amplitude: float
    speed: float
    line_hz: float
    eigenfrequency_hz: float
    zeta: float
    excitation: float
    sweep_ratio: float


def quasi_static_peak(
    params: DriveParams,
    spring: str,
    mode: int,
    line: ExcitationLine,
    speeds: Sequence[float],
    magnitudes: Sequence[float],
    speed_range: tuple[float, float],
    acceleration: float | None = None,
    n: int = 20001,
) -> QuasiStaticPeak:
    """Single-mode estimate of the largest resonant torque of ``spring`` in a slow sweep.

    Parameters
    ----------
    params : DriveParams
    spring : str
        e.g. ``"k_R"``.
    mode : int
        Mode number (1 = rigid rotation).
    line : ExcitationLine
    speeds, magnitudes : sequence of float
        Line magnitude in the motor torque (N·m) at these speeds (m/s), interpolated linearly.
    speed_range : (float, float)
        The speeds the run passes (m/s).
    acceleration : float, optional
        Vehicle acceleration at the closest approach (m/s²), for :attr:`QuasiStaticPeak.sweep_ratio`.
    n : int
        Points of the speed grid.
    """
    gain, f_j, zeta = modal_gain(params, spring, mode)
    v = np.linspace(float(speed_range[0]), float(speed_range[1]), int(n))
    f1 = np.asarray(supply_frequency(params, v), dtype=float)
    f_line = np.asarray(line.frequency(f1, params.inverter.f_carrier), dtype=float)
    w = 2.0 * math.pi * f_line
    wj = 2.0 * math.pi * f_j
    order = np.argsort(np.asarray(speeds, dtype=float))
    M = np.interp(v, np.asarray(speeds, dtype=float)[order], np.asarray(magnitudes, dtype=float)[order])
    T = gain * M / np.abs(wj**2 - w**2 + 2j * zeta * wj * w)
    k = int(np.argmax(T))
    sweep = math.nan
    if acceleration is not None:
        dfdv = np.gradient(f_line, v)[k]
        sweep = abs(2.0 * math.pi * dfdv * acceleration) / (zeta * wj) ** 2
    return QuasiStaticPeak(float(T[k]), float(v[k]), float(f_line[k]), f_j, zeta, float(M[k]), float(sweep))


def transmission_error_response(
    params: DriveParams,
    frequency_hz: float,
    amplitude: float,
    springs: Sequence[str] | None = None,
) -> dict[str, complex]:
    """Steady-state spring torques (N·m, complex amplitudes) for a transmission error ``amplitude cos(omega t)``.

    The error ``e`` (m, along the line of action) acts inside the mesh spring: its torque is
    ``k (delta - s e) + c (delta' - s e')`` with ``s = 1/r_b1`` on the motor side (``1/(i r_b1)`` on the
    wheelset side), so the chain ``M phi'' + C phi' + K phi = b (k + i omega c) s e`` with ``b`` the mesh's
    row of ``B`` (docs/theory/gear_mesh.md). The response is summed over every mode of the chain's
    matrices, here by solving ``(K - omega² M + i omega C) Phi = b (k + i omega c) s E`` directly (the same
    linear model as the modal analysis, without its truncation to one mode).

    Parameters
    ----------
    params : DriveParams
        With ``drivetrain.gear_mesh`` (base radius, mesh spring).
    frequency_hz : float
        Excitation frequency (Hz), e.g. the mesh frequency ``z1 f_pinion``.
    amplitude : float
        Transmission-error amplitude (m).
    springs : sequence of str, optional
        Springs to report; default all. The mesh's own torque includes the error.

    Returns
    -------
    dict of str -> complex
        Torque amplitude of each spring on its own side (N·m); ``abs`` is the amplitude.

    Notes
    -----
    The wheel–rail contact is left out: its linearised dampers act at the wheels, whose motion at mesh
    frequencies (hundreds of Hz) is two orders below the pinion's.
    """
    chain = params.drivetrain
    gm = chain.gear_mesh
    if gm is None:
        raise ValueError("the parameter set gives no gear_mesh")
    mats = chain_matrices(chain)  # physical coordinates, as the kernel
    r = mats.spring_names.index(gm.spring)
    side = chain.spring_side(chain.springs[gm.spring])
    s = (1.0 if side == "motor" else 1.0 / chain.gear_ratio) / gm.base_radius_pinion
    w = 2.0 * math.pi * float(frequency_hz)
    z_mesh = mats.k[r] + 1j * w * mats.c[r]
    A = mats.K - w * w * mats.M + 1j * w * mats.C
    # the chain is free-free: A is regular for w > 0
    phi = np.linalg.solve(A, mats.B[r] * z_mesh * s * float(amplitude))
    out: dict[str, complex] = {}
    for q, name in enumerate(mats.spring_names):
        if springs is not None and name not in springs:
            continue
        tw = complex(mats.B[q] @ phi)
        if q == r:
            tw -= s * float(amplitude)
        out[name] = complex((mats.k[q] + 1j * w * mats.c[q]) * tw)
    return out
