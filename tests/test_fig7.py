"""The paper's Fig. 7: three initial tips converge to the analytic steady state."""
import numpy as np
import pytest

from tipcli.core.stepper import CellState, PaperStepper
from tipcli.core.validation import steady_case

T_END = 5.0


def converge(shape, points, t_end=T_END):
    case = steady_case()
    state = CellState.from_outline(case.initial(shape, points))
    stepper = PaperStepper(case.model, state)
    ssd, times = [], []
    next_sample = 0.0
    while state.time < t_end:
        report = stepper.step(t_end)
        if report.evaluation.geom.s is not None and state.time >= next_sample:
            ev = report.evaluation
            ssd.append(case.squared_difference(state.s, ev.geom.kappa_s))
            times.append(state.time)
            next_sample += 0.25
    ev = stepper.evaluate()
    assert np.all(np.isfinite(ev.geom.kappa_s))
    return case, ev, np.array(ssd), state


def _check(shape, points, max_error, speed_error=5e-3):
    case, ev, ssd, state = converge(shape, points)
    # The sum of squared differences falls over the run (allowing small wiggles between samples).
    assert ssd[-1] < 1e-3 * ssd[0]
    assert np.all(ssd[1:] <= ssd[:-1] * 1.05 + 1e-12)
    error = case.curvature_error(state.s, ev.geom.kappa_s)
    assert error < max_error
    # The tip speed tends to the prescribed one.
    assert ev.velocity.normal[0] == pytest.approx(case.tip_speed, rel=speed_error)
    return error


# the hemisphere in the default suite; the ellipses (about 9 s each) with the slow set
@pytest.mark.parametrize("shape", ["hemisphere", pytest.param("prolate", marks=pytest.mark.slow),
                                   pytest.param("oblate", marks=pytest.mark.slow)])
def test_fig7_converges_at_21_points(shape):
    _check(shape, 21, 2.5e-3, speed_error=1e-2)  # second order: 4x the 41-point errors


@pytest.mark.slow
@pytest.mark.parametrize("shape", ["hemisphere", "prolate", "oblate"])
def test_fig7_converges_at_41_points(shape):
    _check(shape, 41, 1e-3)


@pytest.mark.slow
def test_fig7_error_falls_at_second_order():
    # 161 points took 45 minutes; 21 points has the 21-point test's bounds, 41 and 81 the 41-point ones.
    errors = [_check("hemisphere", n, *((2.5e-3, 1e-2) if n == 21 else (1e-3, 5e-3))) for n in (21, 41, 81)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.6), (errors, orders)
