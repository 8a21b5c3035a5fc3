"""Parameters of a locomotive: several wheelset drives on one vehicle, and what ties them together.

A parameter set describes one wheelset drive (the root :class:`~raildrive.parameters.drive.DriveParams`); its
``[locomotive]`` section puts ``axles`` of them on one vehicle. Every drive starts from the set's own drive tree;
``[locomotive.drives.N]`` (N = 1 … axles, axle 1 leading) holds a partial drive tree merged into it for axle N
only, with the same rules as a parameter file over its base (tables merge key by key, ``_replace = true``
replaces a table)::

    [locomotive.drives.1.contact.wheels.W1]
    wheel_load = 95650.0          # the leading axle unloaded by hand
    [locomotive.drives.3.vehicle]
    wheel_radius = 0.585          # a worn wheelset

In a locomotive run each drive uses its own drivetrain, motor, inverter, control, protection, detector, contact
and ``vehicle.wheel_radius``; the vehicle's mass and running resistance are the locomotive's (``mass``,
``resistance_*``, ``trailing_*`` below), not the per-wheelset ``vehicle`` values of the drive tree.

With a ``[locomotive.body]`` (:class:`~raildrive.parameters.body.Body`, the side-view model of car body, bogies
and wheelsets) the locomotive's ``mass`` is the body's total, ``car_body + 2 bogie + 4 wheelset``: one source
of truth, so ``mass`` must then not be given (it is filled in from the body, and left out again when the
parameters are written, so that a dumped tree whose body masses are changed stays valid).
"""

from __future__ import annotations

from itertools import pairwise
from typing import TYPE_CHECKING, Any, Literal

from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_serializer, model_validator

from ._base import ParamModel, quantity
from .body import Body

if TYPE_CHECKING:  # pragma: no cover
    from .drive import DriveParams


class ReferenceSpeed(ParamModel):
    """The reference speed the standard anti-slip protection of every axle compares its wheelset with.

    ``"wheelsets"``: formed from all wheelsets, as locomotives without a radar do: in traction the slowest
    wheelset's circumferential speed ``omega_R r / i``, followed at most at ``accel_limit`` (a vehicle cannot
    accelerate faster, so wheelsets slipping together do not drag the reference along at once; they still do
    at that rate, the method's known weakness). ``"measured"``: the true vehicle speed measured with the noise
    of each drive's ``antislip.speed_noise`` (a radar or GNSS), as for one wheelset.
    """

    source: Literal["wheelsets", "measured"] = Field(
        "wheelsets", description="'wheelsets': the slowest wheelset, rate-limited; 'measured': speed sensor"
    )
    accel_limit: float = quantity(
        1.0, unit="m/s²", description="largest rate at which the reference follows the wheelsets", gt=0, le=20
    )


class Locomotive(ParamModel):
    """A locomotive of ``axles`` wheelset drives on one vehicle (the set's drive, overridable per axle)."""

    axles: int = Field(4, ge=1, le=8, strict=True, description="number of driven wheelsets (one drive each)")
    mass: float = quantity(
        unit="kg",
        description="mass of the locomotive without the rotating parts of its drives (those are modelled per drive); "
        "with a body: not given, the body's total mass",
        gt=0,
    )
    resistance_A: float = quantity(unit="N", description="constant term of the locomotive's running resistance", ge=0)
    resistance_B: float = quantity(unit="N·s/m", description="linear term of the locomotive's running resistance",
                                   ge=0)
    resistance_C: float = quantity(unit="N·s²/m²", description="quadratic term of the locomotive's running resistance",
                                   ge=0)
    trailing_mass: float = quantity(0.0, unit="kg", description="mass of the train behind the locomotive", ge=0)
    trailing_resistance_A: float = quantity(0.0, unit="N", description="constant running resistance of the train",
                                            ge=0)
    trailing_resistance_B: float = quantity(0.0, unit="N·s/m", description="linear running resistance of the train",
                                            ge=0)
    trailing_resistance_C: float = quantity(
        0.0, unit="N·s²/m²", description="quadratic running resistance of the train", ge=0
    )
    pivot_distance: float = quantity(9.5, unit="m", description="distance of the two bogie pivots", gt=0)
    bogie_wheelbase: float = quantity(2.5, unit="m", description="distance of the two axles of a bogie", gt=0)
    axle_positions: tuple[float, ...] | None = Field(
        None,
        description="distance of each axle behind the leading axle (default for 4 axles: 0, wheelbase, pivot "
        "distance, pivot distance + wheelbase) [m]",
        json_schema_extra={"unit": "m"},
    )
    vehicle_model: Literal["rigid", "shares", "body"] | None = Field(
        None,
        description="'body': the wheelsets in the side-view body ([locomotive.body]); 'rigid': every wheelset "
        "rolls on the locomotive's one mass (with the train); 'shares': each drive moves its own share of the "
        "vehicle as in a single-wheelset run (its drive tree's [vehicle]), uncoupled from the others. Default: "
        "'body' if a body is given, else 'rigid'",
    )
    reference: ReferenceSpeed = ReferenceSpeed()
    axle_load_compensation: bool = Field(
        False,
        strict=True,
        description="scale each axle's torque set-point with its load predicted from the actual tractive effort "
        "(F_j* = F* Q_0,j (1 + g_j F_act) / sum_k Q_0,k (1 + g_k F_act), the gains g_j of the body's steady load "
        "transfer), so that every axle uses the same share of its load's adhesion; needs the body",
    )
    body: Body | None = Field(
        None, description="side-view model of car body, bogies and wheelsets (4 axles); none: one rigid vehicle mass"
    )
    drives: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="per axle ('1' ... axles, 1 leading): a partial drive tree merged into the set's drive for it",
    )

    @model_validator(mode="before")
    @classmethod
    def _mass_from_body(cls, data: Any) -> Any:
        """With a body, the mass is the body's total; giving both is an error (one source of truth)."""
        if not isinstance(data, dict) or data.get("body") is None:
            return data
        if "mass" in data:
            raise ValueError(
                "give either 'mass' or a 'body', not both: with a body the locomotive's mass is the body's total "
                "(car_body + 2 bogie + 4 wheelset)"
            )
        body = data["body"]
        try:
            total = (body if isinstance(body, Body) else Body.model_validate(body)).total_mass()
        except ValidationError:
            total = 1.0  # placeholder: the field validation that follows reports the body's own error, not 'mass'
        return {**data, "mass": total}

    @model_serializer(mode="wrap")
    def _without_derived_mass(self, handler: Any) -> dict[str, Any]:
        out = handler(self)
        if self.body is not None and isinstance(out, dict):
            out.pop("mass", None)
        return out

    @field_validator("drives")
    @classmethod
    def _axle_numbers(cls, drives: dict[str, dict[str, Any]], info: ValidationInfo) -> dict[str, dict[str, Any]]:
        axles = info.data.get("axles", 0)
        for key in drives:
            if not (key.isdigit() and 1 <= int(key) <= axles):
                raise ValueError(f"'{key}' is not an axle number 1 ... {axles}")
        return drives

    @model_validator(mode="after")
    def _consistent(self) -> Locomotive:
        if self.axle_positions is not None:
            pos = self.axle_positions
            if len(pos) != self.axles:
                raise ValueError(f"axle_positions: {len(pos)} values for {self.axles} axles")
            if pos[0] != 0.0 or any(b <= a for a, b in pairwise(pos)):
                raise ValueError("axle_positions must start at 0 (the leading axle) and increase")
        elif self.axles == 4 and self.bogie_wheelbase >= self.pivot_distance:
            raise ValueError("bogie_wheelbase must be shorter than pivot_distance")
        elif self.axles not in (1, 4):
            raise ValueError(f"axle_positions are needed for {self.axles} axles (defaults exist for 1 and 4)")
        if self.body is not None:
            self._check_body(self.body)
        elif self.vehicle_model == "body":
            raise ValueError("vehicle_model 'body' needs a [locomotive.body] section")
        if self.axle_load_compensation and (self.body is None or self.vehicle_model in ("rigid", "shares")):
            raise ValueError("axle_load_compensation needs the body model ([locomotive.body], vehicle_model 'body'): "
                             "its gains come from the body's load transfer")
        return self

    def _check_body(self, body: Body) -> None:
        if self.axles != 4:
            raise ValueError(f"a body is a Bo'Bo' side-view model: it needs axles = 4, got {self.axles}")
        p = self.positions()
        w1, w2, lp = p[1] - p[0], p[3] - p[2], 0.5 * (p[2] + p[3] - p[0] - p[1])
        if max(w1, w2) >= lp:
            raise ValueError(f"the bogie wheelbase ({max(w1, w2):g} m) must be shorter than the pivot distance "
                             f"({lp:g} m)")
        e = body.car_body.cg_offset
        if abs(e) >= 0.5 * lp:
            raise ValueError(f"body.car_body.cg_offset ({e:g} m) puts the centre of gravity outside the bogie pivots "
                             f"(|offset| < {0.5 * lp:g} m)")
        aero = 0.5 * body.aerodynamics.air_density * body.aerodynamics.drag_area
        if aero > self.resistance_C:
            raise ValueError(
                f"the aerodynamic drag ½·ρ·c_w·A = {aero:g} N·s²/m² (body.aerodynamics) exceeds the running "
                f"resistance's quadratic term resistance_C = {self.resistance_C:g} N·s²/m², which contains it"
            )

    @property
    def vehicle(self) -> str:
        """The vehicle model in use (``vehicle_model``, or its default)."""
        if self.vehicle_model is not None:
            return self.vehicle_model
        return "body" if self.body is not None else "rigid"

    def positions(self) -> tuple[float, ...]:
        """Distance of each axle behind the leading axle (m)."""
        if self.axle_positions is not None:
            return tuple(self.axle_positions)
        if self.axles == 1:
            return (0.0,)
        w, lp = self.bogie_wheelbase, self.pivot_distance
        return (0.0, w, lp, lp + w)


def drive_tree(params: DriveParams, axle: int) -> dict[str, Any]:
    """The raw parameter tree of the drive of ``axle`` (1-based): the set's drive with the axle's overrides."""
    from .loader import deep_merge

    tree = params.model_dump(mode="python", exclude={"locomotive"})
    loco = params.locomotive
    if loco is not None and str(axle) in loco.drives:
        tree = deep_merge(tree, loco.drives[str(axle)])
    tree["name"] = f"{params.name} axle {axle}"
    return tree


def locomotive_drives(params: DriveParams, label: str | None = None) -> list[DriveParams]:
    """The validated parameters of every drive of the locomotive, axle 1 (leading) first.

    Raises
    ------
    ParameterError
        If the set has no ``[locomotive]`` section, or an axle's overrides are bad (the key names the axle:
        ``locomotive.drives.N.<key>``).
    """
    from ..errors import ParameterError
    from .loader import validate_tree

    label = label or f"parameter set '{params.name}'"
    loco = params.locomotive
    if loco is None:
        raise ParameterError("the parameter set has no [locomotive] section", file=label, key="locomotive")
    drives = []
    for axle in range(1, loco.axles + 1):
        try:
            drives.append(validate_tree(drive_tree(params, axle), label))
        except ParameterError as exc:
            key = f"locomotive.drives.{axle}" + (f".{exc.key}" if exc.key else "")
            raise ParameterError(exc.reason, file=label, key=key) from None
    return drives
