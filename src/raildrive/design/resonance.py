"""The resonance of one run and what causes it: window, FFT, exciting line, Campbell crossings, estimate.

:func:`analyse_resonance` finds the resonance of a channel near one eigenfrequency
(:func:`raildrive.design.metrics.mode_response`) and names the excitation line that sat at the peak
frequency at that moment (:func:`raildrive.analysis.resonance.identify_line`), with every line
evaluated from the run's own recorded supply frequency ``f_1`` (mean over ±50 ms).
:func:`crossing_speeds` and :func:`quasi_static_estimates` give, for a set of stiffness ratios of
one spring, the Campbell crossings of the mode with that line and the single-mode quasi-static
estimate of the resonant torque (:func:`raildrive.design.forced.quasi_static_peak`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis.campbell import (
    ExcitationLine,
    FamilyLine,
    LineFamily,
    campbell_diagram,
    default_families,
    excitation_lines,
    family_lines,
)
from ..analysis.resonance import ResonanceWindow, identify_line
from ..errors import RunError
from ..parameters import DriveParams, with_overrides
from .excitation import HarmonicPoint
from .forced import QuasiStaticPeak, quasi_static_peak
from .metrics import mode_response

__all__ = ["RunResonance", "analyse_resonance", "crossing_speeds", "quasi_static_estimates"]


@dataclass
class RunResonance:
    """The resonance of a run near one eigenfrequency and the line that excites it.

    Attributes
    ----------
    eigenfrequency_hz : float
    window : ResonanceWindow
        Window (found from the band RMS) and its amplitude spectrum.
    envelope : float
        Largest band amplitude (unit of the channel).
    time_s, speed : float
        Time (s) and vehicle speed (m/s) of the peak.
    f1_hz : float
        Recorded supply frequency then (Hz).
    line : ExcitationLine or FamilyLine
        The line nearest to the FFT peak at that moment (an inverter line or a line of a family, e.g. the
        gear mesh's ``f_z``).
    line_frequency_hz : float
    nearest_current : (ExcitationLine, float)
        The nearest current sideband (the study's Eq. 18/19) and its frequency then (Hz).
    t_end, v_end, omega_R_end : float
        End of the run: time (s), speed (m/s), rotor speed (rad/s; NaN without ``omega_R``).
    """

    eigenfrequency_hz: float
    window: ResonanceWindow
    envelope: float
    time_s: float
    speed: float
    f1_hz: float
    line: ExcitationLine | FamilyLine
    line_frequency_hz: float
    nearest_current: tuple[ExcitationLine, float]
    t_end: float
    v_end: float
    omega_R_end: float


def _f1_at(result: Any, t: float, half: float = 0.05) -> float:
    tt = np.asarray(result.time_of("f_1"))
    sel = (tt >= t - half) & (tt <= t + half)
    f1 = np.asarray(result["f_1"], dtype=float)
    return float(np.mean(f1[sel])) if np.any(sel) else float(np.interp(t, tt, f1))


def analyse_resonance(
    params: DriveParams,
    result: Any,
    channel: str = "torque_k_R",
    mode: int = 5,
    lines: Sequence[ExcitationLine | FamilyLine] | None = None,
    families: Sequence[LineFamily] | None = None,
) -> RunResonance:
    """Resonance window, FFT and exciting line of a run (channels ``channel``, ``f_1``, ``v``).

    Parameters
    ----------
    params : DriveParams
        The parameters of the run (carrier frequency).
    result : Result
        The run; its metadata must hold the resolved parameters (``parameters_toml``).
    channel : str
    mode : int
        Mode number (1 = rigid rotation).
    lines : sequence of ExcitationLine or FamilyLine, optional
        Candidates; default every line of :func:`raildrive.analysis.campbell.excitation_lines`.
    families : sequence of LineFamily, optional
        Further candidates: every line of these families (default those of
        :data:`raildrive.analysis.campbell.FAMILIES`, e.g. the gear mesh), evaluated at the run's
        recorded vehicle speed.

    Raises
    ------
    RunError
        If the band of the mode holds nothing above its background.
    """
    resp = mode_response(result, channel, mode)
    if resp.window is None:
        raise RunError(f"the run shows no content of '{channel}' in the band of eigenfrequency {mode}")
    win = resp.window
    lines = list(excitation_lines() if lines is None else lines)
    for fam in default_families().values() if families is None else families:
        lines += family_lines(params, fam, np.zeros(1))[0]
    f_c = params.inverter.f_carrier
    tv = np.asarray(result.time_of("v"))
    vv = np.asarray(result["v"], dtype=float)

    def line_at(ln: ExcitationLine | FamilyLine) -> Callable[[float], float]:
        if isinstance(ln, ExcitationLine):
            return lambda t: float(ln.frequency(_f1_at(result, t), f_c))
        return lambda t: float(ln.frequency_at(params, float(np.interp(t, tv, vv)))[0])

    match = identify_line(win.f_peak, win.t_peak, [(ln.label, line_at(ln)) for ln in lines])
    line = next(ln for ln in lines if ln.label == match.label)
    f1 = _f1_at(result, win.t_peak)
    current = [ln for ln in lines if ln.kind == "pwm-current"] or excitation_lines(["pwm-current"])
    near = min(current, key=lambda ln: abs(float(ln.frequency(f1, f_c)) - win.f_peak))
    v = np.asarray(result["v"], dtype=float)
    return RunResonance(
        eigenfrequency_hz=resp.eigenfrequency_hz,
        window=win,
        envelope=resp.envelope,
        time_s=win.t_peak,
        speed=resp.speed,
        f1_hz=f1,
        line=line,
        line_frequency_hz=line_at(line)(win.t_peak),
        nearest_current=(near, float(near.frequency(f1, f_c))),
        t_end=float(result.time[-1]),
        v_end=float(v[-1]),
        omega_R_end=float(np.asarray(result["omega_R"])[-1]) if "omega_R" in result else math.nan,
    )


def crossing_speeds(
    params: DriveParams,
    spring: str,
    ratios: Sequence[float],
    line: ExcitationLine,
    mode: int = 5,
    speed_max: float = 86.0 / 3.6,
) -> dict[float, list[float]]:
    """Campbell crossings (km/h) of eigenfrequency ``mode`` with ``line``, 0..``speed_max``, per stiffness ratio
    (default 0..86 km/h, the study's run; pass ``params.vehicle.max_speed`` for the whole range)."""
    path = f"drivetrain.springs.{spring}.stiffness"
    k0 = params.drivetrain.springs[spring].stiffness
    out: dict[float, list[float]] = {}
    for q in ratios:
        cd = campbell_diagram(with_overrides(params, {path: q * k0}), speed_max=speed_max, lines=[line], n_speeds=2)
        out[q] = [r.speed * 3.6 for r in cd.resonances if r.mode == mode]
    return out


def quasi_static_estimates(
    params: DriveParams,
    spring: str,
    ratios: Sequence[float],
    resonance: RunResonance,
    result: Any,
    harmonics: Sequence[HarmonicPoint],
    v_start: float,
    mode: int = 5,
) -> dict[float, QuasiStaticPeak]:
    """Single-mode quasi-static estimate of the largest torque of ``spring`` near ``mode`` per stiffness ratio.

    The line is the one identified in ``resonance``; its magnitude in the motor torque is that of the
    constant-speed runs ``harmonics``; the speed range is ``v_start`` to the end of the run, and the
    acceleration at the resonance (for the sweep-rate check) is that of ``result``.
    """
    path = f"drivetrain.springs.{spring}.stiffness"
    k0 = params.drivetrain.springs[spring].stiffness
    speeds = [pt.speed for pt in harmonics]
    mags = [pt.of(resonance.line.label, "M_e") for pt in harmonics]
    t = np.asarray(result.time_of("v"))
    acc = float(np.interp(resonance.time_s, t, np.gradient(np.asarray(result["v"], dtype=float), t)))
    return {
        q: quasi_static_peak(
            with_overrides(params, {path: q * k0}),
            spring,
            mode,
            resonance.line,
            speeds,
            mags,
            (v_start, resonance.v_end),
            acceleration=acc,
        )
        for q in ratios
    }
