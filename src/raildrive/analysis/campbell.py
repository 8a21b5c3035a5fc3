"""Campbell diagram: excitation lines over speed against the chain's eigenfrequencies.

Two sorts of lines, one diagram:

- the inverter's lines ``|m f_PWM + n f1|`` (:class:`ExcitationLine`). They are linear in the supply
  (fundamental) frequency ``f1``, and ``f1`` is affine in the vehicle speed as long as the slip frequency
  is constant (constant torque, rated flux). Crossings are therefore solved in closed form there, and with
  ``brentq`` where the slip varies with speed (power limit, field weakening);
- *line families*: plain functions ``family(params, v) -> list[LineCurve]`` of the speed grid ``v`` (m/s)
  (:data:`LineFamily`), each curve with a label, a kind and its frequency on the grid (NaN where the line
  does not exist). Their crossings are found as sign changes on the grid and refined with ``brentq`` on the
  family evaluated at single speeds; a sign change across which the line jumps (its value at the refined
  root is not the eigenfrequency) is a step of the line, not a crossing. :func:`mesh_lines` (the gear
  mesh) is one; :data:`FAMILIES` lists those the diagram draws by default.

The eigenfrequencies are those of the free–free chain (:func:`raildrive.analysis.modal.modal_analysis`);
they do not depend on speed. The linearised contact only adds damping at the wheels, so the undamped
eigenfrequencies of the diagram would not change with it.

Kinds (JSON ``lines[].kind``)
    ``"pwm-current"``: the study's Eq. (18)/(19), sidebands of the phase voltage/current,
    ``k f_PWM ± 2l f1`` (k odd), ``m f_PWM ± (2n+1) f1`` (m even).
    ``"pwm-torque"``: the lines of the electromagnetic torque of a three-phase machine
    (docs/theory/campbell.md), ``m f_PWM ± 3(2j+1) f1`` (m odd), ``m f_PWM ± 6j f1`` (m even, j = 0 included).
    ``"harmonic"``: multiples ``n f1`` (e.g. 3f1, 6f1 as in the study's Figure 11).
    ``"mesh"``: the tooth-mesh frequency and its harmonics ``k z1 f_pinion`` (:func:`mesh_lines`).
    ``"dc-link"``, ``"sensor"``: kinds of further families (DC-link ripple, sensor errors).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from scipy.optimize import brentq

from ..errors import InputError
from ..parameters.drive import DriveParams
from .modal import modal_analysis

#: kinds of the inverter's closed-form lines (:func:`excitation_lines`)
PWM_KINDS = ("pwm-torque", "pwm-current", "harmonic")
#: every kind a line may have (JSON ``lines[].kind``)
KINDS = ("pwm-torque", "pwm-current", "harmonic", "mesh", "dc-link", "sensor")
#: the study's speed range (its acceleration ends at 86 km/h); the default range is the vehicle's ``max_speed``
STUDY_SPEED_MAX = 86.0 / 3.6
#: largest step of the default speed grid (m/s): 0.5 km/h
SPEED_STEP = 0.5 / 3.6


def default_speed_points(speed_max: float) -> int:
    """Points of the default speed grid from 0 to ``speed_max`` (m/s): a step of at most 0.5 km/h."""
    return math.ceil(speed_max / SPEED_STEP - 1e-9) + 1


def _as_float_or_array(x: np.ndarray) -> Any:
    return float(x) if np.ndim(x) == 0 else x


def rotor_speed(params: DriveParams, v: Any) -> Any:
    """Rotor speed ``omega_R = i v / r`` (rad/s) at vehicle speed ``v`` (m/s), no wheel slip."""
    v = np.asarray(v, dtype=float)
    return _as_float_or_array(params.drivetrain.gear_ratio * v / params.vehicle.wheel_radius)


def operating_torque(params: DriveParams, v: Any) -> Any:
    """Default motor torque (N·m): ``torque_max``, limited to ``power_max / omega_R``."""
    omega_R = np.abs(np.asarray(rotor_speed(params, v), dtype=float))
    c = params.control
    return _as_float_or_array(np.minimum(c.torque_max, c.power_max / np.maximum(omega_R, 1e-300)))


def slip_frequency(params: DriveParams, v: Any, torque: Any = None) -> Any:
    """Slip frequency ``f_slip = omega_slip / 2 pi`` (Hz) of the rotor-flux-oriented machine.

    Parameters
    ----------
    params : DriveParams
        Motor (``R_2``, pole pairs) and control (``psi_2_rated``, ``base_speed``, limits).
    v : float or array_like
        Vehicle speed (m/s).
    torque : float or array_like, optional
        Motor torque (N·m); default :func:`operating_torque`.

    Returns
    -------
    float or ndarray
        Slip frequency (Hz), electrical.

    Notes
    -----
    In rotor-flux orientation (``psi_2d = psi_2``, ``psi_2q = 0``) the rotor voltage equation
    (study Eq. 3/4 in the synchronous frame) gives ``0 = R_2 i_2q + omega_slip psi_2``, and
    ``psi_2q = L_2 i_2q + L_h i_1q = 0`` gives ``i_2q = -(L_h/L_2) i_1q``. The torque (Eq. 9,
    amplitude-invariant) is ``T = (3/2) p (L_h/L_2) psi_2 i_1q = -(3/2) p psi_2 i_2q``, hence

        omega_slip = -R_2 i_2q / psi_2 = (2/3) R_2 T / (p psi_2²).

    The rotor flux is ``psi_2_rated`` up to ``base_speed`` and ``psi_2_rated * base_speed /
    omega_R`` above it (field weakening).
    """
    omega_R = np.abs(np.asarray(rotor_speed(params, v), dtype=float))
    T = np.asarray(operating_torque(params, v) if torque is None else torque, dtype=float)
    c = params.control
    psi_2 = c.psi_2_rated * np.minimum(1.0, c.base_speed / np.maximum(omega_R, 1e-300))
    omega_slip = (2.0 / 3.0) * params.motor.R_2 * T / (params.motor.pole_pairs * psi_2**2)
    return _as_float_or_array(omega_slip / (2.0 * math.pi))


def supply_frequency(params: DriveParams, v: Any, torque: Any = None) -> Any:
    """Supply (fundamental) frequency ``f1 = p omega_R / 2 pi + f_slip`` (Hz).

    Parameters
    ----------
    params : DriveParams
        The parameter set.
    v : float or array_like
        Vehicle speed (m/s); ``omega_R = i v / r`` (no wheel slip).
    torque : float or array_like, optional
        Motor torque (N·m); default ``control.torque_max`` limited to ``power_max / omega_R``.

    Returns
    -------
    float or ndarray
        f1 (Hz), of the shape of ``v`` (broadcast with ``torque``).

    See Also
    --------
    slip_frequency : the slip term, with its derivation.
    """
    omega_R = np.asarray(rotor_speed(params, v), dtype=float)
    f_rot = params.motor.pole_pairs * omega_R / (2.0 * math.pi)
    return _as_float_or_array(f_rot + np.asarray(slip_frequency(params, v, torque)))


@dataclass(frozen=True)
class ExcitationLine:
    """One excitation line ``f = |m f_PWM + n f1|``.

    Attributes
    ----------
    label : str
        e.g. ``"f_PWM+3f1"``, ``"2f_PWM-6f1"``, ``"2f_PWM"``, ``"3f1"``.
    kind : {"pwm-torque", "pwm-current", "harmonic"}
    carrier_multiple : int
        m (0 for a harmonic of f1).
    f1_multiple : int
        n, signed (0 for a pure carrier line).
    """

    label: str
    kind: str
    carrier_multiple: int
    f1_multiple: int

    def frequency(self, f1: Any, f_carrier: float) -> Any:
        """Line frequency (Hz) at supply frequency ``f1`` (Hz); negative values fold to positive."""
        return np.abs(self.carrier_multiple * f_carrier + self.f1_multiple * np.asarray(f1, dtype=float))

    def frequency_at(self, params: DriveParams, v: Any, torque: float | None = None) -> np.ndarray:
        """Line frequency (Hz) at vehicle speeds ``v`` (m/s), with f1 from :func:`supply_frequency`."""
        f1 = supply_frequency(params, np.atleast_1d(np.asarray(v, dtype=float)), torque)
        return np.asarray(self.frequency(f1, params.inverter.f_carrier), dtype=float)


class LineCurve(NamedTuple):
    """One line of a line family on a speed grid.

    Attributes
    ----------
    label : str
        e.g. ``"f_z"``, ``"2f_z"``, ``"6f1 (9P)"``; unique within its family.
    kind : str
        One of :data:`KINDS` (JSON ``lines[].kind``).
    frequency_hz : ndarray
        Line frequency (Hz) on the family's speed grid, same shape; NaN where the line does not exist.
    """

    label: str
    kind: str
    frequency_hz: np.ndarray


#: A line family: ``family(params, v) -> list[LineCurve]`` for the speed grid ``v`` (m/s, 1-D). It must
#: return the same labels in the same order for every grid (the diagram evaluates it at single speeds
#: to refine the crossings).
LineFamily = Callable[[DriveParams, np.ndarray], "list[LineCurve]"]


@dataclass(frozen=True)
class FamilyLine:
    """A line of a :data:`LineFamily` in a diagram: its label and kind, and the family to evaluate it.

    Attributes
    ----------
    label, kind : str
        As the family names them.
    family : LineFamily
        The function that produced the line (not compared).
    index : int
        Position of the line in the family's list.
    """

    label: str
    kind: str
    family: LineFamily = field(compare=False, repr=False)
    index: int = 0

    def frequency_at(self, params: DriveParams, v: Any, torque: float | None = None) -> np.ndarray:
        """Line frequency (Hz) at vehicle speeds ``v`` (m/s); ``torque`` is not used (families take none)."""
        curves = self.family(params, np.atleast_1d(np.asarray(v, dtype=float)))
        curve = curves[self.index] if self.index < len(curves) else None
        if curve is None or curve.label != self.label:
            curve = next((c for c in curves if c.label == self.label), None)
        if curve is None:
            raise InputError(f"line family {self.family!r} no longer returns the line '{self.label}'", key="lines")
        return np.asarray(curve.frequency_hz, dtype=float)


def pinion_frequency(params: DriveParams, v: Any) -> Any:
    """Rotation frequency of the pinion (= rotor) ``f_p = omega_R / 2 pi = i v / (2 pi r)`` (Hz), no wheel slip."""
    return _as_float_or_array(np.asarray(rotor_speed(params, v), dtype=float) / (2.0 * math.pi))


def mesh_lines(params: DriveParams, v: np.ndarray, orders: Sequence[int] = (1, 2, 3)) -> list[LineCurve]:
    """The gear-mesh family: ``k f_z = k z1 f_p`` (k = 1, 2, 3), kind ``"mesh"``.

    Parameters
    ----------
    params : DriveParams
        ``drivetrain.gear_mesh.teeth_pinion`` (z1), the gear ratio and the wheel radius.
    v : ndarray
        Vehicle speeds (m/s).
    orders : sequence of int
        Mesh harmonics k (>= 1).

    Returns
    -------
    list of LineCurve
        Labels ``f_z``, ``2f_z``, ``3f_z``. ``f_z = z1 f_p = z2 f_wheel`` is exact kinematics (no slip
        term), so these lines are straight lines through the origin. Empty if the set gives no teeth
        (``drivetrain.gear_mesh`` absent).
    """
    if params.drivetrain.gear_mesh is None:
        return []
    z1 = params.drivetrain.gear_mesh.teeth_pinion
    f_p = np.abs(np.asarray(pinion_frequency(params, np.asarray(v, dtype=float)), dtype=float))
    return [LineCurve("f_z" if k == 1 else f"{k}f_z", "mesh", k * z1 * f_p) for k in orders]


#: The families the diagram draws by default (their kinds are selected with ``lines``): the gear mesh, and
#: the electrical families of :mod:`raildrive.analysis.lines_electrical` where the set configures them (a
#: modulation schedule, a DC link or ripple, current sensors with offset or gain error), registered by
#: :func:`default_families`.
FAMILIES: dict[str, LineFamily] = {"mesh": mesh_lines}


def family_lines(params: DriveParams, family: LineFamily, v: np.ndarray) -> tuple[list[FamilyLine], np.ndarray]:
    """Evaluate a family on ``v``: its lines and their frequencies (shape (n_lines, len(v)))."""
    curves = family(params, v)
    lines, freqs = [], []
    for k, c in enumerate(curves):
        if c.kind not in KINDS:
            raise InputError(f"line '{c.label}' has an unknown kind '{c.kind}' (known: {', '.join(KINDS)})",
                             key="lines")
        f = np.asarray(c.frequency_hz, dtype=float)
        if f.shape != np.shape(v):
            raise InputError(f"line '{c.label}': frequency_hz has shape {f.shape}, the speed grid {np.shape(v)}",
                             key="lines")
        lines.append(FamilyLine(c.label, c.kind, family, k))
        freqs.append(f)
    return lines, (np.array(freqs) if freqs else np.zeros((0, len(v))))


def line_label(carrier_multiple: int, f1_multiple: int) -> str:
    """Label of a line: ``f_PWM``, ``2f_PWM``, ``+3f1``, ``-f1`` combined, e.g. ``2f_PWM-6f1``."""
    parts = ""
    if carrier_multiple:
        parts = "f_PWM" if carrier_multiple == 1 else f"{carrier_multiple}f_PWM"
    if f1_multiple:
        mag = abs(f1_multiple)
        term = "f1" if mag == 1 else f"{mag}f1"
        sign = "-" if f1_multiple < 0 else ("+" if parts else "")
        parts += sign + term
    return parts or "0"


def excitation_lines(
    kinds: Iterable[str] = PWM_KINDS,
    carrier_multiples: Sequence[int] = (1, 2, 3),
    torque_sidebands: int = 2,
    current_sidebands: int = 2,
    harmonics: Sequence[int] = (3, 6),
) -> list[ExcitationLine]:
    """A selection of excitation lines.

    Parameters
    ----------
    kinds : iterable of {"pwm-torque", "pwm-current", "harmonic"}
        Families to include.
    carrier_multiples : sequence of int
        Carrier multiples m (>= 1) for the torque and current lines.
    torque_sidebands : int
        Sideband orders per carrier multiple: m odd, ``3(2j+1)`` for j < torque_sidebands (3, 9, …);
        m even, ``6j`` for j < torque_sidebands (0, 6, …).
    current_sidebands : int
        m odd, ``2l`` for 1 <= l <= current_sidebands (2, 4, …); m even, ``2n+1`` for
        n < current_sidebands (1, 3, …).
    harmonics : sequence of int
        Multiples n of f1 (>= 1).

    Returns
    -------
    list of ExcitationLine
        Ordered by kind, carrier multiple, sideband order, minus before plus.
    """
    kinds = list(kinds)
    for k in kinds:
        if k not in PWM_KINDS:
            raise InputError(f"unknown line kind '{k}' (known: {', '.join(PWM_KINDS)})", key="lines")
    if any(int(m) < 1 for m in carrier_multiples) or any(int(n) < 1 for n in harmonics):
        raise InputError("carrier multiples and harmonic orders must be >= 1", key="lines")
    out: list[ExcitationLine] = []

    def add(kind: str, m: int, orders: Iterable[int]) -> None:
        for n in orders:
            for s in (-1, 1) if n else (1,):
                out.append(ExcitationLine(line_label(m, s * n), kind, m, s * n))

    for kind in kinds:
        if kind == "harmonic":
            out.extend(ExcitationLine(line_label(0, n), "harmonic", 0, int(n)) for n in harmonics)
            continue
        for m in carrier_multiples:
            m = int(m)
            if kind == "pwm-torque":
                orders = (
                    [3 * (2 * j + 1) for j in range(torque_sidebands)]
                    if m % 2
                    else [6 * j for j in range(torque_sidebands)]
                )
            else:
                orders = (
                    [2 * l for l in range(1, current_sidebands + 1)]
                    if m % 2
                    else [2 * n + 1 for n in range(current_sidebands)]
                )
            add(kind, m, orders)
    return out


@dataclass(frozen=True)
class Resonance:
    """A crossing of an excitation line with an eigenfrequency.

    Attributes
    ----------
    label : str
        Roman numeral in speed order (I, II, …).
    mode : int
        Mode number (2..N).
    frequency_hz : float
        The eigenfrequency, equal to the line frequency at the crossing (Hz).
    speed : float
        Vehicle speed of the crossing (m/s).
    f1_hz : float
        Supply frequency there (Hz).
    line : ExcitationLine or FamilyLine
    element : str
        Dominant element of the mode (largest strain-energy share).
    """

    label: str
    mode: int
    frequency_hz: float
    speed: float
    f1_hz: float
    line: ExcitationLine | FamilyLine
    element: str | None


@dataclass(frozen=True)
class LineApproach:
    """The closest approach of an excitation line to an eigenfrequency over a speed range.

    One record for both uses: a Campbell diagram's *near miss* (a line that comes within the margin of an
    eigenfrequency without crossing it, ``crosses`` False) and a stiffness design's *conflict* (any line
    within the margin, crossing or not).

    Attributes
    ----------
    mode : int
        Mode number (rigid rotation = 1).
    frequency_hz : float
        The eigenfrequency (Hz).
    line : ExcitationLine or FamilyLine
    closest_frequency_hz : float
        Line frequency at its closest approach (Hz); equal to ``frequency_hz`` where it crosses.
    speed : float
        Speed of the closest approach (m/s).
    relative_distance : float
        ``|f_line - f_e| / f_e`` there (-).
    element : str or None
        Dominant element of the mode (largest strain-energy share).
    crosses : bool
        Whether the line passes through the eigenfrequency within the speed range.
    """

    mode: int
    frequency_hz: float
    line: ExcitationLine | FamilyLine
    closest_frequency_hz: float
    speed: float
    relative_distance: float
    element: str | None
    crosses: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON form (speed in km/h at this edge)."""
        return {
            "mode": self.mode,
            "frequency_hz": self.frequency_hz,
            "line": self.line.label,
            "kind": self.line.kind,
            "closest_frequency_hz": self.closest_frequency_hz,
            "speed_kmh": self.speed * 3.6,
            "relative_distance": self.relative_distance,
            "element": self.element,
            "crosses": self.crosses,
        }


@dataclass(frozen=True)
class CampbellResult:
    """Eigenfrequencies, excitation lines over speed, crossings and near misses.

    Attributes
    ----------
    params_name : str
    speeds : ndarray
        Speed grid (m/s).
    f1_hz : ndarray
        Supply frequency on the grid (Hz).
    f_carrier : float
        Carrier frequency (Hz).
    mode_numbers : list of int
        Modes shown, 2..N.
    eigenfrequencies_hz : ndarray
        Their undamped eigenfrequencies (Hz).
    elements : list of str
        Dominant element of each shown mode.
    lines : tuple of ExcitationLine or FamilyLine
    line_frequencies_hz : ndarray, shape (n_lines, n_speeds)
        NaN where a family's line does not exist.
    resonances : tuple of Resonance
        In speed order.
    near_misses : tuple of LineApproach
        Lines within ``margin`` of an eigenfrequency that do not cross it (``crosses`` False).
    margin : float
        Relative margin of the near misses (-).
    """

    params_name: str
    speeds: np.ndarray
    f1_hz: np.ndarray
    f_carrier: float
    mode_numbers: list[int]
    eigenfrequencies_hz: np.ndarray
    elements: list[str | None]
    lines: tuple[ExcitationLine | FamilyLine, ...]
    line_frequencies_hz: np.ndarray
    resonances: tuple[Resonance, ...]
    near_misses: tuple[LineApproach, ...]
    margin: float

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of ``raildrive campbell --json`` (docs/architecture.md; speeds in km/h at this edge only)."""
        return {
            "params": self.params_name,
            "f_carrier_hz": self.f_carrier,
            "speeds_kmh": [float(v) * 3.6 for v in self.speeds],
            "f1_hz": [float(f) for f in self.f1_hz],
            "modes": list(self.mode_numbers),
            "eigenfrequencies_hz": [float(f) for f in self.eigenfrequencies_hz],
            "elements": list(self.elements),
            "lines": [
                {"label": ln.label, "kind": ln.kind,
                 "frequency_hz": [float(f) if math.isfinite(f) else None for f in fr]}
                for ln, fr in zip(self.lines, self.line_frequencies_hz)
            ],
            "resonances": [
                {
                    "label": r.label,
                    "mode": r.mode,
                    "frequency_hz": r.frequency_hz,
                    "speed_kmh": r.speed * 3.6,
                    "f1_hz": r.f1_hz,
                    "line": r.line.label,
                    "kind": r.line.kind,
                    "element": r.element,
                }
                for r in self.resonances
            ],
            "margin": self.margin,
            "near_misses": [n.to_dict() for n in self.near_misses],
        }

    def to_text(self) -> str:
        """A readable summary: eigenfrequencies, resonances, near misses."""
        v_max = float(self.speeds[-1]) * 3.6
        out = [
            f"Campbell diagram of '{self.params_name}': f_PWM = {self.f_carrier:g} Hz, "
            f"0–{v_max:.1f} km/h, f1 = {self.f1_hz[0]:.2f}–{self.f1_hz[-1]:.2f} Hz, {len(self.lines)} lines"
        ]
        out.append("")
        out.append(f"{'mode':>4} {'f [Hz]':>9}  dominant element")
        for n, f, e in zip(self.mode_numbers, self.eigenfrequencies_hz, self.elements):
            out.append(f"{n:4d} {f:9.2f}  {e}")
        out.append("")
        out.append(f"resonances ({len(self.resonances)})")
        out.append(f"{'':>5} {'km/h':>7} {'f [Hz]':>9} {'mode':>4} {'line':<14} {'kind':<11} element")
        for r in self.resonances:
            out.append(
                f"{r.label:>5} {r.speed * 3.6:7.2f} {r.frequency_hz:9.2f} {r.mode:4d} {r.line.label:<14} "
                f"{r.line.kind:<11} {r.element}"
            )
        out.append("")
        out.append(f"near misses within {self.margin:.1%} ({len(self.near_misses)})")
        for n in self.near_misses:
            out.append(
                f"      mode {n.mode} ({n.frequency_hz:.1f} Hz) and {n.line.label} ({n.line.kind}): "
                f"{n.closest_frequency_hz:.1f} Hz at {n.speed * 3.6:.1f} km/h, {n.relative_distance:.2%} away"
            )
        return "\n".join(out)


def roman(n: int) -> str:
    """Roman numeral of a positive integer."""
    table = [
        (1000, "M"),
        (900, "CM"),
        (500, "D"),
        (400, "CD"),
        (100, "C"),
        (90, "XC"),
        (50, "L"),
        (40, "XL"),
        (10, "X"),
        (9, "IX"),
        (5, "V"),
        (4, "IV"),
        (1, "I"),
    ]
    out = ""
    for value, sym in table:
        while n >= value:
            out += sym
            n -= value
    return out


def _affine_f1(params: DriveParams, speed_max: float, torque: float | None) -> tuple[float, float] | None:
    """``(slope, f_slip)`` with ``f1 = slope v + f_slip`` if the slip is constant on [0, speed_max]."""
    omega_max = float(rotor_speed(params, speed_max))
    c = params.control
    if omega_max > c.base_speed:
        return None
    if torque is None and c.torque_max * omega_max > c.power_max:
        return None
    slope = (
        params.motor.pole_pairs * params.drivetrain.gear_ratio / (2.0 * math.pi * params.vehicle.wheel_radius)
    )
    return slope, float(slip_frequency(params, 0.0, c.torque_max if torque is None else torque))


def _speeds_at_f1(
    params: DriveParams,
    target: float,
    speeds: np.ndarray,
    f1: np.ndarray,
    affine: tuple[float, float] | None,
    torque: float | None,
) -> list[float]:
    """All speeds in [speeds[0], speeds[-1]] at which the supply frequency equals ``target``."""
    if affine is not None:
        v = (target - affine[1]) / affine[0]
        tol = 1e-12 * max(1.0, float(speeds[-1]))
        if speeds[0] - tol <= v <= speeds[-1] + tol:
            return [min(max(v, float(speeds[0])), float(speeds[-1]))]
        return []
    g = f1 - target
    out: list[float] = []
    for j in range(len(speeds) - 1):
        if g[j] == 0.0:
            out.append(float(speeds[j]))
        elif g[j] * g[j + 1] < 0.0:
            out.append(
                brentq(
                    lambda v: float(supply_frequency(params, v, torque)) - target,
                    float(speeds[j]),
                    float(speeds[j + 1]),
                    xtol=1e-12,
                    rtol=1e-14,
                )
            )
    if g[-1] == 0.0:
        out.append(float(speeds[-1]))
    return out


def _select_lines(
    params: DriveParams,
    lines: Iterable[str] | Iterable[ExcitationLine | FamilyLine] | None,
    families: Sequence[LineFamily] | None,
    speeds: np.ndarray,
) -> tuple[list[ExcitationLine | FamilyLine], np.ndarray]:
    """The diagram's lines and their frequencies on ``speeds``.

    Kinds (strings): the closed-form inverter lines of those kinds and every line of the families (default
    :data:`FAMILIES`) of those kinds. Explicit lines: those, plus the lines of ``families`` if given.
    """
    if lines is None:
        lines = KINDS
    lines = list(lines)
    if lines and all(isinstance(x, str) for x in lines):
        kinds = [str(x) for x in lines]
        for k in kinds:
            if k not in KINDS:
                raise InputError(f"unknown line kind '{k}' (known: {', '.join(KINDS)})", key="lines")
        pwm = [k for k in kinds if k in PWM_KINDS]
        chosen: list[ExcitationLine | FamilyLine] = list(excitation_lines(kinds=pwm)) if pwm else []
        fams = list(default_families().values()) if families is None else list(families)
    elif all(isinstance(x, (ExcitationLine, FamilyLine)) for x in lines):
        kinds = None
        chosen = list(lines)  # type: ignore[arg-type]
        fams = [] if families is None else list(families)
    else:
        raise InputError("lines must be line kinds or ExcitationLine/FamilyLine objects", key="lines")
    freqs = [np.asarray(ln.frequency_at(params, speeds), dtype=float) for ln in chosen]
    for fam in fams:
        fl, ff = family_lines(params, fam, speeds)
        for ln, f in zip(fl, ff):
            if kinds is None or ln.kind in kinds:
                chosen.append(ln)
                freqs.append(f)
    return chosen, (np.array(freqs) if freqs else np.zeros((0, len(speeds))))


def family_crossings(
    params: DriveParams, line: FamilyLine, fr: np.ndarray, speeds: np.ndarray, fe: float
) -> list[float]:
    """Speeds at which a family's line equals ``fe``: sign changes on the grid, refined by ``brentq``.

    A sign change across which the line jumps (the refined point is not a root: the line steps over the
    eigenfrequency, e.g. at a change of pulse pattern) does not count; nor does a segment with a NaN end.
    """
    g = fr - fe
    out: list[float] = []

    def h(v: float) -> float:
        return float(line.frequency_at(params, v)[0]) - fe

    for j in range(len(speeds) - 1):
        a, b = g[j], g[j + 1]
        if not (math.isfinite(a) and math.isfinite(b)):
            continue
        if a == 0.0:
            out.append(float(speeds[j]))
        elif a * b < 0.0:
            v = brentq(h, float(speeds[j]), float(speeds[j + 1]), xtol=1e-12, rtol=1e-14)
            if abs(h(v)) <= 1e-6 * max(fe, 1.0):
                out.append(float(v))
    if len(g) and g[-1] == 0.0:
        out.append(float(speeds[-1]))
    return out


def campbell_diagram(
    params: DriveParams,
    speed_max: float | None = None,
    n_speeds: int | None = None,
    lines: Iterable[str] | Iterable[ExcitationLine | FamilyLine] | None = None,
    margin: float = 0.03,
    torque: float | None = None,
    families: Sequence[LineFamily] | None = None,
) -> CampbellResult:
    """Campbell diagram of the drive from standstill to ``speed_max``.

    Parameters
    ----------
    params : DriveParams
        The parameter set (chain, motor, control, inverter carrier, gear teeth, maximum speed).
    speed_max : float, optional
        Highest vehicle speed (m/s); default the vehicle's maximum speed ``vehicle.max_speed``.
    n_speeds : int, optional
        Points of the speed grid from 0 to ``speed_max`` for the line arrays (the crossings of the
        inverter's lines are solved exactly, those of families refined from the grid); default a step of
        at most 0.5 km/h (173 points to 86 km/h, 401 to 200 km/h).
    lines : iterable of str or of ExcitationLine/FamilyLine, optional
        Line kinds (:data:`KINDS`): the default orders of :func:`excitation_lines` for the inverter's
        kinds and the lines of those kinds of every family; or explicit lines. Default: every kind.
    margin : float
        Relative margin of the near misses (-).
    torque : float, optional
        Constant motor torque (N·m) for the slip; default ``torque_max`` limited by the power.
    families : sequence of LineFamily, optional
        Line families; default :data:`FAMILIES` when ``lines`` are kinds, none when they are explicit.

    Returns
    -------
    CampbellResult
    """
    if speed_max is None:
        speed_max = params.vehicle.max_speed
    if n_speeds is None:
        n_speeds = default_speed_points(speed_max)
    if not (math.isfinite(speed_max) and speed_max > 0.0):
        raise InputError(f"speed_max must be > 0, got {speed_max!r} m/s", key="speed_max")
    if int(n_speeds) < 2:
        raise InputError(f"n_speeds must be >= 2, got {n_speeds!r}", key="n_speeds")
    if not (math.isfinite(margin) and 0.0 <= margin < 1.0):
        raise InputError(f"margin must lie in [0, 1), got {margin!r}", key="margin")
    modal = modal_analysis(params)
    elastic = [j for j, f in enumerate(modal.frequency_hz) if f > 0.0]
    numbers = [j + 1 for j in elastic]
    f_e = modal.frequency_hz[elastic]
    dom = modal.dominant_element
    elements = [dom[j] for j in elastic]
    f_c = params.inverter.f_carrier

    speeds = np.linspace(0.0, speed_max, int(n_speeds))
    f1 = np.asarray(supply_frequency(params, speeds, torque), dtype=float)
    selected, freqs = _select_lines(params, lines, families, speeds)
    if torque is not None:  # the inverter's lines at the given torque (families take none)
        for li, ln in enumerate(selected):
            if isinstance(ln, ExcitationLine):
                freqs[li] = ln.frequency(f1, f_c)
    affine = _affine_f1(params, speed_max, torque)

    found: list[tuple[float, int, float, float, ExcitationLine | FamilyLine, str | None]] = []
    misses: list[LineApproach] = []
    for li, ln in enumerate(selected):
        for mi, fe in enumerate(f_e):
            hits: list[tuple[float, float]] = []
            if isinstance(ln, ExcitationLine):
                a, b = ln.carrier_multiple * f_c, ln.f1_multiple
                if b != 0:
                    for target_f in (fe, -fe):  # |a + b f1| = fe
                        f1_star = (target_f - a) / b
                        hits.extend(
                            (v, f1_star) for v in _speeds_at_f1(params, f1_star, speeds, f1, affine, torque)
                        )
            else:
                hits = [
                    (v, float(supply_frequency(params, v, torque)))
                    for v in family_crossings(params, ln, freqs[li], speeds, float(fe))
                ]
            for v, f1_star in hits:
                found.append((v, numbers[mi], float(fe), float(f1_star), ln, elements[mi]))
            if hits:
                continue
            rel = np.abs(freqs[li] - fe) / fe
            if not np.isfinite(rel).any():
                continue
            k = int(np.nanargmin(rel))
            if rel[k] <= margin:
                misses.append(
                    LineApproach(
                        numbers[mi],
                        float(fe),
                        ln,
                        float(freqs[li, k]),
                        float(speeds[k]),
                        float(rel[k]),
                        elements[mi],
                        crosses=False,
                    )
                )
    found.sort(key=lambda r: (r[0], r[2]))
    resonances = tuple(
        Resonance(roman(i + 1), mode, fe, v, f1s, ln, el)
        for i, (v, mode, fe, f1s, ln, el) in enumerate(found)
    )
    return CampbellResult(
        params_name=params.name,
        speeds=speeds,
        f1_hz=f1,
        f_carrier=f_c,
        mode_numbers=numbers,
        eigenfrequencies_hz=f_e,
        elements=elements,
        lines=tuple(selected),
        line_frequencies_hz=freqs,
        resonances=resonances,
        near_misses=tuple(misses),
        margin=float(margin),
    )


def default_families() -> dict[str, LineFamily]:
    """:data:`FAMILIES`, with the electrical families of :mod:`raildrive.analysis.lines_electrical` registered on
    first use (that module builds on this one, so it cannot be imported while this one loads)."""
    if "dc-link" not in FAMILIES:
        from .lines_electrical import dclink_lines, measured_sensor_lines, scheduled_pwm_lines

        FAMILIES.update({"pulse-patterns": scheduled_pwm_lines, "dc-link": dclink_lines,
                         "sensor": measured_sensor_lines})
    return FAMILIES
