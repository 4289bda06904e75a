"""Guard rails: model limits, resource guards, overflow and nesting, and clear messages.

Each finding of the fuzzing report (issue 15) has a test here or in tests/test_fuzz.py: the
case is refused with one message naming the file and the key, ends with exit 3 and a diagnosis,
or runs and agrees with a more accurate run.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.core.constitutive import HillWall, TransverseWall
from tipcli.core.stepper import SAFETY_MAX, stable_time_step
from tipcli.running.loop import simulate
from tipcli.scenario import ScenarioError, load_scenario
from tipcli.scenario.build import build
from tipcli.scenario.limits import COUPLING_WARN, PAPER_COUPLING_MAX

BASE = """\
name = "guard"
units = "nondimensional"
[cell]
shape = "hemisphere"
radius = 1.0
turgor = 1.0
wall_thickness = 0.5
[wall]
extensibility = { profile = "cos2", scale = 1.0, width = 1.0 }
WALL
[numerics]
scheme = "paper"  # the guards of the paper scheme; the spectral ones set it
points = 21
[stop]
t_end = 0.05
[output]
every = 0.01
"""


def scenario(tmp_path: Path, wall: str = "flow_coupling = 0.5", name: str = "guard.toml", text: str = None) -> Path:
    path = tmp_path / name
    path.write_text(text if text is not None else BASE.replace("WALL", wall))
    return path


def cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def refused(path: Path, key: str, *words: str, sets=(), command="check"):
    """The command exits 2 with one error line naming the file and [key] (and the words)."""
    args = [command, path] + [x for s in sets for x in ("--set", s)]
    if command == "run":
        args += ["--out", path.parent / "out", "--progress", "none", "--no-plots"]
    res = cli(*args)
    assert res.exit_code == 2, res.output
    errors = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, res.output
    assert path.name in errors[0] and f"[{key}]" in errors[0], errors[0]
    for w in words:
        assert w in errors[0], errors[0]
    assert "Traceback" not in res.output and "Warning" not in res.output
    return errors[0]


# ----------------------------------------------------------------------------- the time step


def test_safety_above_its_measured_maximum_is_refused(tmp_path):
    p = scenario(tmp_path)
    refused(p, "numerics.safety", "at most 1", sets=["numerics.safety=2.0"])
    refused(p, "numerics.safety", "at most 1", sets=["numerics.safety=1.5"])


def test_safety_at_its_maximum_agrees_with_safety_quarter(tmp_path):
    """At SAFETY_MAX the answer is within the scheme's spatial accuracy of a run at safety 0.25
    (the study in docs/stability.md; at 1.5 this case was 20% off)."""
    p = scenario(tmp_path)
    out = {}
    for points, safety in ((11, 0.25), (21, 0.25), (21, SAFETY_MAX)):
        res = simulate(build(load_scenario(p, [f"numerics.points={points}", f"numerics.safety={safety}",
                                                "stop.t_end=0.2"])))
        assert res.status == "completed"
        out[points, safety] = (res.tip_speed, float(res.final.geom.kappa_s[0]))
    spatial = [abs(a - b) / 3 for a, b in zip(out[21, 0.25], out[11, 0.25])]  # Richardson, 2nd order
    for q, ref, err in zip(out[21, SAFETY_MAX], out[21, 0.25], spatial):
        assert abs(q - ref) < err


def test_stable_step_counts_the_hill_scale(tmp_path):
    """F = G = H = 50 is the isotropic wall with a ten times larger effective stress: the same
    step as the transverse wall with ten times the extensibility."""
    sc = load_scenario(scenario(tmp_path, "full = { F = 50.0, G = 50.0, H = 50.0 }"))
    ev_hill = build(sc).stepper.evaluate()
    sc10 = load_scenario(scenario(tmp_path, "flow_coupling = 0.5", "t.toml"),
                         ['wall.extensibility={profile="cos2",scale=10.0,width=1.0}'])
    ev_tr = build(sc10).stepper.evaluate()
    assert isinstance(ev_hill.wall, HillWall) and isinstance(ev_tr.wall, TransverseWall)
    dt_hill = stable_time_step(ev_hill, 0.1)
    dt_tr = stable_time_step(ev_tr, 0.1)
    assert dt_hill[1] == dt_tr[1] == "diffusion"
    assert dt_hill[0] == pytest.approx(dt_tr[0], rel=1e-9)


def test_hill_50_wall_runs_on_the_paper_scheme_like_its_transverse_twin(tmp_path):
    """It used to fail at step 11 with a false 'pole flattened' diagnosis."""
    hill = simulate(build(load_scenario(scenario(tmp_path, "full = { F = 50.0, G = 50.0, H = 50.0 }"),
                                        ["stop.t_end=0.02", "output.every=0.01"])))
    twin = simulate(build(load_scenario(scenario(tmp_path, name="t.toml"),
                                        ['wall.extensibility={profile="cos2",scale=10.0,width=1.0}',
                                         "stop.t_end=0.02", "output.every=0.01"])))
    assert hill.status == twin.status == "completed", hill.stop_reason
    assert hill.state.steps > 11
    assert hill.tip_speed == pytest.approx(twin.tip_speed, rel=1e-9)


# ----------------------------------------------------------------------------- model limits


def test_flow_coupling_near_one_is_refused_on_the_paper_scheme(tmp_path):
    """At 0.95 and 0.999 the paper scheme's tip speed changed sign between 41 and 81 points."""
    p = scenario(tmp_path)
    for nu in (0.95, 0.999):
        refused(p, "wall.flow_coupling", f"at most {PAPER_COUPLING_MAX:g}", "spectral", sets=[f"wall.flow_coupling={nu}"])
    assert cli("check", p, "--set", f"wall.flow_coupling={PAPER_COUPLING_MAX}").exit_code == 0


def test_flow_coupling_near_one_runs_on_the_spectral_scheme_with_a_note(tmp_path):
    """The spectral scheme converges at 0.999 (17 and 33 points within 1%); the note says the
    answer is resolution-sensitive."""
    p = scenario(tmp_path)
    runs = {}
    for points in (17, 33):
        out = tmp_path / f"out{points}"
        res = cli("run", p, "--set", "wall.flow_coupling=0.999", "--set", "numerics.scheme='spectral'",
                  "--set", f"numerics.points={points}", "--set", "stop.t_end=0.2",
                  "--out", out, "--progress", "none", "--no-plots")
        assert res.exit_code == 0, res.output
        assert "note: wall.flow_coupling" in res.output
        summary = json.loads((out / "summary.json").read_text())
        assert any("wall.flow_coupling" in n and "resolution" in n for n in summary["notes"])
        runs[points] = summary["tip_speed"]
    assert runs[17] == pytest.approx(runs[33], rel=0.02)
    assert COUPLING_WARN < 0.999


def test_growth_zone_far_onto_the_cylinder_is_refused(tmp_path):
    refused(scenario(tmp_path), "growth_zone.arc_length", "radii onto the cylinder", sets=["growth_zone.arc_length=100"])


def test_growth_zone_shorter_than_the_wall_is_thick_is_refused(tmp_path):
    refused(scenario(tmp_path), "growth_zone.arc_length", "thin-shell",
            sets=["growth_zone.arc_length=1e-6", "numerics.scheme='spectral'"])


@pytest.mark.parametrize("coefficients", ["F = -1.0, G = -1.0, H = -1.0", "F = 0.0, G = 0.0, H = 0.0",
                                          "F = 1.0, G = 1.0, H = -0.6"])
def test_hill_coefficients_not_positive_definite_are_refused(tmp_path, coefficients):
    refused(scenario(tmp_path, f"full = {{ {coefficients} }}"), "wall.full", "positive definite")


def test_hill_f_not_g_at_the_pole_is_refused(tmp_path):
    refused(scenario(tmp_path, "full = { F = 0.5, G = 1.0, H = 0.5 }"), "wall.full", "F = G")
    # The shipped Nitella wall has F = G at the pole and G rising along the zone: accepted.
    nitella = Path(__file__).resolve().parent.parent / "scenarios" / "nitella.toml"
    assert cli("check", nitella).exit_code == 0


def test_coarse_grid_that_does_not_resolve_the_outline_is_refused(tmp_path):
    refused(scenario(tmp_path), "numerics.points", "do not resolve",
            sets=["numerics.points=9", "cell.shape='ellipse'", "cell.aspect=0.2"])


# ----------------------------------------------------------------------------- resources


@pytest.mark.parametrize("sets,key,word", [
    (["output.every=1e-300"], "output.every", "too small"),
    (["output.every=5e-324"], "output.every", "too small"),
    (["output.every=1e-9"], "output.every", "recorded times"),
    (["cell.turgor=9.2e18"], "stop.t_end", "time steps"),
    (["stop.t_end=1e308"], "stop.t_end", "too large"),
    (["stop.t_end=1e90"], "output.every", "recorded times"),
    (["stop.t_end=1e9", "output.every=1e4", "numerics.scheme='spectral'"], "stop.t_end", "time steps"),
    (["growth_zone.arc_length=1e308"], "growth_zone.arc_length", "too large"),
    (["growth_zone.arc_length=5e-324"], "growth_zone.arc_length", "too small"),
    (["cell.radius=1e308"], "cell.radius", "too large"),
    (["growth_zone.arc_length=1e-6", "cell.wall_thickness=1e-9", "numerics.scheme='spectral'"],
     "growth_zone.arc_length", "points"),
])
def test_absurd_work_is_refused_before_it_is_allocated(tmp_path, sets, key, word):
    refused(scenario(tmp_path), key, word, sets=sets)


def test_table_outline_scaled_by_1e9_is_refused(tmp_path):
    t = np.linspace(0, np.pi / 2, 30)
    r = np.concatenate((np.sin(t), np.ones(10))) * 1e9
    z = np.concatenate((np.cos(t), -np.linspace(0.1, 2, 10))) * 1e9
    np.savetxt(tmp_path / "big.csv", np.column_stack((r, z)), delimiter=",", header="r,z", comments="")
    text = BASE.replace("WALL", "flow_coupling = 0.5").replace('shape = "hemisphere"', 'shape = "table"\nfile = "big.csv"')
    text = text.replace("radius = 1.0", "").replace("[wall]", "[growth_zone]\narc_length = 1.5\n[wall]")
    refused(scenario(tmp_path, text=text), "growth_zone.arc_length", "points")


def test_deep_nesting_is_refused_with_one_message(tmp_path):
    deep = "[" * 3000 + "1" + "]" * 3000
    p = scenario(tmp_path)
    refused(p, "output.every", "nested", sets=[f"output.every={deep}"])
    for command in ("check", "run", "explain"):
        refused(p, "output.every", "nested", sets=[f"output.every={deep}"], command=command)
    nested = scenario(tmp_path, text=BASE.replace("WALL", "flow_coupling = 0.5") + f"x = {deep}\n", name="n.toml")
    res = cli("check", nested)
    assert res.exit_code == 2 and "nested" in res.output and "Traceback" not in res.output


def test_wall_clock_budget_stops_the_run_with_a_diagnosis(tmp_path):
    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--set", "stop.t_end=50", "--set", "output.every=1",
              "--max-seconds", "0.5", "--out", out, "--progress", "none", "--no-plots")
    assert res.exit_code == 3, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "wall-clock budget" in summary["diagnosis"]["what"]
    assert summary["diagnosis"]["time"] < 50
    assert "nan" not in (out / "history.csv").read_text().lower()


def test_memory_budget_stops_the_run_with_a_diagnosis(tmp_path):
    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--set", "numerics.max_memory_mb=1", "--out", out, "--progress", "none",
              "--no-plots")
    assert res.exit_code == 3, res.output
    assert "memory budget" in json.loads((out / "summary.json").read_text())["diagnosis"]["what"]


def test_budget_keys_are_validated(tmp_path):
    refused(scenario(tmp_path), "numerics.max_seconds", "positive", sets=["numerics.max_seconds=-1"])
    refused(scenario(tmp_path), "numerics.max_memory_mb", sets=["numerics.max_memory_mb='lots'"])


def test_check_reports_the_predicted_work(tmp_path):
    res = cli("check", scenario(tmp_path))
    assert res.exit_code == 0
    line = next(x for x in res.output.splitlines() if x.startswith("predicted work"))
    assert "5 recorded times" in line and "steps" in line


# ----------------------------------------------------------------------------- messages


def test_periodic_factor_over_too_many_periods_is_refused(tmp_path):
    p = scenario(tmp_path, "flow_coupling = 0.5")
    text = p.read_text().replace('width = 1.0 }', 'width = 1.0, factor = { period = 0.5, amplitude = 0.5 } }')
    p.write_text(text)
    refused(p, "wall.extensibility.factor.period", "periods", sets=["stop.t_end=1e50", "output.every=1e45"])
    refused(p, "stop.t_end", "too large", sets=["stop.t_end=1e308"])


def _table_scenario(tmp_path, csv_text: str) -> Path:
    (tmp_path / "o.csv").write_text(csv_text, encoding="utf-8")
    text = BASE.replace("WALL", "flow_coupling = 0.5").replace('shape = "hemisphere"', 'shape = "table"\nfile = "o.csv"')
    text = text.replace("radius = 1.0", "").replace("[wall]", "[growth_zone]\narc_length = 1.5\n[wall]")
    return scenario(tmp_path, text=text)


def test_outline_table_errors_are_keyed_cell_file(tmp_path):
    refused(_table_scenario(tmp_path, "r,z\n0,1\n0.5,0.8\n1,0\n"), "cell.file", "at least 4")
    refused(_table_scenario(tmp_path, "r,z\n0.2,1\n0.5,0.8\n0.9,0.3\n1,0\n1,-1\n"), "cell.file", "pole")


def test_bom_in_a_csv_header_is_not_part_of_the_header(tmp_path):
    t = np.linspace(0, np.pi / 2, 30)
    rows = "\n".join(f"{a:.9g},{b:.9g}" for a, b in zip(np.concatenate((np.sin(t), np.ones(10))),
                                                          np.concatenate((np.cos(t), -np.linspace(0.1, 2, 10)))))
    p = _table_scenario(tmp_path, "\ufeffr,z\n" + rows + "\n")
    res = cli("check", p)
    assert res.exit_code == 0, res.output


def test_a_flow_coupling_out_of_range_is_named_with_its_values(tmp_path):
    refused(scenario(tmp_path, wall="flow_coupling = 1.0"), "wall.flow_coupling", "(-1, 1)", "it is 1 at t = 0")
    ramp = 'flow_coupling = { profile = "linear", at_pole = 0.5, at_end = 1.25 }'
    refused(scenario(tmp_path, wall=ramp), "wall.flow_coupling", "it ranges from 0.5 to 1.25 at t = 0")


def test_a_number_written_as_text_is_named_as_such(tmp_path):
    refused(scenario(tmp_path), "stop.t_end", "must be a number, not the text '0.2'", "without quotes",
            sets=['stop.t_end="0.2"'])
    refused(scenario(tmp_path), "stop.t_end", "has a unit ('2 min')", "nondimensional", sets=['stop.t_end="2 min"'])


def test_a_scenario_saved_with_a_byte_order_mark_runs_as_without_one(tmp_path):
    """Some editors write a UTF-8 byte-order mark first: it is not part of the TOML. Every reader
    of the file takes it alike, the coarser runs of the paper scheme's error estimate included."""
    from tipcli.scenario import load_scenario
    from tipcli.scenario.load import read_scenario_data

    plain = scenario(tmp_path)
    marked = tmp_path / "marked.toml"
    marked.write_text("\ufeff" + plain.read_text(), encoding="utf-8")
    assert marked.read_bytes()[:3] == b"\xef\xbb\xbf"
    assert read_scenario_data(marked) == read_scenario_data(plain)
    assert load_scenario(marked).numerics == load_scenario(plain).numerics
    out = tmp_path / "out"
    res = cli("run", marked, "--out", out, "--progress", "none", "--no-plots", "--set", "numerics.scheme=paper",
              "--set", "numerics.points=21", "--set", "stop.t_end=0.2")
    assert res.exit_code == 0, res.output
    basis = json.loads((out / "summary.json").read_text())["error_estimate"]["basis"]
    assert basis.startswith("Richardson estimate from the runs at N = 11"), basis  # coarser runs of the file


def test_history_first_shape_change_is_empty_not_inf(tmp_path):
    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--out", out, "--progress", "none", "--no-plots")
    assert res.exit_code == 0, res.output
    lines = (out / "history.csv").read_text().splitlines()
    col = lines[0].split(",").index("shape_change [1]")
    assert lines[1].split(",")[col] == ""
    assert all(math.isfinite(float(line.split(",")[col])) for line in lines[2:])
    assert "inf" not in "\n".join(lines).lower()


# ----------------------------------------------------------------------------- infer


@pytest.fixture
def dome_csv(tmp_path):
    t = np.linspace(0, np.pi / 2, 60)
    r = np.concatenate((np.sin(t), np.ones(20)))
    z = np.concatenate((np.cos(t), -np.linspace(0.05, 1.0, 20)))
    path = tmp_path / "dome.csv"
    np.savetxt(path, np.column_stack((r, z)), delimiter=",", header="r,z", comments="")
    return path


@pytest.mark.parametrize("args,word", [
    (["--tip-speed", "inf"], "--tip-speed"),
    (["--tip-speed", "nan"], "--tip-speed"),
    (["--tip-speed", "1", "--t-end", "inf"], "--t-end"),
    (["--tip-speed", "1", "--smoothing", "1e9"], "smoothing length"),
])
def test_infer_refuses_non_finite_and_absurd_options(dome_csv, tmp_path, args, word):
    res = cli("infer", dome_csv, *args, "--units", "nondimensional", "--out", tmp_path / "inf")
    assert res.exit_code == 2, res.output
    assert word in res.output and "Traceback" not in res.output
    assert not (tmp_path / "inf" / "scenario.toml").exists()


def test_scenario_error_is_a_value_error():
    assert issubclass(ScenarioError, ValueError)


# ----------------------------------------------------------------------------- --cross-check


def test_cross_check_agrees_on_a_smooth_tip(tmp_path):
    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--set", "stop.t_end=0.2", "--cross-check", "--out", out,
              "--progress", "none", "--no-plots")
    assert res.exit_code == 0, res.output
    notes = json.loads((out / "summary.json").read_text())["notes"]
    line = next(n for n in notes if n.startswith("cross-check with scheme 'spectral' at 17 points"))
    # (the run's own error estimate may warn that 21 points miss the default accuracy; the check does not)
    assert "disagree" not in line and "warning: cross-check" not in res.output
    apart = [float(x) for x in __import__("re").findall(r"\(([0-9.eE+-]+)% apart\)", line)]
    assert len(apart) == 2 and max(apart) < 1.0


def test_cross_check_warns_when_the_schemes_disagree(tmp_path):
    """Nine points cannot resolve a Gaussian ring of width 0.05: the spectral scheme says so."""
    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--set", "stop.t_end=0.3", "--set", "numerics.points=9",
              "--set", 'wall.extensibility={profile="gaussian",scale=1.0,center=0.3,width=0.05}',
              "--cross-check", "--out", out, "--progress", "none", "--no-plots")
    assert res.exit_code == 0, res.output
    assert "warning: cross-check" in res.output
    notes = json.loads((out / "summary.json").read_text())["notes"]
    assert any("disagree by more than 5%" in n for n in notes)


def test_cross_check_from_the_spectral_scheme_drops_its_own_settings(tmp_path):
    """A spectral scenario's tolerance is not the paper scheme's: the check run leaves it out."""
    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--set", "stop.t_end=0.1", "--set", "numerics.scheme='spectral'",
              "--set", "numerics.tolerance=1e-8", "--cross-check", "--out", out, "--progress", "none", "--no-plots")
    assert res.exit_code == 0, res.output
    notes = json.loads((out / "summary.json").read_text())["notes"]
    assert any(n.startswith("cross-check with scheme 'paper' at 21 points, t = 0.1") for n in notes), notes


def test_cross_check_reports_when_the_other_scheme_refuses(tmp_path):
    """The paper scheme takes no flow coupling above 0.92: the note says why there is no check."""
    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--set", "stop.t_end=0.05", "--set", "numerics.scheme='spectral'",
              "--set", "wall.flow_coupling=0.95", "--cross-check", "--out", out, "--progress", "none", "--no-plots")
    assert res.exit_code == 0, res.output
    notes = json.loads((out / "summary.json").read_text())["notes"]
    assert any("cross-check" in n and "not possible" in n and "0.92" in n for n in notes), notes


def test_property_numbers_that_overflow_are_refused(tmp_path):
    p = scenario(tmp_path, text=BASE.replace("WALL", "flow_coupling = 0.5").replace(
        'extensibility = { profile = "cos2", scale = 1.0, width = 1.0 }', "extensibility = 1e308"))
    refused(p, "wall.extensibility", "too large")
    # As a profile parameter the value is evaluated and checked: finite, but its products with
    # the stresses would overflow.
    p = scenario(tmp_path, name="b.toml", text=BASE.replace("WALL", "flow_coupling = 0.5").replace(
        'extensibility = { profile = "cos2", scale = 1.0, width = 1.0 }',
        'extensibility = { profile = "constant", value = 1e300 }'))
    refused(p, "wall.extensibility", "overflow")
    # Below that bound the work decides.
    p.write_text(p.read_text().replace("1e300", "1e90"))
    refused(p, "stop.t_end", "time steps")


def test_a_step_that_no_longer_advances_the_time_fails_instead_of_spinning(tmp_path):
    built = build(load_scenario(scenario(tmp_path)))
    step = built.stepper.step

    def stuck(t_max=np.inf):
        report = step(t_max)
        built.stepper.state.time -= report.dt  # as when t + dt rounds back to t
        return report

    built.stepper.step = stuck
    res = simulate(built)
    assert res.status == "failed" and "no longer advances the time" in res.diagnosis["what"]
    assert res.state.steps == 1


# ----------------------------------------------------------------------------- what check accepts, run does right

ROOT = Path(__file__).resolve().parent.parent
FIT = ROOT / "scenarios" / "fit"


def _ellipse(tmp_path, aspect, arc, name="ell.toml"):
    text = BASE.replace("WALL", "flow_coupling = 0.5").replace('shape = "hemisphere"',
                                                               f'shape = "ellipse"\naspect = {aspect}')
    text = text.replace("[wall]", f'[growth_zone]\narc_length = {arc}\nboundary = "follows-tip"\n[wall]')
    return scenario(tmp_path, text=text.replace("wall_thickness = 0.5", "wall_thickness = 0.1"), name=name)


def test_ellipse_growth_zone_is_limited_like_every_other_tip(tmp_path):
    """An ellipse took any growth-zone length (arc_length = 100 on radius 1: a tip speed of 10531,
    7.47 at arc length 3, no note). The zone must lie within the dome of the stated radius and 2
    radii onto its cylinder, the rule of the hemisphere."""
    refused(_ellipse(tmp_path, 1.5, 100), "growth_zone.arc_length", "radii onto the cylinder", "ellipse")
    refused(_ellipse(tmp_path, 0.5, 4, "b.toml"), "growth_zone.arc_length", "2.79 radii")
    res = cli("check", _ellipse(tmp_path, 1.5, 3, "c.toml"))
    assert res.exit_code == 0, res.output


def test_table_outline_growth_zone_is_limited_by_its_own_radius(tmp_path):
    t = np.linspace(0, np.pi / 2, 40)
    r = np.concatenate((np.sin(t), np.ones(40)))
    z = np.concatenate((np.cos(t), -np.linspace(0.1, 4, 40)))
    p = _table_scenario(tmp_path, "r,z\n" + "\n".join(f"{a:.9g},{b:.9g}" for a, b in zip(r, z)) + "\n")
    assert cli("check", p).exit_code == 0
    refused(p, "growth_zone.arc_length", "radii onto the cylinder", sets=["growth_zone.arc_length=4.0"])
    # The same outline twice as wide allows a zone twice as long.
    p2 = scenario(tmp_path, name="wide.toml", text=p.read_text().replace('"o.csv"', '"w.csv"'))
    (tmp_path / "w.csv").write_text("r,z\n" + "\n".join(f"{2 * a:.9g},{2 * b:.9g}" for a, b in zip(r, z)) + "\n")
    assert cli("check", p2, "--set", "growth_zone.arc_length=4.0").exit_code == 0


@pytest.mark.parametrize("rows,words", [
    ([(0, 1), (0.5, 0.8), (-0.9, 0.3), (1, 0), (1, -1)], ("point 3", "r >= 0")),
    ([(0, -1), (0.5, -0.8), (0.9, -0.3), (1, 0), (1, 1)], ("z rises", "decreasing")),
])
def test_table_outline_must_be_one_flank_falling_from_the_pole(tmp_path, rows, words):
    """Negative r, or z growing away from the pole, passed check and failed at t = 0 (exit 3)."""
    p = _table_scenario(tmp_path, "r,z\n" + "\n".join(f"{a},{b}" for a, b in rows) + "\n")
    refused(p, "cell.file", "o.csv", *words)
    refused(p, "cell.file", *words, command="run")


def test_property_table_whose_products_overflow_is_refused_without_a_warning(tmp_path):
    (tmp_path / "ext.csv").write_text("s,value\n0,1e308\n0.5,1e308\n1.5,0\n")
    p = scenario(tmp_path, text=BASE.replace("WALL", "flow_coupling = 0.5").replace(
        'extensibility = { profile = "cos2", scale = 1.0, width = 1.0 }',
        'extensibility = { profile = "table", file = "ext.csv" }'))
    refused(p, "wall.extensibility.file", "ext.csv", "overflow")


def test_stress_scale_that_overflows_when_squared_is_refused_without_a_warning(tmp_path):
    """turgor 1e100 on a wall of 1e-99 (each within its own range) passed check with overflow
    warnings, no predicted steps and a yield stress of NaN."""
    fig9 = ROOT / "scenarios" / "fig9.toml"
    refused(fig9, "cell.turgor", "P R / (2 delta)", "overflow", sets=["cell.turgor=1e100", "cell.wall_thickness=1e-99"])


def test_hill_coupling_at_one_is_refused_for_every_scheme(tmp_path):
    """wall.full.H = 2^63 - 1 passed check and ran for ever (its steps shrank to 3e-11)."""
    nitella = ROOT / "scenarios" / "nitella.toml"
    line = refused(nitella, "wall.full", "at most 0.999", sets=["wall.full.H=9223372036854775807"])
    assert "every scheme" in line
    refused(nitella, "wall.full", "at most 0.999", sets=["wall.full.H=1e6", "numerics.scheme='spectral'"])


def test_a_fixed_tiny_step_is_predicted_said_and_refused_beyond_hours(tmp_path):
    """dt = 1e-9 to t = 1e-4 ran past 150 s with no word; longer runs must be refused, with the
    option that allows them."""
    p = scenario(tmp_path)
    for scheme in ("paper", "spectral"):
        res = cli("check", p, "--set", f"numerics.scheme='{scheme}'", "--set", "numerics.dt=1e-9",
                  "--set", "stop.t_end=1e-4", "--set", "output.every=1e-4")
        assert res.exit_code == 0, res.output
        line = next(x for x in res.output.splitlines() if x.startswith("predicted work"))
        assert "about 1e+05 steps" in line and "min" in line or "s)" in line, line
        assert any(x.startswith("note: the run will take about") for x in res.output.splitlines()), res.output
        sets = [f"numerics.scheme='{scheme}'", "numerics.dt=1e-9", "stop.t_end=0.1", "output.every=0.01"]
        refused(p, "stop.t_end", "--max-seconds", "time steps", sets=sets)
        res = cli("check", p, *[x for s in sets + ["numerics.max_seconds=10"] for x in ("--set", s)])
        assert res.exit_code == 0, res.output


def test_check_predicts_steps_for_the_spectral_scheme(tmp_path):
    res = cli("check", scenario(tmp_path), "--set", "numerics.scheme='spectral'")
    line = next(x for x in res.output.splitlines() if x.startswith("predicted work"))
    assert "steps" in line and "MiB written" in line, line


def test_bounded_record_samples_the_shank_and_keeps_the_zone_and_the_base():
    from tipcli.scenario.budget import bounded_record, record_shank_limit

    n, shank = 41, 47519
    r = np.concatenate((np.sin(np.linspace(0, np.pi / 2, n)), np.ones(shank)))
    z = np.concatenate((np.cos(np.linspace(0, np.pi / 2, n)), -np.arange(1, shank + 1) * 0.04))
    br, bz = bounded_record(r, z, n)
    assert len(br) <= n + record_shank_limit(n) + 1
    assert np.array_equal(br[:n], r[:n]) and bz[-1] == z[-1]  # every zone point, the base
    assert np.all(np.diff(bz) < 0)  # still an outline, in order
    small = bounded_record(r[:n + 10], z[:n + 10], n)
    assert len(small[0]) == n + 10  # a short shank is kept point by point


def test_a_spent_budget_writes_each_record_once_bounded_and_valid(tmp_path):
    """A budget that stopped the run right after a recorded step wrote that record twice, and a
    record held every shank point (47,519 points, 211-377 MB)."""
    from collections import Counter

    out = tmp_path / "out"
    res = cli("run", scenario(tmp_path), "--set", "stop.t_end=2", "--set", "output.every=1e-4",
              "--set", "numerics.points=21", "--max-seconds", "1", "--out", out, "--progress", "none")
    assert res.exit_code == 3, res.output
    assert "figures not drawn" in res.output and not list(out.glob("*.png"))
    from tipcli.output.columns import read_rows

    rows = read_rows(out / "outline.csv")[0]
    keys = Counter((row["t"], row["index"]) for row in rows)
    assert keys and max(keys.values()) == 1
    per_record = Counter(row["t"] for row in rows)
    assert max(per_record.values()) <= 21 + 64 + 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["diagnosis"]["budget"] and "wall-clock budget" in summary["diagnosis"]["what"]


def test_a_long_shank_is_recorded_sampled(tmp_path):
    """A shank of thousands of points (what a long follows-tip run lays behind its zone) is
    recorded sampled, in order, with the zone and the base point."""
    from tipcli.scenario.budget import record_shank_limit

    built = build(load_scenario(scenario(tmp_path), ["stop.t_end=0.02", "output.every=0.01"]))
    st = built.stepper.state
    extra = 5000
    st.shank_r = np.concatenate((st.shank_r, np.full(extra, st.shank_r[-1])))
    st.shank_z = np.concatenate((st.shank_z, st.shank_z[-1] - 0.01 * np.arange(1, extra + 1)))
    res = simulate(built)
    assert res.status == "completed" and len(res.snapshots) >= 3
    for snap in res.snapshots:
        assert len(snap.r) - snap.growth_points <= record_shank_limit(21)
        assert np.all(np.diff(snap.z[snap.growth_points:]) < 0)
        assert snap.z[-1] == pytest.approx(st.shank_z[-1])


# -- files and options


def _fit(*args):
    return cli("fit", FIT / "cell.toml", "--data", FIT / "obs.csv", "--free", "wall.flow_coupling=0.1:0.9", *args)


def test_fit_seed_must_be_non_negative(tmp_path):
    res = _fit("--starts", "2", "--seed", "-1", "--out", tmp_path / "o")
    assert res.exit_code == 2 and "--seed" in res.output and "Traceback" not in res.output, res.output
    assert not (tmp_path / "o").exists()


def test_fit_bounds_are_checked_against_the_model_limits(tmp_path):
    res = cli("fit", FIT / "cell.toml", "--data", FIT / "obs.csv", "--free", "wall.flow_coupling=-5:5",
              "--out", tmp_path / "o")
    errors = [x for x in res.output.splitlines() if x.startswith("error:")]
    assert res.exit_code == 2 and len(errors) == 1 and "Traceback" not in res.output, res.output
    assert "low bound -5" in errors[0] and "(-1, 1)" in errors[0]


def test_fit_tip_speed_file_errors_name_that_file(tmp_path):
    late = tmp_path / "late.csv"
    late.write_text("t,speed\n99,1\n")
    res = _fit("--tip-speed", late, "--out", tmp_path / "o")
    assert res.exit_code == 2 and "late.csv" in res.output and "obs.csv" not in res.output, res.output
    neg = tmp_path / "neg.csv"
    neg.write_text("t,speed\n0.1,-2\n")
    res = _fit("--tip-speed", neg, "--out", tmp_path / "o")
    assert res.exit_code == 2 and "neg.csv" in res.output and "negative" in res.output, res.output


def test_data_files_that_are_not_files_are_named_for_what_they_are(tmp_path):
    for target, words in ((tmp_path, "folder"), (Path("/dev/zero"), "not a regular file"),
                          (tmp_path / "missing.csv", "not found"),
                          (tmp_path / ("x" * 300 + ".csv"), "too long")):
        res = cli("fit", FIT / "cell.toml", "--data", target, "--free", "wall.flow_coupling=0.1:0.9",
                  "--out", tmp_path / "o")
        assert res.exit_code == 2 and words in res.output and "Traceback" not in res.output, res.output


def test_no_file_contents_are_echoed(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:hunter2:/root:/bin/bash\nline two\n")
    res = cli("fit", FIT / "cell.toml", "--data", secret, "--free", "wall.flow_coupling=0.1:0.9", "--out", tmp_path / "o")
    assert res.exit_code == 2 and "hunter2" not in res.output and "secret.txt" in res.output, res.output
    res = cli("paper", "--observed", secret, "--figure", "11", "--out", tmp_path / "p")
    assert res.exit_code == 2 and "hunter2" not in res.output and "secret.txt" in res.output, res.output
    bad = tmp_path / "bad.csv"
    bad.write_text("t,r,z\n0,0,hunter2\n")
    res = cli("fit", FIT / "cell.toml", "--data", bad, "--free", "wall.flow_coupling=0.1:0.9", "--out", tmp_path / "o")
    assert res.exit_code == 2 and "line 2" in res.output, res.output


def test_long_scenario_and_table_names_get_one_clear_error(tmp_path):
    long_name = "s" * 300 + ".toml"
    res = cli("check", tmp_path / long_name)
    errors = [x for x in res.output.splitlines() if x.startswith("error:")]
    assert res.exit_code == 2 and len(errors) == 1 and "too long" in errors[0], res.output
    p = _table_scenario(tmp_path, "r,z\n0,1\n")
    p.write_text(p.read_text().replace('"o.csv"', '"' + "t" * 300 + '.csv"'))
    refused(p, "cell.file", "too long")


def test_failed_scheme_entry_point_gives_its_reason(tmp_path):
    import subprocess
    import sys

    site = tmp_path / "site"
    dist = site / "tipcli_badscheme-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tipcli-badscheme\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[tipcli.schemes]\nfancy = tipcli_badscheme_mod:Fancy\n")
    (site / "tipcli_badscheme_mod.py").write_text("raise ImportError('needs a compiled solver')\n")
    p = scenario(tmp_path, text=BASE.replace("WALL", "flow_coupling = 0.5").replace('scheme = "paper"', 'scheme = "fancy"'))
    env = {**__import__("os").environ, "PYTHONPATH": str(site)}
    res = subprocess.run([sys.executable, "-m", "tipcli", "check", str(p)], capture_output=True, text=True, env=env)
    assert res.returncode == 2, res.stderr
    error = [x for x in res.stderr.splitlines() if x.startswith("error:")]
    assert len(error) == 1 and "failed to load" in error[0] and "needs a compiled solver" in error[0], res.stderr


def test_anisotropy_of_no_runs_is_an_error_and_writes_nothing(tmp_path):
    import tipcli
    from tipcli.analysis.anisotropy import AnisotropyError

    with pytest.raises(AnisotropyError, match="at least one run"):
        tipcli.anisotropy([], out=tmp_path / "a")
    assert not (tmp_path / "a").exists()


def test_set_values_must_be_scenario_values(tmp_path):
    import tipcli

    p = scenario(tmp_path)
    with pytest.raises(ScenarioError, match="type object"):
        tipcli.simulate(p, set={"stop.t_end": object()})
    res = tipcli.simulate(p, set={"stop.t_end": np.float64(0.02), "numerics.points": np.int64(21)})
    assert res.ok and res.summary["t_end"] == pytest.approx(0.02)


def _wait_for(predicate, timeout=120.0):
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def test_paper_stopped_by_sigterm_says_interrupted(tmp_path):
    import signal
    import subprocess
    import sys

    err = tmp_path / "err.txt"
    with err.open("w") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "tipcli", "paper", "--quick", "--figure", "8", "--out",
                                 str(tmp_path / "p")], stdout=subprocess.DEVNULL, stderr=fh)
        try:
            assert _wait_for(lambda: "tipcli paper:" in err.read_text())  # the figures have started
            proc.send_signal(signal.SIGTERM)
            code = proc.wait(timeout=120)
        finally:
            if proc.poll() is None:
                proc.kill()
    text = err.read_text()
    assert code == 130 and "interrupted" in text and "Traceback" not in text, text
    assert not (tmp_path / "p").exists()


def test_dask_cluster_interrupted_while_it_starts_leaves_no_exit_error(tmp_path):
    """Ctrl-C once the cluster has its workers but before the executor is up: one clean exit
    (the window where distributed's exit hook failed is aimed at by the next test)."""
    pytest.importorskip("distributed")
    import subprocess
    import sys

    script = tmp_path / "start.py"
    script.write_text(
        "import os, signal, threading, time\n"
        "from distributed.deploy.spec import SpecCluster\n"
        "from tipcli.sweep.execute import SweepExecutor\n"
        "def interrupt():\n"
        "    while not any(getattr(c, 'workers', None) for c in list(SpecCluster._instances)):\n"
        "        time.sleep(0.01)\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "if __name__ == '__main__':\n"
        "    threading.Thread(target=interrupt, daemon=True).start()\n"
        "    try:\n"
        "        SweepExecutor('dask', 2).__enter__()\n"
        "    except KeyboardInterrupt:\n"
        "        print('interrupted')\n")
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                         preexec_fn=_sigint_default)
    assert "interrupted" in res.stdout, res.stdout + res.stderr
    assert "AssertionError" not in res.stderr and "Exception ignored" not in res.stderr, res.stderr


def test_an_interrupt_that_breaks_a_lock_while_the_cluster_starts_is_an_interrupt(monkeypatch):
    """Ctrl-C inside threading.Condition.wait, while distributed waits for its cluster, can leave
    "RuntimeError: release unlocked lock" raised while the KeyboardInterrupt is handled (seen on a
    busy machine): the sweep takes it as the interrupt; any other RuntimeError stays what it is."""
    from tipcli.sweep.execute import SweepExecutor

    def broken_lock():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise RuntimeError("release unlocked lock")

    ex = SweepExecutor("dask", 2)
    monkeypatch.setattr(ex, "_start_dask_cluster", broken_lock)
    with pytest.raises(KeyboardInterrupt):
        ex._start_dask()
    assert ex._cluster is None and ex._client is None

    def other():
        raise RuntimeError("something else")

    monkeypatch.setattr(ex, "_start_dask_cluster", other)
    with pytest.raises(RuntimeError, match="something else"):
        ex._start_dask()


def _sigint_default():
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_dask_sweep_interrupted_while_its_workers_start_prints_one_line(tmp_path):
    """Ctrl-C while the local cluster spawns its worker processes: "interrupted", exit 130, and
    no AssertionError from distributed's exit hook after it."""
    psutil = pytest.importorskip("psutil")
    pytest.importorskip("distributed")
    import signal
    import subprocess
    import sys

    err = tmp_path / "err.txt"
    with err.open("w") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "tipcli", "sweep",
                                 str(ROOT / "scenarios" / "sweeps" / "fig8-sweep.toml"), "--executor", "dask",
                                 "--workers", "2", "--out", str(tmp_path / "s"), "--progress", "none"],
                                stdout=fh, stderr=subprocess.STDOUT, preexec_fn=_sigint_default)
        try:
            me = psutil.Process(proc.pid)
            assert _wait_for(lambda: proc.poll() is not None or len(me.children(recursive=True)) >= 2)
            proc.send_signal(signal.SIGINT)
            code = proc.wait(timeout=120)
        finally:
            if proc.poll() is None:
                proc.kill()
    text = err.read_text()
    assert code == 130 and "interrupted" in text, text
    assert "AssertionError" not in text and "Exception ignored" not in text and "Traceback" not in text, text
    summary = tmp_path / "s" / "summary.csv"
    if summary.exists():  # the interrupt landed once the sweep had its folder: no member left "pending"
        assert "pending" not in summary.read_text() and "to run with --resume" in text, text


def test_an_interrupt_left_inside_an_exec_does_not_end_the_process_by_sigint(tmp_path):
    """CPython ends a ``python -m`` process by SIGINT itself (status -2, silently) when a
    KeyboardInterrupt once left code run by exec() from a string, as a SIGTERM landing while
    dataclasses build a class does, even after the interrupt was handled: that made
    ``python -m tipcli paper`` end with -2 instead of 130. After ``ignore_further_interrupts``
    the process ends with the code it exits with."""
    import subprocess
    import sys

    (tmp_path / "ends.py").write_text(
        "import sys\n"
        "from tipcli.common.processes import ignore_further_interrupts\n"
        "try:\n"
        "    exec('raise KeyboardInterrupt')\n"
        "except KeyboardInterrupt:\n"
        "    pass\n"
        "if sys.argv[1:] == ['handled']:\n"
        "    ignore_further_interrupts()\n"
        "sys.exit(130)\n")
    codes = [subprocess.run([sys.executable, "-m", "ends", *arg], cwd=tmp_path, timeout=120).returncode
             for arg in ([], ["handled"])]
    assert codes == [-2, 130]  # the first: CPython's own behaviour, which the second undoes


def test_a_budget_carried_from_an_earlier_run_counts_its_seconds():
    """A run made again on another scheme (build.rebuild_after_limit) is bounded by what is left of
    the command's budget, not by a new one."""
    from types import SimpleNamespace

    from tipcli.scenario.budget import BudgetExceeded, RunBudget

    state = SimpleNamespace(steps=1, time=0.1)
    first = RunBudget(seconds=50.0)
    first.start()
    first.check(state)
    first._start -= 40.0  # as if the first run had taken 40 s
    assert 40.0 <= first.spent() < 45.0
    again = RunBudget(seconds=50.0)
    again.carry(first)
    again.start()
    again.check(state)  # 40 s of 50 spent: goes on
    again._start -= 11.0  # 11 s more: over
    with pytest.raises(BudgetExceeded, match="wall-clock budget of 50 s"):
        again.check(state)
    fresh = RunBudget(seconds=50.0)
    fresh.start()
    fresh.check(state)
    fresh._start -= 11.0
    fresh.check(state)  # without the carry the same 11 s are within it


def test_an_interrupt_that_lands_in_a_finaliser_is_noted_not_printed(tmp_path):
    """Python cannot raise a KeyboardInterrupt out of a ``__del__`` (a library object's finaliser,
    as a Dask future's is): it printed "Exception ignored ..." with a traceback and went on. The
    command line's handler notes the signal, the loops that ask stop on it, and nothing is printed."""
    import subprocess
    import sys

    (tmp_path / "lands.py").write_text(
        "import os, signal\n"
        "from tipcli.common.processes import handle_interrupts, interrupt_noted\n"
        "handle_interrupts()\n"
        "class Finalised:\n"
        "    def __del__(self):\n"
        "        os.kill(os.getpid(), signal.SIGTERM)\n"
        "        for _ in range(10000):\n"
        "            pass\n"
        "f = Finalised()\n"
        "del f\n"
        "print('noted' if interrupt_noted() else 'lost')\n")
    res = subprocess.run([sys.executable, str(tmp_path / "lands.py")], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "noted" and res.stderr == ""
