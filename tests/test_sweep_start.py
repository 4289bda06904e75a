"""A sweep, or a fit with several workers or starts, on the process pool starts the pool's forkserver
before the command line is imported."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tipcli.launch import uses_the_pool

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("args, expected", [
    (["sweep", "a.toml"], True),
    (["sweep", "a.toml", "--workers", "2", "--executor", "local"], True),
    (["sweep", "a.toml", "--executor", "dask"], False),
    (["sweep", "a.toml", "--executor=dask"], False),
    (["sweep", "--help"], False),
    (["run", "a.toml"], False),
    ([], False),
    (["fit", "a.toml", "--data", "o.csv"], False),
    (["fit", "a.toml", "--workers", "1"], False),
    (["fit", "a.toml", "--workers", "2"], True),
    (["fit", "a.toml", "-j", "2"], True),
    (["fit", "a.toml", "--workers=3"], True),
    (["fit", "a.toml", "--starts", "4"], True),
    (["fit", "a.toml", "--workers", "two"], False),
    (["fit", "a.toml", "--workers", "2", "--scheduler", "tcp://x:8786"], False),
    (["fit", "a.toml", "--starts", "4", "--executor", "dask"], False),
])
def test_which_command_lines_use_the_pool(args, expected):
    assert uses_the_pool(args) is expected


def test_the_forkserver_starts_first_and_this_process_imports_nothing_heavy():
    code = ("import json, sys\nfrom multiprocessing import forkserver\nfrom tipcli.launch import pool_early\n"
            "pool_early(sys.argv[1:])\n"
            "print(json.dumps({'forkserver': forkserver._forkserver._forkserver_pid is not None,\n"
            "                  'heavy': [m for m in ('numpy', 'scipy', 'matplotlib', 'typer') if m in sys.modules]}))")
    for args, started in ((["sweep", "a.toml"], True), (["run", "a.toml"], False)):
        out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=ROOT,
                             check=True, timeout=60)
        said = json.loads(out.stdout.strip().splitlines()[-1])
        assert said == {"forkserver": started, "heavy": []}, out.stderr
