"""An interrupt (Ctrl-C, SIGTERM) that lands in a run made for the main run's error estimate or
its cross-check stops the command as interrupted; it is never taken for a run that merely did
not finish (the main run's result would then end completed, exit 0, after the user asked it to
stop)."""
from __future__ import annotations

import json

import pytest

import tipcli
import tipcli.accuracy.ladder as accuracy
from tipcli.paper.runs import checked

SCENARIO = "scenarios/fucus.toml"
PAPER_SCHEME = {"numerics.scheme": "paper", "numerics.points": 11, "stop.t_end": 0.02}


@pytest.fixture
def interrupted_reruns(monkeypatch):
    """The runs the estimate makes end as a run the user interrupted ends (the run loop's own
    handling of KeyboardInterrupt: status "interrupted"); counts them."""
    made = []
    real = accuracy.run_config

    def run_config(*args, **kwargs):
        run = real(*args, **kwargs)
        run.result.status, run.result.stop_reason = "interrupted", "interrupted by the user at t = 0.01"
        made.append(run)
        return run

    monkeypatch.setattr(accuracy, "run_config", run_config)
    return made


def test_an_interrupt_in_the_error_estimates_run_ends_the_run_interrupted(tmp_path, interrupted_reruns):
    res = tipcli.simulate(SCENARIO, overrides=PAPER_SCHEME, out=tmp_path / "r", plots=False)
    assert interrupted_reruns, "the paper scheme's estimate makes a coarser run"
    assert res.status == "interrupted" and res.exit_code == 130
    assert "while its error was estimated" in res.stop_reason
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert summary["error_estimate"]["value"] is None and "interrupted" in summary["error_estimate"]["basis"]
    with pytest.raises(KeyboardInterrupt):  # and the paper's figures stop there
        checked(res, "fucus")


def test_a_coarser_run_that_fails_is_still_only_a_missing_estimate(monkeypatch):
    real = accuracy.run_config

    def run_config(*args, **kwargs):
        run = real(*args, **kwargs)
        run.result.status, run.result.stop_reason = "failed", "the solver failed"
        return run

    monkeypatch.setattr(accuracy, "run_config", run_config)
    res = tipcli.simulate(SCENARIO, overrides=PAPER_SCHEME)
    assert res.status == "completed" and res.exit_code == 0
    assert "the coarser run failed" in res.summary["error_estimate"]["basis"]


def test_an_interrupt_in_the_cross_check_ends_the_run_interrupted(monkeypatch):
    import tipcli.running.loop as run_layer

    real = run_layer.simulate
    made = []

    def simulate(built, *args, **kwargs):
        res = real(built, *args, **kwargs)
        made.append(built.scenario.numerics.scheme)
        if built.scenario.numerics.scheme == "paper":  # the cross-check's run of the other scheme
            res.status, res.stop_reason = "interrupted", "interrupted by the user at t = 0.01"
        return res

    monkeypatch.setattr(run_layer, "simulate", simulate)
    res = tipcli.simulate(SCENARIO, overrides={"stop.t_end": 0.05}, cross_check=True)
    # The main run is the spectral scheme's (it may or may not come through the patched name,
    # as the use case bound it when first imported); the cross-check runs the paper scheme once.
    assert made.count("paper") == 1 and set(made) <= {"spectral", "paper"}, made
    assert res.scheme == "spectral"
    assert res.status == "interrupted" and res.exit_code == 130
    assert "during its cross-check" in res.stop_reason
