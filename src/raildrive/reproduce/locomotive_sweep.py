"""The locomotive in a curve as a sweep: radius x friction condition x train mass, standard against improved.

Each case is the study-like route (``curve-300m-leaves``) with its first curve's radius and its friction
zone's condition replaced (a route file per radius and condition, written next to the study), run at the
curve's line speed (:func:`raildrive.reproduce.locomotive.line_speed`) with the case's train mass, with the
standard protection alone or with the current detector acting too (factor ``detector.acts``). The grid runs
through :func:`raildrive.sweeps.run_study` (process pool, or ``--dask ADDRESS``) with the evaluator
``locomotive-curve`` registered here.

Metrics (``kind:argument``; times after axle 1 reaches the zone, s; NaN where nothing happens)
    ``detection:standard``, ``detection:current``: the first detection by either criterion on any axle;
    ``reaction:first``: the first torque cut on any axle; ``cuts:count``: torque cuts of all axles;
    ``peak:torsion`` (rad): the largest axle-twist amplitude of any axle; ``peak:torque`` (N·m): the largest
    axle torque; ``loss:tractive_effort`` (N·s): the effort the protections withheld; ``mean:tractive_effort``
    (N); ``protection:time`` (s): time in protection summed over the axles.

On dry rail every detection is a false alarm (the rail carries the torque, irregularity and curving included).
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RunError
from ..parameters import DriveParams
from ..sweeps import register_evaluator

#: Grid (full, quick): radii (m), friction conditions of the zone, train masses (kg).
RADII = ((300.0, 400.0, 600.0), (300.0,))
CONDITIONS = (("dry", "wet", "contaminated"), ("dry", "contaminated"))
MASSES = ((1040000.0, 2080000.0), (1040000.0,))
#: Simulated time per case (s) and lead before the zone (s).
DURATION_S = (8.0, 7.0)
EVALUATOR = "locomotive-curve"


def metric_names() -> list[str]:
    return ["detection:standard", "detection:current", "reaction:first", "cuts:count", "peak:torsion",
            "peak:torque", "loss:tractive_effort", "mean:tractive_effort", "protection:time"]


def _nan(x: float | None) -> float:
    return math.nan if x is None else float(x)


def analyse_case(result: Any, params: DriveParams, zone_start: float, torque_request: float) -> dict[str, float]:
    """The metrics of one run (module docstring)."""
    from .adhesion_signals import oscillation_signals
    from .locomotive import (
        AXLES,
        AxleView,
        _in_protection,
        cut_instants,
        mean_tractive_effort,
        tractive_effort_loss,
        zone_times,
    )

    ev = zone_times(result, zone_start)
    t1 = ev[1]
    md = result.metadata
    std = [x for x in (md.get("antislip_first_detection_per_axle_s") or []) if x is not None and x >= t1]
    cur = [x for x in (md.get("detector_first_detection_per_axle_s") or []) if x is not None and x >= t1]
    cuts = [c for a in AXLES for c in cut_instants(result, params, a, ev[a])]
    peak_t = 0.0
    for a in AXLES:
        sig = oscillation_signals(AxleView(result, a), params)
        if np.any(sig.t >= ev[a]):
            peak_t = max(peak_t, float(sig.twist_env[sig.t >= ev[a]].max()))
    sel = result.time >= t1
    return {
        "detection:standard": min(std) - t1 if std else math.nan,
        "detection:current": min(cur) - t1 if cur else math.nan,
        "reaction:first": min(cuts) - t1 if cuts else math.nan,
        "cuts:count": float(len(cuts)),
        "peak:torsion": peak_t,
        "peak:torque": max(float(np.max(np.abs(result[f"torque_k_A_{a}"][sel]))) for a in AXLES),
        "loss:tractive_effort": tractive_effort_loss(result, params, torque_request, t1),
        "mean:tractive_effort": mean_tractive_effort(result, t1),
        "protection:time": sum(_in_protection(result, params, a, t1) for a in AXLES),
    }


@register_evaluator(
    EVALUATOR, uses_scenario=True, metric_kinds=lambda: {name.partition(":")[0] for name in metric_names()}
)
def evaluate_curve_case(
    params: DriveParams,
    scenario_overrides: dict[str, Any],
    seed: int,
    metrics: list[str],
    result_path: str | None = None,
    *,
    scenario: str | None = None,
) -> dict[str, float]:
    """Sweep evaluator: one curve case. ``scenario_overrides`` carry the case's ``route`` (a route file)."""
    from ..scenarios import load_scenario
    from ..simulation import simulate
    from ..simulation.wheelset import resolve
    from ..track import load_route
    from .locomotive import protection_params, route_case, route_scenario

    if scenario is None:
        raise ValueError(f"the {EVALUATOR} evaluator needs a scenario")
    nominal = load_scenario(scenario, dict(scenario_overrides))
    route_file = str(nominal.route)
    case = route_case(load_route(route_file), route_file)
    # the case's train (factor locomotive.trailing_mass) goes into the scenario, whose [parameters] win
    sc = route_scenario(case, float(nominal.duration), route_file, trailing_mass=params.locomotive.trailing_mass)
    # the standard protection acting, the detector monitoring (standard) or acting too (improved): the case's
    # detector.acts
    params = protection_params(params, improved=params.detector.acts)
    result = simulate(params, sc)
    values = analyse_case(result, resolve(params, sc), case.zone_start, float(sc.torque_request))
    if result_path is not None:
        Path(result_path).parent.mkdir(parents=True, exist_ok=True)
        result.save(result_path)
    return {m: values[m] for m in metrics}


def _route_files(folder: Path, radii: tuple[float, ...], conditions: tuple[str, ...]) -> dict[str, tuple]:
    """One route file per radius and condition (the study-like route with them replaced)."""
    from ..parameters.loader import dumps_toml
    from ..track import load_route
    from ..track.loader import _read
    from .locomotive import ROUTE

    files = {}
    for r in radii:
        for c in conditions:
            tree, _ = _read(ROUTE)
            tree["name"] = f"curve-{r:g}m-{c}"
            tree["description"] = f"{ROUTE} with radius {r:g} m and '{c}' on the inner rail (sweep case)"
            tree["curves"][0]["radius"] = float(r)
            tree["friction"][0]["condition"] = c
            path = folder / f"route-r{r:g}-{c}.toml"
            path.write_text(dumps_toml(tree), encoding="utf-8")
            load_route(path)  # validated now, not in a worker
            files[str(path.resolve())] = (r, c)
    return files


def run_curve_sweep(params: DriveParams, folder: str | Path, quick: bool = False, workers: int | None = 2,
                    dask_address: str | None = None, progress: bool | None = None) -> dict[str, Any]:
    """Run the grid; returns ``{"grid": ..., "cases": [one row per case], "summary": [...]}``."""
    from ..parameters.loader import to_toml
    from ..scenarios.loader import scenario_to_toml
    from ..sweeps import run_study, study_from_dict
    from .locomotive import line_speed, route_case, route_scenario

    folder = Path(folder)
    if folder.exists():
        shutil.rmtree(folder)  # cheap; never resume a study of other inputs
    folder.mkdir(parents=True)
    radii, conds, masses = RADII[quick], CONDITIONS[quick], MASSES[quick]
    files = _route_files(folder, radii, conds)
    first = next(iter(files))
    from ..track import load_route

    sc = route_scenario(route_case(load_route(first), first), DURATION_S[quick], first)
    scen_file = folder / "scenario.toml"
    scen_file.write_text(scenario_to_toml(sc), encoding="utf-8")
    params_file = folder / "params.toml"
    params_file.write_text(to_toml(params), encoding="utf-8")
    study = study_from_dict({
        "name": "locomotive-curve",
        "description": "the locomotive in a curve: radius x friction x train mass, standard vs improved protection",
        "params": str(params_file.resolve()),
        "scenario": str(scen_file.resolve()),
        "evaluator": EVALUATOR,
        "metrics": metric_names(),
        "design": {"kind": "grid", "factors": [
            {"path": "scenario.route", "values": list(files)},
            {"path": "locomotive.trailing_mass", "values": [float(m) for m in masses]},
            {"path": "detector.acts", "values": [False, True]},
        ]},
    })
    table = run_study(study, folder / "sweep", workers=None if dask_address else workers,
                      dask_address=dask_address, progress=progress)
    failed = table[table["status"] != "ok"]
    if len(failed):
        raise RunError(f"curve sweep: {len(failed)} case(s) failed, first: {failed['error'].iloc[0]}")
    rows = []
    for _, row in table.iterrows():
        r, c = files[str(row["scenario.route"])]
        rows.append({
            "radius_m": r,
            "condition": c,
            "speed_kmh": line_speed(r, 0.15) * 3.6,
            "trailing_mass_t": float(row["locomotive.trailing_mass"]) / 1000.0,
            "protection": "improved" if bool(row["detector.acts"]) else "standard",
            **{m: float(row[m]) for m in metric_names()},
        })
    return {"grid": {"radius_m": list(radii), "condition": list(conds),
                     "trailing_mass_t": [m / 1000.0 for m in masses], "protection": ["standard", "improved"],
                     "duration_s": DURATION_S[quick], "cases": len(rows)},
            "cases": rows}
