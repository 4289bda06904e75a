"""Fit a scenario to observed outlines at several times (and, optionally, a tip-speed series).

The scenario is the model. Each free parameter is a numeric scenario key, named by its dotted
path (as ``--set`` takes it), with bounds. Every evaluation of the misfit is a run of the
scenario at fixed resolution (its ``numerics.points`` and, for the spectral scheme, its
``numerics.tolerance``) from t = 0 to the last observed time, stopped exactly at each observed
time. The residuals (see docs/fitting.md) are

- for each observed outline point at time t: its signed distance to the simulated outline at t
  (positive outside the cell), in length units, divided by the point's sigma;
- for each observed tip speed: simulated minus observed speed, divided by its sigma.

``scipy.optimize.least_squares`` (bounded trust region, "trf") minimises their sum of squares.
Standard errors and correlations come from the Jacobian at the optimum. This package knows
nothing of the command line; ``tipcli fit`` and ``tipcli.fit`` call ``fit``.
(The package is ``fitting``, not ``fit``, so that it never hides the function ``tipcli.fit``.)

Its modules, by concern: ``parameters`` (the free keys), ``observations`` (reading the data),
``distances`` (a point's signed distance to an outline), ``problem`` (the model run at parameter
values and the residuals), ``runs`` (runs here or on the sweep executors), ``optimiser`` (one
start, the weighting stages, several starts), ``uncertainty`` (standard errors, correlations,
the discretisation and Jacobian checks), ``result`` (FitResult, fit.json), ``procedure``
(prepare, fit, run_fit), ``report`` (the files) and ``figure`` (fit.png).
"""
from .distances import signed_distances
from .figure import FitFigure, draw_fit, fit_figure, plot_fit
from .observations import Observations, read_observations
from .optimiser import fit_stages, solve, solve_start, start_points
from .parameters import FreeParameter, parse_free, scenario_value
from .problem import FIT_TOLERANCE, PAPER_DIFF_STEP, Problem, RunFailed, Simulated
from .procedure import AGREE_COST, AGREE_SE, ALIGNMENTS, fit, prepare, run_fit, uses_executor
from .report import fitted_scenario_text, toml_text, write_fit
from .result import MISFIT_DEFINITION, FitResult
from .runs import FitRuns
from .uncertainty import (CORRELATION_LIMIT, SINGULAR_LIMIT, check_jacobian, correlated_covariance, discretisation,
                          newey_west_lags, uncertainty)

__all__ = [
    "AGREE_COST", "AGREE_SE", "ALIGNMENTS", "CORRELATION_LIMIT", "FIT_TOLERANCE", "MISFIT_DEFINITION",
    "PAPER_DIFF_STEP", "SINGULAR_LIMIT", "FitFigure", "FitResult", "FitRuns", "FreeParameter", "Observations",
    "Problem", "RunFailed", "Simulated", "check_jacobian", "correlated_covariance", "discretisation", "draw_fit",
    "fit", "fit_figure", "fit_stages", "fitted_scenario_text", "newey_west_lags", "parse_free", "plot_fit",
    "prepare", "read_observations", "run_fit", "scenario_value", "signed_distances", "solve", "solve_start",
    "start_points", "toml_text", "uncertainty", "uses_executor", "write_fit",
]
