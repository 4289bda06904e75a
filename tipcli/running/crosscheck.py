"""Two schemes as a cross-check: rerun a scenario with the other scheme at a coarse resolution
and compare the tip speed and the pole curvature at the same time.

The two schemes share nothing but the model (one is an explicit move and re-mesh on uniform
points, the other a Chebyshev collocation with an implicit error-controlled integrator), so
an error of either one shows as a disagreement. ``tipcli run --cross-check`` uses it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

from ..common.units import nondimensional_note, with_unit

DISAGREEMENT = 0.05  # relative difference in tip speed or pole curvature that makes a warning
MIN_SECONDS = 30.0   # wall-clock budget of the check run: at least this, or 3x the main run


@dataclass
class CrossCheck:
    """The other scheme's run and how far it is from the main one (relative differences)."""

    scheme: str
    points: int
    time: Optional[float] = None
    tip_speed: Optional[float] = None
    pole_curvature: Optional[float] = None
    tip_speed_difference: Optional[float] = None
    pole_curvature_difference: Optional[float] = None
    problem: Optional[str] = None  # why there is no comparison
    units: Any = None  # the scenario's tipcli.common.units.Units (for the note)

    @property
    def disagrees(self) -> bool:
        diffs = [d for d in (self.tip_speed_difference, self.pole_curvature_difference) if d is not None]
        return any(d > DISAGREEMENT for d in diffs)

    def note(self) -> str:
        """One line for summary.json notes and the terminal."""
        label = f"cross-check with scheme '{self.scheme}' at {self.points} points"
        if self.problem is not None:
            return f"{label}: not possible: {self.problem}"
        u = self.units
        text = (f"{label}, t = {with_unit(self.time, 'time', u)}: tip speed "
                f"{with_unit(self.tip_speed, 'speed', u, '.6g')} ({100 * self.tip_speed_difference:.2g}% apart), "
                f"pole curvature {with_unit(self.pole_curvature, 'curvature', u, '.6g')} "
                f"({100 * self.pole_curvature_difference:.2g}% apart){nondimensional_note(u)}")
        if self.disagrees:
            text += (f"; the schemes disagree by more than {100 * DISAGREEMENT:g}%: do not trust the answer "
                     f"before a finer run of both agrees")
        return text


def _relative(a: float, b: float) -> float:
    scale = max(abs(a), abs(b), 1e-300)
    return abs(a - b) / scale


def partner(scheme: str) -> tuple[str, int]:
    """The scheme that checks ``scheme`` and the points it runs at: (name, points), as the schemes
    declare them (``cross_check_with``, ``cross_check_points``). ValueError when it has none."""
    from ..extensions.schemes import SCHEMES

    other = SCHEMES[scheme].cross_check_with
    if other is None or other not in SCHEMES:
        raise ValueError(f"scheme '{scheme}' names no registered scheme to cross-check it with"
                         + (f" ('{other}' is not registered)" if other else ""))
    return other, SCHEMES[other].cross_check_points


def check_overrides(data: dict, scheme: str, other: str) -> None:
    """Take out of the scenario's [numerics] the options of ``scheme``'s resolution (its
    tolerance, step, safety: the check runs at its own) and the requested accuracy; the options
    that say which problem is solved stay (``Option.problem``), refused by ``other`` if it cannot
    solve it."""
    from ..extensions.schemes import SCHEMES

    numerics = data.get("numerics")
    if not isinstance(numerics, dict):
        return
    for key, opt in {**SCHEMES[other].numerics, **SCHEMES[scheme].numerics}.items():
        if not opt.problem:
            numerics.pop(key, None)
    numerics.pop("accuracy", None)


def cross_check(path, overrides: list[str], scheme: str, result, log: Callable[[str], None] = lambda m: None
                ) -> CrossCheck:
    """Run ``path`` (with ``overrides``) on the scheme that checks ``scheme`` (``partner``) to the
    time the main ``result`` reached, and compare. Never raises for a scenario the other scheme
    refuses."""
    try:
        other, points = partner(scheme)
    except ValueError as exc:
        return CrossCheck(scheme="none", points=0, problem=str(exc))
    check = CrossCheck(scheme=other, points=points)
    if result.final is None or result.status == "failed":
        check.problem = "the main run did not finish"
        return check
    t = float(result.state.time)
    built = _checking_run(path, overrides, scheme, other, points, t, float(result.wall_seconds), check)
    if built is None:
        return check
    from .loop import simulate

    check.units = built.scenario.units
    log(f"cross-check: running scheme '{other}' at {points} points to t = {with_unit(t, 'time', check.units)}")
    res = simulate(built)
    if res.status == "interrupted":  # the user's interrupt stops the command, not just the check
        raise KeyboardInterrupt
    if res.status != "completed" or res.final is None:
        check.problem = f"its run ended {res.status}: {res.stop_reason}"
        return check
    main_speed, main_pole = float(result.tip_speed), float(result.final.geom.kappa_s[0])
    check.time = float(res.state.time)
    check.tip_speed = float(res.tip_speed)
    check.pole_curvature = float(res.final.geom.kappa_s[0])
    check.tip_speed_difference = _relative(check.tip_speed, main_speed)
    check.pole_curvature_difference = _relative(check.pole_curvature, main_pole)
    return check


def _checking_run(path, overrides, scheme: str, other: str, points: int, t: float, main_seconds: float,
                  check: CrossCheck):
    """The built scenario of the check run (None, with ``check.problem`` set, when it is refused)."""
    from pathlib import Path

    from ..scenario import ScenarioError
    from ..scenario.build import build
    from ..scenario.load import apply_overrides, load_scenario_plugins, parse_scenario

    seconds = max(MIN_SECONDS, 3.0 * main_seconds)
    extra = [f'numerics.scheme="{other}"', f"numerics.points={points}", f"stop.t_end={t!r}",
             f"output.every={t!r}", "output.outlines=false", "stop.rules=[]", f"numerics.max_seconds={seconds!r}"]
    try:
        data = apply_overrides(_raw(Path(path)), overrides, path)
        check_overrides(data, scheme, other)
        data = apply_overrides(data, extra, path)
        load_scenario_plugins(data, Path(path))
        return build(parse_scenario(data, Path(path)))
    except ScenarioError as exc:
        check.problem = exc.message
        return None


def _raw(path):
    """The scenario file's TOML data (it has been read and checked once already)."""
    from ..scenario.load import read_scenario_data

    return read_scenario_data(path)
