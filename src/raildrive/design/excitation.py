"""Excitation lines measured in constant-speed runs: magnitude of each line in torques and currents.

At a constant vehicle speed the supply frequency ``f1`` is steady, so every excitation line
``|m f_PWM + n f1|`` sits at a known frequency. :func:`harmonic_magnitudes` runs the
``constant-speed`` scenario at each speed and fits all lines of a channel jointly by least squares
(:func:`raildrive.analysis.spectra.line_magnitude`, exact for tones at the given frequencies; the
joint fit keeps a strong line, e.g. ``2f_PWM``, from leaking into its neighbours' estimates).
``f1`` is the mean of the recorded ``f_1`` channel over the record.

Channels on the fast time base (``M_e``, ``i_1alpha`` at 200 kHz by default) are fitted there, so
that PWM content far above the output rate does not alias into the lines; the mechanical torques
(``torque_k_R``) are band-limited by the chain and are fitted at the output rate.

This is the study's Figure 14 (harmonic magnitudes against speed) and the excitation model of the
stiffness design (:mod:`raildrive.design.stiffness`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..analysis.campbell import ExcitationLine, excitation_lines
from ..analysis.spectra import Spectrum, amplitude_spectrum, line_magnitude
from ..errors import InputError
from ..parameters import DriveParams

__all__ = [
    "FIGURE14_LINES",
    "FIGURE14_SPEEDS_KMH",
    "HarmonicPoint",
    "default_lines",
    "harmonic_magnitudes",
]

FIGURE14_SPEEDS_KMH = (10.0, 25.0, 52.0, 75.0, 86.0)
"""The speeds of the study's Figure 14 (km/h)."""

FIGURE14_LINES = (
    "3f1",
    "6f1",
    "f_PWM-3f1",
    "f_PWM+3f1",
    "f_PWM-9f1",
    "2f_PWM",
    "2f_PWM-6f1",
    "f_PWM-2f1",
    "f_PWM+2f1",
)
"""The lines of Figure 14 and of its table in the report (labels of :func:`default_lines`): the study's 3f1,
the six-pulse 6f1, the machine's strongest torque lines and, for contrast, the current sidebands f_PWM ± 2f1."""

FAST_CHANNELS = ("M_e", "i_1alpha", "i_1beta", "u_1alpha", "u_1beta")


def default_lines() -> list[ExcitationLine]:
    """Harmonics 3f1, 6f1, 12f1; the torque lines of carrier multiples 1-3 (two sideband orders each);
    the current sidebands of the study's Eq. 18/19 for m = 1, 2 (two orders each)."""
    return (
        excitation_lines(kinds=("harmonic",), harmonics=(3, 6, 12))
        + excitation_lines(kinds=("pwm-torque",), carrier_multiples=(1, 2, 3), torque_sidebands=2)
        + excitation_lines(kinds=("pwm-current",), carrier_multiples=(1, 2), current_sidebands=2)
    )


@dataclass(frozen=True)
class HarmonicPoint:
    """Line magnitudes at one constant speed.

    Attributes
    ----------
    speed : float
        Vehicle speed (m/s).
    f1_hz : float
        Mean supply frequency over the record (Hz).
    lines : tuple of ExcitationLine
    frequency_hz : ndarray, shape (n_lines,)
        Line frequencies at ``f1_hz`` (Hz).
    magnitude : dict of str -> ndarray
        Channel -> amplitude of each line (the channel's unit); NaN above 0.45 times its sampling rate.
    units : dict of str -> str
    spectra : dict of str -> Spectrum
        Amplitude spectra (Hann window) of the channels asked for, up to ``spectrum_f_max``.
    """

    speed: float
    f1_hz: float
    lines: tuple[ExcitationLine, ...]
    frequency_hz: np.ndarray
    magnitude: dict[str, np.ndarray]
    units: dict[str, str]
    spectra: dict[str, Spectrum] = field(default_factory=dict)

    def of(self, label: str, channel: str) -> float:
        """Magnitude of the line ``label`` in ``channel``."""
        for j, ln in enumerate(self.lines):
            if ln.label == label:
                return float(self.magnitude[channel][j])
        raise KeyError(f"no line {label!r}")


def _fit(x: np.ndarray, fs: float, freqs: np.ndarray, resolution: float) -> np.ndarray:
    """Joint least-squares amplitudes; lines closer than ``resolution`` (Hz) share one fitted tone."""
    out = np.full(freqs.size, math.nan)
    usable = np.flatnonzero((freqs > 0.0) & (freqs < 0.45 * fs))
    if usable.size == 0:
        return out
    order = usable[np.argsort(freqs[usable])]
    groups: list[list[int]] = []
    for j in order:
        if groups and freqs[j] - freqs[groups[-1][0]] < resolution:
            groups[-1].append(int(j))
        else:
            groups.append([int(j)])
    centres = np.array([np.mean(freqs[g]) for g in groups])
    amp = np.atleast_1d(line_magnitude(x, fs, centres))
    for g, a in zip(groups, amp):
        out[g] = a
    return out


def harmonic_magnitudes(
    params: DriveParams,
    speeds: Sequence[float],
    lines: Sequence[ExcitationLine] | None = None,
    channels: Sequence[str] = ("torque_k_R", "M_e", "i_1alpha"),
    *,
    duration: float = 2.0,
    start: float = 0.5,
    scenario: str = "constant-speed",
    spectra: Sequence[str] = (),
    spectrum_f_max: float = 2500.0,
    progress: Callable[[int, int], None] | None = None,
) -> list[HarmonicPoint]:
    """Magnitudes of the excitation lines at constant speeds, from simulation.

    Parameters
    ----------
    params : DriveParams
        The parameter set (carrier frequency, machine, chain).
    speeds : sequence of float
        Vehicle speeds (m/s), > 0.
    lines : sequence of ExcitationLine, optional
        Default :func:`default_lines`.
    channels : sequence of str
        Channels to analyse; ``M_e``, ``i_1alpha``... are taken from the fast (full-rate) record.
    duration, start : float
        Simulated time and start of the analysed record (s): the record is ``duration - start`` long
        (1.5 s by default: 0.67 Hz resolution, lines ``f1`` apart are well separated from 1 Hz on).
    scenario : str
        The constant-speed scenario (name or file); its speed, duration and outputs are overridden.
    spectra : sequence of str
        Channels (among ``channels``) whose amplitude spectrum is kept, up to ``spectrum_f_max`` (Hz).
    progress : callable, optional
        Called with ``(done, total)`` after each speed.

    Returns
    -------
    list of HarmonicPoint
        In the order of ``speeds``.
    """
    from ..scenarios import load_scenario
    from ..simulation import simulate

    if not 0.0 <= start < duration:
        raise InputError(f"start ({start} s) must lie in [0, duration = {duration} s)", key="start")
    lines = tuple(default_lines() if lines is None else lines)
    fast_wanted = any(c in FAST_CHANNELS for c in channels)
    record = duration - start
    out: list[HarmonicPoint] = []
    for i, v in enumerate(speeds):
        if not (math.isfinite(v) and v > 0.0):
            raise InputError(f"speeds must be > 0 m/s, got {v!r}", key="speeds")
        sc = load_scenario(
            scenario,
            {
                "initial_speed": float(v),
                "duration": float(duration),
                "outputs.start": float(start),
                "outputs.fast": fast_wanted,
            },
        )
        result = simulate(params, sc)
        f1 = float(np.mean(np.asarray(result["f_1"], dtype=float)))
        freqs = np.array([float(ln.frequency(f1, params.inverter.f_carrier)) for ln in lines])
        mags: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        kept: dict[str, Spectrum] = {}
        for ch in channels:
            if ch in FAST_CHANNELS and fast_wanted:
                x, t = result.fast(ch), result.time_fast
            else:
                x, t = result[ch], result.time_of(ch)
            fs = (t.size - 1) / (t[-1] - t[0])
            mags[ch] = _fit(np.asarray(x, dtype=float), fs, freqs, 0.5 / record)
            units[ch] = result.unit(ch)
            if ch in spectra:
                spec = amplitude_spectrum(np.asarray(x, dtype=float), fs, window="hann", unit=units[ch])
                keep = spec.f <= spectrum_f_max
                kept[ch] = Spectrum(spec.f[keep], spec.value[keep], spec.unit, spec.kind, spec.window_gain)
        out.append(HarmonicPoint(float(v), f1, lines, freqs, mags, units, kept))
        if progress is not None:
            progress(i + 1, len(speeds))
    return out
