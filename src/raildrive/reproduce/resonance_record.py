"""What ``raildrive reproduce resonance`` computed: the record the figures, the report and the JSON are drawn from.

A leaf module: it imports only the analysis and design types it holds, so that
:mod:`raildrive.plotting.resonance` and :mod:`raildrive.report.resonance` can read the record without importing
the reproduction (:mod:`raildrive.reproduce.resonance`, which runs the simulations and calls both).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..analysis.campbell import CampbellResult
from ..design.excitation import HarmonicPoint
from ..design.resonance import RunResonance
from ..errors import RunError
from ..parameters import DriveParams

__all__ = ["CHANNEL", "MODE", "STUDY", "ResonanceReproduction", "StiffnessCase"]

#: The mode of the study's section 3.1 (rigid rotation = 1) and the channel its resonance is read in.
MODE = 5
CHANNEL = "torque_k_R"

#: What the study reports in section 3.1, for the "study vs raildrive" table (Hz, s, km/h, rad/s, -).
STUDY = {
    "eigenfrequency_5_hz": 568.0,  # "close to" the resonance's 568 Hz
    "resonance_hz": 568.0,  # FFT peak of the resonance window (Figure 13)
    "excitation_hz": 570.0,  # "a sideband of f_PWM at 570 Hz" (Eq. 18)
    "resonance_time_s": 27.0,  # "around 27 s" in the 0 -> 86 km/h run
    "top_speed_kmh": 86.0,
    "omega_R_top": 165.0,  # rad/s at 86 km/h
    "eigenfrequency_5_at_85_hz": 560.0,  # "under 560 Hz" at 85 % of k_tR
    "dominant_harmonic": "3f1",  # Figure 14
}


@dataclass(frozen=True)
class StiffnessCase:
    """One case of the stiffness study.

    Attributes
    ----------
    ratio : float
        k_R over its nominal value (-).
    stiffness : float
        k_R (N·m/rad).
    eigenfrequency_5_hz, eigenfrequency_7_hz : float
    fft_magnitude : float
        FFT peak of the resonance window near f5 (N·m).
    fft_frequency_hz : float
    envelope : float
        Largest amplitude of the pinion torque in the band f5 (1 ± 5 %) (N·m).
    time_s, speed : float
        When the band power peaks (s) and the speed then (m/s).
    result_file : Path or None
        The case's compact result (v, f_1, omega_R, torque_k_R).
    extra : dict
        Other factors of the case (damping sweep).
    """

    ratio: float
    stiffness: float
    eigenfrequency_5_hz: float
    eigenfrequency_7_hz: float
    fft_magnitude: float
    fft_frequency_hz: float
    envelope: float
    time_s: float
    speed: float
    result_file: Path | None
    extra: dict[str, float] = field(default_factory=dict)


@dataclass
class ResonanceReproduction:
    """Everything ``reproduce resonance`` computed (the figures and the report are drawn from it).

    Besides the runs' results it holds what the report says about the parameters used: ``shipped_set``, the
    name of the shipped parameter set these parameters equal (None when ``--params``/``--set`` changed them:
    the calibration of the shipped set then does not apply), ``zeta_5`` (the modal damping ratio of mode
    ``MODE`` of the free chain, -) and ``trailing_mass`` (the acceleration's trailing load per driven
    wheelset, kg).
    """

    params: DriveParams
    quick: bool
    out_dir: Path
    campbell: CampbellResult
    stiffness: list[StiffnessCase]
    nominal: RunResonance
    nominal_result: Any
    harmonics: list[HarmonicPoint]
    damping: list[StiffnessCase]
    damping_zeta5: dict[tuple[float, float], float]
    crossings_kmh: dict[float, list[float]] = field(default_factory=dict)
    quasi_static: dict[float, Any] = field(default_factory=dict)
    sweeps: dict[str, dict[str, Any]] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    report: Path | None = None
    command: str = ""
    shipped_set: str | None = None
    zeta_5: float = float("nan")
    trailing_mass: float = float("nan")
    whole_range: Any = None  # raildrive.reproduce.resonance_range.WholeRange

    def case(self, ratio: float) -> StiffnessCase | None:
        """The stiffness case of a ratio (None if not simulated)."""
        for c in self.stiffness:
            if abs(c.ratio - ratio) < 1e-9:
                return c
        return None

    @property
    def reference(self) -> StiffnessCase:
        """The nominal case (ratio 1)."""
        c = self.case(1.0)
        if c is None:  # pragma: no cover - the study always has it
            raise RunError("the stiffness study has no nominal case")
        return c

    def criteria(self) -> dict[str, Any]:
        """The study's claims as checks, per measure (``fft``: FFT magnitude of the resonance window, the
        study's measure; ``envelope``: the largest amplitude): at most half the nominal value at 85 % and at
        every ratio >= 120 %, and falling monotonically with the stiffness above nominal."""
        ref = self.reference
        out: dict[str, Any] = {}
        for measure, attr in (("fft", "fft_magnitude"), ("envelope", "envelope")):
            r0 = getattr(ref, attr)
            rel = {c.ratio: getattr(c, attr) / r0 for c in self.stiffness}
            low = rel.get(0.85)
            high = {r: v for r, v in rel.items() if r >= 1.2 - 1e-9}
            out[measure] = {
                "relative": rel,
                "half_at_85": None if low is None else bool(low <= 0.5),
                "half_at_120_and_above": bool(high) and all(v <= 0.5 for v in high.values()),
                "falls_with_stiffness_above_nominal": all(
                    rel[a] >= rel[b]
                    for a, b in zip(sorted(r for r in rel if r >= 1.0), sorted(r for r in rel if r >= 1.0)[1:])
                ),
            }
        return out

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` object."""
        nom = self.nominal
        ref = self.reference
        out: dict[str, Any] = {
            "resonance": {
                "frequency_hz": nom.window.f_peak,
                "time_s": nom.time_s,
                "speed_kmh": nom.speed * 3.6,
                "line": nom.line.label,
                "magnitude_nm": nom.window.magnitude,
                "line_kind": nom.line.kind,
                "line_frequency_hz": nom.line_frequency_hz,
                "f1_hz": nom.f1_hz,
                "envelope_nm": nom.envelope,
                "window_s": [nom.window.t_start, nom.window.t_end],
                "eigenfrequency_5_hz": nom.eigenfrequency_hz,
            },
            "harmonics_vs_speed": [
                {
                    "speed_kmh": pt.speed * 3.6,
                    "f1_hz": pt.f1_hz,
                    "lines": [
                        {
                            "label": ln.label,
                            "kind": ln.kind,
                            "frequency_hz": float(pt.frequency_hz[j]),
                            "magnitude_nm": float(pt.magnitude[CHANNEL][j]),
                            "motor_torque_nm": float(pt.magnitude["M_e"][j]),
                            "current_a": float(pt.magnitude["i_1alpha"][j]),
                        }
                        for j, ln in enumerate(pt.lines)
                    ],
                }
                for pt in self.harmonics
            ],
            "stiffness_study": [
                {
                    "ratio": c.ratio,
                    "eigenfrequency_5_hz": c.eigenfrequency_5_hz,
                    "magnitude_nm": c.fft_magnitude,
                    "stiffness_nm_per_rad": c.stiffness,
                    "eigenfrequency_7_hz": c.eigenfrequency_7_hz,
                    "frequency_hz": c.fft_frequency_hz,
                    "envelope_nm": c.envelope,
                    "time_s": c.time_s,
                    "speed_kmh": c.speed * 3.6,
                    "relative_magnitude": c.fft_magnitude / ref.fft_magnitude,
                    "relative_envelope": c.envelope / ref.envelope,
                    "quasi_static_nm": self.quasi_static[c.ratio].amplitude if c.ratio in self.quasi_static else None,
                    "campbell_crossings_kmh": self.crossings_kmh.get(c.ratio, []),
                }
                for c in self.stiffness
            ],
            "criteria": self.criteria(),
            "damping_sensitivity": [
                {
                    "ratio": c.ratio,
                    "zeta_k_G2C2": c.extra["zeta_k_G2C2"],
                    "zeta_k_mesh": c.extra["zeta_k_mesh"],
                    "zeta_5": c.extra["zeta_5"],
                    "magnitude_nm": c.fft_magnitude,
                    "envelope_nm": c.envelope,
                }
                for c in self.damping
            ],
            "whole_range": None if self.whole_range is None else self.whole_range.to_json(),
            "quick": self.quick,
            "out_dir": str(self.out_dir),
            "report": str(self.report) if self.report else None,
            "figures": [str(p) for p in self.figures],
            "sweeps": self.sweeps,
            "timing_s": self.timing,
        }
        return out
