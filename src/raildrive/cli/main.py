"""The ``raildrive`` command line: one thin subcommand module per job.

Every subcommand module in :data:`COMMANDS` provides ``register(subparsers)``, which adds
its parser and sets ``func`` to a function ``(args) -> int``. Errors: bad input
(:class:`~raildrive.errors.InputError`) prints one message on stderr and exits 2; a failure
inside a run (:class:`~raildrive.errors.RunError`) exits 1. No traceback for either.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .. import __version__
from ..errors import InputError, RunError

COMMANDS = [
    "params",
    "modal",
    "campbell",
    "scenarios",
    "run",
    "export",
    "info",
    "plot",
    "bench",
    "sweep",
    "reproduce",
    "design",
    "vehicle",
    "detect",
    "fmu",
]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # exit code 2 with one line, as for every bad input
        self.print_usage(sys.stderr)
        self.exit(2, f"raildrive: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand registered."""
    parser = _Parser(
        prog="raildrive",
        description="Electromechanical simulation of railway wheelset drives (torsion, PWM, adhesion).",
    )
    parser.add_argument("--version", action="version", version=f"raildrive {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__package__}.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``raildrive`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"raildrive: error: {exc}", file=sys.stderr)
        return 2
    except RunError as exc:
        print(f"raildrive: run failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("raildrive: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (e.g. `raildrive ... --json | head`): stop quietly
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
