"""The real tipcli commands, through typer's test runner and as a subprocess."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import ctrl_c_default
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.output.columns import read_columns
from tipcli.common.tables import column_name

ROOT = Path(__file__).resolve().parent.parent
SCEN = ROOT / "scenarios"
runner = CliRunner()

QUICK = ["--set", "numerics.points=21", "--set", "stop.t_end=0.3", "--progress", "none"]


def test_run_writes_every_result_file(tmp_path):
    out = tmp_path / "fucus"
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), *QUICK])
    assert res.exit_code == 0, res.output
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "profile.csv", "history.csv", "outline.csv", "shape.png", "curvature.png",
            "convergence.png"} <= names
    summary = json.loads((out / "summary.json").read_text())
    for key in ("status", "stop_reason", "steps", "t_end", "wall_seconds", "tip_speed", "scheme", "points",
                "effects", "tipcli_version", "scenario"):
        assert key in summary
    assert summary["status"] == "completed"
    assert summary["t_end"] == pytest.approx(0.3)
    assert summary["points"] == 21  # the override is in the resolved scenario too
    assert summary["scenario"]["numerics"]["points"] == 21
    header = [column_name(h) for h in (out / "profile.csv").read_text().splitlines()[0].split(",")]
    assert header == ["s", "r", "z", "phi", "kappa_s", "kappa_theta", "sigma_s", "sigma_theta", "sigma_e",
                      "eps_s", "eps_theta", "v_s", "v_n", "extensibility", "flow_coupling", "yield_stress"]
    profile = read_columns(out / "profile.csv")
    assert len(profile["s"]) == 21 and np.all(np.isfinite(profile["kappa_s"]))
    assert profile["r"][0] == 0.0 and profile["v_s"][-1] == 0.0
    hist = read_columns(out / "history.csv")
    assert hist["t"][-1] == pytest.approx(0.3) and np.all(np.diff(hist["t"]) > 0)
    outline = (out / "outline.csv").read_text().splitlines()
    assert outline[0] == "t [1],index [1],r [1],z [1],region" and any(line.endswith("shank") for line in outline)
    for png in ("shape.png", "curvature.png", "convergence.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_steady_convergence_summary_has_analytic_error(tmp_path):
    out = tmp_path / "s"
    res = runner.invoke(app, ["run", str(SCEN / "steady-convergence.toml"), "--out", str(out), "--progress", "none",
                              "--set", "stop.t_end=0.5", "--no-plots"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert 0 < summary["error_vs_analytic"] < 0.5
    assert "error_vs_analytic [1]" in (out / "history.csv").read_text().splitlines()[0]


def test_check_and_explain(tmp_path):
    res = runner.invoke(app, ["check", str(SCEN / "fig8.toml")])
    assert res.exit_code == 0 and "ok" in res.output
    res = runner.invoke(app, ["explain", str(SCEN / "fucus.toml")])
    assert res.exit_code == 0
    assert "yield threshold: off" in res.output
    assert "constant in time, evaluated once" in res.output
    res = runner.invoke(app, ["explain", str(SCEN / "pulsatile.toml")])
    assert "varies in time" in res.output


def test_steady_command(tmp_path):
    out = tmp_path / "st"
    res = runner.invoke(app, ["steady", str(SCEN / "steady-convergence.toml"), "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["iterations"] > 1 and summary["residual"] < 1e-10
    prof = read_columns(out / "profile.csv")
    assert prof["phi"][-1] == pytest.approx(np.pi / 2, abs=1e-9)
    assert prof["extensibility"][-1] == 0 and prof["extensibility"].max() > 0
    assert (out / "shape.png").exists()
    # A flow coupling that breaks the steady-state conditions gives a clear error.
    res = runner.invoke(app, ["steady", str(SCEN / "fucus.toml"), "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2
    assert "flow_coupling" in res.output and not (tmp_path / "bad").exists()


def test_numerical_failure_exits_3_with_diagnosis(tmp_path):
    out = tmp_path / "blow"
    res = runner.invoke(app, ["run", str(SCEN / "phycomyces.toml"), "--out", str(out), "--progress", "none",
                              "--no-plots", "--set", "numerics.points=21", "--set", "stop.t_end=3"])
    assert res.exit_code == 3, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    d = summary["diagnosis"]
    assert d["what"] and d["time"] > 1.0 and d["step"] > 0
    assert "failed numerically" in res.output
    # No NaN anywhere in what was written.
    for name in ("history.csv", "outline.csv"):
        assert "nan" not in (out / name).read_text().lower()


def test_help_does_not_import_matplotlib_scipy_or_pydantic():
    code = ("import sys; from tipcli.cli import app; "
            "print(any(m.split('.')[0] in ('matplotlib', 'scipy', 'pydantic') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    res = subprocess.run([sys.executable, "-m", "tipcli", "--help"], capture_output=True, text=True)
    assert res.returncode == 0 and "run" in res.stdout


def test_the_main_job_runs_without_importing_scipy(tmp_path):
    """`tipcli run scenarios/fucus.toml` (the spectral scheme, its own spline and integrator)
    imports no SciPy: about a second of start-up on a small machine; nor pydantic (typer 0.29
    coerces every parameter through it, 0.2 s more: pyproject.toml keeps typer below 0.27).
    The figures are drawn in the process itself here, so matplotlib's import is counted in and
    allowed."""
    code = ("import sys\nfrom tipcli.cli import app\n"
            "try:\n    app(sys.argv[1:])\nexcept SystemExit as exc:\n    assert not exc.code, exc.code\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'pydantic'}))")
    res = subprocess.run([sys.executable, "-c", code, "run", str(SCEN / "fucus.toml"), "--out", str(tmp_path / "o"),
                          "--progress", "none", "--set", "stop.t_end=0.5"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["scheme"] == "spectral"
    assert "scipy" not in res.stdout and "pydantic" not in res.stdout, res.stdout
    assert (tmp_path / "o" / "shape.png").stat().st_size > 10_000


def test_subprocess_run_prints_plain_progress_when_not_a_terminal(tmp_path):
    out = tmp_path / "p"
    res = subprocess.run([sys.executable, "-m", "tipcli", "run", str(SCEN / "fucus.toml"), "--out", str(out),
                          "--set", "numerics.points=21", "--set", "stop.t_end=0.3", "--no-plots"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "\x1b[" not in res.stderr  # no terminal animation codes
    assert "tipcli: running fucus" in res.stderr and "tipcli: completed" in res.stderr
    assert (out / "summary.json").exists()


def test_subprocess_bad_scenario_exits_2_without_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((SCEN / "fucus.toml").read_text().replace("radius = 1.0", "radius = -1.0"))
    res = subprocess.run([sys.executable, "-m", "tipcli", "run", str(bad), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert "bad.toml" in res.stderr and "cell.radius" in res.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")
def test_ctrl_c_writes_interrupted_results(tmp_path):
    out = tmp_path / "int"
    proc = subprocess.Popen([sys.executable, "-m", "tipcli", "run", str(SCEN / "fucus.toml"), "--out", str(out),
                             "--set", "stop.t_end=100", "--no-plots", "--progress", "plain"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=ctrl_c_default)
    for line in proc.stderr:  # wait for the first step ("  t=..."), however busy the machine is
        if line.startswith("  t="):
            break
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert 0 < summary["t_end"] < 100
    assert (out / "profile.csv").exists()
