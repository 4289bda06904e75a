"""Initial cell outlines: the growth zone sampled at uniform arc length plus the shank.

Every builder returns an ``Outline``: the growth zone p_0 (pole) .. p_N at uniform arc
length on [0, s_N] and the non-growing shank from the end of the growth zone to the base.
Lengths are in the scenario's length unit.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

_DENSE = 20001


@dataclass(frozen=True)
class Outline:
    """A cell outline split into the growth zone and the shank."""

    r: np.ndarray
    z: np.ndarray
    shank_r: np.ndarray
    shank_z: np.ndarray
    growth_length: float
    closed: bool = False


# The arc-length tables of the last few curves (``_arc_table``), by the curve's parameters.
_TABLES: dict = {}
_TABLES_KEPT = 4


def _arc_table(curve: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], t_end: float,
               key=None) -> tuple[np.ndarray, np.ndarray]:
    """(t, s): the parameter on a dense uniform grid of [0, t_end] and the arc length there.

    ``key`` names the curve by its parameters (None: not kept). A scenario's build samples one
    curve at several resolutions (the grid, the fine initial shape, the scheme's initial phi), and
    a fit builds the same curve again for every run that keeps its shape: the table, the dense
    part of the work, is made once for them (read-only, the same numbers)."""
    if key is not None:
        hit = _TABLES.get((key, float(t_end)))
        if hit is not None:
            return hit
    t = np.linspace(0.0, t_end, _DENSE)
    r, z = curve(t)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    # Refine the arc length with a second, finer pass (Richardson on the chord sum).
    t2 = np.linspace(0.0, t_end, 2 * _DENSE - 1)
    r2, z2 = curve(t2)
    s2 = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r2), np.diff(z2)))))[::2]
    s = (4.0 * s2 - s) / 3.0
    if key is not None:
        t.flags.writeable = False
        s.flags.writeable = False
        if len(_TABLES) >= _TABLES_KEPT:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[(key, float(t_end))] = (t, s)
    return t, s


def _sample(curve: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], t_end: float,
            growth_length: float, points: int, shank_spacing: float, key=None) -> Outline:
    """Sample a parametric curve t in [0, t_end] (pole at t = 0) by arc length (``key``: the
    curve's parameters, for ``_arc_table``)."""
    t, s = _arc_table(curve, t_end, key)
    total = s[-1]
    if growth_length > total * (1 + 1e-9):
        raise ValueError(f"growth zone arc length {growth_length:g} exceeds the outline length {total:g}")
    growth_length = min(growth_length, total)
    closed = abs(growth_length - total) <= 1e-9 * total and abs(curve(np.array([t_end]))[0][0]) < 1e-12
    s_grid = np.linspace(0.0, growth_length, points)
    t_grid = np.interp(s_grid, s, t)
    gr, gz = curve(t_grid)
    gr = np.asarray(gr, dtype=float).copy()
    gr[0] = 0.0
    if closed:
        gr[-1] = 0.0
    n_shank = max(int(np.ceil((total - growth_length) / shank_spacing)), 0)
    if n_shank > 0:
        s_shank = np.linspace(growth_length, total, n_shank + 1)[1:]
        sr, sz = curve(np.interp(s_shank, s, t))
    else:
        sr, sz = np.empty(0), np.empty(0)
    return Outline(r=gr, z=np.asarray(gz, dtype=float), shank_r=np.asarray(sr, dtype=float),
                   shank_z=np.asarray(sz, dtype=float), growth_length=float(growth_length), closed=bool(closed))


def hemisphere_tip(radius: float, growth_length: float, points: int, shank_length: float | None = None) -> Outline:
    """A hemispherical dome of ``radius`` on a cylinder of the same radius.

    The growth zone is the first ``growth_length`` of arc from the pole (it may reach onto the
    cylinder). The shank runs ``shank_length`` (default 2 radii) past the end of the dome.
    """
    quarter = 0.5 * np.pi * radius
    shank_length = 2.0 * radius if shank_length is None else shank_length
    cyl = max(growth_length - quarter, 0.0) + shank_length

    def curve(t):
        # t is arc length itself.
        t = np.asarray(t, dtype=float)
        on_dome = t <= quarter
        ang = np.minimum(t, quarter) / radius
        r = np.where(on_dome, radius * np.sin(ang), radius)
        z = np.where(on_dome, radius * np.cos(ang), -(t - quarter))
        return r, z

    return _sample(curve, quarter + cyl, growth_length, points, growth_length / (points - 1),
                   key=("hemisphere", float(radius)))


def ellipse_tip(growth_length: float, aspect: float, points: int, shank_length: float | None = None) -> Outline:
    """A half-ellipsoid dome on a cylinder; the quarter ellipse has arc length ``growth_length``.

    ``aspect`` is the axial over the radial semi-axis: > 1 prolate, < 1 oblate, 1 hemisphere.
    """
    if aspect <= 0:
        raise ValueError("ellipse aspect must be positive")
    tt = np.linspace(0.0, 0.5 * np.pi, _DENSE)
    unit = np.sum(np.hypot(np.diff(np.sin(tt)), np.diff(aspect * np.cos(tt))))
    a = growth_length / unit
    b = aspect * a
    shank_length = 2.0 * a if shank_length is None else shank_length
    half = 0.5 * np.pi

    def curve(t):
        t = np.asarray(t, dtype=float)
        on_dome = t <= half
        tc = np.minimum(t, half)
        r = np.where(on_dome, a * np.sin(tc), a)
        z = np.where(on_dome, b * np.cos(tc), -(t - half) * a)
        return r, z

    return _sample(curve, half + shank_length / a, growth_length, points, growth_length / (points - 1),
                   key=("ellipse", float(a), float(b)))


def sphere(radius: float, growth_length: float, points: int) -> Outline:
    """A whole sphere; the growth zone is an arc of ``growth_length`` from the pole.

    With growth_length = pi * radius the growth zone is the whole closed meridian.
    """
    def curve(t):
        t = np.asarray(t, dtype=float)
        return radius * np.sin(t), radius * np.cos(t)

    return _sample(curve, np.pi, growth_length, points, growth_length / (points - 1), key=("sphere", float(radius)))


def check_outline_points(r, z) -> None:
    """An outline the model describes: at least 4 points, pole first (r = 0), one flank (r >= 0),
    no repeated points, and z decreasing from the pole (the tip points to +z; the meridian
    does not fold back). Raises ValueError saying which point breaks which rule."""
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    if r.ndim != 1 or r.shape != z.shape or len(r) < 4:
        raise ValueError("an outline table needs at least 4 (r, z) points")
    scale = max(float(np.max(np.abs(r))), float(np.ptp(z)), 1e-300)
    if abs(r[0]) > 1e-9 * max(1.0, np.max(np.abs(r))):
        raise ValueError("an outline table must start at the pole (r = 0)")
    if np.any(r < -1e-9 * scale):
        i = int(np.argmin(r))
        raise ValueError(f"point {i + 1} has r = {r[i]:.4g}: an outline is one flank, r >= 0 (the axis is r = 0)")
    u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    if np.any(np.diff(u) <= 0):
        raise ValueError("an outline table has repeated points")
    rise = np.diff(z)
    if np.any(rise > 1e-9 * scale):
        i = int(np.argmax(rise > 1e-9 * scale))
        raise ValueError(f"z rises from point {i + 1} to point {i + 2} ({z[i]:.4g} to {z[i + 1]:.4g}): an outline "
                         f"runs from the pole (its largest z: the tip points to +z) with z decreasing")


def from_table(r, z, growth_length: float, points: int) -> Outline:
    """An outline from tabulated (r, z) points, pole first, resampled by a cubic spline."""
    from .interpolation import CubicSpline

    check_outline_points(r, z)
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    uu = np.concatenate((-u[:0:-1], u))
    spl_r = CubicSpline(uu, np.concatenate((-r[:0:-1], r)))
    spl_z = CubicSpline(uu, np.concatenate((z[:0:-1], z)))

    def curve(t):
        t = np.asarray(t, dtype=float)
        return spl_r(t), spl_z(t)

    return _sample(curve, u[-1], growth_length, points, growth_length / (points - 1))
