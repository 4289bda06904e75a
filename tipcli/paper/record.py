"""What a figure returns: the paper's words, the files written, the numbers measured and one
``Check`` per claim."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional


@dataclass
class Check:
    """One claim of the paper, the numbers measured for it and whether it holds."""

    claim: str
    measured: str
    holds: bool


@dataclass
class Figure:
    """One figure: its id, the paper's words, the files written and the checks of its claims."""

    id: str
    title: str
    quote: str
    files: list = field(default_factory=list)
    checks: list = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    seconds: float = 0.0
    error: Optional[str] = None  # why the figure could not be made (a run failed)

    @property
    def holds(self) -> bool:
        return bool(self.checks) and all(c.holds for c in self.checks)

    def check(self, claim: str, measured: str, holds) -> bool:
        self.checks.append(Check(claim, measured, bool(holds)))
        return bool(holds)
