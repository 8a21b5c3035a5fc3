"""``raildrive reproduce resonance --quick``: the PWM resonance of the 5th eigenfrequency and the k_R study.

One quick run (3 stiffness points, accelerations from 66 km/h, 1.5 s constant-speed runs; about 10 s)
is shared by the tests. Independent references: the modal analysis (eigenfrequencies of every case),
the closed-form supply frequency f1 = p i v / 2 pi r + f_slip (the exciting line's frequency), the
single-mode quasi-static response (the amplitude of every case), the torque lines of a three-phase machine
(docs/theory/inverter.md: current sidebands against torque lines). The report is checked against the run's
own numbers, and against records changed on purpose (other parameters, other amplitudes): its verdicts must
follow them.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import stat

import pytest

from cli_helpers import check_figure_labels, run_cli
from raildrive.analysis.modal import modal_analysis
from raildrive.parameters import with_overrides
from raildrive.report.resonance import study_rows, write_report
from raildrive.reproduce import resonance as study
from raildrive.reproduce.resonance_record import StiffnessCase

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The quick run through the command line, with the record the command made (captured on its way)."""
    out = tmp_path_factory.mktemp("reproduce") / "res"
    made = {}
    original = study.reproduce_resonance

    def capture(*args, **kwargs):
        made["rep"] = original(*args, **kwargs)
        return made["rep"]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(study, "reproduce_resonance", capture)
        made["unlabelled"] = check_figure_labels(mp)  # every axis of every figure is labelled
        code, stdout, stderr = run_cli(["reproduce", "resonance", "--quick", "--out", str(out), "--json"])
    assert code == 0, stderr
    return out, json.loads(stdout), made["rep"], made["unlabelled"]


@pytest.fixture(scope="module")
def run(quick):
    return quick[0], quick[1]


@pytest.fixture(scope="module")
def record(quick):
    return quick[2]


@pytest.fixture(scope="module")
def default(params):
    return params


def test_json_has_the_contract_keys(run):
    _, d = run
    assert set(d["resonance"]) >= {"frequency_hz", "time_s", "speed_kmh", "line", "magnitude_nm"}
    assert [round(h["speed_kmh"]) for h in d["harmonics_vs_speed"]] == [10, 25, 52, 75, 86]
    for h in d["harmonics_vs_speed"]:
        assert all(set(ln) >= {"label", "frequency_hz", "magnitude_nm"} for ln in h["lines"])
    assert [s["ratio"] for s in d["stiffness_study"]] == [0.85, 1.0, 1.2]
    assert all(set(s) >= {"ratio", "eigenfrequency_5_hz", "magnitude_nm"} for s in d["stiffness_study"])


def test_resonance_at_the_fifth_eigenfrequency_excited_by_f_pwm_minus_3f1(run, default):
    _, d = run
    r = d["resonance"]
    f5 = modal_analysis(default).frequency_hz[4]
    # the window's FFT has 0.8 Hz bins; the response follows the line through f5, so the peak lies
    # within a few Hz of f5 (the study: 568 Hz against a 5th eigenfrequency "close" to it)
    assert r["frequency_hz"] == pytest.approx(f5, abs=3.0)
    assert r["line"] == "f_PWM-3f1"
    # the line at that moment from the closed-form supply frequency at the run's speed (no wheel slip:
    # the creep of 8 kN·m is < 0.1 % of the speed); it crosses f5 exactly at 84.3 km/h
    m, c = default.motor, default.control
    v = r["speed_kmh"] / 3.6
    f1 = m.pole_pairs * default.drivetrain.gear_ratio * v / (2 * math.pi * default.vehicle.wheel_radius) + (
        2 / 3
    ) * m.R_2 * c.torque_max / (m.pole_pairs * c.psi_2_rated**2) / (2 * math.pi)
    assert r["line_frequency_hz"] == pytest.approx(default.inverter.f_carrier - 3 * f1, abs=0.5)
    assert 83.0 <= r["speed_kmh"] <= 86.0


def test_every_case_has_the_modal_eigenfrequency(run, default):
    _, d = run
    k0 = default.drivetrain.springs["k_R"].stiffness
    for s in d["stiffness_study"]:
        p = with_overrides(default, {"drivetrain.springs.k_R.stiffness": s["ratio"] * k0})
        assert s["eigenfrequency_5_hz"] == pytest.approx(modal_analysis(p).frequency_hz[4], rel=1e-9)
    assert d["stiffness_study"][0]["eigenfrequency_5_hz"] < 560.0  # the study's "under 560 Hz" at 85 %


def test_amplitudes_follow_the_single_mode_quasi_static_response(run):
    """Sweep rate << (zeta w5)², so the oscillation follows the steady-state response to the line."""
    _, d = run
    for s in d["stiffness_study"]:
        # 10 %: the estimate keeps one mode and interpolates the line magnitude linearly between the
        # constant-speed runs (75 and 86 km/h); measured deviations are within 5 %
        assert s["envelope_nm"] == pytest.approx(s["quasi_static_nm"], rel=0.10)


def test_resonance_falls_by_half_at_85_percent_of_k_r(run):
    """Done-criterion that holds (under the calibrated damping, zeta5 = 1.07 %): amplitude at 85 % <= half."""
    _, d = run
    s85, s100 = d["stiffness_study"][0], d["stiffness_study"][1]
    assert s85["envelope_nm"] <= 0.5 * s100["envelope_nm"]
    assert d["criteria"]["envelope"]["half_at_85"] is True


def test_stiffening_lowers_the_resonance_but_does_not_halve_it(run):
    """raildrive's physics against the study: at 120 % the line crosses f5 at 76 km/h, where it is weaker
    only as a power of the speed, so the amplitude stays well above half (documented in the report)."""
    _, d = run
    s100, s120 = d["stiffness_study"][1], d["stiffness_study"][2]
    assert s120["envelope_nm"] < s100["envelope_nm"]
    assert s120["envelope_nm"] > 0.5 * s100["envelope_nm"]
    assert s120["campbell_crossings_kmh"] and s120["campbell_crossings_kmh"][0] < 80.0


def test_current_sidebands_are_absent_from_the_torque(run):
    _, d = run
    top = {ln["label"]: ln for ln in d["harmonics_vs_speed"][-1]["lines"]}
    assert top["f_PWM-2f1"]["motor_torque_nm"] < 0.01 * top["f_PWM-3f1"]["motor_torque_nm"]
    assert top["f_PWM-3f1"]["current_a"] < 0.05 * top["f_PWM-2f1"]["current_a"]
    assert top["3f1"]["motor_torque_nm"] < 0.01 * top["f_PWM-3f1"]["motor_torque_nm"]


FIGURE_NAME = re.compile(r"^[a-z0-9]+(-[a-z0-9]+)*\.png$")  # one scheme: lower case words joined by hyphens


def test_files_figures_report(run, default):
    out, d = run
    names = {p.name for p in out.iterdir()}
    for fig in (
        "fig11-campbell.png",
        "fig12-acceleration.png",
        "fig13-fft.png",
        "fig14-harmonics-vs-speed.png",
        "fig15-eigenfrequency-vs-stiffness.png",
        "fig16-torque-vs-stiffness.png",
        "fig17-magnitude-vs-stiffness.png",
        "evidence-current-vs-torque.png",
    ):
        assert fig in names
        path = out / fig
        assert path.read_bytes()[:8] == PNG
        assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert all(FIGURE_NAME.match(n) for n in names if n.endswith(".png")), sorted(names)
    assert not [n for n in names if n.endswith(".tmp")]
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "| quantity | study (section 3.1) | raildrive (this run) | agreement |" in report
    # the run's own numbers, the 5th eigenfrequency computed here by the modal analysis
    r = d["resonance"]
    assert f"{modal_analysis(default).frequency_hz[4]:.1f} Hz (undamped" in report
    assert f"**{r['frequency_hz']:.1f} Hz**" in report and f"**{r['time_s']:.2f} s**" in report
    for s in d["stiffness_study"]:
        assert f"| {s['ratio']:.0%} | {s['stiffness_nm_per_rad']:.3g} | {s['eigenfrequency_5_hz']:.1f} |" in report
    # the verdicts follow the run's criteria, with the tolerance that decides them
    env = d["criteria"]["envelope"]
    s85 = d["stiffness_study"][0]
    rel85 = s85["envelope_nm"] / d["stiffness_study"][1]["envelope_nm"]
    word = "agrees" if env["half_at_85"] else "disagrees"
    assert f"{word} (amplitude {rel85:.2f} of nominal {'≤' if env['half_at_85'] else '>'} 0.5)" in report
    assert "Where the run differs from the study" in report
    assert "PHYSICS.md" not in report and "VEHICLE.md" not in report
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(d))

def test_every_axis_of_every_figure_is_labelled(quick):
    figures = quick[3]
    assert figures["figures"] >= 8  # the check saw the report's figures
    assert figures["unlabelled"] == []


def _report(rep, tmp_path, name="report.md") -> str:
    return write_report(rep, tmp_path / name).read_text(encoding="utf-8")


def _with_envelope(rep, ratio: float, relative: float):
    """The record with the amplitude of one stiffness case set to ``relative`` times the nominal one."""
    ref = rep.reference.envelope
    cases = [dataclasses.replace(c, envelope=relative * ref) if abs(c.ratio - ratio) < 1e-9 else c
             for c in rep.stiffness]
    return dataclasses.replace(rep, stiffness=cases)


def test_report_says_which_parameters_it_ran(record, tmp_path):
    """The same record with other parameters: the report names them and drops the shipped set's calibration."""
    assert study.shipped_set(record.params) == "bobo-6400kw"
    text = _report(record, tmp_path, "a.md")
    assert "(as shipped)" in text and "whose chain was calibrated" in text and "f_PWM = 725 Hz" in text
    other = with_overrides(
        record.params, {"inverter.f_carrier": 700.0, "drivetrain.springs.k_mesh.damping_ratio": 0.05}
    )
    assert study.shipped_set(other) is None
    changed = _report(dataclasses.replace(record, params=other, shipped_set=None), tmp_path, "b.md")
    assert "(changed by --params/--set)" in changed and "calibration of the shipped set does not apply" in changed
    assert "f_PWM = 700 Hz" in changed and "k_mesh = 0.05" in changed
    assert "whose chain was calibrated" not in changed


def test_stiffness_verdicts_follow_the_amplitudes(record, tmp_path):
    """One measure (the amplitude) decides the table's verdict and the text's conclusion, and both change
    with it: halved at 120 % -> agrees; above nominal at 120 % -> disagrees, and the text says so."""
    row = {r[0]: r[3] for r in study_rows(record)}
    key = "Resonance at 120% of k_tR (relative to nominal)"
    rel = record.case(1.2).envelope / record.reference.envelope
    assert row[key].startswith("partly" if rel > 0.5 else "agrees")
    halved = _with_envelope(record, 1.2, 0.4)
    assert {r[0]: r[3] for r in study_rows(halved)}[key].startswith("agrees")
    assert "reproduced in direction and in size" in _report(halved, tmp_path, "h.md")
    rising = _with_envelope(record, 1.2, 1.1)
    assert {r[0]: r[3] for r in study_rows(rising)}[key].startswith("disagrees")
    text = _report(rising, tmp_path, "r.md")
    assert "does not fall monotonically" in text and "in direction" not in text
    not_removed = _with_envelope(record, 0.85, 0.6)
    assert "disagrees (amplitude 0.60 of nominal > 0.5)" in _report(not_removed, tmp_path, "n.md")


def test_damping_statement_follows_the_damping_sweep(record, tmp_path):
    """The damping item reads its threshold from the sweep: the same record with two synthetic damping sweeps."""

    def sweep(halves_up_to: float) -> list[StiffnessCase]:
        cases = []
        for zg, zm, z5 in ((0.02, 0.03, 0.0107), (0.02, 0.05, 0.0134), (0.05, 0.05, 0.0163)):
            for ratio in (0.85, 1.0, 1.2):
                env = (0.45 if z5 <= halves_up_to else 0.6) if ratio == 0.85 else 1.0
                base = record.case(ratio)
                cases.append(dataclasses.replace(
                    base, envelope=env * 100.0, extra={"zeta_k_G2C2": zg, "zeta_k_mesh": zm, "zeta_5": z5}))
        return cases

    a = _report(dataclasses.replace(record, damping=sweep(0.011)), tmp_path, "d1.md")
    assert "at most half for ζ5 ≤ 1.07% and not for ζ5 ≥ 1.34%" in a
    b = _report(dataclasses.replace(record, damping=sweep(0.015)), tmp_path, "d2.md")
    assert "at most half for ζ5 ≤ 1.34% and not for ζ5 ≥ 1.63%" in b
    c = _report(dataclasses.replace(record, damping=sweep(0.02)), tmp_path, "d3.md")
    assert "for every damping of the sweep (ζ5 up to 1.63%)" in c


@pytest.mark.parametrize(
    "argv, text",
    [
        (["--set", "drivetrain.springs.k_R.stiffness=-1"], "k_R"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_bad_input_exits_2(tmp_path, argv, text):
    code, _, err = run_cli(["reproduce", "resonance", "--quick", "--out", str(tmp_path / "x"), *argv])
    assert code == 2 and text in err


# -- the full run (about a minute on two cores): python -m pytest -q -m slow ------------------------------------


@pytest.mark.slow
def test_full_run_stiffness_and_damping_studies(tmp_path):
    """The full study: 11 stiffness points from standstill and the damping sweep. The amplitude (the report's
    measure) falls monotonically above nominal; the report's time verdict is made (not '--quick'); the
    damping statement comes from the sweep and holds the default set's own zeta5."""
    out = tmp_path / "full"
    code, stdout, stderr = run_cli(["reproduce", "resonance", "--out", str(out), "--json"])
    assert code == 0, stderr
    d = json.loads(stdout)
    ratios = [s["ratio"] for s in d["stiffness_study"]]
    assert ratios == [0.85, 0.90, 0.95, 1.00, 1.05, 1.10, 1.20, 1.35, 1.50, 1.75, 2.05]
    assert d["criteria"]["envelope"]["falls_with_stiffness_above_nominal"] is True
    assert 26.0 <= d["resonance"]["time_s"] <= 28.0  # the calibrated trailing load puts it "around 27 s"
    assert len(d["damping_sensitivity"]) == 18
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "not comparable" not in report and "**The 85 % result depends on the damping" in report
    for s in d["stiffness_study"]:
        # 10 %: the single-mode estimate (see test_amplitudes_follow_the_single_mode_quasi_static_response)
        assert s["envelope_nm"] == pytest.approx(s["quasi_static_nm"], rel=0.10)


def test_whole_range_findings_in_summary_and_report(run):
    """The run's own Campbell diagram to 200 km/h: the 85 % drive meets f_PWM - 3f1 at 92 km/h; the design tool's
    recommendation for 0-200 km/h is stated beside the one for 0-86 km/h."""
    out, d = run
    w = d["whole_range"]
    assert w["speed_max_kmh"] == pytest.approx(200.0) and w["line"] == "f_PWM-3f1"
    assert w["crossings_study_kmh"]["0.85"] == [] and w["crossings_kmh"]["0.85"] == [pytest.approx(92.0, abs=0.05)]
    assert w["design_whole_range"]["speed_range_kmh"] == [0.0, pytest.approx(200.0)]
    assert w["design_study_range"]["speed_range_kmh"] == [0.0, pytest.approx(86.0)]
    text = (out / "report.md").read_text()
    assert "## Over the whole speed range (0–200 km/h)" in text
    assert "crosses the 5th eigenfrequency at **92.0 km/h**" in text and "for 0–200 km/h:" in text
