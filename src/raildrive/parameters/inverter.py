"""Parameters of the traction inverter: DC link, two-level bridge, carrier modulation."""

from __future__ import annotations

import itertools
import math
from typing import Literal

from pydantic import Field, model_validator

from ._base import ParamModel, quantity

Modulation = Literal["sine-triangle", "sine-triangle-zsi", "svm"]
PulseMode = Literal["async", "sync", "six-step"]
MAX_STAGES = 8


class PulseStage(ParamModel):
    """One stage of the modulation schedule: the pattern used from the stage below's ``f1_max`` up to this one's.

    ``async``: the carrier at ``f_carrier`` (today's modulator); ``sync``: synchronous regular-sampled PWM with
    ``pulses`` pulses per fundamental period (an odd multiple of 3, for three-phase and half-wave symmetry);
    ``six-step``: square wave, the top of field weakening (only as the last stage).
    """

    mode: PulseMode = Field(description="pattern of this stage")
    pulses: int | None = Field(None, description="pulse number P of a synchronous stage (odd multiple of 3)", ge=3)
    f1_max: float | None = quantity(
        None, unit="Hz", description="upper end of the stage in the fundamental frequency f1 (none: the last stage)",
        gt=0)

    @model_validator(mode="after")
    def _pulses(self) -> PulseStage:
        if self.mode == "sync":
            if self.pulses is None or self.pulses % 3 != 0 or self.pulses % 2 != 1:
                raise ValueError(f"a sync stage needs pulses = an odd multiple of 3 (3, 9, 15, 21, ...), got "
                                 f"{self.pulses}")
        elif self.pulses is not None:
            raise ValueError(f"pulses is for sync stages only (this stage is {self.mode!r})")
        return self


class Inverter(ParamModel):
    """Voltage-source inverter with asynchronous carrier PWM and regular (double-edge) sampling.

    The modulator compares the three phase references, sampled at every carrier peak and
    valley, with one triangular carrier. ``sine-triangle`` compares the plain sinusoidal
    references, ``sine-triangle-zsi`` adds the min-max zero-sequence signal (equivalent to
    symmetrical space-vector modulation with regular sampling), ``svm`` is the same
    symmetrical space-vector modulation named as such.
    """

    U_dc: float = quantity(unit="V", description="DC-link voltage", gt=0)
    f_carrier: float = quantity(unit="Hz", description="carrier (switching) frequency f_PWM", gt=0)
    modulation: Modulation = Field("sine-triangle-zsi", description="modulation method")
    dead_time: float = quantity(0.0, unit="s", description="dead time of each bridge leg", ge=0)
    dc_ripple_amplitude: float = quantity(
        0.0, unit="-", description="DC-link ripple amplitude as a fraction of U_dc (AC locomotives)", ge=0, lt=0.5
    )
    dc_ripple_frequency: float = quantity(
        100.0, unit="Hz", description="DC-link ripple frequency (twice the line frequency)", gt=0
    )
    carrier_offset: float = quantity(
        0.0,
        unit="-",
        description="carrier offset as a fraction of the carrier period (interleaving the inverters of a "
        "locomotive; the carrier's first valley is at offset / f_carrier)",
        ge=0,
        lt=1,
    )

    pulse_schedule: list[PulseStage] = Field(
        default_factory=list,
        description="modulation by speed: stages in rising f1 (empty: the asynchronous carrier at every speed)")
    schedule_hysteresis: float = quantity(
        0.03, unit="-", description="relative hysteresis of the stage thresholds (down-shift at (1 - h) f1_max)",
        ge=0, lt=0.5)

    @model_validator(mode="after")
    def _schedule(self) -> Inverter:
        st = self.pulse_schedule
        if not st:
            return self
        if len(st) > MAX_STAGES:
            raise ValueError(f"pulse_schedule: at most {MAX_STAGES} stages, got {len(st)}")
        for k, s in enumerate(st):
            last = k == len(st) - 1
            if last != (s.f1_max is None):
                raise ValueError(f"pulse_schedule[{k}]: every stage but the last needs f1_max, the last none")
            if s.mode == "six-step" and not last:
                raise ValueError(f"pulse_schedule[{k}]: six-step can only be the last stage")
        f1 = [s.f1_max for s in st[:-1]]
        if any(b <= a for a, b in itertools.pairwise(f1)):
            raise ValueError(f"pulse_schedule: f1_max must rise from stage to stage (monotonic in speed), got {f1}")
        p = [s.pulses for s in st if s.mode == "sync"]
        if any(b >= a for a, b in itertools.pairwise(p)):
            raise ValueError(f"pulse_schedule: pulse numbers must step down with speed, got {p}")
        modes = [s.mode for s in st]
        if "async" in modes and modes.index("async") != 0:
            raise ValueError("pulse_schedule: the asynchronous carrier can only be the first (low-speed) stage")
        for k, s in enumerate(st):
            hi = s.f1_max if s.f1_max is not None else math.inf
            if s.mode == "sync" and s.pulses * hi > self.f_carrier * (1.0 + 1e-9):
                raise ValueError(
                    f"pulse_schedule[{k}]: {s.pulses} pulses up to f1 = {hi:g} Hz switch at {s.pulses * hi:g} Hz, "
                    f"above f_carrier {self.f_carrier:g} Hz (P f1 <= f_carrier)")
            if s.mode == "async" and hi > 0.2 * self.f_carrier:
                raise ValueError(
                    f"pulse_schedule[{k}]: the asynchronous carrier up to f1 = {hi:g} Hz leaves fewer than 5 "
                    f"pulses per period of f1 (f_carrier {self.f_carrier:g} Hz)")
        return self

    @model_validator(mode="after")
    def _dead_time_short(self) -> Inverter:
        if self.dead_time >= 0.1 / self.f_carrier:
            raise ValueError(
                f"dead_time {self.dead_time:g} s is not small against the carrier period {1 / self.f_carrier:g} s"
            )
        return self
