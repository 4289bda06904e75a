"""The cost a run predicts before it starts, and the runs refused for it."""
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.core.cost import SPECTRAL_VERIFIED_POINTS, paper_cost, spectral_cost
from tipcli.running.cost import PILOT_POINTS, predict_cost
from tipcli.extensions.schemes import SCHEMES
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

runner = CliRunner()
FUCUS = str(Path(__file__).resolve().parent.parent / "scenarios" / "fucus.toml")
WORK = {"solver_steps": 107, "jacobian_evaluations": 4, "lu_decompositions": 25, "rhs_evaluations": 280,
        "collocation_points": 65}


def test_every_shipped_scheme_declares_a_cost_model():
    for name in ("spectral", "paper"):
        assert callable(SCHEMES[name].cost_model)


def test_the_spectral_cost_grows_as_the_cube_of_the_points_and_is_made_of_its_parts():
    small, large = spectral_cost(257, WORK), spectral_cost(513, WORK)
    assert small.steps == large.steps == 107
    assert 0 < small.setup_seconds < small.seconds < large.seconds
    # Jacobians and factorisations are O(m^3), the right-hand sides O(m^2), the rest of a step O(m):
    # doubling the points costs 2 to 8 times as much, and nearly 8 times on large meshes.
    assert 2.0 < (large.seconds - large.setup_seconds) / (small.seconds - small.setup_seconds) < 8.0
    assert 6.0 < spectral_cost(8193, WORK).seconds / spectral_cost(4097, WORK).seconds < 8.0
    more = spectral_cost(513, {**WORK, "jacobian_evaluations": 8})
    assert more.seconds > large.seconds
    assert "107 steps" in large.describe() and "pilot run at 65 points" in large.describe()
    # Beyond the points it was measured to finish, a prediction is a lower bound and says so.
    assert large.beyond is None
    beyond = spectral_cost(SPECTRAL_VERIFIED_POINTS + 256, WORK)
    assert beyond.beyond and beyond.describe().startswith("at least ")
    # Without counts: the set-up and a typical step (what budget multiplies its steps by).
    typical = spectral_cost(41, None)
    assert typical.steps is None and "per time step" in typical.describe()


def test_the_paper_cost_is_its_steps_times_a_step():
    one, many = paper_cost(41, {"steps": 1000}), paper_cost(41, {"steps": 4000})
    assert many.seconds == pytest.approx(4 * one.seconds)
    assert paper_cost(161, {"steps": 1000}).seconds > one.seconds


def test_a_pilot_counts_about_the_work_of_the_run_itself():
    """The error control takes about as many steps at PILOT_POINTS as at the run's points: the
    pilot's counts, and the prediction made of them, are those of the run within a third."""
    from tipcli.running.loop import simulate

    sc = load_scenario(FUCUS, ["numerics.points=161", "numerics.scheme=spectral"])
    built = build(sc)
    cost = predict_cost(sc, built)
    simulate(built)
    counts = built.stepper.counters()
    assert cost.steps == pytest.approx(counts["solver_steps"], rel=0.34)
    assert "pilot run at %d points" % PILOT_POINTS in cost.basis
    own = spectral_cost(161, counts)
    assert cost.seconds == pytest.approx(own.seconds, rel=0.34)


def test_check_prints_the_predicted_cost(tmp_path):
    res = runner.invoke(app, ["check", FUCUS, "--set", "numerics.points=257"])
    assert res.exit_code == 0, res.output
    line = next(l for l in res.output.splitlines() if l.startswith("predicted cost: "))
    assert "of computer time" in line and "steps at" in line and "pilot run" in line


@pytest.mark.parametrize("command", ["check", "run"])
def test_a_large_mesh_is_refused_with_its_prediction_and_the_option_that_allows_it(tmp_path, command):
    out = tmp_path / "out"
    args = [command, FUCUS, "--set", "numerics.points=1025"] + (["--out", str(out)] if command == "run" else [])
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert "[numerics.points]" in res.output and "at 1025 points would take at least" in res.output
    assert "numerics.max_seconds" in res.output and "--max-seconds" in res.output
    assert "Traceback" not in res.output
    assert not out.exists()  # nothing written
    # More points than the scheme can do: the loader's limit where the scheme was asked for by name;
    # auto runs the paper scheme there, whose predicted time refuses this one.
    res = runner.invoke(app, ["check", FUCUS, "--set", "numerics.points=1100", "--set", "numerics.scheme=spectral"])
    assert res.exit_code == 2 and "at most 1025 points" in res.output
    res = runner.invoke(app, ["check", FUCUS, "--set", "numerics.points=1100"])
    assert res.exit_code == 2 and "time steps of the paper scheme at 1100 points" in res.output, res.output


def test_a_budget_allows_what_the_prediction_refuses():
    res = runner.invoke(app, ["check", FUCUS, "--set", "numerics.points=1025", "--set", "numerics.max_seconds=120"])
    assert res.exit_code == 0, res.output
    assert "predicted cost: at least" in res.output
    # Below PILOT_ABOVE points no pilot runs: budget's prediction stands alone.
    res = runner.invoke(app, ["check", FUCUS])
    assert res.exit_code == 0 and "predicted work: " in res.output and "predicted cost:" not in res.output


def test_the_budget_predicts_seconds_with_each_schemes_own_cost_model():
    """check's predicted seconds are the steps times the scheme's cost per step."""
    from tipcli.scenario.budget import predict_seconds

    assert predict_seconds("paper", 161, 1000) == pytest.approx(paper_cost(161, {"steps": 1000}).seconds)
    assert predict_seconds("spectral", 257, 100) == pytest.approx(100 * spectral_cost(257, None).seconds)
    res = runner.invoke(app, ["check", FUCUS, "--set", "numerics.scheme=paper", "--set", "numerics.points=81"])
    assert res.exit_code == 0, res.output
    line = next(l for l in res.output.splitlines() if l.startswith("predicted work: "))
    steps = float(line.split("about ")[1].split(" steps")[0])
    seconds = paper_cost(81, {"steps": steps}).seconds
    assert f"(about {seconds:.3g} s)" in line or f"(about {seconds / 60:.3g} min)" in line

def test_the_pilot_never_runs_plugin_files_a_check_does_not_trust(tmp_path):
    from test_plugin_safety import MARKER_PLUGIN, plugin, scenario, tag

    name, marker = f"p-{tag(tmp_path)}", tmp_path / "ran.txt"
    plugin(tmp_path, MARKER_PLUGIN.format(marker=str(marker), name=name))
    sc = scenario(tmp_path, extensibility=f'{{ profile = "{name}", scale = 2.0 }}', top='plugins = ["plug.py"]')
    res = runner.invoke(app, ["check", str(sc), "--set", "numerics.points=257", "--set", "numerics.scheme=spectral"])
    assert res.exit_code == 0, res.output
    assert not marker.exists()
    assert "predicted cost:" not in res.output  # no pilot: budget's prediction from the steps only


def test_a_run_within_its_prediction_runs(tmp_path):
    out = tmp_path / "run"
    res = runner.invoke(app, ["run", FUCUS, "--set", "numerics.points=161", "--set", "stop.t_end=0.1",
                              "--out", str(out), "--progress", "none", "--no-plots"])
    assert res.exit_code == 0, res.output
    assert (out / "summary.json").is_file() and "error:" not in res.output


ROOT = Path(__file__).resolve().parent.parent
ELEMENT_CASES = ROOT / "tests" / "stability" / "cases"


def _counted(path, sets=()):
    """(the work predicted for the scenario, the layout it was predicted for, the run's counters)."""
    from tipcli.running.loop import simulate

    built = build(load_scenario(path, list(sets) + ['numerics.scheme="spectral"']))
    work, layout = built.work, built.stepper.work_layout()
    simulate(built)
    return work, layout, built.stepper.counters()


@pytest.mark.parametrize("case", ["narrow-ring", "neck"])
def test_an_element_run_is_predicted_at_its_nodes_and_within_twice_its_steps(case):
    """A run on spectral elements costs what its nodes cost (61 or 101 for 41 points), a step
    more than a global one, and takes about ELEMENT_STARTUP_STEPS from its start: the steps
    predicted are the run's within a factor of two, counted, not timed."""
    from tipcli.core.cost import ELEMENT_PER_STEP

    work, layout, counts = _counted(ELEMENT_CASES / f"{case}.toml")
    assert layout["elements"] > 1 and layout["nodes"] == counts["collocation_points"] > 41
    assert 0.5 < counts["solver_steps"] / work.steps < 2.0
    at_nodes = spectral_cost(41, None, layout=layout)
    assert at_nodes.seconds == pytest.approx(spectral_cost(layout["nodes"], None).seconds + ELEMENT_PER_STEP)
    assert work.seconds == pytest.approx(work.steps * at_nodes.seconds) and work.seconds_beyond is None


def test_each_restart_at_a_schedule_breakpoint_is_predicted_as_a_start():
    """beaded.toml's profiles take turns at breakpoints (its first ramp ends at 0.1, then 0.6, 0.7,
    1.2, 1.3 before t = 1.5): its
    integrator starts again at each, as many starts as the prediction counts, and the steps follow
    within a factor of two."""
    work, layout, counts = _counted(ROOT / "scenarios" / "beaded.toml", ["stop.t_end=1.5"])
    assert layout["breakpoints"] == pytest.approx([0.1, 0.6, 0.7, 1.2, 1.3])
    assert counts["restarts"] == len(layout["breakpoints"])
    assert 0.5 < counts["solver_steps"] / work.steps < 2.0


def test_moving_boundaries_are_predicted_as_a_lower_bound_and_check_says_so():
    """Where the boundaries move the steps are not predicted from the initial state: the
    prediction is a lower bound on the steps the run counts, and says why."""
    path = ROOT / "scenarios" / "moving-ring.toml"
    work, layout, counts = _counted(path, ["stop.t_end=0.3"])
    assert layout["moving"] and work.seconds_beyond and "lower" not in work.seconds_beyond
    assert work.steps < counts["solver_steps"]
    res = runner.invoke(app, ["check", str(path), "--trust-plugins", "--set", "stop.t_end=0.3",
                              "--set", 'numerics.scheme="spectral"'])
    assert res.exit_code == 0, res.output
    line = next(l for l in res.output.splitlines() if l.startswith("predicted work: "))
    assert "(at least " in line and "boundaries move" in line


def test_check_does_not_predict_a_run_whose_profiles_stand_in_untrusted():
    """Without --trust-plugins a plugin's profile stands in with the value 0 (nothing grows): the
    steps and time predicted from it would be any run's but this one's, so check says it has not
    predicted them, and --trust-plugins does."""
    import subprocess
    import sys

    path = str(ROOT / "scenarios" / "moving-ring.toml")
    # a process of its own: in this one another test may have run the plugin file already
    res = subprocess.run([sys.executable, "-m", "tipcli", "check", path], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    line = next(l for l in res.stdout.splitlines() if l.startswith("predicted work: "))
    assert "not predicted" in line and "--trust-plugins" in line and " steps (" not in line
    res = runner.invoke(app, ["check", path, "--trust-plugins"])
    line = next(l for l in res.output.splitlines() if l.startswith("predicted work: "))
    assert "stand in" not in line and "steps (at least " in line


def test_a_pilot_of_an_element_run_is_scaled_to_its_nodes_as_a_lower_bound():
    """On spectral elements the steps grow with the nodes (the neck: 327 at 97, 1,107 at 241): a
    pilot's counts at fewer nodes are scaled by the nodes, and the prediction is a lower bound
    that does not refuse the run."""
    from tipcli.running.cost import refusal

    layout = {"nodes": 241, "elements": 2, "moving": False}
    pilot = {"solver_steps": 327, "rhs_evaluations": 900, "jacobian_evaluations": 2, "lu_decompositions": 60,
             "collocation_points": 97}
    cost = spectral_cost(161, pilot, layout=layout)
    assert cost.steps == pytest.approx(327 * 241 / 97)
    assert cost.lower and not cost.beyond and cost.describe().startswith("at least ")
    assert cost.seconds > spectral_cost(161, pilot).seconds  # the run's nodes, not its points
    sc = load_scenario(ELEMENT_CASES / "neck.toml", ["numerics.points=161"])
    assert refusal(sc, cost) is None
    same = spectral_cost(97, pilot, layout={**layout, "nodes": 97})  # at the pilot's own nodes: as counted
    assert same.steps == 327 and same.lower is None
