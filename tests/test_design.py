"""Design tools: resonance metrics, line magnitudes, the single-mode estimate, the stiffness design, its CLI.

Independent references: the two-mass eigenfrequency sqrt(k (J1+J2)/(J1 J2))/2π; a synthetic
resonance (a Gaussian-enveloped tone of known amplitude, time and frequency); the exact forced
response of the whole chain (a linear solve of (K - ω²M + iωC) x = F); hand-computed supply
frequency and band edges for the stiffness design; docs/theory/campbell.md for which lines a machine
puts into its torque.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cli_helpers import run_cli
from raildrive.analysis.campbell import ExcitationLine, excitation_lines
from raildrive.design import (
    HarmonicPoint,
    design_lines,
    design_stiffness,
    eigenfrequencies,
    harmonic_magnitudes,
    mode_response,
)
from raildrive.design._study import fresh_sweep_dir
from raildrive.design.forced import modal_gain, quasi_static_peak
from raildrive.design.resonance import analyse_resonance
from raildrive.errors import InputError
from raildrive.models.drivetrain import chain_matrices
from raildrive.parameters import load_params, to_toml, with_overrides
from raildrive.simulation import Result
from raildrive.sweeps import EVALUATORS
from raildrive.sweeps.evaluators import METRICS

RTOL = 1e-9  # eigenvalue problems of 2-7 masses are solved to round-off


@pytest.fixture(scope="module")
def default():
    return load_params()


def synthetic(default, amplitude=300.0, t_c=6.0, sigma=1.0, f=None, fs=10_000.0, duration=10.0):
    """A result whose pinion torque carries a Gaussian-enveloped tone at the 5th eigenfrequency."""
    f = eigenfrequencies(default)[4] if f is None else f
    t = np.arange(int(duration * fs)) / fs
    x = 8000.0 + amplitude * np.exp(-(((t - t_c) / sigma) ** 2)) * np.cos(2 * np.pi * f * t)
    v = 2.0 * t  # m/s
    return Result(t, {"torque_k_R": x, "v": v}, metadata={"parameters_toml": to_toml(default)})


# -- eigenfrequencies and resonance metrics --------------------------------------------------------


def test_eigenfrequencies_of_two_masses(default):
    J1, J2, k = 20.0, 140.0, 1.2e7
    p = with_overrides(
        default,
        {
            "drivetrain.masses": {
                "A": {"inertia": J1, "side": "wheelset"},
                "B": {"inertia": J2, "side": "wheelset"},
            },
            "drivetrain.springs": {"k": {"between": ["A", "B"], "stiffness": k}},
            "drivetrain.rotor": "A",
            "drivetrain.wheels": ["A", "B"],
            "drivetrain.pinion_shaft": "k",
            "drivetrain.axle": "k",
            "drivetrain.gear_mesh": None,  # a chain of its own: no gear teeth
            "contact.wheels": {w: {"wheel_load": 1e5, "condition": "dry"} for w in ("A", "B")},
        },
    )
    f = eigenfrequencies(p)
    assert f[0] == pytest.approx(0.0, abs=1e-6)
    assert f[1] == pytest.approx(math.sqrt(k * (J1 + J2) / (J1 * J2)) / (2 * math.pi), rel=RTOL)


def test_default_fifth_eigenfrequency(default):
    # docs/theory/drivetrain.md: 569.4 Hz (rounded to 0.1 Hz there)
    assert eigenfrequencies(default)[4] == pytest.approx(569.4, abs=0.05)


def test_mode_response_finds_a_known_resonance(default):
    r = synthetic(default)
    resp = mode_response(r, "torque_k_R", 5)
    f5 = eigenfrequencies(default)[4]
    # The band RMS averages over 8/bandwidth = 0.14 s: on a Gaussian envelope of sigma = 1 s the peak
    # is lowered by about (0.14/sigma)²/12 < 0.2 %; 1 % leaves room for the band-pass ripple.
    assert resp.envelope == pytest.approx(300.0, rel=0.01)
    assert resp.t_peak == pytest.approx(6.0, abs=0.02)
    assert resp.speed == pytest.approx(12.0, abs=0.04)
    # FFT peak: log-parabolic interpolation is within 0.016 bin (spectra docs), bins are < 1 Hz
    assert resp.fft_frequency_hz == pytest.approx(f5, abs=0.05)
    # The half-power window of a Gaussian power exp(-2((t-tc)/σ)²) spans tc ± σ sqrt(ln2 / 2) = ± 0.59 s
    w = resp.window
    assert w.t_start == pytest.approx(6.0 - 0.589, abs=0.03)
    assert w.t_end == pytest.approx(6.0 + 0.589, abs=0.03)


def test_mode_response_of_a_band_without_content(default):
    r = synthetic(default, amplitude=0.0)
    resp = mode_response(r, "torque_k_R", 5)
    # a constant leaves only round-off after the band-pass (1e-12 N·m on 8 kN·m)
    assert resp.envelope < 1e-9 * 8000.0


def test_registered_metrics_and_evaluator(default):
    r = synthetic(default, amplitude=200.0)
    assert {"mode_envelope", "mode_fft", "mode_fft_hz", "mode_time", "mode_speed"} <= set(METRICS)
    assert METRICS["mode_envelope"](r, "torque_k_R/5") == pytest.approx(200.0, rel=0.01)
    assert METRICS["mode_time"](r, "torque_k_R/5/0.05") == pytest.approx(6.0, abs=0.02)
    assert METRICS["mode_fft_hz"](r, "torque_k_R/5") == pytest.approx(eigenfrequencies(default)[4], abs=0.05)
    ev = EVALUATORS["simulate-resonance"]
    assert ev.uses_scenario is True
    assert "mode_fft" in ev.metric_kinds()


def test_analyse_resonance_names_the_line_at_the_peak(default):
    """A tone at f_PWM - 3 f1 with f1 = 52 Hz recorded: that line, not the current sideband 2f1 away."""
    fs, f1 = 10_000.0, 52.0
    f_line = default.inverter.f_carrier - 3 * f1  # 569.0 Hz, inside the band of f5 = 569.4 Hz
    t = np.arange(int(8 * fs)) / fs
    x = 8000.0 + 250.0 * np.exp(-(((t - 4.0) / 0.8) ** 2)) * np.cos(2 * np.pi * f_line * t)
    channels = {"torque_k_R": x, "v": np.full(t.size, 23.0), "f_1": np.full(t.size, f1)}
    r = Result(t, channels, metadata={"parameters_toml": to_toml(default)})
    res = analyse_resonance(default, r)
    assert res.line.label == "f_PWM-3f1" and res.line.kind == "pwm-torque"
    assert res.line_frequency_hz == pytest.approx(f_line, rel=1e-12)
    assert res.window.f_peak == pytest.approx(f_line, abs=0.05)
    # f_PWM - 3f1 lies half-way between the current sidebands f_PWM - 2f1 and f_PWM - 4f1: both are f1 away
    cur, f_cur = res.nearest_current
    assert cur.label in ("f_PWM-2f1", "f_PWM-4f1") and abs(f_cur - f_line) == pytest.approx(f1, abs=0.1)
    assert res.envelope == pytest.approx(250.0, rel=0.01) and res.time_s == pytest.approx(4.0, abs=0.02)


@pytest.mark.parametrize(
    "arg, reason",
    [
        ("torque_k_R", "channel>/<mode"),
        ("torque_k_R/x", "integer"),
        ("torque_k_R/1", "rigid rotation"),
        ("torque_k_R/5/wide", "half width"),
        ("no_such/5", "no channel"),
    ],
)
def test_bad_metric_arguments(default, arg, reason):
    with pytest.raises(ValueError, match=reason):
        METRICS["mode_envelope"](synthetic(default), arg)


# -- line magnitudes and the single-mode estimate --------------------------------------------------


def test_harmonic_magnitudes_torque_lines_not_current_sidebands(default):
    """docs/theory/campbell.md: the current carries f_PWM ± 2f1, the machine's torque f_PWM ± 3f1 instead."""
    (pt,) = harmonic_magnitudes(default, [86 / 3.6], channels=("M_e", "i_1alpha"), duration=1.0, start=0.4)
    for side in ("-", "+"):
        torque_line, current_line = f"f_PWM{side}3f1", f"f_PWM{side}2f1"
        assert pt.of(torque_line, "M_e") > 100.0
        assert pt.of(current_line, "M_e") < 0.01 * pt.of(torque_line, "M_e")
        assert pt.of(current_line, "i_1alpha") > 10.0
        assert pt.of(torque_line, "i_1alpha") < 0.05 * pt.of(current_line, "i_1alpha")
    f_c = default.inverter.f_carrier
    j = [ln.label for ln in pt.lines].index("f_PWM-3f1")
    assert pt.frequency_hz[j] == pytest.approx(f_c - 3 * pt.f1_hz, rel=1e-12)


def test_modal_gain_against_the_exact_forced_response(default):
    """|T_kR| of the whole damped chain at f5 against the single-mode estimate (other modes add a little)."""
    gain, f5, zeta = modal_gain(default, "k_R", 5)
    m = chain_matrices(default.drivetrain, "motor")
    w = 2 * math.pi * f5
    F = np.zeros(len(m.mass_names))
    F[m.mass_names.index("R")] = 1.0
    x = np.linalg.solve(m.K - w**2 * m.M + 1j * w * m.C, F)
    s = m.spring_names.index("k_R")
    exact = abs(m.k[s] * (m.B[s] @ x) + 1j * w * m.c[s] * (m.B[s] @ x))
    single = gain / (2 * zeta * w * w)
    # at resonance the 5th mode dominates by 1/(2 zeta) ≈ 47; neighbours and the damper torque add < 5 %
    assert single == pytest.approx(exact, rel=0.05)


def test_quasi_static_peak_at_a_crossing(default):
    (line,) = [ln for ln in excitation_lines(kinds=("pwm-torque",)) if ln.label == "f_PWM-3f1"]
    q = quasi_static_peak(default, "k_R", 5, line, [0.0, 30.0], [200.0, 200.0], (0.0, 86 / 3.6))
    gain, f5, zeta = modal_gain(default, "k_R", 5)
    # |w_j² - w² + 2i zeta w_j w| is least at w = w_j sqrt(1 - 2 zeta²), where it is
    # 2 zeta sqrt(1 - zeta²) w_j²;
    # the speed grid steps the line by 0.008 Hz, which changes the value by < 1e-6 relative near the minimum
    assert q.line_hz == pytest.approx(f5 * math.sqrt(1 - 2 * zeta**2), abs=0.01)
    w5 = 2 * math.pi * f5
    assert q.amplitude == pytest.approx(gain * 200.0 / (2 * zeta * math.sqrt(1 - zeta**2) * w5**2), rel=1e-6)
    assert q.speed * 3.6 == pytest.approx(84.3, abs=0.1)  # Campbell crossing XIII of the default set


# -- stiffness design ---------------------------------------------------------------------------


STUDY = (0.0, 86 / 3.6)  # the study's speed range (m/s)


def flat_excitation(default, magnitude):
    """Every design line with the same magnitude at every speed (a synthetic excitation model)."""
    lines = tuple(design_lines())
    return [
        HarmonicPoint(v, 0.0, lines, np.zeros(len(lines)), {"M_e": np.full(len(lines), magnitude)}, {"M_e": "N·m"})
        for v in (0.0, 30.0)
    ]


def hand_f1(p, v):
    """f1 = p i v / (2 pi r) + (2/3) R_2 T / (p psi²) / 2 pi at 8 kN·m and rated flux.

    (No power limit or field weakening below 86 km/h in the default set.)
    """
    m, c = p.motor, p.control
    return m.pole_pairs * p.drivetrain.gear_ratio * v / (2 * math.pi * p.vehicle.wheel_radius) + (
        2 / 3
    ) * m.R_2 * c.torque_max / (m.pole_pairs * c.psi_2_rated**2) / (2 * math.pi)


def test_design_of_k_r_against_one_line(default):
    (line,) = [ln for ln in design_lines() if ln.label == "f_PWM-3f1"]
    lines = [line]
    exc = [HarmonicPoint(v, 0.0, (line,), np.zeros(1), {"M_e": np.array([200.0])}, {"M_e": "N·m"}) for v in (0.0, 30.0)]
    d = design_stiffness(default, "k_R", lines=lines, excitation=exc, margin=0.03, speed_range=STUDY)
    f_c, v_max = default.inverter.f_carrier, 86 / 3.6
    f_low = f_c - 3 * hand_f1(default, v_max)  # the line's lowest frequency, at 86 km/h
    lo, hi = d.recommended
    assert lo == pytest.approx(0.25)  # open at the scan limit
    k0 = default.drivetrain.springs["k_R"].stiffness
    f5_edge = eigenfrequencies(with_overrides(default, {"drivetrain.springs.k_R.stiffness": hi * k0}))[4]
    # the edge is where f5 is exactly 3 % below the line's end; bisection to 1e-4 in the ratio moves f5
    # by at most 0.13 × 1e-4 relative (d ln f5 / d ln k_R ≈ 0.13 here)
    assert f5_edge == pytest.approx(f_low / 1.03, rel=2e-5)
    (c,) = d.nominal_conflicts
    assert (c.mode, c.line.label, c.crosses, c.element) == (5, "f_PWM-3f1", True, "k_mesh")
    v_cross = ((f_c - eigenfrequencies(default)[4]) / 3 - hand_f1(default, 0.0)) / (
        hand_f1(default, 1.0) - hand_f1(default, 0.0)
    )
    assert c.speed == pytest.approx(v_cross, abs=v_max / 399)  # within one step of the speed grid
    assert lo <= d.suggested <= hi and d.suggested == pytest.approx(hi / 1.01, rel=1e-9)


def test_a_conflict_says_whether_the_line_crosses(default):
    """The same record as a Campbell near miss: the same carrier as test_campbell's near miss (f_PWM - 3f1 ends
    1 % above f5 at 86 km/h) is a conflict that does not cross; the default carrier's crosses."""
    line = [ExcitationLine("f_PWM-3f1", "pwm-torque", 1, -3)]
    f5 = eigenfrequencies(default)[4]
    near = with_overrides(default, {"inverter.f_carrier": 1.01 * f5 + 3 * hand_f1(default, 86 / 3.6)})
    (miss,) = design_stiffness(near, "k_R", lines=line, margin=0.03, speed_range=STUDY).nominal_conflicts
    (hit,) = design_stiffness(default, "k_R", lines=line, margin=0.03, speed_range=STUDY).nominal_conflicts
    assert (miss.mode, miss.crosses, hit.mode, hit.crosses) == (5, False, 5, True)
    # the design's line grid has 400 speeds: the closest approach of the miss is its end, 1 % away
    assert miss.relative_distance == pytest.approx(0.01, rel=1e-3)
    assert hit.relative_distance < 0.003  # within one step of the grid of the crossing


def test_a_line_below_the_threshold_does_not_count(default):
    d_weak = design_stiffness(default, "k_R", excitation=flat_excitation(default, 10.0), speed_range=STUDY)
    assert not d_weak.nominal_conflicts and d_weak.recommended[0] <= 1.0 <= d_weak.recommended[1]
    assert d_weak.suggested == 1.0


def test_every_line_everywhere_leaves_no_stiffness_of_the_axle(default):
    """Mode 5 does not depend on k_A, and f_PWM - 3f1 sweeps through it: nothing to recommend."""
    d = design_stiffness(default, "k_A", excitation=None, n_ratios=41)
    assert d.speed_range == (0.0, default.vehicle.max_speed)  # the whole speed range by default
    assert d.recommended is None and d.suggested is None and d.intervals == []
    assert "none" in d.to_text()


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"element": "k_X"}, "--element"),
        ({"margin": 0.7}, "--margin"),
        ({"scan_range": (1.2, 2.0)}, "scan_range"),
    ],
)
def test_design_bad_input(default, kwargs, key):
    args = {"element": "k_R", **kwargs}
    with pytest.raises(InputError) as exc:
        design_stiffness(default, args.pop("element"), **args)
    assert exc.value.key == key


def test_fresh_sweep_dir(tmp_path):
    old = tmp_path / "sweep"
    (old / "cases").mkdir(parents=True)
    (old / "study.json").write_text("{}")
    assert fresh_sweep_dir(old) == old and not old.exists()
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    with pytest.raises(InputError, match="not a sweep"):
        fresh_sweep_dir(foreign)
    assert (foreign / "notes.txt").exists()


# -- command line -----------------------------------------------------------------------------------


def test_cli_without_simulation_prints_json():
    code, out, _ = run_cli(
        ["design", "stiffness", "--element", "k_R", "--min-excitation", "0", "--no-confirm", "--json"]
    )
    assert code == 0
    d = json.loads(out)
    assert d["element"] == "k_R" and d["margin"] == 0.03 and d["confirmation"] is None
    assert d["nominal_allowed"] is False and d["nominal_conflicts"]


@pytest.mark.parametrize(
    "argv, text",
    [
        (["--element", "k_X"], "unknown spring 'k_X'"),
        (["--element", "k_R", "--speed-max", "-5"], "--speed-max"),
        (["--element", "k_R", "--scan", "2,3"], "0 < LOW < 1 < HIGH"),
    ],
)
def test_cli_bad_input_exits_2(argv, text):
    code, _, err = run_cli(["design", "stiffness", *argv, "--no-confirm"])
    assert code == 2 and text in err


def test_cli_confirms_the_suggestion_with_simulations(tmp_path):
    """Excitation from constant-speed runs, then accelerations at nominal and suggested k_R (2 workers)."""
    # the study's range (0-86 km/h): its conclusion, "below 85 %"
    argv = ["design", "stiffness", "--element", "k_R", "--speed-max", "86", "--out", str(tmp_path / "d"), "--json"]
    code, out, _ = run_cli(argv)
    assert code == 0
    d = json.loads(out)
    _, hi = d["recommended"]["ratio"]
    assert hi < 0.85  # below the study's 85 %: f5 must stay 3 % under the line's end near 566 Hz
    conf = d["confirmation"]
    assert conf["confirmed"] is True and conf["conflict_modes"] == [5]
    _, suggested = conf["cases"]
    m5 = {c["ratio"]: next(m for m in c["modes"] if m["mode"] == 5)["envelope_nm"] for c in conf["cases"]}
    assert m5[suggested["ratio"]] <= 0.5 * m5[1.0]
    assert (tmp_path / "d" / "sweep" / "metrics.parquet").exists()
