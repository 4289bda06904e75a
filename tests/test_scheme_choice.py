"""Which scheme runs (numerics.scheme = "auto", the default) and accuracy requests that say what
ran: the written files, summary.json and the printed report describe the same run; a missed
target is printed; an unreachable one is refused before anything is written."""
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from helpers import run_quietly
from tipcli.cli import app
from tipcli.scenario import load_scenario
from tipcli.extensions.schemes import AUTO_PREFERENCE, SCHEMES, choose_scheme

SCEN = Path(__file__).resolve().parent.parent / "scenarios"
runner = CliRunner()

SCENARIO = """
name = "choice"
[cell]
shape = "hemisphere"
radius = 1.0
turgor = 1.0
wall_thickness = 0.5
[growth_zone]
arc_length = 1.5707963
boundary = "follows-tip"
[wall]
extensibility = {{ profile = "gaussian", scale = 1.0, width = 0.5 }}
flow_coupling = 0.3
[numerics]
{numerics}
[stop]
t_end = 0.05
"""


def scenario(tmp_path, numerics: str) -> Path:
    path = tmp_path / "choice.toml"
    path.write_text(SCENARIO.format(numerics=numerics), encoding="utf-8")
    return path


def test_auto_prefers_a_registered_error_controlled_scheme():
    assert all(name in SCHEMES for name in AUTO_PREFERENCE)
    first = SCHEMES[AUTO_PREFERENCE[0]]
    assert first.error_controlled and first.takes("tolerance")


@pytest.mark.parametrize("numerics, scheme, why", [
    ("", "spectral", "auto: the spectral scheme supports this scenario"),
    ('scheme = "auto"\ntolerance = 1e-7', "spectral", "auto: the spectral scheme"),
    ('dt = 1e-4', "spectral", "auto: the spectral scheme"),  # both take dt (a step cap for the spectral one)
    ('dt = "auto"', "spectral", "auto: the spectral scheme"),
    ('safety = 0.3', "paper", "numerics.safety is an option of the paper scheme only"),
    ('scheme = "paper"', "paper", 'numerics.scheme = "paper" in the scenario'),
    ('scheme = "spectral"', "spectral", 'numerics.scheme = "spectral" in the scenario'),
    ('points = 1281', "paper", "auto: numerics.points = 1281 is more than the spectral scheme takes (1025)"),
    ('points = 1025', "spectral", "auto: the spectral scheme"),
])
def test_the_scheme_that_runs_and_why(tmp_path, numerics, scheme, why):
    sc = load_scenario(scenario(tmp_path, numerics))
    assert sc.numerics.scheme == scheme
    assert why in sc.numerics.scheme_reason
    assert sc.resolved["numerics"]["scheme"] == scheme  # scenario.json records what ran, never "auto"
    if scheme == "spectral":  # the paper scheme's defaults are not part of a spectral run
        assert "safety" not in sc.resolved["numerics"]


def test_choose_scheme_takes_the_scenario_at_its_word():
    assert choose_scheme("paper", ("tolerance",))[0] == "paper"  # the loader then refuses the option
    assert choose_scheme("auto", ("safety", "dt")) == ("paper", "auto: numerics.safety is an option of the "
                                                                 "paper scheme only")


def test_more_points_than_a_scheme_takes_are_refused_only_where_it_was_asked_for(tmp_path):
    """auto runs the next scheme that takes the points; asked for by name, the scheme refuses them."""
    res = runner.invoke(app, ["check", str(scenario(tmp_path, 'scheme = "spectral"\npoints = 1281'))])
    assert res.exit_code == 2
    assert "[numerics.points] scheme 'spectral' takes at most 1025 points, got 1281" in res.output


def test_a_misspelt_scheme_is_refused_with_the_choices(tmp_path):
    res = runner.invoke(app, ["check", str(scenario(tmp_path, 'scheme = "atuo"'))])
    assert res.exit_code == 2
    assert "unknown scheme 'atuo'; did you mean 'auto'?" in res.output and "paper" in res.output


def test_the_shipped_main_job_runs_spectral_and_says_why(tmp_path):
    out = tmp_path / "fucus"
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--no-plots", "--progress", "none",
                              "--set", "stop.t_end=0.3"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scheme"] == "spectral" and summary["scenario"]["numerics"]["scheme"] == "spectral"
    assert summary["scheme_reason"].startswith("auto: the spectral scheme supports this scenario")
    assert any("stepper: spectral" in e and "[auto: " in e for e in summary["effects"])
    assert summary["solver"]["rhs_evaluations"] > 0
    explained = runner.invoke(app, ["explain", str(SCEN / "fucus.toml")])
    assert explained.exit_code == 0 and "auto: the spectral scheme supports this scenario" in explained.output


def test_every_shipped_scenario_says_auto_or_why_not():
    """The shipped scenarios run the spectral scheme through "auto", except one that exists to
    show the paper's own method, and its description says so."""
    from tipcli.scenario.build import build

    for path in sorted(SCEN.glob("*.toml")):
        sc = build(load_scenario(path)).scenario
        if sc.numerics.scheme == "spectral":
            assert sc.numerics.scheme_reason.startswith("auto:"), path
        elif sc.numerics.scheme_reason.startswith("auto:"):  # auto's choice where the solution is not smooth
            assert "the solution is not smooth inside the growth zone at " in sc.numerics.scheme_reason, path
        else:
            assert "paper's own" in sc.description, path


def _accuracy_run(tmp_path, *extra):
    out = tmp_path / "acc"
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--no-plots", "--progress", "none",
                              "--set", "stop.t_end=0.3", "--accuracy", "1e-5", *extra])
    return res, out


def _same_run(out: Path, output: str) -> dict:
    """The written files, summary.json and the printed line all name the same run."""
    summary = json.loads((out / "summary.json").read_text())
    acc = summary["accuracy"]
    assert acc["scheme"] == summary["scheme"] == summary["scenario"]["numerics"]["scheme"]
    assert acc["points"] == summary["points"] == summary["scenario"]["numerics"]["points"]
    assert acc["tolerance"] == summary["scenario"]["numerics"]["tolerance"]
    assert f"accuracy: {acc['scheme']} N = {acc['points']}, tolerance {acc['tolerance']:g} (the written files): " \
           f"estimated error {acc['estimated_error']:.3g}" in output
    last = acc["attempts"][-1]
    assert (last["points"], last["tolerance"], last["estimated_error"]) == (acc["points"], acc["tolerance"],
                                                                            acc["estimated_error"])
    assert f"N = {acc['points']}" in summary["effects"][0] or f"at {acc['points']} " in summary["effects"][0]
    return acc


def test_an_accuracy_that_the_first_try_misses_reports_the_run_it_wrote(tmp_path):
    res, out = _accuracy_run(tmp_path)
    assert res.exit_code == 0, res.output
    acc = _same_run(out, res.output)
    first = acc["attempts"][0]
    assert first["estimated_error"] > 1e-5 and "misses 1e-05" in res.output  # the first try's miss is printed
    assert len(acc["attempts"]) > 1 and acc["met"] and acc["estimated_error"] <= 1e-5
    assert all("cpu_seconds" in a and a["estimated_by"] for a in acc["attempts"])


def test_a_missed_target_is_said_plainly(tmp_path):
    res, out = _accuracy_run(tmp_path, "--max-tries", "1")
    assert res.exit_code == 0, res.output
    acc = _same_run(out, res.output)
    assert not acc["met"] and acc["estimated_error"] > 1e-5 and len(acc["attempts"]) == 1
    assert f"warning: target 1e-05 not met: estimated error {acc['estimated_error']:.3g} at spectral N = " \
           f"{acc['points']}" in res.output
    assert "try --set numerics.points=" in res.output and acc["suggestion"] in res.output
    status = [line for line in res.output.splitlines() if line.startswith("completed:")]
    assert status == ["completed: reached t_end = 0.3 (nondimensional); accuracy target 1e-05 not met"]


@pytest.mark.parametrize("scheme, target, needle", [
    ("spectral", "1e-12", "below what the spectral scheme resolves"),
    ("paper", "1e-9", "would need about N = "),
])
def test_an_unreachable_accuracy_is_refused_before_anything_is_written(tmp_path, scheme, target, needle):
    out = tmp_path / "never"
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--progress", "none",
                              "--set", f"numerics.scheme={scheme}", "--accuracy", target])
    assert res.exit_code == 2, res.output
    assert f"error: accuracy {float(target):g} cannot be reached: " in res.output and needle in res.output
    assert "Traceback" not in res.output and not out.exists()


def test_the_end_condition_is_a_spectral_option_of_the_scenario(tmp_path):
    from tipcli.scenario.build import build

    built = build(load_scenario(scenario(tmp_path, 'end_condition = "outflow"')))
    assert built.scenario.numerics.scheme == "spectral" and built.stepper.eq.end_condition == "outflow"
    assert build(load_scenario(scenario(tmp_path, ""))).stepper.eq.end_condition == "extrapolated"
    res = runner.invoke(app, ["check", str(scenario(tmp_path, 'scheme = "paper"\nend_condition = "outflow"'))])
    assert res.exit_code == 2 and "numerics.end_condition" in res.output and "does not use" in res.output
    res = runner.invoke(app, ["check", str(scenario(tmp_path, 'end_condition = "free"'))])
    assert res.exit_code == 2 and "extrapolated, outflow" in res.output


CASES = Path(__file__).resolve().parent / "stability" / "cases"


@pytest.mark.parametrize("case, place", [("yield-band", "yield front of the wall at s = 1.1"),
                                         ("narrow-ring", "support edge of the extensibility at s = 0.3925"),
                                         ("neck", "support edge of the extensibility at s = 0.96")])
def test_auto_says_which_scheme_runs_where_the_solution_is_not_smooth_and_where(case, place):
    """A yield front: the paper scheme. The support edges of the ring and the neck: the spectral
    scheme, on elements with their boundaries there (tests/test_spectral_elements.py)."""
    from tipcli.scenario.build import build

    built = build(load_scenario(CASES / f"{case}.toml"))
    sc = built.scenario
    if case == "yield-band":
        assert sc.numerics.scheme == "paper" and built.stepper.name == "paper"
        assert sc.numerics.scheme_reason.startswith("auto: the paper scheme, because the solution is not smooth")
        assert sc.resolved["numerics"]["scheme"] == "paper" and sc.resolved["numerics"]["safety"] == 0.5
    else:
        assert sc.numerics.scheme == "spectral" and built.stepper.name == "spectral" and built.stepper.breaks
        assert sc.numerics.scheme_reason.startswith("auto: the spectral scheme, on spectral elements whose "
                                                    "boundaries sit where the solution is not smooth")
    assert place in sc.numerics.scheme_reason
    explained = runner.invoke(app, ["explain", str(CASES / f"{case}.toml")])
    assert explained.exit_code == 0 and place in explained.output


def test_auto_keeps_the_spectral_scheme_for_a_smooth_case_and_for_a_spectral_option():
    from tipcli.scenario.build import build

    assert build(load_scenario(CASES / "zone-shrink.toml")).stepper.name == "spectral"
    kept = build(load_scenario(CASES / "narrow-ring.toml", ["numerics.tolerance=1e-7"]))
    assert kept.stepper.name == "spectral"  # the option says which scheme the scenario was written for


def _run_cli(tmp_path, path, *sets):
    return run_quietly(tmp_path, path, *sets)


def test_a_run_that_misses_its_accuracy_says_so_in_its_final_status_line(tmp_path):
    """The yield band on the spectral scheme at 41 points: its estimate (a coarser run, as its own
    tail is far above the accuracy) misses the default 1e-3 by far more than twice."""
    res, summary = _run_cli(tmp_path, CASES / "yield-band.toml", 'numerics.scheme="spectral"')
    est = summary["error_estimate"]
    assert est["stated_accuracy"] == 1e-3 and est["stated_by"] == "the default accuracy"
    assert est["met"] is False and est["value"] > 2e-3 and "coarser run" in est["basis"]
    assert any("yield front of the wall at s = " in p for p in est["non_smooth"])
    lines = res.output.splitlines()
    assert any(line.startswith("warning: estimated error ") and "misses the stated accuracy 0.001" in line
               for line in lines)
    status = [line for line in lines if line.startswith("completed:")]
    assert status == [f"completed: reached t_end = 0.3 (nondimensional); accuracy 0.001 not met (estimated error "
                      f"{est['value']:.2g}); wall in compression from t = 0 (nondimensional) at s = 1.571 (outside "
                      "the membrane model)"]  # its end, the oblate ellipse's equator (aspect 0.7): tests/test_compression.py


def test_a_resolved_smooth_run_states_its_estimate_without_a_second_run(tmp_path):
    res, summary = _run_cli(tmp_path, SCEN / "fucus.toml", "stop.t_end=0.3")
    est = summary["error_estimate"]
    assert est["met"] is True and est["value"] < 1e-4 and est["basis"].startswith("the scheme's own resolution")
    assert "warning" not in res.output and est["non_smooth"] == []


def test_a_paper_run_estimates_its_error_from_coarser_runs(tmp_path):
    res, summary = _run_cli(tmp_path, CASES / "zone-shrink.toml", 'numerics.scheme="paper"', "stop.t_end=0.2",
                            "numerics.points=21")
    est = summary["error_estimate"]
    assert "Richardson estimate from the runs at N = 11 and 9" in est["basis"] or "N = 11" in est["basis"]
    assert est["value"] > 0 and est["met"] == (est["value"] <= 1e-3)
    assert "tip_speed_difference" in est


def test_a_run_at_the_coarsest_grid_says_it_has_no_estimate(tmp_path):
    """At 9 points (the fewest a scenario takes) there is no coarser run to compare with: the paper
    scheme's run says its error could not be estimated, on stderr and on its status line."""
    res, summary = _run_cli(tmp_path, CASES / "zone-shrink.toml", 'numerics.scheme="paper"', "stop.t_end=0.05",
                            "numerics.points=9")
    est = summary["error_estimate"]
    assert est["value"] is None and est["met"] is None and "coarsest" in est["basis"]
    assert "warning: this run's error could not be estimated" in res.output
    assert "accuracy 0.001 not met (estimated error unknown)" in res.output


def test_the_spectral_ladder_jumps_to_where_the_fall_of_its_error_reaches_the_target():
    from tipcli.accuracy.ladder import SPECTRAL_RUNG, _spectral_points

    assert _spectral_points(17, 0.04, 1e-3, []) == 17 + SPECTRAL_RUNG  # nothing seen yet: one rung
    assert _spectral_points(25, 0.05, 1e-3, [(17, 0.04)]) == 25 + SPECTRAL_RUNG  # not falling: one rung
    # an error that halves from 17 to 25 points: algebraically (order 1.8) it needs about 136
    # points, exponentially 25 + 8 log2(21) = 60; the larger, at most twice the points
    assert _spectral_points(25, 0.021, 1e-3, [(17, 0.042)]) == 50
    # close to the target: the larger prediction with a margin of 1.1
    n, e0, e1, target = 40, 2e-3, 1.2e-3, 1e-3
    p = np.log(e0 / e1) / np.log(n / 30)
    algebraic = n * (e1 / target) ** (1 / p)
    exponential = n + np.log(e1 / target) * 10 / np.log(e0 / e1)
    assert _spectral_points(n, e1, target, [(30, e0)]) == int(np.ceil(1.1 * max(algebraic, exponential)))
    assert max(algebraic, exponential) == algebraic  # a slow fall is algebraic


def test_an_accuracy_request_on_a_neck_goes_past_the_rungs_and_checks_each_try_close_by(tmp_path, monkeypatch):
    """On a neck without the boundary on its outgoing kink's material path (spectral elements,
    converging at about order 1.8 then: docs/model.md section 14) the tries jump to the points the
    error's fall asks for, and a try after a jump is checked against a run four points coarser,
    not against the much coarser try before it."""
    from tipcli.core.spectral import SpectralStepper

    monkeypatch.setattr(SpectralStepper, "_path_applies", lambda self, state: False)
    out = tmp_path / "neck"
    res = runner.invoke(app, ["run", str(SCEN.parent / "tests" / "stability" / "cases" / "neck.toml"), "--out",
                              str(out), "--progress", "none", "--no-plots", "--set", "wall.extensibility.width=0.6",
                              "--accuracy", "1e-3"])
    assert res.exit_code == 0, res.output
    tries = json.loads((out / "summary.json").read_text())["accuracy"]["attempts"]
    points = [t["points"] for t in tries]
    assert points[:2] == [17, 25] and points[2] == 50 and len(points) == 4
    for before, t in zip(tries, tries[1:]):
        coarse = t["points"] - 4 if t["points"] - before["points"] > 8 else before["points"]
        assert f"coarser run (N = {coarse}," in t["estimated_by"], t["estimated_by"]
    # each try's estimate covers its error against 161 points (itself 2e-4 from 241): the error
    # falls slowly here (1.35e-3 at 50 points, 9.3e-4 at 67), and the algebraic check's bound, from
    # runs whose order is not yet the asymptotic one, may not fall with it
    from tipcli.accuracy.ladder import Config, run_config

    case, width = SCEN.parent / "tests" / "stability" / "cases" / "neck.toml", ["wall.extensibility.width=0.6"]
    ref = run_config(case, width, Config("spectral", 161, 1e-9), rules=False)
    assert tries[-1]["estimated_error"] < tries[1]["estimated_error"]
    for t in tries[2:]:
        error = run_config(case, width, Config("spectral", t["points"], t["tolerance"]), rules=False).error_against(ref)
        assert t["estimated_error"] >= error, (t["points"], t["estimated_error"], error)


def test_a_yield_front_caps_the_order_of_the_paper_schemes_estimate_at_one_half():
    """Where kappa_s jumps at a yield front its rms error falls at order 1/2 (docs/model.md
    section 14, "The yield band"): the Richardson estimate takes at most that order there, and
    says why; without the front's place the observed order stands (at most the nominal 2)."""
    import math

    from tipcli.accuracy.ladder import JUMP_ORDER, Config, estimate_error, run_config

    runs = [run_config(CASES / "yield-band.toml", [], Config("paper", n), t_end=0.02, rules=False)
            for n in (41, 21, 11)]
    main, coarse, coarser = runs
    places = main.built.stepper.places()
    assert any(p.cause == "yield front" for p in places)
    capped, how = estimate_error(main, coarse, coarser, places)
    free, how_free = estimate_error(main, coarse, coarser)
    diff = main.error_against(coarse)
    observed = math.log(coarse.error_against(coarser) / diff) / math.log(2.0)
    assert observed > JUMP_ORDER  # the coarse runs alone would claim a faster fall
    assert capped == pytest.approx(diff / (2.0 ** JUMP_ORDER - 1.0), rel=1e-12)
    assert free == pytest.approx(diff / (2.0 ** min(observed, 2.0) - 1.0), rel=1e-12)
    assert capped > free
    assert "at most 0.5: kappa_s jumps at the yield front at s = " in how and "at most the nominal 2" in how_free
