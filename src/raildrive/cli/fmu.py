"""``raildrive fmu export OUT.fmu [--params NAME_OR_FILE] [--set ...] [--fmi 2|3] [--max-communication-step S]``."""

from __future__ import annotations

import argparse

from ._common import add_json_option, add_param_options, finite_float, params_from_args, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "fmu",
        help="the wheelset drive as an FMI co-simulation FMU (for SIMPACK, Simulink, FMPy)",
        description="Build an FMU of one wheelset drive (motor, inverter, control, torsional chain, contacts).",
    )
    ssub = p.add_subparsers(dest="fmu_command", metavar="COMMAND", parser_class=type(p))
    e = ssub.add_parser(
        "export",
        help="write the FMU",
        description="Write an FMI co-simulation FMU of one wheelset drive: inputs torque request, wheelset speed, "
        "wheel loads and friction condition per wheel; outputs creep force per wheel, wheel speeds, axle and "
        "motor torque, i_1q, DC-link current (SI units). The parameter set (--params with every --set applied) "
        "is embedded. FMI 2.0 is built with pythonfmu, FMI 3.0 with pythonfmu3. The FMU holds Python sources: "
        "the host needs Python with raildrive installed (docs/fmu.md).",
    )
    e.add_argument("out", metavar="OUT.fmu", help="FMU file to write")
    add_param_options(e)
    e.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    e.add_argument("--max-communication-step", type=finite_float, default=None, metavar="S",
                   help="longest communication step the FMU accepts, s (default: a tenth of the period of the "
                   "fastest torsional mode the wheels take part in)")
    e.add_argument("--inverter", choices=("switching", "averaged"), default="switching",
                   help="default inverter model (an FMU parameter; default switching)")
    add_json_option(e)
    e.set_defaults(func=_export)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _export(args: argparse.Namespace) -> int:
    from ..fmu.export import export_fmu

    info = export_fmu(args.out, params_from_args(args), fmi=args.fmi,
                      max_communication_step=args.max_communication_step, inverter=args.inverter)
    if args.json:
        print_json(info)
    else:
        print(f"wrote {info['path']}: FMI {info['fmi']}.0 co-simulation FMU '{info['model_identifier']}' of "
              f"'{info['params']}', communication step <= {info['max_communication_step'] * 1e3:.4g} ms "
              f"(wheel mode {info['wheel_mode_hz']:.4g} Hz)")
    return 0
