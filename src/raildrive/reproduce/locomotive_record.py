"""The records of ``raildrive reproduce locomotive`` (read by :mod:`raildrive.plotting.locomotive` and
:mod:`raildrive.report.locomotive`; filled by :mod:`raildrive.reproduce.locomotive`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..io.jsonsafe import json_safe
from ..parameters import DriveParams
from .adhesion_signals import OscillationSignals

AXLES = (1, 2, 3, 4)

#: The study's Sect. 3.3 / Fig. 22 (text).
STUDY = {
    "oscillation_start_s": 15.5,
    "oscillation_end_s": 17.75,
    "reaction_advance_s": 0.2,
    "amplitude_ratio": 0.2,
}

FIGURES = {
    "fig22": "fig22-locomotive.png",
    "overview": "run-overview.png",
    "all_axles": "all-axles-slip.png",
    "sweep": "sweep.png",
}


# -- one axle of a locomotive run as a single-drive record ----------------------------------------------------------


class AxleView:
    """One axle of a locomotive :class:`~raildrive.simulation.result.Result`, named as a single drive's record.

    ``view["twist_axle"]`` is ``result["twist_axle_<axle>"]``, so the single wheelset's analysis
    (:mod:`raildrive.reproduce.adhesion_signals`) reads one axle of the locomotive unchanged.
    """

    def __init__(self, result: Any, axle: int) -> None:
        self.result = result
        self.axle = int(axle)
        md = result.metadata
        i = self.axle - 1
        self.metadata = {
            "antislip_first_detection_s": (md.get("antislip_first_detection_per_axle_s") or [None] * 4)[i],
            "detector_first_detection_s": (md.get("detector_first_detection_per_axle_s") or [None] * 4)[i],
        }

    def _name(self, name: str) -> str:
        return f"{name}_{self.axle}"

    def __getitem__(self, name: str) -> np.ndarray:
        return self.result[self._name(name)]

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self._name(name) in self.result

    def time_of(self, name: str, *, fast: bool = False) -> np.ndarray:
        return self.result.time_of(self._name(name), fast=fast)



# -- records ------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RouteCase:
    """The curve and friction zone a run is measured against.

    Attributes
    ----------
    route : str
        Shipped route name or file.
    radius, cant : float
        Radius (m) and cant (m) of the route's first curve.
    speed : float
        Running speed (m/s), :func:`line_speed`.
    zone_start : float
        Start of the first friction zone (m along the route).
    route_start : float
        Position of axle 1 at t = 0 (m).
    condition, rail : str
        The zone's condition and rail(s).
    """

    route: str
    radius: float
    cant: float
    speed: float
    zone_start: float
    route_start: float
    condition: str
    rail: str

    def to_json(self) -> dict[str, Any]:
        return {
            "radius_m": self.radius,
            "cant_m": self.cant,
            "speed_kmh": self.speed * 3.6,
            "route": self.route,
            "friction_condition": self.condition,
            "friction_rail": self.rail,
            "zone_start_m": self.zone_start,
            "route_start_m": self.route_start,
        }


@dataclass(eq=False)
class ProtectionRun:
    """One run (standard, or improved) and what is measured on it (``values`` holds the JSON's keys).

    ``focus`` is the oscillating axle; ``signals`` its oscillation channels; times are run times (s) unless
    named ``..._after_event``.
    """

    name: str
    result: Any
    params: DriveParams
    case: RouteCase
    focus: int
    t_event: float
    signals: OscillationSignals
    values: dict[str, Any]
    axles: list[dict[str, Any]]
    cuts: dict[int, list[float]] = field(default_factory=dict)
    #: per axle, the figure's channels: ``t`` (control instants), ``twist_hp`` (rad), ``iq_hp`` (A), ``t_c``
    #: and ``envelope`` (the detector's own ``i_1q`` envelope, A), ``t_out``, ``M_lim``, ``M_e`` (N·m)
    panels: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return dict(self.values)


@dataclass(eq=False)
class Comparison:
    """Standard and improved protection on one route case."""

    case: RouteCase
    standard: ProtectionRun
    improved: ProtectionRun
    trailing_mass: float = math.nan

    @property
    def reaction_advance_s(self) -> float | None:
        a, b = self.standard.values["reaction_time_s"], self.improved.values["reaction_time_s"]
        return None if a is None or b is None else a - b

    @property
    def amplitude_ratio(self) -> float:
        a, b = self.standard.values["peak_axle_torsion_rad"], self.improved.values["peak_axle_torsion_rad"]
        return b / a if a > 0 else math.nan


@dataclass(eq=False)
class LocomotiveReproduction:
    """Everything ``raildrive reproduce locomotive`` measured; :meth:`to_json` is ``summary.json``."""

    comparison: Comparison
    heavy: Comparison
    all_axles: dict[str, Any]
    sweep: dict[str, Any] | None
    out_dir: Path
    report: Path
    figures: list[Path]
    timing: dict[str, float]
    quick: bool
    command: str

    def to_json(self) -> dict[str, Any]:
        c = self.comparison
        return json_safe({
            "case": c.case.to_json(),
            "standard": c.standard.to_json(),
            "improved": c.improved.to_json(),
            "reaction_advance_s": c.reaction_advance_s,
            "amplitude_ratio": c.amplitude_ratio,
            "axles": c.standard.axles,
            "axles_improved": c.improved.axles,
            "trailing_mass_t": c.trailing_mass / 1e3,
            "heavier_train": {
                "trailing_mass_t": self.heavy.trailing_mass / 1e3,
                "standard": self.heavy.standard.to_json(),
                "improved": self.heavy.improved.to_json(),
                "reaction_advance_s": self.heavy.reaction_advance_s,
                "amplitude_ratio": self.heavy.amplitude_ratio,
                "axles": self.heavy.standard.axles,
            },
            "study": STUDY,
            "all_axles": {k: v for k, v in self.all_axles.items() if not k.startswith("_")},
            "sweep": self.sweep,
            "quick": self.quick,
            "timing_s": self.timing,
        })


