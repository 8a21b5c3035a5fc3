"""``raildrive reproduce locomotive --quick``: the study's Fig. 22 on the locomotive in a curve.

One quick run through the command line (8 s per protection on ``curve-300m-leaves``, the all-axles case, a
2 x 2 x 1 sweep in this process) is shared by the tests. References independent of the module's own code: the
cant-deficiency formula of the line speed (equilibrium cant 11.8 V²/R), the closed-form area of the
protection's cut-hold-ramp cycle for the tractive effort withheld, the recorded torque limits and detection times
for the reaction, trigger and oscillating axle, and the recorded position of each axle for the zone times.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from cli_helpers import run_cli
from raildrive.reproduce import locomotive as study

PNG = b"\x89PNG\r\n\x1a\n"
RUN_KEYS = {"oscillation_start_s", "oscillation_end_s", "reaction_time_s", "peak_axle_torsion_rad",
            "peak_axle_torque_nm", "oscillation_duration_s", "tractive_effort_loss_n_s"}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The quick run, its JSON and the record the command made (captured on its way)."""
    out = tmp_path_factory.mktemp("reproduce") / "loco"
    made = {}
    original = study.reproduce_locomotive

    def capture(*args, **kwargs):
        made["rep"] = original(*args, **kwargs)
        return made["rep"]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(study, "reproduce_locomotive", capture)
        code, stdout, stderr = run_cli(
            ["reproduce", "locomotive", "--quick", "--workers", "0", "--out", str(out), "--json"])
    assert code == 0, stderr
    return out, json.loads(stdout), made["rep"]


def _finite(x) -> bool:
    """A number that is there (the JSON writes NaN as null)."""
    return x is not None and math.isfinite(x)


def _number_or_none(x) -> bool:
    return x is None or (isinstance(x, int | float) and not isinstance(x, bool))


def test_json_has_exactly_the_contract_keys_and_types(quick):
    out, d, _ = quick
    assert {"case", "standard", "improved", "reaction_advance_s", "amplitude_ratio", "axles"} <= set(d)
    assert {"radius_m", "cant_m", "speed_kmh", "route"} <= set(d["case"])
    assert isinstance(d["case"]["route"], str)
    for k in ("radius_m", "cant_m", "speed_kmh"):
        assert isinstance(d["case"][k], float)
    for name in ("standard", "improved"):
        assert RUN_KEYS <= set(d[name])
        assert all(_number_or_none(d[name][k]) for k in RUN_KEYS)
        for k in ("peak_axle_torsion_rad", "peak_axle_torque_nm", "oscillation_duration_s",
                  "tractive_effort_loss_n_s"):
            assert isinstance(d[name][k], float) and d[name][k] >= 0.0
    assert _number_or_none(d["reaction_advance_s"]) and _number_or_none(d["amplitude_ratio"])
    assert [a["axle"] for a in d["axles"]] == [1, 2, 3, 4]
    for a in d["axles"]:
        assert {"axle", "min_wheel_load_n", "time_in_protection_s", "peak_axle_torque_nm"} <= set(a)
        assert a["min_wheel_load_n"] > 0 and a["time_in_protection_s"] >= 0 and a["peak_axle_torque_nm"] > 0
    # summary.json is the --json output
    assert json.loads((out / "summary.json").read_text()) == d
    for f in study.FIGURES.values():
        assert (out / f).read_bytes()[:8] == PNG
    assert "Study against raildrive" in (out / "report.md").read_text()


def test_the_case_comes_from_the_route(quick):
    _, d, rep = quick
    c = d["case"]
    assert c["route"] == study.ROUTE and c["radius_m"] == 300.0 and c["cant_m"] == 0.15
    # the line speed is where the cant deficiency is 100 mm: equilibrium cant 11.8 V[km/h]² / R[m] in mm (the
    # rule of thumb for s = 1.5 m, g = 9.81), minus the cant
    deficiency_mm = 11.8 * c["speed_kmh"] ** 2 / c["radius_m"] - 1e3 * c["cant_m"]
    assert deficiency_mm == pytest.approx(100.0, abs=0.5)
    # every axle reaches the zone when the vehicle has run its distance d_a behind axle 1 further (the distance
    # travelled x of the body, not the axles' own position channels); each of the two instants is the first output
    # sample at or after the crossing (up to one sample of travel late), and an axle moves against the body by
    # its suspension's longitudinal play (mm)
    r = rep.comparison.standard.result
    times = np.array([a["zone_reached_s"] for a in d["axles"]])
    travelled = np.interp(times, r.time, r["x"]) - np.interp(times[0], r.time, r["x"])
    spacing = np.asarray(rep.comparison.standard.params.locomotive.positions(), dtype=float)
    assert travelled == pytest.approx(spacing, abs=2.0 * float(np.max(r["v"])) / study.OUTPUT_RATE + 2e-3)
    # the run starts LEAD_S before axle 1 reaches the zone
    assert d["axles"][0]["zone_reached_s"] == pytest.approx(study.LEAD_S, abs=0.02)


def _cuts(r, axle, torque_max, t_from):
    t = r.time_of(f"M_lim_{axle}")
    below = r[f"M_lim_{axle}"] < torque_max * (1 - 1e-9)
    starts = np.flatnonzero(below & ~np.concatenate(([False], below[:-1])))
    return [float(t[j]) for j in starts if t[j] >= t_from]


def test_verdicts_follow_the_recorded_protection_events(quick):
    _, d, rep = quick
    c = rep.comparison
    for run, name in ((c.standard, "standard"), (c.improved, "improved")):
        v = d[name]
        r, p = run.result, run.params
        ev = v["event_s"]
        cuts = {a: _cuts(r, a, p.control.torque_max, d["axles"][a - 1]["zone_reached_s"]) for a in study.AXLES}
        first = {a: x[0] for a, x in cuts.items() if x}
        if first and name == "standard":
            # the oscillating axle is the one the standard protection cuts first
            assert v["oscillating_axle"] == min(first, key=first.get)
        focus = v["oscillating_axle"]
        if cuts[focus]:
            assert v["reaction_time_s"] == pytest.approx(cuts[focus][0] - ev, abs=1e-9)
            det = {"standard": v["first_detection_standard_s"], "current detector": v["first_detection_current_s"]}
            # the cut is at the first detection, within one output sample (the limit is recorded after it)
            assert min(x for x in det.values() if x is not None) == pytest.approx(cuts[focus][0],
                                                                                  abs=1.5 / study.OUTPUT_RATE)
            expected = "current detector" if det["current detector"] is not None and (
                det["standard"] is None or det["current detector"] <= det["standard"] + 1e-9) else "standard"
            assert v["trigger"] == expected
        else:
            assert v["reaction_time_s"] is None and v["trigger"] is None
        if name == "standard" and v["detector_envelope_before_cut_a"] < v["detector_threshold_a"]:
            # the current never reached the threshold before the cut: the detector cannot have fired first
            assert v["first_detection_current_s"] is None or v["first_detection_current_s"] >= cuts[focus][0]
        if v["oscillation_start_s"] is not None:
            assert ev <= v["oscillation_start_s"] <= v["oscillation_end_s"]
            assert v["oscillation_duration_s"] <= v["oscillation_end_s"] - v["oscillation_start_s"] + 1e-9
    a, b = d["standard"]["reaction_time_s"], d["improved"]["reaction_time_s"]
    assert (d["reaction_advance_s"] is None) == (a is None or b is None)
    if d["reaction_advance_s"] is not None:
        assert d["reaction_advance_s"] == pytest.approx(a - b)
    assert d["amplitude_ratio"] == pytest.approx(
        d["improved"]["peak_axle_torsion_rad"] / d["standard"]["peak_axle_torsion_rad"])
    # the report's verdicts are this run's
    text = (quick[0] / "report.md").read_text()
    adv, a_imp = d["reaction_advance_s"], d["improved"]["reaction_time_s"]
    earlier = ("yes" if adv > 0 else "no") if adv is not None else ("yes" if a_imp is not None else "–")
    assert f"the improved protection reacts earlier: **{earlier}**" in text


def test_tractive_effort_withheld_is_the_area_of_the_cut_hold_ramp_cycles(quick):
    """Closed form of one cut: ``(1 - c) M`` missing for the hold ``t_h``, then falling at the rate ``R`` to 0,
    truncated at the record's end: area ``(1 - c) M min(t_h, T) + integral of ((1 - c) M - R t)``."""
    _, d, rep = quick
    run = rep.comparison.standard
    p = run.params
    m, cf, hold, rate = (p.control.torque_max, p.antislip.cut_factor, p.antislip.hold_time,
                         p.control.torque_rate_max)
    t_end = float(run.result.time[-1]) + 1.0 / study.OUTPUT_RATE
    t1 = d["axles"][0]["zone_reached_s"]
    total = 0.0
    for a in study.AXLES:
        cuts = _cuts(run.result, a, m, t1)
        ramp = (1 - cf) * m / rate
        assert all(y - x > hold + ramp for x, y in itertools.pairwise(cuts)), "overlapping cycles"
        for x in cuts:
            left = t_end - x
            area = (1 - cf) * m * min(hold, left)
            tr = min(max(left - hold, 0.0), ramp)
            area += (1 - cf) * m * tr - 0.5 * rate * tr ** 2
            total += area
    total *= p.drivetrain.gear_ratio / p.vehicle.wheel_radius
    # within a control sample of the cut instant and of the limit's quantisation (1/1450 s at 3.2 kN·m)
    tol = 3.0 * (1 - cf) * m / 1450.0 * p.drivetrain.gear_ratio / p.vehicle.wheel_radius * max(1, total > 0)
    assert d["standard"]["tractive_effort_loss_n_s"] == pytest.approx(total, abs=tol)


def test_all_axles_case_and_sweep_are_consistent(quick):
    _, d, _ = quick
    b = d["all_axles"]
    assert b["case"]["friction_rail"] == "both"
    for name in ("standard", "improved"):
        r = b[name]
        # every axle is on the film, in order
        times = [r["zone_reached_s"][str(a)] for a in study.AXLES]
        assert times == sorted(times)
        # the slip the protection sees is the true slip less the reference's error: never more than the true slip
        for a in study.AXLES:
            assert r["slip_vs_reference_max_m_s"][str(a)] <= r["slip_vs_true_speed_max_m_s"][str(a)] + 1e-9
    s = d["sweep"]
    g = s["grid"]
    n = len(g["radius_m"]) * len(g["condition"]) * len(g["trailing_mass_t"]) * 2
    assert g["cases"] == len(s["cases"]) == n
    for row in s["cases"]:
        if row["cuts:count"] == 0:
            assert not _finite(row["reaction:first"]) and row["loss:tractive_effort"] == 0.0
        else:
            dets = [x for x in (row["detection:standard"], row["detection:current"]) if _finite(x)]
            # a cut follows a detection (within one control sample) and costs tractive effort
            assert dets and row["reaction:first"] == pytest.approx(min(dets), abs=2.0 / 1450.0)
            assert row["loss:tractive_effort"] > 0.0
        if row["protection"] == "standard":
            # the current detector only monitors in the standard runs: it never cuts first there
            assert not (_finite(row["detection:current"]) and row["cuts:count"] > 0
                        and not _finite(row["detection:standard"]))
    # the two runs of a case are the same until the first cut: where the improved run's detector fires first, the
    # standard run's monitoring detector fires at the same instant (the quick grid holds such a case: R 300 m,
    # leaf film, 1040 t)
    key = ("radius_m", "condition", "trailing_mass_t")
    pairs = {}
    for row in s["cases"]:
        pairs.setdefault(tuple(row[k] for k in key), {})[row["protection"]] = row
    first_by_current = 0
    for pair in pairs.values():
        imp, std = pair["improved"], pair["standard"]
        if _finite(imp["detection:current"]) and not (_finite(imp["detection:standard"])
                                                      and imp["detection:standard"] < imp["detection:current"]):
            first_by_current += 1
            assert std["detection:current"] == pytest.approx(imp["detection:current"], abs=1e-9)
            assert imp["reaction:first"] == pytest.approx(imp["detection:current"], abs=2.0 / 1450.0)
    assert first_by_current >= 1


def test_axle_view_reads_one_axle_as_a_single_drive(quick):
    _, _, rep = quick
    r = rep.comparison.standard.result
    v = study.AxleView(r, 3)
    assert np.array_equal(v["twist_axle"], r["twist_axle_3"])
    assert np.array_equal(v.time_of("M_lim"), r.time_of("M_lim_3"))
    assert "i_1q" in v and "nothing" not in v
    assert v.metadata["antislip_first_detection_s"] == r.metadata["antislip_first_detection_per_axle_s"][2]


def test_bad_input_exits_2(tmp_path):
    assert run_cli(["reproduce", "locomotive", "--workers", "-1", "--out", str(tmp_path)])[0] == 2
    code, _, err = run_cli(["reproduce", "locomotive", "--params", str(tmp_path / "missing.toml"),
                            "--out", str(tmp_path)])
    assert code == 2 and "missing.toml" in err
    code, _, err = run_cli(["reproduce", "locomotive", "--set", "detector.threshold=-1", "--out", str(tmp_path)])
    assert code == 2 and "threshold" in err


@pytest.mark.slow
def test_full_run_keys(tmp_path):
    code, stdout, stderr = run_cli(["reproduce", "locomotive", "--out", str(tmp_path), "--json"])
    assert code == 0, stderr
    d = json.loads(stdout)
    assert RUN_KEYS <= set(d["standard"]) and RUN_KEYS <= set(d["improved"])
    assert d["sweep"]["grid"]["cases"] == 36
