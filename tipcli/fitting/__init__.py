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
start, the weighting stages, several starts), ``standard_errors`` (standard errors, correlations,
the discretisation and Jacobian checks), ``profile`` (profile-likelihood intervals), ``result``
(FitResult, fit.json), ``procedure`` (prepare, fit, run_fit), ``report`` (the files) and ``figure``
(fit.png).

The names below are the package's; each is imported from its module on first use, so that a
worker process that only runs the model (``runs.run_in_worker``) imports no optimiser, report
or figure (scipy.optimize alone is 0.3-1.2 s of a worker's start). No module is named as one
of these names: importing a module sets the package's attribute of its name.
"""

from __future__ import annotations

import importlib


# name -> the module of this package that defines it
_WHERE = {
    **dict.fromkeys(['signed_distances'], 'distances'),
    **dict.fromkeys(['FitFigure', 'FitFigureProcess', 'draw_fit', 'fit_figure', 'fit_figure_process'],
                    'figure'),
    **dict.fromkeys(['Observations', 'read_observations'], 'observations'),
    **dict.fromkeys(['fit_stages', 'solve', 'solve_start', 'start_points'], 'optimiser'),
    **dict.fromkeys(['FreeParameter', 'parse_free', 'scenario_value'], 'parameters'),
    **dict.fromkeys(['FIT_TOLERANCE', 'PAPER_DIFF_STEP', 'Problem', 'RunFailed', 'Simulated'], 'problem'),
    **dict.fromkeys(['AGREE_COST', 'AGREE_SE', 'ALIGNMENTS', 'fit', 'prepare', 'run_fit', 'uses_executor'],
                    'procedure'),
    **dict.fromkeys(['fitted_scenario_text', 'toml_text', 'write_fit'], 'report'),
    **dict.fromkeys(['MISFIT_DEFINITION', 'FitResult'], 'result'),
    **dict.fromkeys(['PROFILE_CORRELATION', 'PROFILE_LEVEL', 'profile_intervals'], 'profile'),
    **dict.fromkeys(['FitRuns'], 'runs'),
    **dict.fromkeys(['CORRELATION_LIMIT', 'SINGULAR_LIMIT', 'check_jacobian', 'correlated_covariance', 'discretisation',
                     'newey_west_lags', 'uncertainty'], 'standard_errors'),
}
__all__ = sorted(_WHERE)


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'tipcli.fitting' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
