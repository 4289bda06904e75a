"""The tracer's own bias on a model's outlines: the ground of a simulation-based correction of
outlines traced from micrographs (``tipcli outline``).

An outline traced from a blurred image is not the wall's centre line where the line bends
faster than the blur resolves: the simulated cell's outline turns by 12 to 16 degrees at a
point where the growth zone meets the shank (the zone's end tangent against the shank it has
laid down), and the blur rounds that corner off, in every frame alike (docs/fitting.md,
``benchmarks/bench_outline_bias.py``). No tracing of the image can give the corner back, but
the bias can be simulated: each simulated outline is drawn as the series' frame at that time
was (the frame's pole, axis and ridge width, the series' pixel size; a bright line blurred by
a Gaussian, without noise), traced by the same code, and each traced point's signed distance
from the outline it was drawn from is the tracer's bias there.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import numpy as np

from .distances import outline_spline

WALL_CONTRASTS = ("bright-wall", "dark-wall")  # a wall drawn as a line: what render_micrograph draws
DENSE = 600   # points of the drawn outline


def imaging(obs_file) -> Optional[dict]:
    """How the outlines of ``obs_file`` were traced, from the ``summary.json`` that ``tipcli
    outline`` writes beside it: {"pixel_size", "spacing_px", "frames": {t: (pole_x, pole_y,
    axis_angle, ridge_width)}} for its measured frames of a wall drawn as a line; None when
    there is no such summary (outlines not traced by tipcli, or a filled cell's)."""
    path = Path(obs_file).parent / "summary.json"
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(info, dict) or info.get("kind") != "outline":
        return None
    frames = {}
    for f in info.get("frames", []):
        if f.get("status") == "measured" and f.get("contrast") in WALL_CONTRASTS:
            frames[float(f["t"])] = (float(f["pole_x"]), float(f["pole_y"]), float(f["axis_angle"]),
                                     float(f["ridge_width"]))
    if not frames:
        return None
    return {"pixel_size": float(info["pixel_size"]), "spacing_px": float(info["settings"]["spacing_px"]),
            "frames": frames}


def dense_outline(r: np.ndarray, z: np.ndarray, zone: int, count: int = DENSE) -> np.ndarray:
    """Points (r, z) along a simulated outline as the fit measures distances to it
    (``distances.signed_distances``): the growth zone's spline, mirrored at the pole, then the
    shank's from the zone's end (without a near-double first point); the corner between them
    kept."""
    zone_spline, u_zone, *_ = outline_spline(r[:zone], z[:zone])
    parts = [zone_spline(np.linspace(0.0, u_zone, max(2, int(count * 0.5))))]
    sr, sz = r[zone - 1:], z[zone - 1:]
    if len(sr) >= 3:
        seg = np.hypot(np.diff(sr), np.diff(sz))
        if len(sr) > 3 and seg[0] < 0.5 * float(np.median(seg[1:])):
            sr, sz = np.delete(sr, 1), np.delete(sz, 1)
        shank_spline, u_shank, *_ = outline_spline(sr, sz, mirror=False)
        parts.append(shank_spline(np.linspace(0.0, u_shank, max(2, count - len(parts[0])))[1:]))
    elif len(sr) == 2:
        parts.append(np.array([[sr[1], sz[1]]]))
    pts = np.concatenate(parts)
    pts[0, 0] = 0.0
    return pts


def model_bias(outlines: dict, info: dict, distances) -> dict:
    """The tracer's bias on simulated outlines: {t: (depth below the pole, bias)} (length units,
    bias positive where the traced point lies outside), for each time of ``outlines`` ({t: (r,
    z, zone points)}) that has a frame in ``info`` (``imaging``). ``distances(r_sim, z_sim, r,
    z, zone)`` gives signed distances as the fit's misfit does (``Problem.distances`` with its
    alignment, returning (distances, shift))."""
    from ..analysis.micrographs import RIDGE_SMOOTHING, FrameRefused, Settings, measure_frame, render_micrograph

    px = info["pixel_size"]
    out = {}
    for t, (pole_x, pole_y, angle, width) in info["frames"].items():
        if t not in outlines:
            continue
        r, z, zone = outlines[t]
        dense = dense_outline(np.asarray(r, float), np.asarray(z, float), int(zone))
        # the blur of the wall's line: the ridge's width less the tracer's own smoothing and the pixel's
        blur = math.sqrt(max(width ** 2 - RIDGE_SMOOTHING ** 2 - 1.0 / 12.0, 0.25))
        reach = float(np.ptp(dense[:, 1]) + np.max(dense[:, 0])) / px + 20.0
        shape = (int(math.ceil(pole_y + reach)), int(math.ceil(pole_x + reach)))
        img = render_micrograph(dense[:, 0], dense[:, 1], pixel_size=px, shape=shape, pole=(pole_x, pole_y),
                                angle=angle, blur=blur, background=0.15)
        try:
            o = measure_frame(img, Settings(pixel_size=px, spacing=info["spacing_px"], contrast="bright-wall"))
        except FrameRefused:
            continue
        rt, zt = o.r * px, o.z * px
        d, _ = distances(r, z, rt, zt + (float(z[0]) - float(zt[0])), zone)
        out[t] = (-zt, np.asarray(d, float))
    return out


def bias_at(obs, bias: dict) -> np.ndarray:
    """The bias (``model_bias``) at each observed outline point of ``obs`` (``Observations``),
    interpolated in its depth below its outline's first point (the pole); 0 at a time without
    an estimate."""
    at = np.zeros(len(obs.t))
    for tk in obs.times:
        sel = np.flatnonzero(obs.t == tk)
        if float(tk) in bias and len(sel):
            depth, b = bias[float(tk)]
            at[sel] = np.interp(obs.z[sel][0] - obs.z[sel], depth, b)
    return at


def tracing_check(problem, x: np.ndarray, jac: np.ndarray, sim) -> Optional[dict]:
    """How far the estimate would move were the tracer's bias on the fitted model's outlines
    taken off the observed points (``model_bias`` at the optimum's run ``sim``): one
    Gauss-Newton step, dx = J^+ (w b) (b the bias at each point, w its weight). None when the
    outlines were not traced by ``tipcli outline`` from a wall's line (no ``summary.json``
    beside them), scikit-image is missing, or no frame could be drawn and traced again."""
    info = imaging(problem.obs.file) if problem.obs.file else None
    if info is None:
        return None
    from ..analysis.micrographs import ImagesMissing

    try:
        bias = model_bias(sim.outlines, info, lambda r, z, ro, zo, zone: problem.distances(r, z, ro, zo, None, zone))
    except ImagesMissing:  # outlines traced elsewhere and copied here, without the images extra
        return None
    if not bias:
        return None
    at = bias_at(problem.obs, bias)
    wl, wv = problem.weights()
    dx = np.linalg.lstsq(jac, np.concatenate((at * wl, np.zeros(len(wv)))), rcond=None)[0]
    px = info["pixel_size"]
    return {"shift": dx.tolist(), "frames": len(bias), "largest_bias_px": float(np.max(np.abs(at)) / px),
            "rms_bias_px": float(np.sqrt(np.mean(at ** 2)) / px)}
