"""Routes: validation (file, key, reason), the packed tables and the compiled lookups by position.

References: the route's own definition written out independently (linear curvature and cant along a clothoid,
a vertical curve's gradient changing at 1/R_v), the kernel's time-table interpolation
(``simulation.events.interp_condition``) for the friction tables, and the exact cosine sum for the
irregularity's interpolation.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from raildrive.errors import InputError, RouteError
from raildrive.models.adhesion import pack_condition
from raildrive.models.route_lookup import friction_at, irregularity_at, route_geometry
from raildrive.simulation.events import interp_condition
from raildrive.track import library_routes, load_route, validate_route
from raildrive.track.tables import RAIL_LEFT, RAIL_RIGHT, pack_route

BASE = {"name": "t", "length": 1000.0}



@pytest.fixture(scope="module")
def study(params):
    return load_route("curve-400m"), pack_route(load_route("curve-400m"), params)


def test_shipped_routes_load(params):
    assert {"straight-level", "curve-400m"} <= set(library_routes())
    for name in library_routes():
        tables = pack_route(load_route(name), params)
        assert np.all(np.diff(tables.geometry[:, 0]) > 0)


def test_straight_level_is_straight_and_dry(params):
    t = pack_route(load_route("straight-level"), params)
    for s in (-5.0, 0.0, 1234.5, 5000.0, 6000.0):
        assert route_geometry(s, t.geometry) == (0.0, 0.0, 0.0)
        out = np.empty(5)
        for r in (RAIL_RIGHT, RAIL_LEFT):
            friction_at(s, t.fr_s[r], t.fr_c[r], t.fr_n[r], out)
            assert np.array_equal(out, pack_condition(params.contact.conditions["dry"]))
        assert irregularity_at(s, t.irr_head, t.irr) == (0.0, 0.0)


def clothoid_reference(s, c):
    """Curvature and cant of one curve, written out from its definition (signed: + left)."""
    sign = 1.0 if c.direction == "left" else -1.0
    s1 = c.start + c.entry_transition
    s2 = s1 + c.arc
    s3 = s2 + c.exit_transition
    if s <= c.start or s >= s3:
        frac = 0.0
    elif s < s1:
        frac = (s - c.start) / c.entry_transition
    elif s <= s2:
        frac = 1.0
    else:
        frac = (s3 - s) / c.exit_transition
    return sign * frac / c.radius, frac * c.cant


def test_curve_geometry_against_its_definition(study):
    route, t = study
    c = route.curves[0]
    assert c.direction == "right"
    for s in np.linspace(-10.0, route.length + 10.0, 4001):
        k, h, g = route_geometry(s, t.geometry)
        kr, hr = clothoid_reference(s, c)
        assert k == pytest.approx(kr, abs=1e-15) and h == pytest.approx(hr, abs=1e-15)
        assert g == pytest.approx(0.010, abs=1e-15)  # 10 per mille from s = 0
    # the heading turned through the curve: entry + exit transitions count half
    s = np.linspace(0.0, route.length, 200001)
    kappa = np.array([route_geometry(x, t.geometry)[0] for x in s])
    turned = np.trapezoid(kappa, s)
    assert turned == pytest.approx(-(c.arc + 0.5 * (c.entry_transition + c.exit_transition)) / c.radius, rel=1e-6)


def test_vertical_curves_change_the_gradient_at_one_over_radius(params):
    route = validate_route({**BASE, "vertical_curve_radius": 4000.0,
                            "gradients": [{"start": 200.0, "gradient": 0.012}, {"start": 600.0, "gradient": -0.008}]},
                           "test")
    t = pack_route(route, params)
    g = np.array([route_geometry(s, t.geometry)[2] for s in np.arange(0.0, 1000.0, 0.5)])
    dg = np.diff(g) / 0.5
    assert np.max(np.abs(dg)) == pytest.approx(1.0 / 4000.0, rel=1e-9)
    assert route_geometry(150.0, t.geometry)[2] == 0.0
    assert route_geometry(200.0, t.geometry)[2] == pytest.approx(0.006)  # centred on the section start
    assert route_geometry(300.0, t.geometry)[2] == pytest.approx(0.012)
    assert route_geometry(600.0, t.geometry)[2] == pytest.approx(0.002)
    assert route_geometry(999.0, t.geometry)[2] == pytest.approx(-0.008)


def test_friction_zone_on_the_inner_rail_of_a_right_hand_curve(study, params):
    route, t = study
    z = route.friction[0]
    assert route.zone_rails(0) == ("right",)  # inner rail of a right-hand curve: the right wheels W1
    dry = pack_condition(params.contact.conditions["dry"])
    wet = pack_condition(params.contact.conditions["wet"])
    out = np.empty(5)
    for s, expect in ((z.start - 1.0, dry), (z.start + 0.25 * z.ramp, 0.75 * dry + 0.25 * wet),
                      (0.5 * (z.start + z.end), wet), (z.end + 0.5 * z.ramp, 0.5 * (dry + wet)),
                      (z.end + z.ramp + 1.0, dry)):
        friction_at(s, t.fr_s[RAIL_RIGHT], t.fr_c[RAIL_RIGHT], t.fr_n[RAIL_RIGHT], out)
        assert out == pytest.approx(expect, abs=1e-14)
        friction_at(s, t.fr_s[RAIL_LEFT], t.fr_c[RAIL_LEFT], t.fr_n[RAIL_LEFT], out)
        assert np.array_equal(out, dry)
    assert t.conditions[t.fr_idx[RAIL_RIGHT, 2]] == "wet"


def test_each_axle_reads_the_route_at_its_own_position(study, params):
    route, t = study
    d = params.locomotive.positions()  # 0, 2.5, 9.5, 12 m behind the leading axle
    out = np.empty(5)
    z = route.friction[0]
    reached = []
    for s1 in np.arange(z.start - 1.0, z.start + 20.0, 0.01):  # the leading axle moves on; by position, not time
        row = []
        for dj in d:
            friction_at(s1 - dj, t.fr_s[RAIL_RIGHT], t.fr_c[RAIL_RIGHT], t.fr_n[RAIL_RIGHT], out)
            row.append(out[2] < 0.55)
        reached.append(row)
    first = [s1 for s1 in np.arange(z.start - 1.0, z.start + 20.0, 0.01)]
    onset = [first[next(i for i, r in enumerate(reached) if r[j])] for j in range(4)]
    assert np.allclose(np.array(onset) - z.start, np.array(d), atol=0.011)


def test_friction_lookup_equals_the_kernels_time_tables(study):
    _, t = study
    rng = np.random.default_rng(1)
    a, b = np.empty(5), np.empty(5)
    for s in rng.uniform(-10.0, 1000.0, 3000):
        for r in (0, 1):
            friction_at(s, t.fr_s[r], t.fr_c[r], t.fr_n[r], a)
            interp_condition(s, t.fr_s[r], t.fr_c[r], t.fr_n[r], b)
            assert np.array_equal(a, b)


def test_irregularity_interpolation_against_the_cosine_sum(study, params):
    route, _ = study
    from raildrive.track.tables import irregularity_table

    t = pack_route(route, params, behind=25.0)
    _, _, prof = irregularity_table(route, behind=25.0)  # the same grid, so the same phases
    rng = np.random.default_rng(5)
    s = rng.uniform(-20.0, route.length, 400)
    exact = np.array([np.sum(prof.amplitude * np.cos(prof.omega * (x - prof.s0) + prof.phase)) for x in s])
    slope = np.array([-np.sum(prof.amplitude * prof.omega * np.sin(prof.omega * (x - prof.s0) + prof.phase))
                      for x in s])
    got = np.array([irregularity_at(x, t.irr_head, t.irr) for x in s])
    rms = prof.rms_target()
    # cubic Hermite with exact end slopes: error ~ (Omega ds)^4 / 384 = 4e-4 of the amplitude at 1 m wavelength
    assert np.max(np.abs(got[:, 0] - exact)) < 1e-3 * rms
    # its slope: one order less, (Omega ds)^3 / 96
    assert np.max(np.abs(got[:, 1] - slope)) < 3e-3 * rms * 2 * math.pi
    assert study[1].irr_head[0] <= -params.locomotive.positions()[-1]  # the grid covers the last axle at s = 0


@pytest.mark.parametrize("tree, key, text", [
    ({**BASE, "lenght": 3.0}, "lenght", "unknown key"),
    ({**BASE, "curves": [{"start": 0, "entry_transition": 10, "arc": 10, "exit_transition": 10, "radius": 50.0,
                          "direction": "left"}]}, "curves.0.radius", "greater than or equal to 100"),
    ({**BASE, "curves": [{"start": 0, "entry_transition": 0, "arc": 10, "exit_transition": 10, "radius": 500.0,
                          "cant": 0.1, "direction": "left"}]}, "curves.0", "transitions"),
    ({**BASE, "curves": [{"start": 0, "entry_transition": 10, "arc": 100, "exit_transition": 10, "radius": 500.0,
                          "direction": "up"}]}, "curves.0.direction", "'left' or 'right'"),
    ({**BASE, "curves": [{"start": 0, "entry_transition": 10, "arc": 100, "exit_transition": 10, "radius": 500.0,
                          "direction": "left"},
                         {"start": 50, "entry_transition": 10, "arc": 100, "exit_transition": 10, "radius": 500.0,
                          "direction": "left"}]}, "curves.1", "overlap"),
    ({**BASE, "friction": [{"start": 10, "end": 90, "rail": "inner", "condition": "wet"}]}, "friction.0",
     "one curve"),
    ({**BASE, "friction": [{"start": 90, "end": 10, "rail": "left", "condition": "wet"}]}, "friction.0",
     "after start"),
    ({**BASE, "friction": [{"start": 10, "end": 90, "rail": "left", "condition": "wet"},
                           {"start": 50, "end": 190, "rail": "both", "condition": "wet"}]}, "friction.1", "overlaps"),
    ({**BASE, "irregularity": {"spectrum": "fra-7"}}, "irregularity.spectrum", "fra-6"),
    ({**BASE, "irregularity": {"spectrum": "fra-5", "step": 0.5}}, "irregularity", "wavelength_min / 4"),
    ({**BASE, "length": -1.0}, "length", "greater than 0"),
])
def test_bad_routes_name_the_key(tree, key, text):
    with pytest.raises(RouteError) as exc:
        validate_route(tree, "my-route.toml")
    assert exc.value.file == "my-route.toml"
    assert exc.value.key == key
    assert text in exc.value.reason
    assert isinstance(exc.value, InputError)  # the command line gives exit code 2


def test_unknown_condition_is_caught_when_packed(params):
    route = validate_route({**BASE, "friction": [{"start": 10, "end": 90, "rail": "left", "condition": "leaves"}]},
                           "r.toml")
    with pytest.raises(RouteError) as exc:
        pack_route(route, params, label="r.toml")
    assert (exc.value.file, exc.value.key) == ("r.toml", "friction.0.condition")
    assert "dry" in exc.value.reason


def test_route_files_and_overrides(tmp_path: Path):
    f = tmp_path / "r.toml"
    f.write_text('name = "r"\nlength = 500.0\n[[curves]]\nstart = 10.0\nentry_transition = 50.0\narc = 100.0\n'
                 'exit_transition = 50.0\nradius = 600.0\ncant = 0.1\ndirection = "left"\n', encoding="utf-8")
    r = load_route(f, assignments=["curves.0.radius=800.0"])
    assert r.curves[0].radius == 800.0
    with pytest.raises(RouteError) as exc:
        load_route(f, assignments=["curves.3.radius=800.0"])
    assert exc.value.key == "curves.3"
    with pytest.raises(RouteError, match="no route or file"):
        load_route(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n", encoding="utf-8")
    with pytest.raises(RouteError, match="TOML syntax error"):
        load_route(bad)
