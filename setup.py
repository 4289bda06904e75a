"""The build step that puts the shipped scenarios inside the package.

The scenarios and the plugin files they use are edited in ``scenarios/`` and ``plugins/`` at the
top of the checkout (one copy, under version control). A wheel carries them as
``tipcli/_shipped/scenarios`` and ``tipcli/_shipped/plugins``, where ``tipcli.running.shipped`` finds them
in an installed copy, with ``tipcli/_shipped/build.json``: the git commit the wheel was built
from (a source distribution keeps it in ``build.json`` at its top for the wheel built from it).
An editable install reads everything from the checkout, so nothing is copied for it. The rest
of the build is declared in pyproject.toml.
"""
import importlib.util
import json
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

HERE = Path(__file__).resolve().parent
SHIPPED = ("scenarios", "plugins")
RECORD = "build.json"


def build_record() -> dict:
    """The commit of the checkout being built, else the one its source distribution recorded."""
    spec = importlib.util.spec_from_file_location("_tipcli_provenance", HERE / "tipcli" / "extensions" / "provenance.py")
    provenance = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(provenance)
    git = provenance.git_commit(HERE)
    if git is None and (HERE / RECORD).is_file():
        return json.loads((HERE / RECORD).read_text(encoding="utf-8"))
    return git or {"commit": None, "branch": None}


class BuildWithScenarios(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        target = Path(self.build_lib) / "tipcli" / "_shipped"
        for folder in SHIPPED:
            for src in sorted((HERE / folder).rglob("*")):
                if src.is_file() and "__pycache__" not in src.parts and src.suffix not in (".pyc", ".pyo"):
                    dst = target / src.relative_to(HERE)
                    self.mkpath(str(dst.parent))
                    self.copy_file(str(src), str(dst))
        (target / RECORD).write_text(json.dumps(build_record()) + "\n", encoding="utf-8")


class SdistWithCommit(sdist):
    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        path = Path(base_dir) / RECORD
        if path.exists():
            path.unlink()  # a hard link to the checkout's own copy, if it has one
        path.write_text(json.dumps(build_record()) + "\n", encoding="utf-8")


setup(cmdclass={"build_py": BuildWithScenarios, "sdist": SdistWithCommit})
