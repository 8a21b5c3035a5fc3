"""False alarms of the current detector with realistic sensors and a DC link with ripple (beyond the study).

The study's detector watches the controller's i_q in normal running; its false-alarm statistic
(:func:`raildrive.reproduce.adhesion_checks.false_alarms`) runs with exact sensors on an ideal DC link. Here the
same normal-running cases run with the measurement chain of a real drive and the 3 kV line filter:

- current sensors (``sensors.current``): offsets +3 A / -2 A (0.3 % of I_PN = 1000 A), gain errors +0.3 % / -0.2 %,
  noise 1 A rms (0.1 % I_PN) per sample, a 14-bit ADC over +-2 kA (LSB 0.24 A);
- the DC link (``dclink``): 3 kV, 12-pulse substation rectifier, line filter 10 mH / 0.3 Ohm / 5 mF per drive
  (f_LC 22.5 Hz; R above the constant-power-load threshold at full power), DC-voltage feed-forward.

The detector is replayed on the i_q the controller measured (the sensors' model applied to the recorded currents,
with the run's noise stream), so its envelope includes the sensor lines at f1 and 2 f1 and the filter's response.
The threshold that keeps false alarms at zero with a margin is ``margin x`` the largest armed envelope seen; the
detection delay in the adhesion-loss scenario is then measured with that threshold (detector monitoring, the same
run), against the delay with the set's threshold and exact sensors.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analysis.detector import controller_samples, replay_detector
from ..parameters.drive import DriveParams
from ..parameters.loader import with_overrides

REALISTIC = {
    "sensors.current": {"offset_a": 3.0, "offset_b": -2.0, "gain_a": 0.003, "gain_b": -0.002, "noise_rms": 1.0,
                        "adc_bits": 14, "full_scale": 2000.0},
}
MARGIN = 1.5  # threshold over the largest normal-running envelope
ARM_MARGIN = 1.1  # the detector arms only while its envelope stays below half the threshold: 0.5 thr >= 1.1 A_max
T_SETTLE = 1.0  # s: the start-up transient of a run is over (the exact-sensor replays arm by 0.5 s)


def realistic_overrides(params: DriveParams) -> dict[str, Any]:
    """Overrides that give ``params`` the realistic sensors and DC link of this check."""
    return {**REALISTIC, "dclink": {"system": "dc-3kV", "U_supply": params.inverter.U_dc, "L": 0.010, "R": 0.3,
                                    "C": 0.005, "rectifier_pulses": 12}}


def measured_iq(result: Any, params: DriveParams, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The controller's measured i_q (A) at its samples: the sensors' model on the recorded true currents.

    The controller's angle at each sample is the one that turns the recorded i_alpha, i_beta into the recorded
    i_1d, i_1q; the noise stream and its counter are the kernel's (one draw pair per control sample from t = 0).
    """
    from ..control.sensors import measure_currents, pack_sensors
    from ..models.excitations import N_XP, N_XS

    t, ia = controller_samples(result, params, "i_1alpha")
    _, ib = controller_samples(result, params, "i_1beta")
    _, i_d = controller_samples(result, params, "i_1d")
    _, i_q = controller_samples(result, params, "i_1q")
    xp, xs = np.zeros(N_XP), np.zeros(N_XS)
    pack_sensors(params.sensors, seed, xp, xs, 0.0, 0.0)
    rot = np.exp(-1j * (np.angle(ia + 1j * ib) - np.angle(i_d + 1j * i_q)))
    out = np.empty(t.size)
    for k in range(t.size):
        ma, mb = measure_currents(xp, xs, ia[k], ib[k])
        out[k] = float(np.imag((ma + 1j * mb) * rot[k]))
    return t, out


def realistic_false_alarms(params: DriveParams, total_s: float, seed: int = 1) -> dict[str, Any]:
    """Normal running with realistic sensors and DC link: detections at the set's threshold, the largest envelope
    after the start-up (``T_SETTLE``), and the threshold that keeps it ``MARGIN`` below and lets the detector arm
    (its arming needs the envelope below half the threshold: ``2 ARM_MARGIN``), whichever is larger."""
    from ..scenarios.loader import validate_scenario
    from ..simulation import simulate
    from ..simulation.wheelset import resolve
    from .adhesion_checks import _armed_from, false_alarm_cases

    p = with_overrides(params, {**realistic_overrides(params), "antislip.enabled": True, "antislip.acts": True,
                                "detector.enabled": True, "detector.acts": False})
    cases, amp_max, amp_ideal_max = [], 0.0, 0.0
    for tree in false_alarm_cases(total_s, seed):
        sc = validate_scenario(tree, tree["name"])
        result = simulate(p, sc)
        pp = resolve(p, sc)
        t, iq_m = measured_iq(result, pp, sc.solver.seed)
        rep = replay_detector(t, iq_m, pp)
        armed = _armed_from(rep, pp)
        amp = float(rep.amplitude[t >= T_SETTLE].max())
        t2, iq_true = controller_samples(result, pp)
        rep_true = replay_detector(t2, iq_true, pp)
        armed_t = _armed_from(rep_true, pp)
        amp_true = float(rep_true.amplitude[t2 >= armed_t].max()) if np.any(t2 >= armed_t) else math.nan
        cuts = np.diff(np.concatenate(([0.0], result["antislip_active"]))) > 0.5
        cases.append({"name": tree["name"], "simulated_s": float(result.metadata["simulated_s"]),
                      "count": rep.detection_count(), "max_amplitude_a": amp,
                      "armed_s": armed if armed < float(t[-1]) else None,
                      "max_amplitude_true_currents_a": amp_true, "standard_count": int(np.count_nonzero(cuts)),
                      "u_dc_min_v": float(np.nanmin(result["u_dc"])), "u_dc_max_v": float(np.nanmax(result["u_dc"]))})
        if math.isfinite(amp):
            amp_max = max(amp_max, amp)
        if math.isfinite(amp_true):
            amp_ideal_max = max(amp_ideal_max, amp_true)
    return {"simulated_s": sum(c["simulated_s"] for c in cases), "count": sum(c["count"] for c in cases),
            "standard_count": sum(c["standard_count"] for c in cases), "max_amplitude_a": amp_max,
            "max_amplitude_true_currents_a": amp_ideal_max, "threshold_a": params.detector.threshold,
            "margin": MARGIN, "arm_margin": ARM_MARGIN,
            "threshold_needed_a": max(MARGIN, 2.0 * ARM_MARGIN) * amp_max,
            "threshold_used_a": max(max(MARGIN, 2.0 * ARM_MARGIN) * amp_max, params.detector.threshold),
            "cases": cases, "sensors": REALISTIC["sensors.current"], "dclink": realistic_overrides(params)["dclink"]}


def realistic_delay(params: DriveParams, scenario: Any, threshold: float) -> dict[str, Any]:
    """Detection delay (s after the loss of adhesion) of the monitoring detector in ``scenario``: exact sensors at
    the set's threshold; realistic sensors and DC link at the set's threshold and at ``threshold``."""
    from ..simulation import simulate
    from ..simulation.wheelset import resolve
    from .adhesion import _event_time

    t_event = _event_time(scenario)
    mon = {"antislip.enabled": True, "antislip.acts": True, "detector.enabled": True, "detector.acts": False}
    out: dict[str, Any] = {"t_event_s": t_event, "threshold_a": threshold,
                           "threshold_set_a": params.detector.threshold}

    def first_after(rep) -> float | None:
        hits = rep.time[rep.detected & (rep.time >= t_event)]
        return float(hits[0] - t_event) if hits.size else None

    def envelope_before(rep) -> float:
        sel = (rep.time >= min(T_SETTLE, 0.5 * t_event)) & (rep.time < t_event)
        return float(rep.amplitude[sel].max()) if sel.any() else math.nan

    p0 = with_overrides(params, mon)
    r0 = simulate(p0, scenario)
    pp0 = resolve(p0, scenario)
    t, iq = controller_samples(r0, pp0)
    rep0 = replay_detector(t, iq, pp0)
    out["delay_exact_s"] = first_after(rep0)
    out["envelope_before_event_exact_a"] = envelope_before(rep0)
    p1 = with_overrides(params, {**mon, **realistic_overrides(params)})
    r1 = simulate(p1, scenario)
    pp1 = resolve(p1, scenario)
    t, iq_m = measured_iq(r1, pp1, scenario.solver.seed)
    rep1 = replay_detector(t, iq_m, pp1)
    out["delay_realistic_set_threshold_s"] = first_after(rep1)
    out["envelope_before_event_realistic_a"] = envelope_before(rep1)
    pp2 = with_overrides(pp1, {"detector.threshold": threshold})
    out["delay_realistic_s"] = first_after(replay_detector(t, iq_m, pp2))
    return out


def write_realistic(params: DriveParams, scenario: Any, total_s: float, out) -> dict[str, Any]:
    """Run both checks and write ``realistic-sensors.json`` and ``realistic-sensors.md`` into ``out``."""
    import json
    from pathlib import Path

    from ..io._atomic import write_text_atomic
    from ..io.jsonsafe import json_safe

    fa = realistic_false_alarms(params, total_s)
    delay = realistic_delay(params, scenario, fa["threshold_used_a"])
    res = {"false_alarms": fa, "detection_delay": delay}
    out = Path(out)
    write_text_atomic(out / "realistic-sensors.json", json.dumps(json_safe(res), indent=1) + "\n")

    def s(x):
        return "never" if x is None else f"{x:.3f} s"

    lines = [
        "# False alarms with realistic sensors and DC link",
        "",
        f"Normal running, {fa['simulated_s']:.0f} s simulated, current sensors {fa['sensors']}, DC link "
        f"{fa['dclink']}. The detector is replayed on the i_q the controller measured.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| detections at the set's threshold {fa['threshold_a']:g} A | {fa['count']} |",
        f"| standard-protection cuts | {fa['standard_count']} |",
        f"| largest envelope after {T_SETTLE:g} s, measured currents | {fa['max_amplitude_a']:.2f} A |",
        f"| largest armed envelope, true currents (same runs) | {fa['max_amplitude_true_currents_a']:.2f} A |",
        f"| threshold: envelope x{fa['margin']:g}, and arming (half the threshold >= x{fa['arm_margin']:g} "
        f"envelope) | {fa['threshold_needed_a']:.2f} A |",
        f"| threshold used (not below the set's) | {fa['threshold_used_a']:.2f} A |",
        f"| detection delay, exact sensors, set threshold | {s(delay['delay_exact_s'])} |",
        f"| detection delay, realistic, set threshold | {s(delay['delay_realistic_set_threshold_s'])} |",
        f"| detection delay, realistic, threshold used | {s(delay['delay_realistic_s'])} |",
        f"| envelope before the event: exact / realistic | {delay['envelope_before_event_exact_a']:.2f} / "
        f"{delay['envelope_before_event_realistic_a']:.2f} A |",
        "",
        "| case | s | detections | envelope (A) | armed at | envelope, true currents (A) | u_dc min-max (V) |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in fa["cases"]:
        armed = "never" if c["armed_s"] is None else f"{c['armed_s']:.2f} s"
        lines.append(f"| {c['name']} | {c['simulated_s']:.0f} | {c['count']} | {c['max_amplitude_a']:.2f} | {armed} | "
                     f"{c['max_amplitude_true_currents_a']:.2f} | {c['u_dc_min_v']:.0f}-{c['u_dc_max_v']:.0f} |")
    write_text_atomic(out / "realistic-sensors.md", "\n".join(lines) + "\n")
    return res
