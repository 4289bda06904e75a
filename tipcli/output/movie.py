"""growth.gif: the growing cell as a movie, one frame per recorded outline, the growth zone
coloured by the wall extensibility along it (the ``extensibility`` of ``[output] fields``).

Written with matplotlib's PillowWriter (Pillow is a dependency of matplotlib); ``growth.mp4`` as
well where matplotlib finds ffmpeg. Made on request: ``tipcli run ... --movie``, ``tipcli movie
RUN_DIR`` (``tipcli.output.results.make_movie``) for a run already written, ``Result.movie()`` from Python.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

MOVIE_FILE = "growth.gif"
MP4_FILE = "growth.mp4"
FRAME_HEIGHT = 5.0  # inches; the width follows the cell's extent (and the colour bar)
FRAME_DPI = 96
FPS = 4


@dataclass
class MovieData:
    """What the movie shows: per frame (time, r, z, growth points, extensibility along the growth
    zone or None), the units (length, time, stress) and the scenario's name."""

    name: str
    frames: list
    units: dict
    physical: bool


def _extensibility_at(fields: dict, t: float, n: int) -> Optional[np.ndarray]:
    """The recorded extensibility at time ``t`` along its ``n`` growth-zone points, or None."""
    if not fields or "extensibility" not in fields:
        return None
    times = np.asarray(fields["t"], dtype=float)
    hit = np.flatnonzero(np.isclose(times, t, rtol=1e-12, atol=0.0))
    if hit.size == 0:
        return None
    values = np.asarray(fields["extensibility"][hit[0]], dtype=float)
    values = values[np.isfinite(values)]
    return values if len(values) == n else None


def movie_data(built, result) -> MovieData:
    """The movie's data of a finished run."""
    sc = built.scenario
    frames = [(float(x.time), np.asarray(x.r), np.asarray(x.z), int(x.growth_points),
               _extensibility_at(result.fields, x.time, int(x.growth_points))) for x in result.snapshots]
    return MovieData(str(sc.name), frames, {k: sc.unit(k) for k in ("length", "time", "stress")}, bool(sc.physical))


def movie_data_of(result, growth_points: dict) -> MovieData:
    """The movie's data of a run read back (``tipcli.open``): its outlines, ``growth_points``
    (time -> points of the growth zone, from outline.csv) and its recorded fields."""
    u = result.units
    frames = []
    for t, r, z in result.outlines:
        n = int(growth_points.get(t, len(r))) or len(r)
        frames.append((float(t), np.asarray(r), np.asarray(z), n, _extensibility_at(result.fields, t, n)))
    name = str((result.summary.get("scenario") or {}).get("name", "run"))
    return MovieData(name, frames, {k: u.get(k, "1") for k in ("length", "time", "stress")},
                     u.get("length", "1") != "1")


def _suffix(unit: str) -> str:
    return f" ({unit})"


def _extensibility_label(data: MovieData) -> str:
    if not data.physical:
        return "extensibility (1)"
    return f"extensibility (1/({data.units['stress']} {data.units['time']}))"


def frames_figure(data: MovieData):
    """The movie's figure and a function ``draw(k)`` that shows frame ``k`` on it (the axes fixed
    over the whole run, so the outline is seen to move)."""
    import matplotlib
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.cm import ScalarMappable
    from matplotlib.figure import Figure

    frames = data.frames
    r_max = max(float(np.max(np.abs(r))) for _, r, _, _, _ in frames)
    z_lo = min(float(np.min(z)) for _, _, z, _, _ in frames)
    z_hi = max(float(np.max(z)) for _, _, z, _, _ in frames)
    pad = 0.05 * max(2 * r_max, z_hi - z_lo, 1e-300)
    ext = [e for *_, e in frames if e is not None]
    lo = min(float(np.min(e)) for e in ext) if ext else 0.0
    hi = max(float(np.max(e)) for e in ext) if ext else 1.0
    norm = Normalize(lo, hi if hi > lo else lo + max(abs(lo), 1.0) * 1e-6)
    cmap = matplotlib.colormaps["plasma"]
    left, right, bottom, top = 0.75, 1.45, 0.55, 0.45  # inches around the axes
    height = FRAME_HEIGHT - bottom - top
    width = float(np.clip(height * (2 * (r_max + pad)) / (z_hi - z_lo + 2 * pad), 1.5, 8.0))
    size = (round((width + left + right) * FRAME_DPI / 2) * 2 / FRAME_DPI, FRAME_HEIGHT)  # even pixels (mp4)
    fig = Figure(figsize=size)
    W = size[0]
    ax = fig.add_axes((left / W, bottom / FRAME_HEIGHT, width / W, height / FRAME_HEIGHT))
    L, T = _suffix(data.units["length"]), data.units["time"]
    if ext:
        cax = fig.add_axes(((left + width + 0.25) / W, 0.2, 0.15 / W, 0.6))
        fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax, label=_extensibility_label(data))
    first = frames[0]

    def draw(k: int) -> None:
        t, r, z, n, e = frames[k]
        ax.clear()
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(-r_max - pad, r_max + pad)
        ax.set_ylim(z_lo - pad, z_hi + pad)
        for sign in (1, -1):
            ax.plot(sign * first[1], first[2], color="0.8", lw=0.8)  # where the cell started
            ax.plot(sign * r[n - 1:], z[n - 1:], color="0.35", lw=1.6)  # the shank
            pts = np.column_stack((sign * r[:n], z[:n]))
            segs = np.stack((pts[:-1], pts[1:]), axis=1)
            if e is not None:
                lc = LineCollection(segs, cmap=cmap, norm=norm, linewidths=3.0, capstyle="round")
                lc.set_array(0.5 * (e[:-1] + e[1:]))
            else:
                lc = LineCollection(segs, colors="tab:orange", linewidths=3.0, capstyle="round")
            ax.add_collection(lc)
        ax.set_xlabel(f"r{L}")
        ax.set_ylabel(f"z{L}")
        time = f"t = {t:.3g}" + ("" if T == "1" else f" {T}")
        ax.set_title(f"{data.name}: {time}".replace("$", r"\$"), fontsize=10)

    return fig, draw


def write_movie(data: MovieData, path: Path) -> Path:
    """growth.gif at ``path`` (and growth.mp4 beside it where ffmpeg is available); one frame per
    recorded outline."""
    from matplotlib.animation import FFMpegWriter, PillowWriter

    if not data.frames:
        raise ValueError("no recorded outline to show")
    fig, draw = frames_figure(data)
    path = Path(path)
    writers = [(PillowWriter(fps=FPS), path)]
    if FFMpegWriter.isAvailable():
        writers.append((FFMpegWriter(fps=FPS), path.with_name(MP4_FILE)))
    for writer, target in writers:
        partial = target.with_name(f".{target.stem}.partial{target.suffix}")  # never a half-written movie
        try:
            with writer.saving(fig, str(partial), FRAME_DPI):
                for k in range(len(data.frames)):
                    draw(k)
                    writer.grab_frame()
            partial.replace(target)
        finally:
            partial.unlink(missing_ok=True)
    return path
