"""What the FMU does, independent of the FMI version: host inputs → :class:`DriveStepper` → outputs.

:class:`DriveCore` holds the FMU's variables as plain attributes (the FMI wrappers in :mod:`.fmi2` and :mod:`.fmi3`
only register them) and turns every failure into a message and a refusal instead of an exception: a host that sends
NaN, asks for a communication step longer than ``max_communication_step``, jumps in time, or meets a divergence gets
an FMI error status from the wrapper, and the instance refuses every later step (FMI: after an error only reset,
terminate or free are allowed).

The signal list (:data:`INPUTS`, :data:`OUTPUTS`, :data:`PARAMETERS`) is the one place the names, units and
descriptions are written; the wrappers, the exported ``modelDescription.xml`` and ``docs/fmu.md`` follow it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..simulation import stepper as _st

#: File name of the parameter set embedded in the FMU's ``resources`` folder at export.
EMBEDDED_PARAMS = "raildrive_params.toml"
#: File name of the export settings (JSON) embedded next to it.
EMBEDDED_SETTINGS = "raildrive_fmu.json"


@dataclass(frozen=True)
class Signal:
    """One FMU variable: name, SI unit (FMI spelling), description, FMI type ("Real", "Integer", "Boolean",
    "String")."""

    name: str
    unit: str | None
    description: str
    type: str = "Real"


def _fmi_unit(unit: str) -> str:
    return unit.replace("·", ".")


def signals(wheels: tuple[str, ...], conditions: tuple[str, ...]) -> tuple[list[Signal], list[Signal], list[Signal]]:
    """The FMU's inputs, outputs and parameters for a drive with these wheels and friction conditions.

    Returns
    -------
    inputs, outputs, parameters : list of Signal
    """
    codes = ", ".join(f"{k} = {c}" for k, c in enumerate(conditions))
    inputs = [
        Signal("torque_request", "N.m", "driver's torque request at the motor shaft (>= 0), held over the step"),
        Signal("v_wheelset", "m/s", "speed of the wheelset centre along the track, held over the step; its value "
               "at initialisation is the initial speed"),
    ]
    inputs += [Signal(f"Q_{w}", "N", f"normal load of wheel {w} (> 0), held over the step") for w in wheels]
    inputs += [Signal(f"condition_{w}", None, f"friction condition of wheel {w}: {codes}", "Integer")
               for w in wheels]
    outputs = []
    for name, unit in _st.OUTPUTS.items():
        outputs.append(Signal(name, _fmi_unit(unit), _st.OUTPUT_DESCRIPTIONS[name]))
    parameters = [
        Signal("parameter_set", None, "raildrive parameter set: a shipped set's name or a TOML file on the host; "
               "empty: the set embedded at export", "String"),
        Signal("max_communication_step", "s", "longest communication step the FMU accepts; a longer doStep "
               "returns an error"),
        Signal("kernel_max_step", "s", "largest step of raildrive's own kernel inside a communication step"),
        Signal("inverter", None, "inverter model: 'switching' (PWM, switching instants) or 'averaged'", "String"),
        Signal("torque_ramped", None, "true: the torque reference starts from zero and rises at the controller's "
               "rate limit; false: it starts at the torque request given at initialisation", "Boolean"),
    ]
    return inputs, outputs, parameters


class DriveCore:
    """The FMU's state and behaviour without the FMI library.

    Parameters
    ----------
    resources : str or Path, optional
        The FMU's ``resources`` folder (holds the embedded parameter set and export settings). ``None``: the
        default parameter set and settings (for tests).

    Notes
    -----
    Every FMU variable is an attribute of this object (named as in :func:`signals`); the wheel-indexed ones are
    kept in dicts (:attr:`loads`, :attr:`conditions`, :attr:`out`) and reached through :meth:`get` / :meth:`set`.
    """

    def __init__(self, resources: str | Path | None = None):
        import json

        from ..parameters import load_params

        self.resources = Path(resources) if resources is not None else None
        settings = {}
        embedded = None
        if self.resources is not None:
            if (self.resources / EMBEDDED_SETTINGS).is_file():
                settings = json.loads((self.resources / EMBEDDED_SETTINGS).read_text())
            if (self.resources / EMBEDDED_PARAMS).is_file():
                embedded = self.resources / EMBEDDED_PARAMS
        self._embedded = embedded
        self.params = load_params(embedded)
        p = self.params
        self.wheels = tuple(p.drivetrain.wheels)
        self.condition_names = tuple(p.contact.conditions)
        self.inputs, self.outputs, self.parameters = signals(self.wheels, self.condition_names)
        self.values: dict[str, float | int | bool | str] = {
            "torque_request": float(settings.get("torque_request", 0.0)),
            "v_wheelset": float(settings.get("v_wheelset", 0.0)),
            "parameter_set": "",
            "max_communication_step": float(settings.get("max_communication_step", 1e-3)),
            "kernel_max_step": float(settings.get("kernel_max_step", 50e-6)),
            "inverter": str(settings.get("inverter", "switching")),
            "torque_ramped": bool(settings.get("torque_ramped", True)),
        }
        for w in self.wheels:
            self.values[f"Q_{w}"] = float(p.contact.wheels[w].wheel_load)
            self.values[f"condition_{w}"] = self.condition_names.index(p.contact.wheels[w].condition)
        for s in self.outputs:
            self.values[s.name] = 0.0
        self.stepper: _st.DriveStepper | None = None
        self.error: str | None = None  # the first failure; every later step is refused with it
        self.time: float | None = None  # host time of the present communication point (s); None: not started
        self._t0 = 0.0

    # -- variable access -------------------------------------------------------------------------------------------
    def get(self, name: str):
        """The present value of the FMU variable ``name``."""
        return self.values[name]

    def set(self, name: str, value) -> None:
        """Set the FMU variable ``name`` (an input, or a parameter before initialisation ends)."""
        self.values[name] = value

    # -- life cycle --------------------------------------------------------------------------------------------------
    def setup(self, start_time: float) -> None:
        """The host's start time (s): the drive's own time is counted from it."""
        self._t0 = float(start_time or 0.0)
        self.time = self._t0

    def initialise(self) -> bool:
        """Build the drive from the parameters and the inputs' present values (end of initialisation mode).

        Returns
        -------
        bool
            False (with :attr:`error` set) for bad parameters or inputs.
        """
        from ..errors import InputError
        from ..parameters import load_params

        v = self.values
        try:
            name = str(v["parameter_set"]).strip()
            params = self.params if not name else load_params(name)
            if tuple(params.drivetrain.wheels) != self.wheels or (
                    tuple(params.contact.conditions) != self.condition_names):
                raise InputError(f"parameter set '{name}' has wheels {list(params.drivetrain.wheels)} and friction "
                                 f"conditions {list(params.contact.conditions)}; this FMU was exported for "
                                 f"{list(self.wheels)} and {list(self.condition_names)}")
            h_max = float(v["max_communication_step"])
            if not (math.isfinite(h_max) and h_max > 0.0):
                raise InputError(f"max_communication_step must be finite and > 0, got {h_max}")
            h_kernel = float(v["kernel_max_step"])
            if not (math.isfinite(h_kernel) and h_kernel > 0.0):
                raise InputError(f"kernel_max_step must be finite and > 0, got {h_kernel}")
            if v["inverter"] not in ("switching", "averaged"):
                raise InputError(f"inverter must be 'switching' or 'averaged', got '{v['inverter']}'")
            inputs = self._inputs()
            speed = inputs.speed
            self.stepper = _st.DriveStepper(params, inverter=str(v["inverter"]), initial_speed=speed,
                                            max_step=h_kernel,
                                            torque_start=None if v["torque_ramped"] else inputs.torque_request)
            self._publish(self.stepper.step(0.0, inputs))
        except Exception as exc:  # every failure becomes an FMI error status, never a crash
            return self._fail(exc)
        return True

    def _inputs(self) -> _st.StepInputs:
        from ..errors import InputError

        v = self.values
        conditions = []
        for w in self.wheels:
            k = v[f"condition_{w}"]
            if not (isinstance(k, int | float) and float(k).is_integer() and 0 <= int(k) < len(self.condition_names)):
                raise InputError(f"condition_{w} must be 0..{len(self.condition_names) - 1} "
                                 f"({', '.join(self.condition_names)}), got {k}")
            conditions.append(self.condition_names[int(k)])
        return _st.StepInputs(float(v["torque_request"]), float(v["v_wheelset"]),
                              tuple(float(v[f"Q_{w}"]) for w in self.wheels), tuple(conditions))

    def _publish(self, out: dict[str, float]) -> None:
        self.values.update(out)

    def _fail(self, exc: BaseException | str) -> bool:
        self.error = str(exc) if isinstance(exc, str) else f"{type(exc).__name__}: {exc}"
        return False

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Advance the drive from ``current_time`` by ``step_size`` (s) with the present inputs held.

        Returns
        -------
        bool
            True on success; False (with :attr:`error` set) for a refused step: an earlier failure, no
            initialisation, a step that is not finite, negative or longer than ``max_communication_step``, a
            ``current_time`` that is not the last communication point, a bad input, or a divergence.
        """
        if self.error is not None:
            if not self.error.startswith("refused after an earlier error: "):
                self.error = f"refused after an earlier error: {self.error}"
            return False
        if self.stepper is None:
            return self._fail("doStep before the end of initialisation")
        if self.time is None:  # no start time from the host (FMI 3): the first communication point is the start
            self._t0 = self.time = float(current_time)
        h_max = float(self.values["max_communication_step"])
        if not (math.isfinite(step_size) and 0.0 <= step_size <= h_max * (1.0 + 1e-12)):
            return self._fail(f"communication step {step_size} s is outside 0..{h_max} s (max_communication_step)")
        if abs(current_time - self.time) > 1e-9 * max(1.0, abs(self.time)):
            return self._fail(f"doStep at t = {current_time} s, but the last communication point is {self.time} s "
                              "(the FMU cannot go back or skip)")
        try:
            out = self.stepper.step(current_time + step_size - self._t0, self._inputs())
        except Exception as exc:  # see initialise
            return self._fail(exc)
        self._publish(out)
        self.time = current_time + step_size
        return True
