"""``tipcli anisotropy`` and ``tipcli.anisotropy``: Fig. 11 for finished runs."""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

from ..analysis.anisotropy import AnisotropyError, anisotropy_report
from ..common.errors import EXIT_INVALID, CommandError
from .common import Messages, PathLike, claimed, messages_or_quiet, write_into


def anisotropy(run_dirs: Sequence[PathLike], observed: Optional[PathLike] = None, *,
               out: Optional[PathLike] = None, overwrite: bool = False, messages: Optional[Messages] = None) -> dict:
    """Fig. 11 for finished runs (``tipcli anisotropy``).

    Stress anisotropy S against strain-rate anisotropy A (both dimensionless) along each run's
    meridian, written as anisotropy.png/.csv and summary.json.

    Parameters
    ----------
    run_dirs : sequence of str or Path
        Run folders tipcli wrote.
    observed : str or Path, optional
        Observed cells: a CSV with columns name,S,A.
    out : str or Path, optional
        The folder (default: runs/anisotropy/).
    overwrite : bool, optional
        Replace an earlier result in ``out``.
    messages : Messages, optional
        Where the folder's notes go.

    Returns
    -------
    dict
        What was found: ``runs``, ``observed``, ``png``, ``csv``, ``written``, ``problems``.

    Raises
    ------
    AnisotropyError
        For runs or observations it cannot read (exit code 2).
    CommandError
        For an ``out`` that names a PNG file, not a folder.
    """
    messages = messages_or_quiet(messages)
    if out is not None and Path(out).suffix.lower() == ".png":
        raise CommandError(f"--out {out}: give a folder; anisotropy.png and anisotropy.csv are written into it")
    report: dict = {}

    def write(folder):
        try:
            report.update(anisotropy_report([Path(d) for d in run_dirs], Path(observed) if observed else None, folder))
        except AnisotropyError as exc:
            exc.exit_code = EXIT_INVALID  # said as it is, by the command line too
            raise

    with claimed(out, Path("runs") / "anisotropy", "anisotropy", overwrite) as folder:
        report["written"] = write_into(folder, write, messages)
        report["problems"] = list(folder.problems)
    for text in report.get("notes", []):
        messages.note(text)
    return report
