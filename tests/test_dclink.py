"""The DC link as a state (line filter, 4QC) against closed forms.

References: the series RLC step response, the poles of the filter with a constant-power load (R < L/(C R0):
unstable), the 4QC's ripple P/(2 omega_L C U) and the linear machine's torque line of a DC-link ripple without
feed-forward (the fundamental times each sideband, from the equivalent circuit). Theory: ``docs/theory/dclink.md``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from raildrive.analysis.spectra import line_magnitude
from raildrive.models.dclink import (
    cpl_growth_rate,
    cpl_step_response,
    dclink_advance,
    pack_dclink,
    qc_ripple,
    ripple_torque_line,
    step_response,
)
from raildrive.models.excitations import N_XP, N_XS, XS_DC_I, XS_DC_U
from raildrive.models.motor import pack_motor
from raildrive.parameters import load_params
from raildrive.parameters.dclink import DCLink
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate

U0 = 3600.0


def rows(**kw):
    link = DCLink(U_supply=U0, **kw)
    xp, xs = np.zeros(N_XP), np.zeros(N_XS)
    pack_dclink(link, xp, xs, 0, 1)
    return link, xp, xs


def test_non_physical_filters_are_rejected():
    with pytest.raises(ValidationError, match="greater than 0"):
        DCLink(U_supply=U0, L=0.0)
    with pytest.raises(ValidationError, match="greater than or equal to 0"):
        DCLink(U_supply=U0, R=-0.1)
    with pytest.raises(ValidationError, match="critically"):
        DCLink(U_supply=U0, R=5.0)  # zeta = R/2 sqrt(C/L) = 1.77
    with pytest.raises(ValidationError, match="not a filter"):
        DCLink(U_supply=U0, L=1e-5, C=1e-5)


def test_filter_resonance_and_step_response_of_the_compiled_link():
    link, xp, xs = rows(ripple_scale=0.0, R=0.1)
    assert link.f_LC == pytest.approx(22.508, abs=1e-3)  # 10 mH, 5 mF
    Ts = 0.5 / 725.0
    t = np.arange(1, 400) * Ts
    u = np.array([dclink_advance(xp, xs, tk, 300.0) for tk in t])
    ref = U0 + step_response(link.L, link.R, link.C, 300.0, t)
    # RK4 in sub-steps of 1/40 of the resonance period: error ~ (omega h)^4 / 120 relative, 1e-7 of the swing
    np.testing.assert_allclose(u, ref, atol=1e-4 * 300.0 * math.sqrt(link.L / link.C))
    # independent of the formula's algebra: the swing's zero crossings are half a damped period apart,
    # f_d = sqrt(1/(L C) - (R/2L)^2) / 2 pi (22.49 Hz), to the crossings' linear interpolation (< 0.2 %)
    x = u - U0 + link.R * 300.0
    k = np.nonzero(np.sign(x[1:]) != np.sign(x[:-1]))[0]
    tc = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    f_d = math.sqrt(1 / (link.L * link.C) - (link.R / (2 * link.L)) ** 2) / (2 * math.pi)
    assert 0.5 / np.mean(np.diff(tc)) == pytest.approx(f_d, rel=2e-3)


@pytest.mark.parametrize("R", [0.1, 0.6])
def test_constant_power_load_stability_threshold(R):
    # 1.6 MW (one drive's power_max) at 3.6 kV: R0 = 8.1 Ohm, threshold L/(C R0) = 0.25 Ohm
    P = 1.6e6
    link, xp, xs = rows(ripple_scale=0.0, R=R)
    u_f = 0.5 * (U0 + math.sqrt(U0 * U0 - 4 * R * P))
    xs[XS_DC_U] = u_f + 5.0
    xs[XS_DC_I] = P / u_f  # i_L at its equilibrium
    dt = 1e-4
    t = np.arange(1, 3000) * dt
    u = np.empty(t.size)
    for k, tk in enumerate(t):
        u[k] = dclink_advance(xp, xs, tk, P / xs[XS_DC_U])
    sigma = cpl_growth_rate(link.L, link.R, link.C, P, u_f)
    assert (sigma > 0) == (R < link.L / (link.C * u_f**2 / P))  # the textbook criterion R > L/(C R0)
    # envelope growth over the record against the pole's real part (the small-signal closed form)
    a0 = np.abs(u[:500] - u_f).max()
    a1 = np.abs(u[-500:] - u_f).max()
    measured = math.log(a1 / a0) / (t[-250] - t[250])
    assert measured == pytest.approx(sigma, abs=0.05 * abs(sigma) + 0.2)


def constant_speed(link: dict, events=(), torque=2000.0, duration=1.2, **over):
    params = load_params()
    sc = {"duration": duration, "outputs.start": 0.0, "outputs.rate": 5000.0, "torque_request": torque,
          "events": list(events),
          "parameters": {"dclink": {"U_supply": U0, **link}, "control.torque_rate_max": 1e6, **over}}
    return params, simulate(params, load_scenario("constant-speed", sc))


def test_kernel_dc_link_voltage_under_a_torque_step():
    # 86 km/h at constant speed, 2000 -> 5000 N·m at 0.6 s (rate limit lifted), filter 10 mH / 0.3 Ohm / 5 mF
    link = {"ripple_scale": 0.0, "R": 0.3}
    _, r = constant_speed(link, [{"kind": "torque", "time": 0.6, "value": 5000.0}])
    t = r.time_of("u_dc")
    p, u, M = r["P_dc"], r["u_dc"], r["M_e"]
    P0 = float(np.nanmean(p[(t > 0.45) & (t < 0.6)]))
    P1 = float(np.nanmean(p[(t > 1.0)]))
    # the power does not step at once: the current loop raises the torque in a few ms; the closed form starts
    # when the torque is half way (measured 2.6 ms)
    M0, M1 = float(np.mean(M[(t > 0.45) & (t < 0.6)])), float(np.mean(M[t > 1.0]))
    t_d = t[np.nonzero((t > 0.6) & (M > 0.5 * (M0 + M1)))[0][0]] - 0.6
    sel = t >= 0.6
    ref = cpl_step_response(0.010, 0.3, 0.005, U0, P0, P1, np.maximum(t[sel] - 0.6 - t_d, 0.0))
    swing = ref[0] - ref.min()
    # measured: undershoot 3355.0 V against 3357.0 V (1 % of the 216 V swing); the whole trace within 34 V (the
    # chain's torsional oscillation at constant speed makes the power swing +-300 kW around its mean: the
    # closed form has a constant power); final level 0.1 %
    assert u[sel].min() == pytest.approx(ref.min(), abs=0.05 * swing)
    assert np.abs(u[sel] - ref).max() < 0.25 * swing
    assert float(np.mean(u[t > 1.0])) == pytest.approx(ref[-1], rel=3e-3)
    assert P1 > 2.0 * P0


@pytest.mark.parametrize("system,f_line", [("ac-15kV-16.7Hz", 50.0 / 3.0), ("ac-25kV-50Hz", 50.0)])
def test_kernel_4qc_ripple_and_its_torque_line_without_feedforward(system, f_line):
    params = load_params()
    pp = params.motor.pole_pairs
    f1, slip = 51.5, 0.01
    C = 0.010
    sc = {"bench.supply": "pwm", "bench.frequency": f1, "bench.voltage": 1890.0,
          "bench.speed": 2.0 * math.pi * f1 * (1.0 - slip) / pp, "duration": 3.0, "outputs.start": 2.0,
          "outputs.rate": 10000.0, "parameters": {"dclink": {"U_supply": U0, "system": system, "C": C}}}
    r = simulate(params, load_scenario("bench", sc))
    F_r = 2.0 * f_line
    u = r["u_dc"]
    dU = line_magnitude(u, 10000.0, F_r)
    # (the ripple itself differs from P/(2 omega_L C U) here, by -14 % at 16.7 Hz: the open-loop machine's own
    # power pulsates with the ripple, so the load is not the constant power of the formula; measured 144 V)
    assert 0.01 < dU / U0 < 0.06
    # torque line at F_r against the linear machine with the measured ripple: the bench modulates with the
    # nominal U_dc (no feed-forward), so the stator voltage is the pattern times u_dc/U_dc
    U1 = 1890.0 * math.sqrt(2.0 / 3.0)
    T_ref = ripple_torque_line(pack_motor(params.motor), U1, 2 * math.pi * f1, 2 * math.pi * f1 * (1 - slip),
                               dU / float(np.mean(u)), 2 * math.pi * F_r)
    T_sim = line_magnitude(r["M_e"], 10000.0, F_r)
    # measured 1784 vs 1781 N·m (16.7 Hz, near the beat f1 - 2 f_L = 18 Hz) and 428.2 vs 426.8 N·m (50 Hz): the
    # held (sampled) DC voltage and the 4QC's own 4 f_L content remain; allowed 1 %
    assert T_sim == pytest.approx(T_ref, rel=0.01)


@pytest.mark.parametrize("system,f_line", [("ac-15kV-16.7Hz", 50.0 / 3.0), ("ac-25kV-50Hz", 50.0)])
def test_4qc_ripple_with_a_constant_load(system, f_line):
    C = 0.010
    P = 1.6e6
    _link, xp, xs = rows(system=system, C=C)
    Ts = 0.5 / 725.0
    t = np.arange(1, int(3.0 / Ts)) * Ts
    u = np.array([dclink_advance(xp, xs, tk, P / U0) for tk in t])
    keep = t > 2.0
    dU = line_magnitude(u[keep], 1 / Ts, 2 * f_line)
    # P/(2 omega_L C U): 424 V at 16.7 Hz, 141 V at 50 Hz (3.6 kV, 1.6 MW, 10 mF); the formula neglects the ripple's
    # effect on the ripple current (a second-order term, a few 0.1 %) and the PI's slight damping
    assert dU == pytest.approx(qc_ripple(P, 2 * math.pi * f_line, C, U0), rel=0.01)
    assert float(np.mean(u[keep])) == pytest.approx(U0, rel=1e-3)
