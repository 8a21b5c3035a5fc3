"""Modal analysis against analytic chains, invariances, energy and damping references."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from raildrive.analysis.modal import OperatingPoint, contact_dampers, modal_analysis
from raildrive.cli.main import main
from raildrive.errors import InputError
from raildrive.models.adhesion import adhesion_peak, creep_curve
from raildrive.parameters import load_params, with_overrides

# eigh on a few-by-few well-conditioned problem is accurate to ~1e-14 relative; 1e-9 leaves room
# for the conditioning of the referred matrices (entries spread over ~8 decades) and still fails
# on any modelling error (a wrong i² shows up at the percent level).
RTOL = 1e-9


@pytest.fixture(scope="module")
def default():
    return load_params()


def chain(default, masses, springs, *, rotor, wheels, gear_ratio=4.3):
    """A parameter set whose chain is replaced (through the real loader and validation)."""
    w0 = default.contact.wheels[default.drivetrain.wheels[0]]
    first = next(iter(springs))
    return with_overrides(
        default,
        {
            "drivetrain.masses": masses,
            "drivetrain.springs": springs,
            "drivetrain.rotor": rotor,
            "drivetrain.wheels": list(wheels),
            "drivetrain.pinion_shaft": first,
            "drivetrain.axle": first,
            "drivetrain.gear_ratio": gear_ratio,
            "drivetrain.gear_mesh": None,  # a chain of its own: no gear teeth
            "contact.wheels": {w: {"wheel_load": w0.wheel_load, "condition": "dry"} for w in wheels},
        },
    )


def two_mass(default, J1, J2, k, **spring):
    return chain(
        default,
        {"A": {"inertia": J1, "side": "wheelset"}, "B": {"inertia": J2, "side": "wheelset"}},
        {"k": {"between": ["A", "B"], "stiffness": k, **spring}},
        rotor="A",
        wheels=("A", "B"),
    )


# -- undamped modes -------------------------------------------------------------------------------


def test_two_mass_eigenfrequency(default):
    J1, J2, k = 20.0, 140.0, 1.2e7
    r = modal_analysis(two_mass(default, J1, J2, k))
    omega = math.sqrt(k * (J1 + J2) / (J1 * J2))
    assert r.frequency_hz[0] == 0.0
    assert r.frequency_hz[1] == pytest.approx(omega / (2 * math.pi), rel=RTOL)


def test_two_mass_across_the_gear(default):
    """Rotor on the motor side, mesh stiffness given there: J_W appears as J_W / i² on that side."""
    i, J_R, J_W, k = 4.3, 20.0, 300.0, 2.2e7
    p = chain(
        default,
        {
            "R": {"inertia": J_R, "side": "motor"},
            "W1": {"inertia": J_W, "side": "wheelset"},
            "W2": {"inertia": 1.0, "side": "wheelset"},
        },
        {
            "k_mesh": {"between": ["R", "W1"], "stiffness": k, "side": "motor"},
            # a very soft tail spring: its mode is far below and barely couples (checked below)
            "k_A": {"between": ["W1", "W2"], "stiffness": 1.0},
        },
        rotor="R",
        wheels=("W1", "W2"),
        gear_ratio=i,
    )
    J_W_ref = J_W / i**2
    omega = math.sqrt(k * (J_R + J_W_ref) / (J_R * J_W_ref))
    for side in ("motor", "wheelset"):
        r = modal_analysis(p, side=side)
        # the 1 N·m/rad tail against 2.2e7 shifts the mesh mode by ~1e-8 relative: 1e-6 is ample
        assert r.frequency_hz[2] == pytest.approx(omega / (2 * math.pi), rel=1e-6)


def test_three_mass_closed_form_frequencies_shapes_energy(default):
    J1, J2, J3, k1, k2 = 20.0, 3.0, 50.0, 2e6, 7e6  # generic: no node on a mass
    p = chain(
        default,
        {
            "A": {"inertia": J1, "side": "wheelset"},
            "B": {"inertia": J2, "side": "wheelset"},
            "C": {"inertia": J3, "side": "wheelset"},
        },
        {"k1": {"between": ["A", "B"], "stiffness": k1}, "k2": {"between": ["B", "C"], "stiffness": k2}},
        rotor="A",
        wheels=("B", "C"),
    )
    r = modal_analysis(p)
    # det(K - x M) = x [J1 J2 J3 x² - (k1 J3 (J1+J2) + k2 J1 (J2+J3)) x + k1 k2 (J1+J2+J3)]
    a, b, c = J1 * J2 * J3, -(k1 * J3 * (J1 + J2) + k2 * J1 * (J2 + J3)), k1 * k2 * (J1 + J2 + J3)
    disc = math.sqrt(b * b - 4 * a * c)
    x = sorted([(-b - disc) / (2 * a), (-b + disc) / (2 * a)])
    np.testing.assert_allclose(r.frequency_hz[1:], np.sqrt(x) / (2 * math.pi), rtol=RTOL)
    for j, w2 in zip((1, 2), x):
        # shape from the equations of motion of A and C: phi_B = phi_A (1 - J1 w²/k1),
        # phi_C = phi_B k2 / (k2 - J3 w²); spring torques J1 w² phi_A and J3 w² phi_C
        phi_A = 1.0
        phi_B = phi_A * (1 - J1 * w2 / k1)
        phi_C = phi_B * k2 / (k2 - J3 * w2)
        ref = np.array([phi_A, phi_B, phi_C])
        ref = ref / ref[np.argmax(np.abs(ref))]
        np.testing.assert_allclose(r.shapes[j], ref, rtol=1e-9, atol=1e-12)
        E = np.array([(J1 * w2 * phi_A) ** 2 / k1, (J3 * w2 * phi_C) ** 2 / k2])
        np.testing.assert_allclose(r.strain_energy[j], E / E.sum(), rtol=1e-9)


def test_default_set_table(default):
    """docs/theory/drivetrain.md quotes the default set's eigenfrequencies to 0.1 Hz."""
    r = modal_analysis(default)
    np.testing.assert_allclose(r.frequency_hz, [0, 35.7, 75.9, 315.0, 569.4, 1088.4, 2191.9], atol=0.05)


def test_default_fifth_mode_is_the_pinion_mode(default):
    r = modal_analysis(default)
    assert r.frequency_hz[4] == pytest.approx(569.4, abs=0.05)
    top = r.top_strain_energy(5, n=2)
    assert [name for name, _ in top] == ["k_mesh", "k_R"]
    assert top[0][1] + top[1][1] > 0.6  # 35 % + 30 % in docs/theory/drivetrain.md
    shares = dict(zip(r.spring_names, r.strain_energy[4]))
    assert shares["k_mesh"] == pytest.approx(0.35, abs=0.005)
    assert shares["k_R"] == pytest.approx(0.30, abs=0.005)
    assert r.dominant_element[4] == "k_mesh"
    # largest amplitude on G2, then C1 and G1 (docs/theory/drivetrain.md)
    order = [r.mass_names[j] for j in np.argsort(-np.abs(r.shapes[4]))[:3]]
    assert order == ["G2", "C1", "G1"]


def test_eigenfrequencies_and_shapes_do_not_depend_on_the_side(default):
    rw = modal_analysis(default, side="wheelset")
    rm = modal_analysis(default, side="motor")
    np.testing.assert_allclose(rm.frequency_hz[1:], rw.frequency_hz[1:], rtol=RTOL)
    np.testing.assert_allclose(rm.strain_energy, rw.strain_energy, rtol=1e-8, atol=1e-12)
    # every referred angle scales by the same factor i between the sides: normalised shapes agree
    np.testing.assert_allclose(rm.shapes, rw.shapes, rtol=1e-8, atol=1e-10)
    # mass normalisation on each side: phi^T M phi = I
    from raildrive.models.drivetrain import chain_matrices

    for r in (rw, rm):
        M = chain_matrices(default.drivetrain, r.side).M
        np.testing.assert_allclose(r.phi.T @ M @ r.phi, np.eye(7), atol=1e-9)


def test_rigid_mode(default):
    for side in ("wheelset", "motor"):
        r = modal_analysis(default, side=side)
        assert r.frequency_hz[0] == 0.0
        np.testing.assert_allclose(r.shapes[0], np.ones(7), rtol=1e-9)
        assert np.all(r.strain_energy[0] == 0.0)
        assert r.dominant_element[0] is None
        assert math.isnan(r.damping_ratio[0])
        assert r.stable[0]


def test_strain_energy_shares_sum_to_one_and_equal_half_omega_squared(default):
    from raildrive.models.drivetrain import chain_matrices

    r = modal_analysis(default)
    np.testing.assert_allclose(r.strain_energy[1:].sum(axis=1), 1.0, rtol=1e-12)
    # Rayleigh: for mass-normalised shapes the total strain energy is omega²/2
    m = chain_matrices(default.drivetrain, "wheelset")
    E = 0.5 * m.k[:, None] * (m.B @ r.phi) ** 2
    omega = 2 * math.pi * r.frequency_hz
    np.testing.assert_allclose(E.sum(axis=0)[1:], 0.5 * omega[1:] ** 2, rtol=1e-8)


# -- damping --------------------------------------------------------------------------------------


def test_two_mass_damper_against_the_analytic_eigenvalue(default):
    J1, J2, k, c = 20.0, 140.0, 1.2e7, 800.0
    r = modal_analysis(two_mass(default, J1, J2, k, damping=c))
    # relative coordinate: lambda² + c (1/J1 + 1/J2) lambda + k (1/J1 + 1/J2) = 0
    s = 1 / J1 + 1 / J2
    lam = (-c * s + 1j * math.sqrt(4 * k * s - (c * s) ** 2)) / 2
    assert r.eigenvalues[1][0] == pytest.approx(lam, rel=RTOL)
    assert r.damping_ratio[1] == pytest.approx(-lam.real / abs(lam), rel=RTOL)
    assert r.damped_frequency_hz[1] == pytest.approx(lam.imag / (2 * math.pi), rel=RTOL)
    assert r.stable.all()


def test_element_damping_ratio_is_the_modal_one_for_two_masses(default):
    r = modal_analysis(two_mass(default, 20.0, 140.0, 1.2e7, damping_ratio=0.05))
    assert r.damping_ratio[1] == pytest.approx(0.05, rel=RTOL)


def test_default_set_no_contact_damping_is_small_and_stable(default):
    r = modal_analysis(default)
    assert r.stable.all()
    # element ratios are 0.01-0.05: every modal ratio lies in that range
    assert np.all((r.damping_ratio[1:] > 0.005) & (r.damping_ratio[1:] < 0.05))


def test_contact_damper_two_mass_analytic(default):
    """Equal wheels, equal contact dampers: the antisymmetric mode sees c exactly."""
    J, k = 140.0, 1.2e7
    p = two_mass(default, J, J, k)
    v = 86 / 3.6
    Q = p.contact.wheels["A"].wheel_load
    r_w = p.vehicle.wheel_radius
    for w in (0.0, 0.2, 1.0, 3.0):
        op = OperatingPoint(v, w, w)
        # independent slope: a wider central difference of the creep curve (the curve is smooth
        # on the scale of 1e-4 m/s; the truncation error is below 1e-6 relative there)
        h = 1e-4
        f = creep_curve(p.contact, "dry", v, np.array([w - h, w + h]), Q) if w > h else None
        slope = (f[1] - f[0]) / (2 * h) if f is not None else None
        c = contact_dampers(p, op)[0].damping
        if slope is not None:
            assert c == pytest.approx(r_w**2 * slope, rel=1e-5)
        r = modal_analysis(p, contact=op)
        lam = (-c / J + 1j * math.sqrt(8 * k / J - (c / J) ** 2)) / 2 if (c / J) ** 2 < 8 * k / J else None
        if lam is not None:
            assert r.eigenvalues[1][0] == pytest.approx(lam, rel=1e-9)
            assert (r.damping_ratio[1] < 0) == (c < 0)
            assert bool(r.stable[1]) == (c >= 0)
        # the rigid mode: roots 0 and -2c/(2J)
        np.testing.assert_allclose(
            sorted(r.eigenvalues[0].real), sorted([0.0, -c / J]), atol=1e-6 * abs(c / J)
        )
        assert bool(r.stable[0]) == (c >= 0)


def test_contact_rising_branch_damps_the_low_modes(default):
    """docs/theory/modal.md: dry, linear creep region at 86 km/h overdamps the axle mode."""
    r0 = modal_analysis(default)
    r = modal_analysis(default, contact=OperatingPoint(86 / 3.6, 0.0, 0.0))
    assert r.contact[0].damping == pytest.approx(2.0e5, rel=0.02)  # docs/theory/adhesion.md: about 2e5 per wheel
    assert r.stable.all()
    assert r.damping_ratio[1] > 0.1  # drive mode strongly damped
    assert r.damping_ratio[2] > 1.0 and r.damped_frequency_hz[2] == 0.0  # axle mode overdamped
    # the 300-2200 Hz modes are hardly touched (within 0.2 % of ζ change in absolute terms)
    np.testing.assert_allclose(r.damping_ratio[3:], r0.damping_ratio[3:], atol=2e-3)
    np.testing.assert_allclose(r.damped_frequency_hz[3:], r0.damped_frequency_hz[3:], rtol=3e-3)


def test_contact_beyond_the_peak_is_unstable(default):
    v = 86 / 3.6
    r = modal_analysis(default, contact=OperatingPoint(v, 1.0, 1.0, "dry", "dry"))
    assert all(d.slope < 0 for d in r.contact)
    assert not r.stable[1] and not r.stable[2]
    assert r.damping_ratio[1] < 0 and r.damping_ratio[2] < 0
    assert r.stable[3:].all()
    assert not r.stable[0]  # the whole drive runs away: macro-slip


def test_contact_at_the_peak_is_like_no_contact(default):
    v = 86 / 3.6
    w_peak, _ = adhesion_peak(default.contact, "dry", v)
    r0 = modal_analysis(default)
    r = modal_analysis(default, contact=OperatingPoint(v, w_peak, w_peak))
    # slope ~ 0 at the peak (grid-located, |dF/dw| < 1 N·s/m against 5e5 at w = 0)
    assert all(abs(d.slope) < 1.0 for d in r.contact)
    np.testing.assert_allclose(r.damping_ratio[1:], r0.damping_ratio[1:], atol=1e-5)


def test_contact_is_the_same_on_either_side(default):
    op = OperatingPoint(60 / 3.6, 0.05, 1.2, "dry", "wet")
    rw = modal_analysis(default, side="wheelset", contact=op)
    rm = modal_analysis(default, side="motor", contact=op)
    np.testing.assert_allclose(rm.damping_ratio[1:], rw.damping_ratio[1:], rtol=1e-8)
    np.testing.assert_allclose(rm.damped_frequency_hz, rw.damped_frequency_hz, rtol=1e-8, atol=1e-9)


def test_numbering_stays_stable_with_contact(default):
    """Matched by MAC: the pinion mode keeps number 5 and its frequency under heavy contact damping."""
    r0 = modal_analysis(default)
    r = modal_analysis(default, contact=OperatingPoint(5.0, 0.0, 0.0))
    # the contact barely touches the motor-side modes (docs/theory/modal.md): same damped frequencies within 1 Hz
    assert r.damped_frequency_hz[4] == pytest.approx(r0.damped_frequency_hz[4], abs=0.5)
    assert r.damped_frequency_hz[4] == pytest.approx(569.3, abs=0.5)
    assert r.damped_frequency_hz[6] == pytest.approx(r0.damped_frequency_hz[6], abs=1.0)


def test_bad_input(default):
    with pytest.raises(InputError, match="side"):
        modal_analysis(default, side="gearbox")
    with pytest.raises(InputError, match="unknown friction condition 'icy'"):
        modal_analysis(default, contact=OperatingPoint(20.0, 0.0, 0.0, "icy"))
    with pytest.raises(InputError, match="speed"):
        modal_analysis(default, contact=OperatingPoint(-1.0))


# -- JSON and CLI ---------------------------------------------------------------------------------


def test_to_dict_is_the_design_json(default):
    d = modal_analysis(default).to_dict()
    assert len(d["eigenfrequencies_hz"]) == 7
    m5 = d["modes"][4]
    assert m5["number"] == 5
    assert set(m5["shape"]) == {"R", "G1", "G2", "C2", "C1", "W2", "W1"}
    assert set(m5["strain_energy"]) == {"k_R", "k_mesh", "k_G2C2", "k_C2C1", "k_C1W2", "k_A"}
    assert {"frequency_hz", "damping_ratio", "damped_frequency_hz", "stable", "dominant_element"} <= set(m5)


def test_cli_modal_json(capsys):
    assert main(["modal", "--json"]) == 0
    out = capsys.readouterr().out
    d = json.loads(out)  # the whole of stdout is one JSON object
    assert d["modes"][0]["number"] == 1
    assert d["modes"][0]["damping_ratio"] is None  # NaN -> null
    assert d["eigenfrequencies_hz"][4] == pytest.approx(569.4, abs=0.05)


def test_cli_modal_contact_json(capsys):
    args = ["modal", "--json", "--side", "motor", "--speed", "86", "--slip-W1", "1", "--slip-W2", "1"]
    assert main(args) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["side"] == "motor"
    assert [m["stable"] for m in d["modes"]][:3] == [False, False, False]
    assert d["contact"]["wheels"][0]["condition"] == "dry"


def test_cli_modal_text_and_errors(capsys):
    assert main(["modal"]) == 0
    out = capsys.readouterr().out
    assert "569.37" in out and "k_mesh" in out
    assert main(["modal", "--speed", "50", "--condition-W1", "icy"]) == 2
    err = capsys.readouterr().err
    assert "icy" in err and "Traceback" not in err
    assert main(["modal", "--slip-W1", "1"]) == 2
    assert "--speed" in capsys.readouterr().err
