"""Channel names of raildrive results: one place for each name's SI unit and meaning.

A result channel is named after the physics (the study's notation: index 1 for the stator,
2 for the rotor; masses and springs by their names in the parameter set). Fixed names such as
``v`` or ``M_e`` are listed in :data:`CHANNELS`; names that carry a component, such as
``omega_G2`` (a mass), ``torque_k_mesh`` (a spring) or ``slip_W1`` (a wheel), are resolved by the
prefix patterns in :data:`PATTERNS`. Exact names take precedence over patterns, and among
patterns the longest prefix wins (``mu_max_W1`` before ``mu_W1``).

:func:`channel_info` resolves a name; :func:`notation_markdown` renders the registry as the
table in ``docs/notation.md`` (a test keeps the two equal).

Sign conventions (shared by all models): angles and angular velocities are positive in the
direction of travel; a spring between masses ``(a, b)`` (its ``between`` field) has the twist
``c_a·theta_a - c_b·theta_b`` on its own side of the gear (:mod:`raildrive.models.drivetrain`), so
in the default chains, ordered from the motor to the wheels, spring torques are positive in
traction; the slip velocity ``w = r·omega - v`` and the creep force are positive in traction.
"""

from __future__ import annotations

import re
from typing import NamedTuple

from .units import cf_unit

__all__ = [
    "CHANNELS",
    "COORDINATES",
    "PATTERNS",
    "ChannelInfo",
    "channel_info",
    "is_known",
    "label",
    "notation_markdown",
]


class ChannelInfo(NamedTuple):
    """Unit and description of one channel.

    ``unit`` is the readable SI unit (``"N·m"``, ``"rad/s"``, ``"-"`` for dimensionless), as people read it
    in terminals and figures; :attr:`cf_unit` is its CF/UDUNITS spelling (``"N m"``, ``"rad s-1"``,
    ``"1"``), as result files carry it (:func:`raildrive.units.cf_unit`).
    """

    unit: str
    description: str

    @property
    def cf_unit(self) -> str:
        """The unit in the form of the CF conventions (NetCDF, CSV and MATLAB files)."""
        return cf_unit(self.unit)


class Pattern(NamedTuple):
    """A family of channel names ``<prefix><component>``.

    ``template`` is formatted with the component name, e.g. ``"angular velocity of mass {}"``.
    ``component`` says what the suffix names (``"mass"``, ``"spring"``, ``"wheel"``).
    """

    prefix: str
    component: str
    unit: str
    template: str


# Time coordinates of a result (not channels, but they carry a unit in every file).
COORDINATES: dict[str, ChannelInfo] = {
    "time": ChannelInfo("s", "simulated time of the recorded (output-rate) channels"),
    "time_fast": ChannelInfo("s", "simulated time of the full-rate electrical channels"),
}

# Fixed channel names, grouped as in docs/notation.md (the group is the first key level).
_GROUPS: dict[str, dict[str, ChannelInfo]] = {
    "Vehicle": {
        "v": ChannelInfo("m/s", "vehicle speed"),
        "x": ChannelInfo("m", "distance travelled by the vehicle"),
        "a": ChannelInfo("m/s²", "vehicle acceleration"),
        "F_res": ChannelInfo("N", "running resistance acting against the motion (per driven wheelset)"),
    },
    "Drivetrain": {
        "torque_axle": ChannelInfo(
            "N·m", "torque in the axle between the two wheels (spring and damper of the axle spring)"
        ),
        "twist_axle": ChannelInfo("rad", "torsion angle of the axle (angle difference of its two wheels)"),
        "torque_mesh": ChannelInfo(
            "N·m", "torque transmitted by the gear mesh (spring and damper of the mesh, on its side)"
        ),
        "torque_pinion": ChannelInfo(
            "N·m", "pinion driving torque (spring and damper of the pinion shaft, motor side)"
        ),
    },
    "Motor": {
        "M_e": ChannelInfo("N·m", "electromagnetic (air-gap) torque of the motor"),
        "P_m": ChannelInfo("W", "mechanical power of the motor, M_e·omega of the rotor"),
        "i_1alpha": ChannelInfo("A", "stator current, α component (amplitude-invariant Clarke)"),
        "i_1beta": ChannelInfo("A", "stator current, β component (amplitude-invariant Clarke)"),
        "i_1d": ChannelInfo("A", "stator current, d component in the rotor-flux frame (flux-producing)"),
        "i_1q": ChannelInfo("A", "stator current, q component in the rotor-flux frame (torque-producing)"),
        "i_1a": ChannelInfo("A", "stator phase current, phase a"),
        "i_1b": ChannelInfo("A", "stator phase current, phase b"),
        "i_1c": ChannelInfo("A", "stator phase current, phase c"),
        "u_1alpha": ChannelInfo("V", "stator voltage, α component (amplitude-invariant Clarke)"),
        "u_1beta": ChannelInfo("V", "stator voltage, β component (amplitude-invariant Clarke)"),
        "u_1d": ChannelInfo("V", "stator voltage, d component in the rotor-flux frame"),
        "u_1q": ChannelInfo("V", "stator voltage, q component in the rotor-flux frame"),
        "psi_2": ChannelInfo("Wb", "rotor flux amplitude"),
        "psi_2alpha": ChannelInfo("Wb", "rotor flux, α component"),
        "psi_2beta": ChannelInfo("Wb", "rotor flux, β component"),
        "f_1": ChannelInfo("Hz", "stator (supply) frequency, the fundamental of the inverter output"),
    },
    "Inverter": {
        "U_dc": ChannelInfo("V", "DC-link voltage"),
        "i_dc": ChannelInfo("A", "DC-link current drawn by the inverter"),
        "P_dc": ChannelInfo("W", "DC-link power drawn by the inverter"),
        "u_dc": ChannelInfo("V", "DC-link voltage the inverter switches (held over each control interval)"),
    },
    "Control": {
        "M_demand": ChannelInfo("N·m", "torque demand of the scenario (driver), before limits"),
        "M_ref": ChannelInfo("N·m", "torque reference of the vector control, after rate and torque limits"),
        "M_lim": ChannelInfo("N·m", "torque limit in force (torque, power and anti-slip limits)"),
        "i_1d_ref": ChannelInfo("A", "reference of the d stator current"),
        "i_1q_ref": ChannelInfo("A", "reference of the q stator current"),
        "psi_2_ref": ChannelInfo("Wb", "reference of the rotor flux amplitude"),
        "v_ref": ChannelInfo(
            "m/s", "reference speed of the anti-slip protection (measured vehicle speed); NaN while it is off"
        ),
        "antislip_active": ChannelInfo(
            "-", "anti-slip protection active: 1 while it limits the torque, else 0"
        ),
        "oscillation_detected": ChannelInfo(
            "-", "current-based torsional-oscillation detector: 1 while an oscillation is detected, else 0"
        ),
        "i_1q_envelope": ChannelInfo(
            "A",
            "amplitude envelope of the band-passed i_1q seen by the detector, sqrt(2 mean square); "
            "NaN while it is off",
        ),
    },
    "Locomotive body": {
        "v_ws": ChannelInfo("m/s", "speed of a wheelset along the track (the creep reference of its wheels)"),
        "T_h": ChannelInfo(
            "N·m", "reaction torque of a drive's housing on the bogie frame, positive nose down (pitch sense)"
        ),
        "theta_b": ChannelInfo("rad", "pitch of the car body, positive nose down"),
        "theta_f1": ChannelInfo("rad", "pitch of the leading bogie frame, positive nose down"),
        "theta_f2": ChannelInfo("rad", "pitch of the trailing bogie frame, positive nose down"),
        "z_b": ChannelInfo("m", "vertical displacement of the car body's centre of gravity from the static state"),
        "z_f1": ChannelInfo("m", "vertical displacement of the leading bogie frame from the static state"),
        "z_f2": ChannelInfo("m", "vertical displacement of the trailing bogie frame from the static state"),
        "F_c": ChannelInfo("N", "coupler force, positive when the locomotive pulls the train"),
        "p_x": ChannelInfo("N·s", "longitudinal momentum of locomotive and train (every mass moving along the track)"),
    },
    "Route": {
        "s_ws": ChannelInfo("m", "position of a wheelset along the route"),
        "kappa_ws": ChannelInfo("1/m", "curvature of the track under a wheelset, + in a left-hand curve"),
        "a_q": ChannelInfo("m/s²", "unbalanced lateral acceleration at a wheelset, + with cant deficiency"),
        "y_ws": ChannelInfo("m", "lateral position of a wheelset in the track, + towards the outer rail "
                            "(quasi-static curving)"),
        "psi_ws": ChannelInfo("rad", "angle of attack of a wheelset, + leading outer flange towards the outer rail "
                              "(quasi-static curving)"),
        "F_flange": ChannelInfo("N", "flange force on a wheelset (quasi-static curving)"),
    },
    "Energy balance": {
        "E_dc": ChannelInfo("J", "energy drawn from the DC link since t = 0"),
        "E_cu": ChannelInfo("J", "copper losses of stator and rotor since t = 0"),
        "E_em": ChannelInfo("J", "mechanical work of the motor torque since t = 0, integral of M_e·omega_R"),
        "E_damp": ChannelInfo("J", "energy dissipated in the chain's dampers since t = 0"),
        "E_slip": ChannelInfo("J", "energy dissipated by creep in the wheel-rail contacts since t = 0"),
        "E_trac": ChannelInfo("J", "work of the creep forces on the vehicle since t = 0"),
        "E_res": ChannelInfo("J", "work against running resistance and gradient since t = 0"),
        "E_mag": ChannelInfo("J", "magnetic energy stored in the machine"),
        "E_kin_chain": ChannelInfo("J", "kinetic energy of the chain's rotating masses"),
        "E_pot_chain": ChannelInfo("J", "potential energy of the chain's springs"),
        "E_kin_vehicle": ChannelInfo("J", "kinetic energy of the translating vehicle mass"),
        "E_pot_vehicle": ChannelInfo("J", "potential energy of the locomotive body: its springs from the static state "
                                     "and gravity"),
        "E_damp_vehicle": ChannelInfo("J", "energy dissipated in the locomotive body's dampers since t = 0"),
        "E_react": ChannelInfo("J", "work of the drives' housing reactions on the locomotive body since t = 0"),
        "E_rail": ChannelInfo("J", "work of the rail irregularity on the vehicle through the contact springs "
                                   "(k_c eta) since t = 0; zero on smooth rail"),
    },
}

#: Every fixed channel name -> (unit, description).
CHANNELS: dict[str, ChannelInfo] = {name: info for group in _GROUPS.values() for name, info in group.items()}

#: Name families ``<prefix><component>``, longest prefix first.
PATTERNS: tuple[Pattern, ...] = tuple(
    sorted(
        (
            Pattern("omega_", "mass", "rad/s", "angular velocity of mass {} (on its own side of the gear)"),
            Pattern("theta_", "mass", "rad", "rotation angle of mass {} (on its own side of the gear)"),
            Pattern(
                "torque_",
                "spring",
                "N·m",
                "torque of spring {} (spring and damper in parallel, on the spring's side of the gear)",
            ),
            Pattern(
                "twist_",
                "spring",
                "rad",
                "twist c_a·theta_a - c_b·theta_b of spring {} (ends as in its 'between', on its side)",
            ),
            Pattern("slip_", "wheel", "m/s", "slip velocity w = r·omega - v of wheel {}"),
            Pattern("creep_", "wheel", "-", "longitudinal creep s_x = w/v of wheel {}"),
            Pattern("mu_max_", "wheel", "-", "friction coefficient (adhesion limit) at wheel {}"),
            Pattern("mu_", "wheel", "-", "adhesion coefficient mu = T/Q used at wheel {}"),
            Pattern("T_y_", "wheel", "N", "lateral creep force of wheel {}, + to the left"),
            Pattern("T_", "wheel", "N", "longitudinal creep (tangential) force of wheel {}"),
            Pattern("Q_", "wheel", "N", "vertical wheel load of wheel {}"),
        ),
        key=lambda p: (-len(p.prefix), p.prefix),
    )
)

_COMPONENT = re.compile(r"[A-Za-z0-9][A-Za-z0-9_]*\Z")
#: A locomotive's per-axle channel: the channel of one drive with the axle number (1 leading) appended.
_AXLE = re.compile(r"(?P<base>.+)_(?P<axle>[1-8])\Z")


def channel_info(name: str) -> ChannelInfo:
    """Unit and description of a channel name.

    Parameters
    ----------
    name : str
        A fixed name (``"v"``, ``"M_e"``), a time coordinate (``"time"``), or a pattern
        name (``"omega_G2"``, ``"torque_k_mesh"``, ``"slip_W1"``).

    Returns
    -------
    ChannelInfo
        ``(unit, description)``; the unit is a readable SI unit string, ``"-"`` for dimensionless
        (``.cf_unit`` gives the CF form files carry).

    Raises
    ------
    KeyError
        If the name is neither registered nor of a known pattern.
    """
    if name in CHANNELS:
        return CHANNELS[name]
    if name in COORDINATES:
        return COORDINATES[name]
    axle = _AXLE.match(name)
    if axle and _resolves(axle["base"]):
        info = channel_info(axle["base"])
        return ChannelInfo(info.unit, f"{info.description} (axle {axle['axle']})")
    for p in PATTERNS:
        if name.startswith(p.prefix):
            component = name[len(p.prefix) :]
            if _COMPONENT.match(component):
                return ChannelInfo(p.unit, p.template.format(component))
    raise KeyError(
        f"unknown channel name {name!r}: not in raildrive.notation (fixed names or patterns "
        + ", ".join(f"{p.prefix}<{p.component}>" for p in PATTERNS)
        + ")"
    )


def _resolves(name: str) -> bool:
    return name in CHANNELS or any(
        name.startswith(p.prefix) and _COMPONENT.match(name[len(p.prefix) :]) for p in PATTERNS)


def is_known(name: str) -> bool:
    """Whether :func:`channel_info` resolves ``name``."""
    try:
        channel_info(name)
    except KeyError:
        return False
    return True


def label(name: str, unit: str | None = None) -> str:
    """Axis label ``"name [unit]"``; the unit from the registry unless given."""
    if unit is None:
        unit = channel_info(name).unit
    return f"{name} [{unit}]"


def notation_markdown() -> str:
    """The registry as a Markdown document (the content of ``docs/notation.md``)."""
    lines = [
        "# Notation: result channels",
        "",
        "<!-- Generated from src/raildrive/notation.py by raildrive.notation.notation_markdown();",
        "     tests/test_result_io.py checks that this file equals it. Edit the registry, then regenerate:",
        "     python -c \"import raildrive.notation as n; print(n.notation_markdown(), end='')\""
        " > docs/notation.md -->",
        "",
        "Every channel of a raildrive result has a name, an SI unit and a description. Indices follow the",
        "study: 1 for the stator, 2 for the rotor (referred to the stator). Masses, springs and wheels are",
        "named as in the parameter set (`R`, `G1`, `G2`, `C2`, `C1`, `W2`, `W1`; `k_R`, `k_mesh`, ...,",
        "`k_A`).",
        "",
        "Signs: angles and angular velocities are positive in the direction of travel. A spring between the",
        "masses `(a, b)` (its `between` field) twists by `c_a·theta_a - c_b·theta_b` on its own side of the",
        "gear, so in chains ordered from the motor to the wheels its torque is positive in traction. The",
        "slip velocity `w = r·omega - v` and the creep force are positive in traction. Flags",
        "(`antislip_active`, `oscillation_detected`) are 0 or 1.",
        "",
        "Units are SI. The column *in files* gives the unit as NetCDF, CSV and MATLAB exports carry it, in",
        "the form of the CF conventions that UDUNITS-2 parses (`N m`, `rad s-1`, `1` for dimensionless), and",
        "pint with a CF-aware registry (`cf_xarray.units`; plain pint reads `s-1` as `s - 1`); terminals",
        "and figures show the readable form of the column *unit*.",
        "",
        "## Time coordinates",
        "",
        "| name | unit | in files | description |",
        "|---|---|---|---|",
    ]
    lines += [f"| `{n}` | {i.unit} | `{i.cf_unit}` | {i.description} |" for n, i in COORDINATES.items()]
    for group, entries in _GROUPS.items():
        lines += ["", f"## {group}", "", "| name | unit | in files | description |", "|---|---|---|---|"]
        lines += [f"| `{n}` | {i.unit} | `{i.cf_unit}` | {i.description} |" for n, i in entries.items()]
    lines += [
        "",
        "## Name patterns",
        "",
        "A name `<prefix><component>` names a channel of one mass, spring or wheel, e.g. `omega_G2`,",
        "`torque_k_mesh`, `slip_W1`. Fixed names above take precedence; the longest matching prefix wins.",
        "",
        "A locomotive run records every channel of each drive once per axle, with the axle number",
        "(1 leading) appended: `M_e_1`, `i_1q_3`, `torque_k_A_2`, `slip_W1_4`, `omega_R_1`. The vehicle's",
        "channels (`v`, `x`, `E_trac`, `E_res`, `E_kin_vehicle`) keep their names. (So a mass, spring or",
        "wheel name of a parameter set should not itself end in `_1` … `_8`.)",
        "",
        "| pattern | component | unit | in files | description |",
        "|---|---|---|---|---|",
    ]
    for p in sorted(PATTERNS, key=lambda p: p.prefix.lower()):
        text = p.template.format(f"<{p.component}>")
        lines.append(f"| `{p.prefix}<{p.component}>` | {p.component} | {p.unit} | `{cf_unit(p.unit)}` | {text} |")
    return "\n".join(lines) + "\n"
