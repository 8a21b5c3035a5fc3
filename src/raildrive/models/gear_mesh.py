"""The gear mesh's excitations in the time domain: transmission error, mesh-stiffness variation, backlash.

The mesh is the chain's spring between the pinion (motor side) and the gear wheel (wheelset side),
stiffness ``k`` and damping ``c`` on its own side, twist ``delta = b_a phi_a + b_b phi_b``
(:mod:`raildrive.models.drivetrain`). With the pinion's own angle ``theta`` (physical coordinates), the
mesh torque on the spring's side is

    u     = delta - s e(theta),           e(theta) = sum_k e_k cos(k z1 theta + phi_k)
    u'    = delta' - s e'(theta) theta'
    k(θ)  = k (1 + (Δk/2) cos(z1 theta))
    T     = k(θ) u + c u'                 if u >= 0          (drive flank)
          = 0                             if -j < u < 0      (free play)
          = k(θ) (u + j) + c u'           if u <= -j         (back flank)

``e`` is the static transmission error along the line of action (m) and ``s`` turns it into an angle
on the spring's side: ``1 / r_b1`` on the motor side, ``1 / (i r_b1)`` on the wheelset side; ``j`` is the
free play on the spring's side (rad). With ``e = 0``, ``Δk = 0``, ``j = 0`` this is the linear spring
``k delta + c delta'`` (the kernel then does not call this module: off costs nothing).
The damper acts only in contact; its dissipated power ``c u'²`` is returned for the energy integral.
Equations and evidence: docs/theory/gear_mesh.md.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import loop_njit

#: most transmission-error harmonics the kernel carries (k = 1..3 matter for traction gears)
N_TE = 3
# packed per-drive row (:func:`pack_gear_mesh`)
(
    GM_ON,  # 1: an excitation is on (else the kernel keeps the linear spring)
    GM_Z1,  # pinion teeth z1
    GM_SCALE,  # s: transmission error (m) -> twist on the spring's side (rad/m)
    GM_VAR,  # Δk: peak-to-peak stiffness variation relative to the mean (-)
    GM_PLAY,  # j: free play on the spring's side (rad)
    GM_PINION_B,  # 1: the pinion is the spring's second mass (b), 0: its first (a)
    GM_E0,  # e_1..e_N_TE amplitudes (m)
) = range(7)
GM_P0 = GM_E0 + N_TE  # phases phi_1..phi_N_TE (rad)
N_GM = GM_P0 + N_TE


def pack_gear_mesh(chain) -> np.ndarray:
    """The packed row of a drive's gear-mesh excitations (zeros: off).

    Parameters
    ----------
    chain : raildrive.parameters.drivetrain.Drivetrain

    Returns
    -------
    ndarray, shape (N_GM,)
    """
    out = np.zeros(N_GM)
    gm = chain.gear_mesh
    if gm is None or not gm.active:
        return out
    if len(gm.transmission_error) > N_TE:
        raise ValueError(f"gear_mesh.transmission_error: at most {N_TE} harmonics")
    spring = chain.springs[gm.spring]
    side = chain.spring_side(spring)
    pinion_b = chain.masses[spring.between[1]].side == "motor"
    to_side = 1.0 if side == "motor" else 1.0 / chain.gear_ratio
    out[GM_ON] = 1.0
    out[GM_Z1] = gm.teeth_pinion
    out[GM_SCALE] = to_side / gm.base_radius_pinion
    out[GM_VAR] = gm.stiffness_variation
    out[GM_PLAY] = gm.backlash * to_side
    out[GM_PINION_B] = 1.0 if pinion_b else 0.0
    for k, e in enumerate(gm.transmission_error):
        out[GM_E0 + k] = e
    for k, ph in enumerate(gm.transmission_error_phase):
        out[GM_P0 + k] = ph
    return out


@loop_njit(inline="always")
def mesh_torque(delta, delta_dot, theta, theta_dot, k, c, pd, d, g0):
    """Mesh torque on the spring's side and the damper's power, ``(T, c u'²)``.

    Parameters
    ----------
    delta, delta_dot : float
        Twist of the mesh spring and its rate on the spring's side (rad, rad/s).
    theta, theta_dot : float
        The pinion's own angle and speed (rad, rad/s).
    k, c : float
        Mean stiffness (N·m/rad) and damping (N·m·s/rad) on the spring's side.
    pd : ndarray, shape (D, n)
        Packed per-drive floats holding the row of :func:`pack_gear_mesh` at ``pd[d, g0:]``.
    d, g0 : int
        The drive and the row's first column.
    """
    z1 = pd[d, g0 + GM_Z1]
    s = pd[d, g0 + GM_SCALE]
    e = 0.0
    de = 0.0
    for q in range(N_TE):
        a = pd[d, g0 + GM_E0 + q]
        if a != 0.0:
            w = (q + 1) * z1
            arg = w * theta + pd[d, g0 + GM_P0 + q]
            e += a * math.cos(arg)
            de -= a * w * math.sin(arg)
    u = delta - s * e
    u_dot = delta_dot - s * de * theta_dot
    var = pd[d, g0 + GM_VAR]
    kk = k * (1.0 + 0.5 * var * math.cos(z1 * theta)) if var != 0.0 else k
    play = pd[d, g0 + GM_PLAY]
    if u >= 0.0:
        return kk * u + c * u_dot, c * u_dot * u_dot
    if u > -play:
        return 0.0, 0.0
    return kk * (u + play) + c * u_dot, c * u_dot * u_dot


def transmission_error(gm, theta: np.ndarray) -> np.ndarray:
    """Static transmission error ``e(theta)`` (m) of a :class:`~raildrive.parameters.drivetrain.GearMesh`."""
    theta = np.asarray(theta, dtype=float)
    e = np.zeros_like(theta)
    phases = list(gm.transmission_error_phase) + [0.0] * len(gm.transmission_error)
    for q, a in enumerate(gm.transmission_error):
        e += a * np.cos((q + 1) * gm.teeth_pinion * theta + phases[q])
    return e


@loop_njit(inline="always")
def mesh_potential(delta, theta, k, pd, d, g0):
    """Strain energy of the mesh (J): ``k(θ) u_c² / 2`` with the contact deflection ``u_c`` (``u`` on the drive
    flank, 0 in the free play, ``u + j`` on the back flank). With a transmission error or a stiffness variation
    the mesh also exchanges work with the excitation, which no energy integral holds (docs/theory/gear_mesh.md).
    """
    z1 = pd[d, g0 + GM_Z1]
    e = 0.0
    for q in range(N_TE):
        a = pd[d, g0 + GM_E0 + q]
        if a != 0.0:
            e += a * math.cos((q + 1) * z1 * theta + pd[d, g0 + GM_P0 + q])
    u = delta - pd[d, g0 + GM_SCALE] * e
    var = pd[d, g0 + GM_VAR]
    kk = k * (1.0 + 0.5 * var * math.cos(z1 * theta)) if var != 0.0 else k
    play = pd[d, g0 + GM_PLAY]
    if u >= 0.0:
        return 0.5 * kk * u * u
    if u > -play:
        return 0.0
    return 0.5 * kk * (u + play) * (u + play)


# -- parameters with evidence (off-line) ------------------------------------------------------------


def iso6336_single_stiffness(z1: int, z2: int, helix_angle: float, C_M: float = 0.8, C_R: float = 1.0,
                             C_B: float = 1.0, load_per_width: float | None = None) -> float:
    """Single-pair tooth stiffness ``c'`` (N/(mm·µm)) of ISO 6336-1:2019 method B, unshifted teeth (x = 0).

    ``z_n = z / cos³ beta``, ``q' = 0.04723 + 0.15551/z_n1 + 0.25791/z_n2``, ``c'_th = 1/q'``,
    ``c' = c'_th C_M C_R C_B cos beta``, times ``(F_t K_A / b / 100)^0.25`` if the load per width
    ``load_per_width`` (N/mm) is below 100 N/mm.
    """
    cb3 = math.cos(helix_angle) ** 3
    zn1, zn2 = z1 / cb3, z2 / cb3
    q = 0.04723 + 0.15551 / zn1 + 0.25791 / zn2
    c = (1.0 / q) * C_M * C_R * C_B * math.cos(helix_angle)
    if load_per_width is not None and load_per_width < 100.0:
        c *= (load_per_width / 100.0) ** 0.25
    return c


def iso6336_mesh_stiffness(c_single: float, contact_ratio: float) -> float:
    """Mean mesh stiffness ``c_gamma_alpha = c' (0.75 eps_alpha + 0.25)`` (N/(mm·µm)), ISO 6336-1 method B."""
    return c_single * (0.75 * contact_ratio + 0.25)


def torsional_mesh_stiffness(c_gamma: float, face_width: float, base_radius: float) -> float:
    """Torsional mesh stiffness at the pinion ``k_t = c_gamma b r_b1²`` (N·m/rad), ``c_gamma`` in N/(mm·µm),
    ``b`` and ``r_b1`` in m (1 N/(mm·µm) = 1e9 N/m²)."""
    return c_gamma * 1e9 * face_width * base_radius**2


def contact_line_variation(eps_alpha: float, eps_beta: float) -> float:
    """Peak-to-peak variation of the total contact-line length over a mesh cycle relative to its mean,
    ``[min(f_a, f_b) - max(0, f_a + f_b - 1)] / (eps_alpha eps_beta)`` with the fractional parts ``f_a``,
    ``f_b`` of the transverse and overlap contact ratios; ``1/eps_alpha`` for spur gears (eps_beta = 0)."""
    f_a = eps_alpha - math.floor(eps_alpha)
    if eps_beta <= 0.0:  # spur: one tooth pair more or less, b out of eps_alpha b
        return 1.0 / eps_alpha if f_a > 0.0 else 0.0
    f_b = eps_beta - math.floor(eps_beta)
    return (min(f_a, f_b) - max(0.0, f_a + f_b - 1.0)) / (eps_alpha * eps_beta)
