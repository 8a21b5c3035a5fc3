"""Model assembly: validated parameters and scenario -> the kernel's typed bundles of packed arrays.

Each component documents its own packing (``models.motor.pack_motor``, ``models.vehicle.pack_vehicle``,
``models.adhesion.pack_condition``, ``control.layout.pack_control``); the offsets come from
:func:`raildrive.simulation.layout.build_layout`; this module only puts them together, with the chains' spring
table, the wheels and the scenario's event tables. One wheelset scenario assembles one drive; a locomotive
scenario assembles every drive of the parameter set's ``[locomotive]`` on the whole vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control import layout as cl
from ..errors import ScenarioError
from ..models.adhesion import pack_condition
from ..models.drivetrain import chain_matrices
from ..models.excitations import pack_excitations
from ..models.gear_mesh import N_GM, pack_gear_mesh
from ..models.motor import pack_motor
from ..models.vehicle import pack_vehicle, pack_vehicle_values
from ..parameters.drive import DriveParams
from ..scenarios.model import FrictionEvent, Scenario, TorqueEvent
from . import layout as sl
from .bundles import Body, Control, Events, Plant, Route, Solver


@dataclass
class KernelInputs:
    """Everything the kernel needs (:func:`raildrive.simulation.kernel.run_kernel`) and what labels its output.

    ``plant``, ``control``, ``events``, ``solver`` are the bundles of :mod:`raildrive.simulation.bundles`;
    ``layout`` hands out every offset and column name; ``drives`` are the validated parameters of each drive.
    For one wheelset drive, the attributes ``n``, ``pm``, ``pc``, ``cs``, ``Jinv``, ``sp_*``, ``wheel_idx``,
    ``wheel_Q``, ``pv`` give that drive's arrays directly.
    """

    y0: np.ndarray
    layout: sl.Layout
    plant: Plant
    control: Control
    events: Events
    solver: Solver
    n_out: int
    n_fast: int
    method: str
    drives: list[DriveParams]
    locomotive: bool
    body_model: object | None = None
    route: object | None = None

    @property
    def n(self) -> int:
        """Number of masses (of all drives)."""
        return self.layout.M

    @property
    def pm(self) -> np.ndarray:
        return self.plant.pm[0]

    @property
    def pv(self) -> np.ndarray:
        """The (first) vehicle mass's packed parameters."""
        return self.plant.pv[0]

    @property
    def pc(self) -> np.ndarray:
        return self.control.pc[0]

    @property
    def cs(self) -> np.ndarray:
        return self.control.cs[0]

    @property
    def Jinv(self) -> np.ndarray:
        return self.plant.Jinv

    @property
    def sp_a(self) -> np.ndarray:
        return self.plant.sp_a

    @property
    def sp_b(self) -> np.ndarray:
        return self.plant.sp_b

    @property
    def sp_ba(self) -> np.ndarray:
        return self.plant.sp_ba

    @property
    def sp_bb(self) -> np.ndarray:
        return self.plant.sp_bb

    @property
    def sp_k(self) -> np.ndarray:
        return self.plant.sp_k

    @property
    def sp_c(self) -> np.ndarray:
        return self.plant.sp_c

    @property
    def wheel_idx(self) -> np.ndarray:
        """Global mass index of each wheel."""
        return self.plant.iwh[:, sl.IW_MASS].copy()

    @property
    def wheel_Q(self) -> np.ndarray:
        return self.plant.wf[:, sl.WF_Q].copy()

    @property
    def rotor_idx(self) -> np.ndarray:
        """Global mass index of each drive's rotor."""
        return self.plant.idr[:, sl.ID_ROTOR].copy()

    @property
    def wheel_radius(self) -> np.ndarray:
        """Radius of each wheel (m)."""
        return self.plant.wf[:, sl.WF_RADIUS].copy()

    @property
    def mass_names(self) -> list[str]:
        return [m for d in self.layout.drives for m in d.masses]

    @property
    def spring_names(self) -> list[str]:
        return [s for d in self.layout.drives for s in d.springs]

    @property
    def wheel_names(self) -> list[str]:
        return [w for d in self.layout.drives for w in d.wheels]


def _events_of(scenario: Scenario, kind: type, axle: int) -> list:
    """The scenario's events of ``kind`` that act on ``axle`` (1-based), by time."""
    return sorted((e for e in scenario.events if isinstance(e, kind) and e.axle in (None, axle)),
                  key=lambda e: e.time)


def friction_tables(drives: list[DriveParams], scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Breakpoint tables of the Polach parameters per wheel of every drive (linear ramps between conditions)."""
    rows: list[list[tuple[float, np.ndarray]]] = []
    for axle, params in enumerate(drives, start=1):
        events = _events_of(scenario, FrictionEvent, axle)
        for w in params.drivetrain.wheels:
            cond = pack_condition(params.contact.conditions[params.contact.wheels[w].condition])
            table = [(0.0, cond)]
            for e in (e for e in events if e.wheel == w):
                new = pack_condition(params.contact.conditions[e.condition])
                table.append((e.time, table[-1][1]))
                table.append((e.time + e.ramp, new))
            rows.append(table)
    nmax = max(len(r) for r in rows)
    fr_t = np.full((len(rows), nmax), np.inf)
    fr_c = np.zeros((len(rows), nmax, 5))
    fr_n = np.zeros(len(rows), dtype=np.int64)
    for j, table in enumerate(rows):
        for q, (t, c) in enumerate(table):
            fr_t[j, q] = t
            fr_c[j, q] = c
        fr_n[j] = len(table)
    return fr_t, fr_c, fr_n


def torque_tables(drives: list[DriveParams], scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per drive the torque request's breakpoints (piecewise constant from each time on)."""
    rows = []
    for axle in range(1, len(drives) + 1):
        events = [e for e in scenario.events if isinstance(e, TorqueEvent) and e.axle in (None, axle)]
        times = [0.0] + [e.time for e in events]
        values = [scenario.torque_request] + [e.value for e in events]
        order = np.argsort(times, kind="stable")
        rows.append((np.asarray(times)[order], np.asarray(values)[order]))
    nmax = max(len(t) for t, _ in rows)
    tq_t = np.full((len(rows), nmax), np.inf)
    tq_v = np.zeros((len(rows), nmax))
    tq_n = np.zeros(len(rows), dtype=np.int64)
    for d, (t, v) in enumerate(rows):
        tq_t[d, : t.size] = t
        tq_v[d, : v.size] = v
        tq_n[d] = t.size
    return tq_t, tq_v, tq_n


def check_scenario_against_params(params: DriveParams, scenario: Scenario, label: str | None = None) -> None:
    """Events must name wheels, conditions and axles the parameter set has.

    ``label`` names the scenario's source in the message (its file); default: the scenario's name.
    """
    label = label or f"scenario '{scenario.name}'"
    if scenario.model == "locomotive":
        if params.locomotive is None:
            raise ScenarioError(f"a locomotive scenario needs a parameter set with a [locomotive] section "
                                f"('{params.name}' has none)", file=label, key="model")
        axles = params.locomotive.axles
    else:
        axles = 1
    for j, e in enumerate(scenario.events):
        if e.axle is not None and e.axle > axles:
            raise ScenarioError(f"axle {e.axle} does not exist: the locomotive of '{params.name}' has {axles}",
                                file=label, key=f"events.{j}.axle")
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


def scenario_drives(params: DriveParams, scenario: Scenario) -> list[DriveParams]:
    """The drives a scenario runs: the set's one drive, or every drive of its locomotive."""
    if scenario.model != "locomotive":
        return [params]
    from ..parameters.locomotive import locomotive_drives

    check_scenario_against_params(params, scenario)
    return locomotive_drives(params)


def _check_drives(drives: list[DriveParams], scenario: Scenario) -> None:
    if scenario.solver.inverter != "averaged":
        return
    f = {p.inverter.f_carrier for p in drives}
    offsets = {p.inverter.carrier_offset for p in drives}
    if len(f) > 1 or offsets != {0.0}:
        raise ScenarioError("the averaged inverter needs one carrier frequency and no carrier offsets for every "
                            f"drive (got f_carrier {sorted(f)} Hz, carrier_offset {sorted(offsets)})",
                            file=f"scenario '{scenario.name}'", key="solver.inverter")


def assemble(params: DriveParams, scenario: Scenario,
             detector_coeffs: list[tuple[float, float, float, float, float] | None] | tuple | None = None
             ) -> KernelInputs:
    """Pack parameters and scenario into :class:`KernelInputs`.

    ``detector_coeffs``: the current detector's biquad per drive (a list, one entry per drive, or one tuple for
    every drive); ``None`` leaves the detectors off.
    """
    check_scenario_against_params(params, scenario)
    locomotive = scenario.model == "locomotive"
    drives = scenario_drives(params, scenario)
    _check_drives(drives, scenario)
    D = len(drives)
    if detector_coeffs is None or isinstance(detector_coeffs, tuple):
        detector_coeffs = [detector_coeffs] * D
    mats = [chain_matrices(p.drivetrain) for p in drives]
    vehicle = params.locomotive.vehicle if locomotive else "shares"
    body_model = None
    if vehicle == "body":
        from ..models.body import body_model as make_body

        body_model = make_body(params)
    layout = sl.build_layout(
        [sl.DriveNames(list(m.mass_names), list(m.spring_names), list(p.drivetrain.wheels))
         for m, p in zip(mats, drives, strict=True)], locomotive, vehicle,
        list(body_model.dof_names) if body_model is not None else None, route=scenario.route is not None)
    M = layout.M
    S = sum(len(m.spring_names) for m in mats)
    W = layout.W
    solver = scenario.solver
    method, h_max = integrator(scenario)
    mode = {"vehicle": sl.MODE_VEHICLE, "constant-speed": sl.MODE_CONSTANT_SPEED, "bench": sl.MODE_BENCH}[
        scenario.mode]

    # ---- chains, wheels, drives
    Jinv = np.zeros(M)
    sp_a = np.zeros(S, dtype=np.int64)
    sp_b = np.zeros(S, dtype=np.int64)
    sp_ba, sp_bb, sp_k, sp_c = np.zeros(S), np.zeros(S), np.zeros(S), np.zeros(S)
    wf = np.zeros((W, sl.N_WF))
    iwh = np.zeros((W, sl.N_IW), dtype=np.int64)
    pd = np.zeros((D, sl.N_PD))
    idr = np.zeros((D, sl.N_ID), dtype=np.int64)
    pm = np.zeros((D, len(pack_motor(drives[0].motor))))
    lam0 = 0.0
    for d, (p, mat) in enumerate(zip(drives, mats, strict=True)):
        m0, s0, w0 = int(layout.mass0[d]), int(layout.spring0[d]), int(layout.wheel0[d])
        names = mat.mass_names
        chain = p.drivetrain
        Jinv[m0 : m0 + len(names)] = 1.0 / np.diag(mat.M)
        for r, s in enumerate(chain.springs.values()):
            a, b = names.index(s.between[0]), names.index(s.between[1])
            sp_a[s0 + r], sp_b[s0 + r] = m0 + a, m0 + b
            sp_ba[s0 + r], sp_bb[s0 + r] = mat.B[r, a], mat.B[r, b]
        sp_k[s0 : s0 + len(mat.k)] = mat.k
        sp_c[s0 : s0 + len(mat.c)] = mat.c
        r_w = p.vehicle.wheel_radius
        for q, w in enumerate(chain.wheels):
            j = w0 + q
            iwh[j, sl.IW_MASS] = m0 + names.index(w)
            iwh[j, sl.IW_DRIVE] = d
            iwh[j, sl.IW_COL] = layout.wheel_col[j]
            iwh[j, sl.IW_VEH] = 0 if vehicle == "rigid" else d  # its share, or its axle on the body
            iwh[j, sl.IW_V] = _wheelset_speed_index(layout, vehicle, d, body_model)
            wf[j, sl.WF_Q] = p.contact.wheels[w].wheel_load
            wf[j, sl.WF_RADIUS] = r_w
            wf[j, sl.WF_CREEP] = p.contact.creep_stiffness
            wf[j, sl.WF_VMIN] = p.contact.creep_speed_min
        slope = max(0.5 * (c.k_A + c.k_S) for c in p.contact.conditions.values())
        wheel_jinv = max(Jinv[m0 + names.index(w)] for w in chain.wheels)
        lam0 = max(lam0, r_w * r_w * slope * p.contact.creep_stiffness * wheel_jinv)
        pm[d] = pack_motor(p.motor)
        inv = p.inverter
        Ts = 0.5 / inv.f_carrier
        pd[d, sl.PD_RADIUS] = r_w
        pd[d, sl.PD_HALF_UDC] = 0.5 * inv.U_dc
        pd[d, sl.PD_RIP_A] = inv.dc_ripple_amplitude
        pd[d, sl.PD_RIP_W] = 2.0 * math.pi * inv.dc_ripple_frequency
        pd[d, sl.PD_DEAD] = inv.dead_time
        pd[d, sl.PD_TS] = Ts
        pd[d, sl.PD_PHASE] = inv.carrier_offset * 2.0 * Ts
        idr[d, sl.ID_PSI] = layout.psi[d]
        idr[d, sl.ID_ROTOR] = m0 + names.index(chain.rotor)
        idr[d, sl.ID_MASS0], idr[d, sl.ID_NMASS] = m0, len(names)
        idr[d, sl.ID_SPRING0], idr[d, sl.ID_NSPRING] = s0, len(mat.spring_names)
        idr[d, sl.ID_WHEEL0], idr[d, sl.ID_NWHEEL] = w0, len(chain.wheels)
        idr[d, sl.ID_AXLE] = s0 + chain.spring_index(chain.axle)
        idr[d, sl.ID_PINION] = s0 + chain.spring_index(chain.pinion_shaft)
        idr[d, sl.ID_INT] = layout.integ[d]
        idr[d, sl.ID_COL] = layout.drive_col[d]
        idr[d, sl.ID_FAST] = d * sl.N_FAST_CHANNELS
        idr[d, sl.ID_VEH] = 0 if vehicle == "rigid" else d
        idr[d, sl.ID_V] = _wheelset_speed_index(layout, vehicle, d, body_model)
        idr[d, sl.ID_MESH] = s0 + _mesh_spring(chain)
        pd[d, sl.PD_GEAR] = chain.gear_ratio
        if chain.gear_mesh is not None and chain.gear_mesh.active:
            if chain.spring_index(chain.gear_mesh.spring) != _mesh_spring(chain):
                raise ScenarioError(f"gear_mesh.spring '{chain.gear_mesh.spring}' is not the chain's first spring "
                                    "across the gear", file=f"scenario '{scenario.name}'", key="drivetrain.gear_mesh")
            if method == "exponential":
                raise ScenarioError("the gear mesh's excitations (transmission error, stiffness variation, "
                                    "backlash) act inside the chain, which the exponential integrator treats as "
                                    "linear: use solver.averaged_integrator = \"rk4\" or the switching inverter",
                                    file=f"scenario '{scenario.name}'", key="solver.averaged_integrator")
            pd[d, sl.PD_GM0 : sl.PD_GM0 + N_GM] = pack_gear_mesh(chain)
    if not locomotive:
        pv = pack_vehicle(params.vehicle, scenario.gradient)[None, :]
    elif vehicle == "shares":
        pv = np.array([pack_vehicle(p.vehicle, scenario.gradient) for p in drives])
    elif vehicle == "rigid":
        loco = params.locomotive
        pv = pack_vehicle_values(loco.mass + loco.trailing_mass, loco.resistance_A + loco.trailing_resistance_A,
                                 loco.resistance_B + loco.trailing_resistance_B,
                                 loco.resistance_C + loco.trailing_resistance_C, scenario.gradient)[None, :]
    else:  # the body: the locomotive's Davis terms (rail level and drag) and the train's
        loco = params.locomotive
        pv = np.array([pack_vehicle_values(loco.mass, loco.resistance_A, loco.resistance_B, loco.resistance_C, 0.0),
                       pack_vehicle_values(max(loco.trailing_mass, 1.0), loco.trailing_resistance_A,
                                           loco.trailing_resistance_B, loco.trailing_resistance_C, 0.0)])

    pg = np.zeros(sl.N_PG)
    pg[sl.PG_LAMBDA0] = lam0
    pg[sl.PG_VMIN] = float(np.min(wf[:, sl.WF_VMIN]))
    pg[sl.PG_STOP] = scenario.stop_speed or 0.0
    ig = np.zeros(sl.N_IG, dtype=np.int64)
    ig[sl.IG_MODE] = mode
    ig[sl.IG_AVERAGED] = 1 if solver.inverter == "averaged" or (
        scenario.mode == "bench" and scenario.bench.supply == "sine") else 0
    ig[sl.IG_D] = D
    ig[sl.IG_Z0], ig[sl.IG_ZN], ig[sl.IG_IV], ig[sl.IG_VINT] = layout.z0, layout.z_size, layout.iv, layout.vint
    ig[sl.IG_NV] = layout.n_vehicle
    ig[sl.IG_VEHICLE] = {"shares": sl.VEHICLE_SHARES, "rigid": sl.VEHICLE_RIGID, "body": sl.VEHICLE_BODY}[vehicle]
    body = _pack_body(body_model, layout, scenario, pg) if body_model is not None else _no_body()
    if body_model is not None:
        aero = params.locomotive.body.aerodynamics
        pg[sl.PG_AERO] = 0.5 * aero.air_density * aero.drag_area
    if body_model is not None and params.locomotive.axle_load_compensation:
        from ..analysis.vehicle import compensation

        comp = compensation(body_model)  # drive d is axle d + 1 (1 leading)
        pd[:, sl.PD_COMP_Q0] = comp.static_axle_loads
        pd[:, sl.PD_COMP_G] = comp.gain
        ig[sl.IG_COMP] = 1
    if body_model is not None:
        ig[sl.IG_NQ] = body_model.n_dof
        ig[sl.IG_BODY_COL] = layout.body_col
        train = "x_train" if body_model.has_train else "x_b"
        ig[sl.IG_V_TRAIN] = layout.qvel[body_model.index[train]]
    route_obj = None
    if scenario.route is not None:
        from ..track.loader import load_route

        route_obj = load_route(scenario.route)
        route = _pack_route(route_obj, params, drives, layout, scenario, body_model)
        ig[sl.IG_ROUTE] = 1
        ig[sl.IG_ROUTE_COL] = layout.route_col
    else:
        route = _no_route()
    ref = params.locomotive.reference if locomotive else None
    ig[sl.IG_REF] = sl.REF_WHEELSETS if ref is not None and ref.source == "wheelsets" else sl.REF_MEASURED
    pg[sl.PG_ACC_LIMIT] = ref.accel_limit if ref is not None else 1.0

    # ---- initial state: each machine magnetised to the flux its control asks for at this speed (field weakening
    # above base speed), every chain turning rigidly with the vehicle
    v0 = scenario.initial_speed
    y0 = np.zeros(layout.N)
    pc = np.zeros((D, cl.N_PC))
    cs = np.zeros((D, cl.N_CS))
    for d, p in enumerate(drives):
        chain = p.drivetrain
        omega_w = v0 / p.vehicle.wheel_radius
        omega_R0 = omega_w * chain.gear_ratio
        ctrl = p.control
        psi = ctrl.psi_2_rated * min(1.0, ctrl.base_speed / omega_R0) if omega_R0 > 0 else ctrl.psi_2_rated
        m0 = int(layout.mass0[d])
        for j, m in enumerate(chain.masses.values()):
            y0[layout.spd_of[m0 + j]] = omega_w * (chain.gear_ratio if m.side == "motor" else 1.0)
        if scenario.mode == "bench":
            b = scenario.bench
            pd[d, sl.PD_BENCH_SINE] = 1.0 if b.supply == "sine" else 0.0
            pd[d, sl.PD_BENCH_U] = b.voltage * math.sqrt(2.0) / math.sqrt(3.0)
            pd[d, sl.PD_BENCH_W] = 2.0 * math.pi * b.frequency
            y0[layout.spd_of[idr[d, sl.ID_ROTOR]]] = b.speed
            psi = 0.0  # the bench starts from a de-energised machine
        mot = p.motor
        y0[layout.psi[d]] = mot.L_1 / mot.L_h * psi  # i_1 = psi/L_h along alpha, i_2 = 0
        y0[layout.psi[d] + 2] = psi
        pc[d] = cl.pack_control(p, detector_coeffs[d])
        pc[d, cl.AS_SEED] = solver.seed + 1_000_003 * d  # each drive its own noise stream; drive 1 the scenario's
        if ig[sl.IG_REF] == sl.REF_WHEELSETS:
            pc[d, cl.AS_REF_MODE] = 1.0
        c = cs[d]
        c[cl.S_PSI] = psi if psi > 0 else 0.05 * ctrl.psi_2_rated
        c[cl.S_PSI_REF] = psi
        c[cl.S_M_LIM] = 1e30
        # without the ramp the reference starts at the request, within the torque and power limits at this speed
        m_start = min(scenario.torque_request, ctrl.torque_max,
                      ctrl.power_max / omega_R0 if omega_R0 > 0 else np.inf)
        c[cl.S_M_RL] = 0.0 if scenario.torque_ramped else m_start
        c[cl.S_AS_VF] = v0
        c[cl.S_AS_WF] = v0
        c[cl.S_AS_FIRST] = -1.0
        c[cl.S_D_FIRST] = -1.0
        c[cl.S_AS_HOLD_UNTIL] = -1.0
        # preload the d integrator with the stator drop of the magnetising current
        c[cl.S_INT_D] = pc[d, cl.C_RSIGMA] * psi / mot.L_h
    y0[layout.veh_v] = v0
    if body_model is not None:  # the steady state of the initial traction, every part moving at v0 along the track
        y0[layout.qpos] = body_model.q_ref + _steady_body(body_model, params, drives, scenario, cs)
        if scenario.route is not None:
            y0[layout.qpos] += _rail_rest(body_model, route, scenario)
        y0[layout.qvel] = np.where([n.startswith("x_") for n in body_model.dof_names], v0, 0.0)
    xp, xs = pack_excitations(drives, scenario, pd, y0[[layout.ang_of[idr[d, sl.ID_ROTOR]] for d in range(D)]],
                              y0[[layout.spd_of[idr[d, sl.ID_ROTOR]] for d in range(D)]])
    cg = np.zeros(cl.N_CG)
    cg[cl.CG_VREF] = v0
    cg[cl.CG_T] = -1.0

    # ---- solver and output
    sv = np.zeros(sl.N_SV)
    si = np.zeros(sl.N_SI, dtype=np.int64)
    sv[sl.SV_T_END] = scenario.duration
    sv[sl.SV_H_MAX] = h_max
    sv[sl.SV_STAB] = solver.stability_factor
    sv[sl.SV_OUT_DT] = 1.0 / scenario.outputs.rate
    sv[sl.SV_OUT_START] = scenario.outputs.start
    sv[sl.SV_FAST_DT] = 1.0 / scenario.outputs.fast_rate
    si[sl.SI_FAST_ON] = 1 if scenario.outputs.fast else 0
    si[sl.SI_EXPONENTIAL] = 1 if method == "exponential" else 0
    span = max(scenario.duration - scenario.outputs.start, 0.0)
    n_out = math.floor(span * scenario.outputs.rate + 1e-9) + 1
    n_fast = math.floor(span * scenario.outputs.fast_rate + 1e-9) + 1 if scenario.outputs.fast else 1
    si[sl.SI_N_OUT] = n_out
    si[sl.SI_N_FAST] = n_fast

    fr_t, fr_c, fr_n = friction_tables(drives, scenario)
    tq_t, tq_v, tq_n = torque_tables(drives, scenario)
    held = np.zeros(layout.z_size, dtype=np.int64)
    held[layout.held] = 1
    plant = Plant(pg=pg, ig=ig, pd=pd, idr=idr, pm=pm, Jinv=Jinv, sp_a=sp_a, sp_b=sp_b, sp_ba=sp_ba, sp_bb=sp_bb,
                  sp_k=sp_k, sp_c=sp_c, wf=wf, iwh=iwh, pv=pv, ang_of=layout.ang_of, spd_of=layout.spd_of,
                  veh_v=layout.veh_v, veh_x=layout.veh_x, held=held, body=body, route=route)
    return KernelInputs(
        y0=y0, layout=layout, plant=plant, control=Control(pc=pc, cs=cs, cg=cg, xp=xp, xs=xs),
        events=Events(tq_t=tq_t, tq_v=tq_v, tq_n=tq_n, fr_t=fr_t, fr_c=fr_c, fr_n=fr_n),
        solver=Solver(sv=sv, si=si), n_out=n_out, n_fast=n_fast, method=method, drives=drives,
        locomotive=locomotive, body_model=body_model, route=route_obj,
    )


def _steady_body(model, params: DriveParams, drives: list[DriveParams], scenario: Scenario,
                 cs: np.ndarray) -> np.ndarray:
    """The body's deflection ``q - q_ref`` in steady running under the initial torque (zero if it starts at 0).

    Each axle's effort ``M i / r``, the housing reactions ``-M i``, the acceleration the efforts give against the
    running resistance and the gradient (all x masses and the train take their share): the quasi-static solve of
    :func:`raildrive.analysis.vehicle.load_transfer`, so that a run at speed and full torque starts without a
    start-up ringing of body, bogies and train.
    """
    from ..analysis.vehicle import static_solve, tractive_inputs
    from ..models.vehicle import running_resistance
    from ..units import G_ACCEL

    torque = cs[:, cl.S_M_RL]
    if not np.any(torque > 0.0):
        return np.zeros(model.n_dof)
    efforts = np.array([m * p.drivetrain.gear_ratio / p.vehicle.wheel_radius for m, p in zip(torque, drives,
                                                                                                strict=True)])
    loco = params.locomotive
    v0 = scenario.initial_speed
    pv = pack_vehicle_values(1.0, loco.resistance_A + loco.trailing_resistance_A,
                             loco.resistance_B + loco.trailing_resistance_B,
                             loco.resistance_C + loco.trailing_resistance_C, 0.0)
    m_all = loco.mass + loco.trailing_mass
    grade = G_ACCEL * math.sin(math.atan(scenario.gradient))
    accel = (efforts.sum() - float(running_resistance(v0, pv))) / m_all - grade
    du = tractive_inputs(model, efforts, accel + grade)  # d'Alembert and gravity along the track: -m (a + g_x)
    return static_solve(model, model.B @ du)


def _rail_rest(model, route_bundle: Route, scenario: Scenario) -> np.ndarray:
    """The body's static deflection on the route's irregular rail at the start (every wheelset on its rail)."""
    from ..analysis.vehicle import static_solve
    from ..models.body import IN_ETA, N_INPUTS
    from ..models.route_lookup import irregularity_at

    du = np.zeros(N_INPUTS)
    for d in range(4):
        s = scenario.route_start - route_bundle.d_ax[d]
        du[IN_ETA + d] = irregularity_at(s, route_bundle.irr_head, route_bundle.irr)[0]
    return static_solve(model, model.B @ du)


def _wheelset_speed_index(layout: sl.Layout, vehicle: str, d: int, body_model) -> int:
    """State index of the speed drive ``d``'s wheelset moves at along the track."""
    if vehicle == "body":
        return int(layout.qvel[body_model.index[f"x_w{d + 1}"]])
    return int(layout.veh_v[0 if vehicle == "rigid" else d])


def _mesh_spring(chain) -> int:
    """Index of the gear mesh in a chain: the spring between a motor-side and a wheelset-side mass."""
    for r, s in enumerate(chain.springs.values()):
        a, b = (chain.masses[m].side for m in s.between)
        if a != b:
            return r
    raise ValueError("the chain has no gear mesh (no spring between a motor-side and a wheelset-side mass)")


def _no_route() -> Route:
    """The route bundle of a run without one: empty arrays of the right types."""
    f = np.zeros
    i = lambda *shape: np.zeros(shape, dtype=np.int64)  # noqa: E731
    return Route(geometry=f((1, 4)), fr_s=f((2, 1)), fr_c=f((2, 1, 5)), fr_n=i(2), irr_head=f(3), irr=f((1, 2)),
                 att_head=f(9), att=f((1, 2, 2, 2, 4)), pr=f(sl.N_PR), d_ax=f(1), q0=f(1), rail=i(1), ct=f((1, 5)))


def _curving_for(params: DriveParams, body_model):
    """The curving parameters of the set, with the body's masses and heights where it has a body (one source)."""
    from ..parameters.curving import curving_of

    cur = curving_of(params)
    if body_model is None:
        return cur
    body = params.locomotive.body
    return cur.model_copy(update={
        "body_mass": body.car_body.mass, "body_cg_height": body.car_body.cg_height, "bogie_mass": body.bogie.mass,
        "bogie_cg_height": body.bogie.cg_height, "wheelset_mass": body.wheelset.mass})


_ATTITUDE_CACHE: dict[str, object] = {}


def _attitude(params: DriveParams, curving):
    """The attitude tables of a parameter set (solved once per set and curving model in a process)."""
    from ..analysis.curving import attitude_table

    key = params.model_dump_json() + curving.model_dump_json()
    if key not in _ATTITUDE_CACHE:
        _ATTITUDE_CACHE.clear()  # one set at a time (a sweep's cases differ)
        _ATTITUDE_CACHE[key] = attitude_table(params, curving)
    return _ATTITUDE_CACHE[key]


def _pack_route(route, params: DriveParams, drives: list[DriveParams], layout: sl.Layout, scenario: Scenario,
                body_model) -> Route:
    """The route bundle: the route's tables, the attitude tables, each axle's offset and each wheel's rail."""
    from ..models.creep_combined import pack_contact
    from ..models.curving import load_shift_coefficient
    from ..models.kalker import kalker_coefficients
    from ..track.tables import pack_route

    tables = pack_route(route, params, label=f"route '{scenario.route}'")
    curving = _curving_for(params, body_model)
    att = _attitude(params, curving)
    loco = params.locomotive
    pos = np.asarray(loco.positions(), dtype=np.float64)
    pr = np.zeros(sl.N_PR)
    pr[sl.PR_S0] = scenario.route_start
    pr[sl.PR_B0] = curving.half_contact_distance
    pr[sl.PR_CONICITY] = curving.conicity
    pr[sl.PR_GAMMA0] = curving.contact_angle
    pr[sl.PR_CQ] = load_shift_coefficient(curving, drives[0].vehicle.wheel_radius, loco.axles)
    if body_model is not None:
        from ..analysis.vehicle import static_wheel_loads

        q_static = static_wheel_loads(body_model)
        q0 = np.array([q_static[2 * d] for d in range(layout.D)])
    else:
        q0 = np.array([p.contact.wheels[p.drivetrain.wheels[0]].wheel_load for p in drives])
    rail = np.zeros(layout.W, dtype=np.int64)
    ct = np.zeros((layout.W, 5))
    for d, p in enumerate(drives):
        c = p.contact
        _, c22, c23 = kalker_coefficients(c.semi_axis_a / c.semi_axis_b, c.poisson_ratio)  # c11: the set's
        packed = pack_contact(c.shear_modulus, c.semi_axis_a, c.semi_axis_b, c.kalker_c11, c22, c23)
        for q in range(len(p.drivetrain.wheels)):
            j = int(layout.wheel0[d]) + q
            rail[j] = q  # the drive's first wheel (W1) runs on the right rail, the second on the left
            ct[j] = packed
    return Route(geometry=tables.geometry, fr_s=tables.fr_s, fr_c=tables.fr_c, fr_n=tables.fr_n,
                 irr_head=tables.irr_head, irr=tables.irr, att_head=att.head, att=att.table, pr=pr,
                 d_ax=pos[: layout.D], q0=q0, rail=rail, ct=ct)


def _no_body() -> Body:
    """The body bundle of a run without one: empty arrays of the right types."""
    i1, f1 = np.zeros(0, dtype=np.int64), np.zeros(0)
    i2, f2 = np.zeros((0, 4), dtype=np.int64), np.zeros((0, 4))
    return Body(qpos=i1, qvel=i1, minv=f1, is_x=i1, e_dof=i2, e_b=f2, e_k=f1, e_c=f1, e_pre=f1, e_off=f1,
                in_n=np.zeros(0, dtype=np.int64), in_row=np.zeros((0, 0), dtype=np.int64), in_val=np.zeros((0, 0)),
                out_c0=f1, out_n=i1, out_idx=np.zeros((0, 0), dtype=np.int64), out_val=np.zeros((0, 0)),
                out_u=np.zeros((0, 0)), q_ref=f1, rec=np.zeros(0, dtype=np.int64))


def _pack_body(model, layout: sl.Layout, scenario: Scenario, pg: np.ndarray) -> Body:
    """The body bundle: the model's element table, input map by column and outputs over state indices."""
    from ..models.body import N_INPUTS
    from ..units import G_ACCEL

    n = model.n_dof
    qpos, qvel = layout.qpos, layout.qvel
    in_n = np.zeros(N_INPUTS, dtype=np.int64)
    in_row = np.zeros((N_INPUTS, n), dtype=np.int64)
    in_val = np.zeros((N_INPUTS, n))
    for i in range(N_INPUTS):
        rows = np.flatnonzero(model.B[:, i])
        in_n[i] = rows.size
        in_row[i, : rows.size] = rows
        in_val[i, : rows.size] = model.B[rows, i]
    n_y = len(model.output_names)
    out_c0 = model.y_ref - model.Y_q @ model.q_ref
    out_n = np.zeros(n_y, dtype=np.int64)
    out_idx = np.zeros((n_y, 2 * n), dtype=np.int64)
    out_val = np.zeros((n_y, 2 * n))
    for r in range(n_y):
        terms = [(qpos[k], model.Y_q[r, k]) for k in np.flatnonzero(model.Y_q[r])]
        terms += [(qvel[k], model.Y_v[r, k]) for k in np.flatnonzero(model.Y_v[r])]
        out_n[r] = len(terms)
        for t, (idx, val) in enumerate(terms):
            out_idx[r, t] = idx
            out_val[r, t] = val
    wheels = [f"Q_{w}_{d + 1}" for d, dn in enumerate(layout.drives) for w in dn.wheels]
    if list(model.output_names[: len(wheels)]) != wheels:  # the kernel reads the loads as outputs 0 ... W-1
        raise ValueError(f"the body's first outputs are not the wheel loads {wheels}")
    ix = model.index
    rec = [model.output_names.index("F_c"), ix["theta_b"], ix["theta_f1"], ix["theta_f2"], ix["z_b"], ix["z_f1"],
           ix["z_f2"], ix["x_b"]] + [ix[f"x_w{d + 1}"] for d in range(layout.D)]
    grade = math.atan(scenario.gradient)
    pg[sl.PG_GX] = G_ACCEL * math.sin(grade)
    pg[sl.PG_GZ] = G_ACCEL * math.cos(grade)
    return Body(
        qpos=qpos.copy(), qvel=qvel.copy(), minv=1.0 / model.mass,
        is_x=np.array([1 if nm.startswith("x_") else 0 for nm in model.dof_names], dtype=np.int64),
        e_dof=model.element_dof.copy(), e_b=model.element_b.copy(), e_k=model.element_k.copy(),
        e_c=model.element_c.copy(), e_pre=model.element_preload.copy(), e_off=model.element_offset.copy(),
        in_n=in_n, in_row=in_row, in_val=in_val, out_c0=out_c0, out_n=out_n, out_idx=out_idx, out_val=out_val,
        out_u=model.Y_u.copy(), q_ref=model.q_ref.copy(), rec=np.asarray(rec, dtype=np.int64))
