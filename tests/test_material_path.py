"""The spectral scheme's boundary on the material path of the neck's outgoing kink
(tests/stability/cases/neck.toml with sharper widths; docs/model.md section 14): the path itself,
its birth and end, and what the default run gets from it."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from helpers import run_quietly
from tipcli.core.elements import EDGE_MARGIN, PATH_WHAT, UPWIND, element_sizes
from tipcli.core.spectral import MaterialShapeEquations, SpectralStepper
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build, initial_outline

CASE = Path(__file__).resolve().parent / "stability" / "cases" / "neck.toml"


def _built(width: float, *sets: str):
    return build(load_scenario(CASE, [f"wall.extensibility.width={width}", 'numerics.scheme="spectral"', *sets]))


def _simpson(y: np.ndarray, h: float) -> float:
    """Simpson's rule on an even number of uniform intervals of width h."""
    return float(h / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum()))


def test_the_path_boundary_stays_on_the_wall_that_left_the_edge():
    """x_m(t) against the wall's own motion: u = V_s - W = integral_0^s eps_s ds, beyond the edge
    uniform, from the strain rates of the state's evaluation (the core's flow rule on 401 output
    points, Simpson's rule along s), integrated in time by Simpson's rule on steps of 0.005; the
    boundary is born where x_m is EDGE_MARGIN beyond the edge and sits on x_m from then on."""
    built = _built(0.6, "numerics.points=401")
    state = copy.deepcopy(built.state)
    t_end, h = 0.3, 0.005
    stepper = SpectralStepper(built.model, state, boundary=built.stepper.boundary, tolerance=1e-10, points=41,
                              initial=initial_outline(built.scenario, points=1001), horizon=t_end)
    assert isinstance(stepper.eq, MaterialShapeEquations)
    x_e = stepper.breaks[-1].x
    assert stepper.breaks[-1].kind == UPWIND and stepper.material_path == x_e
    times = np.linspace(0.0, t_end, int(round(t_end / h)) + 1)
    speeds, places = [], []
    for t in times:
        while state.time < t * (1 - 1e-13):
            stepper.step(t)
        ev = stepper.evaluate()
        s = ev.geom.s
        speeds.append(_simpson(np.asarray(ev.rates.s), s[1] - s[0]) / state.growth_length)  # u(s_N) / s_N
        places.append(stepper.material_path)
    speeds = np.array(speeds)
    for k in range(2, len(times), 2):
        independent = x_e + _simpson(speeds[:k + 1], h)
        assert abs(places[k] - independent) < 1e-6, (times[k], places[k], independent)
    (t_born, x_born, what), = stepper.path_changes
    assert what == "born" and x_born - x_e >= EDGE_MARGIN and t_born < t_end
    assert stepper.breaks[-1].what == PATH_WHAT and stepper.current_breaks()[-1].x == stepper.material_path
    pole = 2 * element_sizes(41, [0.0, x_e, 1.0])[0] - 1  # twice the degree of the shared rule's from the start
    assert stepper.eq.ops.sizes[0] == pole and len(stepper.eq.ops.sizes) == 3


def test_the_path_boundary_ends_near_the_zones_end():
    """neck.toml itself (W = 0.8): the wall that left the edge at x = 0.667 reaches 1 - EDGE_MARGIN
    before t = 1.6; the boundary is taken away there and the run goes on on the edge's elements."""
    built = _built(0.8, "stop.t_end=1.6")
    state = copy.deepcopy(built.state)
    stepper = SpectralStepper(built.model, state, boundary=built.stepper.boundary, horizon=1.6,
                              initial=initial_outline(built.scenario, points=1001))
    nodes = stepper.collocation
    while state.time < 1.6 * (1 - 1e-13):
        stepper.step(1.6)
    assert [c[2] for c in stepper.path_changes] == ["born", "ended"]
    assert stepper.path_changes[1][1] >= 1.0 - EDGE_MARGIN and stepper.collocation == nodes
    assert [b.what for b in stepper.breaks] == ["extensibility"] and stepper.material_path > 1.0 - EDGE_MARGIN
    assert np.all(np.isfinite(stepper.curvature()))


def test_the_path_is_not_followed_where_the_switch_is_off_or_the_edges_are_not_upwind():
    built = _built(0.6)
    off = SpectralStepper(built.model, copy.deepcopy(built.state), boundary=built.stepper.boundary,
                          horizon=1.0, material_path=False)
    assert off.material_path is None and not isinstance(off.eq, MaterialShapeEquations)
    ring = build(load_scenario(CASE.parent / "narrow-ring.toml"))
    assert ring.stepper.material_path is None


def _run(tmp_path, name: str, *sets: str):
    return run_quietly(tmp_path, CASE, *sets, name=name)


@pytest.mark.parametrize("width", [pytest.param(0.6, marks=pytest.mark.slow), 0.5,
                                   pytest.param(0.4, marks=pytest.mark.slow)])  # 0.5 by default: the suite's time
def test_a_sharp_necks_default_run_meets_the_default_accuracy_and_says_so(tmp_path, width):
    """W = 0.6, 0.5 and 0.4 with default settings (on the edge's elements alone they missed it,
    1.4e-3, 3.5e-3 and 1.9e-2): kappa_s within 1e-3 rms (of its largest) of a run at
    twice the points and a tighter tolerance; the run's own estimate covers that and says met;
    ``auto`` keeps the spectral scheme and names the material path."""
    import tipcli

    res, summary = _run(tmp_path, "default", f"wall.extensibility.width={width}")
    est = summary["error_estimate"]
    assert summary["scheme"] == "spectral" and "material path" in summary["scheme_reason"]
    x = np.linspace(0.0, 1.0, 801)
    ran, reference = (np.asarray(r.built.stepper.curvature_at(x * r.built.stepper.state.growth_length))
                      for r in (tipcli.simulate(CASE, {"wall.extensibility.width": width}),
                                tipcli.simulate(CASE, {"wall.extensibility.width": width, "numerics.points": 81,
                                                       "numerics.tolerance": 1e-8})))
    error = float(np.sqrt(np.mean((ran - reference) ** 2)) / abs(reference[0]))
    assert error < 1e-3 and error <= est["value"], (error, est)
    assert est["met"] is True
    status = [line for line in res.output.splitlines() if line.startswith("completed:")]
    assert status and "not met" not in status[0]


def test_the_path_is_dropped_where_the_zone_stops_following_the_tip():
    """growth_zone.switch to a material zone while the path is followed: the run goes on on the
    edge's elements alone (as it did before the path's boundary), no traceback."""
    import tipcli

    res = tipcli.simulate(CASE, {"wall.extensibility.width": 0.6, "stop.t_end": 0.4,
                                 "growth_zone.switch": [{"at": 0.3, "boundary": "material"}]})
    stepper = res.built.stepper
    assert res.ok and [c[2] for c in stepper.path_changes] == ["born", "dropped"]
    assert stepper.material_path is None and not isinstance(stepper.eq, MaterialShapeEquations)
    assert abs(stepper.path_changes[1][0] - 0.3) < 1e-12


def test_a_run_whose_path_boundary_ended_compares_a_coarser_run_and_its_estimate_covers_it():
    """A short zone (1.001, the edge at x = 0.889): the path's boundary ends near s_N at t = 0.66
    and the run stops at t = 0.70, while the kink, interpolated onto one element there, is still
    in the zone, an error the series' tail need not see (with the end 0.02 from s_N and t_end
    0.66: 5.1e-4 rms, the tail 4.5e-5); the estimate then compares a coarser run, says why, and
    covers it."""
    import tipcli

    sets = {"growth_zone.arc_length": 1.001, "wall.extensibility.width": 0.889, "wall.flow_coupling": 0.349,
            "stop.t_end": 0.70}
    res = tipcli.simulate(CASE, sets)
    stepper = res.built.stepper
    assert res.built.scenario.numerics.scheme == "spectral"
    assert [c[2] for c in stepper.path_changes] == ["born", "ended"]
    assert 1.0 - SpectralStepper.PATH_END <= stepper.path_changes[1][1] < 1.0 - 0.5 * SpectralStepper.PATH_END
    assert "the boundary on the support edge's material path ended at x = 0.99" in stepper.unseen_by_own_estimate()
    est = res.run.error_estimate
    assert "coarser run" in est["basis"] and "material path ended" in est["basis"]
    ref = tipcli.simulate(CASE, {**sets, "numerics.points": 81, "numerics.tolerance": 1e-9})
    x = np.linspace(0.0, 1.0, 201)
    k = stepper.curvature_at(x * stepper.state.growth_length)
    k_ref = ref.built.stepper.curvature_at(x * ref.built.stepper.state.growth_length)
    error = float(np.sqrt(np.mean((k - k_ref) ** 2)) / abs(k_ref[0]))
    assert 5e-5 < error <= est["value"] < 1e-3


def test_near_s_n_the_path_moves_at_most_a_quarter_of_its_end_margin_in_a_step():
    """The path's end is seen after a step: near s_N the solver's steps are limited so that it
    cannot be carried past its mark, or past s_N, by a long one (``_path_pace``)."""
    built = _built(0.8, "stop.t_end=1.6", "numerics.tolerance=1e-4")
    state = copy.deepcopy(built.state)
    stepper = SpectralStepper(built.model, state, boundary=built.stepper.boundary, horizon=1.6, tolerance=1e-4,
                              initial=initial_outline(built.scenario, points=1001))
    seen = []
    while state.time < 1.6 * (1 - 1e-13) and not any(c[2] == "ended" for c in stepper.path_changes):
        stepper.step(1.6)
        if stepper.material_path is not None and stepper._path == "on":
            seen.append(stepper.material_path)
    moves = np.diff(seen)
    near = np.asarray(seen[1:]) > 1.0 - SpectralStepper.PATH_NEAR + 0.01  # (one step to see its speed)
    assert near.sum() >= 4 and np.all(moves[near] <= 1.6 * SpectralStepper.PATH_STEP * SpectralStepper.PATH_END)
    ended = [c for c in stepper.path_changes if c[2] == "ended"]
    assert ended and 1.0 - SpectralStepper.PATH_END <= ended[0][1] < 1.0 - 0.5 * SpectralStepper.PATH_END
