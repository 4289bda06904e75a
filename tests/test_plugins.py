"""Plugins: the three ways to load them, end to end through the real CLI, and every failure."""
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from helpers import plugin_cell_toml

ROOT = Path(__file__).resolve().parent.parent
SCEN = ROOT / "scenarios"
PKG = Path(__file__).resolve().parent / "data" / "plugin_pkg"


def scenario(tmp_path, extensibility='{ profile = "cos2", scale = 1.0, width = 1.0 }', rules="", plugins="",
             t_end=0.1, name="s.toml"):
    p = tmp_path / name
    p.write_text(plugin_cell_toml("plug", extensibility, rules, t_end, top=plugins))
    return p


def tipcli(*args, env_extra=None, cwd=None):
    env = dict(os.environ)
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "tipcli", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd)


def write_plugin(tmp_path, body, name="plug.py"):
    p = tmp_path / name
    p.write_text("import numpy as np\nfrom tipcli.plugins import Parameter, Profile, StopRule, "
                 "register_profile, register_stop_rule\n" + textwrap.dedent(body))
    return p


def summary(out):
    return json.loads((out / "summary.json").read_text())


# ------------------------------------------------------------------ the three loading routes


@pytest.fixture(scope="module")
def ring_run(tmp_path_factory):
    """The shipped moving-ring scenario run once (to its plugin rule's stop), as the command line runs it."""
    out = tmp_path_factory.mktemp("ring") / "ring"
    res = tipcli("run", SCEN / "moving-ring.toml", "--out", out, "--set", "numerics.points=21", "--no-plots")
    return res, out


@pytest.mark.xdist_group("plugins_ring")  # one worker makes ``ring_run`` for both tests
def test_shipped_scenario_loads_its_plugins_from_the_scenario_key(ring_run):
    res, out = ring_run
    assert res.returncode == 0, res.stderr
    s = summary(out)
    assert s["scenario"]["plugins"] == ["../plugins/ring.py", "../plugins/pole_settled.py"]
    assert "moving-ring" in " ".join(s["effects"]) and "plugins/ring.py" in " ".join(s["effects"])


@pytest.mark.xdist_group("plugins_ring")
def test_plugin_stopping_rule_reason_is_the_stop_reason(ring_run):
    res, out = ring_run
    assert res.returncode == 0, res.stderr
    s = summary(out)
    assert s["status"] == "stopped"
    assert s["stop_reason"].startswith("pole curvature settled")
    assert s["t_end"] < 4.0


def test_plugin_file_from_the_command_line(tmp_path):
    plug = write_plugin(tmp_path, """
        @register_profile("double-bump")
        class DoubleBump(Profile):
            \"\"\"Two bumps.\"\"\"
            parameters = {"scale": Parameter(1.0, positive=True)}
            def values(self, x, t, shape):
                assert shape is not None and shape.kappa_s.shape == x.shape
                return self.scale * np.cos(0.5 * np.pi * np.clip(x, 0, 1)) ** 2

        @register_stop_rule("after-time")
        class AfterTime(StopRule):
            \"\"\"Stop after a time.\"\"\"
            parameters = {"time": Parameter(positive=True)}
            def check(self, m):
                return f"after {self.time}" if m.time >= self.time else None
    """)
    sc = scenario(tmp_path, extensibility='{ profile = "double-bump", scale = 2.0 }',
                  rules='{ rule = "after-time", time = 0.05 }')
    out = tmp_path / "o"
    res = tipcli("run", sc, "--plugin", plug, "--out", out, "--no-plots")
    assert res.returncode == 0, res.stderr
    s = summary(out)
    assert s["stop_reason"] == "after 0.05"
    assert s["field_evaluations"]["extensibility"] > 10  # shape-aware: evaluated every step
    # Without the plugin the name is unknown, with the nearest match offered.
    res = tipcli("run", sc, "--out", tmp_path / "o2", "--no-plots")  # refused before the run
    assert res.returncode == 2
    assert "unknown profile 'double-bump'" in res.stderr and "known:" in res.stderr
    assert not (tmp_path / "o2").exists()


@pytest.mark.slow
def test_installed_package_plugin_through_entry_points(tmp_path):
    import shutil

    target = tmp_path / "site"
    src = tmp_path / "plugin_pkg"
    shutil.copytree(PKG, src)  # build outside the repository
    pip = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet",
                          "--target", str(target), str(src)], capture_output=True, text=True)
    if pip.returncode != 0:
        pytest.fail(f"could not install the test plugin package: {pip.stderr[-2000:]}")
    env = {"PYTHONPATH": str(target)}
    sc = scenario(tmp_path, extensibility='{ profile = "demo-linear-ramp", peak = 1.0 }',
                  rules='{ rule = "demo-after-steps", count = 30 }', t_end=1.0)
    out = tmp_path / "o"
    res = tipcli("run", sc, "--out", out, "--no-plots", env_extra=env)
    assert res.returncode == 0, res.stderr
    assert summary(out)["stop_reason"] == "demo rule: more than 30 steps"
    listing = tipcli("plugins", env_extra=env)
    assert "demo-linear-ramp" in listing.stdout and "package tipcli-demo-plugin" in listing.stdout
    # TIPCLI_DISABLE_PLUGINS=1 skips installed plugins.
    res = tipcli("run", sc, "--out", tmp_path / "o3", env_extra={**env, "TIPCLI_DISABLE_PLUGINS": "1"})
    assert res.returncode == 2 and "unknown profile 'demo-linear-ramp'" in res.stderr


def test_plugins_command_lists_builtins_and_files(tmp_path):
    res = tipcli("plugins", "--plugin", ROOT / "plugins" / "ring.py", "--plugin", ROOT / "plugins" / "pole_settled.py")
    assert res.returncode == 0, res.stderr
    for name in ("gaussian", "cos2", "steady", "tip-length", "moving-ring", "pole-settled", "built-in"):
        assert name in res.stdout
    assert "ring.py" in res.stdout and "window" in res.stdout


# ------------------------------------------------------------------ failures


def test_plugin_that_fails_to_import(tmp_path):
    plug = tmp_path / "broken.py"
    plug.write_text("import numpy as np\nraise RuntimeError('no calibration data')\n")
    res = tipcli("run", scenario(tmp_path), "--plugin", plug, "--out", tmp_path / "o")
    assert res.returncode == 2
    assert "broken.py" in res.stderr and "no calibration data" in res.stderr and "Traceback" not in res.stderr
    # The same file named by a scenario.
    sc = scenario(tmp_path, plugins='plugins = ["broken.py"]', name="t.toml")
    res = tipcli("check", sc, "--trust-plugins")
    assert res.returncode == 2 and "[plugins]" in res.stderr and "broken.py" in res.stderr
    assert "line 2" in res.stderr


def test_missing_plugin_file(tmp_path):
    sc = scenario(tmp_path, plugins='plugins = ["nowhere.py"]')
    res = tipcli("check", sc)
    assert res.returncode == 2 and "nowhere.py" in res.stderr and "not found" in res.stderr


def test_duplicate_name(tmp_path):
    plug = write_plugin(tmp_path, """
        @register_profile("gaussian")
        class MyGaussian(Profile):
            \"\"\"Clash.\"\"\"
            def values(self, x):
                return x
    """)
    res = tipcli("check", scenario(tmp_path), "--plugin", plug)
    assert res.returncode == 2
    assert "duplicate profile name 'gaussian'" in res.stderr and "plug.py" in res.stderr and "built-in" in res.stderr


def test_unknown_rule_lists_known_and_nearest(tmp_path):
    res = tipcli("check", scenario(tmp_path, rules='{ rule = "stedy", tolerance = 1 }'))
    assert res.returncode == 2
    assert "did you mean 'steady'" in res.stderr and "tip-length" in res.stderr


def test_wrong_parameter_type(tmp_path):
    sc = scenario(tmp_path, extensibility='{ profile = "moving-ring", speed = "fast" }',
                  plugins=f'plugins = ["{ROOT / "plugins" / "ring.py"}"]')
    res = tipcli("check", sc, "--trust-plugins")
    assert res.returncode == 2
    assert "wall.extensibility.speed" in res.stderr and "must be a number" in res.stderr


PROFILE_BODIES = {
    "wrong-shape": ("return np.ones(3)", "shape"),
    "nan": ("return np.where(x > 0.5, np.nan, 1.0)", "non-finite"),
    "negative": ("return 1.0 - 2.0 * x", "below the allowed minimum"),
    "raises": ("raise ZeroDivisionError('bad plugin arithmetic')", "bad plugin arithmetic"),
}


@pytest.mark.parametrize("case", sorted(PROFILE_BODIES))
def test_profile_returning_garbage_is_caught_before_the_run(tmp_path, case):
    body, expect = PROFILE_BODIES[case]
    plug = write_plugin(tmp_path, f"""
        @register_profile("bad-{case}")
        class Bad(Profile):
            \"\"\"Misbehaves.\"\"\"
            def values(self, x):
                {body}
    """)
    res = tipcli("run", scenario(tmp_path, extensibility=f'{{ profile = "bad-{case}" }}'), "--plugin", plug,
                 "--out", tmp_path / "o", "--no-plots")  # refused before the run: no figure process needed
    assert res.returncode == 2, res.stderr
    assert expect in res.stderr and f"bad-{case}" in res.stderr and "plug.py" in res.stderr
    assert "Traceback" not in res.stderr and not (tmp_path / "o").exists()


def test_profile_that_goes_bad_during_the_run_fails_with_exit_3(tmp_path):
    plug = write_plugin(tmp_path, """
        @register_profile("late-nan")
        class LateNan(Profile):
            \"\"\"Turns NaN once the tip is curved enough.\"\"\"
            def values(self, x, t, shape):
                if shape is not None and shape.z[0] > 1.02:  # the tip has grown: not at the start
                    return np.full_like(x, np.nan)
                return np.cos(0.5 * np.pi * x) ** 2
    """)
    out = tmp_path / "o"
    res = tipcli("run", scenario(tmp_path, extensibility='{ profile = "late-nan" }'), "--plugin", plug,
                 "--out", out, "--no-plots")
    assert res.returncode == 3, res.stderr
    s = summary(out)
    assert s["status"] == "failed" and "late-nan" in s["diagnosis"]["what"] and "non-finite" in s["diagnosis"]["what"]
    assert "nan" not in (out / "history.csv").read_text().lower()


def test_stopping_rule_that_raises_fails_with_exit_3(tmp_path):
    plug = write_plugin(tmp_path, """
        @register_stop_rule("grumpy")
        class Grumpy(StopRule):
            \"\"\"Raises.\"\"\"
            def check(self, m):
                raise KeyError("tip")
    """)
    out = tmp_path / "o"
    res = tipcli("run", scenario(tmp_path, rules='{ rule = "grumpy" }'), "--plugin", plug, "--out", out, "--no-plots")
    assert res.returncode == 3
    s = summary(out)
    assert "grumpy" in s["stop_reason"] and "KeyError" in s["stop_reason"] and s["diagnosis"]["rule"] == "grumpy"


def test_broken_installed_plugin_only_warns_when_unused(tmp_path):
    site = tmp_path / "site"
    dist = site / "tipcli_broken-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tipcli-broken\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[tipcli.profiles]\nbroken-thing = tipcli_broken_mod:Thing\n")
    (site / "tipcli_broken_mod.py").write_text("raise ImportError('missing compiled extension')\n")
    env = {"PYTHONPATH": str(site)}
    out = tmp_path / "o"
    res = tipcli("run", scenario(tmp_path), "--out", out, "--no-plots", env_extra=env)
    assert res.returncode == 0, res.stderr
    assert "warning" in res.stderr and "broken-thing" in res.stderr
    res = tipcli("run", scenario(tmp_path, extensibility='{ profile = "broken-thing" }', name="u.toml"),
                 "--out", tmp_path / "o2", "--no-plots", env_extra=env)  # refused before the run
    assert res.returncode == 2
    assert "failed to load" in res.stderr and "missing compiled extension" in res.stderr
