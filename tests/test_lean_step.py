"""The shortcuts of the step and the set-up give the numbers of the straightforward path: the
arc-length tables kept between builds, the properties kept between times when none changes in
time, the one-pass finiteness test of an evaluation."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.core import shapes
from tipcli.core.model import Field, GrowthModel
from tipcli.core.scheme import check_evaluation
from tipcli.core.spectral import ShapeEquations
from tipcli.core.model import NumericalInstability
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCEN = Path(__file__).resolve().parent.parent / "scenarios"


def _fresh(make, *args):
    shapes._TABLES.clear()
    return make(*args)


def _same_outline(a, b):
    for name in ("r", "z", "shank_r", "shank_z"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.growth_length == b.growth_length and a.closed == b.closed


@pytest.mark.parametrize("make, args, other", [
    (shapes.hemisphere_tip, (1.0, 1.2, 13), (1.1, 1.2, 13)),
    (shapes.sphere, (1.0, 0.9, 41), (1.3, 0.9, 41)),
    (shapes.ellipse_tip, (1.5, 1.4, 21), (1.5, 0.8, 21)),
])
def test_a_kept_arc_length_table_gives_the_outline_a_fresh_one_gives(make, args, other):
    fresh = _fresh(make, *args)
    assert len(shapes._TABLES) == 1
    _same_outline(make(*args), fresh)                        # the kept table
    # another resolution of the same curve (as a build asks for) reuses it, with a fresh one's numbers
    fine = make(*args[:-1], 1001)
    assert len(shapes._TABLES) == 1
    _same_outline(fine, _fresh(make, *args[:-1], 1001))
    # another curve is not served the first one's table
    make(*args)
    _same_outline(make(*other), _fresh(make, *other))
    assert not np.array_equal(make(*other).r, fresh.r)


def test_the_kept_tables_are_few_and_read_only():
    shapes._TABLES.clear()
    for k in range(shapes._TABLES_KEPT + 3):
        shapes.hemisphere_tip(1.0 + 0.01 * k, 1.0, 9)
    assert len(shapes._TABLES) == shapes._TABLES_KEPT
    t, s = next(iter(shapes._TABLES.values()))
    with pytest.raises(ValueError):
        s[0] = 1.0


def _equations(time_constant: bool, points: int = 13):
    rise = 0.0 if time_constant else 0.5  # a property declared constant in time is one
    ext = Field(lambda s, t, s_n, geom: np.exp(-(s / 0.6) ** 2) * (1.0 + rise * t), time_constant=time_constant)
    model = GrowthModel(extensibility=ext, flow_coupling=Field(lambda s, t, s_n, geom: 0.4 + 0.0 * s,
                                                                time_constant=time_constant))
    return ShapeEquations(model, points, growth_length=1.2)


def _state(eq, s_n=1.2):
    outline = shapes.hemisphere_tip(1.0, s_n, 201)
    from tipcli.core.spectral import phi_from_outline

    phi = phi_from_outline(outline.r, outline.z, s_n, eq.x)
    return eq.pack(phi, float(outline.z[0]))


@pytest.mark.parametrize("time_constant", [True, False])
def test_properties_kept_between_times_only_when_none_changes_in_time(time_constant):
    eq = _equations(time_constant)
    assert eq.time_constant is time_constant
    y = _state(eq)
    eq.rhs(0.0, y, False, 1.2)
    later = eq.rhs(0.7, y, False, 1.2)   # after a call at another time, with whatever it kept
    fresh = _equations(time_constant).rhs(0.7, y, False, 1.2)
    np.testing.assert_array_equal(later, fresh)
    if not time_constant:  # a property that changes in time changes the rates
        assert not np.allclose(later, eq.rhs(0.0, y, False, 1.2))


def test_one_state_calls_give_the_columns_of_a_many_state_call():
    eq = _equations(True)
    y = _state(eq)
    ys = np.column_stack([y, y * (1.0 + 1e-3), y * (1.0 - 2e-3)])
    many = eq.rhs(0.2, ys, False, 1.2)
    for j in range(ys.shape[1]):
        single = eq.rhs(0.2, ys[:, j], False, 1.2)
        np.testing.assert_allclose(single, many[:, j], rtol=1e-12, atol=1e-14)
    # the zone length of a fixed zone is one read-only array, not written by the call
    _, _, _, s_n = eq.unpack_slope(y, False, 1.2, 0.0)
    assert not s_n.flags.writeable and s_n[0] == 1.2


def test_the_main_job_evaluation_checks_say_where_a_value_is_not_finite():
    built = build(load_scenario(SCEN / "fucus.toml"))
    stepper = built.stepper
    ev = stepper.evaluate()
    check_evaluation(ev, 0.0, 0)  # a valid state passes
    for field, what in (("sigma_theta", "non-finite stress"), ("kappa_theta", "non-finite circumferential curvature")):
        bad = stepper._evaluate_state()
        arr = getattr(bad, field) if field == "sigma_theta" else bad.geom.kappa_theta
        arr[7] = np.nan
        with pytest.raises(NumericalInstability) as info:
            check_evaluation(bad, 0.5, 3)
        assert info.value.what == what and info.value.where == pytest.approx(float(bad.geom.s[7]))
    bad = stepper._evaluate_state()
    bad.velocity.tangential[4] = np.inf
    with pytest.raises(NumericalInstability, match="non-finite velocity"):
        check_evaluation(bad, 0.5, 3)


def test_a_spectral_run_from_kept_tables_is_the_run_from_fresh_ones():
    def run():
        built = build(load_scenario(SCEN / "fit" / "cell.toml"))
        st = built.stepper
        while st.state.time < 0.1:
            st.step(0.1)
        return st.state.outline()

    shapes._TABLES.clear()
    r0, z0 = run()
    r1, z1 = run()  # every outline of this build from the kept table
    np.testing.assert_array_equal(r0, r1)
    np.testing.assert_array_equal(z0, z1)


def _write(tmp_path, extensibility: str) -> Path:
    text = (SCEN / "fit" / "cell.toml").read_text()
    text = text.replace('extensibility = { profile = "gaussian", scale = 1.0, center = 0.0, width = 0.6 }',
                        f"extensibility = {extensibility}")
    path = tmp_path / "cell.toml"
    path.write_text(text)
    return path


def test_a_property_constant_in_time_is_range_checked_once_and_a_varying_one_at_every_time(tmp_path, monkeypatch):
    from tipcli.scenario import ScenarioError, build as build_module

    seen: dict = {}
    original = build_module._sampled

    def sampled(sc, key, prop, x, t, shape):
        seen.setdefault(key, []).append(float(t))
        return original(sc, key, prop, x, t, shape)

    monkeypatch.setattr(build_module, "_sampled", sampled)
    build(load_scenario(_write(tmp_path, '{ profile = "gaussian", scale = 1.0, center = 0.0, width = 0.6 }')))
    assert seen["wall.extensibility"] == [0.0] and seen["wall.flow_coupling"] == [0.0]
    # a factor that makes the extensibility negative after t = 0 is still found, at the time it is
    seen.clear()
    varying = ('{ profile = "gaussian", scale = 1.0, center = 0.0, width = 0.6, '
               'factor = { wave = "sine", period = 0.3, mean = 0.5, amplitude = 1.0 } }')
    with pytest.raises(ScenarioError, match="must not be negative") as info:
        build(load_scenario(_write(tmp_path, varying)))
    assert len(seen["wall.extensibility"]) > 1 and "at t = 0 " not in str(info.value)


def _evaluations_equal(a, b):
    for name in ("r", "z", "s", "phi", "kappa_s", "kappa_theta"):
        np.testing.assert_array_equal(getattr(a.geom, name), getattr(b.geom, name))
    for name in ("sigma_s", "sigma_theta", "extensibility", "yield_stress"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.rates.s, b.rates.s)
    np.testing.assert_array_equal(a.rates.theta, b.rates.theta)
    np.testing.assert_array_equal(a.velocity.normal, b.velocity.normal)
    np.testing.assert_array_equal(a.velocity.tangential, b.velocity.tangential)


@pytest.mark.parametrize("name", ["fucus.toml", "moving-ring.toml", "phycomyces.toml"])
def test_the_evaluation_of_a_recorded_step_is_the_one_made_from_the_state_alone(name):
    # the state's outline and the solver's unpacked step are reused: the numbers of a fresh evaluation
    stepper = build(load_scenario(SCEN / name)).stepper
    for _ in range(6):
        stepper.step(0.25)
        kept = stepper.evaluate()
        fresh = stepper._evaluation(stepper._phi.copy(), stepper._z_tip, stepper._s_n, stepper.state.time,
                                    None if stepper._q is None else stepper._q.copy())
        _evaluations_equal(kept, fresh)
        assert kept.geom.r is not stepper.state.r  # the evaluation's own arrays, not the state's


def test_the_integrators_norm_is_numpys_root_mean_square():
    from tipcli.core.integrator import _rms

    rng = np.random.default_rng(3)
    for n in (5, 13, 42, 513):
        for _ in range(50):
            x = rng.standard_normal(n) * 10.0 ** rng.uniform(-8, 8)
            assert _rms(x) == float(np.sqrt(np.mean(np.square(x))))
