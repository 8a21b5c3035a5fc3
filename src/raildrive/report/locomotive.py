"""``report.md`` of ``raildrive reproduce locomotive``: every number and verdict from the run it describes."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .markdown import Markdown, fmt


def _s(x: Any, spec: str = ".2f", unit: str = " s") -> str:
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:{spec}}{unit}"


def _finite(x: Any) -> bool:
    return x is not None and math.isfinite(x)


def verdicts(c: Any) -> dict[str, bool | None]:
    """The study's claims, judged on one comparison of this run (None where the run cannot say)."""
    adv = c.reaction_advance_s
    ratio = c.amplitude_ratio
    std, imp = c.standard.values, c.improved.values
    earlier = adv > 0.0 if adv is not None else (True if imp["reaction_time_s"] is not None else None)
    return {
        "a wheelset self-excites (axle amplitude above 0.1 mrad before any cut)":
            std["peak_torsion_before_cut_rad"] > 1e-4,
        "the standard protection reacts": std["reaction_time_s"] is not None,
        "the improved protection reacts earlier": earlier,
        "the improved protection reacts 0.1-0.3 s earlier (study: about 0.2 s)": None if adv is None else
            0.1 <= adv <= 0.3,
        "the improved protection keeps the amplitude at 10-30 % of the standard's (study: about 20 %)":
            None if not math.isfinite(ratio) else 0.1 <= ratio <= 0.3,
        "the improved protection shortens the oscillation":
            imp["oscillation_duration_s"] < std["oscillation_duration_s"],
        "the current detector triggers the improved run's cut": imp["trigger"] == "current detector",
    }


def _comparison(md: Markdown, c: Any) -> None:
    std, imp = c.standard.values, c.improved.values

    def both(key: str, spec: str = ".2f", unit: str = " s", scale: float = 1.0) -> list[str]:
        return [_s(None if v[key] is None else v[key] * scale, spec, unit) for v in (std, imp)]

    rows = [
        ["oscillating axle", "one wheelset", f"axle {std['oscillating_axle']}", f"axle {imp['oscillating_axle']}"],
        ["axle reaches the zone", "(15 s: friction change)", *both("event_s")],
        ["oscillation start (0.1 mrad)", "15.5 s", *both("oscillation_start_s")],
        ["oscillation end", "17.75 s", *both("oscillation_end_s")],
        ["oscillation above 0.1 mrad", "2.25 s", *both("oscillation_duration_s")],
        ["reaction after the zone", "≈ 2 s", *both("reaction_time_s")],
        ["trigger", "slip / current", fmt(std["trigger"]), fmt(imp["trigger"])],
        ["peak axle-twist amplitude", "–", *both("peak_axle_torsion_rad", ".3f", " mrad", 1e3)],
        ["of it before the first cut (self-excited)", "–", *both("peak_torsion_before_cut_rad", ".3f", " mrad", 1e3)],
        ["peak axle torque", "–", *both("peak_axle_torque_nm", ".1f", " kN·m", 1e-3)],
        ["detector envelope before the first cut", "–",
         *[f"{v['detector_envelope_before_cut_a']:.2f} A (threshold {v['detector_threshold_a']:g} A)"
           for v in (std, imp)]],
        ["tractive effort withheld", "–", *both("tractive_effort_loss_n_s", ".1f", " kN·s", 1e-3)],
        ["reaction advance (improved)", "≈ 0.2 s", _s(c.reaction_advance_s), ""],
        ["amplitude ratio improved / standard", "≈ 20 %", _s(c.amplitude_ratio * 100, ".0f", " %"), ""],
    ]
    md.table(["quantity", "study", "standard", "improved"], rows)
    md.paragraph("Verdicts (from this run):")
    md.bullets(f"{k}: **{'–' if v is None else ('yes' if v else 'no')}**" for k, v in verdicts(c).items())


def write_report(rep: Any, path: str | Path) -> Path:
    c = rep.comparison
    std = c.standard.values
    case = c.case
    md = Markdown()
    md.heading("The study's Fig. 22 on the locomotive in a curve: standard against improved anti-slip protection")
    md.paragraph(f"Command: `{rep.command}`{' (quick)' if rep.quick else ''}. Simulated "
                 f"{std['simulated_s']:.1f} s per protection; wall time {rep.timing.get('total', 0):.0f} s.")
    md.paragraph(
        f"Route `{case.route}`: radius {case.radius:g} m, cant {case.cant * 1e3:g} mm, "
        f"{case.speed * 3.6:.1f} km/h (the speed at 100 mm cant deficiency), '{case.condition}' on the "
        f"{case.rail} rail from {case.zone_start:g} m; 8 kN·m per drive on 10 per mille, axle 1 at "
        f"{case.route_start:.1f} m at t = 0. No wheel load or friction is typed in: loads, attitude and "
        "creepages come from the curve, the friction from the route's zone.")
    md.heading(f"Study against raildrive: {c.trailing_mass / 1e3:g} t train", 2)
    _comparison(md, c)
    md.paragraph(
        "Amplitudes are the Hilbert envelope of the axle twist (k_A) in the detector's band; the oscillation start "
        "is where it first passes 0.1 mrad after the axle reaches the zone, its end where it has died out after "
        "the first torque cut (the end of the record if it never does). Reaction = the first torque cut on that "
        "axle after it reaches the zone. Tractive effort withheld = sum over the axles of the integral of "
        "(request - torque limit) i / r after axle 1 reaches the zone.")
    md.image("fig22-locomotive.png", "Fig. 22 on the locomotive")
    h = rep.heavy
    md.heading(f"The same with a {h.trailing_mass / 1e3:g} t train", 2)
    _comparison(md, h)
    md.heading(f"Per axle (standard run, {c.trailing_mass / 1e3:g} t train)", 2)
    md.table(
        ["axle", "reaches zone", "min wheel load", "in protection", "peak axle torque", "peak twist",
         "slip W1 / W2 (median)", "mu W1 / W2 (median)", "angle of attack", "cuts"],
        [[a["axle"], _s(a["zone_reached_s"]), _s(a["min_wheel_load_n"] * 1e-3, ".1f", " kN"),
          _s(a["time_in_protection_s"]), _s(a["peak_axle_torque_nm"] * 1e-3, ".1f", " kN·m"),
          _s(a["peak_axle_torsion_rad"] * 1e3, ".3f", " mrad"),
          f"{a['median_slip_W1_m_s']:.3f} / {a['median_slip_W2_m_s']:.3f} m/s",
          f"{a['median_mu_W1']:.3f} / {a['median_mu_W2']:.3f}", _s(a["angle_of_attack_rad"] * 1e3, ".2f", " mrad"),
          ", ".join(f"{x:.2f}" for x in a["torque_cuts_s"]) or "–"]
         for a in c.standard.axles])
    md.image("run-overview.png", "slip, wheel loads and speeds")
    b = rep.all_axles
    md.heading("All axles slip together (leaf film on both rails over the arc)", 2)
    rows = []
    for name in ("standard", "improved"):
        r = b[name]
        rows.append([name, _s(r["reference_error_max_m_s"], ".3f", " m/s"),
                     ", ".join(_s(r["slip_vs_true_speed_max_m_s"][str(a)], ".2f", "") for a in (1, 2, 3, 4)),
                     ", ".join(_s(x, ".2f", "") for x in r["first_detection_standard_s"]),
                     ", ".join(_s(x, ".2f", "") for x in r["first_detection_current_s"]),
                     _s(r["tractive_effort_loss_n_s"] * 1e-3, ".1f", " kN·s"),
                     _s(r["mean_tractive_effort_n"] * 1e-3, ".1f", " kN")])
    md.table(["protection", "reference - true speed (max)", "wheel - true speed, axles 1-4 (max, m/s)",
              "standard detection per axle (s)", "current detection per axle (s)", "effort withheld",
              "mean tractive effort"], rows)
    md.paragraph(f"Axle 1 reaches the zone at {b['standard']['zone_reached_s']['1']:.2f} s.")
    md.image("all-axles-slip.png", "all axles slipping")
    if rep.sweep is not None:
        g = rep.sweep["grid"]
        md.heading("Sweep", 2)
        md.paragraph(f"Grid: radius {g['radius_m']} m x condition {g['condition']} (inner rail) x train "
                     f"{g['trailing_mass_t']} t x protection, {g['cases']} cases of {g['duration_s']:g} s; times "
                     "after axle 1 reaches the zone. On dry rail every detection is a false alarm.")
        md.table(["R (m)", "km/h", "condition", "train (t)", "protection", "det. standard", "det. current",
                  "first cut", "cuts", "peak twist (mrad)", "peak axle torque (kN·m)", "withheld (kN·s)",
                  "mean effort (kN)"],
                 [[f"{r['radius_m']:g}", f"{r['speed_kmh']:.0f}", r["condition"], f"{r['trailing_mass_t']:g}",
                   r["protection"], _s(r["detection:standard"], ".2f", ""), _s(r["detection:current"], ".2f", ""),
                   _s(r["reaction:first"], ".2f", ""), f"{r['cuts:count']:.0f}", f"{r['peak:torsion'] * 1e3:.3f}",
                   f"{r['peak:torque'] * 1e-3:.1f}", f"{r['loss:tractive_effort'] * 1e-3:.1f}",
                   f"{r['mean:tractive_effort'] * 1e-3:.1f}"]
                  for r in sorted(rep.sweep["cases"], key=lambda r: (r["radius_m"], r["condition"],
                                                                     r["trailing_mass_t"], r["protection"]))])
        dry = [r for r in rep.sweep["cases"] if r["condition"] == "dry"]
        fa_c = sum(1 for r in dry if _finite(r["detection:current"]))
        fa_s = sum(1 for r in dry if _finite(r["detection:standard"]))
        helps = [r for r in rep.sweep["cases"] if r["protection"] == "improved"
                 and _finite(r["detection:current"])
                 and (not _finite(r["detection:standard"]) or r["detection:current"] < r["detection:standard"])]
        md.paragraph(f"False alarms on dry rail in the curve with irregularity: current detector {fa_c} of "
                     f"{len(dry)} dry runs, standard protection {fa_s} of {len(dry)}. Cases where the current "
                     f"detector detects before the standard criteria: {len(helps)}.")
        md.image("sweep.png", "sweep")
    return md.write(path)
