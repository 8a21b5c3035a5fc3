"""``raildrive sweep STUDY.toml``: run or resume a parameter study; ``raildrive sweep show DIR``: its table.

Runs every case of the study on local worker processes (default), in this process
(``--workers 0``) or on a running Dask cluster (``--dask ADDRESS``), writing each finished case to
``--out`` (default ``sweep-<name>`` in the current folder). Running the same command again
resumes: the cases already finished are skipped. ``--json`` prints ``{"study", "cases", "done",
"failed", "skipped", "wall_s", "cases_per_min", "table", "out_dir", "complete", "interrupted"}``.

``raildrive sweep show DIR [--plot X Y] [--out FIG] [--json]`` reads a sweep's output folder (its
``study.json`` and ``metrics.parquet``) without running anything: a table of the cases (factors,
status, metrics) or, with ``--plot X Y``, a figure of column Y against column X (one line per
combination of the other factors).

Exit codes: 0 when the sweep has run and at least one case of its table is ok (failed cases are
counted in ``failed`` and kept in the table with their error), 1 when every case in the table failed
or a worker process died, 2 for a bad study file or option (the whole study, every case's parameters
and scenario and the metrics' channels are checked before the first case runs), 130 after Ctrl-C
(with every finished case kept).
"""

from __future__ import annotations

import argparse
import sys

from ._common import add_executor_options, add_json_option, output_folder, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a parameter study (grid, random, Latin hypercube) on local processes or a Dask cluster; "
        "'sweep show DIR' prints or plots its table",
        usage="%(prog)s [options] STUDY.toml\n       %(prog)s show DIR [--plot X Y] [--out FIG] [--json]",
        description="Run or resume the parameter study described by STUDY.toml. Every finished case is "
        "written at once, so an interrupted sweep resumes where it stopped when run again. "
        "'raildrive sweep show DIR' prints the table of a sweep's output folder, or plots one column "
        "against another with --plot X Y.",
    )
    p.add_argument("study", metavar="STUDY.toml", help="the study file (or the name of a shipped example), "
                   "or 'show' followed by a sweep's output folder")
    p.add_argument("folder", metavar="DIR", nargs="?", default=None, help=argparse.SUPPRESS)
    add_executor_options(p, what="the cases", min_workers=0, default_workers=None)
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output folder (default: sweep-<name> here); with 'show --plot': the figure "
                   "(PNG, PDF or SVG; default DIR/<Y>_vs_<X>.png)")
    p.add_argument("--retry-failed", action="store_true", help="run the cases recorded as failed again")
    p.add_argument("--plot", nargs=2, metavar=("X", "Y"), default=None,
                   help="with 'show': plot column Y against column X of the table (a factor path, "
                   "<path>:ratio, a metric)")
    add_json_option(p)
    p.set_defaults(func=_dispatch)


def _dispatch(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..errors import InputError

    if args.study == "show" and not Path("show").is_file():
        if args.folder is None:
            raise InputError("'raildrive sweep show' needs the sweep's output folder: sweep show DIR")
        return _show(args)
    if args.folder is not None:
        raise InputError(f"unexpected argument '{args.folder}' (a sweep runs one STUDY.toml)")
    if args.plot is not None:
        raise InputError("--plot belongs to 'raildrive sweep show DIR'", key="--plot")
    return _run(args)


def _run(args: argparse.Namespace) -> int:
    from ..sweeps import EVALUATORS
    from ..sweeps.runner import execute_study

    if args.out is not None:
        output_folder(args.out)
    def announce(prep, n_cases: int) -> None:  # the study is valid and cases will run
        if getattr(EVALUATORS.get(prep.study.evaluator), "uses_scenario", False):  # its cases simulate
            from .._numba_cache import COMPILE_TIME, kernel_is_cached

            if kernel_is_cached() is False:
                print("raildrive: the simulation kernel is not compiled yet: the first case of each worker "
                      f"compiles it ({COMPILE_TIME}); later cases and sweeps load it from the cache", file=sys.stderr,
                      flush=True)

    summary = execute_study(
        args.study,
        args.out,
        workers=args.workers,
        dask_address=args.dask,
        progress=args.progress,
        retry_failed=args.retry_failed,
        before_run=announce,
    )
    if args.json:
        print_json(summary.as_dict())
    else:
        rate = summary.cases_per_min
        rate_text = f", {rate:.0f} cases/min" if summary.done + summary.failed else ""
        print(
            f"{summary.study}: {summary.cases} cases: {summary.done} done, {summary.failed} failed, "
            f"{summary.skipped} skipped in {summary.wall_s:.1f} s{rate_text}"
        )
        print(f"table: {summary.table_path}")
    if summary.failed and summary.table is not None:
        failed = summary.table[summary.table["status"] == "failed"]
        for row in failed.head(5).itertuples():
            print(f"raildrive: case {row.case_id} failed: {row.error}", file=sys.stderr)
        if len(failed) > 5:
            print(f"raildrive: ... and {len(failed) - 5} more failed cases (see the table)", file=sys.stderr)
    if summary.interrupted:
        print(
            f"raildrive: interrupted; run the same command again to resume ({summary.out_dir})",
            file=sys.stderr,
        )
        return 130
    table = summary.table
    if table is not None and len(table) and not (table["status"] == "ok").any():
        print(f"raildrive: every case failed ({len(table)} of {summary.cases}); nothing to analyse in "
              f"{summary.table_path}", file=sys.stderr)
        return 1
    return 0


# -- sweep show --------------------------------------------------------------------------------------


def _units_for_labels(identity: dict) -> dict[str, str]:
    """Best-effort readable units of a sweep's columns, for axis labels (empty where unknown)."""
    units: dict[str, str] = {}
    try:
        from ..notation import channel_info
        from ..sweeps.evaluators import EIGENFREQUENCY, METRIC_CHANNELS, load_plugins, parse_metric

        load_plugins()
        for metric in identity.get("metrics", []):
            kind, arg = parse_metric(metric)
            if kind == EIGENFREQUENCY:
                units[metric] = "Hz"
            elif kind in METRIC_CHANNELS:
                units[metric] = channel_info(METRIC_CHANNELS[kind](arg)).unit
    except (KeyError, ValueError, ImportError):
        pass
    try:
        from ..parameters import load_params
        from ..parameters._base import units_tree
        from ..sweeps.design import PathError, lookup

        tree = units_tree(load_params(identity.get("params")))
        for f in identity.get("design", {}).get("factors", []):
            path = f.get("path", "")
            if f.get("scale") == "ratio":
                units[f"{path}:ratio"] = "-"
            if not path.startswith("scenario."):
                try:
                    units[path] = str(lookup(tree, path))
                except PathError:
                    pass
    except Exception:  # a parameter file that moved since the sweep ran: labels without units
        pass
    return units


def _show(args: argparse.Namespace) -> int:
    import json
    import re
    from pathlib import Path

    from ..errors import StudyError
    from ..sweeps.store import STUDY_FILE, load_table
    from ._common import output_file

    folder = Path(args.folder)
    study_file = folder / STUDY_FILE
    if not study_file.is_file():
        raise StudyError(f"not a sweep's output folder (no {STUDY_FILE})", file=str(folder))
    try:
        stored = json.loads(study_file.read_text(encoding="utf-8"))
        identity = stored["identity"]
        n_cases = len(stored["cases"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise StudyError(f"unreadable ({exc})", file=str(study_file)) from None
    table = load_table(folder)
    factors = [f["path"] for f in identity.get("design", {}).get("factors", [])]
    metrics = list(identity.get("metrics", []))
    ok = int((table["status"] == "ok").sum())
    failed = int((table["status"] == "failed").sum())
    name = identity.get("name", folder.name)
    if args.plot is not None:
        x, y = args.plot
        safe = re.sub(r"[^A-Za-z0-9._-]+", "_", f"{y}_vs_{x}").strip("._")
        out = output_file(args.out, figure=True) if args.out else output_file(folder / f"{safe}.png", figure=True)
        from ..plotting.sweep import plot_sweep

        units = _units_for_labels(identity)
        label = {c: f"{c} [{units[c]}]" if units.get(c) else c for c in (x, y)}
        groups = [f for f in factors if f != x and f"{f}:ratio" != x and f != x.removesuffix(":ratio")]
        plot_sweep(table, x, y, groups=groups, title=f"sweep {name}", x_label=label[x], y_label=label[y],
                   path=out)
        if args.json:
            print_json({"study": name, "figure": str(out), "x": x, "y": y})
        else:
            print(out)
        return 0
    columns = [c for c in table.columns if c in ("case_id", "status") or c in metrics
               or any(c == f or c == f"{f}:ratio" for f in factors)]
    if args.json:
        print_json({"study": name, "out_dir": str(folder), "cases": n_cases, "in_table": len(table), "ok": ok,
                    "failed": failed, "factors": factors, "metrics": metrics,
                    "rows": table[[*columns, "error"]].to_dict(orient="records")})
        return 0
    print(f"sweep {name}: {n_cases} cases, {len(table)} finished ({ok} ok, {failed} failed) in {folder}")
    if len(table):
        import pandas as pd

        with pd.option_context("display.max_rows", 200, "display.width", 160, "display.max_columns", 30,
                               "display.float_format", lambda v: f"{v:.6g}"):
            print(table[columns].to_string(index=False))
    for row in table[table["status"] == "failed"].head(5).itertuples():
        print(f"case {row.case_id} failed: {row.error}")
    return 0
