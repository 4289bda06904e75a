"""The spectral scheme (Chebyshev collocation + BDF), the direct steady solver and the
work-precision tools: orders of convergence, agreement with the paper's scheme, every scenario."""
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.core.chebyshev import EVEN, ODD, half_chebyshev
from tipcli.core.shapes import Outline, hemisphere_tip, sphere
from tipcli.core.spectral import SpectralStepper
from tipcli.core.trigonometric import closed_trigonometric
from tipcli.core.steady_full import translating_tip
from tipcli.core.stepper import MATERIAL, CellState, PaperStepper
from tipcli.extensions.schemes import SCHEMES as STEPPERS
from tipcli.core.validation import steady_case
from tipcli.core.model import GrowthModel, constant
from tipcli.running.loop import simulate
from tipcli.scenario import ScenarioError, load_scenario
from tipcli.scenario.build import build
from tipcli.common.tables import column_name

SCEN = Path(__file__).resolve().parent.parent / "scenarios"
runner = CliRunner()


@pytest.fixture(scope="module")
def case():
    return steady_case()


def spectral(case, points, tol, t_end, shape="hemisphere"):
    state = CellState.from_outline(case.initial(shape, 41))
    stepper = SpectralStepper(case.model, state, tolerance=tol, points=points, initial=case.initial(shape, 1001))
    while state.time < t_end:
        stepper.step(t_end)
    return stepper


def rms_error(case, stepper):
    s = np.linspace(0.0, case.analytic.growth_length, 201)
    return case.curvature_error(s, stepper.curvature_at(s))


# --------------------------------------------------------------------------- operators


def test_half_chebyshev_operators_are_exact_for_parity_functions():
    ops = half_chebyshev(17)
    x = ops.x
    assert x[0] == 0.0 and x[-1] == 1.0
    odd, even = np.sin(1.3 * x), np.cos(1.3 * x)
    assert np.allclose(ops.d_odd @ odd, 1.3 * np.cos(1.3 * x), atol=1e-11)
    assert np.allclose(ops.d_even @ even, -1.3 * np.sin(1.3 * x), atol=1e-11)
    assert np.allclose(ops.int_even @ even, np.sin(1.3 * x) / 1.3, atol=1e-13)
    assert np.allclose(ops.int_odd @ odd, (1 - np.cos(1.3 * x)) / 1.3, atol=1e-13)
    xq = np.linspace(0, 1, 7)
    assert np.allclose(ops.interpolate(odd, xq, ODD), np.sin(1.3 * xq), atol=1e-13)
    assert np.allclose(ops.interpolate(even, xq, EVEN), np.cos(1.3 * xq), atol=1e-13)


# --------------------------------------------------------------------------- orders of convergence


def test_spectral_scheme_converges_exponentially_in_points(case):
    """Nominal: exponential convergence, error ~ exp(-a N), i.e. a constant decay rate per point."""
    points = (9, 11, 13)
    errors = [rms_error(case, spectral(case, n, 1e-9, 8.0)) for n in points]
    rates = [np.log(e1 / e2) / (n2 - n1) for (n1, e1), (n2, e2) in zip(zip(points, errors), zip(points[1:], errors[1:]))]
    assert errors[-1] < 1e-5, errors
    assert min(rates) > 0.8, rates
    assert max(rates) - min(rates) < 0.3, rates  # a constant rate: exponential, not algebraic, convergence
    # An algebraic order read off the same points is far above the paper scheme's 2 and grows.
    p = [np.log(e1 / e2) / np.log((n2 - 1) / (n1 - 1)) for (n1, e1), (n2, e2)
         in zip(zip(points, errors), zip(points[1:], errors[1:]))]
    assert p[0] > 8 and p[1] > p[0]


def test_spectral_time_error_is_proportional_to_the_tolerance(case):
    """Nominal order 1 in the tolerance (an error-controlled integrator), within 0.3."""
    ref = spectral(case, 17, 1e-11, 1.0)
    s = np.linspace(0.0, case.analytic.growth_length, 201)
    k_ref = ref.curvature_at(s)
    tols = np.array([1e-4, 1e-5, 1e-6, 1e-7])
    errors = []
    for tol in tols:
        k = spectral(case, 17, tol, 1.0).curvature_at(s)
        errors.append(np.sqrt(np.mean((k - k_ref) ** 2)) / k_ref[0])
    q = np.polyfit(np.log(tols), np.log(errors), 1)[0]
    assert abs(q - 1.0) < 0.3, (q, errors)


def _analytic_outline(case, points):
    shape = case.analytic
    r, z = shape.outline_at(np.linspace(0.0, shape.growth_length, points))
    r[0] = 0.0
    h = shape.growth_length / (points - 1)
    n_shank = int(np.ceil(2.0 * r[-1] / h))
    return Outline(r=r, z=z, shank_r=np.full(n_shank, r[-1]), shank_z=z[-1] - h * np.arange(1, n_shank + 1),
                   growth_length=shape.growth_length)


def test_paper_scheme_is_second_order(case):
    """Nominal order 2: pole curvature and tip speed of the discrete steady state, N = 11 -> 21."""
    errs = []
    for n in (11, 21):
        state = CellState.from_outline(_analytic_outline(case, n))
        stepper = PaperStepper(case.model, state)
        while state.time < 2.0:
            stepper.step(2.0)
        ev = stepper.evaluate()
        errs.append((abs(ev.geom.kappa_s[0] / case.analytic.kappa_s[0] - 1.0),
                     abs(ev.velocity.normal[0] / case.tip_speed - 1.0)))
    orders = np.log2(np.array(errs[0]) / np.array(errs[1]))
    assert np.all(np.abs(orders - 2.0) < 0.3), orders


@pytest.mark.slow
def test_both_schemes_converge_to_the_same_transient():
    """Fucus (a tip initiating on a sphere, far from any steady state), t = 0.5."""
    def run(scheme, points, *extra):
        built = build(load_scenario(SCEN / "fucus.toml", [f"numerics.scheme={scheme}", f"numerics.points={points}",
                                                          "stop.t_end=0.5", "stop.rules=[]", *extra]))
        res = simulate(built)
        assert res.status == "completed"
        st = res.state
        x = np.linspace(0, 1, 11)
        r = np.interp(x, np.linspace(0, 1, st.points), st.r)
        return np.concatenate(([st.tip_position], r[1:]))

    ref = run("spectral", 41, "numerics.tolerance=1e-9")  # 41 uniform output points: x = 0.1 k are nodes
    coarse, fine = run("paper", 21), run("paper", 41)
    e_coarse, e_fine = np.abs(coarse - ref).max(), np.abs(fine - ref).max()
    assert e_fine < e_coarse / 3.0  # the paper scheme closes in at second order ...
    richardson = (4.0 * fine - coarse) / 3.0
    assert np.abs(richardson - ref).max() < 0.25 * e_fine  # ... on the spectral transient
    assert ref[0] > 1.3  # the tip really moved


# --------------------------------------------------------------------------- the stepper contract


def test_spectral_stepper_honours_the_contract(case):
    state = CellState.from_outline(case.initial("prolate", 21))
    stepper = SpectralStepper(case.model, state, tolerance=1e-6)
    assert STEPPERS["spectral"] is SpectralStepper
    shank0 = len(state.shank_r)
    t_max = 0.37
    while state.time < t_max:
        rep = stepper.step(t_max)
        assert rep.dt > 0 and state.time <= t_max + 1e-12
        assert rep.limited_by in ("error control", "end time")
    assert state.time == pytest.approx(t_max)
    assert rep.evaluation.geom.s[-1] == pytest.approx(case.analytic.growth_length)
    assert state.points == 21 and state.r[0] == 0.0
    assert state.growth_length == pytest.approx(case.analytic.growth_length)
    assert len(state.shank_r) > shank0  # the tip laid down shank behind it
    r, z = state.outline()
    assert np.max(np.hypot(np.diff(r), np.diff(z))) < 1.5 * state.spacing  # a continuous outline
    ev = stepper.evaluate()
    assert ev.velocity.tangential[-1] == 0.0 and np.all(np.isfinite(ev.velocity.normal))


def test_material_mode_lengthens_the_zone():
    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.5), turgor=lambda t: 1.0, thickness=0.5)
    state = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 21))
    stepper = SpectralStepper(model, state, boundary=MATERIAL)
    shank = state.shank_r.copy()
    while state.time < 0.2:
        stepper.step(0.2)
    assert state.growth_length > 0.5 * np.pi * 1.05
    assert np.array_equal(state.shank_r, shank)  # the shank does not move


def test_closed_meridian_operators_are_exact_for_double_parity_functions():
    ops = closed_trigonometric(21)
    x = ops.x
    assert x[0] == 0.0 and x[-1] == 1.0 and np.allclose(np.diff(x), 0.05)
    phi = np.pi * x + 0.3 * np.sin(np.pi * x) ** 3  # odd about 0, phi - pi odd about 1
    dphi = np.pi + 0.9 * np.pi * np.sin(np.pi * x) ** 2 * np.cos(np.pi * x)
    assert np.allclose(ops.d_odd @ phi, dphi, atol=1e-11)
    even = np.cos(2 * np.pi * x) + 0.2 * np.cos(np.pi * x)
    assert np.allclose(ops.d_even @ even, -2 * np.pi * np.sin(2 * np.pi * x) - 0.2 * np.pi * np.sin(np.pi * x),
                       atol=1e-11)
    # A sphere of radius 1/pi: r = integral cos(phi) closes on the axis at the far pole.
    r = ops.int_even @ np.cos(np.pi * x)
    assert np.allclose(r, np.sin(np.pi * x) / np.pi, atol=1e-14) and abs(r[-1]) < 1e-14
    assert np.allclose(ops.int_odd @ np.sin(np.pi * x), (1 - np.cos(np.pi * x)) / np.pi, atol=1e-14)
    xq = np.linspace(0, 1, 7)
    assert np.allclose(ops.interpolate(phi, xq, ODD), np.pi * xq + 0.3 * np.sin(np.pi * xq) ** 3, atol=1e-13)
    assert np.allclose(ops.interpolate(even, xq, EVEN), np.cos(2 * np.pi * xq) + 0.2 * np.cos(np.pi * xq),
                       atol=1e-13)


@pytest.mark.parametrize("nu,sigma_y", [(0.5, 0.0), (0.0, 0.3)])
def test_closed_sphere_follows_the_closed_form_radius(nu, sigma_y):
    from scipy.integrate import solve_ivp

    P, delta, phi_ext = 0.4, 0.5, 2.0
    model = GrowthModel(extensibility=constant(phi_ext), flow_coupling=constant(nu), yield_stress=constant(sigma_y),
                        turgor=lambda t: P, thickness=delta)
    state = CellState.from_outline(sphere(1.0, np.pi, 21))
    stepper = SpectralStepper(model, state, boundary=MATERIAL, tolerance=1e-9)
    assert "trigonometric" in stepper.describe()["geometry"]
    times, radii, spread = [0.0], [1.0], 0.0
    while state.time < 0.5:
        stepper.step(0.5)
        rad = np.hypot(state.r, state.z)
        times.append(state.time)
        radii.append(rad.mean())
        spread = max(spread, np.ptp(rad) / rad.mean())

    def rhs(t, R):
        sigma_e = P * R / (2 * delta) * np.sqrt(2 - 2 * nu)
        return R * phi_ext * np.maximum(sigma_e - sigma_y, 0) / np.sqrt(6)

    exact = solve_ivp(rhs, (0, 0.5), [1.0], t_eval=times, rtol=1e-11, atol=1e-12).y[0]
    assert radii[-1] > 1.1
    assert np.max(np.abs(np.array(radii) - exact) / exact) < 1e-7
    assert spread < 1e-9  # it stays a sphere, centred where it was
    assert state.r[0] == 0.0 and state.r[-1] == 0.0


@pytest.mark.slow
def test_closed_meridian_agrees_with_the_paper_scheme():
    # Tip initiation on a whole sphere: the paper scheme converges (second order) to the spectral result.
    model = GrowthModel(extensibility=lambda s, t, s_n: np.exp(-0.5 * (s / s_n / 0.12) ** 2),
                        flow_coupling=constant(0.5), turgor=lambda t: 1.0, thickness=0.05)
    tips = {}
    for scheme, n in (("spectral", 41), ("paper", 41), ("paper", 81)):
        state = CellState.from_outline(sphere(1.0, np.pi, n))
        stepper = STEPPERS[scheme](model, state, boundary=MATERIAL)
        while state.time < 0.3:
            stepper.step(0.3)
        assert state.z[-1] == pytest.approx(-1.0, abs=1e-6)  # the far pole does not grow
        tips[scheme, n] = state.tip_position
    assert tips["spectral", 41] > 1.2
    err41, err81 = (abs(tips["paper", n] - tips["spectral", 41]) for n in (41, 81))
    assert err81 < 1e-3 and 3.0 < err41 / err81 < 5.5


def test_stopping_rules_are_asked_at_every_spectral_step():
    # A whole Fucus zygote inflating ever faster, stopped by its tip-length rule (3): the long,
    # error-controlled steps must not carry the run far past the limit.
    sets = ["numerics.scheme=spectral", "growth_zone.arc_length=3.141592653589793", "growth_zone.boundary=material"]
    built = build(load_scenario(SCEN / "fucus.toml", sets))
    res = simulate(built)
    assert res.status == "stopped" and "tip advanced" in res.stop_reason
    advance = res.state.tip_position - res.snapshots[0].z[0]
    assert 3.0 <= advance < 3.15
    assert [row["step"] for row in res.history] == list(range(len(res.history)))  # a row per step


@pytest.mark.slow
def test_a_tip_flattening_at_fixed_size_stops_at_the_flat_pole(tmp_path):
    # Constant extensibility, follow-tip: the dome widens into a flat disc of radius s_N and the
    # pole curvature reaches zero in finite time (docs/stability.md). The paper scheme would need
    # millions of steps to get there, so it is compared on the way only.
    from tests.stability.test_hard_cases import make

    disc = make(tmp_path, name="disc", extensibility='{ profile = "constant", value = 1.0 }', t_end=1.0)
    ends = {}
    # The approach to a flat pole is singular (the stress grows as 1 / kappa_s(0)): at the default
    # tolerance 1e-6 the time integrator's error in the flat-pole time reaches a few 1e-3, at 1e-8
    # about 1e-4, so the spatial resolution is compared at 1e-8.
    for n in (25, 49):
        res = simulate(build(load_scenario(disc, ["numerics.scheme=spectral", f"numerics.points={n}",
                                                  "numerics.tolerance=1e-8"])))
        assert res.status == "failed" and "pole flattened" in res.diagnosis["what"]
        assert res.diagnosis["where_s"] == 0.0
        ends[n] = res.diagnosis["time"]
        growth = res.final.geom
        assert growth.r.max() == pytest.approx(0.5 * np.pi, rel=0.02)  # a disc of radius s_N
    assert ends[25] == pytest.approx(ends[49], rel=1e-3)
    advance = {}
    for scheme in ("spectral", "paper"):
        res = simulate(build(load_scenario(disc, [f"numerics.scheme={scheme}", "stop.t_end=0.12"])))
        assert res.status == "completed"
        advance[scheme] = res.state.tip_position - res.snapshots[0].z[0]
    assert advance["paper"] == pytest.approx(advance["spectral"], rel=0.01)


def test_an_unresolved_shape_is_named_in_the_diagnosis(tmp_path):
    # A compactly supported ring (cos^2, a kink in its second derivative) next to a rigid cap:
    # the shape stops being smooth at the cap's edge and 25 Chebyshev points no longer resolve it.
    from tests.stability.test_hard_cases import make

    ring = make(tmp_path, name="ring", boundary="material", t_end=2.0,
                extensibility='{ profile = "cos2", scale = 1.0, center = 0.6, width = 0.35 }')
    built = build(load_scenario(ring, ['numerics.scheme="spectral"']))
    assert built.stepper.resolution() < 1e-5  # the hemisphere it starts from is resolved
    res = simulate(built)
    assert res.status == "failed"
    assert "no longer resolved at 25 points" in res.diagnosis["what"]
    assert np.all(np.isfinite(res.state.r))
    # A smooth ring of the same kind stays resolved up to the flat pole, and says nothing of it.
    smooth = make(tmp_path, name="smooth", boundary="material", t_end=2.0,
                  extensibility='{ profile = "gaussian", scale = 1.0, center = 0.4, width = 0.2 }')
    res = simulate(build(load_scenario(smooth, ['numerics.scheme="spectral"'])))
    assert "pole flattened" in res.diagnosis["what"] and "resolved" not in res.diagnosis["what"]


def test_tolerance_belongs_to_the_spectral_scheme():
    with pytest.raises(ScenarioError, match="numerics.tolerance"):
        load_scenario(SCEN / "fucus.toml", ["numerics.scheme=paper", "numerics.tolerance=1e-6"])
    sc = load_scenario(SCEN / "fucus.toml", ["numerics.scheme=spectral", "numerics.tolerance=1e-7",
                                             "numerics.accuracy=1e-4"])
    assert sc.numerics.tolerance == 1e-7 and sc.numerics.accuracy == 1e-4


# --------------------------------------------------------------------------- every scenario


def _run(name, *overrides):
    built = build(load_scenario(SCEN / f"{name}.toml", ["numerics.scheme=spectral", *overrides]))
    result = simulate(built)
    assert result.status in ("completed", "stopped"), result.stop_reason
    return built, result


@pytest.mark.parametrize("name", sorted(p.stem for p in SCEN.glob("*.toml")))
def test_spectral_runs_every_shipped_scenario(name):
    try:
        built = build(load_scenario(SCEN / f"{name}.toml", ["numerics.scheme=spectral", "numerics.points=17",
                                                             "stop.t_end=0.3"]))
    except ScenarioError as exc:  # a scenario it cannot run must be refused clearly
        assert "numerics.scheme" in str(exc)
        return
    result = simulate(built)
    assert result.status in ("completed", "stopped"), result.stop_reason
    assert all(np.isfinite(row["tip_z"]) and np.isfinite(row["tip_speed"]) for row in result.history)


def _pole_curvature(snap):
    from tipcli.core.geometry import geometry

    return geometry(snap.r[:snap.growth_points], snap.z[:snap.growth_points]).kappa_s[0]


def _fucus_tube():
    # Fucus: a narrow tube emerges from the sphere, whose base stays put.
    _, res = _run("fucus", "stop.t_end=1.5")
    st = res.state
    assert st.tip_position > 1.8 and st.r.max() < 0.9
    assert np.allclose(np.hypot(st.shank_r[-20:], st.shank_z[-20:]), 1.0, atol=1e-9)


def _phycomyces_swells():
    # Phycomyces: after the switch to the material boundary the tip swells into a sphere.
    _, res = _run("phycomyces", "output.every=0.05")
    before = min(res.snapshots, key=lambda s: abs(s.time - 1.0))
    after = res.snapshots[-1]
    n = after.growth_points
    assert after.r[:n].max() > 1.3 * before.r[:before.growth_points].max()
    assert _pole_curvature(after) < 0.8 * _pole_curvature(before)
    assert res.state.growth_length > 1.5 * 0.5 * np.pi


def _acetabularia_flattens():
    # Acetabularia: the tip flattens when the extensibility maximum moves to the flank.
    _, res = _run("acetabularia", "stop.t_end=1.5", "output.every=0.25")
    assert _pole_curvature(res.snapshots[-1]) < 0.75 * _pole_curvature(min(res.snapshots,
                                                                            key=lambda s: abs(s.time - 0.5)))


def _pulsatile_period():
    # Pulsatile: the tip speed oscillates with the imposed period.
    _, res = _run("pulsatile", "output.history_every=1")
    t = np.array([r["t"] for r in res.history])
    v = np.array([r["tip_speed"] for r in res.history])
    late = t > 0.5
    t, v = t[late], v[late]
    peaks = [i for i in range(1, len(v) - 1) if v[i] > v[i - 1] and v[i] >= v[i + 1] and v[i] > np.median(v)]
    assert len(peaks) >= 3 and np.mean(np.diff(t[peaks])) == pytest.approx(0.5, rel=0.1)


# (beaded.toml's alternating shank radius: tests/test_scenarios.py, on the spectral elements auto picks)
@pytest.mark.parametrize("outcome", [_fucus_tube, _phycomyces_swells, _acetabularia_flattens, _pulsatile_period],
                         ids=["fucus", "phycomyces", "acetabularia", "pulsatile"])
def test_spectral_physics_outcomes_match_the_scenarios(outcome):
    outcome()


def test_spectral_steady_scenarios_reach_the_analytic_state():
    built, res = _run("steady-convergence", "stop.rules=[]")
    assert res.error_vs_analytic < 1e-5  # the paper scheme's floor at 41 points is 3e-4
    assert res.tip_speed == pytest.approx(1.0, rel=1e-5)
    _, res = _run("root-hair")
    assert res.tip_speed == pytest.approx(1.0, rel=1e-3) and res.error_vs_analytic < 2e-3


def test_spectral_fig8_and_fig9_shapes():
    from tipcli.core.geometry import geometry

    def index(res):
        g = geometry(res.state.r, res.state.z)
        return g.kappa_s[0] * res.state.r.max()

    _, pole = _run("fig8", "stop.t_end=3")
    _, flank = _run("fig8", "stop.t_end=3", "wall.extensibility.center=0.5")
    assert index(pole) > 1.1 and index(flank) < index(pole) - 0.2
    _, rising = _run("fig9", "stop.t_end=3")
    _, falling = _run("fig9", "stop.t_end=3", "wall.flow_coupling.at_pole=0.5", "wall.flow_coupling.at_end=0.0")
    assert np.argmax(geometry(rising.state.r, rising.state.z).kappa_s) == 0
    assert np.argmax(geometry(falling.state.r, falling.state.z).kappa_s) > 0


# --------------------------------------------------------------------------- direct steady solver


def test_direct_steady_solver_matches_the_analytic_state(case):
    s = np.linspace(0.0, case.analytic.growth_length, 201)
    tip = translating_tip(case.model, case.analytic.growth_length, points=17)
    assert case.curvature_error(s, tip.curvature_at(s)) < 1e-6
    assert tip.tip_speed == pytest.approx(case.tip_speed, rel=1e-6)
    assert tip.residual < 1e-6  # V_n = U cos(phi): a rigid translation


def test_direct_steady_solver_finds_the_time_dependent_steady_state():
    built = build(load_scenario(SCEN / "fig9.toml", ["numerics.scheme=spectral", "numerics.points=17",
                                                      "numerics.tolerance=1e-9", "stop.t_end=25", "stop.rules=[]"]))
    res = simulate(built)
    tip = translating_tip(built.model, built.scenario.growth_zone.arc_length, points=17)
    assert tip.tip_speed == pytest.approx(res.tip_speed, rel=1e-6)
    x = np.linspace(0, 1, 9) * built.scenario.growth_zone.arc_length
    assert np.allclose(tip.curvature_at(x), built.stepper.curvature_at(x), atol=1e-6)


def test_steady_command_full_mode(tmp_path):
    out = tmp_path / "full"
    res = runner.invoke(app, ["steady", str(SCEN / "steady-convergence.toml"), "--mode", "full", "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mode"] == "full" and summary["error_vs_analytic"] < 1e-6
    assert summary["tip_speed"] == pytest.approx(1.0, rel=1e-6)
    from tipcli.output.columns import read_columns

    prof = read_columns(out / "profile.csv")
    assert prof["phi"][-1] == pytest.approx(np.pi / 2, abs=1e-6)
    # Time-varying properties have no translating steady state: a clear error.
    res = runner.invoke(app, ["steady", str(SCEN / "pulsatile.toml"), "--mode", "full", "--out", str(tmp_path / "b")])
    assert res.exit_code == 2 and "wall.extensibility" in res.output


# --------------------------------------------------------------------------- accuracy


def test_accuracy_command_writes_its_table_and_figure(tmp_path):
    out = tmp_path / "acc"
    res = runner.invoke(app, ["accuracy", str(SCEN / "steady-convergence.toml"), "--out", str(out), "--paper-points",
                              "11", "--spectral-points", "9,11", "--tolerances", "1e-5", "--t-end", "2"])
    assert res.exit_code == 0, res.output
    lines = (out / "accuracy.csv").read_text().splitlines()
    header = [column_name(h) for h in lines[0].split(",")]  # "points [1]" -> "points"
    for col in ("scheme", "points", "tolerance", "error", "wall_seconds", "steps", "rhs_evaluations"):
        assert col in header
    assert len(lines) == 1 + 3
    rows = [dict(zip(header, line.split(","))) for line in lines[1:]]
    assert {r["scheme"] for r in rows} == {"paper", "spectral"}
    assert all(float(r["error"]) > 0 for r in rows)
    assert (out / "accuracy.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "verdict: " in res.output and "analytic steady state" in res.output


def test_accuracy_command_without_analytic_state_uses_a_reference_run(tmp_path):
    out = tmp_path / "acc"
    res = runner.invoke(app, ["accuracy", str(SCEN / "fucus.toml"), "--out", str(out), "--paper-points", "11",
                              "--spectral-points", "9", "--tolerances", "1e-5", "--t-end", "0.2"])
    assert res.exit_code == 0, res.output
    ref = json.loads((out / "accuracy.json").read_text())["reference"]
    assert ref["kind"] == "reference run" and ref["difference_from_check"] < 1e-6
    assert "converged spectral run" in res.output


def test_run_with_an_accuracy_request_reports_its_estimate(tmp_path):
    out = tmp_path / "r"
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--no-plots", "--progress", "none",
                              "--accuracy", "1e-4", "--set", "numerics.scheme=spectral", "--set", "stop.t_end=0.3"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    acc = summary["accuracy"]
    assert acc["requested"] == 1e-4 and acc["met"] and acc["estimated_error"] <= 1e-4
    assert "coarser run" in acc["estimated_by"]
    assert summary["points"] == acc["points"] and summary["solver"]["rhs_evaluations"] > 0
