"""The live rich display and its plain fallback report the run's metrics."""
import io
import re
from pathlib import Path

import pytest
from rich.console import Console

from tipcli.running.progress import PlainProgress, RichProgress, make_progress
from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCEN = Path(__file__).resolve().parent.parent / "scenarios"


def _built():
    return build(load_scenario(SCEN / "steady-convergence.toml", ["numerics.points=21", "stop.t_end=0.3"]))


def test_rich_display_shows_the_metrics_on_a_terminal():
    buf = io.StringIO()
    console = Console(file=buf, force_terminal=True, width=120)
    result = simulate(_built(), callbacks=(RichProgress(console=console),))
    text = buf.getvalue()
    assert "\x1b[" in text  # it really drew with terminal codes
    for label in ("tip speed", "shape change", "error vs analytic", "dt", "wall time left"):
        assert label in text
    assert "completed" in text
    assert result.status == "completed"


def test_plain_lines_when_not_a_terminal():
    buf = io.StringIO()
    simulate(_built(), callbacks=(PlainProgress(stream=buf, interval=0.0),))
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("tipcli: running steady-convergence")
    assert any("tip_speed=" in line and "error=" in line for line in lines)
    assert lines[-1].startswith("tipcli: completed")
    assert "\x1b[" not in buf.getvalue()


def test_auto_mode_picks_plain_without_a_terminal():
    # Under pytest stderr is captured, not a terminal.
    assert isinstance(make_progress("auto"), PlainProgress)
    assert make_progress("none") is None


def test_no_time_left_is_guessed_before_there_is_a_rate():
    from tipcli.running.progress import ETA_MIN_SECONDS, Eta

    eta = Eta(t_end=100.0)
    assert eta.update(0.0, 0.0) is None
    assert eta.update(0.5, 1.0) is None  # a rate, but too early: the first steps are not typical
    assert eta.update(ETA_MIN_SECONDS, 0.5) is None  # 0.5% of t_end: still too early
    eta = Eta(t_end=100.0, smoothing=1.0)
    for wall in range(0, 11):
        left = eta.update(float(wall), 2.0 * wall)  # 2 units of simulated time per second
    assert left == pytest.approx((100.0 - 20.0) / 2.0)
    eta.update(11.0, 22.0)
    assert eta.update(12.0, 100.0) == 0.0


def test_plain_lines_say_time_tip_speed_shape_change_and_time_left_and_no_solver_internals():
    buf = io.StringIO()
    simulate(build(load_scenario(SCEN / "root-hair.toml", ["stop.t_end=0.02", "numerics.points=21"])),
             callbacks=(PlainProgress(stream=buf, interval=0.0),))
    steps = [line for line in buf.getvalue().splitlines() if line.startswith("  t=")]
    assert len(steps) > 2
    for line in steps:
        assert re.fullmatch(r"  t=\S+/0.02 min \(\s*\d+\.\d%\) tip_speed=\S+ um/min shape_change=(-|\S+/min)( error=\S+)? "
                            r"left=(-|\d+ s|\d+ min|\S+ h)", line), line
    assert "step=" not in buf.getvalue() and "rhs_evaluations" not in buf.getvalue()


def test_an_error_controlled_scheme_shows_its_own_metrics_when_verbose():
    """Verbose plain and rich displays of a spectral run show its rhs evaluations, Jacobians and
    coefficient tail; the paper scheme has none of these; without verbose neither shows them."""
    spectral = build(load_scenario(SCEN / "fucus.toml", ["numerics.scheme=spectral", "stop.t_end=0.2"]))
    buf = io.StringIO()
    simulate(spectral, callbacks=(PlainProgress(stream=buf, interval=0.0, verbose=True),))
    steps = [line for line in buf.getvalue().splitlines() if line.startswith("  t=")]
    evaluations = [int(line.split("rhs_evaluations=")[1].split()[0]) for line in steps]
    assert len(steps) > 2 and evaluations == sorted(evaluations) and evaluations[-1] > evaluations[0]
    assert all("jacobians=" in line and "coefficient_tail=" in line for line in steps)
    rich = io.StringIO()
    simulate(build(load_scenario(SCEN / "fucus.toml", ["numerics.scheme=spectral", "stop.t_end=0.2"])),
             callbacks=(RichProgress(console=Console(file=rich, force_terminal=True, width=160), verbose=True),))
    assert "rhs evaluations" in rich.getvalue() and "coefficient tail" in rich.getvalue()
    paper = io.StringIO()
    simulate(_built(), callbacks=(PlainProgress(stream=paper, interval=0.0, verbose=True),))
    assert "rhs_evaluations=" not in paper.getvalue() and "step=" in paper.getvalue()
    quiet, quiet_rich = io.StringIO(), io.StringIO()
    simulate(build(load_scenario(SCEN / "fucus.toml", ["numerics.scheme=spectral", "stop.t_end=0.2"])),
             callbacks=(PlainProgress(stream=quiet, interval=0.0),
                        RichProgress(console=Console(file=quiet_rich, force_terminal=True, width=160))))
    assert "rhs_evaluations" not in quiet.getvalue() and "rhs evaluations" not in quiet_rich.getvalue()
