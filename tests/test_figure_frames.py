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
    import matplotlib.pyplot as plt

    plots._save = _keeping(plots._save, plt)  # look at the axes after they are drawn
    try:
        assert plots.draw_run_figures(wide, out, ("convergence.png",), frames) == []
    finally:
        plots._save = plots._save.original
    assert len(upper.yaxis.minorTicks) > made  # the axis made what its data needed
    plt.close(fig)


def _keeping(save, plt):
    def keep(fig, path, tight=True):
        close, plt.close = plt.close, lambda *a: None
        try:
            save(fig, path, tight)
        finally:
            plt.close = close

    keep.original = save
    return keep


def test_no_frame_is_made_once_the_data_are_there():
    assert plots.make_frames(ready=lambda: True) == {}
    calls = []

    def ready():
        calls.append(1)
        return len(calls) > 1  # the data arrive while the first frame is made

    frames = plots.make_frames(ready=ready)
    assert list(frames) == ["convergence.png"]  # the costliest is made first
    for fig, _ in frames.values():
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_a_frame_that_fails_is_left_out_and_made_again_by_its_figure(figures, tmp_path, monkeypatch):
    def broken(plt):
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


def test_a_figure_that_fails_while_drawing_leaves_the_other_frames_open(figures, tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    data = figures[0]
    alone = draw(data, tmp_path / "alone")
    open_before = set(plt.get_fignums())
    frames = plots.make_frames()
    waiting = frames["convergence.png"][0]

    def broken(*args):
        raise RuntimeError("cannot draw")

    monkeypatch.setattr(plots, "_curvature_figure", broken)
    out = tmp_path / "out"
    out.mkdir()
    problems = plots.draw_run_figures(data, out, plots.RUN_FIGURES, frames)
    assert problems == ["curvature.png not written: RuntimeError: cannot draw"]
    assert (out / "convergence.png").read_bytes() == alone["convergence.png"]
    assert (out / "shape.png").read_bytes() == alone["shape.png"]
    assert waiting.number not in plt.get_fignums()  # drawn, then closed
    assert set(plt.get_fignums()) == open_before  # the failed figure's frame was closed too
