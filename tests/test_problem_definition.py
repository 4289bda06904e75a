"""Quantities that define the problem do not depend on the grid a scheme runs on: the yield
stress of `fraction-of-min-effective` and the initial shape a profile reads."""
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import ellipse_points
from tipcli.core.equilibrium import membrane_stresses
from tipcli.core.geometry import smallest, spline_geometry
from tipcli.core.shapes import ellipse_tip
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCEN = Path(__file__).resolve().parent.parent / "scenarios"
OBLATE = ["cell.shape=ellipse", "cell.aspect=0.7"]


def test_spline_geometry_has_the_exact_curvatures_of_an_ellipse():
    outline = ellipse_tip(0.5 * np.pi, 0.7, 8001)
    s = np.linspace(0.0, outline.growth_length, 101)
    g = spline_geometry(outline.r, outline.z, s)
    # The same ellipse, exactly: r = a sin t, z = b cos t with a quarter arc of length pi/2.
    a = 1.0
    r, z, ks, kt = ellipse_points(a, 0.7 * a, 0.5 * np.pi, 2001)
    a = 0.5 * np.pi / np.sum(np.hypot(np.diff(r), np.diff(z)))
    r, z, ks, kt = ellipse_points(a, 0.7 * a, 0.5 * np.pi, 101)
    assert np.max(np.abs(g.kappa_s - ks)) < 1e-6 * ks.max()
    assert np.max(np.abs(g.kappa_theta - kt)) < 1e-6 * kt.max()
    assert g.kappa_theta[0] == g.kappa_s[0]


def test_smallest_refines_the_minimum_between_samples():
    s = np.linspace(0.0, 1.0, 11)
    assert smallest((s - 0.537) ** 2 + 2.0, s) == pytest.approx(2.0, abs=1e-14)
    assert smallest(s + 1.0, s) == 1.0  # at an end the sample itself


def exact_yield_stress(built, fraction=0.5):
    """fraction x min sigma_e on the exact oblate ellipse (closed-form curvatures, 20001 samples)."""
    s_n = built.state.growth_length
    r, z, _, _ = ellipse_points(1.0, 0.7, 0.5 * np.pi, 20001)
    scale = s_n / np.sum(np.hypot(np.diff(r), np.diff(z)))
    r, z, ks, kt = ellipse_points(scale, 0.7 * scale, 0.5 * np.pi, 20001)
    s = np.linspace(0.0, s_n, 20001)
    m = built.model
    sig_s, sig_t = membrane_stresses(ks, kt, m.turgor(0.0), m.thickness)
    return fraction * np.min(m.wall_at(s, 0.0, s_n).effective_stress(sig_s, sig_t))


@pytest.mark.parametrize("scenario", ["fig8.toml", "fig9.toml"])
def test_yield_stress_is_the_same_at_every_resolution(scenario):
    values = {}
    for scheme, points in [("spectral", 9), ("spectral", 17), ("spectral", 33), ("spectral", 41), ("paper", 21)]:
        built = build(load_scenario(SCEN / scenario, [f"numerics.scheme={scheme}", f"numerics.points={points}",
                                                      *OBLATE]))
        values[(scheme, points)] = float(built.model.yield_stress(built.state.s, 0.0, built.state.growth_length)[0])
    exact = exact_yield_stress(built)
    for key, v in values.items():
        assert abs(v / exact - 1.0) < 1e-6, (key, v, exact)
