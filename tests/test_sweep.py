"""``tipcli sweep``: axes, member directories, failures, resume, the live display and the Dask path.

Members are tiny (21 points, t_end 0.2) so that the whole file runs in well under a minute.
"""
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rich.console import Console
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.scenario import load_scenario
from tipcli.sweep.design import (Member, design_from_options, parameters_id, parse_values, toml_value)
from tipcli.sweep.display import Counts, PlainSweepProgress, RichSweepProgress

ROOT = Path(__file__).resolve().parent.parent
SCEN = ROOT / "scenarios"
FIG8 = SCEN / "fig8.toml"
runner = CliRunner()

TINY = ["--set", "numerics.points=21", "--set", "stop.t_end=0.2", "--progress", "none", "--no-plots",
        "--no-gallery"]
COLUMNS = ["status", "stop_reason", "steps", "wall_seconds", "tip_speed", "pole_curvature", "dome_length",
           "dome_width", "error_vs_analytic", "error_estimate", "accuracy_met"]


def sweep(*args):
    return runner.invoke(app, ["sweep", *map(str, args)])


def rows(out: Path) -> list[dict]:
    from tipcli.output.columns import read_rows  # headers "name [unit]"

    return read_rows(out / "summary.csv")[0]


def plan(out: Path) -> dict:
    return json.loads((out / "sweep.json").read_text())


# ----------------------------------------------------------------------------- axes


def test_grid_is_the_cartesian_product_with_one_directory_per_member(tmp_path):
    out = tmp_path / "grid"
    res = sweep(FIG8, "--out", out, "--grid", "wall.extensibility.center=0.0,0.3",
                "--grid", "wall.flow_coupling=0.3,0.45", "--workers", 2, *TINY)
    assert res.exit_code == 0, res.output
    table = rows(out)
    assert list(table[0]) == ["member", "wall.extensibility.center", "wall.flow_coupling", *COLUMNS]
    pairs = [(float(r["wall.extensibility.center"]), float(r["wall.flow_coupling"])) for r in table]
    assert pairs == [(0.0, 0.3), (0.0, 0.45), (0.3, 0.3), (0.3, 0.45)]  # first axis varies slowest
    for r in table:
        assert r["status"] == "completed" and int(r["steps"]) > 0
        for key in ("tip_speed", "pole_curvature", "dome_length", "dome_width", "wall_seconds"):
            assert float(r[key]) > 0
        assert r["error_vs_analytic"] == ""  # fig8 has no analytic reference
        member = out / "members" / r["member"]
        assert {"summary.json", "profile.csv", "history.csv", "outline.csv", "scenario.json"} <= \
            {p.name for p in member.iterdir()}
        resolved = json.loads((member / "scenario.json").read_text())
        assert resolved["wall"]["flow_coupling"] == float(r["wall.flow_coupling"])
        # every member estimates its own error, as tipcli run does
        estimate = json.loads((member / "summary.json").read_text())["error_estimate"]
        assert estimate["value"] > 0 and float(r["error_estimate"]) == pytest.approx(estimate["value"])
        assert r["accuracy_met"] == ("true" if estimate["met"] else "false")
        assert resolved["numerics"]["points"] == 21  # --set applies to every member
        # The directory name is the stable hash of the member's resolved values.
        overrides = ["numerics.points=21", "stop.t_end=0.2",
                     f"wall.extensibility.center={r['wall.extensibility.center']}",
                     f"wall.flow_coupling={r['wall.flow_coupling']}"]
        assert r["member"] == parameters_id(load_scenario(FIG8, overrides).resolved)
    # Moving the extensibility maximum off the pole flattens the pole.
    assert float(table[2]["pole_curvature"]) < float(table[0]["pole_curvature"])
    assert "sweep summary" in res.output and "4 of 4 members ok" in res.output


def test_zip_axes_move_together_and_must_have_equal_lengths(tmp_path):
    out = tmp_path / "zip"
    res = sweep(SCEN / "fig9.toml", "--out", out, "--zip", "wall.flow_coupling.at_pole=0.0,0.5",
                "--zip", "wall.flow_coupling.at_end=0.5,0.0", "--workers", 2, *TINY)
    assert res.exit_code == 0, res.output
    pairs = [(float(r["wall.flow_coupling.at_pole"]), float(r["wall.flow_coupling.at_end"])) for r in rows(out)]
    assert pairs == [(0.0, 0.5), (0.5, 0.0)]
    res = sweep(SCEN / "fig9.toml", "--out", tmp_path / "bad", "--zip", "wall.flow_coupling.at_pole=0.0,0.5",
                "--zip", "wall.flow_coupling.at_end=0.5", *TINY)
    assert res.exit_code == 2
    assert "same number of values" in res.output and not (tmp_path / "bad").exists()


def test_random_members_are_reproducible_from_the_seed(tmp_path):
    out = tmp_path / "random"
    args = ["--random", 3, "--seed", 7, "--range", "wall.flow_coupling=0.2:0.4",
            "--range", "wall.extensibility.width=log:0.2:0.3", "--workers", 2, *TINY]
    res = sweep(FIG8, "--out", out, *args)
    assert res.exit_code == 0, res.output
    table = rows(out)
    assert len(table) == 3
    for r in table:
        assert 0.2 <= float(r["wall.flow_coupling"]) <= 0.4
        assert 0.2 <= float(r["wall.extensibility.width"]) <= 0.3
        assert r["status"] == "completed"
    assert len({r["wall.flow_coupling"] for r in table}) == 3
    # The same seed gives the same members: a resumed sweep finds them all complete.
    res = sweep(FIG8, "--out", out, *args, "--resume")
    assert res.exit_code == 0, res.output
    assert "resuming: 3 of 3 members complete, 0 to run" in res.output
    other = design_from_options(ranges=["wall.flow_coupling=0.2:0.4"], samples=3, seed=8).points()
    assert [p["wall.flow_coupling"] for p in other] != [float(r["wall.flow_coupling"]) for r in table]


def test_axes_from_the_scenario_sweep_table(tmp_path):
    text = FIG8.read_text() + """
[sweep]
grid = { "wall.flow_coupling" = [0.3, 0.4] }
[sweep.random]
samples = 2
seed = 3
ranges = { "wall.extensibility.width" = [0.2, 0.3] }
"""
    scenario = tmp_path / "with-sweep.toml"
    scenario.write_text(text)
    # A single run ignores the table.
    assert runner.invoke(app, ["check", str(scenario)]).exit_code == 0
    out = tmp_path / "table"
    res = sweep(scenario, "--out", out, "--workers", 2, *TINY)
    assert res.exit_code == 0, res.output
    table = rows(out)
    assert [float(r["wall.flow_coupling"]) for r in table] == [0.3, 0.3, 0.4, 0.4]
    assert table[0]["wall.extensibility.width"] == table[2]["wall.extensibility.width"]
    assert plan(out)["axes"]["random"] == {"samples": 2, "seed": 3, "ranges": {"wall.extensibility.width": "0.2:0.3"}}
    # Command-line axes replace the table.
    res = sweep(scenario, "--out", tmp_path / "cli", "--grid", "wall.flow_coupling=0.35", *TINY)
    assert res.exit_code == 0 and len(rows(tmp_path / "cli")) == 1
    # Unknown keys inside the table are still errors that name the key.
    scenario.write_text(text.replace("samples = 2", "sample = 2"))
    res = runner.invoke(app, ["check", str(scenario)])
    assert res.exit_code == 2 and "[sweep.random.sample]" in res.output and "samples" in res.output
    scenario.write_text(FIG8.read_text() + '\n[sweep]\ngrids = { "wall.flow_coupling" = [0.3] }\n')
    res = sweep(scenario, "--out", tmp_path / "x", *TINY)
    assert res.exit_code == 2 and "[sweep.grids]" in res.output


def test_invalid_axis_key_exits_2_before_anything_runs(tmp_path):
    out = tmp_path / "typo"
    res = sweep(FIG8, "--out", out, "--grid", "wall.extensibilty.center=0.0,0.3", *TINY)
    assert res.exit_code == 2
    assert "wall.extensibilty" in res.output and "did you mean 'extensibility'" in res.output
    assert not out.exists()
    res = sweep(FIG8, "--out", out, *TINY)
    assert res.exit_code == 2 and "no sweep axes" in res.output
    res = sweep(FIG8, "--out", out, "--random", 2, "--range", "wall.flow_coupling=0.4:0.2", *TINY)
    assert res.exit_code == 2 and "low end must be below the high end" in res.output


# ----------------------------------------------------------------------------- failures


def test_failing_members_are_recorded_while_the_others_finish(tmp_path):
    out = tmp_path / "failing"
    # t_end = 3 blows up numerically on this coarse, aggressive grid; flow coupling 1.5 is invalid.
    res = sweep(SCEN / "phycomyces.toml", "--out", out, "--grid", "stop.t_end=0.2,3.0",
                "--grid", "wall.flow_coupling=0.5,1.5", "--set", "numerics.points=11",
                "--set", "numerics.safety=1.0", "--workers", 2, "--progress", "none", "--no-plots")
    assert res.exit_code == 3, res.output
    by_values = {(r["stop.t_end"], r["wall.flow_coupling"]): r for r in rows(out)}
    ok = by_values[("0.2", "0.5")]
    assert ok["status"] == "completed"
    numerical = by_values[("3.0", "0.5")]
    summary = json.loads((out / "members" / numerical["member"] / "summary.json").read_text())
    assert numerical["status"] == "failed" and summary["status"] == "failed"
    assert summary["diagnosis"]["time"] > 0.2 and summary["diagnosis"]["what"] in numerical["stop_reason"]
    for key in (("0.2", "1.5"), ("3.0", "1.5")):
        assert by_values[key]["status"] == "failed"
        assert "flow coupling must lie in (-1, 1)" in by_values[key]["stop_reason"]
        assert not (out / "members" / by_values[key]["member"]).exists()
    assert "1 of 4 members ok, 3 not" in res.output
    png = out / "gallery.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_member_that_does_not_load_is_recorded_without_running(tmp_path):
    out = tmp_path / "unloadable"
    res = sweep(FIG8, "--out", out, "--grid", "numerics.points=21,5", *TINY[2:])
    assert res.exit_code == 3, res.output
    bad = [r for r in rows(out) if r["numerics.points"] == "5"][0]
    assert bad["status"] == "failed" and "must be at least 9" in bad["stop_reason"]
    assert [r["status"] for r in rows(out) if r["numerics.points"] == "21"] == ["completed"]


def test_fail_fast_cancels_the_members_not_started(tmp_path):
    out = tmp_path / "fast"
    res = sweep(FIG8, "--out", out, "--grid", "wall.flow_coupling=1.5,0.3,0.35,0.4,0.45", "--workers", 1,
                "--fail-fast", *TINY)
    assert res.exit_code == 3, res.output
    statuses = [r["status"] for r in rows(out)]
    assert statuses[0] == "failed"
    assert statuses.count("cancelled") >= 3  # at most the one member already queued ran
    for r in rows(out):
        if r["status"] == "cancelled":
            assert not (out / "members" / r["member"]).exists()


# ----------------------------------------------------------------------------- resume


def test_resume_after_a_kill_keeps_complete_members_and_reruns_the_rest(tmp_path):
    out = tmp_path / "killed"
    args = ["sweep", str(FIG8), "--out", str(out), "--grid", "stop.t_end=0.1,1.5,1.6", "--workers", "1",
            "--set", "numerics.points=21", "--no-plots"]
    proc = subprocess.Popen([sys.executable, "-m", "tipcli", *args, "--progress", "plain", "--no-gallery"],
                            cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    members = out / "members"

    def complete():  # members/<id>/summary.json; a staging directory (.<id>.*.partial) does not count
        return {p.parent.name: p.stat().st_mtime_ns for p in members.glob("*/summary.json")
                if not p.parent.name.startswith(".")}

    try:
        deadline = time.monotonic() + 60
        while not complete():
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker processes
        proc.wait()
    ids = [m["id"] for m in plan(out)["members"]]
    done = complete()
    assert ids[0] in done and len(done) < 3
    left = [i for i in ids if i not in done]
    # What a member killed mid-write leaves: its claimed folder (no summary.json), a staging folder.
    unfinished = left[-1]
    from tipcli.output.folders import MARKER, claim

    claim(members / unfinished, "run", in_sweep=True).release()
    stage = members / f".{unfinished}.abc.partial"
    stage.mkdir()
    (stage / ".tipcli").write_text('{"kind": "run", "status": "staging"}')
    if len(left) == 2:  # what a member killed as it claimed its folder leaves: an empty mark
        shutil.rmtree(members / left[0], ignore_errors=True)
        (members / left[0]).mkdir()
        (members / left[0] / MARKER).write_text("")

    res = runner.invoke(app, args + ["--resume", "--progress", "none"])
    assert res.exit_code == 0, res.output
    assert f"resuming: {len(done)} of 3 members complete, {3 - len(done)} to run" in res.output
    for mid, mtime in done.items():
        assert (members / mid / "summary.json").stat().st_mtime_ns == mtime  # not recomputed
    assert (members / unfinished / "summary.json").exists()
    assert not list(members.glob(".*"))
    assert sorted(p.name for p in members.iterdir()) == sorted(ids)  # each member in its own folder
    assert [r["status"] for r in rows(out)] == ["completed"] * 3
    assert (out / "gallery.png").exists()


# ----------------------------------------------------------------------------- figures and processes

QUICK = ["--set", "numerics.points=21", "--set", "stop.t_end=0.2", "--progress", "none"]
MEMBER_PNGS = ["convergence.png", "curvature.png", "shape.png"]


def pngs(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.glob("*.png"))


def test_members_write_their_tables_and_no_figures_unless_asked(tmp_path):
    out = tmp_path / "tables"
    res = sweep(FIG8, "--out", out, "--grid", "wall.flow_coupling=0.3,0.4", "--workers", 2, *QUICK)
    assert res.exit_code == 0, res.output
    members = sorted((out / "members").iterdir())
    assert len(members) == 2
    for m in members:
        assert pngs(m) == []
        assert {"summary.json", "profile.csv", "history.csv", "outline.csv"} <= {p.name for p in m.iterdir()}
    # The sweep's own picture and table are always written.
    assert (out / "gallery.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [r["status"] for r in rows(out)] == ["completed"] * 2
    # --member-figures: every member draws the figures of tipcli run.
    res = sweep(FIG8, "--out", tmp_path / "figures", "--grid", "wall.flow_coupling=0.3", "--workers", 1,
                "--member-figures", *QUICK, "--no-gallery")
    assert res.exit_code == 0, res.output
    (member,) = (tmp_path / "figures" / "members").iterdir()
    for m in (member,):
        assert pngs(m) == MEMBER_PNGS
        assert all((m / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for name in MEMBER_PNGS)


def test_the_sweep_table_may_ask_for_member_figures(tmp_path):
    scenario = tmp_path / "figs.toml"
    scenario.write_text(FIG8.read_text() + '\n[sweep]\nmember_figures = true\n'
                        'grid = { "wall.flow_coupling" = [0.3] }\n')
    res = sweep(scenario, "--out", tmp_path / "a", *QUICK, "--no-gallery")
    assert res.exit_code == 0, res.output
    (member,) = (tmp_path / "a" / "members").iterdir()
    assert pngs(member) == MEMBER_PNGS
    # --no-plots wins over the table; axes on the command line keep the table's choice.
    res = sweep(scenario, "--out", tmp_path / "b", "--no-plots", *QUICK, "--no-gallery")
    assert res.exit_code == 0 and pngs(next((tmp_path / "b" / "members").iterdir())) == []
    res = sweep(scenario, "--out", tmp_path / "c", "--grid", "wall.flow_coupling=0.35", *QUICK, "--no-gallery")
    assert res.exit_code == 0 and pngs(next((tmp_path / "c" / "members").iterdir())) == MEMBER_PNGS
    scenario.write_text(scenario.read_text().replace("member_figures = true", 'member_figures = "yes"'))
    res = sweep(scenario, "--out", tmp_path / "d", *QUICK)
    assert res.exit_code == 2 and "[sweep.member_figures]" in res.output and "true or false" in res.output
    assert not (tmp_path / "d").exists()


def test_a_small_sweep_starts_one_worker_per_member_at_most(tmp_path):
    res = sweep(FIG8, "--out", tmp_path / "one", "--grid", "wall.flow_coupling=0.3", "--workers", 2,
                *QUICK[:4], "--progress", "plain", "--no-gallery")
    assert res.exit_code == 0, res.output
    assert "local process pool, 1 worker" in res.output and "2 workers" not in res.output


def test_a_worker_keeps_its_imports_between_members(tmp_path):
    """The pool's workers run member after member: three members on one worker, one process."""
    from tipcli.sweep.command import SweepOptions, run_sweep

    outcome = run_sweep(SweepOptions(scenario=FIG8, out=tmp_path / "w", grid=["wall.flow_coupling=0.3,0.35,0.4"],
                                     sets=["numerics.points=21", "stop.t_end=0.2"], workers=1, progress="none",
                                     gallery=False))
    assert outcome.exit_code == 0
    workers = {r["worker"] for r in outcome.records.values()}
    assert len(workers) == 1 and os.getpid() not in workers
    # Two workers share four members between them.
    outcome = run_sweep(SweepOptions(scenario=FIG8, out=tmp_path / "w2",
                                     grid=["wall.flow_coupling=0.3,0.35,0.4,0.45"],
                                     sets=["numerics.points=21", "stop.t_end=0.2"], workers=2, progress="none",
                                     gallery=False))
    assert outcome.exit_code == 0 and 1 <= len({r["worker"] for r in outcome.records.values()}) <= 2


# ----------------------------------------------------------------------------- display


def _member(i, **params):
    return Member(id=f"{i:012x}", parameters=params, overrides=[])


def test_rich_display_shows_counts_throughput_and_time_left():
    buf = io.StringIO()
    display = RichSweepProgress(console=Console(file=buf, force_terminal=True, width=120))
    counts = Counts(total=3, skipped=1, started=time.perf_counter() - 2.0)
    display.start(counts, "fig8", "local process pool, 2 workers")
    counts.done, counts.running = 1, 1
    display.member_done(counts, _member(1, center=0.2), {"status": "completed", "stop_reason": "t_end", "elapsed": 1.0})
    counts.failed, counts.running = 1, 0
    display.member_done(counts, _member(2, center=0.4), {"status": "failed", "stop_reason": "boom", "elapsed": 1.0})
    display.end(counts)
    text = buf.getvalue()
    assert "\x1b[" in text
    for label in ("done", "running", "failed", "throughput", "time left", "center=0.4", "sweep finished"):
        assert label in text


def test_plain_lines_name_each_member_and_the_totals():
    buf = io.StringIO()
    display = PlainSweepProgress(stream=buf)
    counts = Counts(total=2, started=time.perf_counter() - 1.0)
    display.start(counts, "fig8", "local process pool, 1 worker")
    counts.done = 1
    display.member_done(counts, _member(1, center=0.2), {"status": "completed", "stop_reason": "t_end", "elapsed": 0.5})
    display.end(counts)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "tipcli: sweep fig8: 2 members, on local process pool, 1 worker"
    assert lines[1].startswith("  [1/2] 000000000001 center=0.2: completed") and "/s eta" in lines[1]
    assert lines[-1].startswith("tipcli: sweep finished: 1 ok, 0 failed")
    assert "\x1b[" not in buf.getvalue()


# ----------------------------------------------------------------------------- values


@pytest.mark.parametrize("value", [0.0, 0.35, 1e-7, -2.5, 3, True, "material", [0.1, 0.2],
                                   {"profile": "linear", "at_pole": 0.0, "at_end": 0.5}])
def test_values_round_trip_through_overrides(value):
    assert parse_values(toml_value(value)) == [value]


def test_grid_values_may_be_tables():
    values = parse_values('{ profile = "linear", at_pole = 0.0, at_end = 0.5 }, 0.3')
    assert values == [{"profile": "linear", "at_pole": 0.0, "at_end": 0.5}, 0.3]
    assert parse_values("material,follows-tip") == ["material", "follows-tip"]


def test_plugin_files_reach_every_worker(tmp_path):
    # The moving-ring scenario without its `plugins` key: the profile and the rule come from --plugin.
    text = (SCEN / "moving-ring.toml").read_text()
    scenario = tmp_path / "ring.toml"
    scenario.write_text("\n".join(l for l in text.splitlines() if not l.startswith("plugins")) + "\n")
    out = tmp_path / "ring"
    args = ["--grid", "wall.extensibility.speed=0.5,1.0", "--workers", 2, *TINY]
    # (The workers are fresh processes: they know the profile only by loading the file themselves.)
    res = sweep(scenario, "--out", out, "--plugin", ROOT / "plugins" / "ring.py",
                "--plugin", ROOT / "plugins" / "pole_settled.py", *args)
    assert res.exit_code == 0, res.output
    table = rows(out)
    assert [r["status"] for r in table] == ["completed", "completed"]
    assert table[0]["tip_speed"] != table[1]["tip_speed"]  # the ring's speed made a difference
    res = sweep(scenario, "--out", tmp_path / "broken", "--plugin", tmp_path / "missing.py", *args)
    assert res.exit_code == 2 and "--plugin" in res.output and "missing.py" in res.output
    assert not (tmp_path / "broken").exists()


# ----------------------------------------------------------------------------- dask


def test_dask_executor_on_a_local_cluster(tmp_path):
    pytest.importorskip("distributed", reason="the Dask executor needs the optional 'distributed' package "
                                              "(pip install 'tipcli[dask]')")
    out = tmp_path / "dask"
    res = sweep(FIG8, "--out", out, "--executor", "dask", "--workers", 2,
                "--grid", "wall.extensibility.center=0.0,0.3", *TINY[:4], "--progress", "plain")
    assert res.exit_code == 0, res.output
    assert "local Dask cluster, 2 workers" in res.output
    assert [r["status"] for r in rows(out)] == ["completed", "completed"]
    # The same outputs as on the process pool: tables in the members, the gallery in the sweep.
    assert all(pngs(m) == [] and (m / "profile.csv").is_file() for m in (out / "members").iterdir())
    assert (out / "gallery.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The same members as the process pool would give: same ids.
    local = tmp_path / "local"
    res = sweep(FIG8, "--out", local, "--grid", "wall.extensibility.center=0.0,0.3", "--workers", 1, *TINY)
    assert [r["member"] for r in rows(local)] == [r["member"] for r in rows(out)]


def _worker_settings():
    import os

    import dask

    return {"trim": os.environ.get("MALLOC_TRIM_THRESHOLD_"), "omp": os.environ.get("OMP_NUM_THREADS"),
            "profile": dask.config.get("distributed.worker.profile.enabled")}


def test_the_sweeps_own_dask_workers_run_quietly():
    pytest.importorskip("distributed", reason="the Dask executor needs the optional 'distributed' package "
                                              "(pip install 'tipcli[dask]')")
    from tipcli.sweep.execute import SweepExecutor

    with SweepExecutor("dask", workers=1) as pool:
        settings = list(pool._client.run(_worker_settings).values())
        assert pool.executor.submit(sum, [1, 2]).result() == 3
    # No malloc trimming (3.5x the page faults per member), single-threaded BLAS, no stack sampler.
    assert settings == [{"trim": None, "omp": "1", "profile": False}]


@pytest.mark.parametrize("name, keys, count", [
    ("fig8-sweep", ["wall.extensibility.center"], 4),
    ("fig9-sweep", ["wall.flow_coupling.at_pole", "wall.flow_coupling.at_end"], 5),
])
def test_shipped_sweeps_resolve_to_distinct_members(name, keys, count):
    from tipcli.sweep.design import design_from_table, plan_members

    path = SCEN / "sweeps" / f"{name}.toml"
    sc = load_scenario(path)
    assert sc.numerics.points == 31
    design = design_from_table(sc.sweep, path)
    assert design.keys == keys
    members, duplicates = plan_members(path, design)
    assert len(members) == count and duplicates == 0 and not any(m.error for m in members)
    assert len({m.id for m in members}) == count


def test_members_that_miss_their_accuracy_are_counted_in_the_closing_lines(tmp_path):
    """The yield band at 41 points misses 1e-3 more than a hundredfold (kappa_s jumps): each member
    says so in summary.csv (error_estimate, accuracy_met false) and the sweep's closing lines count
    them; members of a case that meets it (Fig. 8 at 21 points, t = 0.2) add no such line."""
    out = tmp_path / "band"
    res = sweep("yield-band", "--out", out, "--grid", "wall.yield_stress=1.15,1.16", "--set", "numerics.points=41",
                "--workers", 2, "--no-plots")
    assert res.exit_code == 0, res.output
    table = rows(out)
    assert all(r["accuracy_met"] == "false" and float(r["error_estimate"]) > 0.05 for r in table)
    worst = max(float(r["error_estimate"]) for r in table) / 1e-3
    assert (f"warning: 2 of 2 members miss their stated accuracy by more than 2x (by up to {worst:.3g}x"
            in " ".join(res.output.split()))
    fine = sweep(FIG8, "--out", tmp_path / "fine", "--grid", "wall.flow_coupling=0.3,0.45", *TINY)
    assert fine.exit_code == 0 and "miss their stated accuracy" not in fine.output
    assert all(r["accuracy_met"] == "true" for r in rows(tmp_path / "fine"))


def test_resume_with_another_scenario_is_refused_and_changes_nothing(tmp_path):
    out = tmp_path / "s"
    first = sweep(str(FIG8), "--out", str(out), "--grid", "stop.t_end=0.1,0.2", *TINY)
    assert first.exit_code == 0, first.output
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    other = sweep(str(SCEN / "fucus.toml"), "--out", str(out), "--grid", "stop.t_end=0.1,0.2", "--resume", *TINY)
    assert other.exit_code == 2
    assert f"which sweeps {FIG8}" in other.output and "another --out for a new sweep" in other.output
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    moved = tmp_path / "elsewhere" / FIG8.name  # the same file moved (or a shipped one, installed again)
    moved.parent.mkdir()
    moved.write_text(FIG8.read_text())
    again = sweep(str(moved), "--out", str(out), "--grid", "stop.t_end=0.1,0.2", "--resume", *TINY)
    assert again.exit_code == 0 and "resuming: 2 of 2 members complete, 0 to run" in again.output
