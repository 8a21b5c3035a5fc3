"""Gear mesh in the time domain: transmission error against the chain's forced response, backlash, switches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raildrive.design.forced import transmission_error_response
from raildrive.errors import ScenarioError
from raildrive.models.gear_mesh import GM_E0, GM_ON, GM_PLAY, GM_SCALE, N_GM, mesh_torque, pack_gear_mesh
from raildrive.parameters import load_params, with_overrides
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate
from test_energy import rtol_step_end

V = 86 / 3.6  # m/s: f_z = 523.2 Hz, between the 315 Hz and the 569 Hz mode
R_B1 = 0.0884  # m
E1 = 1e-6  # 1 µm at the base circle: the order of a ground traction gear's loaded TE at f_z


@pytest.fixture(scope="module")
def default():
    return load_params()


def _run(params, duration=0.6, start=0.3, events=(), torque=8000.0):
    sc = load_scenario(
        "constant-speed",
        {
            "initial_speed": V,
            "duration": duration,
            "torque_request": torque,
            "outputs.start": start,
            "outputs.rate": 20000.0,
            "solver.inverter": "averaged",
            "solver.averaged_integrator": "rk4",
            "solver.averaged_max_step": 50e-6,
            "events": list(events),
        },
    )
    return simulate(params, sc)


def _amplitude(x, t, f):
    """Least-squares amplitude of the sinusoid of frequency f (Hz) in x(t) (with a constant)."""
    A = np.column_stack([np.cos(2 * math.pi * f * t), np.sin(2 * math.pi * f * t), np.ones_like(t)])
    c, *_ = np.linalg.lstsq(A, x, rcond=None)
    return math.hypot(c[0], c[1])


# -- the compiled mesh law, off-line --------------------------------------------------------------


def _row(**gm):
    p = with_overrides(load_params(), {f"drivetrain.gear_mesh.{k}": v for k, v in gm.items()})
    return p, pack_gear_mesh(p.drivetrain)[None, :]


def test_off_packs_zeros_and_the_law_is_the_linear_spring(default):
    assert not default.drivetrain.gear_mesh.active
    assert np.all(pack_gear_mesh(default.drivetrain) == 0.0) and pack_gear_mesh(default.drivetrain).size == N_GM
    _, row = _row(transmission_error=[0.0], stiffness_variation=0.0, backlash=0.0)
    assert row[0, GM_ON] == 0.0  # zero amplitude is off: the kernel keeps the linear spring
    _, row = _row(transmission_error=[E1])
    assert row[0, GM_SCALE] == pytest.approx(1.0 / R_B1) and row[0, GM_E0] == E1
    k, c = 2.2e7, 1.0e3
    # theta where cos(z1 theta) = 0: no error; the law is k delta + c delta'
    t, p = mesh_torque(3e-4, 0.2, math.pi / 40, 0.0, k, c, row, 0, 0)
    assert t == pytest.approx(k * 3e-4 + c * 0.2, rel=1e-12) and p == pytest.approx(c * 0.04, rel=1e-12)
    # theta = 0: e = E1, the twist inside the spring is delta - e / r_b1
    t, _ = mesh_torque(3e-4, 0.0, 0.0, 0.0, k, c, row, 0, 0)
    assert t == pytest.approx(k * (3e-4 - E1 / R_B1), rel=1e-12)


def test_backlash_law_is_a_dead_zone():
    _, row = _row(backlash=4.6e-3)
    j = row[0, GM_PLAY]
    assert j == pytest.approx(4.6e-3)  # the mesh spring is given on the motor side
    k, c = 2.2e7, 1.0e3
    assert mesh_torque(1e-4, 0.5, 0.0, 0.0, k, c, row, 0, 0)[0] == pytest.approx(k * 1e-4 + c * 0.5)
    assert mesh_torque(-1e-3, 0.5, 0.0, 0.0, k, c, row, 0, 0) == (0.0, 0.0)  # inside the free play
    assert mesh_torque(-j - 1e-4, -0.5, 0.0, 0.0, k, c, row, 0, 0)[0] == pytest.approx(-k * 1e-4 - c * 0.5)


# -- in the kernel --------------------------------------------------------------------------------


def test_transmission_error_against_the_forced_response(default):
    """1 µm at f_z at 86 km/h: the response of the pinion shaft and of the hollow-shaft coupling at f_z, from the
    difference of a run with and without the error (the PWM lines cancel), equals the linear chain's forced
    response. Tolerance 2 %: the contact's dampers at the wheels are not in the forced response (their share at
    523 Hz is below 0.1 %), the motor's reaction to the rotor's ripple neither, RK4 at 50 µs has an amplitude
    error of (omega h)^4 / 120 < 0.1 % at 523 Hz, and the record of 0.3 s resolves f_z from the f_PWM - 3f1
    line 43 Hz away (removed by the difference anyway)."""
    te = with_overrides(default, {"drivetrain.gear_mesh.transmission_error": [E1]})
    r_on, r_off = _run(te), _run(default)
    t = r_on.time_of("torque_k_R")
    f_z = 20 * float(np.mean(r_on["omega_G1"])) / (2 * math.pi)
    assert f_z == pytest.approx(523.16, rel=5e-3)  # z1 i v / (2 pi r), plus the wheels' creep at full torque
    want = transmission_error_response(default, f_z, E1)
    for spring in ("k_R", "k_G2C2", "k_mesh"):
        x = np.asarray(r_on[f"torque_{spring}"]) - np.asarray(r_off[f"torque_{spring}"])
        got = _amplitude(x, t, f_z)
        assert got == pytest.approx(abs(want[spring]), rel=0.02), spring
    assert abs(want["k_R"]) > 100.0  # a response worth the test: 448 N·m per µm (near the 569 Hz mode)
    # nothing else: without the error the response at f_z is below 1 % of it
    assert _amplitude(np.asarray(r_off["torque_k_R"]), t, f_z) < 0.01 * abs(want["k_R"])


def test_backlash_conserves_energy_through_contact_loss(default):
    """W1 loses adhesion under full torque at 0.3 s: macro-slip, the anti-slip cut and the stick-slip
    oscillation take the mesh torque through zero. With the free play of the default pair (4.6 mrad) the pinion
    leaves the flank (the mesh torque is exactly zero there) and comes back. Closed form: the dead-zone law is
    conservative (potential k u_c²/2, the damper only in contact), so the chain's energy balance
    E_em = ΔE_kin + ΔE_pot + E_damp + E_slip + E_trac closes as without backlash, to the bound of
    tests/test_energy.py (ten times RK4's error estimate for the run's step; measured 1.7e-12 of the throughput
    with and without backlash). A missing or wrong term of the dead zone (the strain energy in the free play,
    the damper's power out of contact) shows up at the scale of k j² / 2 = 233 J, 4e-4 of the throughput.
    """
    from raildrive.scenarios import load_scenario as ls

    bl = with_overrides(default, {"drivetrain.gear_mesh.backlash": 4.6e-3})
    friction = [{"kind": "friction", "time": 0.3, "wheel": "W1", "condition": "wet", "ramp": 0.02}]
    over = {"duration": 1.0, "initial_speed": 15.0, "torque_ramped": False, "stop_speed": None, "events": friction,
            "solver.inverter": "averaged", "solver.averaged_integrator": "rk4", "outputs.rate": 10000.0}
    r_bl, r_lin = (simulate(p, ls("acceleration", over)) for p in (bl, default))
    t_mesh = np.asarray(r_bl["torque_k_mesh"])
    assert np.count_nonzero(t_mesh == 0.0) > 0  # contact lost
    assert np.min(np.asarray(r_lin["torque_k_mesh"])) < 0.0  # the linear mesh goes through zero instead

    def residual(r):
        d = {n: r[n] - r[n][0] for n in ("E_em", "E_kin_chain", "E_pot_chain", "E_damp", "E_slip", "E_trac")}
        res = d["E_em"] - d["E_kin_chain"] - d["E_pot_chain"] - d["E_damp"] - d["E_slip"] - d["E_trac"]
        return abs(res[-1]), np.max(np.abs(d["E_em"]))

    res_bl, through = residual(r_bl)
    res_lin, _ = residual(r_lin)
    sc = ls("acceleration", over)
    assert res_lin <= rtol_step_end(sc, r_lin) * through  # the bound holds for the linear mesh
    assert res_bl <= rtol_step_end(sc, r_bl) * through


def test_the_exponential_integrator_refuses_the_mesh_excitations(default):
    te = with_overrides(default, {"drivetrain.gear_mesh.transmission_error": [E1]})
    sc = load_scenario("constant-speed", {"duration": 0.01, "outputs.start": 0.0, "solver.inverter": "averaged"})
    with pytest.raises(ScenarioError, match="averaged_integrator"):
        simulate(te, sc)


def test_bad_mesh_input(default):
    with pytest.raises(Exception, match="at most 3"):
        with_overrides(default, {"drivetrain.gear_mesh.transmission_error": [1e-6] * 4})
    with pytest.raises(Exception, match="transmission_error"):
        with_overrides(default, {"drivetrain.gear_mesh.transmission_error": [-1e-6]})


def test_the_resonance_finder_names_the_mesh_line(default):
    """Accelerating from 91 km/h with 2 µm of transmission error, the mesh frequency z1 f_p crosses the 569 Hz
    pinion mode at 93.6 km/h (the Campbell diagram's crossing); the finder locates that resonance and names
    the line f_z (averaged inverter: no carrier lines)."""
    from raildrive.analysis.campbell import campbell_diagram
    from raildrive.design.resonance import analyse_resonance

    te = with_overrides(default, {"drivetrain.gear_mesh.transmission_error": [2e-6]})
    sc = load_scenario(
        "acceleration",
        {
            "initial_speed": 91 / 3.6,
            "duration": 4.0,
            "stop_speed": 97 / 3.6,
            "torque_ramped": False,
            "outputs.rate": 10000.0,
            "solver.inverter": "averaged",
            "solver.averaged_integrator": "rk4",
            "solver.averaged_max_step": 100e-6,
        },
    )
    result = simulate(te, sc)
    res = analyse_resonance(te, result, "torque_k_R", 5)
    assert res.line.label == "f_z" and res.line.kind == "mesh"
    (cross,) = [r for r in campbell_diagram(te).resonances if r.mode == 5 and r.line.label == "f_z"]
    # the peak lies at the crossing within 1 km/h: the pinion turns faster than i v / r by the wheels' creep
    # at full torque (about 0.3 %, so 0.3 km/h earlier), and the response of a sweep lags the crossing a little
    assert res.speed * 3.6 == pytest.approx(cross.speed * 3.6, abs=1.0)
    assert res.line_frequency_hz == pytest.approx(res.eigenfrequency_hz, rel=0.01)


# -- parameters with evidence ---------------------------------------------------------------------


def test_iso6336_chain_of_the_default_pair():
    """m_n 9 mm, beta 18°, z 20/86, b 130 mm, eps_alpha 1.58, r_b1 88.4 mm: c' = 13.47, c_gamma_alpha = 19.32
    N/(mm·µm) (steel gears: 12-15 and 17-21), k_t = 1.96e7 N·m/rad at the pinion (the default set's 2.2e7 is
    11 % stiffer); the load per width at 8 kN·m (650 N/mm) is above 100 N/mm: no reduction."""
    from raildrive.models.gear_mesh import iso6336_mesh_stiffness, iso6336_single_stiffness, torsional_mesh_stiffness

    beta = math.radians(18.0)
    c1 = iso6336_single_stiffness(20, 86, beta, load_per_width=2 * 8000 / 0.1893 / 130)
    assert c1 == pytest.approx(13.47, rel=5e-3)
    cg = iso6336_mesh_stiffness(c1, 1.58)
    assert cg == pytest.approx(19.32, rel=5e-3)
    assert torsional_mesh_stiffness(cg, 0.130, R_B1) == pytest.approx(1.96e7, rel=5e-3)
    # a light load (50 N/mm) softens the tooth by (0.5)^0.25
    assert iso6336_single_stiffness(20, 86, beta, load_per_width=50.0) == pytest.approx(c1 * 0.5**0.25, rel=1e-12)


def _contact_length_variation(eps_a, eps_b, n=200_000):
    """Independent: total length of the contact lines on the base plane over one base pitch, in units of b.
    Each tooth's contact line spans [t + k, t + k + eps_b] along the path (in base pitches), cut to the
    field of action [0, eps_a]."""
    t = np.arange(n) / n
    total = np.zeros(n)
    for k in range(-8, 8):
        lo = np.maximum(t + k, 0.0)
        if eps_b > 0:
            total += np.clip(np.minimum(t + k + eps_b, eps_a) - lo, 0.0, None) / eps_b
        else:
            total += ((t + k >= 0.0) & (t + k < eps_a)).astype(float)
    return (total.max() - total.min()) / total.mean()


@pytest.mark.parametrize("eps_a, eps_b, want", [(1.6, 0.0, 0.625), (1.6, 1.3, 0.1442), (1.6, 1.0, 0.0),
                                                (1.58, 1.42, 0.1872)])
def test_stiffness_variation_from_the_contact_lines(eps_a, eps_b, want):
    from raildrive.models.gear_mesh import contact_line_variation

    assert contact_line_variation(eps_a, eps_b) == pytest.approx(want, abs=1e-4)
    assert contact_line_variation(eps_a, eps_b) == pytest.approx(_contact_length_variation(eps_a, eps_b),
                                                                 abs=1e-3)
