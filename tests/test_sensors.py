"""Current sensors (offset, gain mismatch, noise, ADC) and the rotor's pulse counter against closed forms.

References: an offset vector is a stationary error, i.e. a torque line at f1 of dT/T = dI/i_q; a gain mismatch is
a negative-sequence error, a torque line at 2 f1 of dT/T = |g_a - g_b| |i_s|/(sqrt 3 i_q) (rotor-flux orientation,
current loop ideal at those frequencies); the uniform quantisation error LSB/sqrt 12; the M-method's speed quantum
2 pi/(N_e T_w). Theory: ``docs/theory/sensors.md``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from raildrive.analysis.spectra import line_magnitude
from raildrive.control.sensors import (
    gain_torque_line,
    measure_currents,
    measure_speed,
    offset_torque_line,
    pack_sensors,
    speed_quantum,
)
from raildrive.models.excitations import N_XP, N_XS, XS_ENC_T
from raildrive.parameters import load_params
from raildrive.parameters.sensors import CurrentSensors, Sensors, SpeedSensor
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate


def rows(current=None, speed=None, theta0=0.0, omega0=0.0):
    xp, xs = np.zeros(N_XP), np.zeros(N_XS)
    pack_sensors(Sensors(current=current, speed=speed), 0, xp, xs, theta0, omega0)
    return xp, xs


def test_zero_bits_is_rejected():
    with pytest.raises(ValidationError, match="adc_bits must be 1 to 24"):
        CurrentSensors(adc_bits=0)


def test_adc_error_and_noise_statistics():
    xp, xs = rows(CurrentSensors(adc_bits=12, full_scale=2000.0))
    rng = np.random.default_rng(1)
    i = rng.uniform(-1000, 1000, (20000, 2))  # phase currents within the range (no clipping)
    err = np.array([np.subtract(measure_currents(xp, xs, a, b), (a, b)) for a, b in i])
    lsb = 4000.0 / 4096
    # alpha = i_a: uniform error of std LSB/sqrt 12 (0.282 A); beta = (i_a + 2 i_b)/sqrt 3 has sqrt(5/3) of it
    assert err[:, 0].std() == pytest.approx(lsb / math.sqrt(12), rel=0.02)
    assert err[:, 1].std() == pytest.approx(lsb / math.sqrt(12) * math.sqrt(5 / 3), rel=0.02)
    assert np.abs(err[:, 0]).max() <= 0.5 * lsb + 1e-9
    xp, xs = rows(CurrentSensors(noise_rms=0.7))
    e = np.array([measure_currents(xp, xs, 100.0, 0.0)[0] - 100.0 for _ in range(20000)])
    assert e.std() == pytest.approx(0.7, rel=0.03) and abs(e.mean()) < 0.03


def test_offsets_and_gains_give_the_textbook_vectors():
    xp, xs = rows(CurrentSensors(offset_a=3.0, offset_b=-1.0, gain_a=0.01, gain_b=-0.004))
    ia, ib = measure_currents(xp, xs, 0.0, 0.0)
    assert math.hypot(ia, ib) == pytest.approx(2 / math.sqrt(3) * math.sqrt(9 - 3 + 1), rel=1e-12)
    # gain mismatch on a rotating vector: the error's negative-sequence part is |g_a - g_b| |i| / sqrt 3
    th = np.linspace(0, 2 * math.pi, 720, endpoint=False)
    xp, xs = rows(CurrentSensors(gain_a=0.01, gain_b=-0.004))
    e = np.array([complex(*measure_currents(xp, xs, 500 * math.cos(a), 500 * math.sin(a))) for a in th])
    e -= 500 * np.exp(1j * th)
    neg = abs(np.mean(e * np.exp(1j * th)))
    assert neg == pytest.approx(0.014 * 500 / math.sqrt(3), rel=1e-9)


def test_pulse_counter_on_a_ramp():
    s = SpeedSensor(teeth=120, edges_per_tooth=4, sampling_period=0.010)
    xp, xs = rows(speed=s, omega0=100.0)
    a = 50.0  # rad/s²
    q = speed_quantum(120, 4, 0.010)
    assert q == pytest.approx(2 * math.pi / 4.8, rel=1e-12)  # 1.31 rad/s
    worst = 0.0
    for k in range(1, 3000):
        t = k * 0.5 / 725.0
        w = measure_speed(xp, xs, t, 100.0 * t + 0.5 * a * t * t)
        if t > 0.02:
            # the window's mean speed is that at its middle; the count's error is below one edge at each end
            t_w = xs[XS_ENC_T]  # the last window's end
            mid = 100.0 + a * (t_w - 0.005)
            worst = max(worst, abs(w - mid))
    assert worst <= q * 1.0001 + 0.5 * a * 1.4e-3  # plus the window's length jitter on the sample grid


def constant_speed(current: dict | None):
    params = load_params()
    over = {"duration": 1.6, "outputs.start": 0.6, "outputs.rate": 5000.0}
    if current is not None:
        over["parameters"] = {"sensors.current": current}
    return simulate(params, load_scenario("constant-speed", over))


@pytest.fixture(scope="module")
def runs():
    return {k: constant_speed(c) for k, c in {"exact": None, "offset": {"offset_a": 3.0, "offset_b": 3.0},
                                              "gain": {"gain_a": 0.005, "gain_b": 0.0}}.items()}


def test_offset_and_gain_torque_lines_against_the_closed_form(runs):
    fs = 5000.0
    base = runs["exact"]
    f1 = float(np.mean(base["f_1"]))
    T = float(np.mean(base["M_e"]))
    i_q = float(np.mean(base["i_1q"]))
    i_s = float(np.mean(np.hypot(base["i_1d"], base["i_1q"])))
    b1, b2 = line_magnitude(base["M_e"], fs, [f1, 2 * f1])
    o1 = line_magnitude(runs["offset"]["M_e"], fs, f1)
    g2 = line_magnitude(runs["gain"]["M_e"], fs, 2 * f1)
    ref_o = offset_torque_line(3.0, 3.0, i_q, T)  # 6 A of ~600 A: 1 %
    ref_g = gain_torque_line(0.005, 0.0, i_s, i_q, T)  # 0.3 %
    # the exact sensors leave 0.36 N·m at f1 and 0.92 N·m at 2 f1 (measured; the chain's content)
    assert b1 < 0.05 * ref_o and b2 < 0.05 * ref_g
    # measured 69.4 vs 71.8 N·m (f1 = 53 Hz, -3.3 %) and 22.1 vs 23.8 N·m (2 f1, -7.4 %): the closed form takes
    # the current loop as ideal, the PI loop's |T_cl| falls below 1 with frequency; allowed 10 %
    assert o1 == pytest.approx(ref_o, rel=0.10)
    assert g2 == pytest.approx(ref_g, rel=0.10)


def test_replay_on_reconstructed_measured_currents_equals_the_kernel_detector():
    # the false-alarm check with realistic sensors replays the detector on the i_q the controller measured,
    # rebuilt from the recorded true currents, the controller's angle and the run's noise stream: its first
    # detection must be the kernel's own detector's (which ran on the measured currents in the loop)
    from raildrive.analysis.detector import replay_detector
    from raildrive.parameters.loader import with_overrides
    from raildrive.reproduce.adhesion_realistic import measured_iq, realistic_overrides
    from raildrive.simulation.wheelset import resolve

    p0 = load_params()
    p = with_overrides(p0, {**realistic_overrides(p0), "detector.threshold": 3.5, "antislip.enabled": True,
                            "antislip.acts": True, "detector.enabled": True, "detector.acts": False})
    sc = load_scenario("adhesion-loss", {"duration": 6.0})
    r = simulate(p, sc)
    pp = resolve(p, sc)
    t, iq = measured_iq(r, pp, sc.solver.seed)
    rep = replay_detector(t, iq, pp)
    k = r.metadata.get("detector_first_detection_s")
    assert k is not None and rep.first_detection is not None
    assert rep.first_detection == pytest.approx(k, abs=1e-9)
