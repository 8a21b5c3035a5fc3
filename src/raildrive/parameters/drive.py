"""The root parameter model of one wheelset drive."""

from __future__ import annotations

from pydantic import Field, model_validator

from ._base import ParamModel
from .contact import Contact
from .control import AntiSlip, CurrentDetector, VectorControl
from .dclink import DCLink
from .drivetrain import Drivetrain
from .inverter import Inverter
from .locomotive import Locomotive
from .motor import InductionMotor
from .sensors import Sensors
from .vehicle import Vehicle


class DriveParams(ParamModel):
    """All parameters of one wheelset drive and the vehicle share it moves."""

    name: str = Field(description="name of the parameter set")
    description: str = Field("", description="what the set describes, and where its values come from")
    drivetrain: Drivetrain
    motor: InductionMotor
    inverter: Inverter
    control: VectorControl
    antislip: AntiSlip = AntiSlip()
    detector: CurrentDetector = CurrentDetector()
    dclink: DCLink | None = Field(None, description="the DC link as a state (none: an ideal DC link at U_dc)")
    sensors: Sensors = Sensors()
    contact: Contact
    vehicle: Vehicle
    locomotive: Locomotive | None = Field(
        None, description="the locomotive these drives run in (several drives on one vehicle); none: one drive"
    )

    @model_validator(mode="after")
    def _wheels_match(self) -> DriveParams:
        wheels = set(self.drivetrain.wheels)
        given = set(self.contact.wheels)
        if wheels != given:
            raise ValueError(
                f"contact.wheels must give exactly the drivetrain's wheels {sorted(wheels)}, got {sorted(given)}"
            )
        if self.dclink is not None and self.inverter.dc_ripple_amplitude > 0.0:
            raise ValueError("inverter.dc_ripple_amplitude and dclink exclude each other: the DC link makes its own "
                             "ripple")
        if self.control.torque_max > 3.0 * self.motor.rated_torque:
            raise ValueError("control.torque_max is more than three times the motor's rated torque")
        return self
