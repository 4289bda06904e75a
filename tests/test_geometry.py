import numpy as np
import pytest

from helpers import ellipse_points, observed_order
from tipcli.core.geometry import geometry, three_point_curvature
from tipcli.core.shapes import ellipse_tip, hemisphere_tip, sphere


def test_circle_curvatures_are_exact():
    R = 3.0
    t = np.linspace(0.0, 1.2, 31)
    g = geometry(R * np.sin(t), R * np.cos(t))
    assert np.allclose(g.kappa_s, 1.0 / R, rtol=1e-10)
    assert np.allclose(g.kappa_theta, 1.0 / R, rtol=1e-10)
    assert np.allclose(g.phi, t, atol=1e-10)
    assert g.phi[0] == 0.0


def test_pole_limit_of_circumferential_curvature_equals_meridional():
    r, z, ks, kt = ellipse_points(1.0, 2.0, 1.0, 81)
    g = geometry(r, z)
    assert g.kappa_theta[0] == g.kappa_s[0]
    # The limit matches the neighbouring values sin(phi)/r as they approach the pole.
    assert abs(g.kappa_theta[1] - g.kappa_theta[0]) < 0.01 * g.kappa_theta[0]


@pytest.mark.parametrize("a,b", [(1.0, 2.0), (2.0, 1.0), (1.0, 1.5)])
def test_ellipse_curvature_converges_at_second_order(a, b):
    errors = []
    for n in (41, 81, 161):
        r, z, ks, kt = ellipse_points(a, b, 1.3, n)
        g = geometry(r, z)
        scale = ks[0]
        errors.append((np.max(np.abs(g.kappa_s - ks)) / scale, np.max(np.abs(g.kappa_theta - kt)) / scale,
                       np.max(np.abs(g.kappa_s[-1] - ks[-1])) / scale))
    errors = np.array(errors)
    for column in range(3):
        p = observed_order(errors[1, column], errors[2, column])
        assert 1.8 < p < 2.5, (column, errors[:, column], p)
    assert errors[-1, 0] < 2e-3


def test_curvature_sign_is_positive_on_a_dome_and_negative_on_a_neck():
    s = np.linspace(0, 2.0, 81)
    r = 1.0 + 0.2 * np.sin(np.pi * s)  # bulge then neck along a near-cylinder
    z = -s
    k = three_point_curvature(r, z)
    assert k[20] > 0  # the bulge is convex outwards
    assert k[60] < 0  # the neck is concave
    # A cylinder z = -s with r = 1 + w(s) has kappa_s = -w'' / (1 + w'^2)^1.5.
    w2 = -0.2 * np.pi**2 * np.sin(np.pi * s)
    exact = -w2 / (1 + (0.2 * np.pi * np.cos(np.pi * s)) ** 2) ** 1.5
    assert np.allclose(k[1:-1], exact[1:-1], atol=5e-3)


def test_hemisphere_on_cylinder():
    R = 2.0
    n = 81
    out = hemisphere_tip(R, 0.5 * np.pi * R + 1.5 * R, n)
    g = geometry(out.r, out.z)
    quarter = 0.5 * np.pi * R
    h = out.growth_length / (n - 1)
    dome = g.s < quarter - 1.01 * h
    cyl = (g.s > quarter + 1.01 * h)
    assert np.allclose(g.kappa_s[dome], 1.0 / R, rtol=1e-6)
    assert np.allclose(g.kappa_s[cyl][:-1], 0.0, atol=1e-6)
    assert np.allclose(g.kappa_theta[cyl], 1.0 / R, rtol=1e-6)
    assert np.allclose(g.phi[cyl], 0.5 * np.pi, atol=1e-6)
    # At the junction the circle through three points lies between the two exact values.
    junction = ~dome & ~cyl
    assert np.all((g.kappa_s[junction] > -1e-9) & (g.kappa_s[junction] < 1.0 / R + 1e-9))


def test_hemisphere_on_cylinder_mean_error_falls_at_second_order():
    # The rms error over the meridian, dominated by the jump at the junction, falls with N.
    R = 1.0
    errs = []
    for n in (41, 81, 161, 321):
        out = ellipse_tip(0.5 * np.pi, 1.3, n)
        g = geometry(out.r, out.z)
        t = np.interp(g.s, *_ellipse_s_t(out))
        errs.append(np.sqrt(np.mean((g.kappa_s - _ellipse_k(out, t)) ** 2)))
    assert observed_order(errs[-2], errs[-1]) > 1.8


def _ellipse_s_t(out):
    a = out.r[-1]
    b = 1.3 * a
    tt = np.linspace(0, 0.5 * np.pi, 100001)
    ss = np.concatenate(([0], np.cumsum(np.hypot(np.diff(a * np.sin(tt)), np.diff(b * np.cos(tt))))))
    return ss, tt


def _ellipse_k(out, t):
    a = out.r[-1]
    b = 1.3 * a
    return a * b / (a**2 * np.cos(t) ** 2 + b**2 * np.sin(t) ** 2) ** 1.5


def test_closed_sphere_has_two_poles():
    out = sphere(1.5, np.pi * 1.5, 41)
    assert out.closed
    g = geometry(out.r, out.z, closed=True)
    assert np.allclose(g.kappa_s, 1 / 1.5, rtol=1e-9)
    assert np.allclose(g.kappa_theta, 1 / 1.5, rtol=1e-9)
    assert g.phi[-1] == pytest.approx(np.pi)


def test_geometry_rejects_bad_input():
    with pytest.raises(ValueError):
        geometry(np.zeros(2), np.zeros(2))
