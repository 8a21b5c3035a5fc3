"""``simulate(params, scenario) -> Result``: one wheelset drive in the time domain."""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from datetime import UTC, datetime

import numpy as np

from .. import __version__
from ..errors import DivergenceError
from ..models.vehicle import M_TOTAL
from ..parameters.drive import DriveParams
from ..parameters.loader import to_toml, with_overrides
from ..scenarios.model import Scenario
from . import layout as sl
from .assembly import KernelInputs, assemble
from .exponential import Operators
from .kernel import run_kernel
from .result import Result


def resolve(params: DriveParams, scenario: Scenario) -> DriveParams:
    """The parameters with the scenario's own overrides applied."""
    return with_overrides(params, scenario.parameters) if scenario.parameters else params


CHUNK_ROWS = 8192  # rows of the kernel's row-major output buffer (a few MB)
FAST_CHUNK_ROWS = 65536


def _run(ki: KernelInputs, progress: Callable[[float], None] | None, chunk_s: float):
    n_ch = sl.N_FIXED + 8 + ki.n + len(ki.spring_names)
    # The kernel writes whole rows into small row-major buffers (contiguous writes); they are emptied
    # into column-major arrays, so each channel ends up contiguous and goes to the Result without a copy.
    out = np.empty((n_ch, ki.n_out)).T
    fast = np.empty((len(sl.FAST_CHANNELS), ki.n_fast)).T
    chunk = np.zeros((min(CHUNK_ROWS, ki.n_out + 16), n_ch))
    fast_chunk = np.zeros((min(FAST_CHUNK_ROWS, ki.n_fast + 16), len(sl.FAST_CHANNELS)))
    diag = np.zeros(sl.N_DIAG)
    m_cur = np.zeros(3)
    last = np.zeros(4)
    y = ki.y0.copy()
    cs = ki.cs.copy()
    t_end = ki.ps[sl.S_T_END]
    # the exponential integrator's operators, computed here whenever the kernel asks for them
    ops = Operators(ki.n, ki.Jinv, ki.sp_a, ki.sp_b, ki.sp_ba, ki.sp_bb, ki.sp_k, ki.sp_c, ki.wheel_idx,
                    int(ki.pp[sl.P_IROT]), float(ki.pp[sl.P_RADIUS]), float(ki.pv[M_TOTAL]),
                    int(ki.pp[sl.P_MODE]) == sl.MODE_VEHICLE)
    args = (ki.n, ki.pm, ki.pv, ki.pp, ki.pc, cs, ki.ps, ki.Jinv, ki.sp_a, ki.sp_b, ki.sp_ba, ki.sp_bb, ki.sp_k,
            ki.sp_c, ki.wheel_idx, ki.wheel_Q, ki.fr_t, ki.fr_c, ki.fr_n, ki.tq_t, ki.tq_v, chunk, fast_chunk, diag,
            m_cur, last, ops.L, ops.sparse, ops.ops, ops.weights)
    # a call that ends before the first sample: numba loads (or compiles) the machine code for these array
    # types here, so the wall time below is the simulation's own
    t_load = _time.perf_counter()
    run_kernel(y, *args, 0.0)
    load_s = _time.perf_counter() - t_load
    t0 = _time.perf_counter()
    t_stop = 0.0
    resume = False  # the kernel returned within a chunk (a full buffer, or to ask for operators)
    while True:
        if not resume:
            t_stop = min(t_stop + chunk_s, t_end)
        run_kernel(y, *args, t_stop)
        for buf, dest, base, count in ((chunk, out, sl.D_OUT_BASE, sl.D_N_OUT),
                                       (fast_chunk, fast, sl.D_FAST_BASE, sl.D_N_FAST)):
            j0, j1 = int(diag[base]), int(diag[count])
            if j1 > j0:
                dest[j0:j1] = buf[: j1 - j0]
                diag[base] = j1
        resume = diag[sl.D_FULL] != 0.0 or diag[sl.D_NEED_OPS] != 0.0
        if diag[sl.D_NEED_OPS] != 0.0:
            ops.serve(diag)
        if resume:
            continue
        if diag[sl.D_STATUS] != 0.0:
            names = sl.state_names(ki.mass_names)
            raise DivergenceError(float(diag[sl.D_T_FAIL]), names[int(diag[sl.D_I_FAIL])], float(diag[sl.D_V_FAIL]))
        if progress is not None:
            progress(t_stop)
        if t_stop >= t_end or diag[sl.D_STOPPED] != 0.0:
            break
    return out, fast, diag, cs, _time.perf_counter() - t0, load_s


def simulate(params: DriveParams, scenario: Scenario, *, progress: Callable[[float], None] | None = None,
             detector_coeffs: tuple[float, float, float, float, float] | None = None,
             chunk_s: float = 1.0) -> Result:
    """Simulate one wheelset drive.

    Parameters
    ----------
    params : DriveParams
        The parameter set (the scenario's ``parameters`` overrides are applied on top).
    scenario : Scenario
        What to simulate.
    progress : callable, optional
        Called with the simulated time (s) after each chunk.
    detector_coeffs : tuple, optional
        Biquad coefficients ``(b0, b1, b2, a1, a2)`` of the current-based oscillation detector at the
        control sample rate; without them the detector stays off. Normally set by
        :func:`raildrive.simulation.detector.detector_coefficients`.
    chunk_s : float
        Simulated seconds per kernel call (only affects how often ``progress`` is called).

    Returns
    -------
    Result
        Channels on the output time base (and full-rate electrical channels if requested).

    Raises
    ------
    DivergenceError
        If the state becomes non-finite or runs away, with the time and the first bad state.
    """
    params = resolve(params, scenario)
    if detector_coeffs is None and params.detector.enabled:
        from .detector import detector_coefficients

        detector_coeffs = detector_coefficients(params)
    ki = assemble(params, scenario, detector_coeffs)
    out, fast, diag, _, wall, load_s = _run(ki, progress, chunk_s)
    n_out = int(diag[sl.D_N_OUT])
    simulated = min(scenario.duration, float(diag[sl.D_K]) * ki.pc[0])
    names = sl.channel_names(ki.mass_names, ki.spring_names, ki.wheel_names)
    time = scenario.outputs.start + np.arange(n_out) / scenario.outputs.rate
    channels = {name: out[:n_out, j] for j, name in enumerate(names)}
    fast_channels = None
    time_fast = None
    if scenario.outputs.fast:
        n_fast = int(diag[sl.D_N_FAST])
        time_fast = scenario.outputs.start + np.arange(n_fast) / scenario.outputs.fast_rate
        fast_channels = {name: fast[:n_fast, j] for j, name in enumerate(sl.FAST_CHANNELS)}
    def _time_or_none(x: float) -> float | None:
        return float(x) if x >= 0 else None

    metadata = {
        "raildrive_version": __version__,
        "params_name": params.name,
        "scenario_name": scenario.name,
        "parameters_toml": to_toml(params),
        "scenario_toml": scenario.model_dump_json(),
        "solver": scenario.solver.model_dump(mode="json"),
        "wall_time_s": wall,
        "kernel_load_s": load_s,
        "simulated_s": simulated,
        "stopped_at_speed": bool(diag[sl.D_STOPPED]),
        "steps": int(diag[sl.D_STEPS]),
        "operator_refreshes": int(diag[sl.D_REFRESHES]),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "antislip_first_detection_s": _time_or_none(diag[sl.D_AS_FIRST]),
        "detector_first_detection_s": _time_or_none(diag[sl.D_DET_FIRST]),
        "rated_torque_nm": params.control.torque_max,
    }
    if not math.isfinite(wall) or wall <= 0:
        metadata["wall_time_s"] = float("nan")
    units = {k: u for k, (u, _) in sl.ENERGY_CHANNELS.items()}
    descriptions = {k: d for k, (_, d) in sl.ENERGY_CHANNELS.items()}
    return Result(time, channels, time_fast=time_fast, fast_channels=fast_channels, metadata=metadata,
                  units=units, descriptions=descriptions)
