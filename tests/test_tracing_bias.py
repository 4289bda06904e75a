"""The tracer's bias on the model's own outlines (``tipcli.fitting.tracing``): the shipped
example's true cell drawn without noise and traced, against the fit's run at the truth; the
bias the simulation predicts, taken off, removes most of the misfit where the growth zone meets
the shank (a corner the blur rounds)."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("skimage")

from tipcli import fitting  # noqa: E402
from tipcli.analysis.micrographs import Settings, measure_series, write_outlines  # noqa: E402
from tipcli.fitting import tracing  # noqa: E402

EXAMPLE = Path(__file__).resolve().parent.parent / "scenarios" / "fit"
TRUTH = {"cell.radius": 1.0, "wall.extensibility.width": 0.5, "wall.flow_coupling": 0.5}


def _make_data():
    spec = importlib.util.spec_from_file_location("make_data", EXAMPLE / "make_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def noise_free_frames(md, folder: Path) -> None:
    """The example's six frames as make_data.py draws them, without noise, in 16 bits."""
    from skimage import io

    from tipcli.analysis.micrographs import render_micrograph

    outlines, _ = md.truth(times=md.FRAME_TIMES)
    folder.mkdir()
    u = np.array([np.cos(np.radians(md.ANGLE)), -np.sin(np.radians(md.ANGLE))])
    for k, t in enumerate(md.FRAME_TIMES, start=1):
        r, z, zone = outlines[t]
        curve, u_end = md.true_curve(r, z, zone)
        dense, _ = curve(np.linspace(0.0, u_end, 600))
        dense[0, 0] = 0.0
        img = render_micrograph(dense[:, 0], dense[:, 1], pixel_size=md.PIXEL, shape=(128, 144),
                                pole=tuple(np.array([26.0, 86.0]) + z[0] / md.PIXEL * u), angle=md.ANGLE,
                                blur=1.5, background=0.15)
        io.imsave(folder / f"frame-{k}.png", np.clip(img * 25000, 0, 65535).astype(np.uint16), check_contrast=False)


def test_the_simulated_tracing_bias_takes_off_the_rounded_corner(tmp_path):
    md = _make_data()
    noise_free_frames(md, tmp_path / "frames")
    series = measure_series([tmp_path / "frames"], Settings(pixel_size=md.PIXEL), interval=0.05, start=0.05,
                            units="nondimensional")
    obs_file = write_outlines(series, tmp_path / "outline", overlays=False).path / "obs.csv"
    info = tracing.imaging(obs_file)
    assert info is not None and sorted(info["frames"]) == pytest.approx(list(md.FRAME_TIMES))
    assert tracing.imaging(EXAMPLE / "obs.csv") is None  # outlines not traced by tipcli: nothing to simulate

    problem = fitting.prepare(EXAMPLE / "cell.toml", obs_file, [f"{k}={v * 0.8}:{v * 1.3}" for k, v in TRUTH.items()],
                              set=[f"{k}={v!r}" for k, v in TRUTH.items()])
    sim = problem.simulate(np.array(list(TRUTH.values())))  # the fit's run (13 points) at the truth
    bias = tracing.model_bias(sim.outlines, info, lambda r, z, ro, zo, zone: problem.distances(r, z, ro, zo, None,
                                                                                               zone))
    assert sorted(bias) == sorted(info["frames"])
    dist, _ = problem.raw_residuals(sim)
    taken_off = dist - tracing.bias_at(problem.obs, bias)
    near = np.zeros(len(dist), dtype=bool)  # within 4 px of the zone's end, where the outline turns
    for tk in problem.obs.times:
        sel = np.flatnonzero(problem.obs.t == tk)
        r, z, zone = sim.outlines[float(tk)]
        depth = problem.obs.z[sel][0] - problem.obs.z[sel]
        near[sel] = np.abs(depth - (z[0] - z[zone - 1])) < 4 * md.PIXEL
    assert near.sum() >= 12
    before = np.sqrt(np.mean(dist[near] ** 2)) / md.PIXEL
    after = np.sqrt(np.mean(taken_off[near] ** 2)) / md.PIXEL
    assert before > 0.03, before  # the corner the blur rounds, in px
    assert after < 0.3 * before, (before, after)
    # elsewhere the simulated bias is about a hundredth of a pixel, and taking it off still helps
    elsewhere = tracing.bias_at(problem.obs, bias)[~near] / md.PIXEL
    assert np.sqrt(np.mean(elsewhere ** 2)) < 0.02
    assert np.sqrt(np.mean(taken_off[~near] ** 2)) < 0.6 * np.sqrt(np.mean(dist[~near] ** 2))


def test_the_tracing_term_is_carried_in_quadrature_and_said_where_it_matters():
    import math

    from tipcli.fitting.procedure import _error_budget

    class Keys:
        keys = ["cell.radius", "wall.flow_coupling", "wall.extensibility.scale"]

    unc = {"standard_errors": [1.0, 1.0, None]}
    disc = {"shift": [0.5, 0.0, 0.0], "points": 13, "fine_points": 25}
    se, noise, said = _error_budget(Keys(), unc, disc, True, {"shift": [2.0, 0.1, 3.0], "frames": 6})
    assert se[0] == pytest.approx(math.sqrt(1.0 + 0.25 + 4.0)) and se[1] == pytest.approx(math.hypot(1.0, 0.1))
    assert se[2] is None and noise == [1.0, 1.0, None]
    tracing_said = [s for s in said if "tracing's bias" in s]
    assert len(tracing_said) == 1 and "cell.radius" in tracing_said[0]
    assert "2.0 noise standard errors" in tracing_said[0]
    assert _error_budget(Keys(), unc, disc, True, None)[0][0] == pytest.approx(math.hypot(1.0, 0.5))
