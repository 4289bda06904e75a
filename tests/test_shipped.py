"""The shipped scenarios in every install: the catalogue, names for files, editable copies, the
installed layout (tipcli/_shipped) found from any folder, and provenance that says how tipcli is
installed. (The wheel itself is checked from outside the checkout by tests/smoke, in .ci/run.)"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tipcli.running import shipped
from tipcli.cli import app

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
runner = CliRunner()


def _toml(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:
        import tomli as tomllib
    return tomllib.loads(path.read_text(encoding="utf-8"))


def test_the_catalogue_names_every_shipped_scenario_by_its_own_name():
    entries = shipped.catalogue()
    assert len({e.name for e in entries}) == len(entries)
    for e in entries:
        assert e.file.is_file(), e.file
        assert _toml(e.file)["name"] == e.name
        assert e.figure == "-" or e.figure.startswith("Fig. ")
        for item in e.files:
            assert (e.file.parent / item).exists(), (e.name, item)
    listed = {e.file.resolve() for e in entries}
    companions = {(e.file.parent / f).resolve() for e in entries for f in e.files}
    for path in SCEN.rglob("*.toml"):
        assert path.resolve() in listed | companions, f"{path} is in neither the catalogue nor a scenario's files"


def test_a_name_is_the_shipped_scenario_only_where_no_such_file_exists(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert shipped.scenario_path("fucus") == SCEN / "fucus.toml"
    assert shipped.scenario_path("fig8-sweep") == SCEN / "sweeps" / "fig8-sweep.toml"
    (tmp_path / "fucus").write_text("not a scenario")
    assert shipped.scenario_path("fucus") == Path("fucus")  # a file of that name wins
    assert shipped.scenario_path("my/fucus") == Path("my/fucus")  # a path stays a path (the loader says it is missing)
    assert shipped.scenario_path("fucus.toml") == Path("fucus.toml")
    with pytest.raises(shipped.ShippedError, match="nor a shipped scenario"):
        shipped.scenario_path("fucuss")


def test_tipcli_run_by_name_from_another_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["run", "fucus", "--set", "numerics.points=13", "--set", "stop.t_end=0.1",
                              "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "runs" / "fucus" / "summary.json").read_text())
    assert Path(summary["scenario_file"]) == SCEN / "fucus.toml"
    (tmp_path / "fucus.toml").write_text((SCEN / "fucus.toml").read_text().replace("t_end = 3.0", "t_end = 0.5"))
    res = runner.invoke(app, ["check", "fucus"])  # the shipped one runs, and a note says so
    assert res.exit_code == 0 and "t_end 3" in res.output and "note: fucus is the shipped scenario" in res.output
    res = runner.invoke(app, ["check", "fucuss"])
    assert res.exit_code == 2 and "nor a shipped scenario" in res.output and "fucus" in res.output
    assert not (tmp_path / "runs" / "fucuss").exists()


def test_the_list_is_the_catalogue():
    res = runner.invoke(app, ["scenarios"])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    for e in shipped.catalogue():
        row = next(line for line in lines if line.split()[:1] == [e.name])
        assert row.split(None, 1)[1].startswith(e.figure) and row.endswith(e.shows), row


def test_a_copy_brings_its_plugin_files_and_checks_from_there(tmp_path):
    res = runner.invoke(app, ["scenarios", "copy", "moving-ring", str(tmp_path / "mine")])
    assert res.exit_code == 0, res.output
    copy = tmp_path / "mine" / "moving-ring.toml"
    assert _toml(copy)["plugins"] == ["plugins/ring.py", "plugins/pole_settled.py"]
    assert (tmp_path / "mine" / "plugins" / "ring.py").read_bytes() == (ROOT / "plugins" / "ring.py").read_bytes()
    # in a process of its own: the copy's plugin file defines the shipped file's names again, which
    # one process refuses as a duplicate (tests/test_plugins.py)
    res = subprocess.run([sys.executable, "-m", "tipcli", "check", str(copy), "--trust-plugins"],
                         capture_output=True, text=True, cwd=tmp_path)
    out = res.stdout + res.stderr
    assert res.returncode == 0 and "ok" in out and "not checked" not in out, out


def test_a_copy_of_the_fitting_example_brings_its_data(tmp_path):
    written = shipped.copy("fit-cell", tmp_path)
    names = {p.relative_to(tmp_path).as_posix() for p in written}
    assert {"cell.toml", "obs.csv", "speeds.csv", "truth.toml", "make_data.py"} <= names
    assert sorted(n for n in names if n.startswith("micrographs/")) == [f"micrographs/frame-{i}.png" for i in range(1, 7)]
    assert (tmp_path / "obs.csv").read_text() == (SCEN / "fit" / "obs.csv").read_text()


def test_a_copy_never_writes_over_anything_and_is_whole_or_absent(tmp_path):
    (tmp_path / "plugins").mkdir()
    (tmp_path / "plugins" / "ring.py").write_text("# mine\n")
    res = runner.invoke(app, ["scenarios", "copy", "moving-ring", str(tmp_path)])
    assert res.exit_code == 2 and "exists" in res.output and "nothing was copied" in res.output
    assert (tmp_path / "plugins" / "ring.py").read_text() == "# mine\n"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["plugins", "ring.py"]  # nothing else written
    assert runner.invoke(app, ["scenarios", "copy", "fucus", str(tmp_path)]).exit_code == 0
    edited = "# edited\n" + (tmp_path / "fucus.toml").read_text()
    (tmp_path / "fucus.toml").write_text(edited)
    res = runner.invoke(app, ["scenarios", "copy", "fucus", str(tmp_path)])
    assert res.exit_code == 2 and (tmp_path / "fucus.toml").read_text() == edited
    res = runner.invoke(app, ["scenarios", "copy", "nope", str(tmp_path)])
    assert res.exit_code == 2 and "not a shipped scenario" in res.output


def _installed_layout(tmp_path: Path) -> Path:
    """tipcli as a wheel lays it out: the package with its scenarios in tipcli/_shipped (by
    setup.py's build step, run here as the build runs it), no checkout around it."""
    site = tmp_path / "site"
    build = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(site)], cwd=ROOT,
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    return site


def test_the_installed_layout_finds_its_scenarios_from_any_folder(tmp_path):
    site = _installed_layout(tmp_path)
    packaged = site / "tipcli" / "_shipped"
    for folder in ("scenarios", "plugins"):
        for src in (ROOT / folder).rglob("*"):
            if src.is_file() and "__pycache__" not in src.parts:
                assert (packaged / src.relative_to(ROOT)).read_bytes() == src.read_bytes(), src
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site)}
    code = ("import json, tipcli, tipcli.paper as paper, tipcli.running.shipped as s, tipcli.extensions.provenance as p\n"
            "print(json.dumps([tipcli.__file__, str(paper.SCENARIOS), s.source(), p.installation(),"
            " str(s.scenario_path('moving-ring'))]))")
    out = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    where, scenarios, source, install, ring = json.loads(out.stdout)
    assert Path(where).is_relative_to(site) and Path(scenarios) == packaged / "scenarios" and source == "package"
    head = json.loads((packaged / "build.json").read_text())
    from tipcli.extensions.provenance import git_commit

    assert head == git_commit(ROOT)  # the commit the build was made from
    assert install == {"install": "package", "git": head if head.get("commit") else None,
                       "git_from": "build" if head.get("commit") else None}
    assert Path(ring) == packaged / "scenarios" / "moving-ring.toml"
    res = subprocess.run([sys.executable, "-m", "tipcli", "check", "moving-ring", "--trust-plugins"], cwd=elsewhere,
                         env=env, capture_output=True, text=True)
    assert res.returncode == 0 and "ok" in res.stdout and "not checked" not in res.stdout, res.stderr


def test_provenance_says_how_tipcli_is_installed_and_its_commit():
    from tipcli.extensions.provenance import git_commit, installation, provenance

    record = provenance(command=["tipcli"], plugins=[])
    assert record["tipcli_version"] and record["install"] in ("editable", "checkout")
    assert record["git"] == git_commit(ROOT) and record["git_from"] == ("checkout" if record["git"] else None)
    assert installation()["install"] == record["install"]


def test_option_values_and_scenario_names_complete_in_the_shell():
    def complete(words: str) -> list:
        res = runner.invoke(app, [], env={"_TIPCLI_COMPLETE": "complete_bash", "COMP_WORDS": words,
                                          "COMP_CWORD": str(len(words.split()) - (0 if words.endswith(" ") else 1)),
                                          "_TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION": "True"}, prog_name="tipcli")
        assert res.exit_code == 0, res.output
        return res.output.split()

    assert complete("tipcli run fucus --progress ") == ["auto", "rich", "plain", "none"]
    assert complete("tipcli run fucu --progress ") == ["auto", "rich", "plain", "none"]  # no error for a partial name
    assert complete("tipcli sweep fig8 --executor ") == ["local", "dask"]
    assert complete("tipcli outline x.png --tip ") == ["auto", "up", "down", "left", "right"]
    assert complete("tipcli fit cell.toml --align ") == ["shift", "none"]
    assert complete("tipcli run fig") == ["fig8", "fig9", "fig8-sweep", "fig9-sweep"]
    assert complete("tipcli scenarios copy moving") == ["moving-ring"]


def test_a_command_that_writes_nothing_leaves_no_folder_behind(tmp_path, monkeypatch):
    """The output folder is claimed before the work (runs/<name> and runs/ made for it); a command
    that then stops with nothing written removes what the claim made."""
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["accuracy", "fucus", "--t-end", "-1"])
    assert res.exit_code == 2 and "--t-end" in res.output
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "runs").mkdir()  # a folder that was there is kept
    res = runner.invoke(app, ["accuracy", "fucus", "--t-end", "-1"])
    assert res.exit_code == 2 and [p.name for p in tmp_path.iterdir()] == ["runs"] and not any((tmp_path / "runs").iterdir())
