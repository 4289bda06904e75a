"""One yield front ahead of a resting end (tests/stability/cases/yield-front.toml): the spectral
scheme follows it with an element boundary of the jump kind (``spectral.followed_front``,
``SpectralStepper.follows_front``). At t = 0 the wall yields from the pole to the front and rests
beyond it to the end of the zone; as the front moves outwards kappa_s jumps there, the yielding
side held at the yield stress (docs/model.md section 14)."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from tipcli.core import elements
from tipcli.core.spectral import followed_front
from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASES = Path(__file__).resolve().parent / "stability" / "cases"
CASE = CASES / "yield-front.toml"


def _run(overrides=(), case=CASE):
    built = build(load_scenario(case, list(overrides)))
    res = simulate(built)
    assert res.status == "completed", res.stop_reason
    return built, res


def _kappa_on(built, x):
    st = built.stepper
    return st.curvature_at(np.asarray(x) * st.state.growth_length)


def test_auto_follows_one_front_ahead_of_a_resting_end():
    built = build(load_scenario(CASE, []))
    stepper = built.stepper
    assert built.scenario.numerics.scheme == "spectral"
    assert stepper.follows_front
    assert [b.kind for b in stepper.breaks] == ["front"]
    x_f = stepper.breaks[0].x - elements.FRONT_INSET  # located on the finely sampled initial outline
    assert followed_front(built.model, built.state) == pytest.approx(x_f, abs=1e-4)  # on 41 points
    # where sigma_e = sigma_y on the initial ellipse (its stresses on 2001 points, paper scheme)
    fine = build(load_scenario(CASE, ['numerics.scheme="paper"', "numerics.points=2001"]))
    ev = fine.stepper.evaluate()
    g = np.asarray(ev.rates.effective_stress) - np.asarray(ev.yield_stress)
    i = np.flatnonzero(np.diff(np.sign(g)))[0]
    s = fine.stepper.state.s
    root = s[i] - g[i] * (s[i + 1] - s[i]) / (g[i + 1] - g[i])
    assert x_f * s[-1] == pytest.approx(root, abs=1e-6)
    reason = built.scenario.numerics.scheme_reason
    assert "boundary moves with the yield front of the wall at s = 0.82" in reason
    assert "rests beyond it to the zone's end" in reason
    assert "front, on the yield front, moving with it" in stepper.describe()["geometry"]  # tipcli explain
    # the cost model counts the front's right-hand sides (each with its Newton), not the plain elements'
    from tipcli.core.cost import FRONT_RHS_SECONDS, spectral_cost

    layout = stepper.work_layout()
    assert layout["fronts"] and layout["nodes"] == stepper.collocation
    plain = spectral_cost(41, None, dict(layout, fronts=False)).seconds
    assert spectral_cost(41, None, layout).seconds > plain + 2.7 * FRONT_RHS_SECONDS


@pytest.mark.parametrize("case, overrides", [
    ("yield-band.toml", []),                                   # two fronts, the end flowing
    ("yield-front.toml", ["wall.yield_stress=0.0"]),           # no front
    ("yield-front.toml", ['cell.aspect=1.3']),                  # prolate: the tip rests, the flank yields
    ("yield-front.toml", ["wall.yield_stress=0.9625"]),         # the front within FRONT_MARGIN of the end
])
def test_no_front_is_followed_but_one_ahead_of_a_resting_end(case, overrides):
    built = build(load_scenario(CASES / case, ['numerics.scheme="spectral"', *overrides]))
    assert followed_front(built.model, built.state) is None
    assert not built.stepper.follows_front
    assert not built.stepper.breaks


def test_the_followed_front_holds_the_yielding_side_at_the_yield_stress():
    built = build(load_scenario(CASE, ["numerics.points=21", "stop.t_end=0.05"]))
    st = built.stepper
    x0 = float(st.eq.fronts()[0])
    while st.state.time < 0.05 * (1 - 1e-12):
        st.step(0.05)
    eq = st.eq
    q = st._q
    phi = eq.ops.int_even @ q
    g = eq.excess_nodes(q, phi, st._s_n, st.state.time)
    flow, band = eq._flow_nodes[0], eq._band_nodes[0]
    assert abs(g[flow]) < 1e-9          # the yielding side at the yield stress
    assert g[band] < -1e-3              # the resting side below it
    assert q[band] - q[flow] > 1e-3     # kappa_s jumps: the resting wall keeps its higher curvature
    assert float(eq.fronts()[0]) > x0 + 0.02  # the front moved outwards
    assert eq.leaves[0] and eq.relative[0] < 0.0  # faster than the wall: the wall leaves the resting band
    assert st.front_entered is None


@pytest.mark.slow
def test_runs_that_follow_the_front_converge_spectrally_to_the_paper_schemes_answer():
    """21 and 31 points agree to 1e-5 rms in kappa_s on 401 points and 1e-6 in tip speed at t = 0.1;
    the paper scheme's tip speed error against them falls with its points."""
    t = ["stop.t_end=0.1"]
    x = np.linspace(0.0, 1.0, 401)
    (b21, r21), (b31, r31) = (_run([*t, f"numerics.points={n}", "numerics.tolerance=1e-9"]) for n in (21, 31))
    k21, k31 = _kappa_on(b21, x), _kappa_on(b31, x)
    # the two runs' fronts agree to 1e-6 in x, and the comparison keeps off the small stretch between them
    f21, f31 = float(b21.stepper.eq.fronts()[0]), float(b31.stepper.eq.fronts()[0])
    assert abs(f21 - f31) < 1e-6
    away = np.abs(x - f31) > 2e-6
    assert np.sqrt(np.mean((k21 - k31)[away] ** 2)) < 1e-5 * abs(k31[0])
    assert r21.tip_speed == pytest.approx(r31.tip_speed, rel=1e-6)
    paper = [_run([*t, 'numerics.scheme="paper"', f"numerics.points={n}"])[1].tip_speed for n in (41, 81)]
    errors = [abs(v / r31.tip_speed - 1.0) for v in paper]
    assert errors[1] < 0.5 * errors[0] and errors[1] < 1e-3


def test_the_default_run_meets_its_accuracy_and_its_estimate_covers_its_error(tmp_path):
    from typer.testing import CliRunner

    from tipcli.cli import app

    out = tmp_path / "front"
    res = CliRunner().invoke(app, ["run", str(CASE), "--out", str(out), "--no-plots", "--progress", "none",
                                   "--set", "stop.t_end=0.1"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    est = summary["error_estimate"]
    assert summary["scheme"] == "spectral" and est["met"] is True
    assert "coarser run" in est["basis"]
    ref, _ = _run(["stop.t_end=0.1", "numerics.points=41", "numerics.tolerance=1e-9"])
    profile = np.genfromtxt(out / "profile.csv", delimiter=",", names=True)
    x = profile["s_1"] / profile["s_1"][-1]
    error = np.sqrt(np.mean((profile["kappa_s_1"] - _kappa_on(ref, x)) ** 2)) / abs(profile["kappa_s_1"][0])
    assert error <= est["value"] < 1e-3
    assert summary["tip_speed"] == pytest.approx(ref.stepper.evaluate().velocity.normal[0], rel=2e-4)


END = ["wall.yield_stress=0.975", "stop.t_end=2.0", "numerics.points=21"]


def test_a_front_that_reaches_the_end_of_the_zone_stops_the_spectral_scheme_with_a_diagnosis():
    built = build(load_scenario(CASE, END + ['numerics.scheme="spectral"']))
    assert built.stepper.follows_front
    res = simulate(built)
    assert res.status == "failed" and res.diagnosis["scheme_limit"] in res.stop_reason
    assert re.search(r"the yield front that the spectral elements follow reached x = s/s_N = 0\.9[78]\d, 0\.0[23]\d "
                     r"from the end of the growth zone", res.stop_reason), res.stop_reason
    assert 'numerics.scheme = "paper"' in res.stop_reason
    assert "running it again" not in res.stop_reason  # the scenario asked for this scheme
    assert built.scenario.numerics.scheme == "spectral" and not built.fell_back


def test_where_auto_chose_it_a_front_that_reaches_the_end_runs_again_on_the_paper_scheme():
    """The limit is the elements' (one front inside the zone), not the cell's: a run whose scheme
    ``auto`` chose is made again from its start on the paper scheme, the same run as one that asks
    for it, and its scheme_reason says why."""
    seen = []

    class Ends:
        def on_start(self, built):
            seen.append(("start", built.scenario.numerics.scheme))

        def on_record(self, monitor, row):
            pass

        def on_end(self, result):
            seen.append((result.status, result.stop_reason))

    built = build(load_scenario(CASE, END))
    assert built.stepper.follows_front
    res = simulate(built, callbacks=(Ends(),))
    assert res.status == "completed", res.stop_reason
    assert built.scenario.numerics.scheme == "paper" and type(built.stepper).__name__ == "PaperStepper"
    reason = built.scenario.numerics.scheme_reason
    assert reason.startswith("auto: the paper scheme, because the spectral scheme stopped at t = ")
    assert "the yield front that the spectral elements follow reached x = s/s_N = 0.9" in reason
    assert 'numerics.scheme = "paper"' not in reason  # the advice was taken
    assert built.fell_back == reason and built.notes[0] == reason
    assert built.scenario.resolved["numerics"]["scheme"] == "paper"
    assert built.budget._before > 0  # the command's budget counts the first run's seconds too
    assert [s[0] for s in seen] == ["start", "failed", "start", "completed"]
    assert seen[0][1] == "spectral" and seen[2][1] == "paper"
    assert seen[1][1].endswith("; running it again from its start on the paper scheme")
    paper = build(load_scenario(CASE, END + ['numerics.scheme="paper"']))
    direct = simulate(paper)
    assert res.state.time == direct.state.time and res.state.steps == direct.state.steps
    np.testing.assert_array_equal(res.final.geom.kappa_s, direct.final.geom.kappa_s)


def test_tipcli_run_says_that_it_ran_again_on_the_paper_scheme(tmp_path):
    from typer.testing import CliRunner

    from tipcli.cli import app

    out = tmp_path / "again"
    res = CliRunner().invoke(app, ["run", str(CASE), "--out", str(out), "--no-plots", "--progress", "none"]
                             + [a for item in END for a in ("--set", item)])
    assert res.exit_code == 0, res.output
    assert "the run was made again from its start on the paper scheme" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scheme"] == "paper" and summary["status"] == "completed"
    assert "stopped at t = " in summary["scheme_reason"] and summary["notes"][0] == summary["scheme_reason"]
    assert summary["error_estimate"]["value"] is not None  # the paper scheme's own estimate, from its coarser runs


@pytest.mark.slow
def test_a_front_the_wall_turns_to_enter_stops_the_run_with_a_diagnosis():
    """Where growth comes to a halt the front stops outrunning the wall (here at t = 0.95 at 41
    points): the boundary's kind is no longer the wall's, so the run stops and says what to run."""
    over = ["cell.aspect=0.819", "wall.flow_coupling=0.783",
            'wall.extensibility={ profile = "gaussian", scale = 1.0, width = 1.043 }', "wall.yield_stress=0.7937",
            "stop.t_end=1.0", 'numerics.scheme="spectral"']  # (auto runs it again on the paper scheme)
    built = build(load_scenario(CASE, over))
    assert built.stepper.follows_front
    res = simulate(built)
    assert res.status == "failed"
    assert "stopped moving out into the resting wall faster than the wall moves" in res.stop_reason
    assert 'numerics.scheme = "paper"' in res.stop_reason
    assert 0.9 < built.stepper.front_entered < 1.0


def test_an_accuracy_request_goes_on_on_the_paper_scheme_after_the_front_is_lost(tmp_path):
    """``--accuracy``: a spectral try that stops at the followed front's limit is followed by the
    paper scheme's tries; its miss says how many points its order (1/2 at the front) would need."""
    import math

    from typer.testing import CliRunner

    from tipcli.cli import app

    out = tmp_path / "acc"
    sets = ["wall.yield_stress=0.975", "stop.t_end=2.0"]
    res = CliRunner().invoke(app, ["run", str(CASE), "--out", str(out), "--no-plots", "--progress", "none",
                                   "--accuracy", "1e-3", "--max-tries", "2"]
                             + [a for item in sets for a in ("--set", item)])
    assert res.exit_code == 0, res.output
    acc = json.loads((out / "summary.json").read_text())["accuracy"]
    first, second = acc["attempts"]
    assert first["scheme"] == "spectral" and first["status"] == "failed"
    assert "stopped at a limit of its own discretisation" in res.output
    assert second["scheme"] == "paper" and second["status"] == "completed" and acc["scheme"] == "paper"
    assert acc["met"] is False
    needed = 1 + math.ceil((acc["points"] - 1) * (acc["estimated_error"] / 1e-3) ** 2)
    assert acc["suggestion"].startswith(f"no practical number of points: about N = {needed:.2g} at the order 0.5 "
                                        "its estimate took (about ")
    assert acc["suggestion"].endswith(" at this run's cost, with steps growing like (N - 1)^2)")
    assert f"it needs {acc['suggestion']}" in res.output


HALT = ["cell.aspect=0.818", "wall.flow_coupling=0.843",
        'wall.extensibility={ profile = "gaussian", scale = 1.0, width = 0.651 }', "wall.yield_stress=0.7279",
        "stop.t_end=1.0"]


def test_a_tip_speed_near_a_halt_says_how_uncertain_it_is_and_the_tolerance_that_fixes_it(tmp_path):
    """Growth nearly stops (the tip speed falls 670 times by t = 1): kappa_s stays within 1e-6, but
    the final speed's relative error is the time integration's (1.1% at tolerance 1e-6). A run
    whose scenario sets that tolerance says so with the tolerance that brings it below 1%, and that
    tolerance does; the default, whose tolerance is tipcli's, is made again at it
    (tests/test_tip_speed_tolerance.py)."""
    from helpers import run_quietly

    res, summary = run_quietly(tmp_path, CASE, *HALT, "numerics.tolerance=1e-6", name="halt")
    speed = summary["error_estimate"]["tip_speed_uncertainty"]
    match = re.search(r"note: the tip speed has fallen to 1/(\d+) of its largest by the end, and the time "
                      r"integration's tolerance 1e-06 leaves it uncertain by about [\d.]+%.*numerics\.tolerance = "
                      r"(1e-0\d) brings that below 1%", res.output.replace("\n", " "))
    assert match, res.output
    assert 500 < int(match.group(1)) < 900 and speed > 0.01 and "refined_from" not in summary
    assert any(note.startswith("the tip speed has fallen to 1/") for note in summary["notes"])
    _, tight = _run(HALT + ["numerics.tolerance=1e-9"])
    actual = abs(summary["tip_speed"] / tight.tip_speed - 1.0)
    assert 0.005 < actual <= speed  # it was 1.1% off, and said so
    better, better_summary = run_quietly(tmp_path, CASE, *HALT, f"numerics.tolerance={match.group(2)}", name="better")
    assert "the tip speed has fallen" not in better.output
    assert abs(better_summary["tip_speed"] / tight.tip_speed - 1.0) <= better_summary["error_estimate"][
        "tip_speed_uncertainty"] <= 0.01
    default, default_summary = run_quietly(tmp_path, CASE, *HALT, name="default")
    made = default_summary["refined_from"]["runs"]
    assert [r["made_again"].get("tolerance") for r in made] == [float(match.group(2))]
    assert default_summary["tip_speed"] == pytest.approx(better_summary["tip_speed"], rel=1e-12)
