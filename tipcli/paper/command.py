"""``tipcli paper`` and ``tipcli.api.paper``: the paper's figures as a use case made of other use
cases (its runs are ``tipcli.api.simulate``'s and ``steady``'s), written into one folder."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

from ..analysis.anisotropy import AnisotropyError, read_observations
from ..common.errors import EXIT_NUMERICAL, CommandError, Interrupted
from ..usecases.common import Messages, PathLike, claimed, messages_or_quiet, write_into
from .index import write_paper
from .runs import Settings
from .table import normalize_ids


@dataclass
class Paper:
    """The paper's figures made: ``figures`` (each with ``id``, ``holds``, ``error``), the folder
    ``written`` (index.md, paper.json, each figure's PNG and CSV tables)."""

    figures: list
    written: Path
    problems: list = field(default_factory=list)

    @property
    def held(self) -> list:
        return [f for f in self.figures if f.holds]

    @property
    def exit_code(self) -> int:
        """3 when a figure could not be made, else 0."""
        return EXIT_NUMERICAL if any(f.error for f in self.figures) else 0


# long for its numpydoc docstring (37 lines); its code is 25 lines
def paper(figures: Optional[Sequence[str]] = None, *, out=None, quick: bool = False,
          observed: Optional[PathLike] = None, overwrite: bool = False,
          messages: Optional[Messages] = None) -> Paper:
    """Make the figures of Dumais et al. (2006) from the shipped scenarios, with their checks.

    Parameters
    ----------
    figures : sequence of str, optional
        The figures to make ("5", "8", "10A", ...); default every one.
    out : str or os.PathLike, optional
        The folder for index.md, paper.json and each figure's PNG and CSV tables (default, or
        "default": runs/paper/).
    quick : bool
        Coarser runs (21 points, tolerance 1e-4) for a quick look; the index says which.
    observed : str or os.PathLike, optional
        A CSV of observed cells (name, S, A) drawn on Fig. 11; without it Fig. 11's points are
        labelled illustrative.
    overwrite : bool
        Replace an earlier paper folder at ``out`` (one tipcli wrote).
    messages : Messages, optional
        Where progress lines go (default: nowhere).

    Returns
    -------
    Paper
        The figures made (each with its checks, ``holds`` and any error) and the folder written.

    Raises
    ------
    CommandError
        An unknown figure or an unreadable ``--observed`` file.
    Interrupted
        Ctrl-C or SIGTERM; nothing is written.

    Examples
    --------
    >>> made = tipcli.api.paper(["8"], quick=True, out="runs/paper-8")  # doctest: +SKIP
    >>> [f.id for f in made.held]  # doctest: +SKIP
    ['8']
    """
    messages = messages_or_quiet(messages)
    try:
        ids = normalize_ids(figures)
    except ValueError as exc:
        raise CommandError(f"--figure: {exc}") from None
    if observed is not None:
        try:
            read_observations(Path(observed))
        except AnisotropyError as exc:
            raise CommandError(f"--observed: {exc}") from None
    settings = Settings(quick=quick)
    made: list = []

    def write(folder):
        made.extend(write_paper(folder, ids, settings, Path(observed) if observed else None, log=messages.err)[1])

    try:
        messages.err(f"tipcli paper: {len(ids)} figure(s), {settings.describe()}")
        with claimed(None if out in (None, "default") else out, Path("runs") / "paper", "paper", overwrite) as folder:
            written = write_into(folder, write, messages)
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: one line, and the figures made so far are not kept
        if isinstance(exc, Interrupted):
            raise
        raise Interrupted("interrupted; nothing was written") from None
    return Paper(figures=made, written=written, problems=list(folder.problems))
