"""FMI 2.0 co-simulation slave (pythonfmu) around :class:`~raildrive.fmu.runtime.DriveCore`.

pythonfmu's C wrapper calls this class's methods; a ``do_step`` that returns False becomes an error status for the
host (``fmi2Error`` / ``fmi2Discard`` as pythonfmu maps it, see ``docs/fmu.md``), with the reason in the FMU's log.
"""

from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from .runtime import DriveCore
from .units import BASE_UNITS

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}


class _Real(Real):
    """pythonfmu's Real with the FMI ``unit`` attribute."""

    def __init__(self, name: str, unit: str | None = None, **kwargs):
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        node = super().to_xml()
        if self.unit:
            node.find("Real").set("unit", self.unit)
        return node


class DriveSlave2(Fmi2Slave):
    """One raildrive wheelset drive (motor, inverter, control, torsional chain, contacts) as an FMI 2.0 slave."""

    author = "raildrive"
    description = ("raildrive wheelset drive: asynchronous motor, inverter, vector control and torsional chain "
                   "with wheel-rail contact; the host gives speed, loads, friction and torque request")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.core = DriveCore(kwargs.get("resources"))
        self._reported = False  # the reason of the first refusal logged
        c = self.core
        for s in c.inputs:
            self._register(s, Fmi2Causality.input, Fmi2Variability.continuous if s.type == "Real"
                           else Fmi2Variability.discrete, None)
        for s in c.outputs:
            self._register(s, Fmi2Causality.output, Fmi2Variability.continuous, Fmi2Initial.exact)
        for s in c.parameters:
            self._register(s, Fmi2Causality.parameter, Fmi2Variability.fixed, Fmi2Initial.exact)

    def _register(self, s, causality, variability, initial) -> None:
        kw = {"causality": causality, "variability": variability, "description": s.description,
              "getter": lambda n=s.name: self.core.get(n), "setter": lambda v, n=s.name: self.core.set(n, v)}
        if initial is not None:
            kw["initial"] = initial
        var = _Real(s.name, unit=s.unit, **kw) if s.type == "Real" else _TYPES[s.type](s.name, **kw)
        self.register_variable(var, nested=False)

    def to_xml(self, model_options=None) -> Element:
        root = super().to_xml(model_options or {})
        units = sorted({v.unit for v in self.vars.values() if isinstance(v, _Real) and v.unit})
        defs = Element("UnitDefinitions")
        for u in units:
            SubElement(SubElement(defs, "Unit", {"name": u}), "BaseUnit", {k: str(e) for k, e in BASE_UNITS[u].items()})
        # the schema's order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
        root.insert(list(root).index(root.find("CoSimulation")) + 1, defs)
        return root

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.core.setup(start_time)

    def exit_initialization_mode(self):
        # no exception: the C wrapper answers one by freeing the Python instance and then uses it again on the
        # host's next call; a failed initialisation is logged and every doStep is refused with the reason
        if not self.core.initialise():
            self.log(f"initialisation failed: {self.core.error}", Fmi2Status.error)
            self._reported = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.core.do_step(current_time, step_size):
            return True
        if not self._reported:  # the reason once: every later step is refused for it
            self.log(self.core.error, Fmi2Status.error)
            self._reported = True
        return False
