"""Ctrl-C or SIGTERM while the command line is still being imported (the first few tenths of a
second of every command): one line "interrupted" and exit 130, not a traceback and death by the
signal. The signal is real, sent by the process to itself at the moment Python starts importing
the command line (an import hook), so the test does not depend on timing."""
import subprocess
import sys

import pytest

CHILD = """
import os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a shell, whatever the runner set
class InterruptAtImport:
    def find_spec(self, name, path=None, target=None):
        if name == "tipcli.cli":
            os.kill(os.getpid(), signal.{sig})
        return None
sys.meta_path.insert(0, InterruptAtImport())
sys.argv = ["tipcli", "run", "scenarios/fucus.toml", "--out", {out!r}]
from tipcli.launch import main
main()
"""


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_interrupt_while_the_command_line_imports_is_one_line_and_exit_130(tmp_path, sig):
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-c", CHILD.format(sig=sig, out=str(out))], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 130, (res.returncode, res.stderr)
    assert res.stderr.strip() == "interrupted", res.stderr
    assert not out.exists()
