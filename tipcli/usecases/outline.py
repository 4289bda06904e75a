"""``tipcli outline`` and ``tipcli.outline``: meridian outlines and tip speeds from micrographs
(or from contours traced elsewhere), in the format fit and infer read."""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

from ..analysis import contours
from ..analysis import micrographs as mg
from ..common.errors import CommandError
from ..common.names import check_name
from .common import Messages, PathLike, claimed, interrupted, messages_or_quiet, quantity, write_into


def _checked_times(interval, start, physical: bool) -> None:
    """A plain number of minutes from someone who meant seconds is 60 times off: a unit is asked for."""
    for option, text in (("--interval", interval), ("--start", start)):
        try:
            plain = float(text) if text is not None else None
        except ValueError:
            plain = None
        if physical and plain not in (None, 0.0):
            raise CommandError(f"{option} {text}: give the unit, e.g. '{text} s' or '{text} min' (a plain number is "
                               "taken only with --units nondimensional)")


def _checked_sources(images: list, contour, pixel_size, out) -> None:
    if out is not None and out != "default" and Path(out).suffix.lower() == ".csv":
        raise CommandError(f"--out {out}: give a folder; obs.csv (for tipcli fit --data) is written into it")
    if contour is not None and images:
        raise CommandError("give images or --contour FILE, not both")
    if contour is None and not images:
        raise CommandError("give the micrographs (IMAGES), or --contour FILE for outlines traced elsewhere")
    if contour is None and pixel_size is None:
        raise CommandError("--pixel-size: give the length of one pixel, e.g. '0.1 um'")


def outline_name(images: list) -> str:
    """The default name of an outline folder: one file's stem, else the images' folder's name."""
    if len(images) == 1 and not images[0].is_dir():
        return images[0].stem
    if len(images) == 1:
        return images[0].resolve().name
    return images[0].resolve().parent.name


def _frame_reporter(contour, messages: Messages):
    """Says each refused frame, and the contrast found (once, and again when it changes)."""
    said = {"contrast": None}

    def on_frame(rec):
        if rec.refused:
            messages.err(f"refused: {rec.label} (frame {rec.index + 1}, t = {rec.t:g}): {rec.refused}")
        elif contour is None and rec.outline.contrast != said["contrast"]:
            said["contrast"] = rec.outline.contrast
            why = "" if rec.outline.contrast_reason == "given" else f": {rec.outline.contrast_reason}"
            messages.err(f"contrast: {rec.outline.contrast} from {rec.label} (frame {rec.index + 1}){why}")

    return on_frame


def _measured(images, contour, settings, dt, t0, units, px_given: bool, strict: bool, messages: Messages):
    on_frame = _frame_reporter(contour, messages)
    try:
        if contour is not None:
            series = contours.measure_contours(Path(contour), settings, interval=dt, start=t0 or 0.0, units=units,
                                               pixel_size_given=px_given, on_frame=on_frame)
        else:
            series = mg.measure_series(images, settings, interval=dt, start=t0 or 0.0, units=units,
                                       on_frame=on_frame)
    except mg.MicrographError as exc:
        raise CommandError(str(exc)) from None
    except KeyboardInterrupt as exc:
        raise interrupted("reading the micrographs", exc) from None
    refused = [f for f in series.frames if f.refused]
    if not series.measured:
        raise CommandError(f"no frame could be measured ({len(refused)} refused); nothing was written")
    if strict and refused:
        raise CommandError(f"--strict: {len(refused)} of {len(series.frames)} frames refused; nothing was written")
    for note in series.notes + mg.asymmetry_notes(series):
        messages.note(note)
    return series


# long for its numpydoc docstring (55 lines); its code is 24 lines
def outline(images: Sequence[PathLike] = (), *, pixel_size=None, interval=None, start=None,
            units: str = "um-MPa-min", tip: str = "auto", spacing: float = 2.0, depth=None, invert: bool = False,
            contrast: str = "auto", contour: Optional[PathLike] = None, strict: bool = False,
            overlays: bool = True, out="default", overwrite: bool = False, messages: Optional[Messages] = None):
    """Meridian outlines and tip speeds of a time series of micrographs (``tipcli outline``).

    Written into ``out``: obs.csv, speeds.csv, frames.csv, summary.json and overlays/. Lengths
    and times are quantities ("0.1 um", "10 s") or, with ``units="nondimensional"``, numbers.

    Parameters
    ----------
    images : sequence of str or Path, optional
        Micrographs in time order: PNG or TIFF files (a multi-page TIFF is a stack of frames), or
        a folder of them. None with ``contour``.
    pixel_size : float or str, optional
        The length of one pixel ("0.1 um"); with ``contour``, needed when its x, y are in pixels.
    interval : float or str, optional
        The time between frames ("10 s"; needed for more than one frame).
    start : float or str, optional
        The time of the first frame (default 0).
    units : {"um-MPa-min", "nondimensional"}, optional
        The units of the lengths and times.
    tip : {"auto", "up", "down", "left", "right"}, optional
        The image direction the tip points.
    spacing : float, optional
        Pixels between the outline points written.
    depth : float or str, optional
        Write the outline down to this depth below the pole (a length; default: as far as the
        wall is seen).
    invert : bool, optional
        The wall is darker than the background (the same as ``contrast="dark-wall"``).
    contrast : {"auto", "bright-wall", "dark-wall", "bright-cell", "dark-cell"}, optional
        What the images show.
    contour : str or Path, optional
        Outlines traced elsewhere, read instead of images (a CSV or text table of x, y, or an
        ImageJ ROI file).
    strict : bool, optional
        Refuse the whole series (nothing written) when any frame is refused.
    overlays : bool, optional
        Also the overlay PNG of each frame.
    out : str or Path, optional
        The folder ("default": runs/<name>-outline/).
    overwrite : bool, optional
        Replace an earlier result in ``out``.
    messages : Messages, optional
        Where notes and refused frames are said.

    Returns
    -------
    tipcli.analysis.micrographs.Series
        The measured series; ``written``: its folder.

    Raises
    ------
    CommandError
        For options refused, images that cannot be read, or no frame measured.
    Interrupted
        For Ctrl-C.
    """
    messages = messages_or_quiet(messages)
    physical = units == "um-MPa-min"
    images = [Path(p) for p in images or ()]
    _checked_sources(images, contour, pixel_size, out)
    _checked_times(interval, start, physical)
    px = quantity(pixel_size, "length", physical, "--pixel-size")
    dt = quantity(interval, "time", physical, "--interval")
    t0 = quantity(start, "time", physical, "--start")
    max_depth = quantity(depth, "length", physical, "--depth")
    try:
        mg.require_images()
    except mg.ImagesMissing as exc:
        raise CommandError(f"tipcli outline: {exc}") from None
    settings = mg.Settings(pixel_size=px if px is not None else 0.0, spacing=spacing, tip=tip, invert=invert,
                           depth=max_depth, contrast=contrast)
    folder_name = Path(contour).stem if contour is not None else outline_name(images)
    if check_name(folder_name, "name"):
        folder_name = "micrographs"
    with claimed(None if out == "default" else out, Path("runs") / f"{folder_name}-outline", "outline",
                 overwrite) as folder:
        series = _measured(images, contour, settings, dt, t0, units, px is not None, strict, messages)
        series.written = write_into(folder, lambda f: mg.write_outlines(series, f, overlays=overlays), messages)
        series.problems = list(folder.problems)
    return series
