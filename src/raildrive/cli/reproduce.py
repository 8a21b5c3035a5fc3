"""``raildrive reproduce NAME``: run, analyse and draw one of the study's results.

The options and the terminal output are here; the study's module (:mod:`raildrive.reproduce.resonance`,
:mod:`raildrive.reproduce.adhesion`) is imported only when it runs, so that the command line starts without
loading the simulation.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
from typing import Any

from ._common import add_executor_options, add_json_option, add_param_options, params_from_args, print_json

#: name -> (short help, description, help of --quick, smallest worker count)
STUDIES = {
    "resonance": (
        "PWM resonance of the 5th eigenfrequency and its removal by k_R (section 3.1, Figures 11-17)",
        "Section 3.1 of the study: Campbell diagram, acceleration 0-86 km/h through the PWM resonance of the "
        "5th eigenfrequency, its window and FFT, harmonic magnitudes against speed, and the k_R stiffness "
        "study (85-205 %) as a sweep. Writes PNG figures, report.md and summary.json into --out.",
        "3 stiffness points, accelerations from 66 km/h, short constant-speed runs",
        1,
    ),
    "adhesion": (
        "loss of adhesion on one wheel, axle torsion in the motor current, anti-slip (sections 3.2-3.3)",
        "Sections 3.2-3.3 of the study: loss of adhesion on one wheel, the self-excited drivetrain torsion, its "
        "trace in the motor current (Figures 18-20), the amplitude relation current vs axle (Figure 21, a sweep "
        "that also writes the detector's calibration) and the standard against the improved anti-slip "
        "protection (Figure 22), run long enough to show how each protection goes on; beyond the study: false "
        "alarms in normal running and the peak axle torque against the press fit. Writes PNG figures, "
        "report.md, summary.json and amplitude_fits.json into --out.",
        "a 20 s comparison instead of 40 s, a small sweep (2 configurations, 2 torques, 86 km/h), 20 s of normal "
        "running, no sensitivity study",
        0,
    ),
    "locomotive": (
        "the locomotive in a curve: one axle self-excites, standard vs improved protection (Fig. 22, Sect. 3.3)",
        "Sect. 3.3 / Fig. 22 of the study on the whole Bo'Bo' locomotive running through a curve (route "
        "curve-300m-leaves): standard against improved (current detector) protection, figures per axle, report.md "
        "with the study-vs-raildrive table; beyond the study: all axles slipping together and a sweep of curve "
        "radius x friction condition x train mass. Writes PNG figures, report.md and summary.json into --out.",
        "8 s per protection instead of 20 s, a 1 x 2 x 1 sweep of 7 s runs",
        0,
    ),
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="reproduce a result of the study: " + ", ".join(STUDIES))
    rsub = p.add_subparsers(dest="study", metavar="STUDY", parser_class=type(p))
    for name, (short, description, quick, min_workers) in STUDIES.items():
        q = rsub.add_parser(name, help=short, description=description)
        add_param_options(q)
        add_json_option(q)
        q.add_argument("--out", metavar="DIR", default=f"reproduce-{name}",
                       help=f"output folder (default: reproduce-{name})")
        q.add_argument("--quick", action="store_true", help=quick)
        add_executor_options(q, what="the sweeps", min_workers=min_workers)
        if name == "locomotive":
            q.add_argument("--no-sweep", action="store_true", help="skip the radius x friction x mass sweep")
        if name == "adhesion":
            q.add_argument("--realistic-sensors", action="store_true",
                           help="also count false alarms with realistic current sensors and a 3 kV DC link, and "
                                "the threshold and detection delay that keep them at zero (realistic-sensors.md)")
        q.set_defaults(func=_runner(name))


def _runner(name: str):
    def run(args: argparse.Namespace) -> int:
        return {"resonance": _resonance, "adhesion": _adhesion, "locomotive": _locomotive}[name](args)

    return run


def _log(msg: str) -> None:
    print(f"raildrive: {msg}", file=sys.stderr, flush=True)


def _command(name: str) -> str:
    """The command line as typed, for the report (the plain command when not run as ``raildrive``)."""
    if sys.argv and sys.argv[0].endswith("raildrive"):
        return "raildrive " + " ".join(sys.argv[1:])
    return f"raildrive reproduce {name}"


def _resonance(args: argparse.Namespace) -> int:
    """``raildrive reproduce resonance``; returns the exit code."""
    study = importlib.import_module("raildrive.reproduce.resonance")
    params = params_from_args(args)
    study.check_params(params)
    rep = study.reproduce_resonance(
        params,
        args.out,
        quick=args.quick,
        workers=args.workers,
        dask_address=args.dask,
        progress=args.progress,
        log=None if args.json else _log,
        command=_command("resonance"),
    )
    if args.json:
        print_json(rep.to_json())
        return 0
    nom = rep.nominal
    crit = rep.criteria()
    print(
        f"resonance: {nom.window.f_peak:.1f} Hz (5th eigenfrequency {nom.eigenfrequency_hz:.1f} Hz) at "
        f"{nom.time_s:.2f} s, {nom.speed * 3.6:.1f} km/h, line {nom.line.label} ({nom.line.kind}), "
        f"FFT {nom.window.magnitude:.0f} N·m, amplitude {nom.envelope:.0f} N·m"
    )
    for c in rep.stiffness:
        print(
            f"  k_R {c.ratio:5.0%}: f5 {c.eigenfrequency_5_hz:6.1f} Hz, FFT {c.fft_magnitude:6.1f} N·m "
            f"({c.fft_magnitude / rep.reference.fft_magnitude:4.2f}), amplitude {c.envelope:6.1f} N·m "
            f"({c.envelope / rep.reference.envelope:4.2f}) at {c.speed * 3.6:5.1f} km/h"
        )
    env = crit["envelope"]

    def yes(flag: Any) -> str:
        return "–" if flag is None else ("yes" if flag else "no")

    print(
        f"amplitude: half at 85 %: {yes(env['half_at_85'])}, half at every ratio >= 120 %: "
        f"{yes(env['half_at_120_and_above'])}, falls with stiffness above nominal: "
        f"{yes(env['falls_with_stiffness_above_nominal'])}"
    )
    print(f"report: {rep.report}  ({len(rep.figures)} figures, {rep.timing.get('total', 0):.0f} s)")
    return 0


#: How a protection's run ends (``ProtectionOutcome.verdict``), in words for the terminal.
_VERDICT = {
    "holds": "held after one cut",
    "recurs": "the oscillation returns after each re-application",
    "grows": "the oscillation grows from cut to cut",
    "never-reacts": "no cut",
}


def _fit_text(fit: dict[str, Any]) -> str:
    """One amplitude fit for the terminal: the slope and R², or why there is none."""
    n = int(fit.get("n", 0))
    slope = fit.get("slope")
    if n == 0:
        return "no case self-excites (0 points)"
    if slope is None or not math.isfinite(slope):
        return f"too few points for a fit ({n})"
    return f"slope {slope * 1e-3:.3g} A/mrad, R² {fit['r2']:.3f} ({n} points)"


def _adhesion(args: argparse.Namespace) -> int:
    """``raildrive reproduce adhesion``; returns the exit code."""
    study = importlib.import_module("raildrive.reproduce.adhesion")
    params = params_from_args(args)
    study.check_params(params)
    rep = study.reproduce_adhesion(
        params,
        args.out,
        quick=args.quick,
        workers=args.workers,
        dask_address=args.dask,
        progress=args.progress,
        log=None if args.json else _log,
        command="raildrive reproduce adhesion" + (" --quick" if args.quick else "")
        + (" --realistic-sensors" if args.realistic_sensors else ""),
        realistic_sensors=args.realistic_sensors,
    )
    if args.json:
        print_json(rep.to_json())
        return 0
    c = rep.comparison
    for run in (c.standard, c.improved):
        j = run.to_json()
        rt = j["reaction_time_s"]
        o = run.outcome
        print(
            f"{run.name:9s}: reacts {'never' if rt is None else f'{rt:.2f} s'} after the change "
            f"({j['trigger'] or 'no trigger'}), peak torsion {j['peak_torsion_rad'] * 1e3:.2f} mrad, peak axle "
            f"torque {j['peak_axle_torque_nm'] / 1e3:.1f} kN·m, oscillation {j['oscillation_duration_s']:.2f} s; "
            f"{len(o.episodes)} torque cuts in {o.end_s - run.t_event:.0f} s ({_VERDICT[o.verdict]})"
        )
    print(f"frequency: axle {c.f_mechanical_hz:.2f} Hz, current {c.f_current_hz:.2f} Hz")
    for f in rep.fits:
        print(f"fit {f['configuration']}: {_fit_text(f)}")
    fa = rep.false_alarm
    print(f"false alarms: {fa['count']} in {fa['simulated_s']:.0f} s of normal running")
    print("criteria: " + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in rep.criteria().items()))
    print(f"report: {rep.report}  ({len(rep.figures)} figures, {rep.timing.get('total', 0):.0f} s)")
    return 0


def _locomotive(args: argparse.Namespace) -> int:
    """``raildrive reproduce locomotive``; returns the exit code."""
    study = importlib.import_module("raildrive.reproduce.locomotive")
    params = params_from_args(args)
    study.check_params(params)
    rep = study.reproduce_locomotive(
        params,
        args.out,
        quick=args.quick,
        sweep=not args.no_sweep,
        workers=args.workers,
        dask_address=args.dask,
        progress=args.progress,
        log=None if args.json else _log,
        command="raildrive reproduce locomotive" + (" --quick" if args.quick else ""),
    )
    if args.json:
        print_json(rep.to_json())
        return 0
    c = rep.comparison
    print(f"case: R {c.case.radius:g} m, cant {c.case.cant * 1e3:g} mm, {c.case.speed * 3.6:.1f} km/h, "
          f"'{c.case.condition}' on the {c.case.rail} rail ({c.case.route})")
    for run in (c.standard, c.improved):
        v = run.values
        rt = v["reaction_time_s"]
        print(f"{run.name:9s}: axle {v['oscillating_axle']}, reacts {'never' if rt is None else f'{rt:.2f} s'} "
              f"after the zone ({v['trigger'] or 'no trigger'}), peak twist {v['peak_axle_torsion_rad'] * 1e3:.3f} "
              f"mrad, peak axle torque {v['peak_axle_torque_nm'] / 1e3:.1f} kN·m, effort withheld "
              f"{v['tractive_effort_loss_n_s'] / 1e3:.1f} kN·s")
    adv = c.reaction_advance_s
    print(f"reaction advance {'–' if adv is None else f'{adv:.2f} s'}, amplitude ratio {c.amplitude_ratio:.2f}")
    print(f"report: {rep.report}  ({len(rep.figures)} figures, {rep.timing.get('total', 0):.0f} s)")
    return 0
