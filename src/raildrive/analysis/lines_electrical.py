"""Campbell line families of the electrical excitations: pulse patterns, DC link, sensors.

Each family is ``family(params, v) -> list[LineCurve]`` with ``v`` the vehicle speed grid (m/s) and each curve's
frequency NaN where the line does not exist (outside its pulse pattern's range of f1). Kinds: ``pwm-current``,
``pwm-torque``, ``dc-link``, ``sensor``. f1 is :func:`raildrive.analysis.campbell.supply_frequency`; the stage
of the modulation schedule at each speed is taken without hysteresis (the up-shift thresholds).

Lines (``docs/theory/inverter.md``, ``dclink.md``, ``sensors.md``):

- asynchronous carrier f_c: currents ``f_c +- 2 f1``, ``2 f_c +- f1``; torque ``f_c +- 3 f1``, ``2 f_c``,
  ``2 f_c +- 6 f1`` (the flux-frame images of the current sidebands);
- synchronous P pulses (P an odd multiple of 3) and six-step: currents ``(6k +- 1) f1``, torque ``6k f1`` for the
  6k nearest P and 2P (six-step: 6, 12, 18); dead time adds ``6 f1`` torque in the asynchronous range;
- DC link: 3 kV, the filter resonance ``f_LC`` and the rectifier's ``p f_grid``, ``2 p f_grid`` (constant); AC, the
  4QC's ``2 f_L`` (constant) in the torque and the currents' sidebands ``f1 +- 2 f_L``;
- current sensors: offset ``f1``, gain mismatch ``2 f1`` (torque).
"""

from __future__ import annotations

import math

import numpy as np

from ..parameters.drive import DriveParams
from .campbell import LineCurve, supply_frequency


def _stages(params: DriveParams) -> list[tuple[str, int, float, float]]:
    """``(mode, pulses, f1_lo, f1_hi)`` of each stage (the carrier alone at every f1 without a schedule)."""
    st = params.inverter.pulse_schedule
    if not st:
        return [("async", 0, 0.0, math.inf)]
    out, lo = [], 0.0
    for s in st:
        hi = s.f1_max if s.f1_max is not None else math.inf
        out.append((s.mode, s.pulses or 0, lo, hi))
        lo = hi
    return out


def sync_torque_orders(P: int) -> list[int]:
    """Orders 6k of the strongest torque lines of a synchronous pattern with P pulses: the 6k nearest P and 2P."""
    if P <= 1:
        return [6, 12, 18]
    orders = {6 * math.floor(P / 6), 6 * math.ceil(P / 6), 6 * round(2 * P / 6)}
    return sorted(o for o in orders if o > 0)


def pwm_lines(params: DriveParams, v: np.ndarray) -> list[LineCurve]:
    """Current and torque lines of every stage of the modulation schedule over its range of f1."""
    v = np.asarray(v, dtype=float)
    f1 = np.asarray(supply_frequency(params, v), dtype=float) * np.ones_like(v)
    fc = params.inverter.f_carrier
    out: list[LineCurve] = []
    for mode, P, lo, hi in _stages(params):
        inside = (f1 >= lo) & (f1 < hi)

        def line(label: str, kind: str, f: np.ndarray, inside=inside) -> LineCurve:
            return LineCurve(label, kind, np.where(inside & (f > 0), f, np.nan))

        if mode == "async":
            for sgn, s in ((-1, "-"), (1, "+")):
                out.append(line(f"f_PWM {s} 2f1", "pwm-current", fc + sgn * 2 * f1))
                out.append(line(f"2f_PWM {s} f1", "pwm-current", 2 * fc + sgn * f1))
                out.append(line(f"f_PWM {s} 3f1", "pwm-torque", fc + sgn * 3 * f1))
                out.append(line(f"2f_PWM {s} 6f1", "pwm-torque", 2 * fc + sgn * 6 * f1))
            out.append(line("2f_PWM", "pwm-torque", 2 * fc + 0 * f1))
            if params.inverter.dead_time > 0:
                out.append(line("dead time 6f1", "pwm-torque", 6 * f1))
        else:
            name = f"sync {P}P" if mode == "sync" else "six-step"
            for o in sync_torque_orders(P if mode == "sync" else 1):
                out.append(line(f"{name} {o}f1", "pwm-torque", o * f1))
                for n in (o - 1, o + 1):
                    out.append(line(f"{name} {n}f1 (current)", "pwm-current", n * f1))
    return out


def dclink_lines(params: DriveParams, v: np.ndarray, system: str | None = None) -> list[LineCurve]:
    """Lines of the DC link (its system, or ``system`` given); none for an ideal link without ripple."""
    v = np.asarray(v, dtype=float)
    f1 = np.asarray(supply_frequency(params, v), dtype=float) * np.ones_like(v)
    link = params.dclink
    if system is None and link is None:
        if params.inverter.dc_ripple_amplitude > 0:
            fr = params.inverter.dc_ripple_frequency
            return [LineCurve(f"DC ripple {fr:g} Hz", "dc-link", np.full_like(v, fr))]
        return []
    system = system or link.system
    out = []
    if system == "dc-3kV":
        if link is not None:
            out.append(LineCurve(f"line filter f_LC {link.f_LC:.1f} Hz", "dc-link", np.full_like(v, link.f_LC)))
            p, fg = link.rectifier_pulses, link.grid_frequency
        else:
            p, fg = 12, 50.0
        for n in (p, 2 * p):
            out.append(LineCurve(f"rectifier {n * fg:g} Hz", "dc-link", np.full_like(v, n * fg)))
    else:
        f_l = 50.0 / 3.0 if system == "ac-15kV-16.7Hz" else 50.0
        fr = 2 * f_l
        out.append(LineCurve(f"4QC 2f_L {fr:.1f} Hz", "dc-link", np.full_like(v, fr)))
        out.append(LineCurve(f"f1 - {fr:.1f} Hz (current)", "dc-link", np.where(f1 > fr, f1 - fr, np.nan)))
        out.append(LineCurve(f"f1 + {fr:.1f} Hz (current)", "dc-link", f1 + fr))
    return out


def sensor_lines(params: DriveParams, v: np.ndarray) -> list[LineCurve]:
    """Torque lines of current-sensor offset (f1) and gain mismatch (2 f1)."""
    f1 = np.asarray(supply_frequency(params, np.asarray(v, dtype=float)), dtype=float) * np.ones_like(v)
    return [LineCurve("sensor offset f1", "sensor", f1), LineCurve("sensor gain 2f1", "sensor", 2 * f1)]


def scheduled_pwm_lines(params: DriveParams, v: np.ndarray) -> list[LineCurve]:
    """:func:`pwm_lines` when the inverter has a modulation schedule; none for the carrier alone, whose lines the
    diagram draws in closed form (:func:`raildrive.analysis.campbell.excitation_lines`)."""
    return pwm_lines(params, v) if params.inverter.pulse_schedule else []


def measured_sensor_lines(params: DriveParams, v: np.ndarray) -> list[LineCurve]:
    """:func:`sensor_lines` when the set's current sensors have an offset or a gain error; none for exact ones."""
    cur = params.sensors.current if params.sensors is not None else None
    if cur is None or not (cur.offset_a or cur.offset_b or cur.gain_a or cur.gain_b):
        return []
    return sensor_lines(params, v)


def electrical_lines(params: DriveParams, v: np.ndarray) -> list[LineCurve]:
    """Every electrical family: pulse patterns, DC link, sensors."""
    return [*pwm_lines(params, v), *dclink_lines(params, v), *sensor_lines(params, v)]
