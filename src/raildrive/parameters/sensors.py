"""Parameters of the drive's sensors: phase-current sensors with their ADC, and the rotor's speed sensor."""

from __future__ import annotations

from pydantic import Field, field_validator

from ._base import ParamModel, quantity


class CurrentSensors(ParamModel):
    """Two phase-current sensors (phases a and b; c = -a - b) with offset, gain error, noise and an ADC.

    Measured phase current ``i_m = (1 + gain) i + offset + noise``, quantised to the ADC's LSB
    ``2 full_scale / 2^bits`` and clipped to ``+-full_scale``. Closed-loop Hall sensors: accuracy +-0.3-0.5 % of the
    rated current, offset drift +-0.1-0.5 %, noise 0.05-0.1 % rms; ADCs of 12-16 bits (``docs/theory/sensors.md``).
    """

    offset_a: float = quantity(0.0, unit="A", description="offset of the phase-a sensor")
    offset_b: float = quantity(0.0, unit="A", description="offset of the phase-b sensor")
    gain_a: float = quantity(0.0, unit="-", description="relative gain error of the phase-a sensor", gt=-0.5, lt=0.5)
    gain_b: float = quantity(0.0, unit="-", description="relative gain error of the phase-b sensor", gt=-0.5, lt=0.5)
    noise_rms: float = quantity(0.0, unit="A", description="white noise of each sensor (rms, per sample)", ge=0)
    adc_bits: int | None = Field(None, description="ADC resolution in bits (none: no quantisation)")
    full_scale: float = quantity(2000.0, unit="A", description="ADC range +-full_scale", gt=0)
    seed: int = Field(0, ge=0, description="noise stream (added to the run's seed)")

    @field_validator("adc_bits")
    @classmethod
    def _bits(cls, v: int | None) -> int | None:
        if v is not None and not 1 <= v <= 24:
            raise ValueError(f"adc_bits must be 1 to 24 (a resolution of {v} bits has no LSB); leave it out for an "
                             "ideal converter")
        return v


class SpeedSensor(ParamModel):
    """A toothed wheel on the rotor read by a two-channel (quadrature) sensor, evaluated as a pulse counter.

    Every ``sampling_period`` the speed is the number of counted edges over the period:
    ``omega = 2 pi dN / (N_e T_w)`` with ``N_e = edges_per_tooth x teeth`` (M-method); it is held in between.
    """

    teeth: int = Field(120, ge=1, le=10000, description="pulses per revolution of the toothed wheel")
    edges_per_tooth: int = Field(4, ge=1, le=4, description="edges counted per tooth (4: quadrature, all edges)")
    sampling_period: float = quantity(0.010, unit="s", description="counting window T_w", gt=0, le=1.0)


class Sensors(ParamModel):
    """The drive's measurement chain (off: the controller reads the true currents and rotor speed)."""

    current: CurrentSensors | None = Field(None, description="phase-current sensors (none: exact)")
    speed: SpeedSensor | None = Field(None, description="rotor speed sensor (none: exact)")
