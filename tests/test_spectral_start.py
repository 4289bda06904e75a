"""The spectral scheme's initial slopes.

Where the slopes are the unknowns, the end slope q_N = s_N kappa_s(s_N) is one whose rate has no
curvature diffusion (docs/model.md section 11), so whatever error its initial value has stays to
the end of the run. On a smooth outline the slopes start as the outline's own curvature (the
derivative of the angles' interpolant was 9e-4 off in kappa_s at s_N on an oblate tip at 41
points, 1.6e-3 at 161, and runs converged algebraically). Where the initial curvature jumps
inside the zone (a hemisphere's zone onto its cylinder) they start from the angles, and the run's
error estimate says the scheme converges algebraically there."""
import numpy as np
import pytest
from scipy.integrate import quad

from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

def _scenario(name: str, shape: str, zone: str, width: float, t_end: float) -> str:
    """A scenario with a Gaussian extensibility of ``width`` that flows at s_N (flow coupling 0.5)."""
    return "\n".join([
        f'name = "{name}"', 'description = "a tip whose extensibility does not vanish at s_N"',
        'units = "nondimensional"',
        "[cell]", *shape.split(";"), "radius = 1.0", "turgor = 1.0", "wall_thickness = 0.5",
        "[growth_zone]", *([zone] if zone else []), 'boundary = "follows-tip"',
        "[wall]", f'extensibility = {{ profile = "gaussian", scale = 1.0, width = {width} }}', "flow_coupling = 0.5",
        "[numerics]", 'scheme = "spectral"', "[stop]", f"t_end = {t_end}", ""])


OBLATE = _scenario("oblate-flowing-end", 'shape = "ellipse";aspect = 0.7', "", 0.7, 0.05)


def exact_end_curvature(aspect: float, arc: float) -> float:
    """kappa_s at the equator of the quarter ellipse of arc length ``arc``: a / b^2."""
    unit = quad(lambda t: np.hypot(np.cos(t), aspect * np.sin(t)), 0.0, 0.5 * np.pi, epsabs=1e-14)[0]
    a = arc / unit
    return a / (aspect * a) ** 2


@pytest.fixture()
def oblate(tmp_path):
    path = tmp_path / "oblate.toml"
    path.write_text(OBLATE)
    return path


@pytest.mark.parametrize("points", [41, 161])
def test_the_initial_end_slope_is_the_outline_curvature(oblate, points):
    built = build(load_scenario(oblate, [f"numerics.points={points}"]))
    stepper = built.stepper
    assert stepper.eq.slope_form
    exact = exact_end_curvature(0.7, 0.5 * np.pi)
    assert abs(stepper.curvature()[-1] - exact) < 1e-4 * exact


def test_runs_on_an_oblate_tip_with_a_flowing_end_converge_spectrally(oblate):
    finals = []
    for points in (41, 81):
        res = simulate(build(load_scenario(oblate, [f"numerics.points={points}", "numerics.tolerance=1e-9"])))
        assert res.status == "completed"
        finals.append(res)
    coarse, fine = (np.asarray(r.final.geom.kappa_s, dtype=float) for r in finals)
    # the outputs are at uniform arc length: every second point of the 81 is one of the 41
    error = np.sqrt(np.mean((coarse - fine[::2]) ** 2)) / abs(fine[0])
    assert error < 1e-5


# kappa_s jumps from 1 to 0 at s = pi/2, where the hemisphere meets its cylinder
ONTO_THE_CYLINDER = _scenario("onto-the-cylinder", 'shape = "hemisphere"', "arc_length = 2.2", 0.6, 0.1).replace(
    'scheme = "spectral"', 'scheme = "auto"')


def test_an_outline_whose_curvature_jumps_starts_from_its_angles(tmp_path):
    from tipcli.core.spectral import _initial_slopes
    from tipcli.scenario.build import initial_outline

    path = tmp_path / "cylinder.toml"
    path.write_text(ONTO_THE_CYLINDER)
    built = build(load_scenario(path, ['numerics.scheme="spectral"']))
    stepper = built.stepper
    from_angles = stepper.eq.ops.d_odd @ stepper._phi
    assert np.array_equal(stepper._q, from_angles)
    # the outline's own curvature is a step there: far from the angles' slopes
    from_outline = _initial_slopes(initial_outline(built.scenario, 1001), stepper.eq.x)
    assert np.max(np.abs(from_outline - from_angles)) > 0.1 * np.max(np.abs(from_outline))
    assert [p.cause for p in built.initial_places] == ["curvature jump"]
    assert built.initial_places[0].s == pytest.approx(0.5 * np.pi)


def test_the_estimate_of_a_run_from_a_curvature_jump_is_algebraic_and_covers_its_error(tmp_path):
    """The final state is smooth (the wall flows across the jump and smooths it out), so the
    spectral series' own tail (3e-5 and below) does not show the error the start left: the run's
    estimate comes from a coarser run, at first order, and covers the difference from a run at
    twice the points."""
    import json

    from typer.testing import CliRunner

    from tipcli.cli import app

    path = tmp_path / "cylinder.toml"
    path.write_text(ONTO_THE_CYLINDER)
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    est = summary["error_estimate"]
    assert "curvature jump of the initial outline at s = 1.571" in est["non_smooth"][0]
    assert est["basis"].startswith("Richardson estimate") and "converge algebraically" in est["basis"]
    fine = simulate(build(load_scenario(path, ["numerics.points=81", "numerics.tolerance=1e-9"])))
    k41 = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1, usecols=4)
    k81 = np.asarray(fine.final.geom.kappa_s, dtype=float)[::2]
    error = np.sqrt(np.mean((k41 - k81) ** 2)) / abs(k81[0])
    assert error > 1e-4  # the start's error is there to be covered
    assert est["value"] >= error


def test_an_accuracy_request_from_a_curvature_jump_estimates_each_try_at_first_order(tmp_path):
    import json

    from typer.testing import CliRunner

    from tipcli.cli import app

    path = tmp_path / "cylinder.toml"
    path.write_text(ONTO_THE_CYLINDER)
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--no-plots", "--progress", "none",
                                   "--accuracy", "3e-3"])
    assert res.exit_code == 0, res.output
    est = json.loads((out / "summary.json").read_text())["error_estimate"]
    assert "curvature jump of the initial outline" in est["non_smooth"][0]
    assert "with p = 1, since the curvature jump of the initial outline" in est["basis"]
