"""Build the wheelset drive's FMU: pythonfmu (FMI 2.0) or pythonfmu3 (FMI 3.0) around :mod:`.runtime`.

The FMU's ``resources`` folder gets a two-line model script (a subclass of :class:`~raildrive.fmu.fmi2.DriveSlave2`
or :class:`~raildrive.fmu.fmi3.DriveSlave3`, which the builders need in a file of their own), the resolved parameter
set as TOML (``--params`` with every ``--set`` applied) and the export settings as JSON. raildrive itself is not
copied into the FMU: the host runs the FMU with the Python that has raildrive installed.
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import tempfile
from pathlib import Path

from ..errors import InputError
from ..parameters.drive import DriveParams
from .runtime import EMBEDDED_PARAMS, EMBEDDED_SETTINGS

#: Name of the FMU's model (FMI modelIdentifier: the binaries and the class carry it).
MODEL_IDENTIFIER = "RaildriveDrive"
#: Communication step limit: this many steps per period of the fastest torsional mode the wheels take part in.
STEPS_PER_PERIOD = 10
#: A mode "moves the wheels" if a wheel's amplitude is at least this share of the mode's largest amplitude.
WHEEL_PARTICIPATION = 0.1

# pythonfmu 0.7.0's loader runs the script again in the module's namespace at every instantiation and then drops a
# reference to that namespace it never took (Py_DECREF of PyModule_GetDict's borrowed dict): the second instance
# in a process finds the namespace freed ("module has no attribute"), or crashes the host. The script holds one
# more reference to its own namespace each time it runs, which balances the loader's.
_SCRIPT = {
    2: "from raildrive.fmu.fmi2 import DriveSlave2\n\n"
       "globals().setdefault('_namespace_refs', []).append(globals())  # balances pythonfmu's Py_DECREF\n\n\n"
       "class {name}(DriveSlave2):\n    pass\n",
    3: "from pythonfmu3 import Fmi3Slave\n\nfrom raildrive.fmu.fmi3 import DriveSlave3\n\n\n"
       "class {name}(DriveSlave3, Fmi3Slave):\n    pass\n",
}


def wheel_mode_frequency(params: DriveParams) -> float:
    """Frequency (Hz) of the fastest mode of the free chain in which a wheel moves (share >= 0.1 of the mode's
    largest amplitude): the fastest oscillation the creep forces and the axle torque carry to the host."""
    from ..analysis.modal import modal_analysis

    m = modal_analysis(params, "wheelset")
    iw = [m.mass_names.index(w) for w in params.drivetrain.wheels]
    f = [float(m.frequency_hz[j]) for j in range(len(m.frequency_hz))
         if m.frequency_hz[j] > 0 and max(abs(m.shapes[j, i]) for i in iw) >= WHEEL_PARTICIPATION]
    return max(f) if f else 0.0


def default_max_communication_step(params: DriveParams) -> float:
    """``1 / (10 f_w)`` (s) with ``f_w`` from :func:`wheel_mode_frequency`: ten communication points per period
    of the fastest oscillation the host receives. The host holds the creep force over each step, which delays it by
    half a step: a phase lag of ``180° f h``, 18° at ten steps per period, 90° at the Nyquist limit of two."""
    f = wheel_mode_frequency(params)
    return 1.0 / (STEPS_PER_PERIOD * f) if f > 0 else 1e-3


def export_fmu(out: str | Path, params: DriveParams, *, fmi: int = 2, max_communication_step: float | None = None,
               inverter: str = "switching", kernel_max_step: float = 50e-6) -> dict:
    """Write the FMU of one wheelset drive with ``params`` to ``out`` (atomically).

    Parameters
    ----------
    out : str or Path
        The ``.fmu`` file.
    params : DriveParams
        The parameter set embedded in the FMU (the host may name another one with the same wheels and friction
        conditions through the ``parameter_set`` parameter).
    fmi : {2, 3}
        FMI version: 2 builds with pythonfmu, 3 with pythonfmu3.
    max_communication_step : float, optional
        Longest communication step (s) the FMU accepts; default :func:`default_max_communication_step`.
    inverter : {"switching", "averaged"}
        Default inverter model (an FMU parameter).
    kernel_max_step : float
        Default largest kernel step (s) (an FMU parameter).

    Returns
    -------
    dict
        What was written: ``path``, ``fmi``, ``model_identifier``, ``max_communication_step`` (s),
        ``wheel_mode_hz``, ``params``.

    Raises
    ------
    InputError
        For a bad option, a missing builder library, or an output that cannot be written.
    """
    from ..io._atomic import atomic_output, check_output_path
    from ..parameters.loader import to_toml

    out = Path(out)
    if out.suffix.lower() != ".fmu":
        raise InputError(f"the FMU file must end in .fmu, got '{out}'")
    if fmi not in (2, 3):
        raise InputError(f"--fmi must be 2 or 3, got {fmi}")
    if inverter not in ("switching", "averaged"):
        raise InputError(f"inverter must be 'switching' or 'averaged', got '{inverter}'")
    if not (math.isfinite(kernel_max_step) and kernel_max_step > 0):
        raise InputError(f"kernel max step must be finite and > 0, got {kernel_max_step}")
    f_w = wheel_mode_frequency(params)
    h_max = default_max_communication_step(params) if max_communication_step is None else max_communication_step
    if not (math.isfinite(h_max) and h_max > 0):
        raise InputError(f"max communication step must be finite and > 0, got {h_max}")
    check_output_path(out)
    try:
        if fmi == 2:
            from pythonfmu import FmuBuilder
        else:
            from pythonfmu3 import FmuBuilder
    except ImportError as exc:
        lib = "pythonfmu" if fmi == 2 else "pythonfmu3"
        raise InputError(f"building an FMI {fmi}.0 FMU needs {lib}: pip install 'raildrive[fmu]' ({exc})") from None

    settings = {"max_communication_step": h_max, "kernel_max_step": kernel_max_step, "inverter": inverter,
                "torque_ramped": True, "wheel_mode_hz": f_w, "params": params.name, "fmi": fmi}
    with tempfile.TemporaryDirectory(prefix="raildrive-fmu-") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        src.mkdir()
        script = src / f"raildrive_drive{fmi}.py"  # one module name per FMI version: both may load in one process
        script.write_text(_SCRIPT[fmi].format(name=MODEL_IDENTIFIER))
        (src / EMBEDDED_PARAMS).write_text(to_toml(params))
        (src / EMBEDDED_SETTINGS).write_text(json.dumps(settings, indent=2))
        build = tmp / "build"
        build.mkdir()
        path_before = list(sys.path)
        try:
            if fmi == 2:
                FmuBuilder.build_FMU(script, dest=build / f"{MODEL_IDENTIFIER}.fmu",
                                     project_files=[src / EMBEDDED_PARAMS, src / EMBEDDED_SETTINGS],
                                     needsExecutionTool=True, canHandleVariableCommunicationStepSize=True)
            else:
                # pythonfmu3 0.3.4 writes canHandleVariableCommunicationStepSize="false" unless told (it copies the
                # last common option's value); the FMU does handle a variable step
                FmuBuilder.build_FMU(script, dest=build,
                                     project_files=[src / EMBEDDED_PARAMS, src / EMBEDDED_SETTINGS],
                                     needsExecutionTool=True, canHandleVariableCommunicationStepSize=True)
        finally:
            sys.path[:] = path_before  # the builders put the script's folder on sys.path
            sys.modules.pop(script.stem, None)
        built = build / f"{MODEL_IDENTIFIER}.fmu"
        with atomic_output(out) as part:
            shutil.copyfile(built, part)
    return {"path": str(out), "fmi": fmi, "model_identifier": MODEL_IDENTIFIER, "max_communication_step": h_max,
            "wheel_mode_hz": f_w, "params": params.name}
