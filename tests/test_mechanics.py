import numpy as np
import pytest

from helpers import ellipse_points
from tipcli.core.constitutive import (HillWall, TransverseWall, flow_coupling_from_anisotropy,
                                      strain_rate_anisotropy, transverse_anisotropy, yield_curvatures)
from tipcli.core.equilibrium import membrane_stresses, stress_anisotropy
from tipcli.core.geometry import geometry
from tipcli.core.kinematics import strain_rates_from_velocities, velocities

rng = np.random.default_rng(2006)


def test_sphere_stresses():
    P, delta, R = 0.3, 0.2, 5.0
    ss, st = membrane_stresses(np.full(5, 1 / R), np.full(5, 1 / R), P, delta)
    assert np.allclose(ss, P * R / (2 * delta))
    assert np.allclose(st, P * R / (2 * delta))
    assert np.allclose(stress_anisotropy(ss, st), 0.0)


def test_cylinder_stresses():
    P, delta, R = 0.3, 0.2, 5.0
    ss, st = membrane_stresses(np.zeros(5), np.full(5, 1 / R), P, delta)
    assert np.allclose(st, 2 * ss)
    assert np.allclose(st, P * R / delta)
    assert np.allclose(stress_anisotropy(ss, st), 1 / 3)


def _random_stresses(n=200):
    sigma_s = rng.uniform(0.5, 10.0, n)
    sigma_theta = rng.uniform(0.5, 10.0, n)
    return sigma_s, sigma_theta


@pytest.mark.parametrize("nu", [0.0, 0.2, 0.5, 0.8])
def test_transverse_rates_conserve_volume_and_have_bingham_magnitude(nu):
    ss, st = _random_stresses()
    wall = TransverseWall(nu)
    phi_ext, sigma_y = 0.7, 1.0
    rates = wall.strain_rates(ss, st, phi_ext, sigma_y)
    sigma_e = np.sqrt(ss**2 + st**2 - 2 * nu * ss * st)
    assert np.allclose(rates.effective_stress, sigma_e)
    assert np.allclose(rates.s + rates.theta + rates.n, 0.0, atol=1e-12)
    expected = phi_ext * np.maximum(sigma_e - sigma_y, 0.0)
    assert np.allclose(rates.magnitude(), expected)


def test_no_flow_below_yield():
    ss, st = _random_stresses()
    wall = TransverseWall(0.3)
    sigma_e = wall.effective_stress(ss, st)
    rates = wall.strain_rates(ss, st, 1.0, sigma_e * 1.0001)
    assert np.all(rates.s == 0) and np.all(rates.theta == 0) and np.all(rates.n == 0)
    rates = wall.strain_rates(ss, st, 1.0, sigma_e * 0.9)
    assert np.all(rates.magnitude() > 0)


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.5, 0.7])
def test_strain_anisotropy_identity(nu):
    ss, st = _random_stresses()
    rates = TransverseWall(nu).strain_rates(ss, st, 1.0, 0.0)
    A = strain_rate_anisotropy(rates.s, rates.theta)
    S = stress_anisotropy(ss, st)
    assert np.allclose(A, transverse_anisotropy(S, nu))
    assert np.allclose(A, S * (1 + nu) / (1 - nu))
    nz = np.abs(S) > 1e-3
    assert np.allclose(flow_coupling_from_anisotropy(A[nz], S[nz]), nu)


def test_isotropic_wall_lies_on_A_equals_3S():
    ss, st = _random_stresses()
    rates = TransverseWall(0.5).strain_rates(ss, st, 1.0, 0.0)
    assert np.allclose(strain_rate_anisotropy(rates.s, rates.theta), 3 * stress_anisotropy(ss, st))


def test_hill_reduces_to_transverse_wall():
    ss, st = _random_stresses()
    for nu in (0.0, 0.3, 0.5):
        hill = HillWall(F=1 - nu, G=1 - nu, H=nu)
        tr = TransverseWall(nu)
        a = hill.strain_rates(ss, st, 0.4, 2.0)
        b = tr.strain_rates(ss, st, 0.4, 2.0)
        for x, y in ((a.s, b.s), (a.theta, b.theta), (a.n, b.n), (a.effective_stress, b.effective_stress)):
            assert np.allclose(x, y)
        assert np.allclose(tr.as_hill().effective_stress(ss, st), tr.effective_stress(ss, st))


def test_hill_general_wall_rates_and_anisotropy():
    ss, st = _random_stresses()
    F, G, H = 0.8, 0.3, 0.4
    rates = HillWall(F, G, H).strain_rates(ss, st, 1.0, 0.5)
    assert np.allclose(rates.s + rates.theta + rates.n, 0.0, atol=1e-12)
    sigma_e = np.sqrt(F * st**2 + G * ss**2 + H * (ss - st) ** 2)
    assert np.allclose(rates.magnitude(), np.maximum(sigma_e - 0.5, 0))
    A = strain_rate_anisotropy(rates.s, rates.theta)
    expected = ((F + 2 * H) * st - (G + 2 * H) * ss) / (F * st + G * ss)
    assert np.allclose(A, expected)
    # A differs from zero where the stress is isotropic.
    r0 = HillWall(F, G, H).strain_rates(np.ones(1), np.ones(1), 1.0, 0.0)
    assert abs(strain_rate_anisotropy(r0.s, r0.theta)[0]) > 0.1


def test_hill_from_yield_stresses():
    hill = HillWall.from_yield_stresses(2.0, 2.0, 2.0)
    assert np.allclose([hill.F, hill.G, hill.H], 0.5)
    hill = HillWall.from_yield_stresses(1.0, 2.0, 1.5)
    assert hill.G + hill.H == pytest.approx(1.0)
    assert hill.F + hill.H == pytest.approx(0.25)
    assert hill.F + hill.G == pytest.approx(1 / 1.5**2)


def test_velocities_reproduce_the_strain_rates():
    # Any strain-rate field: the velocities must give back eps_s and eps_theta through Eqs. 6-7.
    errs = []
    for n in (81, 161):
        r, z, _, _ = ellipse_points(1.0, 1.6, 0.5 * np.pi, n)
        g = geometry(r, z)
        s = g.s / g.s[-1]
        eps_theta = np.cos(0.5 * np.pi * s) ** 2 + 0.1
        eps_s = eps_theta * (1 - 0.8 * s**2)
        v = velocities(g, eps_s, eps_theta)
        assert v.tangential[-1] == 0.0
        assert abs(v.tangential[0]) < 1e-14
        es, et = strain_rates_from_velocities(g, v.tangential, v.normal)
        errs.append(max(np.max(np.abs(es - eps_s)[1:-1]), np.max(np.abs(et - eps_theta))))
    assert errs[1] < 1e-3
    assert errs[0] / errs[1] > 3.0


def test_uniform_hoop_rate_on_a_sphere_is_pure_normal_growth():
    R = 2.0
    t = np.linspace(0, 0.8 * np.pi, 61)
    g = geometry(R * np.sin(t), R * np.cos(t))
    eps = np.full(61, 0.1)
    v = velocities(g, eps, eps)
    assert np.allclose(v.tangential, 0.0, atol=1e-12)
    assert np.allclose(v.normal, 0.1 * R)


def test_yield_curvatures_of_an_isotropic_wall_on_a_sphere():
    """nu = 1/2, a sphere of radius R (kappa_theta = 1/R), P / (2 delta) = 1: sigma_s = R, and
    sigma_e = sigma_y where sigma_theta = R/2 -+ sqrt(sigma_y^2 - 3 R^2 / 4); at sigma_y = R (the
    sphere's own effective stress) the lower root is the sphere's kappa_s = 1/R itself."""
    wall = TransverseWall(0.5)
    for radius, sy in ((1.0, 1.0), (2.0, 2.5), (0.5, 0.6)):
        lower, upper = yield_curvatures(wall, 1.0 / radius, 1.0, 0.5, sy)
        root = np.sqrt(sy**2 - 0.75 * radius**2)
        assert np.isclose(lower, (2.0 - (0.5 * radius + root) / radius) / radius)
        assert np.isclose(upper, (2.0 - (0.5 * radius - root) / radius) / radius)
    lower, _ = yield_curvatures(wall, 1.0, 1.0, 0.5, 1.0)
    assert np.isclose(lower, 1.0)


def test_yield_curvatures_put_the_wall_at_its_yield_stress_and_rest_it_between():
    """On random walls of both kinds: sigma_e = sigma_y at both roots, below it halfway between
    (the resting gap), above it outside; eps_theta > 0 below the gap and < 0 above it; and NaN where
    the wall yields at every kappa_s."""
    kt = rng.uniform(0.3, 2.0, 200)
    thickness, turgor = 0.5, 1.0
    for wall in (TransverseWall(rng.uniform(0.05, 0.9, 200)),
                 HillWall(F=rng.uniform(0.2, 1.0, 200), G=rng.uniform(0.2, 1.0, 200), H=rng.uniform(0.05, 0.9, 200))):
        sigma_s, _ = membrane_stresses(0.0, kt, turgor, thickness)
        sy = sigma_s * rng.uniform(0.7, 1.5, 200)
        lower, upper = yield_curvatures(wall, kt, turgor, thickness, sy)
        ok = np.isfinite(lower)
        assert 20 < np.count_nonzero(ok) < 200  # some walls yield at every curvature
        hill = wall.as_hill() if hasattr(wall, "as_hill") else wall
        least = np.sqrt((hill.G + hill.H) - hill.H**2 / (hill.F + hill.H)) * sigma_s  # sigma_e's least
        assert np.all(least[~ok] > sy[~ok]) and np.all(least[ok] <= sy[ok])

        def excess(q):
            ss, st = membrane_stresses(q, kt, turgor, thickness)
            return wall.effective_stress(ss, st) - sy, wall.strain_rates(ss, st, 1.0, sy).theta

        for q in (lower, upper):
            assert np.allclose(excess(q)[0][ok], 0.0, atol=1e-12)
        gap = (upper - lower)[ok]
        assert np.all(gap >= 0)
        assert np.all(excess(0.5 * (lower + upper))[0][ok] <= 1e-12)
        below, rate_below = excess(lower - 0.1)
        above, rate_above = excess(upper + 0.1)
        assert np.all(below[ok] > 0) and np.all(above[ok] > 0)
        assert np.all(rate_below[ok] > 0) and np.all(rate_above[ok] < 0)
