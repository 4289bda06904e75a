"""Signed distances from observed outline points to a simulated outline (the fit's residuals)."""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..core.interpolation import CubicSpline


def outline_spline(r: np.ndarray, z: np.ndarray, mirror: bool = True):
    """A smooth curve through an outline (pole first), parametrised by chord length, mirrored
    at the pole so that it stays symmetric there. Returns (spline, u of the last point)."""
    seg = np.hypot(np.diff(r), np.diff(z))
    keep = np.concatenate(([True], seg > 1e-14 * max(1.0, float(np.max(np.abs(z))))))
    r, z = r[keep], z[keep]
    u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    m = min(4, len(r) - 1) if mirror else 0
    uu = np.concatenate((-u[m:0:-1], u))
    pts = np.column_stack((np.concatenate((-r[m:0:-1], r)), np.concatenate((z[m:0:-1], z))))
    return CubicSpline(uu, pts), float(u[-1]), u, r, z


def _spline_distances(r_sim, z_sim, px, pz, mirror: bool = True, extend: bool = True):
    """Signed distances to a cubic spline through (r_sim, z_sim) (``mirror``: it starts at the
    pole), and whether each point projects beyond the spline's far end (``extend``: then the
    distance is the normal distance to its end tangent)."""
    spline, u_end, u, rs, zs = outline_spline(np.asarray(r_sim, float), np.asarray(z_sim, float), mirror)
    d2 = (px[:, None] - rs[None, :]) ** 2 + (pz[:, None] - zs[None, :]) ** 2
    uk = u[np.argmin(d2, axis=1)]
    for _ in range(8):  # Newton on (C(u) - P) . C'(u) = 0
        c, c1, c2 = spline(uk), spline(uk, 1), spline(uk, 2)
        gx, gz = c[:, 0] - px, c[:, 1] - pz
        g = gx * c1[:, 0] + gz * c1[:, 1]
        h = c1[:, 0] ** 2 + c1[:, 1] ** 2 + gx * c2[:, 0] + gz * c2[:, 1]
        h = np.where(h > 1e-12, h, c1[:, 0] ** 2 + c1[:, 1] ** 2 + 1e-300)
        step = np.clip(g / h, -0.5 * u_end, 0.5 * u_end)
        uk = np.clip(uk - step, 0.0, u_end)
        if np.max(np.abs(step)) < 1e-13 * max(u_end, 1.0):
            break
    c, c1 = spline(uk), spline(uk, 1)
    dx, dz = px - c[:, 0], pz - c[:, 1]
    norm = np.hypot(c1[:, 0], c1[:, 1])
    nx, nz = -c1[:, 1] / norm, c1[:, 0] / norm  # outward normal of an outline that runs from the pole
    normal = dx * nx + dz * nz
    dist = np.where(normal >= 0.0, 1.0, -1.0) * np.hypot(dx, dz)
    beyond = (uk >= u_end) & ((dx * c1[:, 0] + dz * c1[:, 1]) > 0.0)
    return (np.where(beyond, normal, dist) if extend else dist), beyond


def _polyline_distances(qx, qz, px, pz) -> np.ndarray:
    """Signed distances to the polyline q (positive on the outward side of a meridian that runs
    away from the pole); beyond its last point, the normal distance to its last segment's line."""
    ax, az = qx[:-1], qz[:-1]
    dx, dz = np.diff(qx), np.diff(qz)
    len2 = np.maximum(dx * dx + dz * dz, 1e-300)
    tt = ((px[:, None] - ax) * dx + (pz[:, None] - az) * dz) / len2
    last = np.zeros_like(tt, dtype=bool)
    last[:, -1] = True
    tc = np.where(last, np.maximum(tt, 0.0), np.clip(tt, 0.0, 1.0))  # the last segment goes on as a line
    ex, ez = px[:, None] - (ax + tc * dx), pz[:, None] - (az + tc * dz)
    dist = np.hypot(ex, ez)
    j = np.argmin(dist, axis=1)
    i = np.arange(len(px))
    seg = np.sqrt(len2[j])
    normal = (-dz[j] * ex[i, j] + dx[j] * ez[i, j]) / seg
    return np.where(normal >= 0.0, 1.0, -1.0) * dist[i, j]


def signed_distances(r_sim, z_sim, r_obs, z_obs, growth_points: Optional[int] = None) -> np.ndarray:
    """Signed distance from each observed point to the simulated outline (positive outside the
    cell, length units).

    The growth zone (the first ``growth_points`` points; default: all) is a cubic spline
    through its points, mirrored at the pole; a point is projected onto it by Newton's method.
    The shank beyond it (the points the zone's end left behind, laid one by one as the tip
    grows) is a second spline from the zone's end, without the laid point nearest to the end
    when it lies within half a shank spacing of it (a near-double point would make the spline
    wiggle), continued beyond its last point along its end tangent. Each point takes the
    nearer of the two curves.
    """
    r_sim, z_sim = np.asarray(r_sim, float), np.asarray(z_sim, float)
    px, pz = np.asarray(r_obs, float), np.asarray(z_obs, float)
    n = len(r_sim) if growth_points is None else int(growth_points)
    if n >= len(r_sim) - 1:
        return _spline_distances(r_sim, z_sim, px, pz)[0]
    d_zone, _ = _spline_distances(r_sim[:n], z_sim[:n], px, pz, extend=False)
    sr, sz = r_sim[n - 1:], z_sim[n - 1:]
    seg = np.hypot(np.diff(sr), np.diff(sz))
    if len(sr) > 3 and seg[0] < 0.5 * float(np.median(seg[1:])):
        sr, sz = np.delete(sr, 1), np.delete(sz, 1)
    if len(sr) >= 3:
        d_shank, _ = _spline_distances(sr, sz, px, pz, mirror=False)
    else:
        d_shank = _polyline_distances(sr, sz, px, pz)
    return np.where(np.abs(d_shank) < np.abs(d_zone), d_shank, d_zone)

