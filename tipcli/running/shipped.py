"""The shipped scenarios (the paper's figures, the root hair, Nitella, the plugin example, the
fitting example) and the plugin files they use, in every installed copy of tipcli.

They are edited in ``scenarios/`` and ``plugins/`` at the top of a checkout. A wheel (or a
non-editable install) carries them inside the package as ``tipcli/_shipped/scenarios`` and
``tipcli/_shipped/plugins`` (setup.py's build step copies them there); a checkout or an
editable install reads them where they are edited. ``scenarios/catalogue.csv`` names them.

Standard library only: the command line's argument check imports this module.
"""
from __future__ import annotations

import csv
import io
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Tuple, Union

PACKAGED = "_shipped"
CATALOGUE = "catalogue.csv"


class ShippedError(Exception):
    """A shipped scenario that is unknown or cannot be copied (the message says which and why)."""


@dataclass(frozen=True)
class Entry:
    """One shipped scenario: its ``name`` (what ``tipcli run NAME`` takes), its ``file`` (a path),
    the paper's ``figure`` it is about ('-' for none), what it ``shows``, and the ``files`` a copy
    needs beside it (relative to the scenario's folder)."""
    name: str
    file: Path
    figure: str
    shows: str
    files: Tuple[str, ...]


def root() -> Path:
    """The folder holding ``scenarios/`` and ``plugins/``: the installed package's copy, else
    the checkout's (a checkout or an editable install)."""
    here = Path(__file__).resolve().parent.parent  # the package's folder
    packaged = here / PACKAGED
    if (packaged / "scenarios" / CATALOGUE).is_file():
        return packaged
    return here.parent


def scenarios_folder() -> Path:
    """The folder of the shipped scenarios."""
    return root() / "scenarios"


def source() -> str:
    """Where the shipped scenarios are read from: 'package' (inside the installed package) or
    'checkout' (the top of the source tree)."""
    return "package" if root().name == PACKAGED else "checkout"


def catalogue() -> List[Entry]:
    """Every shipped scenario, in the catalogue's order."""
    folder = scenarios_folder()
    path = folder / CATALOGUE
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ShippedError(f"the shipped scenarios are missing ({path}: {exc.strerror}); reinstall tipcli") from None
    rows = csv.DictReader(io.StringIO("\n".join(line for line in text.splitlines() if not line.startswith("#"))))
    return [Entry(row["name"], folder / row["file"], row["figure"], row["shows"], tuple((row["files"] or "").split()))
            for row in rows]


def names() -> List[str]:
    return [entry.name for entry in catalogue()]


def find(name: str) -> Optional[Entry]:
    """The shipped scenario called ``name`` (None if there is none)."""
    for entry in catalogue():
        if entry.name == name:
            return entry
    return None


def is_bare_name(text: str) -> bool:
    """Whether ``text`` reads as a scenario's name rather than a file: one path part, no .toml."""
    return bool(text) and len(Path(text).parts) == 1 and "/" not in text and "\\" not in text \
        and not text.lower().endswith(".toml") and text not in (".", "..")


def scenario_path(value: Union[str, Path]) -> Path:
    """The scenario file ``value`` names: the file itself where it exists (or where ``value`` is a
    path, not a name), else the shipped scenario of that name. Raises ShippedError for a bare name
    that is neither a file nor a shipped scenario."""
    path = Path(value)
    if not is_bare_name(str(value)):
        return path
    try:
        if path.exists():
            return path
    except OSError:  # a name the file system refuses (too long): the scenario reader says why
        return path
    entry = find(str(value))
    if entry is None:
        raise ShippedError(f"{value}: no such file, nor a shipped scenario of that name "
                           f"(shipped: {', '.join(names())}; `tipcli scenarios` lists them)")
    return entry.file


def plugin_files(entry: Entry) -> List[str]:
    """The plugin files the scenario names in ``plugins`` (as written there)."""
    from ..scenario.load import read_scenario_data

    data = read_scenario_data(entry.file)
    plugins = data.get("plugins", [])
    return [plugins] if isinstance(plugins, str) else [str(p) for p in plugins]


def copy_plan(entry: Entry, dest: Path) -> Tuple[str, List[Tuple[Path, Path]]]:
    """What ``copy`` writes: the scenario's text (its plugin paths pointing into ``dest/plugins``
    when they lie outside the scenario's folder) and (source, target) pairs of the other files."""
    text = entry.file.read_text(encoding="utf-8")
    here = entry.file.parent
    pairs: List[Tuple[Path, Path]] = []
    for item in entry.files:
        src = here / item
        if src.is_dir():
            pairs += [(f, dest / item / f.relative_to(src)) for f in sorted(src.rglob("*"))
                      if f.is_file() and "__pycache__" not in f.parts]
        else:
            pairs.append((src, dest / item))
    for item in plugin_files(entry):
        src = (here / item).resolve()
        if Path(item).is_absolute():
            continue  # an absolute path works from the copy as it is
        if ".." not in Path(item).parts:
            pairs.append((src, dest / item))
            continue
        new = f"plugins/{src.name}"
        quoted = [q for q in (f'"{item}"', f"'{item}'") if q in text]
        if len(quoted) != 1 or text.count(quoted[0]) != 1:
            raise ShippedError(f"{entry.file}: cannot point the copy's plugin {item!r} at {new}")
        text = text.replace(quoted[0], f'"{new}"')
        pairs.append((src, dest / new))
    return text, pairs


# whole: a copy is all or nothing, and its undo must see every file and folder it made
def copy(name: str, dest: Union[str, Path] = ".") -> List[Path]:
    """Write an editable copy of the shipped scenario ``name`` into the folder ``dest`` (made if
    needed): ``dest/<its file name>`` and the files it needs. Nothing that exists is replaced:
    if any target exists, nothing is written (ShippedError). Returns the files written, the
    scenario first."""
    entry = find(name)
    if entry is None:
        raise ShippedError(f"{name}: not a shipped scenario (shipped: {', '.join(names())})")
    dest = Path(dest)
    if dest.exists() and not dest.is_dir():
        raise ShippedError(f"{dest}: not a folder")
    text, pairs = copy_plan(entry, dest)
    target = dest / entry.file.name
    targets = [target] + [t for _, t in pairs]
    existing = [t for t in targets if t.exists() or t.is_symlink()]
    if existing:
        raise ShippedError(f"{existing[0]} exists" + (f" (and {len(existing) - 1} more of the copy's files)"
                                                      if len(existing) > 1 else "")
                           + "; nothing was copied (give another folder, or move them away)")
    written: List[Path] = []
    made: List[Path] = []
    try:
        for path in targets:
            for parent in reversed(path.parents):
                if not parent.exists():
                    parent.mkdir()
                    made.append(parent)
        with open(target, "x", encoding="utf-8") as fh:
            written.append(target)
            fh.write(text)
        for src, dst in pairs:
            with open(src, "rb") as fin, open(dst, "xb") as fout:
                written.append(dst)
                shutil.copyfileobj(fin, fout)
            shutil.copymode(src, dst)
    except BaseException as exc:  # undo the part written: a copy is whole or not there
        for path in reversed(written):
            path.unlink(missing_ok=True)
        for folder in reversed(made):
            try:
                folder.rmdir()
            except OSError:
                pass
        if isinstance(exc, OSError):
            raise ShippedError(f"cannot copy {name} into {dest}: {exc}") from None
        raise
    return written
