"""The growth-zone end condition (MODEL.md section 10, docs/model.md section 11): where the
extensibility does not vanish at s_N, both schemes solve the same problem and converge to the
same transient, each at its own order."""
import numpy as np
import pytest

from tipcli.core.model import GrowthModel, constant
from tipcli.core.shapes import ellipse_tip
from tipcli.core.spectral import END_CONDITIONS, EXTRAPOLATED, OUTFLOW, ShapeEquations, SpectralStepper
from tipcli.core.stepper import CellState, PaperStepper

GROWTH_LENGTH = 0.5 * np.pi
# The cheap tests start oblate: the start's curvature varies at s_N, so the end condition acts
# at once (from a hemisphere, kappa_s'' = 0 everywhere and the closures part only after t ~ 0.2).
OBLATE, HEMISPHERE = 0.8, 1.0
# A scenario's defaults (numerics.points, tolerance); the default end condition is the paper scheme's.
SPECTRAL_DEFAULT = dict(points=41, tolerance=1e-6)


def gaussian_extensibility(s, t, s_n):
    """exp(-x^2 / (2 0.7^2)), x = s / s_N: 0.36 of the peak at the end of the zone."""
    return np.exp(-0.5 * (np.asarray(s) / (0.7 * s_n)) ** 2)


def graded_coupling(s, t, s_n):
    """nu rising from 0.1 at the pole to 0.4 at s_N (even in s: smooth when mirrored)."""
    return 0.1 + 0.3 * (np.asarray(s) / s_n) ** 2


CASES = {
    "open end": dict(flow_coupling=constant(0.3)),
    "graded coupling": dict(flow_coupling=graded_coupling),
    "yield stress": dict(flow_coupling=constant(0.4), yield_stress=constant(0.5)),
}


def model(case):
    return GrowthModel(extensibility=gaussian_extensibility, turgor=lambda t: 1.0, thickness=0.5, **CASES[case])


def curvature(case, scheme, times, aspect=OBLATE, **options):
    """kappa_s on 161 uniform points of [0, s_N] at each of ``times`` (one row per time), from an
    ellipse of ``aspect`` with the zone's arc length."""
    s = np.linspace(0.0, GROWTH_LENGTH, 161)
    if scheme == "paper":
        state = CellState.from_outline(ellipse_tip(GROWTH_LENGTH, aspect, options.pop("points")))
        stepper = PaperStepper(model(case), state, **options)
    else:
        state = CellState.from_outline(ellipse_tip(GROWTH_LENGTH, aspect, 41))
        stepper = SpectralStepper(model(case), state, initial=ellipse_tip(GROWTH_LENGTH, aspect, 1001), **options)
    rows = []
    for t in times:
        while state.time < t:
            stepper.step(t)
        if scheme == "paper":
            ev = stepper.evaluate()
            rows.append(np.interp(s, ev.geom.s * GROWTH_LENGTH / ev.geom.s[-1], ev.geom.kappa_s))
        else:
            rows.append(stepper.curvature_at(s))
    return np.array(rows)


def rms(a, b):
    """rms difference in kappa_s relative to the pole curvature, the worst over the times."""
    return float(np.max(np.sqrt(np.mean((a - b) ** 2, axis=-1)) / np.abs(b[..., 0])))


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_paper_scheme_converges_to_the_spectral_transient(case):
    """t = 0.1 from an oblate tip: the paper scheme closes in on the spectral solution at first
    order (its end closure sits one spacing inside the zone), and the first-order Richardson
    extrapolation of its 21 and 41 point runs lands on the spectral solution."""
    times = [0.05, 0.1]
    assert gaussian_extensibility(GROWTH_LENGTH, 0.0, GROWTH_LENGTH) > 0.3  # the end condition matters
    spectral = curvature(case, "spectral", times, **SPECTRAL_DEFAULT)
    coarse = curvature(case, "paper", times, points=21)
    fine = curvature(case, "paper", times, points=41)
    e21, e41 = rms(coarse, spectral), rms(fine, spectral)
    assert 0.8 < np.log2(e21 / e41) < 1.5, (e21, e41)
    assert rms(2.0 * fine - coarse, spectral) < 0.35 * e41
    # The tip has really changed shape in that time, by much more than the difference.
    start = curvature(case, "spectral", [1e-9], **SPECTRAL_DEFAULT)
    assert rms(spectral[-1:], start) > 5 * e41


@pytest.mark.parametrize("end", END_CONDITIONS)
@pytest.mark.parametrize("case", sorted(CASES))
def test_the_spectral_scheme_converges_spectrally_on_the_open_end(case, end):
    """At a tight tolerance the spectral scheme's error falls by orders of magnitude per few points
    (from a hemisphere: a start that meets the end condition, so no boundary layer forms at s_N)."""
    times = [0.5]
    ref = curvature(case, "spectral", times, aspect=HEMISPHERE, points=21, tolerance=1e-11, end_condition=end)
    errors = [rms(curvature(case, "spectral", times, aspect=HEMISPHERE, points=n, tolerance=1e-11,
                            end_condition=end), ref)
              for n in (5, 7, 9)]
    assert errors[0] > 100 * errors[2], errors
    assert errors[1] > errors[2]
    assert errors[2] < 1e-5, errors


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_spectral_default_and_paper_161_agree(case):
    """The agreement required of the schemes: spectral at its default resolution and paper at 161 points agree to
    2e-4 rms in kappa_s (relative to the pole curvature) at equal times."""
    times = [0.25, 0.5]
    spectral = curvature(case, "spectral", times, aspect=HEMISPHERE, **SPECTRAL_DEFAULT)
    paper = curvature(case, "paper", times, aspect=HEMISPHERE, points=161)
    assert rms(paper, spectral) < 2e-4


def test_the_outflow_condition_converges_to_a_different_transient():
    """The outflow condition (an option) is a different problem where Phi(s_N) > 0: against the
    extrapolated condition the difference does not shrink with the points (docs/model.md)."""
    times = [0.5]
    ext = curvature("open end", "spectral", times, aspect=HEMISPHERE, points=17, tolerance=1e-9,
                    end_condition=EXTRAPOLATED)
    gaps = [rms(curvature("open end", "spectral", times, aspect=HEMISPHERE, points=n, tolerance=1e-9,
                          end_condition=OUTFLOW), ext) for n in (13, 17)]
    assert min(gaps) > 1e-3, gaps
    assert gaps[1] > 0.5 * gaps[0], gaps


def test_an_unknown_end_condition_is_refused():
    state = CellState.from_outline(ellipse_tip(GROWTH_LENGTH, OBLATE, 17))
    with pytest.raises(ValueError, match="end condition"):
        SpectralStepper(model("open end"), state, end_condition="fixed")


def test_the_extrapolated_condition_is_the_default():
    state = CellState.from_outline(ellipse_tip(GROWTH_LENGTH, OBLATE, 17))
    assert SpectralStepper(model("open end"), state).eq.end_condition == EXTRAPOLATED
    assert ShapeEquations(model("open end"), 9).end_condition == EXTRAPOLATED


def test_the_end_slope_completes_the_angles_to_a_polynomial_of_one_degree_more():
    """The angles at the points but the pole and the end slope q_N fix the odd polynomial of degree
    2n - 1 through them: its derivative on the points is exact for such a polynomial."""
    n = 9
    eq = ShapeEquations(model("open end"), n)
    x = eq.x
    top = np.zeros(2 * n)
    top[-1] = 0.3  # 0.3 T_{2n-1}(x), odd
    phi = np.polynomial.chebyshev.chebval(x, top) - 0.7 * x ** 5 + 1.2 * x
    slope = np.polynomial.chebyshev.chebval(x, np.polynomial.chebyshev.chebder(top)) - 3.5 * x ** 4 + 1.2
    assert np.max(np.abs(eq.slopes(phi[:, None], np.array([slope[-1]]))[:, 0] - slope)) < 1e-11
    # ... while the angles alone (the degree 2n - 3 interpolant) miss it by far
    assert np.max(np.abs(eq.ops.d_odd @ phi - slope)) > 1e-2
    y = eq.pack(phi, 0.0, slope=slope)
    assert len(y) == n + 1 and np.array_equal(y[:n], slope)
    back, q, _, _ = eq.unpack_slope(y, False, GROWTH_LENGTH, 0.0)
    assert np.max(np.abs(back[:, 0] - phi)) < 1e-12 and np.array_equal(q[:, 0], slope)


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_end_row_is_the_curvature_rate_without_its_diffusion(case):
    """On a smooth state the end row, computed locally at s_N, is d/dx (d phi/dt) + a q_xx / s_N^2
    at x = 1 computed spectrally (a = d V_n / d kappa_s): the paper's end condition."""
    n = 25
    eq = ShapeEquations(model(case), n)
    x = eq.x
    # A smooth shape whose curvature varies at s_N: phi = (pi/2 + 0.2) x - 0.2 x^3
    y = eq.pack((0.5 * np.pi + 0.2) * x - 0.2 * x ** 3, 0.0, slope=0.5 * np.pi + 0.2 - 0.6 * x ** 2)
    s_n = np.array([GROWTH_LENGTH])
    phi, q, _, _ = eq.unpack_slope(y, False, GROWTH_LENGTH, 0.0)
    kin = eq.kinematics(phi, s_n, 0.0, slope=q, end=True)
    ops = eq.ops
    dphi = kin.kappa_s * kin.w - (ops.d_even @ kin.v_n) / s_n
    spectral = (ops.d_odd[-1] @ dphi + kin.end_diffusion * ((ops.d_odd @ ops.d_even)[-1] @ q) / s_n ** 2)[0]
    end_row = eq.rhs(0.0, y, False, GROWTH_LENGTH)[n - 1]
    assert abs(kin.end_diffusion[0]) > 0.1  # the wall flows at s_N: the condition is not empty
    assert end_row == pytest.approx(spectral, rel=1e-5, abs=1e-6)
    # ... and the curvature diffusion it leaves out is not small there
    assert abs(kin.end_diffusion[0] * ((ops.d_odd @ ops.d_even)[-1] @ q)[0] / GROWTH_LENGTH ** 2) > 1e-3


def test_where_the_wall_cannot_flow_at_s_n_the_angle_form_solves_the_same_problem():
    """An extensibility constant in time and 0 at s_N (the Fig. 7 case) makes the end condition
    empty: the scheme keeps the angle unknowns (``end_inert``), and its transient is the slope
    form's, which the same profiles get when they cannot say that they are constant in time."""
    from tipcli.core.model import GrowthModel
    from tipcli.core.validation import steady_case

    case = steady_case()
    plain = GrowthModel(extensibility=lambda s, t, s_n: case.model.extensibility.fn(s, t, s_n),
                        flow_coupling=lambda s, t, s_n: case.model.flow_coupling.fn(s, t, s_n),
                        yield_stress=lambda s, t, s_n: case.model.yield_stress.fn(s, t, s_n),
                        turgor=case.model.turgor, thickness=case.model.thickness)
    s = np.linspace(0.0, case.analytic.growth_length, 101)
    out = {}
    for name, m in (("inert", case.model), ("slope", plain)):
        state = CellState.from_outline(case.initial("oblate", 41))
        stepper = SpectralStepper(m, state, points=17, tolerance=1e-9, initial=case.initial("oblate", 1001))
        assert stepper.eq.slope_form == (name == "slope")
        while state.time < 0.5:
            stepper.step(0.5)
        out[name] = stepper.curvature_at(s)
    assert rms(out["inert"], out["slope"]) < 1e-6
    assert rms(out["inert"], case.analytic.curvature_at(s)) > 1e-3  # still in its transient


def test_the_end_condition_acts_where_the_extensibility_is_not_zero_or_changes_in_time():
    from tipcli.core.model import Field, GrowthModel

    state = CellState.from_outline(ellipse_tip(GROWTH_LENGTH, OBLATE, 17))
    vanishing = lambda s, t, s_n, geom=None: 1.0 - (np.asarray(s) / s_n) ** 2  # noqa: E731 - exactly 0 at s_N
    growing = lambda s, t, s_n, geom=None: (1.0 + t) * vanishing(s, t, s_n)  # noqa: E731
    for fn, constant_in_time, slope_form in ((vanishing, True, False), (growing, False, True),
                                             (gaussian_extensibility, True, True)):
        field = Field(lambda s, t, s_n, geom=None, f=fn: f(s, t, s_n), time_constant=constant_in_time)
        stepper = SpectralStepper(GrowthModel(extensibility=field, flow_coupling=constant(0.3)), state)
        assert stepper.eq.slope_form == slope_form, fn


def test_a_constant_property_has_no_slope_at_s_n():
    """The property derivatives at s_N are one-sided differences of the profiles; those of a
    constant are exactly 0 (not round-off), so that the end row of a constant wall is exact."""
    eq = ShapeEquations(model("yield stress"), 9)
    coef = eq._end_property_models(0.0, GROWTH_LENGTH)  # (extensibility, flow coupling, yield stress) x 3
    assert coef.shape == (3, 3, 1)
    assert np.array_equal(coef[1:, 1:, 0], np.zeros((2, 2))) and list(coef[1:, 0, 0]) == [0.4, 0.5]
    assert coef[0, 1, 0] < 0.0 and coef[0, 0, 0] == pytest.approx(gaussian_extensibility(GROWTH_LENGTH, 0, GROWTH_LENGTH))


@pytest.mark.parametrize("columns", [1, 4])
def test_properties_that_read_the_shape_give_the_same_end_row(columns):
    """Profiles that read the shape are evaluated state by state and their slopes at s_N taken on
    the collocation points; for smooth profiles that is the end row of the profile differences."""
    rates = []
    for reads_shape in (False, True):
        eq = ShapeEquations(model("graded coupling"), 25)
        if reads_shape:  # the same profiles, treated as a shape-reading plugin's would be
            eq.shape_dependent = True
            for prop in eq.props.values():
                prop.uses_shape = True
        x = eq.x
        y = eq.pack((0.5 * np.pi + 0.2) * x - 0.2 * x ** 3, 0.0, slope=0.5 * np.pi + 0.2 - 0.6 * x ** 2)
        block = np.repeat(y[:, None], columns, axis=1) + 1e-3 * np.arange(columns)[None, :]
        rates.append(eq.rhs(0.1, block, False, GROWTH_LENGTH))
    assert np.max(np.abs(rates[0] - rates[1])) < 1e-7 * np.max(np.abs(rates[0]))
