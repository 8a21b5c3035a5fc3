"""Steady curving of a two-axle bogie (``analysis.curving``) and its attitude tables.

References: the pure rolling line ``y0 = b0 r0 kappa / lambda`` of free wheelsets (exact), the rigid-bogie
geometry ``psi_lead - psi_trail = 2 a_w / R``, ``psi_lead = (y_1 - y_2)/(2 a_w) + a_w / R`` (exact), a linear
steady-curving solution with Kalker's linear creep assembled independently here, and the published qualitative
effects of cant deficiency/excess and traction (railmeasurement.com, "Wheel/rail contact forces: effects of
curving and applied traction").
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from raildrive.analysis.curving import (
    P_AB,
    P_AW,
    P_B0,
    P_GAM,
    P_KPSI,
    P_KPSIS,
    P_KPY,
    P_LAM,
    P_R0,
    attitude_table,
    curving_model,
    solve_bogie,
)
from raildrive.models.creep_combined import CT_C11, pack_contact
from raildrive.models.curving import ATT_PSI, ATT_Y, attitude_at
from raildrive.models.kalker import kalker_coefficients


@pytest.fixture(scope="module")
def model(params):
    return curving_model(params)


def with_par(model, changes):
    par = model.par.copy()
    for key, val in changes.items():
        par[key] = val
    return dataclasses.replace(model, par=par)


def test_free_wheelsets_run_on_the_pure_rolling_line(model):
    free = with_par(model, {P_KPSI: 1e-3, P_KPSIS: 0.0, P_GAM: 0.0})
    for radius in (2000.0, 5000.0, 20000.0):
        y0 = free.par[P_B0] * free.par[P_R0] / (free.par[P_LAM] * radius)  # 1.6, 0.6, 0.16 mm: inside the play
        sol = solve_bogie(free, 1.0 / radius)
        assert sol.converged
        for w in range(2):
            assert sol.y[w] == pytest.approx(y0, abs=1e-9)
            assert abs(sol.psi[w]) < 1e-7  # what the smoothed flange spring's ~1 N of tail needs of C22 psi
            assert abs(sol.forces[w, 0]) < 1.0 and abs(sol.forces[w, 1]) < 1.0  # no creep force left (N)


def test_rigid_bogie_geometry(model):
    """A stiffer primary converges on the rigid bogie's geometry, the deviation falling as 1/stiffness."""
    a_w = model.par[P_AW]
    for radius in (300.0, 400.0, 600.0, 3000.0):
        dev = []
        for k in (1e10, 1e11):
            sol = solve_bogie(with_par(model, {P_KPSI: k, P_KPY: k}), 1.0 / radius, 0.3, 0.2)
            assert sol.converged
            dev.append((abs((sol.psi[0] - sol.psi[1]) / (2.0 * a_w / radius) - 1.0),
                        abs(sol.psi[0] - (sol.y[0] - sol.y[1]) / (2 * a_w) - a_w / radius)))
        assert dev[1][0] < 3e-5 and dev[1][1] < 2e-7  # psi_lead - psi_trail = 2 a_w / R; psi_lead from the y's
        assert dev[0][0] / dev[1][0] == pytest.approx(10.0, rel=0.05)  # the primary's compliance M / k


def linear_steady_curving(model, kappa, f):
    """Linear steady curving, assembled here from the equations with linear creep ``F = f s`` (N).

    Unknowns ``[y_b, psi_b, y_1, psi_1, y_2, psi_2]``; no cant deficiency, no spin, no flange contact, no
    traction (``s0 = 0``).
    """
    p = model.par
    b0, r0, lam = p[P_B0], p[P_R0], p[P_LAM]
    k_psi, k_py, k_s = p[P_KPSI], p[P_KPY], p[P_KPSIS]
    a_w, a_b = p[P_AW], p[P_AB]
    A = np.zeros((6, 6))
    rhs = np.zeros(6)
    for j, x in enumerate((a_w, -a_w)):
        iy, ip = 2 + 2 * j, 3 + 2 * j
        # lateral: 2 f psi_j - k_py (y_j - y_b - x psi_b - kappa x²/2) = 0
        A[iy, ip] += 2 * f
        A[iy, iy] += -k_py
        A[iy, 0] += k_py
        A[iy, 1] += k_py * x
        rhs[iy] -= k_py * kappa * x * x / 2
        # yaw: b0 f (-2 lam y_j / r0 + 2 b0 kappa) - k_psi (psi_j - psi_b - kappa x) = 0
        A[ip, iy] += -2 * b0 * f * lam / r0
        A[ip, ip] += -k_psi
        A[ip, 1] += k_psi
        rhs[ip] -= 2 * b0 * b0 * f * kappa + k_psi * kappa * x
        # frame lateral: sum k_py (y_j - y_b - x psi_b - kappa x²/2) = 0
        A[0, iy] += k_py
        A[0, 0] -= k_py
        A[0, 1] -= k_py * x
        rhs[0] += k_py * kappa * x * x / 2
        # frame yaw: sum [k_psi (psi_j - psi_b - kappa x) + x k_py (y_j - y_b - x psi_b - kappa x²/2)] + M_sec = 0
        A[1, ip] += k_psi
        A[1, 1] -= k_psi
        rhs[1] += k_psi * kappa * x
        A[1, iy] += x * k_py
        A[1, 0] -= x * k_py
        A[1, 1] -= x * x * k_py
        rhs[1] += x * k_py * kappa * x * x / 2
    A[1, 1] -= k_s
    rhs[1] -= k_s * a_b * kappa
    return np.linalg.solve(A, rhs)


def test_large_radius_agrees_with_linear_theory(params, model):
    c = params.contact
    # isotropic contact (c22 = c11) so that Polach's c_jj blend is exactly c11 in every direction
    c11 = c.kalker_c11
    iso = dataclasses.replace(model, ct=pack_contact(c.shear_modulus, c.semi_axis_a, c.semi_axis_b, c11, c11,
                                                     kalker_coefficients(c.semi_axis_a / c.semi_axis_b,
                                                                         c.poisson_ratio)[2]))
    iso = with_par(iso, {P_GAM: 0.0})
    k_a, k_s = iso.cond[0], iso.cond[1]
    f_lin = iso.ct[CT_C11] * (k_a + k_s) / 2
    for radius in (10000.0, 20000.0):
        sol = solve_bogie(iso, 1.0 / radius)
        ref = linear_steady_curving(iso, 1.0 / radius, f_lin)
        got = np.array([sol.y_frame, sol.psi_frame, sol.y[0], sol.psi[0], sol.y[1], sol.psi[1]])
        # creepages ~ b0/R ~ 1e-4: eps ~ 0.02, the nonlinear terms are (k_A eps)² ~ 4e-4 of the linear ones
        assert got == pytest.approx(ref, rel=1e-2, abs=1e-9)


def test_cant_deficiency_and_excess(model):
    """Cant deficiency moves the trailing wheelset out and lowers the leading angle of attack; excess the opposite."""
    base = solve_bogie(model, 1 / 400, 0.0)
    deficiency = solve_bogie(model, 1 / 400, 0.6)
    excess = solve_bogie(model, 1 / 400, -0.6)
    assert deficiency.y[1] > base.y[1] > excess.y[1]
    assert deficiency.psi[0] < base.psi[0] < excess.psi[0]


def test_traction_straightens_the_bogie(model):
    """Traction saturates the steering creep: the wheelsets line up with the frame (a more rigid bogie)."""
    def primary_yaw(sol):
        a_w = model.par[P_AW]
        return abs(sol.psi[0] - sol.psi_frame - a_w / 400) + abs(sol.psi[1] - sol.psi_frame + a_w / 400)
    yaws = [primary_yaw(solve_bogie(model, 1 / 400, 0.45, f)) for f in (0.0, 0.1, 0.2, 0.3)]
    assert all(b < a for a, b in itertools.pairwise(yaws))
    assert yaws[-1] < 0.5 * yaws[0]


def test_the_leading_wheelset_flanges_in_300_to_600_m(model):
    """Pure rolling line 5.2-10.4 mm for conicity 0.15, beyond what the stiff bogie lets the leading wheelset
    reach inside its 7 mm play: it runs at the flange with an angle of attack of a few mrad; the trailing one not."""
    for radius in (300.0, 400.0, 500.0, 600.0):
        sol = solve_bogie(model, 1 / radius)
        # the smoothed flange spring still pushes a few N (k_f e² / (4 gap)) at 1.7 mm from contact
        assert sol.forces[0, 4] > 10e3 and sol.forces[1, 4] == pytest.approx(0.0, abs=10.0)
        assert sol.y[0] > 0.007 > sol.y[1] > 0.0
        assert 0.5 * model.par[P_AW] / radius < sol.psi[0] < 2.5 * model.par[P_AW] / radius
        assert abs(sol.psi[1]) < 1e-3


def test_attitude_table_interpolates_the_solutions(params, model):
    table = attitude_table(params)
    assert not np.isnan(table.table).any()
    out = np.empty(4)
    for radius, a_q, f in ((400.0, 0.45, 0.26), (350.0, 0.3, 0.12), (520.0, 0.7, 0.3), (2500.0, -0.3, 0.05)):
        for axle in range(4):
            sol = solve_bogie(model, 1 / radius, a_q, f, 1 + axle // 2)
            attitude_at(1 / radius, a_q, f, axle, table.head, table.table, out)
            # trilinear on a grid of 1.1e-4 1/m, 0.2 m/s², 0.05: measured 0.06 mm and 0.02 mrad
            assert out[ATT_Y] == pytest.approx(sol.y[axle % 2], abs=1.5e-4)
            assert out[ATT_PSI] == pytest.approx(sol.psi[axle % 2], abs=5e-5)
    # straight track: no attitude without lateral acceleration
    attitude_at(0.0, 0.0, 0.2, 0, table.head, table.table, out)
    assert abs(out[ATT_Y]) < 1e-9 and abs(out[ATT_PSI]) < 1e-9
