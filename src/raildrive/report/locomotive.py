"""``report.md`` of ``raildrive reproduce locomotive``: every number and verdict from the run it describes."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .markdown import Markdown, fmt


def _s(x: Any, spec: str = ".2f", unit: str = " s") -> str:
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:{spec}}{unit}"


def verdicts(rep: Any) -> dict[str, bool | None]:
    """The study's claims, judged on this run (None where the run cannot say)."""
    c = rep.comparison
    adv = c.reaction_advance_s
    ratio = c.amplitude_ratio
    std, imp = c.standard.values, c.improved.values
    return {
        "a wheelset self-excites (axle amplitude above 0.1 mrad before the first cut)":
            std["oscillation_start_s"] is not None and (not std["torque_cuts_s"]
                                                        or std["oscillation_start_s"] < std["torque_cuts_s"][0]),
        "the improved protection reacts earlier": None if adv is None else adv > 0.0,
        "the improved protection reacts 0.1-0.3 s earlier (study: about 0.2 s)": None if adv is None else
            0.1 <= adv <= 0.3,
        "the improved protection keeps the amplitude at 10-30 % of the standard's (study: about 20 %)":
            None if not math.isfinite(ratio) else 0.1 <= ratio <= 0.3,
        "the current detector triggers the improved run's cut": imp["trigger"] == "current detector",
    }


def write_report(rep: Any, path: str | Path) -> Path:
    c = rep.comparison
    std, imp = c.standard.values, c.improved.values
    case = c.case
    md = Markdown()
    md.heading("The study's Fig. 22 on the locomotive in a curve: standard against improved anti-slip protection")
    md.paragraph(f"Command: `{rep.command}`{' (quick)' if rep.quick else ''}. Simulated "
                 f"{std['simulated_s']:.1f} s per protection; wall time {rep.timing.get('total', 0):.0f} s.")
    md.paragraph(
        f"Route `{case.route}`: radius {case.radius:g} m, cant {case.cant * 1e3:g} mm, "
        f"{case.speed * 3.6:.1f} km/h (the speed at 100 mm cant deficiency), '{case.condition}' on the "
        f"{case.rail} rail from {case.zone_start:g} m; the locomotive-adhesion-loss train (2080 t on 10 per "
        f"mille, 8 kN·m per drive), axle 1 at {case.route_start:.1f} m at t = 0. No wheel load or friction is "
        "typed in: loads, attitude and creepages come from the curve, the friction from the route's zone.")
    md.heading("Study against raildrive", 2)
    rows = [
        ["oscillating axle", "one wheelset", f"axle {std['oscillating_axle']}", f"axle {imp['oscillating_axle']}"],
        ["axle reaches the zone", "(15 s: friction change)", _s(std["event_s"]), _s(imp["event_s"])],
        ["oscillation start (0.1 mrad)", "15.5 s", _s(std["oscillation_start_s"]), _s(imp["oscillation_start_s"])],
        ["oscillation end", "17.75 s", _s(std["oscillation_end_s"]), _s(imp["oscillation_end_s"])],
        ["oscillation above 0.1 mrad", "2.25 s", _s(std["oscillation_duration_s"]),
         _s(imp["oscillation_duration_s"])],
        ["reaction after the zone", "≈ 2 s", _s(std["reaction_time_s"]), _s(imp["reaction_time_s"])],
        ["trigger", "slip / current", fmt(std["trigger"]), fmt(imp["trigger"])],
        ["peak axle-twist amplitude", "–", _s(std["peak_axle_torsion_rad"] * 1e3, ".3f", " mrad"),
         _s(imp["peak_axle_torsion_rad"] * 1e3, ".3f", " mrad")],
        ["peak axle torque", "–", _s(std["peak_axle_torque_nm"] * 1e-3, ".1f", " kN·m"),
         _s(imp["peak_axle_torque_nm"] * 1e-3, ".1f", " kN·m")],
        ["tractive effort withheld", "–", _s(std["tractive_effort_loss_n_s"] * 1e-3, ".1f", " kN·s"),
         _s(imp["tractive_effort_loss_n_s"] * 1e-3, ".1f", " kN·s")],
        ["reaction advance (improved)", "≈ 0.2 s", _s(c.reaction_advance_s), ""],
        ["amplitude ratio improved / standard", "≈ 20 %", _s(c.amplitude_ratio * 100, ".0f", " %"), ""],
    ]
    md.table(["quantity", "study", "standard", "improved"], rows)
    md.heading("Verdicts (from this run)", 2)
    md.bullets(f"{k}: **{'–' if v is None else ('yes' if v else 'no')}**" for k, v in verdicts(rep).items())
    md.paragraph(
        "Amplitudes are the Hilbert envelope of the axle twist (k_A) in the detector's band; the oscillation start "
        "is where it first passes 0.1 mrad after the axle reaches the zone, its end where it has died out after "
        "the first torque cut. Reaction = the first torque cut on that axle after it reaches the zone. "
        "Tractive effort withheld = sum over the axles of the integral of (request - torque limit) i / r after "
        "axle 1 reaches the zone.")
    md.heading("Per axle (standard run)", 2)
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
    md.image("fig22-locomotive.png", "Fig. 22 on the locomotive")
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
        fa_c = sum(1 for r in dry if math.isfinite(r["detection:current"]))
        fa_s = sum(1 for r in dry if math.isfinite(r["detection:standard"]))
        helps = [r for r in rep.sweep["cases"] if r["protection"] == "improved"
                 and math.isfinite(r["detection:current"])
                 and (not math.isfinite(r["detection:standard"]) or r["detection:current"] < r["detection:standard"])]
        md.paragraph(f"False alarms on dry rail in the curve with irregularity: current detector {fa_c} of "
                     f"{len(dry)} dry runs, standard protection {fa_s} of {len(dry)}. Cases where the current "
                     f"detector detects before the standard criteria: {len(helps)}.")
        md.image("sweep.png", "sweep")
    return md.write(path)
