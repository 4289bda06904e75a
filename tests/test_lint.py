"""The package and the shipped plugins pass ruff with the project's configuration
([tool.ruff] in pyproject.toml: line length 120, the rules E, F and W)."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_finds_nothing():
    pytest.importorskip("ruff", reason="ruff is not installed (it is in the dev extra: pip install -e '.[dev]')")
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise",
                           "--config", str(ROOT / "pyproject.toml"), "tipcli", "plugins"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        pytest.fail(f"ruff check tipcli plugins found problems:\n{done.stdout}{done.stderr}", pytrace=False)
