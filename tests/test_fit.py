"""tipcli fit: a round trip from simulated, noisy outlines back to the wall properties, honest
uncertainty (standard errors, a non-identifiable pair), the output files and bad input."""
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import cell_toml
from scipy.interpolate import CubicSpline
from typer.testing import CliRunner

import tipcli
from tipcli import fitting
from tipcli.cli import app
from tipcli.scenario import load_scenario

runner = CliRunner()

TRUTH = {"width": 0.5, "nu": 0.5, "scale": 1.0, "turgor": 1.0}


def scenario(path: Path, **values) -> Path:
    path.write_text(cell_toml(**{**TRUTH, **values}), encoding="utf-8")
    return path


def observed(tmp_path: Path, seed: int = 0, noise: float = 0.005, points: int = 15, **truth) -> Path:
    """Outlines of the true scenario at t = 0.1 and 0.2 (from tipcli.simulate, not the fit's own
    loop), sampled along a smooth curve through them and moved along the normal by noise."""
    truth_file = scenario(tmp_path / "truth.toml", **truth)
    result = tipcli.simulate(truth_file, set={"numerics.tolerance": 1e-7})
    rng = np.random.default_rng(seed)
    rows = []
    for t, r, z in result.outlines:
        if t < 0.05:
            continue
        # the zone's last point and the shank's first may coincide (each region lists it): once
        step = np.concatenate(([1.0], np.hypot(np.diff(r), np.diff(z))))
        r, z = r[step > 0], z[step > 0]
        u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
        mr, mz = np.concatenate((-r[4:0:-1], r)), np.concatenate((z[4:0:-1], z))
        spline = CubicSpline(np.concatenate((-u[4:0:-1], u)), np.column_stack((mr, mz)), axis=0)
        uu = np.linspace(0.0, min(2.0, 0.95 * u[-1]), points)  # on the outline: no extrapolation
        c, d = spline(uu), spline.derivative()(uu)
        normal = np.column_stack((-d[:, 1], d[:, 0])) / np.hypot(d[:, 0], d[:, 1])[:, None]
        p = c + noise * rng.standard_normal(points)[:, None] * normal
        p[0, 0] = 0.0
        rows += [(float(t), float(a), float(b)) for a, b in p]
    data = tmp_path / "obs.csv"
    data.write_text("t,r,z\n" + "".join(f"{t!r},{a!r},{b!r}\n" for t, a, b in rows), encoding="utf-8")
    return data


# ----------------------------------------------------------------------------- pieces


def test_signed_distance_to_a_circle_is_the_radial_offset_positive_outside():
    a = np.linspace(0.0, 0.5 * np.pi, 30)
    r, z = np.sin(a), np.cos(a)
    b = np.array([0.0, 0.3, 0.7, 1.2])
    offset = np.array([0.02, -0.01, 0.005, -0.03])
    d = fitting.signed_distances(r, z, (1 + offset) * np.sin(b), (1 + offset) * np.cos(b))
    np.testing.assert_allclose(d, offset, atol=2e-5)  # a spline through 30 points of the circle


def test_uncertainty_gives_the_least_squares_errors_and_flags_a_degenerate_pair():
    rng = np.random.default_rng(3)
    jac = rng.standard_normal((40, 2))
    fun = 0.1 * rng.standard_normal(40)
    out = fitting.uncertainty(jac, fun, ["a", "b"], np.zeros(2), scaled=True)
    s2 = fun @ fun / 38
    np.testing.assert_allclose(out["standard_errors"], np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)) * s2), rtol=1e-10)
    assert out["identifiable"] and out["statements"] == []
    twin = np.column_stack((jac[:, 0], 2.0 * jac[:, 0] + 1e-6 * jac[:, 1]))
    out = fitting.uncertainty(twin, fun, ["a", "b"], np.zeros(2), scaled=True)
    assert not out["identifiable"]
    assert out["standard_errors"] == [None, None]
    assert any("near-zero singular value" in s and "a" in s and "b" in s for s in out["statements"])
    assert any("correlated" in s for s in out["statements"])


# ----------------------------------------------------------------------------- round trips


def test_round_trip_recovers_two_wall_properties_within_their_standard_errors(tmp_path):
    data = observed(tmp_path, seed=0)
    start = scenario(tmp_path / "start.toml", width=0.6, nu=0.4)  # a perturbed start
    t0 = time.perf_counter()
    result = tipcli.fit(start, data, {"wall.extensibility.width": (0.2, 1.0), "wall.flow_coupling": (0.1, 0.9)},
                        align="none")
    seconds = time.perf_counter() - t0
    for key, truth in (("wall.extensibility.width", 0.5), ("wall.flow_coupling", 0.5)):
        se = result.errors[key]
        assert se is not None and 0 < se < 0.05
        assert abs(result.estimates[key] - truth) < 3 * se, (key, result.estimates[key], se)
    assert result.uncertainty["identifiable"] and result.statements == []
    assert result.sigma["outline"] == pytest.approx(0.005, rel=0.5)  # the noise, estimated from the residuals
    assert result.jacobian_check["relative_difference"] < 0.05  # smooth at the finite-difference step
    assert len(result.per_time) == 2 and all(row["rms_distance"] < 0.02 for row in result.per_time)
    print(f"round trip: {result.runs} runs, {seconds:.1f} s")


def test_an_optimum_on_a_bound_gets_a_profile_interval_beside_the_linearised_one(tmp_path):
    # The data's width is 0.5; the high bound 0.45 holds the optimum on it. The linearised interval
    # passes the bound; the profile likelihood's stops there and, below, where chi2 has risen by
    # four residual variances (faster than the quadratic about the bound says: the valley's floor
    # lies beyond the bound).
    data = observed(tmp_path, seed=0, points=10)
    start = scenario(tmp_path / "start.toml", width=0.44)
    key = "wall.extensibility.width"
    result = fitting.fit(start, data, [f"{key}=0.3:0.45"], align="none", check_discretisation=False)
    assert result.best["active_mask"] == [1]
    prof = result.profiles[key]
    assert prof["high"] == 0.45 and prof["high_at_bound"] and not prof["low_at_bound"]
    low, high = prof["linearised"]
    assert high > 0.45  # the linearised interval is not allowed above the bound
    assert abs(prof["chi2_rise"][0] - prof["chi2_rise_wanted"]) <= 0.05 * prof["chi2_rise_wanted"]
    assert low < prof["low"] < 0.45 and prof["differs"]  # the profile's end differs from the linearised one
    summary = result.summary()
    assert summary["parameters"][key]["profile_interval"] == prof
    assert any("profile-likelihood" in s and "ended at its high bound" in s for s in result.statements)
    assert any("profile-likelihood" in s for s in summary["error_bars"]["include"])


def test_a_product_of_two_parameters_is_reported_as_not_identifiable(tmp_path):
    # Without a yield stress every rate is extensibility x stress, and stress is turgor x geometry:
    # only the product scale x turgor shows in the outlines.
    data = observed(tmp_path, seed=1, points=10, scale=1.2)
    start = scenario(tmp_path / "start.toml")
    result = tipcli.fit(start, data, ["wall.extensibility.scale=0.5:2", "cell.turgor=0.5:2"], align="none")
    assert not result.uncertainty["identifiable"]
    assert result.errors == {"wall.extensibility.scale": None, "cell.turgor": None}
    text = " ".join(result.statements)
    assert "wall.extensibility.scale" in text and "cell.turgor" in text and "cannot be told apart" in text
    product = result.estimates["wall.extensibility.scale"] * result.estimates["cell.turgor"]
    assert product == pytest.approx(1.2, rel=0.02)  # what the data do determine


# ----------------------------------------------------------------------------- the command


def test_fit_command_writes_fit_json_tables_figure_and_a_runnable_scenario(tmp_path):
    data = observed(tmp_path, seed=2, points=10)
    start = scenario(tmp_path / "start.toml", width=0.56)
    out = tmp_path / "fitted"
    res = runner.invoke(app, ["fit", str(start), "--data", str(data), "--free", "wall.extensibility.width=0.2:1",
                              "--out", str(out), "--progress", "none"])
    assert res.exit_code == 0, res.output
    assert "wall.extensibility.width = " in res.output and "results in" in res.output
    summary = json.loads((out / "fit.json").read_text())
    par = summary["parameters"]["wall.extensibility.width"]
    assert par["start"] == 0.56 and par["low"] == 0.2 and par["high"] == 1.0
    assert abs(par["estimate"] - 0.5) < 3 * par["standard_error"]
    assert summary["alignment"] == "shift" and summary["misfit"]["degrees_of_freedom"] == 20 - 1 - 2
    assert summary["provenance"]["command"] and summary["runs"] > 3
    assert [row["t"] for row in summary["residuals_per_time"]] == [0.1, 0.2]
    fitted = load_scenario(out / "scenario.toml")
    assert fitted.resolved["wall"]["extensibility"]["width"] == pytest.approx(par["estimate"], rel=1e-12)
    residuals = (out / "residuals.csv").read_text().splitlines()
    assert residuals[0] == "t [1],r [1],z [1],z_aligned [1],distance [1]" and len(residuals) == 1 + 20
    assert len((out / "fit.csv").read_text().splitlines()) == 3
    assert (out / "fit.png").stat().st_size > 10000
    check = runner.invoke(app, ["check", str(out / "scenario.toml")])
    assert check.exit_code == 0, check.output


@pytest.mark.slow
def test_fit_with_a_tip_speed_series_recovers_the_extensibility_scale(tmp_path):
    truth = tipcli.simulate(scenario(tmp_path / "truth.toml", scale=1.3), set={"numerics.tolerance": 1e-7,
                                                                                   "output.every": 0.05})
    # the true tip speeds at the recorded times (the history has a row at each of them)
    times = np.array([t for t, _, _ in truth.outlines if t > 0])
    v = np.interp(times, truth.history["t"], truth.history["tip_speed"])
    speeds = tmp_path / "speeds.csv"
    speeds.write_text("t,speed\n" + "".join(f"{float(t)!r},{float(s)!r}\n" for t, s in zip(times, v)))
    data = observed(tmp_path, seed=4, points=6, scale=1.3)
    start = scenario(tmp_path / "start.toml")
    result = tipcli.fit(start, data, {"wall.extensibility.scale": (0.5, 2.0)}, tip_speeds=speeds, align="shift")
    assert result.estimates["wall.extensibility.scale"] == pytest.approx(1.3, rel=0.02)
    assert len(result.speed_residuals) == len(times)


# ----------------------------------------------------------------------------- bad input


@pytest.fixture()
def inputs(tmp_path):
    start = scenario(tmp_path / "start.toml")
    data = tmp_path / "obs.csv"
    data.write_text("t,r,z\n" + "".join(f"0.1,{r},{1 - r * r}\n" for r in (0.0, 0.2, 0.4, 0.6)))
    return start, data


def _fails(args, *needles):
    res = runner.invoke(app, ["fit", *map(str, args), "--progress", "none"])
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert "Traceback" not in res.output
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("free, needles", [
    ("wall.extensibilty.width=0.1:1", ("wall.extensibilty.width", "did you mean 'extensibility'")),
    ("wall.extensibility.width=1:0.1", ("low bound must be below",)),
    ("wall.extensibility.width=0.6:0.9", ("the start", "0.5", "outside the bounds")),
    ("wall.extensibility.width=0:1", ("low bound 0 is not a valid value",)),
    ("wall.extensibility.width=a:b", ("must be numbers",)),
    ("wall.extensibility.width", ("KEY=LOW:HIGH",)),
    ("cell.wall_thickness.x=0:1", ("cell.wall_thickness.x",)),
    ("wall.extensibility=0:1", ("is a table", "wall.extensibility.width")),
    ("cell.shape=0:1", ("not a number",)),
])
def test_bad_free_parameters_exit_2_with_one_message(inputs, free, needles):
    start, data = inputs
    _fails([start, "--data", data, "--free", free], str(start), *needles)


@pytest.mark.parametrize("text, needles", [
    ("t,r\n0.1,0\n", ("needs the columns t, r, z",)),
    ("t,r,z\n0.1,0,1\n0.1,x,0.9\n0.1,0.4,0.8\n", ("line 3", "column r", "'x' is not a number")),
    ("t,r,z\n0.1,0,1\n0.1,0.2\n", ("line 3", "2 values for 3 columns")),
    ("t,r,z\n0.1,0.1,1\n0.1,0.2,0.9\n0.1,0.4,0.8\n", ("must start at the axis",)),
    ("t,r,z\n0.1,0,1\n0.1,0.2,0.9\n", ("at least 3",)),
    ("t,r,z\n0.5,0,1\n0.5,0.2,0.9\n0.5,0.4,0.8\n", ("t = 0.5", "t_end = 0.2")),
    ("t,r,z\n", ("no data rows",)),
    ("", ("empty",)),
    ("t,r,z\n0.1,0,1\n0.1,0.2,0.9\n0.1,0.4,0.8\n", ("too few data", "3 observations for 2 free parameters and 1 axial shift ")),
])
def test_malformed_data_exits_2_with_one_message(inputs, tmp_path, text, needles):
    start, _ = inputs
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    free = ["--free", "wall.extensibility.width=0.2:1", "--free", "wall.flow_coupling=0.1:0.9"]
    _fails([start, "--data", bad, *free], "bad.csv", *needles)


def test_missing_data_file_and_bad_scenario_exit_2(inputs, tmp_path):
    start, _ = inputs
    _fails([start, "--data", tmp_path / "none.csv", "--free", "cell.turgor=0.5:2"], "none.csv", "not found")
    bad = tmp_path / "bad.toml"
    bad.write_text(start.read_text().replace("radius = 1.0", "radius = -1.0"))
    _fails([bad, "--data", inputs[1], "--free", "cell.turgor=0.5:2"], "bad.toml", "cell.radius")


# ----------------------------------------------------------------------------- slow


@pytest.mark.slow
def test_standard_errors_cover_the_truth_over_noise_seeds(tmp_path):
    within2 = 0
    total = 0
    for seed in range(8):
        folder = tmp_path / f"s{seed}"
        folder.mkdir()
        data = observed(folder, seed=seed)
        start = scenario(folder / "start.toml", width=0.6, nu=0.4)
        result = tipcli.fit(start, data, ["wall.extensibility.width=0.2:1", "wall.flow_coupling=0.1:0.9"],
                            align="none")
        for key in ("wall.extensibility.width", "wall.flow_coupling"):
            z = abs(result.estimates[key] - 0.5) / result.errors[key]
            assert z < 4, (seed, key, z)
            within2 += z < 2
            total += 1
    assert within2 >= 0.75 * total  # about 95% expected; 75% of 16 leaves room for chance


@pytest.mark.slow
def test_multi_start_on_the_process_pool_agrees(tmp_path):
    data = observed(tmp_path, seed=5, points=10)
    start = scenario(tmp_path / "start.toml", width=0.6)
    result = fitting.fit(start, data, ["wall.extensibility.width=0.3:0.9"], starts=3, workers=2, align="none")
    assert result.starts_agree is True
    assert len(result.starts) == 4  # three starts and the polish of the best
    assert any("starts agree" in s for s in result.statements)
    assert abs(result.estimates["wall.extensibility.width"] - 0.5) < 3 * result.errors["wall.extensibility.width"]


@pytest.mark.slow
def test_the_paper_scheme_gives_the_same_fit_within_errors(tmp_path):
    data = observed(tmp_path, seed=6, points=10)
    start = scenario(tmp_path / "start.toml", width=0.58)
    common = dict(align="none")
    spectral = tipcli.fit(start, data, {"wall.extensibility.width": (0.2, 1.0)}, **common)
    paper = tipcli.fit(start, data, {"wall.extensibility.width": (0.2, 1.0)},
                       set={"numerics.scheme": "paper", "numerics.points": 41}, **common)
    key = "wall.extensibility.width"
    se = max(spectral.errors[key], paper.errors[key])
    assert abs(spectral.estimates[key] - paper.estimates[key]) < 3 * se


# ----------------------------------------------------------------------------- the example data

EXAMPLE = Path(__file__).resolve().parent.parent / "scenarios" / "fit"
DATA_TOLERANCE = 5e-5  # 1% of the points' noise (0.005); the files' six decimals round by 5e-7


def _make_data():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_data", EXAMPLE / "make_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_data_are_the_current_codes_truth_at_their_stated_resolution():
    # Rerun truth.toml at the resolution provenance.json states, draw the same noise, and compare
    # with the shipped files: a change of the code that moves the truth by more than 1% of the
    # noise fails here (then run make_data.py again and say why in the commit).
    md = _make_data()
    record = json.loads((EXAMPLE / "provenance.json").read_text())
    assert record["points"] > load_scenario(EXAMPLE / "cell.toml").numerics.points  # finer than the fit's runs
    assert len(record["commit"]) == 40
    outlines, speeds = md.truth(record["points"], record["tolerance"])
    rows, speed_rows = md.observations(outlines, speeds, seed=record["outlines"]["seed"],
                                       noise=record["outlines"]["noise"],
                                       speed_noise=record["tip_speeds"]["relative_noise"])
    obs = fitting.read_observations(EXAMPLE / "obs.csv", EXAMPLE / "speeds.csv")
    expected = np.array(rows)
    np.testing.assert_allclose(obs.t, expected[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.column_stack((obs.r, obs.z)), expected[:, 1:], rtol=0, atol=DATA_TOLERANCE)
    np.testing.assert_allclose(obs.speed, [v for _, v in speed_rows], rtol=DATA_TOLERANCE / 3.5)
    # The same comparison fails for runs at the fit's resolution (13 points): it can tell.
    coarse, coarse_speeds = md.truth(13, 1e-7)
    wrong = np.array(md.observations(coarse, coarse_speeds, seed=record["outlines"]["seed"])[0])
    assert np.max(np.abs(wrong[:, 1:] - np.column_stack((obs.r, obs.z)))) > 4 * DATA_TOLERANCE


def test_the_example_micrographs_are_drawn_from_the_same_truth(tmp_path):
    pytest.importorskip("skimage")
    from skimage import io

    md = _make_data()
    record = json.loads((EXAMPLE / "provenance.json").read_text())
    outlines, _ = md.truth(record["points"], record["tolerance"], times=md.FRAME_TIMES)
    folder = tmp_path / "micrographs"
    md.micrographs(outlines, folder, seed=record["micrographs"]["seed"], noise=record["micrographs"]["noise"])
    for k in range(1, len(md.FRAME_TIMES) + 1):
        new = io.imread(folder / f"frame-{k}.png").astype(int)
        shipped = io.imread(EXAMPLE / "micrographs" / f"frame-{k}.png").astype(int)
        assert np.max(np.abs(new - shipped)) <= 1, k  # one grey level of rounding


# ----------------------------------------------------------------------------- what the error bars hold


def test_the_sandwich_covariance_grows_with_correlated_neighbours_and_matches_their_true_spread():
    # Residuals of a straight-line fit, each the mean of three neighbouring draws (correlated at
    # lags 1 and 2): the independent-noise error is too small, the sandwich one is about right.
    rng = np.random.default_rng(5)
    n, groups = 60, 4
    x = np.tile(np.linspace(-1, 1, n), groups)
    jac = np.column_stack((np.ones_like(x), x))
    slopes, independent, sandwich = [], [], []
    for _ in range(400):
        e = np.concatenate([np.convolve(rng.standard_normal(n + 2), np.ones(3) / 3, "valid") for _ in range(groups)])
        beta, *_ = np.linalg.lstsq(jac, e, rcond=None)
        res = e - jac @ beta
        slopes.append(beta[1])
        dof = len(e) - 2
        independent.append(math.sqrt(np.linalg.inv(jac.T @ jac)[1, 1] * (res @ res) / dof))
        cov = fitting.correlated_covariance(jac, res, [np.arange(g * n, (g + 1) * n) for g in range(groups)], dof)
        sandwich.append(math.sqrt(cov[1, 1]))
    true = np.std(slopes)
    assert np.mean(independent) < 0.7 * true  # the neighbours' correlation hides from the independent error
    assert np.mean(sandwich) == pytest.approx(true, rel=0.2)
    # independent residuals: the sandwich agrees with the independent-noise error
    e = rng.standard_normal(len(x))
    res = e - jac @ np.linalg.lstsq(jac, e, rcond=None)[0]
    cov = fitting.correlated_covariance(jac, res, [np.arange(g * n, (g + 1) * n) for g in range(groups)], len(x) - 2)
    plain = np.linalg.inv(jac.T @ jac) * (res @ res) / (len(x) - 2)
    assert np.sqrt(np.diag(cov)) == pytest.approx(np.sqrt(np.diag(plain)), rel=0.3)


def test_a_fit_with_speeds_reports_its_two_stages_and_its_error_budget(tmp_path):
    truth = tipcli.simulate(scenario(tmp_path / "truth.toml"), set={"numerics.tolerance": 1e-7})
    times = np.array([0.1, 0.2])
    v = np.interp(times, truth.history["t"], truth.history["tip_speed"]) * np.array([1.01, 0.995])
    speeds = tmp_path / "speeds.csv"
    speeds.write_text("t,speed\n" + "".join(f"{float(t)!r},{float(s)!r}\n" for t, s in zip(times, v)))
    data = observed(tmp_path, seed=7, points=8)
    out = tmp_path / "fitted"
    res = runner.invoke(app, ["fit", str(scenario(tmp_path / "start.toml", width=0.55)), "--data", str(data),
                              "--tip-speed", str(speeds), "--free", "wall.extensibility.width=0.2:1",
                              "--out", str(out), "--no-plots"])  # fit.png: the test of the command above
    assert res.exit_code == 0, res.output
    assert "stage 1/2, iteration 1" in res.output and "stage 2/2, iteration 1" in res.output
    assert "stages: 1. " in res.output and "; 2. reweighted by the sigmas" in res.output
    summary = json.loads((out / "fit.json").read_text())
    one, two = summary["stages"]
    assert one["stage"] == 1 and two["stage"] == 2
    assert one["iterations"] + two["iterations"] == summary["iterations"]
    assert two["start"] == one["estimate"]  # stage 2 goes on from stage 1's optimum
    assert two["sigma_outline"] != pytest.approx(one["sigma_outline"])  # in other weights: its misfit is its own
    par = summary["parameters"]["wall.extensibility.width"]
    budget = par["error_budget"]
    assert par["standard_error"] == pytest.approx(math.hypot(budget["noise"], budget["discretisation"]), rel=1e-12)
    assert budget["noise"] >= budget["noise_if_independent"] > 0
    assert summary["discretisation"]["fine_points"] == 17 and summary["discretisation"]["points"] == 9
    bars = " ".join(summary["error_bars"]["include"])
    assert "discretisation" in bars and "axial shifts" in bars and "correlated" in bars
    assert any("bias of the observed outlines" in x and "rounds a corner" in x for x in summary["error_bars"]["exclude"])


def test_a_combination_the_data_do_not_determine_is_written_the_same_way_every_time():
    """The near-zero direction's sign is arbitrary (the SVD's) and its two weights equal: the
    statement lists equal weights in the keys' order, the first positive, whichever sign comes out."""
    from tipcli.fitting.standard_errors import _near_singular

    rng = np.random.default_rng(3)
    col = rng.normal(size=20)
    other = rng.normal(size=20)
    for sign in (1.0, -1.0):
        jac = np.column_stack([col, sign * col * 2.0, other])
        norms = np.linalg.norm(jac, axis=0)
        _, _, _, weak, said = _near_singular(jac, norms, np.arange(3), ["a.x", "b.y", "c.z"])
        assert weak == {0, 1} and len(said) == 1
        expected = "0.71 a.x - 0.71 b.y" if sign > 0 else "0.71 a.x + 0.71 b.y"
        assert f"the combination {expected} (each key" in said[0], said[0]


def test_an_interrupted_fit_says_where_it_was(tmp_path):
    """Ctrl-C during a fit writes nothing (a fit's results need its standard errors) but ends by
    saying where the optimiser was: its latest iteration's parameters and misfit."""
    import signal
    import subprocess
    import sys

    from helpers import ctrl_c_default

    out = tmp_path / "fit"
    proc = subprocess.Popen([sys.executable, "-m", "tipcli", "fit", str(EXAMPLE / "cell.toml"), "--data",
                             str(EXAMPLE / "obs.csv"), "--free", "wall.extensibility.width=0.2:1", "--free",
                             "wall.flow_coupling=0.1:0.9", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=ctrl_c_default, cwd=tmp_path)
    for line in proc.stderr:  # the second iteration reported, however busy the machine is
        if line.startswith("  iteration 2:"):
            break
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    last = [ln for ln in err.splitlines() if ln.strip()][-1]
    assert last.startswith("interrupted; nothing was written; where it was (iteration "), last
    assert "wall.extensibility.width = " in last and "wall.flow_coupling = " in last and "no standard errors" in last
    if "(iteration 2," in last:  # the line docs/fitting.md prints
        assert ("where it was (iteration 2, misfit 328.532): wall.extensibility.width = 0.385007, "
                "wall.flow_coupling = 0.756066 (not converged, no standard errors)") in last, last
    assert not out.exists()
