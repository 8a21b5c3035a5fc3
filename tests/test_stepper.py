"""The drive stepped from outside (co-simulation): it must run the same drive as a scenario does.

The stepper holds the wheelset speed the host gives it; a constant-speed scenario holds the vehicle speed. With
the same torque request and friction, both runs integrate the same equations; the stepper's calls end at every
communication point (1 ms here), which cuts a few of the kernel's steps differently, so the two agree to the
RK4 error of the default step (measured 2e-9 relative), not bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from raildrive.errors import InputError
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate
from raildrive.simulation.stepper import OUTPUTS, DriveStepper, StepInputs

V = 23.8889


@pytest.fixture(scope="module")
def runs(params):
    r = simulate(params, load_scenario("constant-speed", {"torque_ramped": True, "outputs.start": 0.0,
                                                          "duration": 0.5}))
    st = DriveStepper(params, initial_speed=V)
    inp = StepInputs(8000.0, V, (106650.0, 106650.0), ("dry", "dry"))
    outs = [st.step(k * 1e-3, inp) for k in range(501)]
    return r, outs


def test_stepper_runs_the_drive_of_the_scenario(runs):
    r, outs = runs
    last = outs[-1]
    assert set(last) == set(OUTPUTS)
    for mine, theirs in (("F_W1", "T_W1"), ("F_W2", "T_W2"), ("torque_axle", "torque_k_A"), ("M_e", "M_e"),
                         ("omega_W1", "omega_W1")):
        assert last[mine] == pytest.approx(r[theirs][-1], rel=1e-6), mine
    # along the run, not only at its end
    f = np.array([o["F_W1"] for o in outs[100::50]])
    np.testing.assert_allclose(f, r["T_W1"][1000::500][: f.size], rtol=1e-6)


def test_stepper_mean_dc_current_is_the_dc_energy_over_the_step(runs):
    # over many steps the mean DC current times U_dc is the mean DC power of the run (the energy integral)
    r, outs = runs
    i_dc = np.array([o["i_dc"] for o in outs[401:]])
    p_run = (r["E_dc"][-1] - r["E_dc"][4000]) / (r.time[-1] - r.time[4000])
    assert np.mean(i_dc) * 3600.0 == pytest.approx(p_run, rel=1e-6)


def test_stepper_follows_the_host_speed(params):
    st = DriveStepper(params, initial_speed=10.0)
    for k in range(1, 301):  # the host accelerates the wheelset at 1 m/s²
        v = 10.0 + 1e-3 * k
        o = st.step(k * 1e-3, StepInputs(4000.0, v, (106650.0, 106650.0), ("dry", "dry")))
    wheel_speed = o["omega_W1"] * params.vehicle.wheel_radius
    assert 0.0 < wheel_speed - v < 0.05  # the wheel runs at the host's speed plus its creep


@pytest.mark.parametrize("bad", [
    {"torque_request": math.nan}, {"torque_request": -1.0}, {"speed": math.inf}, {"wheel_loads": (0.0, 1e5)},
    {"wheel_loads": (1e5,)}, {"conditions": ("dry", "sand")},
])
def test_stepper_rejects_bad_inputs(params, bad):
    st = DriveStepper(params, initial_speed=10.0)
    good = {"torque_request": 1000.0, "speed": 10.0, "wheel_loads": (1e5, 1e5), "conditions": ("dry", "dry")}
    with pytest.raises(InputError):
        st.step(1e-3, StepInputs(**{**good, **bad}))


def test_stepper_rejects_going_back_in_time(params):
    st = DriveStepper(params, initial_speed=10.0)
    inp = StepInputs(1000.0, 10.0, (1e5, 1e5), ("dry", "dry"))
    st.step(2e-3, inp)
    with pytest.raises(InputError, match="not before"):
        st.step(1e-3, inp)


def test_stepper_torque_start_is_the_unramped_scenario(params):
    # torque_start: the reference starts at the request, as a scenario with torque_ramped = false
    r = simulate(params, load_scenario("constant-speed", {"outputs.start": 0.0, "duration": 0.1}))
    st = DriveStepper(params, initial_speed=V, torque_start=8000.0)
    inp = StepInputs(8000.0, V, (106650.0, 106650.0), ("dry", "dry"))
    outs = [st.step(k * 1e-3, inp) for k in range(101)]
    f = np.array([o["torque_axle"] for o in outs[10::10]])
    ref = r["torque_k_A"][100::100][: f.size]
    assert f.size == ref.size == 10
    np.testing.assert_allclose(f, ref, rtol=0, atol=1e-6 * np.max(np.abs(ref)))
