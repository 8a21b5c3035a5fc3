"""The wheelset drive as an FMU: built by ``raildrive fmu export``, run by FMPy, against ``raildrive run``.

Each FMU runs in a host subprocess (``tests/fmu_host.py``), FMI 2.0 (pythonfmu) and FMI 3.0 (pythonfmu3).

Tolerance of the comparison with the constant-speed scenario. The FMU holds its inputs over each communication
step (zero-order hold); the scenario's inputs are constant (speed, torque request, wheel loads, friction), so the
hold is exact and the communication step brings no error of its own. What remains is that each doStep ends the
kernel's step at the communication point (a cut the scenario run does not make), which changes the integration
error, not the model: the stepper's test measured 2e-9 relative for this. The outputs are compared at the
communication points, which lie on the scenario's output grid, to 1e-6 of each signal's peak.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")

from raildrive.cli.main import main
from raildrive.fmu.runtime import DriveCore
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate

HOST = Path(__file__).with_name("fmu_host.py")
BUILDERS = {2: "pythonfmu", 3: "pythonfmu3"}
DURATION = 1.0  # s simulated
STEP = 1e-3  # s, the host's communication step
VEHICLE_STEPS = (1e-3, 0.5e-3)  # s, the communication steps of the coupled-vehicle test


def _host(fmu: Path, *args: str) -> dict:
    proc = subprocess.run([sys.executable, str(HOST), str(fmu), *args], capture_output=True, text=True,
                          timeout=600)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    assert lines, f"the host printed no result (exit {proc.returncode}):\n{proc.stderr[-3000:]}"
    return json.loads(lines[-1])


def _part(hosted: dict, mode: str) -> dict:
    res = hosted[mode]
    assert "error" not in res, res.get("error")
    return res


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def fmu(request, tmp_path_factory):
    pytest.importorskip(BUILDERS[request.param])
    path = tmp_path_factory.mktemp(f"fmi{request.param}") / "drive.fmu"
    assert main(["fmu", "export", str(path), "--fmi", str(request.param)]) == 0
    return request.param, path


def test_fmu_is_valid(fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    version, path = fmu
    assert [p.name for p in path.parent.iterdir()] == ["drive.fmu"]  # written atomically: no temporary left
    assert oct(path.stat().st_mode & 0o777) == "0o644"
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.fmiVersion.startswith(str(version))
    var = {v.name: v for v in md.modelVariables}
    for name, unit in (("torque_request", "N.m"), ("v_wheelset", "m/s"), ("Q_W1", "N"), ("F_W1", "N"),
                       ("omega_W2", "rad/s"), ("torque_axle", "N.m"), ("M_e", "N.m"), ("i_1q", "A"),
                       ("i_dc", "A"), ("max_communication_step", "s")):
        assert var[name].unit == unit, name
    assert {v.name for v in md.modelVariables if v.causality == "output"} == {
        "F_W1", "F_W2", "omega_W1", "omega_W2", "torque_axle", "M_e", "i_1q", "i_dc"}
    assert {"condition_W1", "condition_W2"} <= {v.name for v in md.modelVariables if v.causality == "input"}
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.needsExecutionTool  # Python with raildrive


@pytest.fixture(scope="module")
def scenario_run(params):
    scenario = load_scenario("constant-speed", {"outputs.start": 0.0, "duration": DURATION})
    return scenario, simulate(params, scenario)


@pytest.fixture(scope="module")
def acceleration_run(params):
    from raildrive.simulation.wheelset import resolve

    scenario = load_scenario("acceleration", {"initial_speed": 10.0, "torque_ramped": False, "duration": DURATION,
                                              "outputs.start": 0.0})
    return resolve(params, scenario), simulate(params, scenario)


def _vehicle_spec(p) -> dict:
    veh = p.vehicle
    return {"steps": VEHICLE_STEPS, "m_total": veh.mass + veh.trailing_mass, "v0": 10.0, "torque_request": 8000.0,
            "stop_time": DURATION, "grade_acc": 0.0, "v_eps": 0.01,
            "resistance": [veh.resistance_A + veh.trailing_resistance_A, veh.resistance_B + veh.trailing_resistance_B,
                           veh.resistance_C + veh.trailing_resistance_C]}


@pytest.fixture(scope="module")
def hosted(fmu, scenario_run, acceleration_run, params):
    """Every host run of one FMU, in one host process (each process costs seconds of start-up)."""
    _, path = fmu
    scenario, _ = scenario_run
    start = {"v_wheelset": scenario.initial_speed, "torque_request": scenario.torque_request,
             "torque_ramped": scenario.torque_ramped}
    for w in params.drivetrain.wheels:
        start[f"Q_{w}"] = params.contact.wheels[w].wheel_load
        start[f"condition_{w}"] = list(params.contact.conditions).index(params.contact.wheels[w].condition)
    specs = {
        "run": {"stop_time": DURATION, "step": STEP, "start_values": start},
        "variable": {"v0": scenario.initial_speed, "torque_request": scenario.torque_request,
                     "pattern": [0.3e-3, 0.7e-3, 1.1e-3], "stop_time": 0.2},
        "vehicle": _vehicle_spec(acceleration_run[0]),
        "refuse": None, "params": None, "multi": None,
    }
    return _host(path, "all", json.dumps(specs))


def test_fmu_runs_the_constant_speed_scenario(hosted, scenario_run, params):
    scenario, r = scenario_run
    got = _part(hosted, "run")
    t = np.array(got["time"])
    assert t.size == round(DURATION / STEP) + 1
    idx = np.searchsorted(r.time, t - 1e-12)
    np.testing.assert_allclose(r.time[idx], t, atol=1e-9)  # the communication points are output samples
    for mine, theirs in (("F_W1", "T_W1"), ("F_W2", "T_W2"), ("torque_axle", "torque_k_A"), ("M_e", "M_e"),
                         ("omega_W1", "omega_W1")):
        ref = np.asarray(r[theirs])[idx]
        np.testing.assert_allclose(got[mine], ref, rtol=0, atol=1e-6 * np.max(np.abs(ref)), err_msg=mine)
    # a run that reached traction: the creep forces carry the torque request through the gear
    assert got["F_W1"][-1] + got["F_W2"][-1] > 0.5 * scenario.torque_request * params.drivetrain.gear_ratio / (
        params.vehicle.wheel_radius)


def test_fmu_takes_a_variable_communication_step(hosted, scenario_run):
    # steps of 0.3, 0.7 and 1.1 ms in turn: with constant inputs the outputs at 0.2 s are the scenario's (as above)
    _, r = scenario_run
    got = _part(hosted, "variable")
    assert got["time"] == pytest.approx(0.2, abs=1e-12) and got["steps"] > 200
    i = int(np.searchsorted(r.time, 0.2 - 1e-12))
    for mine, theirs in (("F_W1", "T_W1"), ("F_W2", "T_W2"), ("torque_axle", "torque_k_A")):
        ref = np.asarray(r[theirs])
        assert got[mine] == pytest.approx(ref[i], abs=1e-6 * np.max(np.abs(ref))), mine


def _phi(x):
    """End-of-step excess of a first-order lag driven by a ramp that is reset every step, per ramp step:
    ``1/x - 1/(e^x - 1)`` with ``x = h / tau`` (1/2 for h << tau, tau/h for h >> tau)."""
    return 1.0 / x - 1.0 / np.expm1(x)


def test_fmu_coupled_to_a_host_vehicle_errs_as_the_communication_step_explains(hosted, acceleration_run):
    """The host's vehicle (the acceleration scenario's mass and resistance) driven by the FMU's creep forces,
    explicit coupling, against ``raildrive run acceleration`` (the same vehicle inside the kernel).

    The error the communication step h explains: over a step the FMU holds the host's speed while the wheel keeps
    accelerating with the chain, so the slip velocity w = r omega - v drifts up by a h and is reset when the host
    gives the new speed. The wheel pulls w back to the force balance with the time constant of its inertia on
    the creep slope, ``tau = J_W / (r^2 dF/dw)`` (0.7 ms here: the axle mode's 13 ms period is far longer, so the
    axle hardly moves within a step). The mean of w over a step is the run's; its value at the step's end, where
    the FMU reports the creep force, exceeds it by ``a h phi(h / tau)`` (first-order lag driven by a saw-tooth,
    :func:`_phi`). So the host receives creep forces too high by ``dF = sum_wheels dF/dw a h phi(h / tau)``, and
    its speed runs ahead by ``dF (t_b - t_a) / m`` less its Euler step's lag ``h (F(t_b) - F(t_a)) / 2m``. Both are
    predicted from the run's acceleration and creep slopes, not fitted; 10 % covers the model's simplifications
    (one wheel, constant slope along the saw-tooth; measured within 2 %).
    """
    from raildrive.models.adhesion import creep_slope

    p, r = acceleration_run
    veh = p.vehicle
    m = veh.mass + veh.trailing_mass
    got = _part(hosted, "vehicle")
    v_run = np.asarray(r["v"])
    f_run = np.asarray(r["T_W1"]) + np.asarray(r["T_W2"])
    accel = np.gradient(v_run, r.time)
    # the run's acceleration and creep slopes along the run (after the start transient: 0.2 s .. end)
    probe = np.searchsorted(r.time, np.linspace(0.2, DURATION, 9) - 1e-12)
    slope = np.array([[creep_slope(p.contact, p.contact.wheels[w].condition, float(v_run[i]),
                                   float(veh.wheel_radius * r[f"omega_{w}"][i] - v_run[i]))
                       for w in p.drivetrain.wheels] for i in probe])  # N·s/m, per wheel
    inertia = np.array([p.drivetrain.masses[w].inertia for w in p.drivetrain.wheels])
    tau = inertia / (veh.wheel_radius**2 * slope)
    bias = {}
    for h in VEHICLE_STEPS:
        g = got[repr(h)]
        t = np.array(g["time"])
        idx = np.searchsorted(r.time, t - 1e-12)
        np.testing.assert_allclose(r.time[idx], t, atol=1e-9)
        d_force = np.array(g["F"]) - f_run[idx]
        late = t >= 0.2 - 1e-9
        predicted = float(np.mean(np.sum(slope * _phi(h / tau), axis=1) * accel[probe] * h))
        measured = float(np.mean(d_force[late]))
        assert measured == pytest.approx(predicted, rel=0.1), h
        # the host's speed from 0.2 s on: ahead by the force excess over the time, behind by its Euler step's lag
        f_host = np.array(g["F"])
        k0 = int(np.argmax(late))
        dv = (g["v"][-1] - v_run[idx][-1]) - (g["v"][k0] - v_run[idx][k0])
        dv_pred = (predicted * (t[-1] - t[k0]) - 0.5 * h * (f_host[-1] - f_host[k0])) / m
        assert dv == pytest.approx(dv_pred, rel=0.1), h
        bias[h] = measured
    # first order in h, but less than proportional: the wheel corrects a longer step more (phi falls with h/tau)
    assert 1.0 < bias[1e-3] / bias[0.5e-3] < 2.0


def test_fmu_refuses_long_steps_and_nan_with_an_error_status(fmu, hosted):
    version, _ = fmu
    res = _part(hosted, "refuse")
    refused = 2 if version == 2 else 3  # fmi2Discard: pythonfmu's only non-fatal refusal; fmi3Error
    for case in ("long", "nan"):
        r = res[case]
        assert math.isfinite(r["F_W1_before"]) and r["F_W1_before"] != 0.0, case  # the good steps ran
        assert r["step"]["status"] == refused, (case, r["step"])
        assert r["next"]["status"] == refused, (case, r["next"])  # the instance stays refused after an error
        if version == 2:  # fmi2Discard with the slave's word that it cannot go on, at the last good point
            assert r["terminated"] is True
            assert r["last_successful_time"] == pytest.approx(r["t"])


def test_fmu_parameter_set_by_name(fmu, hosted):
    version, _ = fmu
    res = _part(hosted, "params")
    embedded, good, bad = res[""], res["bobo-6400kw-axle-hung"], res["no-such-set"]
    for r in (embedded, good):
        assert r["init"]["status"] == 0 and r["steps"] == [0] * 20 and r["torque_axle"] > 0.0
    assert good["torque_axle"] != pytest.approx(embedded["torque_axle"], rel=1e-3)  # the other set's chain ran
    # a set that does not exist: initialisation logs the reason, every step is refused, the host carries on
    refused = 2 if version == 2 else 3
    assert bad["steps"] == [refused] * 20


def test_four_instances_in_one_process_are_independent(hosted, params):
    # the four wheelsets of a Bo'Bo' are four instances of one FMU in one host process
    res = _part(hosted, "multi")
    for v, omega in zip(res["speeds"], res["omega_W1"], strict=True):
        # each wheel turns at its own instance's speed, plus a creep well below 1 % at 4000 N·m
        assert omega * params.vehicle.wheel_radius == pytest.approx(v, rel=0.01)


def test_max_communication_step_is_a_tenth_of_the_wheel_mode_period(params, tmp_path):
    from raildrive.analysis.modal import modal_analysis
    from raildrive.fmu.export import default_max_communication_step, wheel_mode_frequency

    m = modal_analysis(params, "wheelset")
    # the wheels take part in modes 2 and 3 (35.7 and 75.9 Hz), not in the gear-side modes above them
    f = wheel_mode_frequency(params)
    assert f == pytest.approx(m.frequency_hz[2])
    assert default_max_communication_step(params) == pytest.approx(0.1 / m.frequency_hz[2])


def test_core_refuses_bad_parameters_and_inputs(params):
    core = DriveCore()
    core.set("condition_W1", 7)
    assert not core.initialise() and "condition_W1" in core.error
    core = DriveCore()
    core.set("parameter_set", "no-such-set")
    assert not core.initialise() and "no-such-set" in core.error
    core = DriveCore()
    core.set("max_communication_step", -1.0)
    assert not core.initialise() and "max_communication_step" in core.error
    core = DriveCore()
    assert not core.do_step(0.0, 1e-3) and "initialisation" in core.error


def test_core_refuses_a_jump_in_time(params):
    core = DriveCore()
    core.set("v_wheelset", 20.0)
    assert core.initialise()
    core.setup(0.0)
    assert core.do_step(0.0, 1e-3)
    assert not core.do_step(0.5e-3, 1e-3) and "last communication point" in core.error
    assert not core.do_step(1e-3, 1e-3) and "earlier error" in core.error


def test_cli_fmu_export_bad_input_exits_2(tmp_path, capsys):
    assert main(["fmu", "export", str(tmp_path / "x.zip")]) == 2
    assert ".fmu" in capsys.readouterr().err
    assert main(["fmu", "export", str(tmp_path / "x.fmu"), "--params", "nope"]) == 2
    assert not (tmp_path / "x.fmu").exists()
