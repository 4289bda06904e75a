"""Hard cases stay numerically stable (or, where the physics breaks down, fail cleanly).

Every case runs with every registered scheme and checks the same invariants: no non-finite
value, the pole on the axis, the growth zone's arc length as its boundary mode says, a simple
meridian (no self-crossing), a bounded shape change, and agreement with a finer run.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tipcli.extensions.schemes import SCHEMES as STEPPERS
from tipcli.running.loop import simulate
from tipcli.scenario import ScenarioError, load_scenario
from tipcli.scenario.build import build

# The explicit paper scheme takes 30 s to several minutes on each hard case: its runs are slow
# validation runs (`pytest -m slow`, run by CI after the default suite); every other scheme runs
# each case in the default suite.
SCHEMES = [pytest.param(name, marks=pytest.mark.slow) if not STEPPERS[name].error_controlled else name
           for name in sorted(STEPPERS)]
ROOT = Path(__file__).resolve().parents[2]

BASE = """
name = "{name}"
units = "nondimensional"
[cell]
shape = "{shape}"
radius = 1.0
{cell_extra}
turgor = {turgor}
wall_thickness = {thickness}
[growth_zone]
arc_length = {arc}
boundary = "{boundary}"
[wall]
extensibility = {extensibility}
flow_coupling = {nu}
{yield_line}
[numerics]
points = {points}
[stop]
t_end = {t_end}
rules = [{rules}]
[output]
every = {every}
"""

FIG7_NU = '{ profile = "cos2", scale = -0.5, offset = 0.5, width = 1.0 }'
STEADY_EXT = '{ profile = "steady-extensibility", tip_speed = %g }'
STEADY_YIELD = 'yield_stress = { profile = "fraction-of-min-effective", fraction = 0.5, on = "steady" }'


def make(tmp_path, name="case", shape="hemisphere", cell_extra="", turgor="1.0", thickness=0.05, arc=0.5 * math.pi,
         boundary="follows-tip", extensibility='{ profile = "cos2", scale = 1.0, width = 1.0 }', nu="0.5",
         yield_line="", points=25, t_end=0.5, rules="", every=None):
    text = BASE.format(name=name, shape=shape, cell_extra=cell_extra, turgor=turgor, thickness=thickness, arc=arc,
                       boundary=boundary, extensibility=extensibility, nu=nu, yield_line=yield_line, points=points,
                       t_end=t_end, rules=rules, every=every if every is not None else t_end / 5)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def run(path, scheme, *overrides):
    try:
        built = build(load_scenario(path, [f"numerics.scheme={json.dumps(scheme)}", *overrides]))
    except ScenarioError as exc:
        if exc.key.startswith("numerics") and "scheme" in exc.message:
            pytest.skip(f"scheme {scheme} refuses this case: {exc.message}")
        raise
    return built, simulate(built)


def _segments_cross(r, z):
    """True when the polyline (r, z) crosses itself (non-adjacent segments intersect)."""
    p = np.column_stack((r, z))
    a, b = p[:-1], p[1:]
    n = len(a)
    i, j = np.triu_indices(n, k=2)
    a1, b1, a2, b2 = a[i], b[i], a[j], b[j]

    def orient(p, q, s):
        return np.sign((q[:, 0] - p[:, 0]) * (s[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (s[:, 0] - p[:, 0]))

    d1, d2 = orient(a1, b1, a2), orient(a1, b1, b2)
    d3, d4 = orient(a2, b2, a1), orient(a2, b2, b1)
    cross = (d1 * d2 < 0) & (d3 * d4 < 0)
    return bool(np.any(cross))


def check_invariants(built, result, shape_change_bound=1e3):
    assert result.status in ("completed", "stopped"), result.stop_reason
    st = result.state
    for name in ("r", "z", "shank_r", "shank_z"):
        assert np.all(np.isfinite(getattr(st, name))), name
    for row in result.history:
        for key in ("t", "dt", "tip_z", "tip_speed"):
            assert np.isfinite(row[key]), (key, row)
    ev = result.final
    for arr in (ev.geom.kappa_s, ev.geom.kappa_theta, ev.sigma_s, ev.sigma_theta, ev.velocity.normal,
                ev.velocity.tangential):
        assert np.all(np.isfinite(arr))
    assert st.r[0] == 0.0  # the pole stays on the axis
    if st.closed:
        assert st.r[-1] == 0.0  # ... and so does a second pole
    length = float(np.sum(np.hypot(np.diff(st.r), np.diff(st.z))))
    s0 = built.scenario.growth_zone.arc_length
    if built.scenario.growth_zone.boundary == "follows-tip" and not built.scenario.growth_zone.switches:
        assert length == pytest.approx(s0, rel=2e-3)
    else:
        assert length >= s0 * (1 - 2e-3)
    r, z = st.outline()
    assert not _segments_cross(r, z), "the meridian crosses itself"
    changes = [row["shape_change"] for row in result.history if row["shape_change"] is not None]
    assert max(changes) < shape_change_bound


def agree(a, b, rel):
    """Tip position and pole curvature of two runs agree within ``rel``."""
    ka, kb = a.final.geom.kappa_s[0], b.final.geom.kappa_s[0]
    assert ka == pytest.approx(kb, rel=rel)
    adv_a = a.state.tip_position - a.snapshots[0].z[0]
    adv_b = b.state.tip_position - b.snapshots[0].z[0]
    assert adv_a == pytest.approx(adv_b, rel=rel, abs=1e-3)


# ----------------------------------------------------------------------------- 1. meshes


@pytest.mark.parametrize("scheme", SCHEMES)
def test_coarse_mesh_fig7_converges(tmp_path, scheme):
    p = make(tmp_path, shape="ellipse", cell_extra="aspect = 1.5", thickness=0.5, extensibility=STEADY_EXT % 1.0,
             nu=FIG7_NU, yield_line=STEADY_YIELD, points=21, t_end=4.0)
    built, res = run(p, scheme)
    check_invariants(built, res)
    assert res.error_vs_analytic < 3e-3
    _, finer = run(p, scheme, "numerics.points=41")
    assert finer.error_vs_analytic < res.error_vs_analytic
    agree(res, finer, 0.01)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_fine_mesh_641_points_holds_the_steady_state(tmp_path, scheme):
    # Start on the analytic steady shape (a table outline: the analytic tip, then its cylinder):
    # a short horizon shows the fine grid stays stable and accurate.
    p = make(tmp_path, shape="hemisphere", thickness=0.5, extensibility=STEADY_EXT % 1.0, nu=FIG7_NU,
             yield_line=STEADY_YIELD, points=641, t_end=0.004)
    ref = build(load_scenario(p)).reference
    s_n = ref.growth_length
    r, z = ref.outline_at(np.linspace(0.0, s_n, 2001))
    r[0] = 0.0
    shank_z = z[-1] - np.linspace(0.002, 2.0, 1000)
    r, z = np.concatenate((r, np.full(len(shank_z), r[-1]))), np.concatenate((z, shank_z))
    (tmp_path / "steady.csv").write_text("r,z\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(r, z)))
    p.write_text(p.read_text().replace('shape = "hemisphere"\nradius = 1.0\n', 'shape = "table"\nfile = "steady.csv"\n')
                 .replace(f"arc_length = {0.5 * math.pi}", f"arc_length = {s_n!r}"))
    built, res = run(p, scheme)
    assert built.state.points == 641
    check_invariants(built, res)
    if scheme == "paper":
        assert res.state.steps > 100
    assert res.error_vs_analytic < 1e-4
    assert res.tip_speed == pytest.approx(1.0, rel=1e-3)


# ----------------------------------------------------------------------------- 2. stiff wall


@pytest.mark.parametrize("scheme", SCHEMES)
def test_stiff_wall_100x_extensibility(tmp_path, scheme):
    p = make(tmp_path, shape="ellipse", cell_extra="aspect = 1.5", thickness=0.5, extensibility=STEADY_EXT % 100.0,
             nu=FIG7_NU, yield_line=STEADY_YIELD, points=21, t_end=0.04)
    built, res = run(p, scheme)
    check_invariants(built, res, shape_change_bound=1e5)
    assert res.error_vs_analytic < 3e-3  # same path as at 1x, 100 times faster
    assert res.tip_speed == pytest.approx(100.0, rel=1e-2)


# ----------------------------------------------------------------------------- 3. yield switching


@pytest.mark.parametrize("scheme", SCHEMES)
def test_yield_stress_just_below_the_largest_effective_stress(tmp_path, scheme):
    from tipcli.core.constitutive import TransverseWall
    from tipcli.core.equilibrium import membrane_stresses
    from tipcli.core.geometry import geometry
    from tipcli.core.shapes import ellipse_tip

    out = ellipse_tip(0.5 * math.pi, 1.5, 25)
    g = geometry(out.r, out.z)
    ss, st = membrane_stresses(g.kappa_s, g.kappa_theta, 1.0, 0.05)
    sigma_e = TransverseWall(0.5).effective_stress(ss, st)
    y = float(0.97 * sigma_e.max())
    p = make(tmp_path, shape="ellipse", cell_extra="aspect = 1.5", yield_line=f"yield_stress = {y!r}",
             extensibility='{ profile = "constant", value = 1.0 }', t_end=0.3, points=25)
    built, res = run(p, scheme)
    check_invariants(built, res)
    active = res.final.rates.excess_stress > 0
    assert 0 < np.count_nonzero(active) < len(active)  # only a patch yields
    _, finer = run(p, scheme, "numerics.points=49")
    agree(res, finer, 0.05)


# ----------------------------------------------------------------------------- 4. flow coupling limits


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("nu", ["0.0", "0.95", '{ profile = "sigmoid", at_pole = 0.0, at_end = 0.5, center = 0.5, width = 0.02 }'],
                         ids=["nu0", "nu095", "steep"])
def test_flow_coupling_near_its_limits(tmp_path, scheme, nu):
    p = make(tmp_path, nu=nu, t_end=0.4, points=25)
    if nu == "0.95" and scheme == "paper":
        # Above 0.92 the paper scheme's answer depends on its grid (on a thick-walled cos^2 tip
        # its tip speed changes sign between 41 and 81 points): refused, naming the key.
        with pytest.raises(ScenarioError) as refused:
            run(p, scheme)
        assert refused.value.key == "wall.flow_coupling" and "spectral" in refused.value.message
        return
    built, res = run(p, scheme)
    check_invariants(built, res)
    _, finer = run(p, scheme, "numerics.points=49")
    # nu = 0.95 concentrates the curvature at the pole, which 25 points resolve less well.
    agree(res, finer, 0.1 if nu == "0.95" else 0.05)


# ----------------------------------------------------------------------------- 5. narrow peak


@pytest.mark.parametrize("scheme", SCHEMES)
def test_extensibility_peak_two_grid_spacings_wide(tmp_path, scheme):
    n = 41
    width = 2.0 / (n - 1)
    p = make(tmp_path, extensibility=f'{{ profile = "cos2", scale = 1.0, center = 0.3, width = {width!r}, offset = 0.05 }}',
             points=n, t_end=0.3)
    built, res = run(p, scheme)
    # The hemisphere's curvature first adjusts fast to the narrow peak (about 2.5e3 per unit time
    # in the first steps), then settles.
    check_invariants(built, res, shape_change_bound=1e4)
    assert res.state.tip_position > 1.0
    _, finer = run(p, scheme, "numerics.points=81")  # the same peak, four spacings wide
    # A cos^2 window has a kink in its second derivative: a spectral series converges slowly and
    # oscillates about the limit there (docs/stability.md), so its tolerance is wider.
    agree(res, finer, 0.05 if scheme == "paper" else 0.08)


# ----------------------------------------------------------------------------- 6. whole sphere


@pytest.mark.parametrize("scheme", SCHEMES)
def test_tip_initiation_on_a_whole_sphere(tmp_path, scheme):
    p = make(tmp_path, shape="sphere", arc=math.pi, boundary="material",
             extensibility='{ profile = "gaussian", scale = 1.0, width = 0.12 }', points=41, t_end=0.6)
    built, res = run(p, scheme)
    assert built.state.closed
    check_invariants(built, res)
    st = res.state
    # A tip grew at the top while the far pole stayed where it was.
    assert st.tip_position > 1.3
    assert st.z[-1] == pytest.approx(-1.0, abs=1e-6)
    _, finer = run(p, scheme, "numerics.points=61")
    agree(res, finer, 0.05)


# ----------------------------------------------------------------------------- 7. sporangium


@pytest.mark.parametrize("scheme", SCHEMES)
def test_sporangium_dome_doubles(tmp_path, scheme):
    path = ROOT / "scenarios" / "phycomyces.toml"
    built, res = run(path, scheme, "numerics.points=25", "output.every=0.05", "stop.t_end=1.56")
    check_invariants(built, res, shape_change_bound=1e4)
    at_switch = min(res.snapshots, key=lambda s: abs(s.time - 1.0))
    width_then = at_switch.r[:at_switch.growth_points].max()
    assert res.state.r.max() > 2.0 * width_then
    _, finer = run(path, scheme, "numerics.points=49", "output.every=0.05", "stop.t_end=1.56")
    assert finer.state.r.max() == pytest.approx(res.state.r.max(), rel=0.03)
    agree(res, finer, 0.05)


# ----------------------------------------------------------------------------- 8. long run


@pytest.mark.parametrize("scheme", SCHEMES)
def test_100000_steps_without_drift(tmp_path, scheme):
    # The paper scheme takes 100,000 steps (t of about 500, some 300 growth-zone lengths of
    # advance); an error-controlled scheme covers the span in far fewer.
    p = make(tmp_path, shape="hemisphere", thickness=0.5, extensibility=STEADY_EXT % 1.0, nu=FIG7_NU,
             yield_line=STEADY_YIELD, points=11, t_end=1000.0, rules='{ rule = "max-steps", steps = 100000 }',
             every=100.0)
    built, res = run(p, scheme, "output.history_every=5000", "output.outlines=false")
    check_invariants(built, res)
    if scheme == "paper":
        assert res.state.steps == 100000
    speeds = np.array([row["tip_speed"] for row in res.history])
    errors = np.array([row["error_vs_analytic"] for row in res.history])
    times = np.array([row["t"] for row in res.history])
    late = times >= 0.5 * times[-1]
    assert np.count_nonzero(late) >= 5
    # Settled, no drift: the values over the second half of the run agree to 1e-4 (a step cut
    # short to land on a recording time perturbs the coarse 11-point grid at that level).
    assert np.ptp(speeds[late]) < 1e-4 * speeds[-1]
    assert np.ptp(errors[late]) < 1e-4
    if scheme == "paper":  # its re-mesh keeps the points uniformly spaced
        spacing = np.hypot(np.diff(res.state.r), np.diff(res.state.z))
        assert np.ptp(spacing) < 1e-3 * spacing.mean()  # to second order in the spacing


# ----------------------------------------------------------------------------- 9. stop and resume


@pytest.mark.parametrize("scheme", SCHEMES)
def test_growth_stops_below_yield_and_resumes(tmp_path, scheme):
    turgor = '{ phases = [ { value = 1.0 }, { at = 0.1, value = 0.2 }, { at = 0.2, value = 1.0 } ] }'
    p = make(tmp_path, turgor=turgor, yield_line="yield_stress = 5.0", t_end=0.3, every=0.02)
    built, res = run(p, scheme, "output.history_every=1")
    check_invariants(built, res)
    t = np.array([row["t"] for row in res.history])
    v = np.array([row["tip_speed"] for row in res.history])
    assert v[(t > 0.11) & (t < 0.19)].max() == 0.0  # no growth below yield
    assert v[t > 0.21].min() > 0.1  # it resumes
    _, finer = run(p, scheme, "numerics.points=49")
    agree(res, finer, 0.05)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_pulsatile_factor_reaching_zero(tmp_path, scheme):
    ext = '{ profile = "cos2", scale = 1.0, width = 1.0, factor = { wave = "sine", period = 0.2, mean = 0.5, amplitude = 0.5 } }'
    p = make(tmp_path, extensibility=ext, t_end=0.4)
    built, res = run(p, scheme, "output.history_every=1")
    check_invariants(built, res)
    v = np.array([row["tip_speed"] for row in res.history])
    assert v.min() < 0.02 * v.max()
    _, finer = run(p, scheme, "numerics.points=49")
    agree(res, finer, 0.05)


# ----------------------------------------------------------------------------- 10. kinked outline


@pytest.mark.parametrize("scheme", SCHEMES)
def test_initial_outline_with_a_corner(tmp_path, scheme):
    # A spherical cap meeting a cone at a 20-degree corner, then a cylinder.
    a = np.linspace(0.0, math.radians(50), 30)
    cap_r, cap_z = np.sin(a), np.cos(a)
    cone = math.radians(70)  # tangent turns abruptly from 50 to 70 degrees
    seg = np.linspace(0.0, 0.6, 15)[1:]
    cone_r, cone_z = cap_r[-1] + seg * math.cos(cone), cap_z[-1] - seg * math.sin(cone)
    cyl_z = np.linspace(cone_z[-1], cone_z[-1] - 2.0, 20)[1:]
    r = np.concatenate((cap_r, cone_r, np.full(len(cyl_z), cone_r[-1])))
    z = np.concatenate((cap_z, cone_z, cyl_z))
    csv = tmp_path / "kink.csv"
    csv.write_text("r,z\n" + "\n".join(f"{float(x)!r},{float(y)!r}" for x, y in zip(r, z)))
    p = make(tmp_path, shape="table", cell_extra='file = "kink.csv"', arc=1.5, t_end=0.3)
    text = p.read_text().replace("radius = 1.0\n", "")
    p.write_text(text)
    built, res = run(p, scheme)
    # The corner relaxes fast at first (a sharp corner has a huge curvature rate), then settles.
    check_invariants(built, res, shape_change_bound=1e5)
    late = [row["shape_change"] for row in res.history if row["t"] > 0.1]
    assert max(late) < 100
    assert res.state.tip_position > 1.2
    # The corner is not smooth, so convergence is slow; the tip still agrees to 5%.
    _, finer = run(p, scheme, "numerics.points=49")
    agree(res, finer, 0.05)


# ----------------------------------------------------------------------------- 11. flat pole


# A smooth extensibility ring on the flank with a material boundary: the zone inflates ever faster
# (the stress grows as the curvature falls) and the pole curvature reaches zero in finite time,
# at t* = 0.618 (the spectral scheme at 25 and 49 points agree to 1e-5, the paper scheme at 25
# and 33 points to 2e-4).
FLATTENING_RING = '{ profile = "gaussian", scale = 1.0, center = 0.4, width = 0.2 }'


@pytest.mark.parametrize("scheme", SCHEMES)
def test_flattening_pole_stops_cleanly_with_a_diagnosis(tmp_path, scheme):
    from typer.testing import CliRunner

    from tipcli.cli import app

    p = make(tmp_path, boundary="material", extensibility=FLATTENING_RING, t_end=5.0, every=0.1)
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["run", str(p), "--out", str(out), "--progress", "none", "--no-plots",
                                   "--set", f"numerics.scheme={json.dumps(scheme)}"])
    if res.exit_code == 2 and "scheme" in res.output:
        pytest.skip(f"scheme {scheme} refuses this case")
    assert res.exit_code == 3, res.output
    assert "pole" in res.output
    summary = json.loads((out / "summary.json").read_text())
    d = summary["diagnosis"]
    assert summary["status"] == "failed"
    # The pole's flattening blows the growth up in finite time (t = 0.618, both schemes): the flat-
    # pole guard fires, or the explicit step breaks in the last steps before it, and then the
    # diagnosis says that the pole was flattening.
    assert ("pole flattened" in d["what"] and d["where_s"] == 0.0) or "while the pole was flattening" in d["what"]
    assert 0.61 < d["time"] < 0.63
    assert d["last_good_time"] <= d["time"]
    for name in ("profile.csv", "history.csv", "outline.csv"):
        text = (out / name).read_text().lower()
        assert "nan" not in text, name
        assert "inf" not in text, name  # (history.csv's first shape_change, with nothing to compare, is empty)
    from tipcli.output.columns import read_columns

    prof = read_columns(out / "profile.csv")
    assert np.all(np.isfinite(prof["kappa_s"])) and np.all(np.isfinite(prof["v_n"]))
    # The same singularity at the same time as a finer run of the most accurate scheme.
    _, finer = run(p, "spectral", "numerics.points=49")
    assert finer.status == "failed" and "pole flattened" in finer.diagnosis["what"]
    assert d["time"] == pytest.approx(finer.diagnosis["time"], rel=2e-3)
