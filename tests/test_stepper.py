import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tipcli.core.model import GrowthModel, NumericalInstability, constant
from tipcli.core.shapes import hemisphere_tip, sphere
from tipcli.core.stepper import MATERIAL, CellState, PaperStepper, stable_time_step


def _sphere_run(nu, sigma_y, t_end, points=41):
    P, delta, R0, phi_ext = 0.4, 0.5, 1.0, 2.0
    model = GrowthModel(extensibility=constant(phi_ext), flow_coupling=constant(nu),
                        yield_stress=constant(sigma_y), turgor=lambda t: P, thickness=delta)
    state = CellState.from_outline(sphere(R0, np.pi * R0, points))
    stepper = PaperStepper(model, state, boundary=MATERIAL)
    times, radii, spread = [0.0], [R0], []
    while state.time < t_end:
        stepper.step(t_end)
        rad = np.hypot(state.r, state.z)
        times.append(state.time)
        radii.append(rad.mean())
        spread.append(np.ptp(rad) / rad.mean())
    return P, delta, R0, phi_ext, np.array(times), np.array(radii), max(spread)


@pytest.mark.parametrize("nu,sigma_y", [(0.5, 0.0), (0.2, 0.1), (0.0, 0.3)])
def test_uniform_sphere_follows_closed_form_radius_ode(nu, sigma_y):
    P, delta, R0, phi_ext, times, radii, spread = _sphere_run(nu, sigma_y, 0.5)

    def rhs(t, R):
        sigma_e = P * R / (2 * delta) * np.sqrt(2 - 2 * nu)
        return R * phi_ext * np.maximum(sigma_e - sigma_y, 0) / np.sqrt(6)

    exact = solve_ivp(rhs, (0, times[-1]), [R0], t_eval=times, rtol=1e-10, atol=1e-12).y[0]
    assert radii[-1] > 1.1 * R0  # it really grew
    assert np.max(np.abs(radii - exact) / exact) < 2e-3
    assert spread < 1e-8  # it stays a sphere


def test_sphere_below_yield_does_not_grow():
    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.5), yield_stress=constant(10.0),
                        turgor=lambda t: 0.4, thickness=0.5)
    state = CellState.from_outline(sphere(1.0, np.pi, 21))
    stepper = PaperStepper(model, state, boundary=MATERIAL, dt=0.01)
    for _ in range(5):
        stepper.step()
    assert np.allclose(np.hypot(state.r, state.z), 1.0)


def test_stable_step_scales_with_spacing_squared():
    dts = []
    for n in (41, 81):
        model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.3), turgor=lambda t: 1.0,
                            thickness=0.5)
        state = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, n))
        ev = PaperStepper(model, state).evaluate()
        dts.append(stable_time_step(ev, state.spacing)[0])
    assert dts[0] / dts[1] == pytest.approx(4.0, rel=0.1)


def test_stable_step_follows_the_state():
    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.3), turgor=lambda t: 1.0, thickness=0.5)
    small = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 41))
    big = CellState.from_outline(hemisphere_tip(2.0, 0.5 * np.pi * 2.0, 41))
    dt_small = stable_time_step(PaperStepper(model, small).evaluate(), small.spacing)[0]
    dt_big = stable_time_step(PaperStepper(model, big).evaluate(), big.spacing)[0]
    # D ~ Phi sigma / kappa^2 ~ R^3 and ds^2 ~ R^2: the larger tip needs a smaller step.
    assert dt_big < dt_small


def test_growth_zone_keeps_its_length_and_shank_records_the_cell():
    model = GrowthModel(extensibility=lambda s, t, sn: np.cos(0.5 * np.pi * s / sn) ** 2,
                        flow_coupling=constant(0.5), turgor=lambda t: 1.0, thickness=0.5)
    state = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 41))
    stepper = PaperStepper(model, state)
    z0 = state.tip_position
    shank_length0 = _length(state.shank_r, state.shank_z)
    while state.time < 0.5:
        stepper.step(0.5)
    assert state.growth_length == pytest.approx(0.5 * np.pi)
    s_meas = np.concatenate(([0], np.cumsum(np.hypot(np.diff(state.r), np.diff(state.z)))))
    assert s_meas[-1] == pytest.approx(0.5 * np.pi, rel=1e-4)
    assert np.ptp(np.diff(s_meas)) < 1e-3 * state.spacing  # uniform spacing after re-mesh
    advance = state.tip_position - z0
    assert advance > 0.1
    # The outline is continuous: the shank grew by about what the tip advanced.
    r, z = state.outline()
    assert np.max(np.hypot(np.diff(r), np.diff(z))) < 1.5 * state.spacing
    assert _length(state.shank_r, state.shank_z) > shank_length0 + 0.5 * advance


def _length(r, z):
    return float(np.sum(np.hypot(np.diff(r), np.diff(z))))


def test_material_boundary_lets_the_growth_zone_lengthen():
    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.5), turgor=lambda t: 1.0, thickness=0.5)
    state = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 41))
    stepper = PaperStepper(model, state, boundary=MATERIAL)
    while state.time < 0.2:
        stepper.step(0.2)
    assert state.growth_length > 0.5 * np.pi * 1.05


def test_too_large_fixed_step_is_diagnosed_not_written_as_nan():
    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.5), turgor=lambda t: 1.0, thickness=0.5)
    state = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 41))
    stepper = PaperStepper(model, state, dt=0.05, unsafe=True)
    with pytest.raises(NumericalInstability) as info:
        for _ in range(2000):
            stepper.step()
    assert info.value.time > 0
    assert info.value.step is not None


def test_closed_meridian_rejects_follow_tip():
    model = GrowthModel(extensibility=constant(1.0))
    with pytest.raises(ValueError):
        PaperStepper(model, CellState.from_outline(sphere(1.0, np.pi, 21)))


def test_a_step_that_breaks_while_the_pole_flattens_says_so():
    """A fault found after a step whose start had the pole within twice the flat-pole limit is
    reported with the flattening pole (the cause); further from the limit it is left as it is."""
    import dataclasses

    from tipcli.core.scheme import FLAT_POLE_RATIO

    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.5), turgor=lambda t: 1.0,
                        thickness=0.05)
    stepper = PaperStepper(model, CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 21)))
    ev = stepper.evaluate()  # the initial pole curvature, 1
    fault = NumericalInstability("circumferential curvature became non-positive", 0.6, 12.0, 99)
    for pole, flagged in ((1.5 * FLAT_POLE_RATIO, True), (3.0 * FLAT_POLE_RATIO, False)):
        kappa = ev.geom.kappa_s.copy()
        kappa[0] = pole * ev.geom.kappa_s[0]
        stepper._cached = (stepper._cached[0], dataclasses.replace(ev, geom=dataclasses.replace(ev.geom, kappa_s=kappa)))
        out = stepper._diagnosis(fault)
        assert ("while the pole was flattening" in out.what) is flagged
        assert (out.time, out.where, out.step) == (0.6, 12.0, 99)
