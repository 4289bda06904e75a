"""The figures of Dumais et al. (2006), each regenerated from the shipped scenarios and checked
against what the paper says it shows (``tipcli paper``).

Every figure runs through the same API, sweep planning and analysis code as the other commands
(``tipcli.simulate``, ``tipcli.steady``, ``tipcli.sweep.design``, ``tipcli.analysis.anisotropy``,
``tipcli.core.constitutive``), writes its PNG and the CSV behind every panel into a work folder,
and returns a ``Figure``: the paper's words, the measured numbers and one ``Check`` per claim
(``holds`` true or false). The numbers are those ``index.md`` prints and tests/test_paper*.py
assert. Nondimensional units throughout (the shipped scenarios': radius 1, P / (2 delta) given
by the scenario, time in units of its extensibility).

One module per figure (``fig5`` ... ``fig11``: its title, the paper's words, the checks of its
claims as functions of measured numbers, and ``figure_ID(ctx)``); ``table`` lists them in the
paper's order; ``runs`` holds the settings and the runs the figures share; ``index`` writes
``index.md``, ``paper.json`` and the output folder.
"""
from .index import index_markdown, paper_record, write_paper
from .record import Check, Figure
from .runs import SCENARIOS, Context, PaperError, Settings, _sweep_members
from .table import FIGURE_IDS, FIGURES, TABLE, make_figures, normalize_ids

__all__ = ["FIGURES", "FIGURE_IDS", "SCENARIOS", "TABLE", "Check", "Context", "Figure", "PaperError", "Settings",
           "_sweep_members", "index_markdown", "make_figures", "normalize_ids", "paper_record", "write_paper"]
