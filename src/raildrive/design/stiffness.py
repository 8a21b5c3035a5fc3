"""Stiffness design of one spring of the chain: keep every eigenfrequency clear of the excitation lines.

For a spring ``element`` (``k_R``, ``k_mesh``, ``k_A``...) the stiffness is scanned as a ratio of its
nominal value. At each ratio the undamped eigenfrequencies ``f_j`` (modes 2..N) are computed, and the
ratio is *allowed* if no excitation line comes within ``margin·f_j`` of any ``f_j`` over the
operating speed range:

    min over v in the line's active speeds of |f_line(v) - f_j| >= margin · f_j   for every j, line

Lines are ``|m f_PWM + n f1(v)|`` with ``f1(v)`` from :func:`raildrive.analysis.campbell.supply_frequency`
(slip at the operating torque). A line is *active* at a speed if its magnitude in the motor torque
``M_e`` there is at least ``min_excitation`` (N·m); the magnitudes come from constant-speed
simulations (:func:`raildrive.design.excitation.harmonic_magnitudes`), linearly interpolated between
the simulated speeds. ``min_excitation = 0`` (or no excitation data) makes every line active over the
whole range, which is the strict reading and usually leaves nothing allowed: a weak line such as
``f_PWM - 9f1`` sweeps through most of the spectrum at low speed.

The allowed ratios form intervals; their ends are refined by bisection to 1e-4 in the ratio. The
*recommended* interval is the allowed one nearest to the nominal stiffness (log distance), and the
*suggested* ratio its point nearest to the nominal, moved ``inset`` (relative) into the interval.
:func:`confirm_design` simulates accelerations at the nominal and the suggested stiffness through the
sweep runner and compares the resonant response of the element's torque in every mode band.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.campbell import ExcitationLine, LineApproach, excitation_lines, supply_frequency
from ..analysis.modal import modal_analysis
from ..errors import InputError
from ..parameters import DriveParams, with_overrides
from .excitation import HarmonicPoint
from .metrics import eigenfrequencies

__all__ = [
    "Confirmation",
    "StiffnessDesign",
    "confirm_design",
    "design_lines",
    "design_stiffness",
]


def design_lines() -> list[ExcitationLine]:
    """Default lines of the design: the machine's torque lines of carrier multiples 1-4 (two sideband
    orders each) and the harmonics 6f1 and 12f1."""
    return excitation_lines(
        kinds=("pwm-torque",), carrier_multiples=(1, 2, 3, 4), torque_sidebands=2
    ) + excitation_lines(
        kinds=("harmonic",), harmonics=(6, 12)
    )


@dataclass
class StiffnessDesign:
    """Result of :func:`design_stiffness` (ratios relative to the nominal stiffness).

    Attributes
    ----------
    element : str
    nominal_stiffness : float
        N·m/rad, on the spring's own side.
    margin : float
    speed_range : tuple of float
        m/s.
    min_excitation : float
        N·m.
    lines : list of ExcitationLine
    active : dict of str -> ndarray of bool
        Line label -> active on ``speeds``.
    speeds : ndarray
        Speed grid (m/s).
    ratios : ndarray
        Scanned ratios.
    eigenfrequencies_hz : ndarray, shape (n_ratios, n_modes)
        Modes 2..N.
    allowed : ndarray of bool
    intervals : list of (float, float)
        Allowed ratio intervals, ends refined; an end equal to the scan limit is open.
    recommended : (float, float) or None
    suggested : float or None
    nominal_conflicts : list of LineApproach
        Every line within the margin of an eigenfrequency at the nominal stiffness over its active speeds
        (``crosses`` says whether it passes through the eigenfrequency there).
    scan_range : (float, float)
    """

    element: str
    nominal_stiffness: float
    margin: float
    speed_range: tuple[float, float]
    min_excitation: float
    lines: list[ExcitationLine]
    active: dict[str, np.ndarray]
    speeds: np.ndarray
    ratios: np.ndarray
    eigenfrequencies_hz: np.ndarray
    allowed: np.ndarray
    intervals: list[tuple[float, float]]
    recommended: tuple[float, float] | None
    suggested: float | None
    nominal_conflicts: list[LineApproach]
    scan_range: tuple[float, float]
    confirmation: Confirmation | None = field(default=None)

    def to_dict(self) -> dict[str, Any]:
        """JSON form (speeds in km/h, stiffness in N·m/rad)."""
        k0 = self.nominal_stiffness

        def interval(lo: float, hi: float) -> dict[str, Any]:
            return {
                "ratio": [lo, hi],
                "stiffness_nm_per_rad": [lo * k0, hi * k0],
                "open_low": lo <= self.scan_range[0] * (1 + 1e-9),
                "open_high": hi >= self.scan_range[1] * (1 - 1e-9),
            }

        active_lines = []
        for ln in self.lines:
            mask = self.active[ln.label]
            if mask.any():
                v = self.speeds[mask]
                active_lines.append(
                    {
                        "label": ln.label,
                        "kind": ln.kind,
                        "active_kmh": [float(v.min()) * 3.6, float(v.max()) * 3.6],
                    }
                )
        return {
            "element": self.element,
            "nominal_stiffness_nm_per_rad": k0,
            "margin": self.margin,
            "speed_range_kmh": [self.speed_range[0] * 3.6, self.speed_range[1] * 3.6],
            "min_excitation_nm": self.min_excitation,
            "lines": active_lines,
            "scan_ratio": list(self.scan_range),
            "nominal_allowed": not self.nominal_conflicts,
            "nominal_conflicts": [
                {
                    "mode": c.mode,
                    "eigenfrequency_hz": c.frequency_hz,
                    "line": c.line.label,
                    "closest_hz": c.closest_frequency_hz,
                    "speed_kmh": c.speed * 3.6,
                    "relative_distance": c.relative_distance,
                    "crosses": c.crosses,
                    "element": c.element,
                }
                for c in self.nominal_conflicts
            ],
            "allowed_intervals": [interval(lo, hi) for lo, hi in self.intervals],
            "recommended": None if self.recommended is None else interval(*self.recommended),
            "suggested_ratio": self.suggested,
            "suggested_stiffness_nm_per_rad": None if self.suggested is None else self.suggested * k0,
            "confirmation": None if self.confirmation is None else self.confirmation.to_dict(),
        }

    def to_text(self) -> str:
        """A readable summary."""
        k0 = self.nominal_stiffness
        v0, v1 = self.speed_range
        out = [
            f"Stiffness design of {self.element} (nominal {k0:.4g} N·m/rad): every eigenfrequency at least "
            f"{self.margin:.1%} from every active line, {v0 * 3.6:.0f}-{v1 * 3.6:.0f} km/h"
        ]
        out.append(f"lines active where their torque magnitude is >= {self.min_excitation:g} N·m:")
        for item in self.to_dict()["lines"]:
            out.append(f"  {item['label']:<12} {item['active_kmh'][0]:5.1f}-{item['active_kmh'][1]:5.1f} km/h")
        if self.nominal_conflicts:
            out.append("conflicts at the nominal stiffness:")
            for c in self.nominal_conflicts:
                out.append(
                    f"  mode {c.mode} ({c.frequency_hz:.1f} Hz) and {c.line.label}: {c.closest_frequency_hz:.1f} Hz "
                    f"at {c.speed * 3.6:.1f} km/h ({c.relative_distance:.2%})"
                )
        else:
            out.append("the nominal stiffness has no conflict")
        out.append(f"allowed ratios (scanned {self.scan_range[0]:g}-{self.scan_range[1]:g}):")
        for lo, hi in self.intervals:
            out.append(f"  {lo:.4f} - {hi:.4f}   ({lo * k0:.4g} - {hi * k0:.4g} N·m/rad)")
        if not self.intervals:
            out.append("  none")
        if self.recommended is not None and self.suggested is not None:
            lo, hi = self.recommended
            out.append(
                f"recommended: ratio {lo:.3f}-{hi:.3f}; suggested {self.suggested:.3f} "
                f"({self.suggested * k0:.4g} N·m/rad)"
            )
        if self.confirmation is not None:
            out.append("")
            out.append(self.confirmation.to_text())
        return "\n".join(out)


def _line_frequencies(params: DriveParams, lines: Sequence[ExcitationLine], speeds: np.ndarray) -> np.ndarray:
    f1 = np.asarray(supply_frequency(params, speeds), dtype=float)
    return np.array([ln.frequency(f1, params.inverter.f_carrier) for ln in lines])  # (L, S)


def _active(
    lines: Sequence[ExcitationLine],
    speeds: np.ndarray,
    excitation: Sequence[HarmonicPoint] | None,
    min_excitation: float,
    channel: str,
) -> np.ndarray:
    mask = np.ones((len(lines), speeds.size), dtype=bool)
    if excitation is None or min_excitation <= 0.0:
        return mask
    pts = sorted(excitation, key=lambda p: p.speed)
    v = np.array([p.speed for p in pts])
    for i, ln in enumerate(lines):
        try:
            mag = np.array([p.of(ln.label, channel) for p in pts])
        except KeyError:
            raise InputError(f"the excitation data has no line '{ln.label}'", key="lines") from None
        mag = np.where(np.isfinite(mag), mag, 0.0)
        mask[i] = np.interp(speeds, v, mag) >= min_excitation
    return mask


def _distances(freqs: np.ndarray, line_f: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Smallest relative distance of each mode (R, N) to each line over its active speeds -> (R, N, L)."""
    rel = np.abs(line_f[None, None, :, :] - freqs[:, :, None, None]) / freqs[:, :, None, None]
    rel = np.where(active[None, None, :, :], rel, np.inf)
    return rel.min(axis=3)


def design_stiffness(
    params: DriveParams,
    element: str,
    *,
    margin: float = 0.03,
    speed_range: tuple[float, float] | None = None,
    lines: Sequence[ExcitationLine] | None = None,
    excitation: Sequence[HarmonicPoint] | None = None,
    min_excitation: float | None = None,
    excitation_channel: str = "M_e",
    scan_range: tuple[float, float] = (0.25, 4.0),
    n_ratios: int = 241,
    n_speeds: int = 400,
    inset: float = 0.01,
) -> StiffnessDesign:
    """Recommend the stiffness range of one spring that keeps every eigenfrequency clear of the lines.

    Parameters
    ----------
    params : DriveParams
    element : str
        Name of a spring of ``params.drivetrain.springs``.
    margin : float
        Least relative distance of a line from an eigenfrequency (-), in (0, 0.5).
    speed_range : (float, float), optional
        Operating speeds (m/s); default 0 to the vehicle's maximum speed ``vehicle.max_speed``.
    lines : sequence of ExcitationLine, optional
        Default :func:`design_lines`.
    excitation : sequence of HarmonicPoint, optional
        Measured line magnitudes (see :func:`raildrive.design.excitation.harmonic_magnitudes`) with
        ``excitation_channel`` among their channels; None: every line active everywhere.
    min_excitation : float, optional
        Magnitude (N·m) from which a line counts; default 1 % of ``control.torque_max``.
    scan_range : (float, float)
        Ratios scanned (log-spaced), 0 < low < 1 < high.
    n_ratios, n_speeds : int
        Grid sizes (the interval ends are then refined by bisection).
    inset : float
        The suggested ratio lies this far (relative) inside the recommended interval.

    Returns
    -------
    StiffnessDesign
    """
    springs = params.drivetrain.springs
    if element not in springs:
        raise InputError(f"unknown spring '{element}' (springs: {', '.join(springs)})", key="--element")
    if not 0.0 < margin < 0.5:
        raise InputError(f"margin must lie in (0, 0.5), got {margin!r}", key="--margin")
    if speed_range is None:
        speed_range = (0.0, params.vehicle.max_speed)
    v0, v1 = (float(x) for x in speed_range)
    if not (0.0 <= v0 < v1 and math.isfinite(v1)):
        raise InputError(f"speed range must satisfy 0 <= low < high, got {speed_range!r} m/s", key="--speed-max")
    lo_s, hi_s = (float(x) for x in scan_range)
    if not 0.0 < lo_s < 1.0 < hi_s:
        raise InputError(f"scan range must satisfy 0 < low < 1 < high, got {scan_range!r}", key="scan_range")
    lines = list(design_lines() if lines is None else lines)
    if min_excitation is None:
        min_excitation = 0.01 * params.control.torque_max
    path = f"drivetrain.springs.{element}.stiffness"
    k0 = springs[element].stiffness
    speeds = np.linspace(v0, v1, int(n_speeds))
    line_f = _line_frequencies(params, lines, speeds)
    active = _active(lines, speeds, excitation, float(min_excitation), excitation_channel)

    def modes(r: float) -> np.ndarray:
        return eigenfrequencies(with_overrides(params, {path: r * k0}))[1:]

    def allowed_at(r: float) -> bool:
        return bool(np.all(_distances(modes(r)[None, :], line_f, active) >= margin))

    ratios = np.unique(np.concatenate((np.geomspace(lo_s, hi_s, int(n_ratios)), [1.0])))
    freqs = np.array([modes(r) for r in ratios])
    dist = _distances(freqs, line_f, active)
    allowed = np.all(dist >= margin, axis=(1, 2))

    intervals: list[tuple[float, float]] = []
    j = 0
    while j < ratios.size:
        if not allowed[j]:
            j += 1
            continue
        k = j
        while k + 1 < ratios.size and allowed[k + 1]:
            k += 1
        lo = ratios[j] if j == 0 else _edge(allowed_at, ratios[j - 1], ratios[j])
        hi = ratios[k] if k == ratios.size - 1 else _edge(allowed_at, ratios[k + 1], ratios[k])
        intervals.append((float(lo), float(hi)))
        j = k + 1

    recommended = (
        min(
            intervals,
            key=lambda iv: 0.0 if iv[0] <= 1.0 <= iv[1] else min(abs(math.log(iv[0])), abs(math.log(iv[1]))),
        )
        if intervals
        else None
    )
    suggested = None
    if recommended is not None:
        lo, hi = recommended
        if lo <= 1.0 <= hi:
            suggested = 1.0
        else:
            edge = lo if lo > 1.0 else hi
            width = math.log(hi / lo)
            step = min(math.log1p(inset), 0.5 * width)
            suggested = float(edge * math.exp(step if lo > 1.0 else -step))

    i1 = int(np.flatnonzero(ratios == 1.0)[0])
    dominant = modal_analysis(params).dominant_element
    conflicts = []
    for m in range(freqs.shape[1]):
        for li, ln in enumerate(lines):
            if dist[i1, m, li] < margin:
                gap = line_f[li] - freqs[i1, m]
                rel = np.where(active[li], np.abs(gap) / freqs[i1, m], np.inf)
                s = int(np.argmin(rel))
                both = active[li][:-1] & active[li][1:]  # a sign change between two active speeds
                crosses = bool(np.any(both & (gap[:-1] * gap[1:] <= 0.0)))
                conflicts.append(
                    LineApproach(
                        m + 2,
                        float(freqs[i1, m]),
                        ln,
                        float(line_f[li, s]),
                        float(speeds[s]),
                        float(rel[s]),
                        dominant[m + 1],
                        crosses=crosses,
                    )
                )
    return StiffnessDesign(
        element,
        k0,
        float(margin),
        (v0, v1),
        float(min_excitation),
        lines,
        {ln.label: active[i] for i, ln in enumerate(lines)},
        speeds,
        ratios,
        freqs,
        allowed,
        intervals,
        recommended,
        suggested,
        conflicts,
        (lo_s, hi_s),
    )


def _edge(allowed_at, bad: float, good: float, tol: float = 1e-4) -> float:
    """Bisect between a forbidden and an allowed ratio; returns the allowed side."""
    while abs(good - bad) > tol * good:
        mid = math.sqrt(bad * good)
        if allowed_at(mid):
            good = mid
        else:
            bad = mid
    return good


# -- confirmation by simulation ------------------------------------------------


@dataclass(frozen=True)
class Confirmation:
    """Resonant response of the element's torque with the nominal and the suggested stiffness.

    Attributes
    ----------
    channel : str
    ratios : list of float
        Simulated ratios (the first is the nominal 1.0).
    modes : list of int
    envelope : ndarray, shape (n_ratios, n_modes)
        Largest band amplitude near each eigenfrequency (N·m).
    speed : ndarray, shape (n_ratios, n_modes)
        Speed of that peak (m/s).
    conflict_modes : list of int
        Modes in conflict at the nominal stiffness.
    confirmed : bool
        Every conflicting mode's response at the suggested ratio is at most half the nominal one
        (the study's "removed"); True with no conflict.
    wall_s : float
        Wall time of the sweep (s).
    """

    channel: str
    ratios: list[float]
    modes: list[int]
    envelope: np.ndarray
    speed: np.ndarray
    conflict_modes: list[int]
    confirmed: bool
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "channel": self.channel,
            "cases": [
                {
                    "ratio": r,
                    "modes": [
                        {
                            "mode": m,
                            "envelope_nm": float(self.envelope[i, j]),
                            "speed_kmh": float(self.speed[i, j]) * 3.6,
                        }
                        for j, m in enumerate(self.modes)
                    ],
                }
                for i, r in enumerate(self.ratios)
            ],
            "conflict_modes": self.conflict_modes,
            "confirmed": self.confirmed,
            "wall_s": self.wall_s,
        }

    def to_text(self) -> str:
        out = [f"confirmation by acceleration runs: largest {self.channel} amplitude in each mode band (N·m)"]
        out.append(f"{'ratio':>7} " + " ".join(f"{'mode ' + str(m):>9}" for m in self.modes))
        for i, r in enumerate(self.ratios):
            out.append(f"{r:7.3f} " + " ".join(f"{self.envelope[i, j]:9.1f}" for j in range(len(self.modes))))
        verdict = "confirmed" if self.confirmed else "NOT confirmed"
        which = ", ".join(str(m) for m in self.conflict_modes) or "none"
        out.append(f"{verdict}: conflicting modes at nominal: {which} (criterion: response at most half the nominal)")
        return "\n".join(out)


def confirm_design(
    params: DriveParams,
    design: StiffnessDesign,
    out_dir: str | Path,
    *,
    workers: int | None = 2,
    dask_address: str | None = None,
    scenario: str = "acceleration",
    progress: bool | None = None,
) -> Confirmation:
    """Simulate accelerations to the top speed at the nominal and the suggested stiffness.

    The runs go through :func:`raildrive.sweeps.run_study` (a grid over the element's stiffness
    ratio, evaluator ``simulate-resonance``) in ``out_dir``, so they run on a process pool or on a
    Dask cluster. The acceleration scenario's stop speed is set to the top of the design's speed range.
    """
    from ..parameters import to_toml
    from ..parameters.loader import dumps_toml
    from ..scenarios import load_scenario
    from ..sweeps import run_study, study_from_dict
    from ._study import fresh_sweep_dir

    out = Path(out_dir)
    inputs = out / "inputs"
    inputs.mkdir(parents=True, exist_ok=True)
    from ..io._atomic import write_text_atomic

    params_file = write_text_atomic(inputs / "params.toml", to_toml(params))
    v_top = design.speed_range[1]
    sc = load_scenario(scenario, {"stop_speed": v_top, "duration": max(60.0, 4.0 * v_top)})
    scenario_file = write_text_atomic(inputs / "scenario.toml",
                                      dumps_toml(sc.model_dump(mode="json", exclude_none=True)))

    ratios = [1.0] if design.suggested in (None, 1.0) else [1.0, float(design.suggested)]
    channel = f"torque_{design.element}"
    modes = list(range(2, design.eigenfrequencies_hz.shape[1] + 2))
    metrics = [f"mode_envelope:{channel}/{m}" for m in modes] + [f"mode_speed:{channel}/{m}" for m in modes]
    study = study_from_dict(
        {
            "name": f"design-{design.element}".replace("_", "-"),
            "description": f"confirmation of the stiffness design of {design.element}",
            "params": str(params_file.resolve()),
            "scenario": str(scenario_file.resolve()),
            "evaluator": "simulate-resonance",
            "metrics": metrics,
            "design": {
                "kind": "grid",
                "factors": [
                    {
                        "path": f"drivetrain.springs.{design.element}.stiffness",
                        "scale": "ratio",
                        "values": ratios,
                    }
                ],
            },
        }
    )
    sweep_dir = fresh_sweep_dir(out / "sweep", study)
    table = run_study(
        study,
        sweep_dir,
        workers=None if dask_address else workers,
        dask_address=dask_address,
        progress=progress,
    )
    failed = table[table["status"] != "ok"]
    if len(failed):
        from ..errors import RunError

        raise RunError(f"confirmation case failed: {failed['error'].iloc[0]}")
    col = f"drivetrain.springs.{design.element}.stiffness:ratio"
    table = table.sort_values(col)
    order = [int(np.argmin(np.abs(table[col].to_numpy() - r))) for r in ratios]
    env = np.array([[table[f"mode_envelope:{channel}/{m}"].iloc[i] for m in modes] for i in order])
    spd = np.array([[table[f"mode_speed:{channel}/{m}"].iloc[i] for m in modes] for i in order])
    conflict_modes = sorted({c.mode for c in design.nominal_conflicts})
    confirmed = True
    if conflict_modes and len(ratios) > 1:
        confirmed = all(env[1, modes.index(m)] <= 0.5 * env[0, modes.index(m)] for m in conflict_modes)
    elif conflict_modes:
        confirmed = False
    return Confirmation(
        channel, ratios, modes, env, spd, conflict_modes, confirmed, float(table.attrs["summary"]["wall_s"])
    )
