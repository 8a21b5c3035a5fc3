"""What a run shows, in a few numbers with units: the summary of ``raildrive run``.

:func:`run_summary` extends :meth:`raildrive.simulation.result.Result.summary` (simulated and wall
time, real-time factor, ``metrics``) with what the scenario is about, computed from the result's own
channels and metadata:

- a vehicle or constant-speed run: final speed and distance, the largest torque of every spring and of
  the motor, the largest axle twist, the first time the anti-slip protection and the oscillation
  detector acted, and whether the run ended at the scenario's stop speed;
- a test-bench run (rotor held, machine fed in open loop): the steady operating point over the
  *settled window*, the last half of the run cut to a whole number of supply periods: mean air-gap
  torque and its ripple, phase current (rms), rotor flux, slip, mechanical and electrical power,
  efficiency and power factor, and how settled the window is. Peak spring torques say nothing there
  (the chain is held; the pinion shaft only carries the damper term).

Every metric is a plain number in SI (``metrics``); ``units`` gives each one's unit in the CF form.
"""

from __future__ import annotations

import json
import math
import tomllib
from typing import TYPE_CHECKING, Any

import numpy as np

from ..units import cf_unit

if TYPE_CHECKING:  # pragma: no cover
    from ..simulation.result import Result

__all__ = ["bench_metrics", "metric_unit", "run_summary", "scenario_of"]


def scenario_of(result: Result) -> dict[str, Any]:
    """The run's scenario from its metadata (``scenario_toml`` holds its JSON), or ``{}``."""
    text = result.metadata.get("scenario_toml")
    if not isinstance(text, str) or not text.strip():
        return {}
    try:
        tree = json.loads(text)
    except ValueError:
        return {}
    return tree if isinstance(tree, dict) else {}


def _pole_pairs(result: Result) -> int | None:
    text = result.metadata.get("parameters_toml")
    if not isinstance(text, str):
        return None
    try:
        p = tomllib.loads(text).get("motor", {}).get("pole_pairs")
    except tomllib.TOMLDecodeError:
        return None
    return int(p) if isinstance(p, int) and p > 0 else None


def metric_unit(result: Result, key: str) -> str:
    """Readable unit of a metric of :meth:`Result.summary` (``max_abs_torque_k_R`` -> ``N·m``)."""
    if key.endswith("_first_s"):
        return "s"
    for prefix, suffix in (("max_abs_", ""), ("min_", ""), ("", "_final")):
        if key.startswith(prefix) and key.endswith(suffix):
            name = key[len(prefix) : len(key) - len(suffix)]
            if name in result:
                return result.unit(name)
    return "-"


#: Units of the bench metrics (readable form).
BENCH_UNITS = {
    "torque_mean": "N·m",
    "torque_ripple_pp": "N·m",
    "current_rms": "A",
    "flux_psi_2": "Wb",
    "slip": "-",
    "speed_rotor": "rad/s",
    "supply_frequency": "Hz",
    "power_mechanical": "W",
    "power_electrical": "W",
    "efficiency": "-",
    "power_factor": "-",
    "settled_change": "-",
    "window_start_s": "s",
    "window_end_s": "s",
    "max_abs_M_e": "N·m",
}


def bench_metrics(result: Result, frequency: float | None = None) -> dict[str, float | None]:
    """The steady operating point of a test-bench run.

    Parameters
    ----------
    result : Result
        A run of a scenario with ``mode = "bench"``.
    frequency : float, optional
        Supply frequency (Hz); default the scenario's ``bench.frequency``.

    Returns
    -------
    dict
        Over the settled window (the last half of the run, cut to a whole number of supply periods, so
        that means of rotating quantities carry no partial-period bias): ``torque_mean`` and
        ``torque_ripple_pp`` (peak to peak) of ``M_e`` (N·m); ``current_rms``, the phase current's rms
        value ``|i_1| / sqrt(2)`` (amplitude-invariant Clarke components, A); ``flux_psi_2`` (Wb);
        ``slip = 1 - p omega_R / (2 pi f)`` (-); ``speed_rotor`` (rad/s); ``supply_frequency`` (Hz);
        ``power_mechanical`` = mean of ``M_e omega_R`` and ``power_electrical`` = mean of ``P_dc``, the
        power the supply delivers (W); ``efficiency`` = output / input power (motoring: mechanical /
        electrical; generating: electrical / mechanical; None if their signs differ); ``power_factor`` =
        electrical power / apparent power ``3/2 |u_1| |i_1|``; ``settled_change``, the relative
        difference of the mean torque between the window's two halves (a settled run gives about 0);
        ``window_start_s``, ``window_end_s``; and ``max_abs_M_e``, the peak torque of the whole run
        (the start-up).
    """
    t = result.time_of("M_e")
    if frequency is None:
        frequency = (scenario_of(result).get("bench") or {}).get("frequency")
    out: dict[str, float | None] = dict.fromkeys(BENCH_UNITS)
    out["max_abs_M_e"] = float(np.max(np.abs(result["M_e"]))) if result["M_e"].size else None
    if t.size < 4:
        return out
    t_end = float(t[-1])
    start = t[0] + 0.5 * (t_end - t[0])
    if frequency and frequency > 0:
        periods = math.floor((t_end - start) * frequency)
        if periods >= 1:
            start = t_end - periods / frequency
    sel = t >= start - 1e-12
    half = t >= start + 0.5 * (t_end - start)
    m_e = result["M_e"][sel]
    i_amp = np.hypot(result["i_1alpha"], result["i_1beta"])
    u_amp = np.hypot(result["u_1alpha"], result["u_1beta"])
    omega = result["omega_R"]
    p_mech = float(np.mean((result["M_e"] * omega)[sel]))
    p_el = float(np.mean(result["P_dc"][sel])) if "P_dc" in result else None
    apparent = float(np.mean((1.5 * u_amp * i_amp)[sel]))
    first, second = float(np.mean(result["M_e"][sel & ~half])), float(np.mean(result["M_e"][half]))
    out.update(
        torque_mean=float(np.mean(m_e)),
        torque_ripple_pp=float(np.ptp(m_e)),
        current_rms=float(np.sqrt(np.mean(i_amp[sel] ** 2) / 2.0)),
        flux_psi_2=float(np.mean(result["psi_2"][sel])),
        speed_rotor=float(np.mean(omega[sel])),
        supply_frequency=float(frequency) if frequency else None,
        power_mechanical=p_mech,
        power_electrical=p_el,
        power_factor=(p_el / apparent) if p_el is not None and apparent > 0 else None,
        settled_change=abs(second - first) / max(abs(second), 1e-300),
        window_start_s=float(start),
        window_end_s=t_end,
    )
    p = _pole_pairs(result)
    if p is not None and frequency:
        out["slip"] = 1.0 - p * out["speed_rotor"] / (2.0 * math.pi * frequency)
    if p_el is not None and p_mech * p_el > 0:
        out["efficiency"] = p_mech / p_el if p_el > 0 else p_el / p_mech
    return out


def run_summary(result: Result, result_file: str | None = None) -> dict[str, Any]:
    """The summary of ``raildrive run``: :meth:`Result.summary` plus what the scenario is about.

    Parameters
    ----------
    result : Result
        The run.
    result_file : str, optional
        Where it was written (the key ``result_file``).

    Returns
    -------
    dict
        ``simulated_s``, ``wall_s``, ``realtime_factor``, ``samples``, ``fast_samples`` and
        ``metrics`` (name -> number in SI, as :meth:`Result.summary`; for a bench run the bench metrics
        of :func:`bench_metrics` instead of the peaks of the held chain), plus ``units`` (metric -> CF
        unit), ``scenario``, ``params``, ``mode``, ``duration_s`` (the scenario's), ``stopped_at_speed``
        (the run ended at the scenario's stop speed before its duration), ``stop_speed`` (m/s or None)
        and ``result_file``.
    """
    summary = result.summary()
    scenario = scenario_of(result)
    mode = scenario.get("mode", "vehicle")
    if mode == "bench":
        metrics = bench_metrics(result)
        units = {k: BENCH_UNITS[k] for k in metrics}
    else:
        metrics = summary["metrics"]
        units = {k: metric_unit(result, k) for k in metrics}
    summary["metrics"] = metrics
    summary["units"] = {k: cf_unit(u) for k, u in units.items()}
    summary.update(
        scenario=result.metadata.get("scenario_name"),
        params=result.metadata.get("params_name"),
        mode=mode,
        duration_s=scenario.get("duration"),
        stopped_at_speed=bool(result.metadata.get("stopped_at_speed", False)),
        stop_speed=scenario.get("stop_speed"),
        result_file=result_file,
    )
    return summary
