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
