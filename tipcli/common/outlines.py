"""Reference outlines and the distance between a simulated and a measured outline.

A reference outline is a CSV file with columns ``r,z`` in the scenario's length unit, pole
first (r = 0), running down one flank. It is compared with the final outline of a run after
aligning the poles: the reference is shifted along the axis so that its pole lies on the
simulated pole (r is not touched; both are axisymmetric).

The shape distance is the largest distance from a point of the final growth zone to the
reference curve (the polyline through the reference points): for smooth outlines this is the
largest normal distance between them, in length units. Growth-zone points whose nearest
reference point is the reference's far end lie beyond what the reference covers and are left
out (their number is reported).
"""
from __future__ import annotations

import csv

from pathlib import Path
from typing import Optional

import numpy as np

from .tables import TableError, column_name, read_table

DEFINITION = ("largest distance from a point of the final growth zone to the reference outline "
              "(polyline), after shifting the reference along the axis so the poles coincide; "
              "length units; points beyond the end of the reference are left out")


def _header(path: Path) -> list[str]:
    """The column names of a CSV file (its first line that is not a comment), or []."""
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            for line in fh:
                if line.strip() and not line.lstrip().startswith("#"):
                    return [column_name(h) for h in next(csv.reader([line]))]
    except (OSError, UnicodeDecodeError):
        pass
    return []


def read_outline(base_dir, name: str, time: Optional[float] = None) -> tuple[np.ndarray, np.ndarray]:
    """Read and check an outline CSV (columns r,z; pole first; no repeated points).

    A file with a ``t`` column (the ``outline.csv`` of a run) holds outlines at several times:
    ``time`` picks the one nearest to it; without ``time`` such a file must hold one time.
    Raises TableError with a message that names the problem.
    """
    if "t" in _header(Path(base_dir) / name):
        t, r, z = read_table(base_dir, name, ("t", "r", "z"), sorted_by=False)
        times = np.unique(t)
        if time is None and len(times) > 1:
            raise TableError(f"outline file '{name}' holds outlines at {len(times)} times (t = {times[0]:g} to "
                             f"{times[-1]:g}), as a run's outline.csv does: pick one with --time T")
        chosen = times[np.argmin(np.abs(times - time))] if time is not None else times[0]
        keep = t == chosen
        r, z = r[keep], z[keep]
    else:
        if time is not None:
            raise TableError(f"outline file '{name}' has no t column: --time does not apply")
        r, z = read_table(base_dir, name, ("r", "z"), sorted_by=False)
    if len(r) < 3:
        raise TableError(f"outline file '{name}' needs at least 3 points")
    scale = max(1.0, float(np.max(np.abs(r))), float(np.ptp(z)))
    if abs(r[0]) > 1e-9 * scale:
        raise TableError(f"outline file '{name}' must start at the pole: its first row needs r = 0")
    if np.any(r < -1e-9 * scale):
        raise TableError(f"outline file '{name}' has negative r: give one flank, r >= 0")
    seg = np.hypot(np.diff(r), np.diff(z))
    if np.any(seg <= 0):
        raise TableError(f"outline file '{name}' has repeated points")
    r = r.copy()
    r[0] = 0.0
    return r, z


def scenario_reference(sc) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """The reference outline a scenario names in ``[output] reference_outline``, or None."""
    name = getattr(getattr(sc, "output", None), "reference_outline", None)
    if not name:
        return None
    return read_outline(Path(sc.file).parent, name)


def align_at_pole(ref_r, ref_z, pole_z: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference shifted along the axis so that its pole is at ``pole_z``."""
    ref_r = np.asarray(ref_r, dtype=float)
    ref_z = np.asarray(ref_z, dtype=float)
    return ref_r, ref_z + (pole_z - ref_z[0])


def _nearest_on_polyline(px, py, qx, qy):
    """Distance from each point (px, py) to the polyline q, and whether the nearest point is
    the polyline's last vertex (the point lies beyond the polyline's end)."""
    ax, ay = qx[:-1], qy[:-1]
    dx, dy = np.diff(qx), np.diff(qy)
    len2 = dx * dx + dy * dy
    best = np.full(len(px), np.inf)
    beyond = np.zeros(len(px), dtype=bool)
    chunk = max(1, 2_000_000 // max(len(ax), 1))
    for start in range(0, len(px), chunk):
        x = px[start:start + chunk, None]
        y = py[start:start + chunk, None]
        t = np.clip(((x - ax) * dx + (y - ay) * dy) / len2, 0.0, 1.0)
        d = np.hypot(ax + t * dx - x, ay + t * dy - y)
        j = np.argmin(d, axis=1)
        best[start:start + chunk] = d[np.arange(len(j)), j]
        beyond[start:start + chunk] = (j == len(ax) - 1) & (t[np.arange(len(j)), j] >= 1.0)
    return best, beyond


def shape_distance(r, z, ref_r, ref_z, s=None) -> dict:
    """Compare the growth zone (r, z) (pole first) with a reference outline.

    Returns {"distance": max, "rms_distance", "at_s": arc length of the farthest point,
    "compared_points", "beyond_reference", "pole_shift": how far the reference was moved
    along the axis}. Distances are None when no point could be compared.
    """
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    if s is None:
        s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    qr, qz = align_at_pole(ref_r, ref_z, float(z[0]))
    d, beyond = _nearest_on_polyline(r, z, qr, qz)
    keep = ~beyond
    out = {"pole_shift": float(qz[0] - np.asarray(ref_z, dtype=float)[0]), "compared_points": int(keep.sum()),
           "beyond_reference": int(beyond.sum())}
    if not keep.any():
        out.update(distance=None, rms_distance=None, at_s=None)
        return out
    i = int(np.argmax(np.where(keep, d, -np.inf)))
    out.update(distance=float(d[i]), rms_distance=float(np.sqrt(np.mean(d[keep] ** 2))), at_s=float(s[i]))
    return out


def run_reference_summary(built, result) -> Optional[dict]:
    """summary.json's ``reference_outline`` entry for a run, or None without a reference."""
    sc = built.scenario
    try:
        ref = scenario_reference(sc)
    except TableError:
        return None
    if ref is None:
        return None
    st = result.state
    info = shape_distance(st.r, st.z, ref[0], ref[1], s=st.s)
    return {"file": sc.output.reference_outline, "time": float(st.time), "definition": DEFINITION,
            "units": sc.unit("length"), **info}
