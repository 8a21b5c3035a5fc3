"""Parameters of the DC link: the line filter or the four-quadrant converter between the supply and the inverter."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from ._base import ParamModel, quantity

System = Literal["dc-3kV", "ac-15kV-16.7Hz", "ac-25kV-50Hz"]
Sharing = Literal["drive", "bogie", "locomotive"]


class DCLink(ParamModel):
    """The DC link of the inverter as a state of the model (off unless given).

    ``dc-3kV``: a substation rectifier (6 or 12 pulses, ideal harmonics ``U_n/U_d0 = 2/(n² - 1)`` at n = 6, 12 or
    12, 24 of 50 Hz) behind the line filter ``L``, ``R`` into the capacitor ``C``; states ``i_L`` and ``u_C``.
    ``ac-*``: the four-quadrant input converter as a current source into ``C`` with the single-phase pulsation
    ``i = i_m (1 - cos 2 omega_L t)`` (unity power factor), ``i_m`` from a PI controller of ``u_C`` of bandwidth
    ``qc_bandwidth``; ``L`` and ``R`` are then unused. ``sharing``: one link per drive, per bogie (two drives) or per
    locomotive (all drives) of a locomotive scenario. Values with evidence: ``docs/theory/dclink.md``.
    """

    system: System = Field("dc-3kV", description="supply system")
    U_supply: float = quantity(unit="V", description="no-load DC-link (or rectifier output) voltage", gt=0)
    L: float = quantity(0.010, unit="H", description="line-filter inductance (dc-3kV)", gt=0, le=1.0)
    R: float = quantity(0.05, unit="Ω", description="line-filter series resistance (dc-3kV)", ge=0, le=100.0)
    C: float = quantity(0.005, unit="F", description="DC-link capacitance", gt=0, le=1.0)
    rectifier_pulses: Literal[6, 12] = Field(12, description="pulse number of the substation rectifier (dc-3kV)")
    ripple_scale: float = quantity(
        1.0, unit="-", description="factor on the rectifier's ideal harmonics (0: a clean supply)", ge=0, le=10)
    grid_frequency: float = quantity(50.0, unit="Hz", description="frequency of the substation's grid (dc-3kV)",
                                     gt=0)
    qc_bandwidth: float = quantity(1.0, unit="Hz", description="bandwidth of the 4QC's DC-voltage control (ac)",
                                   gt=0)
    feedforward: bool = Field(
        True, description="the modulator divides by the measured DC-link voltage (false: by the nominal U_dc)")
    sharing: Sharing = Field("drive", description="drives on one link (locomotive scenarios)")

    @property
    def line_frequency(self) -> float:
        """Frequency of the AC supply (Hz); ``nan`` on DC."""
        return {"dc-3kV": math.nan, "ac-15kV-16.7Hz": 50.0 / 3.0, "ac-25kV-50Hz": 50.0}[self.system]

    @property
    def f_LC(self) -> float:
        """Line-filter resonance ``1/(2 pi sqrt(L C))`` (Hz)."""
        return 1.0 / (2.0 * math.pi * math.sqrt(self.L * self.C))

    @model_validator(mode="after")
    def _physical(self) -> DCLink:
        if self.system == "dc-3kV":
            zeta = 0.5 * self.R * math.sqrt(self.C / self.L)
            if self.f_LC > 0.5 * self.grid_frequency * self.rectifier_pulses:
                raise ValueError(
                    f"line filter L = {self.L:g} H, C = {self.C:g} F resonates at {self.f_LC:.1f} Hz, above half the "
                    f"rectifier's ripple ({self.grid_frequency * self.rectifier_pulses:g} Hz): not a filter")
            if zeta >= 1.0:
                raise ValueError(f"line filter R = {self.R:g} Ω damps it {zeta:.2f} times critically: the series "
                                 "resistance of a real filter is far below sqrt(L/C)")
        return self
