import numpy as np
import pytest

from tipcli.core.constitutive import TransverseWall
from tipcli.core.equilibrium import membrane_stresses
from tipcli.core.geometry import geometry
from tipcli.core.kinematics import velocities
from tipcli.core.steady import (SteadyStateError, cumulative_quartic, steady_extensibility, steady_shape,
                               steady_yield_stress)

S_N = 0.5 * np.pi


def nu_sin2(s):
    return 0.5 * np.sin(0.5 * np.pi * s / S_N) ** 2


def nu_quadratic(s):
    return 0.5 * (s / S_N) ** 2


@pytest.mark.parametrize("nu", [nu_sin2, nu_quadratic])
def test_steady_shape_satisfies_the_normal_growth_condition(nu):
    shape = steady_shape(nu, S_N, points=2001)
    assert shape.phi[-1] == pytest.approx(0.5 * np.pi, abs=1e-10)
    assert np.allclose(shape.kappa_s, (1 - 2 * shape.flow_coupling) * shape.kappa_theta, atol=1e-9)
    # Checked independently with the meridian geometry of the (r, z) points.
    g = geometry(shape.r, shape.z)
    inner = slice(1, -1)
    assert np.allclose(g.kappa_s[inner], (1 - 2 * nu(g.s[inner])) * g.kappa_theta[inner], atol=1e-4)
    assert g.s[-1] == pytest.approx(S_N, rel=1e-6)


def test_steady_shape_with_the_trapezoid_rule_converges_at_second_order():
    ref = steady_shape(nu_sin2, S_N, points=8001)
    errs = []
    for n in (201, 401, 801):
        shape = steady_shape(nu_sin2, S_N, points=n, quadrature="trapezoid")
        errs.append(np.max(np.abs(shape.kappa_s - ref.curvature_at(shape.s))) / ref.kappa_s[0])
    assert errs[-1] < 1e-5
    assert 1.7 < np.log2(errs[0] / errs[1]) < 2.3
    assert 1.8 < np.log2(errs[1] / errs[2]) < 2.3


def test_cumulative_quartic_is_exact_for_cubics_and_fourth_order():
    x = np.linspace(0.0, 2.0, 11)
    cubic = 1.0 - 2.0 * x + 0.5 * x ** 2 + 3.0 * x ** 3
    exact = x - x ** 2 + x ** 3 / 6.0 + 0.75 * x ** 4
    assert np.allclose(cumulative_quartic(cubic, x), exact, rtol=0, atol=1e-13)
    errs = []
    for n in (41, 81, 161):
        x = np.linspace(0.0, 2.0, n)
        errs.append(np.max(np.abs(cumulative_quartic(np.cos(3 * x), x) - np.sin(3 * x) / 3.0)))
    assert 3.8 < np.log2(errs[0] / errs[1]) < 4.3 and 3.8 < np.log2(errs[1] / errs[2]) < 4.3


@pytest.mark.parametrize("nu", [nu_sin2, nu_quadratic])
def test_steady_shape_is_a_reference_accurate_to_1e_11(nu):
    """The default quadrature makes the analytic shape at the reference's 4001 points accurate to
    1e-11 relative in kappa_s (against 8001 points), so that a work-precision study can show the
    spectral scheme down to its own floor; its error falls at fourth order."""
    s = np.linspace(0.0, S_N, 301)
    fine = steady_shape(nu, S_N, points=8001).curvature_at(s)
    err = {n: np.sqrt(np.mean((steady_shape(nu, S_N, points=n).curvature_at(s) - fine) ** 2)) / fine[0]
           for n in (1001, 2001, 4001)}
    assert err[4001] < 1e-11
    assert np.log2(err[1001] / err[2001]) > 3.5


def test_isotropic_flank_needs_nu_half_at_the_end():
    with pytest.raises(SteadyStateError, match="1/2 at the end"):
        steady_shape(lambda s: 0.4 * (s / S_N) ** 2, S_N)
    with pytest.raises(SteadyStateError, match="0 at the pole"):
        steady_shape(lambda s: 0.1 + 0.4 * (s / S_N) ** 2, S_N)


def test_implied_extensibility_makes_the_shape_translate():
    P, delta, U = 0.3, 0.1, 2.5
    shape = steady_shape(nu_sin2, S_N, points=4001)
    sigma_y = steady_yield_stress(shape, P, delta, 0.5)
    phi_ext = steady_extensibility(shape, U, P, delta, sigma_y)
    assert phi_ext[-1] == 0.0 and np.all(phi_ext >= 0)
    g = geometry(shape.r, shape.z)
    ss, st = membrane_stresses(shape.kappa_s, shape.kappa_theta, P, delta)
    rates = TransverseWall(shape.flow_coupling).strain_rates(ss, st, phi_ext, sigma_y)
    v = velocities(g, rates.s, rates.theta)
    # Translation at speed U: V_n = U cos(phi), V_s = 0.
    assert np.allclose(v.normal, U * np.cos(shape.phi), atol=2e-3 * U)
    assert np.max(np.abs(v.tangential)) < 2e-3 * U
    sigma_e = TransverseWall(shape.flow_coupling).effective_stress(ss, st)
    assert sigma_y == pytest.approx(0.5 * sigma_e.min())


def test_extensibility_needs_stress_above_yield():
    shape = steady_shape(nu_sin2, S_N, points=401)
    with pytest.raises(SteadyStateError, match="yield"):
        steady_extensibility(shape, 1.0, 1.0, 0.5, yield_stress=1e6)


def test_the_reference_splines_are_made_once_and_interpolate_as_a_fresh_one():
    """A run compares itself with its reference at every step: the splines of the steady shape
    are made once, and interpolate exactly as splines made afresh (also after pickling, as a
    sweep's worker receives them)."""
    import pickle

    from tipcli.core.geometry import even_spline, mirrored_spline

    shape = steady_shape(nu_sin2, S_N, points=401)
    s = np.linspace(0.0, shape.growth_length, 37)
    kappa = shape.curvature_at(s)
    r, z = shape.outline_at(s)
    assert shape._curvature_spline is shape._curvature_spline and shape._outline_spline is shape._outline_spline
    np.testing.assert_array_equal(kappa, even_spline(shape.s, shape.kappa_s)(s))
    fresh = mirrored_spline(shape.s, shape.r, shape.z)(s)
    np.testing.assert_array_equal(r, fresh[:, 0])
    np.testing.assert_array_equal(z, fresh[:, 1])
    again = pickle.loads(pickle.dumps(shape))
    np.testing.assert_array_equal(again.curvature_at(s), kappa)
    np.testing.assert_array_equal(again.outline_at(s)[1], z)
