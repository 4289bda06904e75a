"""The yield band's fronts: where sigma_e = sigma_y, located on the spectral scheme's own
interpolant (``SpectralStepper.yield_fronts``, ``elements.locate_fronts``) against an
independent reference, the paper scheme's three-point curvature on 2001 points of the same
initial ellipse (its fronts there are good to about 1e-7 in s)."""
from pathlib import Path

import numpy as np
import pytest

import tipcli
import tipcli.core.fronts  # noqa: F401 - the equations of boundaries on yield fronts
from tipcli.core import elements, nonsmooth
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASE = Path(__file__).resolve().parent / "stability" / "cases" / "yield-band.toml"
SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _paper_at(points: int, t: float):
    """The paper scheme on the yield band at ``points`` stepped to ``t``: (stepper, its evaluation,
    g = sigma_e - sigma_y on its points)."""
    built = build(load_scenario(CASE, ['numerics.scheme="paper"', f"numerics.points={points}", f"stop.t_end={t}"]))
    stepper = built.stepper
    while stepper.state.time < t * (1 - 1e-12):
        stepper.step(t)
    ev = stepper.evaluate()
    return stepper, ev, np.asarray(ev.rates.effective_stress) - np.asarray(ev.yield_stress)


def _linear_fronts(stepper):
    st = stepper.state
    return [p.s for p in nonsmooth.state_places(stepper.evaluate(), st.s, st.time) if p.cause == nonsmooth.YIELD_FRONT]


def test_locate_fronts_finds_the_roots_of_a_smooth_excess_between_nodes():
    x = np.linspace(0.0, 1.0, 11)
    excess = lambda xq: np.cos(5.0 * np.asarray(xq)) - 0.2  # noqa: E731 - two roots in [0, 1]
    roots = [np.arccos(0.2) / 5.0, (2.0 * np.pi - np.arccos(0.2)) / 5.0]
    found = elements.locate_fronts(excess, x, excess(x), np.ones_like(x, dtype=bool))
    assert found == pytest.approx(roots, abs=1e-14)
    rigid = x < 0.55  # the wall cannot flow around the first root: not a front
    assert elements.locate_fronts(excess, x, excess(x), ~rigid) == pytest.approx(roots[1:], abs=1e-14)


def test_the_band_fronts_are_where_the_effective_stress_is_the_yield_stress():
    reference = build(load_scenario(CASE, ['numerics.scheme="paper"', "numerics.points=2001", "stop.t_end=0.001"]))
    ref = _linear_fronts(reference.stepper)
    assert len(ref) == 2
    for points in (21, 41):
        stepper = build(load_scenario(CASE, ['numerics.scheme="spectral"', f"numerics.points={points}"])).stepper
        fronts = stepper.yield_fronts()
        assert len(fronts) == 2
        g, _ = stepper._excess_at(np.array(fronts) / stepper.state.growth_length)
        assert np.max(np.abs(g)) < 1e-12  # on its own interpolant, to round-off
        assert fronts == pytest.approx(ref, abs=1e-5)  # and where the finely resolved shape has them
        # the output grid's linear guess at the same state is much further off
        assert max(abs(a - b) for a, b in zip(_linear_fronts(stepper), ref)) > 10 * max(
            abs(a - b) for a, b in zip(fronts, ref))


def test_no_fronts_without_a_yield_stress():
    stepper = build(load_scenario(CASE, ['numerics.scheme="spectral"', "wall.yield_stress=0.0"])).stepper
    assert stepper.yield_fronts() == []


@pytest.mark.slow
def test_the_shipped_yield_band_runs_and_says_it_misses_its_accuracy(tmp_path):
    """``tipcli run yield-band`` (its points left to tipcli): auto picks the paper scheme because of
    the fronts; the default 41 points leave the tip speed more than 1% off across the yield jump,
    so the run is made again, each time at the points its estimate says bring it within half of 1%
    but at most twice the intervals (41, 81, 161, then about 270 points; a minute), until its own
    estimate finds it within half of 1%. Its tip speed is then within 1% of the 41-point run's
    extrapolated at first order. kappa_s still misses 1e-3, and the status line says so. The runs
    before are kept in the summary. With the points given, the run is that one alone."""
    import json

    from typer.testing import CliRunner

    from tipcli.cli import app

    out = tmp_path / "band"
    res = CliRunner().invoke(app, ["run", "yield-band", "--out", str(out), "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scheme"] == "paper"
    assert "yield front of the wall at s = 1.109" in summary["scheme_reason"]
    assert "order 1/2 in the rms curvature where a yield band leaves a jump" in summary["scheme_reason"]
    first = summary["refined_from"]
    assert first["points"] == 41 and first["error_estimate"]["tip_speed_error"] > 0.01
    chain = [r["points"] for r in first["runs"]]
    ran = json.loads((out / "scenario.json").read_text())["numerics"]["points"]
    for run, after in zip(first["runs"], chain[1:] + [ran]):
        assert run["tip_speed_error"] > 0.005 and run["made_again"]["points"] == after <= 2 * run["points"] - 1
        assert f"the run was made again at numerics.points = {after}" in res.output
    assert chain[0] == 41 and ran > chain[-1]
    est = summary["error_estimate"]
    assert est["met"] is False and est["value"] > 2 * est["stated_accuracy"]
    assert est["tip_speed_difference"] < 0.005 and "tip_speed_next" not in est  # within half of 1%, by its own estimate
    final, coarse = summary["tip_speed"], first["error_estimate"]["coarser_run"]
    ratio = 40 / (coarse["points"] - 1)
    extrapolated = first["tip_speed"] + (first["tip_speed"] - coarse["tip_speed"]) / (ratio - 1)  # first order
    assert abs(final / extrapolated - 1.0) < 0.01 < abs(first["tip_speed"] / final - 1.0)
    assert "accuracy 0.001 not met" in res.output
    assert "yield jump of the wall (kappa_s " in res.output


@pytest.mark.slow
def test_kappa_s_jumps_where_the_band_closes():
    """The paper scheme at 81 and 161 points (a minute): at t = 0.3 kappa_s rises by more than
    half the pole's curvature within two spacings near s = 1.25, at both resolutions (a steep but
    smooth step would spread over more nodes as they get closer), and no such rise lies
    anywhere else on the zone."""
    from tipcli.running.loop import simulate

    for points in (81, 161):
        built = build(load_scenario(CASE, ['numerics.scheme="paper"', f"numerics.points={points}"]))
        assert simulate(built).status == "completed"
        st = built.stepper.state
        k = built.stepper.evaluate().geom.kappa_s
        rise = k[2:] - k[:-2]  # over two spacings
        i = int(np.argmax(rise))
        assert rise[i] > 0.5 * k[0], (points, rise[i])
        assert 1.2 < st.s[i + 1] < 1.3
        elsewhere = np.abs(st.s[1:-1] - st.s[i + 1]) > 0.1
        assert np.max(np.abs(rise[elsewhere])) < 0.2 * rise[i]


def _front_stepper(points: int, side: str = "band"):
    """The spectral scheme on three elements whose two inner boundaries are the band's fronts
    (``elements.FRONT``: unknowns of the system, moving to stay on sigma_e = sigma_y), started
    from the fronts of the global basis at the same points and the finely sampled ellipse."""
    import copy

    from tipcli.core.spectral import SpectralStepper
    from tipcli.scenario.build import initial_outline

    built = build(load_scenario(CASE, ['numerics.scheme="spectral"', f"numerics.points={points}"]))
    s_n = built.stepper.state.growth_length
    breaks = [elements.Break(x=f / s_n, kind=elements.FRONT, what="yield front") for f in built.stepper.yield_fronts()]
    return SpectralStepper(built.model, copy.deepcopy(built.stepper.state), breaks=breaks,
                           points=elements.default_points(points, 3), tolerance=1e-8, front_side=side,
                           initial=initial_outline(built.scenario, points=1001))


def test_front_boundaries_stay_on_the_yield_stress_as_they_move():
    """Each tracked front moves (dx_b/dt = -(dg/dt)/(dg/dx) from the band's side, with a drift
    correction) and stays where the collocated solution's g = sigma_e - sigma_y is zero, while
    the band's interior keeps g < 0 and the flowing side g > 0."""
    stepper = _front_stepper(21)
    eq, s_n = stepper.eq, stepper.state.growth_length
    start = eq.fronts().copy()
    seen = []
    while stepper.state.time < 0.01 * (1 - 1e-12):
        stepper.step(0.01)
        q = stepper._q
        phi = eq.ops.int_even @ q
        xb = eq.fronts()
        seen.append(np.max(np.abs(eq.excess_near(q, phi, s_n, stepper.state.time, xb))))
        inside = eq.excess_near(q, phi, s_n, stepper.state.time, np.array([xb[0] + 1e-3, xb[1] - 1e-3]))
        outside = eq.excess_near(q, phi, s_n, stepper.state.time, np.array([xb[0] - 1e-3, xb[1] + 1e-3]))
        assert np.all(inside < 0.0) and np.all(outside > 0.0)
    assert len(seen) > 5
    # g's slope across the front is about 0.5 per unit x: within 1e-4 of the zero in x, 40 times
    # closer than a node spacing of the band's element (the part left is the shared node's, its
    # rate one side's while both elements integrate it, held by the drift correction)
    assert max(seen) < 5e-5
    assert np.all(np.abs(eq.fronts() - start) > 1e-4)  # both have moved
    assert [b.x for b in stepper.current_breaks()] == eq.fronts().tolist()


@pytest.mark.slow
def test_kappa_s_jumps_at_the_outer_front_before_the_band_closes():
    """Why a boundary with kappa_s continuous at a moving front does not converge there: at
    t = 0.05, long before the fronts meet, the paper scheme at 81 and 161 points has g = sigma_e
    - sigma_y at its outer front rise from below -0.01 on the band's side to a small positive
    value on the flowing side within one or two spacings, with a step of kappa_s (beyond its
    slope: about 0.027 at both) there that does not shrink with the spacing: the band keeps the curvature it had, the
    flowing wall sits at its yield curvature, and kappa_s jumps between them (a front of Stefan's
    kind), at both resolutions."""
    steps = []
    for points in (81, 161):
        stepper, ev, g = _paper_at(points, 0.05)
        st = stepper.state
        k = np.asarray(ev.geom.kappa_s)
        outer = max(_linear_fronts(stepper))
        i = int(np.searchsorted(st.s, outer))  # the first node beyond it: the flowing side
        assert g[i - 2] < -0.01 and 0.0 < g[i] < 0.005, (points, g[i - 3:i + 2])
        # the rise over the two spacings to the flowing side's first node, less the band side's
        # own slope over them (its last two nodes): what is left is the jump, not the slope
        steps.append((k[i] - k[i - 2]) - 2.0 * (k[i - 2] - k[i - 3]))
        assert steps[-1] > 0.015, (points, k[i - 3:i + 2])
    assert steps[1] > 0.7 * steps[0]  # a steep but smooth rise would halve with the spacing


@pytest.mark.slow
def test_jump_front_boundaries_hold_the_flowing_side_on_the_yield_stress():
    """Fronts of Stefan's kind (``fronts.JumpFrontShapeEquations``): two nodes at each front;
    the flowing side's slope is where g = 0 to round-off, the band's side keeps g < 0 and kappa_s
    jumps between them; each front moves by the jump condition of a continuous phi (its rate
    times the jump of q is minus the jump of d phi/dt), and phi stays continuous across it
    (20 s: each state of the Jacobian's columns solves its own flowing sides' slopes)."""
    import copy

    from tipcli.core.fronts import JumpFrontShapeEquations
    from tipcli.core.spectral import SpectralStepper
    from tipcli.scenario.build import initial_outline

    built = build(load_scenario(CASE, ['numerics.scheme="spectral"', "numerics.points=21"]))
    s_n = built.stepper.state.growth_length
    fronts = built.stepper.yield_fronts()
    breaks = [elements.Break(x=f / s_n + (1e-3 if k == 0 else -1e-3), kind=elements.FRONT, what="yield front")
              for k, f in enumerate(fronts)]
    stepper = SpectralStepper(built.model, copy.deepcopy(built.stepper.state), breaks=breaks,
                              points=elements.default_points(21, 3), tolerance=1e-8, front_side="jump",
                              initial=initial_outline(built.scenario, points=1001))
    eq = stepper.eq
    assert isinstance(eq, JumpFrontShapeEquations)
    start = eq.fronts().copy()
    while stepper.state.time < 0.002 * (1 - 1e-12):
        stepper.step(0.002)
    q, t = stepper._q, stepper.state.time
    phi = eq.ops.int_even @ q
    r = s_n * (eq.ops.int_even @ np.cos(phi))
    xb = eq.fronts()
    for k, (f, b) in enumerate(zip(eq._flow_nodes, eq._band_nodes)):
        assert phi[f] == pytest.approx(phi[b], abs=1e-13)
        g_flow = eq._excess(q[f] / s_n, phi[f], r[f], s_n * xb[k], t, s_n)
        g_band = eq._excess(q[b] / s_n, phi[b], r[b], s_n * xb[k], t, s_n)
        assert abs(g_flow) < 1e-10 and g_band < -1e-4
        assert abs(q[f] - q[b]) > 1e-3
    y = stepper._vector()
    rates = eq.rhs(t, y, False, s_n)
    m = len(eq._free)
    _, qq, _, _ = eq.unpack_slope(y, False, s_n, t)
    kin = eq.kinematics(eq.ops.int_even @ qq, np.array([s_n]), t, end=False, slope=qq)
    dphi = kin.kappa_s[:, 0] * kin.w[:, 0] - (eq.ops.d_even @ kin.v_n[:, 0]) / s_n
    for k, (f, b) in enumerate(zip(eq._flow_nodes, eq._band_nodes)):
        jump = qq[f, 0] - qq[b, 0]
        assert rates[m + k] * jump == pytest.approx(-(dphi[f] - dphi[b]), rel=1e-6)
    assert xb[0] > start[0] and xb[1] < start[1]  # the band narrows from both sides


def _jump_stepper(points: int, front_switch=None):
    import copy

    from tipcli.core.spectral import SpectralStepper
    from tipcli.scenario.build import initial_outline

    built = build(load_scenario(CASE, ['numerics.scheme="spectral"', f"numerics.points={points}"]))
    s_n = built.stepper.state.growth_length
    breaks = [elements.Break(x=f / s_n + (1e-3 if k == 0 else -1e-3), kind=elements.FRONT, what="yield front")
              for k, f in enumerate(built.stepper.yield_fronts())]
    return SpectralStepper(built.model, copy.deepcopy(built.stepper.state), breaks=breaks,
                           points=elements.default_points(points, 3), tolerance=1e-8, front_side="jump",
                           initial=initial_outline(built.scenario, points=1001), front_switch=front_switch)


def test_an_entering_front_keeps_kappa_s_and_the_flux_continuous():
    """A front where flowing wall enters the band (``elements.ENTERING``): its two nodes share the
    slope where g = 0, one unknown fewer than a leaving front's, and its speed is the one that
    holds g' = 0 on the flowing side: along it, d g'/dt + g' / tau = -g'' dx_b/dt. At the start
    both fronts are of the leaving kind, and at the inner one the wall's speed relative to it
    says so (the outer one's first speed, from its start just inside the band, does not yet)."""
    from tipcli.core.elements import ENTERING, LEAVING

    stepper = _jump_stepper(21)
    eq, s_n, t = stepper.eq, stepper.state.growth_length, stepper.state.time
    y = stepper._vector()
    eq.rhs(t, y, False, s_n)
    assert eq.kinds == [LEAVING, LEAVING] and eq.leaves[0]
    assert eq.relative[0] < 0.0  # the inner front outruns the wall
    free = len(eq._free)
    stepper._set_front_kinds([ENTERING, LEAVING])
    assert len(eq._free) == free - 1 and stepper.front_switches == [(t, 0, ENTERING)]
    q = stepper._q
    f, b = eq._flow_nodes[0], eq._band_nodes[0]
    assert q[f] == q[b]
    phi = eq.ops.int_even @ q
    assert abs(eq.excess_nodes(q, phi, s_n, t)[f]) < 1e-10
    y = stepper._vector()
    rates = eq.rhs(t, y, False, s_n)
    m = len(eq._free)
    _, qq, _, _ = eq.unpack_slope(y, False, s_n, t)
    gx, gxx = eq.flux_terms(0, qq[:, 0], eq.ops.int_even @ qq[:, 0], s_n, t)
    # d g'/dt at the front's place along the rates, independently: a forward step of the slopes
    kin = eq.kinematics(eq.ops.int_even @ qq, np.array([s_n]), t, end=False, slope=qq)
    dphi = kin.kappa_s[:, 0] * kin.w[:, 0] - (eq.ops.d_even @ kin.v_n[:, 0]) / s_n
    dphi[0] = 0.0
    h = 1e-7
    q1 = qq[:, 0] + h * (eq._rate_rows @ dphi)
    gx1, _ = eq.flux_terms(0, q1, eq.ops.int_even @ q1, s_n, t + h)
    assert abs(gxx) > 1e-3
    assert rates[m] * gxx == pytest.approx(-((gx1 - gx) / h + gx / eq.FRONT_RELAX), rel=1e-3)
    with pytest.raises(ValueError):
        eq.set_kinds(["entering"])


@pytest.mark.slow
def test_a_front_switched_at_a_given_time_enters_the_band_from_then_on():
    """``front_switch``: the inner front changes kind at t = 0.002 exactly (the integrator stops
    there and restarts), and from then on kappa_s is continuous and g = 0 there while the outer
    front keeps its jump (a minute on a shared machine)."""
    from tipcli.core.elements import ENTERING, LEAVING

    stepper = _jump_stepper(21, front_switch=[0.002, None])
    eq, s_n = stepper.eq, stepper.state.growth_length
    times = []
    while stepper.state.time < 0.0028 * (1 - 1e-12):  # within its hold (``FRONT_HOLD``) after it
        stepper.step(0.0028)
        times.append(stepper.state.time)
    assert any(abs(t - 0.002) < 1e-12 for t in times)
    assert stepper.front_switches[0] == (pytest.approx(0.002, abs=1e-12), 0, ENTERING)
    assert eq.kinds == [ENTERING, LEAVING]
    q, t = stepper._q, stepper.state.time
    phi = eq.ops.int_even @ q
    g = eq.excess_nodes(q, phi, s_n, t)
    (f0, f1), (b0, b1) = eq._flow_nodes, eq._band_nodes
    assert q[f0] == q[b0] and abs(g[f0]) < 1e-10
    assert abs(q[f1] - q[b1]) > 1e-3 and abs(g[f1]) < 1e-10 and g[b1] < -1e-4


def test_a_sticking_front_moves_with_the_wall_and_keeps_its_jump():
    """``elements.STICKING``: a leaving front's nodes (the flowing side's at g = 0, the band's its
    own) that moves with the wall, so the wall's speed relative to it is nought; a timed switch
    may name it."""
    from tipcli.core.elements import LEAVING, STICKING

    stepper = _jump_stepper(21, front_switch=[(0.015, STICKING), None])
    assert 0.015 in stepper._breaks
    eq, s_n, t = stepper.eq, stepper.state.growth_length, stepper.state.time
    free = len(eq._free)
    stepper._set_front_kinds([STICKING, LEAVING])
    assert len(eq._free) == free
    rates = eq.rhs(t, stepper._vector(), False, s_n)
    assert eq.relative[0] == pytest.approx(0.0, abs=1e-12) and abs(eq.relative[1]) > 1e-2
    m = len(eq._free)
    assert rates[m] > 0.0  # the wall moves outwards there
    q = stepper._q
    assert abs(eq.excess_nodes(q, eq.ops.int_even @ q, s_n, t)[eq._flow_nodes[0]]) < 1e-10


def test_a_detached_front_leaves_its_jump_with_the_material_and_enters_beside_it():
    """``JumpFrontShapeEquations.detach`` (the "detach" rule of ``front_switch``): a front of the
    jump kind whose flowing side's g dips below zero next to it (``dip``: the parabola of g, g'
    and g'' there) splits in two. Its jump of kappa_s stays where it is as a ``CARRIED`` boundary
    with the band on both sides: both nodes keep their slopes and their own equations, it moves
    with the wall (against the wall's speed from the kinematics, independently), and kappa_s on
    each side of it does not change while the band is rigid. An ``ENTERING`` front starts at the
    dip's far end: g = 0 on its flowing side there and kappa_s continuous, and then it moves to
    bring g' to zero on the flowing side."""
    from tipcli.core.chebyshev import EVEN
    from tipcli.core.elements import CARRIED, ENTERING, LEAVING, STICKING

    stepper = _jump_stepper(21, front_switch=[None, (1.0, STICKING, "detach")])
    eq, s_n, t = stepper.eq, stepper.state.growth_length, stepper.state.time
    stepper._set_front_kinds([LEAVING, STICKING])
    q0 = stepper._q.copy()
    f, b = eq._flow_nodes[1], eq._band_nodes[1]
    gap = eq.dip(1, q0, eq.ops.int_even @ q0, s_n, t)  # the outer front, started just inside the band
    assert 1e-4 < gap < 0.1
    xb = eq.fronts()[1]
    g_near = eq.excess_near(q0, eq.ops.int_even @ q0, s_n, t, xb + np.array([0.5, 1.5]) * gap)
    assert g_near[0] < 0.0 < g_near[1]  # below zero inside the dip, above beyond it
    n0 = eq.n
    assert not stepper._detaches(1)  # narrower than DETACH_GAP: it stays
    eq.DETACH_GAP = 0.5 * gap
    assert stepper._detaches(1)
    q = stepper._q
    assert eq.kinds == [LEAVING, CARRIED, ENTERING] and stepper._restart
    assert stepper.front_switches[-2:] == [(t, 2, ENTERING), (t, 1, CARRIED)]
    assert [b.what for b in stepper.current_breaks()] == ["yield front", "material jump", "yield front"]
    assert len(stepper._front_switch) == 3 and stepper._front_rules() == ["auto", "detach", "detach"]
    assert eq.n == n0 + eq.ops.sizes[2] and len(eq.ops.sizes) == 4
    assert eq.fronts()[1] == xb and eq.fronts()[2] == pytest.approx(xb + gap, abs=1e-15)
    (_, c_new, e_flow), (_, c_band, e_band) = eq._flow_nodes, eq._band_nodes  # the new element's, the band's
    assert (q[c_new], q[c_band]) == (q0[f], q0[b])  # the jump stays, each side its own slope
    phi = eq.ops.int_even @ q
    assert phi[c_new] == pytest.approx(phi[c_band], abs=1e-13)
    g = eq.excess_nodes(q, phi, s_n, t)
    assert q[e_flow] == q[e_band] and abs(g[e_flow]) < 1e-10
    assert abs(q[e_flow] - q0[f]) > 1e-4  # not the carried jump's slope: the flowing side's
    y = stepper._vector()
    rates = eq.rhs(t, y, False, s_n)
    m = len(eq._free)
    _, qq, _, _ = eq.unpack_slope(y, False, s_n, t)
    kin = eq.kinematics(eq.ops.int_even @ qq, np.array([s_n]), t, end=False, slope=qq)
    u = kin.v_s[:, 0] - kin.w[:, 0]
    assert abs(u[c_band]) > 0.1
    assert rates[m + 1] * s_n == pytest.approx(u[c_band], abs=1e-8)
    # the entering front's speed holds g' = 0 on its flowing side (g' relaxed over FRONT_RELAX),
    # its d g'/dt along the state's rates with the fronts' nodes kept where g = 0 (``slaved``)
    assert eq.slaved == {2}
    gx, gxx = eq.flux_terms(2, qq[:, 0], eq.ops.int_even @ qq[:, 0], s_n, t)
    dphi = kin.kappa_s[:, 0] * kin.w[:, 0] - (eq.ops.d_even @ kin.v_n[:, 0]) / s_n
    dphi[0] = 0.0
    h = 1e-7
    q1 = eq._complete(qq[:, 0] + h * (eq._rate_rows @ dphi), s_n, t + h)
    assert abs(eq.excess_nodes(q1, eq.ops.int_even @ q1, s_n, t + h)[e_flow]) < 1e-10
    gx1, _ = eq.flux_terms(2, q1, eq.ops.int_even @ q1, s_n, t + h)
    assert rates[m + 2] * gxx == pytest.approx(-((gx1 - gx) / h + gx / eq.FRONT_RELAX), rel=1e-3)
    # kappa_s at the carried jump, on both sides, moving with the rigid wall: its rate there
    # against the part of it the boundary's motion cancels, (dx_b/dt) dq/dx: on the old band's
    # side to 1e-6; on the new element's (nine nodes on less than 1e-3 in x, where the second
    # derivative of V_n amplifies its round-off some 1e10 times; measured 0.07) to 0.1
    free = list(eq._free)
    slope = eq.ops.left[EVEN] @ q
    for node, tol in ((c_band, 1e-6), (c_new, 0.1)):
        assert abs(rates[free.index(node)]) < tol * abs(rates[m + 1] * slope[node]), node


@pytest.mark.slow
def test_the_band_inner_edge_is_a_zone_held_at_the_yield_stress():
    """Why no point front converges at the band's inner edge (docs/model.md section 14, a
    sticking front that detaches): at t = 0.04 the paper scheme at 161 and 321 points has the
    wall on 1.105 < s < 1.125 within 1e-3 of its yield stress (g of either sign, closer at 321
    points), between flowing wall (g > 1e-3 before s = 1.102) and the band (g < -2e-3 from s =
    1.127): a zone 0.015 wide held at g = 0, not a jump of g at one point (half a minute)."""
    inside = []
    for points in (161, 321):
        stepper, ev, g = _paper_at(points, 0.04)
        st = stepper.state
        s = np.asarray(st.s)
        zone = (s > 1.105) & (s < 1.125)
        assert zone.sum() >= 2, points
        inside.append(np.max(np.abs(g[zone])))
        assert inside[-1] < 1e-3, (points, g[zone])
        assert g[np.flatnonzero(s < 1.102)[-1]] > 1e-3 and g[np.flatnonzero(s > 1.127)[0]] < -2e-3, points
    assert inside[1] < 0.6 * inside[0]


def test_the_band_jump_crosses_the_wall_resting_gap():
    """Why kappa_s jumps where the band closes (docs/model.md section 14, "The band as a Stefan
    problem"): sigma_e is a parabola in kappa_s, so the wall rests on a gap of curvatures between
    two yield curvatures (``constitutive.yield_curvatures``). At t = 0.3, at 41 and 81 points, the
    one yield jump ``nonsmooth.state_places`` finds lies near s = 1.25; the flowing wall on its pole
    side is below the gap (0 < g < 0.05, the yield stress being 1.16) and beyond it above the gap
    (the same), within three spacings of each other; and kappa_s, each side carried to the jump
    along its own slope, rises by the gap's width (to 8%: 4% at 41 points, 0.8% at 81): a jump
    whose size the wall's law sets, not the grid. At t = 0 the ellipse, whose band is wide, has
    none."""
    from tipcli.core.constitutive import yield_curvatures

    stepper, ev, _ = _paper_at(41, 1e-9)
    assert not [p for p in stepper.places() if p.cause == nonsmooth.YIELD_JUMP]
    for points in (41, 81):
        stepper, ev, g = _paper_at(points, 0.3)
        s = np.asarray(stepper.state.s)
        k = np.asarray(ev.geom.kappa_s)
        jumps = [p for p in nonsmooth.state_places(ev, s, stepper.state.time) if p.cause == nonsmooth.YIELD_JUMP]
        assert len(jumps) == 1 and 1.2 < jumps[0].s < 1.3, (points, jumps)
        lower, upper = yield_curvatures(ev.wall, ev.geom.kappa_theta, ev.turgor, ev.thickness,
                                        np.broadcast_to(ev.yield_stress, s.shape))
        near = np.abs(s - jumps[0].s) < 0.1
        below = np.flatnonzero(near & (k < lower) & (s < jumps[0].s))[-1]   # the pole side's last node
        above = np.flatnonzero(near & (k > upper) & (s > jumps[0].s))[0]    # the end side's first
        assert above - below <= 3, (points, k[below:above + 1])
        assert 0.0 < g[below] < 0.05 and 0.0 < g[above] < 0.05, (points, g[below], g[above])
        # each side's kappa_s carried to the jump along its own slope, against the gap there
        at = jumps[0].s
        pole_side = k[below] + (k[below] - k[below - 1]) / (s[below] - s[below - 1]) * (at - s[below])
        end_side = k[above] - (k[above + 1] - k[above]) / (s[above + 1] - s[above]) * (s[above] - at)
        gap = np.interp(at, s, upper) - np.interp(at, s, lower)
        assert abs((end_side - pole_side) / gap - 1.0) < 0.08, (points, end_side - pole_side, gap)


def test_check_says_a_yield_band_run_may_be_made_again_at_more_points():
    """``tipcli check yield-band``: its points left to tipcli and a yield front at the start, the
    check says the run may be made again at more points; with the points given, it does not."""
    from typer.testing import CliRunner

    from tipcli.cli import app

    said = "numerics.points is left to tipcli and the wall has a yield front at s = 1.109"
    res = CliRunner().invoke(app, ["check", "yield-band"])
    assert res.exit_code == 0 and said in res.output and "the run is made again at more points until" in res.output
    res = CliRunner().invoke(app, ["check", "yield-band", "--set", "numerics.points=41"])
    assert res.exit_code == 0 and "left to tipcli" not in res.output


def test_a_default_made_again_that_fails_keeps_the_first_run(tmp_path):
    """A stopping rule of a plugin file that fails once a run passes 5,000 steps: the yield band's
    first run (41 points, 1,305 steps) completes, the run made again at about 210 points fails
    at its 5,001st step, and the command keeps the first run's results (exit 0), saying so in a
    warning and in summary.json's notes; nothing of the failed run is written."""
    import json

    from typer.testing import CliRunner

    from tipcli.cli import app

    (tmp_path / "late.py").write_text(
        "from tipcli.plugins import StopRule, register_stop_rule\n\n\n"
        "@register_stop_rule(\"fails-late\")\n"
        "class FailsLate(StopRule):\n"
        "    parameters = {}\n\n"
        "    def check(self, m):\n"
        "        if m.steps > 5000:\n"
        "            raise RuntimeError(\"this rule fails on long runs\")\n"
        "        return None\n", encoding="utf-8")
    text = (SCENARIOS / "yield-band.toml").read_text(encoding="utf-8")
    text = 'plugins = ["late.py"]\n' + text.replace("t_end = 0.3", 't_end = 0.3\nrules = [{ rule = "fails-late" }]')
    case = tmp_path / "band.toml"
    case.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["run", str(case), "--out", str(out), "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads((out / "scenario.json").read_text())["numerics"]["points"] == 41
    assert summary["status"] == "completed" and "refined_from" not in summary
    kept = next(n for n in summary["notes"] if n.startswith("the run made again at numerics.points = "))
    assert " failed (" in kept and kept.endswith("the results are the run's at 41 points")
    assert "warning: the run made again at numerics.points = " in res.output
    assert summary["error_estimate"]["tip_speed_points"] > 41  # the first run's own estimate


def test_a_budget_too_small_for_the_points_needed_keeps_the_default_and_says_what_they_are():
    """With a wall-clock budget of 1.5 s, a run is made again only at points predicted to take at
    most that (81 points after 41 take about four times as long), and the last run's next step,
    predicted to take longer, is not made: its warning names the points that would do."""
    res = tipcli.simulate("yield-band", max_seconds=1.5)
    made = [r["made_again"] for r in (res.run.refined_from or {}).get("runs", [])]
    assert all(m["seconds"] <= 1.5 for m in made)
    est = res.run.error_estimate
    assert est["tip_speed_next"]["seconds"] > 1.5 and res.built.scenario.numerics.points < est["tip_speed_next"]["points"]
    assert any(est["tip_speed_suggestion"] in w for w in res.warnings)


def test_a_band_that_forms_during_the_run_is_run_again_on_the_paper_scheme():
    """A yield stress of 1.12: at the start the wall yields everywhere, so auto picks the spectral
    scheme, but a band forms during the run and kappa_s jumps across it by t = 0.3. The spectral
    run's end holds yield fronts it does not resolve (a global basis converges only algebraically
    there: its tip speed was 3.2% off), so the run is made again from its start on the paper
    scheme, and its reason says why. Where the points are left to tipcli, that run is then made
    again at more points as the yield band's is."""
    start = build(load_scenario(SCENARIOS / "yield-band.toml", ["wall.yield_stress=1.12"]))
    assert start.scenario.numerics.scheme == "spectral"  # nothing not smooth inside the zone at t = 0
    res = tipcli.simulate("yield-band", overrides={"wall.yield_stress": 1.12, "numerics.points": 41})
    assert res.scheme == "paper" and res.run.refined_from is None
    reason = res.built.scenario.numerics.scheme_reason
    assert reason.startswith("auto: the paper scheme, because the solution of the spectral scheme's run was not "
                             "smooth inside the growth zone at its end (yield front of the wall at s = ")
    assert "yield jump of the wall" in reason and reason.endswith("made again from its start on the paper scheme")
    assert any(n == reason for n in res.notes)
    assert res.run.error_estimate["tip_speed_place"] == "yield jump"


@pytest.mark.slow
@pytest.mark.parametrize("yield_stress", [1.12, 1.20])
def test_the_default_across_a_yield_band_is_within_one_percent_in_tip_speed(yield_stress):
    """The yield band with other yield stresses, run as a user gets it (its points left to tipcli):
    1.12, where the band forms during the run (auto starts on the spectral scheme, 3.2% off), and
    1.20, where the default 41 points are 25% off and the first-order suggestion asks for 600
    points where 161 are converged. Against the paper scheme's first-order extrapolation from 161
    and 321 points (two minutes in all): within 1%."""
    over = {"wall.yield_stress": yield_stress}
    res = tipcli.simulate("yield-band", overrides=over)
    v161, v321 = (tipcli.simulate("yield-band", overrides={**over, "numerics.scheme": "paper",
                                                            "numerics.points": n}).tip_speed for n in (161, 321))
    converged = v321 - (v161 - v321)
    assert res.scheme == "paper" and res.run.refined_from is not None
    assert abs(res.tip_speed / converged - 1.0) < 0.01


def test_a_coarse_pair_that_agrees_is_checked_at_twice_the_intervals():
    """The yield band on an aspect of 0.65 (a band that forms during the run): the paper scheme's
    41-point tip speed is 0.22% from its 21-point run's, well within the margin, yet 0.81% off the
    converged one. A pair that coarse can agree by chance, so the default checks it at 81 points,
    whose own estimate (0.57% from 41 points) asks for a few more (about ten seconds in all)."""
    res = tipcli.simulate("yield-band", overrides={"cell.aspect": 0.65})
    first = res.run.refined_from["runs"][0]
    assert first["points"] == 41 and first["tip_speed_error"] < 0.005
    assert first["made_again"]["points"] == 81 and first["made_again"]["check"] is True
    assert any("from a pair of runs so coarse that they can agree by chance: the run was made again at "
               "numerics.points = 81 to check it" in n for n in res.notes)
    assert res.built.scenario.numerics.points >= 81 and "tip_speed_next" not in res.run.error_estimate


def _on_uniform_elements(count: int, degree: int, t: float = 0.3) -> float:
    """The tip speed at ``t`` of the spectral scheme on ``count`` equal patched elements of degree
    ``degree`` on the yield band, started from the scenario's outline."""
    import copy

    from tipcli.core.spectral import SpectralStepper
    from tipcli.scenario.build import initial_outline

    built = build(load_scenario(CASE, ['numerics.scheme="spectral"', "numerics.points=41"]))
    breaks = [elements.Break(x=k / count, kind=elements.PATCHED, what="uniform element") for k in range(1, count)]
    stepper = SpectralStepper(built.model, copy.deepcopy(built.stepper.state), breaks=breaks,
                              points=elements.default_points(degree + 1, count),
                              initial=initial_outline(built.scenario, points=1001))
    while stepper.state.time < t * (1 - 1e-12):
        stepper.step(t)
    return float(stepper.evaluate().velocity.normal[0])


@pytest.mark.slow
def test_both_schemes_converge_to_the_same_tip_speed_on_the_yield_band():
    """One physics across a jump (docs/model.md section 14, "Both schemes converge to the same
    answer on the band"): at t = 0.3 the spectral scheme on 8 and on 16 equal elements of degree
    20 (151 and 311 nodes) agrees with itself to 0.3% in tip speed and with the paper scheme's
    first-order limit from 81 and 161 points to 0.3% (measured 0.14% and 0.03%), where its global
    basis at 41 points, whose Gibbs oscillations about the jump spread over the whole zone, is
    more than 2% off (measured 3.7%): the schemes differ by the discretisation of the jump, not by
    their physics (about 40 s)."""
    paper = [_paper_at(points, 0.3)[1].velocity.normal[0] for points in (81, 161)]
    limit = 2.0 * paper[1] - paper[0]
    coarse, fine = _on_uniform_elements(8, 20), _on_uniform_elements(16, 20)
    assert abs(fine / coarse - 1.0) < 3e-3, (coarse, fine)
    for value in (coarse, fine):
        assert abs(value / limit - 1.0) < 3e-3, (value, limit, paper)
    built = build(load_scenario(CASE, ['numerics.scheme="spectral"', "numerics.points=41"]))
    stepper = built.stepper
    assert not stepper.breaks  # the global basis
    while stepper.state.time < 0.3 * (1 - 1e-12):
        stepper.step(0.3)
    assert abs(stepper.evaluate().velocity.normal[0] / limit - 1.0) > 2e-2
