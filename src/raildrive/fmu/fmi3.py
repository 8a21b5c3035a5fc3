"""FMI 3.0 co-simulation slave (pythonfmu3) around :class:`~raildrive.fmu.runtime.DriveCore`.

Same variables and behaviour as the FMI 2.0 slave (:mod:`.fmi2`); a refused step returns ``fmi3Error``.
"""

from __future__ import annotations

from pythonfmu3 import Fmi3Causality, Fmi3Initial, Fmi3Slave, Fmi3Status, Fmi3StepResult, Fmi3Variability
from pythonfmu3.unit import Unit
from pythonfmu3.variables import Boolean, Float64, Int32, String

from .runtime import DriveCore
from .units import BASE_UNITS

_TYPES = {"Real": Float64, "Integer": Int32, "Boolean": Boolean, "String": String}


class DriveSlave3(Fmi3Slave):
    """One raildrive wheelset drive (motor, inverter, control, torsional chain, contacts) as an FMI 3.0 slave."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "raildrive"
        self.description = ("raildrive wheelset drive: asynchronous motor, inverter, vector control and torsional "
                            "chain with wheel-rail contact; the host gives speed, loads, friction and torque request")
        self.core = DriveCore(kwargs.get("resources"))
        self._reported = False  # the reason of the first refusal logged
        c = self.core
        units = sorted({s.unit for s in (*c.inputs, *c.outputs, *c.parameters) if s.unit})
        self.register_units([Unit(u, **BASE_UNITS[u]) for u in units])
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous, description="simulation time",
                                       getter=lambda: self.core.time or 0.0), nested=False)
        for s in c.inputs:
            self._register(s, Fmi3Causality.input, Fmi3Variability.continuous if s.type == "Real"
                           else Fmi3Variability.discrete, None)
        for s in c.outputs:
            self._register(s, Fmi3Causality.output, Fmi3Variability.continuous, Fmi3Initial.exact)
        for s in c.parameters:
            self._register(s, Fmi3Causality.parameter, Fmi3Variability.fixed, Fmi3Initial.exact)

    def _register(self, s, causality, variability, initial) -> None:
        kw = {"causality": causality, "variability": variability, "description": s.description,
              "getter": lambda n=s.name: self.core.get(n), "setter": lambda v, n=s.name: self.core.set(n, v)}
        if initial is not None:
            kw["initial"] = initial
        if s.type == "Real":
            var = Float64(s.name, unit=s.unit, **kw)
        else:
            var = _TYPES[s.type](s.name, **kw)
        self.register_variable(var, nested=False)

    def exit_initialization_mode(self):
        # no exception: the C wrapper answers one by freeing the Python instance and then uses it again on the
        # host's next call; a failed initialisation is logged and every doStep is refused with the reason
        if not self.core.initialise():
            self.log(f"initialisation failed: {self.core.error}", Fmi3Status.error)
            self._reported = True

    def do_step(self, current_time: float, step_size: float) -> Fmi3StepResult:
        if self.core.do_step(current_time, step_size):
            return Fmi3StepResult()
        if not self._reported:  # the reason once: every later step is refused for it
            self.log(self.core.error, Fmi3Status.error)
            self._reported = True
        return Fmi3StepResult(status=Fmi3Status.error)
