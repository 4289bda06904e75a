"""The runs the figures share: the shipped scenarios, how hard to work (``Settings``) and the
runs already made (``Context``).

The runs name their scheme explicitly (the one ``auto`` prefers, with its points and tolerance),
so they do not depend on the scenario's default scheme.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from ..extensions.schemes import preferred_scheme
from ..running.shipped import scenarios_folder

SCENARIOS = scenarios_folder()  # the shipped scenarios: in the installed package, or the checkout's
ROOT = SCENARIOS.parent


class PaperError(RuntimeError):
    """A figure could not be made (a run failed, a file is missing)."""


@dataclass(frozen=True)
class Settings:
    """How hard to work: ``quick`` (a minute for the whole paper) or the paper's resolution."""

    quick: bool = False

    @property
    def points(self) -> int:
        return 21 if self.quick else 41

    @property
    def tolerance(self) -> float:
        return 1e-4 if self.quick else 1e-6

    @property
    def scheme(self) -> str:
        """The scheme the figures run, named explicitly: the one ``auto`` prefers (error-controlled)."""
        return preferred_scheme()

    def overrides(self, extra: Optional[dict] = None) -> dict:
        """The scheme, given explicitly, and ``extra``."""
        out = {"numerics.scheme": self.scheme, "numerics.points": self.points, "numerics.tolerance": self.tolerance}
        out.update(extra or {})
        return out

    def describe(self) -> str:
        return (f"{'quick' if self.quick else 'full'}: {self.scheme} scheme, {self.points} points, "
                f"tolerance {self.tolerance:g}")


class Context:
    """What the figures share: the settings, the work folder and the runs already made."""

    def __init__(self, work: Path, settings: Settings, observed: Optional[Path] = None,
                 log: Callable[[str], None] = lambda m: None):
        self.work = Path(work)
        self.settings = settings
        self.observed = observed
        self.log = log
        self._runs: dict = {}

    def run(self, scenario: Path, extra: Optional[dict] = None, allow_failed: bool = False):
        """``tipcli.simulate`` of ``scenario`` with the settings' scheme and ``extra`` overrides (cached)."""
        from ..usecases.run import simulate

        over = self.settings.overrides(extra)
        key = (str(scenario), tuple(sorted((k, repr(v)) for k, v in over.items())))
        if key not in self._runs:
            result = checked(simulate(scenario, overrides=over), scenario.name, allow_failed)
            self._runs[key] = result
        return self._runs[key]

    def member_run(self, sweep_file: Path, overrides: list):
        """Run one sweep member (its overrides are ``--set`` strings after the settings; cached)."""
        from ..usecases.run import simulate

        key = (str(sweep_file), tuple(overrides))
        if key not in self._runs:
            axes = [o for o in overrides if not o.startswith("numerics.")]
            self._runs[key] = checked(simulate(sweep_file, overrides=overrides), f"{sweep_file.name} member {axes}")
        return self._runs[key]


def checked(result, what: str, allow_failed: bool = False):
    """The result of a finished run; an interrupted run stops the paper (Ctrl-C, SIGTERM), a failed
    one raises PaperError (unless ``allow_failed``)."""
    if result.status == "interrupted":
        raise KeyboardInterrupt
    if not result.ok and not (allow_failed and result.status == "failed"):
        raise PaperError(f"{what}: the run {result.status}: {result.stop_reason}")
    return result


def _sweep_members(sweep_file: Path, sets: dict) -> list:
    """The members of a shipped sweep, planned by the sweep's own code: (parameters, overrides)."""
    from ..sweep.design import design_from_table, plan_members
    from ..usecases.scenarios import load

    sc = load(sweep_file)
    design = design_from_table(sc.sweep, sc.file)
    members, _ = plan_members(sweep_file, design, set_strings(sets))
    return [(m.parameters, m.overrides) for m in members]


def set_strings(values: dict) -> list:
    """``--set`` strings (``name=value``) of an overrides mapping, as the API writes them."""
    from ..usecases.common import override_list

    return override_list(values)
