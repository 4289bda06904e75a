"""The user's paths through an installed tipcli: a wheel installed (not editable) into a fresh
virtual environment, run from a folder outside the checkout.

Not part of the default suite (pyproject.toml ignores tests/smoke). `.ci/run` builds the wheel,
installs it with its `images` extra and pytest into a second virtual environment, copies this
file into an empty temporary folder and runs it there with that environment's Python. Nothing
here reads the checkout: the README's Python example is taken from the installed package's
metadata (its long description), the scenarios from the package. Set TIPCLI_EXPECT_COMMIT to
the commit the wheel was built from to check that its provenance records it.
"""
from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent
TIPCLI = str(BIN / "tipcli")


def tipcli(*args, cwd, timeout=900, ok=True):
    """Run the installed console script; with ``ok``, insist on exit 0 and no traceback."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    res = subprocess.run([TIPCLI, *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout, res.stderr
    if ok:
        assert res.returncode == 0, (args, res.stdout, res.stderr)
    return res


def is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5_000


def test_the_installed_package_is_the_one_imported(tmp_path):
    import tipcli as package

    site = Path(sysconfig.get_paths()["purelib"]).resolve()
    here = Path(package.__file__).resolve()
    assert site in here.parents, (here, site)
    checkout = os.environ.get("TIPCLI_CHECKOUT")
    if checkout:
        assert Path(checkout).resolve() not in here.parents
    out = subprocess.run([TIPCLI, "--version"], capture_output=True, text=True, cwd=tmp_path, check=True)
    from importlib.metadata import version

    assert out.stdout.strip() == f"tipcli {version('tipcli')}" == f"tipcli {package.__version__}"


def test_the_main_job_runs_by_name_with_figures_and_provenance(tmp_path):
    res = tipcli("run", "fucus", "--progress", "plain", cwd=tmp_path)
    out = tmp_path / "runs" / "fucus"
    assert f"results in {out}" in res.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["scheme"] == "spectral"
    assert Path(summary["scenario_file"]).name == "fucus.toml" and "_shipped" in summary["scenario_file"]
    prov = summary["provenance"]
    assert prov["install"] == "package" and prov["tipcli_version"]
    expected = os.environ.get("TIPCLI_EXPECT_COMMIT")
    if expected:
        assert prov["git"]["commit"] == expected and prov["git_from"] == "build"
    for name in ("shape.png", "curvature.png", "convergence.png"):
        assert is_png(out / name), name
    with (out / "history.csv").open() as fh:
        header = next(csv.reader(fh))
    assert header == [f"{k} [{u}]" for k, u in summary["columns"]["history.csv"].items()]


def test_the_main_job_piped_into_a_reader_that_goes_away_is_written(tmp_path):
    """``tipcli run fucus | head -1``: stdout and stderr lose their reader before the first line."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.Popen([TIPCLI, "run", "fucus", "--out", "piped", "--progress", "plain"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.close()
    proc.stderr.close()
    assert proc.wait(timeout=900) == 0
    summary = json.loads((tmp_path / "piped" / "summary.json").read_text())
    assert summary["status"] == "completed" and is_png(tmp_path / "piped" / "shape.png")


def test_the_shipped_scenarios_are_listed(tmp_path):
    res = tipcli("scenarios", cwd=tmp_path)
    rows = {line.split()[0]: line for line in res.stdout.splitlines()[1:] if line.strip() and not line.startswith("Run ")}
    for name, figure in (("fucus", "Fig. 10A"), ("steady-convergence", "Fig. 7"), ("nitella", "Fig. 11"),
                         ("root-hair", "-"), ("moving-ring", "-"), ("fig8-sweep", "Fig. 8"), ("fit-cell", "-")):
        assert name in rows and f"  {figure}  " in rows[name], (name, rows.get(name))


def test_a_copy_is_written_whole_runs_and_is_never_written_over(tmp_path):
    res = tipcli("scenarios", "copy", "fucus", cwd=tmp_path)
    copy = tmp_path / "fucus.toml"
    assert copy.is_file() and "fucus.toml" in res.stdout
    copy.write_text(copy.read_text().replace('name = "fucus"', 'name = "my-fucus"'))
    again = tipcli("scenarios", "copy", "fucus", cwd=tmp_path, ok=False)
    assert again.returncode == 2 and "exists" in again.stderr
    assert 'name = "my-fucus"' in copy.read_text()  # the edited copy was kept
    tipcli("run", "fucus.toml", "--set", "stop.t_end=0.2", "--no-plots", "--progress", "none", cwd=tmp_path)
    assert json.loads((tmp_path / "runs" / "my-fucus" / "summary.json").read_text())["status"] == "completed"
    # the plugin example: its plugin files come along and the copy checks with them
    tipcli("scenarios", "copy", "moving-ring", "cells", cwd=tmp_path)
    assert sorted(p.name for p in (tmp_path / "cells" / "plugins").iterdir()) == ["pole_settled.py", "ring.py"]
    res = tipcli("check", "cells/moving-ring.toml", "--trust-plugins", cwd=tmp_path)
    assert "ok" in res.stdout and "not checked" not in res.stdout


def test_the_paper_figure_7_from_any_folder(tmp_path):
    res = tipcli("paper", "--figure", "7", "--quick", cwd=tmp_path)
    assert "1 of 1 figures hold every claim checked" in res.stdout
    index = (tmp_path / "runs" / "paper" / "index.md").read_text()
    assert "Fig. 7" in index
    assert is_png(tmp_path / "runs" / "paper" / "fig7.png")


def test_outline_and_fit_on_the_shipped_example(tmp_path):
    tipcli("scenarios", "copy", "fit-cell", "fit", cwd=tmp_path)
    frames = sorted((tmp_path / "fit" / "micrographs").glob("*.png"))
    assert len(frames) == 6
    res = tipcli("outline", "fit/micrographs", "--units", "nondimensional", "--pixel-size", "0.04", "--interval", "0.05",
                 "--start", "0.05", "--out", "outline", cwd=tmp_path)
    assert "6 of 6 frames measured" in res.stdout
    assert is_png(tmp_path / "outline" / "overlays" / "frame-0006.png")
    res = tipcli("fit", "fit/cell.toml", "--data", "fit/obs.csv", "--tip-speed", "fit/speeds.csv", "--align", "none",
                 "--free", "cell.radius=0.8:1.3", "--free", "wall.extensibility.width=0.2:1",
                 "--free", "wall.flow_coupling=0.1:0.9", "--out", "f", cwd=tmp_path)
    estimates = dict(re.findall(r"^(\S+) = (\S+) \+- ", res.stdout, re.M))
    truth = {"cell.radius": 1.0, "wall.extensibility.width": 0.5, "wall.flow_coupling": 0.5}  # fit/truth.toml
    for key, value in truth.items():
        assert abs(float(estimates[key]) - value) < 0.02, (key, estimates)
    assert json.loads((tmp_path / "f" / "fit.json").read_text())["provenance"]["install"] == "package"


def test_a_sweep_of_two_members_from_the_shipped_sweep_file(tmp_path):
    tipcli("sweep", "fig8-sweep", "--grid", "wall.extensibility.center=0,0.5", "--set", "stop.t_end=1",
           "--workers", "2", "--progress", "none", "--out", "s", cwd=tmp_path)
    with (tmp_path / "s" / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2
    assert is_png(tmp_path / "s" / "gallery.png")


def test_the_readme_python_example(tmp_path):
    from importlib.metadata import metadata

    readme = metadata("tipcli").get_payload() or metadata("tipcli")["Description"]
    section = readme[readme.index("### From Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env,
                         timeout=600)
    assert res.returncode == 0, res.stderr
    written = [p for p in (tmp_path / "runs").iterdir()]
    assert len(written) == 1 and (written[0] / "summary.json").is_file()


def test_help_examples_that_name_shipped_scenarios_resolve(tmp_path):
    """Each example in the help pages names a shipped scenario (not a checkout's path); the cheap
    ones run here."""
    import shlex

    import typer.main

    from tipcli.cli import app

    def walk(command, path=()):
        yield path, command
        for name, sub in getattr(command, "commands", {}).items():
            yield from walk(sub, path + (name,))

    checked = 0
    for path, command in walk(typer.main.get_command(app)):
        for line in (command.epilog or "").splitlines():
            line = line.strip()
            if not line.startswith("tipcli "):
                continue
            assert "scenarios/" not in line, line
            words = shlex.split(line)[1:]
            if words[0] in ("check", "explain") and not words[1].endswith(".toml"):
                tipcli(*words, cwd=tmp_path)
                checked += 1
            elif words[0] in ("run", "steady", "accuracy", "sweep") and not words[1].endswith(".toml"):
                tipcli("check", words[1], cwd=tmp_path)
                checked += 1
    assert checked >= 10
