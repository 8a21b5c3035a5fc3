"""Parameters of the longitudinal train dynamics (Eq. 12) per driven wheelset."""

from __future__ import annotations

from ._base import ParamModel, quantity


class Vehicle(ParamModel):
    """The share of the vehicle that one driven wheelset moves.

    Running resistance ``R(v) = A + B v + C v²`` (Davis form) acts against the motion;
    the drivetrain inertias are modelled explicitly, so ``mass`` is the bare mass
    (no rotating-mass factor).
    """

    mass: float = quantity(unit="kg", description="vehicle mass per driven wheelset (bare, without rotating parts)",
                           gt=0)
    wheel_radius: float = quantity(unit="m", description="rolling radius r_k of the wheels", gt=0)
    resistance_A: float = quantity(unit="N", description="constant term of the running resistance per wheelset", ge=0)
    resistance_B: float = quantity(unit="N·s/m", description="linear term of the running resistance per wheelset", ge=0)
    resistance_C: float = quantity(
        unit="N·s²/m²", description="quadratic term of the running resistance per wheelset", ge=0
    )
    max_speed: float = quantity(
        200.0 / 3.6,
        unit="m/s",
        description="maximum (design) speed of the vehicle; the Campbell diagram and the stiffness design cover "
        "0 to this speed by default",
        gt=0,
    )
    trailing_mass: float = quantity(0.0, unit="kg", description="trailing load per driven wheelset", ge=0)
    trailing_resistance_A: float = quantity(
        0.0, unit="N", description="constant running resistance of the trailing load per wheelset", ge=0
    )
    trailing_resistance_B: float = quantity(
        0.0, unit="N·s/m", description="linear running resistance of the trailing load per wheelset", ge=0
    )
    trailing_resistance_C: float = quantity(
        0.0, unit="N·s²/m²", description="quadratic running resistance of the trailing load per wheelset", ge=0
    )
