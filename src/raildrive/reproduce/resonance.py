"""``raildrive reproduce resonance``: the PWM resonance of the 5th eigenfrequency and its removal by k_tR.

Section 3.1 of the study, Figures 11-17, run, analysed and drawn from the physics of the model:

1. Campbell diagram of the parameter set (Figure 11), crossings solved in closed form.
2. Stiffness study (Figures 15-17), a sweep (:func:`raildrive.sweeps.run_study`, evaluator
   ``simulate-resonance`` of :mod:`raildrive.design.metrics`) of the 0 -> 86 km/h acceleration over the
   rotor-shaft stiffness ``k_R`` (the study's ``k_tR``) from 85 % to 205 %; every case is reduced to
   its 5th eigenfrequency and the resonance of the pinion torque ``torque_k_R`` in the band
   ``f5·(1 ± 5 %)``: the window found from the band RMS, its FFT peak and the largest band amplitude.
3. The nominal case of that sweep is the study's acceleration (Figure 12); its resonance window and FFT
   (Figure 13); the excitation line is identified from the line frequencies at the moment of the peak,
   using the run's own supply frequency ``f_1``.
4. Harmonic magnitudes of the pinion torque (and, as evidence, of the motor torque and the phase
   current) at 10, 25, 52, 75 and 86 km/h from constant-speed runs (Figure 14).
5. The whole speed range (:mod:`raildrive.reproduce.resonance_range`): the Campbell diagram to the vehicle's
   maximum speed with every line family, where the exciting line crosses the mode at each stiffness ratio
   over that range, and the stiffness design tool's recommendation for it.
6. Not in ``--quick``: a damping sensitivity sweep (k_R ratio x the two damping ratios that set the
   5th mode's damping), because whether the 85 % case falls by half depends on it.

Everything is written into ``--out`` (default ``reproduce-resonance``): ``fig11-campbell.png`` ...
``fig17-magnitude-vs-stiffness.png``, ``evidence-current-vs-torque.png``, ``report.md``,
``summary.json`` (the ``--json`` object), the inputs (``inputs/``) and the sweeps (``sweeps/``, rebuilt
on every run). The record is :class:`~raildrive.reproduce.resonance_record.ResonanceReproduction`; the
report is written from it by :mod:`raildrive.report.resonance`, the figures by
:mod:`raildrive.plotting.resonance`; the command line is :mod:`raildrive.cli.reproduce`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..analysis.campbell import PWM_KINDS, STUDY_SPEED_MAX, ExcitationLine, campbell_diagram
from ..design._study import run_grid_sweep
from ..design.excitation import FIGURE14_SPEEDS_KMH, default_lines, harmonic_magnitudes
from ..design.resonance import analyse_resonance, crossing_speeds, quasi_static_estimates
from ..errors import InputError, RunError
from ..io._atomic import write_text_atomic
from ..io.jsonsafe import json_safe
from ..parameters import DriveParams, load_params, named_sets, to_toml
from ..parameters.loader import dumps_toml
from ..units import kmh_to_ms
from .resonance_record import CHANNEL, MODE, ResonanceReproduction, StiffnessCase

__all__ = ["ResonanceReproduction", "StiffnessCase", "check_params", "reproduce_resonance", "shipped_set"]

K_PATH = "drivetrain.springs.k_R.stiffness"
RATIO_COLUMN = f"{K_PATH}:ratio"
FULL_RATIOS = (0.85, 0.90, 0.95, 1.00, 1.05, 1.10, 1.20, 1.35, 1.50, 1.75, 2.05)
QUICK_RATIOS = (0.85, 1.00, 1.20)
QUICK_START_KMH = 66.0  # --quick starts the acceleration here at full torque (the k_R crossings lie above 76 km/h)
DAMPING_PATHS = ("drivetrain.springs.k_G2C2.damping_ratio", "drivetrain.springs.k_mesh.damping_ratio")
DAMPING_VALUES = ((0.02, 0.05), (0.03, 0.05, 0.07))  # literature ranges, docs/theory/drivetrain.md
DAMPING_RATIOS = (0.85, 1.00, 1.20)
DESCRIPTION = "raildrive reproduce resonance: section 3.1 of the study"
METRICS = [
    f"eigenfrequency:{MODE}",
    "eigenfrequency:7",
    f"mode_envelope:{CHANNEL}/{MODE}",
    f"mode_fft:{CHANNEL}/{MODE}",
    f"mode_fft_hz:{CHANNEL}/{MODE}",
    f"mode_time:{CHANNEL}/{MODE}",
    f"mode_speed:{CHANNEL}/{MODE}",
]


# -- inputs ------------------------------------------------------------------


def check_params(params: DriveParams) -> None:
    """Reject a parameter set the reproduction cannot run (no rotor shaft ``k_R``) with an ``InputError``."""
    if "k_R" not in params.drivetrain.springs:
        raise InputError(
            "the parameter set has no spring 'k_R' (the rotor shaft of the study)", key="drivetrain.springs"
        )


def shipped_set(params: DriveParams) -> str | None:
    """The name of the shipped parameter set equal to ``params`` (None if ``--params``/``--set`` changed it)."""
    tree = params.model_dump(mode="json")
    for name in named_sets():
        if load_params(name).model_dump(mode="json") == tree:
            return name
    return None



def _acceleration_file(folder: Path, quick: bool) -> Path:
    """The acceleration scenario as run: the study's, or for --quick its last part from 66 km/h."""
    from ..scenarios import load_scenario

    overrides: dict[str, Any] = {}
    if quick:
        overrides = {"initial_speed": kmh_to_ms(QUICK_START_KMH), "torque_ramped": False, "duration": 12.0}
    sc = load_scenario("acceleration", overrides)
    return write_text_atomic(folder / "acceleration.toml", dumps_toml(sc.model_dump(mode="json", exclude_none=True)))


def _cases(table, folder: Path, k0: float, extra_columns: dict[str, str] | None = None) -> list[StiffnessCase]:
    rows = []
    for row in table.sort_values(["index"]).to_dict("records"):
        rf = row.get("result_file")
        extra = {key: float(row[col]) for key, col in (extra_columns or {}).items()}
        rows.append(
            StiffnessCase(
                ratio=round(float(row[RATIO_COLUMN]), 9),
                stiffness=float(row[RATIO_COLUMN]) * k0,
                eigenfrequency_5_hz=float(row[f"eigenfrequency:{MODE}"]),
                eigenfrequency_7_hz=float(row["eigenfrequency:7"]),
                fft_magnitude=float(row[f"mode_fft:{CHANNEL}/{MODE}"]),
                fft_frequency_hz=float(row[f"mode_fft_hz:{CHANNEL}/{MODE}"]),
                envelope=float(row[f"mode_envelope:{CHANNEL}/{MODE}"]),
                time_s=float(row[f"mode_time:{CHANNEL}/{MODE}"]),
                speed=float(row[f"mode_speed:{CHANNEL}/{MODE}"]),
                result_file=(folder / rf) if rf else None,
                extra=extra,
            )
        )
    return sorted(rows, key=lambda c: (c.extra.get("zeta_k_G2C2", 0.0), c.extra.get("zeta_k_mesh", 0.0), c.ratio))


# -- the whole reproduction -------------------------------------------------------


def reproduce_resonance(
    params: DriveParams,
    out_dir: str | Path = "reproduce-resonance",
    *,
    quick: bool = False,
    workers: int | None = 2,
    dask_address: str | None = None,
    progress: bool | None = None,
    log: Callable[[str], None] | None = None,
    figures: bool = True,
    command: str = "",
) -> ResonanceReproduction:
    """Run, analyse and draw section 3.1 of the study.

    Parameters
    ----------
    params : DriveParams
        The parameter set (default set: ``bobo-6400kw``, calibrated for this reproduction).
    out_dir : path-like
        Output folder.
    quick : bool
        Three stiffness points (85, 100, 120 %), accelerations from 66 km/h at full torque instead of
        from standstill, 1 s constant-speed runs, no damping sweep.
    workers : int, optional
        Local worker processes of the sweeps (default 2).
    dask_address : str, optional
        Run the sweeps on this Dask scheduler instead.
    progress : bool, optional
        Progress bars of the sweeps (default: when stderr is a terminal).
    log : callable, optional
        Receives one line per stage.
    figures : bool
        Draw the PNG figures.
    command : str
        The command line, quoted in the report.

    Returns
    -------
    ResonanceReproduction
    """
    from ..io._atomic import prepare_folder
    from ..simulation import Result

    check_params(params)
    say = log or (lambda _msg: None)
    t_all = time.perf_counter()
    timing: dict[str, float] = {}
    out = prepare_folder(Path(out_dir))
    inputs = prepare_folder(out / "inputs")
    params_file = write_text_atomic(inputs / "params.toml", to_toml(params))
    accel_file = _acceleration_file(inputs, quick)
    k0 = params.drivetrain.springs["k_R"].stiffness

    t0 = time.perf_counter()
    # the study's Figure 11: its inverter lines, 0-86 km/h
    campbell = campbell_diagram(params, speed_max=STUDY_SPEED_MAX, lines=PWM_KINDS)
    timing["campbell"] = time.perf_counter() - t0

    ratios = QUICK_RATIOS if quick else FULL_RATIOS
    say(f"stiffness study: {len(ratios)} accelerations (k_R {ratios[0]:.0%}-{ratios[-1]:.0%})")
    t0 = time.perf_counter()
    where = {"workers": workers, "dask_address": dask_address, "progress": progress}
    table, folder = run_grid_sweep(
        "ktr-stiffness",
        params_file,
        accel_file,
        [{"path": K_PATH, "scale": "ratio", "values": list(ratios)}],
        METRICS,
        out / "sweeps" / "stiffness",
        save_results=True,
        description=DESCRIPTION,
        **where,
    )
    timing["stiffness_sweep"] = time.perf_counter() - t0
    summary = dict(table.attrs.get("summary", {}))
    sweeps = {
        "stiffness": {
            "cases": len(table),
            "wall_s": summary.get("wall_s"),
            "cases_per_min": summary.get("cases_per_min"),
            "folder": str(folder),
            "executor": f"dask {dask_address}" if dask_address else f"process pool, {workers} workers",
        }
    }
    stiffness = _cases(table, folder, k0)

    damping: list[StiffnessCase] = []
    zeta5: dict[tuple[float, float], float] = {}
    if not quick:
        from ..analysis.modal import modal_analysis
        from ..parameters import with_overrides

        n = len(DAMPING_VALUES[0]) * len(DAMPING_VALUES[1]) * len(DAMPING_RATIOS)
        say(f"damping sensitivity: {n} accelerations")
        t0 = time.perf_counter()
        factors = [{"path": K_PATH, "scale": "ratio", "values": list(DAMPING_RATIOS)}]
        factors += [{"path": p, "values": list(v)} for p, v in zip(DAMPING_PATHS, DAMPING_VALUES)]
        dtable, dfolder = run_grid_sweep(
            "damping-sensitivity",
            params_file,
            accel_file,
            factors,
            METRICS,
            out / "sweeps" / "damping",
            description=DESCRIPTION,
            **where,
        )
        timing["damping_sweep"] = time.perf_counter() - t0
        dsum = dict(dtable.attrs.get("summary", {}))
        sweeps["damping"] = {
            "cases": len(dtable),
            "wall_s": dsum.get("wall_s"),
            "cases_per_min": dsum.get("cases_per_min"),
            "folder": str(dfolder),
        }
        for zg in DAMPING_VALUES[0]:
            for zm in DAMPING_VALUES[1]:
                p = with_overrides(params, {DAMPING_PATHS[0]: zg, DAMPING_PATHS[1]: zm})
                zeta5[(zg, zm)] = float(modal_analysis(p).damping_ratio[MODE - 1])
        damping = _cases(dtable, dfolder, k0, {"zeta_k_G2C2": DAMPING_PATHS[0], "zeta_k_mesh": DAMPING_PATHS[1]})
        damping = [
            StiffnessCase(
                **{
                    **c.__dict__,
                    "extra": {**c.extra, "zeta_5": zeta5[(c.extra["zeta_k_G2C2"], c.extra["zeta_k_mesh"])]},
                }
            )
            for c in damping
        ]

    say("harmonic magnitudes at 10, 25, 52, 75, 86 km/h (constant speed)")
    t0 = time.perf_counter()
    duration, start = (1.5, 0.5) if quick else (2.0, 0.5)
    harmonics = harmonic_magnitudes(
        params,
        [kmh_to_ms(v) for v in FIGURE14_SPEEDS_KMH],
        default_lines(),
        channels=(CHANNEL, "M_e", "i_1alpha"),
        duration=duration,
        start=start,
        spectra=("M_e", "i_1alpha"),
    )
    timing["harmonics"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    ref = next(c for c in stiffness if abs(c.ratio - 1.0) < 1e-9)
    if ref.result_file is None:
        raise RunError("the nominal case kept no result")
    nominal_result = Result.load(ref.result_file)
    nominal = analyse_resonance(params, nominal_result, CHANNEL, MODE)

    crossings = crossing_speeds(params, "k_R", [c.ratio for c in stiffness], nominal.line, MODE)
    v_start = kmh_to_ms(QUICK_START_KMH) if quick else 0.0
    qs = quasi_static_estimates(
        params, "k_R", [c.ratio for c in stiffness], nominal, nominal_result, harmonics, v_start, MODE
    )
    timing["analysis"] = time.perf_counter() - t0

    from .resonance_range import whole_range

    say(f"whole speed range: Campbell diagram and stiffness design 0-{params.vehicle.max_speed * 3.6:.0f} km/h")
    t0 = time.perf_counter()
    whole = (
        whole_range(params, nominal.line, [c.ratio for c in stiffness], harmonics, MODE, duration=duration,
                    start=start)
        if isinstance(nominal.line, ExcitationLine)
        else None
    )
    timing["whole_range"] = time.perf_counter() - t0

    from ..analysis.modal import modal_analysis
    from ..design.metrics import result_params

    rep = ResonanceReproduction(
        params=params,
        quick=quick,
        out_dir=out,
        campbell=campbell,
        stiffness=stiffness,
        nominal=nominal,
        nominal_result=nominal_result,
        harmonics=harmonics,
        damping=damping,
        damping_zeta5=zeta5,
        crossings_kmh=crossings,
        quasi_static=qs,
        sweeps=sweeps,
        timing=timing,
        command=command,
        shipped_set=shipped_set(params),
        zeta_5=float(modal_analysis(params).damping_ratio[MODE - 1]),
        trailing_mass=float(result_params(nominal_result).vehicle.trailing_mass),
        whole_range=whole,
    )
    if figures:
        from ..plotting.resonance import plot_all

        say("figures")
        t0 = time.perf_counter()
        rep.figures = plot_all(rep, out)
        timing["figures"] = time.perf_counter() - t0
    from ..report.resonance import write_report

    timing["total"] = time.perf_counter() - t_all
    rep.report = write_report(rep, out / "report.md")
    write_text_atomic(out / "summary.json", json.dumps(json_safe(rep.to_json()), indent=1) + "\n")
    return rep
