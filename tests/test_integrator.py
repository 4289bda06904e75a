"""tipcli's own numerical building blocks against known answers and against SciPy's versions:
the not-a-knot cubic spline (tipcli/core/interpolation.py) and the variable-order BDF
integrator (tipcli/core/integrator.py)."""
import numpy as np
import pytest
from scipy.integrate import BDF as ScipyBDF
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline as ScipySpline

from tipcli.core.integrator import BDF, INVERSE_MAX, NonFiniteJacobian, unstable_modes
from tipcli.core.interpolation import CubicSpline


# --------------------------------------------------------------------------- the spline


@pytest.mark.parametrize("knots", [2, 3, 4, 5, 12, 400, 1001, 16001])
def test_the_spline_is_scipys_not_a_knot_spline(knots):
    """Whichever way its slopes are found: recurrences (below ``CYCLIC_REDUCTION`` knots),
    cyclic reduction (from it), or SciPy's banded solver."""
    rng = np.random.default_rng(knots)
    x = np.sort(rng.uniform(-2.0, 3.0, knots))
    if np.min(np.diff(x)) < 1e-9:  # knots too close for a fair comparison of round-off
        x = np.linspace(-2.0, 3.0, knots) + rng.uniform(0.0, 0.4, knots) * 5.0 / knots
    y = rng.normal(size=(knots, 2))
    at = np.linspace(-2.5, 3.5, 301)  # extrapolation included
    theirs = ScipySpline(x, y)
    for ours in (CubicSpline(x, y), CubicSpline(x, y, banded=True)):
        for nu in range(4):
            scale = max(1.0, float(np.max(np.abs(theirs(at, nu)))))
            assert np.max(np.abs(ours(at, nu) - theirs(at, nu))) < 1e-11 * scale, nu


@pytest.mark.parametrize("knots", [4, 5, 6, 7, 8, 9, 33])
def test_cyclic_reduction_solves_the_spline_system_of_any_size(knots, monkeypatch):
    """Cyclic reduction on the small systems too (odd and even sizes at every level), against
    the recurrences: both solve the same system."""
    import tipcli.core.interpolation as interpolation

    rng = np.random.default_rng(knots)
    x = np.cumsum(rng.uniform(0.05, 1.0, knots))
    y = rng.normal(size=(knots, 3))
    recurrences = CubicSpline(x, y)(x, 1)
    monkeypatch.setattr(interpolation, "CYCLIC_REDUCTION", 3)
    reduced = CubicSpline(x, y)(x, 1)
    assert np.max(np.abs(reduced - recurrences)) < 1e-12 * np.max(np.abs(recurrences))
    assert np.max(np.abs(reduced - ScipySpline(x, y)(x, 1))) < 1e-12 * np.max(np.abs(recurrences))


def test_the_spline_reproduces_a_cubic_and_keeps_the_shape_of_its_input():
    x = np.array([0.0, 0.3, 0.35, 1.0, 1.7, 2.0])
    cubic = lambda u: 1.0 - 2.0 * u + 0.5 * u**2 + 0.25 * u**3  # noqa: E731
    spline = CubicSpline(x, cubic(x))
    u = np.linspace(-0.5, 2.5, 50)
    assert np.allclose(spline(u), cubic(u), atol=1e-12)
    assert np.allclose(spline(u, 1), -2.0 + u + 0.75 * u**2, atol=1e-11)
    assert np.allclose(spline(u, 3), 1.5, atol=1e-9)
    assert spline(0.5).shape == ()
    assert CubicSpline(x, np.column_stack((x, x)))(u[:7]).shape == (7, 2)


def test_a_spline_of_bad_knots_is_refused():
    with pytest.raises(ValueError, match="increase"):
        CubicSpline([0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="knots"):
        CubicSpline([0.0], [1.0])
    with pytest.raises(ValueError, match="derivative"):
        CubicSpline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])(0.5, 4)


# --------------------------------------------------------------------------- the integrator


def integrate(solver):
    steps = 0
    while solver.status == "running":
        message = solver.step()
        steps += 1
        assert solver.status != "failed", message
    return steps


def heat_equation(n=30):
    """du/dt = A u, A the second difference on n interior points (stiff: |lambda| up to 4 n^2)."""
    x = np.linspace(0.0, 1.0, n + 2)[1:-1]
    dx = x[1] - x[0]
    a = (np.diag(-2.0 * np.ones(n)) + np.diag(np.ones(n - 1), 1) + np.diag(np.ones(n - 1), -1)) / dx**2
    w, v = np.linalg.eigh(a)
    u0 = np.sin(np.pi * x) + 0.3 * np.sin(5 * np.pi * x)
    return a, u0, lambda t: v @ (np.exp(w * t) * (v.T @ u0))


@pytest.mark.parametrize("tol, n", [(1e-4, 30), (1e-7, 30), (1e-10, 30), (1e-7, INVERSE_MAX + 20)])
def test_a_stiff_linear_system_is_integrated_to_its_tolerance(tol, n):
    """Also above INVERSE_MAX unknowns, where the iteration matrix is LU-factorised."""
    a, u0, exact = heat_equation(n)
    solver = BDF(lambda t, u: a @ u, 0.0, u0, 0.3, rtol=tol, atol=tol)
    worst = 0.0
    while solver.status == "running":
        t0 = solver.t
        solver.step()
        times = np.linspace(t0, solver.t, 5)
        dense = solver.dense_output()(times)
        worst = max(worst, float(np.max(np.abs(dense - np.column_stack([exact(t) for t in times])))))
    assert solver.t == 0.3 and solver.status == "finished"
    final = float(np.max(np.abs(solver.y - exact(0.3))))
    assert final < 30 * tol and worst < 100 * tol, (final, worst)
    assert solver.njev <= 3  # a linear problem keeps its first Jacobian
    assert solver.dense_output()(0.3).shape == u0.shape


def robertson(t, y):
    """Robertson's chemical kinetics (vectorised): the classic stiff test."""
    a, b, c = y
    return np.array([-0.04 * a + 1e4 * b * c, 0.04 * a - 1e4 * b * c - 3e7 * b * b, 3e7 * b * b])


@pytest.mark.parametrize("tol", [1e-5, 1e-8])
def test_robertson_matches_the_reference_and_costs_what_scipys_bdf_does(tol):
    """The same method as scipy.integrate.BDF: the same accuracy, about the same steps."""
    reference = solve_ivp(robertson, (0.0, 40.0), [1.0, 0.0, 0.0], method="Radau", rtol=1e-12, atol=1e-16).y[:, -1]
    ours = BDF(robertson, 0.0, [1.0, 0.0, 0.0], 40.0, rtol=tol, atol=tol * 1e-4)
    theirs = ScipyBDF(robertson, 0.0, [1.0, 0.0, 0.0], 40.0, rtol=tol, atol=tol * 1e-4, vectorized=True)
    n_ours, n_theirs = integrate(ours), integrate(theirs)
    err_ours = np.max(np.abs(ours.y - reference) / np.abs(reference))
    err_theirs = np.max(np.abs(theirs.y - reference) / np.abs(reference))
    assert err_ours < 10 * tol * 1e2 and err_ours < 3 * err_theirs + tol
    assert 0.7 * n_theirs <= n_ours <= 1.3 * n_theirs
    assert ours.nfev <= 1.3 * theirs.nfev


def test_a_right_hand_side_that_turns_non_finite_fails_the_step_cleanly():
    def blows_up(t, y):
        return np.where(t < 0.5, -y, np.nan)

    solver = BDF(blows_up, 0.0, [1.0, 2.0], 2.0, rtol=1e-6, atol=1e-8)
    while solver.status == "running":
        message = solver.step()
    assert solver.status == "failed" and "step size" in message
    assert solver.t < 0.5
    with pytest.raises(RuntimeError):
        solver.step()


def test_a_non_finite_jacobian_is_its_own_error():
    with pytest.raises(NonFiniteJacobian):
        BDF(lambda t, y: np.where(y > 1.0 + 1e-9, np.inf, y), 0.0, [1.0], 1.0, rtol=1e-6, atol=1e-6)
    assert isinstance(NonFiniteJacobian("x"), ValueError)


def test_the_step_never_passes_the_bound_nor_the_largest_step():
    solver = BDF(lambda t, y: -y, 0.0, [1.0], 1.0, rtol=1e-6, atol=1e-9, max_step=0.01)
    last = 0.0
    while solver.status == "running":
        solver.step()
        assert solver.t - last <= 0.01 * (1 + 1e-12)
        last = solver.t
    assert solver.t == 1.0 and abs(solver.y[0] - np.exp(-1.0)) < 1e-5


def test_the_spectral_scheme_follows_the_same_transient_with_scipys_bdf():
    """The scheme's own integrator against SciPy's on the scheme's method of lines (Fig. 7's
    cell from a hemisphere to t = 1 at tolerance 1e-8): the same states to the tolerance."""
    from tipcli.core.model import GrowthModel, constant
    from tipcli.core.shapes import hemisphere_tip
    from tipcli.core.spectral import SpectralStepper
    from tipcli.core.stepper import CellState

    model = GrowthModel(extensibility=lambda s, t, s_n: np.cos(0.5 * np.pi * np.asarray(s) / s_n) ** 2,
                        flow_coupling=constant(0.5), turgor=lambda t: 1.0, thickness=0.05)
    state = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 17))
    stepper = SpectralStepper(model, state, points=17, tolerance=1e-8)
    eq = stepper.eq
    y0 = stepper._vector()

    def fun(t, y):
        return eq.rhs(t, y, False, stepper._s_n)

    finals = []
    for cls, extra in ((BDF, {}), (ScipyBDF, {"vectorized": True})):
        solver = cls(fun, 0.0, y0, 1.0, rtol=1e-8, atol=1e-8, **extra)
        integrate(solver)
        finals.append(solver.y)
    assert np.max(np.abs(finals[0] - finals[1])) < 1e-6
    assert np.max(np.abs(finals[0] - y0)) > 1e-2  # the shape changed meanwhile


def test_a_property_of_the_right_shape_is_used_as_it_is_and_a_number_is_broadcast():
    """``model.shaped``: a property array that has the grid's shape is passed on as it is (no
    view, no copy), a single number becomes a read-only array of the grid's shape, and integers
    become floats."""
    from tipcli.core.model import shaped

    a = np.linspace(0.0, 1.0, 5)
    assert shaped(a, (5,)) is a
    b = shaped(2.0, (5,))
    assert b.shape == (5,) and not b.flags.writeable and np.all(b == 2.0)
    c = shaped([1, 2, 3], (3,))
    assert c.dtype == float and c.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError):
        shaped(np.ones(4), (5,))


def weakly_damped_oscillation(mu=50.0, omega=1500.0):
    """A slow forced mode driving a fast oscillation that decays slowly (eigenvalues -mu +- i omega,
    88 degrees from the negative real axis, where orders 3 to 5 are not stable at every step)."""
    a = np.array([[-1.0, 0.0, 0.0], [1.0, -mu, omega], [0.0, -omega, -mu]])

    def f(t, y):
        forcing = np.array([np.cos(t), 0.0, 0.0])
        return a @ y + (forcing[:, None] if np.ndim(y) == 2 else forcing)

    return a, f


@pytest.mark.slow  # about 12 s: the default suite stays under 10 minutes
def test_an_order_is_not_kept_at_the_edge_of_its_stability():
    """The error control alone would hold order 3 at the largest step at which it keeps the
    oscillation stable (about 40,000 steps to t = 20); the order choice leaves out an order whose
    new step would amplify a mode of the Jacobian, so the run takes the A-stable order 2 and then
    steps far beyond the oscillation's period."""
    a, f = weakly_damped_oscillation()
    t_end = 5.0
    solver = BDF(f, 0.0, np.array([1.0, 0.0, 0.0]), t_end, rtol=1e-6, atol=1e-6)
    lam = np.linalg.eigvals(a)
    edge = min(h for h in np.geomspace(1e-5, 1e-2, 400) if unstable_modes(3, h * lam[lam.real < 0]))
    steps = integrate(solver)
    assert solver.status == "finished" and solver.stability_limited > 0
    assert steps < 0.1 * t_end / edge, (steps, t_end / edge)
    exact = solve_ivp(f, (0.0, t_end), [1.0, 0.0, 0.0], method="Radau", rtol=1e-11, atol=1e-13).y[:, -1]
    assert np.max(np.abs(solver.y - exact)) < 1e-4


def test_a_large_system_held_at_the_edge_takes_its_spectrum_and_leaves_the_order_out():
    """The same oscillation among INVERSE_MAX more unknowns that decay on their own: above
    INVERSE_MAX the eigenvalues are taken only once the controller looks held at an edge
    (STUCK_CHOICES choices), and then the run steps beyond the oscillation's period as the small
    system does: 512 steps to t = 2, where without the spectrum it took 4,228."""
    a, f3 = weakly_damped_oscillation()
    rates = np.linspace(1.0, 10.0, INVERSE_MAX)

    def f(t, y):
        head = f3(t, y[:3])
        return np.concatenate((head, -(rates[:, None] if np.ndim(y) == 2 else rates) * y[3:]))

    t_end = 2.0
    y0 = np.concatenate(([1.0, 0.0, 0.0], np.ones(INVERSE_MAX)))
    solver = BDF(f, 0.0, y0, t_end, rtol=1e-6, atol=1e-6)
    lam = np.linalg.eigvals(a)
    edge = min(h for h in np.geomspace(1e-5, 1e-2, 400) if unstable_modes(3, h * lam[lam.real < 0]))
    steps = integrate(solver)
    assert len(y0) > INVERSE_MAX and solver.status == "finished"
    assert solver.spectra_when_held > 0 and solver.stability_limited > 0
    assert steps < 0.2 * t_end / edge, (steps, t_end / edge)
    exact = solve_ivp(f3, (0.0, t_end), [1.0, 0.0, 0.0], method="Radau", rtol=1e-11, atol=1e-13).y[:, -1]
    assert np.max(np.abs(solver.y[:3] - exact)) < 1e-4
    assert np.max(np.abs(solver.y[3:] - np.exp(-rates * t_end))) < 1e-4


def test_the_stability_sectors_of_the_orders_are_the_ndfs():
    """Orders 1 and 2 are A-stable; orders 3, 4 and 5 amplify modes just beyond 80, 66 and 52 degrees
    from the negative real axis (Shampine and Reichelt 1997, Table 1: 80, 66, 51) and no mode inside."""
    radii = np.geomspace(1e-2, 1e3, 300)
    for order, alpha in [(1, 90.0), (2, 90.0), (3, 80.4), (4, 66.2), (5, 51.8)]:
        inside = np.radians(alpha - 1.0)
        assert not unstable_modes(order, -radii * np.exp(1j * inside))
        assert not unstable_modes(order, -radii * np.exp(-1j * inside))
        if alpha < 90.0:
            assert unstable_modes(order, -radii * np.exp(1j * np.radians(alpha + 1.0)))
        assert not unstable_modes(order, np.array([-1e-12 + 0j]))
