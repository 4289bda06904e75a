"""``tipcli steady`` and ``tipcli.steady``: the steady tip of a scenario, analytic (the
normal-growth shape of its flow coupling) or full (the whole model's translating tip)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ..core.steady import SteadyStateError, steady_extensibility, steady_shape, steady_yield_stress
from ..core.steady_full import FULL_TOLERANCE, refined_translating_tip
from ..common.errors import EXIT_NUMERICAL, CommandError, ScenarioError
from ..output.writer import write_steady
from ..common.plugin_failures import PluginFailure
from ..extensions.profiles import FractionOfMinEffective, SteadyExtensibility
from ..scenario.build import build
from ..scenario.load import Scenario
from .common import (Messages, given_overrides, Overrides, PathLike, claimed, interrupted, load_checked, load_plugins,
                     messages_or_quiet, override_list, quantity, shared_docs, write_into)


@dataclass
class SteadyResult:
    """A steady tip: the shape along the meridian and its tip speed.

    Made by ``steady``; every quantity is in the scenario's units. ``profile``: the shape's
    columns (and the extensibility) as arrays along the meridian.

    Parameters
    ----------
    mode : {"analytic", "full"}
        "analytic": the normal-growth shape of the flow coupling (Eq. 13) and the extensibility
        that makes it translate at ``tip_speed``; "full": the translating shape and tip speed of
        the whole model with the scenario's wall properties.
    scenario : Scenario
        The scenario solved.
    shape : object
        The steady shape (``s``, ``r``, ``z``, ``phi``, ``kappa_s``, ``kappa_theta``,
        ``flow_coupling`` along the meridian).
    extensibility : numpy.ndarray or None
        The extensibility along the meridian.
    tip_speed : float
        The tip speed (the scenario's unit of speed).
    yield_stress : float or numpy.ndarray
        The yield stress along the meridian (the scenario's unit of stress).
    extra : dict, optional
        What else the solve found (the full solve's points, iterations, error estimate).
    written : Path, optional
        The folder the result was written to.
    notes : list, optional
        What the command noted.
    warnings : list, optional
        What the command warned about.
    problems : list, optional
        Figures that could not be drawn.
    """

    mode: str
    scenario: Scenario
    shape: Any
    extensibility: Optional[np.ndarray]
    tip_speed: float
    yield_stress: Any
    extra: dict = field(default_factory=dict)
    written: Optional[Path] = None
    notes: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    problems: list = field(default_factory=list)  # figures that could not be drawn

    @property
    def profile(self) -> dict:
        """The shape's columns (and the extensibility) as arrays along the meridian."""
        sh = self.shape
        out = {k: np.asarray(getattr(sh, k)) for k in ("s", "r", "z", "phi", "kappa_s", "kappa_theta",
                                                       "flow_coupling")}
        if self.extensibility is not None:
            out["extensibility"] = np.asarray(self.extensibility)
        return out

    @shared_docs
    def write(self, out: PathLike, overwrite: bool = False, messages: Optional[Messages] = None) -> Path:
        """Write profile.csv, summary.json and shape.png into a folder.

        Parameters
        ----------
        out : str or Path
            The folder.
        {overwrite_kept}
        messages : Messages, optional
            Where the folder's notes go.

        {folder_written}

        Raises
        ------
        OutputError
            When the folder is refused.
        CommandError
            When writing fails (exit code 4).
        """
        with claimed(out, Path(out), "steady", overwrite) as folder:
            self.written = write_into(folder, self._fill, messages_or_quiet(messages))
            self.problems = list(folder.problems)
        return self.written

    def _fill(self, folder) -> None:
        write_steady(self.scenario, self.shape, self.extensibility, self.tip_speed, folder, extra=self.extra)


FULL_STEADY_MAX_DEFAULT_POINTS = 65  # a scenario of the paper scheme may have hundreds of points


@shared_docs
# long for its numpydoc docstring (51 lines); its code is 23 lines
def steady(scenario, overrides: Overrides = None, *, mode: str = "analytic", tip_speed=None, points: int = 2001,
           collocation: Optional[int] = None, tolerance: Optional[float] = None, out=None, overwrite: bool = False,
           plugins=(), messages: Optional[Messages] = None, **old) -> SteadyResult:
    """The steady tip of a scenario (``tipcli steady``).

    Parameters
    ----------
    {scenario}
    {overrides_or_set}
    mode : {"analytic", "full"}, optional
        The normal-growth shape of the flow coupling, or the whole model's translating tip (see
        SteadyResult).
    tip_speed : float or str, optional
        The analytic tip speed: a number in the scenario's unit of speed or (in physical units) a
        quantity such as "5 um/min" (default: the scenario's steady extensibility's, else 1).
    points : int, optional
        The points of the returned shape along the meridian.
    collocation : int, optional
        The points of the full solve (default: the scenario's numerics.points, so that it solves
        the steady state of the scenario's own spectral run, at most 65).
    tolerance : float, optional
        The full solve's relative tip-speed error (default 1e-5): estimated from a solve at
        2N - 1 points, refined until it is met, up to 129 points (``extra["error_estimate"]``
        says whether).
    out : str or Path, optional
        Also write profile.csv, summary.json and shape.png there (``"default"``:
        runs/<name>-steady/ or runs/<name>-steady-full/).
    overwrite : bool, optional
        Replace an earlier result in ``out``.
    {plugins}
    messages : Messages, optional
        Where notes and warnings go (default: kept on the result only).

    Returns
    -------
    SteadyResult
        The steady shape and its tip speed.

    Raises
    ------
    ScenarioError
        When the scenario has no steady state (or is invalid).
    CommandError
        For a tip speed that is not a positive, finite speed, or a plugin that fails.
    Interrupted
        For Ctrl-C.

    Examples
    --------
    >>> import tipcli
    >>> tip = tipcli.steady("fig9")
    >>> tip.tip_speed, tip.profile["kappa_s"][0]
    >>> full = tipcli.steady("fig9", mode="full")
    """
    messages = messages_or_quiet(messages)
    wanted = override_list(given_overrides(overrides, old, "steady"))
    if isinstance(scenario, Scenario) and not wanted and not plugins:
        sc = scenario
    else:
        load_plugins(plugins, messages)
        sc, _ = load_checked(scenario, wanted, messages, build=False)
    speed = quantity(tip_speed, "speed", sc.physical, "--tip-speed")
    if speed is not None and not (speed > 0 and speed < float("inf")):
        raise CommandError(f"--tip-speed {tip_speed}: must be a positive, finite speed")
    try:
        result = _solve(sc, mode, speed, points, collocation, tolerance)
    except PluginFailure as exc:
        raise CommandError(f"plugin error: {exc}", EXIT_NUMERICAL) from None
    except KeyboardInterrupt as exc:
        raise interrupted("computing the steady state", exc) from None
    result.notes, result.warnings = messages.notes, messages.warnings
    if out is not None:
        default = Path("runs") / (f"{sc.name}-steady-full" if mode == "full" else f"{sc.name}-steady")
        with claimed(None if out == "default" else out, default, "steady", overwrite) as folder:
            result.written = write_into(folder, result._fill, messages)
            result.problems = list(folder.problems)
    return result


def _solve(sc: Scenario, mode: str, tip_speed: Optional[float], points: int, collocation: Optional[int],
           tolerance: Optional[float]) -> SteadyResult:
    if mode == "full":
        default = min(max(sc.numerics.points, 5), FULL_STEADY_MAX_DEFAULT_POINTS)
        return _steady_full(sc, points, default if collocation is None else collocation, tolerance)
    if mode != "analytic":
        raise ScenarioError(sc.file, "mode", f"unknown steady mode {mode!r} (known: analytic, full)")
    return _steady_analytic(sc, tip_speed, points)


def _steady_analytic(sc: Scenario, tip_speed: Optional[float], points: int) -> SteadyResult:
    w = sc.wall
    if w.flow_coupling is None or not w.flow_coupling.time_constant:
        raise ScenarioError(sc.file, "wall.flow_coupling",
                            "the steady state needs a flow_coupling that does not change in time")
    built = build(sc)  # reads the table files and fixes the yield stress as a run would
    s_n = sc.growth_zone.arc_length
    ext = w.extensibility.profiles()[0]
    speed = tip_speed
    if speed is None:
        speed = (float(ext.tip_speed) if isinstance(ext, SteadyExtensibility) and not isinstance(ext.tip_speed, str)
                 else 1.0)
    try:
        shape = steady_shape(lambda s: w.flow_coupling(s / s_n, 0.0), s_n, points=points)
        turgor = float(sc.cell.turgor(np.zeros(1), 0.0)[0])
        ys: Any = 0.0
        yprof = w.yield_stress.profiles()[0] if w.yield_stress is not None else None
        if isinstance(yprof, FractionOfMinEffective) and yprof.on == "steady":
            ys = steady_yield_stress(shape, turgor, sc.cell.wall_thickness, yprof.fraction)
        elif built.model.yield_stress is not None:  # on the initial shape, or a profile of s
            ys = np.asarray(built.model.yield_stress(shape.s, 0.0, s_n), dtype=float)
        implied = steady_extensibility(shape, speed, turgor, sc.cell.wall_thickness, ys)
    except SteadyStateError as exc:
        raise ScenarioError(sc.file, "wall.flow_coupling", str(exc)) from None
    return SteadyResult(mode="analytic", scenario=sc, shape=shape, extensibility=implied, tip_speed=speed,
                        yield_stress=ys)


def _steady_full(sc: Scenario, points: int, collocation: int, tolerance: Optional[float] = None) -> SteadyResult:

    built = build(sc)
    w = sc.wall
    props = [("wall.extensibility", w.extensibility), ("wall.flow_coupling", w.flow_coupling),
             ("wall.yield_stress", w.yield_stress), ("cell.turgor", sc.cell.turgor)]
    props += [(f"wall.full.{k}", p) for k, p in zip("FGH", w.full or ())]
    for key, prop in props:
        if prop is not None and not prop.time_constant:
            raise ScenarioError(sc.file, key, "a steady translating tip needs wall properties and turgor that do "
                                              "not change in time (nor depend on the shape)")
    if built.state.closed:
        raise ScenarioError(sc.file, "growth_zone.arc_length", "a closed meridian has no translating steady state")
    try:
        tip, accuracy = refined_translating_tip(built.model, sc.growth_zone.arc_length, collocation,
                                                tolerance=FULL_TOLERANCE if tolerance is None else tolerance)
    except SteadyStateError as exc:
        raise ScenarioError(sc.file, "wall", str(exc)) from None
    s = np.linspace(0.0, sc.growth_zone.arc_length, points)
    model = built.model
    nu = None
    if model.hill is None and model.flow_coupling is not None:
        nu = np.asarray(model.flow_coupling.fn(s, 0.0, s[-1], None), dtype=float)
    shape = tip.on_grid(points, nu)
    ext = np.asarray(model.extensibility.fn(s, 0.0, s[-1], None), dtype=float)
    extra = {"mode": "full", "collocation_points": tip.points, "newton_iterations": tip.iterations,
             "solve_seconds": tip.wall_seconds, "error_estimate": accuracy.to_dict()}
    if built.reference is not None:
        ref = built.reference
        extra["error_vs_analytic"] = float(np.sqrt(np.mean((tip.curvature_at(ref.s) - ref.kappa_s) ** 2))
                                           / ref.kappa_s[0])
    ys = model.yield_stress(s, 0.0, s[-1]) if model.yield_stress is not None else 0.0
    return SteadyResult(mode="full", scenario=sc, shape=shape, extensibility=ext, tip_speed=tip.tip_speed,
                        yield_stress=ys, extra=extra)


