"""A run's own error estimate covers its error on the hard cases, at the defaults a user gets.

The reference is the paper scheme at 161 points on the yield band (it converges, slowly, there;
docs/stability.md), the spectral scheme at 81 points and tolerance 1e-9 on the smooth zone-shrink
case (where its runs at 41 to 161 points agree to 2e-5), and the spectral scheme on elements at
numerics.points = 81 (121 nodes on the neck, 201 on the ring) and tolerance 1e-9 on the ring and
the neck (within 1.4e-4 and 4e-7 of 241 nodes; the paper
scheme at 161 points is 3e-3 from it at the neck, 6e-2 at its support edge, and converges to it:
tests/test_spectral_elements.py), and on kinked elements at numerics.points = 31 and tolerance 1e-10
on the tent (76 nodes, within 1e-7 of 121: tests/stability/test_kinks.py). The
estimate must be within the factor by which a run is reported as missing its accuracy, and a run
whose actual error misses the accuracy by more than that factor must say so. Each case runs the
reference (half a minute to several minutes): slow validation runs.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tipcli import api
from tipcli.accuracy.ladder import MISS_FACTOR, misses

CASES = Path(__file__).resolve().parent / "cases"
ELEMENTS = ['numerics.scheme="spectral"', "numerics.points=81", "numerics.tolerance=1e-9"]  # 121 and 201 nodes
REFERENCE = {"zone-shrink": ['numerics.scheme="spectral"', "numerics.points=81", "numerics.tolerance=1e-9"],
             "neck": ELEMENTS, "narrow-ring": ELEMENTS,
             "tent": ['numerics.scheme="spectral"', "numerics.points=31", "numerics.tolerance=1e-10"]}


def _curvature(result, x):
    stepper = result.built.stepper
    return stepper.curvature_at(x * result.run.state.growth_length)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["zone-shrink", "neck", "yield-band", "narrow-ring", "tent"])
def test_the_default_run_knows_its_error(case):
    path = CASES / f"{case}.toml"
    run = api.simulate(path)
    ref = api.simulate(path, REFERENCE.get(case, ['numerics.scheme="paper"', "numerics.points=161"]))
    assert run.ok and ref.ok
    x = run.built.stepper.error_grid()
    k_ref = _curvature(ref, x)
    actual = float(np.sqrt(np.mean((_curvature(run, x) - k_ref) ** 2)) / abs(k_ref[0]))
    est = run.summary["error_estimate"]
    assert est["value"] is not None and est["value"] > 0
    assert actual <= MISS_FACTOR * est["value"], (actual, est)  # it covers the error
    if est["met"]:  # a run that says it meets its accuracy does
        assert actual <= est["stated_accuracy"], (actual, est)
    else:  # a run that says it misses is not a blanket alarm, and says so on its status line
        assert est["value"] <= 10 * actual, (actual, est)
        assert misses(est) == (est["value"] > MISS_FACTOR * est["stated_accuracy"])
    if actual > MISS_FACTOR * est["stated_accuracy"]:
        assert misses(est) and est["met"] is False
