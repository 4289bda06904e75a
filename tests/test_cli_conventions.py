"""The command line follows the conventions users know: -h, --version, completion, examples in
every help page, readable usage lines, plain choice errors, units on quantity options; and the
README renders with every table intact."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tipcli import __version__
from tipcli.cli import app
from tipcli.common.tables import column_name, split_header

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
runner = CliRunner()
COMMANDS = ["run", "check", "explain", "steady", "accuracy", "plugins", "version", "sweep", "anisotropy", "infer", "fit",
            "paper", "outline", "scenarios", "scenarios copy"]
BOX = str.maketrans({c: " " for c in "│╭╮╰╯─┃━┏┓┗┛"})


def _flat(text: str) -> str:
    """Help text without its layout: the frames' characters gone, all white space one space."""
    return " ".join(text.translate(BOX).split())


def _click_command(path: str):
    import typer.main

    command = typer.main.get_command(app)
    for word in path.split():
        command = command.commands[word]
    return command


def test_version_and_short_help():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.strip() == f"tipcli {__version__}"
    res = runner.invoke(app, ["-h"])
    assert res.exit_code == 0 and "--install-completion" in res.output and "Examples:" in res.output
    res = runner.invoke(app, ["run", "-h"])
    usage = next(line for line in res.output.splitlines() if "Usage:" in line).split()
    assert res.exit_code == 0 and usage[2:] == ["run", "[OPTIONS]", usage[-1]] and usage[-1].strip("{}") == "SCENARIO"


@pytest.mark.parametrize("command", COMMANDS)
def test_every_help_page_says_what_every_parameter_is_and_has_examples(command):
    """The content, whatever the layout of the typer release: the summary, each parameter's
    name, metavar and help, and examples of the command."""
    res = runner.invoke(app, [*command.split(), "--help"], env={"COLUMNS": "300"})
    assert res.exit_code == 0, res.output
    text = _flat(res.output)
    click_command = _click_command(command)
    assert _flat(click_command.help.split("\n\n")[0]) in text
    for param in click_command.params:
        if param.name == "help":
            continue
        names = [o for o in param.opts if o.startswith("--")] if param.param_type_name == "option" else [param.metavar]
        for name in names:
            assert name.strip("{}") in text.replace("{", "").replace("}", ""), (command, name)
        if getattr(param, "help", None):
            assert _flat(param.help) in text, (command, param.name)
        if param.param_type_name == "option" and param.metavar:
            assert param.metavar in text, (command, param.metavar)
    examples = text[text.index("Examples:"):]
    assert f"tipcli {command}" in examples or (command == "version" and "tipcli --version" in examples)


def test_no_summary_is_broken_across_lines():
    """Each command's summary on one line, in the list of commands and on its own page, on a wide
    terminal (a line break inside a docstring's first paragraph shows as a break in a sentence)."""
    import typer.main

    listing = runner.invoke(app, ["--help"], env={"COLUMNS": "400"}).output
    lines = [_flat(line) for line in listing.splitlines()]
    for name, command in typer.main.get_command(app).commands.items():
        summary = _flat(command.help.split("\n\n")[0])
        assert any(line.startswith(f"{name} {summary}") for line in lines), name
        page = [_flat(line) for line in runner.invoke(app, [name, "--help"], env={"COLUMNS": "400"}).output.splitlines()]
        assert summary in page, name


def test_a_bad_choice_is_named_in_plain_words(tmp_path):
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--progress", "fancy", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    flat = " ".join(res.output.replace("│", " ").split())
    assert "'fancy' is not one of: auto, rich, plain, none" in flat
    assert "Value error" not in flat
    assert not (tmp_path / "x").exists()


def test_run_prints_one_status_line(tmp_path):
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "tipcli", "run", str(SCEN / "fucus.toml"), "--out", str(tmp_path / "r"),
                          "--set", "numerics.points=21", "--set", "stop.t_end=0.05", "--no-plots",
                          "--progress", "plain"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    both = res.stdout + res.stderr
    assert both.count("completed: reached t_end") == 1


def test_quantities_with_units_on_run_and_sweep(tmp_path):
    res = runner.invoke(app, ["run", str(SCEN / "root-hair.toml"), "--out", str(tmp_path / "r"), "--set",
                              "stop.t_end=3 s", "--set", "numerics.points=21", "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["t_end"] == pytest.approx(0.05)
    res = runner.invoke(app, ["sweep", str(SCEN / "root-hair.toml"), "--out", str(tmp_path / "s"), "--grid",
                              "stop.t_end=3 s,0.06 min", "--set", "numerics.points=21", "--workers", "1",
                              "--no-plots", "--no-gallery", "--progress", "none"])
    assert res.exit_code == 0, res.output
    ends = sorted(json.loads(p.read_text())["t_end"] for p in (tmp_path / "s" / "members").glob("*/summary.json"))
    assert ends == pytest.approx([0.05, 0.06])


def test_quantities_with_units_on_accuracy(tmp_path):
    res = runner.invoke(app, ["accuracy", str(SCEN / "root-hair.toml"), "--t-end", "2 parsecs"])
    assert res.exit_code == 2 and "--t-end" in res.output
    res = runner.invoke(app, ["accuracy", str(SCEN / "root-hair.toml"), "--t-end", "1.2 s", "--paper-points", "9,11",
                              "--spectral-points", "9", "--tolerances", "1e-4", "--out", str(tmp_path / "a")])
    assert res.exit_code == 0, res.output
    study = json.loads((tmp_path / "a" / "accuracy.json").read_text())
    assert study["reference"]["t_end"] == pytest.approx(0.02)


# ----------------------------------------------------------------------------- README


def _tables_and_stray_rows(markdown: str):
    from markdown_it import MarkdownIt

    tokens = MarkdownIt("commonmark").enable("table").parse(markdown)
    tables, stray = [], []
    row, in_table, in_paragraph = None, False, False
    for tok in tokens:
        if tok.type == "table_open":
            in_table, table = True, []
        elif tok.type == "table_close":
            in_table = False
            tables.append(table)
        elif tok.type == "tr_open":
            row = 0
        elif tok.type in ("th_open", "td_open"):
            row += 1
        elif tok.type == "tr_close":
            table.append(row)
        elif tok.type == "paragraph_open":
            in_paragraph = True
        elif tok.type == "paragraph_close":
            in_paragraph = False
        elif tok.type == "inline" and in_paragraph and not in_table:
            stray += [line for line in tok.content.splitlines() if line.lstrip().startswith("|")]
    return tables, stray


def test_the_readme_renders_with_every_table_intact():
    text = (ROOT / "README.md").read_text()
    tables, stray = _tables_and_stray_rows(text)
    assert len(tables) >= 3
    for table in tables:
        assert len(set(table)) == 1, table  # every row has the header's number of cells
    assert stray == []  # no row cut off its table (by a blank line, say)
    raw_rows = [line for line in text.splitlines() if line.startswith("|") and not re.match(r"\|[-| :]+\|$", line)]
    assert sum(len(t) for t in tables) == len(raw_rows)


def test_the_table_check_catches_a_broken_table():
    broken = "| a | b |\n|---|---|\n| 1 | 2 |\n\n| 3 | 4 |\n"
    tables, stray = _tables_and_stray_rows(broken)
    assert stray == ["| 3 | 4 |"]
    uneven = "| a | b |\n|---|---|\n| 1 | 2 | 3 |\n"
    tables, _ = _tables_and_stray_rows(uneven)
    assert tables == [[2, 2]]  # markdown-it drops the extra cell: the raw-row count test sees the rest


# ----------------------------------------------------------------------------- units everywhere


def test_progress_check_and_explain_state_the_units(tmp_path):
    import io

    from tipcli.running.progress import PlainProgress
    from tipcli.running.loop import simulate
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    built = build(load_scenario(SCEN / "root-hair.toml", ["stop.t_end=0.02", "numerics.points=21"]))
    buf = io.StringIO()
    simulate(built, callbacks=(PlainProgress(stream=buf, interval=0.0),))
    lines = buf.getvalue().splitlines()
    assert lines[0].endswith("to t = 0.02 min")
    assert re.search(r"t=\S+/0.02 min .* tip_speed=\S+ um/min", lines[1])
    res = runner.invoke(app, ["check", str(SCEN / "root-hair.toml")])
    assert res.exit_code == 0 and "t_end 40 min" in res.output
    res = runner.invoke(app, ["explain", str(SCEN / "root-hair.toml")])
    assert "speed um/min" in res.output and "t_end = 40 min" in res.output


def test_summary_json_names_the_unit_of_every_csv_column(tmp_path):
    import csv

    out = tmp_path / "r"
    res = runner.invoke(app, ["run", str(SCEN / "root-hair.toml"), "--out", str(out), "--set", "stop.t_end=0.02",
                              "--set", "numerics.points=21", "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    columns = json.loads((out / "summary.json").read_text())["columns"]
    for name in ("profile.csv", "history.csv", "outline.csv", "fields.csv"):
        with (out / name).open() as fh:
            header = next(csv.reader(fh))
        assert [column_name(h) for h in header] == list(columns[name]), name  # every column, no other
        for cell in header:  # each says its unit, the one summary.json gives (a text column: none)
            key, unit = split_header(cell)
            assert unit == (None if key == "region" else columns[name][key]), (name, cell)
    assert columns["profile.csv"]["kappa_s"] == "1/um" and columns["history.csv"]["tip_speed"] == "um/min"
    assert columns["profile.csv"]["extensibility"] == "1/(MPa min)"


def test_values_far_outside_the_physiological_range_are_warned_about(tmp_path):
    res = runner.invoke(app, ["check", str(SCEN / "root-hair.toml"), "--set", "cell.turgor=300"])
    assert res.exit_code == 0 and "turgor 300 MPa is far above the usual range" in res.output
    res = runner.invoke(app, ["check", str(SCEN / "root-hair.toml")])
    assert "warning" not in res.output
    res = runner.invoke(app, ["check", str(SCEN / "fig9.toml"), "--set", "cell.turgor=300"])
    assert "warning" not in res.output  # nondimensional: no scale to compare with


def test_the_steady_figure_says_what_it_shows(tmp_path, monkeypatch):
    import tipcli.output.plots as plots

    shown = {}

    def keep(fig, path):
        shown[Path(path).name] = [(ax.get_title(), ax.get_ylabel()) for ax in fig.axes]
        import matplotlib.pyplot as plt

        plt.close(fig)

    monkeypatch.setattr(plots, "_save", keep)
    res = runner.invoke(app, ["steady", str(SCEN / "fig9.toml"), "--mode", "full", "--out", str(tmp_path / "f")])
    assert res.exit_code == 0, res.output
    titles = [t for t, _ in shown["shape.png"]]
    assert titles[0].startswith("translating steady tip") and "analytic" not in titles[0]
    labels = [y for _, y in shown["shape.png"]]
    # every axis says its unit; "(1)": a nondimensional scenario's own scales
    assert "curvature (1)" in labels and "flow coupling nu (1)" in labels and "extensibility Phi (1)" in labels


def test_infer_names_an_outline_file_with_several_times_and_takes_time(tmp_path):
    out = tmp_path / "r"
    res = runner.invoke(app, ["run", str(SCEN / "steady-convergence.toml"), "--out", str(out), "--set",
                              "numerics.points=21", "--set", "stop.t_end=2", "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    args = ["infer", str(out / "outline.csv"), "--tip-speed", "1", "--units", "nondimensional"]
    res = runner.invoke(app, args + ["--out", str(tmp_path / "i")])
    assert res.exit_code == 2 and "holds outlines at" in res.output and "--time" in res.output
    res = runner.invoke(app, args + ["--time", "2", "--out", str(tmp_path / "i")])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "i" / "summary.json").read_text())
    assert summary["provenance"]["command"]


def test_the_sweep_table_has_no_two_columns_of_one_name():
    from tipcli.sweep.report import TABLE_METRICS

    headers = [h for _, h, _ in TABLE_METRICS]
    assert len(headers) == len(set(headers)) and "width" not in headers


def test_the_command_line_runs_numpy_with_one_blas_thread(tmp_path):
    import subprocess
    import sys

    code = ("import os, sys; sys.argv = ['tipcli', '--version']; from tipcli.cli import main\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print(os.environ.get('OPENBLAS_NUM_THREADS'), os.environ.get('OMP_NUM_THREADS'))")
    env = {k: v for k, v in __import__("os").environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.split()[-2:] == ["1", "1"]
    env["OPENBLAS_NUM_THREADS"] = "4"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.split()[-2] == "4"  # the user's own setting wins


def test_a_run_in_a_python_session_limits_blas_to_one_thread_for_its_length(tmp_path):
    """NumPy imported first with a multi-thread BLAS pool: during a run the pool has one thread
    (threadpoolctl), after it as many as before."""
    import os
    import subprocess
    import sys

    code = ("import numpy, threadpoolctl\n"
            "from tipcli.scenario import load_scenario\n"
            "from tipcli.scenario.build import build\n"
            "from tipcli.running.loop import simulate\n"
            "def blas():\n"
            "    return sorted({p['num_threads'] for p in threadpoolctl.threadpool_info() if p['user_api'] == 'blas'})\n"
            "seen = []\n"
            "class Watch:\n"
            "    def on_start(self, built): seen.append(blas())\n"
            "    def on_record(self, m, row): seen.append(blas())\n"
            "    def on_end(self, result): pass\n"
            f"built = build(load_scenario({str(SCEN / 'fucus.toml')!r}, ['stop.t_end=0.05']))\n"
            "before = blas()\n"
            "simulate(built, callbacks=(Watch(),))\n"
            "print(before, sorted({tuple(s) for s in seen}), blas())\n")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env["OPENBLAS_NUM_THREADS"] = "4"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    before, during, after = out.stdout.strip().split(" ", 1)[0], *out.stdout.strip().split(" ", 1)[1].rsplit(" ", 1)
    assert during == "[(1,)]" and before == after, out.stdout  # (OpenBLAS caps the 4 at the cores)


def test_the_plain_coercion_gives_the_values_and_refusals_of_typers_own():
    """typer 0.29 coerces through pydantic; tipcli's plain coercion (cli_coercion) must give the
    same value, or refuse the same input, for every parameter of every command."""
    import typer
    import typer.main

    from tipcli import cli_coercion

    coercion_module = pytest.importorskip("typer._coercion", reason="this typer coerces through click's types")
    samples = ["abc", "3", "-2", "0.5", "1e-4", "1e-13", "25", "inf", "-inf", "nan", "a/b.toml", ".", "", "true", "0",
               "yes", "off", " 3 ", "3.0", "3.5", "1e3", "1_000", "+4", "0x10", "\u0663"]

    def walk(command):
        yield command
        for sub in getattr(command, "commands", {}).values():
            yield from walk(sub)

    compared = 0
    for command in walk(typer.main.get_command(app)):
        for param in command.params:
            ours = cli_coercion.plain_coercion(param)
            if ours is None:
                continue
            theirs = coercion_module.build_runtime_param(param.type_descriptor)
            many = param.multiple or param.nargs == -1
            for sample in samples + [True, False, None, 3, 2.5]:
                value = None if sample is None else ((sample,) if many else sample)
                results = []
                for runtime in (ours, theirs):
                    try:
                        results.append(("value", runtime.coerce(value, param=param, ctx=None)))
                    except typer.BadParameter:
                        results.append(("refused", None))
                assert str(results[0]) == str(results[1]), (command.name, param.name, sample, results)  # nan == nan
                compared += 1
    assert compared > 500
