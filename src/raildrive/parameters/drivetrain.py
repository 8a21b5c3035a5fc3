"""Parameters of the torsional chain: rotational masses, springs with dampers, one gear stage.

Every mass lies on one side of the gear, ``"motor"`` (rotor, pinion) or ``"wheelset"``
(gear wheel, couplings, wheels). Inertias are physical values on their own side.
A spring's stiffness and damping are given on the side named by its ``side`` field;
for a spring whose masses lie on the same side that is their side, and for the gear
mesh (one mass on each side) it must be given. The gear ratio ``i = omega_motor /
omega_wheelset`` (> 0) links the two sides: a value referred from the motor side to the
wheelset side is multiplied by ``i**2``.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from ._base import ParamModel, quantity

Side = Literal["motor", "wheelset"]


class Mass(ParamModel):
    """One rotational mass of the chain."""

    inertia: float = quantity(unit="kg·m²", description="moment of inertia about the axis of rotation", gt=0)
    side: Side = Field(description="side of the gear the mass lies on: 'motor' or 'wheelset'")


class Spring(ParamModel):
    """A torsional spring with a viscous damper in parallel, between two masses."""

    between: tuple[str, str] = Field(description="names of the two masses the spring connects")
    stiffness: float = quantity(unit="N·m/rad", description="torsional stiffness, on the side given by 'side'", gt=0)
    damping_ratio: float | None = quantity(
        None,
        unit="-",
        description="damping ratio of the element, c = 2·zeta·sqrt(k·J_eff) with J_eff = J_a·J_b/(J_a+J_b)",
        ge=0,
        lt=1,
    )
    damping: float | None = quantity(
        None, unit="N·m·s/rad", description="viscous damping coefficient, on the side given by 'side'", ge=0
    )
    side: Side | None = Field(
        None,
        description="side of the gear on which stiffness and damping are given; defaults to the side of the "
        "two masses, required for the gear mesh",
    )

    @model_validator(mode="after")
    def _one_damping(self) -> Spring:
        if self.damping is not None and self.damping_ratio is not None:
            raise ValueError("give either 'damping' or 'damping_ratio', not both")
        if self.between[0] == self.between[1]:
            raise ValueError("a spring must connect two different masses")
        return self


#: relative tolerance of the tooth ratio z2/z1 against the gear ratio: a ratio quoted to two decimals
#: (±0.005 on about 4) is within 0.13 % of its tooth ratio
TOOTH_RATIO_TOLERANCE = 2e-3


class GearMesh(ParamModel):
    """The gear stage's teeth and the mesh excitations (docs/theory/gear_mesh.md).

    The tooth counts set the mesh frequency ``f_z = z1 f_pinion`` (Campbell lines). The time-domain
    excitations act across the mesh spring (``spring``, a spring that crosses the gear): the static
    transmission error ``e(theta) = sum_k e_k cos(k z1 theta + phi_k)`` at the pinion's base circle
    (``theta`` the pinion angle), the mesh-stiffness variation and the backlash. All three are off by default
    (zero amplitude, zero variation, zero backlash): the chain is then exactly the linear one.
    """

    teeth_pinion: int = Field(20, description="number of teeth z1 of the pinion (motor side) [-]", ge=5, strict=True)
    teeth_gear: int = Field(86, description="number of teeth z2 of the gear wheel (wheelset side) [-]", ge=5,
                            strict=True)
    spring: str = Field("k_mesh", description="the chain's spring that is the gear mesh (crosses the gear)")
    base_radius_pinion: float = quantity(
        0.0884, unit="m", description="base-circle radius r_b1 of the pinion (m_n 9 mm, 18° helix, 20 teeth)", gt=0
    )
    transmission_error: tuple[float, ...] = Field(
        (),
        description="amplitudes e_k of the static transmission error's mesh harmonics k = 1, 2, ... along the "
        "line of action (m; a ground class 5-6 helical pair: about 0.5-2e-6 at k = 1) [m]",
        json_schema_extra={"unit": "m"},
    )
    transmission_error_phase: tuple[float, ...] = Field(
        (), description="phases phi_k of the harmonics (default 0) [rad]", json_schema_extra={"unit": "rad"}
    )
    stiffness_variation: float = quantity(
        0.0,
        unit="-",
        description="peak-to-peak mesh-stiffness variation over a mesh cycle relative to the mean, "
        "(k_max - k_min)/k_mean, applied as k_mean (1 + variation/2 cos(z1 theta)) (ISO 6336 contact-line "
        "estimate 0.19 for the default helical pair)",
        ge=0,
        lt=2,
    )
    backlash: float = quantity(
        0.0,
        unit="rad",
        description="circumferential free play of the mesh at the pinion, j_bn / (r_b1 cos beta_b) "
        "(ISO/TR 10064-2 minimum for the default pair: 4.6e-3); 0: no free play",
        ge=0,
    )

    @model_validator(mode="after")
    def _phases(self) -> GearMesh:
        if len(self.transmission_error) > 3:
            raise ValueError("transmission_error: at most 3 mesh harmonics (k = 1, 2, 3)")
        if any(a < 0.0 or not math.isfinite(a) for a in self.transmission_error):
            raise ValueError("transmission_error amplitudes must be finite and >= 0 (m)")
        if len(self.transmission_error_phase) > len(self.transmission_error):
            raise ValueError("transmission_error_phase has more entries than transmission_error")
        return self

    @property
    def tooth_ratio(self) -> float:
        """z2 / z1."""
        return self.teeth_gear / self.teeth_pinion

    @property
    def active(self) -> bool:
        """Whether any time-domain excitation of the mesh is switched on."""
        return any(a > 0.0 for a in self.transmission_error) or self.stiffness_variation > 0.0 or self.backlash > 0.0


class Drivetrain(ParamModel):
    """The torsional chain of one wheelset drive."""

    kind: Literal["fully-suspended", "axle-hung"] = Field(
        description="drive arrangement: fully suspended hollow-shaft drive or partially suspended (axle-hung) drive"
    )
    gear_ratio: float = quantity(unit="-", description="gear ratio i = omega_motor / omega_wheelset", gt=0)
    masses: dict[str, Mass] = Field(description="the rotational masses by name, in chain order", min_length=2)
    springs: dict[str, Spring] = Field(description="the springs between the masses by name", min_length=1)
    rotor: str = Field("R", description="name of the mass that carries the motor's rotor (motor torque acts here)")
    wheels: tuple[str, str] = Field(
        ("W1", "W2"), description="names of the two wheel masses in contact with the rail: (right W1, left W2)"
    )
    pinion_shaft: str = Field("k_R", description="spring whose torque is the pinion driving torque")
    axle: str = Field("k_A", description="spring between the two wheels (the axle)")
    gear_mesh: GearMesh | None = Field(
        None,
        description="teeth of the gear stage and its mesh excitations; None: teeth not modelled (no mesh lines, "
        "no mesh excitation)",
    )

    @model_validator(mode="after")
    def _consistent(self) -> Drivetrain:
        names = list(self.masses)
        snames = list(self.springs)
        sides = {n: m.side for n, m in self.masses.items()}
        for sname, s in self.springs.items():
            for end in s.between:
                if end not in sides:
                    raise ValueError(f"spring '{sname}' connects unknown mass '{end}' (masses: {names})")
            a, b = (sides[e] for e in s.between)
            if a != b and s.side is None:
                raise ValueError(f"spring '{sname}' crosses the gear: give 'side' for its stiffness")
        for role, name in (("rotor", self.rotor), ("wheels[0]", self.wheels[0]), ("wheels[1]", self.wheels[1])):
            if name not in sides:
                raise ValueError(f"{role} '{name}' is not a mass of the chain (masses: {names})")
        if self.wheels[0] == self.wheels[1]:
            raise ValueError("the two wheels must be different masses")
        for role, name in (("pinion_shaft", self.pinion_shaft), ("axle", self.axle)):
            if name not in snames:
                raise ValueError(f"{role} '{name}' is not a spring of the chain (springs: {snames})")
        gm = self.gear_mesh
        if gm is None:
            pass
        elif abs(gm.tooth_ratio - self.gear_ratio) > TOOTH_RATIO_TOLERANCE * self.gear_ratio:
            raise ValueError(
                f"gear_mesh: the tooth ratio {gm.teeth_gear}/{gm.teeth_pinion} = {gm.tooth_ratio:.4f} is not the "
                f"gear ratio {self.gear_ratio:g} (tolerance {TOOTH_RATIO_TOLERANCE:.1%})"
            )
        elif gm.spring not in snames:
            raise ValueError(f"gear_mesh.spring '{gm.spring}' is not a spring of the chain (springs: {snames})")
        elif {sides[e] for e in self.springs[gm.spring].between} != {"motor", "wheelset"}:
            raise ValueError(f"gear_mesh.spring '{gm.spring}' does not cross the gear")
        # connectivity: one rigid-body mode only
        parent = {n: n for n in names}

        def find(n: str) -> str:
            while parent[n] != n:
                n = parent[n]
            return n

        for s in self.springs.values():
            parent[find(s.between[0])] = find(s.between[1])
        roots = {find(n) for n in names}
        if len(roots) != 1:
            raise ValueError("the chain is not connected: every mass must be linked by springs to the others")
        return self

    # -- derived quantities -------------------------------------------------

    @property
    def mass_names(self) -> list[str]:
        """Names of the masses in chain order."""
        return list(self.masses)

    @property
    def spring_names(self) -> list[str]:
        """Names of the springs in the order given."""
        return list(self.springs)

    def mass_index(self, name: str) -> int:
        """Index of a mass in :attr:`masses`."""
        return self.mass_names.index(name)

    def spring_index(self, name: str) -> int:
        """Index of a spring in :attr:`springs`."""
        return self.spring_names.index(name)

    def spring_side(self, spring: Spring) -> Side:
        """Side of the gear on which a spring's stiffness and damping are given."""
        if spring.side is not None:
            return spring.side
        return self.masses[spring.between[0]].side

    def side_factor(self, mass_side: Side, ref_side: Side) -> float:
        """Angle factor from a mass's side to a reference side.

        Notes
        -----
        A motor-side angle ``phi_m`` corresponds to the wheelset-side angle ``phi_m / i``;
        a wheelset-side angle ``phi_w`` to the motor-side angle ``i * phi_w``. This returns the
        multiplier ``c`` with ``phi_ref = c * phi_own``.
        """
        i = self.gear_ratio
        if mass_side == ref_side:
            return 1.0
        return 1.0 / i if mass_side == "motor" else i

    def damping_coefficient(self, spring: Spring) -> float:
        """Viscous damping coefficient of a spring on its own side (N·m·s/rad)."""
        if spring.damping is not None:
            return spring.damping
        if spring.damping_ratio is None:
            return 0.0
        side = self.spring_side(spring)
        j_eff_inv = 0.0
        for end in spring.between:
            m = self.masses[end]
            c = self.side_factor(m.side, side)
            j_eff_inv += c * c / m.inertia  # inertia referred to the spring's side: J / c²
        return 2.0 * spring.damping_ratio * math.sqrt(spring.stiffness / j_eff_inv)
