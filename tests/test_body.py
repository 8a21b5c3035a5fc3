"""The locomotive body (side-view model) against independent references.

- Static wheel loads: the weight, and each axle's share from the lever rule of the geometry.
- Steady load transfer: the closed-form two-level statics (car body on two pivots, bogie on two axles), exact
  without the secondary's longitudinal shear, and with it once the shear's share of the bogie force (taken from
  the model) moves to the shear height; a second geometry for sign and size.
- Momentum of locomotive and train and the energy balance (suspension and track dissipation) of forced and free
  responses integrated with scipy (DOP853).
- The element table against the dense K, C; absolute positions along the track (a shift of 1000 km).
- Axle-load compensation; the named modes against the values of an independent 21-DOF check model.
"""

from __future__ import annotations

import json
import math
from itertools import pairwise

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import find_peaks

from cli_helpers import run_cli
from raildrive.analysis.vehicle import (
    axle_loads,
    body_modes,
    closed_form_transfer,
    compensated_transfer,
    compensation,
    load_transfer,
    max_tractive_effort,
    static_wheel_loads,
    total_mass,
    undamped_frequencies,
)
from raildrive.models.body import (
    GROUP_OF_KIND,
    IN_D_AERO,
    IN_ETA,
    IN_F_X,
    IN_G_X,
    IN_R_RAIL,
    IN_R_TRAIN,
    IN_T_H,
    body_model,
)
from raildrive.parameters import load_params, with_overrides
from raildrive.units import G_ACCEL

SECOND = {  # another traction height, pivot distance and wheelbase
    "locomotive.body.traction.height": 0.6,
    "locomotive.pivot_distance": 10.4,
    "locomotive.bogie_wheelbase": 3.0,
}
NO_SHEAR = {"locomotive.body.secondary.shear_stiffness": 0.0}



@pytest.fixture(scope="module")
def model(params):
    return body_model(params)


def _model(params, **over):
    return body_model(with_overrides(params, {k.replace("__", "."): v for k, v in over.items()}))


# -- statics ----------------------------------------------------------------------------------------

def test_static_loads_sum_to_the_weight(model, params):
    q = static_wheel_loads(model)
    weight = params.locomotive.mass * G_ACCEL
    assert params.locomotive.mass == pytest.approx(56200 + 2 * 11000 + 4 * 2500, rel=1e-15)
    # exact up to the solve's rounding (1e-12 of the weight)
    assert q.sum() == pytest.approx(weight, rel=1e-12)
    # symmetric vehicle: every wheel an eighth
    np.testing.assert_allclose(q, weight / 8, rtol=1e-12)
    assert total_mass(model) == params.locomotive.mass


@pytest.mark.parametrize("over", [{}, SECOND, {"locomotive.axle_positions": (0.0, 2.6, 9.9, 12.3)}])
def test_each_axle_carries_its_share_from_the_geometry(params, over):
    e = 0.8  # centre of gravity 0.8 m ahead of the midpoint between the pivots
    p = with_overrides(params, {**over, **NO_SHEAR, "locomotive.body.car_body.cg_offset": e})
    m = body_model(p)
    b, g = p.locomotive.body, m.geometry
    lp = g.pivot_distance
    # lever rule: the body's weight on the two pivots, each bogie's load half on each axle
    pivots = b.car_body.mass * G_ACCEL * np.array([(lp / 2 + e) / lp, (lp / 2 - e) / lp])
    own = (b.bogie.mass / 2 + b.wheelset.mass) * G_ACCEL
    ref = np.repeat(pivots / 2, 2) + own
    np.testing.assert_allclose(axle_loads(static_wheel_loads(m)), ref, rtol=1e-12)
    assert static_wheel_loads(m).sum() == pytest.approx(p.locomotive.mass * G_ACCEL, rel=1e-12)


def test_secondary_shear_couples_body_and_bogie_pitch(params):
    """With the shear, traction linkage and shear at different heights carry a little pitch moment from the
    pitched body to the bogie frames, so an off-centre CG shifts load between a bogie's axles by a few 0.1 %;
    without shear this vanishes (previous test), with ten times the shear it grows."""
    e = 0.8

    def spread(ks):
        m = _model(params, **{"locomotive__body__car_body__cg_offset": e,
                              "locomotive__body__secondary__shear_stiffness": ks})
        q = axle_loads(static_wheel_loads(m))
        return abs(q[0] - q[1]) / q.mean()

    assert 1e-4 < spread(4e5) < 5e-3
    assert spread(4e6) > 5 * spread(4e5)


def test_static_deflections(model):
    ix = model.index
    d = model.q_deflection
    secondary = d[ix["z_f1"]] - d[ix["z_b"]]
    primary = d[ix["z_w1"]] - d[ix["z_f1"]]
    # m g / k: body share on one bogie 275.6 kN / 2.2 MN/m; bogie and body on one wheelset 191.7 kN / 5 MN/m
    assert secondary == pytest.approx(56200 * G_ACCEL / 2 / 2.2e6, rel=1e-12)
    assert primary == pytest.approx((56200 / 4 + 11000 / 2) * G_ACCEL / 5.0e6, rel=1e-12)
    assert 0.120 < secondary < 0.130 and 0.035 < primary < 0.040  # 125 mm and 38 mm as the set says


# -- load transfer ------------------------------------------------------------------------------------

@pytest.mark.parametrize("over", [{}, SECOND])
@pytest.mark.parametrize("accel", [0.0, 0.35])
@pytest.mark.parametrize("train", [0.0, 4.0e5])
def test_transfer_equals_closed_form_without_shear(params, over, accel, train):
    m = body_model(with_overrides(params, {**over, **NO_SHEAR, "locomotive.trailing_mass": train}))
    f = 250e3
    lt = load_transfer(m, f, acceleration=accel)
    ref = closed_form_transfer(m, f, acceleration=accel)
    # two independent statics of the same structure: agree to rounding (1e-9 of the largest change)
    np.testing.assert_allclose(lt.delta_axle_loads, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    assert lt.delta_axle_loads.sum() == pytest.approx(0.0, abs=1e-9 * f)
    assert lt.coupler_force == pytest.approx(f - total_mass(m) * accel, rel=1e-12)


def test_transfer_difference_is_the_secondary_shear(model):
    """The model differs from §1.6's formula because the secondary's shear carries the share φ of each bogie's
    force at h_2 = 1.0 m instead of h_t = 0.3 m. With the model's φ the closed form is exact; the estimate
    φ ≈ k_s / (k_s + k_t) (shear and linkage deflect alike) explains 97 % of the difference."""
    f = max_tractive_effort(load_params())
    lt = load_transfer(model, f)
    plain = closed_form_transfer(model, f)
    diff = lt.delta_axle_loads - plain
    # 220 kN: axle 1 loses 22.02 kN by the formula, 22.45 kN in the model; axle 2 gains 4.40 / 5.14 kN
    assert plain[0] == pytest.approx(-0.1 * f, rel=1e-12)  # F (h_c - h_t)/(2 L_p) + F h_t/(2 w) = 0.1 F here
    assert diff[0] == pytest.approx(-431.1, abs=1.0) and diff[1] == pytest.approx(739.0, abs=1.0)
    exact = closed_form_transfer(model, f, shear_share=tuple(lt.shear_share()))
    np.testing.assert_allclose(lt.delta_axle_loads, exact, rtol=0, atol=1e-9 * f)
    phi = 4e5 / (4e5 + 2e7)
    est = closed_form_transfer(model, f, shear_share=(phi, phi))
    assert np.abs(lt.delta_axle_loads - est).max() < 0.05 * np.abs(diff).max()


def test_sign_and_size_on_a_second_geometry(params):
    f = 250e3
    m1 = body_model(params)
    m2 = body_model(with_overrides(params, SECOND))
    d1, d2 = load_transfer(m1, f).delta_axle_loads, load_transfer(m2, f).delta_axle_loads
    for d in (d1, d2):  # the leading axle of each bogie unloads, the whole front bogie unloads
        assert d[0] < 0 < d[3] and d[2] < 0 < d[1] and d[0] + d[1] < 0
    # closed form of the second geometry: -F (1.06-0.6)/(2·10.4) - F·0.6/(2·3.0) = -0.22212 F on axle 1
    assert d2[0] == pytest.approx(-f * (0.46 / 20.8 + 0.6 / 6.0), rel=0.03)  # within the shear's few %
    assert abs(d2[0]) > abs(d1[0])  # the higher linkage unloads more despite the longer wheelbase
    # a lower linkage always reduces the worst unloading (w < L_p)
    worst = [abs(load_transfer(_model(params, locomotive__body__traction__height=h), f).delta_axle_loads[0])
             for h in (0.1, 0.3, 0.6, 0.9)]
    assert all(a < b for a, b in pairwise(worst))


def test_axle_hung_housing_reaction_stays_inside_the_bogie(params):
    """The nose couple moves load between wheelset and frame but the statics of the bogie are those of a couple:
    the fully suspended and the axle-hung model give the same load transfer without shear (where the frame pitch
    does not matter)."""
    over = {**NO_SHEAR}
    full = body_model(with_overrides(params, over))
    hung = body_model(with_overrides(load_params("bobo-6400kw-axle-hung"), over))
    assert set(hung.geometry.drive_kind) == {"axle-hung"}
    f = 200e3
    np.testing.assert_allclose(load_transfer(hung, f).delta_axle_loads, load_transfer(full, f).delta_axle_loads,
                               rtol=0, atol=1e-9 * f)
    # ... while the nose force itself reaches the wheelset: T/d on it (leading axle, nose inboard)
    col = hung.B[:, IN_T_H]
    assert col[hung.index["z_w1"]] == pytest.approx(-1 / 0.6)
    assert col[hung.index["z_f1"]] == pytest.approx(1 / 0.6)


def test_drive_coupling_acts_in_parallel_to_the_primary(params):
    """The hollow-shaft coupling's radial stiffness adds to the primary, vertically and longitudinally, on the
    fully suspended axles only."""
    kr, cr = 2.0e6, 1.0e3
    pri = params.locomotive.body.primary
    with_coupling = _model(params, locomotive__body__drive_coupling__radial_stiffness=kr,
                           locomotive__body__drive_coupling__radial_damping=cr)
    stiffer = _model(params, **{
        "locomotive__body__primary__vertical_stiffness": pri.vertical_stiffness + kr,
        "locomotive__body__primary__longitudinal_stiffness": pri.longitudinal_stiffness + kr,
        "locomotive__body__primary__vertical_damping": pri.vertical_damping + cr,
        "locomotive__body__primary__longitudinal_damping": pri.longitudinal_damping + cr,
    })
    assert with_coupling.n_elements == stiffer.n_elements + 8
    np.testing.assert_allclose(with_coupling.K, stiffer.K, rtol=1e-15, atol=1e-6)
    np.testing.assert_allclose(with_coupling.C, stiffer.C, rtol=1e-15, atol=1e-9)
    hung = body_model(with_overrides(load_params("bobo-6400kw-axle-hung"),
                                     {"locomotive.body.drive_coupling.radial_stiffness": kr}))
    assert not any(k.startswith("coupling") for k in hung.element_kinds)


# -- compensation ----------------------------------------------------------------------------------------

def test_axle_load_compensation(model):
    comp = compensation(model)
    f = 220e3
    lt = load_transfer(model, f)
    # linear: the gains reproduce the static solve at any effort
    np.testing.assert_allclose(comp.static_axle_loads * comp.gain * f, lt.delta_axle_loads, rtol=1e-12)
    assert float(np.sum(comp.gain * comp.static_axle_loads)) == pytest.approx(0.0, abs=1e-15)
    assert comp.gain[0] < 0 < comp.gain[3]
    # the exact fixed point: every axle uses the same adhesion F_j / Q_j, and the total is kept
    ct = compensated_transfer(model, f)
    use = ct.axle_efforts / ct.axle_loads
    np.testing.assert_allclose(use, f / comp.static_axle_loads.sum(), rtol=1e-12)
    assert ct.axle_efforts.sum() == pytest.approx(f, rel=1e-14)
    # the control's formula (gains from F/4 each) gives the same to first order in F: the spread of F_j / Q_j left
    # is 0.54 % of the mean at 220 kN (second order: the redistribution shifts effort between the bogies, which
    # changes the bogie-level transfer), against 21 % without compensation
    approx = comp.axle_efforts(f)
    lt2 = load_transfer(model, f, axle_efforts=approx)
    spread = np.ptp(approx / lt2.axle_loads) / (f / comp.static_axle_loads.sum())
    plain_spread = np.ptp((f / 4) / lt.axle_loads) / (f / comp.static_axle_loads.sum())
    assert spread < 1e-2 < 0.15 < plain_spread


# -- dynamics: element table, momentum, energy --------------------------------------------------------

def _element_acceleration(m, q, qd, u):
    """The kernel's recipe: loop over the element table (no dense K, C)."""
    rhs = m.B @ u
    for e in range(m.n_elements):
        dofs, b = m.element_dof[e], m.element_b[e]
        delta = float(np.dot(b, q[dofs])) - m.element_offset[e]
        rate = float(np.dot(b, qd[dofs]))
        f = m.element_preload[e] + m.element_k[e] * delta + m.element_c[e] * rate
        np.add.at(rhs, dofs, -b * f)
    return rhs / m.mass


@pytest.mark.parametrize("shift", [0.0, 1.0e6])
def test_element_table_equals_dense_and_positions_are_absolute(params, shift):
    m = body_model(with_overrides(params, {"locomotive.trailing_mass": 4e5}))
    rng = np.random.default_rng(3)
    xs = np.array([n.startswith("x_") for n in m.dof_names])
    dq = rng.normal(0, 1e-3, m.n_dof)
    q = m.q_ref + dq + shift * xs  # the whole vehicle 1000 km down the line
    qd = rng.normal(0, 0.1, m.n_dof) + 30.0 * xs
    u = m.u_static() + rng.normal(0, 1e3, len(m.u_static()))
    a_dense = m.acceleration(q, qd, u)
    a_loop = _element_acceleration(m, q, qd, u)
    a_here = m.acceleration(m.q_ref + dq, qd, u)
    scale = np.abs(a_here).max()
    # the element loop sums the same terms in another order: rounding only. At 1e6 m a position carries
    # 1.2e-10 m of rounding, i.e. 2e7 N/m x 1.2e-10 m = 2.4e-3 N in the stiffest longitudinal element, ~1e-6 m/s²
    # on a 2.5 t wheelset: 1e-9 of the accelerations here (~1e3 m/s²)
    tol = 1e-12 if shift == 0.0 else 1e-9
    np.testing.assert_allclose(a_loop, a_dense, rtol=0, atol=tol * scale)
    np.testing.assert_allclose(a_dense, a_here, rtol=0, atol=tol * scale)
    # at rest in the static state anywhere on the line: at 1e6 m the positions' rounding (1.2e-10 m) in a
    # 2e7 N/m element accelerates a 2.5 t wheelset by at most 1e-6 m/s²
    still = m.acceleration(m.q_ref + shift * xs, np.zeros(m.n_dof), m.u_static())
    assert np.abs(still).max() < (1e-5 if shift else 1e-9)


def _simulate(m, u_of_t, y0, t_end):
    """Integrate the body alone with DOP853; extra states: dissipation per group, external work, momentum."""
    n = m.n_dof
    bd = m.b_dense()
    groups = sorted(set(GROUP_OF_KIND.values()))
    gidx = np.array([groups.index(GROUP_OF_KIND[k]) for k in m.element_kinds])
    xs = np.array([nm.startswith("x_") for nm in m.dof_names])

    def rhs(t, y):
        q = m.q_ref + y[:n]
        qd = y[n:2 * n]
        u = u_of_t(t)
        acc = m.acceleration(q, qd, u)
        rate = bd @ qd
        diss = np.bincount(gidx, weights=m.element_c * rate**2, minlength=len(groups))
        power = qd @ (m.B @ u - m.f_pre)
        return np.concatenate([qd, acc, diss, [power]])

    y_init = np.concatenate([y0, np.zeros(len(groups) + 1)])
    sol = solve_ivp(rhs, (0.0, t_end), y_init, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=False)
    assert sol.success
    return sol, groups, xs


def _energy(m, y):
    n = m.n_dof
    dq, qd = y[:n], y[n:2 * n]
    return 0.5 * qd @ (m.mass * qd) + 0.5 * dq @ (m.K @ dq)


def test_momentum_and_energy_of_a_forced_response(params):
    m = body_model(with_overrides(params, {"locomotive.trailing_mass": 4e5}))
    n = m.n_dof
    f_axle = np.array([60e3, 55e3, 58e3, 52e3])

    def u_of_t(t):
        u = m.u_static()
        ramp = min(t / 0.2, 1.0)  # tractive effort rising in 0.2 s
        u[IN_F_X:IN_F_X + 4] = ramp * f_axle
        u[IN_T_H:IN_T_H + 4] = -ramp * np.asarray(m.geometry.wheel_radius) * f_axle
        u[IN_G_X] = G_ACCEL * math.sin(math.atan(0.01))  # 10 per mille uphill
        u[IN_R_RAIL], u[IN_D_AERO], u[IN_R_TRAIN] = 3e3, 4e3, 20e3
        u[IN_ETA] = 1e-3 * math.sin(2 * math.pi * 7.0 * t)  # a rail dip under axle 1
        return u

    y0 = np.zeros(2 * n)
    y0[n:2 * n][[i for i, nm in enumerate(m.dof_names) if nm.startswith("x_")]] = 20.0  # all rolling at 20 m/s
    t_end = 1.5
    sol, groups, xs = _simulate(m, u_of_t, y0, t_end)
    y = sol.y[:, -1]
    # momentum along the track: p(T) - p(0) = ∫ (ΣF_x - R - D - R_train - m_total g sin α) dt; linear invariants are
    # exact under Runge-Kutta, so only rounding remains
    p = lambda yy: float(np.sum((m.mass * yy[n:2 * n])[xs]))  # noqa: E731
    m_all = float(m.mass[xs].sum())
    impulse = f_axle.sum() * (t_end - 0.1) - (3e3 + 4e3 + 20e3 + m_all * G_ACCEL * math.sin(math.atan(0.01))) * t_end
    assert p(y) - p(y0) == pytest.approx(impulse, rel=1e-9)
    # energy: ΔE + dissipation = external work (gravity on the gradient included)
    e0, e1 = _energy(m, y0), _energy(m, y)
    diss = y[2 * n:2 * n + len(groups)]
    work = y[-1]
    assert min(diss) >= 0.0 and diss[groups.index("suspension")] > 0 and diss[groups.index("track")] > 0
    assert diss[groups.index("contact")] == 0.0  # the linearised Hertz contact has no damping
    # DOP853 at rtol 1e-11: the balance closes to ~1e-10 of the work (the tolerance allows 1e-8)
    assert (e1 - e0) + diss.sum() == pytest.approx(work, rel=1e-8)


def test_free_vibration_loses_its_energy_to_the_dampers(model):
    n = model.n_dof
    y0 = np.zeros(2 * n)
    y0[model.index["z_b"]] = 0.02  # body lifted 20 mm
    y0[model.index["theta_f1"]] = 0.004  # front bogie pitched
    y0[n + model.index["z_w3"]] = 0.05  # wheelset 3 moving up
    sol, groups, _ = _simulate(model, lambda t: model.u_static(), y0, 4.0)
    y = sol.y[:, -1]
    e0, e1 = _energy(model, y0), _energy(model, y)
    diss = y[2 * n:2 * n + len(groups)]
    assert e1 < 0.05 * e0  # body modes damped 9 %: after 4 s (5 periods) little is left
    assert abs(y[-1]) < 1e-12 * e0  # no input power at rest
    assert e1 + diss.sum() == pytest.approx(e0, rel=1e-8)


def test_tractive_effort_step_excites_body_and_bogie_pitch_at_their_eigenfrequencies(model):
    """A torque step on all four drives (creep forces and housing reactions in statics), stepped with the exact
    zero-order-hold discretisation: body pitch rings at the body-pitch mode, bogie pitch at a bogie-pitch mode."""
    h, n_steps = 2e-3, 10000
    phi, gam = model.zoh(h)
    du = np.zeros(len(model.u_static()))
    f = 55e3
    du[IN_F_X:IN_F_X + 4] = f
    du[IN_T_H:IN_T_H + 4] = -np.asarray(model.geometry.wheel_radius) * f
    du[IN_R_TRAIN] = 4 * f  # a massless train holds the locomotive: a steady state exists
    n = model.n_dof
    s = np.zeros(2 * n)
    th = np.empty((n_steps, 2))
    for k in range(n_steps):
        s = phi @ s + gam @ du
        th[k] = s[model.index["theta_b"]], s[model.index["theta_f1"]]
    final = load_transfer(model, 4 * f)  # the step settles to the static solve
    assert th[-1, 0] == pytest.approx(final.theta_b, rel=1e-6)
    assert th[-1, 1] == pytest.approx(final.theta_f[0], rel=1e-6)
    modes = body_modes(model)
    freq = np.fft.rfftfreq(8 * n_steps, h)

    def peaks(sig, count):
        spec = np.abs(np.fft.rfft((sig - sig[-1]) * np.hanning(len(sig)), 8 * len(sig)))
        idx, _ = find_peaks(spec)
        return freq[idx[np.argsort(-spec[idx])][:count]]

    def nearest(fr):
        return min(modes, key=lambda md: abs(md.damped_frequency_hz - fr))

    # the windowed peak of a damped sine lies within its half-power band (2 ζ f: 0.22 Hz for body pitch, 0.9 Hz
    # for bogie pitch) of the damped frequency; the FFT bins are 0.006 Hz wide
    (f_body,) = peaks(th[:, 0], 1)
    md = nearest(f_body)
    assert md.name == "body pitch" and abs(f_body - md.damped_frequency_hz) < md.damping_ratio * md.frequency_hz
    # the front frame pitches with the body (1.2 Hz), in its own pitch mode (4.4 Hz) and with the surge on the
    # traction rods (7.4 Hz), which the tractive step excites most
    found = {nearest(fr).name: fr for fr in peaks(th[:, 1], 3)}
    assert any(nm.startswith("bogie pitch") for nm in found), found
    assert "body pitch" in found and any("surge" in nm for nm in found), found
    for nm, fr in found.items():
        md = next(m for m in modes if m.name == nm)
        assert abs(fr - md.damped_frequency_hz) < md.damping_ratio * md.frequency_hz, (nm, fr)


# -- modes --------------------------------------------------------------------------------------------

def test_modes_are_named_and_match_the_check_model(model):
    # undamped eigenfrequencies of an independent 21-DOF assembly of the same parameters (the set's description,
    # given to 2-3 digits: ±1 in the last digit)
    f = undamped_frequencies(model)
    assert f[0] < 1e-5  # rigid surge
    expected = {1.23: 0.01, 1.26: 0.01, 5.3: 0.1, 7.4: 0.05, 14.2: 0.1, 17.7: 0.1, 36.0: 1.0, 470.0: 10.0}
    for fe, tol in expected.items():
        assert np.min(np.abs(f - fe)) <= tol, fe
    assert 4.0 < f[3] and f[7] < 6.3  # bogie pitch (coupled with surge) 4.1-6.2 Hz
    modes = body_modes(model)
    assert len(modes) == model.n_dof - 1
    names = [md.name for md in modes]
    assert names[0] == "body pitch" and names[1] == "body bounce"
    for word in ("bogie pitch", "bogie bounce", "bogie surge", "wheelset fore-aft", "wheelset on track",
                 "track mass"):
        assert any(word in nm for nm in names), word
    for md in modes:
        assert 0.0 < md.damping_ratio < 1.0
        assert abs(sum(md.energy_shares.values()) - 1.0) < 1e-12
    np.testing.assert_allclose([md.frequency_hz for md in modes], np.sort([md.frequency_hz for md in modes]))


# -- command line and parameters ----------------------------------------------------------------------

def test_cli_vehicle_json(tmp_path):
    png = tmp_path / "transfer.png"
    code, out, err = run_cli(["vehicle", "--json", "--out", str(png)])
    assert code == 0, err
    d = json.loads(out)
    assert len(d["static_wheel_loads_n"]) == 8 and len(d["axle_loads_n"]) == 4
    assert sum(d["static_wheel_loads_n"]) == pytest.approx(88200 * G_ACCEL, rel=1e-12)
    lt = d["load_transfer"]
    assert lt["tractive_effort_n"] == pytest.approx(4 * 8000 * 4.3 / 0.625)  # the drives' maximum
    assert set(lt) >= {"tractive_effort_n", "axle_loads_n", "delta_axle_loads_n"}
    assert set(d["geometry"]) >= {"pivot_distance_m", "bogie_wheelbase_m", "traction_height_m", "coupler_height_m",
                                  "body_cg_height_m", "bogie_cg_height_m", "wheel_radius_m"}
    assert d["masses_kg"]["total"] == pytest.approx(88200.0)
    assert set(d["masses_kg"]) >= {"body", "bogie", "wheelset", "total"}
    assert all(set(mo) >= {"name", "frequency_hz", "damping_ratio"} for mo in d["modes"])
    assert d["wheel_order"][:2] == ["W1_1", "W2_1"]
    assert png.stat().st_size > 10_000 and d["figure"] == str(png)
    code, out, _ = run_cli(["vehicle", "--json", "--tractive-effort", "1e5",
                            "--set", "locomotive.body.traction.height=0.6"])
    assert code == 0
    d2 = json.loads(out)
    assert d2["load_transfer"]["tractive_effort_n"] == 1e5 and d2["geometry"]["traction_height_m"] == 0.6


@pytest.mark.parametrize("set_name", ["bobo-6400kw", "bobo-6400kw-axle-hung"])
def test_mass_comes_from_the_body_and_survives_a_round_trip(set_name):
    import tomllib

    from raildrive.parameters import to_toml
    from raildrive.parameters.loader import validate_tree

    p = load_params(set_name)
    assert p.locomotive.mass == pytest.approx(88200.0, rel=1e-15)
    assert "mass" not in p.model_dump()["locomotive"]  # one source of truth: the body's masses
    assert validate_tree(tomllib.loads(to_toml(p)), "round trip") == p
    heavier = with_overrides(p, {"locomotive.body.car_body.mass": 57200.0})  # a sweep over a body mass
    assert heavier.locomotive.mass == pytest.approx(89200.0, rel=1e-15)


def _fails(args, *words):
    code, out, err = run_cli(args)
    assert code == 2 and out == "" and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)


@pytest.mark.parametrize("setting, words", [
    ("locomotive.body.traction.height=1.7", ("locomotive.body", "traction.height", "centre of gravity")),
    ("locomotive.body.car_body.mass=0", ("locomotive.body.car_body.mass", "greater than 0")),
    ("locomotive.body.primary.vertical_stiffness=-5e6", ("locomotive.body.primary.vertical_stiffness",)),
    ("locomotive.body.secondary.vertical_damping=-1", ("locomotive.body.secondary.vertical_damping",)),
    ("locomotive.body.bogie.cg_height=-0.1", ("locomotive.body.bogie.cg_height",)),
    ("locomotive.body.car_body.cg_height=0", ("locomotive.body.car_body.cg_height",)),
    ("locomotive.mass=87000", ("locomotive", "not both")),
    ("locomotive.bogie_wheelbase=9.6", ("shorter than",)),
    ("locomotive.body.car_body.cg_offset=5.0", ("cg_offset",)),
    ("locomotive.body.aerodynamics.drag_area=20", ("resistance_C",)),
    ("locomotive.body.track.enabled=1", ("locomotive.body.track.enabled",)),
    ("locomotive.body.bogie.cg_height=1.8", ("bogie.cg_height", "below")),
])
def test_non_physical_body_parameters_are_rejected(setting, words):
    _fails(["vehicle", "--set", setting], *words)


def test_vehicle_needs_a_body_and_a_nose(tmp_path):
    path = tmp_path / "nobody.toml"
    path.write_text('base = "bobo-6400kw"\n[locomotive]\n_replace = true\naxles = 4\nmass = 87000.0\n'
                    'resistance_A = 1071.0\nresistance_B = 28.6\nresistance_C = 5.75\n', encoding="utf-8")
    _fails(["vehicle", "--params", str(path)], "locomotive.body")
    hung = tmp_path / "hung.toml"
    hung.write_text('base = "bobo-6400kw"\n[drivetrain]\nkind = "axle-hung"\n', encoding="utf-8")
    _fails(["vehicle", "--params", str(hung)], "locomotive.body.nose_suspension")
    _fails(["vehicle", "--tractive-effort", "inf"], "--tractive-effort")
