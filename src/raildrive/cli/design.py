"""``raildrive design stiffness --element NAME``: the stiffness range of a spring that avoids resonances.

1. Line magnitudes in the motor torque from constant-speed runs at six speeds up to ``--speed-max``
   (skipped with ``--min-excitation 0``: then every line counts everywhere).
2. :func:`raildrive.design.design_stiffness`: the ratios of the element's stiffness at which every
   eigenfrequency stays ``--margin`` away from every active line over 0..``--speed-max``.
3. With ``--confirm`` (default): accelerations to ``--speed-max`` at the nominal and the suggested
   stiffness through the sweep runner (``--workers``, or ``--dask``), written into ``--out``.

``--json`` prints the design (see :meth:`raildrive.design.StiffnessDesign.to_dict`).
"""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError
from ..units import kmh_to_ms
from ._common import (
    add_executor_options,
    add_json_option,
    add_param_options,
    finite_float,
    output_folder,
    params_from_args,
    print_json,
)

EXCITATION_FRACTIONS = (0.1, 0.3, 0.5, 0.7, 0.85, 1.0)


def _scan(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not LOW,HIGH (two ratios, e.g. 0.25,4)") from None
    if not 0.0 < lo < 1.0 < hi:
        raise argparse.ArgumentTypeError("the scan must satisfy 0 < LOW < 1 < HIGH")
    return lo, hi


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("design", help="design tools: stiffness of a spring against the PWM excitation lines")
    dsub = p.add_subparsers(dest="design", metavar="TOOL", parser_class=type(p))
    q = dsub.add_parser(
        "stiffness",
        help="stiffness range of one spring keeping every eigenfrequency clear of the excitation lines",
        description="Scan the stiffness of one spring of the chain (as a ratio of its nominal value) and "
        "keep "
        "the ratios at which every eigenfrequency stays --margin away from every excitation line that is "
        "active over the speed range (line magnitude in the motor torque >= --min-excitation, from "
        "constant-speed runs); confirm the suggestion with acceleration runs.",
    )
    q.add_argument("--element", required=True, metavar="NAME", help="spring name, e.g. k_R, k_mesh, k_C1W2")
    q.add_argument("--margin", type=finite_float, default=0.03, help="least relative distance (default 0.03)")
    q.add_argument(
        "--speed-max",
        dest="speed_max",
        type=finite_float,
        default=None,
        metavar="KMH",
        help="top of the operating speed range (km/h; default the vehicle's maximum speed, vehicle.max_speed)",
    )
    q.add_argument(
        "--min-excitation",
        dest="min_excitation",
        type=finite_float,
        default=None,
        metavar="NM",
        help="line magnitude in the motor torque from which a line counts (N·m; default 1 %% of "
        "control.torque_max; 0: every line everywhere, no excitation runs)",
    )
    q.add_argument(
        "--scan",
        type=_scan,
        default=(0.25, 4.0),
        metavar="LOW,HIGH",
        help="range of stiffness ratios scanned (default 0.25,4)",
    )
    q.add_argument(
        "--confirm",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="confirm with acceleration runs at the nominal and the suggested stiffness (default on)",
    )
    q.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="folder of the confirmation runs (default design-stiffness-<element>)",
    )
    add_executor_options(q, what="the confirmation runs")
    add_param_options(q)
    add_json_option(q)
    q.set_defaults(func=_stiffness)
    p.set_defaults(func=lambda args: _missing(p))


def _missing(p: argparse.ArgumentParser) -> int:
    p.print_help(sys.stderr)
    return 2


def _stiffness(args: argparse.Namespace) -> int:
    from ..design import confirm_design, design_lines, design_stiffness, harmonic_magnitudes

    params = params_from_args(args)
    if args.element not in params.drivetrain.springs:
        raise InputError(
            f"unknown spring '{args.element}' (springs: {', '.join(params.drivetrain.springs)})",
            key="--element",
        )
    if args.speed_max is None:
        args.speed_max = params.vehicle.max_speed * 3.6
    if not args.speed_max > 0.0:
        raise InputError(f"--speed-max must be > 0 km/h, got {args.speed_max:g}", key="--speed-max")
    if args.min_excitation is not None and args.min_excitation < 0.0:
        raise InputError("--min-excitation must be >= 0 N·m", key="--min-excitation")
    if args.confirm:  # before the excitation runs: a bad folder costs nothing
        output_folder(args.out or f"design-stiffness-{args.element}")
    v_max = kmh_to_ms(args.speed_max)
    say = (lambda m: None) if args.json else (lambda m: print(f"raildrive: {m}", file=sys.stderr, flush=True))
    lines = design_lines()
    excitation = None
    if args.min_excitation is None or args.min_excitation > 0.0:
        say(f"line magnitudes from {len(EXCITATION_FRACTIONS)} constant-speed runs")
        excitation = harmonic_magnitudes(params, [f * v_max for f in EXCITATION_FRACTIONS], lines, channels=("M_e",))
    design = design_stiffness(
        params,
        args.element,
        margin=args.margin,
        speed_range=(0.0, v_max),
        lines=lines,
        excitation=excitation,
        min_excitation=args.min_excitation,
        scan_range=args.scan,
    )
    if args.confirm and design.suggested is not None:
        out = args.out or f"design-stiffness-{args.element}"
        say(f"confirmation: accelerations to {args.speed_max:g} km/h in {out}")
        design.confirmation = confirm_design(
            params, design, out, workers=args.workers, dask_address=args.dask, progress=args.progress
        )
    if args.json:
        print_json(design.to_dict())
    else:
        print(design.to_text())
    return 0
