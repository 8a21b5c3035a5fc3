"""Whole-range findings of the resonance report, computed from the Campbell diagram of the run's parameters."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from raildrive.analysis.campbell import ExcitationLine
from raildrive.design import design_stiffness
from raildrive.parameters import load_params
from raildrive.report.resonance import whole_range_bullets
from raildrive.reproduce.resonance_range import whole_range

LINE = ExcitationLine("f_PWM-3f1", "pwm-torque", 1, -3)


@pytest.fixture(scope="module")
def default():
    return load_params()


@pytest.fixture(scope="module")
def found(default):
    return whole_range(default, LINE, [0.85, 1.0, 1.2], [], runs=False)


def test_the_85_percent_drive_meets_the_resonance_above_86_kmh(default, found):
    """At 85 % of k_R the 5th mode falls (f5 ∝ roughly k_R^0.13 here), so f_PWM - 3f1, falling with speed, meets
    it later: inside 0-86 km/h there is no crossing (the study's "removed"), over 0-200 km/h there is one. The
    value follows from f_PWM - 3 f1(v) = f5(0.85 k_R) with f1 affine in v below the power limit."""
    from raildrive.design.metrics import eigenfrequencies
    from raildrive.parameters import with_overrides

    assert found.crossings_study_kmh[0.85] == []
    (v85,) = found.crossings_kmh[0.85]
    (v100,) = found.crossings_kmh[1.0]
    assert found.crossings_study_kmh[1.0] == [pytest.approx(v100)]
    assert v100 == pytest.approx(84.29, abs=0.01)
    assert v85 == pytest.approx(92.0, abs=0.05)  # 92 km/h instead of the 84 km/h inside the study's range
    k0 = default.drivetrain.springs["k_R"].stiffness
    f5 = eigenfrequencies(with_overrides(default, {"drivetrain.springs.k_R.stiffness": 0.85 * k0}))[4]
    # by hand: f1 = 2.190 Hz/(m/s) v + 0.6015 Hz (test_campbell's hand values)
    f1_star = (default.inverter.f_carrier - f5) / 3
    v_hand = (f1_star - 0.6015) / (2 * 4.3 / (2 * 3.141592653589793 * 0.625)) * 3.6
    assert v85 == pytest.approx(v_hand, abs=0.01)
    assert found.first_beyond_study(0.85) == pytest.approx(v85)
    assert found.first_beyond_study(1.2) is None  # 76 km/h: inside the study's range


def test_report_sentences(default, found):
    design = design_stiffness(default, "k_R", excitation=None, n_ratios=21)
    rep = SimpleNamespace(params=default, whole_range=found)
    found.design_whole = found.design_study = design
    text = "\n".join(whole_range_bullets(rep))
    assert "With k_R at 85% of nominal, f_PWM-3f1 crosses the 5th eigenfrequency at **92.0 km/h**" in text
    assert "instead of 84.3 km/h" in text and "holds only up to 86 km/h" in text
    assert "f_z × mode 5 (569 Hz, k_mesh) at 93.6 km/h" in text  # the mesh line over the pinion mode
    assert "2f_z (mesh) × mode 6 at 89.5" in text  # in the 83-96 km/h band
    assert "recommends for 0–86 km/h" in text and "for 0–200 km/h" in text
    d = found.to_json()
    assert d["speed_max_kmh"] == pytest.approx(200.0)
    assert {c["line"] for c in d["mesh_crossings"]} == {"f_z", "2f_z", "3f_z"}
