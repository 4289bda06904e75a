import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


def _bytecode_cache_outside_the_tree() -> None:
    """Where the environment says not to write bytecode (PYTHONDONTWRITEBYTECODE), the suite would
    compile every test module (pytest's assertion rewriting, in each worker) and every tipcli module
    (in each worker and in each `python -m tipcli` it starts) again at every run: a tenth of the
    suite's CPU time. The compiled files go instead to a cache of their own outside the source tree
    (an existing PYTHONPYCACHEPREFIX is kept), so no __pycache__ is written beside any source file;
    the processes the tests start inherit the same setting."""
    if not sys.dont_write_bytecode:
        return
    prefix = os.environ.get("PYTHONPYCACHEPREFIX") or sys.pycache_prefix
    if not prefix:
        prefix = str(Path(__file__).resolve().parents[1] / ".pytest_cache" / "pycache")
    sys.pycache_prefix = prefix
    sys.dont_write_bytecode = False
    os.environ["PYTHONPYCACHEPREFIX"] = prefix
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


_bytecode_cache_outside_the_tree()
