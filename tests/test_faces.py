"""Each command run both ways, on the command line (typer's CliRunner) and as its function of the
Python API (tipcli.api), on the same input: the same files, byte for byte, apart from the
provenance and the times a run measures of itself; and the same exit codes from the errors the
functions raise."""
from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import pytest
from helpers import cell_toml
from typer.testing import CliRunner

from tipcli import api
from tipcli.cli import app
from tipcli.output.columns import read_rows

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
runner = CliRunner()
SHORT = {"stop.t_end": 0.05, "numerics.points": 21}
SHORT_SETS = [arg for key, value in SHORT.items() for arg in ("--set", f"{key}={value}")]
# what a command measures of itself (wall-clock times), or says of the process that ran it
VARYING = ("provenance", "written_at", "claimed_at", "seconds", "wall_time", "wall_seconds", "elapsed", "time_per", "started", "finished",
           "memory_peak", "peak_memory", "rss")


def cli(*args) -> str:
    res = runner.invoke(app, [str(a) for a in args])
    assert res.exit_code == 0, res.output
    return res.output


EXACT = ("pid", "written")  # the folder marker's process and time


def _varies(key: str) -> bool:
    return key in EXACT or any(word in key.lower() for word in VARYING)


def _json(value):
    if isinstance(value, dict):
        return {k: _json(v) for k, v in value.items() if not _varies(k)}
    if isinstance(value, list):
        return [_json(v) for v in value]
    return value


def _csv(text: str) -> list:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return rows
    keep = [i for i, name in enumerate(rows[0]) if not _varies(name)]
    return [[row[i] for i in keep if i < len(row)] for row in rows]


def contents(folder: Path, skip: tuple = ()) -> dict:
    """Every file under ``folder`` by its relative name: JSON and CSV without what varies from run
    to run (the provenance, measured times), other files as bytes; the folder's own path replaced."""
    out = {}
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        name = path.relative_to(folder).as_posix()
        if name in skip:
            continue
        data = path.read_bytes()
        if path.suffix in (".json", ".csv", ".toml", ".md") or name.endswith(".tipcli"):
            text = data.decode("utf-8").replace(str(folder), "<out>")
            if path.suffix == ".json" or name.endswith(".tipcli"):  # .tipcli: the folder's marker
                out[name] = _json(json.loads(text))
            elif path.suffix == ".csv":
                out[name] = _csv(text)
            else:
                out[name] = [line for line in text.splitlines() if not _varies(line.split("=")[0])]
        else:
            out[name] = data
    return out


def same_files(a: Path, b: Path, skip: tuple = ()) -> None:
    ca, cb = contents(a, skip), contents(b, skip)
    assert sorted(ca) == sorted(cb)
    assert len(ca) > 0
    for name in ca:
        assert ca[name] == cb[name], name


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A short run of fucus, written by the command line (with its figures)."""
    out = tmp_path_factory.mktemp("faces") / "run"
    cli("run", SCEN / "fucus.toml", *SHORT_SETS, "--progress", "none", "--out", out)
    return out


def test_run_writes_the_same_files_both_ways(short_run, tmp_path):
    result = api.simulate(SCEN / "fucus.toml", SHORT, out=tmp_path / "run", fields=False)
    assert result.ok and result.exit_code == 0 and result.written == tmp_path / "run"
    same_files(short_run, tmp_path / "run")


def test_an_earlier_result_is_kept_both_ways(short_run, tmp_path):
    """The folder policy is the use case's: a second run beside a complete one goes to the next
    numbered folder, and says so, on either face."""
    first = api.simulate(SCEN / "fucus.toml", SHORT, out=tmp_path / "a", plots=False)
    again = api.simulate(SCEN / "fucus.toml", SHORT, out=tmp_path / "a", plots=False)
    assert again.written != first.written and any("earlier result" in n for n in again.notes)
    said = cli("run", SCEN / "fucus.toml", *SHORT_SETS, "--progress", "none", "--no-plots", "--out", tmp_path / "a")
    assert "note:" in said and "earlier result" in said


def test_steady_writes_the_same_files_both_ways(tmp_path):
    cli("steady", SCEN / "fig9.toml", "--out", tmp_path / "cli")
    result = api.steady(SCEN / "fig9.toml", out=tmp_path / "api")
    assert result.written == tmp_path / "api"
    same_files(tmp_path / "cli", tmp_path / "api")


def test_accuracy_writes_the_same_tables_both_ways(tmp_path):
    ladder = ("--paper-points", "11", "--spectral-points", "9", "--tolerances", "1e-4", "--t-end", "0.05")
    cli("accuracy", SCEN / "fucus.toml", *ladder, "--out", tmp_path / "cli")
    st = api.work_precision(SCEN / "fucus.toml", paper_points=[11], spectral_points="9", tolerances=[1e-4],
                            t_end=0.05, out=tmp_path / "api")
    assert st.written == tmp_path / "api"
    same_files(tmp_path / "cli", tmp_path / "api", skip=("accuracy.png",))  # its axis is the measured time


def test_sweep_writes_the_same_files_both_ways(tmp_path):
    axes = ("--grid", "wall.flow_coupling=0.3,0.5")
    cli("sweep", SCEN / "fucus.toml", *axes, *SHORT_SETS, "--workers", "1", "--progress", "none", "--out",
        tmp_path / "cli")
    outcome = api.parameter_sweep(SCEN / "fucus.toml", grid={"wall.flow_coupling": [0.3, 0.5]}, overrides=SHORT,
                                  workers=1, out=tmp_path / "api")
    assert outcome.exit_code == 0
    same_files(tmp_path / "cli", tmp_path / "api")


def test_anisotropy_writes_the_same_files_both_ways(short_run, tmp_path):
    cli("anisotropy", short_run, "--out", tmp_path / "cli")
    report = api.anisotropy([short_run], out=tmp_path / "api")
    assert report["written"] == tmp_path / "api"
    same_files(tmp_path / "cli", tmp_path / "api")


def _outline_of(run: Path, t: float) -> Path:
    rows = [r for r in read_rows(run / "outline.csv")[0] if float(r["t"]) == t]
    path = run.parent / f"outline-{t}.csv"
    path.write_text("r,z\n" + "".join(f"{r['r']},{r['z']}\n" for r in rows))
    return path


def test_infer_writes_the_same_files_both_ways(short_run, tmp_path):
    outline = _outline_of(short_run, 0.05)
    opts = ("--tip-speed", "1", "--units", "nondimensional")
    cli("infer", outline, *opts, "--out", tmp_path / "cli")
    result = api.infer(outline, 1.0, units="nondimensional", out=tmp_path / "api")
    assert result.written == tmp_path / "api"
    same_files(tmp_path / "cli", tmp_path / "api")


def _contour(tmp_path: Path) -> Path:
    """Three frames of a capped tube traced elsewhere (pixels), the tip moving up 4 px a frame."""
    rows = []
    for frame in range(3):
        top = 60.0 - 4 * frame
        flank = [(40.0, top + 80 - k) for k in range(0, 80, 2)]
        cap = [(80 - 40 * math.cos(math.pi * k / 60), top - 40 * math.sin(math.pi * k / 60)) for k in range(61)]
        other = [(120.0, top + k) for k in range(0, 80, 2)]
        rows += [(frame + 1, x, y) for x, y in flank + cap + other]
    table = tmp_path / "tip.csv"
    table.write_text("frame,x,y\n" + "".join(f"{f},{x:.4f},{y:.4f}\n" for f, x, y in rows))
    return table


def test_outline_writes_the_same_files_both_ways(tmp_path):
    table = _contour(tmp_path)
    cli("outline", "--contour", table, "--pixel-size", "0.1um", "--interval", "1 min", "--out", tmp_path / "cli")
    series = api.outline(contour=table, pixel_size="0.1um", interval="1 min", out=tmp_path / "api")
    assert series.written == tmp_path / "api"
    same_files(tmp_path / "cli", tmp_path / "api")


def test_fit_writes_the_same_files_both_ways(tmp_path):
    (tmp_path / "truth.toml").write_text(cell_toml(width=0.5))
    truth = api.simulate(tmp_path / "truth.toml", out=tmp_path / "truth", plots=False)
    rows = [(float(t), float(r[i]), float(z[i])) for t, r, z in truth.outlines if t > 0.05 for i in range(0, len(r), 2)]
    (tmp_path / "obs.csv").write_text("t,r,z\n" + "".join(f"{t!r},{a!r},{b!r}\n" for t, a, b in rows))
    start = tmp_path / "start.toml"
    start.write_text(cell_toml(width=0.56))
    cli("fit", start, "--data", tmp_path / "obs.csv", "--free", "wall.extensibility.width=0.2:1", "--progress",
        "none", "--out", tmp_path / "cli")
    result = api.fit(start, tmp_path / "obs.csv", {"wall.extensibility.width": (0.2, 1.0)}, out=tmp_path / "api")
    assert result.written == tmp_path / "api"
    same_files(tmp_path / "cli", tmp_path / "api")


def test_paper_writes_the_same_files_both_ways(tmp_path):
    cli("paper", "--figure", "5", "--quick", "--out", tmp_path / "cli")
    made = api.paper(["5"], quick=True, out=tmp_path / "api")
    assert made.written == tmp_path / "api" and made.exit_code == 0
    same_files(tmp_path / "cli", tmp_path / "api")


def test_scenarios_copy_writes_the_same_files_both_ways(tmp_path):
    cli("scenarios", "copy", "fit-cell", tmp_path / "cli")
    written = api.copy_scenario("fit-cell", tmp_path / "api")
    assert written[0].parent == tmp_path / "api"
    same_files(tmp_path / "cli", tmp_path / "api")


def test_the_commands_that_write_nothing_say_what_their_functions_return():
    said = cli("check", "fucus")
    found = api.check("fucus")
    assert f"fucus.toml: ok ({found.name}: {found.shape}, {found.points} points" in said
    said = cli("explain", "pulsatile")
    ex = api.explain("pulsatile")
    assert all(f"  {i}. {stage}" in said for i, stage in enumerate(ex.stages, 1)) and ex.stages
    said = cli("scenarios")
    assert all(e.name in said for e in api.shipped_scenarios().entries)
    said = cli("plugins")
    assert all(row["name"] in said for row in api.plugin_catalogue().rows)
    assert cli("version").strip() == api.version()


@pytest.mark.parametrize("args, call, code", [
    (["run", "no-such-scenario"], lambda: api.simulate("no-such-scenario"), 2),
    (["run", "fucus", "--set", "cell.radius=-1"], lambda: api.simulate("fucus", {"cell.radius": -1}), 2),
    (["steady", "fig9", "--tip-speed", "-1"], lambda: api.steady("fig9", tip_speed=-1), 2),
    (["paper", "--figure", "12"], lambda: api.paper(["12"]), 2),
    (["anisotropy", "x", "--out", "a.png"], lambda: api.anisotropy(["x"], out="a.png"), 2),
])
def test_an_error_carries_the_exit_code_the_command_line_ends_with(args, call, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, args)
    with pytest.raises(Exception) as raised:
        call()
    assert res.exit_code == code == raised.value.exit_code
    assert f"error: {raised.value}" in res.output


def test_the_old_spelling_set_still_works_and_nothing_else_slips_through():
    assert api.load("fucus", set={"stop.t_end": 0.5}).stop.t_end == 0.5
    assert api.load("fucus", overrides={"stop.t_end": 0.5}).stop.t_end == 0.5
    with pytest.raises(TypeError, match="both"):
        api.load("fucus", {"stop.t_end": 0.5}, set={"stop.t_end": 0.4})
    with pytest.raises(TypeError, match="sett"):
        api.simulate("fucus", sett={"stop.t_end": 0.5})


def test_the_figure_sink_is_handed_down_not_read_from_the_environment(monkeypatch):
    """Figures go to a figure process only through the sink made at the entrance: an in-process
    caller (a test, the Python API) draws them itself whatever the environment says."""
    from tipcli.output.figure_process import FigureSink

    monkeypatch.setenv("TIPCLI_FIGURE_PROCESS", "1")
    assert FigureSink.from_environment().enabled
    assert FigureSink.from_environment({"TIPCLI_FIGURE_PROCESS": "0"}).enabled is False
    off = FigureSink(enabled=False)
    assert off.for_run(plots=True) is None
    import tipcli.cli as cli_module

    assert not hasattr(cli_module, "FIGURE_PROCESS")


def test_the_command_line_imports_a_commands_module_only_when_it_runs():
    import subprocess
    import sys

    code = ("import sys\nfrom tipcli.cli import app\n"
            "try:\n    app(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.startswith('tipcli.usecases') or m in ('numpy', 'matplotlib')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip().splitlines()[-1] == "[]"
