"""A co-simulation host for the FMU tests, run in its own process: ``python fmu_host.py FMU MODE [JSON]``
(``MODE`` ``all`` with JSON ``{mode: spec or null}`` runs several modes in one process).

Each FMU test runs a host in a subprocess, so that the FMU's embedded-Python wrapper (pythonfmu's C library) and
its module cache stay out of the test process. The host prints one JSON object on stdout, the last line.

Modes
-----
run JSON
    FMPy's ``simulate_fmu`` with the start values and communication step in JSON; prints the outputs per step.
refuse
    Low-level FMPy calls: after three good 1 ms steps, a step 100 times the limit (one instance), a NaN torque
    request (a second instance); each time the status of that step and of the next one, then terminate and free.
vehicle JSON
    The host's vehicle (mass, resistance, gradient) driven by the FMU's creep forces, explicit coupling.
variable JSON
    Communication steps of varying length, constant inputs; prints the outputs at the end.
params
    ``parameter_set`` set to another shipped set (runs) and to a missing one (every step refused, no crash).
multi
    Four instances at once at different speeds; prints each one's wheel speed.
"""

from __future__ import annotations

import json
import math
import sys


def run(path: str, spec: dict) -> dict:
    from fmpy import simulate_fmu

    names = ["F_W1", "F_W2", "torque_axle", "M_e", "i_1q", "i_dc", "omega_W1", "omega_W2"]
    r = simulate_fmu(path, stop_time=spec["stop_time"], output_interval=spec["step"],
                     start_values=spec["start_values"], output=names)
    return {"time": r["time"].tolist(), **{n: r[n].tolist() for n in names}}


def vehicle(path: str, spec: dict) -> dict:
    """The host's vehicle on the FMU (explicit coupling), once per communication step in ``spec["steps"]``: per step
    of ``h`` the FMU runs with the speed held; the host then integrates ``m dv/dt = F_W1 + F_W2 - R(v) - m g_slope``
    by one explicit Euler step with the creep forces at the step's start and gives the FMU the new speed."""
    m, res = spec["m_total"], spec["resistance"]
    out = {}
    for h in spec["steps"]:
        fmu, vr, set_real, get_real, _ = _instance(path, f"vehicle-{h}", speed=spec["v0"],
                                                   torque=spec["torque_request"], ramped=False)
        v, t = spec["v0"], 0.0
        force = sum(get_real([vr["F_W1"], vr["F_W2"]]))
        times, speeds, forces = [t], [v], [force]
        for _ in range(round(spec["stop_time"] / h)):
            fmu.doStep(t, h)
            t += h
            r = (res[0] + res[1] * abs(v) + res[2] * v * v) * v / math.sqrt(v * v + spec["v_eps"] ** 2)
            v += h * (force - r - m * spec["grade_acc"]) / m
            set_real([vr["v_wheelset"]], [v])
            force = sum(get_real([vr["F_W1"], vr["F_W2"]]))
            times.append(t)
            speeds.append(v)
            forces.append(force)
        fmu.terminate()
        fmu.freeInstance()
        out[repr(h)] = {"time": times, "v": speeds, "F": forces}
    return out


def _instance(path: str, name: str, speed: float = 20.0, torque: float = 4000.0, ramped: bool = True,
              strings: dict | None = None, init_status: list | None = None):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    three = md.fmiVersion.startswith("3")
    cls = FMU3Slave if three else FMU2Slave
    token = md.instantiationToken if three else md.guid
    fmu = cls(guid=token, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName=name)
    fmu.instantiate(loggingOn=True)
    if three:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.setFloat64([vr["v_wheelset"]], [speed])
        fmu.setFloat64([vr["torque_request"]], [torque])
    else:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["v_wheelset"]], [speed])
        fmu.setReal([vr["torque_request"]], [torque])
    fmu.setBoolean([vr["torque_ramped"]], [ramped])
    for key, value in (strings or {}).items():
        fmu.setString([vr[key]], [value])
    status = _status(fmu.exitInitializationMode)
    if init_status is not None:
        init_status.append(status)
    set_real = fmu.setFloat64 if three else fmu.setReal
    get_real = fmu.getFloat64 if three else fmu.getReal
    h_max = get_real([vr["max_communication_step"]])[0]
    return fmu, vr, set_real, get_real, h_max


def _status(call) -> dict:
    from fmpy.fmi1 import FMICallException

    try:
        call()
    except FMICallException as exc:
        return {"status": int(exc.status), "message": str(exc)}
    return {"status": 0}


def refuse(path: str) -> dict:
    out = {}
    for case in ("long", "nan"):
        fmu, vr, set_real, get_real, h_max = _instance(path, case)
        t = 0.0
        for _ in range(3):
            fmu.doStep(t, 1e-3)
            t += 1e-3
        good = get_real([vr["F_W1"]])[0]
        if case == "long":
            first = _status(lambda f=fmu, t=t, h=h_max: f.doStep(t, 100.0 * h))
        else:
            set_real([vr["torque_request"]], [math.nan])
            first = _status(lambda f=fmu, t=t: f.doStep(t, 1e-3))
            set_real([vr["torque_request"]], [4000.0])
        after = _status(lambda f=fmu, t=t: f.doStep(t, 1e-3))
        status = {}
        if hasattr(fmu, "getBooleanStatus"):  # FMI 2: a discarded step says whether the slave can go on
            from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

            status = {"terminated": bool(fmu.getBooleanStatus(fmi2Terminated)),
                      "last_successful_time": fmu.getRealStatus(fmi2LastSuccessfulTime)}
        fmu.terminate()
        fmu.freeInstance()
        out[case] = {"F_W1_before": good, "h_max": h_max, "step": first, "next": after, "t": t, **status}
    return out


def variable(path: str, spec: dict) -> dict:
    """Communication steps cycling through ``spec["pattern"]`` (s) to ``spec["stop_time"]``, constant inputs."""
    fmu, vr, _, get_real, _ = _instance(path, "variable", speed=spec["v0"], torque=spec["torque_request"],
                                        ramped=False)
    t, k = 0.0, 0
    while t < spec["stop_time"] - 1e-12:
        h = min(spec["pattern"][k % len(spec["pattern"])], spec["stop_time"] - t)
        fmu.doStep(t, h)
        t += h
        k += 1
    names = ["F_W1", "F_W2", "torque_axle"]
    out = dict(zip(names, get_real([vr[n] for n in names]), strict=True))
    fmu.terminate()
    fmu.freeInstance()
    return {"time": t, "steps": k, **out}


def params(path: str) -> dict:
    """The ``parameter_set`` parameter: empty (the embedded set), another shipped set with the same wheels, a set
    that does not exist."""
    out = {}
    for name in ("", "bobo-6400kw-axle-hung", "no-such-set"):
        init = []
        fmu, vr, _, get_real, _ = _instance(path, name, strings={"parameter_set": name}, init_status=init)
        steps = [_status(lambda f=fmu, k=k: f.doStep(k * 1e-3, 1e-3)) for k in range(20)]
        values = get_real([vr["torque_axle"], vr["omega_W1"]])
        fmu.terminate()
        fmu.freeInstance()
        out[name] = {"init": init[0], "steps": [st["status"] for st in steps], "torque_axle": values[0]}
    return out


def multi(path: str) -> dict:
    """Four instances at once (the four wheelsets of a Bo'Bo'), each at its own speed, stepped in turn."""
    speeds = (20.0, 10.0, 15.0, 5.0)
    inst = []
    for k, v in enumerate(speeds):
        fmu, vr, _, get_real, _ = _instance(path, f"axle{k + 1}", speed=v)
        inst.append((fmu, vr, get_real))
    t = 0.0
    for _ in range(50):
        for fmu, _, _ in inst:
            fmu.doStep(t, 1e-3)
        t += 1e-3
    omega = [get_real([vr["omega_W1"]])[0] for _, vr, get_real in inst]
    for fmu, _, _ in inst:
        fmu.terminate()
        fmu.freeInstance()
    return {"speeds": list(speeds), "omega_W1": omega}


MODES = {"run": run, "vehicle": vehicle, "variable": variable, "params": params, "multi": multi, "refuse": refuse}


def run_all(path: str, specs: dict) -> dict:
    """Every mode named in ``specs`` (mode -> its JSON spec, or None), in one process; a mode that fails gives
    ``{"error": traceback}`` and the others still run."""
    import traceback

    out = {}
    for mode, spec in specs.items():
        try:
            out[mode] = MODES[mode](path) if spec is None else MODES[mode](path, spec)
        except Exception:
            out[mode] = {"error": traceback.format_exc()}
    return out


if __name__ == "__main__":
    fmu_path, mode = sys.argv[1], sys.argv[2]
    spec = json.loads(sys.argv[3]) if len(sys.argv) > 3 else None
    if mode == "all":
        res = run_all(fmu_path, spec)
    else:
        res = MODES[mode](fmu_path) if spec is None else MODES[mode](fmu_path, spec)
    sys.stdout.write("\n" + json.dumps(res) + "\n")
    sys.stdout.flush()
