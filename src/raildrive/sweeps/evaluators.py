"""What one sweep case computes, and the metrics a case is reduced to.

An *evaluator* is a module-level function (importable by worker processes and Dask workers)

.. code-block:: python

    evaluate(params, scenario_overrides, seed, metrics, result_path) -> dict[str, float]

``params`` are the case's validated parameters (overrides already applied), ``scenario_overrides``
the case's scenario assignments (dotted paths inside the scenario, without the ``scenario.``
prefix), ``seed`` the case's seed (derived from the study seed and the case index), ``metrics``
the metric names to return and ``result_path`` a file to write the full result to, or ``None``.
An evaluator that uses a scenario (``uses_scenario=True``) also gets the keyword ``scenario``:
the scenario's name or absolute file path. Evaluators are registered in :data:`EVALUATORS` with
:func:`register_evaluator`; one may also carry a ``check(params, scenario, metrics)`` that the runner
calls for every case before the first one runs (the ``simulate`` evaluator's checks the scenario against
the parameters and every metric's channel against the channels the simulation records).

Metric names are ``kind:argument``:

- ``eigenfrequency:N``: the N-th undamped eigenfrequency of the torsional chain (Hz), numbered as
  in the study the project follows: the rigid-body rotation is mode 1 (``eigenfrequency:5`` is the
  pinion mode near 569 Hz of the default set). Both evaluators give it.
- ``max_abs:<channel>``, ``rms:<channel>``, ``final:<channel>``, ``mean:<channel>``: reductions of
  a simulated channel, in the channel's SI unit. ``<channel>@t0:t1`` restricts the reduction to the
  time window t0 ≤ t ≤ t1 (s), either bound optional (``rms:torque_k_R@5:``).
  Further kinds are added to :data:`METRICS` with :func:`register_metric`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

from ..models.drivetrain import chain_matrices
from ..parameters import DriveParams

Evaluator = Callable[..., dict[str, float]]
MetricFunction = Callable[[Any, str], float]

EVALUATORS: dict[str, Evaluator] = {}
"""Evaluators by name. Each may carry the attributes ``uses_scenario`` (bool), ``metric_kinds``
(a callable returning the metric kinds it supports, or ``None`` for any) and ``check`` (a callable
``check(params, scenario, metrics)`` raising ``ValueError`` or an ``InputError`` for a case that cannot
run, or ``None``)."""

METRIC_CHANNELS: dict[str, Callable[[str], str]] = {}
"""Metric kind -> function giving the channel a metric's argument reduces (checked before a sweep runs)."""

METRICS: dict[str, MetricFunction] = {}
"""Reductions of a simulation result by metric kind: ``function(result, argument) -> float``."""

EIGENFREQUENCY = "eigenfrequency"

#: Modules of raildrive that register further evaluators and metrics (imported on first need, so the
#: sweep package does not depend on them at import time).
PLUGIN_MODULES = (
    "raildrive.design.metrics",
    "raildrive.reproduce.adhesion_sweep",
    "raildrive.reproduce.locomotive_sweep",
)


def load_plugins() -> None:
    """Import the modules that register raildrive's further evaluators and metrics."""
    import importlib

    for name in PLUGIN_MODULES:
        importlib.import_module(name)


def register_evaluator(
    name: str,
    *,
    uses_scenario: bool = False,
    metric_kinds: Callable[[], Iterable[str]] | None = None,
    check: Callable[..., None] | None = None,
) -> Callable[[Evaluator], Evaluator]:
    """Register a module-level function as the evaluator ``name``.

    Parameters
    ----------
    name : str
        The name studies use (``evaluator = "..."``).
    uses_scenario : bool
        The evaluator needs a scenario; it is called with the keyword ``scenario``.
    metric_kinds : callable, optional
        Returns the metric kinds the evaluator can compute (checked when a study is loaded);
        ``None`` accepts any.
    check : callable, optional
        ``check(params, scenario, metrics)``, called for every case before any runs, with the case's
        parameters and scenario (``None`` without one); raises ``ValueError`` or an ``InputError`` for
        a case that cannot run (e.g. :func:`check_simulation_case`).
    """

    def decorate(fn: Evaluator) -> Evaluator:
        fn.uses_scenario = uses_scenario  # type: ignore[attr-defined]
        fn.metric_kinds = metric_kinds  # type: ignore[attr-defined]
        fn.check = check  # type: ignore[attr-defined]
        EVALUATORS[name] = fn
        return fn

    return decorate


def register_metric(kind: str, *, channel: Callable[[str], str] | None = None
                    ) -> Callable[[MetricFunction], MetricFunction]:
    """Register ``function(result, argument) -> float`` as the metric kind ``kind``.

    Parameters
    ----------
    kind : str
        The kind, as in ``kind:argument``.
    channel : callable, optional
        ``channel(argument) -> name`` of the result channel the metric reduces; with it, a sweep checks
        before its first case that the simulation records that channel.
    """

    def decorate(fn: MetricFunction) -> MetricFunction:
        METRICS[kind] = fn
        if channel is not None:
            METRIC_CHANNELS[kind] = channel
        return fn

    return decorate


def parse_metric(name: str) -> tuple[str, str]:
    """Split ``kind:argument`` into its two parts.

    Raises
    ------
    ValueError
        If the name is not of that form.
    """
    kind, sep, arg = name.partition(":")
    if not sep or not kind or not arg:
        raise ValueError(f"metric '{name}' is not of the form kind:argument, e.g. rms:torque_k_R")
    return kind, arg


def mode_number(arg: str, n_modes: int | None = None) -> int:
    """The mode number N of ``eigenfrequency:N`` (1 = rigid-body rotation)."""
    try:
        n = int(arg)
    except ValueError:
        raise ValueError(f"eigenfrequency:{arg}: the mode number must be an integer ≥ 1") from None
    if n < 1:
        raise ValueError(f"eigenfrequency:{arg}: the mode number must be ≥ 1 (the rigid rotation is 1)")
    if n_modes is not None and n > n_modes:
        raise ValueError(f"eigenfrequency:{arg}: the chain has only {n_modes} modes")
    return n


def check_metrics(evaluator: str, metrics: Iterable[str], params: DriveParams | None = None) -> None:
    """Check that an evaluator can compute every metric.

    Parameters
    ----------
    evaluator : str
        Name of a registered evaluator.
    metrics : iterable of str
        The metric names.
    params : DriveParams, optional
        If given, mode numbers are checked against the number of masses of the chain.

    Raises
    ------
    ValueError
        Naming the first metric that cannot be computed.
    """
    load_plugins()  # a metric kind may come from a plugin module (e.g. mode_envelope for "simulate")
    fn = EVALUATORS[evaluator]
    kinds_fn = getattr(fn, "metric_kinds", None)
    kinds = set(kinds_fn()) if kinds_fn is not None else None
    n_modes = len(params.drivetrain.masses) if params is not None else None
    seen = set()
    for name in metrics:
        if name in seen:
            raise ValueError(f"metric '{name}' is listed twice")
        seen.add(name)
        kind, arg = parse_metric(name)
        if kinds is not None and kind not in kinds:
            known = ", ".join(sorted(kinds))
            raise ValueError(f"metric '{name}': the '{evaluator}' evaluator computes {known}, not '{kind}'")
        if kind == EIGENFREQUENCY:
            mode_number(arg, n_modes)


# -- modal -------------------------------------------------------------------


def modal_analysis(params: DriveParams) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Undamped eigenfrequencies and mode shapes of the free torsional chain.

    Solves ``K x = ω² M x`` with :func:`scipy.linalg.eigh` on the chain matrices referred to the
    wheelset side (eigenfrequencies do not depend on the side).

    Returns
    -------
    frequency_hz : ndarray, shape (n,)
        Eigenfrequencies in ascending order (Hz); the first is the rigid-body rotation (0 Hz).
    shapes : ndarray, shape (n, n)
        Column j is mode j's shape on the wheelset side, scaled to a largest magnitude of 1 (-).
    mass_names : list of str
    """
    m = chain_matrices(params.drivetrain, "wheelset")
    lam, vec = scipy.linalg.eigh(m.K, m.M)
    # the rigid mode's eigenvalue is zero up to round-off and may come out slightly negative
    freq = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * math.pi)
    peak = vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])]
    return freq, vec / peak[None, :], m.mass_names


def _write_netcdf(dataset: Any, path: str | os.PathLike[str]) -> None:
    """Write an xarray Dataset atomically (:func:`raildrive.io._atomic.atomic_output`)."""
    from ..io._atomic import atomic_output

    with atomic_output(path) as tmp:
        dataset.to_netcdf(tmp, engine="h5netcdf")


@register_evaluator("modal", metric_kinds=lambda: {EIGENFREQUENCY})
def evaluate_modal(
    params: DriveParams,
    scenario_overrides: dict[str, Any],
    seed: int,
    metrics: list[str],
    result_path: str | None = None,
) -> dict[str, float]:
    """Eigenfrequencies of the undamped chain (metrics ``eigenfrequency:N``, Hz).

    Cheap (well under a millisecond): for studies of the chain's tuning and for tests. The seed
    and scenario are not used. ``result_path`` receives the eigenfrequencies and mode shapes as
    NetCDF (variables ``frequency_hz(mode)`` and ``shape(mode, mass)``).
    """
    freq, shapes, names = modal_analysis(params)
    out = {}
    for name in metrics:
        kind, arg = parse_metric(name)
        if kind != EIGENFREQUENCY:
            raise ValueError(f"the modal evaluator cannot compute '{name}'")
        out[name] = float(freq[mode_number(arg, len(freq)) - 1])
    if result_path is not None:
        import xarray as xr

        modes = np.arange(1, len(freq) + 1)
        ds = xr.Dataset(
            {
                "frequency_hz": ("mode", freq, {"units": "Hz", "long_name": "undamped eigenfrequency"}),
                "shape": (
                    ("mode", "mass"),
                    shapes.T,
                    {"units": "1", "long_name": "mode shape, wheelset side"},
                ),
            },
            coords={"mode": modes, "mass": names},
            attrs={"parameters": params.model_dump_json(), "numbering": "rigid-body rotation is mode 1"},
        )
        _write_netcdf(ds, result_path)
    return out


# -- simulation --------------------------------------------------------------


def simulation_channels(params: DriveParams, scenario: Any) -> tuple[list[str], list[str]]:
    """The channels ``simulate(params, scenario)`` records (output rate, full rate), without running it.

    The names come from the same assembly that ``simulate`` runs (:func:`raildrive.simulation.assembly.assemble`,
    under a millisecond, nothing compiled); the scenario's own parameter overrides are applied first.
    """
    from ..simulation.assembly import assemble
    from ..simulation.wheelset import resolve

    lay = assemble(resolve(params, scenario), scenario, None).layout
    return lay.channel_names(), (lay.fast_channel_names() if scenario.outputs.fast else [])


def check_simulation_case(params: DriveParams, scenario: Any, metrics: Iterable[str]) -> None:
    """Check before a sweep runs that one case of a simulating evaluator can run and be reduced.

    The scenario's events and parameter overrides must fit the parameters (friction conditions, wheels),
    and every metric that reduces a channel (``max_abs:CH``, ``rms:CH@t0:t1``, ...) must name a channel the
    simulation records, with a well-formed window.

    Raises
    ------
    ValueError, InputError
        Naming the metric or the scenario key.
    """
    from ..simulation.assembly import check_scenario_against_params
    from ..simulation.wheelset import resolve

    resolved = resolve(params, scenario)
    check_scenario_against_params(resolved, scenario, label=f"scenario '{scenario.name}'")
    slow, fast = simulation_channels(params, scenario)
    known = set(slow) | set(fast)
    for metric in metrics:
        kind, arg = parse_metric(metric)
        if kind not in METRIC_CHANNELS:
            continue
        name = METRIC_CHANNELS[kind](arg)
        if name not in known:
            close = sorted(n for n in known if n.split("_")[0] == name.split("_")[0]) or sorted(known)
            raise ValueError(
                f"metric '{metric}': the simulation records no channel '{name}' (channels like it: "
                f"{', '.join(close)})"
            )
        if "@" in arg:
            try:
                _window_bounds(arg)
            except ValueError as exc:
                raise ValueError(f"metric '{metric}': {exc}") from None


@register_evaluator("simulate", uses_scenario=True, metric_kinds=lambda: set(METRICS) | {EIGENFREQUENCY},
                    check=check_simulation_case)
def evaluate_simulation(
    params: DriveParams,
    scenario_overrides: dict[str, Any],
    seed: int,
    metrics: list[str],
    result_path: str | None = None,
    *,
    scenario: str | None = None,
) -> dict[str, float]:
    """Simulate one case and reduce the result to the metrics.

    Uses :func:`raildrive.scenarios.load_scenario` and :func:`raildrive.simulation.simulate`
    (imported here, so that the modal evaluator works without them), as ``raildrive run`` does:
    ``simulate(params, load_scenario(scenario, scenario_overrides))``; the solver settings come from
    the scenario. The case's seed becomes the scenario's ``solver.seed`` (the speed-sensor noise)
    unless the study sets that path itself. ``result_path`` receives the full result
    (``Result.save``, NetCDF).
    """
    load_plugins()  # metric kinds registered by plugin modules, in a fresh worker process too
    from ..scenarios import load_scenario
    from ..simulation import simulate

    if scenario is None:
        raise ValueError("the simulate evaluator needs a scenario")
    # the case's seed drives the simulation's noise (speed sensor), unless the study sets solver.seed
    overrides = {"solver.seed": int(seed) % 2**31, **dict(scenario_overrides)}
    sc = load_scenario(scenario, overrides)
    result = simulate(params, sc)
    freq: np.ndarray | None = None
    out = {}
    for name in metrics:
        kind, arg = parse_metric(name)
        if kind == EIGENFREQUENCY:
            if freq is None:
                freq = modal_analysis(params)[0]
            out[name] = float(freq[mode_number(arg, len(freq)) - 1])
        elif kind in METRICS:
            out[name] = float(METRICS[kind](result, arg))
        else:
            raise ValueError(f"unknown metric kind '{kind}' (known: {', '.join(sorted(METRICS))})")
    if result_path is not None:
        Path(result_path).parent.mkdir(parents=True, exist_ok=True)
        result.save(result_path)
    return out


def load_nominal_scenario(source: str) -> dict[str, Any]:
    """The nominal scenario as a plain tree (for checking factor paths and reading nominal values).

    Raises
    ------
    ImportError
        If raildrive has no scenario module yet.
    InputError
        If the scenario cannot be loaded (raised by ``load_scenario``).
    """
    from ..scenarios import load_scenario

    sc = load_scenario(source, {})
    dump = getattr(sc, "model_dump", None)
    if dump is None:
        raise TypeError(f"the scenario is a {type(sc).__name__}, which has no model_dump()")
    return dump(mode="python")


def _window_bounds(arg: str) -> tuple[float, float]:
    """``(t0, t1)`` of ``<channel>@t0:t1`` (s; a missing bound is infinite)."""
    _, _, window = arg.partition("@")
    lo, colon, hi = window.partition(":")
    if not colon:
        raise ValueError(f"'{arg}': a window is written <channel>@t0:t1 (s), e.g. torque_k_R@5:30")
    try:
        t0 = float(lo) if lo.strip() else -math.inf
        t1 = float(hi) if hi.strip() else math.inf
    except ValueError:
        raise ValueError(f"'{arg}': the window bounds must be numbers (s)") from None
    if t0 > t1:
        raise ValueError(f"'{arg}': the window's start lies after its end")
    return t0, t1


def _channel_name(arg: str) -> str:
    return arg.partition("@")[0]


def channel(result: Any, arg: str) -> np.ndarray:
    """The samples of ``<channel>`` or ``<channel>@t0:t1`` (window in s, bounds optional)."""
    name, at, _ = arg.partition("@")
    try:
        x = np.asarray(result[name], dtype=float)
    except KeyError:
        raise ValueError(f"the result has no channel '{name}'") from None
    if not at:
        if x.size == 0:
            raise ValueError(f"channel '{name}' is empty")
        return x
    t0, t1 = _window_bounds(arg)
    t = np.asarray(result.time_of(name), dtype=float)
    sel = x[(t >= t0) & (t <= t1)]
    if sel.size == 0:
        raise ValueError(f"'{arg}': no sample of '{name}' lies in the window")
    return sel


@register_metric("max_abs", channel=_channel_name)
def metric_max_abs(result: Any, arg: str) -> float:
    """Largest magnitude of a channel (its unit)."""
    return float(np.max(np.abs(channel(result, arg))))


@register_metric("rms", channel=_channel_name)
def metric_rms(result: Any, arg: str) -> float:
    """Root mean square of a channel's samples (its unit; the recorder samples at a fixed rate)."""
    x = channel(result, arg)
    return float(np.sqrt(np.mean(x * x)))


@register_metric("mean", channel=_channel_name)
def metric_mean(result: Any, arg: str) -> float:
    """Mean of a channel's samples (its unit)."""
    return float(np.mean(channel(result, arg)))


@register_metric("final", channel=_channel_name)
def metric_final(result: Any, arg: str) -> float:
    """Last sample of a channel (its unit)."""
    return float(channel(result, arg)[-1])
