"""Electrical Campbell line families against the worked example of the default drive (z 20/86, f_c 725 Hz).

The reference values are the hand-computed table of docs/theory/inverter.md (f1 = 0.6145 Hz per km/h at 1 % slip):
86 km/h async 725 Hz, 200 km/h six-step; the crossings with the default modes (315, 569.4, 1088.4, 2191.9 Hz).
The project's f1 carries the slip at the operating torque, not a fixed 1 %: tolerances 0.5 % on frequencies and
0.3 km/h on crossings (measured 84.27, 85.31, 147.69, 198.28 km/h).
"""

from __future__ import annotations

import numpy as np
import pytest

from raildrive.analysis.campbell import family_crossings, family_lines
from raildrive.analysis.lines_electrical import (
    dclink_lines,
    pwm_lines,
    sensor_lines,
    sync_torque_orders,
)
from raildrive.parameters import load_params
from raildrive.parameters.loader import with_overrides

KMH = 1 / 3.6
SCHEDULE = [{"mode": "async", "f1_max": 56.0}, {"mode": "sync", "pulses": 9, "f1_max": 80.0}, {"mode": "six-step"}]


def at(curves, label, v_kmh, params):
    v = np.array([v_kmh * KMH])
    c = {x.label: x for x in curves(params, v)}
    return float(c[label].frequency_hz[0])


@pytest.fixture(scope="module")
def params():
    return with_overrides(load_params(), {"inverter.pulse_schedule": SCHEDULE, "inverter.dead_time": 15e-6})


def test_worked_example_86_kmh(params):
    ref = {"f_PWM - 3f1": 566.5, "f_PWM + 3f1": 883.5, "2f_PWM": 1450.0, "2f_PWM - 6f1": 1132.9,
           "2f_PWM + 6f1": 1767.1, "dead time 6f1": 317.1, "f_PWM - 2f1": 725 - 2 * 52.84}
    for label, f in ref.items():
        assert at(pwm_lines, label, 86.0, params) == pytest.approx(f, rel=5e-3), label
    assert at(sensor_lines, "sensor offset f1", 86.0, params) == pytest.approx(52.8, rel=5e-3)
    assert at(sensor_lines, "sensor gain 2f1", 86.0, params) == pytest.approx(105.7, rel=5e-3)
    ac = with_overrides(params, {"dclink": {"U_supply": 3600.0, "system": "ac-15kV-16.7Hz"}})
    assert at(dclink_lines, "f1 - 33.3 Hz (current)", 86.0, ac) == pytest.approx(19.5, abs=0.3)
    assert at(dclink_lines, "f1 + 33.3 Hz (current)", 86.0, ac) == pytest.approx(86.2, abs=0.3)


def test_worked_example_200_kmh_six_step(params):
    for o, f in ((6, 737.4), (12, 1474.7), (18, 2212.1)):
        assert at(pwm_lines, f"six-step {o}f1", 200.0, params) == pytest.approx(f, rel=5e-3)
    # the asynchronous lines do not exist there
    assert np.isnan(at(pwm_lines, "f_PWM - 3f1", 200.0, params))
    assert at(sensor_lines, "sensor gain 2f1", 200.0, params) == pytest.approx(245.8, rel=5e-3)
    ac = with_overrides(params, {"dclink": {"U_supply": 3600.0, "system": "ac-25kV-50Hz"}})
    assert at(dclink_lines, "f1 - 100.0 Hz (current)", 200.0, ac) == pytest.approx(22.9, abs=0.6)
    assert at(dclink_lines, "f1 + 100.0 Hz (current)", 200.0, ac) == pytest.approx(222.9, abs=0.6)


def test_worked_example_crossings():
    # async everywhere (today's default) with dead time, and six-step from 80 Hz on, as in the worked example;
    # the crossings as the Campbell diagram finds them (grid sign changes refined by brentq)
    v = np.linspace(1.0, 200.0, 4000) * KMH

    def crossing_speeds(p, label, f_mode):
        lines, freqs = family_lines(p, pwm_lines, v)
        k = next(i for i, ln in enumerate(lines) if ln.label == label)
        return family_crossings(p, lines[k], freqs[k], v, f_mode)

    p_async = with_overrides(load_params(), {"inverter.dead_time": 15e-6})
    assert crossing_speeds(p_async, "f_PWM - 3f1", 569.4)[0] / KMH == pytest.approx(84.4, abs=0.3)
    assert crossing_speeds(p_async, "dead time 6f1", 315.0)[0] / KMH == pytest.approx(85.4, abs=0.3)
    p_six = with_overrides(load_params(), {"inverter.pulse_schedule": [{"mode": "async", "f1_max": 80.0},
                                                                       {"mode": "six-step"}]})
    assert crossing_speeds(p_six, "six-step 12f1", 1088.4)[0] / KMH == pytest.approx(147.6, abs=0.3)
    assert crossing_speeds(p_six, "six-step 18f1", 2191.9)[0] / KMH == pytest.approx(198.2, abs=0.3)


def test_sync_stage_lines_exist_only_in_its_range(params):
    v = np.linspace(1.0, 200.0, 400) * KMH
    c = {x.label: x for x in pwm_lines(params, v)}
    assert sync_torque_orders(9) == [6, 12, 18]
    assert sync_torque_orders(15) == [12, 18, 30]
    line = c["sync 9P 12f1"]
    ok = np.isfinite(line.frequency_hz)
    f1 = line.frequency_hz[ok] / 12
    assert ok.any() and f1.min() >= 56.0 and f1.max() < 80.0
    assert {x.kind for x in pwm_lines(params, v)} == {"pwm-current", "pwm-torque"}
    assert {x.kind for x in sensor_lines(params, v)} == {"sensor"}


def test_the_campbell_diagram_draws_the_families_the_set_configures(tmp_path):
    from scipy.optimize import brentq

    from raildrive.analysis.campbell import campbell_diagram, supply_frequency

    plain = campbell_diagram(load_params()).to_dict()
    assert {ln["kind"] for ln in plain["lines"]} & {"sensor", "dc-link"} == set()  # exact sensors, ideal link
    f = tmp_path / "sensors.toml"
    f.write_text('base = "bobo-6400kw"\nname = "s"\n[sensors.current]\noffset_a = 3.0\ngain_b = 0.003\n'
                 '[inverter]\ndc_ripple_amplitude = 0.02\n')
    p = load_params(str(f))
    d = campbell_diagram(p).to_dict()
    kinds = {ln["label"]: ln["kind"] for ln in d["lines"]}
    assert kinds["sensor offset f1"] == "sensor" and kinds["sensor gain 2f1"] == "sensor"
    assert kinds[f"DC ripple {p.inverter.dc_ripple_frequency:g} Hz"] == "dc-link"
    # the gain line's crossing with the first drive mode where 2 f1(v) equals its eigenfrequency (closed form)
    hit = [r for r in d["resonances"] if r["line"] == "sensor gain 2f1" and r["mode"] == 2]
    assert len(hit) == 1
    f_mode = hit[0]["frequency_hz"]
    v = brentq(lambda v: 2.0 * supply_frequency(p, v) - f_mode, 0.1, 60.0, xtol=1e-9)
    assert hit[0]["speed_kmh"] == pytest.approx(3.6 * v, abs=0.01)
