"""Where the solution is not smooth (MODEL.md section 10), and why.

A global polynomial basis converges only algebraically where the shape has a kink in a derivative,
and an explicit re-mesh by cubic splines loses order there too. The places are known from the
scenario and the state: a property profile's kink or the edge of its support (found on the profile
itself, so that tables and plugins count as well as the built-in profiles), a kink at the pole of
a profile whose slope there is not zero (its mirror image has a corner), a yield front (where the
effective stress crosses the yield stress: the strain rates' slope jumps), a yield jump (kappa_s
across the gap of curvatures at which the wall rests, ``yield_jumps``), and a neck (negative
meridional curvature, steep where it forms at a support edge).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .constitutive import yield_curvatures

YIELD_FRONT = "yield front"
PROFILE_KINK = "profile kink"
SUPPORT_EDGE = "support edge"
POLE_KINK = "kink at the pole"
NECK = "neck"
OUTLINE_JUMP = "curvature jump"  # of the initial outline (a dome's edge inside the zone)
YIELD_JUMP = "yield jump"  # kappa_s across the resting gap between the wall's two yield curvatures
YIELD_CAUSES = (YIELD_FRONT, YIELD_JUMP)  # the places a yield stress makes

SAMPLES = 4001       # points of [0, 1] a profile is examined on
SPIKE_RATIO = 8.0    # a finite difference this much above its neighbours' marks a jump in a derivative
NEIGHBOUR = 4        # how many samples away the neighbours are
NECK_REACH = 0.1     # how far (in x) from a profile's break a neck counts as formed by it
NECK_CURVATURE = 0.1  # a meridional curvature below -this x its largest magnitude is a neck
POLE_SLOPE = 1e-2    # |dp/dx| at the pole, relative to its largest |dp/dx|, that makes a corner of the mirror image
JUMP_SPACINGS = 3    # kappa_s crossing the wall's resting gap within this many spacings is a yield jump


@dataclass(frozen=True)
class Place:
    """One place where the solution is not smooth: arc length s, x = s / s_N, time t, the cause
    and what has it (a property's name, or the state)."""

    s: float
    x: float
    t: float
    cause: str
    what: str = ""

    def describe(self) -> str:
        owner = f" of the {self.what}" if self.what else ""
        return f"{self.cause}{owner} at s = {self.s:.4g} (x = s/s_N = {self.x:.3f}), t = {self.t:.4g}"


def profile_breaks(values: np.ndarray) -> list[tuple[float, str]]:
    """(x, cause) of the jumps in a profile's value, slope or curvature, from its samples on
    ``SAMPLES`` uniform points of [0, 1]: a second or third difference far above those a few samples
    either side (a smooth profile's differences change gradually), and a nonzero slope at the pole."""
    p = np.asarray(values, dtype=float)
    n = len(p)
    h = 1.0 / (n - 1)
    span = float(np.ptp(p))
    if not np.all(np.isfinite(p)) or span == 0.0:
        return []
    out: list[tuple[float, str]] = []
    slopes = np.abs(np.diff(p)) / h
    if abs((-3 * p[0] + 4 * p[1] - p[2]) / (2 * h)) > POLE_SLOPE * slopes.max():
        out.append((0.0, POLE_KINK))
    for order, cause in ((2, PROFILE_KINK), (3, SUPPORT_EDGE)):
        d = np.abs(np.diff(p, order))
        k = NEIGHBOUR
        if len(d) <= 2 * k + 1:
            continue
        mid = d[k:-k]
        around = np.maximum(d[:-2 * k], d[2 * k:])
        spikes = np.flatnonzero((mid > SPIKE_RATIO * around) & (mid > 1e-12 * span))
        groups = np.split(spikes, np.flatnonzero(np.diff(spikes) > 2 * k) + 1) if len(spikes) else []
        for g in groups:
            i = int(g[np.argmax(mid[g])]) + k
            x = (i + 0.5 * order) * h
            if 0.0 < x < 1.0 - 2 * h and not any(abs(x - x0) < 4 * NEIGHBOUR * h for x0, _ in out):
                out.append((float(x), cause))
    return sorted(out)


def property_places(model, s_n: float, times) -> list[Place]:
    """The kinks and support edges of the model's property profiles on [0, s_N] at ``times``
    (a place found at several times is given once, at the first)."""
    x = np.linspace(0.0, 1.0, SAMPLES)
    s = x * s_n
    fields = [("extensibility", model.extensibility)]
    if model.hill is not None:
        fields += list(zip(("F", "G", "H"), model.hill))
    elif model.flow_coupling is not None:
        fields.append(("flow coupling", model.flow_coupling))
    if model.yield_stress is not None:
        fields.append(("yield stress", model.yield_stress))
    out: list[Place] = []
    for name, fn in fields:
        seen: list[float] = []
        for t in times:
            try:
                raw = fn.fn(s, t, s_n, None) if hasattr(fn, "fn") and hasattr(fn, "time_constant") else fn(s, t, s_n)
            except Exception:  # a profile that needs the shape: not examined here
                break
            values = np.broadcast_to(np.asarray(raw, dtype=float), s.shape)
            for xb, cause in profile_breaks(values):
                if any(abs(xb - x0) < 0.01 for x0 in seen):
                    continue
                seen.append(xb)
                out.append(Place(s=xb * s_n, x=xb, t=float(t), cause=cause, what=name))
    return out


def state_places(ev, s: np.ndarray, t: float) -> list[Place]:
    """The yield fronts, yield jumps and necks of one evaluated state on its grid ``s``."""
    s = np.asarray(s, dtype=float)
    s_n = float(s[-1])
    out: list[Place] = []
    ys = np.broadcast_to(np.asarray(ev.yield_stress, dtype=float), s.shape)
    ext = np.broadcast_to(np.asarray(ev.extensibility, dtype=float), s.shape)
    if np.any(ys > 0):
        g = np.asarray(ev.rates.effective_stress, dtype=float) - ys
        flows = ext > 0
        for i in np.flatnonzero((np.sign(g[:-1]) != np.sign(g[1:])) & flows[:-1] & flows[1:]):
            w = g[i] / (g[i] - g[i + 1]) if g[i] != g[i + 1] else 0.5
            sf = float(s[i] + w * (s[i + 1] - s[i]))
            out.append(Place(s=sf, x=sf / s_n, t=t, cause=YIELD_FRONT, what="wall"))
    out.extend(yield_jumps(ev, s, t))
    k = np.asarray(ev.geom.kappa_s, dtype=float)
    i = 1 + int(np.argmin(k[1:-1])) if len(k) > 2 else 0
    if k[i] < -NECK_CURVATURE * np.max(np.abs(k)):
        out.append(Place(s=float(s[i]), x=float(s[i]) / s_n, t=t, cause=NECK, what=f"outline, kappa_s = {k[i]:.3g}"))
    return out


def yield_jumps(ev, s: np.ndarray, t: float) -> list[Place]:
    """Where kappa_s crosses the wall's resting gap (``constitutive.yield_curvatures``) within
    JUMP_SPACINGS spacings: from a node below the gap to one above it (or back), the nodes between
    (if any) in it, at the largest step between neighbours there. Both sides flow at their yield
    curvature: one stretching circumferentially, the other contracting. It is a front of Stefan's
    kind whose latent range is the gap (docs/model.md section 14), which a fixed grid smears over
    a spacing (an rms error of order h^(1/2))."""
    s = np.asarray(s, dtype=float)
    ys = np.broadcast_to(np.asarray(ev.yield_stress, dtype=float), s.shape)
    ext = np.broadcast_to(np.asarray(ev.extensibility, dtype=float), s.shape)
    if not np.any(ys > 0) or len(s) < 3:
        return []
    k = np.asarray(ev.geom.kappa_s, dtype=float)
    lower, upper = yield_curvatures(ev.wall, ev.geom.kappa_theta, ev.turgor, ev.thickness, ys)
    with np.errstate(invalid="ignore"):
        side = np.where(k < lower, -1, np.where(k > upper, 1, 0))  # 0: in the gap, or no gap (NaN)
        side[~np.isfinite(lower) | (ext <= 0)] = 2  # no gap, or a wall that cannot flow: no phase
    s_n = float(s[-1])
    out = []
    for i in np.flatnonzero(np.abs(side) == 1):
        beyond = np.flatnonzero(side[i + 1:i + 1 + JUMP_SPACINGS] != 0)  # the first node out of the gap
        j = i + 1 + int(beyond[0]) if len(beyond) else None
        if j is None or side[j] != -side[i]:
            continue
        m = i + int(np.argmax(np.abs(np.diff(k[i:j + 1]))))
        sj = 0.5 * float(s[m] + s[m + 1])
        what = f"wall (kappa_s {k[i]:.3g} to {k[j]:.3g} across its resting gap {lower[m]:.3g} to {upper[m]:.3g})"
        out.append(Place(s=sj, x=sj / s_n, t=t, cause=YIELD_JUMP, what=what))
    return out


def outline_places(jumps, s_n: float) -> list[Place]:
    """The initial outline's own curvature jumps (arc lengths ``jumps`` inside the zone), at t = 0.
    Where the wall flows the shape equation smooths such a jump out at once, but a run remembers
    how well its start resolved it: the final state's smoothness does not show that error."""
    return [Place(s=float(j), x=float(j) / s_n, t=0.0, cause=OUTLINE_JUMP, what="initial outline") for j in jumps]


def places(model, ev, s: np.ndarray, t: float, times: Optional[tuple] = None) -> list[Place]:
    """Every place where the solution of this state is not smooth: the profiles' (at ``times``,
    default t) and the state's own (yield fronts; a neck where it forms at a profile's break)."""
    s_n = float(np.asarray(s)[-1])
    props = property_places(model, s_n, times or (t,))
    # A neck is a place of its own only where it forms at a profile's break (a smooth neck, like
    # the one a tip initiating on a sphere makes, is resolved as any smooth shape is).
    own = [p for p in state_places(ev, s, t)
           if p.cause != NECK or any(abs(p.x - q.x) < NECK_REACH and q.x > 0.0 for q in props)]
    return props + own
