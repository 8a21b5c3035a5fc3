"""What ``raildrive run`` tells the user: the simulated time, values with units, the bench's operating
point (against the T-equivalent circuit, an independent reference), the compile notice, progress bars only
on a terminal.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

import raildrive.cli.run as cli_run
from cli_helpers import run_cli
from raildrive._numba_cache import COMPILE_TIME
from raildrive.analysis.summary import bench_metrics, run_summary
from raildrive.cli._common import format_quantity
from raildrive.models.motor import steady_state
from raildrive.parameters import load_params
from raildrive.scenarios import load_scenario
from raildrive.simulation import simulate
from raildrive.simulation.result import Result

CONTRACT = {"simulated_s", "wall_s", "realtime_factor", "metrics"}


def test_a_run_that_stops_at_its_stop_speed_says_so_with_the_time_it_simulated(tmp_path):
    argv = ["run", "acceleration", "--scenario-set", "stop_speed=1.0", "--duration", "8", "--out", str(tmp_path)]
    code, out, err = run_cli(argv)
    assert code == 0, err
    result = Result.load(tmp_path / "result.nc")
    simulated = float(result.time[-1] - result.time[0])
    assert 0.5 < simulated < 7.0  # it stopped well before the 8 s of the scenario
    head = out.splitlines()[0]
    assert head.startswith(f"acceleration: {simulated:.4g} s simulated in ")
    assert "stopped at the scenario's stop speed, 3.6 km/h (duration 8 s)" in head
    assert "8 s simulated" not in out
    v_line = next(ln for ln in out.splitlines() if ln.strip().startswith("v_final"))
    assert v_line.split()[1:] == [f"{result['v'][-1]:.4g}", "m/s", f"({result['v'][-1] * 3.6:.1f}", "km/h)"]
    assert "N·m" in out and "never" in out  # units on every value; flags that never acted
    assert not any(len(tok) > 12 and tok.replace(".", "").isdigit() for tok in out.split())  # no 16-digit floats
    assert f"written: {tmp_path / 'result.nc'}" in out
    assert "s simulated [" not in err  # stderr is no terminal here: no progress bar

    code, out, err = run_cli([*argv, "--json"])
    summary = json.loads(out)
    assert code == 0 and CONTRACT <= set(summary)  # the contract's keys stay
    assert summary["simulated_s"] == pytest.approx(simulated, abs=2e-4)
    assert summary["stopped_at_speed"] is True and summary["stop_speed"] == 1.0 and summary["duration_s"] == 8.0
    assert summary["result_file"] == str(tmp_path / "result.nc")
    assert summary["units"]["v_final"] == "m s-1" and summary["units"]["max_abs_torque_k_R"] == "N m"
    assert summary["units"]["antislip_active_first_s"] == "s"
    assert set(summary["units"]) == set(summary["metrics"])


def test_progress_bar_only_when_asked_or_on_a_terminal(tmp_path):
    argv = ["run", "acceleration", "--duration", "1.5", "--out", str(tmp_path)]
    code, _, err = run_cli(argv)
    assert code == 0 and "s simulated [" not in err
    code, _, err = run_cli([*argv, "--progress"])
    assert code == 0 and "1.5/1.5 s simulated" in err


def test_compile_notice_is_printed_once_when_the_cache_is_cold(tmp_path, monkeypatch):
    import raildrive._numba_cache as cache

    monkeypatch.setattr(cache, "kernel_is_cached", lambda: False)
    code, out, err = run_cli(["run", "acceleration", "--duration", "0.05", "--out", str(tmp_path), "--json"])
    assert code == 0 and json.loads(out)
    assert err.count("compiling the simulation kernel") == 1 and COMPILE_TIME in err
    monkeypatch.setattr(cache, "kernel_is_cached", lambda: True)
    code, _, err = run_cli(["run", "acceleration", "--duration", "0.05", "--out", str(tmp_path)])
    assert code == 0 and "compiling" not in err


def test_kernel_cache_state_is_read_from_numba(tmp_path):
    # a fresh cache folder holds no kernel: the notice would be printed (importing compiles nothing)
    probe = "from raildrive._numba_cache import kernel_is_cached; print(kernel_is_cached())"
    env = {"NUMBA_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    cold = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=120)
    assert cold.stdout.strip() == "False", cold.stderr
    simulate(load_params(), load_scenario("acceleration", {"duration": 0.01}))  # this process's cache: warm
    from raildrive._numba_cache import kernel_is_cached

    assert kernel_is_cached() is True


@pytest.mark.parametrize(
    ("value", "unit", "text"),
    [
        (9486.318, "N·m", "9486 N·m"),
        (33951.36, "N m", "33.95 kN·m"),
        (1385144.3, "W", "1.385 MW"),
        (0.0014049, "rad", "0.001405 rad"),
        (23.889291297775124, "m s-1", "23.89 m/s"),
        (0.4, "1", "0.4"),
        (None, "s", "-"),
        (math.nan, "A", "-"),
    ],
)
def test_format_quantity(value, unit, text):
    assert format_quantity(value, unit) == text


# -- the test bench ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bench_run():
    return simulate(load_params(), load_scenario("bench"))


def test_bench_summary_is_the_operating_point_against_the_equivalent_circuit(bench_run):
    params = load_params()
    sc = load_scenario("bench")
    u_peak = sc.bench.voltage * math.sqrt(2.0) / math.sqrt(3.0)  # line rms -> alpha-beta amplitude
    ss = steady_state(params.motor, u_peak, sc.bench.frequency, sc.bench.speed)
    m = bench_metrics(bench_run)
    # The shipped bench (3 s) has settled long before its last half (the voltage-fed machine's slowest time
    # constant is about 72 ms, test_motor.py). Tolerance 1e-3 as in test_motor's bench check: RK4 error and
    # the recorder's interpolation; a wrong rms factor (sqrt 2), pole pair count or power sign moves them by
    # far more.
    assert m["torque_mean"] == pytest.approx(ss["torque"], rel=1e-3)
    assert m["current_rms"] == pytest.approx(ss["I_1"] / math.sqrt(2.0), rel=1e-3)
    assert m["flux_psi_2"] == pytest.approx(ss["psi_2"], rel=1e-3)
    assert m["slip"] == pytest.approx(ss["slip"], rel=1e-9)  # speed held, frequency imposed: exact
    assert m["power_electrical"] == pytest.approx(ss["P_in"], rel=1e-3)
    assert m["power_mechanical"] == pytest.approx(ss["torque"] * sc.bench.speed, rel=1e-3)
    assert m["efficiency"] == pytest.approx(ss["torque"] * sc.bench.speed / ss["P_in"], rel=2e-3)
    assert m["power_factor"] == pytest.approx(ss["cos_phi"], rel=2e-3)
    assert m["settled_change"] < 1e-4
    # the window is the last half cut to whole supply periods
    periods = (m["window_end_s"] - m["window_start_s"]) * sc.bench.frequency
    assert periods == pytest.approx(round(periods), abs=1e-9) and m["window_start_s"] >= 1.5


def test_bench_summary_on_the_command_line(bench_run, tmp_path):
    summary = run_summary(bench_run, "x.nc")
    assert summary["mode"] == "bench" and CONTRACT <= set(summary)
    assert "max_abs_torque_k_R" not in summary["metrics"]  # the held chain's damper term says nothing here
    assert summary["units"]["torque_mean"] == "N m" and summary["units"]["efficiency"] == "1"
    text = cli_run.summary_text(summary)
    assert "torque_mean" in text and " N·m" in text and "efficiency" in text and " %" in text
    assert "slip" in text and "current_rms" in text and "flux_psi_2" in text
