"""Exponential integrator of the averaged inverter: the chain exactly, the contact linearised, the rest RK4.

The mechanical part of the state, ``z = y[4 : 4 + 2n + 1] = (phi_1..phi_n, omega_1..omega_n, v)``, obeys

    z' = L z + B N(y, t)

- ``L`` holds the chain's springs and dampers (linear, so exact) and, per wheel, a linear creep damper
  ``c_i (r omega_Wi - v)`` with ``c_i = dF/dw`` of the Polach curve at the last *refresh*;
- ``N`` is what remains, and it acts on four rows only: the rotor speed (motor torque), the two wheel
  speeds (creep force minus its linearisation) and the vehicle speed (the same, running resistance and
  gradient). ``B`` holds the four unit columns.

A step is the ETDRK4 scheme of Cox and Matthews (2002): the ``phi``-functions of ``h L`` weight the stage
values of ``N``, so the kHz chain modes (up to 2.2 kHz) and the stiff creep contact at low speed
(``r² c / J`` up to 7e4 1/s) cost nothing in stability, and the step is one control sample. The other
states (fluxes, position, energy integrals) see ``L = 0``, for which ETDRK4 *is* classical RK4, with the
same stage times, so the machine is integrated exactly as by :func:`raildrive.simulation.kernel.rk4_step`.

The operators are refreshed (two matrix exponentials of augmented matrices, Al-Mohy and Higham's
construction of the ``phi``-functions) when the step changes or when a wheel's creep slope has moved
so far from the one in ``L`` that the explicit remainder would be stiff: ETDRK4 is stable on
``y' = -a y + (a - b) y`` for any ``a h`` as long as ``0 < b / a < 2`` (docs/theory/simulation.md),
and the refresh keeps ``b / a`` within 0.6 … 1.4 whenever ``|a - b| h > 0.3``.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from numba import njit

from ..models.motor import PP
from .layout import MODE_VEHICLE, P_IROT, P_MODE
from .plant import derivatives

# Padé [13/13] coefficients and the norm bound of the scaling-and-squaring algorithm (Higham 2005)
_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
           129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
           40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_THETA13 = 5.371920351148152

_INV_FACT = np.array([1.0 / math.factorial(k) for k in range(24)])

#: refresh the operators when a wheel's residual creep stiffness |c - c_lin| r² h / J exceeds this ...
REFRESH_ABS = 0.3
#: ... and this fraction of the linearised one
REFRESH_REL = 0.4


@njit(cache=True, nogil=True)
def expm(A):
    """Matrix exponential by scaling and squaring with the [13/13] Padé approximant (Higham 2005)."""
    n = A.shape[0]
    norm = 0.0
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += abs(A[i, j])
        if s > norm:
            norm = s
    sq = 0
    if norm > _THETA13:
        sq = math.ceil(math.log2(norm / _THETA13))
    X = A * (0.5 ** sq)
    eye = np.eye(n)
    X2 = X @ X
    X4 = X2 @ X2
    X6 = X4 @ X2
    b = _PADE13
    U = X @ (X6 @ (b[13] * X6 + b[11] * X4 + b[9] * X2) + b[7] * X6 + b[5] * X4 + b[3] * X2 + b[1] * eye)
    V = X6 @ (b[12] * X6 + b[10] * X4 + b[8] * X2) + b[6] * X6 + b[4] * X4 + b[2] * X2 + b[0] * eye
    R = np.ascontiguousarray(np.linalg.solve(V - U, V + U))
    for _ in range(sq):
        R = R @ R
    return R


@njit(cache=True, nogil=True)
def chain_operator(n, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c, L0):
    """The chain's part of ``L`` (size ``2n+1``): ``phi' = omega``, ``omega' = -J⁻¹ (K phi + C omega)``."""
    L0[:, :] = 0.0
    for j in range(n):
        L0[j, n + j] = 1.0
    for r in range(sp_a.shape[0]):
        a = sp_a[r]
        b = sp_b[r]
        ba = sp_ba[r]
        bb = sp_bb[r]
        k = sp_k[r]
        c = sp_c[r]
        # spring torque k (ba phi_a + bb phi_b) + c (ba omega_a + bb omega_b) acts with -ba on a, -bb on b
        L0[n + a, a] -= Jinv[a] * ba * k * ba
        L0[n + a, b] -= Jinv[a] * ba * k * bb
        L0[n + a, n + a] -= Jinv[a] * ba * c * ba
        L0[n + a, n + b] -= Jinv[a] * ba * c * bb
        L0[n + b, a] -= Jinv[b] * bb * k * ba
        L0[n + b, b] -= Jinv[b] * bb * k * bb
        L0[n + b, n + a] -= Jinv[b] * bb * c * ba
        L0[n + b, n + b] -= Jinv[b] * bb * c * bb


@njit(cache=True, nogil=True)
def add_creep(L0, L, n, c_lin, wheel_idx, r_w, Jinv, m_total, vehicle):
    """``L = L0`` plus the linear creep dampers ``F_i = c_i (r omega_Wi - v)`` (N, with ``c_i`` in N·s/m)."""
    L[:, :] = L0
    iv = 2 * n
    for i in range(2):
        wi = wheel_idx[i]
        c = c_lin[i]
        L[n + wi, n + wi] -= Jinv[wi] * r_w * r_w * c
        L[n + wi, iv] += Jinv[wi] * r_w * c
        if vehicle:
            L[iv, n + wi] += r_w * c / m_total
            L[iv, iv] -= c / m_total


@njit(cache=True, nogil=True)
def etd_operators(L, h, rows, scale, E, E2, Q, P1, P2, P3):
    """ETDRK4 operators of ``L`` for the step ``h``.

    ``E = exp(hL)``, ``E2 = exp(hL/2)``, ``Q = (h/2) phi_1(hL/2) B``, and the weights of the final stage
    ``P1 = h (phi_1 - 3 phi_2 + 4 phi_3)(hL) B``, ``P2 = 2h (phi_2 - 2 phi_3)(hL) B``,
    ``P3 = h (4 phi_3 - phi_2)(hL) B``, with ``B`` the unit columns ``rows``; all are written transposed
    (``E[j, i]`` holds the entry of row ``i``, column ``j``; ``Q`` and ``P*`` have shape ``(p, m)``).
    The ``phi_k(hL) hB`` come from the exponential of
    ``[[hL, hB, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]``. ``scale``
    balances the state (angles times a chain frequency) so that the norm, and the squarings, stay small.
    """
    m = L.shape[0]
    p = rows.shape[0]
    W = np.zeros((m + 3 * p, m + 3 * p))
    W2 = np.zeros((m + p, m + p))
    for i in range(m):
        for j in range(m):
            W[i, j] = h * scale[i] * L[i, j] / scale[j]
            W2[i, j] = 0.5 * W[i, j]
    for c in range(p):
        W[rows[c], m + c] = h * scale[rows[c]]
        W[m + c, m + p + c] = 1.0
        W[m + p + c, m + 2 * p + c] = 1.0
        W2[rows[c], m + c] = 0.5 * h * scale[rows[c]]
    X = expm(W)
    X2 = expm(W2)
    # stored transposed (column j of E is row j of the array), so that the step's products run over
    # contiguous memory with independent sums, which the compiler vectorises without reassociating
    for i in range(m):
        for j in range(m):
            E[j, i] = X[i, j] * scale[j] / scale[i]
            E2[j, i] = X2[i, j] * scale[j] / scale[i]
        for c in range(p):
            f1 = X[i, m + c] / scale[i]
            f2 = X[i, m + p + c] / scale[i]
            f3 = X[i, m + 2 * p + c] / scale[i]
            P1[c, i] = f1 - 3.0 * f2 + 4.0 * f3
            P2[c, i] = 2.0 * f2 - 4.0 * f3
            P3[c, i] = 4.0 * f3 - f2
            Q[c, i] = X2[i, m + c] / scale[i]


@njit(cache=True, nogil=True)
def balance_scale(L0, n, scale):
    """State scaling: angles times the square root of the chain's largest stiffness-to-inertia entry."""
    big = 0.0
    for i in range(n):
        for j in range(n):
            big = max(big, abs(L0[n + i, j]))
    w = math.sqrt(big) if big > 0.0 else 1.0
    for j in range(L0.shape[0]):
        scale[j] = w if j < n else 1.0


@njit(cache=True, nogil=True, inline="always")
def phi_functions(z):
    """``(exp(z), phi_1(z), phi_2(z), phi_3(z))`` of a complex scalar; Taylor series for ``|z| < 1``.

    ``phi_k(z) = sum_j z^j / (j + k)!``; the closed forms (``phi_1 = (e^z - 1)/z`` ...) lose digits to
    cancellation at small ``|z|``, the series (21 terms, remainder below 1e-22 at ``|z| = 1``) does not.
    """
    if abs(z) >= 1.0:
        e = cmath.exp(z)
        p1 = (e - 1.0) / z
        p2 = (p1 - 1.0) / z
        p3 = (p2 - 0.5) / z
        return e, p1, p2, p3
    # phi_3 = sum_j z^j / (j+3)! by Horner, then phi_2 = 1/2 + z phi_3, phi_1 = 1 + z phi_2, e = 1 + z phi_1
    p3 = _INV_FACT[23] + 0.0j
    for j in range(19, -1, -1):
        p3 = p3 * z + _INV_FACT[j + 3]
    p2 = 0.5 + z * p3
    p1 = 1.0 + z * p2
    e = 1.0 + z * p1
    return e, p1, p2, p3


@njit(cache=True, nogil=True)
def sparse_rows(L, rows, sparse):
    """Table of the rows of ``N`` for :func:`_residual`: per row ``[row, count, columns of L's non-zeros...]``."""
    for c in range(rows.shape[0]):
        sparse[c, 0] = rows[c]
        k = 0
        for j in range(L.shape[0]):
            if L[rows[c], j] != 0.0:
                sparse[c, 2 + k] = j
                k += 1
        sparse[c, 1] = k


@njit(cache=True, nogil=True, inline="always")
def _residual(L, y, f, sparse, out):
    """``N`` on the rows of ``sparse``: the full derivative minus the linear operator's part."""
    for c in range(sparse.shape[0]):
        i = sparse[c, 0]
        s = f[4 + i]
        for q in range(sparse[c, 1]):
            j = sparse[c, 2 + q]
            s -= L[i, j] * y[4 + j]
        out[c] = s


@njit(cache=True, nogil=True, inline="always")
def _matvec_t(ops, k, x, off, out):
    """``out = A x[off:]`` for ``A = ops[k]`` stored transposed (indexed in place: no view is made)."""
    m = out.shape[0]
    for i in range(m):
        out[i] = 0.0
    for j in range(m):
        xj = x[off + j]
        for i in range(m):
            out[i] += ops[k, j, i] * xj


@njit(cache=True, nogil=True, inline="always")
def _add_cols(weights, k, w, out):
    """``out += C w`` for ``C = weights[k]`` stored transposed (shape ``(p, m)``)."""
    for c in range(weights.shape[1]):
        wc = w[c]
        for i in range(out.shape[0]):
            out[i] += weights[k, c, i] * wc


@njit(cache=True, nogil=True, inline="always")
def etd_step(t, h, y, n, legs, pm, pv, pp, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c, wheel_idx, wheel_Q,
             cond, work, k1, k2, k3, k4, ytmp, L, sparse, ops, weights, zs, Ns):
    """One ETDRK4 step of length ``h`` in place on ``y``; ``k1`` holds the derivative at the start.

    ``ops = (E, E2)`` and ``weights = (Q, P1, P2, P3)`` as :func:`etd_operators` writes them, ``sparse``
    from :func:`sparse_rows`; ``zs`` (3, m) and ``Ns`` (4, p) are work space. (At most 30 arguments: numba
    inlines no function with more.)
    """
    za = zs[0]
    zb = zs[1]
    zc = zs[2]
    Nu = Ns[0]
    Na = Ns[1]
    Nb = Ns[2]
    Nc = Ns[3]
    N = y.shape[0]
    m = L.shape[0]
    p = sparse.shape[0]
    # the rotor flux turns at the electrical rotor speed, psi_2' = j w psi_2 + ...: that rotation (frozen at
    # the step's start) is the machine's linear part, so the slip frequency w_1 - w, a small difference of
    # large speeds, carries no phase error of the step
    w = pm[PP] * y[4 + n + int(pp[P_IROT])]
    e_h, f1, f2, f3 = phi_functions(1j * w * h)
    e_2, g1, _, _ = phi_functions(0.5j * w * h)
    q_2 = 0.5 * h * g1
    r1 = h * (f1 - 3.0 * f2 + 4.0 * f3)
    r2 = 2.0 * h * (f2 - 2.0 * f3)
    r3 = h * (4.0 * f3 - f2)
    jw = 1j * w
    derivatives(t, y, k1, n, legs, pm, pv, pp, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c, wheel_idx, wheel_Q,
                cond, work)
    _residual(L, y, k1, sparse, Nu)
    psi = y[2] + 1j * y[3]
    n_u = k1[2] + 1j * k1[3] - jw * psi
    _matvec_t(ops, 1, y, 4, zb)  # exp(hL/2) z, shared by stages a and b
    # stage a
    for j in range(N):
        ytmp[j] = y[j] + 0.5 * h * k1[j]
    for i in range(m):
        za[i] = zb[i]
    _add_cols(weights, 0, Nu, za)
    for i in range(m):
        ytmp[4 + i] = za[i]
    psi_a = e_2 * psi + q_2 * n_u
    ytmp[2] = psi_a.real
    ytmp[3] = psi_a.imag
    derivatives(t + 0.5 * h, ytmp, k2, n, legs, pm, pv, pp, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c,
                wheel_idx, wheel_Q, cond, work)
    _residual(L, ytmp, k2, sparse, Na)
    n_a = k2[2] + 1j * k2[3] - jw * psi_a
    # stage b
    for j in range(N):
        ytmp[j] = y[j] + 0.5 * h * k2[j]
    for i in range(m):
        zc[i] = zb[i]
    _add_cols(weights, 0, Na, zc)
    for i in range(m):
        ytmp[4 + i] = zc[i]
    psi_b = e_2 * psi + q_2 * n_a
    ytmp[2] = psi_b.real
    ytmp[3] = psi_b.imag
    derivatives(t + 0.5 * h, ytmp, k3, n, legs, pm, pv, pp, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c,
                wheel_idx, wheel_Q, cond, work)
    _residual(L, ytmp, k3, sparse, Nb)
    n_b = k3[2] + 1j * k3[3] - jw * psi_b
    # stage c
    for j in range(N):
        ytmp[j] = y[j] + h * k3[j]
    _matvec_t(ops, 1, za, 0, zc)
    for c in range(p):
        Nc[c] = 2.0 * Nb[c] - Nu[c]
    _add_cols(weights, 0, Nc, zc)
    for i in range(m):
        ytmp[4 + i] = zc[i]
    psi_c = e_2 * psi_a + q_2 * (2.0 * n_b - n_u)
    ytmp[2] = psi_c.real
    ytmp[3] = psi_c.imag
    derivatives(t + h, ytmp, k4, n, legs, pm, pv, pp, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c,
                wheel_idx, wheel_Q, cond, work)
    _residual(L, ytmp, k4, sparse, Nc)
    n_c = k4[2] + 1j * k4[3] - jw * psi_c
    psi_new = e_h * psi + r1 * n_u + r2 * (n_a + n_b) + r3 * n_c
    # final combination (the mechanical rows from the old state, before it is overwritten)
    _matvec_t(ops, 0, y, 4, zb)
    _add_cols(weights, 1, Nu, zb)
    for c in range(p):
        Na[c] += Nb[c]
    _add_cols(weights, 2, Na, zb)
    _add_cols(weights, 3, Nc, zb)
    for j in range(N):
        y[j] += h / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
    v_held = y[4 + 2 * n]
    for i in range(m):
        y[4 + i] = zb[i]
    if int(pp[P_MODE]) != MODE_VEHICLE:
        y[4 + 2 * n] = v_held  # the speed is held (exactly, not to the roundoff of the exponentials)
    y[2] = psi_new.real
    y[3] = psi_new.imag
