"""Analysis commands: the anisotropy space (Fig. 11), reference outlines, and inferring wall
properties from a measured steady outline (round trip and noise)."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tipcli.analysis.anisotropy import implied_flow_coupling, in_transverse_wedge, region
from tipcli.analysis.infer import infer
from tipcli.common.outlines import shape_distance
from tipcli.cli import app
from tipcli.core.steady import steady_extensibility, steady_shape, steady_yield_stress
from tipcli.core.validation import GROWTH_LENGTH, fig7_flow_coupling

ROOT = Path(__file__).resolve().parent.parent
SCEN = ROOT / "scenarios"
runner = CliRunner()
QUICK = ["--set", "numerics.points=21", "--set", "stop.t_end=0.3", "--progress", "none", "--no-plots"]


def cli(*args):
    res = runner.invoke(app, [str(a) for a in args])
    return res


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Small real runs: a graded transverse wall (fig9), a Hill wall (nitella), fucus."""
    base = tmp_path_factory.mktemp("runs")
    out = {}
    for name in ("fig9", "nitella", "fucus"):
        res = cli("run", SCEN / f"{name}.toml", "--out", base / name, *QUICK)
        assert res.exit_code == 0, res.output
        out[name] = base / name
    return out


def read_rows(path):
    from tipcli.output.columns import read_rows as rows_by_name  # headers "name [unit]"

    return rows_by_name(path)[0]


def profile(run_dir):
    from tipcli.output.columns import read_columns

    return read_columns(run_dir / "profile.csv")


# ----------------------------------------------------------------------------- anisotropy space


def test_regions_of_the_anisotropy_plane():
    S = np.array([0.2, 0.2, 0.2, 0.2, -0.1, -0.1, -0.1, 0.0, 0.0, 0.3])
    A = np.array([0.6, 0.2, 0.1, -0.3, -0.3, -0.05, 0.2, 0.0, 0.4, 5.0])
    assert list(region(S, A)) == ["transverse", "transverse", "negative-nu", "full", "transverse",
                                  "negative-nu", "full", "transverse", "full", "transverse"]
    # Eq. 11 inverts Eq. 17 inside the wedge: nu in [0, 1).
    nu = np.array([0.0, 0.25, 0.5, 0.9])
    S = np.array([0.1, 0.2, 0.3, -0.1])
    A = S * (1 + nu) / (1 - nu)
    assert np.allclose(implied_flow_coupling(S, A), nu)
    assert in_transverse_wedge(S, A).all()


def test_anisotropy_command_plots_runs_and_observed_cells(runs, tmp_path):
    obs = tmp_path / "observed.csv"
    obs.write_text("# name,S,A from the literature\nname,S,A\nroot hair,0.25,0.9\nNitella,0.33,-0.6\n")
    out = tmp_path / "fig" / "fig11"
    res = cli("anisotropy", runs["fig9"], runs["nitella"], runs["fucus"], "--observed", obs, "--out", out)
    assert res.exit_code == 0, res.output
    assert (out / "anisotropy.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = read_rows(out / "anisotropy.csv")
    assert set(rows[0]) == {"curve", "kind", "s", "S", "A", "nu_implied", "region"}
    by = {}
    for row in rows:
        by.setdefault((row["curve"], row["kind"]), []).append(row)
    # fig9's points are S and A of its profile.csv and lie on Eq. 17 with its own flow coupling.
    p = profile(runs["fig9"])
    fig9 = by[("fig9", "run")]
    assert len(fig9) == len(p["s"])
    S = np.array([float(r["S"]) for r in fig9])
    A = np.array([float(r["A"]) for r in fig9])
    assert np.allclose(S, (p["sigma_theta"] - p["sigma_s"]) / (p["sigma_theta"] + p["sigma_s"]))
    assert np.allclose(A, (p["eps_theta"] - p["eps_s"]) / (p["eps_theta"] + p["eps_s"]))
    nu = p["flow_coupling"]
    assert np.allclose(A, S * (1 + nu) / (1 - nu), atol=1e-9)
    assert {r["region"] for r in fig9} == {"transverse"}
    # The observed cells are labelled points, classified.
    assert by[("root hair", "observed")][0]["region"] == "transverse"
    assert by[("Nitella", "observed")][0]["region"] == "full"
    assert ("isotropic wall (nu = 1/2): A = 3S", "line") in by
    line = by[("isotropic wall (nu = 1/2): A = 3S", "line")]
    assert all(abs(float(r["A"]) - 3 * float(r["S"])) < 1e-9 for r in line)
    assert "nitella: 21 growing points" in res.output and "20 outside" in res.output


def test_observed_cells_from_a_spreadsheet_with_a_byte_order_mark(runs, tmp_path):
    obs = tmp_path / "observed.csv"
    obs.write_text("\ufeffname,S,A\nroot hair,0.25,0.9\n", encoding="utf-8")  # a spreadsheet's "CSV UTF-8"
    out = tmp_path / "fig"
    res = cli("anisotropy", runs["fig9"], "--observed", obs, "--out", out)
    assert res.exit_code == 0, res.output
    rows = [r for r in read_rows(out / "anisotropy.csv") if r["kind"] == "observed"]
    assert [(r["curve"], r["region"]) for r in rows] == [("root hair", "transverse")]


def test_points_that_do_not_grow_are_skipped(runs, tmp_path):
    # fucus: the cos2 extensibility of width 1 vanishes at the end of the growth zone.
    out = tmp_path / "f"
    res = cli("anisotropy", runs["fucus"], "--out", out)
    assert res.exit_code == 0, res.output
    rows = [r for r in read_rows(out / "anisotropy.csv") if r["kind"] == "run"]
    p = profile(runs["fucus"])
    assert p["eps_s"][-1] == 0 and p["eps_theta"][-1] == 0
    assert len(rows) == len(p["s"]) - 1 and "(1 skipped)" in res.output
    assert all(np.isfinite(float(r["A"])) for r in rows)


def test_hill_wall_lies_outside_the_transversely_isotropic_wedge(runs):
    """The paper's argument for Nitella and Hydrodictyon: A < 0 where S > 0 needs full anisotropy."""
    p = profile(runs["nitella"])
    S = (p["sigma_theta"] - p["sigma_s"]) / (p["sigma_theta"] + p["sigma_s"])
    A = (p["eps_theta"] - p["eps_s"]) / (p["eps_theta"] + p["eps_s"])
    away = slice(1, None)  # the pole: S = A = 0 for every wall
    assert abs(S[0]) < 1e-9 and abs(A[0]) < 1e-9
    assert np.all(S[away] > 0) and np.all(A[away] < 0)
    assert not in_transverse_wedge(S[away], A[away]).any()
    assert np.all(np.abs(implied_flow_coupling(S[away], A[away])) > 1)  # no nu in (-1, 1) reaches them
    # MODEL section 7: A = ((F + 2H) sig_t - (G + 2H) sig_s) / (F sig_t + G sig_s), nitella's F, G, H.
    F, H = 0.5, 0.5
    G = 0.5 + 2.0 * p["s"] / p["s"][-1]
    expect = ((F + 2 * H) * p["sigma_theta"] - (G + 2 * H) * p["sigma_s"]) / (F * p["sigma_theta"] + G * p["sigma_s"])
    assert np.allclose(A, expect, atol=1e-9)


def test_anisotropy_errors_exit_2(tmp_path, runs):
    res = cli("anisotropy", tmp_path, "--out", tmp_path / "x")
    assert res.exit_code == 2 and "profile.csv" in res.output
    bad = tmp_path / "obs.csv"
    bad.write_text("cell,S\na,0.1\n")
    res = cli("anisotropy", runs["fig9"], "--observed", bad, "--out", tmp_path / "x")
    assert res.exit_code == 2 and "name,S,A" in res.output
    assert not (tmp_path / "x").exists()  # the claimed folder is given up when nothing is written
    res = cli("anisotropy", runs["fig9"], "--out", tmp_path / "x.png")
    assert res.exit_code == 2 and "give a folder" in res.output


# ----------------------------------------------------------------------------- reference outlines


def test_shape_distance_of_two_spheres_aligned_at_the_pole():
    t = np.linspace(0, 0.75 * np.pi, 3001)
    ref_r, ref_z = np.sin(t), np.cos(t)           # radius 1, pole at z = 1, reaching below the equator
    q = np.linspace(0, 0.5 * np.pi, 41)
    r, z = 1.1 * np.sin(q), 5.0 + 1.1 * np.cos(q)  # radius 1.1, pole at z = 6.1
    d = shape_distance(r, z, ref_r, ref_z)
    assert d["pole_shift"] == pytest.approx(5.1) and d["beyond_reference"] == 0
    # Aligned at the pole the reference centre is at (0, 5.1): the distance is |p - centre| - 1.
    dist = np.hypot(r, z - 5.1) - 1.0
    assert d["distance"] == pytest.approx(np.max(dist), abs=1e-6)
    assert d["at_s"] == pytest.approx(1.1 * 0.5 * np.pi, rel=1e-3)
    assert shape_distance(ref_r, ref_z, ref_r, ref_z)["distance"] == pytest.approx(0.0, abs=1e-12)
    # Points past the end of a shorter reference are left out, not measured to its end point.
    quarter = t <= 0.5 * np.pi
    d = shape_distance(r, z, ref_r[quarter], ref_z[quarter])
    assert d["beyond_reference"] > 0 and d["compared_points"] + d["beyond_reference"] == len(r)


def test_reference_outline_overlay_and_distance(tmp_path):
    work = tmp_path / "cell"
    work.mkdir()
    shutil.copy(SCEN / "fucus.toml", work / "fucus.toml")
    # The run's own initial outline (from outline.csv at t = 0) as the reference.
    res = cli("run", work / "fucus.toml", "--out", tmp_path / "r0", *QUICK)
    assert res.exit_code == 0, res.output
    rows = [r for r in read_rows(tmp_path / "r0" / "outline.csv") if float(r["t"]) == 0.0]
    (work / "initial.csv").write_text("r,z\n" + "".join(f"{r['r']},{r['z']}\n" for r in rows))
    dist = {}
    for t_end in (0.001, 1.0):
        out = tmp_path / f"ref-{t_end}"
        plots = [] if t_end == 1.0 else ["--no-plots"]
        res = cli("run", work / "fucus.toml", "--out", out, "--set", "numerics.points=21", "--set",
                  f"stop.t_end={t_end}", "--set", 'output.reference_outline="initial.csv"', "--progress", "none",
                  *plots)
        assert res.exit_code == 0, res.output
        summary = json.loads((out / "summary.json").read_text())
        ref = summary["reference_outline"]
        assert ref["file"] == "initial.csv" and ref["compared_points"] == 21 and "pole" in ref["definition"]
        assert summary["shape_distance"] == ref["distance"]
        dist[t_end] = summary["shape_distance"]
    assert dist[0.001] < 0.005      # the same outline, moved for 0.001 time units
    assert dist[1.0] > 0.1          # the tip has grown out of the sphere
    assert (tmp_path / "ref-1.0" / "shape.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Without the key, summary.json has no shape distance.
    assert "shape_distance" not in json.loads((tmp_path / "r0" / "summary.json").read_text())


def test_bad_reference_outline_is_a_scenario_error(tmp_path):
    shutil.copy(SCEN / "fucus.toml", tmp_path / "fucus.toml")
    (tmp_path / "bad.csv").write_text("x,y\n0,1\n1,0\n")
    (tmp_path / "offaxis.csv").write_text("r,z\n0.1,1\n0.5,0.8\n1,0\n")
    for name, message in (("missing.csv", "not found"), ("bad.csv", "needs columns r, z"),
                          ("offaxis.csv", "start at the pole")):
        res = cli("check", tmp_path / "fucus.toml", "--set", f'output.reference_outline="{name}"')
        assert res.exit_code == 2, res.output
        assert "[output.reference_outline]" in res.output and message in res.output


# ----------------------------------------------------------------------------- inference


@pytest.fixture(scope="module")
def steady():
    """The Fig. 7 analytic steady tip (nondimensional: P = 1, delta = 0.5, U = 1, sigma_y = half the
    smallest effective stress) and the extensibility that makes it translate."""
    shape = steady_shape(lambda s: fig7_flow_coupling(s), GROWTH_LENGTH, points=4001)
    sigma_y = steady_yield_stress(shape, 1.0, 0.5, 0.5)
    return shape, steady_extensibility(shape, 1.0, 1.0, 0.5, sigma_y)


def measured(shape, points=151, shank=1.0, noise=0.0, seed=0):
    """The steady outline as a measurement would give it: dome and some shank, noise normal to it."""
    s = np.linspace(0.0, shape.growth_length, points)
    r, z = shape.outline_at(s)
    phi = np.interp(s, shape.s, shape.phi)
    h = s[1] - s[0]
    m = int(shank / h)
    r = np.concatenate((r, np.full(m, r[-1])))
    z = np.concatenate((z, z[-1] - h * np.arange(1, m + 1)))
    phi = np.concatenate((phi, np.full(m, np.pi / 2)))
    r[0] = 0.0
    if noise:
        e = noise * np.random.default_rng(seed).standard_normal(len(r))
        r, z = r + e * np.sin(phi), z + e * np.cos(phi)  # sin(phi) = 0 at the pole: r stays 0
    return r, z


def write_outline(path, r, z):
    np.savetxt(path, np.column_stack((r, z)), delimiter=",", header="r,z", comments="", fmt="%.12g")


@pytest.mark.slow
def test_round_trip_steady_shape_through_infer_and_run(steady, tmp_path):
    """Analytic steady tip -> infer -> run from a hemisphere -> the same tip, within 1% of its radius."""
    shape, ext = steady
    write_outline(tmp_path / "tip.csv", *measured(shape))
    out = tmp_path / "inferred"
    res = cli("infer", tmp_path / "tip.csv", "--tip-speed", "1", "--turgor", "1", "--wall-thickness", "0.5",
              "--units", "nondimensional", "--initial", "hemisphere", "--points", "21", "--out", out)
    assert res.exit_code == 0, res.output
    assert {"scenario.toml", "flow_coupling.csv", "extensibility.csv", "outline.csv", "measured.csv",
            "summary.json", "infer.png", "profile.csv"} <= {p.name for p in out.iterdir()}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["smoothing"]["method"] == "auto" and summary["smoothing"]["smoothing_length"] > 0
    # s_N found where the outline comes within 0.25 deg of the axis direction (the analytic tip
    # approaches its cylinder so slowly that its true end, pi/2, cannot be told from the shape).
    end = np.interp(0.5 * np.pi - np.radians(0.25), shape.phi, shape.s)
    assert summary["growth_length"] == pytest.approx(end, abs=5e-3)
    from tipcli.output.columns import read_columns

    nu = read_columns(out / "flow_coupling.csv")
    assert np.max(np.abs(nu["value"] - fig7_flow_coupling(nu["s"]))) < 2e-3
    phi = read_columns(out / "extensibility.csv")
    truth = np.interp(phi["s"], shape.s, ext)
    assert np.max(np.abs(phi["value"] - truth)) < 0.01 * truth.max()
    assert summary["yield_stress"] == pytest.approx(steady_yield_stress(shape, 1.0, 0.5, 0.5), rel=1e-3)
    # The inferred scenario, started from a hemisphere, grows back into the measured tip.
    run_dir = tmp_path / "run"
    res = cli("run", out / "scenario.toml", "--out", run_dir, "--progress", "none", "--no-plots")
    assert res.exit_code == 0, res.output
    result = json.loads((run_dir / "summary.json").read_text())
    assert result["shape_distance"] < 0.01 * shape.r[-1]
    assert result["tip_speed"] == pytest.approx(1.0, rel=0.02)


def test_inferred_profiles_degrade_gracefully_with_noise(steady):
    """Noise normal to the outline, as a fraction of the tip radius R (docs/analysis.md)."""
    shape, ext = steady
    R = shape.r[-1]
    rows = []
    for level in (0.0, 0.002, 0.005, 0.015):
        r, z = measured(shape, noise=level * R, seed=1)
        inf = infer(r, z, 1.0, 1.0, 0.5, growth_length=GROWTH_LENGTH)
        truth = np.interp(inf.s, shape.s, ext)
        rows.append((level, inf.fit.smoothing_length,
                     np.max(np.abs(inf.flow_coupling - fig7_flow_coupling(inf.s))),
                     np.max(np.abs(inf.extensibility - truth)) / truth.max(),
                     inf.fit.info["noise_estimate"] / R))
    level, ell, nu_err, ext_err, noise = map(np.array, zip(*rows))
    assert nu_err[0] < 1e-3 and ext_err[0] < 2e-3
    assert np.all(np.diff(ell) > 0)                  # more noise, more smoothing
    assert np.all(nu_err[1:] > nu_err[0]) and np.all(ext_err[1:] > ext_err[0])
    assert np.all(nu_err < 0.03) and np.all(ext_err < 0.06)
    assert np.allclose(noise[1:], level[1:], rtol=0.3)  # the fit estimates the noise
    # GCV alone (best for positions) leaves the curvature much noisier.
    r, z = measured(shape, noise=0.005 * R, seed=1)
    gcv = infer(r, z, 1.0, 1.0, 0.5, growth_length=GROWTH_LENGTH, smoothing="gcv")
    assert np.max(np.abs(gcv.flow_coupling - fig7_flow_coupling(gcv.s))) > 2 * nu_err[2]


def test_infer_regularises_and_reports(tmp_path):
    """A tip flatter than a sphere at the pole (kappa_s > kappa_theta) implies nu < 0: clipped to 0."""
    t = np.linspace(0, np.pi / 2, 120)
    r, z = 1.0 * np.sin(t), 0.6 * np.cos(t)        # oblate half-ellipse
    r = np.concatenate((r, np.ones(40)))
    z = np.concatenate((z, -np.linspace(0.02, 0.8, 40)))
    write_outline(tmp_path / "oblate.csv", r, z)
    out = tmp_path / "o"
    res = cli("infer", tmp_path / "oblate.csv", "--tip-speed", "2 um/min", "--turgor", "0.3 MPa",
              "--wall-thickness", "200 nm", "--smoothing", "0.02", "--out", out)
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["smoothing"]["method"] == "given" and summary["smoothing"]["smoothing_length"] == 0.02
    assert summary["tip_speed"] == 2.0 and summary["wall_thickness"] == pytest.approx(0.2)
    assert summary["clipped"]["flow_coupling_below_0"]["points"] > 0
    from tipcli.output.columns import read_columns

    nu = read_columns(out / "flow_coupling.csv")["value"]
    assert nu.min() == 0.0 and nu.max() <= 0.5
    assert "regularised" in res.output
    # The scenario written is valid.
    res = cli("check", out / "scenario.toml")
    assert res.exit_code == 0, res.output
    # Bad input: not a pole-first outline.
    (tmp_path / "bad.csv").write_text("r,z\n0.5,1\n1,0\n1,-1\n1,-2\n1,-3\n1,-4\n")
    res = cli("infer", tmp_path / "bad.csv", "--tip-speed", "1", "--out", tmp_path / "b")
    assert res.exit_code == 2 and "pole" in res.output and not (tmp_path / "b").exists()
