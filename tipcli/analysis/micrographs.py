"""Meridian outlines of a growing cell from a time series of micrographs (``tipcli outline``).

A frame shows the wall as a line brighter or darker than the background (``bright-wall``,
``dark-wall``: a stained wall, bright field), or the cell filled, brighter or darker than it
(``bright-cell``, ``dark-cell``: a cytoplasmic marker; a membrane marker draws a line). ``Settings.contrast`` says
which; ``auto`` decides from the image (``detect_contrast``). A dark kind is measured on the
image inverted. A filled cell is segmented by ``_segment_cell`` (its region, holes filled) and
its boundary is the steepest descent of the image across the region's edge; the steps below
are those of a wall, and 2 to 4 are shared. For every frame:

1. **Segment**: the image smoothed by 2 px less its smooth background (smoothed by 16 px, which
   takes an uneven illumination away), Otsu's threshold, small specks dropped; the bright
   objects are grouped (gaps under 4 px join) and the largest is the cell. No object that
   stands out of the noise: "no cell found"; a second object at least a quarter as large:
   "two cells". Where the wall leaves the image (the shank), its open end is closed along the
   image border (the shorter closure) and the holes are filled: the cell's region.
2. **Axis**: the principal axes of the region are candidates; the one about which the image
   (less its smooth background) is most mirror-symmetric is refined (angle and offset) to the
   best mirror line.
3. **Tip**: the end of the region away from where it leaves the image; a cell wholly in view
   grows at its narrower end; ``tip`` (up, down, left, right) says it instead. A cell whose
   wall reaches the border near its tip is refused.
4. **Outline**: the wall's centre line is the ridge of the smoothed (1 px) intensity, found to
   a fraction of a pixel (a parabola through the samples around the maximum): along rays from a
   centre one tip radius behind the pole for the tip, along lines across the axis for the
   shank. Each ridge point is moved outward by s^2 k / 2 (k the curvature of the traced wall
   in the image, s the width of the ridge), the shift of a blurred curved line's ridge toward
   its centre of curvature. The two sides are averaged: r is the mean distance from the axis,
   z = 0 at the pole and negative down the flank. Their half difference is the asymmetry. A
   lobe beside a wall (a bright-field halo) is measured on the mean profile across the wall and
   its pull on the ridge taken off (``_lobe_bias``).

Times are ``start + k * interval`` for the k-th frame of the series (refused frames keep
their place). The tip speed between two measured frames is the pole's advance along the mean
axis over the time between them, at the midpoint. Lengths and times are in the units given
(um and min, or nondimensional). scikit-image and tifffile are imported on first use.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator, Optional, Sequence

import numpy as np

INSTALL = 'pip install "tipcli[images]"'
IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp")
TIP_DIRECTIONS = ("auto", "up", "down", "left", "right")
SEGMENT_SMOOTHING = 2.0     # px, Gaussian smoothing before the threshold
BACKGROUND_SCALE = 16.0     # px: the background (and uneven illumination) is the image smoothed this much
RIDGE_SMOOTHING = 1.0       # px, Gaussian smoothing of the image whose ridge is the wall
MIN_CONTRAST = 4.0          # wall over background, in units of the smoothed noise
SECOND_OBJECT = 0.25        # a second object this large (relative to the cell) is a second cell
ASYMMETRY_WARNING = 0.05    # largest half difference of the two sides, relative to the radius
BORDER_MARGIN = 2.0         # px: ridge samples this close to the border are not trusted
PREVIEW = 512               # px: the longer side of the image an overlay shows, at most
CURVATURE_SMOOTHING = 1.0   # points: Gaussian smoothing of the tangent angle before its curvature
# pixel sizes accepted (length units): 0.1 nm to 100 um; nondimensional, a millionth of a radius to one radius
PIXEL_SIZES = {"um-MPa-min": (1e-4, 100.0), "nondimensional": (1e-6, 1.0)}


class ImagesMissing(RuntimeError):
    """scikit-image or tifffile is not installed."""


class MicrographError(ValueError):
    """The series cannot be read (a file that is not an image, a bad setting): the message names it."""


class FrameRefused(ValueError):
    """One frame cannot be measured; the message says why."""


def require_images():
    """Import scikit-image and tifffile, or raise ImagesMissing saying how to install them."""
    missing = []
    modules = {}
    for name in ("skimage", "tifffile"):
        try:
            modules[name] = __import__(name)
        except ImportError:
            missing.append("scikit-image" if name == "skimage" else name)
    if missing:
        verb = "is" if len(missing) == 1 else "are"
        raise ImagesMissing(f"reading micrographs needs {' and '.join(missing)}, which {verb} not installed: "
                            f"{INSTALL}")
    return modules


# ----------------------------------------------------------------------------- reading


@dataclass
class Frame:
    """One image of the series: ``file``, ``page`` (its index inside a stack) and the pixels
    (2-D float array, rows = y downward, columns = x)."""

    file: Path
    page: int
    pixels: np.ndarray
    pages: int = 1


def _natural_key(path: Path):
    return [int(p) if p.isdigit() else p.lower() for p in re.split(r"(\d+)", path.name)]


def image_files(paths: Sequence[Path]) -> tuple[list[Path], list[str]]:
    """The image files named by ``paths`` (a folder stands for its image files, in natural
    order: frame-2 before frame-10), and notes. Raises MicrographError for a missing path."""
    files, notes = [], []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            found = sorted((f for f in p.iterdir() if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES),
                           key=_natural_key)
            if not found:
                raise MicrographError(f"{p}: the folder holds no image files ({', '.join(IMAGE_SUFFIXES)})")
            files.extend(found)
        elif p.is_file():
            files.append(p)
        else:
            raise MicrographError(f"{p}: no such file or folder")
    given = [f for f in files]
    if len(given) > 2 and given != sorted(given, key=_natural_key) and given == sorted(given, key=lambda f: f.name):
        notes.append("the images are taken in the order given, which sorts names as text (e.g. "
                     f"{given[1].name} before {sorted(given, key=_natural_key)[1].name}); number the files with "
                     "leading zeros or give a folder to have them in numeric order")
    return files, notes


def _gray(array: np.ndarray, axes: str) -> list[np.ndarray]:
    """2-D gray frames from an array whose axes are named (Y, X, S for colour, others: frames)."""
    array = np.asarray(array)
    if "S" in axes and array.shape[axes.index("S")] not in (3, 4):
        axes = axes.replace("S", "Q")  # not colour: planes of a stack
    if "S" in axes:  # colour samples: their mean (an alpha channel is left out)
        i = axes.index("S")
        n = array.shape[i]
        array = np.take(array, range(min(n, 3)), axis=i).astype(float).mean(axis=i)
        axes = axes.replace("S", "")
    if "Y" not in axes or "X" not in axes:
        raise ValueError(f"no image plane in an array of axes {axes}")
    order = [i for i, a in enumerate(axes) if a not in "YX"] + [axes.index("Y"), axes.index("X")]
    array = np.transpose(array, order)
    return list(array.reshape((-1,) + array.shape[-2:]).astype(float))


def iter_frames(files: Sequence[Path]) -> Iterator[Frame]:
    """Every frame of ``files`` in order, one at a time (a multi-page TIFF gives one frame per
    page, read page by page, so a long stack need not fit in memory).

    Raises MicrographError naming the file when one cannot be read as an image: the frames'
    times depend on their places in the series, so an unreadable file stops the whole series.
    """
    tifffile = require_images()["tifffile"]
    for f in files:
        count = 0
        for page, pages, pixels in _planes(f, tifffile):
            if min(pixels.shape) < 16:
                raise MicrographError(f"{f}: the image is {pixels.shape[1]} x {pixels.shape[0]} pixels; "
                                      "at least 16 x 16 are needed")
            count += 1
            yield Frame(file=f, page=page, pixels=pixels, pages=pages)
        if not count:
            raise MicrographError(f"{f}: the file holds no image")


def _reading(f: Path, read: Callable):
    """``read()``, with a reader's failure (not an image, truncated, unknown format) as a
    MicrographError naming the file, and the reader's warnings kept from the user."""
    import logging
    import warnings

    logged = _log_catcher()
    log = logging.getLogger("tifffile")
    propagate = log.propagate
    log.addHandler(logged)
    log.propagate = False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = read()
    except (ImagesMissing, MicrographError):
        raise
    except Exception as exc:
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if isinstance(exc, (IndexError, KeyError)) or logged.messages:
            text = "the file is damaged or truncated" + (f": {logged.messages[0]}" if logged.messages else "")
        raise MicrographError(f"{f}: cannot be read as an image ({text[:200]})") from None
    finally:
        log.removeHandler(logged)
        log.propagate = propagate
    damage = [m for m in logged.messages if re.search(r"offset|IFD|corrupt|truncat|failed to read|TiffPages", m)]
    if damage:  # tifffile read past a damage (a broken chain of pages): frames may be missing
        raise MicrographError(f"{f}: cannot be read as an image (the file is damaged or truncated: "
                              f"{damage[0][:160]})")
    return out


def _log_catcher():
    """A logging handler that keeps the warnings of a reader (tifffile logs the damage it reads past,
    and quirks of metadata, which are not shown)."""
    import logging

    class Catcher(logging.Handler):
        def __init__(self):
            super().__init__(logging.WARNING)
            self.messages = []

        def emit(self, record):
            text = record.getMessage().strip()
            self.messages.append(text.splitlines()[0] if text else record.levelname)

    return Catcher()


def _planes(f: Path, tifffile) -> Iterator[tuple[int, int, np.ndarray]]:
    """(page, pages, gray frame) of one file. A TIFF whose first series has one page per frame is
    read page by page; any other file at once."""
    if f.suffix.lower() not in (".tif", ".tiff"):
        planes = _reading(f, lambda: _read_planes(f, tifffile))
        for page, pixels in enumerate(planes):
            yield page, len(planes), pixels
        return
    tif = _reading(f, lambda: tifffile.TiffFile(f))
    try:
        yield from _tiff_planes(f, tif)
    finally:
        tif.close()


def _tiff_planes(f: Path, tif) -> Iterator[tuple[int, int, np.ndarray]]:
    """(page, pages, gray frame) of an open TIFF: page by page when its first series has one page
    per frame, else the series at once; MicrographError for a TIFF of several channels."""
    series = _reading(f, lambda: tif.series[0])
    axes = series.axes[:-1] + "S" if series.axes.endswith("YXC") else series.axes
    if "C" in axes:
        raise MicrographError(f"{f}: the TIFF holds {series.shape[axes.index('C')]} channels (axes "
                              f"{series.axes}): save the wall's channel on its own")
    plane_axes = "YXS" if axes.endswith("YXS") else "YX"
    n = int(np.prod([size for a, size in zip(axes, series.shape) if a not in "YXS"] or [1]))
    pages = _reading(f, lambda: list(series.pages))
    if n > 1 and len(pages) == n and all(p is not None for p in pages) and \
            (plane_axes != "YXS" or series.shape[axes.index("S")] in (3, 4)):
        for k, page in enumerate(pages):
            yield k, n, _reading(f, lambda: _gray(page.asarray(), plane_axes))[0]
        return
    planes = _reading(f, lambda: _gray(series.asarray(), axes))
    for k, pixels in enumerate(planes):
        yield k, len(planes), pixels


def _read_planes(f: Path, tifffile) -> list[np.ndarray]:
    """The gray frames of a file that is not a TIFF (scikit-image reads it)."""
    from skimage import io

    a = np.asarray(io.imread(f))
    if a.ndim == 2:
        axes = "YX"
    elif a.ndim == 3 and a.shape[-1] in (3, 4):
        axes = "YXS"
    elif a.ndim == 3:
        axes = "QYX"
    elif a.ndim == 4:
        axes = "QYXS"
    else:
        raise ValueError(f"an array of {a.ndim} dimensions")
    return _gray(a, axes)


# ----------------------------------------------------------------------------- one frame


@dataclass
class Settings:
    """How frames are measured. ``pixel_size`` (length per pixel), ``spacing`` (px between
    outline points), ``tip`` (auto or the image direction the tip points), ``depth`` (largest
    depth below the pole written, length; None: as far as the wall is in view)."""

    pixel_size: float
    spacing: float = 2.0
    tip: str = "auto"
    invert: bool = False
    depth: Optional[float] = None
    contrast: str = "auto"

    @property
    def kind(self) -> str:
        """The contrast to measure with: ``invert`` stands for a dark wall."""
        return "dark-wall" if self.invert and self.contrast == "auto" else self.contrast


@dataclass
class FrameOutline:
    """The measured outline of one frame (pixel units unless named otherwise).

    ``r, z``: the averaged meridian, pole first (z = 0 at the pole, negative down the flank);
    ``half_difference``: (right - left) / 2 at each point; ``pole``: (x, y) of the pole;
    ``direction``: unit vector (x, y) from the base to the tip; ``left, right``: the traced wall
    points (x, y) of the two sides; ``radius``: the largest r.
    """

    r: np.ndarray
    z: np.ndarray
    half_difference: np.ndarray
    pole: np.ndarray
    direction: np.ndarray
    left: np.ndarray
    right: np.ndarray
    radius: float
    tip_rule: str
    ridge_width: float
    region_contour: Optional[np.ndarray] = None
    contrast: str = ""
    contrast_reason: str = ""

    @property
    def asymmetry_rms(self) -> float:
        return float(np.sqrt(np.mean(self.half_difference ** 2)))

    @property
    def asymmetry_max(self) -> float:
        return float(np.max(np.abs(self.half_difference)))


def _sample(image: np.ndarray, x, y) -> np.ndarray:
    """Cubic-spline samples of a prefiltered image at points (x, y); NaN outside the image."""
    from scipy.ndimage import map_coordinates

    x, y = np.asarray(x, float), np.asarray(y, float)
    h, w = image.shape
    out = map_coordinates(image, [y.ravel(), x.ravel()], order=3, mode="nearest", prefilter=False).reshape(x.shape)
    outside = (x < BORDER_MARGIN) | (y < BORDER_MARGIN) | (x > w - 1 - BORDER_MARGIN) | (y > h - 1 - BORDER_MARGIN)
    return np.where(outside, np.nan, out)


def _noise(image: np.ndarray) -> float:
    """The pixel noise: a robust spread of differences of horizontal neighbours."""
    d = np.diff(image, axis=1).ravel()
    robust = 1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(2.0)
    lo, hi = np.percentile(d, (1, 99))
    spread = float(np.std(d[(d >= lo) & (d <= hi)])) / math.sqrt(2.0)
    # counts of a few photons: most neighbours equal, the median spread zero; the trimmed spread is not
    return float(robust if robust > 0.2 * spread else spread)


def _border_sequence(shape) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the image border, once around (clockwise from the top left)."""
    h, w = shape
    top = [(0, c) for c in range(w)]
    right = [(r, w - 1) for r in range(1, h)]
    bottom = [(h - 1, c) for c in range(w - 2, -1, -1)]
    left = [(r, 0) for r in range(h - 2, 0, -1)]
    seq = np.array(top + right + bottom + left)
    return seq[:, 0], seq[:, 1]


def _fill_region(wall: np.ndarray, word: str = "bright wall"):
    """The cell's region (wall and inside) and the border pixels that close its open end
    (None when the wall is a closed curve inside the image). FrameRefused when the wall
    encloses nothing."""
    from scipy.ndimage import binary_fill_holes

    rows, cols = _border_sequence(wall.shape)
    touch = wall[rows, cols]
    if not touch.any():
        region = binary_fill_holes(wall)
        if region.sum() <= wall.sum() * 1.05:
            raise FrameRefused(f"no cell found: the {word} does not enclose a region (is it a cell wall?)")
        return region, None
    n = len(touch)
    start = int(np.argmax(touch))  # rotate so that the sequence starts on the wall
    idx = (np.arange(n) + start) % n
    t = touch[idx]
    gaps, i = [], 0
    while i < n:
        if not t[i]:
            j = i
            while j < n and not t[j]:
                j += 1
            gaps.append(idx[i:j])
            i = j
        else:
            i += 1
    best = None
    for gap in gaps:
        closed = wall.copy()
        closed[rows[gap], cols[gap]] = True
        region = binary_fill_holes(closed)
        inside = int(region.sum() - closed.sum())
        if inside > 0.05 * wall.sum() and (best is None or inside < best[0]):
            best = (inside, region, gap)
    if best is None:
        raise FrameRefused(f"no cell found: the {word} does not enclose a region with the image border "
                           "(is it a cell wall?)")
    region = best[1]
    region[rows[best[2]], cols[best[2]]] = False
    return region | wall, np.column_stack((cols[best[2]], rows[best[2]])).astype(float)


def _mirror_score(image, pts, angle, offset, centre) -> float:
    """Mean squared difference between the image at ``pts`` and at their mirror images in the
    line through ``centre + offset * n`` along the direction ``angle``."""
    u = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-u[1], u[0]])
    p0 = centre + offset * n
    d = (pts - p0) @ n
    mirrored = pts - 2.0 * d[:, None] * n
    a = _sample(image, pts[:, 0], pts[:, 1])
    b = _sample(image, mirrored[:, 0], mirrored[:, 1])
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 0.3 * len(pts):
        return float("inf")
    return float(np.mean((a[ok] - b[ok]) ** 2))


def _ridge(profile: np.ndarray, step: float) -> Optional[tuple[float, float, float]]:
    """Sub-sample position of the maximum of a sampled profile (a parabola through the three
    samples around it), its height and the ridge's width (sqrt(-height / curvature) over the
    baseline). None when the maximum is at an end or the profile leaves the image there."""
    if not np.isfinite(profile).any():
        return None
    p = np.where(np.isfinite(profile), profile, -np.inf)
    k = int(np.argmax(p))
    if k == 0 or k == len(p) - 1 or not (np.isfinite(p[k - 1]) and np.isfinite(p[k + 1])):
        return None
    a, b, c = p[k - 1], p[k], p[k + 1]
    curv = a - 2 * b + c
    if curv >= 0:
        return None
    delta = 0.5 * (a - c) / curv
    height = b - 0.125 * (a - c) ** 2 / curv
    base = float(np.nanmin(profile))
    width = math.sqrt(max(height - base, 0.0) / (-curv / step ** 2)) if height > base else float("nan")
    return (k + delta) * step, float(height), width


CONTRASTS = ("auto", "bright-wall", "dark-wall", "bright-cell", "dark-cell")
KINDS = CONTRASTS[1:]
KIND_WORDS = {"bright-wall": "bright wall", "dark-wall": "dark wall",
              "bright-cell": "cell brighter than the background", "dark-cell": "cell darker than the background"}
WALL_THICKNESS = 12.0      # px: a part of the image thinner than this is a wall line, a thicker one a filled cell
EDGE_SMOOTHING = 2.0       # px, Gaussian smoothing of the image whose steepest descent is a filled cell's edge
EDGE_BAND = 4.0            # px: a filled cell's edge is sought this near the boundary of its segmented region


class SettingRefused(FrameRefused):
    """A setting that does not fit the frame (and so no frame like it): the message names the option."""


@dataclass
class _Segmented:
    """A segmented frame: ``image`` (normalised, the cell or wall bright), ``edge`` (pixels on the
    cell's boundary or wall, for the mirror line), ``region`` (the cell), ``closure`` (border
    pixels where the cell leaves the image, or None), ``touch`` (the cell's pixels that lie on the
    image border), ``flat`` (prefiltered image compared with its mirror image), ``profile(x, y,
    direction)`` (samples whose maximum along an outward line is the boundary), ``boundary``
    (the word for it in messages)."""

    image: np.ndarray
    edge: np.ndarray
    region: np.ndarray
    closure: Optional[np.ndarray]
    touch: np.ndarray
    flat: np.ndarray
    profile: Callable
    boundary: str


def measure_frame(pixels: np.ndarray, settings: Settings) -> FrameOutline:
    """Measure one frame (see the module's description); FrameRefused with the reason otherwise.
    With ``contrast = "auto"`` the image's kind is decided first (``detect_contrast``); when that
    kind cannot be measured, the refusal names a ``--contrast`` that can, if one can."""
    img = np.asarray(pixels, dtype=float)
    if not np.all(np.isfinite(img)):
        raise FrameRefused("the image holds values that are not finite numbers")
    if np.ptp(img) == 0:
        raise FrameRefused("no cell found: the image is uniform")
    img = (img - img.min()) / np.ptp(img)
    contrast = settings.kind
    if contrast != "auto":
        o = _measure_kind(img, contrast, settings)
        o.contrast, o.contrast_reason = contrast, "given"
        return o
    kind, why = detect_contrast(img)
    try:
        o = _measure_kind(img, kind, settings)
    except SettingRefused:
        raise
    except FrameRefused as exc:
        raise _refusal_naming_another_contrast(img, kind, why, exc, settings) from None
    if kind.endswith("cell"):
        wall = _wall_around_cell(img, kind, why, o, settings)
        if wall is not None:
            return wall
    o.contrast, o.contrast_reason = kind, why
    return o


def _refusal_naming_another_contrast(img: np.ndarray, kind: str, why: str, exc: FrameRefused,
                                     settings: Settings) -> FrameRefused:
    """The refusal of a frame ``detect_contrast`` took for ``kind``, naming the first other
    --contrast that measures it, or saying that none does."""
    for other in KINDS:
        if other == kind:
            continue
        try:
            _measure_kind(img, other, settings)
        except FrameRefused:
            continue
        return FrameRefused(f"{exc} (--contrast auto took it for a {KIND_WORDS[kind]}: {why}; "
                            f"--contrast {other} measures it)")
    return FrameRefused(f"{exc} (--contrast auto took it for a {KIND_WORDS[kind]}: {why}; no other --contrast "
                        f"({', '.join(k for k in KINDS if k != kind)}) finds a cell either)")


def _wall_around_cell(img: np.ndarray, kind: str, why: str, o: "FrameOutline",
                      settings: Settings) -> Optional["FrameOutline"]:
    """A filled region whose edge is a line standing out of both sides (a wall around a darker or
    brighter inside, a membrane marker) is a wall: its centre, not its outer flank, is the
    outline. The frame measured as that wall, or None when the edge is no line or the wall cannot
    be measured."""
    work = img if kind.startswith("bright") else 1.0 - img
    excess = _edge_line(work, o)
    if not excess > EDGE_LINE:
        return None
    wall = kind.replace("cell", "wall")
    try:
        w = _measure_kind(img, wall, settings)
    except FrameRefused:
        return None
    w.contrast = wall
    w.contrast_reason = f"{why}, but its edge is a line {100 * excess:.0f}% of the step above the inside: a wall"
    return w


EDGE_LINE = 0.15  # a filled cell's edge standing this far (of the step) above its inside is a wall line


def _edge_line(work: np.ndarray, o: "FrameOutline") -> float:
    """How far a line along a filled cell's traced edge stands above the cell's inside, relative to
    the step from the inside to the background: the profiles across the edge (the image smoothed by
    1 px, along the directions from the axis) averaged; the largest value within 6 px inside the
    edge less the inside's level (6 to 8 px inside). About 0 for a filled cell."""
    from scipy.ndimage import gaussian_filter, spline_filter

    image = spline_filter(gaussian_filter(work, RIDGE_SMOOTHING), order=3)
    x = np.arange(-8.0, 4.0 + 1e-9, 0.25)
    rows = []
    for pts in (o.right, o.left):
        for p in pts[1:]:
            behind = max(float((o.pole - p) @ o.direction), o.radius)
            out = p - (o.pole - behind * o.direction)
            norm = float(np.hypot(*out))
            if norm == 0:
                continue
            line = p[None, :] + x[:, None] * (out / norm)[None, :]
            v = _sample(image, line[:, 0], line[:, 1])
            if np.all(np.isfinite(v)):
                rows.append(v)
    if len(rows) < 5:
        return 0.0
    mean = np.mean(rows, axis=0)
    inside = float(np.mean(mean[x <= -6.0]))
    outside = float(np.mean(mean[x >= 3.0]))
    step = inside - outside
    if not step > 0:
        return 0.0
    return float((np.max(mean[(x > -6.0) & (x <= 0.0)]) - inside) / step)


def detect_contrast(img: np.ndarray) -> tuple[str, str]:
    """The kind of a frame (normalised to 0..1) and why: the image smoothed by 2 px is split at
    Otsu's threshold (less a quadratic surface: an uneven illumination) into a brighter and a
    darker part, and the largest connected piece of each is measured (its thickness: twice the largest
    distance from its edge, small gaps closed).
    A part thinner than WALL_THICKNESS is a wall line of that brightness; when neither is, the
    cell is the part that meets less of the image border (the background surrounds it)."""
    from scipy.ndimage import binary_closing, distance_transform_edt, gaussian_filter, label
    from skimage.filters import threshold_otsu

    smooth = gaussian_filter(img, SEGMENT_SMOOTHING)
    # an uneven illumination is taken away first: a plane fitted to all pixels, then a quadratic
    # surface fitted to the larger of the two parts Otsu's threshold splits the rest into (the
    # background, mostly), twice
    rest = smooth - _surface(smooth, np.ones(img.shape, bool), terms=3)
    for _ in range(2):
        level = threshold_otsu(rest)
        keep = rest > level
        keep = keep if keep.mean() >= 0.5 else ~keep
        rest = smooth - _surface(smooth, keep)
    smooth = rest
    level = threshold_otsu(smooth)
    rows, cols = _border_sequence(img.shape)
    parts = {}
    for name, mask in (("brighter", smooth > level), ("darker", smooth <= level)):
        groups, count = label(mask, structure=np.ones((3, 3)))
        if count == 0:
            parts[name] = (0.0, 1.0)
            continue
        big = groups == 1 + int(np.argmax(np.bincount(groups.ravel())[1:]))
        big = big | binary_closing(big, iterations=2)
        parts[name] = (2.0 * float(distance_transform_edt(big).max()), float(mask[rows, cols].mean()))
    (tb, fb), (td, fd) = parts["brighter"], parts["darker"]
    if tb < WALL_THICKNESS <= td:
        return "bright-wall", f"its brighter part is a line {tb:.0f} px wide (a filled cell is over {WALL_THICKNESS:g})"
    if td < WALL_THICKNESS <= tb:
        return "dark-wall", f"its darker part is a line {td:.0f} px wide (a filled cell is over {WALL_THICKNESS:g})"
    if tb >= WALL_THICKNESS and td >= WALL_THICKNESS:
        if fb <= fd:
            return "bright-cell", (f"its brighter part is {tb:.0f} px across (a wall line is under {WALL_THICKNESS:g}) "
                                   f"and meets {100 * fb:.0f}% of the image border, the darker {100 * fd:.0f}%")
        return "dark-cell", (f"its darker part is {td:.0f} px across (a wall line is under {WALL_THICKNESS:g}) "
                             f"and meets {100 * fd:.0f}% of the image border, the brighter {100 * fb:.0f}%")
    return "bright-wall", f"neither part is wider than a wall line ({tb:.0f} and {td:.0f} px)"


def _measure_kind(img: np.ndarray, kind: str, settings: Settings) -> FrameOutline:
    work = img if kind.startswith("bright") else 1.0 - img
    seg = _segment_wall(work, kind) if kind.endswith("wall") else _segment_cell(work, kind)
    return _trace(seg, settings)


def _contrast_text(contrast: float, noise: float) -> str:
    """'12.3 x the noise', with no 300-digit number when the noise is near zero."""
    ratio = contrast / noise if noise > 0 else math.inf
    if not math.isfinite(ratio) or abs(ratio) >= 1e4:
        return "the image has no measurable noise"
    return f"contrast {ratio:.1f} x the noise"


def _segment_wall(img: np.ndarray, kind: str) -> _Segmented:
    """Step 1 for a wall line (bright in ``img``)."""
    from scipy.ndimage import binary_dilation, gaussian_filter, label, spline_filter
    from skimage.filters import threshold_otsu

    word = KIND_WORDS[kind]
    noise = _noise(img)
    # the wall stands out of the background at small scales: smoothed by 2 px less smoothed by 16 px
    # (an uneven illumination, smooth over the image, is taken away)
    background = gaussian_filter(img, BACKGROUND_SCALE, mode="nearest")
    smooth = gaussian_filter(img, SEGMENT_SMOOTHING) - background
    level = threshold_otsu(smooth)
    bright = smooth > level
    noise_smooth = noise / (2.0 * math.sqrt(math.pi) * SEGMENT_SMOOTHING)
    contrast = float(np.median(smooth[bright]) - np.median(smooth[~bright]))
    if contrast < MIN_CONTRAST * noise_smooth or bright.mean() > 0.5:
        raise FrameRefused(f"no cell found: no {word} stands out of the background "
                           f"({_contrast_text(contrast, noise_smooth)})")
    groups, count = label(binary_dilation(bright, iterations=2), structure=np.ones((3, 3)))
    sizes = np.bincount(groups[bright], minlength=count + 1)
    sizes[0] = 0
    specks = sizes < max(20, 2e-3 * img.size)
    if specks[1:].all():
        raise FrameRefused(f"no cell found: only specks stand out of the background as a {word}")
    order = np.argsort(sizes)[::-1]
    cell = int(order[0])
    if count > 1 and sizes[order[1]] >= SECOND_OBJECT * sizes[cell]:
        many = int(np.sum(sizes >= SECOND_OBJECT * sizes[cell]))
        raise FrameRefused(f"two cells: {many} objects of similar size are in view as a {word} "
                           f"({sizes[cell]} and {sizes[order[1]]} px); crop the image to one cell")
    wall = bright & (groups == cell)
    region, closure = _fill_region(wall, word)
    ridge_values = gaussian_filter(img, RIDGE_SMOOTHING)
    ridge_image = spline_filter(ridge_values, order=3)
    # the mirror image is compared without the smooth background (an uneven illumination is not symmetric)
    flat = spline_filter(ridge_values - background, order=3)
    return _Segmented(image=img, edge=wall, region=region, closure=closure, touch=wall, flat=flat,
                      profile=lambda x, y, d: _sample(ridge_image, x, y), boundary="wall")


def _surface(values: np.ndarray, where: np.ndarray, terms: int = 6) -> np.ndarray:
    """The quadratic surface a + b x + c y + d x^2 + e xy + f y^2 (its first ``terms`` terms: 3
    for a plane) fitted (least squares) to ``values`` at the pixels ``where``, over the whole image."""
    h, w = values.shape
    yy, xx = np.mgrid[0:h, 0:w]
    x, y = (xx - w / 2) / w, (yy - h / 2) / h
    basis = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y][:terms], axis=-1)
    sel = np.flatnonzero(where.ravel())
    if len(sel) > 20000:
        sel = sel[np.linspace(0, len(sel) - 1, 20000).astype(int)]
    coef, *_ = np.linalg.lstsq(basis.reshape(-1, terms)[sel], values.ravel()[sel], rcond=None)
    return basis @ coef


def _segment_cell(img: np.ndarray, kind: str) -> _Segmented:
    """Step 1 for a filled cell (bright in ``img``): the image smoothed by 2 px, less a quadratic
    surface fitted to the background around the cell (an uneven illumination), cut halfway
    between the background's and the cell's median; specks opened away, the largest object is
    the cell and its holes (vacuoles, dark inclusions) are filled. Its boundary is the steepest
    descent of the image smoothed by 1.5 px across it."""
    from scipy.ndimage import binary_dilation, binary_erosion, gaussian_filter, spline_filter
    from skimage.filters import threshold_otsu

    word = KIND_WORDS[kind]
    noise = _noise(img)
    noise_smooth = noise / (2.0 * math.sqrt(math.pi) * SEGMENT_SMOOTHING)
    smooth = gaussian_filter(img, SEGMENT_SMOOTHING)
    inside = smooth > threshold_otsu(smooth)
    flat = smooth
    for _ in range(2):
        outside = ~binary_dilation(inside, iterations=4)
        if outside.mean() < 0.05:
            break
        flat = smooth - _surface(smooth, outside)
        cut = 0.5 * (np.median(flat[inside]) + np.median(flat[outside]))
        inside = flat > cut
    outside = ~binary_dilation(inside, iterations=4)
    if not inside.any() or not outside.any():
        raise FrameRefused(f"no cell found: no {word} stands out (the image is one level)")
    contrast = float(np.median(flat[inside]) - np.median(flat[outside]))
    if contrast < MIN_CONTRAST * noise_smooth:
        raise FrameRefused(f"no cell found: no {word} stands out ({_contrast_text(contrast, noise_smooth)})")
    region = _cell_region(inside, img.size, word, kind)
    rows, cols = _border_sequence(img.shape)
    on_border = region[rows, cols]
    closure = np.column_stack((cols[on_border], rows[on_border])).astype(float) if on_border.any() else None
    touch = np.zeros_like(region)
    touch[rows[on_border], cols[on_border]] = True
    edge = region & ~binary_erosion(region)
    edge[rows, cols] = False
    gx = spline_filter(gaussian_filter(img, EDGE_SMOOTHING, order=(0, 1)), order=3)
    gy = spline_filter(gaussian_filter(img, EDGE_SMOOTHING, order=(1, 0)), order=3)
    magnitude = spline_filter(np.hypot(gaussian_filter(img, EDGE_SMOOTHING, order=(0, 1)),
                                       gaussian_filter(img, EDGE_SMOOTHING, order=(1, 0))), order=3)

    # the edge is sought only near the segmented region's boundary (within about EDGE_BAND px),
    # so that a speck or an inclusion inside the cell does not take it
    band = spline_filter(gaussian_filter(region.astype(float), 0.5 * EDGE_BAND), order=3)

    def descent(x, y, d):  # the fall of the image along d (outward): largest on the cell's edge
        fall = -(d[0] * _sample(gx, x, y) + d[1] * _sample(gy, x, y))
        near = np.abs(_sample(band, x, y) - 0.5) < 0.48
        return np.where(near | np.isnan(fall), fall, np.minimum(fall, 0.0))

    return _Segmented(image=img, edge=edge, region=region, closure=closure, touch=touch, flat=magnitude,
                      profile=descent, boundary="cell's edge")


def _cell_region(inside: np.ndarray, size: int, word: str, kind: str) -> np.ndarray:
    """The cell's region from the pixels above the cut (``inside``; ``size`` the image's pixels):
    specks opened away, the largest object with its holes filled. FrameRefused for specks only,
    two objects of similar size, a region filling the image or one as thin as a wall line."""
    from scipy.ndimage import binary_closing, binary_fill_holes, binary_opening, distance_transform_edt, label

    mask = binary_opening(inside, iterations=1)
    groups, count = label(mask, structure=np.ones((3, 3)))
    if count == 0:
        raise FrameRefused(f"no cell found: only specks stand out as a {word}")
    sizes = np.bincount(groups.ravel())
    sizes[0] = 0
    order = np.argsort(sizes)[::-1]
    if sizes[order[0]] < max(20, 2e-3 * size):
        raise FrameRefused(f"no cell found: only specks stand out as a {word}")
    if count > 1 and sizes[order[1]] >= SECOND_OBJECT * sizes[order[0]]:
        many = int(np.sum(sizes >= SECOND_OBJECT * sizes[order[0]]))
        raise FrameRefused(f"two cells: {many} objects of similar size are in view as a {word} "
                           f"({sizes[order[0]]} and {sizes[order[1]]} px); crop the image to one cell")
    region = groups == order[0]
    region = binary_fill_holes(region | binary_closing(region, iterations=2))
    if region.mean() > 0.75:
        raise FrameRefused(f"no cell found: the {word} would fill {100 * region.mean():.0f}% of the image "
                           "(is the background in view?)")
    thickness = 2.0 * float(distance_transform_edt(region).max())
    if thickness < WALL_THICKNESS:
        raise FrameRefused(f"no cell found: the {word} is a line {thickness:.0f} px wide, not a filled cell "
                           f"(try --contrast {kind.split('-')[0]}-wall)")
    return region


TIP_VECTORS = {"up": (0.0, -1.0), "down": (0.0, 1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0)}  # image x right, y down


def given_tip_direction(u: np.ndarray, n: np.ndarray, tip: str) -> tuple[np.ndarray, np.ndarray, str]:
    """The axis (u, n) turned so that u points where ``tip`` (up, down, left, right) says the
    tip points in the image, and the rule's words for the record."""
    if u @ np.array(TIP_VECTORS[tip]) < 0:
        u, n = -u, -n
    return u, n, f"given ({tip})"


@dataclass
class _Axis:
    """A frame's mirror axis: ``u`` (unit, toward the tip once oriented), ``n`` (u turned by 90
    degrees), ``origin`` (a point on the axis, px), ``rule`` (how the tip's end was chosen)."""

    u: np.ndarray
    n: np.ndarray
    origin: np.ndarray
    rule: str = ""


@dataclass
class _Cap:
    """The wall traced around the tip: ``thetas`` (ray angles from the axis), ``sides`` (sign ->
    distance of the wall from the rays' centre, px, per ray), the ridge ``heights`` above the
    local background and ``widths`` (px) found on the way."""

    thetas: np.ndarray
    sides: dict
    heights: list
    widths: list


@dataclass
class _Shank:
    """The wall traced along the shank: ``depths`` below the pole (px), ``sides`` (sign ->
    distance from the axis, px, per depth) and the ridge ``widths`` (px) found on the way."""

    depths: list
    sides: dict
    widths: list


def _trace(seg: "_Segmented", settings: Settings) -> FrameOutline:
    """Axis, tip and outline of a segmented frame (steps 2 to 4 of the module's description), in
    named stages."""
    pts_region = _region_points(seg.region)
    axis, length = _orient_tip(_mirror_axis(seg, pts_region), pts_region, seg.closure, settings)
    s_tip, r0 = _tip_radius(pts_region, axis, length, settings)
    _refuse_border_near_tip(seg, axis, s_tip, r0)
    pole = _find_pole(seg, axis, s_tip, r0)
    window = max(3.0 * (RIDGE_SMOOTHING + 1.0), 0.35 * r0)
    cap = _trace_cap(seg, axis, pole, r0, window, settings)
    depth_limit = math.inf if settings.depth is None else settings.depth / settings.pixel_size
    shank = _trace_shank(seg, axis, pole, r0, window, cap, depth_limit, settings)
    ridge_w = float(np.nanmedian(cap.widths + shank.widths))
    traced = _refine_on_normals(seg, axis, pole, r0, cap, shank, ridge_w)
    traced = _remove_ridge_bias(seg, axis, pole, traced, ridge_w)
    return _averaged_outline(seg, axis, pole, r0, len(cap.thetas), traced, depth_limit, ridge_w)


def _region_points(region: np.ndarray) -> np.ndarray:
    """The (x, y) pixel coordinates of a region's pixels."""
    ys, xs = np.nonzero(region)
    return np.column_stack((xs, ys)).astype(float)


def _mirror_axis(seg: "_Segmented", pts_region: np.ndarray) -> _Axis:
    """Step 2: the principal axis of the region about which the image (``seg.flat``, at the wall's
    pixels) is most mirror-symmetric, refined (angle and offset) to the best mirror line."""
    from scipy.optimize import minimize

    centre = pts_region.mean(axis=0)
    evals, evecs = np.linalg.eigh(np.cov((pts_region - centre).T))
    wy, wx = np.nonzero(seg.edge)
    wall_pts = np.column_stack((wx, wy)).astype(float)
    if len(wall_pts) > 4000:
        wall_pts = wall_pts[np.linspace(0, len(wall_pts) - 1, 4000).astype(int)]
    candidates = [math.atan2(evecs[1, i], evecs[0, i]) for i in (1, 0)]
    scores = [_mirror_score(seg.flat, wall_pts, a, 0.0, centre) for a in candidates]
    a0 = candidates[int(np.argmin(scores))]
    scale = math.sqrt(max(evals[-1], 1.0))
    res = minimize(lambda p: _mirror_score(seg.flat, wall_pts, a0 + p[0], p[1] * scale, centre),
                   np.zeros(2), method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-12, "initial_simplex": [[0, 0], [0.08, 0], [0, 0.05]]})
    angle, offset = a0 + float(res.x[0]), float(res.x[1]) * scale
    u = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-u[1], u[0]])
    return _Axis(u, n, centre + offset * n)


def _orient_tip(axis: _Axis, pts_region: np.ndarray, closure, settings: Settings) -> tuple[_Axis, float]:
    """Step 3: the axis turned toward the tip (``settings.tip`` when given; else away from where
    the cell leaves the image; else the narrower end), and the region's length along it (px)."""
    u, n, origin = axis.u, axis.n, axis.origin
    s_region = (pts_region - origin) @ u
    s_lo, s_hi = float(s_region.min()), float(s_region.max())
    length = s_hi - s_lo
    if settings.tip != "auto":
        u, n, rule = given_tip_direction(u, n, settings.tip)
    elif closure is not None:
        s_closure = float(np.mean((closure - origin) @ u))
        if s_closure > 0.5 * (s_lo + s_hi):
            u, n = -u, -n
        rule = "away from where the cell leaves the image"
    else:
        b_region = (pts_region - origin) @ n

        def width_at(sel):
            return float(np.ptp(b_region[sel])) if sel.any() else 0.0

        band = 0.15 * length
        hi = width_at(s_region > s_hi - band)
        lo = width_at(s_region < s_lo + band)
        if lo < hi:
            u, n = -u, -n
        rule = "the narrower end"
    return _Axis(u, n, origin, rule), length


def _tip_radius(pts_region: np.ndarray, axis: _Axis, length: float, settings: Settings) -> tuple[float, float]:
    """The region's end along the axis (s_tip, px) and the tip radius r0 (px): half the region's
    width near the tip end, at most 0.9 of the visible length, at least 3 px. SettingRefused when
    ``settings.spacing`` is too coarse for it."""
    s_region = (pts_region - axis.origin) @ axis.u
    b_region = (pts_region - axis.origin) @ axis.n
    s_tip = float(s_region.max())
    half_width = 0.5 * float(np.ptp(b_region))
    near = s_region > s_tip - min(length, 4.0 * half_width)
    widths = []
    for s in np.arange(s_tip - 1.0, s_tip - min(length, 4.0 * half_width), -1.0):
        sel = near & (np.abs(s_region - s) < 0.5)
        if sel.sum() >= 2:
            widths.append(float(np.ptp(b_region[sel])))
    r0 = 0.5 * max(widths) if widths else half_width
    r0 = max(min(r0, 0.9 * length), 3.0)
    if settings.spacing > 0.5 * r0:
        raise SettingRefused(f"--spacing {settings.spacing:g} px is too coarse for a tip of radius {r0:.1f} px: give "
                             f"at most {0.5 * r0:.1f} (a tip needs at least three points)")
    return s_tip, r0


def _refuse_border_near_tip(seg: "_Segmented", axis: _Axis, s_tip: float, r0: float) -> None:
    """FrameRefused when the cell's pixels on the image border lie within a tip radius (and 2 px)
    of the tip's end: the tip must be wholly in view."""
    border = np.zeros_like(seg.region)
    border[[0, -1], :] = True
    border[:, [0, -1]] = True
    by, bx = np.nonzero(seg.touch & border)
    if len(bx):
        s_border = (np.column_stack((bx, by)) - axis.origin) @ axis.u
        close = s_tip - s_border
        if close.min() < r0 + 2.0:
            raise FrameRefused(f"the cell touches the image border near its tip ({close.min():.0f} px from the "
                               "pole): the tip must be wholly in view")


RIDGE_STEP = 0.1  # px between the samples of a profile across the wall


def _find_pole(seg: "_Segmented", axis: _Axis, s_tip: float, r0: float) -> np.ndarray:
    """Step 4 at the pole: the ridge of the boundary along the axis, near the region's end (x, y px)."""
    step = RIDGE_STEP
    along = np.arange(-1.5 * r0, 1.5 * r0, step)
    tip_guess = axis.origin + s_tip * axis.u
    line = tip_guess[None, :] + along[:, None] * axis.u
    found = _ridge(seg.profile(line[:, 0], line[:, 1], axis.u), step)
    if found is None:
        raise FrameRefused(f"the {seg.boundary} could not be found at the pole")
    return tip_guess + (along[0] + found[0]) * axis.u


def _trace_cap(seg: "_Segmented", axis: _Axis, pole: np.ndarray, r0: float, window: float,
               settings: Settings) -> _Cap:
    """Step 4 around the tip: the ridge along rays from a centre one tip radius behind the pole,
    ``settings.spacing`` px apart along the wall, each sought within ``window`` px of the last."""
    u, n, step = axis.u, axis.n, RIDGE_STEP
    centre_c = pole - r0 * u
    dtheta = settings.spacing / r0
    thetas = np.arange(0.0, 0.5 * math.pi, dtheta)
    thetas = np.append(thetas, 0.5 * math.pi) if 0.5 * math.pi - thetas[-1] > 0.3 * dtheta else thetas
    cap = _Cap(thetas=thetas, sides={}, heights=[], widths=[])
    for sign in (1.0, -1.0):
        rho_prev = r0
        rhos = []
        for th in thetas:
            d = math.cos(th) * u + sign * math.sin(th) * n
            rr = np.arange(max(0.2 * r0, rho_prev - window), rho_prev + window, step)
            pts = centre_c[None, :] + rr[:, None] * d
            profile = seg.profile(pts[:, 0], pts[:, 1], d)
            got = _ridge(profile, step)
            if got is None:
                where = f"{math.degrees(th):.0f} deg from the axis"
                if np.isnan(profile).any():
                    raise FrameRefused(f"the cell touches the image border near its tip ({where}): the tip must be "
                                       "wholly in view")
                raise FrameRefused(f"the {seg.boundary} could not be traced around the tip ({where})")
            rho_prev = rr[0] + got[0]
            rhos.append(rho_prev)
            cap.heights.append(got[1] - float(np.nanmin(profile)))  # above the local background
            cap.widths.append(got[2])
        cap.sides[sign] = np.array(rhos)
    return cap


def _trace_shank(seg: "_Segmented", axis: _Axis, pole: np.ndarray, r0: float, window: float, cap: _Cap,
                 depth_limit: float, settings: Settings) -> _Shank:
    """Step 4 along the shank: the ridge along lines across the axis, from one tip radius below the
    pole down, ``settings.spacing`` px apart, until a line leaves the image, the wall fades below
    0.4 of the cap's median height or ``depth_limit`` (px) is passed."""
    u, n, step = axis.u, axis.n, RIDGE_STEP
    peak = float(np.median(cap.heights))
    shank = _Shank(depths=[], sides={1.0: [], -1.0: []}, widths=[])
    prev = {sign: float(cap.sides[sign][-1]) for sign in (1.0, -1.0)}
    d = r0 + settings.spacing
    while d <= depth_limit + settings.spacing:
        a = pole - d * u
        row = {}
        for sign in (1.0, -1.0):
            bb = np.arange(max(0.2 * r0, prev[sign] - window), prev[sign] + window, step)
            pts = a[None, :] + sign * bb[:, None] * n[None, :]
            profile = seg.profile(pts[:, 0], pts[:, 1], sign * n)
            got = _ridge(profile, step)
            if got is None or got[1] - float(np.nanmin(profile)) < 0.4 * peak:
                break  # the line leaves the image, or the wall fades: the outline ends here
            row[sign] = (bb[0] + got[0], got[2])
        if len(row) < 2:
            break
        shank.depths.append(d)
        for sign in (1.0, -1.0):
            prev[sign] = row[sign][0]
            shank.sides[sign].append(row[sign][0])
            shank.widths.append(row[sign][1])
        d += settings.spacing
    return shank


def _refine_on_normals(seg: "_Segmented", axis: _Axis, pole: np.ndarray, r0: float, cap: _Cap, shank: _Shank,
                       ridge_w: float) -> dict:
    """Each side in the cell's frame, sign -> (b from the axis, depth below the pole) in px. Along
    a ray that crosses the wall obliquely the maximum is not on the ridge: every point but the
    pole (found along the axis, its normal) is found again along the normal of the traced wall."""
    u, n, step = axis.u, axis.n, RIDGE_STEP
    traced = {}
    for sign in (1.0, -1.0):
        rho = cap.sides[sign]
        b = np.concatenate((rho * np.sin(cap.thetas), shank.sides[sign]))
        dd = np.concatenate((r0 - rho * np.cos(cap.thetas), shank.depths))
        nb, nd = _outward_normal(b, dd)
        reach = max(3.0, 2.0 * ridge_w)
        along = np.arange(-reach, reach + 0.5 * step, step)
        for i in range(1, len(b)):
            base = pole - dd[i] * u + sign * b[i] * n
            normal = sign * nb[i] * n - nd[i] * u
            line = base[None, :] + along[:, None] * normal[None, :]
            got = _ridge(seg.profile(line[:, 0], line[:, 1], normal), step)
            if got is not None and abs(along[0] + got[0]) < reach - 2 * step:
                b[i] += (along[0] + got[0]) * nb[i]
                dd[i] += (along[0] + got[0]) * nd[i]
        traced[sign] = (b, dd)
    return traced


def _remove_ridge_bias(seg: "_Segmented", axis: _Axis, pole: np.ndarray, traced: dict, ridge_w: float) -> dict:
    """The traced sides moved onto the wall's centre. A lobe beside the wall (the halo of a
    bright-field wall, a cytoplasm brighter than the background) moves the ridge off the centre:
    the mean profile across the wall says by how much (``_lobe_bias``) and every point is moved
    back; and the ridge of a blurred curved line lies s^2 k / 2 toward its centre of curvature."""
    bias = _lobe_bias(traced, pole, axis.u, axis.n, seg.profile, ridge_w) if seg.boundary == "wall" else 0.0
    out = {}
    for sign in (1.0, -1.0):
        b, dd = traced[sign]
        nb, nd = _outward_normal(b, dd)
        b, dd = b - bias * nb, dd - bias * nd
        kappa = _curvature(b, dd, CURVATURE_SMOOTHING)
        nb, nd = _outward_normal(b, dd)
        shift = 0.5 * ridge_w ** 2 * kappa
        out[sign] = (b + shift * nb, dd + shift * nd)
    return out


def _averaged_outline(seg: "_Segmented", axis: _Axis, pole: np.ndarray, r0: float, cap_points: int, traced: dict,
                      depth_limit: float, ridge_w: float) -> FrameOutline:
    """The frame's outline from its two traced sides: r their mean distance from the axis, z = 0
    at the pole, their half difference (on the cap, of the distances from the rays' centre), cut
    at ``depth_limit`` (px); FrameRefused with fewer than 3 points."""
    from skimage.measure import find_contours

    u, n = axis.u, axis.n
    (b_r, d_r), (b_l, d_l) = traced[1.0], traced[-1.0]
    cap = np.arange(len(b_r)) < cap_points
    pole_depth = 0.5 * (d_r[0] + d_l[0])
    r = 0.5 * (b_r + b_l)
    z = -(0.5 * (d_r + d_l) - pole_depth)
    r[0] = 0.0
    radial = lambda b, dd: np.hypot(b, r0 - dd)  # noqa: E731 - distance from the rays' centre
    half = np.where(cap, 0.5 * (radial(b_r, d_r) - radial(b_l, d_l)), 0.5 * (b_r - b_l))
    half[0] = 0.0
    keep = -z <= depth_limit * (1 + 1e-12)
    if len(np.flatnonzero(keep)) < 3:
        raise FrameRefused(f"the {seg.boundary} could be traced over fewer than 3 points")
    r, z, half, b_r, d_r, b_l, d_l = (x[keep] for x in (r, z, half, b_r, d_r, b_l, d_l))

    def to_image(b, dd, sign):
        return pole[None, :] - dd[:, None] * u[None, :] + sign * b[:, None] * n[None, :]

    contours = find_contours(seg.region.astype(float), 0.5)
    return FrameOutline(r=r, z=z, half_difference=half, pole=pole - pole_depth * u, direction=u,
                        right=to_image(b_r, d_r, 1.0), left=to_image(b_l, d_l, -1.0), radius=float(np.max(r)),
                        tip_rule=axis.rule, ridge_width=ridge_w,
                        region_contour=max(contours, key=len)[:, ::-1] if contours else None)


LOBE_MIN = 0.1  # a lobe beside the wall smaller than this (relative to the wall's height) is not corrected


def _lobe_bias(traced: dict, pole, u, n, prof: Callable, ridge_w: float) -> float:
    """How far (px, outward positive) the ridge lies from the wall's centre because of a dip
    beside it (a halo around a wall, seen inverted). The profiles across the traced wall (along
    its normals, both sides) are averaged and fitted with a line (the wall: a Gaussian) and a
    lobe (a Gaussian of either sign on either side) on a sloping background; the bias is where
    the fitted wall and lobe together peak less the wall's centre. 0 when the lobe is not a dip
    at least LOBE_MIN as deep as the wall is high, lies within the wall's width, or the fit
    fails."""
    x = np.arange(-10.0, 10.0 + 1e-9, 0.25)
    rows = []
    for sign, (b, dd) in traced.items():
        nb, nd = _outward_normal(b, dd)
        for i in range(1, len(b)):
            base = pole - dd[i] * u + sign * b[i] * n
            normal = sign * nb[i] * n - nd[i] * u
            line = base[None, :] + x[:, None] * normal[None, :]
            p = prof(line[:, 0], line[:, 1], normal)
            if np.all(np.isfinite(p)):
                rows.append(p)
    if len(rows) < 5:
        return 0.0
    mean = np.mean(rows, axis=0)
    height = float(mean[len(x) // 2] - np.min(mean))
    if not height > 0:
        return 0.0
    best = _fit_wall_and_lobe(x, mean, height, ridge_w)
    if best is None or not best.success:
        return 0.0
    c0, c1, a, x0, w, h, xh, wh = best.x
    if -h < LOBE_MIN * a or abs(xh - x0) < w or min(abs(xh - 1.0), abs(xh + 1.0)) < 1e-3:
        # no lobe, or one of the wall's own sign overlapping it (the wall's own shape, or noise):
        # only a dip beside the line (a halo, seen inverted) is taken off
        return 0.0
    fine = np.arange(x0 - 2 * w, x0 + 2 * w, 0.005)
    both = a * np.exp(-0.5 * ((fine - x0) / w) ** 2) + h * np.exp(-0.5 * ((fine - xh) / wh) ** 2)
    return float(fine[int(np.argmax(both))] - x0)


def _fit_wall_and_lobe(x: np.ndarray, mean: np.ndarray, height: float, ridge_w: float):
    """The least-squares fit of a mean profile across the wall (samples ``mean`` at ``x`` px) by a
    sloping background, the wall (a Gaussian of ``height`` about 0, width near ``ridge_w``) and a
    lobe (a Gaussian of either sign on either side): the best of the four starts, or None."""
    from scipy.optimize import least_squares

    def gauss(c, w):
        return np.exp(-0.5 * ((x - c) / w) ** 2)

    def model(q):
        c0, c1, a, x0, w, h, xh, wh = q
        return c0 + c1 * x + a * gauss(x0, w) + h * gauss(xh, wh)

    best = None
    for side in (1.0, -1.0):
        for h0 in (0.3 * height, -0.3 * height):
            q0 = [float(np.min(mean)), 0.0, height, 0.0, ridge_w, h0, side * 3.0, 2.0]
            lo = [-np.inf, -np.inf, 0.0, -1.5, 0.5, -2 * height, -9.0 if side < 0 else 1.0, 0.8]
            hi = [np.inf, np.inf, 3 * height, 1.5, 4.0, 2 * height, -1.0 if side < 0 else 9.0, 5.0]
            try:
                fit = least_squares(lambda q: model(q) - mean, q0, bounds=(lo, hi))
            except ValueError:
                continue
            if best is None or fit.cost < best.cost:
                best = fit
    return best


def _curvature(b: np.ndarray, d: np.ndarray, smoothing: float) -> np.ndarray:
    """Curvature (1/px) of a traced side (b, depth), pole first: positive where it bends like a
    tip. Its tangent angle is smoothed over ``smoothing`` points (odd about the pole)."""
    from scipy.ndimage import gaussian_filter1d

    if len(b) < 4:
        return np.zeros_like(b)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(b), np.diff(d)))))
    phi = np.unwrap(np.arctan2(np.gradient(d, s), np.gradient(b, s)))
    full = np.concatenate((-phi[:0:-1], phi))  # the other side of the pole: the mirror image
    smooth = gaussian_filter1d(full, smoothing, mode="nearest")[len(phi) - 1:]
    return np.gradient(smooth, s)


def _outward_normal(b: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normal (b, depth components) of a traced side, pointing out of the cell."""
    tb, td = np.gradient(b), np.gradient(d)
    norm = np.hypot(tb, td)
    norm = np.where(norm > 0, norm, 1.0)
    return td / norm, -tb / norm


# ----------------------------------------------------------------------------- the series


@dataclass(frozen=True)
class FrameSource:
    """Where a frame came from: its file, and which of the file's ``pages`` frames it is
    (``page``, from 0; ``part`` says what one of several is: a page of a stack, a contour of a
    table)."""

    file: Path
    page: int = 0
    pages: int = 1
    part: str = "page"

    @property
    def label(self) -> str:
        """The file's name, with the frame's place in it when the file holds several."""
        return self.file.name + (f" {self.part} {self.page + 1}" if self.pages > 1 else "")


@dataclass(frozen=True)
class FrameTimes:
    """When the frames were taken: the first one at ``start``, the others ``interval`` apart
    (None: a single frame, or times a contour file gives)."""

    start: float = 0.0
    interval: Optional[float] = None

    def at(self, place: float) -> float:
        """The time of the frame ``place`` intervals after the first, rounded to 12 digits
        (0.15, not 0.15000000000000002)."""
        return float(f"{self.start + place * (self.interval or 0.0):.12g}")


@dataclass
class FrameRecord:
    """One frame of the series: where it came from, its time, and its outline or the reason
    it was refused."""

    index: int
    source: FrameSource
    t: float
    outline: Optional[FrameOutline] = None
    refused: Optional[str] = None
    shape: tuple = ()
    preview: Optional[np.ndarray] = None  # 8-bit, at most PREVIEW px on its longer side: for the overlay

    @property
    def label(self) -> str:
        return self.source.label


@dataclass
class Series:
    """The measured series: frames, settings, the frames' times and notes; its tip speeds follow
    from the measured frames (``speeds``)."""

    frames: list
    settings: Settings
    times: FrameTimes
    units: str
    notes: list = field(default_factory=list)

    @property
    def speeds(self) -> list:
        """Tip speeds (t, speed) between consecutive measured frames: the pole's advance along
        the series' mean direction; none for fewer than two, or for frames of different sizes
        (their poles are not in one frame)."""
        done = self.measured
        if len(done) < 2 or len({f.shape for f in done}) > 1:
            return []
        mean, px, out = _mean_direction(done), self.settings.pixel_size, []
        for a, b in zip(done[:-1], done[1:]):
            dt = b.t - a.t
            advance = float((b.outline.pole - a.outline.pole) @ mean) * px
            out.append((0.5 * (a.t + b.t), advance / dt))
        return out

    @property
    def measured(self) -> list:
        return [f for f in self.frames if f.outline is not None]

    def unit(self, kind: str) -> str:
        if self.units != "um-MPa-min":
            return "1"
        return {"length": "um", "time": "min", "speed": "um/min"}[kind]


def measure_series(paths: Sequence[Path], settings: Settings, *, interval: Optional[float] = None,
                   start: float = 0.0, units: str = "um-MPa-min",
                   on_frame: Optional[Callable[[FrameRecord], None]] = None) -> Series:
    """Read and measure every frame of ``paths`` (files or folders, in order).

    Raises MicrographError when a file cannot be read or the settings do not fit the series
    (several frames without an interval); a frame that cannot be measured is refused (its
    ``refused`` says why) and the others go on. ``on_frame`` is called after each frame.
    """
    check_settings(settings, start=start, interval=interval, units=units)
    files, notes = image_files(paths)
    times = FrameTimes(start, interval)
    series = Series(frames=[], settings=settings, times=times, units=units, notes=notes)
    for k, fr in enumerate(iter_frames(files)):
        if k == 1 and interval is None:
            raise MicrographError("the series holds more than one frame: give the time between them with "
                                  "--interval")
        rec = FrameRecord(index=k, source=FrameSource(fr.file, fr.page, fr.pages), t=times.at(k),
                          shape=fr.pixels.shape, preview=_preview(fr.pixels))
        add_frame(series, rec, lambda: measure_frame(fr.pixels, settings), rec.label, on_frame)
    _speed_notes(series)
    return series


def add_frame(series: "Series", rec: "FrameRecord", measure: Callable[[], "FrameOutline"], where: str,
              on_frame: Optional[Callable[["FrameRecord"], None]]) -> None:
    """``rec`` with the outline ``measure()`` gives (or why the frame was refused) added to
    ``series``, then handed to ``on_frame``. A setting that fits no frame (SettingRefused) stops
    the series: MicrographError naming ``where``."""
    try:
        rec.outline = measure()
    except SettingRefused as exc:
        raise MicrographError(f"{where}: {exc}") from None
    except FrameRefused as exc:
        rec.refused = str(exc)
    series.frames.append(rec)
    if on_frame is not None:
        on_frame(rec)


def check_settings(settings: Settings, *, start: float, interval: Optional[float], units: str) -> None:
    """MicrographError naming the option when a setting is out of its range."""
    _check_pixel_size(settings.pixel_size, units)
    _check_options(settings)
    if not (math.isfinite(start) and start >= 0):
        raise MicrographError("--start: must be a time >= 0")
    if interval is not None and not (interval > 0 and math.isfinite(interval)):
        raise MicrographError("--interval: must be a positive, finite time")


def _check_pixel_size(pixel_size: float, units: str) -> None:
    """MicrographError when ``pixel_size`` is not a pixel of a micrograph of a tip in ``units``."""
    if not (pixel_size > 0 and math.isfinite(pixel_size)):
        raise MicrographError("--pixel-size: must be a positive, finite length")
    low, high = PIXEL_SIZES[units]
    if not low <= pixel_size <= high:
        unit = "" if units != "um-MPa-min" else " um"
        raise MicrographError(f"--pixel-size {pixel_size:g}{unit}: a pixel of a micrograph of a growing tip "
                              f"lies between {low:g} and {high:g}{unit}" + (" (lengths in cell radii)"
                                                                            if units != "um-MPa-min" else ""))


def _check_options(settings: Settings) -> None:
    """MicrographError naming the option when --contrast, --invert, --spacing, --depth or --tip
    is out of its range."""
    if settings.contrast not in CONTRASTS:
        raise MicrographError(f"--contrast {settings.contrast!r} is not one of: {', '.join(CONTRASTS)}")
    if settings.invert and settings.contrast not in ("auto", "dark-wall"):
        raise MicrographError(f"--invert says the wall is dark; --contrast {settings.contrast} says otherwise: "
                              "give one")
    if not (settings.spacing >= 0.5 and math.isfinite(settings.spacing)):
        raise MicrographError("--spacing: must be at least 0.5 pixels")
    if settings.depth is not None and not (settings.depth > 0 and math.isfinite(settings.depth)):
        raise MicrographError("--depth: must be a positive, finite length")
    if settings.tip not in TIP_DIRECTIONS:
        raise MicrographError(f"--tip {settings.tip!r} is not one of: {', '.join(TIP_DIRECTIONS)}")


def _preview(pixels: np.ndarray) -> np.ndarray:
    """The frame for its overlay: 8-bit (0.5 and 99.5 percentiles stretched), block-averaged to at
    most PREVIEW px on its longer side (the pixels themselves are not kept)."""
    pixels = np.nan_to_num(np.asarray(pixels, dtype=float))
    k = max(1, int(math.ceil(max(pixels.shape) / PREVIEW)))
    h, w = (pixels.shape[0] // k) * k, (pixels.shape[1] // k) * k
    small = pixels[:h, :w].reshape(h // k, k, w // k, k).mean(axis=(1, 3)) if k > 1 else pixels
    lo, hi = np.percentile(small, (0.5, 99.5))
    return np.clip(255.0 * (small - lo) / max(hi - lo, 1e-300), 0, 255).astype(np.uint8)


def _mean_direction(done: list) -> np.ndarray:
    """The unit mean of the measured frames' tip directions."""
    mean = np.sum([f.outline.direction for f in done], axis=0)
    return mean / max(np.linalg.norm(mean), 1e-300)


def _speed_notes(series: Series) -> None:
    """The series' notes on its tip speeds: tips that point different ways, frames of different
    sizes (no speeds then)."""
    done = series.measured
    if not done:
        return
    mean = _mean_direction(done)
    turned = [f for f in done if f.outline.direction @ mean < math.cos(math.radians(20))]
    if turned:
        series.notes.append("the axis of " + ", ".join(f.label for f in turned[:5]) + " turns more than 20 deg "
                            "from the series' mean direction (the tip speeds are along the mean direction)")
    if len(done) >= 2 and len({f.shape for f in done}) > 1:
        series.notes.append("the frames differ in size: no tip speeds are written (the poles are not in one frame)")


def asymmetry_notes(series: Series) -> list[str]:
    """Frames whose two sides differ by more than ASYMMETRY_WARNING of the radius."""
    px = series.settings.pixel_size
    L = "" if series.unit("length") == "1" else f" {series.unit('length')}"
    out = []
    for f in series.measured:
        o = f.outline
        if o.asymmetry_max > ASYMMETRY_WARNING * o.radius:
            out.append(f"{f.label} (t = {f.t:g}): the two sides differ by up to {o.asymmetry_max * px:.3g}{L} "
                       f"({100 * o.asymmetry_max / o.radius:.1f}% of the radius; rms {o.asymmetry_rms * px:.3g}{L}); "
                       "the outline is their mean")
    return out


# ----------------------------------------------------------------------------- writing

OBS_COLUMNS = ("t", "r", "z")
FRAME_COLUMNS = ("frame", "file", "page", "t", "status", "reason", "points", "pole_x", "pole_y", "axis_angle",
                 "radius", "depth", "asymmetry_rms", "asymmetry_max", "ridge_width", "tip_rule", "contrast",
                 "contrast_reason")


def frame_rows(series: Series) -> list:
    """Rows of frames.csv: one per frame (lengths in the series' units, pixels for positions)."""
    px = series.settings.pixel_size
    rows = []
    for f in series.frames:
        o = f.outline
        if o is None:
            rows.append((f.index + 1, str(f.source.file), f.source.page + 1, f.t, "refused", f.refused) + (None,) * 12)
            continue
        angle = math.degrees(math.atan2(-o.direction[1], o.direction[0]))  # counter-clockwise from +x, y up
        rows.append((f.index + 1, str(f.source.file), f.source.page + 1, f.t, "measured", "", len(o.r), o.pole[0],
                     o.pole[1], angle, o.radius * px, -o.z[-1] * px, o.asymmetry_rms * px, o.asymmetry_max * px,
                     o.ridge_width, o.tip_rule, o.contrast, o.contrast_reason))
    return rows


def summary(series: Series, provenance: dict) -> dict:
    """summary.json of ``tipcli outline``."""
    s = series.settings
    L, T, V = (series.unit(k) for k in ("length", "time", "speed"))
    frames = []
    for row in frame_rows(series):
        frames.append(dict(zip(FRAME_COLUMNS, row)))
    return {
        "kind": "outline",
        "units": series.units,
        "pixel_size": s.pixel_size, "interval": series.times.interval, "start": series.times.start,
        "settings": {"spacing_px": s.spacing, "tip": s.tip, "invert": s.invert, "contrast": s.contrast,
                     "depth": s.depth,
                     "segment_smoothing_px": SEGMENT_SMOOTHING, "ridge_smoothing_px": RIDGE_SMOOTHING,
                     "asymmetry_warning": ASYMMETRY_WARNING},
        "frames_total": len(series.frames), "frames_measured": len(series.measured),
        "frames": frames,
        "tip_speeds": [{"t": t, "speed": v} for t, v in series.speeds],
        "columns": {"obs.csv": {"t": T, "r": L, "z": L}, "speeds.csv": {"t": T, "speed": V},
                    "frames.csv": {"frame": "1", "page": "1", "t": T, "points": "1", "pole_x": "px", "pole_y": "px",
                                   "axis_angle": "deg", "radius": L, "depth": L, "asymmetry_rms": L,
                                   "asymmetry_max": L, "ridge_width": "px"}},
        "definitions": {
            "r, z": "the mean of the two sides of the wall's centre line: r from the axis, z along it from the pole "
                    "(0 at the pole, negative toward the base)",
            "asymmetry": "half the difference of the two sides (distance from the rays' centre at the tip, from the "
                         "axis along the shank); rms and largest over the outline",
            "tip speed": "the pole's advance along the series' mean axis between two measured frames over the time "
                         "between them, at the midpoint",
            "axis_angle": "direction from the base to the tip, counter-clockwise from the image's +x axis (y up)",
        },
        "notes": series.notes + asymmetry_notes(series),
        "provenance": {**provenance, "packages": {**provenance.get("packages", {}), **_image_packages()}},
    }


def _image_packages() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("scikit-image", "tifffile"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def write_outlines(series: Series, out, provenance: Optional[dict] = None, overlays: bool = True):
    """Write obs.csv, speeds.csv, frames.csv, summary.json and overlays/frame-NNNN.png (tables
    first) under the output policy; ``out``: a claimed OutputFolder or a path."""
    from ..output.writer import write_csv, write_folder, write_json

    if provenance is None:
        from ..extensions.provenance import provenance as current

        provenance = current()
    info = summary(series, provenance)
    px = series.settings.pixel_size

    def fill(stage: Path) -> list:
        rows = []
        for f in series.measured:
            o = f.outline
            rows += [(f.t, 0.0 if i == 0 else o.r[i] * px, o.z[i] * px) for i in range(len(o.r))]
        write_csv(stage / "obs.csv", OBS_COLUMNS, rows, info["columns"]["obs.csv"])  # headers name [unit]
        if series.speeds:
            write_csv(stage / "speeds.csv", ("t", "speed"), series.speeds, info["columns"]["speeds.csv"])
        write_csv(stage / "frames.csv", FRAME_COLUMNS, frame_rows(series), info["columns"]["frames.csv"])
        write_json(stage / "summary.json", info)
        if not overlays:
            return []
        problems = []
        (stage / "overlays").mkdir()
        for f in series.frames:
            name = f"overlays/frame-{f.index + 1:04d}.png"
            try:
                plot_overlay(f, series, stage / name)
            except Exception as exc:  # a figure that fails loses nothing else
                problems.append(f"{name}: {type(exc).__name__}: {exc}")
        if problems:
            write_json(stage / "summary.json", {**info, "output_problems": problems})
        return problems

    return write_folder(out, "outline", fill)


def plot_overlay(frame: FrameRecord, series: Series, path: Path) -> None:
    """The frame with the traced wall of both sides, the axis and the pole (or the reason it was
    refused), for checking by eye."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.patches
    import matplotlib.pyplot as plt

    from ..output.plots import literal

    h, w = frame.shape
    scale = min(8.0 / max(w, h), 0.05)  # inches per image pixel: at most 8 inches, 5 px at 100 dpi
    fig = plt.figure(figsize=(max(3.5, w * scale), max(3.5, h * scale) + 0.5))
    ax = fig.add_axes([0.02, 0.02, 0.96, 0.86])
    # the preview covers the frame's pixels (block-averaged ones, when the frame is large)
    k = max(1, int(math.ceil(max(h, w) / PREVIEW)))
    if frame.preview is not None:
        ax.imshow(frame.preview, cmap="gray", interpolation="nearest", vmin=0, vmax=255,
                  extent=(-0.5, frame.preview.shape[1] * k - 0.5, frame.preview.shape[0] * k - 0.5, -0.5))
    else:  # a contour read from a file: drawn on a dark ground, in its image's coordinates
        ax.add_patch(matplotlib.patches.Rectangle((-0.5, -0.5), w, h, color="0.15"))
    o = frame.outline
    if o is None:
        ax.set_title(literal(f"{frame.label}, t = {frame.t:g}: refused\n{frame.refused}"), fontsize=8,
                     color="firebrick", wrap=True)
    else:
        if o.region_contour is not None:
            ax.plot(o.region_contour[:, 0], o.region_contour[:, 1], "-", color="deepskyblue", lw=0.6, alpha=0.7)
        ax.plot(o.right[:, 0], o.right[:, 1], ".-", color="orange", ms=2.5, lw=0.8)
        ax.plot(o.left[:, 0], o.left[:, 1], ".-", color="magenta", ms=2.5, lw=0.8)
        depth = max(float(-o.z[-1]), 1.0)
        ends = np.array([o.pole + 0.25 * depth * o.direction, o.pole - 1.1 * depth * o.direction])
        ax.plot(ends[:, 0], ends[:, 1], "--", color="yellow", lw=0.8)
        ax.plot([o.pole[0]], [o.pole[1]], "+", color="red", ms=12, mew=1.5)
        px = series.settings.pixel_size
        L = "" if series.unit("length") == "1" else f" {series.unit('length')}"
        ax.set_title(literal(f"{frame.label}, t = {frame.t:g}: {len(o.r)} points, radius {o.radius * px:.3g}{L}, "
                             f"asymmetry {100 * o.asymmetry_max / o.radius:.1f}% (max)"), fontsize=8)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_axis_off()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ----------------------------------------------------------------------------- synthetic images


def _image_meridian(r, z, pixel_size: float) -> tuple[np.ndarray, np.ndarray]:
    """A meridian r(z) (pole first, length units) in px: (distance from the axis, depth below the pole)."""
    r, z = np.asarray(r, float), np.asarray(z, float)
    return r / pixel_size, (z[0] - z) / pixel_size


def _continued_straight(b: np.ndarray, depth: np.ndarray, far: float) -> tuple[np.ndarray, np.ndarray]:
    """A meridian (b, depth in px) with one more point ``far`` px beyond its end, along its last
    segment: the shank continued straight (out of the image)."""
    tb, td = b[-1] - b[-2], depth[-1] - depth[-2]
    norm = math.hypot(tb, td)
    return np.append(b, b[-1] + far * tb / norm), np.append(depth, depth[-1] + far * td / norm)


def render_micrograph(r, z, *, pixel_size: float, shape=(128, 128), pole=(64.0, 24.0), angle: float = -90.0,
                      blur: float = 1.5, wall: float = 1.0, background: float = 0.1, noise: float = 0.0,
                      rng=None, skew: float = 0.0, oversample: int = 4, open_end: bool = True) -> np.ndarray:
    """A synthetic micrograph of an outline (for tests and examples): the wall's centre line
    (both sides of the meridian r(z), pole first, in length units) as a thin bright line,
    blurred by a Gaussian of ``blur`` px, integrated over each pixel, on a ``background``, with
    Gaussian ``noise`` (its standard deviation). ``pole``: (x, y) in px; ``angle``: the
    direction the tip points, in degrees counter-clockwise from +x with y up (-90: down the
    image). ``skew``: the tip bent sideways (an asymmetric cell): each point within two radii of
    the pole moves across the axis by skew x radius x (1 - depth / (2 radius))^2. With
    ``open_end`` the shank is continued straight beyond the outline's end, out of the image
    (else the outline ends there: give one that comes back to the axis for a closed cell)."""
    from scipy.ndimage import gaussian_filter

    b, depth = _image_meridian(r, z, pixel_size)
    if open_end:
        b, depth = _continued_straight(b, depth, 2.0 * max(shape))
    a = math.radians(angle)
    u = np.array([math.cos(a), -math.sin(a)])  # image x right, y down
    n = np.array([-u[1], u[0]])
    m = oversample
    fine = np.zeros((shape[0] * m, shape[1] * m))
    radius = float(np.max(b))
    for sign in (1.0, -1.0):
        side = sign * b + skew * radius * np.clip(1.0 - depth / (2.0 * radius), 0.0, None) ** 2
        seg = np.hypot(np.diff(side), np.diff(depth))
        count = np.maximum(1, np.ceil(seg / 0.05).astype(int))
        pts = [np.column_stack((np.linspace(side[i], side[i + 1], c, endpoint=False),
                                np.linspace(depth[i], depth[i + 1], c, endpoint=False), np.full(c, seg[i] / c)))
               for i, c in enumerate(count)]
        p = np.concatenate(pts)
        if sign < 0:
            p = p[1:]  # the pole's point once
        xy = np.asarray(pole)[None, :] - p[:, 1:2] * u[None, :] + p[:, 0:1] * n[None, :]
        # splat onto the fine grid (bilinear); fine pixel centres at (i + 0.5) / m - 0.5
        fx, fy = (xy[:, 0] + 0.5) * m - 0.5, (xy[:, 1] + 0.5) * m - 0.5
        x0, y0 = np.floor(fx).astype(int), np.floor(fy).astype(int)
        wx, wy = fx - x0, fy - y0
        for dx, dy, wgt in ((0, 0, (1 - wx) * (1 - wy)), (1, 0, wx * (1 - wy)), (0, 1, (1 - wx) * wy),
                            (1, 1, wx * wy)):
            xi, yi = x0 + dx, y0 + dy
            ok = (xi >= 0) & (yi >= 0) & (xi < fine.shape[1]) & (yi < fine.shape[0])
            np.add.at(fine, (yi[ok], xi[ok]), (wgt * p[:, 2])[ok])
    fine = gaussian_filter(fine, blur * m, mode="constant") * m * m  # line density per fine pixel to intensity
    img = fine.reshape(shape[0], m, shape[1], m).mean(axis=(1, 3))
    peak = 1.0 / (math.sqrt(2.0 * math.pi) * blur)  # the peak of a straight line blurred by ``blur``
    img = background + wall * img / peak
    if noise:
        rng = np.random.default_rng(0) if rng is None else rng
        img = img + noise * rng.standard_normal(img.shape)
    return img


def _cell_polygon(r, z, pixel_size, shape, pole, angle):
    """Image points (x, y) of a cell's outline, both sides of the meridian r(z) (pole first,
    length units), its shank continued straight far out of the image and closed there."""
    b, depth = _continued_straight(*_image_meridian(r, z, pixel_size), 3.0 * max(shape))
    a = math.radians(angle)
    u = np.array([math.cos(a), -math.sin(a)])
    n = np.array([-u[1], u[0]])
    side = np.concatenate((b[::-1], -b[1:]))
    dd = np.concatenate((depth[::-1], depth[1:]))
    return np.asarray(pole)[None, :] - dd[:, None] * u[None, :] + side[:, None] * n[None, :], u, n


def render_cell(r, z, *, pixel_size: float, shape=(128, 128), pole=(64.0, 24.0), angle: float = -90.0,
                blur: float = 1.5, cell: float = 1.0, background: float = 0.1, apex: float = 0.0,
                vacuoles: int = 0, speckle: float = 0.0, illumination: float = 0.0, photons: Optional[float] = None,
                noise: float = 0.0, rng=None, oversample: int = 4) -> np.ndarray:
    """A synthetic micrograph of a filled cell (for tests and examples): the region inside the
    outline (both sides of the meridian r(z), pole first, length units; the shank continued out
    of the image) at brightness ``cell`` on a ``background``, blurred by a Gaussian of ``blur``
    px and integrated over each pixel. ``apex``: the cytoplasm brighter by this fraction near
    the pole (a clear zone, falling off over one radius); ``vacuoles``: that many dark
    inclusions (a third as bright, half a radius across) down the shank, kept a third of a
    radius inside the edge; ``speckle``: a granular texture of the cytoplasm (relative
    spread, 1 px grains); ``illumination``: a brightness that varies by this fraction across
    the image (a ramp); ``photons``: Poisson (shot) noise with this many counts at brightness
    1 (the image is then in counts); ``noise``: Gaussian noise of this standard deviation.
    ``pole`` and ``angle`` as in render_micrograph."""
    from scipy.ndimage import gaussian_filter
    from skimage.draw import polygon

    rng = np.random.default_rng(0) if rng is None else rng
    m = oversample
    pts, u, nrm = _cell_polygon(r, z, pixel_size, shape, pole, angle)
    fy, fx = (pts[:, 1] + 0.5) * m - 0.5, (pts[:, 0] + 0.5) * m - 0.5
    inside = np.zeros((shape[0] * m, shape[1] * m))
    rr, cc = polygon(fy, fx, inside.shape)
    inside[rr, cc] = 1.0
    yy, xx = np.mgrid[0:shape[0] * m, 0:shape[1] * m]
    gx, gy = (xx + 0.5) / m - 0.5, (yy + 0.5) / m - 0.5  # image coordinates of the fine pixels
    radius = float(np.max(r)) / pixel_size
    level = np.full(inside.shape, cell)
    if apex:
        d = np.hypot(gx - pole[0], gy - pole[1])
        level *= 1.0 + apex * np.exp(-0.5 * (d / radius) ** 2)
    for k in range(vacuoles):
        depth = radius * (2.2 + 1.3 * k + 0.3 * rng.random())
        across = (rng.random() - 0.5) * 0.5 * radius  # within a quarter radius of the axis
        c = np.asarray(pole) - depth * u + across * nrm
        size = 0.5 * radius * (0.8 + 0.4 * rng.random())
        e = ((gx - c[0]) * u[0] + (gy - c[1]) * u[1]) ** 2 / (1.6 * size) ** 2 + \
            ((gx - c[0]) * nrm[0] + (gy - c[1]) * nrm[1]) ** 2 / (0.5 * size) ** 2
        level = np.where(e < 1.0, level / 3.0, level)
    if speckle:
        grains = gaussian_filter(rng.standard_normal(inside.shape), m)
        level *= np.clip(1.0 + speckle * grains / grains.std(), 0.05, None)
    fine = background + (level - background) * inside
    fine = gaussian_filter(fine, blur * m, mode="nearest")
    img = fine.reshape(shape[0], m, shape[1], m).mean(axis=(1, 3))
    if illumination:
        ramp = np.linspace(-0.5, 0.5, shape[1])[None, :] + 0.5 * np.linspace(-0.5, 0.5, shape[0])[:, None]
        img = img * (1.0 + illumination * ramp)
    if photons:
        img = rng.poisson(np.clip(img, 0, None) * photons).astype(float)
    if noise:
        img = img + noise * rng.standard_normal(img.shape)
    return img


def render_bright_field(r, z, *, pixel_size: float, shape=(128, 128), pole=(64.0, 24.0), angle: float = -90.0,
                        blur: float = 1.5, wall: float = 0.5, halo: float = 0.25, halo_offset: float = 3.0,
                        halo_blur: float = 2.5, background: float = 1.0, inside: float = 0.0, noise: float = 0.0,
                        rng=None) -> np.ndarray:
    """A synthetic bright-field micrograph (for tests and examples): the wall's centre line
    ``wall`` darker than a bright ``background``, blurred by ``blur`` px, with a bright halo
    (``halo`` brighter, ``halo_offset`` px outside the wall, blurred by ``halo_blur``) and the
    cell's inside ``inside`` darker than the background; Gaussian ``noise``."""
    r, z = np.asarray(r, float), np.asarray(z, float)
    line = render_micrograph(r, z, pixel_size=pixel_size, shape=shape, pole=pole, angle=angle, blur=blur, wall=1.0,
                             background=0.0)
    # the halo: the outline moved outward along its normal by halo_offset px
    tr, tz = np.gradient(r), np.gradient(z)
    norm = np.hypot(tr, tz)
    nr, nz = -tz / norm, tr / norm  # outward: away from the axis, toward +z at the pole
    nr[0], nz[0] = 0.0, 1.0
    off = halo_offset * pixel_size
    a = math.radians(angle)
    shifted = (pole[0] + halo_offset * math.cos(a), pole[1] - halo_offset * math.sin(a))  # the halo's pole
    ring = render_micrograph(r + off * nr, z + off * nz, pixel_size=pixel_size, shape=shape, pole=shifted, angle=angle,
                             blur=halo_blur, wall=1.0, background=0.0)
    img = background - wall * line + halo * ring
    if inside:
        img = img - inside * (render_cell(r, z, pixel_size=pixel_size, shape=shape, pole=pole, angle=angle,
                                          blur=blur, cell=1.0, background=0.0))
    if noise:
        rng = np.random.default_rng(0) if rng is None else rng
        img = img + noise * rng.standard_normal(img.shape)
    return img
