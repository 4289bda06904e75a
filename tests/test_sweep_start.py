"""A sweep on the process pool starts the pool's forkserver before the command line is imported."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tipcli.launch import sweeps_on_the_pool

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("args, expected", [
    (["sweep", "a.toml"], True),
    (["sweep", "a.toml", "--workers", "2", "--executor", "local"], True),
    (["sweep", "a.toml", "--executor", "dask"], False),
    (["sweep", "a.toml", "--executor=dask"], False),
    (["sweep", "--help"], False),
    (["run", "a.toml"], False),
    ([], False),
])
def test_which_command_lines_are_sweeps_on_the_pool(args, expected):
    assert sweeps_on_the_pool(args) is expected


def test_the_forkserver_starts_first_and_this_process_imports_nothing_heavy():
    code = ("import json, sys\nfrom multiprocessing import forkserver\nfrom tipcli.launch import sweep_workers_early\n"
            "sweep_workers_early(sys.argv[1:])\n"
            "print(json.dumps({'forkserver': forkserver._forkserver._forkserver_pid is not None,\n"
            "                  'heavy': [m for m in ('numpy', 'scipy', 'matplotlib', 'typer') if m in sys.modules]}))")
    for args, started in ((["sweep", "a.toml"], True), (["run", "a.toml"], False)):
        out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=ROOT,
                             check=True, timeout=60)
        said = json.loads(out.stdout.strip().splitlines()[-1])
        assert said == {"forkserver": started, "heavy": []}, out.stderr
