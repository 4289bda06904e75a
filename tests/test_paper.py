"""The paper's figures (tipcli.paper): each claim checked by the numbers index.md prints.

The quick settings (spectral scheme, 21 points) make every figure run in seconds; the runs of
one figure are shared with the next through one Context (Fig. 6 follows Fig. 7's tip 1).
"""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from tipcli import paper
from tipcli.paper import fig5, fig6, fig7, fig8, fig9, fig10b, fig10c, fig10e, fig11
from tipcli.cli import app
from tipcli.core.constitutive import HillWall, TransverseWall


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return paper.Context(tmp_path_factory.mktemp("paper"), paper.Settings(quick=True))


def holds(fig, ctx):
    """Every check of the figure holds, and its files were written with data in them."""
    assert fig.checks
    failing = [(c.claim, c.measured) for c in fig.checks if not c.holds]
    assert not failing, failing
    assert fig.holds
    assert any(n.endswith(".png") for n in fig.files) and any(n.endswith(".csv") for n in fig.files)
    for name in fig.files:
        assert (ctx.work / name).stat().st_size > 0, name
    return fig


def rows(ctx, name):
    from tipcli.output.columns import read_rows  # by column name: headers "name [unit]"

    return read_rows(ctx.work / name)[0]


def test_yield_locus_is_the_effective_stress_ellipse():
    loc = fig5.yield_locus(TransverseWall(0.5), yield_stress=2.0)
    se = TransverseWall(0.5).effective_stress(loc["sigma_s"], loc["sigma_theta"])
    assert np.allclose(se, 2.0)
    # von Mises: uniaxial and equibiaxial yield at sigma_y, flow along (1, 1) at the equibiaxial point.
    i = np.argmin(np.hypot(loc["sigma_s"] - 2.0, loc["sigma_theta"] - 2.0))
    assert np.hypot(loc["sigma_s"][i] - 2.0, loc["sigma_theta"][i] - 2.0) < 1e-2
    assert loc["flow_s"][i] == pytest.approx(loc["flow_theta"][i], abs=1e-2)
    assert fig5.yield_locus(HillWall(F=0.3, G=0.8, H=0.4))["normal_deviation_deg"] < 0.1


def test_fig5_flow_is_normal_to_the_yield_locus(ctx):
    fig = holds(fig5.figure_5(ctx), ctx)
    assert fig.numbers["largest angle between flow and locus normal (deg)"] < 0.1
    assert fig.numbers["equibiaxial yield stress, nu = 0.5"] == pytest.approx(1.0)
    walls = {r["wall"] for r in rows(ctx, "fig5-loci.csv")}
    assert walls == {"Hill F=0.3 G=0.8 H=0.4", "nu = 0", "nu = 0.5", "nu = 0.9"}


def test_fig7_three_tips_converge_to_the_analytic_shape(ctx):
    fig = holds(fig7.figure_7(ctx), ctx)
    errors = {}
    for r in rows(ctx, "fig7-error.csv"):
        errors.setdefault(float(r["aspect"]), []).append(float(r["error_vs_analytic"]))
    assert sorted(errors) == [0.7, 1.0, 1.5]
    for aspect, err in errors.items():
        assert err[-1] < 2e-3 and err[0] > 100 * err[-1]
    # The three tips start apart and end together (a unique steady geometry).
    firsts = [e[0] for e in errors.values()]
    lasts = [e[-1] for e in errors.values()]
    assert max(firsts) > 2 * min(firsts)
    assert max(lasts) < 0.1 * min(firsts)


def test_fig6_material_points_travel_from_the_dome_to_the_shank(ctx):
    fig = holds(fig6.figure_6(ctx), ctx)
    assert fig.numbers["max |V_s| / U"] < 0.02
    # The run loop's own material points (MaterialPoints callback) retrace the steady-field paths.
    assert fig.numbers["largest distance between the run-recorded and steady-field paths / s_N"] < 0.01
    recorded = rows(ctx, "fig6-recorded.csv")
    assert len({r["point"] for r in recorded}) == 7 and len(recorded) > 7 * 20
    tracks = rows(ctx, "fig6-tracks.csv")
    by_point = {}
    for r in tracks:
        by_point.setdefault(r["point"], []).append((float(r["s"]), float(r["z"])))
    for path in by_point.values():
        s = np.array([p[0] for p in path])
        z = np.array([p[1] for p in path])
        assert np.all(np.diff(s) >= -1e-12)  # away from the pole, never back
        assert np.all(np.diff(z) >= -1e-9)  # carried forward with the tip, then at rest


def test_fig8_extensibility_shifts_the_curvature_and_finds_the_hemisphere(ctx):
    fig = holds(fig8.figure_8(ctx), ctx)
    members = rows(ctx, "fig8-members.csv")
    assert len(members) == 5
    centers = [float(m["center"]) for m in members]
    aspects = [float(m["aspect"]) for m in members]
    star = [m for m in members if float(m["center"]) not in (0.0, 0.2, 0.35, 0.5)]
    assert len(star) == 1 and float(star[0]["aspect"]) == pytest.approx(1.0, abs=0.1)
    assert 0.3 < float(star[0]["center"]) < 0.5
    assert float(star[0]["curvature_cv"]) == min(float(m["curvature_cv"]) for m in members)
    assert centers == sorted(centers) and aspects == sorted(aspects, reverse=True)
    for m in members:  # steady: the run's tip speed is the full model's translating one
        assert float(m["tip_speed"]) == pytest.approx(float(m["steady_full_tip_speed"]), rel=0.01)


def test_fig9_flow_coupling_shapes_the_curvature(ctx):
    fig = holds(fig9.figure_9(ctx), ctx)
    pairs = {(float(r["nu_pole"]), float(r["nu_end"])) for r in rows(ctx, "fig9-profiles.csv")}
    assert pairs == {(0.0, 0.0), (0.25, 0.25), (0.5, 0.5), (0.0, 0.5), (0.5, 0.0)}
    assert len(fig.checks) == 4


# 10E counts its beads on a 41-point run of beaded.toml at tolerance 1e-6 (about 30 s): a slow test
@pytest.mark.parametrize("fid", ["10A", "10B", "10C", "10D", pytest.param("10E", marks=pytest.mark.slow)])
def test_fig10_non_steady_morphogenesis(ctx, fid):
    fig = holds(paper.FIGURES[fid](ctx), ctx)
    outlines = rows(ctx, f"fig{fid.lower()}-outlines.csv")
    assert len({r["t"] for r in outlines}) >= 3
    if fid == "10B":
        assert fig.numbers["radius of the swollen tip (largest r of the growth zone)"] > 1.3
    if fid == "10C":
        assert fig.numbers["pole / flank maximum"] < 1.0 / 3.0


def test_fig11_anisotropy_space(ctx):
    fig = holds(fig11.figure_11(ctx), ctx)
    by_kind = {}
    for r in rows(ctx, "fig11-anisotropy.csv"):
        by_kind.setdefault((r["curve"], r["kind"]), []).append(r)
    transverse = by_kind[("fig9 (nu 0 -> 0.5)", "run")]
    hill = by_kind[("nitella (Hill wall)", "run")]
    assert {r["region"] for r in transverse} == {"transverse"}
    assert "full" in {r["region"] for r in hill}
    assert any("ILLUSTRATIVE" in n for n in fig.notes)
    observed = [k for k in by_kind if k[1] == "observed"]
    assert len(observed) == 4 and all("illustrative" in k[0] for k in observed)


def test_an_interrupted_run_stops_the_paper_and_a_failed_one_is_reported(tmp_path, monkeypatch):
    from types import SimpleNamespace

    import tipcli.usecases.run

    status = {"value": "interrupted"}
    monkeypatch.setattr(tipcli.usecases.run, "simulate", lambda *a, **k: SimpleNamespace(
        ok=False, status=status["value"], stop_reason="the implicit solver failed"))
    with pytest.raises(KeyboardInterrupt):
        paper.make_figures(["10A"], tmp_path, paper.Settings(quick=True))
    status["value"] = "failed"
    (fig,) = paper.make_figures(["10A"], tmp_path, paper.Settings(quick=True))
    assert not fig.holds and "the implicit solver failed" in fig.error


def test_normalize_ids():
    assert paper.normalize_ids(None) == list(paper.FIGURE_IDS)
    assert paper.normalize_ids(["10", "fig. 5"]) == ["5", "10A", "10B", "10C", "10D", "10E"]
    with pytest.raises(ValueError, match="unknown figure"):
        paper.normalize_ids(["12"])


def test_paper_command_writes_the_index(tmp_path):
    runner = CliRunner()
    out = tmp_path / "paper"
    res = runner.invoke(app, ["paper", "--figure", "5", "--figure", "10d", "--quick", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "2 of 2 figures hold" in res.output
    index = (out / "index.md").read_text()
    assert "Arrows indicate the direction of flow" in index  # the paper's words beside the figure
    assert "![Fig. 5](fig5.png)" in index and "![Fig. 10D](fig10d.png)" in index
    assert index.count("**Verdict: the claim holds.**") == 2
    for line in index.splitlines():  # every table row has two cells (a "|" in a name is escaped)
        if line.startswith("| ") and "---" not in line and not line.startswith(("| figure", "| [Fig.")):
            assert line.replace("\\|", "").count("|") == 3, line
    record = json.loads((out / "paper.json").read_text())
    assert [f["id"] for f in record["figures"]] == ["5", "10D"]
    assert record["provenance"]["tipcli_version"]
    assert (out / "fig5.png").stat().st_size > 0 and (out / "fig10d-history.csv").is_file()
    # A second run keeps the first result (the output policy) unless --overwrite.
    again = runner.invoke(app, ["paper", "--figure", "5", "--quick", "--out", str(out)])
    assert again.exit_code == 0 and (tmp_path / "paper-2" / "index.md").is_file()


def test_paper_command_refuses_bad_input(tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["paper", "--figure", "12", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "unknown figure '12'" in res.output
    bad = tmp_path / "cells.csv"
    bad.write_text("name,S\nx,0.1\n")
    res = runner.invoke(app, ["paper", "--observed", str(bad), "--out", str(tmp_path / "y")])
    assert res.exit_code == 2 and "needs columns name,S,A" in res.output
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


@pytest.mark.slow
def test_the_whole_paper_at_full_resolution_holds(tmp_path):
    figures = paper.make_figures(None, tmp_path, paper.Settings(quick=False))
    failing = {f.id: [(c.claim, c.measured) for c in f.checks if not c.holds] for f in figures if not f.holds}
    assert not failing, failing


# ----------------------------------------------------------------------------- checks that a wrong result fails


def _dome(r_of_s, z_of_s, k_of_s, s_n=np.pi / 2, n=401):
    s = np.linspace(0.0, s_n, n)
    return {"s": s, "r": r_of_s(s), "z": z_of_s(s), "kappa_s": k_of_s(s)}


def test_fig10c_flattening_check_fails_for_a_hemisphere_and_a_prolate_tip():
    hemisphere = _dome(np.sin, np.cos, np.ones_like)
    m = fig10c.flattening(hemisphere)
    assert m["pole_radius"] == pytest.approx(1.0) and m["sag_ratio"] == pytest.approx(1.0, abs=1e-4)
    assert not fig10c.flattening_check(m)[1]
    # a prolate half-ellipse (semi-axes 1 across, 1.5 along): sharper at the pole
    t = np.linspace(0.0, np.pi / 2, 2001)
    r, z = np.sin(t), 1.5 * np.cos(t)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    k = 1.5 / (1.5 ** 2 * np.sin(t) ** 2 + np.cos(t) ** 2) ** 1.5
    assert not fig10c.flattening_check(fig10c.flattening({"s": s, "r": r, "z": z, "kappa_s": k}))[1]
    # an oblate half-ellipse flat enough at its apex (1 across, 0.3 along) passes
    z = 0.3 * np.cos(t)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    k = 0.3 / (0.3 ** 2 * np.sin(t) ** 2 + np.cos(t) ** 2) ** 1.5
    m = fig10c.flattening({"s": s, "r": r, "z": z, "kappa_s": k})
    assert m["pole_radius"] == pytest.approx(1 / 0.3, rel=1e-3) and fig10c.flattening_check(m)[1]


def test_fig8_constant_curvature_check_fails_without_such_a_member():
    def member(c, aspect, cv):
        return {"center": c, "aspect": aspect, "curvature_cv": cv}

    good = [member(0.0, 1.7, 0.29), member(0.2, 1.37, 0.2), member(0.35, 1.04, 0.065), member(0.37, 1.0, 0.06),
            member(0.5, 0.81, 0.15)]
    assert fig8.constant_curvature_check(good, 0.37)[1]
    # no member of nearly constant curvature: every CV above 0.1
    flat_less = [dict(m, curvature_cv=m["curvature_cv"] + 0.1) for m in good]
    assert not fig8.constant_curvature_check(flat_less, 0.37)[1]
    # the named member is not the one of least CV (the 0.35 member's is lower)
    assert not fig8.constant_curvature_check([dict(m, curvature_cv=0.05) if m["center"] == 0.35 else m
                                               for m in good], 0.37)[1]
    # a series with no oblate member after it
    assert not fig8.constant_curvature_check(good[:-1], 0.37)[1]


def test_fig11_checks_fail_for_a_wall_other_than_the_one_claimed():
    S = np.linspace(0.0, 0.3, 30)
    nu = np.linspace(0.0, 0.5, 30)  # a graded transversely isotropic wall, Eq. 17: A = S (1 + nu) / (1 - nu)
    A = S * (1 + nu) / (1 - nu)
    assert fig11.flow_coupling_check(S, A, nu)[1]
    assert not fig11.flow_coupling_check(S, 3 * S, nu)[1]  # an isotropic wall's rates, claimed graded
    # the fully anisotropic claim: an isotropic wall (A = 3 S) and a transversely isotropic one fail
    assert not fig11.anisotropic_check(S, 3 * S)[1]
    assert not fig11.anisotropic_check(S, A)[1]
    hill_like = np.where(S > 0.1, -0.5 * S, 3 * S)  # meridional contraction on the flank
    assert fig11.anisotropic_check(S, hill_like)[1]


def test_fig5_checks_fail_for_a_flow_rule_that_is_not_the_potentials_gradient():
    from tipcli.core.constitutive import _flow

    right = [HillWall(F=0.3, G=0.8, H=0.4), TransverseWall(0.0), TransverseWall(0.5), TransverseWall(0.9)]
    checks = fig5.flow_rule_checks(right)
    assert all(holds for _, holds, _ in checks.values())

    class NonNormal(TransverseWall):
        """The von Mises locus with the flow of nu = 0.2: not normal to its own locus."""

        def flow_direction(self, sigma_s, sigma_theta):
            return TransverseWall(0.2).flow_direction(sigma_s, sigma_theta)

    class Leaky(TransverseWall):
        """Flows below its yield stress (the excess taken as sigma_e, not sigma_e - sigma_y)."""

        def strain_rates(self, sigma_s, sigma_theta, extensibility, yield_stress):
            return super().strain_rates(sigma_s, sigma_theta, extensibility, 0.0 * yield_stress)

    class Thickening(TransverseWall):
        """A thinning rate that does not balance the in-plane rates."""

        def strain_rates(self, sigma_s, sigma_theta, extensibility, yield_stress):
            ds, dt, dn = self.flow_direction(np.asarray(sigma_s, float), np.asarray(sigma_theta, float))
            return _flow(ds, dt, 0.5 * dn, self.effective_stress(sigma_s, sigma_theta), extensibility, yield_stress)

    assert not fig5.flow_rule_checks(right + [NonNormal(0.5)])["normal"][1]
    assert not fig5.flow_rule_checks(right + [Leaky(0.5)])["inside"][1]
    assert not fig5.flow_rule_checks(right + [Thickening(0.5)])["volume"][1]


def test_fig10e_bead_count_counts_interior_maxima_and_a_smooth_shank_has_none():
    x = np.linspace(0.0, 6 * np.pi, 200)
    assert fig10e.bead_count(1.0 + 0.2 * np.sin(x)) == 3
    assert fig10e.bead_count(np.linspace(1.0, 1.2, 50)) == 0  # a tapering shank: no bead
    assert fig10e.bead_count(np.full(50, 1.0)) == 0


def test_fig10b_reports_its_resolution(ctx):
    fig = fig10b.figure_10b(ctx)
    assert any("NOT resolved" in n for n in fig.notes)
    assert fig.numbers["kappa_s at the end of the growth zone (the neck at the stalk)"] < 0


@pytest.mark.slow  # its 41-point run of beaded.toml at tolerance 1e-6 (as test_fig10_non_steady_morphogenesis[10E])
def test_fig10e_reports_its_resolution(ctx):
    fig = fig10e.figure_10e(ctx)
    assert any("counted at 41 points" in c.claim for c in fig.checks)
    assert fig.numbers["local maxima of the shank radius (beads), at 41 points"] == 3  # converged (4 at 21)
