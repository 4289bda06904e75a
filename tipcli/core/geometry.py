"""Meridian geometry: arc length, tangent angle and the two principal curvatures.

A meridian is a sequence of points (r_i, z_i), i = 0..N, from the pole (r_0 = 0) to the
end of the growth zone. Lengths are in the scenario's length unit (um by default),
curvatures in 1/length, angles in radians.

The meridional curvature is the paper's three-point circle: kappa_i = 2 sin(theta_i) / d_i
with d_i = |p_{i+1} - p_{i-1}|. At the pole the missing neighbour is the mirror image of
p_1 across the axis. At the end point the curvature is extrapolated linearly from its two
neighbours, unless the meridian closes on the axis there (a whole sphere), in which case
the end is a second pole and is mirrored like the first.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .interpolation import CubicSpline


@dataclass(frozen=True)
class Geometry:
    """Geometric quantities at every point of a meridian.

    s: arc length from the pole; phi: angle of the outward normal to the axis (rad);
    kappa_s: meridional curvature; kappa_theta: circumferential curvature (1/length).
    """

    r: np.ndarray
    z: np.ndarray
    s: np.ndarray
    phi: np.ndarray
    kappa_s: np.ndarray
    kappa_theta: np.ndarray
    closed: bool = False

    @property
    def tangent(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangent (t_r, t_z) pointing away from the pole."""
        return np.cos(self.phi), -np.sin(self.phi)

    @property
    def normal(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit outward normal (n_r, n_z)."""
        return np.sin(self.phi), np.cos(self.phi)


@dataclass(frozen=True)
class MeridianProfile:
    """A meridian sampled on a grid of arc length s from the pole (length unit): r, z (length),
    phi (rad) and the two principal curvatures kappa_s, kappa_theta (1/length); the columns a
    steady tip and an inferred one share."""

    s: np.ndarray
    r: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    kappa_s: np.ndarray
    kappa_theta: np.ndarray


def arc_length(r: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Cumulative chord length from the first point (length unit)."""
    seg = np.hypot(np.diff(r), np.diff(z))
    return np.concatenate(([0.0], np.cumsum(seg)))


def _padded(r: np.ndarray, z: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Points with a mirror ghost before the pole (and after a closing second pole)."""
    r_pad = np.concatenate(([-r[1]], r))
    z_pad = np.concatenate(([z[1]], z))
    if closed:
        r_pad = np.concatenate((r_pad, [-r[-2]]))
        z_pad = np.concatenate((z_pad, [z[-2]]))
    return r_pad, z_pad


def three_point_curvature(r: np.ndarray, z: np.ndarray, closed: bool = False) -> np.ndarray:
    """Meridional curvature kappa_s by the circle through three successive points (1/length).

    Positive where the surface is convex outwards (a dome). The pole uses the mirror of p_1;
    the end point is extrapolated from its neighbours, or mirrored when ``closed``.
    """
    r_pad, z_pad = _padded(r, z, closed)
    ar, az = r_pad[1:-1] - r_pad[:-2], z_pad[1:-1] - z_pad[:-2]
    br, bz = r_pad[2:] - r_pad[1:-1], z_pad[2:] - z_pad[1:-1]
    cr, cz = r_pad[2:] - r_pad[:-2], z_pad[2:] - z_pad[:-2]
    cross = ar * bz - az * br
    denom = np.hypot(ar, az) * np.hypot(br, bz) * np.hypot(cr, cz)
    # 2 sin(theta)/d = 2 |a x b| / (|a| |b| |c|); the sign makes a dome positive.
    kappa = -2.0 * cross / denom
    if closed:
        return kappa
    n = len(r)
    if n >= 3:
        end = 2.0 * kappa[-1] - kappa[-2]
    else:
        end = kappa[-1]
    return np.concatenate((kappa, [end]))


def tangent_angle(r: np.ndarray, z: np.ndarray, kappa_s: np.ndarray, closed: bool = False) -> np.ndarray:
    """Normal angle phi at every point (rad): 0 at the pole, pi/2 on a cylinder.

    Interior points take the direction of the chord p_{i+1} - p_{i-1}; the open end point
    takes its last chord turned by half the angle that chord subtends on a circle of the
    end point's curvature (exact on a circle, second order in general).
    """
    n = len(r)
    phi = np.empty(n)
    phi[0] = 0.0
    dr = r[2:] - r[:-2]
    dz = z[2:] - z[:-2]
    phi[1:-1] = np.arctan2(-dz, dr)
    if closed:
        phi[-1] = np.pi
    else:
        seg = np.hypot(r[-1] - r[-2], z[-1] - z[-2])
        phi[-1] = np.arctan2(-(z[-1] - z[-2]), r[-1] - r[-2]) + np.arcsin(np.clip(0.5 * kappa_s[-1] * seg, -1.0, 1.0))
    # Keep phi continuous (no 2 pi jumps) along the meridian.
    return np.unwrap(phi)


def circumferential_curvature(r: np.ndarray, phi: np.ndarray, kappa_s: np.ndarray, closed: bool = False) -> np.ndarray:
    """kappa_theta = sin(phi)/r, with its exact pole limit kappa_theta(0) = kappa_s(0)."""
    kt = np.empty_like(r)
    kt[1:] = np.sin(phi[1:]) / np.where(r[1:] == 0.0, np.nan, r[1:])
    kt[0] = kappa_s[0]
    if closed:
        kt[-1] = kappa_s[-1]
    return kt


def geometry(r: np.ndarray, z: np.ndarray, closed: bool = False) -> Geometry:
    """All geometric quantities of the meridian (r, z), pole first."""
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    if r.ndim != 1 or r.shape != z.shape or len(r) < 3:
        raise ValueError("a meridian needs matching 1-D r and z arrays of at least 3 points")
    s = arc_length(r, z)
    kappa_s = three_point_curvature(r, z, closed)
    phi = tangent_angle(r, z, kappa_s, closed)
    kappa_theta = circumferential_curvature(r, phi, kappa_s, closed)
    return Geometry(r=r, z=z, s=s, phi=phi, kappa_s=kappa_s, kappa_theta=kappa_theta, closed=closed)


def even_spline(u: np.ndarray, values: np.ndarray):
    """A cubic spline of ``values`` against u (0 at the pole, increasing), mirrored at the pole as
    a function even in u (a curvature, a wall property), so that it has no free end condition
    there. Returns the ``interpolation.CubicSpline``."""
    return CubicSpline(np.concatenate((-u[:0:-1], u)), np.concatenate((values[:0:-1], values)))


def mirrored_spline(u: np.ndarray, r: np.ndarray, z: np.ndarray, closed: bool = False,
                    banded: bool = False):
    """A cubic spline of (r, z) against the parameter u (0 at the pole, increasing), mirrored at
    the pole (r odd, z even there) and, for a closed meridian, at the second pole as well, so
    that it has the outline's symmetry instead of free end conditions. Returns the
    ``interpolation.CubicSpline`` of the columns (r, z)."""
    end = float(u[-1])
    uu = np.concatenate((-u[:0:-1], u))
    rr = np.concatenate((-r[:0:-1], r))
    zz = np.concatenate((z[:0:-1], z))
    if closed:
        uu = np.concatenate((uu, 2.0 * end - u[-2::-1]))
        rr = np.concatenate((rr, -r[-2::-1]))
        zz = np.concatenate((zz, z[-2::-1]))
    return CubicSpline(uu, np.column_stack((rr, zz)), banded=banded)


def spline_geometry(r: np.ndarray, z: np.ndarray, s_out: np.ndarray, closed: bool = False) -> Geometry:
    """The geometry of the meridian through (r, z) (pole first, finely and uniformly sampled) at
    the arc lengths ``s_out``, from the derivatives of its mirrored cubic spline: phi and kappa_s to
    the spline's accuracy (fourth and second order in the input spacing), not by three points.

    This is how quantities that define the problem (a yield stress set from the initial shape,
    the initial shape a profile reads) are computed, so that they do not depend on a scheme's grid.
    """
    return geometry_on_spline(outline_spline(r, z, closed), s_out, closed)


def outline_spline(r: np.ndarray, z: np.ndarray, closed: bool = False):
    """``mirrored_spline`` of the meridian through (r, z) against its arc length."""
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    return mirrored_spline(arc_length(r, z), r, z, closed)


def geometry_on_spline(spline, s_out: np.ndarray, closed: bool = False) -> Geometry:
    """``spline_geometry`` from an ``outline_spline`` already made (one spline, many grids)."""
    s_out = np.asarray(s_out, dtype=float)
    pos, d1, d2 = spline(s_out), spline(s_out, 1), spline(s_out, 2)
    speed = np.hypot(d1[:, 0], d1[:, 1])
    phi = np.unwrap(np.arctan2(-d1[:, 1], d1[:, 0]))
    phi[0] = 0.0
    kappa_s = -(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
    rr = pos[:, 0].copy()
    rr[0] = 0.0
    if closed:
        phi[-1] = np.pi
        rr[-1] = 0.0
    kappa_theta = circumferential_curvature(rr, phi, kappa_s, closed)
    return Geometry(r=rr, z=pos[:, 1].copy(), s=s_out, phi=phi, kappa_s=kappa_s, kappa_theta=kappa_theta,
                    closed=closed)


def smallest(values: np.ndarray, s: np.ndarray) -> float:
    """The minimum of a smooth function sampled at uniform s, refined by the parabola through the
    smallest sample and its neighbours (exact for a quadratic; the end samples are taken as they are)."""
    values = np.asarray(values, dtype=float)
    i = int(np.argmin(values))
    if i == 0 or i == len(values) - 1:
        return float(values[i])
    a, b, c = values[i - 1], values[i], values[i + 1]
    curv = a - 2.0 * b + c
    if curv <= 0.0:
        return float(b)
    return float(b - (c - a) ** 2 / (8.0 * curv))
