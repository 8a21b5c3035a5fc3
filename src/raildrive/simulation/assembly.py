"""Model assembly: validated parameters and scenario -> the packed arrays of the compiled kernel.

Each component documents its own packing (``models.motor.pack_motor``, ``models.vehicle.pack_vehicle``,
``models.adhesion.pack_condition``, ``control.layout.pack_control``); this module only puts them together,
together with the chain's spring table and the scenario's event tables.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control import layout as cl
from ..models.adhesion import pack_condition
from ..models.drivetrain import chain_matrices
from ..models.motor import pack_motor
from ..models.vehicle import pack_vehicle
from ..parameters.drive import DriveParams
from ..scenarios.model import FrictionEvent, Scenario, TorqueEvent
from . import layout as sl


@dataclass
class KernelInputs:
    """Everything the kernel needs, as plain arrays (see :func:`raildrive.simulation.kernel.run_kernel`)."""

    y0: np.ndarray
    n: int
    pm: np.ndarray
    pv: np.ndarray
    pp: np.ndarray
    pc: np.ndarray
    cs: np.ndarray
    ps: np.ndarray
    Jinv: np.ndarray
    sp_a: np.ndarray
    sp_b: np.ndarray
    sp_ba: np.ndarray
    sp_bb: np.ndarray
    sp_k: np.ndarray
    sp_c: np.ndarray
    wheel_idx: np.ndarray
    wheel_Q: np.ndarray
    fr_t: np.ndarray
    fr_c: np.ndarray
    fr_n: np.ndarray
    tq_t: np.ndarray
    tq_v: np.ndarray
    n_out: int
    n_fast: int
    mass_names: list[str]
    spring_names: list[str]
    wheel_names: list[str]


def friction_tables(params: DriveParams, scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Breakpoint tables of the Polach parameters per wheel (linear ramps between conditions)."""
    wheels = list(params.drivetrain.wheels)
    rows: list[list[tuple[float, np.ndarray]]] = []
    for w in wheels:
        cond = pack_condition(params.contact.conditions[params.contact.wheels[w].condition])
        table = [(0.0, cond)]
        events = sorted((e for e in scenario.events if isinstance(e, FrictionEvent) and e.wheel == w),
                        key=lambda e: e.time)
        for e in events:
            new = pack_condition(params.contact.conditions[e.condition])
            table.append((e.time, table[-1][1]))
            table.append((e.time + e.ramp, new))
        rows.append(table)
    nmax = max(len(r) for r in rows)
    fr_t = np.full((2, nmax), np.inf)
    fr_c = np.zeros((2, nmax, 5))
    fr_n = np.zeros(2, dtype=np.int64)
    for j, table in enumerate(rows):
        for q, (t, c) in enumerate(table):
            fr_t[j, q] = t
            fr_c[j, q] = c
        fr_n[j] = len(table)
    return fr_t, fr_c, fr_n


def check_scenario_against_params(params: DriveParams, scenario: Scenario, label: str | None = None) -> None:
    """Events must name wheels and conditions the parameter set has.

    ``label`` names the scenario's source in the message (its file); default: the scenario's name.
    """
    from ..errors import ScenarioError

    label = label or f"scenario '{scenario.name}'"
    for j, e in enumerate(scenario.events):
        if isinstance(e, FrictionEvent):
            if e.wheel not in params.drivetrain.wheels:
                raise ScenarioError(f"unknown wheel '{e.wheel}' (wheels: {list(params.drivetrain.wheels)})",
                                    file=label, key=f"events.{j}.wheel")
            if e.condition not in params.contact.conditions:
                raise ScenarioError(
                    f"unknown friction condition '{e.condition}' of parameter set '{params.name}' "
                    f"(known: {sorted(params.contact.conditions)})", file=label, key=f"events.{j}.condition")


def integrator(scenario: Scenario) -> tuple[str, float]:
    """The kernel's integrator for this scenario and its step bound (s).

    ``"exponential"`` (ETDRK4, :mod:`raildrive.simulation.exponential`) for averaged runs of the drive
    (default bound 1 ms: one step per control sample); ``"rk4"`` otherwise: at switching level (bound
    ``max_step``, steps also cut at the switching instants), with ``averaged_integrator = "rk4"``, and
    on the bench, whose rotor is held (default averaged bound 150 µs).
    """
    solver = scenario.solver
    if solver.inverter == "switching":
        return "rk4", solver.max_step
    exponential = solver.averaged_integrator == "exponential" and scenario.mode != "bench"
    default = 1e-3 if exponential else 150e-6
    bound = solver.averaged_max_step if solver.averaged_max_step is not None else default
    return ("exponential" if exponential else "rk4"), bound


def step_length(params: DriveParams, scenario: Scenario) -> float:
    """The averaged inverter's integration step (s): the control sample in equal steps within the bound.

    At switching level the steps are also cut at the switching instants; this returns the bound then.
    """
    _, bound = integrator(scenario)
    if scenario.solver.inverter == "switching":
        return bound
    Ts = 0.5 / params.inverter.f_carrier
    return Ts / math.ceil(Ts / bound - 1e-9)


def assemble(params: DriveParams, scenario: Scenario,
             detector_coeffs: tuple[float, float, float, float, float] | None = None) -> KernelInputs:
    """Pack parameters and scenario into :class:`KernelInputs`."""
    check_scenario_against_params(params, scenario)
    chain = params.drivetrain
    mats = chain_matrices(chain)
    names = mats.mass_names
    n = len(names)
    ns = len(mats.spring_names)
    sp_a = np.zeros(ns, dtype=np.int64)
    sp_b = np.zeros(ns, dtype=np.int64)
    sp_ba = np.zeros(ns)
    sp_bb = np.zeros(ns)
    for r, s in enumerate(chain.springs.values()):
        sp_a[r] = names.index(s.between[0])
        sp_b[r] = names.index(s.between[1])
        sp_ba[r] = mats.B[r, sp_a[r]]
        sp_bb[r] = mats.B[r, sp_b[r]]
    Jinv = 1.0 / np.diag(mats.M)
    wheels = list(chain.wheels)
    wheel_idx = np.array([names.index(w) for w in wheels], dtype=np.int64)
    wheel_Q = np.array([params.contact.wheels[w].wheel_load for w in wheels])
    r = params.vehicle.wheel_radius
    i = chain.gear_ratio
    solver = scenario.solver
    averaged = solver.inverter == "averaged"
    method, h_max = integrator(scenario)

    pm = pack_motor(params.motor)
    pv = pack_vehicle(params.vehicle, scenario.gradient)
    pp = np.zeros(sl.N_PP)
    pp[sl.P_MODE] = {"vehicle": sl.MODE_VEHICLE, "constant-speed": sl.MODE_CONSTANT_SPEED,
                     "bench": sl.MODE_BENCH}[scenario.mode]
    pp[sl.P_CREEP] = params.contact.creep_stiffness
    pp[sl.P_VMIN] = params.contact.creep_speed_min
    slope = max(0.5 * (c.k_A + c.k_S) for c in params.contact.conditions.values())
    pp[sl.P_LAMBDA0] = r * r * slope * params.contact.creep_stiffness * float(np.max(Jinv[wheel_idx]))
    pp[sl.P_RADIUS] = r
    pp[sl.P_HALF_UDC] = 0.5 * params.inverter.U_dc
    pp[sl.P_RIP_A] = params.inverter.dc_ripple_amplitude
    pp[sl.P_RIP_W] = 2.0 * math.pi * params.inverter.dc_ripple_frequency
    pp[sl.P_IROT] = names.index(chain.rotor)
    pp[sl.P_IAXLE] = chain.spring_index(chain.axle)
    pp[sl.P_IPINION] = chain.spring_index(chain.pinion_shaft)
    pp[sl.P_DEAD] = params.inverter.dead_time
    pp[sl.P_MOD_AVG] = 1.0 if averaged else 0.0
    pp[sl.P_STOP] = scenario.stop_speed or 0.0

    # initial state: machine magnetised to the flux the control asks for at this speed (field weakening
    # above base speed), chain turning rigidly with the vehicle
    v0 = scenario.initial_speed
    omega_w = v0 / r
    omega_R0 = omega_w * i
    psi = params.control.psi_2_rated * min(1.0, params.control.base_speed / omega_R0) if omega_R0 > 0 else \
        params.control.psi_2_rated
    y0 = np.zeros(4 + 2 * n + 2 + sl.N_INTEGRALS)
    for j, m in enumerate(chain.masses.values()):
        y0[4 + n + j] = omega_w * (i if m.side == "motor" else 1.0)
    if scenario.mode == "bench":
        b = scenario.bench
        pp[sl.P_BENCH_SINE] = 1.0 if b.supply == "sine" else 0.0
        pp[sl.P_BENCH_U] = b.voltage * math.sqrt(2.0) / math.sqrt(3.0)
        pp[sl.P_BENCH_W] = 2.0 * math.pi * b.frequency
        y0[4 + n + names.index(chain.rotor)] = b.speed
        psi = 0.0  # the bench starts from a de-energised machine
    m_ = params.motor
    y0[0] = m_.L_1 / m_.L_h * psi  # i_1 = psi/L_h along alpha, i_2 = 0
    y0[2] = psi
    y0[4 + 2 * n] = v0

    pc = cl.pack_control(params, detector_coeffs)
    pc[cl.AS_SEED] = solver.seed
    cs = np.zeros(cl.N_CS)
    cs[cl.S_PSI] = psi if psi > 0 else 0.05 * params.control.psi_2_rated
    cs[cl.S_PSI_REF] = psi
    cs[cl.S_M_LIM] = 1e30
    # without the ramp the reference starts at the request, within the torque and power limits at this speed
    m_start = min(scenario.torque_request, params.control.torque_max,
                  params.control.power_max / omega_R0 if omega_R0 > 0 else np.inf)
    cs[cl.S_M_RL] = 0.0 if scenario.torque_ramped else m_start
    cs[cl.S_AS_VF] = v0
    cs[cl.S_AS_WF] = v0
    cs[cl.S_AS_FIRST] = -1.0
    cs[cl.S_D_FIRST] = -1.0
    cs[cl.S_AS_HOLD_UNTIL] = -1.0
    # preload the d integrator with the stator drop of the magnetising current
    cs[cl.S_INT_D] = pc[cl.C_RSIGMA] * psi / m_.L_h

    ps = np.zeros(sl.N_PS)
    ps[sl.S_T_END] = scenario.duration
    ps[sl.S_H_MAX] = h_max
    ps[sl.S_STAB] = solver.stability_factor
    ps[sl.S_OUT_DT] = 1.0 / scenario.outputs.rate
    ps[sl.S_OUT_START] = scenario.outputs.start
    ps[sl.S_FAST_DT] = 1.0 / scenario.outputs.fast_rate
    ps[sl.S_FAST_ON] = 1.0 if scenario.outputs.fast else 0.0
    ps[sl.S_SEED] = solver.seed
    ps[sl.S_EXPONENTIAL] = 1.0 if method == "exponential" else 0.0

    span = max(scenario.duration - scenario.outputs.start, 0.0)
    n_out = math.floor(span * scenario.outputs.rate + 1e-9) + 1
    n_fast = math.floor(span * scenario.outputs.fast_rate + 1e-9) + 1 if scenario.outputs.fast else 1

    ps[sl.S_N_OUT] = n_out
    ps[sl.S_N_FAST] = n_fast

    tq_times = [0.0] + [e.time for e in scenario.events if isinstance(e, TorqueEvent)]
    tq_vals = [scenario.torque_request] + [e.value for e in scenario.events if isinstance(e, TorqueEvent)]
    order = np.argsort(tq_times, kind="stable")
    fr_t, fr_c, fr_n = friction_tables(params, scenario)
    return KernelInputs(
        y0=y0, n=n, pm=pm, pv=pv, pp=pp, pc=pc, cs=cs, ps=ps, Jinv=Jinv, sp_a=sp_a, sp_b=sp_b, sp_ba=sp_ba,
        sp_bb=sp_bb, sp_k=mats.k.copy(), sp_c=mats.c.copy(), wheel_idx=wheel_idx, wheel_Q=wheel_Q,
        fr_t=fr_t, fr_c=fr_c, fr_n=fr_n, tq_t=np.asarray(tq_times)[order], tq_v=np.asarray(tq_vals)[order],
        n_out=n_out, n_fast=n_fast, mass_names=names, spring_names=list(mats.spring_names), wheel_names=wheels,
    )
