"""``raildrive run SCENARIO``: simulate one wheelset drive and write ``DIR/result.nc``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..errors import InputError
from ._common import (
    add_json_option,
    add_param_options,
    finite_float,
    format_quantity,
    output_folder,
    params_from_args,
    print_json,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="simulate a scenario (shipped name or TOML file)")
    p.add_argument("scenario", metavar="SCENARIO", help="shipped scenario (see 'raildrive scenarios') or TOML file")
    add_param_options(p)
    p.add_argument("--scenario-set", dest="scenario_overrides", action="append", default=[],
                   metavar="DOTTED.PATH=VALUE", help="override a scenario key, e.g. outputs.fast=true (repeatable)")
    p.add_argument("--duration", type=finite_float, default=None, metavar="S", help="simulated time (s)")
    p.add_argument("--averaged", action="store_true", help="averaged inverter instead of switching-level PWM")
    p.add_argument("--fast", action="store_true", help="also record the full-rate electrical channels")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default: run-<scenario>)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: when stderr is a terminal)")
    add_json_option(p)
    p.set_defaults(func=_run)


def check_writable(folder: Path) -> None:
    """Fail early, before a long run, if the output folder cannot be written."""
    from ..io._atomic import prepare_folder

    output_folder(folder)
    prepare_folder(folder)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError("the output folder is not writable", file=str(folder))


def load_run_inputs(args: argparse.Namespace):
    """Parameters and scenario named by the command line."""
    from ..scenarios import load_scenario

    params = params_from_args(args)
    overrides = {}
    if getattr(args, "duration", None) is not None:
        overrides["duration"] = args.duration
    if getattr(args, "averaged", False):
        overrides["solver.inverter"] = "averaged"
    if getattr(args, "fast", False):
        overrides["outputs.fast"] = True
    scenario = load_scenario(args.scenario, overrides, getattr(args, "scenario_overrides", ()))
    from ..simulation.assembly import check_scenario_against_params
    from ..simulation.wheelset import resolve

    check_scenario_against_params(resolve(params, scenario), scenario, label=str(args.scenario))
    return params, scenario


def _run(args: argparse.Namespace) -> int:
    from ..analysis.summary import run_summary
    from ..simulation import simulate

    params, scenario = load_run_inputs(args)
    out_dir = Path(args.out) if args.out else Path(f"run-{scenario.name}")
    check_writable(out_dir)
    announce_compilation()
    show = sys.stderr.isatty() if args.progress is None else args.progress
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=scenario.duration, unit="s", desc=scenario.name, file=sys.stderr,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]")

    def progress(t: float) -> None:
        if bar is not None:
            bar.update(t - bar.n)

    try:
        result = simulate(params, scenario, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    path = result.save(out_dir / "result.nc")
    summary = run_summary(result, str(path))
    if args.json:
        print_json(summary)
    else:
        print(summary_text(summary))
    return 0


def announce_compilation() -> None:
    """Say once, on stderr, that the kernel is being compiled when numba's cache does not hold it yet."""
    from .._numba_cache import COMPILE_TIME, kernel_is_cached

    if kernel_is_cached() is False:
        print(f"raildrive: compiling the simulation kernel (first run after an install or an update, {COMPILE_TIME}); "
              "later runs load it from the cache at once", file=sys.stderr, flush=True)


_PERCENT = ("efficiency", "slip", "settled_change")


def summary_text(summary: dict) -> str:
    """The summary of a run for a terminal: times, how the run ended, every metric with its unit."""
    from ..units import KMH_PER_MS, pretty_unit

    sim = summary.get("simulated_s") or 0.0
    wall = summary.get("wall_s")
    rtf = summary.get("realtime_factor")
    speed = f" ({rtf:.1f}x real time)" if rtf else ""
    timing = f"in {wall:.2f} s{speed}" if wall else "(wall time unknown)"
    head = f"{summary.get('scenario') or 'run'}: {sim:.4g} s simulated {timing}"
    stop = summary.get("stop_speed")
    duration = summary.get("duration_s")
    if summary.get("stopped_at_speed") and stop:
        head += f"; stopped at the scenario's stop speed, {stop * KMH_PER_MS:.1f} km/h"
        if duration:
            head += f" (duration {duration:g} s)"
    elif duration and sim < duration * (1 - 1e-9):
        head += f" of {duration:g} s"
    lines = [head]
    units = summary.get("units", {})
    width = max((len(k) for k in summary["metrics"]), default=0)
    for key, value in summary["metrics"].items():
        unit = pretty_unit(units.get(key, "1"))
        if value is None:
            text = "never" if key.endswith("_first_s") else "-"
        elif key in _PERCENT:
            text = f"{100.0 * value:.3g} %"
        else:
            text = format_quantity(value, unit)
            if unit == "m/s" and key.startswith(("v_", "v")):
                text += f" ({value * KMH_PER_MS:.1f} km/h)"
        lines.append(f"  {key:{width}s}  {text}")
    if summary.get("result_file"):
        lines.append(f"written: {summary['result_file']}")
    return "\n".join(lines)
