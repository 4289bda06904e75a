"""A spectral run whose error estimate comes from a coarser run checks for algebraic convergence
(``accuracy.ladder.algebraic_configs``, ``algebraic_bound``; docs/model.md section 13): the
difference from a run at N - 4 is about 4p/N of the error where the scheme converges as N^-p."""
from types import SimpleNamespace

import numpy as np
import pytest

import tipcli
from tipcli.accuracy.ladder import (ALGEBRAIC_LEAST_ORDER, TOLERANCE_FACTOR, Config, Run, algebraic_bound,
                                    algebraic_configs, run_config)

X = np.linspace(0.0, 1.0, 201)
SHAPE = 1.0 + 0.3 * X**2   # the exact kappa_s, relative to its pole value 1
ERROR = np.cos(3.0 * X)     # the form of a run's error


class _Synthetic:
    """A run of ``points`` whose kappa_s is SHAPE + error(points) ERROR, compared as Run compares."""

    def __init__(self, points, error, tolerance=1e-6):
        self.config = Config("spectral", points, tolerance)
        self.kappa = SHAPE + error(points) * ERROR

    def error_against(self, other):
        return Run.error_against(SimpleNamespace(grid=lambda: X, curvature=lambda x: self.kappa),
                                 SimpleNamespace(curvature=lambda x: other.kappa))


def _truth(run):
    return float(np.sqrt(np.mean((run.kappa - SHAPE) ** 2)))


def test_the_check_runs_are_at_about_n_over_root_two_and_n_over_two():
    assert algebraic_configs(Config("spectral", 41, 1e-6)) == [Config("spectral", 29, 4e-6),
                                                               Config("spectral", 21, 4e-6)]
    assert algebraic_configs(Config("spectral", 40, 1e-6))[0].points % 2 == 0  # the run's parity
    assert algebraic_configs(Config("paper", 41)) == []
    assert algebraic_configs(Config("spectral", 15, 1e-6)) == []  # the first would not be below N - 4


@pytest.mark.parametrize("order", [1.0, 2.5, 4.0])
def test_on_algebraic_convergence_the_bound_is_the_error_where_the_difference_from_n_minus_4_is_a_fraction(order):
    error = lambda n: 0.01 * (21 / n) ** order  # noqa: E731
    main, near = _Synthetic(41, error), _Synthetic(37, error)
    mid, low = (_Synthetic(c.points, error) for c in algebraic_configs(main.config))
    bound, how, (taken, observed) = algebraic_bound(main, mid, low)
    truth = _truth(main)
    assert main.error_against(near) < 0.55 * truth  # what the estimate was before: 0.11, 0.29, 0.51 of it
    assert bound == pytest.approx(truth, rel=0.02) and observed == pytest.approx(order, rel=0.02)
    assert taken == observed and "converges algebraically" in how and "N = 29 and 21" in how


@pytest.mark.parametrize("rate", [0.7, 0.8, 0.9])
def test_on_geometric_convergence_the_bound_still_covers_the_error_at_most_five_times_over(rate):
    error = lambda n: 0.01 * rate ** (n - 21)  # noqa: E731
    main = _Synthetic(41, error)
    mid, low = (_Synthetic(c.points, error) for c in algebraic_configs(main.config))
    bound, _, _ = algebraic_bound(main, mid, low)
    assert _truth(main) <= bound <= 5.0 * _truth(main)
    assert bound > main.error_against(_Synthetic(37, error))


def test_a_difference_within_the_time_integrations_share_bounds_nothing():
    tol = 1e-6
    noise = lambda n: 0.5 * TOLERANCE_FACTOR * 4 * tol * (1 if n % 4 else -1)  # noqa: E731
    main = _Synthetic(41, noise, tol)
    mid, low = (_Synthetic(c.points, noise, c.tolerance) for c in algebraic_configs(main.config))
    assert algebraic_bound(main, mid, low) == (None, "", None)


def test_differences_that_do_not_fall_take_the_least_order():
    flat = lambda n: 0.1 + 0.01 * (n % 5)  # noqa: E731
    main = _Synthetic(41, flat)
    mid, low = (_Synthetic(c.points, flat) for c in algebraic_configs(main.config))
    bound, _, (taken, observed) = algebraic_bound(main, mid, low)
    assert taken == ALGEBRAIC_LEAST_ORDER and (observed is None or observed < ALGEBRAIC_LEAST_ORDER)
    assert bound == pytest.approx(main.error_against(mid) / ((41 / 29) ** ALGEBRAIC_LEAST_ORDER - 1.0))


def test_fig_10b_at_41_points_estimates_an_error_that_covers_it():
    """phycomyces.toml at 41 points (its default before it set 641): a neck at s_N that the
    spectral basis resolves only algebraically. Against the spectral scheme at 241 points (tolerance 1e-9; its own error is
    about 1% of the default's), the difference from 37 points was 0.12 of the error; the estimate
    now covers it (within three times), says it misses 1e-3 and asks for a run at 81 points to see
    the order, since the check's runs show one below 1 (a few seconds)."""
    from tipcli.accuracy.ladder import config_of
    from tipcli.running.shipped import scenario_path

    res = tipcli.simulate("phycomyces", overrides={"numerics.points": 41})
    est = res.run.error_estimate if hasattr(res.run, "error_estimate") else res.summary["error_estimate"]
    main = Run(config=config_of(res.built), built=res.built, result=res.run, wall_seconds=1.0)
    ref = run_config(scenario_path("phycomyces"), [], Config("spectral", 241, 1e-9), rules=False,
                     t_end=res.run.state.time)
    truth = main.error_against(ref)
    assert main.error_against(run_config(scenario_path("phycomyces"), [], Config("spectral", 37, 4e-6), rules=False,
                                         t_end=res.run.state.time)) < 0.2 * truth  # the estimate before
    assert truth <= est["value"] <= 3.0 * truth, (est["value"], truth)
    assert est["met"] is False and "converges algebraically" in est["basis"]
    assert est["observed_order"] < 1.0
    assert "numerics.points = 81 gives an estimate to go by" in est["suggestion"]
    assert any("numerics.points = 81" in w for w in res.warnings)


def test_a_tail_that_looks_resolved_only_beside_a_large_neck_is_checked():
    """Fig. 10B at 321 points: the series tail is 4e-5 of the largest |kappa_s|, below a tenth of
    1e-3, but the neck at s_N is 34 times the pole's curvature, and the measure is the pole's.
    Taken at the pole's scale the tail is above a tenth of 1e-3, so the run compares a coarser
    one and the check: its estimate covers the error against 481 points (tolerance 1e-10),
    where the tail alone said 7e-5 against 6.5e-3 (seven seconds)."""
    from tipcli.accuracy.ladder import RESOLVED_FRACTION, config_of
    from tipcli.running.shipped import scenario_path

    res = tipcli.simulate("phycomyces", overrides={"numerics.points": 321})
    stepper = res.built.stepper
    main = Run(config=config_of(res.built), built=res.built, result=res.run, wall_seconds=1.0)
    k = np.abs(main.curvature(main.grid()))
    assert stepper.error_estimate() < RESOLVED_FRACTION * 1e-3 < stepper.error_estimate() * k.max() / k[0]
    est = res.run.error_estimate
    assert "converges algebraically" in est["basis"]
    ref = run_config(scenario_path("phycomyces"), [], Config("spectral", 481, 1e-10), rules=False,
                     t_end=res.run.state.time)
    truth = main.error_against(ref)
    assert 1e-3 < truth <= est["value"] <= 3.0 * truth, (est["value"], truth)
    assert est["met"] is False


@pytest.mark.slow
def test_the_shipped_fig_10b_run_meets_its_accuracy_and_its_estimate_covers_its_error():
    """``tipcli run phycomyces`` as a user gets it: 641 points, where the run's own estimate meets
    1e-3 and covers its error against the spectral scheme at 769 points and tolerance 1e-10
    (about 12 s, and half a minute for the reference)."""
    from tipcli.accuracy.ladder import config_of
    from tipcli.running.shipped import scenario_path

    res = tipcli.simulate("phycomyces")
    est = res.run.error_estimate
    assert res.built.scenario.numerics.points == 641 and est["met"] is True and not res.warnings
    main = Run(config=config_of(res.built), built=res.built, result=res.run, wall_seconds=1.0)
    ref = run_config(scenario_path("phycomyces"), [], Config("spectral", 769, 1e-10), rules=False,
                     t_end=res.run.state.time)
    truth = main.error_against(ref)
    assert truth <= est["value"] <= 1e-3, (truth, est["value"])
