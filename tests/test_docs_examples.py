"""Every printed example is what the code prints now.

README.md and docs/*.md mark each block that shows a command's output with an HTML comment on
the line before it::

    <!-- output of: tipcli check two-zones.toml -->
    ```
    two-zones.toml: ok as far as ...
    ```

and each input file that such a command reads, shown on the same page, with
``<!-- file: my_profiles.py -->`` before its block. A block without a language is output and
must carry the marker (a command line, input or a listing gets a language: bash, python,
toml, csv, text). This module knows how to produce each marked output (PRODUCERS, by the
marker's text), runs it in a fresh folder and compares:

- each line of the block must match a line of the output, in order (the output may have more);
  ``...`` stands for any text;
- numbers agree within the case's relative tolerance (RTOL unless the case says otherwise);
  integers exactly, but for an optimiser's counts (``44 runs``, ``6 iterations``): those follow
  the last bits of the arithmetic, which differ between CPUs (NumPy's SIMD paths), and agree
  within COUNT_RTOL or 1;
- wall-clock times (``48.2 s``, ``0.16/s``) are not compared;
- paths printed as the doc's relative paths (the temporary folder is taken out).

The README's scenario table is compared with ``tipcli scenarios`` (marker ``<!-- checked:
tipcli scenarios -->``). The words beside the fit's numbers on docs/fitting.md (how many
standard errors each estimate lies from the truth) are checked against the numbers printed.
The cases that run fits or sweeps are slow (``-m slow``).
"""
from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional

import pytest
from typer.testing import CliRunner

from tipcli.cli import app

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RTOL = 1e-2
COUNT_RTOL = 0.25
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
MARKER = re.compile(r"<!--\s*(output of|file|checked):\s*(.*?)\s*-->\s*$")
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
WALL_TIME = re.compile(r"(?:eta\s)?\d+(?:\.\d+)?\s?s\b(?!\w)|\d+(?:\.\d+)?/s\b")
runner = CliRunner()


@dataclass
class Block:
    page: Path
    line: int
    language: str
    text: str
    marker: Optional[tuple]  # (kind, value) of the comment right before the block

    def __str__(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> List[Block]:
    text = page.read_text(encoding="utf-8")
    found = []
    for m in FENCE.finditer(text):
        before = text[:m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        marker = MARKER.search(before)
        found.append(Block(page, text[:m.start()].count("\n") + 1, m.group(1), m.group(2),
                           (marker.group(1), marker.group(2)) if marker else None))
    return found


# ----------------------------------------------------------------------------- comparing


def _pattern(doc_line: str) -> tuple:
    """A regex for one line of the doc (numbers captured, times and '...' free) and its numbers."""
    line = WALL_TIME.sub("\0", doc_line.strip())
    parts, numbers, pos = [], [], 0
    for m in re.finditer(r"\.\.\.|\0|" + NUMBER.pattern, line):
        parts.append(re.escape(line[pos:m.start()]))
        token = m.group(0)
        if token == "...":
            parts.append(".*?")
        elif token == "\0":
            parts.append(r"(?:eta\s)?\S+?\s?/?s")
        else:
            parts.append(r"([-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)")
            count = re.fullmatch(r"\d+", token) and re.match(r"\s+(?:runs|iterations)\b", line[m.end():])
            numbers.append(("count", token) if count else token)
        pos = m.end()
    parts.append(re.escape(line[pos:]))
    return re.compile("".join(parts).replace(r"\ ", r"\s+") + "$"), numbers


def _same(doc, got: str, rtol: float) -> bool:
    if isinstance(doc, tuple):  # an optimiser's count of runs or iterations
        a, b = int(doc[1]), int(got)
        return abs(a - b) <= max(1, COUNT_RTOL * max(a, b))
    if re.fullmatch(r"[-+]?\d+", doc):
        return int(doc) == int(got)
    a, b = float(doc), float(got)
    return abs(a - b) <= rtol * max(abs(a), abs(b)) + 1e-300


def _text(number) -> str:
    return number[1] if isinstance(number, tuple) else number


def differences(doc: str, output: str, rtol: float, any_order: bool = False) -> List[str]:
    """What in the doc's block the output does not show (empty: they agree). ``any_order``: the
    doc's lines may come in any order (members of a sweep finish in the order the machine lets them)."""
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    problems, at = [], 0
    doc_lines: List[str] = []
    for doc_line in doc.splitlines():  # a line indented by six spaces or more continues the one before
        if doc_line.startswith(" " * 6) and doc_lines:
            doc_lines[-1] += " " + doc_line.strip()
        else:
            doc_lines.append(doc_line)
    for doc_line in doc_lines:
        if not doc_line.strip() or doc_line.strip() == "...":
            continue
        pattern, numbers = _pattern(doc_line)
        for i in range(at, len(lines)):
            m = pattern.match(lines[i])
            if m:
                bad = [(d, g) for d, g in zip(numbers, m.groups()) if not _same(d, g, rtol)]
                if bad:
                    problems.append(f"{doc_line.strip()!r}: the code prints {lines[i]!r} "
                                    f"({', '.join(f'{_text(d)} -> {g}' for d, g in bad)})")
                at = 0 if any_order else i + 1
                break
        else:
            problems.append(f"{doc_line.strip()!r} is not printed (after line {at} of the output)")
    return problems


def test_the_comparison_catches_a_changed_number_and_skips_times():
    out = "cell.radius = 0.999869 +- 0.00019\nrms distance 0.00144, 43 runs, 12.0 s\nnote: a long line of words\n"
    assert differences("note: a long\n      line of words", out, 1e-3) == []  # a wrapped line
    assert differences("cell.radius = 0.999869 +- 0.00019\nrms distance 0.00144, 43 runs, 48.2 s", out, 1e-3) == []
    assert differences("cell.radius = 0.9 +- 0.00019", out, 1e-3)  # a changed estimate
    assert differences("rms distance 0.00145, 43 runs, 48.2 s", out, 1e-3)  # a changed distance
    assert differences("rms distance 0.00144, 38 runs, 48.2 s", out, 1e-3) == []  # an optimiser's count, within 25%
    assert differences("rms distance 0.00144, 30 runs, 48.2 s", out, 1e-3)  # but not beyond
    assert differences("6 of 6 frames", "6 of 5 frames", 1e-3)  # other integers exactly
    assert differences("stages: 3 iterations, 13 runs", "stages: 4 iterations, 16 runs", 1e-3) == []
    assert differences("stages: 3 iterations", "stages: 5 iterations", 1e-3)
    assert differences("rms distance 0.00144, ... runs, 1 s", out, 1e-3) == []
    assert differences("x | 0.16/s eta 19 s (15.2 s)", "x | 0.383/s eta 8 s (5.3 s)", 1e-3) == []
    assert differences("a line the code never prints", out, 1e-3)
    assert differences("rms distance 0.00144, 43 runs, 1 s\ncell.radius = 0.999869 +- 0.00019", out, 1e-3)
    assert differences("rms distance 0.00144, 43 runs, 1 s\ncell.radius = 0.999869 +- 0.00019", out, 1e-3, True) == []
    progress = "  [1/2] abc x=0: done | done 1 running 1 failed 0 |\n  [2/2] def x=1: done | done 2 running 0 failed 0 |"
    doc = "  [1/2] def x=1: done | done 1 running 1 failed 0 |"
    assert differences(doc, progress, 1e-3, True)
    assert differences(_finishing_order(doc), _finishing_order(progress), 1e-3, True) == []


# ----------------------------------------------------------------------------- producing


def _cli(tmp_path: Path, monkeypatch, *args, code: int = 0) -> str:
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, [str(a) for a in args])
    assert res.exit_code == code, res.output
    return res.output.replace(str(tmp_path) + "/", "")


def _process(tmp_path: Path, *args, code: int = 0) -> str:
    """The command in a process of its own (one that imports plugin files: their profiles would stay
    registered in this one)."""
    res = subprocess.run([sys.executable, "-m", "tipcli", *map(str, args)], cwd=tmp_path, capture_output=True,
                         text=True)
    assert res.returncode == code, res.stdout + res.stderr
    return (res.stdout + res.stderr).replace(str(tmp_path) + "/", "")


def _page_files(page: Path, folder: Path) -> None:
    """The input files a page shows (``<!-- file: NAME -->`` before their blocks), written to ``folder``."""
    for b in blocks(page):
        if b.marker and b.marker[0] == "file":
            (folder / b.marker[1]).write_text(b.text, encoding="utf-8")


def _plugins_check(tmp_path, monkeypatch):
    _page_files(ROOT / "docs" / "plugins.md", tmp_path)
    return _cli(tmp_path, monkeypatch, "check", "two-zones.toml")


def _plugins_error(tmp_path, monkeypatch):
    _page_files(ROOT / "docs" / "plugins.md", tmp_path)
    code = (tmp_path / "my_profiles.py").read_text().splitlines()
    assert code[18].strip().startswith("return")  # line 19: the profile's return
    code[18] = "        return self.pole / (self.edge - self.edge)"
    (tmp_path / "my_profiles.py").write_text("\n".join(code) + "\n")
    return _process(tmp_path, "check", "two-zones.toml", "--trust-plugins", code=2)


def _negative_width(tmp_path, monkeypatch):
    (tmp_path / "scenarios").mkdir()
    text = (ROOT / "scenarios" / "fig8.toml").read_text()
    text, n = re.subn(r"(extensibility = \{[^}]*width = )[0-9.]+", r"\g<1>-0.2", text)
    assert n == 1
    (tmp_path / "scenarios" / "my-cell.toml").write_text(text)
    return _cli(tmp_path, monkeypatch, "check", "scenarios/my-cell.toml", code=2)


def _misspelt_sweep_key(tmp_path, monkeypatch):
    (tmp_path / "scenarios").mkdir()
    text = (ROOT / "scenarios" / "fig8.toml").read_text()
    text += '\n[sweep.random]\nsample = 4\nranges = { "wall.flow_coupling" = [0.2, 0.5] }\n'
    (tmp_path / "scenarios" / "my-sweep.toml").write_text(text)
    return _cli(tmp_path, monkeypatch, "check", "scenarios/my-sweep.toml", code=2)


def _sweep_progress(tmp_path, monkeypatch):
    res = subprocess.run([sys.executable, "-m", "tipcli", "sweep", "fig8-sweep", "--progress", "plain", "--workers",
                          "2", "--no-plots", "--no-gallery", "--out", "s"], cwd=tmp_path, capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr
    return res.stderr + res.stdout


def _sweep_misses(tmp_path, monkeypatch):
    return _cli(tmp_path, monkeypatch, "sweep", "yield-band", "--grid", "wall.yield_stress=1.15,1.16", "--set",
                "numerics.points=41", "--no-plots", "--progress", "none", "--workers", "2", "--out", "s")


def _micrographs_to_fit(tmp_path, monkeypatch):
    pytest.importorskip("skimage")
    _cli(tmp_path, monkeypatch, "scenarios", "copy", "fit-cell", "fit")
    outline = _cli(tmp_path, monkeypatch, "outline", "fit/micrographs", "--units", "nondimensional", "--pixel-size",
                   "0.04", "--interval", "0.05", "--start", "0.05", "--out", "runs/micrographs-outline")
    fit = _cli(tmp_path, monkeypatch, "fit", "fit/cell.toml", "--data", "runs/micrographs-outline/obs.csv",
               "--tip-speed", "runs/micrographs-outline/speeds.csv", "--free", "cell.radius=0.8:1.3",
               "--free", "wall.extensibility.width=0.2:1", "--free", "wall.flow_coupling=0.1:0.9")
    return outline + "\n" + fit


def _not_identifiable(tmp_path, monkeypatch):
    _cli(tmp_path, monkeypatch, "scenarios", "copy", "fit-cell", "scenarios/fit")
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["fit", "scenarios/fit/cell.toml", "--data", "scenarios/fit/obs.csv", "--free",
                              "wall.extensibility.scale=0.1:10", "--free", "cell.turgor=0.1:10", "--progress", "none"])
    assert res.exit_code == 0, res.output
    return res.output


def _fluorescent_tube(tmp_path, monkeypatch):
    pytest.importorskip("skimage")
    import numpy as np
    from skimage import io

    from test_outline_kinds import fluorescent_tube

    image, _ = fluorescent_tube(0)
    io.imsave(tmp_path / "tube.png", np.clip(image, 0, 255).astype(np.uint8), check_contrast=False)
    return _cli(tmp_path, monkeypatch, "outline", "tube.png", "--pixel-size", "0.04um")


def _bench_fit(tmp_path, monkeypatch):
    res = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_fit.py")], cwd=tmp_path,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return res.stdout


@dataclass
class Case:
    produce: Callable
    rtol: float = RTOL
    slow: bool = False
    scrub: Optional[Callable[[str], str]] = None  # applied to the doc's block and the output alike
    any_order: bool = False


def _finishing_order(text: str) -> str:
    """A sweep's progress lines without what depends on which member finished first."""
    text = re.sub(r"\[\d+/(\d+)\]", r"[k/\1]", text)
    return re.sub(r"\| done \d+ running \d+ failed \d+ \|", "| done, running, failed |", text)


# The marker's text -> how to produce that output. The text says what ran; the case reproduces it.
PRODUCERS: Dict[str, Case] = {
    "tipcli check two-zones.toml": Case(_plugins_check),
    "tipcli check two-zones.toml --trust-plugins (line 19 of my_profiles.py divides by zero)": Case(_plugins_error),
    "tipcli check scenarios/my-cell.toml (a width of -0.2)": Case(_negative_width),
    "tipcli check scenarios/my-sweep.toml (sample for samples)": Case(_misspelt_sweep_key),
    "tipcli sweep fig8-sweep --progress plain --workers 2": Case(_sweep_progress, slow=True, scrub=_finishing_order,
                                                               any_order=True),
    "tipcli sweep yield-band --grid wall.yield_stress=1.15,1.16 --set numerics.points=41": Case(_sweep_misses),
    "tipcli outline ... and tipcli fit ... above": Case(_micrographs_to_fit, rtol=1e-3, slow=True),
    "tipcli fit scenarios/fit/cell.toml --data scenarios/fit/obs.csv --free wall.extensibility.scale=0.1:10 "
    "--free cell.turgor=0.1:10": Case(_not_identifiable, slow=True),
    "python benchmarks/bench_fit.py": Case(_bench_fit, rtol=1e-3, slow=True),
    "tipcli outline tube.png --pixel-size 0.04um (the fluorescent tube of tests/test_outline_kinds.py, seed 0)":
        Case(_fluorescent_tube),
}


def _marked_blocks() -> List[Block]:
    return [b for page in PAGES for b in blocks(page) if b.marker and b.marker[0] == "output of"]


def test_every_output_block_is_marked_with_the_command_that_prints_it():
    unmarked = [str(b) for page in PAGES for b in blocks(page) if b.language == "" and not
                (b.marker and b.marker[0] == "output of")]
    assert unmarked == [], "blocks without a language are output: mark them <!-- output of: COMMAND --> " \
                           f"(or give an input block its language): {unmarked}"
    marked = _marked_blocks()
    unknown = [f"{b}: {b.marker[1]}" for b in marked if b.marker[1] not in PRODUCERS]
    assert unknown == [], f"no producer for {unknown}"
    assert sorted(b.marker[1] for b in marked) == sorted(PRODUCERS)  # every case has its block, once


def _case_params():
    return [pytest.param(key, marks=[pytest.mark.slow] if case.slow else [], id=key.split(" (")[0][:60])
            for key, case in PRODUCERS.items()]


@pytest.mark.parametrize("key", _case_params())
def test_the_printed_output_is_what_the_code_prints(key, tmp_path, monkeypatch):
    case = PRODUCERS[key]
    block = next(b for b in _marked_blocks() if b.marker[1] == key)
    output = case.produce(tmp_path, monkeypatch)
    scrub = case.scrub or (lambda text: text)
    problems = differences(scrub(block.text), scrub(output), case.rtol, case.any_order)
    assert problems == [], f"{block} ({key}) is not what the code prints:\n" + "\n".join(problems) + \
        f"\n--- the output:\n{output}"
    if case.produce is _micrographs_to_fit:
        _check_the_fit_words(block, output)


def _check_the_fit_words(block: Block, output: str) -> None:
    """docs/fitting.md says how many standard errors each estimate lies from the truth (1.0, 0.5,
    0.5), and whether that is within two: both must hold for the numbers printed."""
    truth = {"cell.radius": 1.0, "wall.extensibility.width": 0.5, "wall.flow_coupling": 0.5}
    found = dict((k, (float(e), float(s))) for k, e, s in re.findall(r"^(\S+) = (\S+) \+- (\S+)$", output, re.M))
    z = [(found[k][0] - v) / found[k][1] for k, v in truth.items()]
    page = block.page.read_text(encoding="utf-8")
    after = page[page.index(block.text) + len(block.text):]
    words = after[:after.index("\n\n", 10)]
    said = re.search(r"standard errors? (?:from the truth )?\(([-+0-9., and]+)\)", " ".join(words.split()))
    assert said, f"{block}: the words after the block do not say how far each estimate lies ({words!r})"
    stated = [float(v) for v in re.findall(r"[-+]?\d+(?:\.\d+)?", said.group(1))]
    assert len(stated) == 3 and all(abs(a - b) <= 0.15 + 0.02 * abs(b) for a, b in zip(stated, z)), (stated, z)
    within = all(abs(v) < 2 for v in z)
    claims_within = "each estimate lies within two" in " ".join(words.split())
    assert claims_within == within, f"{block}: the words say {'' if claims_within else 'not '}within two " \
                                    f"standard errors; the estimates lie {z}"


def test_the_readme_scenario_table_is_what_tipcli_scenarios_prints():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("<!-- checked: tipcli scenarios -->")
    table = [line for line in text[start:].splitlines()[1:]]
    table = table[2:table.index("")]
    rows = [[cell.strip().strip("`") for cell in line.strip("|").split("|")] for line in table]
    from tipcli.running.shipped import catalogue

    assert rows == [[e.name, e.figure, e.shows] for e in catalogue()]
    res = runner.invoke(app, ["scenarios"])
    for name, figure, shows in rows:
        assert any(line.split()[:1] == [name] and line.endswith(shows) and f" {figure} " in line
                   for line in res.output.splitlines()), name


def test_the_readme_commands_table_lists_every_option():
    """Each command's row names all its options (the help page says what each does)."""
    import typer.main

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    rows: Dict[str, str] = {}
    for line in text.splitlines():
        m = re.match(r"\| `tipcli ([a-z]+(?: copy)?)\b", line)
        if m:
            rows[m.group(1)] = rows.get(m.group(1), "") + line

    def walk(command, path=()):
        for name, sub in getattr(command, "commands", {}).items():
            yield " ".join(path + (name,)), sub
            yield from walk(sub, path + (name,))

    missing = {}
    for name, command in walk(typer.main.get_command(app)):
        assert name in rows, f"README's commands table has no row for tipcli {name}"
        opts = [o for p in command.params for o in p.opts if o.startswith("--") and o != "--help"]
        gone = [o for o in opts if not re.search(re.escape(o) + r"(?![-\w])", rows[name])]
        if gone:
            missing[name] = gone
    assert missing == {}
