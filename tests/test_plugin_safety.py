"""Plugin code runs only where the user allows it, is contained when it fails, is loaded once,
and reaches every command (sweep workers included); files named by scenarios are never quoted.

Most tests run the CLI in this process (each uses plugin names of its own, since the registries
are per process); those that need a fresh process (signals, installed packages, a changed file)
run ``python -m tipcli``.
"""
import csv
import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers import ctrl_c_default, plugin_cell_toml
from typer.testing import CliRunner

from tipcli.cli import app

ROOT = Path(__file__).resolve().parent.parent
PKG = Path(__file__).resolve().parent / "data" / "plugin_pkg"
runner = CliRunner()

COS2 = '{ profile = "cos2", scale = 1.0, width = 1.0 }'
HEADER = ("import numpy as np\nimport sys, time\nfrom tipcli.plugins import Parameter, Profile, StopRule, "
          "register_profile, register_stop_rule\n")


def scenario(directory, extensibility=COS2, rules="", top="", t_end=0.1, output="", name="s.toml"):
    p = Path(directory) / name
    p.write_text(plugin_cell_toml(p.stem, extensibility, rules, t_end, top=top, output=output))
    return p


def plugin(directory, body, name="plug.py"):
    """A plugin file; returns (path, line of each line of ``body`` that ends with '# <- TAG')."""
    p = Path(directory) / name
    text = HEADER + textwrap.dedent(body)
    p.write_text(text)
    return p


def line_of(path, tag):
    """The line number of the line of ``path`` that ends with ``# <- tag``."""
    for n, line in enumerate(Path(path).read_text().splitlines(), start=1):
        if line.rstrip().endswith(f"# <- {tag}"):
            return n
    raise AssertionError(f"no line tagged {tag}")


def cli(*args):
    res = runner.invoke(app, [str(a) for a in args])
    assert not isinstance(res.exception, Exception) or isinstance(res.exception, SystemExit), res.exception
    return res


def tipcli(*args, env_extra=None, cwd=None, timeout=300):
    env = dict(os.environ)
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "tipcli", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=timeout)


def summary(out):
    return json.loads((Path(out) / "summary.json").read_text())


def tag(tmp_path):
    """Plugin names of this test only (the registries live as long as the test process)."""
    return tmp_path.name.replace("_", "-").lower()


MARKER_PLUGIN = """
open({marker!r}, "a").write("imported\\n")   # a side effect that shows the file ran

@register_profile("{name}")
class P(Profile):
    \"\"\"A profile.\"\"\"
    parameters = {{"scale": Parameter(1.0, positive=True)}}
    def values(self, x):
        return self.scale * np.cos(0.5 * np.pi * x) ** 2
"""


# ------------------------------------------------------------------ check and explain do not run plugin code


def test_check_and_explain_read_scenario_plugins_without_running_them(tmp_path):
    name, marker = f"p-{tag(tmp_path)}", tmp_path / "ran.txt"
    plugin(tmp_path, MARKER_PLUGIN.format(marker=str(marker), name=name))
    sc = scenario(tmp_path, extensibility=f'{{ profile = "{name}", scale = 2.0 }}', top='plugins = ["plug.py"]')
    res = cli("check", sc)
    assert res.exit_code == 0, res.output
    assert not marker.exists()
    assert "as far as it can be checked without its plugins" in res.stdout
    assert f"profile '{name}' comes from plugin file plug.py, not loaded" in res.stdout
    assert "--trust-plugins" in res.stdout
    res = cli("explain", sc)
    assert res.exit_code == 0, res.output
    assert not marker.exists()
    assert f"{name} (file plug.py, not loaded)" in res.stdout and "--trust-plugins" in res.stdout
    # --set plugins=... is the same key: read, not run.
    bare = scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}', name="bare.toml")
    res = cli("check", bare, "--set", 'plugins=["plug.py"]')
    assert res.exit_code == 0, res.output
    assert not marker.exists()
    # The same file given with --plugin is loaded, so it is checked.
    res = cli("check", sc, "--plugin", tmp_path / "plug.py")
    assert res.exit_code == 0, res.output
    assert marker.read_text() == "imported\n" and "not checked" not in res.stdout
    marker.unlink()
    # Asked to: the file runs and everything is checked.
    other = scenario(tmp_path, extensibility=f'{{ profile = "{name}2" }}', top='plugins = ["plug2.py"]', name="o.toml")
    plugin(tmp_path, MARKER_PLUGIN.format(marker=str(marker), name=f"{name}2"), name="plug2.py")
    res = cli("check", other, "--trust-plugins")
    assert res.exit_code == 0, res.output
    assert marker.read_text() == "imported\n"
    assert "not checked" not in res.stdout and ": ok (" in res.stdout


def test_check_without_plugins_still_checks_everything_else(tmp_path):
    name, marker = f"p-{tag(tmp_path)}", tmp_path / "ran.txt"
    plugin(tmp_path, MARKER_PLUGIN.format(marker=str(marker), name=name))
    top = 'plugins = ["plug.py"]'
    # A wrong built-in key next to a plugin profile.
    sc = scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}', top=top, t_end=-1.0)
    res = cli("check", sc)
    assert res.exit_code == 2 and "stop.t_end" in res.stderr
    # A name the plugin file does not define: unknown, and the message says the files were not loaded.
    sc = scenario(tmp_path, extensibility='{ profile = "not-in-the-file" }', top=top, name="u.toml")
    res = cli("check", sc)
    assert res.exit_code == 2
    assert "unknown profile 'not-in-the-file'" in res.stderr and "--trust-plugins" in res.stderr
    # A plugin file that is missing, or not Python, is an error without running anything.
    sc = scenario(tmp_path, top='plugins = ["nowhere.py"]', name="m.toml")
    res = cli("check", sc)
    assert res.exit_code == 2 and "nowhere.py" in res.stderr and "not found" in res.stderr
    (tmp_path / "broken.py").write_text(f"open({str(marker)!r}, 'a').write('x')\ndef (:\n")
    sc = scenario(tmp_path, top='plugins = ["broken.py"]', name="b.toml")
    res = cli("check", sc)
    assert res.exit_code == 2 and "broken.py" in res.stderr and "not valid Python" in res.stderr
    assert not marker.exists()


# ------------------------------------------------------------------ TIPCLI_DISABLE_PLUGINS


def test_the_disable_rule():
    from tipcli.plugins import disabled_reason

    for value, off in (("", False), ("0", False), (" 0 ", False), ("1", True), ("false", True), ("no", True),
                       ("yes", True), ("FALSE", True)):
        os.environ["TIPCLI_DISABLE_PLUGINS"] = value
        try:
            assert (disabled_reason() is not None) == off, value
        finally:
            del os.environ["TIPCLI_DISABLE_PLUGINS"]


@pytest.mark.parametrize("value", ["1", "false"])
def test_disabled_plugins_refuse_every_route(tmp_path, monkeypatch, value):
    name, marker = f"p-{tag(tmp_path)}", tmp_path / "ran.txt"
    plug = plugin(tmp_path, MARKER_PLUGIN.format(marker=str(marker), name=name))
    sc = scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}', top='plugins = ["plug.py"]')
    bare = scenario(tmp_path, name="bare.toml")
    monkeypatch.setenv("TIPCLI_DISABLE_PLUGINS", value)
    for args in (("run", sc, "--out", tmp_path / "o", "--no-plots"), ("check", sc), ("check", sc, "--trust-plugins"),
                 ("explain", sc), ("run", bare, "--set", 'plugins=["plug.py"]', "--out", tmp_path / "o"),
                 ("run", bare, "--plugin", plug, "--out", tmp_path / "o"), ("plugins", "--plugin", plug)):
        res = cli(*args)
        assert res.exit_code == 2, (args, res.output)
        assert f"TIPCLI_DISABLE_PLUGINS={value!r}" in res.stderr, args
        assert "Traceback" not in res.output
    assert not marker.exists() and not (tmp_path / "o").exists()
    # "0" turns them back on.
    monkeypatch.setenv("TIPCLI_DISABLE_PLUGINS", "0")
    res = cli("run", sc, "--out", tmp_path / "o", "--no-plots", "--progress", "none")
    assert res.exit_code == 0, res.output
    assert marker.exists()


# ------------------------------------------------------------------ files named by scenarios are never quoted

SECRET = "root:x:0:0:root:/root:/bin/bash"


@pytest.mark.parametrize("where", ["cell.file", "table-profile", "reference_outline"])
@pytest.mark.parametrize("content", ["header", "row", "passwd"])
def test_errors_about_a_file_never_print_what_it_holds(tmp_path, where, content):
    if content == "passwd":
        if not Path("/etc/passwd").is_file():
            pytest.skip("no /etc/passwd here")
        target = "../" * 12 + "etc/passwd"
        secret_lines = [ln for ln in Path("/etc/passwd").read_text().splitlines() if ln.strip()][:3]
    else:
        cols = {"cell.file": "r,z", "table-profile": "s,value", "reference_outline": "r,z"}[where]
        text = f"{SECRET}\n0,1\n1,2\n" if content == "header" else f"{cols}\n0,1\n{SECRET},2\n"
        (tmp_path / "data.csv").write_text(text)
        target, secret_lines = "data.csv", [SECRET]
    if where == "cell.file":
        sc = tmp_path / "s.toml"
        sc.write_text(scenario(tmp_path).read_text().replace(
            'shape = "hemisphere"\nradius = 1.0', f'shape = "table"\nfile = "{target}"')
            + "[growth_zone]\narc_length = 1.0\n")
    elif where == "table-profile":
        sc = scenario(tmp_path, extensibility=f'{{ profile = "table", file = "{target}" }}')
    else:
        sc = scenario(tmp_path, output=f'[output]\nreference_outline = "{target}"')
    res = cli("check", sc)
    assert res.exit_code == 2, res.output
    assert target in res.stderr
    for secret in secret_lines:
        for piece in (secret, secret.split(":")[0] + ":", "/bin/"):
            assert piece not in res.stderr, res.stderr
    if content == "row":
        assert "row 3" in res.stderr
    else:
        assert "needs columns" in res.stderr


# ------------------------------------------------------------------ plugin failures are contained


def test_profile_exception_at_load_names_the_file_and_line(tmp_path):
    name = f"p-{tag(tmp_path)}"
    plug = plugin(tmp_path, f"""
        def helper(x):
            return x + {{}}["missing"]   # <- boom

        @register_profile("{name}")
        class P(Profile):
            \"\"\"Raises.\"\"\"
            def values(self, x):
                return helper(x)
    """)
    res = cli("check", scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}'), "--plugin", plug)
    assert res.exit_code == 2, res.output
    assert "plugin error" in res.stderr and f"profile '{name}'" in res.stderr and "KeyError" in res.stderr
    assert f"plug.py, line {line_of(plug, 'boom')}" in res.stderr
    assert "Traceback" not in res.output and "numerically" not in res.stderr


def _shape_dependent(name, body):
    """A profile that behaves until the tip has grown (so the load-time check passes), then runs ``body``."""
    return f"""
        @register_profile("{name}")
        class Late(Profile):
            \"\"\"Fails once the tip has grown.\"\"\"
            def values(self, x, t, shape):
                if shape is not None and shape.z[0] > 1.01:
                    {body}
                return np.cos(0.5 * np.pi * x) ** 2
    """


@pytest.mark.parametrize("case", ["raises", "exits", "wrong-shape", "text", "none"])
def test_profile_failing_during_the_run_is_a_plugin_error_with_exit_3(tmp_path, case):
    name = f"p-{tag(tmp_path)}"
    body, expect = {
        "raises": ("raise LookupError('no such zone')   # <- fail", "LookupError: no such zone"),
        "exits": ("sys.exit(0)   # <- fail", "called sys.exit(0)"),
        "wrong-shape": ("return np.ones(3)", "returned an array of shape 3 (3 values) for 21 points"),
        "text": ("return np.array(['a'] * len(x))", "returned text"),
        "none": ("return None", "returned None"),
    }[case]
    plug = plugin(tmp_path, _shape_dependent(name, body))
    out = tmp_path / "o"
    res = cli("run", scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}', t_end=1.0), "--plugin", plug,
              "--out", out, "--no-plots", "--progress", "none")
    assert res.exit_code == 3, res.output
    assert "plugin error" in res.stderr and expect in res.stderr and "numerically" not in res.stderr
    assert "broadcast" not in res.output and "Traceback" not in res.output
    s = summary(out)  # the last valid state was written
    assert s["status"] == "failed"
    info = s["diagnosis"]["plugin"]
    assert info["kind"] == "profile" and info["name"] == name and "plug.py" in info["source"]
    if case in ("raises", "exits"):
        assert info["file"] == str(plug.resolve()) and info["line"] == line_of(plug, "fail")


RULES = """
@register_stop_rule("setup-{t}")
class BadSetup(StopRule):
    \"\"\"Its setup raises.\"\"\"
    def setup(self):
        raise FileNotFoundError("history.txt")   # <- setup
    def check(self, m):
        return None

@register_stop_rule("typo-{t}")
class Typo(StopRule):
    \"\"\"Misspells a monitor field.\"\"\"
    def check(self, m):
        return m.tip_velocity > 1.0   # <- typo

@register_stop_rule("exits-{t}")
class Exits(StopRule):
    \"\"\"Calls sys.exit.\"\"\"
    def check(self, m):
        sys.exit(0)   # <- exit

@register_stop_rule("answer-{t}")
class Answer(StopRule):
    \"\"\"Answers what it is told to.\"\"\"
    parameters = {{"answer": Parameter(kind="string", choices=("true", "false", "three", "empty", "reason", "np"))}}
    def check(self, m):
        if m.steps < 3:
            return None
        return {{"true": True, "false": False, "three": 3, "empty": "", "reason": "enough",
                 "np": np.bool_(True)}}[self.answer]
"""


def test_stopping_rule_setup_that_raises_is_found_by_check_and_run(tmp_path):
    t = tag(tmp_path)
    plug = plugin(tmp_path, RULES.format(t=t))
    sc = scenario(tmp_path, rules=f'{{ rule = "setup-{t}" }}', top='plugins = ["plug.py"]')
    for args in (("check", sc, "--trust-plugins"), ("run", sc, "--out", tmp_path / "o")):
        res = cli(*args)
        assert res.exit_code == 2, res.output
        assert "stop.rules[0]" in res.stderr and f"stopping rule 'setup-{t}'" in res.stderr
        assert "FileNotFoundError" in res.stderr and f"plug.py, line {line_of(plug, 'setup')}" in res.stderr
        assert "Traceback" not in res.output
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("rule, expect", [("typo", "'Monitor' object has no attribute 'tip_velocity'"),
                                          ("exits", "called sys.exit(0)")])
def test_stopping_rule_failing_in_the_run_is_a_plugin_error(tmp_path, rule, expect):
    t = tag(tmp_path)
    plug = plugin(tmp_path, RULES.format(t=t))
    out = tmp_path / "o"
    res = cli("run", scenario(tmp_path, rules=f'{{ rule = "{rule}-{t}" }}'), "--plugin", plug, "--out", out,
              "--no-plots", "--progress", "none")
    assert res.exit_code == 3, res.output
    assert "plugin error" in res.stderr and expect in res.stderr
    tagged = {"typo": "typo", "exits": "exit"}[rule]
    assert f"plug.py, line {line_of(plug, tagged)}" in res.stderr
    if rule == "typo":
        assert "tip_speed" in res.stderr  # what a monitor has
    s = summary(out)
    assert s["status"] == "failed" and s["diagnosis"]["rule"] == f"{rule}-{t}"
    assert s["diagnosis"]["plugin"]["line"] == line_of(plug, tagged)


@pytest.mark.parametrize("answer, code, status, reason", [
    ("reason", 0, "stopped", "enough"),
    ("true", 0, "stopped", "stopping rule 'answer-{t}' said stop"),
    ("np", 0, "stopped", "stopping rule 'answer-{t}' said stop"),
    ("false", 0, "completed", "reached t_end"),
    ("three", 3, "failed", "returned 3 (int)"),
    ("empty", 3, "failed", "returned an empty string"),
])
def test_stopping_rule_answer_contract(tmp_path, answer, code, status, reason):
    """docs/plugins.md: a non-empty string or True stops, None or False goes on, anything else fails."""
    t = tag(tmp_path)
    plug = plugin(tmp_path, RULES.format(t=t))
    out = tmp_path / "o"
    res = cli("run", scenario(tmp_path, rules=f'{{ rule = "answer-{t}", answer = "{answer}" }}', t_end=0.05),
              "--plugin", plug, "--out", out, "--no-plots", "--progress", "none")
    assert res.exit_code == code, res.output
    s = summary(out)
    assert s["status"] == status
    assert reason.format(t=t) in s["stop_reason"]


@pytest.mark.parametrize("declaration, expect", [
    ('{"scale": 1.0}', "parameter 'scale' must be declared as Parameter(...)"),
    ('{"scale": Parameter(1.0, kind="float")}', "kind must be one of number, integer, string, got 'float'"),
    ('{"scale": Parameter("wide")}', "the default 'wide' is not a number"),
    ('{"scale": Parameter(-1.0, minimum=0.0)}', "the default does not satisfy the declaration"),
    ('{"scale": Parameter(2.5, kind="integer")}', "whole number"),
    ('{"scale": Parameter(minimum=2.0, maximum=1.0)}', "minimum 2 is above maximum 1"),
    ('{"scale": Parameter(1.0, unit="furlong")}', "unit must be one of"),
    ('{"scale": Parameter("a", kind="string", choices=("b", "c"))}', "must be one of b, c"),
    ('[Parameter(1.0)]', "'parameters' must be a dict"),
])
def test_parameter_declarations_are_checked_when_registered(tmp_path, declaration, expect):
    name = f"p-{tag(tmp_path)}"
    plug = plugin(tmp_path, f"""
        @register_profile("{name}")   # <- register
        class P(Profile):
            \"\"\"Declares its parameters wrongly.\"\"\"
            parameters = {declaration}
            def values(self, x):
                return x
    """)
    res = cli("plugins", "--plugin", plug)
    assert res.exit_code == 2, res.output
    assert f"profile '{name}'" in res.stderr and expect in res.stderr and "plug.py" in res.stderr
    assert f"line {line_of(plug, 'register')}" in res.stderr
    assert "Traceback" not in res.output
    from tipcli.extensions.profiles import PROFILES

    assert name not in PROFILES  # nothing half-registered


def test_plugin_file_calling_sys_exit_on_import_is_contained(tmp_path):
    plug = tmp_path / "quits.py"
    plug.write_text("import sys\nsys.exit(0)\n")
    res = cli("check", scenario(tmp_path), "--plugin", plug)
    assert res.exit_code == 2, res.output
    assert "quits.py" in res.stderr and "sys.exit(0)" in res.stderr and "line 2" in res.stderr


def test_ctrl_c_in_a_hanging_plugin_profile_at_check_gives_one_line_and_130(tmp_path):
    started = tmp_path / "started"
    plugin(tmp_path, f"""
        @register_profile("sleepy")
        class Sleepy(Profile):
            \"\"\"Never returns.\"\"\"
            def values(self, x):
                open({str(started)!r}, "w").close()
                time.sleep(600)
                return x
    """)
    sc = scenario(tmp_path, extensibility='{ profile = "sleepy" }', top='plugins = ["plug.py"]')
    proc = subprocess.Popen([sys.executable, "-m", "tipcli", "check", str(sc), "--trust-plugins"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=ctrl_c_default)
    try:
        deadline = time.monotonic() + 120
        while not started.exists():  # wait until the profile is running, however busy the machine is
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the plugin profile never started"
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "interrupted" in lines[0] and "profile 'sleepy' (file plug.py) was running" in lines[0]


def test_a_slow_plugin_profile_at_check_gets_a_note(tmp_path, monkeypatch):
    import tipcli.common.plugin_failures as pf

    name, released = f"p-{tag(tmp_path)}", tmp_path / "release"
    plugin(tmp_path, f"""
        @register_profile("{name}")
        class Slow(Profile):
            \"\"\"Waits until the test lets it go.\"\"\"
            deadline = time.monotonic() + 60  # one minute in all, however often it is called
            def values(self, x):
                while not __import__("os").path.exists({str(released)!r}) and time.monotonic() < self.deadline:
                    time.sleep(0.02)
                return np.cos(0.5 * np.pi * x) ** 2
    """)
    monkeypatch.setattr(pf, "SLOW_SECONDS", 0.2)
    said = []
    real_echo = __import__("typer").echo

    def echo(text="", err=False, **kw):
        said.append(text)
        if "has been running" in str(text):
            released.touch()  # the note came: let the profile return
        real_echo(text, err=err, **kw)

    monkeypatch.setattr("tipcli.cli.typer.echo", echo)
    sc = scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}', top='plugins = ["plug.py"]')
    res = cli("check", sc, "--trust-plugins")
    assert res.exit_code == 0, res.output
    notes = [t for t in said if "has been running" in str(t)]
    assert notes == [f"note: profile '{name}' (file plug.py) has been running for 0.2 s; press Ctrl-C to stop it"]


# ------------------------------------------------------------------ loaded once, provenance


def test_the_same_file_by_other_paths_is_loaded_once(tmp_path):
    from tipcli.plugins import load_file, provenance

    name = f"p-{tag(tmp_path)}"
    (tmp_path / "sub").mkdir()
    plug = plugin(tmp_path / "sub", MARKER_PLUGIN.format(marker=str(tmp_path / "ran.txt"), name=name))
    (tmp_path / "link.py").symlink_to(plug)
    os.link(plug, tmp_path / "hard.py")
    sources = {load_file(p) for p in (plug, tmp_path / "link.py", tmp_path / "sub" / ".." / "sub" / "plug.py",
                                      tmp_path / "hard.py")}
    assert len(sources) == 1
    assert (tmp_path / "ran.txt").read_text() == "imported\n"  # ran once
    entries = [e for e in provenance() if name in e["provides"]]
    assert len(entries) == 1
    # Through the CLI: the scenario names the file, --plugin names it through the symlink.
    sc = scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}', top='plugins = ["sub/plug.py"]')
    res = cli("check", sc, "--trust-plugins", "--plugin", tmp_path / "link.py")
    assert res.exit_code == 0, res.output


def test_provenance_of_a_file(tmp_path):
    from tipcli.plugins import load_file, provenance

    name = f"p-{tag(tmp_path)}"
    plug = plugin(tmp_path, MARKER_PLUGIN.format(marker=str(tmp_path / "ran.txt"), name=name)
                  + f"\n@register_stop_rule('{name}-rule')\nclass R(StopRule):\n    def check(self, m):\n        return None\n")
    load_file(plug)
    entry = [e for e in provenance() if e.get("path") == str(plug.resolve())]
    assert entry == [{"kind": "file", "path": str(plug.resolve()),
                      "sha256": hashlib.sha256(plug.read_bytes()).hexdigest(), "provides": sorted([name, f"{name}-rule"])}]
    provenance()[0]["provides"].append("tampered")  # a copy
    assert "tampered" not in provenance()[0]["provides"]


def test_provenance_hash_follows_the_file(tmp_path):
    plug = plugin(tmp_path, MARKER_PLUGIN.format(marker=str(tmp_path / "ran.txt"), name="versioned"))
    code = ("import json, sys; from tipcli.plugins import load_file, provenance; load_file(sys.argv[1]); "
            "print(json.dumps(provenance()))")

    def hashes():
        res = subprocess.run([sys.executable, "-c", code, str(plug)], capture_output=True, text=True, timeout=120)
        assert res.returncode == 0, res.stderr
        return [e["sha256"] for e in json.loads(res.stdout) if e["kind"] == "file"]

    first = hashes()
    assert first == [hashlib.sha256(plug.read_bytes()).hexdigest()]
    plug.write_text(plug.read_text().replace("np.pi * x) ** 2", "np.pi * x) ** 4"))
    second = hashes()
    assert second == [hashlib.sha256(plug.read_bytes()).hexdigest()] and second != first


# ------------------------------------------------------------------ every command takes --plugin


def test_steady_takes_plugin_files(tmp_path):
    name = f"nu-{tag(tmp_path)}"
    plug = plugin(tmp_path, f"""
        @register_profile("{name}")
        class Nu(Profile):
            \"\"\"A flow coupling.\"\"\"
            def values(self, x):
                return 0.5 * np.sin(0.5 * np.pi * x) ** 2
    """)
    sc = tmp_path / "s.toml"
    sc.write_text(scenario(tmp_path).read_text().replace("flow_coupling = 0.5", f'flow_coupling = {{ profile = "{name}" }}'))
    res = cli("steady", sc, "--out", tmp_path / "no")
    assert res.exit_code == 2 and f"unknown profile '{name}'" in res.stderr
    res = cli("steady", sc, "--plugin", plug, "--out", tmp_path / "o", "--points", "201")
    assert res.exit_code == 0, res.output
    assert "steady state:" in res.stdout


def test_accuracy_takes_plugin_files(tmp_path):
    name = f"ext-{tag(tmp_path)}"
    plug = plugin(tmp_path, f"""
        @register_profile("{name}")
        class Ext(Profile):
            \"\"\"An extensibility.\"\"\"
            def values(self, x):
                return np.cos(0.5 * np.pi * x) ** 2
    """)
    sc = scenario(tmp_path, extensibility=f'{{ profile = "{name}" }}')
    ladder = ["--paper-points", "11,21", "--spectral-points", "9,13", "--tolerances", "1e-3", "--t-end", "0.02"]
    res = cli("accuracy", sc, *ladder, "--out", tmp_path / "no")
    assert res.exit_code == 2 and f"unknown profile '{name}'" in res.stderr
    res = cli("accuracy", sc, *ladder, "--plugin", plug, "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    with (tmp_path / "o" / "accuracy.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) >= 4  # two paper runs and two spectral runs


def test_steady_and_accuracy_list_the_plugin_option():
    for command in ("steady", "accuracy", "run", "sweep", "check", "explain", "plugins"):
        res = cli(command, "--help")
        assert "--plugin" in res.stdout, command


# ------------------------------------------------------------------ installed packages


@pytest.fixture(scope="module")
def plugin_site(tmp_path_factory):
    """The test plugin package, pip-installed into a directory of its own."""
    import shutil

    base = tmp_path_factory.mktemp("plugin-site")
    src = base / "plugin_pkg"
    shutil.copytree(PKG, src)  # build outside the repository
    target = base / "site"
    pip = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target", str(target),
                          str(src)], capture_output=True, text=True)
    if pip.returncode != 0:
        pytest.fail(f"could not install the test plugin package: {pip.stderr[-2000:]}")
    return target


@pytest.mark.xdist_group("plugin_site")  # one worker installs the package (``plugin_site``), not both
@pytest.mark.parametrize("executor", ["local", "dask"])
def test_installed_plugin_package_reaches_sweep_workers(tmp_path, plugin_site, executor):
    if executor == "dask":
        pytest.importorskip("distributed")
    # The dask case also names the package's own module as a plugin file: the same plugin, loaded once.
    module = plugin_site / "tipcli_demo_plugin" / "__init__.py"
    top = f'plugins = ["{module}"]' if executor == "dask" else ""
    sc = scenario(tmp_path, extensibility='{ profile = "demo-linear-ramp", peak = 1.0 }',
                  rules='{ rule = "demo-after-steps", count = 3 }', t_end=0.05, top=top)
    out = tmp_path / "sweep"
    # one worker process is enough to show the package reaches the workers (both members run there)
    res = tipcli("sweep", sc, "--grid", "wall.extensibility.peak=1.0,1.5", "--workers", "1", "--executor", executor,
                 "--out", out, "--no-plots", "--no-gallery", "--progress", "none",
                 env_extra={"PYTHONPATH": str(plugin_site)})
    assert res.returncode == 0, res.stdout + res.stderr
    with (out / "summary.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2
    assert {r["status"] for r in rows} == {"stopped"}
    assert all(r["stop_reason"] == "demo rule: more than 3 steps" for r in rows)
    assert "duplicate" not in res.stdout + res.stderr


@pytest.mark.xdist_group("plugin_site")
def test_installed_plugins_in_steady_check_and_the_listing(tmp_path, plugin_site):
    env = {"PYTHONPATH": str(plugin_site)}
    code = ("import json; from tipcli.plugins import load_installed, provenance; load_installed(); "
            "print(json.dumps(provenance()))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**os.environ, **env},
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert {"kind": "package", "package": "tipcli-demo-plugin", "version": "0.1.0",
            "provides": ["demo-after-steps", "demo-linear-ramp"]} in json.loads(res.stdout)
    listing = tipcli("plugins", env_extra=env)
    rows = [ln for ln in listing.stdout.splitlines() if "demo-after-steps" in ln or "demo-linear-ramp" in ln]
    assert len(rows) == 2 and all("package tipcli-demo-plugin" in r and "built-in" not in r for r in rows)
    # TIPCLI_DISABLE_PLUGINS=false turns installed plugins off, like any other non-empty value but 0.
    sc = scenario(tmp_path, extensibility='{ profile = "demo-linear-ramp" }')
    res = tipcli("check", sc, env_extra={**env, "TIPCLI_DISABLE_PLUGINS": "false"})
    assert res.returncode == 2 and "unknown profile 'demo-linear-ramp'" in res.stderr
    res = tipcli("check", sc, env_extra=env)
    assert res.returncode == 0, res.stderr


def test_a_package_that_decorates_and_reuses_a_builtin_name(tmp_path):
    """A package whose module registers a stopping rule with the decorator, loaded through its
    profile entry point, lists the rule as the package's; an entry point named like a built-in
    is reported, not silently dropped."""
    site = tmp_path / "site"
    dist = site / "tipcli_deco-0.2.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tipcli-deco\nVersion: 0.2\n")
    (dist / "entry_points.txt").write_text("[tipcli.profiles]\ndeco-flat = tipcli_deco_mod:Flat\n"
                                           "gaussian = tipcli_deco_mod:Flat\n")
    (site / "tipcli_deco_mod.py").write_text(HEADER + textwrap.dedent("""
        class Flat(Profile):
            \"\"\"Flat.\"\"\"
            def values(self, x):
                return 1.0 + 0.0 * x

        @register_stop_rule("deco-never")
        class Never(StopRule):
            \"\"\"Never stops.\"\"\"
            def check(self, m):
                return None
    """))
    res = tipcli("plugins", env_extra={"PYTHONPATH": str(site)})
    assert res.returncode == 0, res.stderr
    rule = [ln for ln in res.stdout.splitlines() if "deco-never" in ln]
    assert rule and "package tipcli-deco" in rule[0] and "built-in" not in rule[0]
    assert "warning" in res.stderr and "'gaussian'" in res.stderr and "built-in" in res.stderr
    gaussian = [ln for ln in res.stdout.splitlines() if "│ gaussian" in ln]
    assert gaussian and "built-in" in gaussian[0]
