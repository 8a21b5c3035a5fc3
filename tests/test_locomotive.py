"""Several wheelset drives in one compiled loop: the Bo'Bo' locomotive against independent references.

* Four identical drives, each on its own share of the vehicle (``vehicle_model = "shares"``), are four copies of
  the single-wheelset run of the same share, bit for bit: the loop over drives does for each what the single
  drive does, in the same order.
* Four identical drives on the locomotive's one mass stay identical to each other, bit for bit, and move like
  one drive on a quarter of the mass (to rounding: the vehicle sums eight creep forces instead of two).
* The whole locomotive's energy and momentum balances close at the level of the integrator's error.
* The protection across the axles: the reference speed is formed from all wheelsets; an axle driven into a slide
  is cut and the others are not; when all axles slip together the minimum-speed reference drifts up with them,
  so the standard protection reacts later than with a measured vehicle speed (its known weakness).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from raildrive.errors import ParameterError, ScenarioError
from raildrive.parameters import load_params
from raildrive.parameters.locomotive import locomotive_drives
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate

AXLES = (1, 2, 3, 4)
DRIVE_CHANNELS = ["M_e", "i_1q", "psi_2", "omega_R", "torque_k_R", "torque_k_A", "slip_W1", "T_W2", "E_dc",
                  "E_slip", "M_ref"]



def test_locomotive_parameters_override_one_axle_and_name_it_in_errors(params):
    p = load_params(None, ["locomotive.drives.3.vehicle.wheel_radius=0.585"])
    radii = [d.vehicle.wheel_radius for d in locomotive_drives(p)]
    assert radii == [0.625, 0.625, 0.585, 0.625]
    with pytest.raises(ParameterError, match=r"locomotive\.drives\.2\.motor\.R_9.*unknown key"):
        load_params(None, ["locomotive.drives.2.motor.R_9=1.0"])
    with pytest.raises(ParameterError, match=r"locomotive\.drives\.2\.motor\.R_1"):
        load_params(None, ["locomotive.drives.2.motor.R_1=-1.0"])
    with pytest.raises(ParameterError, match="not an axle number"):
        load_params(None, ["locomotive.drives.5.motor.R_1=0.02"])


def test_locomotive_scenarios_check_their_axles(params):
    event = {"kind": "friction", "time": 1.0, "wheel": "W1", "condition": "contaminated", "axle": 5}
    with pytest.raises(ScenarioError, match="axle 5 does not exist"):
        simulate(params, load_scenario("locomotive-adhesion-loss", {"duration": 0.1, "events": [event]}))
    with pytest.raises(ScenarioError, match="one axle"):
        load_scenario("adhesion-loss", {"events": [{**event, "axle": 2}]})


def test_four_drives_on_their_own_shares_are_four_copies_of_the_single_drive():
    p = load_params(None, ['locomotive.vehicle_model="shares"'])
    ov = {"duration": 1.5, "stop_speed": None, "initial_speed": 5.0, "torque_ramped": False,
          "parameters": {"vehicle.trailing_mass": 30000.0}}
    single = simulate(p, load_scenario("acceleration", ov))
    loco = simulate(p, load_scenario("acceleration", {**ov, "model": "locomotive"}))
    for axle in AXLES:
        for ch in DRIVE_CHANNELS:
            np.testing.assert_array_equal(loco[f"{ch}_{axle}"], single[ch], err_msg=f"{ch}_{axle}")
    np.testing.assert_array_equal(loco["v"], single["v"])
    assert loco.metadata["steps"] == single.metadata["steps"]


def test_identical_drives_on_one_mass_stay_identical_and_move_like_a_quarter():
    params = load_params(None, ['locomotive.vehicle_model="rigid"'])
    # the locomotive + a 120 t train = 4 x (a quarter of the locomotive + 30 t), and the Davis terms of the default
    # set are the single wheelset's times four: the locomotive is four single-wheelset runs, up to the rounding of
    # sums
    ov = {"duration": 1.5, "stop_speed": None, "initial_speed": 5.0, "torque_ramped": False}
    loco = simulate(params, load_scenario("acceleration", {
        **ov, "model": "locomotive", "parameters": {"locomotive.trailing_mass": 120000.0}}))
    single = simulate(params, load_scenario("acceleration", {**ov, "parameters": {
        "vehicle.trailing_mass": 30000.0, "vehicle.mass": params.locomotive.mass / 4}}))
    for ch in DRIVE_CHANNELS:
        for axle in AXLES[1:]:
            np.testing.assert_array_equal(loco[f"{ch}_{axle}"], loco[f"{ch}_1"], err_msg=f"{ch}_{axle}")
        ref = single[ch]
        scale = float(np.max(np.abs(ref)))
        # rounding of (F_1 + ... + F_8 - R) / (4 m) against (F_1 + F_2 - R/4) / m, grown over 1.5 s of a
        # stable run: measured <= 2e-12 of the channel's range
        assert float(np.max(np.abs(loco[f"{ch}_1"] - ref))) <= 1e-9 * scale, ch


@pytest.fixture(scope="module")
def rigid():
    return load_params(None, ['locomotive.vehicle_model="rigid"'])


def _locomotive_run(params, **overrides):
    base = {"duration": 1.0, "stop_speed": None, "initial_speed": 12.0, "torque_ramped": False,
            "outputs.rate": 20000.0}
    return simulate(params, load_scenario("locomotive-acceleration", {**base, **overrides}))


@pytest.mark.parametrize("vehicle", ["rigid", "body"])
def test_locomotive_energy_balance_closes(vehicle):
    # The single drive's balances (tests/test_energy.py), summed over the axles: the electrical input of all four
    # drives goes into losses, stored energies of machines and chains, creep losses and the vehicle; on the body
    # the vehicle's share is its kinetic and potential energy, its dampers and the resistance, and the drives'
    # housing reactions do work on it (E_react) that the drive model, holding its housing still, does not draw.
    p = load_params(None, [f'locomotive.vehicle_model="{vehicle}"'])
    friction = [{"kind": "friction", "time": 0.3, "axle": 1, "wheel": "W1", "condition": "wet", "ramp": 0.02}]
    r = _locomotive_run(p, events=friction)
    d = {name: r[name] - r[name][0] for name in r.names}
    drives = sum(d[f"{c}_{a}"] for a in AXLES for c in ("E_cu", "E_mag", "E_kin_chain", "E_pot_chain", "E_damp",
                                                           "E_slip"))
    e_dc = sum(d[f"E_dc_{a}"] for a in AXLES)
    vehicle_energy = d["E_kin_vehicle"] + d["E_res"]
    if vehicle == "body":
        vehicle_energy = vehicle_energy + d["E_pot_vehicle"] + d["E_damp_vehicle"] - d["E_react"]
    residual = e_dc - drives - vehicle_energy
    throughput = float(np.max(np.abs(e_dc)))
    # at the last sample (a step end) RK4's error of the flux rotation, (h omega_1)^4/120 per unit time with h
    # = 50 us and f_1 ~ 25 Hz: ~1e-9 relative; measured 3.2e-11 (rigid). The smallest term, one axle's damper
    # losses, is 7.5e-7 of the throughput: leaving it out fails the check by a factor of 75.
    assert abs(residual[-1]) <= 1e-8 * throughput
    # and the vehicle's own balance: the creep forces' work is the vehicle's kinetic energy and resistance
    vehicle_balance = d["E_trac"] - vehicle_energy
    assert abs(vehicle_balance[-1]) <= 1e-8 * float(np.max(np.abs(d["E_trac"])))
    if vehicle == "body":  # the body's terms are really there, far above the tolerance
        assert min(abs(d["E_pot_vehicle"][-1]), abs(d["E_damp_vehicle"][-1]), abs(d["E_react"][-1])) > 1e-6 * throughput


@pytest.mark.parametrize("vehicle", ["rigid", "body"])
def test_locomotive_momentum_balance_closes(vehicle):
    # d/dt of the momentum along the track = sum of the eight creep forces - resistance - m g sin(atan(gradient));
    # the train rolls without resistance here so that all external forces are known from recorded channels.
    # The forces are recorded at 20 kHz and integrated by the trapezoidal rule, whose error on the drive-mode
    # ringing (<= 100 Hz) is below (2 pi 100 / 20 kHz)² / 12 ~ 1e-4 of the ringing's impulse, which itself nearly
    # cancels: measured 5e-10 of the momentum change (rigid). A missing gradient (0.5 %) or one wheel's force
    # (1/8) is far beyond 1e-6.
    p = load_params(None, [f'locomotive.vehicle_model="{vehicle}"'])
    loco = p.locomotive
    r = _locomotive_run(p, gradient=0.005, parameters={"locomotive.trailing_mass": 150000.0,
                                                        "locomotive.trailing_resistance_A": 0.0,
                                                        "locomotive.trailing_resistance_B": 0.0,
                                                        "locomotive.trailing_resistance_C": 0.0})
    m = loco.mass + 150000.0
    v = r["v"]
    resistance = (loco.resistance_A + loco.resistance_B * np.abs(v) + loco.resistance_C * v * v) * v / np.sqrt(
        v * v + 1e-4)
    force = sum(r[f"T_{w}_{a}"] for a in AXLES for w in ("W1", "W2")) - resistance
    force = force - m * 9.80665 * math.sin(math.atan(0.005))
    impulse = float(np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(r.time)))
    dp = m * (v[-1] - v[0]) if vehicle == "rigid" else r["p_x"][-1] - r["p_x"][0]
    assert impulse == pytest.approx(dp, rel=1e-6)


@pytest.mark.parametrize("calibrated", [True, False])
def test_reference_speed_comes_from_the_slowest_wheelset(calibrated):
    # A worn wheelset (1170 mm instead of 1250 mm) turns 6.8 % faster at the same speed. With its radius
    # calibrated the protection reads its true circumferential speed, and the reference is the four wheelsets'
    # common speed. Converted with the nominal radius it reads 6.8 % high: the reference still comes from the
    # slowest, the other three, and the worn axle seems to slip by 6.8 % of the speed (0.8 m/s here), a false
    # detection that cuts its torque.
    sets = ["locomotive.drives.2.vehicle.wheel_radius=0.585"]
    if not calibrated:
        sets.append("locomotive.drives.2.antislip.wheel_radius=0.625")
    r = _locomotive_run(load_params(None, ['locomotive.vehicle_model="rigid"', *sets]), duration=0.5)
    read = {a: r[f"omega_R_{a}"] * (0.585 if a == 2 and calibrated else 0.625) / 4.3 for a in AXLES}
    slowest = np.minimum.reduce([read[a] for a in AXLES])
    tail = r.time > 0.3
    for a in AXLES:
        # the reference is the slowest reading, once the start's ringing (faster than the rate limit) is over;
        # between samples the readings move by up to 2 mm/s (0.6 mm/s of acceleration per sample, and the drive
        # mode's ringing after a cut); it lags by the 1 m/s² rate limit, the wheelsets accelerating at 0.9 m/s²
        assert np.all(r[f"v_ref_{a}"][tail] <= slowest[tail] + 3e-3)
        np.testing.assert_allclose(r[f"v_ref_{a}"][tail], slowest[tail], atol=0.05)
    seeming_slip = read[2] - r["v_ref_2"]
    first = r.metadata["antislip_first_detection_per_axle_s"]
    if calibrated:
        assert np.all(seeming_slip[tail] < 0.06)  # the creep of the wheelset and the rate limit's lag only
        assert first == [None] * 4
    else:
        assert np.all(seeming_slip[tail] > 0.7)
        assert first[1] is not None and first[0] is None and first[2:] == [None, None]


def test_an_axle_driven_into_a_slide_is_cut_and_the_others_are_not(rigid):
    params = rigid
    # both wheels of axle 1 on wet rail at full torque and 43 km/h: the wheelset slides as a whole
    wet = [{"kind": "friction", "time": 0.2, "axle": 1, "wheel": w, "condition": "wet", "ramp": 0.02}
           for w in ("W1", "W2")]
    r = _locomotive_run(params, duration=1.5, events=wet)
    first = r.metadata["antislip_first_detection_per_axle_s"]
    assert first[0] is not None and 0.2 < first[0] < 0.8
    assert first[1:] == [None, None, None]
    assert np.min(r["M_lim_1"]) < 0.7 * 8000.0
    for a in AXLES[1:]:
        assert np.all(r[f"antislip_active_{a}"] == 0.0)


#: First detection time and drift of each reference source, for the second parametrisation to compare (kept in
#: this process only: pytest's cache would carry a value from an earlier run, and may be switched off).
_DRIFT: dict[str, list[float]] = {}


@pytest.mark.parametrize("source", ["wheelsets", "measured"])
def test_all_axles_slipping_together_drag_the_minimum_speed_reference_along(source):
    # All rails degrade slowly into wet under full torque: the four wheelsets creep up together. With the
    # reference from the wheelsets (the slowest, followed at up to 1 m/s²) it drifts up with them and the slip
    # criterion sees no slip; with a measured vehicle speed it sees it. (The acceleration criterion is set to
    # 3 m/s², the top of the usual 1-3 m/s², so that the slip criterion alone tells the two apart.)
    p = load_params(None, [f'locomotive.reference.source="{source}"', "antislip.accel_threshold=3.0",
                           'locomotive.vehicle_model="rigid"'])
    wet = [{"kind": "friction", "time": 0.5, "wheel": w, "condition": "wet", "ramp": 5.0} for w in ("W1", "W2")]
    r = simulate(p, load_scenario("locomotive-acceleration", {
        "duration": 8.0, "initial_speed": 11.0, "torque_ramped": False, "stop_speed": None, "events": wet,
        "outputs.rate": 1000.0}))
    first = r.metadata["antislip_first_detection_per_axle_s"]
    assert all(f is not None for f in first)
    t_first = min(first)
    before = r.time < t_first
    drift = float(np.max((r["v_ref_1"] - r["v"])[before]))
    _DRIFT[source] = [t_first, drift]
    if source == "wheelsets":
        assert drift > 0.3  # m/s: the reference has left the vehicle speed
    else:
        assert drift < 0.1  # the measured speed's noise and filter lag only
    other = _DRIFT.get("wheelsets" if source == "measured" else "measured")
    if other is not None:  # the second of the two runs compares them: the drifting reference reacts later
        t_wheelsets, t_measured = (other[0], t_first) if source == "measured" else (t_first, other[0])
        assert t_wheelsets > t_measured + 0.1


def test_carriers_with_offsets_and_frequencies_merge_into_one_step_sequence(rigid):
    params = rigid
    # interleaved carriers (axle N offset by (N-1)/4 of the period) and one inverter at another frequency: the
    # steps are cut at the union of all switching instants, and the mean torque does not change
    # steps of up to 1 ms: then a step is an interval between two events (the contact bound is 0.9 ms at
    # 15 m/s); one synchronous carrier cuts a half period into four, four unsynchronised ones into about 16
    ov = {"duration": 0.4, "initial_speed": 15.0, "solver.max_step": 1e-3}
    same = _locomotive_run(params, **ov)
    p = load_params(None, ['locomotive.vehicle_model="rigid"', "locomotive.drives.2.inverter.carrier_offset=0.25",
                           "locomotive.drives.3.inverter.carrier_offset=0.5",
                           "locomotive.drives.4.inverter.f_carrier=700.0"])
    mixed = _locomotive_run(p, **ov)
    assert mixed.metadata["steps"] > 3 * same.metadata["steps"]
    tail = same.time > 0.2
    for a in AXLES:
        # the mean torque over 0.2 s: the PWM ripple averages out, the torque command is the same
        assert np.mean(mixed[f"M_e_{a}"][tail]) == pytest.approx(np.mean(same[f"M_e_{a}"][tail]), rel=2e-3)


def test_the_axle_hung_locomotive_runs():
    p = load_params("bobo-6400kw-axle-hung")
    r = _locomotive_run(p, duration=0.3)
    assert "torque_k_G2W2_4" in r.names and "torque_k_C2C1_1" not in r.names
    assert r["v"][-1] > r["v"][0]


def test_the_shipped_locomotive_adhesion_loss_self_excites_the_leading_axle_only(params):
    # the patch at the low end of the band that self-excites (the scenario's comment), so that the oscillation
    # grows within a short run: the leading axle's W1, which the body unloads, oscillates; the others hold
    r = simulate(params, load_scenario("locomotive-adhesion-loss", {
        "duration": 7.0, "outputs.rate": 1450.0,
        "parameters": {"locomotive.trailing_mass": 2080000.0, "contact.conditions.contaminated.mu_0": 0.31}}))
    late = r.time > 4.0
    twist = {a: float(np.ptp(r[f"twist_axle_{a}"][late])) for a in AXLES}
    assert twist[1] > 10.0 * max(twist[a] for a in AXLES[1:])
    first = r.metadata["antislip_first_detection_per_axle_s"]
    assert first[0] is not None and first[1:] == [None, None, None]
    # the unloading is the body's: the leading axle carries less than its static share, the last one more
    assert np.mean(r["Q_W1_1"]) < 0.92 * 108118.0 < 1.08 * 108118.0 < np.mean(r["Q_W1_4"])


TORQUE_COMP = 6000.0  # N·m per drive


@pytest.fixture(scope="module")
def full_torque_runs(params):
    """Steady running on the body at 6 kN·m per drive (the adhesion-loss conditions on dry rail, the train 3/4 as
    heavy), without and with axle-load compensation. Below the torque limit of 8 kN·m, so that the compensation
    can raise the set-points of the loaded axles as well as lower those of the unloaded ones."""
    runs = {}
    for comp in (False, True):
        runs[comp] = simulate(params, load_scenario("locomotive-adhesion-loss", {
            "duration": 3.0, "outputs.rate": 1450.0, "events": [], "torque_request": TORQUE_COMP,
            "parameters": {"locomotive.trailing_mass": 1500000.0, "locomotive.axle_load_compensation": comp}}))
    return runs


def test_axle_load_compensation_equalises_the_used_adhesion_as_the_steady_solve_predicts(params, full_torque_runs):
    # Independent reference: the body's static solve (analysis.vehicle) for the gains g_j and the loads, and the
    # control law's steady set-points T_j = T* 4 Q_0,j (1 + g_j F) / sum_k Q_0,k (1 + g_k F), F = 4 i T* / r.
    from raildrive.analysis.vehicle import compensation, load_transfer
    from raildrive.models.body import body_model

    model = body_model(params)
    comp = compensation(model)
    gear, radius = params.drivetrain.gear_ratio, params.vehicle.wheel_radius
    q_pred = comp.static_axle_loads * (1.0 + comp.gain * 4 * TORQUE_COMP * gear / radius)
    steady = {}
    for c, r in full_torque_runs.items():
        late = r.time > 2.0
        f = np.array([np.mean(r[f"T_W1_{a}"][late] + r[f"T_W2_{a}"][late]) for a in AXLES])
        q = np.array([np.mean(r[f"Q_W1_{a}"][late] + r[f"Q_W2_{a}"][late]) for a in AXLES])
        m_ref = np.array([np.mean(r[f"M_ref_{a}"][late]) for a in AXLES])
        accel = np.polyfit(r.time[late], r["v"][late], 1)[0]
        steady[c] = (f, q, m_ref, accel)
    f_on, q_on, m_on, a_on = steady[True]
    # the set-points are the control law's, with the actual effort of the other drives' commands
    np.testing.assert_allclose(m_on, TORQUE_COMP * 4 * q_pred / q_pred.sum(), rtol=1e-9)
    # the axle loads are the static solve's under the efforts the wheels transmit, to 0.3 %: the steady solve
    # leaves out the moments of the running resistance and the drag at their heights, which the run has (the same
    # 0.1-0.24 % without compensation)
    lt = load_transfer(model, float(f_on.sum()), acceleration=a_on, axle_efforts=f_on)
    np.testing.assert_allclose(q_on, lt.axle_loads, rtol=3e-3)
    use_on = f_on / q_on / (f_on.sum() / q_on.sum()) - 1.0
    f_off, q_off, m_off, _ = steady[False]
    use_off = f_off / q_off / (f_off.sum() / q_off.sum()) - 1.0
    # docs/theory/vehicle.md: without compensation axle 1 uses 11.6 % more than the mean at 220 kN, axle 4 9.4 %
    # less (here 162 kN: about 3/4 of that); with it the remainder is second order in F (±0.3 % at 220 kN)
    assert use_off[0] > 0.06 and use_off[3] < -0.045
    assert np.max(np.abs(use_on)) < 0.005
    # the total tractive effort is kept
    np.testing.assert_allclose(m_off, TORQUE_COMP, rtol=1e-12)
    assert math.isclose(f_on.sum(), f_off.sum(), rel_tol=1e-3)


def test_axle_load_compensation_needs_the_body():
    with pytest.raises(ParameterError, match="axle_load_compensation needs the body"):
        load_params(overrides=["locomotive.axle_load_compensation=true", "locomotive.vehicle_model=rigid"])


def test_the_run_summary_has_per_axle_metrics(full_torque_runs):
    from raildrive.analysis.summary import metric_unit

    r = full_torque_runs[False]
    m = r.summary()["metrics"]
    for a in AXLES:
        assert m[f"min_Q_W1_{a}"] == float(np.min(r[f"Q_W1_{a}"]))
        assert m[f"max_abs_M_e_{a}"] == float(np.max(np.abs(r[f"M_e_{a}"])))
        assert m[f"antislip_active_{a}_first_s"] is None  # dry rail, no slip
        assert metric_unit(r, f"min_Q_W2_{a}") == r.unit(f"Q_W2_{a}")
    assert m["max_abs_F_c"] == float(np.max(np.abs(r["F_c"])))
    # the leading axle is unloaded by the tractive effort, the last one loaded
    assert m["min_Q_W1_1"] < m["min_Q_W1_4"]


def test_a_tractive_effort_step_rings_body_and_bogie_pitch_at_their_eigenfrequencies_in_the_full_run(params):
    # The whole loop (four drives, creep, the body): the torque request steps from 4 to 8 kN·m per drive at 0.5 s
    # (a fast torque rate so that it is a step); the car body and the leading bogie then ring in their own modes,
    # the independent reference being the body model's eigenvalues (analysis.vehicle.body_modes).
    from scipy.signal import find_peaks

    from raildrive.analysis.vehicle import body_modes
    from raildrive.models.body import body_model

    r = simulate(params, load_scenario("locomotive-adhesion-loss", {
        "duration": 10.5, "outputs.rate": 500.0, "solver.inverter": "averaged", "torque_request": 4000.0,
        "events": [{"kind": "torque", "time": 0.5, "value": 8000.0}],
        "parameters": {"locomotive.trailing_mass": 2080000.0, "control.torque_rate_max": 1.0e6}}))
    late = r.time > 0.6
    t = r.time[late]
    modes = {m.name: m for m in body_modes(body_model(params))}

    def peaks(sig, count):
        sig = sig - np.polyval(np.polyfit(t, sig, 1), t)  # the slow drift of the speeding-up train out
        n = 8 * sig.size
        spec = np.abs(np.fft.rfft(sig * np.hanning(sig.size), n))
        freq = np.fft.rfftfreq(n, t[1] - t[0])
        idx, _ = find_peaks(spec)
        return freq[idx[np.argsort(-spec[idx])][:count]]

    def near(fr, name):  # within the mode's half-power half-width zeta f (0.11 Hz body, 0.44 Hz bogie pitch)
        md = modes[name]
        return abs(fr - md.damped_frequency_hz) < md.damping_ratio * md.frequency_hz

    assert near(peaks(r["theta_b"][late], 1)[0], "body pitch")
    assert any(near(fr, "bogie pitch (in phase)") for fr in peaks(r["theta_f1"][late], 4))
