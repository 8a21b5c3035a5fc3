"""``raildrive reproduce adhesion --quick``: standard vs improved protection, Figures 18-22, false alarms.

One quick run (the adhesion-loss comparison over 20 s, a 4-case sweep in this process, 20 s of normal running;
a few seconds) is shared by the tests. Independent references: the modal analysis (the oscillation runs at
the drive mode's frequency), the quasi-static creep curves (the wheelset holds exactly when the summed curves
carry the torque, checked against the adhesion peak of one wheel; the operating point against a bisection of
the summed curves written here), the press-fit arithmetic by hand, the TOML round trip of the generated
normal-running scenario against the shipped file, hand-made envelopes for the protection's outcome. The report
is checked against records changed on purpose (other parameters): its statements must follow them.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from importlib import resources

import numpy as np
import pytest

from cli_helpers import check_figure_labels, run_cli
from raildrive.analysis.modal import modal_analysis
from raildrive.cli.reproduce import _fit_text
from raildrive.models.adhesion import adhesion_peak, creep_curve
from raildrive.parameters import load_params, with_overrides
from raildrive.report.adhesion import outcome_text, write_report
from raildrive.reproduce import adhesion as study
from raildrive.reproduce.adhesion_checks import (
    NORMAL_RUNNING_HEADER,
    normal_running_scenario,
    press_fit_check,
    scenario_toml,
)
from raildrive.reproduce.adhesion_conditions import conditions_analysis, quasi_static_state
from raildrive.reproduce.adhesion_signals import DURATION_LEVEL, EDGE_S, EPISODE_GROWTH, protection_outcome
from raildrive.reproduce.adhesion_sweep import holds, slide_boundary
from raildrive.scenarios import load_scenario
from raildrive.scenarios.loader import validate_scenario

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The quick run through the command line, with the record the command made (captured on its way)."""
    out = tmp_path_factory.mktemp("reproduce") / "adh"
    made = {}
    original = study.reproduce_adhesion

    def capture(*args, **kwargs):
        made["rep"] = original(*args, **kwargs)
        return made["rep"]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(study, "reproduce_adhesion", capture)
        made["unlabelled"] = check_figure_labels(mp)  # every axis of every figure is labelled
        code, stdout, stderr = run_cli(
            ["reproduce", "adhesion", "--quick", "--workers", "0", "--out", str(out), "--json"]
        )
    assert code == 0, stderr
    return out, json.loads(stdout), made["rep"], made["unlabelled"]


@pytest.fixture(scope="module")
def run(quick):
    return quick[0], quick[1]


@pytest.fixture(scope="module")
def record(quick):
    return quick[2]


def test_json_has_the_contract_keys(run):
    _, d = run
    for name in ("standard", "improved"):
        assert set(d[name]) >= {"reaction_time_s", "peak_torsion_rad", "peak_axle_torque_nm"}
    assert set(d["oscillation_frequency_hz"]) == {"mechanical", "current"}
    assert d["amplitude_fits"] and all(
        set(f) >= {"configuration", "slope", "r2"} for f in d["amplitude_fits"]
    )
    assert set(d["false_alarms"]) >= {"simulated_s", "count"}


def test_files_are_written(run):
    out, d = run
    for name in ("report.md", "summary.json", "amplitude_fits.json"):
        assert (out / name).stat().st_size > 0
    for path in d["figures"].values():
        with open(path, "rb") as fh:
            assert fh.read(8) == PNG
    assert json.loads((out / "summary.json").read_text())["criteria"] == d["criteria"]
    report = (out / "report.md").read_text()
    assert "study vs raildrive" in report
    assert "issue" not in report and "PHYSICS.md" not in report and "VEHICLE.md" not in report
    names = {p.name for p in out.iterdir() if p.suffix == ".png"}
    assert names == {"fig18-axle-torsion.png", "fig19-current.png", "fig20-psd.png", "fig21-amplitude-relation.png",
                     "fig22-comparison.png", "detection-delays.png", "normal-running.png"}


def test_done_criteria(run):
    """The reproduction's criteria: 0.1 s earlier, peak torsion at least halved, frequencies within 2 Hz, no alarm."""
    _, d = run
    assert d["reaction_advance_s"] >= 0.1
    assert d["improved"]["peak_torsion_rad"] <= 0.5 * d["standard"]["peak_torsion_rad"]
    f = d["oscillation_frequency_hz"]
    assert abs(f["mechanical"] - f["current"]) <= 2.0
    assert d["false_alarms"]["count"] == 0 and d["false_alarms"]["simulated_s"] >= 19.9
    assert all(d["criteria"].values())
    assert d["improved"]["trigger"] == "current detector" and d["standard"]["trigger"] == "standard"

def test_every_axis_of_every_figure_is_labelled(quick):
    figures = quick[3]
    assert figures["figures"] >= 5  # the check saw the report's figures
    assert figures["unlabelled"] == []


def test_oscillation_is_the_drive_mode(run):
    """The self-excited oscillation runs at the drive mode of the free chain (within 1 Hz: the contact's net
    damping is near zero at the adhesion peak, so it hardly retunes the mode)."""
    _, d = run
    f2 = modal_analysis(load_params("bobo-6400kw")).frequency_hz[1]
    assert d["oscillation_frequency_hz"]["mechanical"] == pytest.approx(f2, abs=1.0)


def test_amplitude_fits_are_linear(run):
    _, d = run
    fits = {f["configuration"]: f for f in d["amplitude_fits"]}
    full = fits["fully-suspended, slip on W1 (right)"]
    assert full["slope"] > 0 and full["r2"] > 0.95
    # the detector's estimate at its detection lies within 30 % of the true axle amplitude in the run
    e = d["estimate_at_detection"]
    assert e["estimated_twist_rad"] == pytest.approx(e["true_twist_rad"], rel=0.3)


def test_bad_options_exit_2(tmp_path):
    assert run_cli(["reproduce", "adhesion", "--workers", "-1", "--out", str(tmp_path)])[0] == 2
    code, _, err = run_cli(
        ["reproduce", "adhesion", "--params", str(tmp_path / "missing.toml"), "--out", str(tmp_path)]
    )
    assert code == 2 and "missing.toml" in err


# -- library pieces ---------------------------------------------------------------------------------------


def test_wheelset_holds_exactly_up_to_twice_the_adhesion_peak():
    """Both wheels on the same curve: the summed creep force peaks at twice one wheel's peak."""
    p = load_params("bobo-6400kw")
    v = 86 / 3.6
    _, f_peak = adhesion_peak(p.contact, "dry", v)
    q = p.contact.wheels["W1"].wheel_load
    m_limit = 2 * f_peak * q * p.vehicle.wheel_radius / p.drivetrain.gear_ratio
    assert holds(p, v, 0.995 * m_limit)
    assert not holds(p, v, 1.005 * m_limit)  # 0.5 %: the grid of slip velocities resolves the peak to 0.1 %


def test_slide_boundary_is_where_the_wheelset_stops_holding():
    p = load_params("bobo-6400kw")
    hold = {"k_A": 1.0, "k_S": 0.4, "mu_0": 0.55, "A": 0.4, "B": 0.6}
    low = {"k_A": 1.0, "k_S": 0.4, "mu_0": 0.32, "A": 0.4, "B": 3.0}
    v, m = 86 / 3.6, 8000.0
    mu = slide_boundary(p, "W1", v, m, hold, low)

    def with_low(mu0):
        return with_overrides(
            p,
            {
                "contact.conditions.h": hold,
                "contact.conditions.l": dict(low, mu_0=mu0),
                "contact.wheels.W1.condition": "l",
                "contact.wheels.W2.condition": "h",
                "contact.wheels.W1.wheel_load": 95650.0,
                "contact.wheels.W2.wheel_load": 95650.0,
            },
        )

    assert holds(with_low(mu * 1.001), v, m) and not holds(with_low(mu * 0.999), v, m)


def test_press_fit_check():
    p = with_overrides(
        load_params("bobo-6400kw"), {"detector.press_fit_slip_torque": 120e3, "detector.safety_factor": 1.5}
    )
    c = press_fit_check(p, 60e3)
    assert c["allowed_nm"] == pytest.approx(80e3) and c["utilisation"] == pytest.approx(0.75) and c["ok"]
    assert not press_fit_check(p, 90e3)["ok"]


def test_normal_running_scenarios_are_valid_deterministic_and_the_shipped_one_is_current():
    a = normal_running_scenario("x", 20.0, 20.0, seed=4)
    assert a == normal_running_scenario("x", 20.0, 20.0, seed=4)
    assert a != normal_running_scenario("x", 20.0, 20.0, seed=5)
    sc = validate_scenario(a, "x")
    assert {e.wheel for e in sc.events if e.kind == "friction"} == {"W1", "W2"}
    gaps = np.diff(sorted(e.time for e in sc.events if e.kind == "friction" and e.wheel == "W1"))
    assert gaps.min() >= 0.3 - 1e-3 and gaps.max() <= 1.0 + 1e-3
    shipped = (resources.files("raildrive.scenarios") / "library" / "normal-running.toml").read_text()
    tree = normal_running_scenario("normal-running", 60.0, 86 / 3.6, seed=1)
    assert tomllib.loads(shipped) == tomllib.loads(scenario_toml(tree, NORMAL_RUNNING_HEADER))


# -- how the protections end ---------------------------------------------------------------------------


def test_the_comparison_runs_past_the_first_cut_and_says_how_it_ends(run):
    """The quick comparison runs 20 s after the change: both protections cut more than once (W1 stays on the
    contaminated rail), each episode of the improved one stays near its first peak, and the report says so."""
    out, d = run
    for name in ("standard", "improved"):
        o = d[name]["outcome"]
        assert o["simulated_after_event_s"] >= 18.0
        assert len(o["cuts_after_event_s"]) >= 2 and o["verdict"] == "recurs"
        assert o["cuts_after_event_s"][0] == pytest.approx(d[name]["reaction_time_s"], abs=1e-9)
    peaks = d["improved"]["outcome"]["episode_peaks_rad"]
    assert max(peaks[1:]) <= (1 + EPISODE_GROWTH) * peaks[0]
    assert max(peaks) < 0.5 * max(d["standard"]["outcome"]["episode_peaks_rad"])
    report = (out / "report.md").read_text()
    assert "**How it ends.**" in report and "does not end the oscillation" in report


class _Run:
    """A hand-made run: an envelope and the protection's torque limit on one time base."""

    def __init__(self, t, env, limited):
        from raildrive.reproduce.adhesion_signals import OscillationSignals

        self.t = t
        self.channels = {"M_lim": np.where(limited, 4800.0, 8000.0)}
        z = np.zeros_like(t)
        self.signals = OscillationSignals(t, z, env, z, z, z, z, None, 1.0 / (t[1] - t[0]))

    def time_of(self, _name):
        return self.t

    def __getitem__(self, name):
        return self.channels[name]


def _episodes(peaks, cuts, tail=0.0, end=30.0):
    """Envelope growing exponentially to ``peaks[k]`` at ``cuts[k]``, zero after each cut, and growing to ``tail``
    after the last cut."""
    t = np.arange(0.0, end, 1e-3)
    env = np.zeros_like(t)
    limited = np.zeros(t.shape, dtype=bool)
    start = 1.0
    for p, c in zip(peaks, cuts):
        sel = (t >= start) & (t < c)
        env[sel] = p * np.exp(3.0 * (t[sel] - c))
        limited |= (t >= c) & (t < c + 0.5)
        start = c + 1.0
    sel = t >= start
    env[sel] = tail * np.exp(3.0 * (t[sel] - (t[-1] - EDGE_S)))  # ``tail`` where the analysed record ends
    return _Run(t, env, limited)


@pytest.mark.parametrize(
    "peaks, cuts, tail, verdict",
    [
        ([5e-4], [5.0], 0.0, "holds"),
        ([5e-4, 5.5e-4, 5.2e-4], [5.0, 12.0, 19.0], 0.0, "recurs"),
        ([5e-4, 5.5e-4], [5.0, 12.0], 3e-4, "recurs"),  # growing again at the end, below the first peak
        ([5e-4, 8e-4], [5.0, 12.0], 0.0, "grows"),
        ([5e-4], [5.0], 9e-4, "grows"),  # after its one cut the oscillation outgrows the first episode
        ([], [], 2e-3, "never-reacts"),
    ],
)
def test_protection_outcome_on_hand_made_envelopes(params, peaks, cuts, tail, verdict):
    run = _episodes(peaks, cuts, tail)
    o = protection_outcome(run, params, run.signals, t_event=1.0)
    assert o.verdict == verdict
    assert [e.cut_s for e in o.episodes] == pytest.approx(cuts, abs=2e-3)
    assert [e.peak_rad for e in o.episodes] == pytest.approx(peaks, rel=1e-2)
    assert o.level == DURATION_LEVEL


def test_outcome_text_answers_from_the_verdict(params):
    """The report's answer ("holds the axle" or "does not end the oscillation") is the outcome's, not fixed."""

    class R:
        t_event = 1.0
        peak_torsion_rad = 5e-4

    texts = {}
    for name, peaks, cuts, tail in (("holds", [5e-4], [5.0], 0.0), ("recurs", [5e-4, 5e-4], [5.0, 12.0], 0.0),
                                    ("grows", [5e-4, 8e-4], [5.0, 12.0], 0.0)):
        r = R()
        run = _episodes(peaks, cuts, tail)
        r.outcome = protection_outcome(run, params, run.signals, t_event=1.0)
        texts[name] = outcome_text(r)
    assert "holds the axle" in texts["holds"] and "cuts the torque once" in texts["holds"]
    assert "does not end the oscillation" in texts["recurs"] and "2 times" in texts["recurs"]
    assert "only delays the oscillation" in texts["grows"]


# -- the scenario's conditions, from the parameters used ---------------------------------------------------


def test_operating_point_is_where_the_summed_creep_curves_carry_the_torque(params):
    """Against a bisection written here on the two wheels' creep curves (the same law, another root finder),
    and its damping sign against the slope of the slipping wheel."""
    p = with_overrides(params, {"contact.conditions.contaminated.mu_0": 0.32})
    v, m, q = 86 / 3.6, 7830.0, 95650.0
    st = quasi_static_state(p, v, m, {"W1": "contaminated", "W2": "dry"}, q)
    pq = with_overrides(p, {"contact.wheels.W1.wheel_load": q, "contact.wheels.W2.wheel_load": q})
    need = m * p.drivetrain.gear_ratio / p.vehicle.wheel_radius

    def total(w):
        return sum(creep_curve(pq.contact, c, v, np.array([w]), q)[0] for c in ("contaminated", "dry"))

    lo, hi = 1e-4, 0.3  # the sum rises on [1e-4, 0.33] m/s (its peak) and crosses the demand once
    assert total(lo) < need < total(hi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if total(mid) < need else (lo, mid)
    assert st.holds and st.slip == pytest.approx(0.5 * (lo + hi), rel=1e-6)
    assert st.shares["W1"] + st.shares["W2"] == pytest.approx(need / q, rel=1e-9)
    assert st.beyond_peak("W1") and not st.beyond_peak("W2")
    assert st.self_excites and st.least_mode == 2 and st.least_damping < 0


def test_conditions_analysis_follows_the_parameters(record, params, tmp_path):
    """Another static wheel load and another friction decrease change the analysis, and the report says so."""
    sc = load_scenario("adhesion-loss")
    torque = record.delivered_torque
    base = record.conditions
    assert base.scenario.self_excites and not base.static.self_excites
    assert [b.shape for b in base.bands if b.band is not None and b.low_wheel == "W1"] == ["contaminated"]
    heavier = with_overrides(params, {"contact.wheels.W1.wheel_load": 110e3, "contact.wheels.W2.wheel_load": 110e3})
    flat = with_overrides(
        params, {"contact.conditions.contaminated.B": 0.6, "contact.conditions.contaminated.mu_0": 0.22}
    )
    a = conditions_analysis(heavier, sc, torque, 35.7)
    b = conditions_analysis(flat, sc, torque, 35.7)
    assert a.static.wheel_load == 110e3 and a.scenario.wheel_load == base.scenario.wheel_load
    assert not b.scenario.self_excites
    assert not [x for x in b.bands if x.band is not None and x.low_wheel == "W1"]
    old = write_report(record, tmp_path / "old.md").read_text()
    new_a = write_report(dataclasses.replace(record, conditions=a), tmp_path / "a.md").read_text()
    new_b = write_report(dataclasses.replace(record, params=flat, conditions=b), tmp_path / "b.md").read_text()
    assert "Q = 106.65 kN" in old and "Q = 110.00 kN" in new_a and "Q = 106.65 kN" not in new_a
    assert "Only the `contaminated` shape self-excites" in old
    assert "None of these shapes self-excites" in new_b and "B = 0.6 s/m) on W1: none" in new_b


def test_terminal_fit_line_says_when_nothing_self_excites():
    assert _fit_text({"n": 0, "slope": float("nan"), "r2": float("nan")}) == "no case self-excites (0 points)"
    assert _fit_text({"n": 2, "slope": float("nan"), "r2": float("nan")}) == "too few points for a fit (2)"
    assert _fit_text({"n": 10, "slope": 2118.0, "r2": 0.9991}) == "slope 2.12 A/mrad, R² 0.999 (10 points)"


# -- the full run (about a minute on two cores): python -m pytest -q -m slow ------------------------------------


@pytest.mark.slow
def test_full_run(tmp_path):
    """The full reproduction: 36 sweep cases, 5 min of normal running, the sensitivity study, a 40 s
    comparison. The study's checks hold, the W2 configurations of the sweep are reported, and the improved
    protection's episodes stay bounded over the long run."""
    out = tmp_path / "full"
    code, stdout, stderr = run_cli(["reproduce", "adhesion", "--out", str(out), "--json"])
    assert code == 0, stderr
    d = json.loads(stdout)
    assert all(d["criteria"].values())
    assert d["detection_delays"]["cases"] == 36 and len(d["amplitude_fits"]) == 4
    assert d["false_alarms"]["simulated_s"] >= 299.0 and d["false_alarms"]["count"] == 0
    assert len(d["sensitivity"]) == 6
    o = d["improved"]["outcome"]
    assert o["simulated_after_event_s"] >= 38.0 and o["verdict"] in ("recurs", "holds")
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "**Slip on the left wheel W2**" in report and "--quick" not in report


def test_band_is_compared_with_the_simulated_levels(record, tmp_path):
    """The report states how the simulated levels of the sensitivity study compare with the quasi-static band
    (synthetic sensitivity rows: one level inside the band that oscillates, one outside that does not)."""
    band = next(b.band for b in record.conditions.bands if b.shape == "contaminated" and b.low_wheel == "W1")
    inside, outside = 0.5 * (band[0] + band[1]), band[1] * 1.05

    def row(name, limit, peak):
        run = {"reaction_time_s": None, "trigger": None, "peak_torsion_rad": peak}
        return {"variant": name, "mu_0": 0.3, "B": 3.0, "limit": limit, "standard": run, "improved": run,
                "advance_s": None, "peak_ratio": 1.0}

    rows = [row("mu_0 x 0.99", inside, 4e-3), row("mu_0 x 1.05", outside, 5e-5)]
    text = write_report(dataclasses.replace(record, sensitivity=rows), tmp_path / "s.md").read_text()
    assert "2 of 2 simulated levels agree with the band" in text
    rows[1] = row("mu_0 x 1.05", outside, 3e-3)  # an oscillation outside the band: the report says so
    text = write_report(dataclasses.replace(record, sensitivity=rows), tmp_path / "t.md").read_text()
    assert "1 of 2 simulated levels agree with the band" in text
