"""Campbell diagram: supply frequency, line formulas and crossing speeds against hand computations."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from raildrive.analysis.campbell import (
    STUDY_SPEED_MAX,
    ExcitationLine,
    LineCurve,
    campbell_diagram,
    excitation_lines,
    line_label,
    mesh_lines,
    roman,
    slip_frequency,
    supply_frequency,
)
from raildrive.analysis.modal import modal_analysis
from raildrive.cli.main import main
from raildrive.errors import InputError
from raildrive.parameters import load_params, with_overrides

# Hand values of the default set (bobo-6400kw): p = 2, i = 4.3, r = 0.625 m, R_2 = 0.025 Ω,
# psi_2 = 4.2 Wb, T_max = 8000 N·m, P_max = 1.6 MW, base speed 199 rad/s, f_PWM = 725 Hz.
P, I_GEAR, R_WHEEL, R_2, PSI, T_MAX, P_MAX, W_BASE, F_C = (
    2,
    4.3,
    0.625,
    0.025,
    4.2,
    8000.0,
    1.6e6,
    199.0,
    725.0,
)
F_SLIP_RATED = (2 / 3) * R_2 * T_MAX / (P * PSI**2) / (2 * math.pi)  # 0.6015 Hz
HZ_PER_MS = P * I_GEAR / (2 * math.pi * R_WHEEL)  # 2.190 Hz of f1 per m/s


@pytest.fixture(scope="module")
def default():
    return load_params()


@pytest.fixture(scope="module")
def diagram(default):
    """The study's range, 0-86 km/h (below the power limit: crossings in closed form)."""
    return campbell_diagram(default, speed_max=STUDY_SPEED_MAX)


# -- supply frequency -----------------------------------------------------------------------------


def test_supply_frequency_at_86_kmh(default):
    v = 86 / 3.6
    omega_R = I_GEAR * v / R_WHEEL  # 164.4 rad/s: below base speed and below P/T = 200 rad/s
    f1 = P * omega_R / (2 * math.pi) + F_SLIP_RATED
    assert supply_frequency(default, v) == pytest.approx(f1, rel=1e-12)
    assert f1 == pytest.approx(52.92, abs=0.01)  # docs/parameters.md: 52.9 Hz at 86 km/h, 8 kN·m


def test_supply_frequency_power_limit_and_field_weakening(default):
    v = 200 / 3.6
    omega_R = I_GEAR * v / R_WHEEL  # 382 rad/s
    T = P_MAX / omega_R
    psi = PSI * W_BASE / omega_R
    f_slip = (2 / 3) * R_2 * T / (P * psi**2) / (2 * math.pi)
    assert slip_frequency(default, v) == pytest.approx(f_slip, rel=1e-12)
    assert supply_frequency(default, v) == pytest.approx(P * omega_R / (2 * math.pi) + f_slip, rel=1e-12)
    # 195 rad/s: rated flux and full torque (8000 x 195 < 1.6e6 W)
    assert slip_frequency(default, 195 * R_WHEEL / I_GEAR) == pytest.approx(F_SLIP_RATED, rel=1e-12)
    # 199.5 rad/s: flux weakened by 199/199.5, torque still full (8000 x 199.5 < 1.6e6 W)
    f_fw = F_SLIP_RATED * (199.5 / W_BASE) ** 2
    assert slip_frequency(default, 199.5 * R_WHEEL / I_GEAR) == pytest.approx(f_fw, rel=1e-12)


def test_supply_frequency_vectorised_and_given_torque(default):
    v = np.array([0.0, 5.0, 23.0, 40.0, 60.0])
    f = supply_frequency(default, v)
    assert f.shape == v.shape
    np.testing.assert_allclose(f, [supply_frequency(default, x) for x in v], rtol=1e-14)
    assert supply_frequency(default, 0.0) == pytest.approx(F_SLIP_RATED, rel=1e-12)  # standstill, full torque
    # the slip is proportional to the torque at rated flux; zero torque: f1 = p omega_R / 2 pi
    assert slip_frequency(default, 10.0, torque=4000.0) == pytest.approx(F_SLIP_RATED / 2, rel=1e-12)
    assert supply_frequency(default, 10.0, torque=0.0) == pytest.approx(HZ_PER_MS * 10.0, rel=1e-12)


# -- lines ----------------------------------------------------------------------------------------


def test_line_labels_and_formulas():
    assert line_label(1, 3) == "f_PWM+3f1"
    assert line_label(2, -6) == "2f_PWM-6f1"
    assert line_label(2, 0) == "2f_PWM"
    assert line_label(0, 3) == "3f1"
    assert line_label(1, -1) == "f_PWM-f1"
    f1 = 50.0
    assert ExcitationLine("f_PWM+3f1", "pwm-torque", 1, 3).frequency(f1, F_C) == pytest.approx(875.0)
    assert ExcitationLine("2f_PWM-6f1", "pwm-torque", 2, -6).frequency(f1, F_C) == pytest.approx(1150.0)
    assert ExcitationLine("3f1", "harmonic", 0, 3).frequency(f1, F_C) == pytest.approx(150.0)
    # a lower sideband below zero folds to its magnitude
    assert ExcitationLine("f_PWM-9f1", "pwm-torque", 1, -9).frequency(100.0, F_C) == pytest.approx(175.0)


def test_line_families():
    torque = {(ln.carrier_multiple, ln.f1_multiple) for ln in excitation_lines(["pwm-torque"])}
    # m odd: ±3(2j+1) f1; m even: 6j f1 including j = 0 (docs/theory/campbell.md)
    assert torque == {(1, -3), (1, 3), (1, -9), (1, 9), (2, 0), (2, -6), (2, 6),
                      (3, -3), (3, 3), (3, -9), (3, 9)}  # fmt: skip
    current = {(ln.carrier_multiple, ln.f1_multiple) for ln in excitation_lines(["pwm-current"])}
    # Eq. (18): k odd, ±2l f1; Eq. (19): m even, ±(2n+1) f1
    assert current == {(1, -2), (1, 2), (1, -4), (1, 4), (2, -1), (2, 1), (2, -3), (2, 3),
                       (3, -2), (3, 2), (3, -4), (3, 4)}  # fmt: skip
    harmonic = [ln.label for ln in excitation_lines(["harmonic"])]
    assert harmonic == ["3f1", "6f1"]
    assert {ln.kind for ln in excitation_lines()} == {"pwm-torque", "pwm-current", "harmonic"}
    with pytest.raises(InputError, match="unknown line kind"):
        excitation_lines(["voltage"])


def test_roman():
    assert [roman(n) for n in (1, 4, 5, 9, 14, 40)] == ["I", "IV", "V", "IX", "XIV", "XL"]


# -- crossings ------------------------------------------------------------------------------------


def test_fifth_mode_crossing_by_hand(default, diagram):
    """f_PWM - 3 f1 = f5 solved by hand: the pinion resonance late in the run (the study's III)."""
    f5 = modal_analysis(default).frequency_hz[4]
    f1_star = (F_C - f5) / 3
    v_star = (f1_star - F_SLIP_RATED) / HZ_PER_MS
    hits = [r for r in diagram.resonances if r.mode == 5 and r.line.label == "f_PWM-3f1"]
    assert len(hits) == 1
    assert hits[0].speed == pytest.approx(v_star, rel=1e-12)
    assert hits[0].speed * 3.6 == pytest.approx(84.29, abs=0.01)
    assert hits[0].f1_hz == pytest.approx(f1_star, rel=1e-12)
    assert hits[0].element == "k_mesh" and hits[0].line.kind == "pwm-torque"


def test_seventh_mode_crossing_by_hand(default, diagram):
    """3 f_PWM + 3 f1 = f7 (the study's V: seventh eigenfrequency, third carrier multiple)."""
    f7 = modal_analysis(default).frequency_hz[6]
    v_star = ((f7 - 3 * F_C) / 3 - F_SLIP_RATED) / HZ_PER_MS
    (hit,) = [r for r in diagram.resonances if r.mode == 7 and r.line.label == "3f_PWM+3f1"]
    assert hit.speed == pytest.approx(v_star, rel=1e-12)


def test_every_resonance_is_a_crossing_in_speed_order(default, diagram):
    speeds = [r.speed for r in diagram.resonances]
    assert speeds == sorted(speeds)
    assert [r.label for r in diagram.resonances] == [roman(k + 1) for k in range(len(speeds))]
    for r in diagram.resonances:
        f_line = r.line.frequency_at(default, r.speed)[0]
        assert f_line == pytest.approx(r.frequency_hz, rel=1e-10)
        assert 0.0 <= r.speed <= 86 / 3.6
    # each (line, mode) pair crosses at most once when f1 rises monotonically and no line folds
    pairs = [(r.line.label, r.mode) for r in diagram.resonances]
    assert len(pairs) == len(set(pairs))


def test_crossings_counted_on_a_fine_grid(default, diagram):
    """Independent count: sign changes of line - eigenfrequency on a 20 000-point grid."""
    v = np.linspace(0.0, 86 / 3.6, 20001)
    count = 0
    assert {ln.kind for ln in diagram.lines} == {"pwm-torque", "pwm-current", "harmonic", "mesh"}
    for ln in diagram.lines:
        fr = ln.frequency_at(default, v)
        for fe in diagram.eigenfrequencies_hz:
            count += int(np.count_nonzero(np.diff(np.sign(fr - fe)) != 0))
    assert count == len(diagram.resonances)


def test_brentq_crossings_where_the_slip_varies(default):
    """Above 200 rad/s the power limit changes the slip: roots come from brentq, still exact."""
    r = campbell_diagram(default, speed_max=200 / 3.6, lines=["pwm-torque"])
    assert any(res.speed * I_GEAR / R_WHEEL > P_MAX / T_MAX for res in r.resonances)
    for res in r.resonances:
        f_line = res.line.frequency(supply_frequency(default, res.speed), F_C)
        assert f_line == pytest.approx(res.frequency_hz, rel=1e-10)
    # below the power limit the numerical root agrees with the closed form
    r86 = campbell_diagram(default, speed_max=STUDY_SPEED_MAX, lines=["pwm-torque"])
    for a in r86.resonances:
        (b,) = [x for x in r.resonances if x.line == a.line and x.mode == a.mode and x.speed <= 86 / 3.6]
        assert b.speed == pytest.approx(a.speed, rel=1e-10)


def test_near_miss(default):
    """Put f_PWM - 3 f1 at 86 km/h 1 % above f5: no crossing, a near miss at 86 km/h."""
    f5 = modal_analysis(default).frequency_hz[4]
    f1_end = supply_frequency(default, 86 / 3.6)
    p = with_overrides(default, {"inverter.f_carrier": 1.01 * f5 + 3 * f1_end})
    line = ExcitationLine("f_PWM-3f1", "pwm-torque", 1, -3)
    r = campbell_diagram(p, speed_max=STUDY_SPEED_MAX, lines=[line], margin=0.03)
    assert r.resonances == ()
    (miss,) = [m for m in r.near_misses if m.mode == 5]
    assert miss.relative_distance == pytest.approx(0.01, rel=1e-9)
    assert miss.speed == pytest.approx(86 / 3.6, rel=1e-12)
    assert miss.closest_frequency_hz == pytest.approx(1.01 * f5, rel=1e-12)
    assert miss.crosses is False and miss.element == modal_analysis(p).dominant_element[4]
    r_tight = campbell_diagram(p, speed_max=STUDY_SPEED_MAX, lines=[line], margin=0.005)
    assert not [m for m in r_tight.near_misses if m.mode == 5]


def test_eigenfrequencies_are_the_elastic_modes(default, diagram):
    m = modal_analysis(default)
    assert diagram.mode_numbers == [2, 3, 4, 5, 6, 7]
    np.testing.assert_allclose(diagram.eigenfrequencies_hz, m.frequency_hz[1:], rtol=1e-14)
    assert diagram.elements == m.dominant_element[1:]


def test_bad_arguments(default):
    with pytest.raises(InputError, match="speed_max"):
        campbell_diagram(default, speed_max=0.0)
    with pytest.raises(InputError, match="margin"):
        campbell_diagram(default, margin=-0.1)


# -- JSON, CLI, figure ----------------------------------------------------------------------------


def test_default_range_is_the_vehicle_maximum_speed(default):
    d = campbell_diagram(default, lines=["harmonic"]).to_dict()
    assert default.vehicle.max_speed * 3.6 == pytest.approx(200.0, rel=1e-12)
    assert d["speeds_kmh"][0] == 0.0 and d["speeds_kmh"][-1] == pytest.approx(200.0, rel=1e-12)
    assert len(d["speeds_kmh"]) == 401  # 0.5 km/h steps
    assert np.diff(d["speeds_kmh"]).max() <= 0.5 + 1e-9
    narrow = campbell_diagram(default, speed_max=100 / 3.6, lines=["harmonic"]).to_dict()
    assert narrow["speeds_kmh"][-1] == pytest.approx(100.0) and len(narrow["speeds_kmh"]) == 201


def test_to_dict_is_the_design_json(diagram):
    d = diagram.to_dict()
    assert d["speeds_kmh"][0] == 0.0 and d["speeds_kmh"][-1] == pytest.approx(86.0)
    assert len(d["eigenfrequencies_hz"]) == 6
    line = d["lines"][0]
    assert set(line) == {"label", "kind", "frequency_hz"} and len(line["frequency_hz"]) == len(
        d["speeds_kmh"]
    )
    res = d["resonances"][0]
    assert {"label", "mode", "frequency_hz", "speed_kmh", "line", "kind", "element"} <= set(res)
    assert res["label"] == "I"


def test_cli_campbell_json_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["campbell", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)  # stdout is one JSON object and nothing else
    assert d["figure"] is None
    assert d["speeds_kmh"][-1] == pytest.approx(200.0)  # 0 -> the vehicle's maximum speed by default
    assert main(["campbell", "--json", "--speed-max", "86"]) == 0
    assert json.loads(capsys.readouterr().out)["speeds_kmh"][-1] == pytest.approx(86.0)
    assert any(r["mode"] == 5 and r["line"] == "f_PWM-3f1" for r in d["resonances"])
    assert list(tmp_path.iterdir()) == []


def test_cli_campbell_out_writes_png(capsys, tmp_path):
    out = tmp_path / "fig" / "campbell.png"
    assert main(["campbell", "--out", str(out), "--lines", "pwm-torque,harmonic", "--f-max", "700"]) == 0
    text = capsys.readouterr().out
    assert "resonances" in text and str(out) in text
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert oct(out.stat().st_mode & 0o777) == "0o644"
    assert [p.name for p in out.parent.iterdir()] == ["campbell.png"]  # no temporary file left


def test_label_spreading_keeps_the_gap_and_the_bounds():
    from raildrive.plotting.campbell import spread

    got = spread([10.0, 11.0, 12.0, 50.0, 99.0], 5.0, 0.0, 100.0)
    assert np.all(np.diff(got) >= 5.0 - 1e-12) and got[0] >= 0.0 and got[-1] <= 100.0
    assert got[3] == 50.0  # a label with room stays where it was asked for
    assert got[:3] == pytest.approx([10.0, 15.0, 20.0])
    assert spread([98.0, 99.0], 5.0, 0.0, 100.0) == pytest.approx([95.0, 100.0])  # pushed back from the top


def test_crowded_cluster_is_the_largest_linked_group():
    from raildrive.plotting.campbell import crowded_cluster

    pts = [(0.0, 0.0), (30.0, 0.0), (60.0, 5.0), (300.0, 0.0), (320.0, 0.0)]
    assert crowded_cluster(pts, gap=48.0) == [0, 1, 2]  # linked through its middle point
    assert crowded_cluster(pts[3:], gap=48.0) == []  # two points do not crowd


def test_campbell_figure_formats_by_suffix(default, tmp_path):
    from raildrive.plotting.campbell import plot_campbell

    r = campbell_diagram(default)
    heads = {"c.png": b"\x89PNG", "c.pdf": b"%PDF", "c.svg": b"<?xml"}
    for name, head in heads.items():
        assert plot_campbell(r, tmp_path / name).read_bytes()[: len(head)] == head


def test_cli_campbell_bad_input(capsys):
    assert main(["campbell", "--lines", "pwm-torque,voltage"]) == 2
    err = capsys.readouterr().err
    assert "voltage" in err and "Traceback" not in err
    assert main(["campbell", "--speed-max", "-5"]) == 2
    assert main(["campbell", "--set", "inverter.f_carrier=-1"]) == 2
    assert "inverter.f_carrier" in capsys.readouterr().err


# -- line families ---------------------------------------------------------------------------------

# The worked example of the default drive (z = 20/86, f_PWM = 725 Hz, modes 35.7, 75.9, 315, 569.4,
# 1088.4, 2191.9 Hz), with speeds to 0.1 km/h: f_PWM - 3f1 meets 569.4 Hz at 84.4 km/h, 2f_z meets
# 1088.4 Hz at 89.5, f_z meets 569.4 Hz at 93.6, f_z meets 1088.4 Hz at 178.9, 2f_z meets 2191.9 Hz at 180.2.
WORKED = [("f_PWM-3f1", 5, 84.4), ("2f_z", 6, 89.5), ("f_z", 5, 93.6), ("f_z", 6, 178.9), ("2f_z", 7, 180.2)]


@pytest.fixture(scope="module")
def whole(default):
    return campbell_diagram(default)  # 0 -> 200 km/h, every kind


@pytest.mark.parametrize("label, mode, v_kmh", WORKED)
def test_worked_example_crossings(default, whole, label, mode, v_kmh):
    """Tolerances: the example's speeds are rounded to 0.1 km/h (±0.05) and its mode values to 0.1 Hz, which
    moves a mesh crossing by at most 0.05/569.4 relative (0.01 km/h at 94 km/h). The inverter line there
    uses f1 = 0.6145 Hz per km/h (slip 1 %), the model's slip is 0.60 Hz at 8 kN·m: 0.08 Hz of f1, i.e.
    0.13 km/h; so 0.06 km/h for the mesh lines and 0.2 km/h for f_PWM - 3f1."""
    (hit,) = [r for r in whole.resonances if r.line.label == label and r.mode == mode]
    tol = 0.2 if label.startswith("f_PWM") else 0.06
    assert hit.speed * 3.6 == pytest.approx(v_kmh, abs=tol)
    # and exactly: a mesh line is k z1 i v / (2 pi r), so v = f_e 2 pi r / (k z1 i)
    if label.endswith("f_z"):
        k = 1 if label == "f_z" else int(label[0])
        f_e = modal_analysis(default).frequency_hz[mode - 1]
        assert hit.speed == pytest.approx(f_e * 2 * math.pi * R_WHEEL / (k * 20 * I_GEAR), rel=1e-10)
        assert hit.line.kind == "mesh"


def test_mesh_lines_are_tooth_mesh_kinematics(default):
    v = np.array([0.0, 86 / 3.6, 200 / 3.6])
    f_z, f_2z, f_3z = mesh_lines(default, v)
    f_w = v / (2 * math.pi * R_WHEEL)
    np.testing.assert_allclose(f_z.frequency_hz, 86 * f_w, rtol=1e-14)  # z1 f_p = z2 f_wheel
    np.testing.assert_allclose(f_2z.frequency_hz, 2 * 86 * f_w, rtol=1e-14)
    assert [c.label for c in (f_z, f_2z, f_3z)] == ["f_z", "2f_z", "3f_z"] and f_3z.kind == "mesh"
    assert f_z.frequency_hz[1] == pytest.approx(523.2, abs=0.05)  # the worked example at 86 km/h
    assert f_z.frequency_hz[2] == pytest.approx(1216.7, abs=0.05)  # and at 200 km/h


def _curved_family(params, v):
    """A continuous line that is not affine (f = 100 + 0.5 v²) and one that exists only above 20 m/s."""
    v = np.asarray(v, dtype=float)
    return [
        LineCurve("curve", "sensor", 100.0 + 0.5 * v**2),
        LineCurve("late", "dc-link", np.where(v > 20.0, 10.0 * v, np.nan)),
    ]


def _step_family(params, v):
    """A line that steps from 300 Hz to 330 Hz at 30 m/s: it jumps over the 315 Hz mode, never meets it."""
    v = np.asarray(v, dtype=float)
    return [LineCurve("step", "pwm-torque", np.where(v < 30.0, 300.0, 330.0))]


def test_family_crossings_refined_by_brentq(default):
    f_e = modal_analysis(default).frequency_hz
    r = campbell_diagram(default, lines=[], families=[_curved_family], n_speeds=41)
    curve = [x for x in r.resonances if x.line.label == "curve"]
    # 100 + 0.5 v² = f_e on 0..55.6 m/s: the modes 315.0, 569.4 and 1088.4 Hz
    want = sorted(math.sqrt(2 * (f - 100.0)) for f in f_e if 100.0 < f < 100.0 + 0.5 * (200 / 3.6) ** 2)
    assert [x.speed for x in curve] == pytest.approx(want, rel=1e-10)  # exact, although the grid has 41 points
    late = [x for x in r.resonances if x.line.label == "late"]  # 10 v = 315 at 31.5 m/s, 569.4 at 56.9 (beyond)
    assert [x.speed for x in late] == pytest.approx([f_e[3] / 10.0], rel=1e-10)
    assert late[0].line.kind == "dc-link"
    d = r.to_dict()
    (late_json,) = [ln for ln in d["lines"] if ln["label"] == "late"]
    assert late_json["frequency_hz"][0] is None and late_json["frequency_hz"][-1] == pytest.approx(555.6, abs=0.1)
    json.dumps(d, allow_nan=False)  # no NaN in the JSON


def test_a_step_of_a_line_is_not_a_crossing(default):
    r = campbell_diagram(default, lines=[], families=[_step_family], n_speeds=41, margin=0.05)
    assert r.resonances == ()
    (miss,) = [m for m in r.near_misses if m.mode == 4]  # 300 Hz is 4.8 % away, 330 Hz 4.8 %: margin 5 %
    assert miss.line.label == "step" and miss.crosses is False


def test_kinds_select_the_families(default):
    r = campbell_diagram(default, lines=["mesh"], speed_max=100 / 3.6)
    assert [ln.label for ln in r.lines] == ["f_z", "2f_z", "3f_z"]
    assert {x.line.label for x in r.resonances if x.mode == 5} == {"f_z", "2f_z", "3f_z"}
    with pytest.raises(InputError, match="unknown kind"):
        campbell_diagram(default, lines=[], families=[lambda p, v: [LineCurve("x", "voltage", v)]])


def test_tooth_ratio_must_be_the_gear_ratio(default, capsys):
    p = with_overrides(default, {"drivetrain.gear_mesh.teeth_pinion": 23, "drivetrain.gear_mesh.teeth_gear": 99})
    assert p.drivetrain.gear_mesh.tooth_ratio == pytest.approx(4.3043, abs=1e-4)  # within 0.2 % of 4.3
    with pytest.raises(Exception, match="tooth ratio 86/21"):
        with_overrides(default, {"drivetrain.gear_mesh.teeth_pinion": 21})
    assert main(["campbell", "--set", "drivetrain.gear_mesh.teeth_gear=90"]) == 2
    err = capsys.readouterr().err
    assert "gear_mesh" in err and "90/20" in err and "Traceback" not in err
