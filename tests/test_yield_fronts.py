"""The yield band's fronts: where sigma_e = sigma_y, located on the spectral scheme's own
interpolant (``SpectralStepper.yield_fronts``, ``elements.locate_fronts``) against an
independent reference, the paper scheme's three-point curvature on 2001 points of the same
initial ellipse (its fronts there are good to about 1e-7 in s)."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.core import elements, nonsmooth
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASE = Path(__file__).resolve().parent / "stability" / "cases" / "yield-band.toml"


def _linear_fronts(stepper):
    st = stepper.state
    return [p.s for p in nonsmooth.state_places(stepper.evaluate(), st.s, st.time) if p.cause == nonsmooth.YIELD_FRONT]


def test_locate_fronts_finds_the_roots_of_a_smooth_excess_between_nodes():
    x = np.linspace(0.0, 1.0, 11)
    excess = lambda xq: np.cos(5.0 * np.asarray(xq)) - 0.2  # noqa: E731 - two roots in [0, 1]
    roots = [np.arccos(0.2) / 5.0, (2.0 * np.pi - np.arccos(0.2)) / 5.0]
    found = elements.locate_fronts(excess, x, excess(x), np.ones_like(x, dtype=bool))
    assert found == pytest.approx(roots, abs=1e-14)
    rigid = x < 0.55  # the wall cannot flow around the first root: not a front
    assert elements.locate_fronts(excess, x, excess(x), ~rigid) == pytest.approx(roots[1:], abs=1e-14)


def test_the_band_fronts_are_where_the_effective_stress_is_the_yield_stress():
    reference = build(load_scenario(CASE, ['numerics.scheme="paper"', "numerics.points=2001", "stop.t_end=0.001"]))
    ref = _linear_fronts(reference.stepper)
    assert len(ref) == 2
    for points in (21, 41):
        stepper = build(load_scenario(CASE, ['numerics.scheme="spectral"', f"numerics.points={points}"])).stepper
        fronts = stepper.yield_fronts()
        assert len(fronts) == 2
        g, _ = stepper._excess_at(np.array(fronts) / stepper.state.growth_length)
        assert np.max(np.abs(g)) < 1e-12  # on its own interpolant, to round-off
        assert fronts == pytest.approx(ref, abs=1e-5)  # and where the finely resolved shape has them
        # the output grid's linear guess at the same state is much further off
        assert max(abs(a - b) for a, b in zip(_linear_fronts(stepper), ref)) > 10 * max(
            abs(a - b) for a, b in zip(fronts, ref))


def test_no_fronts_without_a_yield_stress():
    stepper = build(load_scenario(CASE, ['numerics.scheme="spectral"', "wall.yield_stress=0.0"])).stepper
    assert stepper.yield_fronts() == []


def test_the_shipped_yield_band_runs_and_says_it_misses_its_accuracy(tmp_path):
    """``tipcli run yield-band``: auto picks the paper scheme because of the fronts, and the run,
    41 points against a kappa_s that jumps, says on its status line that it misses 1e-3."""
    import json

    from typer.testing import CliRunner

    from tipcli.cli import app

    out = tmp_path / "band"
    res = CliRunner().invoke(app, ["run", "yield-band", "--out", str(out), "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scheme"] == "paper"
    assert "yield front of the wall at s = 1.109" in summary["scheme_reason"]
    assert "order 1/2 in the rms curvature where a yield band leaves a jump" in summary["scheme_reason"]
    est = summary["error_estimate"]
    assert est["met"] is False and est["value"] > 2 * est["stated_accuracy"]
    assert "accuracy 0.001 not met" in res.output


@pytest.mark.slow
def test_kappa_s_jumps_where_the_band_closes():
    """The paper scheme at 81 and 161 points (a minute): at t = 0.3 kappa_s rises by more than
    half the pole's curvature within two spacings near s = 1.25, at both resolutions (a steep but
    smooth step would spread over more nodes as they get closer), and no such rise lies
    anywhere else on the zone."""
    from tipcli.running.loop import simulate

    for points in (81, 161):
        built = build(load_scenario(CASE, ['numerics.scheme="paper"', f"numerics.points={points}"]))
        assert simulate(built).status == "completed"
        st = built.stepper.state
        k = built.stepper.evaluate().geom.kappa_s
        rise = k[2:] - k[:-2]  # over two spacings
        i = int(np.argmax(rise))
        assert rise[i] > 0.5 * k[0], (points, rise[i])
        assert 1.2 < st.s[i + 1] < 1.3
        elsewhere = np.abs(st.s[1:-1] - st.s[i + 1]) > 0.1
        assert np.max(np.abs(rise[elsewhere])) < 0.2 * rise[i]
