"""``simulate(params, scenario) -> Result``: one wheelset drive, or the wheelset drives of a locomotive.

A wheelset scenario runs the parameter set's drive on its share of the vehicle; a locomotive scenario
(``model = "locomotive"``) runs every drive of the set's ``[locomotive]`` on the whole vehicle, in one compiled
loop (:mod:`raildrive.simulation.kernel`), with the channels of axle N named ``<channel>_N``.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from datetime import UTC, datetime

import numpy as np
from threadpoolctl import threadpool_limits

from .. import __version__
from ..control import layout as cl
from ..errors import DivergenceError
from ..models.body import N_INPUTS
from ..notation import channel_info
from ..parameters.drive import DriveParams
from ..parameters.loader import to_toml, with_overrides
from ..scenarios.model import Scenario
from . import layout as sl
from .assembly import KernelInputs, assemble, scenario_drives
from .bundles import Buffers, Status, Work
from .exponential import Operators
from .integrators import N_ZC
from .kernel import run_kernel
from .result import Result


def resolve(params: DriveParams, scenario: Scenario) -> DriveParams:
    """The parameters with the scenario's own overrides applied."""
    return with_overrides(params, scenario.parameters) if scenario.parameters else params


CHUNK_ROWS = 8192  # rows of the kernel's row-major output buffer (a few MB)
FAST_CHUNK_ROWS = 65536


def _work(ki: KernelInputs) -> Work:
    lay = ki.layout
    D, N, W = lay.D, lay.N, lay.W
    k_next = np.zeros(D, dtype=np.int64)
    k_next[ki.plant.pd[:, sl.PD_PHASE] > 0.0] = -1  # an offset carrier starts with a start-up sample at 0
    return Work(cond=np.zeros((W, 5)), torque=np.zeros(lay.M), K=np.zeros((5, N)), ytmp=np.zeros(N),
                y_prev=np.zeros(N), y_int=np.zeros(N), legs=np.zeros((D, 3)), m_cur=np.zeros((D, 3)),
                m_next=np.zeros((D, 3)), t_sw=np.full((D, 3), np.inf), s_start=np.zeros((D, 3)),
                i_abc=np.zeros((D, 3)), t_sample=np.zeros(D), k_next=k_next, t_hp=np.zeros(D),
                wz=np.zeros((8, lay.z_size)), zc=np.zeros((D, N_ZC), dtype=np.complex128), vw=np.zeros(D),
                fveh=np.zeros(D if lay.vehicle == "body" else lay.n_vehicle), qw=ki.plant.wf[:, sl.WF_Q].copy(),
                me=np.zeros(D), tmesh=np.zeros(D), bu=np.zeros(N_INPUTS), bacc=np.zeros(len(lay.body_dofs)),
                wk=_initial_wheels(ki), ak=np.zeros((D, sl.N_AK)), rs=_initial_route(ki), wi=np.zeros((2, 4)),
                att_out=np.zeros(4), t_sw2=np.full((D, 3), np.inf), m3=np.zeros(3),
                udc=ki.plant.pd[:, sl.PD_HALF_UDC] * 2.0)


def _initial_wheels(ki: KernelInputs) -> np.ndarray:
    """Each wheel's curving inputs before the first sample: straight track (path speed = wheelset speed)."""
    wk = np.zeros((ki.layout.W, sl.N_WK))
    wk[:, sl.WK_VFAC] = 1.0
    wk[:, sl.WK_R] = ki.plant.wf[:, sl.WF_RADIUS]
    return wk


def _initial_route(ki: KernelInputs) -> np.ndarray:
    """The vehicle's route inputs before the first sample: the set gradient."""
    rs = np.zeros(sl.N_RS)
    rs[sl.RS_GX] = ki.plant.pg[sl.PG_GX]
    rs[sl.RS_GZ] = ki.plant.pg[sl.PG_GZ]
    return rs


def operators_for(ki: KernelInputs) -> Operators:
    """The exponential integrator's operators of a run (computed when the kernel asks for them)."""
    return Operators.for_inputs(ki)


def _run(ki: KernelInputs, progress: Callable[[float], None] | None, chunk_s: float):
    lay = ki.layout
    n_ch, n_fch = lay.n_columns, lay.n_fast_columns
    # The kernel writes whole rows into small row-major buffers (contiguous writes); they are emptied
    # into column-major arrays, so each channel ends up contiguous and goes to the Result without a copy.
    out = np.empty((n_ch, ki.n_out)).T
    fast = np.empty((n_fch, ki.n_fast)).T
    buffers = Buffers(out=np.zeros((min(CHUNK_ROWS, ki.n_out + 16), n_ch)),
                      fast=np.zeros((min(FAST_CHUNK_ROWS, ki.n_fast + 16), n_fch)), last=np.zeros((lay.D, 4)),
                      mass_col=lay.mass_col, spring_col=lay.spring_col)
    status = Status(st=np.zeros(sl.N_ST, dtype=np.int64), sf=np.zeros(sl.N_SF))
    st = status.st
    y = ki.y0.copy()
    control = ki.control._replace(cs=ki.control.cs.copy(), cg=ki.control.cg.copy())
    work = _work(ki)
    t_end = float(ki.solver.sv[sl.SV_T_END])
    ops = operators_for(ki)
    args = (ki.plant, control, ki.events, ki.solver, buffers, work, ops.bundle, status)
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
        for buf, dest, base, count in ((buffers.out, out, sl.ST_OUT_BASE, sl.ST_N_OUT),
                                       (buffers.fast, fast, sl.ST_FAST_BASE, sl.ST_N_FAST)):
            j0, j1 = int(st[base]), int(st[count])
            if j1 > j0:
                dest[j0:j1] = buf[: j1 - j0]
                st[base] = j1
        resume = st[sl.ST_FULL] != 0 or st[sl.ST_NEED_OPS] != 0
        if st[sl.ST_NEED_OPS] != 0:
            ops.serve()
        if resume:
            continue
        if st[sl.ST_STATUS] != 0:
            names = lay.state_names()
            raise DivergenceError(float(status.sf[sl.SF_T_FAIL]), names[int(st[sl.ST_I_FAIL])],
                                  float(status.sf[sl.SF_V_FAIL]))
        if progress is not None:
            progress(t_stop)
        if t_stop >= t_end or st[sl.ST_STOPPED] != 0:
            break
    return out, fast, status, control, ops, _time.perf_counter() - t0, load_s


def _channel_texts(lay: sl.Layout, channels: dict, fast_channels: dict | None) -> tuple[dict, dict]:
    """Units and descriptions the kernel knows better than the notation: its energy channels, and the drive's
    channels of each axle of a locomotive (``<channel>_N``)."""
    units, descriptions = {}, {}
    for name in [*channels, *(fast_channels or {})]:
        base, axle = name, ""
        for d, s in enumerate(lay.suffixes):
            if s and name.endswith(s):
                base, axle = name[: -len(s)], f" (axle {d + 1})"
                break
        if base in sl.ENERGY_CHANNELS:
            unit, text = sl.ENERGY_CHANNELS[base]
        elif axle:
            unit, text = channel_info(base)
        else:
            continue
        units[name] = unit
        descriptions[name] = text + axle
    return units, descriptions


def _time_or_none(x: float) -> float | None:
    return float(x) if x >= 0 else None


def simulate(params: DriveParams, scenario: Scenario, *, progress: Callable[[float], None] | None = None,
             detector_coeffs: tuple[float, float, float, float, float] | None = None,
             chunk_s: float = 1.0) -> Result:
    """Simulate one wheelset drive, or the drives of a locomotive (``scenario.model``).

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
        control sample rate, for every drive; without them each drive whose detector is enabled gets the
        coefficients of its own modal band (:func:`raildrive.analysis.detector.detector_coefficients`).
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
    drives = scenario_drives(params, scenario)
    if detector_coeffs is not None:
        coeffs = [detector_coeffs] * len(drives)
    else:
        coeffs = []
        for p in drives:
            if p.detector.enabled:
                from ..analysis.detector import detector_coefficients

                coeffs.append(detector_coefficients(p))
            else:
                coeffs.append(None)
    ki = assemble(params, scenario, coeffs)
    # the exponential operators are products and exponentials of matrices of a few tens of rows: BLAS threads only
    # cost there (scipy's expm of a 27 x 27 matrix: 0.3 ms on one thread, 15 ms on two of a busy 2-core machine)
    with threadpool_limits(limits=1, user_api="blas"):
        out, fast, status, control, ops, wall, load_s = _run(ki, progress, chunk_s)
    st = status.st
    n_out = int(st[sl.ST_N_OUT])
    simulated = min(scenario.duration, float(status.sf[sl.SF_T]))
    lay = ki.layout
    time = scenario.outputs.start + np.arange(n_out) / scenario.outputs.rate
    channels = {name: out[:n_out, j] for j, name in enumerate(lay.channel_names())}
    fast_channels = None
    time_fast = None
    if scenario.outputs.fast:
        n_fast = int(st[sl.ST_N_FAST])
        time_fast = scenario.outputs.start + np.arange(n_fast) / scenario.outputs.fast_rate
        fast_channels = {name: fast[:n_fast, j] for j, name in enumerate(lay.fast_channel_names())}
    cs = control.cs
    as_first = [_time_or_none(cs[d, cl.S_AS_FIRST]) for d in range(lay.D)]
    det_first = [_time_or_none(cs[d, cl.S_D_FIRST]) for d in range(lay.D)]

    def earliest(times: list[float | None]) -> float | None:
        known = [t for t in times if t is not None]
        return min(known) if known else None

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
        "stopped_at_speed": bool(st[sl.ST_STOPPED]),
        "steps": int(st[sl.ST_STEPS]),
        "operator_refreshes": int(ops.bundle.oi[sl.OI_REFRESHES]),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "antislip_first_detection_s": earliest(as_first),
        "detector_first_detection_s": earliest(det_first),
        "rated_torque_nm": params.control.torque_max,
        "model": scenario.model,
        "axles": lay.D,
    }
    if ki.locomotive:
        metadata["antislip_first_detection_per_axle_s"] = as_first
        metadata["detector_first_detection_per_axle_s"] = det_first
    if not math.isfinite(wall) or wall <= 0:
        metadata["wall_time_s"] = float("nan")
    units, descriptions = _channel_texts(lay, channels, fast_channels)
    return Result(time, channels, time_fast=time_fast, fast_channels=fast_channels, metadata=metadata,
                  units=units, descriptions=descriptions)
