"""The run commands of the command line: ``raildrive run``, ``scenarios``, ``export`` of a run, ``bench``.

Contracts (docs/architecture.md): ``--json`` prints one JSON object on stdout and nothing else there; bad input
exits with 2 and one message naming the file and the key; a failure inside a run exits with 1; no
traceback in either case; an interrupted run leaves no (half-written) result file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import raildrive.simulation
from raildrive.cli.main import main
from raildrive.errors import ScenarioError
from raildrive.scenarios import library_scenarios, load_scenario
from raildrive.simulation.result import Result

SHORT = ["--duration", "0.05", "--no-progress"]


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def files_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


# -- raildrive run --------------------------------------------------------------------------------


def test_run_writes_the_result_and_prints_one_json_object(capsys, tmp_path):
    out_dir = tmp_path / "out"
    code, out, err = run_cli(capsys, "run", "acceleration", *SHORT, "--out", out_dir, "--json")
    assert code == 0, err
    summary = json.loads(out)  # the whole of stdout is one JSON object
    assert isinstance(summary, dict)
    assert {"simulated_s", "wall_s", "realtime_factor", "metrics"} <= set(summary)
    assert summary["simulated_s"] == pytest.approx(0.05)
    assert summary["wall_s"] > 0
    assert summary["realtime_factor"] == pytest.approx(summary["simulated_s"] / summary["wall_s"])
    assert summary["metrics"]["v_final"] >= 0.0
    assert "max_abs_torque_k_A" in summary["metrics"]
    assert files_in(out_dir) == ["result.nc"]  # no temporary file left beside it
    result = Result.load(out_dir / "result.nc")
    assert result.time.size == 501  # 0.05 s at 10 kHz, both ends
    assert result.metadata["scenario_name"] == "acceleration"
    assert summary["metrics"]["v_final"] == pytest.approx(float(result["v"][-1]))


def test_run_text_output_and_fast_channels(capsys, tmp_path):
    code, out, err = run_cli(capsys, "run", "acceleration", *SHORT, "--fast", "--out", tmp_path)
    assert code == 0, err
    assert "written:" in out and str(tmp_path / "result.nc") in out
    result = Result.load(tmp_path / "result.nc")
    assert "i_1alpha" in result.fast_names and result.time_fast.size > result.time.size


def test_unknown_scenario_is_bad_input(capsys, tmp_path):
    code, out, err = run_cli(capsys, "run", "no-such-scenario", "--out", tmp_path / "o", "--json")
    assert code == 2
    assert out == ""
    assert "no-such-scenario" in err and "acceleration" in err  # names it and lists the shipped ones
    assert "Traceback" not in err


BAD_EVENTS = {
    "bad-kind": ('kind = "teleport"\ntime = 0.01\n', ["events.0", "teleport"]),
    "unknown-key": ('kind = "torque"\ntime = 0.01\nvalue = 100.0\ncolour = "red"\n',
                    ["events.0", "colour", "unknown key"]),
    "negative-time": ('kind = "friction"\ntime = -1.0\nwheel = "W1"\ncondition = "wet"\n',
                      ["events.0", "time", "-1.0"]),
}


@pytest.mark.parametrize("case", list(BAD_EVENTS))
def test_malformed_event_names_file_and_key(capsys, tmp_path, case):
    body, expected = BAD_EVENTS[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(f'name = "bad"\nduration = 0.05\n\n[[events]]\n{body}', encoding="utf-8")
    code, out, err = run_cli(capsys, "run", path, "--out", tmp_path / "o", "--json")
    assert code == 2
    assert out == ""
    assert str(path) in err
    for text in expected:
        assert text in err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing written before the input was checked


def test_unknown_friction_condition_names_the_file(capsys, tmp_path):
    path = tmp_path / "icy.toml"
    path.write_text('name = "icy-rail"\nduration = 0.05\n\n[[events]]\nkind = "friction"\ntime = 0.01\n'
                    'wheel = "W1"\ncondition = "icy"\n', encoding="utf-8")
    code, _, err = run_cli(capsys, "run", path, "--out", tmp_path / "o", "--json")
    assert code == 2
    assert "icy" in err and "condition" in err
    assert str(path) in err


@pytest.mark.parametrize("duration", ["-1", "0"])
def test_non_positive_duration_is_bad_input(capsys, tmp_path, duration):
    code, out, err = run_cli(capsys, "run", "acceleration", "--duration", duration, "--out", tmp_path,
                             "--json")
    assert code == 2 and out == ""
    assert "duration" in err and "Traceback" not in err


def test_output_folder_that_cannot_be_created(capsys, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder", encoding="utf-8")
    target = blocker / "sub"
    code, out, err = run_cli(capsys, "run", "acceleration", *SHORT, "--out", target, "--json")
    assert code == 2 and out == ""
    assert str(target) in err and "Traceback" not in err


def test_recording_start_after_the_end_is_bad_input():
    # checked at the scenario, so that the (known) failure costs no run: the shipped constant-speed
    # scenario records from 0.5 s on, and `raildrive run constant-speed --duration 0.05` wrote an empty file
    with pytest.raises(ScenarioError, match=r"outputs\.start"):
        load_scenario("constant-speed", {"duration": 0.05})


def test_diverging_run_fails_with_exit_code_1(capsys, tmp_path):
    # a valid but nonsensical step (1 ms against the 2.2 kHz pinion mode) blows the chain up
    # (at speed: from standstill the contact's step bound, 29 us, would keep the run stable)
    code, out, err = run_cli(capsys, "run", "constant-speed", *SHORT, "--scenario-set", "outputs.start=0",
                             "--scenario-set", "solver.max_step=1e-3", "--out", tmp_path, "--json")
    assert code == 1
    assert out == ""
    assert "diverged at t = " in err and "state 'omega_" in err
    assert "Traceback" not in err
    assert files_in(tmp_path) == []


# -- interruptions --------------------------------------------------------------------------------


def test_interrupted_run_leaves_no_result(capsys, tmp_path, monkeypatch):
    real = raildrive.simulation.simulate
    seen: list[float] = []

    def interrupted(params, scenario, *, progress=None, **kwargs):
        def ctrl_c(t):
            seen.append(t)
            progress(t)
            raise KeyboardInterrupt

        return real(params, scenario, progress=ctrl_c, **kwargs)

    monkeypatch.setattr(raildrive.simulation, "simulate", interrupted)
    code, _, err = run_cli(capsys, "run", "acceleration", "--duration", "0.2", "--out", tmp_path)
    assert seen == [pytest.approx(0.2)]  # the interruption came from inside the run
    assert code == 130
    assert "interrupted" in err and "Traceback" not in err
    assert files_in(tmp_path) == []


def test_interrupted_save_leaves_no_result_and_no_temporary_file(capsys, tmp_path, monkeypatch):
    import xarray as xr

    def half_written(self, path, *args, **kwargs):
        Path(path).write_bytes(b"\x89HDF\r\n\x1a\n half a file")
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_written)
    code, _, err = run_cli(capsys, "run", "acceleration", *SHORT, "--out", tmp_path, "--json")
    assert code == 130 and "Traceback" not in err
    assert files_in(tmp_path) == []


def test_interrupted_save_keeps_the_previous_result(capsys, tmp_path, monkeypatch):
    import xarray as xr

    assert run_cli(capsys, "run", "acceleration", *SHORT, "--out", tmp_path, "--json")[0] == 0
    before = (tmp_path / "result.nc").read_bytes()

    def half_written(self, path, *args, **kwargs):
        Path(path).write_bytes(b"half")
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_written)
    assert run_cli(capsys, "run", "acceleration", *SHORT, "--out", tmp_path, "--json")[0] == 130
    assert files_in(tmp_path) == ["result.nc"]
    assert (tmp_path / "result.nc").read_bytes() == before


# -- raildrive scenarios ----------------------------------------------------------------------------


def test_scenarios_json(capsys):
    code, out, _ = run_cli(capsys, "scenarios", "--json")
    assert code == 0
    rows = json.loads(out)["scenarios"]
    assert [r["name"] for r in rows] == library_scenarios()
    assert {"acceleration", "constant-speed", "adhesion-loss", "bench"} <= {r["name"] for r in rows}
    for r in rows:
        assert r["mode"] in ("vehicle", "constant-speed", "bench")
        assert r["duration_s"] > 0 and r["description"]


def test_scenarios_text(capsys):
    code, out, _ = run_cli(capsys, "scenarios")
    assert code == 0
    assert all(name in out for name in library_scenarios())


# -- export of a run's result -----------------------------------------------------------------------


@pytest.fixture
def run_result(capsys, tmp_path):
    code, _, err = run_cli(capsys, "run", "acceleration", *SHORT, "--fast", "--out", tmp_path / "run",
                           "--json")
    assert code == 0, err
    return tmp_path / "run" / "result.nc"


def test_export_csv_of_a_run(capsys, tmp_path, run_result):
    code, out, err = run_cli(capsys, "export", run_result, "--csv", "--out", tmp_path / "csv", "--json")
    assert code == 0, err
    files = {Path(f).name: Path(f) for f in json.loads(out)["files"]}
    assert set(files) == {"result.csv", "result_fast.csv"}
    header = files["result.csv"].read_text(encoding="utf-8").splitlines()[0]
    assert "v [m s-1]" in header and "torque_k_A [N m]" in header  # CF units in files
    result = Result.load(run_result)
    table = np.genfromtxt(files["result.csv"], delimiter=",", skip_header=1)
    assert table.shape[0] == result.time.size
    column = header.split(",").index("v [m s-1]")
    np.testing.assert_allclose(table[:, column], result["v"], rtol=1e-12)


def test_export_mat_of_a_run(capsys, tmp_path, run_result):
    code, out, err = run_cli(capsys, "export", run_result, "--mat", "--out", tmp_path / "m.mat", "--json")
    assert code == 0, err
    assert json.loads(out)["files"] == [str(tmp_path / "m.mat")]
    mat = scipy.io.loadmat(tmp_path / "m.mat", squeeze_me=True, struct_as_record=False)
    result = Result.load(run_result)
    np.testing.assert_array_equal(mat["result"].v, result["v"])
    np.testing.assert_array_equal(mat["result_fast"].i_1alpha, result.fast("i_1alpha"))


# -- raildrive bench (a smoke test: never assert on speed) ------------------------------------------


def test_bench_json_shape(capsys):
    code, out, err = run_cli(capsys, "bench", "--duration", "0.2", "--json")
    assert code == 0, err
    report = json.loads(out)
    assert len(report["cases"]) >= 1
    for case in report["cases"]:
        assert {"name", "simulated_s", "wall_s", "realtime_factor", "error_vs_reference"} <= set(case)
        assert isinstance(case["name"], str)
        assert case["simulated_s"] == pytest.approx(0.2)
        assert case["wall_s"] > 0 and case["realtime_factor"] > 0
        assert 0.0 <= case["error_vs_reference"] < 0.05  # a 0.2 s run against 4x finer steps


def test_bench_rejects_a_non_positive_duration(capsys):
    code, out, err = run_cli(capsys, "bench", "--duration", "0", "--json")
    assert code == 2 and out == "" and "duration" in err
