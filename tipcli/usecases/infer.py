"""``tipcli infer`` and ``tipcli.infer``: the flow coupling and extensibility a measured steady
outline implies, and the scenario that runs them."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Optional, Union

from ..analysis.infer import InferenceError, write_inference
from ..analysis.infer import infer as run_inference
from ..common.errors import CommandError
from ..common.names import check_name
from ..common.outlines import read_outline
from ..scenario.ranges import speed_warning, turgor_warning
from ..common.tables import TableError
from ..common.units import Units
from .common import Messages, PathLike, claimed, messages_or_quiet, quantity, write_into

Quantity = Union[str, float, None]


@dataclass
class _Inputs:
    """The numbers of an inference, in the units asked for."""

    speed: float
    turgor: float
    thickness: float
    growth_length: Optional[float]
    t_end: Optional[float]
    smoothing: Union[str, float]


# whole: a validator, one check per option, each with its own message
def _inputs(tip_speed: Quantity, turgor: Quantity, wall_thickness: Quantity, growth_length: Quantity,
            t_end: Quantity, smoothing, physical: bool, points: int, messages: Messages) -> _Inputs:
    """The options read as numbers (with their units) and checked."""
    speed = quantity(tip_speed, "speed", physical, "--tip-speed")
    p = quantity(turgor, "stress", physical, "--turgor")
    d = quantity(wall_thickness, "length", physical, "--wall-thickness")
    s_n = quantity(growth_length, "length", physical, "--growth-length")
    stop = quantity(t_end, "time", physical, "--t-end")
    p = p if p is not None else (0.3 if physical else 1.0)
    d = d if d is not None else (0.2 if physical else 0.5)
    if physical:
        for text in turgor_warning(p) + speed_warning(speed):
            messages.warning(text)
    if smoothing in ("auto", "gcv"):
        strength = smoothing
    else:
        strength = quantity(smoothing, "length", physical, "--smoothing")
        if not strength >= 0:
            raise CommandError(f"--smoothing {smoothing}: the smoothing length must be >= 0")
    if points < 9 or points > 2001:
        raise CommandError(f"--points {points}: must lie between 9 and 2001")
    if stop is not None and not (stop > 0 and math.isfinite(stop)):
        raise CommandError(f"--t-end {t_end}: must be a positive, finite time")
    if speed is not None and not (speed > 0 and math.isfinite(speed)):
        raise CommandError(f"--tip-speed {tip_speed}: must be a positive, finite speed")
    return _Inputs(speed, p, d, s_n, stop, strength)


# long for its numpydoc docstring (54 lines); its code is 24 lines
def infer(outline: PathLike, tip_speed, *, turgor: Quantity = None, wall_thickness: Quantity = None,
          growth_length: Quantity = None, yield_fraction: float = 0.5, smoothing="auto",
          units: str = "um-MPa-min", initial: str = "table", points: int = 41, table_points: int = 201,
          t_end: Quantity = None, name: Optional[str] = None, time: Quantity = None, out=None,
          overwrite: bool = False, messages: Optional[Messages] = None):
    """The flow coupling and extensibility a measured steady outline implies (``tipcli infer``).

    Quantities are numbers in ``units`` or (in um-MPa-min) text with a unit ("1.5 um/min").

    Parameters
    ----------
    outline : str or Path
        A CSV with columns r,z, pole first (or a run's outline.csv: ``time`` picks one).
    tip_speed : float or str
        The steady tip speed U (a speed).
    turgor : float or str, optional
        The turgor P (a stress; default 0.3 MPa, 1 nondimensional).
    wall_thickness : float or str, optional
        The wall thickness (a length; default 0.2 um, 0.5 nondimensional).
    growth_length : float or str, optional
        The growth zone's arc length s_N (a length; default: where the fitted outline comes
        within 0.25 deg of parallel to the axis).
    yield_fraction : float, optional
        The yield stress as a fraction of the smallest effective stress on the growth zone,
        0 <= F < 1.
    smoothing : {"auto", "gcv"} or float or str, optional
        The spline fit's smoothing length (a length), "gcv", or "auto" (GCV, then more
        smoothing until the curvature noise is at most 1% of 1/R).
    units : {"um-MPa-min", "nondimensional"}, optional
        The units of the outline, the quantities and the scenario written.
    initial : {"table", "hemisphere"}, optional
        The written scenario's initial shape: the smoothed outline or a hemisphere.
    points : int, optional
        numerics.points of the scenario written (9 to 2001).
    table_points : int, optional
        Rows of the profile tables.
    t_end : float or str, optional
        stop.t_end of the scenario written (a time).
    name : str, optional
        The scenario's name (default: <outline>-inferred).
    time : float or str, optional
        For an outline file with a t column, the time whose outline is read.
    out : str or Path, optional
        Also write the inferred scenario and its tables there ("default": runs/<name>/).
    overwrite : bool, optional
        Replace an earlier result in ``out``.
    messages : Messages, optional
        Where notes and warnings go.

    Returns
    -------
    tipcli.analysis.infer.Inference
        The inferred profiles; ``written``: its folder (or None); ``units``: the units of its
        numbers (a ``tipcli.common.units.Units``).

    Raises
    ------
    CommandError
        For an option refused, an outline that cannot be read, or an inference that fails.
    """
    messages = messages_or_quiet(messages)
    physical = units == "um-MPa-min"
    given = _inputs(tip_speed, turgor, wall_thickness, growth_length, t_end, smoothing, physical, points, messages)
    path = Path(outline)
    try:
        r, z = read_outline(path.parent, path.name, quantity(time, "time", physical, "--time"))
    except TableError as exc:
        raise CommandError(f"{path}: {exc}") from None
    try:
        result = run_inference(r, z, given.speed, given.turgor, given.thickness, growth_length=given.growth_length,
                               yield_fraction=yield_fraction, smoothing=given.smoothing, points=table_points)
    except InferenceError as exc:
        raise CommandError(f"{path}: {exc}") from None
    result = replace(result, units=Units(units))
    if out is None:
        return result
    scenario_name = name or f"{path.stem}-inferred"
    if check_name(scenario_name, "scenario name"):
        raise CommandError(f"--name: {check_name(scenario_name, 'scenario name')}")
    with claimed(None if out == "default" else out, Path("runs") / scenario_name, "infer", overwrite) as folder:
        written = write_into(folder, lambda f: write_inference(
            result, path, f, name=scenario_name, units=units, initial=initial, points=points, t_end=given.t_end),
            messages)
        problems = list(folder.problems)
    return replace(result, written=written, problems=problems)
