"""A command whose stdout and stderr lose their reader (``tipcli run x | head -1``, a stopped
``tee``) finishes and writes its results (tipcli/common/streams.py)."""
import errno
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from tipcli.common.streams import ReaderProof

SCEN = Path(__file__).resolve().parent.parent / "scenarios"


def _with_readers_gone(args, cwd) -> int:
    """Run ``python -m tipcli args`` with stdout and stderr on pipes closed before it writes a line."""
    proc = subprocess.Popen([sys.executable, "-m", "tipcli", *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()
    proc.stderr.close()
    return proc.wait(timeout=300)


def test_a_run_whose_output_pipes_are_closed_writes_its_results(tmp_path):
    out = tmp_path / "run"
    assert _with_readers_gone(["run", SCEN / "fucus.toml", "--out", out, "--progress", "plain",
                               "--set", "stop.t_end=0.5"], tmp_path) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and not summary.get("output_problems")
    assert all((out / name).stat().st_size > 0 for name in ("shape.png", "curvature.png", "convergence.png"))
    assert not list(tmp_path.glob(".*.partial"))


def test_a_sweep_whose_output_pipes_are_closed_writes_every_member(tmp_path):
    out = tmp_path / "sw"
    assert _with_readers_gone(["sweep", SCEN / "fig8.toml", "--out", out, "--grid", "stop.t_end=0.02,0.03",
                               "--set", "numerics.points=21", "--workers", "2", "--progress", "plain"], tmp_path) == 0
    rows = (out / "summary.csv").read_text().splitlines()[1:]
    assert len(rows) == 2 and all(",completed," in r for r in rows), rows
    assert (out / "gallery.png").exists()


def test_an_error_keeps_its_exit_code_when_nobody_reads_it(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((SCEN / "fucus.toml").read_text().replace("radius = 1.0", "radius = -1.0"))
    assert "radius = -1.0" in bad.read_text()
    assert _with_readers_gone(["run", bad, "--out", tmp_path / "o"], tmp_path) == 2
    assert not (tmp_path / "o").exists()


def test_a_reader_proof_stream_sends_its_lines_to_dev_null_once_its_reader_has_gone():
    read_end, write_end = os.pipe()
    stream = ReaderProof(os.fdopen(write_end, "w", buffering=1))
    stream.write("seen\n")
    assert os.read(read_end, 100) == b"seen\n"
    os.close(read_end)
    assert stream.write("nobody reads this\n") == len("nobody reads this\n")  # EPIPE, taken
    stream.flush()
    assert stream.gone and stat.S_ISCHR(os.fstat(stream.fileno()).st_mode)  # now /dev/null
    stream.write("nor this\n")
    stream.stream.close()


class _Full:
    """A stream whose writes fail as a full disk does."""

    def write(self, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    def flush(self):
        pass


def test_any_other_write_error_is_raised():
    with pytest.raises(OSError, match="No space left"):
        ReaderProof(_Full()).write("x")
