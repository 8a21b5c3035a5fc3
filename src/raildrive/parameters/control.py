"""Parameters of the drive control: rotor-flux-oriented vector control, limits, anti-slip protection."""

from __future__ import annotations

from pydantic import Field, model_validator

from ._base import ParamModel, quantity


class VectorControl(ParamModel):
    """Rotor-flux-oriented (indirect) vector control with torque limits, the study's Figure 7.

    The controller samples the currents and the rotor speed twice per carrier period
    (at the carrier's peak and valley), computes, and applies its voltage reference at the
    next sample (one sample of computation delay).
    """

    torque_max: float = quantity(unit="N·m", description="maximum motor torque", gt=0)
    torque_rate_max: float = quantity(
        unit="N·m/s", description="maximum rate of rise of the torque reference", gt=0
    )
    power_max: float = quantity(
        unit="W", description="maximum mechanical power (torque limited to P/omega)", gt=0
    )
    current_bandwidth: float = quantity(
        unit="Hz", description="bandwidth of the d/q PI current controllers", gt=0
    )
    psi_2_rated: float = quantity(unit="Wb", description="rated rotor flux amplitude (peak)", gt=0)
    flux_bandwidth: float = quantity(
        8.0, unit="Hz", description="bandwidth of the flux build-up (rotor-flux reference filter)", gt=0
    )
    base_speed: float = quantity(
        unit="rad/s",
        description="rotor speed above which the flux reference falls as base_speed/omega_R",
        gt=0,
    )
    voltage_margin: float = quantity(
        0.98,
        unit="-",
        description="fraction of the linear modulation limit U_dc/sqrt(3) the current controllers may use",
        gt=0,
        le=1.0,
    )


class AntiSlip(ParamModel):
    """Standard anti-slip protection (docs/theory/antislip.md): slip velocity and acceleration.

    It runs at every sample of the vector control. The wheel circumferential speed is taken from
    the rotor speed (``omega_R r / i``, the drive measures its rotor, as in the study); the reference
    speed is a measured vehicle speed with noise (one wheelset) or, on a locomotive, the reference
    the caller forms from all wheelsets (:func:`raildrive.control.protection.wheelset_reference`).

    Detection if the filtered slip velocity ``w = v_W - v_ref`` exceeds
    ``slip_threshold + slip_threshold_slope * v_ref``, or the filtered circumferential
    acceleration exceeds ``accel_threshold``, for longer than ``persistence``. Reaction:
    the torque limit is cut at once to ``cut_factor`` times the present torque, held for
    ``hold_time``, then released at ``torque_rate_max`` of the vector control.
    """

    enabled: bool = True
    acts: bool = Field(
        True, description="cut the torque on detection; false: only record the detection time (monitor)"
    )
    filter_time: float = quantity(
        0.015, unit="s", description="time constant of the speed low-pass filters", gt=0
    )
    slip_threshold: float = quantity(
        0.7, unit="m/s", description="slip-velocity threshold at standstill", gt=0
    )
    slip_threshold_slope: float = quantity(
        0.02, unit="-", description="speed-proportional part of the slip-velocity threshold", ge=0
    )
    accel_threshold: float = quantity(
        1.5, unit="m/s²", description="threshold of the wheel circumferential acceleration", gt=0
    )
    persistence: float = quantity(
        0.03, unit="s", description="time a criterion must hold before detection", ge=0
    )
    cut_factor: float = quantity(
        0.6, unit="-", description="torque limit after detection, as a fraction of the torque", gt=0, lt=1
    )
    hold_time: float = quantity(0.3, unit="s", description="time the reduced torque limit is held", ge=0)
    speed_noise: float = quantity(
        0.02, unit="m/s", description="standard deviation of the vehicle-speed measurement noise", ge=0
    )
    wheel_radius: float | None = quantity(
        None,
        unit="m",
        description="wheel radius the protection converts the rotor speed with; default: the wheelset's own "
        "(calibrated) radius. A nominal value on a worn wheelset makes its speed read low",
        gt=0,
    )


class CurrentDetector(ParamModel):
    """Detector of drivetrain torsional oscillation from the motor current (the improved protection).

    The controller's sampled torque-producing current ``i_1q`` passes ``stages`` identical band-pass
    biquads in cascade around the torsional modes in which the wheels and the rotor move (the band comes
    from the modal analysis unless ``band_low``/``band_high`` are given,
    :func:`raildrive.analysis.detector.detector_band`). The amplitude envelope is
    ``sqrt(2 * lowpass(y²))`` with time constant ``envelope_time`` (a sine of amplitude A gives A). When
    it stays above ``threshold`` for ``persistence`` the detector fires; with ``acts`` the torque is cut
    as by the standard protection (same cut, hold and release).

    ``press_fit_slip_torque`` and ``safety_factor`` do not act in the control: they are the limit the
    peak dynamic axle torque is assessed against (``raildrive reproduce adhesion``). Set them for the
    axle in question; the defaults are an order-of-magnitude estimate.
    """

    enabled: bool = False
    acts: bool = Field(
        True, description="cut the torque on detection; false: only record the detection time (monitor)"
    )
    band_low: float | None = quantity(
        None,
        unit="Hz",
        description="lower -3 dB edge of the band-pass; default: from the modal analysis",
        gt=0,
    )
    band_high: float | None = quantity(
        None,
        unit="Hz",
        description="upper -3 dB edge of the band-pass; default: from the modal analysis",
        gt=0,
    )
    band_margin: float = quantity(
        0.25,
        unit="-",
        description="relative margin of the modal band: edges at (1 - m) f_lowest and (1 + m) f_highest",
        gt=0,
        lt=0.9,
    )
    stages: int = Field(
        2,
        ge=1,
        le=2,
        strict=True,
        description="number of cascaded band-pass biquads (2: no output for a ramp)",
    )
    threshold: float = quantity(
        1.0, unit="A", description="threshold of the i_1q oscillation amplitude", gt=0
    )
    persistence: float = quantity(
        0.03, unit="s", description="time the envelope must stay above threshold", ge=0
    )
    envelope_time: float = quantity(
        0.02, unit="s", description="time constant of the envelope low-pass", gt=0
    )
    arm_time: float = quantity(
        0.2,
        unit="s",
        description="the detector (re-)arms once the envelope has stayed below half the threshold this long "
        "(after start-up and after every torque cut, whose current step rings through the band-pass)",
        ge=0,
    )
    press_fit_slip_torque: float = quantity(
        150e3,
        unit="N·m",
        description="torque at which the wheel slips on its axle seat (press fit); [E] order of magnitude "
        "for a 200 mm seat, set it for the axle in question",
        gt=0,
    )
    safety_factor: float = quantity(
        2.0, unit="-", description="required ratio of the press-fit slip torque to the peak axle torque", ge=1
    )

    @model_validator(mode="after")
    def _band(self) -> CurrentDetector:
        if self.band_low is not None and self.band_high is not None and self.band_low >= self.band_high:
            raise ValueError("band_low must be below band_high")
        if (self.band_low is None) != (self.band_high is None):
            raise ValueError("give both band_low and band_high, or neither (band from the modal analysis)")
        return self
