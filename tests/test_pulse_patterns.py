"""Pulse patterns (synchronous PWM, six-step) and the modulation schedule against closed forms.

References: the Fourier series of the square wave (six-step: V_n = V_1/n, n = 6k +- 1, V_1 = (2/pi) U_dc), the
symmetry rule of synchronous patterns (P an odd multiple of 3: only n = 6k + 1 in the signed space-vector
spectrum), and the steady state of the machine at constant speed under the pattern's periodic voltage (the machine
is linear at constant speed, so each voltage harmonic drives its own current through the equivalent circuit and
the torque lines are the products of pairs of harmonics). Theory: ``docs/theory/inverter.md``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from raildrive.analysis.spectra import line_magnitude
from raildrive.models.inverter import MOD_ZSI
from raildrive.models.motor import pack_motor
from raildrive.models.pulse_patterns import (
    PAT_SIX,
    PAT_SYNC,
    pattern_half_period,
    pattern_voltage,
    steady_lines,
    voltage_harmonics,
)
from raildrive.parameters import load_params
from raildrive.parameters.inverter import Inverter
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate

U_DC = 3600.0
HALF = 0.5 * U_DC


def test_six_step_spectrum_is_the_square_wave():
    c = voltage_harmonics(PAT_SIX, 1, 0.0, HALF, MOD_ZSI, 61)
    v1 = 2.0 / math.pi * U_DC
    assert abs(c[1]) == pytest.approx(v1, rel=1e-12)
    for n, cn in c.items():
        if n != 0 and (n - 1) % 6 == 0:  # 1, 7, 13, ... and -5, -11, ... (negative sequence)
            assert abs(cn) == pytest.approx(v1 / abs(n), rel=1e-9), n
        else:
            assert abs(cn) < 1e-9 * v1, n


@pytest.mark.parametrize("P", [3, 9, 15])
@pytest.mark.parametrize("M", [0.3, 0.9, 1.1])
def test_sync_pattern_has_only_6k_plus_1_harmonics(P, M):
    c = voltage_harmonics(PAT_SYNC, P, M * HALF, HALF, MOD_ZSI, 100)
    for n, cn in c.items():
        if (n - 1) % 6 != 0:
            assert abs(cn) < 1e-9 * HALF, (n, abs(cn))
    # regular sampling at each half period's middle: the fundamental is the reference's, in phase, within the
    # sampling correction (the pulse is centred; the amplitude differs by O((pi/2P)^2))
    assert abs(np.angle(c[1])) < 1e-9
    if P >= 9 and M * HALF <= HALF * 2 / math.sqrt(3):
        assert abs(c[1]) == pytest.approx(M * HALF, rel=0.6 * (math.pi / (2 * P)) ** 2 + 1e-9)


@pytest.mark.parametrize("mode,P", [(PAT_SYNC, 9), (PAT_SYNC, 3), (PAT_SIX, 1)])
def test_compiled_layout_equals_the_offline_pattern(mode, P):
    # The kernel lays out sample interval after sample interval (states at its start, up to two edges per leg);
    # replayed on a fine grid it must equal the pattern read from the off-line edge table.
    f1 = 725.0 / max(P, 9) * 0.97
    omega = 2 * math.pi * f1
    Ts = 0.5 / 725.0
    M = 0.85
    legs, t1, t2, m3 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    worst = 0
    for k in range(400):
        t0 = k * Ts
        phi_mid = 0.3 + omega * (t0 + 0.5 * Ts)
        pattern_half_period(mode, P, t0, Ts, phi_mid, omega, M, 1.0, MOD_ZSI, legs, t1, t2, m3)
        tau = t0 + (np.arange(50) + 0.5) * Ts / 50
        state = np.tile(legs, (tau.size, 1))
        for x in range(3):
            n_edges = (tau >= t1[x]).astype(int) + (tau >= t2[x]).astype(int)
            state[:, x] *= (-1.0) ** n_edges
        u = ((2 / 3) * (state[:, 0] - 0.5 * (state[:, 1] + state[:, 2]))
             + 1j * (state[:, 1] - state[:, 2]) / math.sqrt(3))
        ref = pattern_voltage(mode, P, M, 1.0, MOD_ZSI, 0.3 + omega * tau)
        worst = max(worst, int(np.sum(np.abs(u - ref) > 1e-9)))
    assert worst == 0


def test_schedule_validation_messages():
    sched = [{"mode": "async", "f1_max": 56.0}, {"mode": "sync", "pulses": 9, "f1_max": 50.0}, {"mode": "six-step"}]
    with pytest.raises(ValidationError, match="monotonic in speed"):
        Inverter(U_dc=U_DC, f_carrier=725.0, pulse_schedule=sched)
    with pytest.raises(ValidationError, match="step down"):
        Inverter(U_dc=U_DC, f_carrier=725.0, pulse_schedule=[
            {"mode": "sync", "pulses": 3, "f1_max": 50.0}, {"mode": "sync", "pulses": 9, "f1_max": 60.0},
            {"mode": "six-step"}])
    with pytest.raises(ValidationError, match="P f1 <= f_carrier"):
        Inverter(U_dc=U_DC, f_carrier=725.0, pulse_schedule=[{"mode": "sync", "pulses": 15, "f1_max": 60.0},
                                                             {"mode": "six-step"}])
    with pytest.raises(ValidationError, match="odd multiple of 3"):
        Inverter(U_dc=U_DC, f_carrier=725.0, pulse_schedule=[{"mode": "sync", "pulses": 7}])
    with pytest.raises(ValidationError, match="six-step can only be the last"):
        Inverter(U_dc=U_DC, f_carrier=725.0, pulse_schedule=[{"mode": "six-step", "f1_max": 60.0},
                                                             {"mode": "sync", "pulses": 3}])


# -- the switching-level kernel on the bench: currents and torque lines against the closed-form steady state ----


def bench(schedule, f1: float, M: float, slip: float = 0.01):
    params = load_params()
    pp = params.motor.pole_pairs
    over = {"bench.supply": "pwm", "bench.frequency": f1, "bench.voltage": M * HALF * math.sqrt(1.5),
            "bench.speed": 2.0 * math.pi * f1 * (1.0 - slip) / pp, "duration": 1.0, "outputs.start": 0.75,
            "outputs.rate": 10000.0, "outputs.fast": True, "parameters": {"inverter.pulse_schedule": schedule}}
    return params, simulate(params, load_scenario("bench", over))


CASES = {
    # 9 pulses at 70 Hz: 630 Hz switching; six-step at 100 Hz; a schedule that is in its sync-3 stage at 120 Hz
    "sync9": ([{"mode": "async", "f1_max": 50.0}, {"mode": "sync", "pulses": 9, "f1_max": 80.0},
               {"mode": "six-step"}], 70.0, 0.9, PAT_SYNC, 9),
    "six-step": ([{"mode": "async", "f1_max": 50.0}, {"mode": "six-step"}], 100.0, 1.0, PAT_SIX, 1),
    "sync3": ([{"mode": "sync", "pulses": 9, "f1_max": 80.0}, {"mode": "sync", "pulses": 3, "f1_max": 150.0},
               {"mode": "six-step"}], 120.0, 1.0, PAT_SYNC, 3),
}


@pytest.fixture(scope="module", params=list(CASES))
def pattern_bench(request):
    sched, f1, M, mode, P = CASES[request.param]
    params, r = bench(sched, f1, M)
    pm = pack_motor(params.motor)
    coef = voltage_harmonics(mode, P, M * HALF, HALF, MOD_ZSI, 400)
    I, T = steady_lines(pm, coef, 2 * math.pi * f1, 2 * math.pi * f1 * 0.99)
    return request.param, f1, r, I, T


def test_kernel_current_lines_equal_the_closed_form(pattern_bench):
    name, f1, r, I, _ = pattern_bench
    i = r.fast("i_1alpha") + 1j * r.fast("i_1beta")
    fs = 200000.0
    t = r.time_of("i_1alpha", fast=True)
    n_per = int(len(t) / fs * f1)
    sel = slice(0, round(n_per / f1 * fs))
    # the vector's coefficient at n f1 (signed): a whole number of periods, exact DFT
    for n in (1, -5, 7, -11, 13, -17, 19):
        c = np.mean(i[sel] * np.exp(-2j * math.pi * n * f1 * t[sel]))
        ref = I[n]
        # the run is periodic up to the decayed start transient and the RK4 error between edges: measured
        # <= 3.6e-4 of the line (sync 9, 13th), 4e-6 on the fundamental; allowed 0.2 % of the line
        assert abs(c - ref) < 2e-3 * abs(ref), (name, n, abs(c), abs(ref))
    # and nothing at non-(6k+1) orders
    for n in (-1, 5, -7, 2, 3):
        c = np.mean(i[sel] * np.exp(-2j * math.pi * n * f1 * t[sel]))
        assert abs(c) < 5e-4 * abs(I[1]), (name, n, abs(c))


def test_kernel_torque_lines_equal_the_closed_form(pattern_bench):
    name, f1, r, _, T = pattern_bench
    fs = 200000.0
    orders = [6, 12, 18, 24, 3, 2, 1]
    amp = dict(zip(orders, line_magnitude(r.fast("M_e"), fs, [m * f1 for m in orders]), strict=True))
    # measured: 6k f1 lines (51-937 N·m) within 0.01 N·m of the closed form; non-6k lines <= 0.21 N·m (the fit's
    # floor with the rest of the spectrum as noise); mean within 5e-6
    for m in (6, 12, 18):
        assert amp[m] == pytest.approx(T[m], rel=1e-3), (name, m, amp[m], T[m])
    for m in (1, 2, 3):  # torque only at 6k f1
        assert amp[m] < 0.5, (name, m, amp[m])
    assert float(np.mean(r.fast("M_e"))) == pytest.approx(T[0], rel=1e-4)
