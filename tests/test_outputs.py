"""Nothing a user has is ever lost: the output-folder policy, failures while writing, signals,
concurrent writers and provenance (tipcli.output.folders, tipcli.extensions.provenance)."""
from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from helpers import ctrl_c_default
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.output.folders import MARKER, OutputError, claim, deferred_signals, read_marker

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
FAST = ["--set", "numerics.points=21", "--set", "stop.t_end=0.05", "--no-plots", "--progress", "none"]
runner = CliRunner()


def run(*args):
    return runner.invoke(app, ["run", str(SCEN / "fucus.toml"), *map(str, args), *FAST])


def tree(folder: Path) -> dict:
    """Every file under ``folder`` with its bytes' hash: what a user has there."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def no_staging(folder: Path) -> bool:
    return not [p for p in folder.rglob("*") if p.name.endswith(".partial") or ".old-" in p.name]


# ----------------------------------------------------------------------------- refusals


def test_a_folder_with_foreign_files_is_refused_and_kept(tmp_path):
    important = tmp_path / "important"
    important.mkdir()
    (important / "notes.txt").write_text("data\n")
    before = tree(tmp_path)
    res = run("--out", important)
    assert res.exit_code == 2
    assert "tipcli did not write" in res.output and "notes.txt" in res.output
    assert "Traceback" not in res.output
    assert tree(tmp_path) == before


@pytest.mark.parametrize("where", [".", "parent", "grandparent", ""])
def test_the_working_directory_and_its_parents_are_refused(tmp_path, monkeypatch, where):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    (work / "mine.txt").write_text("keep\n")
    monkeypatch.chdir(work)
    out = {".": ".", "parent": "..", "grandparent": "../..", "": ""}[where]
    before = tree(tmp_path)
    res = run("--out", out)
    assert res.exit_code == 2, res.output
    assert "refused" in res.output or "empty" in res.output
    assert tree(tmp_path) == before
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a", "b", "mine.txt"]


def test_the_home_folder_is_refused(tmp_path, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    res = run("--out", "~")
    assert res.exit_code == 2 and "home folder" in res.output
    assert list(home.iterdir()) == []


def test_an_existing_file_is_refused_and_kept(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("precious\n")
    res = run("--out", afile)
    assert res.exit_code == 2 and "existing file" in res.output
    assert afile.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_an_output_under_a_file_fails_before_the_simulation(tmp_path):
    (tmp_path / "afile").write_text("x")
    start = time.perf_counter()
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(tmp_path / "afile" / "run"),
                              "--set", "stop.t_end=1000", "--no-plots", "--progress", "none"])
    assert res.exit_code == 2, res.output
    assert "cannot create" in res.output and "Traceback" not in res.output
    assert time.perf_counter() - start < 60  # t_end = 1000 would take hours: nothing was simulated
    assert (tmp_path / "afile").read_text() == "x"


def test_an_output_under_proc_fails_with_one_message(tmp_path):
    if not Path("/proc/self").exists():
        pytest.skip("no /proc")
    res = run("--out", "/proc/tipcli-test-out")
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert res.output.count("error:") == 1


# ----------------------------------------------------------------------------- earlier results


def test_a_rerun_keeps_the_earlier_result_and_writes_beside_it(tmp_path):
    out = tmp_path / "r"
    assert run("--out", out).exit_code == 0
    first = tree(out)
    res = run("--out", out)
    assert res.exit_code == 0, res.output
    assert tree(out) == first
    second = tmp_path / "r-2"
    assert (second / "summary.json").exists() and "r-2" in res.output
    assert read_marker(second)["status"] == "written"


def test_overwrite_replaces_an_earlier_tipcli_result(tmp_path):
    out = tmp_path / "r"
    assert run("--out", out).exit_code == 0
    old = json.loads((out / "summary.json").read_text())["provenance"]["started_utc"]
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--overwrite", *FAST,
                              "--set", "stop.t_end=0.06"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert abs(summary["t_end"] - 0.06) < 1e-12 and old
    assert not (tmp_path / "r-2").exists()
    assert no_staging(tmp_path)


def test_a_folder_of_another_kind_is_never_replaced(tmp_path):
    out = tmp_path / "s"
    res = runner.invoke(app, ["steady", str(SCEN / "steady-convergence.toml"), "--out", str(out), "--points", "201"])
    assert res.exit_code == 0, res.output
    before = tree(out)
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--overwrite", *FAST])
    assert res.exit_code == 2 and "tipcli steady, not of a run" in res.output
    assert tree(out) == before


def test_an_interrupted_run_never_replaces_a_complete_result(tmp_path):
    from tipcli.output.writer import write_run
    from tipcli.running.loop import simulate
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    built = build(load_scenario(SCEN / "fucus.toml", ["numerics.points=21", "stop.t_end=0.02"]))
    result = simulate(built)
    out = tmp_path / "r"
    assert write_run(built, result, out, plots=False) == claim_path(out)
    complete = tree(out)
    result.status, result.stop_reason = "interrupted", "interrupted by the user"
    folder = claim(out, "run", overwrite=True)  # even when asked to overwrite
    written = write_run(built, result, folder, plots=False)
    assert tree(out) == complete
    assert written == claim_path(tmp_path / "r-2")
    assert json.loads((written / "summary.json").read_text())["status"] == "interrupted"
    assert any("complete earlier result" in n for n in folder.notes)


def claim_path(p: Path) -> Path:
    return Path(os.path.abspath(p))


def test_a_killed_runs_claim_is_reused_but_not_counted_as_a_result(tmp_path):
    out = tmp_path / "r"
    folder = claim(out, "run")
    folder.release()  # the process that claimed it died before writing: the mark says "claimed"
    assert read_marker(out)["status"] == "claimed"
    res = run("--out", out)
    assert res.exit_code == 0, res.output
    assert (out / "summary.json").exists() and not (tmp_path / "r-2").exists()


@pytest.mark.parametrize("name", ["", ".", "..", "../x", "/abs/x", "a\\b", "a\0b", "x" * 300])
def test_check_refuses_names_that_are_not_one_folder(tmp_path, name):
    text = (SCEN / "fucus.toml").read_text()
    lines = [f"name = {json.dumps(name)}" if line.startswith("name =") else line for line in text.splitlines()]
    scen = tmp_path / "n.toml"
    scen.write_text("\n".join(lines) + "\n")
    res = runner.invoke(app, ["check", str(scen)])
    assert res.exit_code == 2, res.output
    assert "[name]" in res.output and "Traceback" not in res.output


def test_a_name_that_looks_like_mathtext_is_drawn_literally(tmp_path):
    text = (SCEN / "fucus.toml").read_text()
    scen = tmp_path / "m.toml"
    scen.write_text("\n".join('name = "a$^{$b"' if line.startswith("name =") else line
                              for line in text.splitlines()) + "\n")
    out = tmp_path / "m"
    res = runner.invoke(app, ["run", str(scen), "--out", str(out), "--set", "numerics.points=21",
                              "--set", "stop.t_end=0.02", "--progress", "none"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert "output_problems" not in summary
    for png in ("shape.png", "curvature.png", "convergence.png"):
        assert (out / png).stat().st_size > 10_000


# ----------------------------------------------------------------------------- failures while writing


def test_a_figure_that_fails_keeps_the_tables_and_exits_4(tmp_path, monkeypatch):
    import tipcli.output.plots as plots

    def broken(*args, **kwargs):
        raise RuntimeError("no font for this")

    monkeypatch.setattr(plots, "_shape_figure", broken)
    out = tmp_path / "f"
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--set", "numerics.points=21",
                              "--set", "stop.t_end=0.02", "--progress", "none"])
    assert res.exit_code == 4, res.output
    assert "shape.png not written" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["output_problems"] == ["shape.png not written: RuntimeError: no font for this"]
    assert (out / "profile.csv").stat().st_size > 0 and (out / "curvature.png").exists()
    assert not (out / "shape.png").exists()


def test_a_write_error_keeps_the_earlier_result_and_leaves_no_staging(tmp_path, monkeypatch):
    import errno

    import tipcli.output.writer as writer

    out = tmp_path / "w"
    assert run("--out", out).exit_code == 0
    before = tree(out)

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(writer, "write_csv", full)
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--overwrite", *FAST])
    assert res.exit_code == 4, res.output
    assert "No space left on device" in res.output and "Traceback" not in res.output
    assert tree(out) == before
    assert no_staging(tmp_path)


def _mount(where: Path, options: str) -> bool:
    where.mkdir(parents=True, exist_ok=True)
    ok = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)],
                        capture_output=True).returncode == 0
    return ok


@pytest.fixture
def mounts(tmp_path):
    made = []

    def mount(name: str, options: str) -> Path:
        where = tmp_path / name
        if os.geteuid() != 0 or not _mount(where, options):
            pytest.skip("needs permission to mount a tmpfs")
        made.append(where)
        return where

    yield mount
    for where in made:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


@pytest.mark.parametrize("size", ["200k", "24k"])
def test_a_full_disk_gives_one_message_and_no_half_written_result(mounts, size):
    """200 kB hold the tables but not every figure: the tables are kept, the figure is named.
    24 kB do not hold the tables: nothing is left, neither the claim nor a staging folder."""
    disk = mounts(f"full-{size}", f"size={size}")
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(disk / "r"),
                              "--set", "numerics.points=41", "--set", "stop.t_end=0.3", "--progress", "none"])
    assert res.exit_code == 4, res.output
    assert "No space left on device" in res.output and "Traceback" not in res.output
    assert res.output.count("error:") == 1
    if (disk / "r").exists():
        summary = json.loads((disk / "r" / "summary.json").read_text())
        assert summary["status"] == "completed" and summary["output_problems"]
        assert (disk / "r" / "profile.csv").read_text().count("\n") == 42
        assert [p.name for p in disk.iterdir()] == ["r"]
    else:
        assert size == "24k" and list(disk.iterdir()) == []


def test_a_read_only_disk_is_refused_before_the_simulation(mounts):
    disk = mounts("ro", "ro,size=1m")
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(disk / "r"),
                              "--set", "stop.t_end=1000", "--progress", "none"])
    assert res.exit_code == 2, res.output
    assert "Read-only file system" in res.output and "Traceback" not in res.output


# ----------------------------------------------------------------------------- concurrent writers


def test_concurrent_claims_of_one_folder_never_share_it(tmp_path):
    got, errors = [], []

    def one():
        try:
            got.append(claim(tmp_path / "r", "run"))
        except OutputError as exc:  # pragma: no cover - the test fails below
            errors.append(exc)

    threads = [threading.Thread(target=one) for _ in range(12)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len({f.path for f in got}) == 12
    with pytest.raises(OutputError, match="another tipcli process"):
        claim(tmp_path / "r", "run", overwrite=True)
    for f in got:
        f.release()


def test_runs_started_together_into_one_folder_each_keep_their_result(tmp_path):
    out = tmp_path / "r"
    procs = [_start(["run", SCEN / "fucus.toml", "--out", out, *FAST, "--set", f"stop.t_end={0.02 + 0.01 * i}"],
                    tmp_path) for i in range(3)]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        assert "Traceback" not in err
    folders = sorted(tmp_path.glob("r*"))
    assert [f.name for f in folders] == ["r", "r-2", "r-3"]
    ends = sorted(round(json.loads((f / "summary.json").read_text())["t_end"], 6) for f in folders)
    assert ends == [0.02, 0.03, 0.04]  # no result replaced another
    assert no_staging(tmp_path)


def test_a_run_refuses_a_folder_that_a_sweep_holds(tmp_path):
    from tipcli.sweep.command import _Lock

    sweep = tmp_path / "sw"
    folder = claim(sweep, "sweep")
    (sweep / "members").mkdir()
    with _Lock(sweep):
        before = tree(sweep)
        for target in (sweep, sweep / "members" / "m0"):
            res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(target), "--overwrite", *FAST])
            assert res.exit_code == 2, res.output
            assert "sweep" in res.output
        assert tree(sweep) == before
    folder.release()


# ----------------------------------------------------------------------------- signals


def _start(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "tipcli", *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=ctrl_c_default)


def _wait_for_a_step(proc) -> None:
    """Read stderr until the run reports its first step (the plain progress line "  t=...")."""
    for line in proc.stderr:
        if line.startswith("  t="):
            return
    raise AssertionError("the run ended before it took a step")


@pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_writes_the_last_state_as_interrupted(tmp_path, sig):
    out = tmp_path / "int"
    proc = _start(["run", SCEN / "fucus.toml", "--out", out, "--set", "stop.t_end=100", "--no-plots",
                   "--progress", "plain"], tmp_path)
    _wait_for_a_step(proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0 < summary["t_end"] < 100
    assert read_marker(out)["result"] == "interrupted"
    assert no_staging(tmp_path)


class _Landed(Exception):
    """Raised by the test's SIGTERM handler: the signal was not held."""


def _signal_after_the_first_swap(monkeypatch, action):
    """Make signal.signal run ``action`` once, right after the first handler it swaps."""
    real_signal = signal.signal
    done = []

    def swap(sig, handler):
        previous = real_signal(sig, handler)
        if not done:
            done.append(sig)
            action()
        return previous

    monkeypatch.setattr(signal, "signal", swap)
    return done


@pytest.fixture
def landing_sigterm():
    """SIGTERM raises _Landed for the test's length; SIGINT's handler as it was."""
    def landed(signum, frame):
        raise _Landed

    old_int = signal.getsignal(signal.SIGINT)
    old_term = signal.signal(signal.SIGTERM, landed)
    yield old_int, landed
    signal.signal(signal.SIGTERM, old_term)


def test_a_signal_between_the_two_handler_swaps_is_held_and_lands_afterwards(monkeypatch, landing_sigterm):
    old_int, landed = landing_sigterm
    main = threading.get_ident()
    done = _signal_after_the_first_swap(monkeypatch, lambda: signal.pthread_kill(main, signal.SIGTERM))
    with pytest.raises(KeyboardInterrupt):
        with deferred_signals():
            assert done
    monkeypatch.undo()
    assert signal.getsignal(signal.SIGINT) is old_int
    assert signal.getsignal(signal.SIGTERM) is landed


def test_an_interrupt_that_lands_between_the_swaps_leaves_no_handler_swapped(monkeypatch, landing_sigterm):
    old_int, landed = landing_sigterm

    def lands():  # as a signal taken by another thread would, on the handler not yet swapped
        raise _Landed

    _signal_after_the_first_swap(monkeypatch, lands)
    with pytest.raises(_Landed):
        with deferred_signals():
            pytest.fail("the body ran although the interrupt landed first")
    monkeypatch.undo()
    assert signal.getsignal(signal.SIGINT) is old_int
    assert signal.getsignal(signal.SIGTERM) is landed


@pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")
def test_sigkill_of_a_run_over_a_complete_result_loses_nothing(tmp_path):
    out = tmp_path / "r"
    assert run("--out", out).exit_code == 0
    before = tree(out)
    proc = _start(["run", SCEN / "fucus.toml", "--out", out, "--overwrite", "--set", "stop.t_end=100",
                   "--no-plots", "--progress", "plain"], tmp_path)
    _wait_for_a_step(proc)
    proc.kill()
    proc.communicate(timeout=60)
    assert tree(out) == before
    res = run("--out", out)  # and the next run is not blocked by the killed one
    assert res.exit_code == 0, res.output


def _descendants(pid: int) -> set[int]:
    """The processes below ``pid`` (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            if c not in found:
                found.add(c)
                todo.append(c)
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("executor,sig", [("local", signal.SIGTERM), ("local", signal.SIGKILL),
                                          ("dask", signal.SIGTERM)])
def test_a_killed_sweep_leaves_no_process_behind(tmp_path, executor, sig):
    if executor == "dask":
        pytest.importorskip("distributed")
    out = tmp_path / "sw"
    # A short first member, then three that take minutes: the signal lands while they run.
    proc = _start(["sweep", SCEN / "fig8.toml", "--out", out, "--zip", "stop.t_end=0.02,6,6.1,6.2",
                   "--zip", "numerics.points=21,401,401,401", "--set", "numerics.scheme=paper",
                   "--workers", "2", "--no-plots", "--no-gallery",
                   "--progress", "plain", "--executor", executor], tmp_path)
    for line in proc.stderr:  # the first member finished: the pool and its workers are up
        if "[1/4]" in line:
            break
    workers = _descendants(proc.pid)
    assert workers, "the sweep runs its members in worker processes"
    proc.send_signal(sig)
    out_text, err = proc.communicate(timeout=120)
    deadline = time.monotonic() + 60
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in workers if _alive(p)]
    assert "Traceback" not in err and "Traceback" not in out_text
    summary_csv = (out / "summary.csv").read_text()
    members = [m for m in (out / "members").iterdir() if (m / "summary.json").exists()]
    assert members  # the finished member is kept
    if sig == signal.SIGTERM:
        assert proc.returncode == 130
        assert "pending" not in summary_csv and "interrupted" in summary_csv
        assert "to run with --resume" in out_text
        assert "distributed." not in err + out_text  # one line of the sweep's own, not Dask's log


@pytest.mark.parametrize("executor", ["local", "dask"])
def test_a_sweep_interrupted_after_its_last_member_says_so_and_keeps_every_result(tmp_path, executor):
    """SIGTERM as the last member reports: the pool is closing (a Dask cluster takes a second),
    or the report is being written. summary.csv still lists every member as finished, none as
    pending, and the sweep says nothing is left to run."""
    if executor == "dask":
        pytest.importorskip("distributed")
    out = tmp_path / "sw"
    proc = _start(["sweep", SCEN / "fig8.toml", "--out", out, "--grid", "stop.t_end=0.02,0.03",
                   "--set", "numerics.points=21", "--workers", "2", "--no-plots", "--no-gallery",
                   "--progress", "plain", "--executor", executor], tmp_path)
    for line in proc.stderr:
        if "[2/2]" in line:
            break
    proc.send_signal(signal.SIGTERM)
    out_text, err = proc.communicate(timeout=120)
    assert "Traceback" not in err + out_text
    assert proc.returncode in (0, 130), err
    rows = (out / "summary.csv").read_text().splitlines()[1:]
    assert len(rows) == 2 and all(",completed," in r for r in rows), rows
    if proc.returncode == 130 and "interrupted after the members" in out_text:
        assert "nothing is left to run" in out_text


# ----------------------------------------------------------------------------- provenance


def test_summary_json_records_where_the_result_came_from(tmp_path):
    plugin = tmp_path / "myplug.py"
    plugin.write_text("from tipcli.plugins import Profile, register_profile\n\n"
                      "@register_profile('flat-test-profile')\nclass Flat(Profile):\n"
                      "    \"\"\"Constant one.\"\"\"\n    def values(self, x, t):\n        return 1.0 + 0 * x\n")
    out = tmp_path / "p"
    args = ["run", SCEN / "fucus.toml", "--out", out, "--plugin", plugin, "--set", "numerics.points=21",
            "--set", "stop.t_end=0.02", "--no-plots", "--progress", "none"]
    res = subprocess.run([sys.executable, "-m", "tipcli", *map(str, args)], capture_output=True, text=True,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    prov = json.loads((out / "summary.json").read_text())["provenance"]
    assert prov["command"][1:3] == ["run", str(SCEN / "fucus.toml")]
    assert prov["started_utc"].endswith("Z") and prov["started_utc"][:4].isdigit()
    import numpy
    import scipy

    assert prov["packages"]["numpy"] == numpy.__version__ and prov["packages"]["scipy"] == scipy.__version__
    assert prov["python"] == ".".join(map(str, sys.version_info[:3]))
    assert prov["platform"]
    entry = [p for p in prov["plugins"] if p.get("path") == str(plugin.resolve())]
    assert entry and entry[0]["sha256"] == hashlib.sha256(plugin.read_bytes()).hexdigest()
    plugin.write_text(plugin.read_text() + "# changed\n")
    res = subprocess.run([sys.executable, "-m", "tipcli", *map(str, args), "--overwrite"], capture_output=True,
                         text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    again = json.loads((out / "summary.json").read_text())["provenance"]["plugins"]
    changed = [p for p in again if p.get("path") == str(plugin.resolve())]
    assert changed[0]["sha256"] == hashlib.sha256(plugin.read_bytes()).hexdigest() != entry[0]["sha256"]


def test_sweep_json_and_members_carry_provenance_and_the_seed(tmp_path):
    out = tmp_path / "sw"
    res = runner.invoke(app, ["sweep", str(SCEN / "fig8.toml"), "--out", str(out), "--random", "2", "--seed", "7",
                              "--range", "stop.t_end=0.01:0.02", "--set", "numerics.points=21", "--workers", "1",
                              "--no-plots", "--no-gallery", "--progress", "none"])
    assert res.exit_code == 0, res.output
    plan = json.loads((out / "sweep.json").read_text())
    assert plan["provenance"]["seed"] == 7 and plan["provenance"]["tipcli_version"]
    for member in (out / "members").iterdir():
        prov = json.loads((member / "summary.json").read_text())["provenance"]
        assert prov["seed"] == 7 and prov["started_utc"] == plan["provenance"]["started_utc"]
        assert prov["packages"]["numpy"]
    assert read_marker(out)["kind"] == "sweep" and (out / MARKER).exists()


def test_sweep_reruns_go_to_a_new_folder_unless_resumed(tmp_path):
    out = tmp_path / "sw"
    args = ["sweep", str(SCEN / "fig8.toml"), "--out", str(out), "--grid", "stop.t_end=0.01,0.02",
            "--set", "numerics.points=21", "--workers", "1", "--no-plots", "--no-gallery", "--progress", "none"]
    assert runner.invoke(app, args).exit_code == 0
    before = tree(out)
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert tree(out) == before and (tmp_path / "sw-2" / "summary.csv").exists()
    res = runner.invoke(app, args + ["--resume"])
    assert res.exit_code == 0 and "resuming: 2 of 2 members complete" in res.output


def test_a_member_that_finished_while_the_sweep_stopped_keeps_its_own_status(tmp_path):
    from tipcli.sweep.command import reconcile
    from tipcli.sweep.design import Member
    from tipcli.sweep.execute import Task
    from tipcli.sweep.worker import empty_record

    from tipcli.output.writer import write_run
    from tipcli.running.loop import simulate
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    built = build(load_scenario(SCEN / "fucus.toml", ["numerics.points=21", "stop.t_end=0.01"]))
    done = tmp_path / "members" / "a"
    write_run(built, simulate(built), done, plots=False)
    tasks = [Task(Member(id=i, parameters={}, overrides=[]), tmp_path / "members" / i) for i in ("a", "b", "c")]
    records = {"a": empty_record("interrupted", "x"), "c": empty_record("failed", "boom")}
    reconcile(tasks, records)
    assert records["a"]["status"] == "completed" and records["a"]["steps"] > 0
    assert records["b"]["status"] == "interrupted"
    assert records["c"]["status"] == "failed"


def test_steady_modes_write_their_own_folders_and_keep_earlier_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scen = str(SCEN / "steady-convergence.toml")
    for args in (["steady", scen, "--points", "201"], ["steady", scen, "--points", "201"],
                 ["steady", scen, "--mode", "full", "--points", "51"]):
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
    names = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert names == ["steady-convergence-steady", "steady-convergence-steady-2", "steady-convergence-steady-full"]
    full = json.loads((tmp_path / "runs" / "steady-convergence-steady-full" / "summary.json").read_text())
    assert full["mode"] == "full" and full["provenance"]["command"]


def test_package_versions_are_read_from_the_metadata_header():
    from importlib.metadata import version

    from tipcli.extensions.provenance import PACKAGES, _version

    for name in PACKAGES:
        assert _version(name) == version(name), name
    assert _version("no-such-package-for-tipcli") is None


def test_table_cells_are_written_the_same_from_every_kind_of_number(tmp_path):
    """A cell is the number to 10 significant digits whatever its type (Python or NumPy float,
    float32, integer), +inf as "inf", NaN and -inf empty; a whole column formats as its cells."""
    import math

    import numpy as np

    from tipcli.output.writer import _floats, _fmt, write_csv

    cells = [0.1, np.float64(0.1), np.float32(0.5), 3, np.int64(3), True, None, "growth", math.inf,
             np.float64(-math.inf), math.nan, np.float64(math.nan), 1.0 / 3.0, -2.5e-300]
    assert [_fmt(c) for c in cells] == ["0.1", "0.1", "0.5", "3", "3", "1", "", "growth", "inf", "", "", "",
                                        "0.3333333333", "-2.5e-300"]
    column = np.array([0.1, 1.0 / 3.0, math.inf, -math.inf, math.nan, 12345678901.0])
    assert _floats(column) == [_fmt(v) for v in column] == [_fmt(float(v)) for v in column]
    write_csv(tmp_path / "t.csv", ("a", "b"), [(np.float64(0.25), None), (2, "x")])
    assert (tmp_path / "t.csv").read_bytes() == b"a,b\r\n0.25,\r\n2,x\r\n"


# ----------------------------------------------------------------------------- a sweep member's folder

def test_a_sweep_member_waits_for_a_lock_left_by_an_exiting_worker_and_claims_its_own_folder(tmp_path):
    """A worker of a killed sweep holds its member's lock until it has exited: the resumed member
    waits for it and claims the same folder (never a numbered sibling the sweep would not read)."""
    member = tmp_path / "members" / "abc"
    held = claim(member, "run", in_sweep=True)  # an open file description of its own: a lock even here
    released = threading.Event()

    def exit_later():
        released.wait(0.3)  # the other process ends a moment later
        held.release()

    threading.Thread(target=exit_later, daemon=True).start()
    mine = claim(member, "run", overwrite=True, in_sweep=True)
    assert mine.path == member.resolve() and not (tmp_path / "members" / "abc-2").exists()
    assert read_marker(member)["status"] == "claimed" and read_marker(member)["pid"] == os.getpid()
    mine.release()


def test_a_sweep_member_whose_folder_stays_locked_is_refused_with_the_way_on(tmp_path, monkeypatch):
    import tipcli.output.folders as folders

    monkeypatch.setattr(folders, "MEMBER_LOCK_SECONDS", 0.2)
    member = tmp_path / "members" / "abc"
    held = claim(member, "run", in_sweep=True)
    with pytest.raises(OutputError, match="another process has held it for 0.2 s; run the sweep again with --resume"):
        claim(member, "run", overwrite=True, in_sweep=True)
    assert sorted(p.name for p in member.parent.iterdir()) == ["abc"]
    held.release()


def test_a_sweep_member_claims_a_folder_left_with_an_empty_mark(tmp_path):
    member = tmp_path / "members" / "abc"
    member.mkdir(parents=True)
    (member / MARKER).write_text("")  # a member killed between creating its mark and writing it
    folder = claim(member, "run", overwrite=True, in_sweep=True)
    assert folder.path == member.resolve() and read_marker(member)["status"] == "claimed"
    folder.abandon()
