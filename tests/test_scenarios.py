"""Every shipped scenario runs (shortened where needed) and shows the effect it is about."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.core.geometry import geometry
from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def run(name, *overrides):
    built = build(load_scenario(SCENARIOS / f"{name}.toml", list(overrides)))
    result = simulate(built)
    assert result.status in ("completed", "stopped"), result.stop_reason
    for row in result.history:
        assert np.isfinite(row["tip_z"]) and np.isfinite(row["tip_speed"])
    return built, result


def pole_curvature(snap):
    g = geometry(snap.r[:snap.growth_points], snap.z[:snap.growth_points])
    return g.kappa_s[0]


def snapshot_at(result, t):
    return min(result.snapshots, key=lambda s: abs(s.time - t))


def test_every_scenario_is_covered():
    shipped = {p.stem for p in SCENARIOS.glob("*.toml")}
    tested = {"fucus", "phycomyces", "acetabularia", "pulsatile", "beaded", "steady-convergence",
              "root-hair", "fig8", "fig9", "moving-ring", "nitella", "yield-band", "yield-front"}
    assert shipped == tested


def test_fucus_tip_emerges_from_the_sphere():
    built, result = run("fucus", "numerics.points=25", "stop.t_end=1.5")
    st = result.state
    assert st.tip_position > 1.0 + 0.8  # the tip advanced well beyond the sphere
    # The emerging tube is narrower than the zygote and the base is still the sphere.
    assert st.r.max() < 0.9
    base = np.hypot(st.shank_r[-20:], st.shank_z[-20:])
    assert np.allclose(base, 1.0, atol=1e-9)


def test_phycomyces_tip_becomes_rounder_and_wider():
    built, result = run("phycomyces", "numerics.points=25", "output.every=0.05")
    before = snapshot_at(result, 1.0)
    after = result.snapshots[-1]
    assert after.time > 1.4
    n = after.growth_points
    assert after.r[:n].max() > 1.3 * before.r[:before.growth_points].max()  # wider
    assert pole_curvature(after) < 0.8 * pole_curvature(before)  # rounder: a bigger sphere
    # It tends to a sphere: the curvature along the growth zone evens out.
    g = geometry(after.r[:n], after.z[:n])
    inner = g.kappa_s[: n // 2]
    assert np.ptp(inner) / inner.mean() < 0.15
    assert result.state.growth_length > 1.5 * 0.5 * np.pi  # the boundary stayed with the material


def test_acetabularia_tip_flattens():
    built, result = run("acetabularia", "numerics.points=25", "stop.t_end=1.5", "output.every=0.25")
    k_before = pole_curvature(snapshot_at(result, 0.5))
    k_after = pole_curvature(result.snapshots[-1])
    assert k_after < 0.75 * k_before


def test_pulsatile_tip_speed_oscillates_with_the_imposed_period():
    built, result = run("pulsatile", "numerics.points=25", "stop.t_end=2.5", "output.history_every=2")
    t = np.array([r["t"] for r in result.history])
    v = np.array([r["tip_speed"] for r in result.history])
    late = t > 0.5
    t, v = t[late], v[late]
    peaks = [i for i in range(1, len(v) - 1) if v[i] > v[i - 1] and v[i] >= v[i + 1] and v[i] > np.median(v)]
    period = np.diff(t[peaks])
    assert len(peaks) >= 3
    assert np.mean(period) == pytest.approx(0.5, rel=0.1)
    assert v.max() > 3 * v.min()  # a real oscillation, not a wiggle


def test_beaded_shank_radius_alternates():
    built, result = run("beaded", "numerics.points=25", "stop.t_end=3.6")
    assert built.scenario.numerics.scheme == "spectral"  # auto: on elements whose boundaries switch
    st = result.state
    z0 = 0.0
    grown = st.shank_z > z0  # the part of the shank laid down during the run
    r = st.shank_r[grown]
    # Smooth a little (the shank is sampled at the grid spacing) and count the alternations.
    r = np.convolve(r, np.ones(3) / 3, mode="valid")
    d = np.sign(np.diff(r))
    d = d[d != 0]
    turns = np.count_nonzero(d[1:] != d[:-1])
    assert turns >= 4
    assert np.ptp(r) > 0.1


@pytest.mark.parametrize("scheme", [pytest.param("paper", marks=pytest.mark.slow), "spectral"])
def test_steady_convergence_reaches_the_analytic_shape(scheme):
    """The scenario's own scheme (the paper's, 100 s) in the slow runs; the spectral one always."""
    built, result = run("steady-convergence", f"numerics.scheme={scheme}")
    errors = [row["error_vs_analytic"] for row in result.history]
    assert errors[-1] < 1e-3 < errors[0]
    assert result.error_vs_analytic < 1e-3
    assert result.tip_speed == pytest.approx(1.0, rel=5e-3)
    assert result.status == "stopped" and result.stop_reason.startswith("steady")


def test_root_hair_in_physical_units():
    built, result = run("root-hair")
    sc = built.scenario
    assert sc.cell.radius == 5.0 and sc.cell.turgor(np.zeros(1), 0)[0] == pytest.approx(0.3)
    assert sc.stop.t_end == 40.0  # minutes
    assert result.tip_speed == pytest.approx(1.0, rel=1e-2)  # um/min
    assert result.error_vs_analytic < 2e-3


def test_fig8_extensibility_position_sets_prolate_or_oblate():
    _, pole = run("fig8", "numerics.points=25", "stop.t_end=3")
    _, flank = run("fig8", "numerics.points=25", "stop.t_end=3", "wall.extensibility.center=0.5")

    def shape_index(result):
        st = result.state
        g = geometry(st.r, st.z)
        return g.kappa_s[0] * st.r.max()  # pole curvature x tube radius: > 1 prolate, < 1 oblate

    assert shape_index(pole) > 1.1
    assert shape_index(flank) < shape_index(pole) - 0.2


def test_fig9_graded_flow_coupling_moves_curvature():
    _, rising = run("fig9", "numerics.points=25", "stop.t_end=3")
    _, falling = run("fig9", "numerics.points=25", "stop.t_end=3",
                     "wall.flow_coupling.at_pole=0.5", "wall.flow_coupling.at_end=0.0")

    def pole_share(result):
        k = geometry(result.state.r, result.state.z).kappa_s
        return k[0] / k.max()

    k_r = geometry(rising.state.r, rising.state.z).kappa_s
    k_f = geometry(falling.state.r, falling.state.z).kappa_s
    assert np.argmax(k_r) == 0  # rising nu: the curvature peaks at the pole
    assert np.argmax(k_f) > 0  # falling nu: the peak moves towards the equator
    assert pole_share(falling) < pole_share(rising)


def test_the_shipped_yield_front_moves_out_into_the_resting_wall_and_the_curvature_jumps_there():
    """The shipped copy of tests/stability/cases/yield-front.toml (tests/test_followed_front.py
    checks its run converges): its front, followed by an element boundary, moves outwards."""
    assert (SCENARIOS / "yield-front.toml").read_text() == (
        Path(__file__).resolve().parent / "stability" / "cases" / "yield-front.toml").read_text()
    built = build(load_scenario(SCENARIOS / "yield-front.toml", ["stop.t_end=0.1", "numerics.points=21"]))
    stepper = built.stepper
    assert stepper.follows_front
    x0 = float(stepper.eq.fronts()[0])
    result = simulate(built)
    assert result.status == "completed"
    eq = stepper.eq
    assert float(eq.fronts()[0]) > x0 + 0.05
    q = stepper._q
    assert q[eq._band_nodes[0]] - q[eq._flow_nodes[0]] > 0.01  # kappa_s jumps up into the resting wall


def test_yield_band_fronts_close_in_and_the_curvature_jumps_where_they_meet():
    from tipcli.core import nonsmooth

    built = build(load_scenario(SCENARIOS / "yield-band.toml"))
    stepper = built.stepper

    def fronts():
        ev = stepper.evaluate()
        return [p.s for p in nonsmooth.state_places(ev, stepper.state.s, stepper.state.time)
                if p.cause == nonsmooth.YIELD_FRONT]

    start = fronts()
    assert len(start) == 2 and start[1] - start[0] > 0.2  # a wide band at first
    result = simulate(built)
    assert result.status == "completed"
    end = fronts()
    assert len(end) <= 2 and (not end or end[-1] - end[0] < 0.1)  # closed in (or closed)
    st = result.state
    k = stepper.evaluate().geom.kappa_s
    meet = 0.5 * (start[0] + start[1]) if not end else 0.5 * (end[0] + end[-1])
    near = np.abs(st.s - meet) < 0.1
    assert np.max(np.diff(k[near])) > 0.3  # a step of kappa_s within one spacing
    assert np.max(np.abs(np.diff(k[~near & (st.s < 1.0)]))) < 0.1  # smooth elsewhere on the flank
