"""Wall time per communication step of the wheelset-drive FMU, against the drive stepped directly.

Run once (a micro-benchmark, not a test; the machine's load changes the timings)::

    python tools/bench_fmu.py [--steps 2000] [--step 1e-3] [--inverter switching]

For FMI 2 (pythonfmu) and FMI 3 (pythonfmu3) the FMU is exported, loaded by FMPy's low-level API and stepped as a
host would: per communication step set the six inputs, ``doStep``, get the eight outputs. The same steps are run
through :class:`~raildrive.simulation.stepper.DriveStepper` alone (the model's own cost). Reported: start-up
(instantiate + initialise, with numba's cache warm), median and mean wall time per step, and the FMI overhead
(FMU minus stepper). Each measurement runs ``--steps`` steps at constant speed and full torque after 200 warm-up
steps.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

V = 23.8889  # m/s (86 km/h, the constant-speed scenario)
M = 8000.0  # N·m


def bench_stepper(params, n: int, h: float, inverter: str) -> dict:
    from raildrive.simulation.stepper import DriveStepper, StepInputs

    t0 = time.perf_counter()
    st = DriveStepper(params, inverter=inverter, initial_speed=V, torque_start=M)
    inp = StepInputs(M, V, (106650.0, 106650.0), ("dry", "dry"))
    st.step(0.0, inp)
    start = time.perf_counter() - t0
    for k in range(1, 201):
        st.step(k * h, inp)
    dt = []
    for k in range(201, 201 + n):
        t = time.perf_counter()
        st.step(k * h, StepInputs(M, V, (106650.0, 106650.0), ("dry", "dry")))
        dt.append(time.perf_counter() - t)
    return {"startup_s": start, "median_us": 1e6 * statistics.median(dt), "mean_us": 1e6 * statistics.fmean(dt)}


def bench_fmu(path: Path, n: int, h: float, inverter: str) -> dict:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    three = md.fmiVersion.startswith("3")
    unzipped = extract(str(path))
    t0 = time.perf_counter()
    cls = FMU3Slave if three else FMU2Slave
    fmu = cls(guid=md.instantiationToken if three else md.guid, unzipDirectory=unzipped,
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    if three:
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    set_real = fmu.setFloat64 if three else fmu.setReal
    get_real = fmu.getFloat64 if three else fmu.getReal
    set_int = fmu.setInt32 if three else fmu.setInteger
    fmu.setBoolean([vr["torque_ramped"]], [False])
    fmu.setString([vr["inverter"]], [inverter])
    real_in = [vr[n_] for n_ in ("torque_request", "v_wheelset", "Q_W1", "Q_W2")]
    int_in = [vr["condition_W1"], vr["condition_W2"]]
    outs = [vr[n_] for n_ in ("F_W1", "F_W2", "omega_W1", "omega_W2", "torque_axle", "M_e", "i_1q", "i_dc")]
    set_real(real_in, [M, V, 106650.0, 106650.0])
    fmu.exitInitializationMode()
    start = time.perf_counter() - t0
    t = 0.0
    for _ in range(200):
        fmu.doStep(t, h)
        t += h
    dt = []
    for _ in range(n):
        c = time.perf_counter()
        set_real(real_in, [M, V, 106650.0, 106650.0])
        set_int(int_in, [0, 0])
        fmu.doStep(t, h)
        get_real(outs)
        dt.append(time.perf_counter() - c)
        t += h
    fmu.terminate()
    fmu.freeInstance()
    return {"startup_s": start, "median_us": 1e6 * statistics.median(dt), "mean_us": 1e6 * statistics.fmean(dt)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--step", type=float, default=1e-3, help="communication step (s)")
    ap.add_argument("--inverter", choices=("switching", "averaged"), default="switching")
    args = ap.parse_args()

    from raildrive.fmu.export import export_fmu
    from raildrive.parameters import load_params

    params = load_params()
    res = {"step_s": args.step, "steps": args.steps, "inverter": args.inverter,
           "stepper": bench_stepper(params, args.steps, args.step, args.inverter)}
    with tempfile.TemporaryDirectory() as tmp:
        for fmi in (2, 3):
            path = Path(tmp) / f"drive{fmi}.fmu"
            export_fmu(path, params, fmi=fmi, max_communication_step=max(args.step, 1e-3))
            r = bench_fmu(path, args.steps, args.step, args.inverter)
            r["overhead_us"] = r["median_us"] - res["stepper"]["median_us"]
            res[f"fmi{fmi}"] = r
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
