"""Where a result came from: the command, the time, the versions, the platform and the plugins.

Every ``summary.json`` and ``sweep.json`` carries this record, so that a number found in a
result folder months later can be traced to the code and the inputs that made it.
"""
from __future__ import annotations

import platform
import sys
import time
from pathlib import Path
from typing import Optional

_START = time.time()
PACKAGES = ("numpy", "scipy", "matplotlib", "typer", "rich")


def started_utc(when: Optional[float] = None) -> str:
    """An ISO 8601 UTC time stamp (this process's start by default)."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(_START if when is None else when))


def _version(package: str) -> Optional[str]:
    """The installed version of ``package`` (None if it is not installed), read from the header of
    its metadata: ``importlib.metadata.version`` parses the whole file, long description included
    (8 ms for SciPy's here, 1 ms for its header)."""
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        dist = distribution(package)
    except PackageNotFoundError:
        return None
    text = dist.read_text("METADATA") or dist.read_text("PKG-INFO") or ""
    for line in text.split("\n\n", 1)[0].splitlines():
        if line.startswith("Version:"):
            return line.split(":", 1)[1].strip()
    return dist.version


def git_commit(root: Optional[Path] = None) -> Optional[dict]:
    """The commit and branch of the git checkout at ``root`` (default: the one tipcli runs from;
    None where there is none, as for an installed package).

    Read from the ``.git`` folder directly, so no ``git`` program is needed.
    """
    root = Path(__file__).resolve().parent.parent.parent if root is None else Path(root)
    git = root / ".git"
    if git.is_file():  # a worktree: "gitdir: PATH"
        try:
            git = Path(git.read_text(encoding="utf-8").split(":", 1)[1].strip())
        except (OSError, IndexError):
            return None
    head = git / "HEAD"
    if not head.is_file():
        return None
    try:
        ref = head.read_text(encoding="utf-8").strip()
        if not ref.startswith("ref:"):
            return {"commit": ref, "branch": None}
        name = ref.split(":", 1)[1].strip()
        common = git
        if (git / "commondir").is_file():
            common = (git / (git / "commondir").read_text(encoding="utf-8").strip()).resolve()
        for base in (git, common):
            if (base / name).is_file():
                return {"commit": (base / name).read_text(encoding="utf-8").strip(), "branch": name.rsplit("/", 1)[-1]}
        packed = common / "packed-refs"
        if packed.is_file():
            for line in packed.read_text(encoding="utf-8").splitlines():
                parts = line.split()
                if len(parts) == 2 and parts[1] == name:
                    return {"commit": parts[0], "branch": name.rsplit("/", 1)[-1]}
    except OSError:
        return None
    return None


BUILD_RECORD = "build.json"  # in tipcli/_shipped/: the commit a wheel was built from (setup.py writes it)


def _pip_record() -> Optional[dict]:
    """pip's record of where the installed tipcli came from (``direct_url.json``), if any."""
    import json
    from importlib.metadata import distributions

    for dist in distributions(name="tipcli"):  # an egg-info folder of a source tree has none: the next
        try:
            text = dist.read_text("direct_url.json")
            if text:
                return json.loads(text)
        except (OSError, ValueError):
            continue
    return None


def installation() -> dict:
    """How this tipcli is installed, and its git commit where there is one.

    ``install``: "package" (a built wheel, installed: its files are inside site-packages),
    "editable" (``pip install -e``: the checkout's files) or "checkout" (run from a source tree
    without installing). ``git``: the commit and branch of the checkout (editable, checkout), the
    commit the wheel was built from where its build recorded one, or the commit pip installed it
    from (``pip install git+URL``); None where none is known. ``git_from`` says which of the
    three ("checkout", "build", "pip") or None.
    """
    import json

    here = Path(__file__).resolve().parent.parent  # the package's folder
    packaged = here / "_shipped"
    if (packaged / "scenarios").is_dir():
        git, where = None, None
        try:
            record = json.loads((packaged / BUILD_RECORD).read_text(encoding="utf-8"))
            if record.get("commit"):
                git, where = {"commit": record["commit"], "branch": record.get("branch")}, "build"
        except (OSError, ValueError, AttributeError):
            pass
        vcs = (_pip_record() or {}).get("vcs_info") or {}
        if git is None and vcs.get("commit_id"):
            git, where = {"commit": vcs["commit_id"], "branch": vcs.get("requested_revision")}, "pip"
        return {"install": "package", "git": git, "git_from": where}
    git = git_commit(here.parent)
    record = _pip_record() or {}
    editable = bool((record.get("dir_info") or {}).get("editable"))
    if editable:
        from urllib.parse import unquote, urlparse

        url = urlparse(record.get("url", ""))
        editable = url.scheme == "file" and Path(unquote(url.path)).resolve() == here.parent
    return {"install": "editable" if editable else "checkout", "git": git, "git_from": "checkout" if git else None}


def provenance(command: Optional[list] = None, dask: bool = False, seed: Optional[int] = None,
               plugins: Optional[list] = None) -> dict:
    """The provenance record of this process's result.

    ``command``: the command line (default: this process's). ``plugins``: the plugin record
    (default: every plugin loaded in this process). ``seed``: a random sweep's seed.
    """
    from .._version import __version__

    if plugins is None:
        from .loader import provenance as plugin_provenance

        plugins = plugin_provenance()
    record = {
        "command": list(sys.argv) if command is None else list(command),
        "started_utc": started_utc(),
        "tipcli_version": __version__,
        **installation(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "packages": {name: _version(name) for name in PACKAGES + (("distributed", "dask") if dask else ())},
        "plugins": plugins,
    }
    if seed is not None:
        record["seed"] = seed
    return record
