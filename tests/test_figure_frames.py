"""The run's figures from frames made before the data (tipcli/output/plots.py, ``make_frames``):
the same PNG bytes as a figure that makes its own frame, whatever the data need, and no frame
made once the data have arrived."""
from __future__ import annotations

import numpy as np
import pytest

from tipcli import api
from tipcli.output import plots


@pytest.fixture(scope="module")
def figures():
    """A short run's figures, and a copy whose axes need more ticks than a frame makes."""
    from pathlib import Path

    scenario = Path(__file__).resolve().parent.parent / "scenarios" / "fucus.toml"
    result = api.simulate(scenario, ["numerics.points=21", "stop.t_end=0.3"])
    data = plots.run_figures(result.built, result.run)
    wide = plots.run_figures(result.built, result.run)
    h = wide.history
    # a shape change over 6 decades: more minor ticks than a frame makes
    wide.history = {**h, "shape_change": np.logspace(1, -5, len(h["t"]))}
    return data, wide


def draw(data, out, frames=None):
    out.mkdir()
    assert plots.draw_run_figures(data, out, plots.RUN_FIGURES, frames) == []
    return {name: (out / name).read_bytes() for name in plots.RUN_FIGURES}


@pytest.mark.parametrize("which", [0, 1])
def test_figures_from_early_frames_are_the_figures_made_in_one_go(figures, tmp_path, which):
    data = figures[which]
    early = plots.make_frames()
    assert sorted(early) == sorted(plots.RUN_FIGURES)
    made_early = draw(data, tmp_path / "early", early)
    assert early == {}  # each frame was used, once
    in_one_go = draw(data, tmp_path / "one-go")
    for name in plots.RUN_FIGURES:
        assert made_early[name][:8] == b"\x89PNG\r\n\x1a\n" and len(made_early[name]) > 10_000
        assert made_early[name] == in_one_go[name], name


def test_the_wide_history_needs_more_ticks_than_a_frame_makes(figures, tmp_path):
    _, wide = figures
    frames = plots.make_frames(("convergence.png",))
    fig, (upper, _) = frames["convergence.png"]
    made = len(upper.yaxis.minorTicks)
    assert made == plots.FRAME_TICKS["minor"]
    out = tmp_path / "wide"
    out.mkdir()
    assert plots.draw_run_figures(wide, out, ("convergence.png",), frames) == []
    assert len(upper.yaxis.minorTicks) > made  # the axis made what its data needed


def test_no_frame_is_made_once_the_data_are_there():
    assert plots.make_frames(ready=lambda: True) == {}
    calls = []

    def ready():
        calls.append(1)
        return len(calls) > 1  # the data arrive while the first frame is made

    frames = plots.make_frames(ready=ready)
    assert list(frames) == ["convergence.png"]  # the costliest is made first


def test_a_frame_that_fails_is_left_out_and_made_again_by_its_figure(figures, tmp_path, monkeypatch):
    def broken():
        raise RuntimeError("no frame")

    monkeypatch.setitem(plots.FRAMES, "curvature.png", broken)
    frames = plots.make_frames()
    assert "curvature.png" not in frames and "shape.png" in frames
    out = tmp_path / "out"
    out.mkdir()
    problems = plots.draw_run_figures(figures[0], out, plots.RUN_FIGURES, frames)
    assert problems == ["curvature.png not written: RuntimeError: no frame"]
    assert (out / "shape.png").exists() and (out / "convergence.png").exists()
    assert not (out / "curvature.png").exists()


def test_a_figure_that_fails_while_drawing_leaves_the_other_frames_to_be_drawn(figures, tmp_path, monkeypatch):
    data = figures[0]
    alone = draw(data, tmp_path / "alone")
    frames = plots.make_frames()

    def broken(*args):
        raise RuntimeError("cannot draw")

    monkeypatch.setattr(plots, "_curvature_figure", broken)
    out = tmp_path / "out"
    out.mkdir()
    problems = plots.draw_run_figures(data, out, plots.RUN_FIGURES, frames)
    assert problems == ["curvature.png not written: RuntimeError: cannot draw"]
    assert (out / "convergence.png").read_bytes() == alone["convergence.png"]
    assert (out / "shape.png").read_bytes() == alone["shape.png"]


def test_the_run_figures_leave_a_pyplot_session_as_it_was(figures, tmp_path):
    """The run's figures are made without pyplot: in a session that uses pyplot (the Python
    API), its open figures and its backend are as they were, and no figure is left open."""
    code = ("import pickle, sys\n"
            "import matplotlib\nmatplotlib.use('svg')\nimport matplotlib.pyplot as plt\n"
            "mine = plt.figure()\n"
            "from tipcli.output import plots\n"
            "data = pickle.loads(open(sys.argv[1], 'rb').read())\n"
            "problems = plots.draw_run_figures(data, __import__('pathlib').Path(sys.argv[2]))\n"
            "print(problems, plt.get_fignums() == [mine.number], matplotlib.get_backend())\n")
    import pickle
    import subprocess
    import sys

    (tmp_path / "data.pkl").write_bytes(pickle.dumps(figures[0]))
    (tmp_path / "out").mkdir()
    res = subprocess.run([sys.executable, "-c", code, str(tmp_path / "data.pkl"), str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[] True svg"
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(plots.RUN_FIGURES)


def test_a_failing_pyplot_figure_closes_only_what_it_opened(tmp_path):
    """A figure made through pyplot that fails is closed (with any other figure it opened);
    figures that were open before it stay open."""
    from tipcli.output.plots import _plt, draw_figures

    plt = _plt()
    already = plt.get_fignums()  # another test of this process (a docs example) may have left its own open
    before = plt.figure()

    def failing(path):
        plt.figure()
        plt.figure()
        raise RuntimeError("no ink")

    problems = draw_figures((("a.png", failing),), tmp_path)
    assert problems == ["a.png not written: RuntimeError: no ink"]
    assert plt.get_fignums() == already + [before.number]
    plt.close(before)
