"""``raildrive reproduce adhesion``: loss of adhesion, torsion seen in the motor current, anti-slip (sections 3.2-3.3).

What it does (docs/reproduce-adhesion.md):

1. **Standard against improved protection** on the ``adhesion-loss`` scenario (:func:`compare_protections`),
   run for ``COMPARISON_S`` instead of the scenario file's 10 s: the same run with the standard anti-slip
   protection alone, and with the current-based detector acting as well. From them: Figures 18-20 (axle
   twist and ``i_1q``, high-passed, their envelopes and power spectral densities, the common frequency),
   Figure 22 (the comparison: reaction time, peak torsion, peak axle torque, duration of the oscillation) and
   how each protection deals with the oscillation over the whole run (its torque cuts and the peak before
   each, :func:`raildrive.reproduce.adhesion_signals.protection_outcome`).
2. **Why these conditions**: the quasi-static operating points of the wheelset and the stability of the chain
   there, for the parameters used (:func:`raildrive.reproduce.adhesion_conditions.conditions_analysis`).
3. **The amplitude relation** of Figure 21 as a sweep (:mod:`raildrive.reproduce.adhesion_sweep`): current
   against axle oscillation amplitude with a linear fit per configuration, written as the calibration of the
   detector's amplitude estimate, and the detection delay of every case.
4. **Beyond the study**: false alarms of the detector in normal running (:func:`false_alarms`: PWM, running
   resistance, torque changes, small adhesion fluctuations), and the peak dynamic axle torque against the
   press-fit slip torque divided by the safety factor (:func:`press_fit_check`).

Everything is written into ``--out`` (figures named in ``FIGURES``, ``report.md``, ``summary.json``,
``amplitude_fits.json``). The records are in :mod:`raildrive.reproduce.adhesion_record`, the report in
:mod:`raildrive.report.adhesion`, the figures in :mod:`raildrive.plotting.adhesion`, the command line in
:mod:`raildrive.cli.reproduce`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.detector import (
    controller_samples,
    estimate_axle_oscillation,
    replay_detector,
)
from ..errors import InputError
from ..io._atomic import write_text_atomic
from ..io.jsonsafe import json_safe
from ..parameters import DriveParams, with_overrides
from .adhesion_checks import false_alarms, press_fit_check
from .adhesion_realistic import write_realistic
from .adhesion_record import STUDY, AdhesionReproduction, Comparison, ProtectionRun
from .adhesion_signals import (
    DURATION_LEVEL,
    first_time_above,
    frequencies,
    growth_window,
    oscillation_duration,
    oscillation_signals,
    peaks,
    protection_outcome,
    reaction_time,
)

__all__ = [
    "FIGURES",
    "STUDY",
    "AdhesionReproduction",
    "Comparison",
    "ProtectionRun",
    "check_params",
    "compare_protections",
    "reproduce_adhesion",
    "run_protection",
    "sensitivity",
]

SCENARIO = "adhesion-loss"
#: Simulated time of the standard-against-improved comparison (full run, --quick) (s). The scenario file's
#: 10 s end while the improved protection's oscillation grows again after its first cut; these durations show
#: how the runs go on (several cuts of each protection), which the report states.
COMPARISON_S = (40.0, 20.0)
#: Short names of the drive kinds in the case labels.
DRIVE_SHORT = {"fully-suspended": "fully susp.", "axle-hung": "axle-hung"}
#: File name of each figure (key of ``AdhesionReproduction.figures``).
FIGURES = {
    "figure18": "fig18-axle-torsion.png",
    "figure19": "fig19-current.png",
    "figure20": "fig20-psd.png",
    "figure21": "fig21-amplitude-relation.png",
    "figure22": "fig22-comparison.png",
    "detection_delays": "detection-delays.png",
    "normal_running": "normal-running.png",
}


def check_params(params: DriveParams) -> None:
    """Reject a parameter set the reproduction cannot run (no ``contaminated`` condition) with an InputError."""
    if "contaminated" not in params.contact.conditions:
        raise InputError(
            "the parameter set has no friction condition 'contaminated' (the adhesion-loss "
            "scenario's low-adhesion rail)",
            key="contact.conditions",
        )

def _event_time(scenario: Any) -> float:
    from ..scenarios.model import FrictionEvent

    times = [e.time for e in scenario.events if isinstance(e, FrictionEvent)]
    if not times:
        raise InputError("the scenario has no friction event (the loss of adhesion)", key="events")
    return float(min(times))


def run_protection(params: DriveParams, scenario: Any, improved: bool) -> ProtectionRun:
    """Simulate the scenario with the standard protection alone or with the current detector acting too."""
    from ..simulation import simulate
    from ..simulation.wheelset import resolve

    p = with_overrides(
        params,
        {
            "antislip.enabled": True,
            "antislip.acts": True,
            "detector.enabled": True,
            "detector.acts": bool(improved),
        },
    )
    result = simulate(p, scenario)
    p = resolve(p, scenario)
    t_event = _event_time(scenario)
    sig = oscillation_signals(result, p)
    t, iq = controller_samples(result, p)
    replay = replay_detector(t, iq, p)
    react = reaction_time(result, p, t_event)
    det_s = result.metadata.get("antislip_first_detection_s")
    det_c = result.metadata.get("detector_first_detection_s") if improved else None
    trigger = None
    if react is not None:
        trigger = (
            "current detector" if det_c is not None and (det_s is None or det_c <= det_s) else "standard"
        )
    twist_hp, torque_peak, _ = peaks(sig, t_event)
    sel = sig.t >= t_event
    outcome = protection_outcome(result, p, sig, t_event)
    # the first episode's oscillation: until its amplitude has died out after the first cut (or the second cut)
    first_until = outcome.episodes[1].cut_s if len(outcome.episodes) > 1 else None
    if outcome.episodes:
        cut = outcome.episodes[0].cut_s
        gone = np.flatnonzero((sig.t > cut) & (sig.twist_env <= DURATION_LEVEL))
        if gone.size and (first_until is None or sig.t[gone[0]] < first_until):
            first_until = float(sig.t[gone[0]])
    before = (sig.t >= t_event - 0.5) & (sig.t < t_event)
    return ProtectionRun(
        "improved" if improved else "standard",
        result,
        p,
        sig,
        t_event,
        react,
        trigger,
        float(sig.twist_env[sel].max()),
        twist_hp,
        torque_peak,
        oscillation_duration(sig, DURATION_LEVEL, t_event, first_until),
        replay,
        outcome,
        onset_s=first_time_above(sig.t, sig.twist_env, DURATION_LEVEL, t_event),
        twist_at_reaction_rad=None if react is None else float(np.interp(react, sig.t, sig.twist_env)),
        static_axle_torque_nm=float(abs(sig.torque_axle[before].mean())) if before.any() else math.nan,
    )


def compare_protections(params: DriveParams, scenario: Any, calibration: dict | None = None) -> Comparison:
    """Run the scenario with both protections and measure them (see the module docstring)."""
    std = run_protection(params, scenario, improved=False)
    imp = run_protection(params, scenario, improved=True)
    t0, t1 = growth_window(std.signals, std.t_event, std.reaction_s)
    match = frequencies(std.signals, t0, t1)
    f_m, f_c = (match.f_x, match.f_y) if match is not None else (math.nan, math.nan)
    est: dict[str, float] = {}
    det = imp.result.metadata.get("detector_first_detection_s")
    if det is not None:
        amp = imp.replay.amplitude_at(det)
        true_twist = float(np.interp(det, imp.signals.t, imp.signals.twist_env))
        k_A = params.drivetrain.springs[params.drivetrain.axle].stiffness
        est = {
            "time_s": det,
            "current_amplitude_a": amp,
            "true_twist_rad": true_twist,
            "true_torque_amplitude_nm": k_A * true_twist,
        }
        try:
            e = estimate_axle_oscillation(amp, imp.params, calibration)
            est.update(
                estimated_twist_rad=e.twist_amplitude, estimated_torque_amplitude_nm=e.torque_amplitude
            )
        except InputError as exc:
            est["estimate_error"] = str(exc)  # type: ignore[assignment]
    return Comparison(std, imp, f_m, f_c, (t0, t1), match, est)


# -- sensitivity --------------------------------------------------------------------------------------------------


def sensitivity(params: DriveParams, mu_scales: list[float], b_values: list[float]) -> list[dict[str, Any]]:
    """Standard against improved protection for other contaminated-rail conditions (W1's level and decrease).

    ``mu_scales`` multiply ``mu_0`` of the contaminated condition (with its ``B``); ``b_values`` replace ``B``
    (with its ``mu_0`` re-chosen so the adhesion limit at the scenario's speed stays the same).
    """
    from ..models.adhesion import adhesion_peak
    from ..scenarios import load_scenario

    sc = load_scenario(SCENARIO)
    base = with_overrides(params, sc.parameters)
    cont = base.contact.conditions["contaminated"]
    q = base.contact.wheels["W1"].wheel_load
    v = sc.initial_speed
    target = adhesion_peak(base.contact, "contaminated", v, q)[1]
    variants: list[tuple[str, dict[str, Any]]] = []
    for s in mu_scales:
        variants.append((f"mu_0 x {s:g}", {"mu_0": cont.mu_0 * s}))
    for b in b_values:
        lo, hi = 0.05, 1.5
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            trial = with_overrides(
                base, {"contact.conditions.contaminated.B": b, "contact.conditions.contaminated.mu_0": mid}
            )
            if adhesion_peak(trial.contact, "contaminated", v, q)[1] < target:
                lo = mid
            else:
                hi = mid
        variants.append((f"B = {b:g} s/m", {"B": b, "mu_0": hi}))
    rows = []
    for label, change in variants:
        p = with_overrides(params, {f"contact.conditions.contaminated.{k}": val for k, val in change.items()})
        pk = with_overrides(p, sc.parameters)
        limit = adhesion_peak(pk.contact, "contaminated", v, q)[1]
        c = compare_protections(p, sc)
        rows.append(
            {
                "variant": label,
                "mu_0": pk.contact.conditions["contaminated"].mu_0,
                "B": pk.contact.conditions["contaminated"].B,
                "limit": limit,
                "standard": c.standard.to_json(),
                "improved": c.improved.to_json(),
                "advance_s": c.reaction_advance_s,
                "peak_ratio": c.peak_ratio,
            }
        )
    return rows


# -- the whole reproduction -----------------------------------------------------------------------------------

#: Sweep grid of the full and of the quick run: speeds (km/h), torque fractions, configurations (indices).
FULL_GRID = {"speeds_kmh": [40.0, 60.0, 86.0], "torque_fractions": [0.6, 0.8, 1.0], "configurations": None}
QUICK_GRID = {"speeds_kmh": [86.0], "torque_fractions": [0.8, 1.0], "configurations": [0, 2]}
#: Simulated seconds of normal running for the false-alarm check (full, quick).
FALSE_ALARM_S = (300.0, 20.0)


def calibration_json(fits: list[dict[str, Any]], params: DriveParams, quick: bool) -> dict[str, Any]:
    """The calibration file's content: the fits and how they were made."""
    from .. import __version__
    from .adhesion_sweep import LEVELS

    return {
        "description": "i_1q oscillation amplitude (A) = slope (A/rad) x axle twist amplitude (rad) + "
        "intercept (A), per drive kind and slipping wheel; raildrive reproduce adhesion",
        "raildrive_version": __version__,
        "params": params.name,
        "quick": quick,
        "levels_rad": list(LEVELS),
        "detector_band": "from the modal analysis of each drive",
        "fits": json_safe(fits),
    }


def reproduce_adhesion(
    params: DriveParams,
    out: str | Path,
    *,
    quick: bool = False,
    workers: int | None = 2,
    dask_address: str | None = None,
    progress: bool | None = None,
    log: Callable[[str], None] | None = None,
    with_sensitivity: bool | None = None,
    command: str = "raildrive reproduce adhesion",
    realistic_sensors: bool = False,
) -> AdhesionReproduction:
    """Run the whole reproduction into ``out`` (see the module docstring) and return what it measured."""
    from ..io._atomic import prepare_folder
    from ..plotting import adhesion as plots
    from ..report.adhesion import write_report
    from ..scenarios import load_scenario
    from .adhesion_conditions import conditions_analysis
    from .adhesion_sweep import CONFIGURATIONS, LEVELS, amplitude_fits, amplitude_points, run_amplitude_sweep

    check_params(params)
    out = prepare_folder(Path(out))
    say = log or (lambda _msg: None)
    timing: dict[str, float] = {}
    t_all = time.perf_counter()

    say("standard and improved protection on the adhesion-loss scenario")
    t0 = time.perf_counter()
    scenario = load_scenario(SCENARIO, {"duration": COMPARISON_S[1] if quick else COMPARISON_S[0]})
    comparison = compare_protections(params, scenario)
    timing["comparison"] = time.perf_counter() - t0

    say("quasi-static operating points of the scenario's conditions")
    t0 = time.perf_counter()
    std = comparison.standard
    t_me = np.asarray(std.result.time_of("M_e"))
    before = (t_me >= std.t_event - 0.5) & (t_me < std.t_event)
    delivered = float(np.mean(np.asarray(std.result["M_e"])[before]))
    conditions = conditions_analysis(params, scenario, delivered, comparison.f_mechanical_hz)
    timing["conditions"] = time.perf_counter() - t0

    grid = QUICK_GRID if quick else FULL_GRID
    confs = (
        CONFIGURATIONS
        if grid["configurations"] is None
        else [CONFIGURATIONS[j] for j in grid["configurations"]]
    )
    say(
        f"amplitude sweep (Figure 21): {len(confs)} configurations x {len(grid['speeds_kmh'])} speeds x "
        f"{len(grid['torque_fractions'])} torques"
    )
    t0 = time.perf_counter()
    table = run_amplitude_sweep(
        out / "sweeps",
        grid["speeds_kmh"],
        grid["torque_fractions"],
        workers=workers,
        dask_address=dask_address,
        progress=progress,
        configurations=confs,
    )
    fits = amplitude_fits(table)
    points = {f["configuration"]: amplitude_points(table, f["configuration"]) for f in fits}
    rows = []
    for rec in table.sort_values(
        ["configuration", "scenario.torque_request", "scenario.initial_speed"]
    ).to_dict("records"):
        rec = dict(rec)
        rec["label"] = (
            f"{DRIVE_SHORT.get(rec['drive'], rec['drive'])} {rec['wheel']} "
            f"{rec['scenario.initial_speed'] * 3.6:.0f} km/h "
            f"{rec['scenario.torque_request'] / params.control.torque_max:.0%}"
        )
        rows.append(rec)
    calibration = calibration_json(fits, params, quick)
    write_text_atomic(out / "amplitude_fits.json", json.dumps(calibration, indent=1) + "\n")
    timing["sweep"] = time.perf_counter() - t0
    det = comparison.improved.result.metadata.get("detector_first_detection_s")
    if det is not None and any(
        f["drive"] == params.drivetrain.kind and math.isfinite(f["slope"]) for f in fits
    ):
        e = estimate_axle_oscillation(
            comparison.improved.replay.amplitude_at(det), comparison.improved.params, calibration
        )
        comparison.estimate_at_detection.pop("estimate_error", None)
        comparison.estimate_at_detection.update(
            estimated_twist_rad=e.twist_amplitude, estimated_torque_amplitude_nm=e.torque_amplitude
        )

    say("false alarms in normal running")
    t0 = time.perf_counter()
    fa = false_alarms(params, FALSE_ALARM_S[1] if quick else FALSE_ALARM_S[0])
    timing["false_alarms"] = time.perf_counter() - t0
    if realistic_sensors:
        say("false alarms with realistic sensors and DC link")
        t0 = time.perf_counter()
        write_realistic(params, scenario, FALSE_ALARM_S[1] if quick else FALSE_ALARM_S[0], out)
        timing["realistic_sensors"] = time.perf_counter() - t0

    sens: list[dict[str, Any]] = []
    if with_sensitivity if with_sensitivity is not None else not quick:
        say("sensitivity to the contaminated-rail condition")
        t0 = time.perf_counter()
        sens = sensitivity(params, [0.97, 1.03, 1.06], [1.0, 2.0, 5.0])
        timing["sensitivity"] = time.perf_counter() - t0

    rep = AdhesionReproduction(
        params,
        comparison,
        fits,
        rows,
        points,
        fa,
        press_fit_check(comparison.improved.params, comparison.standard.peak_axle_torque_nm),
        sens,
        quick,
        out,
        conditions=conditions,
        delivered_torque=delivered,
        grid={
            **grid,
            "torque_max_nm": params.control.torque_max,
            "configurations": [list(c) for c in confs],
            "levels_rad": list(LEVELS),
        },
        command=command,
    )
    rep.press_fit["improved"] = press_fit_check(
        comparison.improved.params, comparison.improved.peak_axle_torque_nm
    )

    say("figures and report")
    t0 = time.perf_counter()
    f = {k: out / name for k, name in FIGURES.items()}
    plots.plot_axle_torsion(comparison.standard, f["figure18"])
    plots.plot_current(comparison.standard, f["figure19"])
    plots.plot_spectra(comparison, f["figure20"])
    plots.plot_amplitude_relation(points, fits, f["figure21"])
    plots.plot_comparison(comparison, f["figure22"])
    plots.plot_detection_delays(rows, f["detection_delays"])
    plots.plot_normal_running(fa["cases"], fa["threshold_a"], f["normal_running"])
    rep.figures = f
    timing["figures"] = time.perf_counter() - t0
    timing["total"] = time.perf_counter() - t_all
    rep.timing = timing
    rep.report = write_report(rep, out / "report.md")
    write_text_atomic(out / "summary.json", json.dumps(json_safe(rep.to_json()), indent=1) + "\n")
    return rep
