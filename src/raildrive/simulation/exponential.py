"""Operators of the exponential integrator of the averaged inverter (NumPy/SciPy, outside the compiled loop).

The mechanical part of the state, ``z = y[4 : 4 + 2n + 1] = (phi_1..phi_n, omega_1..omega_n, v)``, obeys

    z' = L z + B N(y, t)

- ``L`` holds the chain's springs and dampers (linear, so exact) and, per wheel, a linear creep damper
  ``c_i (r omega_Wi - v)`` with ``c_i = dF/dw`` of the Polach curve at the last *refresh*;
- ``N`` is what remains, and it acts on four rows only: the rotor speed (motor torque), the two wheel
  speeds (creep force minus its linearisation) and the vehicle speed (the same, running resistance and
  gradient). ``B`` holds the four unit columns.

The step itself (ETDRK4) is :func:`raildrive.simulation.integrators.plant_step`. The compiled kernel
checks at each control sample whether the operators still fit: the step length of the sample, and each
wheel's creep slope against the one in ``L``. ETDRK4 is stable on ``y' = -a y + (a - b) y`` for any
``a h`` as long as ``0 < b / a < 2`` (docs/theory/simulation.md), so the kernel asks for new operators
when a wheel's remainder ``|a - b| h`` exceeds :data:`REFRESH_ABS` and :data:`REFRESH_REL` of ``a h``
(keeping ``b / a`` within 0.6 … 1.4 whenever the remainder is stiff). It then returns, the caller
computes them here (:meth:`Operators.refresh`, two matrix exponentials, about 0.1 ms) and calls it again.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from . import layout as sl

#: the kernel asks for new operators when a wheel's residual creep stiffness |c - c_lin| r² h / J exceeds this ...
REFRESH_ABS = 0.3
#: ... and this fraction of the linearised one
REFRESH_REL = 0.4


def chain_operator(n: int, Jinv: np.ndarray, sp_a: np.ndarray, sp_b: np.ndarray, sp_ba: np.ndarray,
                   sp_bb: np.ndarray, sp_k: np.ndarray, sp_c: np.ndarray) -> np.ndarray:
    """The chain's part of ``L`` (size ``2n+1``) from the kernel's spring table.

    ``phi' = omega``; the torque ``k (b_a phi_a + b_b phi_b) + c (b_a omega_a + b_b omega_b)`` of each
    spring acts with ``-b_a`` on mass ``a`` and ``-b_b`` on mass ``b``: ``omega' = -J⁻¹ (K phi + C omega)``.
    """
    L0 = np.zeros((2 * n + 1, 2 * n + 1))
    L0[:n, n : 2 * n] = np.eye(n)
    for a, b, ba, bb, k, c in zip(sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c, strict=True):
        for row, br in ((a, ba), (b, bb)):
            L0[n + row, a] -= Jinv[row] * br * k * ba
            L0[n + row, b] -= Jinv[row] * br * k * bb
            L0[n + row, n + a] -= Jinv[row] * br * c * ba
            L0[n + row, n + b] -= Jinv[row] * br * c * bb
    return L0


def add_creep(L0: np.ndarray, n: int, c_lin: np.ndarray, wheel_idx: np.ndarray, r_w: float, Jinv: np.ndarray,
              m_total: float, vehicle: bool) -> np.ndarray:
    """``L0`` plus the linear creep dampers ``F_i = c_i (r omega_Wi - v)`` (``c_i`` in N·s/m)."""
    L = L0.copy()
    iv = 2 * n
    for wi, c in zip(wheel_idx, c_lin, strict=True):
        L[n + wi, n + wi] -= Jinv[wi] * r_w * r_w * c
        L[n + wi, iv] += Jinv[wi] * r_w * c
        if vehicle:
            L[iv, n + wi] += r_w * c / m_total
            L[iv, iv] -= c / m_total
    return L


def balance_scale(L0: np.ndarray, n: int) -> np.ndarray:
    """State scaling: angles times the square root of the chain's largest stiffness-to-inertia entry.

    It keeps the norm of ``h L`` near its spectral radius (``~10`` instead of ``~1e5`` with angles in rad
    and speeds in rad/s), so the exponential needs few squarings.
    """
    big = float(np.max(np.abs(L0[n : 2 * n, :n]))) if n else 0.0
    scale = np.ones(L0.shape[0])
    scale[:n] = np.sqrt(big) if big > 0.0 else 1.0
    return scale


def etd_operators(L: np.ndarray, h: float, rows: np.ndarray, scale: np.ndarray, ops: np.ndarray,
                  weights: np.ndarray) -> None:
    """ETDRK4 operators of ``L`` for the step ``h``, written transposed into ``ops`` and ``weights``.

    ``ops = (exp(hL), exp(hL/2))``; ``weights = ((h/2) phi_1(hL/2) B, h (phi_1 - 3 phi_2 + 4 phi_3)(hL) B,
    2h (phi_2 - 2 phi_3)(hL) B, h (4 phi_3 - phi_2)(hL) B, e^{hL/2} (h/2) phi_1(hL/2) B)``, with ``B`` the
    unit columns ``rows``.
    The ``phi_k(hL) hB`` are blocks of the exponential of
    ``[[hL, hB, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]`` (its top row is
    ``[e^{hL}, phi_1 hB, phi_2 hB, phi_3 hB]``), computed on the balanced state ``S z``. Transposed:
    ``ops[k, j, i]`` is the entry of row ``i``, column ``j``; ``weights[k]`` has shape ``(p, m)``, so the
    compiled step's products run over contiguous memory.
    """
    m = L.shape[0]
    p = rows.shape[0]
    Lt = scale[:, None] * L / scale[None, :]
    Bt = np.zeros((m, p))
    Bt[rows, np.arange(p)] = scale[rows]
    W = np.zeros((m + 3 * p, m + 3 * p))
    W[:m, :m] = h * Lt
    W[:m, m : m + p] = h * Bt
    W[m : m + p, m + p : m + 2 * p] = np.eye(p)
    W[m + p : m + 2 * p, m + 2 * p :] = np.eye(p)
    X = scipy.linalg.expm(W)
    W2 = np.zeros((m + p, m + p))
    W2[:m, :m] = 0.5 * h * Lt
    W2[:m, m:] = 0.5 * h * Bt
    X2 = scipy.linalg.expm(W2)
    unscale = 1.0 / scale
    E = unscale[:, None] * X[:m, :m] * scale[None, :]
    E2 = unscale[:, None] * X2[:m, :m] * scale[None, :]
    f1, f2, f3 = (unscale[:, None] * X[:m, m + q * p : m + (q + 1) * p] for q in range(3))
    ops[0] = E.T
    ops[1] = E2.T
    weights[0] = (unscale[:, None] * X2[:m, m:]).T
    weights[1] = (f1 - 3.0 * f2 + 4.0 * f3).T
    weights[2] = (2.0 * f2 - 4.0 * f3).T
    weights[3] = (4.0 * f3 - f2).T
    weights[4] = (E2 @ weights[0].T).T  # e^{hL/2} (h/2) phi_1(hL/2) B: stage c from e^{hL} z


class Operators:
    """The exponential integrator's operators of one run, as the kernel reads them.

    ``L`` (m, m), ``sparse`` (p, m + 2: per row of ``N`` its index and the columns of ``L``'s non-zeros),
    ``ops`` (2, m, m) and ``weights`` (5, p, m). For a run with the RK4 integrator they stay zero.
    """

    def __init__(self, n: int, Jinv: np.ndarray, sp_a: np.ndarray, sp_b: np.ndarray, sp_ba: np.ndarray,
                 sp_bb: np.ndarray, sp_k: np.ndarray, sp_c: np.ndarray, wheel_idx: np.ndarray, irot: int,
                 r_w: float, m_total: float, vehicle: bool):
        self.n = n
        self.L0 = chain_operator(n, Jinv, sp_a, sp_b, sp_ba, sp_bb, sp_k, sp_c)
        self.scale = balance_scale(self.L0, n)
        self.rows = np.array([n + irot, n + wheel_idx[0], n + wheel_idx[1], 2 * n], dtype=np.int64)
        self.Jinv, self.wheel_idx, self.r_w, self.m_total, self.vehicle = Jinv, wheel_idx, r_w, m_total, vehicle
        m, p = 2 * n + 1, self.rows.shape[0]
        self.L = np.zeros((m, m))
        self.sparse = np.zeros((p, m + 2), dtype=np.int64)
        self.ops = np.zeros((2, m, m))
        self.weights = np.zeros((5, p, m))

    def refresh(self, h: float, c_lin: np.ndarray) -> None:
        """Operators for the step ``h`` (s) and the creep dampers ``c_lin`` (N·s/m, per wheel)."""
        self.L[:] = add_creep(self.L0, self.n, c_lin, self.wheel_idx, self.r_w, self.Jinv, self.m_total,
                              self.vehicle)
        for c, row in enumerate(self.rows):
            cols = np.flatnonzero(self.L[row])
            self.sparse[c, 0] = row
            self.sparse[c, 1] = cols.size
            self.sparse[c, 2 : 2 + cols.size] = cols
        etd_operators(self.L, h, self.rows, self.scale, self.ops, self.weights)

    def serve(self, diag: np.ndarray) -> None:
        """Answer the kernel's request in ``diag`` (``D_NEED_OPS``): compute, and record what was computed."""
        h = float(diag[sl.D_H_REQ])
        c_lin = np.array([diag[sl.D_C_REQ1], diag[sl.D_C_REQ2]])
        self.refresh(h, c_lin)
        diag[sl.D_H_OPS] = h
        diag[sl.D_C_LIN1] = c_lin[0]
        diag[sl.D_C_LIN2] = c_lin[1]
        diag[sl.D_REFRESHES] += 1.0
        diag[sl.D_NEED_OPS] = 0.0
