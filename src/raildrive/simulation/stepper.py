"""One wheelset drive stepped from outside: the co-simulation interface (an FMU, a host's vehicle model).

The host owns the vehicle: at each communication point it gives the drive the wheelset centre's speed along the
track, each wheel's normal load and friction condition, and the driver's torque request; the drive (motor,
inverter, vector control, protection, the torsional chain and the contacts) runs in raildrive's own compiled
kernel from the last communication point to the next, with the wheelset speed held over the interval, and gives
back each wheel's longitudinal creep force, the wheel speeds, the axle and motor torques, i_1q and the DC-link
current. The kernel's own steps are as in any run (switching instants, at most ``solver.max_step``); a call ends
exactly at the communication point (``SI_HARD_STOP``), so the host's step is free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control import layout as cl
from ..errors import InputError
from ..models.adhesion import creep_force_row, pack_condition
from ..models.motor import currents, torque
from ..parameters.drive import DriveParams
from ..scenarios.model import Scenario
from . import layout as sl
from .assembly import assemble
from .bundles import Buffers, Status
from .kernel import run_kernel
from .wheelset import _work, operators_for

#: Outputs of :meth:`DriveStepper.outputs`, in order, with their units.
OUTPUTS = {
    "F_W1": "N", "F_W2": "N", "omega_W1": "rad/s", "omega_W2": "rad/s", "torque_axle": "N·m", "M_e": "N·m",
    "i_1q": "A", "i_dc": "A",
}
#: What each output is.
OUTPUT_DESCRIPTIONS = {
    "F_W1": "longitudinal creep force of wheel W1 (right), positive in traction",
    "F_W2": "longitudinal creep force of wheel W2 (left), positive in traction",
    "omega_W1": "angular speed of wheel W1", "omega_W2": "angular speed of wheel W2",
    "torque_axle": "torque in the axle between the wheels", "M_e": "electromagnetic torque of the motor",
    "i_1q": "torque-producing stator current, as the controller sampled it last",
    "i_dc": "DC-link current drawn by the inverter, mean over the last communication step",
}


@dataclass
class StepInputs:
    """What the host gives the drive at a communication point (SI units)."""

    torque_request: float  # N·m
    speed: float  # m/s, the wheelset centre's speed along the track
    wheel_loads: tuple[float, ...]  # N, per wheel in the drive's wheel order
    conditions: tuple[str, ...]  # friction condition per wheel (names of the parameter set's contact.conditions)


def _entry_point(args: tuple, t_stop: float):
    """The compiled kernel's entry point for these arguments' types: calling it skips numba's type dispatch
    (about 0.1 ms per call with the kernel's nested bundles, against a few µs)."""
    import numba

    sig = tuple(numba.typeof(a) for a in (*args, t_stop))
    for key, cres in run_kernel.overloads.items():
        if tuple(key) == sig:
            return cres.entry_point
    return run_kernel


class DriveStepper:
    """A single wheelset drive advanced from communication point to communication point.

    Parameters
    ----------
    params : DriveParams
        The drive's parameter set.
    inverter : {"switching", "averaged"}
        Switching-level PWM, or the mean voltage of each sample (then with RK4 steps, so that a call may end
        anywhere).
    initial_speed : float
        Wheelset speed at t = 0 (m/s); the machine is magnetised for it and the chain turns with it.
    max_step : float
        Largest kernel step (s).
    torque_start : float, optional
        ``None`` (default): the torque reference starts from zero and rises at the controller's rate limit, as in a
        scenario with ``torque_ramped = true``. A value (N·m): the reference starts at this request (within the
        torque and power limits at ``initial_speed``), as with ``torque_ramped = false``.
    """

    def __init__(self, params: DriveParams, inverter: str = "switching", initial_speed: float = 0.0,
                 max_step: float = 50e-6, torque_start: float | None = None):
        scenario = Scenario.model_validate({
            "name": "co-simulation", "mode": "constant-speed", "duration": 1e9, "initial_speed": initial_speed,
            "torque_request": 0.0 if torque_start is None else torque_start, "torque_ramped": torque_start is None,
            "outputs": {"rate": 1e-6},  # nothing is recorded: the outputs come from the state at each point
            "solver": {"inverter": inverter, "max_step": max_step, "averaged_integrator": "rk4",
                       "averaged_max_step": min(max_step, 150e-6)},
        })
        self.params = params
        ki = assemble(params, scenario)
        self._ki = ki
        lay = ki.layout
        self._wheels = list(params.drivetrain.wheels)
        self._conditions = dict(params.contact.conditions)
        self.y = ki.y0.copy()
        self.control = ki.control._replace(cs=ki.control.cs.copy(), cg=ki.control.cg.copy())
        self.events = ki.events._replace(tq_t=np.zeros((1, 1)), tq_v=np.zeros((1, 1)),
                                         tq_n=np.ones(1, dtype=np.int64), fr_t=np.zeros((lay.W, 1)),
                                         fr_c=ki.events.fr_c[:, :1, :].copy(), fr_n=np.ones(lay.W, dtype=np.int64))
        si = ki.solver.si.copy()
        si[sl.SI_N_OUT] = 0
        si[sl.SI_FAST_ON] = 0
        si[sl.SI_HARD_STOP] = 1
        self.solver = ki.solver._replace(si=si)
        self.buffers = Buffers(out=np.zeros((8, lay.n_columns)), fast=np.zeros((8, lay.n_fast_columns)),
                               last=np.zeros((lay.D, 4)), mass_col=lay.mass_col, spring_col=lay.spring_col)
        self.status = Status(st=np.zeros(sl.N_ST, dtype=np.int64), sf=np.zeros(sl.N_SF))
        self.work = _work(ki)
        self._ops = operators_for(ki)
        self.time = 0.0
        self._entry = None  # the compiled kernel's entry point for these argument types (no dispatch per call)
        self._e_dc = 0.0
        self._i_dc = 0.0
        names = ki.mass_names
        self._iw = [names.index(w) for w in self._wheels]
        self._axle = ki.plant.idr[0, sl.ID_AXLE]

    def _set_inputs(self, inputs: StepInputs) -> None:
        if not (math.isfinite(inputs.torque_request) and inputs.torque_request >= 0.0):
            raise InputError(f"torque request must be finite and >= 0, got {inputs.torque_request}")
        if not math.isfinite(inputs.speed):
            raise InputError(f"wheelset speed must be finite, got {inputs.speed}")
        if len(inputs.wheel_loads) != len(self._wheels) or len(inputs.conditions) != len(self._wheels):
            raise InputError(f"give one wheel load and one friction condition per wheel {self._wheels}")
        for q in inputs.wheel_loads:
            if not (math.isfinite(q) and q > 0.0):
                raise InputError(f"wheel loads must be finite and positive, got {q}")
        self.events.tq_v[0, 0] = inputs.torque_request
        self.y[self._ki.layout.veh_v[0]] = inputs.speed
        for j, (q, c) in enumerate(zip(inputs.wheel_loads, inputs.conditions, strict=True)):
            if c not in self._conditions:
                raise InputError(f"unknown friction condition '{c}' (known: {sorted(self._conditions)})")
            self.work.qw[j] = q
            self.events.fr_c[j, 0, :] = pack_condition(self._conditions[c])
            self.work.cond[j, :] = self.events.fr_c[j, 0, :]

    def step(self, t_next: float, inputs: StepInputs) -> dict[str, float]:
        """Advance from the present time to ``t_next`` (s) with ``inputs`` held; return :meth:`outputs`.

        Raises
        ------
        InputError
            For a bad input (non-finite, a wheel load <= 0, an unknown condition, ``t_next`` before now).
        DivergenceError
            If the drive diverges.
        """
        from ..errors import DivergenceError

        if not (math.isfinite(t_next) and t_next >= self.time):
            raise InputError(f"the next communication point must be finite and not before {self.time}, got {t_next}")
        self._set_inputs(inputs)
        st = self.status.st
        args = (self.y, self._ki.plant, self.control, self.events, self.solver, self.buffers, self.work,
                self._ops.bundle, self.status)
        t_before = self.time
        while True:
            if self._entry is None:
                run_kernel(*args, t_next)
                self._entry = _entry_point(args, t_next)
            else:
                self._entry(*args, t_next)
            if st[sl.ST_NEED_OPS]:
                self._ops.serve()
                continue
            if st[sl.ST_STATUS]:
                names = self._ki.layout.state_names()
                raise DivergenceError(float(self.status.sf[sl.SF_T_FAIL]), names[int(st[sl.ST_I_FAIL])],
                                      float(self.status.sf[sl.SF_V_FAIL]))
            break
        self.time = float(self.status.sf[sl.SF_T]) if t_next > 0 else 0.0
        e_dc = float(self.y[self._ki.layout.integ[0] + sl.DI_DC])
        if self.time > t_before:
            u_dc = 2.0 * self._ki.plant.pd[0, sl.PD_HALF_UDC]
            self._i_dc = (e_dc - self._e_dc) / (u_dc * (self.time - t_before))
        self._e_dc = e_dc
        return self.outputs()

    def outputs(self) -> dict[str, float]:
        """The drive's outputs at the present time (:data:`OUTPUTS`)."""
        ki, y, W = self._ki, self.y, self.work
        P = ki.plant
        v = y[ki.layout.veh_v[0]]
        out: dict[str, float] = {}
        for j, w in enumerate(self._wheels):
            r_w = P.wf[j, sl.WF_RADIUS]
            omega = y[P.spd_of[self._iw[j]]]
            out[f"F_{w}"] = float(creep_force_row(r_w * omega - v, v, W.qw[j], P.wf[j, sl.WF_CREEP],
                                                  P.wf[j, sl.WF_VMIN], W.cond, j))
            out[f"omega_{w}"] = float(omega)
        r = self._axle
        tw = P.sp_ba[r] * y[P.ang_of[P.sp_a[r]]] + P.sp_bb[r] * y[P.ang_of[P.sp_b[r]]]
        tw_rate = P.sp_ba[r] * y[P.spd_of[P.sp_a[r]]] + P.sp_bb[r] * y[P.spd_of[P.sp_b[r]]]
        out["torque_axle"] = float(P.sp_k[r] * tw + P.sp_c[r] * tw_rate)
        pm = P.pm[0]
        i1a, i1b, _, _ = currents(y[0], y[1], y[2], y[3], pm)
        out["M_e"] = float(torque(y[0], y[1], i1a, i1b, pm))
        out["i_1q"] = float(self.control.cs[0, cl.S_IQ])
        out["i_dc"] = float(self._i_dc)
        return out
