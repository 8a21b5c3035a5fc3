"""The resonance study over the whole speed range (0 -> the vehicle's maximum speed), for the resonance report.

The study's acceleration ends at 86 km/h, so its stiffness study answers for 0-86 km/h only. This module
computes, from the parameters of the run:

- the Campbell diagram over 0 -> ``vehicle.max_speed`` with every line family (inverter, harmonics, gear
  mesh): where each line crosses the resonant mode, and every crossing of the gear-mesh lines;
- for each stiffness ratio of the study, where the exciting line crosses the mode over the whole range
  (e.g. at 85 % of k_R, f_PWM - 3f1 crosses f5 above 86 km/h instead of being removed);
- what the stiffness design tool (:func:`raildrive.design.design_stiffness`) recommends for k_R over the
  whole range, against the study's range, with the lines' magnitudes from constant-speed runs (the study's
  five speeds plus :data:`WHOLE_RANGE_SPEEDS_KMH` up to the maximum speed).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..analysis.campbell import STUDY_SPEED_MAX, CampbellResult, ExcitationLine, campbell_diagram
from ..design.excitation import HarmonicPoint, default_lines, harmonic_magnitudes
from ..design.resonance import crossing_speeds
from ..design.stiffness import StiffnessDesign, design_lines, design_stiffness
from ..parameters import DriveParams
from ..units import kmh_to_ms

__all__ = ["WHOLE_RANGE_SPEEDS_KMH", "WholeRange", "whole_range"]

#: constant-speed runs above the study's 86 km/h for the line magnitudes of the whole-range design (km/h)
WHOLE_RANGE_SPEEDS_KMH = (120.0, 160.0, 200.0)


@dataclass
class WholeRange:
    """Whole-range findings of a resonance reproduction.

    Attributes
    ----------
    speed_max : float
        The vehicle's maximum speed (m/s).
    campbell : CampbellResult
        0 -> ``speed_max``, every line family.
    mode : int
    line : ExcitationLine
        The line that excites the run's resonance.
    crossings_kmh : dict of float -> list of float
        Stiffness ratio -> speeds where ``line`` crosses eigenfrequency ``mode`` over 0 -> ``speed_max``.
    crossings_study_kmh : dict of float -> list of float
        The same over the study's 0-86 km/h.
    design_whole, design_study : StiffnessDesign or None
        The design tool's result for k_R over 0 -> ``speed_max`` and over 0-86 km/h (same lines, same
        excitation data).
    harmonics : list of HarmonicPoint
        The constant-speed runs above 86 km/h (the study's five are the reproduction's own).
    """

    speed_max: float
    campbell: CampbellResult
    mode: int
    line: ExcitationLine
    crossings_kmh: dict[float, list[float]]
    crossings_study_kmh: dict[float, list[float]]
    design_whole: StiffnessDesign | None
    design_study: StiffnessDesign | None
    harmonics: list[HarmonicPoint] = field(default_factory=list)

    def mode_crossings(self) -> list[Any]:
        """Every crossing of the resonant mode over the whole range (Campbell resonances, in speed order)."""
        return [r for r in self.campbell.resonances if r.mode == self.mode]

    def mesh_crossings(self) -> list[Any]:
        """Every crossing of a gear-mesh line with an eigenfrequency over the whole range."""
        return [r for r in self.campbell.resonances if r.line.kind == "mesh"]

    def first_beyond_study(self, ratio: float) -> float | None:
        """The first crossing (km/h) of the exciting line with the mode above 86 km/h at a ratio, or None."""
        beyond = [v for v in self.crossings_kmh.get(ratio, []) if v > STUDY_SPEED_MAX * 3.6 + 1e-9]
        return min(beyond) if beyond else None

    def to_json(self) -> dict[str, Any]:
        """The ``whole_range`` object of ``summary.json``."""

        def design(d: StiffnessDesign | None) -> dict[str, Any] | None:
            if d is None:
                return None
            k = d.to_dict()
            return {key: k[key] for key in ("speed_range_kmh", "recommended", "suggested_ratio",
                                            "allowed_intervals") if key in k}

        return {
            "speed_max_kmh": self.speed_max * 3.6,
            "line": self.line.label,
            "mode": self.mode,
            "crossings_kmh": {str(q): v for q, v in self.crossings_kmh.items()},
            "crossings_study_kmh": {str(q): v for q, v in self.crossings_study_kmh.items()},
            "mode_crossings": [
                {"speed_kmh": r.speed * 3.6, "line": r.line.label, "kind": r.line.kind,
                 "frequency_hz": r.frequency_hz}
                for r in self.mode_crossings()
            ],
            "mesh_crossings": [
                {"speed_kmh": r.speed * 3.6, "line": r.line.label, "mode": r.mode, "frequency_hz": r.frequency_hz,
                 "element": r.element}
                for r in self.mesh_crossings()
            ],
            "design_whole_range": design(self.design_whole),
            "design_study_range": design(self.design_study),
        }


def whole_range(
    params: DriveParams,
    line: ExcitationLine,
    ratios: Sequence[float],
    study_harmonics: Sequence[HarmonicPoint],
    mode: int = 5,
    *,
    duration: float = 2.0,
    start: float = 0.5,
    runs: bool = True,
) -> WholeRange:
    """Compute the whole-range findings (see the module docstring).

    Parameters
    ----------
    params : DriveParams
    line : ExcitationLine
        The line that excites the run's resonance (the study: f_PWM - 3f1).
    ratios : sequence of float
        Stiffness ratios of k_R of the study.
    study_harmonics : sequence of HarmonicPoint
        The reproduction's constant-speed runs (lines of :func:`default_lines`).
    mode : int
    duration, start : float
        Of the extra constant-speed runs (s).
    runs : bool
        False: no extra runs and no design (the Campbell findings only).
    """
    v_max = params.vehicle.max_speed
    campbell = campbell_diagram(params)
    crossings = crossing_speeds(params, "k_R", ratios, line, mode, speed_max=v_max)
    crossings_study = crossing_speeds(params, "k_R", ratios, line, mode, speed_max=min(STUDY_SPEED_MAX, v_max))
    extra: list[HarmonicPoint] = []
    d_whole = d_study = None
    if runs:
        speeds = [kmh_to_ms(v) for v in WHOLE_RANGE_SPEEDS_KMH if kmh_to_ms(v) <= v_max * (1 + 1e-9)]
        extra = harmonic_magnitudes(params, speeds, default_lines(), channels=("M_e",), duration=duration,
                                    start=start)
        measured = {ln.label for ln in default_lines()}
        lines = [ln for ln in design_lines() if ln.label in measured]
        excitation = [*study_harmonics, *extra]
        d_whole = design_stiffness(params, "k_R", speed_range=(0.0, v_max), lines=lines, excitation=excitation)
        d_study = design_stiffness(params, "k_R", speed_range=(0.0, min(STUDY_SPEED_MAX, v_max)), lines=lines,
                                   excitation=excitation)
    return WholeRange(v_max, campbell, mode, line, crossings, crossings_study, d_whole, d_study, extra)
