"""``raildrive campbell``: excitation lines against eigenfrequencies, resonances, optional figure."""

from __future__ import annotations

import argparse

from ..errors import InputError
from ..units import kmh_to_ms
from ._common import (
    FIGURE_METAVAR,
    add_json_option,
    add_param_options,
    finite_float,
    output_file,
    params_from_args,
    print_json,
)

# as analysis.campbell.KINDS (which checks them), kept here so the command line starts without the analysis
KINDS = ("pwm-torque", "pwm-current", "harmonic", "mesh", "dc-link", "sensor")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campbell",
        help="Campbell diagram: excitation lines (PWM, gear mesh, ...) against the eigenfrequencies, with resonances",
        description="Excitation lines (inverter, gear mesh and the other line families) over vehicle speed "
        "against the chain's eigenfrequencies"
        " (modes 2..N); every crossing in the speed range (resonances I, II, ... in speed order) and the "
        "near misses within --margin. Writes a figure (PNG, PDF or SVG) only with --out.",
    )
    add_param_options(p)
    add_json_option(p)
    p.add_argument("--out", metavar=FIGURE_METAVAR, default=None,
                   help="write the diagram as PNG, PDF or SVG (by the extension)")
    p.add_argument(
        "--speed-max",
        dest="speed_max",
        type=finite_float,
        metavar="KMH",
        default=None,
        help="highest vehicle speed (km/h; default the vehicle's maximum speed, vehicle.max_speed)",
    )
    p.add_argument(
        "--lines",
        default=",".join(KINDS),
        metavar="KINDS",
        help=f"comma-separated line kinds out of {','.join(KINDS)} (default: all)",
    )
    p.add_argument(
        "--margin", type=finite_float, default=0.03, help="relative margin of the near misses (default 0.03)"
    )
    p.add_argument(
        "--torque",
        type=finite_float,
        metavar="NM",
        default=None,
        help="constant motor torque for the slip frequency (N·m; default torque_max limited by power)",
    )
    p.add_argument(
        "--f-max",
        dest="f_max",
        type=finite_float,
        metavar="HZ",
        default=2500.0,
        help="upper end of the plot's frequency axis (Hz, default 2500)",
    )
    p.add_argument(
        "--f-min",
        dest="f_min",
        type=finite_float,
        metavar="HZ",
        default=0.0,
        help="lower end of the plot's frequency axis (Hz, default 0)",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    output_file(args.out, figure=True)  # before the analysis: a bad path costs nothing
    kinds = [k.strip() for k in args.lines.split(",") if k.strip()]
    if not kinds:
        raise InputError("--lines needs at least one kind", key="--lines")
    if not args.f_min < args.f_max:
        raise InputError(f"--f-min ({args.f_min:g}) must be below --f-max ({args.f_max:g})", key="--f-max")
    from ..analysis.campbell import campbell_diagram

    if args.speed_max is not None and not args.speed_max > 0.0:
        raise InputError(f"--speed-max must be > 0 km/h, got {args.speed_max:g}", key="--speed-max")
    speed_max = None if args.speed_max is None else kmh_to_ms(args.speed_max)
    result = campbell_diagram(
        params, speed_max=speed_max, lines=kinds, margin=args.margin, torque=args.torque
    )
    written = None
    if args.out:
        from ..plotting.campbell import plot_campbell

        written = plot_campbell(result, args.out, f_range=(args.f_min, args.f_max))
    if args.json:
        out = result.to_dict()
        out["figure"] = str(written) if written is not None else None
        print_json(out)
    else:
        print(result.to_text())
        if written is not None:
            print(f"\nwrote {written}")
    return 0
