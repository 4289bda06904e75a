"""Meridian outlines from 2-D contours traced elsewhere (``tipcli outline --contour FILE``).

A contour is the cell's outline in image coordinates, both flanks: a table of x, y (pixels, or
a length unit named in the header) with, for a series, a frame or time column; or an
ImageJ/Fiji ROI file (``.roi``, or a ``.zip`` of them; read with the optional roifile package).
For every contour:

1. **Axis**: the contour's principal axes are candidates; the one about which the contour is
   most nearly its own mirror image (the mean squared distance of the mirrored points to the
   contour, each capped at 3 px, then 0.5 px: the flanks may be cut by the image border at different depths)
   is refined (angle and offset) to the best mirror line.
2. **Tip**: the free end. An open contour (the cell leaves the image) grows away from its two
   ends; a closed one at its narrower end; ``tip`` says it instead. The pole is where the axis
   crosses the contour at that end.
3. **Outline**: as from images: along rays from a centre one tip radius behind the pole for the
   tip, along lines across the axis for the shank, the two sides averaged (r the mean distance
   from the axis, z = 0 at the pole, negative down the flank) and their half difference kept
   as the asymmetry.

The frames then go to the same tables and overlays as measured images (``write_outlines``).
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from .micrographs import (FrameOutline, FrameRecord, FrameRefused, FrameSource, FrameTimes, MicrographError, Series,
                          Settings, _speed_notes, SettingRefused, add_frame, check_settings, given_tip_direction)

X_NAMES = ("x",)
Y_NAMES = ("y",)
FRAME_NAMES = ("frame", "slice", "position", "index", "n")
TIME_NAMES = ("t", "time")
ROI_INSTALL = "pip install \"tipcli[images]\""


# ----------------------------------------------------------------------------- reading


def _column(name: str) -> tuple[str, Optional[str]]:
    """A header cell as (name, unit): 'x [um]', 'x (um)', 'x_um', 'X/um' and 'x' (no unit)."""
    text = name.strip().strip('"').strip("'").strip()
    m = re.fullmatch(r"([A-Za-z]+)\s*(?:\[([^\]]*)\]|\(([^)]*)\)|[_/]\s*(\S+))?", text)
    if not m:
        return text.lower(), None
    unit = next((g for g in m.groups()[1:] if g), None)
    return m.group(1).lower(), (unit.strip().replace("µ", "u").replace("μ", "u") if unit else None)


def read_contour_table(path: Path) -> tuple[dict, dict]:
    """Columns (name: array) and units (name: unit or None) of a contour table. Lines starting
    with '#' are comments; commas, tabs or spaces separate the values. Without a header, two
    columns are x, y and three are frame, x, y."""
    lines = _table_lines(path)
    sep = "," if "," in lines[0][1] else ("\t" if "\t" in lines[0][1] else None)

    def cells(line):
        return [c.strip() for c in (line.split(sep) if sep else line.split())]

    first = cells(lines[0][1])
    names, units, headed = _header(path, first)
    body = lines[1:] if headed else lines
    rows = [_table_row(path, number_, cells(line), names) for number_, line in body]
    if not rows:
        raise MicrographError(f"{path}: the file holds no contour points")
    data = np.array(rows, dtype=float)
    return {n: data[:, i] for i, n in enumerate(names)}, units


def _header(path: Path, first: list) -> tuple[list, dict, bool]:
    """(column names, units, whether ``first`` is a header) from a table's first line: a line of
    numbers is data (two columns are x, y, three frame, x, y); else it names the columns, with
    units in brackets. MicrographError without an x or a y column."""
    if all(_number(c) is not None for c in first if c):
        names = {2: ["x", "y"], 3: ["frame", "x", "y"]}.get(len(first))
        if names is None:
            raise MicrographError(f"{path}: a table without a header has two columns (x, y) or three (frame, x, y), "
                                  f"not {len(first)}: name them in a first line, e.g. 'frame,x,y'")
        units, headed = {h: None for h in names}, False
    else:
        parsed = [_column(c) for c in first]
        names = [n for n, _ in parsed]
        units, headed = {n: u for n, u in parsed}, True
    for want in ("x", "y"):
        if want not in names:
            raise MicrographError(f"{path}: no '{want}' column (the header has: {', '.join(c for c in first if c)})")
    return names, units, headed


def _table_lines(path: Path) -> list:
    """(line number, text) of a text table's lines that are neither empty nor comments;
    MicrographError for a file that cannot be read, is binary or not UTF-8, or holds no line."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise MicrographError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if b"\0" in raw[:4096]:
        raise MicrographError(f"{path}: not a text table of x, y (a binary file; an ImageJ ROI file ends in .roi "
                              "or .zip)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise MicrographError(f"{path}: not a text table of x, y (not UTF-8 text)") from None
    lines = [(k + 1, line) for k, line in enumerate(text.splitlines())
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise MicrographError(f"{path}: the file holds no contour points")
    return lines


def _number(c: str) -> Optional[float]:
    try:
        return float(c)
    except ValueError:
        return None


def _table_row(path: Path, number_: int, values: list, names: list) -> list:
    """One line's values: x, y, frame and time as finite numbers, other columns (a row number, a
    label) NaN, not read; MicrographError for a line of another width or a value that is not."""
    if len(values) != len(names):
        raise MicrographError(f"{path} line {number_}: {len(values)} values where the header has {len(names)}")
    row = []
    for name, c in zip(names, values):
        if name in ("x", "y") + FRAME_NAMES + TIME_NAMES:
            v = _number(c)
            if v is None or not math.isfinite(v):
                raise MicrographError(f"{path} line {number_}: {name} = {c[:40]!r} is not a finite number")
            row.append(v)
        else:
            row.append(math.nan)  # another column (a row number, a label): not read
    return row


# whole: a reader of one format; no roifile, a damaged file, a short ROI, a frame twice: each its own message
def read_roi(path: Path) -> list[tuple[int, np.ndarray]]:
    """(frame, points in px) of each ROI of an ImageJ/Fiji ROI file or a .zip of them, in the order
    of their frames: the ROI's time (or stack) position, else its place in the file."""
    try:
        import roifile
    except ImportError:
        raise MicrographError(f"{path}: reading ImageJ ROI files needs roifile, which is not installed: "
                              f"{ROI_INSTALL} (or export the ROI's XY coordinates as a table)") from None
    try:
        rois = roifile.ImagejRoi.fromfile(path)
    except Exception as exc:  # a damaged or foreign file
        why = str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
        raise MicrographError(f"{path}: cannot be read as an ImageJ ROI file ({why})") from None
    rois = rois if isinstance(rois, list) else [rois]
    out = []
    for k, roi in enumerate(rois):
        pts = np.asarray(roi.coordinates(), dtype=float)
        if pts.ndim != 2 or len(pts) < 5:
            raise MicrographError(f"{path}: ROI {k + 1} ({getattr(roi, 'name', '') or 'unnamed'}) has no outline "
                                  "(a line or polygon of at least 5 points is needed)")
        frame = int(getattr(roi, "t_position", 0) or getattr(roi, "position", 0) or (k + 1))
        out.append((frame, pts))
    out.sort(key=lambda item: item[0])
    frames = [f for f, _ in out]
    twice = sorted({f for f in frames if frames.count(f) > 1})
    if twice:
        raise MicrographError(f"{path}: several ROIs at frame {twice[0]}: one outline per frame is read")
    return out


# ----------------------------------------------------------------------------- one contour


def _resample(pts: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` along a polyline."""
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))))
    q = np.arange(0.0, s[-1] + 1e-12, step)
    return np.column_stack((np.interp(q, s, pts[:, 0]), np.interp(q, s, pts[:, 1])))


def _mirror_misfit(probe: np.ndarray, tree, angle: float, offset: float, centre: np.ndarray,
                   cap: float = 3.0) -> float:
    """Mean squared distance (px^2) of the mirrored contour to the contour, each distance capped
    at MIRROR_CAP: the part of a longer flank that has no partner (the flanks cut by the image
    border at different depths) counts the same for every axis near the right one."""
    u = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-u[1], u[0]])
    p0 = centre + offset * n
    d = (probe - p0) @ n
    mirrored = probe - 2.0 * d[:, None] * n
    dist, _ = tree.query(mirrored)
    return float(np.mean(np.minimum(dist, cap) ** 2))


def _first_crossing(values: np.ndarray, level: float, start: int = 0) -> Optional[tuple[int, float]]:
    """(i, w): the first segment i >= start of a sampled curve where ``values`` crosses ``level``,
    at the fraction w of it; None when it never does."""
    v = values[start:] - level
    idx = np.flatnonzero((v[:-1] <= 0) & (v[1:] > 0) | (v[:-1] >= 0) & (v[1:] < 0))
    if not len(idx):
        return None
    i = int(idx[0])
    a, b = v[i], v[i + 1]
    return start + i, (0.0 if a == b else float(a / (a - b)))


def measure_contour(xy: np.ndarray, settings: Settings) -> FrameOutline:
    """The meridian of one 2-D contour (x, y in px, image coordinates: y down); FrameRefused
    with the reason otherwise. In stages: the mirror axis, the tip's end, the pole, the two
    flanks in the cell's frame, the tip radius, the cap along rays and the shank across the axis."""
    pts = _distinct_points(xy)
    closed, pts, dense, u, n, origin = _contour_axis(pts)
    u, n, rule = _orient_contour(u, n, origin, pts, dense, closed, settings)
    pole, i = _contour_pole(pts, origin, u, n)
    frame = _flank_frames(_flanks(pts, pole, i, closed, n), pole, u, n)
    r0 = _contour_tip_radius(frame, settings)
    dtheta = settings.spacing / r0
    thetas = np.arange(0.0, 0.5 * math.pi, dtheta)
    thetas = np.append(thetas, 0.5 * math.pi) if 0.5 * math.pi - thetas[-1] > 0.3 * dtheta else thetas
    depth_limit = math.inf if settings.depth is None else settings.depth / settings.pixel_size
    traced = {sign: _follow_cap(bb, dd, r0, thetas) for sign, (bb, dd) in frame.items()}
    depths, shank = _follow_shank(traced, r0, depth_limit, settings.spacing)
    return _contour_outline(xy, traced, depths, shank, len(thetas), r0, depth_limit, pole, u, n, rule)


def _distinct_points(xy: np.ndarray) -> np.ndarray:
    """The contour's points without repeats of the one before; FrameRefused under 5."""
    pts = np.asarray(xy, dtype=float)
    keep = np.concatenate(([True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9))
    pts = pts[keep]
    if len(pts) < 5:
        raise FrameRefused(f"the contour has {len(pts)} distinct points; at least 5 are needed")
    return pts


def _contour_axis(pts: np.ndarray) -> tuple:
    """(closed, the points (closed: the first again at the end), the contour every 0.05 px, u, n,
    a point on the axis): the contour's mirror axis, the principal axis about which the mirrored
    contour lies nearest the contour, refined twice (the second time near the right axis only)."""
    from scipy.optimize import minimize
    from scipy.spatial import cKDTree

    seg = np.hypot(*np.diff(pts, axis=0).T)
    closed = math.hypot(*(pts[-1] - pts[0])) <= 2.0 * max(float(np.median(seg)), 1.0)
    if closed:
        pts = np.vstack((pts, pts[:1]))
    dense = _resample(pts, 0.05)
    tree = cKDTree(dense)  # the contour, densely: a mirrored point's distance to it to 0.001 px
    probe = _resample(pts, 0.5)  # the points mirrored
    centre = dense.mean(axis=0)
    evals, evecs = np.linalg.eigh(np.cov((dense - centre).T))
    candidates = [math.atan2(evecs[1, i], evecs[0, i]) for i in (1, 0)]
    scores = [_mirror_misfit(probe, tree, a, 0.0, centre) for a in candidates]
    a0 = candidates[int(np.argmin(scores))]
    scale = math.sqrt(max(evals[-1], 1.0))
    res = minimize(lambda p: _mirror_misfit(probe, tree, a0 + p[0], p[1] * scale, centre), np.zeros(2),
                   method="Nelder-Mead", options={"xatol": 1e-5, "fatol": 1e-12,
                                                  "initial_simplex": [[0, 0], [0.08, 0], [0, 0.05]]})
    # then again with a tighter cap: near the right axis only the matched points count
    res = minimize(lambda p: _mirror_misfit(probe, tree, a0 + p[0], p[1] * scale, centre, cap=0.5), res.x,
                   method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-14,
                                                  "initial_simplex": [res.x, res.x + [0.005, 0], res.x + [0, 0.003]]})
    angle, offset = a0 + float(res.x[0]), float(res.x[1]) * scale
    u = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-u[1], u[0]])
    return closed, pts, dense, u, n, centre + offset * n


def _orient_contour(u, n, origin, pts, dense, closed: bool, settings: Settings) -> tuple:
    """(u, n, rule): the axis turned toward the tip: ``settings.tip`` when given; else away from
    an open contour's ends; else the narrower end of a closed one."""
    s_all = (dense - origin) @ u
    if settings.tip != "auto":
        return given_tip_direction(u, n, settings.tip)
    if not closed:
        ends = 0.5 * (pts[0] + pts[-1])
        if (ends - origin) @ u > 0.5 * (s_all.min() + s_all.max()):
            u, n = -u, -n
        return u, n, "away from the contour's open ends"
    b_all = (dense - origin) @ n
    band = 0.15 * float(np.ptp(s_all))
    hi = float(np.ptp(b_all[s_all > s_all.max() - band]))
    lo = float(np.ptp(b_all[s_all < s_all.min() + band]))
    if lo < hi:
        u, n = -u, -n
    return u, n, "the narrower end"


def _contour_pole(pts, origin, u, n) -> tuple:
    """(pole, i): where the axis crosses the contour farthest along u, on the segment i."""
    b = (pts - origin) @ n
    s = (pts - origin) @ u
    cross = np.flatnonzero(np.sign(b[:-1]) * np.sign(b[1:]) <= 0)
    if not len(cross):
        raise FrameRefused("the contour does not cross its mirror axis (is it one flank only?)")
    w = np.where(b[cross] != b[cross + 1], b[cross] / np.where(b[cross] != b[cross + 1], b[cross] - b[cross + 1], 1), 0)
    s_cross = s[cross] + w * (s[cross + 1] - s[cross])
    k = int(np.argmax(s_cross))
    i, wk = int(cross[k]), float(w[k])
    return pts[i] + wk * (pts[i + 1] - pts[i]), i


def _flanks(pts, pole, i: int, closed: bool, n) -> dict:
    """The two flanks from the pole (side +1 or -1 of the axis -> points, pole first): forward
    along the contour and backward; a closed contour's each half the loop."""
    if closed:
        loop = pts[:-1]
        m = len(loop)
        fwd = np.vstack((pole, loop[(np.arange(i + 1, i + 1 + m)) % m]))
        bwd = np.vstack((pole, loop[(np.arange(i, i - m, -1)) % m]))
        # each flank ends where it meets the other side: half the loop
        fwd, bwd = fwd[: m // 2 + 1], bwd[: m // 2 + 1]
    else:
        fwd = np.vstack((pole, pts[i + 1:]))
        bwd = np.vstack((pole, pts[i::-1]))
    flanks = {}
    for branch in (fwd, bwd):
        if len(branch) < 3:
            raise FrameRefused("one flank of the contour ends at the pole: the tip must be wholly traced")
        side = 1.0 if float(np.mean(((branch[1:6] - pole) @ n))) > 0 else -1.0
        flanks[side] = branch
    if len(flanks) < 2:
        raise FrameRefused("both flanks of the contour lie on one side of its axis")
    return flanks


def _flank_frames(flanks: dict, pole, u, n) -> dict:
    """Each flank in the cell's frame: sign -> (b from the axis, depth below the pole), px."""
    return {sign: (sign * ((br - pole) @ n), -((br - pole) @ u)) for sign, br in flanks.items()}


def _contour_tip_radius(frame: dict, settings: Settings) -> float:
    """The tip radius (px): the flanks' mean largest distance from the axis near the tip (within
    the traced length and four half widths), at most 0.9 of the length, at least 3 px;
    SettingRefused when ``settings.spacing`` is too coarse for it."""
    length = float(min(np.max(dd) for _, dd in frame.values()))
    half_width = 0.5 * sum(float(np.max(bb)) for bb, _ in frame.values())  # the flanks' mean
    near = min(length, 4.0 * half_width)
    r0 = 0.5 * sum(float(np.max(bb[dd <= near])) for bb, dd in frame.values())
    r0 = max(min(r0, 0.9 * length), 3.0)
    if settings.spacing > 0.5 * r0:
        raise SettingRefused(f"--spacing {settings.spacing:g} px is too coarse for a tip of radius {r0:.1f} px: give "
                             f"at most {0.5 * r0:.1f} (a tip needs at least three points)")
    return r0


def _follow_cap(bb, dd, r0: float, thetas) -> tuple:
    """One flank around the tip: where it crosses the rays at ``thetas`` from a centre one tip
    radius behind the pole; (cap b, cap depth, the flank's b and depth, the segment reached)."""
    phi = np.arctan2(bb, r0 - dd)  # angle from the axis seen from the rays' centre
    rho = np.hypot(bb, r0 - dd)
    cap_b, cap_d, start = [], [], 0
    for th in thetas:
        if th == 0.0:
            cap_b.append(0.0)
            cap_d.append(0.0)
            continue
        got = _first_crossing(phi, th, start)
        if got is None:
            raise FrameRefused(f"the contour could not be followed around the tip ({math.degrees(th):.0f} deg "
                               "from the axis)")
        j, f = got
        start = j
        rr = rho[j] + f * (rho[j + 1] - rho[j])
        cap_b.append(rr * math.sin(th))
        cap_d.append(r0 - rr * math.cos(th))
    return cap_b, cap_d, bb, dd, start


def _follow_shank(traced: dict, r0: float, depth_limit: float, spacing: float) -> tuple:
    """(depths, sign -> b per depth): both flanks where they cross lines across the axis every
    ``spacing`` px from one tip radius below the pole, until one flank ends or ``depth_limit``."""
    depths, shank = [], {1.0: [], -1.0: []}
    starts = {sign: traced[sign][4] for sign in traced}
    d = r0 + spacing
    while d <= depth_limit + spacing:
        row = {}
        for sign in (1.0, -1.0):
            _, _, bb, dd, _ = traced[sign]
            got = _first_crossing(dd, d, starts[sign])
            if got is None:
                break
            j, f = got
            row[sign] = (bb[j] + f * (bb[j + 1] - bb[j]), j)
        if len(row) < 2:
            break
        depths.append(d)
        for sign in (1.0, -1.0):
            shank[sign].append(row[sign][0])
            starts[sign] = row[sign][1]
        d += spacing
    return depths, shank


def _contour_outline(xy, traced: dict, depths: list, shank: dict, cap_points: int, r0: float, depth_limit: float,
                     pole, u, n, rule: str) -> FrameOutline:
    """The outline from the two followed flanks: r their mean distance from the axis, z = 0 at the
    pole, their half difference, cut at ``depth_limit``; FrameRefused with fewer than 3 points."""
    (b_r, d_r), (b_l, d_l) = ((np.concatenate((traced[sg][0], shank[sg])), np.concatenate((traced[sg][1], depths)))
                              for sg in (1.0, -1.0))
    cap = np.arange(len(b_r)) < cap_points
    r = 0.5 * (b_r + b_l)
    z = -0.5 * (d_r + d_l)
    r[0], z[0] = 0.0, 0.0
    radial = lambda bb, dd: np.hypot(bb, r0 - dd)  # noqa: E731 - distance from the rays' centre
    half = np.where(cap, 0.5 * (radial(b_r, d_r) - radial(b_l, d_l)), 0.5 * (b_r - b_l))
    half[0] = 0.0
    keep = -z <= depth_limit * (1 + 1e-12)
    if np.count_nonzero(keep) < 3:
        raise FrameRefused("the contour could be followed over fewer than 3 points")
    r, z, half, b_r, d_r, b_l, d_l = (x[keep] for x in (r, z, half, b_r, d_r, b_l, d_l))

    def to_image(bb, dd, sign):
        return pole[None, :] - dd[:, None] * u[None, :] + sign * bb[:, None] * n[None, :]

    return FrameOutline(r=r, z=z, half_difference=half, pole=pole, direction=u, right=to_image(b_r, d_r, 1.0),
                        left=to_image(b_l, d_l, -1.0), radius=float(np.max(r)), tip_rule=rule,
                        ridge_width=float("nan"), region_contour=np.asarray(xy, float), contrast="contour",
                        contrast_reason="read from a file")



# ----------------------------------------------------------------------------- the series


def measure_contours(path: Path, settings: Settings, *, interval: Optional[float] = None, start: float = 0.0,
                     units: str = "um-MPa-min", pixel_size_given: bool = True,
                     on_frame: Optional[Callable[[FrameRecord], None]] = None) -> Series:
    """Read a contour file and measure each of its contours (one per frame or time), as
    ``measure_series`` does for images. Raises MicrographError when the file cannot be read or
    its units or times are not given."""
    path = Path(path)
    if not path.is_file():
        raise MicrographError(f"{path}: no such file" + (" (--contour takes a file)" if path.is_dir() else ""))
    physical = units == "um-MPa-min"
    notes = []
    if path.suffix.lower() in (".roi", ".zip"):
        frames_read = read_roi(path)
        keys = np.array([f for f, _ in frames_read], dtype=float)
        contours = [p for _, p in frames_read]
        length_unit, times = None, None
    else:
        keys, contours, length_unit, times = _table_contours(path, physical)
    contours = _in_pixels(path, contours, length_unit, physical, settings, pixel_size_given, notes)
    check_settings(settings, start=start, interval=interval, units=units)
    series_times = FrameTimes(start, interval)
    t_of = _contour_times(path, keys, times is not None, series_times, notes)
    top = np.max([c.max(axis=0) for c in contours], axis=0)
    shape = (int(math.ceil(top[1])) + 8, int(math.ceil(top[0])) + 8)
    series = Series(frames=[], settings=settings, times=series_times, units=units, notes=notes)
    for index, (c, t) in enumerate(zip(contours, t_of)):
        rec = FrameRecord(index=index, source=FrameSource(path, index, len(contours), "contour"), t=t, shape=shape,
                          preview=None)
        add_frame(series, rec, lambda: measure_contour(c, settings), f"{path.name} contour {index + 1}", on_frame)
    _speed_notes(series)
    return series


def _table_contours(path: Path, physical: bool) -> tuple:
    """(keys, contours, length unit or None, times or None) of a contour table: one contour per
    time (a time column, in its unit), per frame (a frame column) or one in all, in the file's
    order; x and y in one unit."""
    cols, col_units = read_contour_table(path)
    ux, uy = col_units.get("x"), col_units.get("y")
    if ux != uy:
        raise MicrographError(f"{path}: x is in {ux or 'pixels'} and y in {uy or 'pixels'}: give both in one unit")
    tname = next((c for c in TIME_NAMES if c in cols), None)
    fname = next((c for c in FRAME_NAMES if c in cols), None)
    times = None
    if tname is not None:
        key = cols[tname] * _time_factor(path, tname, col_units.get(tname), physical)
        times = key
    elif fname is not None:
        key = cols[fname]
    else:
        key = np.zeros(len(cols["x"]))
    xy = np.column_stack((cols["x"], cols["y"]))
    order = list(dict.fromkeys(key.tolist()))  # in the file's order
    return np.array(order, dtype=float), [xy[key == k] for k in order], ux, times


def _time_factor(path: Path, tname: str, unit: Optional[str], physical: bool) -> float:
    """The time column's unit in minutes (1 for a plain time with nondimensional units)."""
    from ..common.units import UnitError, convert

    if physical and unit is None:
        raise MicrographError(f"{path}: the {tname} column has no unit: name it in the header, e.g. "
                              f"'{tname} [s]' or '{tname} [min]' (a plain time only with --units "
                              "nondimensional)")
    if unit is not None and not physical:
        raise MicrographError(f"{path}: the {tname} column is in {unit}, but the units are nondimensional")
    if unit is None:
        return 1.0
    try:
        return convert(f"1 {unit}", "time")
    except UnitError as exc:
        raise MicrographError(f"{path}: column {tname}: {exc}") from None


def _in_pixels(path: Path, contours: list, length_unit: Optional[str], physical: bool, settings: Settings,
               pixel_size_given: bool, notes: list) -> list:
    """The contours in px: those given in a length unit divided by the pixel size (without
    --pixel-size, the median point spacing is taken as the pixel and ``notes`` says so); those in
    pixels as they are, which needs --pixel-size."""
    from ..common.units import UnitError, convert

    if length_unit is None:
        if not pixel_size_given:
            raise MicrographError(f"--pixel-size: the x, y of {path.name} are in pixels (no unit in the header): give "
                                  "the length of one pixel, or the unit in the header, e.g. 'x [um]'")
        return contours
    if not physical:
        raise MicrographError(f"{path}: x and y are in {length_unit}, but the units are nondimensional: give them "
                              "in pixels with --pixel-size")
    try:
        per = convert(f"1 {length_unit}", "length")
    except UnitError as exc:
        raise MicrographError(f"{path}: columns x, y: {exc}") from None
    if not pixel_size_given:
        spacing = np.concatenate([np.hypot(*np.diff(c, axis=0).T) for c in contours if len(c) > 1])
        step = float(np.median(spacing[spacing > 0])) * per if np.any(spacing > 0) else per
        settings.pixel_size = float(f"{step:.4g}")
        notes.append(f"no --pixel-size: the contour's median point spacing ({settings.pixel_size:g} um) is taken "
                     "as the pixel (for --spacing and the overlays)")
    return [c * per / settings.pixel_size for c in contours]


def _contour_times(path: Path, keys, timed: bool, times: FrameTimes, notes: list) -> list:
    """Each contour's time: ``times.start`` plus its time column (``timed``), else the time of
    its frame's place (``times.interval``, needed for more than one contour); keys must increase."""
    if not timed:
        if len(keys) > 1 and times.interval is None:
            raise MicrographError(f"{path}: the file holds {len(keys)} contours: give the time between frames with "
                                  "--interval (or a time column, e.g. 't [s]')")
        if len(keys) > 1 and np.any(np.diff(keys) <= 0):
            raise MicrographError(f"{path}: the frames are not in increasing order")
        return [times.at(k - keys[0]) for k in keys]
    if times.interval is not None:
        notes.append("--interval is not used: the file gives each contour's time")
    if len(keys) > 1 and np.any(np.diff(keys) <= 0):
        raise MicrographError(f"{path}: the times are not in increasing order")
    return [float(f"{times.start + k:.12g}") for k in keys]
