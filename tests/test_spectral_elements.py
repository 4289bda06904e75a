"""Spectral elements at the support edges of the property profiles (core/elements.py): the
operators, where the boundaries go, and convergence on the narrow ring and the neck of
docs/stability.md, where a global Chebyshev basis converges only algebraically."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.core import elements
from tipcli.core.chebyshev import EVEN, ODD
from tipcli.core.elements import (JUMP, KINKED, PATCHED, UPWIND, Break, PiecewiseChebyshev, SplitChebyshev,
                                  element_sizes, patching)
from tipcli.core.spectral import ElementShapeEquations, SpectralStepper
from tipcli.core.stepper import CellState
from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build, initial_outline

CASES = Path(__file__).resolve().parent / "stability" / "cases"
X = np.linspace(0.0, 1.0, 201)


def test_the_piecewise_operators_are_exact_to_round_off_on_smooth_functions():
    bounds = [0.0, 0.25, 0.35, 1.0]
    ops = PiecewiseChebyshev(bounds, element_sizes(41, bounds))
    x = ops.x
    assert ops.n == 41 and np.all(np.diff(x) > 0) and x[0] == 0.0 and x[-1] == 1.0
    assert [x[i] for i in ops.boundary_nodes] == [0.25, 0.35]
    even, odd = np.cos(3 * x), np.sin(2 * x)
    for rows in (ops.d_even, ops.left[EVEN], ops.right[EVEN]):
        assert np.max(np.abs(rows @ even + 3 * np.sin(3 * x))) < 1e-11
    assert np.max(np.abs(ops.d_odd @ odd - 2 * np.cos(2 * x))) < 1e-11
    assert np.max(np.abs(ops.int_even @ even - np.sin(3 * x) / 3)) < 1e-14
    assert np.max(np.abs(ops.int_odd @ odd - (1 - np.cos(2 * x)) / 2)) < 1e-14
    xq = np.linspace(0.0, 1.0, 57)
    assert np.max(np.abs(ops.interpolate(even, xq, EVEN) - np.cos(3 * xq))) < 1e-14
    assert np.max(np.abs(ops.interpolate(odd, xq, ODD) - np.sin(2 * xq))) < 1e-14


def test_patching_keeps_the_slope_continuous_and_an_upwind_boundary_free():
    bounds = [0.0, 0.4, 1.0]
    ops = PiecewiseChebyshev(bounds, element_sizes(31, bounds))
    free, P = patching(ops, [PATCHED])
    (b,) = ops.boundary_nodes
    assert b not in free and len(free) == ops.n - 1
    q = np.cos(2 * ops.x)  # smooth: patching gives back its value at the boundary
    assert abs((P @ q[free])[b] - q[b]) < 1e-12
    kinked = np.where(ops.x < 0.4, 1.0, 1.0 + (ops.x - 0.4) ** 2)  # C1 across 0.4
    assert abs((P @ kinked[free])[b] - 1.0) < 1e-12
    free, P = patching(ops, [UPWIND])
    assert len(free) == ops.n and np.array_equal(P, np.eye(ops.n))


@pytest.mark.parametrize("case, breaks", [("narrow-ring", [(0.25, PATCHED), (0.35, PATCHED)]),
                                          ("neck", [(0.8, UPWIND)])])
def test_the_boundaries_sit_on_the_support_edges_to_round_off(case, breaks):
    built = build(load_scenario(CASES / f"{case}.toml", ['numerics.scheme="spectral"']))
    found = built.stepper.breaks
    assert [b.kind for b in found] == [k for _, k in breaks]
    assert [b.x for b in found] == pytest.approx([x for x, _ in breaks], abs=1e-9)


@pytest.mark.parametrize("case", ["yield-band", "zone-shrink"])
def test_no_elements_where_there_is_no_support_edge(case):
    built = build(load_scenario(CASES / f"{case}.toml", ['numerics.scheme="spectral"']))
    assert built.stepper.breaks == []


def test_a_ring_around_a_rigid_cap_is_left_to_the_global_basis():
    """Where the extensibility vanishes on the pole side of an edge kappa_s itself jumps there,
    which neither kind of boundary takes: no elements, and the edge is named as unhandled."""
    built = build(load_scenario(CASES / "narrow-ring.toml", ['numerics.scheme="spectral"',
                                                             "wall.extensibility.offset=0.0"]))
    assert built.stepper.breaks == []
    breaks, unhandled = elements.element_breaks(built.model, built.state.growth_length)
    assert breaks == [] and [round(p.x, 2) for p in unhandled] == [0.25]  # the cap's edge; 0.35 is upwind


def element_run(case: str, nodes: int, *sets, horizon=None, moving_edges=False):
    """The case on the spectral scheme with ``nodes`` collocation nodes (elements as it chooses;
    boundaries that move where ``horizon``, the run's end, is given)."""
    built = build(load_scenario(CASES / f"{case}.toml", ['numerics.scheme="spectral"', *sets]))
    sc = built.scenario
    state = CellState.from_outline(initial_outline(sc))
    built.stepper = SpectralStepper(built.model, state, points=nodes, initial=initial_outline(sc, 1001),
                                    horizon=horizon, moving_edges=moving_edges)
    built.state = state
    res = simulate(built)
    assert res.status == "completed"
    stepper = built.stepper
    return float(stepper.evaluate().velocity.normal[0]), stepper.curvature_at(X * state.growth_length), stepper


def _rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / abs(b[0]))


def test_a_smooth_case_gives_the_same_answer_with_an_element_boundary(monkeypatch):
    """An element boundary where nothing happens (x = 0.4 on zone-shrink, which flows at s_N) changes
    the answer by less than the global basis' own error at 41 points (1.1e-4 in tip speed)."""
    v_global, k_global, _ = element_run("zone-shrink", 41)
    monkeypatch.setattr(elements, "element_breaks", lambda model, s_n: ([Break(0.4, PATCHED, "test")], []))
    v_el, k_el, stepper = element_run("zone-shrink", 41)
    assert stepper.breaks and stepper.eq.end_inert is False
    assert abs(v_el / v_global - 1) < 3e-4
    assert _rms(k_el, k_global) < 1e-4


def test_the_narrow_ring_converges_spectrally_on_elements():
    """Tip speed and kappa_s at 61, 81 and 121 nodes: the differences fall by 20 and 60 times
    (measured 2.3e-4, 1.2e-5, 2e-7 rms against 241 nodes); the global basis' differences at
    41 to 161 points stay at 1e-2 to 1e-1 (docs/stability.md)."""
    runs = {n: element_run("narrow-ring", n) for n in (61, 81, 121)}
    d1 = _rms(runs[61][1], runs[121][1])
    d2 = _rms(runs[81][1], runs[121][1])
    assert d1 < 1e-3 and d2 < d1 / 10, (d1, d2)
    assert abs(runs[81][0] / runs[121][0] - 1) < 1e-4
    assert abs(runs[121][0] - 0.58149) < 1e-3 * 0.58149  # the paper scheme at 321 points


def test_the_neck_converges_on_elements():
    """The neck's support edge ends inside the zone (an upwind boundary): tip speed to 1e-6 at 41
    and 81 nodes, kappa_s within 1e-3 rms of 121 nodes at 61 (measured 3.6e-4); it converges at about
    second order, not spectrally, because the start of the edge's flow leaves a kink that the wall
    carries outward (at x = 0.935 by t = 1)."""
    v41, k41, _ = element_run("neck", 41)
    v61, k61, _ = element_run("neck", 61)
    v121, k121, _ = element_run("neck", 121)
    assert abs(v41 / v121 - 1) < 1e-5 and abs(v61 / v121 - 1) < 1e-5
    assert _rms(k61, k121) < 1e-3 and _rms(k41, k121) > _rms(k61, k121)


@pytest.mark.parametrize("case", ["narrow-ring", "neck"])
def test_auto_keeps_the_spectral_scheme_on_elements_and_says_why(case):
    built = build(load_scenario(CASES / f"{case}.toml"))
    sc = built.scenario
    assert sc.numerics.scheme == "spectral" and built.stepper.name == "spectral" and built.stepper.breaks
    why = sc.numerics.scheme_reason
    assert why.startswith("auto: the spectral scheme, on spectral elements whose boundaries sit where the solution "
                          "is not smooth")
    assert "support edge of the extensibility at s = " in why
    assert "spectral elements" in built.stepper.describe()["geometry"]


@pytest.mark.slow
@pytest.mark.parametrize("case", ["narrow-ring", "neck"])
def test_the_paper_scheme_converges_to_the_elements_answer(case):
    """Both schemes converge to the same answer: the paper scheme's distance from the elements
    at 121 nodes falls from 81 to 161 points (second order at the ring; slower at the neck's edge,
    where its cubic splines meet the kink), and its tip speed is within 0.1% of theirs."""
    v_el, k_el, _ = element_run(case, 121)
    out = {}
    for n in (81, 161):
        built = build(load_scenario(CASES / f"{case}.toml", ['numerics.scheme="paper"', f"numerics.points={n}"]))
        res = simulate(built)
        assert res.status == "completed"
        out[n] = (float(built.stepper.evaluate().velocity.normal[0]),
                  built.stepper.curvature_at(X * res.state.growth_length))
    assert _rms(out[161][1], k_el) < 0.6 * _rms(out[81][1], k_el)
    assert abs(out[161][0] / v_el - 1) < 1e-3


class _SlidingBoundary:
    """A prescribed motion for one element boundary: x_b = 0.3 + 0.2 t (patched)."""

    breaks = [Break(0.3, PATCHED, "test")]

    def at(self, t):
        return np.array([0.3 + 0.2 * t]), np.array([0.2])


def test_a_boundary_moving_through_a_smooth_shape_changes_nothing(monkeypatch):
    """The nodes ride on an element boundary that slides from x = 0.3 to 0.5 over the run (an ALE
    frame: dq/dt at a node gains (dx/dt) dq/dx): on the smooth zone-shrink case the answer is the
    global basis' to its own error at 41 points. Without the frame's term the same run is off by
    far more (the shape would be read at the wrong places)."""
    v_global, k_global, _ = element_run("zone-shrink", 41)
    monkeypatch.setattr(elements, "moving_breaks", lambda model, s_n, t_end: (_SlidingBoundary(), []))
    v_el, k_el, stepper = element_run("zone-shrink", 41, horizon=1.0, moving_edges=True)
    assert stepper.moving and stepper.eq.ops.bounds[1] == pytest.approx(0.3 + 0.2 * stepper.state.time)
    assert abs(v_el / v_global - 1) < 3e-4
    assert _rms(k_el, k_global) < 1e-4
    monkeypatch.setattr(_SlidingBoundary, "at", lambda self, t: (np.array([0.3 + 0.2 * t]), np.zeros(1)))
    v_frozen, k_frozen, _ = element_run("zone-shrink", 41, horizon=1.0, moving_edges=True)
    assert _rms(k_frozen, k_global) > 10 * _rms(k_el, k_global)


SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_a_moving_support_edge_is_followed_to_round_off():
    """moving-ring.toml's ring moves its centre from the pole at 0.5 per unit time until x = 0.3
    (t = 0.6): its outer support edge, x = 0.6 + 0.5 t, is an upwind boundary that moves with it,
    located at each time to round-off, its velocity by a central difference; a patched boundary
    stays put at half its least distance from the pole (x = 0.3), so that the pole's element
    does not move."""
    built = build(load_scenario(SCENARIOS / "moving-ring.toml", ['numerics.scheme="spectral"']))
    motion, _ = elements.moving_breaks(built.model, built.state.growth_length, 1.0)
    assert [b.kind for b in motion.breaks] == [PATCHED, UPWIND] and motion.fixed == (0,)
    for t in (0.0, 0.1, 0.37, 0.55):
        x, v = motion.at(t)
        assert abs(x[1] - (0.6 + 0.5 * t)) < 1e-12 and abs(v[1] - 0.5) < 1e-6
        assert abs(x[0] - 0.3) < 1e-12 and v[0] == 0.0
    x, v = motion.at(0.9)
    assert abs(x[1] - 0.9) < 1e-12 and abs(v[1]) < 1e-6


@pytest.mark.slow  # about 17 s: the default suite stays under 10 minutes
def test_the_moving_ring_is_not_held_at_the_edge_of_an_orders_stability(monkeypatch):
    """Beyond the ring's outer edge (x > 0.9 once it stops at t = 0.6) the wall does not flow and
    the curvature is only carried along the meridian: the semi-discrete system has slowly decaying
    oscillations there, h lambda up to 86 degrees from the negative real axis, beyond the 80 that
    the integrator's order 3 keeps stable at every step. Left to its error estimates the order
    choice held order 3 at the step where they neither grow nor decay (about 4.2e-4 from t = 1 on,
    700 steps from t = 1 to 1.3); now that order is left out there and the steps pass far beyond
    the edge of its stability."""
    from tipcli.core import integrator

    taken = []
    plain = integrator.BDF.step

    def step(solver):
        t0 = solver.t
        out = plain(solver)
        taken.append((solver.t, solver.t - t0, solver))
        return out

    monkeypatch.setattr(integrator.BDF, "step", step)
    built = build(load_scenario(SCENARIOS / "moving-ring.toml", ['numerics.scheme="spectral"', "stop.t_end=1.3"]))
    assert simulate(built).state.time == pytest.approx(1.3)
    late = [(t, h, solver) for t, h, solver in taken if t > 1.0]
    solver = late[0][2]
    lam = np.linalg.eigvals(solver.J)
    lam = lam[lam.real < 0.0]
    edge = min(h for h in np.geomspace(1e-5, 1.0, 500) if integrator.unstable_modes(3, h * lam))
    assert solver.stability_limited > 0
    assert max(h for _, h, _ in late) > 5.0 * edge, edge
    assert len(late) < 0.2 * 0.3 / edge, (len(late), edge)


def test_a_slow_convergence_note_on_moving_boundaries_reads_each_place_at_its_time():
    """The ring's outer edge is at x = 0.6 at the start and at rest at 0.9 from t = 0.6 on: a
    place found at the start is read against the boundaries where they were then, not where they
    are now (the note for a shape not resolved to the tolerance said "a global spectral basis ...
    use the paper scheme" at the end of moving-ring.toml, a run on moving elements)."""
    built = build(load_scenario(SCENARIOS / "moving-ring.toml", ['numerics.scheme="spectral"']))
    stepper = built.stepper
    stepper._worst_tail = 10.0 * stepper.tolerance  # a tail above the tolerance
    assert "paper scheme" not in stepper.notes()[0]
    assert any(p.t == 0.0 and abs(p.x - 0.6) < 1e-3 for p in stepper.places())
    stepper.eq.at(0.7)  # the boundaries where they are once the ring has stopped
    assert [round(b.x, 6) for b in stepper.current_breaks()] == [0.3, 0.9]
    (note,) = stepper.notes()
    assert "paper scheme" not in note and "on spectral elements with boundaries at x = 0.300, 0.900" in note, note


def test_operators_moved_to_new_bounds_are_those_built_there():
    """Elements that move affinely keep their reference operators, each scaled by its length:
    ``moved`` assembles at the new bounds exactly what building there from nothing gives, and
    leaves the operators it came from as they were."""
    sizes = element_sizes(61, [0.0, 0.3, 0.6, 1.0])
    ops = PiecewiseChebyshev([0.0, 0.3, 0.6, 1.0], sizes)
    before = {name: getattr(ops, name).copy() for name in ("x", "d_odd", "d_even", "int_even", "int_odd")}
    for bounds in ([0.0, 0.3, 0.71, 1.0], [0.0, 0.27, 0.83, 1.0]):
        moved, fresh = ops.moved(bounds), PiecewiseChebyshev(bounds, sizes)
        for name in ("x", "d_odd", "d_even", "int_even", "int_odd"):
            assert np.array_equal(getattr(moved, name), getattr(fresh, name)), name
        for parity in (ODD, EVEN):
            assert np.array_equal(moved.left[parity], fresh.left[parity])
            assert np.array_equal(moved.right[parity], fresh.right[parity])
        assert np.array_equal(patching(moved, [PATCHED, UPWIND])[1], patching(fresh, [PATCHED, UPWIND])[1])
        xq = np.linspace(0.0, 1.0, 41)
        odd, even = moved.interpolations(xq)
        assert np.array_equal(odd, fresh.interpolation(xq, ODD)) and np.array_equal(even, fresh.interpolation(xq, EVEN))
        x = moved.x  # and they are still exact on a smooth function at the new places
        assert np.max(np.abs(moved.int_even @ np.cos(3 * x) - np.sin(3 * x) / 3)) < 1e-14
    for name, value in before.items():
        assert np.array_equal(getattr(ops, name), value)


def _ring_edge_search():
    built = build(load_scenario(SCENARIOS / "moving-ring.toml", ['numerics.scheme="spectral"']))
    motion, _ = elements.moving_breaks(built.model, built.state.growth_length, 1.0)
    return motion, motion._fns[1], motion._flat_right[1], motion.s_n


def test_the_narrow_search_finds_the_robust_searchs_edge_with_fewer_evaluations():
    """From a prediction within its bracket the narrow search finds the double the robust search
    finds (the first flat one seen from inside), in one or two evaluations of the profile where
    the robust one needs six; outside its bracket it says so and the robust search takes over."""
    _, fn, right, s_n = _ring_edge_search()
    for t in (0.1, 0.37, 0.9):
        x_robust, calls_robust = elements._follow_edge(fn, min(0.6 + 0.5 * t, 0.9) + 1e-3, right, s_n, t)
        for miss in (0.0, 3e-15, -2e-14, 4e-12):
            x_near, calls = elements._edge_near(fn, x_robust + miss, elements.NEAR_REACH + 2 * abs(miss), right, s_n, t)
            assert x_near == x_robust and calls <= 2 < calls_robust
        assert abs(x_robust - min(0.6 + 0.5 * t, 0.9)) < 1e-15
        assert elements._edge_near(fn, x_robust + 1e-9, elements.NEAR_REACH, right, s_n, t)[0] is None


def test_an_edge_at_rest_is_found_at_the_same_double_and_has_no_velocity():
    """After the ring stops (t = 0.6) its edge is found at one and the same double at every time,
    whatever the prediction it is searched from, so its velocity is exactly zero (a velocity of
    round-off over the central difference's step, 5e-12, would make the frame's term noise)."""
    motion, _, _, _ = _ring_edge_search()
    places, speeds = set(), set()
    for t in np.concatenate((np.linspace(0.5, 0.62, 7), np.linspace(0.9, 0.6, 11), [0.75, 0.61])):
        x, v = motion.at(float(t))
        if t > 0.6 + elements.TRACK_STEP:
            places.add(float(x[1]))
            speeds.add(float(v[1]))
    assert len(places) == 1 and abs(places.pop() - 0.9) < 1e-15
    assert speeds == {0.0}
    assert motion.calls < 6 * 3 * 20  # fewer evaluations than the robust search's six per place


def test_a_boundary_that_stays_put_changes_its_kind_with_the_amplitudes():
    """beaded.toml: a narrow cos2 (its edge at x = 0.5) and one as wide as the zone take turns,
    with ramps of 0.1 at t = 0.6, 1.2, ...: the edge is upwind while the narrow profile is alone
    (nothing flows beyond it), patched while the wide one flows there too."""
    built = build(load_scenario(SCENARIOS / "beaded.toml", ['numerics.scheme="spectral"']))
    switching, unhandled = elements.switching_breaks(built.model, built.state.growth_length, 4.8)
    assert unhandled == []
    kinds = {t: [(round(b.x, 12), b.kind) for b in switching.breaks_at(t)] for t in (0.3, 0.65, 1.0, 1.25, 1.35)}
    assert kinds == {0.3: [(0.5, UPWIND)], 0.65: [(0.5, PATCHED)], 1.0: [(0.5, PATCHED)],
                     1.25: [(0.5, PATCHED)], 1.35: [(0.5, UPWIND)]}
    assert elements.moving_breaks(built.model, built.state.growth_length, 4.8)[0] is None  # it does not move


# --------------------------------------------------------------------------- kinks in a profile's slope

TENT = 0.5, 1.0, 0.6, 0.5  # tests/stability/cases/tent.toml: offset, scale, centre, half-width (plugins/tent.py)


def _tent(s, t, s_n):
    offset, scale, c, w = TENT
    x = s / s_n
    return offset + scale * (np.maximum(0.0, 1.0 - np.abs(x - c) / w) + np.maximum(0.0, 1.0 - np.abs(x + c) / w))


def test_a_kink_in_a_profile_is_located_to_round_off():
    """From the guess of nonsmooth.profile_breaks (within a few samples of 4001) to round-off: a
    tent's corners, a kink between two curved pieces; a jump of the value is not a kink."""
    for guess, at in ((0.0995, 0.1), (0.1004, 0.1), (0.5997, 0.6), (0.6003, 0.6)):
        assert abs(elements.locate_kink(_tent, guess, 1.57) - at) < 1e-14
    a = 0.3141592653589793

    def curved(s, t, s_n):
        return np.where(s < a, np.cos(3 * s), np.cos(3 * a) + 0.7 * (s - a) + np.sin(s) - np.sin(a))

    assert abs(elements.locate_kink(curved, 0.3143, 1.0) - a) < 1e-14
    assert elements.locate_kink(lambda s, t, s_n: np.where(s < a, 0.0, 1.0) + s, a, 1.0) is None
    assert elements.locate_kink(lambda s, t, s_n: np.cos(3 * s), a, 1.0) is None


def test_the_tent_gets_a_kinked_boundary_at_each_corner():
    built = build(load_scenario(CASES / "tent.toml", ['numerics.scheme="spectral"']))
    found = built.stepper.breaks
    assert [b.kind for b in found] == [KINKED, KINKED]
    assert [b.x for b in found] == pytest.approx([0.1, 0.6], abs=1e-14)
    assert built.stepper.collocation == elements.default_points(41, 3)


FLOW_COUPLING_TENT = ['wall.extensibility={profile="gaussian",scale=1.0,width=0.7}',
                      'wall.flow_coupling={profile="tent",scale=0.3,center=0.6,width=0.5,offset=0.2}']


YIELD_STRESS_TENT = ['wall.extensibility={profile="gaussian",scale=1.0,width=0.7}',
                     'wall.yield_stress={profile="tent",scale=0.2,center=0.6,width=0.5,offset=0.1}']


@pytest.mark.parametrize("sets", [[], FLOW_COUPLING_TENT, YIELD_STRESS_TENT],
                         ids=["extensibility", "flow coupling", "yield stress"])
def test_a_kinked_boundary_keeps_the_slope_of_the_normal_velocity_continuous(sets):
    """Across a kink of a property's slope d phi/dt = kappa_s W - dV_n/ds stays continuous, so
    dV_n/ds does, and kappa_s' jumps (the flux continuity of the curvature's diffusion). On the
    start of the tent (of the extensibility, the flow coupling, the yield stress) dV_n/ds from the two elements agrees
    at each kinked boundary to a hundredth of what a patched boundary there (kappa_s' continuous)
    leaves, and the boundary's slope meets its own jump condition to round-off."""
    built = build(load_scenario(CASES / "tent.toml", ['numerics.scheme="spectral"', *sets]))
    st = built.stepper
    patched = ElementShapeEquations(built.model, st.eq.n, [Break(b.x, PATCHED, b.what) for b in st.breaks],
                                    growth_length=st.state.growth_length)
    gaps = []
    for eq in (st.eq, patched):
        y = eq.pack(st._phi, float(st.state.z[0]), slope=st._q)
        phi, q, z, s_n = eq.unpack_slope(y, False, st.state.growth_length, 0.0)
        kin = eq.kinematics(phi, s_n, 0.0, z_tip=z, slope=q, end=False)
        ib = eq.ops.boundary_nodes
        gaps.append(np.abs((eq.ops.right[EVEN][ib] - eq.ops.left[EVEN][ib]) @ kin.v_n)[:, 0])
        if eq is st.eq:
            jump = ((eq.ops.right[EVEN][ib] - eq.ops.left[EVEN][ib]) @ q)[:, 0]
            scale = np.abs(eq.ops.left[EVEN][ib]).sum(axis=1).max() * np.max(np.abs(q))  # the rows' round-off
            assert np.max(np.abs(jump - eq._kink_jumps(q, phi, s_n, 0.0)[:, 0])) < 1e-12 * scale
            assert np.min(np.abs(jump)) > 1e-2
    assert np.all(gaps[0] < 1e-2 * gaps[1]), gaps


@pytest.mark.parametrize("sets", [[], FLOW_COUPLING_TENT], ids=["extensibility", "flow coupling"])
def test_auto_keeps_the_spectral_scheme_at_kinks_and_says_why(sets):
    built = build(load_scenario(CASES / "tent.toml", sets))
    sc = built.scenario
    assert sc.numerics.scheme == "spectral" and [b.kind for b in built.stepper.breaks] == [KINKED, KINKED]
    why = sc.numerics.scheme_reason
    assert why.startswith("auto: the spectral scheme, on spectral elements whose boundaries sit where the solution "
                          "is not smooth")
    assert "profile kink of the " in why and "kinked, kink in the slope of the " in why
    assert "the paper scheme at about first order at a kink" in why  # measured: docs/stability.md


def test_a_kink_where_the_wall_stops_flowing_is_left_to_the_global_basis():
    """A tent without its offset ends inside the zone with a corner: the wall stops flowing there,
    which a kinked boundary does not take (auto runs the paper scheme)."""
    built = build(load_scenario(CASES / "tent.toml", ["wall.extensibility.offset=0.0", "wall.extensibility.center=0.4",
                                                      "wall.extensibility.width=0.3"]))
    breaks, unhandled = elements.element_breaks(built.model, built.state.growth_length)
    assert breaks == [] and unhandled
    assert built.scenario.numerics.scheme == "paper"


# --------------------------------------------------------------------------- a jump boundary (two nodes at one place)


def test_split_operators_are_exact_on_smooth_functions_and_integrate_a_jump():
    """Two nodes at a jump boundary, one per element: the operators are as exact as the shared
    ones on smooth functions, and the integral of a step is continuous (phi of a jumping q)."""
    bounds = [0.0, 0.25, 0.35, 1.0]
    base = PiecewiseChebyshev(bounds, element_sizes(41, bounds))
    ops = SplitChebyshev(base, [True, False])
    x = ops.x
    b = ops.boundary_nodes[0]
    assert ops.n == base.n + 1 and x[b] == x[b + 1] == 0.25
    even, odd = np.cos(3 * x), np.sin(2 * x)
    for rows in (ops.d_even, ops.left[EVEN], ops.right[EVEN]):
        assert np.max(np.abs(rows @ even + 3 * np.sin(3 * x))) < 1e-11
    assert np.max(np.abs(ops.d_odd @ odd - 2 * np.cos(2 * x))) < 1e-11
    assert np.max(np.abs(ops.int_even @ even - np.sin(3 * x) / 3)) < 1e-14
    xq = np.linspace(0.0, 1.0, 57)
    assert np.max(np.abs(ops.interpolate(even, xq, EVEN) - np.cos(3 * xq))) < 1e-14
    step = np.where(np.arange(ops.n) <= b, 1.0, 2.0)  # 1 up to the jump's left node, 2 from its right one
    assert np.max(np.abs(ops.int_even @ step - np.where(x <= 0.25, x, 0.25 + 2.0 * (x - 0.25)))) < 1e-14
    assert np.max(np.abs(ops.d_even @ step)) < 1e-10
    unsplit = SplitChebyshev(base, [False, False])
    assert np.allclose(unsplit.int_even, base.int_even, atol=1e-15) and np.allclose(unsplit.d_odd, base.d_odd)


def test_a_rigid_cap_keeps_its_shape_beside_a_jump_boundary():
    """A ring around a rigid cap (the narrow ring without its offset: no extensibility on x < 0.25)
    on a jump boundary at the cap's edge: on the cap d phi/dt = 0 (it translates), so its slopes
    stay what they were while the flank's, beside it at the same place, change (kappa_s jumps).
    Not chosen by default: on the flank side this does not converge yet (docs/model.md section 14)."""
    built = build(load_scenario(CASES / "narrow-ring.toml", ["wall.extensibility.offset=0.0", "stop.t_end=0.02"]))
    sc = built.scenario
    state = CellState.from_outline(initial_outline(sc))
    breaks = [Break(0.25, JUMP, "extensibility"), Break(0.35, UPWIND, "extensibility")]
    built.stepper = SpectralStepper(built.model, state, points=41, tolerance=1e-8, initial=initial_outline(sc, 1001),
                                    breaks=breaks)
    built.state = state
    stepper = built.stepper
    b = stepper.eq.ops.boundary_nodes[0]
    start = stepper._q.copy()
    assert simulate(built).status == "completed"
    assert np.max(np.abs(stepper._q[:b + 1] - start[:b + 1])) < 1e-8
    assert abs(stepper._q[b + 1] - start[b + 1]) > 0.1 * abs(start[b + 1])


def test_a_kinked_boundary_reads_the_turgor_of_its_states_time():
    """Above a yield stress the jump of kappa_s' at a kink depends on the turgor. With an
    oscillating turgor the state reached at the end time (by the solver's interpolant, between
    its steps) meets the jump condition at that time's turgor, not at another time's."""
    sets = ['numerics.scheme="spectral"', "wall.yield_stress = 0.2",
            "cell.turgor = { value = 1.0, factor = { period = 0.013, amplitude = 0.5 } }"]
    built = build(load_scenario(CASES / "tent.toml", sets))
    st = built.stepper
    assert [b.kind for b in st.breaks] == [KINKED, KINKED]
    simulate(built)
    t_end = st.state.time
    assert t_end == pytest.approx(0.02)
    eq = st.eq
    q, phi = st._q[:, None], st._phi[:, None]
    s_n = np.full(1, st.state.growth_length)
    ib = eq.ops.boundary_nodes
    jump = ((eq.ops.right[EVEN][ib] - eq.ops.left[EVEN][ib]) @ q)[:, 0]
    scale = np.abs(eq.ops.left[EVEN][ib]).sum(axis=1).max() * np.max(np.abs(q))
    assert np.max(np.abs(jump - eq._kink_jumps(q, phi, s_n, t_end)[:, 0])) < 1e-12 * scale
    other = eq._kink_jumps(q, phi, s_n, t_end + 0.004)[:, 0]  # where the turgor is another
    assert np.max(np.abs(jump - other)) > 1e3 * 1e-12 * scale
