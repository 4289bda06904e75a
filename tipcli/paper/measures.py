"""Shape numbers of a run's final meridian, shared by the figures of steady tips (8, 9), and the
pole curvature of every recorded outline (10A, 10C, 10D). Lengths in the scenario's units."""
from __future__ import annotations

import numpy as np

DOME = 0.75  # the curvature of "the dome" is judged over x = s / s_N <= DOME (beyond, it falls to the shank)


def dome_measures(profile: dict) -> dict:
    """Shape numbers of a final meridian: ``aspect`` (dome height / radius at the end of the
    growth zone; 1 for a hemisphere), ``peak_x`` (where kappa_s peaks, x = s / s_N),
    ``curvature_centroid`` (the mean x weighted by kappa_s: where the turning of the outline
    lies), ``pole_curvature``, ``curvature_cv`` (std / mean of kappa_s over x <= DOME) and
    ``curvature_range`` (max / min there)."""
    s, r, z, k = (np.asarray(profile[n], dtype=float) for n in ("s", "r", "z", "kappa_s"))
    x = s / s[-1]
    dome = x <= DOME + 1e-9

    def integral(y):
        return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(s)))

    weight = integral(k)
    return {"aspect": float((z[0] - z[-1]) / r[-1]), "peak_x": float(x[int(np.argmax(k))]),
            "curvature_centroid": integral(x * k) / weight,
            "pole_curvature": float(k[0]), "curvature_cv": float(np.std(k[dome]) / np.mean(k[dome])),
            "curvature_range": float(np.max(k[dome]) / np.min(k[dome]))}


def pole_curvatures(res) -> tuple:
    """(times, pole curvature, growth-zone end radius) of each recorded outline of a run."""
    from ..core.geometry import three_point_curvature

    t, k, r_end = [], [], []
    for snap in res.run.snapshots:
        n = snap.growth_points
        t.append(snap.time)
        k.append(float(three_point_curvature(snap.r[:n], snap.z[:n])[0]))
        r_end.append(float(snap.r[n - 1]))
    return np.array(t), np.array(k), np.array(r_end)
