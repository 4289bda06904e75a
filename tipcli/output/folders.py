"""Output folders that lose nothing.

The policy, for every command that writes a folder (``run``, ``steady``, ``accuracy``,
``infer``, ``anisotropy``, ``sweep``):

- tipcli marks each folder it writes with a small ``.tipcli`` file. It deletes, moves or
  replaces only folders that carry that mark.
- A folder holding anything else, ``.``, a parent of the working directory, the home folder,
  the file-system root or an existing file is refused (``OutputError``, exit code 2).
- A folder holding an earlier tipcli result is kept: the new result goes to the first free
  numbered sibling (``runs/fucus-2``, ``runs/fucus-3``, ...), unless ``--overwrite`` asks to
  replace it. An interrupted or failed result never replaces a complete one: it goes to a
  numbered sibling even with ``--overwrite``.
- The folder is claimed before the simulation starts (created at once, so an unwritable place
  fails before any work is done) and locked while it is written, so two tipcli processes can
  never write into one folder; a folder inside a running sweep is refused.
- The results are written into a hidden staging folder next to the target, which then takes
  the target's place in one atomic exchange: a reader never sees a half-written result set.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import shutil
import signal
import tempfile
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator, Optional

from ..common.names import NAME_MAX

MARKER = ".tipcli"
SWEEP_LOCK = ".sweep.lock"
OK_STATUSES = ("completed", "stopped")
MAX_NUMBERED = 10000


class OutputError(Exception):
    """An output folder is refused (nothing was written); the message says what to do."""


class OutputWriteError(Exception):
    """Writing the results failed part-way; the message names the folder and the cause."""


def _flock(fh, shared: bool = False) -> bool:
    """Try to lock ``fh`` without waiting; True when the lock was taken."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no locking
        return True
    try:
        fcntl.flock(fh, (fcntl.LOCK_SH if shared else fcntl.LOCK_EX) | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def is_locked(path: Path) -> bool:
    """True when another process holds a lock on the file ``path``."""
    try:
        fh = open(path, "rb")
    except OSError:
        return False
    try:
        return not _flock(fh, shared=True)
    finally:
        fh.close()


def read_marker(folder: Path) -> Optional[dict]:
    """The ``.tipcli`` mark of ``folder`` (a dict), or None when tipcli did not write it."""
    try:
        data = json.loads((Path(folder) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "kind" in data else None


def marker_data(kind: str, status: str) -> dict:
    from .._version import __version__

    return {"tipcli": __version__, "kind": kind, "status": status, "pid": os.getpid(),
            "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def _write_marker(folder: Path, kind: str, status: str, exclusive: bool = False):
    """Write the mark into ``folder`` and return its open, locked file (``exclusive``: only if
    there is no mark yet; FileExistsError otherwise, when another process claimed it first)."""
    path = folder / MARKER
    fh = open(path, "x+" if exclusive else "w+", encoding="utf-8")
    _flock(fh)
    fh.write(json.dumps(marker_data(kind, status)) + "\n")
    fh.flush()
    return fh


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _listing(folder: Path, n: int = 3) -> str:
    try:
        names = sorted(p.name for p in folder.iterdir())
    except OSError:
        return ""
    more = f", ... ({len(names)} entries)" if len(names) > n else ""
    return ", ".join(names[:n]) + more


def _protected(real: Path) -> Optional[str]:
    cwd = Path.cwd().resolve()
    if real == cwd:
        return "it is the working directory"
    if real in cwd.parents:
        return "it is a parent of the working directory"
    home = Path.home().resolve() if "HOME" in os.environ or os.name != "posix" else None
    if home is not None and real == home:
        return "it is the home folder"
    if real == Path(real.anchor):
        return "it is the root of the file system"
    return None


def _sweep_holding(real: Path) -> Optional[Path]:
    """The running sweep whose folder holds ``real`` (its lock is held), if any."""
    for folder in (real, *real.parents):
        lock = folder / SWEEP_LOCK
        if lock.is_file() and is_locked(lock):
            return folder
    return None


def _numbered(base: Path, i: int) -> Path:
    return base if i == 1 else base.with_name(f"{base.name}-{i}")


@dataclass
class OutputFolder:
    """A claimed output folder: ``path`` is where the results go (locked while written)."""

    path: Path
    requested: Path
    kind: str
    overwrite: bool
    replaces_complete: bool = False  # the claimed folder holds a complete earlier result
    notes: list = field(default_factory=list)
    _lock: Optional[object] = None
    in_sweep: bool = False
    created: bool = False  # this claim created the folder
    made_parents: tuple = ()  # the folders above it that this claim created (deepest first)

    problems: list = field(default_factory=list)  # parts of the results that could not be written

    def mark_open(self) -> None:
        """For a folder written in place (a sweep): mark it as holding results being written."""
        self._set_mark("open")

    def mark_written(self, status: str) -> None:
        """For a folder written in place: mark it as finished, with the outcome ``status``."""
        self._set_mark("written", result=status)

    def _set_mark(self, state: str, **extra) -> None:
        fh = self._lock
        if fh is None:
            return
        fh.seek(0)
        fh.truncate()
        fh.write(json.dumps({**marker_data(self.kind, state), **extra}) + "\n")
        fh.flush()

    def abandon(self) -> None:
        """Nothing will be written: undo the claim (remove the folder if this claim made it)."""
        if self._lock is None:
            return
        mark = read_marker(self.path)
        if mark is not None and mark.get("status") == "claimed":
            try:
                (self.path / MARKER).unlink()
                if self.created:
                    self.path.rmdir()
                    for parent in self.made_parents:  # e.g. runs/, made for a result never written
                        parent.rmdir()
            except OSError:
                pass
        self.release()

    def release(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def write(self, fill: Callable[[Path], None], status: str = "completed") -> Path:
        """Write the results: ``fill(stage)`` writes every file into a staging folder, which then
        takes the place of ``path`` atomically. Returns the folder written.

        An interrupted or failed result does not replace a complete earlier one: it goes to the
        next free numbered folder (and ``notes`` says so). Raises OutputWriteError when the
        results cannot be written; then nothing is left half-written.
        """
        if self.replaces_complete and status not in OK_STATUSES:
            old = self.path
            self.release()
            moved = claim(self.requested, self.kind, overwrite=False, in_sweep=self.in_sweep, sibling=True)
            self.path, self._lock, self.replaces_complete = moved.path, moved._lock, False
            self.notes.append(f"{old} holds a complete earlier result; this {status} one went to {self.path}")
        parent = self.path.parent
        with deferred_signals():
            stage = None
            try:
                stage = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".partial", dir=parent))
                os.chmod(stage, 0o777 & ~_umask())  # mkdtemp makes it private; a result folder is not
                lock = _write_marker(stage, self.kind, "staging")
                fill(stage)
                lock.seek(0)
                lock.truncate()
                lock.write(json.dumps({**marker_data(self.kind, "written"), "result": status}) + "\n")
                lock.flush()
                _exchange(stage, self.path)
                lock.close()
            except BaseException as exc:
                if stage is not None:
                    shutil.rmtree(stage, ignore_errors=True)
                if isinstance(exc, OSError):
                    raise OutputWriteError(f"could not write the results to {self.path}: "
                                           f"{exc.strerror or exc}") from None
                raise
            # ``stage`` now holds what ``path`` held before: the claim or the earlier result.
            shutil.rmtree(stage, ignore_errors=True)
            self.release()
        return self.path


def claim(requested: Path, kind: str, overwrite: bool = False, in_sweep: bool = False,
          sibling: bool = False) -> OutputFolder:
    """Claim the output folder for ``requested`` before any work is done (see the module's policy).

    ``in_sweep``: the folder is a sweep's member, written by the sweep that holds the lock; it is
    claimed in place (``sibling``: a numbered sibling may be taken, as for any other folder).
    Raises OutputError when the folder is refused or cannot be created. The folders above it
    that the claim creates are removed again when it is abandoned (and when it fails), if empty.
    """
    above = Path(os.path.abspath(Path(requested).expanduser())).parent if str(requested).strip() else None
    missing = []
    while above is not None and not above.exists() and above != above.parent:
        missing.append(above)
        above = above.parent
    try:
        folder = _claim(requested, kind, overwrite, in_sweep, sibling)
    except OutputError:
        for parent in missing:
            try:
                parent.rmdir()
            except OSError:
                break
        raise
    folder.made_parents = tuple(missing)
    return folder


def _claim(requested: Path, kind: str, overwrite: bool, in_sweep: bool, sibling: bool = False) -> OutputFolder:
    requested, real = _target(requested, in_sweep)
    try:
        real.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"output folder {requested}: cannot create {real.parent}: {exc.strerror or exc}") from None
    _remove_stale_stages(real)
    if in_sweep and not sibling:  # a member's folder is the one the sweep reads back
        return _claim_member(real, requested, kind, overwrite)
    for i in range(1, MAX_NUMBERED):
        folder = _try_candidate(_numbered(real, i), requested, kind, overwrite, in_sweep, i)
        if folder is not None:
            return folder
    raise OutputError(f"output folder {requested}: no free numbered folder left next to it")


MEMBER_LOCK_SECONDS = 10.0


def _claim_member(real: Path, requested: Path, kind: str, overwrite: bool) -> OutputFolder:
    """A sweep member's folder, claimed in place. The sweep runs each member once and holds the
    sweep's lock, so what looks like another claimer is what a killed sweep left: a member killed
    between creating its mark and writing it (an empty mark, unlocked), or one whose worker is
    still exiting (its lock goes within moments; waited for up to MEMBER_LOCK_SECONDS)."""
    deadline = time.monotonic() + MEMBER_LOCK_SECONDS
    while True:
        mark_file = real / MARKER
        if real.is_dir() and not real.is_symlink() and read_marker(real) is None and \
                [p.name for p in _entries(real, requested)] == [MARKER] and not is_locked(mark_file):
            folder = _claimed(real, requested, kind, overwrite, True, 1, replaces=False, existing=True)
            if folder is not None:
                folder._set_mark("claimed")
                return folder
        else:
            folder = _try_candidate(real, requested, kind, overwrite, True, 1)
            if folder is not None:
                return folder
        if time.monotonic() > deadline:
            raise OutputError(f"output folder {requested}: another process has held it for "
                              f"{MEMBER_LOCK_SECONDS:g} s; run the sweep again with --resume once it has ended")
        time.sleep(0.05)


def _target(requested, in_sweep: bool) -> tuple[Path, Path]:
    """The requested folder as a Path and as an absolute one (its parent resolved); OutputError
    for a name that cannot be a folder, a protected place or one inside a running sweep."""
    text = str(requested)
    if not text.strip():
        raise OutputError("the output folder is empty: give a folder name, e.g. --out runs/my-run")
    if "\0" in text:
        raise OutputError("the output folder contains a NUL character")
    requested = Path(requested)
    real = Path(os.path.abspath(requested.expanduser()))
    try:
        real = real.parent.resolve() / real.name if real.name else real.resolve()
    except OSError:
        pass
    for part in real.parts:
        if len(part.encode("utf-8", "surrogateescape")) > NAME_MAX - 16:
            raise OutputError(f"output folder {requested}: the name {part[:40]}... is too long "
                              f"({len(part.encode('utf-8', 'surrogateescape'))} bytes; at most {NAME_MAX - 16})")
    why = _protected(real.resolve() if real.exists() else real)
    if why:
        raise OutputError(f"output folder {requested}: refused, {why}; give a new folder, e.g. --out runs/my-run")
    if not in_sweep:
        sweep = _sweep_holding(real)
        if sweep is not None:
            raise OutputError(f"output folder {requested}: refused, the sweep running in {sweep} holds it")
    return requested, real


def _try_candidate(candidate: Path, requested: Path, kind: str, overwrite: bool, in_sweep: bool,
                   number: int) -> Optional[OutputFolder]:
    """The ``number``-th folder for ``requested`` claimed, or None to try the next one. The first
    (the folder asked for) raises OutputError where it is refused; a numbered one is passed over."""
    first = number == 1
    if candidate.is_symlink() or (candidate.exists() and not candidate.is_dir()):
        if first:
            what = "a symbolic link" if candidate.is_symlink() else "an existing file, not a folder"
            raise OutputError(f"output folder {requested}: refused, it is {what}; give a folder name")
        return None
    if not candidate.exists():
        return _claim_new(candidate, requested, kind, overwrite, in_sweep, number)
    mark = read_marker(candidate)
    entries = _entries(candidate, requested)  # a folder that cannot be read is refused
    if mark is None:
        return _claim_unmarked(candidate, entries, requested, kind, overwrite, in_sweep, number)
    return _claim_marked(candidate, mark, requested, kind, overwrite, in_sweep, number)


def _claim_new(candidate: Path, requested: Path, kind: str, overwrite: bool, in_sweep: bool,
               number: int) -> Optional[OutputFolder]:
    """Create ``candidate`` and claim it (None when another process made or marked it first)."""
    try:
        os.mkdir(candidate)
    except FileExistsError:
        return None  # another process claimed it a moment ago
    except OSError as exc:
        raise OutputError(f"output folder {requested}: cannot be created: {exc.strerror or exc}") from None
    folder = _claimed(candidate, requested, kind, overwrite, in_sweep, number, replaces=False)
    if folder is not None:  # else another process marked the new folder first
        folder.created = True
    return folder


def _entries(candidate: Path, requested: Path) -> list:
    """What a folder holds; OutputError when it cannot be read."""
    try:
        return list(candidate.iterdir())
    except OSError as exc:
        raise OutputError(f"output folder {requested}: cannot be read: {exc.strerror or exc}") from None


def _claim_unmarked(candidate: Path, entries: list, requested: Path, kind: str, overwrite: bool, in_sweep: bool,
                    number: int) -> Optional[OutputFolder]:
    """An existing folder without tipcli's mark (holding ``entries``): claimed when empty; refused
    (the first) when it holds anything else."""
    if [p.name for p in entries] == [MARKER]:  # another process is claiming it this instant
        return None
    if not entries:  # an empty folder: tipcli may write into it
        return _claimed(candidate, requested, kind, overwrite, in_sweep, number, replaces=False)
    if number == 1:
        raise OutputError(f"output folder {requested}: refused, it holds files tipcli did not write "
                          f"({_listing(candidate)}); give a new or empty folder")
    return None


def _claim_marked(candidate: Path, mark: dict, requested: Path, kind: str, overwrite: bool, in_sweep: bool,
                  number: int) -> Optional[OutputFolder]:
    """A folder tipcli wrote: claimed when its claim is stale, or with ``overwrite`` when it is
    the first, holds a ``kind`` result and no other process is writing it."""
    first = number == 1
    if mark.get("kind") != kind:
        if first:
            raise OutputError(f"output folder {requested}: refused, it holds the results of a tipcli "
                              f"{mark.get('kind')}, not of a {kind}; give another folder")
        return None
    if is_locked(candidate / MARKER):
        if first and overwrite and not in_sweep:  # a sweep member waits for it (_claim_member)
            raise OutputError(f"output folder {requested}: another tipcli process (pid {mark.get('pid')}) "
                              "is writing to it; wait for it or give another folder")
        return None
    complete = mark.get("status") == "written" and mark.get("result", "completed") in OK_STATUSES
    stale_claim = mark.get("status") == "claimed"  # claimed by a process that died: nothing in it
    if stale_claim or (overwrite and first):
        return _claimed(candidate, requested, kind, overwrite, in_sweep, number, replaces=complete, existing=True)
    return None


def _remove_stale_stages(real: Path) -> None:
    """Remove staging folders of ``real`` left by a tipcli process killed while writing."""
    try:
        stages = list(real.parent.glob(f".{real.name}*.partial"))
    except OSError:
        return
    for stage in stages:
        mark = read_marker(stage)
        if mark is not None and mark.get("status") == "staging" and not is_locked(stage / MARKER):
            shutil.rmtree(stage, ignore_errors=True)


def _claimed(candidate: Path, requested: Path, kind: str, overwrite: bool, in_sweep: bool, number: int,
             replaces: bool, existing: bool = False) -> Optional[OutputFolder]:
    """Lock ``candidate`` for this process (None when another process took it first)."""
    if existing:
        try:
            fh = open(candidate / MARKER, "r+", encoding="utf-8")
        except OSError as exc:
            raise OutputError(f"output folder {requested}: cannot be locked: {exc.strerror or exc}") from None
        if not _flock(fh):
            fh.close()
            return None
        if not os.access(candidate.parent, os.W_OK):
            fh.close()
            raise OutputError(f"output folder {requested}: {candidate.parent} is not writable")
    else:
        try:
            fh = _write_marker(candidate, kind, "claimed", exclusive=True)
        except FileExistsError:
            return None
        except OSError as exc:
            raise OutputError(f"output folder {requested}: cannot be written: {exc.strerror or exc}") from None
    folder = OutputFolder(path=candidate, requested=requested, kind=kind, overwrite=overwrite,
                          replaces_complete=replaces, _lock=fh, in_sweep=in_sweep)
    if number > 1:
        folder.notes.append(f"{_numbered(Path(requested), 1)} holds an earlier result; writing to "
                            f"{candidate.name} beside it (--overwrite replaces it)")
    return folder


def as_folder(out, kind: str, overwrite: bool = True, in_sweep: bool = False) -> OutputFolder:
    """``out`` if it is already a claimed OutputFolder, else claim the path ``out``."""
    if isinstance(out, OutputFolder):
        return out
    return claim(Path(out), kind, overwrite=overwrite, in_sweep=in_sweep)


# --- the atomic exchange ------------------------------------------------------------------------

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_renameat2 = None


def _load_renameat2():
    global _renameat2
    if _renameat2 is None:
        _renameat2 = False
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            fn = libc.renameat2
            fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
            fn.restype = ctypes.c_int
            _renameat2 = fn
        except (OSError, AttributeError):
            pass
    return _renameat2


def _exchange(stage: Path, target: Path) -> None:
    """Put ``stage`` in ``target``'s place; afterwards ``stage`` holds what ``target`` held.

    Linux's renameat2(RENAME_EXCHANGE) swaps the two in one step; elsewhere two renames.
    """
    fn = _load_renameat2()
    if fn and target.exists():
        if fn(_AT_FDCWD, os.fsencode(stage), _AT_FDCWD, os.fsencode(target), _RENAME_EXCHANGE) == 0:
            return
        err = ctypes.get_errno()
        if err not in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: fall back to two renames
            raise OSError(err, os.strerror(err), str(target))
    held = stage.with_name(stage.name + ".held")
    if target.exists():
        os.replace(target, held)
    os.replace(stage, target)
    if held.exists():
        os.replace(held, stage)
    else:
        stage.mkdir()


# --- signals while writing ----------------------------------------------------------------------

_HELD = (signal.SIGINT, signal.SIGTERM)


def _swap_handlers(handlers: dict, swapped: dict) -> None:
    """Install ``handlers`` (signal -> handler), recording each one replaced in ``swapped``.

    The two signals are blocked in this thread meanwhile (where the platform can), so one that
    arrives between two swaps waits and lands on the new handler. One that lands all the same
    (through another thread) finds ``swapped`` up to date, for the caller's ``finally``.
    """
    block = getattr(signal, "pthread_sigmask", None)
    if block is not None:
        block(signal.SIG_BLOCK, _HELD)
    try:
        for sig, handler in handlers.items():
            try:
                swapped[sig] = signal.getsignal(sig)  # recorded first: the swap may be cut short
                signal.signal(sig, signal.SIG_DFL if handler is None else handler)
            except (ValueError, OSError):  # pragma: no cover
                swapped.pop(sig, None)
    finally:
        if block is not None:
            block(signal.SIG_UNBLOCK, _HELD)


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM while results are written; an interrupt then lands afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def hold(signum, frame):
        caught.append(signum)

    old: dict = {}
    try:
        _swap_handlers({sig: hold for sig in _HELD}, old)
        yield
    finally:
        _swap_handlers(old, {})
        if caught:
            raise KeyboardInterrupt
