"""``raildrive reproduce locomotive``: the study's Fig. 22 on the whole locomotive running through a curve.

What it does (docs/reproduce-locomotive.md):

1. **Standard against improved protection** on the route ``curve-300m-leaves`` (:func:`compare_on_route`): the
   locomotive-adhesion-loss scenario's train (2080 t on 10 per mille, 8 kN·m per drive) starts in the arc,
   ``LEAD_S`` before axle 1 reaches the leaf film on the inner rail; nothing is typed in per wheel: the wheel
   loads, the attitude and creepages of each wheelset and the friction each wheel meets come from the route.
   The run with the standard protection alone, and the same run with the current detector acting too. The
   oscillating axle is the one the standard protection cuts first (the largest twist if none is cut).
2. **All axles slip together** (:func:`all_axles_case`): the leaf film on both rails over the whole arc; the
   minimum-speed reference against the true speed, and what each protection detects.
3. **The sweep** (:mod:`raildrive.reproduce.locomotive_sweep`): radius x friction condition x train mass,
   standard against improved, through :func:`raildrive.sweeps.run_study`.

Every quantity is measured on the recorded signals with the single wheelset's analysis
(:mod:`raildrive.reproduce.adhesion_signals`), applied to one axle of the locomotive through :class:`AxleView`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.detector import controller_samples
from ..errors import InputError
from ..io._atomic import write_text_atomic
from ..parameters import DriveParams, with_overrides
from .adhesion_signals import (
    DURATION_LEVEL,
    OscillationSignals,
    first_time_above,
    oscillation_duration,
    oscillation_signals,
    peaks,
    reaction_time,
)
from .locomotive_record import (
    AXLES,
    FIGURES,
    STUDY,
    AxleView,
    Comparison,
    LocomotiveReproduction,
    ProtectionRun,
    RouteCase,
)

__all__ = [
    "AXLES",
    "FIGURES",
    "ROUTE",
    "STUDY",
    "AxleView",
    "LocomotiveReproduction",
    "ProtectionRun",
    "all_axles_case",
    "check_params",
    "compare_on_route",
    "line_speed",
    "reproduce_locomotive",
    "route_scenario",
]

#: The study-like route (shipped, ``src/raildrive/track/library``) and the scenario whose train and torque it runs.
ROUTE = "curve-300m-leaves"
SCENARIO = "locomotive-adhesion-loss"
#: Simulated time of the comparison (full run, --quick) (s).
DURATION_S = (20.0, 8.0)
#: Simulated time of the all-axles case (full, quick) (s).
ALL_AXLES_S = (10.0, 5.0)
#: Length over which the leaf film builds up in the all-axles case (m): the longest ramp a route allows, a slow
#: onset, the harder case for a slip-velocity criterion against the slowest axle.
ALL_AXLES_RAMP_M = 50.0
#: Time before axle 1 reaches the friction zone at which the run starts (s).
LEAD_S = 2.0
#: Output rate: twice the control rate of the default set (1450 Hz), an integer multiple as the controller's
#: samples need (Hz).
OUTPUT_RATE = 2900.0
#: Cant deficiency that sets the line speed of a curve (m): the usual limit of conventional vehicles (EN 13803).
CANT_DEFICIENCY_MAX = 0.100
#: Highest speed (m/s): the study's reference speed, 86 km/h.
SPEED_MAX = 86.0 / 3.6
#: Half the distance between the rails' running lines used for the cant (m).
CANT_BASE = 1.5
G = 9.81

def check_params(params: DriveParams) -> None:
    """The set must know the route's friction condition and a locomotive (raises InputError)."""
    for name in ("contaminated", "dry", "wet"):
        if name not in params.contact.conditions:
            raise InputError(
                f"the parameter set has no friction condition '{name}' (the route and the sweep use it)",
                key=f"contact.conditions.{name}",
            )


def line_speed(radius: float, cant: float) -> float:
    """Speed of a curve (m/s): where the cant deficiency reaches ``CANT_DEFICIENCY_MAX``, at most ``SPEED_MAX``.

    ``a_q = V²/R - g h/s = g I/s`` (docs/theory/curving.md), so ``V = sqrt(g R (h + I) / s)``.
    """
    return min(SPEED_MAX, math.sqrt(G * radius * (cant + CANT_DEFICIENCY_MAX) / CANT_BASE))


# -- the scenario on a route ---------------------------------------------------------------------------------------


def route_case(route: Any, name: str, lead_s: float = LEAD_S) -> RouteCase:
    """The case of a loaded :class:`~raildrive.track.model.Route`: its first curve and first friction zone."""
    if not route.curves or not route.friction:
        raise InputError(f"route '{name}' needs a curve and a friction zone", key="curves")
    c, z = route.curves[0], route.friction[0]
    v = line_speed(c.radius, c.cant)
    return RouteCase(name, float(c.radius), float(c.cant), v, float(z.start), float(z.start) - lead_s * v,
                     z.condition, z.rail)


#: The train of the comparison (kg): 1040 t, which the locomotive's 217 kN accelerate at about 0.09 m/s² on
#: 10 per mille; and the scenario file's 2080 t (steady full-torque running there), the second comparison.
TRAILING_MASS = 1040000.0
HEAVY_TRAIN = 2080000.0


def route_scenario(case: RouteCase, duration: float, route_file: str | None = None,
                   trailing_mass: float = TRAILING_MASS) -> Any:
    """The locomotive-adhesion-loss scenario (8 kN·m per drive, at speed) on the route with a train of
    ``trailing_mass`` kg; no friction events: the route's zones act."""
    from ..scenarios import load_scenario

    return load_scenario(SCENARIO, {
        "duration": duration,
        "events": [],
        "gradient": 0.0,
        "initial_speed": case.speed,
        "route": route_file or case.route,
        "route_start": case.route_start,
        "outputs.rate": OUTPUT_RATE,
        # the train, nothing else of the scenario's [parameters]: the friction is the set's (the scenario's own
        # contaminated mu_0 is for its typed-in event on straight track)
        "parameters": {"locomotive.trailing_mass": float(trailing_mass)},
    })


def zone_times(result: Any, zone_start: float) -> dict[int, float]:
    """Instant each axle reaches ``zone_start`` (s), from its recorded position ``s_ws_<a>``."""
    out = {}
    for a in AXLES:
        s = np.asarray(result[f"s_ws_{a}"], dtype=float)
        k = np.flatnonzero(s >= zone_start)
        out[a] = float(result.time_of(f"s_ws_{a}")[k[0]]) if k.size else math.nan
    return out


# -- one protection's run -----------------------------------------------------------------------------------------


def _in_protection(result: Any, params: DriveParams, axle: int, t_from: float) -> float:
    t = np.asarray(result.time_of(f"M_lim_{axle}"), dtype=float)
    lim = np.asarray(result[f"M_lim_{axle}"], dtype=float)
    sel = (t >= t_from) & (lim < params.control.torque_max * (1.0 - 1e-9))
    return float(np.count_nonzero(sel) / OUTPUT_RATE)


def tractive_effort_loss(result: Any, params: DriveParams, torque_request: float, t_from: float) -> float:
    """Tractive effort the protections withheld after ``t_from``, summed over the axles (N·s).

    ``sum_a integral max(0, M_req - M_lim,a) i / r dt``: the torque limit below the request, at the wheel.
    """
    i, r = params.drivetrain.gear_ratio, params.vehicle.wheel_radius
    total = 0.0
    for a in AXLES:
        t = np.asarray(result.time_of(f"M_lim_{a}"), dtype=float)
        lim = np.asarray(result[f"M_lim_{a}"], dtype=float)
        short = np.clip(torque_request - lim, 0.0, None) * (t >= t_from)
        total += float(np.sum(short) / OUTPUT_RATE) * i / r
    return total


def mean_tractive_effort(result: Any, t_from: float) -> float:
    """Mean of the sum of the wheels' longitudinal forces after ``t_from`` (N)."""
    t = result.time
    sel = t >= t_from
    f = sum(np.asarray(result[f"T_{w}_{a}"], dtype=float) for a in AXLES for w in ("W1", "W2"))
    return float(np.mean(f[sel]))


def _first_until(sig: OscillationSignals, cuts: list[float], t_event: float) -> float | None:
    """End of the first oscillation: where the amplitude has died out after the first cut (or the second cut)."""
    if not cuts:
        return None
    until = cuts[1] if len(cuts) > 1 else None
    gone = np.flatnonzero((sig.t > cuts[0]) & (sig.twist_env <= DURATION_LEVEL))
    if gone.size and (until is None or sig.t[gone[0]] < until):
        until = float(sig.t[gone[0]])
    return until


#: A fall of the torque limit by more than this fraction of the maximum torque within one sample is a cut (-):
#: a cut takes 40 % at once (``antislip.cut_factor`` 0.6), a re-application raises the limit by 0.05 % per
#: sample.
CUT_STEP = 0.05


def cut_instants(result: Any, params: DriveParams, axle: int, t_from: float) -> list[float]:
    """Every torque cut of ``axle`` after ``t_from`` (s): the samples where ``M_lim`` falls by more than
    ``CUT_STEP`` of the maximum torque, a cut during the re-application of an earlier one included (the single
    wheelset's :func:`~raildrive.reproduce.adhesion_signals.torque_cuts` gives the starts of the intervals in
    protection instead)."""
    t = np.asarray(result.time_of(f"M_lim_{axle}"), dtype=float)
    lim = np.asarray(result[f"M_lim_{axle}"], dtype=float)
    k = np.flatnonzero(np.diff(lim) < -CUT_STEP * params.control.torque_max) + 1
    return [float(t[j]) for j in k if t[j] >= t_from]


def _max_or_zero(x: np.ndarray) -> float:
    return float(x.max()) if x.size else 0.0


def _envelope_before(result: Any, params: DriveParams, axle: int, t_from: float, cuts: list[float]) -> float:
    """Largest value of the detector's own envelope (``i_1q_envelope``) from ``t_from`` to the first cut (A)."""
    t = np.asarray(result.time_of(f"i_1q_envelope_{axle}"), dtype=float)
    x = np.asarray(result[f"i_1q_envelope_{axle}"], dtype=float)
    t_to = cuts[0] if cuts else t[-1] + 1.0
    sel = (t >= t_from) & (t < t_to)
    return float(x[sel].max()) if sel.any() else 0.0


def measure_run(name: str, result: Any, params: DriveParams, case: RouteCase, torque_request: float,
                focus: int | None = None) -> ProtectionRun:
    """Measure one run (see the module docstring); ``focus`` None picks the oscillating axle of this run."""
    events = zone_times(result, case.zone_start)
    cuts = {a: cut_instants(result, params, a, events[a]) for a in AXLES if math.isfinite(events[a])}
    if focus is None:
        first = {a: c[0] for a, c in cuts.items() if c}
        if first:
            focus = min(first, key=first.get)  # type: ignore[arg-type]
        else:
            env = {a: float(oscillation_signals(AxleView(result, a), params).twist_env.max()) for a in cuts}
            focus = max(env, key=env.get) if env else 1  # type: ignore[arg-type]
    view = AxleView(result, focus)
    sig = oscillation_signals(view, params)
    t_event = events[focus]
    react = reaction_time(view, params, t_event)
    fc = cuts.get(focus, [])
    until = _first_until(sig, fc, t_event)
    start = first_time_above(sig.t, sig.twist_env, DURATION_LEVEL, t_event)
    if until is not None:
        end = until
    else:
        above = np.flatnonzero((sig.t >= t_event) & (sig.twist_env > DURATION_LEVEL))
        end = float(sig.t[above[-1]]) if above.size else None
    _, torque_peak, _ = peaks(sig, t_event)
    sel = sig.t >= t_event
    det_s = view.metadata["antislip_first_detection_s"]
    det_c = view.metadata["detector_first_detection_s"]
    trigger = None
    if react is not None:
        trigger = "current detector" if det_c is not None and (det_s is None or det_c <= det_s + 1e-9) else \
            "standard"
    values = {
        "oscillation_start_s": start,
        "oscillation_end_s": end,
        "reaction_time_s": None if react is None else react - t_event,
        "peak_axle_torsion_rad": float(sig.twist_env[sel].max()),
        "peak_axle_torque_nm": torque_peak,
        "oscillation_duration_s": oscillation_duration(sig, DURATION_LEVEL, t_event, until),
        "tractive_effort_loss_n_s": tractive_effort_loss(result, params, torque_request, events[1]),
        # beyond the required keys
        "oscillating_axle": focus,
        "event_s": t_event,
        "reaction_s": react,
        "trigger": trigger,
        "first_detection_standard_s": det_s,
        "first_detection_current_s": det_c,
        "torque_cuts_s": fc,
        "twist_at_reaction_rad": None if react is None else float(np.interp(react, sig.t, sig.twist_env)),
        "mean_tractive_effort_n": mean_tractive_effort(result, events[1]),
        "simulated_s": float(result.time[-1]),
        # what the current detector saw before the first cut (its own envelope, A) against its threshold
        "detector_envelope_before_cut_a": _envelope_before(result, params, focus, t_event, fc),
        "detector_threshold_a": float(params.detector.threshold),
        # the self-excited part: the largest amplitude before the first cut (the cut's own transient excluded)
        "peak_torsion_before_cut_rad": _max_or_zero(sig.twist_env[sel & (sig.t < (fc[0] if fc else np.inf))]),
    }
    axles = []
    for a in AXLES:
        t_a = events[a] if math.isfinite(events[a]) else float(result.time[-1])
        t = result.time
        sel_a = t >= t_a
        q = np.minimum(result[f"Q_W1_{a}"], result[f"Q_W2_{a}"])
        sv = oscillation_signals(AxleView(result, a), params)
        axles.append({
            "axle": a,
            "min_wheel_load_n": float(q[sel_a].min()) if sel_a.any() else float(q.min()),
            "time_in_protection_s": _in_protection(result, params, a, events[1]),
            "peak_axle_torque_nm": float(np.max(np.abs(result[f"torque_k_A_{a}"][t >= events[1]]))),
            # beyond the required keys: the operating point on the zone, the evidence of who self-excites
            "zone_reached_s": events[a],
            "peak_axle_torsion_rad": float(sv.twist_env[sv.t >= t_a].max()) if np.any(sv.t >= t_a) else 0.0,
            "torque_cuts_s": cuts.get(a, []),
            "median_slip_W1_m_s": float(np.median(result[f"slip_W1_{a}"][sel_a])) if sel_a.any() else None,
            "median_slip_W2_m_s": float(np.median(result[f"slip_W2_{a}"][sel_a])) if sel_a.any() else None,
            "median_mu_W1": float(np.median(result[f"mu_W1_{a}"][sel_a])) if sel_a.any() else None,
            "median_mu_W2": float(np.median(result[f"mu_W2_{a}"][sel_a])) if sel_a.any() else None,
            "angle_of_attack_rad": float(np.median(result[f"psi_ws_{a}"])),
            "lateral_position_m": float(np.median(result[f"y_ws_{a}"])),
            "first_detection_standard_s": (result.metadata.get("antislip_first_detection_per_axle_s")
                                           or [None] * 4)[a - 1],
            "first_detection_current_s": (result.metadata.get("detector_first_detection_per_axle_s")
                                          or [None] * 4)[a - 1],
        })
    panels = {}
    for a in AXLES:
        view_a = AxleView(result, a)
        sa = sig if a == focus else oscillation_signals(view_a, params)
        t_c, env = controller_samples(view_a, params, name="i_1q_envelope")
        panels[a] = {"t": sa.t, "twist_hp": sa.twist_hp, "iq_hp": sa.iq_hp, "t_c": t_c, "envelope": env,
                     "t_out": result.time_of(f"M_lim_{a}"), "M_lim": result[f"M_lim_{a}"], "M_e": result[f"M_e_{a}"]}
    return ProtectionRun(name, result, params, case, focus, t_event, sig, values, axles, cuts, panels)


def protection_params(params: DriveParams, improved: bool) -> DriveParams:
    """Standard protection acting; the detector monitoring (standard) or acting (improved)."""
    return with_overrides(params, {
        "antislip.enabled": True,
        "antislip.acts": True,
        "detector.enabled": True,
        "detector.acts": bool(improved),
    })


def run_on_route(params: DriveParams, scenario: Any, improved: bool) -> tuple[Any, DriveParams]:
    """Simulate the scenario with one protection; returns the result and the parameters in effect."""
    from ..simulation import simulate
    from ..simulation.wheelset import resolve

    p = protection_params(params, improved)
    result = simulate(p, scenario)
    return result, resolve(p, scenario)


def compare_on_route(params: DriveParams, case: RouteCase, duration: float,
                     route_file: str | None = None, trailing_mass: float = TRAILING_MASS) -> Comparison:
    """Both protections on the case; the improved run is measured on the standard run's oscillating axle."""
    scenario = route_scenario(case, duration, route_file, trailing_mass)
    torque = float(scenario.torque_request)
    r_s, p_s = run_on_route(params, scenario, improved=False)
    std = measure_run("standard", r_s, p_s, case, torque)
    r_i, p_i = run_on_route(params, scenario, improved=True)
    imp = measure_run("improved", r_i, p_i, case, torque, focus=std.focus)
    return Comparison(case, std, imp, float(trailing_mass))


# -- all axles slip together ----------------------------------------------------------------------------------------


def all_axles_case(params: DriveParams, duration: float, ramp: float | None = None) -> dict[str, Any]:
    """The leaf film on both rails over the whole arc: the minimum-speed reference follows the slipping axles.

    Returns, per protection: the largest error of the reference speed against the true speed, the largest slip
    velocity of each axle against the true speed, each axle's first detection by each criterion and the
    protection's tractive-effort loss; the figure's channels under ``"_series"``.
    """
    from ..track import load_route

    route = load_route(ROUTE)
    c = route.curves[0]
    arc_start = c.start + c.entry_transition
    arc_end = arc_start + c.arc
    ramp = route.friction[0].ramp if ramp is None else float(ramp)
    z0 = arc_start + 10.0
    case = RouteCase(ROUTE, float(c.radius), float(c.cant), line_speed(c.radius, c.cant), z0,
                     z0 - LEAD_S * line_speed(c.radius, c.cant), "contaminated", "both")
    overrides = {"friction": [{"start": z0, "end": arc_end - ramp, "rail": "both", "condition": "contaminated",
                               "ramp": ramp}]}
    out: dict[str, Any] = {"case": case.to_json(), "_series": {}}
    import tempfile

    from ..track.loader import _read

    tree, _ = _read(ROUTE)
    tree.update(overrides)
    tree["name"] = "curve-300m-leaves-both-rails"
    from ..parameters.loader import dumps_toml

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "route.toml"
        path.write_text(dumps_toml(tree), encoding="utf-8")
        scenario = route_scenario(case, duration, str(path))
        torque = float(scenario.torque_request)
        for name, improved in (("standard", False), ("improved", True)):
            r, p = run_on_route(params, scenario, improved)
            ev = zone_times(r, z0)
            t = r.time
            v = np.asarray(r["v"], dtype=float)
            ref = np.asarray(r["v_ref_1"], dtype=float)
            sel = t >= ev[1]
            # the wheel speed the protection compares: the rotor's, v_W = omega_R r / i
            k = p.vehicle.wheel_radius / p.drivetrain.gear_ratio
            true_slip = {a: np.asarray(r[f"omega_R_{a}"], dtype=float) * k - v for a in AXLES}
            ref_slip = {a: np.asarray(r[f"omega_R_{a}"], dtype=float) * k - ref for a in AXLES}
            md = r.metadata
            out[name] = {
                "reference_error_max_m_s": float(np.max(ref[sel] - v[sel])),
                "reference_error_mean_m_s": float(np.mean(ref[sel] - v[sel])),
                "slip_vs_true_speed_max_m_s": {str(a): float(true_slip[a][sel].max()) for a in AXLES},
                "slip_vs_reference_max_m_s": {str(a): float(ref_slip[a][sel].max()) for a in AXLES},
                "first_detection_standard_s": md.get("antislip_first_detection_per_axle_s"),
                "first_detection_current_s": md.get("detector_first_detection_per_axle_s"),
                "torque_cuts_s": {str(a): cut_instants(r, p, a, ev[a]) for a in AXLES},
                "tractive_effort_loss_n_s": tractive_effort_loss(r, p, torque, ev[1]),
                "mean_tractive_effort_n": mean_tractive_effort(r, ev[1]),
                "peak_axle_torsion_rad": {
                    str(a): float(oscillation_signals(AxleView(r, a), p).twist_env.max()) for a in AXLES},
                "zone_reached_s": {str(a): ev[a] for a in AXLES},
            }
            out["_series"][name] = {"t": t, "reference_error": ref - v,
                                    "wheel_slip": {a: true_slip[a] for a in AXLES},
                                    "M_lim": {a: np.asarray(r[f"M_lim_{a}"]) for a in AXLES}}
    return out


# -- the whole run ----------------------------------------------------------------------------------------------------


def reproduce_locomotive(
    params: DriveParams,
    out_dir: str | Path,
    quick: bool = False,
    sweep: bool = True,
    workers: int | None = 2,
    dask_address: str | None = None,
    progress: bool | None = None,
    log: Callable[[str], None] | None = None,
    command: str = "raildrive reproduce locomotive",
) -> LocomotiveReproduction:
    """Run everything and write figures, ``report.md`` and ``summary.json`` into ``out_dir``."""
    from ..plotting.locomotive import plot_all_axles, plot_fig22, plot_overview, plot_sweep
    from ..report.locomotive import write_report
    from ..track import load_route
    from .locomotive_sweep import run_curve_sweep

    def say(msg: str) -> None:
        if log is not None:
            log(msg)

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    timing: dict[str, float] = {}
    t0 = time.perf_counter()
    case = route_case(load_route(ROUTE), ROUTE)
    say(f"comparison on {ROUTE}: R {case.radius:g} m, cant {case.cant * 1e3:g} mm, {case.speed * 3.6:.1f} km/h, "
        f"{TRAILING_MASS / 1e3:g} t train, {DURATION_S[quick]:g} s per protection")
    comp = compare_on_route(params, case, DURATION_S[quick])
    say(f"the same with a {HEAVY_TRAIN / 1e3:g} t train")
    heavy = compare_on_route(params, case, DURATION_S[quick], trailing_mass=HEAVY_TRAIN)
    timing["comparison"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    say(f"all axles slipping (leaf film on both rails), {ALL_AXLES_S[quick]:g} s per protection")
    both = all_axles_case(params, ALL_AXLES_S[quick], ramp=ALL_AXLES_RAMP_M)
    timing["all_axles"] = time.perf_counter() - t1
    sweep_rec = None
    if sweep:
        t2 = time.perf_counter()
        say("sweep: radius x friction condition x train mass, standard vs improved")
        sweep_rec = run_curve_sweep(params, out / "sweep", quick=quick, workers=workers, dask_address=dask_address,
                                    progress=progress)
        timing["sweep"] = time.perf_counter() - t2
    figures = [
        plot_fig22(comp, out / FIGURES["fig22"]),
        plot_overview(comp, out / FIGURES["overview"]),
        plot_all_axles(both, out / FIGURES["all_axles"]),
    ]
    if sweep_rec is not None:
        figures.append(plot_sweep(sweep_rec, out / FIGURES["sweep"]))
    timing["total"] = time.perf_counter() - t0
    rep = LocomotiveReproduction(comp, heavy, both, sweep_rec, out, out / "report.md", figures, timing, quick, command)
    write_report(rep, rep.report)
    write_text_atomic(out / "summary.json", json.dumps(rep.to_json(), indent=2) + "\n")
    return rep
