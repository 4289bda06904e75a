"""Spectral elements in s with their boundaries where a property profile's support ends.

A global Chebyshev basis converges only algebraically where the shape is not smooth (MODEL.md
section 10). Where a property profile has the edge of its support (a ``cos2`` window: the profile
is exactly constant on one side, its second derivative jumps), and the profile does not change
in time on a zone of fixed length, the place is fixed in x = s / s_N. This module puts an element
boundary there: piecewise Chebyshev collocation on [0, b_1], [b_1, b_2], ..., [b_k, 1], the first
element on the half-Chebyshev points of ``chebyshev.half_chebyshev`` (the pole exact by
symmetry), the others on Chebyshev-Lobatto points. The unknowns are the slopes q = s_N kappa_s at
the nodes, as in the global scheme (``spectral.ShapeEquations``); phi is their integral, so the
outline is continuous and has no corner at an element boundary.

Three kinds of boundary, by what the wall and the profile do there (docs/model.md section 14):

- ``PATCHED``: the wall flows at the boundary (the extensibility is not zero there). The shape
  equation is a diffusion of the curvature on both sides, its coefficients continuous with their
  slope (a support edge: the profile and its slope are continuous, its curvature jumps), so
  kappa_s and d kappa_s/ds are continuous and only d^2 kappa_s/ds^2 jumps. The boundary node
  carries no equation of its own: its q follows from the continuity of dq/dx (patching).
- ``UPWIND``: the extensibility vanishes at the boundary and beyond it (a support that ends inside
  the zone). The diffusion vanishes there on both sides and the shape beyond is carried by the
  wall's flow relative to the frame, u = V_s - W = integral_0^s eps_s: kappa_s is continuous,
  its slope jumps. The boundary node takes the shape equation of the side the wall comes from.

- ``KINKED``: a kink in a profile's slope (the profile continuous) where the wall flows on both
  sides. d phi/dt, and so dV_n/ds, stays continuous while the properties' slope jumps, so
  kappa_s is continuous and its slope jumps by what that asks; the boundary node's q is set by
  that jump (``kink_offsets``; the jump itself is ``spectral.ElementShapeEquations._kink_jumps``).

- ``JUMP``: kappa_s itself may jump (two nodes at one place, ``SplitChebyshev``), each node with
  its own element's equation; for places where the curvature's diffusion vanishes from both
  sides (a rigid cap's edge, merged yield fronts). ``element_breaks`` does not choose it: on a
  ring around a rigid cap it keeps the cap rigid but does not converge on the flank side
  (docs/model.md section 14).

Where the extensibility vanishes on the pole side of an edge (a ring around a rigid cap), kappa_s
itself jumps; that edge, a kink where the wall stops flowing, and a yield front are not handled
here (``element_breaks`` names them as unhandled); profiles that change in time are, below.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Optional

import numpy as np
from numpy.polynomial import chebyshev as C

from .chebyshev import EVEN, ODD, barycentric_rows, half_chebyshev
from .nonsmooth import (NECK, NECK_REACH, PROFILE_KINK, SAMPLES, SUPPORT_EDGE, YIELD_CAUSES, Place,
                        profile_breaks, property_places)

PATCHED = "patched"
UPWIND = "upwind"
KINKED = "kinked"
JUMP = "jump"
FRONT = "front"   # a boundary that moves with a yield front of the state (``fronts.FrontShapeEquations``)
# The kinds of a FRONT boundary of the jump kind (``fronts.JumpFrontShapeEquations``):
LEAVING = "leaving"    # a yield front where the wall leaves the band (kappa_s jumps there)
ENTERING = "entering"  # one where flowing wall enters the band (kappa_s and the flux continuous)
STICKING = "sticking"  # one moving with the wall, its jump of kappa_s carried with the material
CARRIED = "carried"    # not a front: a jump of kappa_s inside the band, moving with its rigid wall
FRONT_KINDS = (LEAVING, ENTERING, STICKING, CARRIED)
SWITCH_RULES = ("auto", "sticky", "detach")  # ``SpectralStepper(front_switch=...)``'s rules
MIN_NODES = 9          # nodes of an element at least (a first element's half points: at least 6)
MIN_FIRST = 6
EDGE_MARGIN = 0.02     # element boundaries at least this far (in x) from the pole, the end and each other
FLAT_SAMPLES = 6       # samples of the profile that must be exactly equal on the flat side of an edge


@dataclass(frozen=True)
class Break:
    """An element boundary at x = s / s_N: a support edge of ``what``, patched or upwind."""

    x: float
    kind: str
    what: str


def _profile(field):
    """The profile function of a model property, as f(s, t, s_N)."""
    if hasattr(field, "fn") and hasattr(field, "time_constant"):
        return lambda s, t, s_n: field.fn(s, t, s_n, None)
    return field


def _fields(model) -> dict:
    out = {"extensibility": model.extensibility}
    if model.hill is not None:
        out.update(zip(("F", "G", "H"), model.hill))
    elif model.flow_coupling is not None:
        out["flow coupling"] = model.flow_coupling
    if model.yield_stress is not None:
        out["yield stress"] = model.yield_stress
    return out


def _values(fn, x: np.ndarray, s_n: float, t: float = 0.0) -> np.ndarray:
    return np.broadcast_to(np.asarray(fn(np.asarray(x, dtype=float) * s_n, t, s_n), dtype=float),
                           np.shape(x)).copy()


def locate_edge(fn, x0: float, s_n: float, t: float = 0.0) -> Optional[float]:
    """The support edge near x0 of the profile ``fn`` at time t to round-off, or None if it is not
    one: the profile must be exactly constant on one side (``FLAT_SAMPLES`` samples of
    ``SAMPLES``). The edge is where it leaves that constant, by bisection."""
    edge = _flat_side(fn, x0, s_n, t)
    if edge is None:
        return None
    flat, a, b = edge
    if _values(fn, np.array([a]), s_n, t)[0] == flat:
        return None
    for _ in range(80):
        mid = 0.5 * (a + b)
        if mid in (a, b):
            break
        if _values(fn, np.array([mid]), s_n, t)[0] == flat:
            b = mid
        else:
            a = mid
    return float(0.5 * (a + b))


# How far (in x) a curvature jump found by sampling (``nonsmooth.profile_breaks``: to a few of its
# SAMPLES) may lie from the knot a profile declares there.
KNOT_REACH = 16.0 / (SAMPLES - 1)


def declared_knot(field, x0: float) -> Optional[float]:
    """The knot the property ``field`` declares (``Field.knots``: a table's rows, where the
    shape-preserving cubic keeps its value and slope and its curvature jumps, the class of a
    support edge) within KNOT_REACH of x0, or None."""
    near = [k for k in getattr(field, "knots", ()) if abs(k - x0) <= KNOT_REACH]
    return min(near, key=lambda k: abs(k - x0)) if near else None


def _flat_side(fn, x0: float, s_n: float, t: float) -> Optional[tuple]:
    """(the flat value, a point inside the support, a point on the flat side) of a support edge
    near x0 of the profile ``fn`` at time t, or None if the profile is not exactly constant on
    one side of x0 (``FLAT_SAMPLES`` samples of ``SAMPLES``)."""
    h = 1.0 / (SAMPLES - 1)
    offsets = h * np.arange(3, 3 + FLAT_SAMPLES)
    left, right = _values(fn, x0 - offsets, s_n, t), _values(fn, x0 + offsets, s_n, t)
    if np.ptp(right) == 0.0 and np.ptp(left) != 0.0:
        flat, a, b = right[0], x0 - offsets[0], x0 + offsets[0]   # a: inside the support, b: on the flat side
    elif np.ptp(left) == 0.0 and np.ptp(right) != 0.0:
        flat, a, b = left[0], x0 + offsets[0], x0 - offsets[0]
    else:
        return None
    return float(flat), float(a), float(b)


KINK_ROUNDS = 12  # refinements of a kink's place, each on one-sided samples ten times closer to it


def locate_kink(fn, x0: float, s_n: float, t: float = 0.0) -> Optional[float]:
    """The kink (a jump of the slope, the value continuous) of the profile ``fn`` near x0 at time
    t, to round-off, or None if there is none there. Each side is extrapolated by the parabola
    through three samples at d, 2 d and 3 d from the current guess (on that side alone) and the
    guess moves to where the two parabolas meet; d starts at three sample spacings of
    ``SAMPLES`` (the guess of ``nonsmooth.profile_breaks`` is within two) and shrinks ten times a
    round, so that the samples stay on their side while the parabolas' error (of order d^3)
    vanishes. A profile whose sides do not meet within d of the guess (a jump of the value, or
    no kink) is not a kink."""
    x = float(x0)
    d = 3.0 / (SAMPLES - 1)
    offsets = np.array([1.0, 2.0, 3.0])
    for _ in range(KINK_ROUNDS):
        left = _values(fn, x - d * offsets, s_n, t)
        right = _values(fn, x + d * offsets, s_n, t)
        # each side's parabola in u = (x' - x) / d: p(u) = a + b u + c u^2 through u = -1, -2, -3 (left)
        a_l, b_l, c_l = _parabola(-offsets, left)
        a_r, b_r, c_r = _parabola(offsets, right)
        da, db, dc = a_r - a_l, b_r - b_l, c_r - c_l
        if db == 0.0:
            return None
        u = -da / db
        for _ in range(4):  # Newton on the difference of the parabolas, from its linear root
            u -= (da + db * u + dc * u * u) / (db + 2.0 * dc * u)
        if not abs(u) <= 1.0:
            return None
        step = u * d
        x += step
        if abs(step) < 4e-16 or d < 1e-9:
            break
        d = max(0.1 * d, 10.0 * abs(step), 1e-9)
    if not 0.0 < x < 1.0:
        return None
    return float(x)


def _parabola(u: np.ndarray, p: np.ndarray) -> tuple:
    """(a, b, c) of a + b u + c u^2 through the three points (u, p)."""
    c, b, a = np.polyfit(u, p, 2)
    return float(a), float(b), float(c)


def element_breaks(model, s_n: float) -> tuple[list, list]:
    """(breaks, unhandled): the element boundaries for the model's property profiles on a zone of
    length s_N that does not change (``Break``s, sorted), and the places (``nonsmooth.Place``)
    inside the zone that elements cannot take. Breaks are only returned when nothing is
    unhandled: a partly fitted discretisation would still converge only algebraically."""
    fields = _fields(model)
    found = [p for p in property_places(model, s_n, (0.0,)) if 0.0 < p.x < 1.0]
    if not found:
        return [], []
    if any(getattr(f, "time_constant", False) is not True or getattr(getattr(f, "schedule", None), "uses_shape", False)
           for f in fields.values()):
        return [], found
    return _classify(model, s_n, found)


# whole: a numerical kernel; each branch is one kind of break place an element boundary takes or refuses
def _classify(model, s_n: float, found: list) -> tuple[list, list]:
    """``element_breaks`` for the places ``found`` of the profiles at t = 0."""
    fields = _fields(model)
    ext = _profile(model.extensibility)
    breaks: list[Break] = []
    unhandled: list[Place] = []
    for p in found:
        field = fields.get(p.what, model.extensibility)
        fn = _profile(field)
        x = None
        if p.cause == SUPPORT_EDGE:  # a knot the profile declares is exact; else the flat side's bisection
            x = declared_knot(field, p.x)
            x = locate_edge(fn, p.x, s_n) if x is None else x
        if p.cause == PROFILE_KINK:
            x = locate_kink(fn, p.x, s_n)
        if x is None or not EDGE_MARGIN <= x <= 1.0 - EDGE_MARGIN:
            unhandled.append(p)
            continue
        below, above = _values(ext, np.array([x - 1e-6, x + 1e-6]), s_n)
        if p.cause == PROFILE_KINK:
            if not (below > 0.0 and above > 0.0):  # a kink where the wall stops flowing: not taken
                unhandled.append(p)
                continue
            kind = KINKED  # the wall flows on both sides: kappa_s' jumps as the flux continuity asks
        elif below > 0.0 and above > 0.0:
            kind = PATCHED
        elif below > 0.0 and not np.any(_values(ext, np.linspace(x + 1e-6, 1.0, 64), s_n) != 0.0):
            kind = UPWIND  # the wall flows on the pole side only: the flow carries the shape outwards
        else:  # a rigid cap on the pole side: a ``JUMP`` boundary would do, but does not converge yet
            unhandled.append(p)
            continue
        if any(abs(x - b.x) < 1e-9 for b in breaks):
            continue
        breaks.append(Break(x=x, kind=kind, what=p.what))
    breaks.sort(key=lambda b: b.x)
    xs = [0.0] + [b.x for b in breaks] + [1.0]
    if unhandled or min(np.diff(xs)) < EDGE_MARGIN:
        return [], unhandled or found
    return breaks, []


# --------------------------------------------------------------------------- boundaries whose kind changes

SURVEY_TIMES = 161   # times over the run at which profiles that change in time are examined


def boundary_kind(ext, x: float, s_n: float, t: float) -> Optional[str]:
    """The kind of an element boundary at x at time t, from the extensibility ``ext`` there:
    ``PATCHED`` where the wall flows on both sides, ``UPWIND`` where it flows on the pole side
    only or on neither (the shape beyond is carried by the wall's flow) and nowhere beyond;
    None where it flows beyond but not on the pole side (kappa_s itself jumps there)."""
    below, above = _values(ext, np.array([x - 1e-6, x + 1e-6]), s_n, t)
    if below > 0.0 and above > 0.0:
        return PATCHED
    if not np.any(_values(ext, np.linspace(x + 1e-6, 1.0, 64), s_n, t) != 0.0):
        return UPWIND
    return None


class SwitchingBreaks:
    """Element boundaries that stay put at the support edges of profiles that change in time
    (amplitudes that rise and fall: ``schedule.Alternating``), each boundary's kind read from
    the extensibility at the time asked (``boundary_kind``): it changes where an amplitude
    reaches zero, at a schedule's breakpoint, where the scheme restarts its integrator."""

    def __init__(self, model, s_n: float, xs: list, whats: list):
        self.s_n = float(s_n)
        self._ext = _profile(model.extensibility)
        self._xs, self._whats = list(xs), list(whats)

    def breaks_at(self, t: float) -> Optional[list]:
        """The boundaries with their kinds at time t (None where one has no kind then)."""
        kinds = [boundary_kind(self._ext, x, self.s_n, t) for x in self._xs]
        if any(k is None for k in kinds):
            return None
        return [Break(x=x, kind=k, what=w) for x, k, w in zip(self._xs, kinds, self._whats)]


def switching_breaks(model, s_n: float, t_end: float) -> tuple[Optional[SwitchingBreaks], list]:
    """(the boundaries, the places left unhandled) for profiles that change in time on a zone of
    fixed length (follow-tip) but whose support edges stay put: every edge found at any of
    ``SURVEY_TIMES`` times over [0, t_end], located to round-off at each time it is found and
    the same place at each, with a kind at each of those times. (None, places) where an edge
    moves, another break is not a support edge, or a kind is missing at some time."""
    fields = _fields(model)
    if all(getattr(f, "time_constant", False) is True for f in fields.values()) or any(
            getattr(f, "uses_shape", False) for f in fields.values()) or not t_end > 0.0:
        return None, []
    key = (s_n, float(t_end))
    if _SURVEYED.get("model") is model and _SURVEYED.get("key") == key:
        return _SURVEYED["result"]
    result = _switching_survey(model, fields, s_n, np.linspace(0.0, float(t_end), SURVEY_TIMES))
    _SURVEYED.update(model=model, key=key, result=result)
    return result


_SURVEYED: dict = {}  # the last survey (``auto`` and the scheme it keeps ask for the same one)


def _switching_survey(model, fields: dict, s_n: float, times: np.ndarray) -> tuple:
    """``switching_breaks`` at ``times``."""
    at = [[p for p in property_places(model, s_n, (float(t),)) if 0.0 < p.x < 1.0] for t in times]
    found = _each_place_once(at)
    if not found:
        return None, []
    located = _edges_at_every_time(fields, s_n, times, at)
    if located is None:
        return None, found
    xs, whats = located
    if min(np.diff([0.0, *xs, 1.0])) < EDGE_MARGIN:
        return None, found
    switching = SwitchingBreaks(model, s_n, xs, whats)
    if any(switching.breaks_at(float(t)) is None for t in times):
        return None, found
    return switching, []


def _each_place_once(at: list) -> list:
    """The places of ``at`` (a list of places per time), each once, at the first time it is found."""
    found: list = []
    for p in (p for places in at for p in places):
        if not any(q.what == p.what and abs(q.x - p.x) < 0.01 for q in found):
            found.append(p)
    return found


# whole: one pass over each time's places, each way a place is refused named where it is met
def _edges_at_every_time(fields: dict, s_n: float, times: np.ndarray, at: list) -> Optional[tuple]:
    """(x of each support edge, the property it is of), in x's order, located by bisection at each
    of ``times``; None where a place is not such an edge, an edge moves, or one comes within
    ``EDGE_MARGIN`` of an end."""
    xs: list = []
    whats: list = []
    for t, places in zip(times, at):
        for p in places:
            x = locate_edge(_profile(fields[p.what]), p.x, s_n, float(t)) if p.cause == SUPPORT_EDGE else None
            near = [v for v in xs if abs(v - p.x) < 0.01]
            if x is None and near and p.cause == SUPPORT_EDGE and abs(near[0] - p.x) < 2e-3:
                continue  # an edge met before, inside another profile's support now: not flat on either side
            if x is None or (near and abs(near[0] - x) > 1e-9) or not EDGE_MARGIN <= x <= 1.0 - EDGE_MARGIN:
                return None
            if not near:
                xs.append(x)
                whats.append(p.what)
    order = np.argsort(xs)
    return [xs[i] for i in order], [whats[i] for i in order]


# --------------------------------------------------------------------------- boundaries that move

TRACK_SAMPLES = 513  # samples of a bracket in each round of a moving edge's search (it shrinks 512 times)
TRACK_REACH = 4e-3   # half-width (in x) of the first bracket about the predicted edge; widened if it misses
TRACK_STEP = 1e-5    # the time step of a boundary's velocity by a central difference
TRACK_TIMES = 41     # times over the run at which a moving profile's edges are followed before it starts
TRACK_KEEP = 64      # located positions kept (a Newton iteration asks for the same times again and again)
NEAR_SAMPLES = 1025  # samples of the narrow bracket about a predicted edge (one call of the profile a round)
NEAR_REACH = 4e-14   # its least half-width (in x): at x > 0.5 fewer doubles than NEAR_SAMPLES, found in one evaluation
NEAR_MARGIN = 16.0   # its half-width over the last prediction's miss
POLE_SIDE = "pole-side element"  # ``Break.what`` of the boundary that stays put between the pole and a moving one


class MovingBreaks:
    """Element boundaries at support edges that move with a profile that changes in time: at
    each time the edge of ``Break.what``'s profile is located by bisection (where it leaves its
    flat value, on the side it was flat at t = 0), starting from the edge's last known position
    and velocity, to round-off in x; its velocity dx_b/dt is a central difference of positions
    (``TRACK_STEP``). The kinds stay those of t = 0."""

    def __init__(self, model, s_n: float, breaks: list, fixed: tuple = ()):
        fields = _fields(model)
        self.s_n = float(s_n)
        self.breaks = list(breaks)
        self.fixed = tuple(fixed)  # indices of boundaries that stay put (``moving_breaks``' pole-side one)
        self._fns = [_profile(fields.get(b.what, model.extensibility)) for b in self.breaks]
        self._flat_right = []
        for b, fn in zip(self.breaks, self._fns):
            side = _flat_side(fn, b.x, self.s_n, 0.0)
            self._flat_right.append(side is not None and side[2] > side[1])
        self.calls = 0  # evaluations of the profiles while following (the cost model counts them)
        self.restart()

    def restart(self) -> None:
        """Forget every position but those of t = 0 (where a run starts)."""
        self._known: dict = {0.0: np.array([b.x for b in self.breaks])}
        self._last = (0.0, self._known[0.0], np.zeros(len(self.breaks)))
        self._miss = np.full(len(self.breaks), TRACK_REACH)  # how far each last prediction was off

    def positions(self, t: float) -> Optional[np.ndarray]:
        """x of every boundary at time t (ascending), or None where an edge is lost."""
        t = max(float(t), 0.0)
        hit = self._known.get(t)
        if hit is not None:
            return hit
        t0, x0, v0 = self._last
        out = np.empty(len(self.breaks))
        for i, (fn, right) in enumerate(zip(self._fns, self._flat_right)):
            if i in self.fixed:
                out[i] = self.breaks[i].x
                continue
            guess = x0[i] + v0[i] * (t - t0)
            reach = min(max(NEAR_MARGIN * self._miss[i], NEAR_REACH), TRACK_REACH)
            x, calls = _edge_near(fn, guess, reach, right, self.s_n, t)
            self.calls += calls
            if x is None:  # the prediction missed by more than its bracket: the robust search
                x, calls = _follow_edge(fn, guess, right, self.s_n, t)
                self.calls += calls
            if x is None:  # far from the last time asked: start from the profile's breaks at t
                near = [xb for xb, cause in profile_breaks(_values(fn, np.linspace(0.0, 1.0, SAMPLES), self.s_n, t))
                        if cause == SUPPORT_EDGE]
                for start in sorted(near, key=lambda xb: abs(xb - x0[i])):
                    x, calls = _follow_edge(fn, start, right, self.s_n, t)
                    self.calls += calls
                    if x is not None:
                        break
                if x is None:
                    return None
            self._miss[i] = abs(x - guess)
            out[i] = x
        if len(self._known) > TRACK_KEEP:
            self._known = {0.0: self._known[0.0]}
        self._known[t] = out
        return out

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(x_b, dx_b/dt) of every boundary at time t; ValueError where an edge is lost."""
        t = float(t)
        lo = max(t - TRACK_STEP, 0.0)
        xs = [self.positions(v) for v in (lo, t, t + TRACK_STEP)]
        if any(x is None for x in xs):
            raise ValueError(f"a moving element boundary lost its support edge at t = {t:.6g}")
        velocity = (xs[2] - xs[0]) / (t + TRACK_STEP - lo)
        self._last = (t, xs[1], velocity)
        return xs[1], velocity


def _follow_edge(fn, guess: float, flat_right: bool, s_n: float, t: float) -> tuple[Optional[float], int]:
    """(the support edge of ``fn`` at time t near ``guess``, flat beyond it on the side given (its
    flat value read there), or None if there is none within 0.25 in x; the profile's evaluations)."""
    reach = TRACK_REACH
    calls = 0
    while reach < 0.25:
        a, b = guess - reach, guess + reach
        if not flat_right:
            a, b = b, a  # a: inside the support, b: on the flat side
        ends = _values(fn, np.array([a, b, b + (b - a)]), s_n, t)
        calls += 1
        if ends[1] == ends[2] and ends[0] != ends[1]:
            flat = ends[1]
            for _ in range(12):
                xs = _floats_between(a, b, TRACK_SAMPLES)
                last = xs is not None
                xs = np.linspace(a, b, TRACK_SAMPLES) if xs is None else xs
                inside = np.flatnonzero(_values(fn, xs, s_n, t) != flat)
                calls += 1
                k = int(inside[-1])  # the last sample still inside the support, seen from a
                a, b = xs[k], xs[min(k + 1, len(xs) - 1)]
                if last:
                    break
            return float(b), calls
        reach *= 4.0
    return None, calls


def _edge_near(fn, guess: float, reach: float, flat_right: bool, s_n: float,
               t: float) -> tuple[Optional[float], int]:
    """(the support edge of ``fn`` at time t within ``reach`` of ``guess``, as ``_follow_edge``
    finds it, or None where it is not inside that bracket; the profile's evaluations). The bracket
    and a point beyond it on the flat side are sampled in one evaluation (``NEAR_SAMPLES``), and
    each further round shrinks it as many times, to round-off."""
    a, b = guess - reach, guess + reach
    if not flat_right:
        a, b = b, a  # a: inside the support, b: on the flat side
    xs = _floats_between(a, b, NEAR_SAMPLES)
    last = xs is not None  # a bracket of few enough doubles is sampled at every one: found in this evaluation
    xs = np.linspace(a, b, NEAR_SAMPLES) if xs is None else xs
    values = _values(fn, np.append(xs, b + (b - a)), s_n, t)
    calls = 1
    flat = values[-1]
    if values[-2] != flat or values[0] == flat:
        return None, calls
    values = values[:-1]
    for _ in range(12):
        k = int(np.flatnonzero(values != flat)[-1])  # the last sample still inside the support, seen from a
        a, b = xs[k], xs[k + 1]
        if last:
            break
        xs = _floats_between(a, b, NEAR_SAMPLES)
        last = xs is not None
        xs = np.linspace(a, b, NEAR_SAMPLES) if xs is None else xs
        values = _values(fn, xs, s_n, t)
        calls += 1
        if values[-1] != flat:
            return None, calls  # not flat where it was (a profile that is not monotone there)
    return float(b), calls


def _floats_between(a: float, b: float, most: int) -> Optional[np.ndarray]:
    """Every double from a to b (both included, in that order; 0 < a, b), or None where there are
    more than ``most``. A search that ends by sampling them all finds the first flat double seen
    from inside, the same whatever bracket it started from: an edge that stays put is found at
    the same double at every time, and its velocity is exactly zero."""
    lo, hi = np.array([min(a, b), max(a, b)]).view(np.int64)
    if not 0.0 < min(a, b) or hi - lo + 1 > most:
        return None
    xs = np.arange(lo, hi + 1, dtype=np.int64).view(np.float64)
    return xs if a <= b else xs[::-1]


def moving_breaks(model, s_n: float, t_end: float) -> tuple[Optional[MovingBreaks], list]:
    """(the moving boundaries, the places they leave uncovered) for a model whose profiles change
    in time on a zone of fixed length (follow-tip): the support edges at t = 0 that elements take
    (``element_breaks``' rules), each followed over [0, t_end] (``TRACK_TIMES`` times) and checked
    to keep its kind. (None, places) where no edge moves, or one is lost, changes its kind or comes
    within ``EDGE_MARGIN`` of another boundary or an end; the places of the profiles at the same
    times that no boundary follows are returned beside them (a partly fitted discretisation)."""
    if not _changes_in_time_alone(_fields(model)) or not t_end > 0.0:
        return None, []
    start = [p for p in property_places(model, s_n, (0.0,)) if 0.0 < p.x < 1.0]
    breaks, unhandled = _classify(model, s_n, start) if start else ([], [])
    if any(b.kind in (KINKED, JUMP) for b in breaks):
        return None, start  # a kink or a jump followed in time is not taken
    if not breaks:
        return None, unhandled
    motion = MovingBreaks(model, s_n, breaks)
    times = np.linspace(0.0, float(t_end), TRACK_TIMES)
    where = _followed(motion, breaks, _profile(model.extensibility), s_n, times)
    if where is None or max(float(np.max(np.abs(xb - where[0.0]))) for xb in where.values()) < 1e-9:
        return None, start
    later = property_places(model, s_n, tuple(times))
    uncovered = [p for p in later if 0.0 < p.x < 1.0 and not any(abs(p.x - x) < 2e-3 for x in where[p.t])]
    return _with_fixed_first(model, s_n, motion, times, where), uncovered


def _changes_in_time_alone(fields: dict) -> bool:
    """Whether some property changes in time and none depends on the shape."""
    values = fields.values()
    return not all(getattr(f, "time_constant", False) is True for f in values) and not any(
        getattr(f, "uses_shape", False) for f in values)


def _followed(motion: MovingBreaks, breaks: list, ext, s_n: float, times: np.ndarray) -> Optional[dict]:
    """x of the moving boundaries at each of ``times`` (time -> array); None where one is lost,
    comes within ``EDGE_MARGIN`` of another boundary or an end, or changes its kind (``ext``: the
    extensibility's profile)."""
    where = {}
    for t in times:
        try:
            xb, _ = motion.at(float(t))
        except ValueError:
            return None
        where[float(t)] = xb
        if min(np.diff(np.concatenate(([0.0], xb, [1.0])))) < EDGE_MARGIN:
            return None
        for b, x in zip(breaks, xb):
            below, above = _values(ext, np.array([x - 1e-6, x + 1e-6]), s_n, float(t))
            if (b.kind == PATCHED) != (below > 0.0 and above > 0.0) or not below > 0.0:
                return None
    return where


def _with_fixed_first(model, s_n: float, motion: MovingBreaks, times, where: dict) -> Optional[MovingBreaks]:
    """``motion`` with a patched boundary that stays put at half the least distance of the first
    moving boundary from the pole: on a first element (the pole's, half-Chebyshev) whose end moves
    the moving ring went unstable beyond 61 nodes (its coefficient tail growing about three times
    per 0.02 in time), and with this boundary it runs at 121 nodes with a tail of 1e-9 (docs/model.md
    section 14). None where the wall does not flow on both sides of that place at every time."""
    x_f = 0.5 * min(float(where[float(t)][0]) for t in times)
    ext = _profile(model.extensibility)
    if x_f < EDGE_MARGIN or any(boundary_kind(ext, x_f, s_n, float(t)) != PATCHED for t in times):
        return None
    first = Break(x=x_f, kind=PATCHED, what=POLE_SIDE)
    out = MovingBreaks(model, s_n, [first, *motion.breaks], fixed=(0,))
    return out


FRONT_BISECTIONS = 60  # halvings of a bracket between two nodes: to round-off in x


def locate_fronts(excess, x: np.ndarray, values: np.ndarray, flows: np.ndarray) -> list[float]:
    """x of every yield front inside the zone: where the excess stress g = sigma_e - sigma_y
    changes sign between two neighbouring nodes at which the wall can flow (``flows``), located by
    bisection on ``excess`` (g at an array of x, from the scheme's own interpolant of the shape).
    g is smooth where the shape is (only the flow rule's (g)_+ has the kink), so the root of its
    interpolant converges with the interpolant, not with the spacing as a linear guess does."""
    x = np.asarray(x, dtype=float)
    g = np.asarray(values, dtype=float)
    ok = np.asarray(flows, dtype=bool)
    i = np.flatnonzero((np.sign(g[:-1]) * np.sign(g[1:]) < 0) & ok[:-1] & ok[1:])
    if not len(i):
        return []
    a, b, ga = x[i].copy(), x[i + 1].copy(), g[i].copy()
    for _ in range(FRONT_BISECTIONS):
        mid = 0.5 * (a + b)
        gm = np.asarray(excess(mid), dtype=float)
        left = np.sign(gm) == np.sign(ga)  # the root lies beyond mid
        a = np.where(left, mid, a)
        ga = np.where(left, gm, ga)
        b = np.where(left, b, mid)
    return [float(v) for v in 0.5 * (a + b)]


# --------------------------------------------------------------------------- one Lobatto element


@lru_cache(maxsize=32)
def _lobatto_element(p: int):
    """(t, weights, D, Q, inverse Vandermonde) of p + 1 Chebyshev-Lobatto points ascending on
    [-1, 1]: D differentiates, Q integrates from -1, the last maps values to coefficients."""
    t = -np.cos(np.pi * np.arange(p + 1) / p)
    t[0], t[-1] = -1.0, 1.0
    w = (-1.0) ** np.arange(p + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    dt = t[:, None] - t[None, :]
    np.fill_diagonal(dt, 1.0)
    D = (w[None, :] / w[:, None]) / dt
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))
    inverse = np.linalg.inv(C.chebvander(t, p))
    Q = C.chebvander(t, p + 1) @ C.chebint(np.eye(p + 1), lbnd=-1.0, axis=0) @ inverse
    for v in (t, w, D, Q, inverse):
        v.setflags(write=False)
    return t, w, D, Q, inverse


def default_points(points: int, elements: int) -> int:
    """The nodes an element discretisation uses for a scenario of ``points`` points: each element
    gets the polynomial degree points - 1 that the global basis gives the whole zone (61 nodes
    for 41 points and one boundary, 101 for two), so a coarser scenario is a coarser run."""
    degree = max(int(points) - 1, 2 * (MIN_FIRST - 1), MIN_NODES - 1)
    return degree // 2 + 1 + degree * (elements - 1)


UNIFORM = "uniform"  # ``numerics.elements``: equal elements of one degree (h-refinement)
UNIFORM_DEGREE = 20  # their polynomial degree
UNIFORM_SPAN = 5     # output spacings per element: 41 points, 8 elements (151 nodes); 81, 16 (311)


def uniform_count(points: int) -> int:
    """How many equal elements ``numerics.elements = "uniform"`` makes for ``points`` points."""
    return max(2, int(round((int(points) - 1) / UNIFORM_SPAN)))


def uniform_breaks(points: int) -> list:
    """The patched boundaries x = k / K, k = 1 .. K - 1, of K = ``uniform_count(points)`` equal
    elements. kappa_s and its slope are continuous at each; a jump of kappa_s (a yield band's)
    then sits inside one element, whose oscillations about it stay there, where a global basis
    spreads them over the whole zone (docs/model.md section 14)."""
    count = uniform_count(points)
    return [Break(x=k / count, kind=PATCHED, what="uniform element") for k in range(1, count)]


def element_sizes(points: int, bounds: list) -> list:
    """Nodes per element for ``points`` nodes in all (shared boundary nodes counted once): the
    same polynomial degree in each element, whatever its length (a half-Chebyshev element of m
    points has degree 2 m - 2), each at least ``MIN_NODES`` (``MIN_FIRST`` for the first).
    Equal degrees, not equal spacing: on the narrow ring of docs/stability.md a share by length
    starved the ring's element and diverged (tip speed 0.591, 0.605, 0.616, 0.623 at 41, 61,
    81, 121 nodes), an equal share converges spectrally (5e-3, 2.3e-4, 1.2e-5, 2e-7 rms)."""
    lengths = np.diff(bounds)
    weights = np.ones_like(lengths)
    weights[0] = 0.5
    k = len(lengths)
    share = points + (k - 1)  # boundary nodes are counted in both neighbours
    sizes = np.maximum(np.round(share * weights / weights.sum()).astype(int), MIN_NODES)
    sizes[0] = max(sizes[0], MIN_FIRST)
    while sizes.sum() > share and np.any(sizes > MIN_NODES):
        sizes[int(np.argmax(sizes - MIN_NODES))] -= 1
    while sizes.sum() < share:
        sizes[int(np.argmax(weights / sizes))] += 1
    return [int(v) for v in sizes]


class _Reference:
    """What the operators of elements of ``sizes`` nodes share whatever the elements' lengths: the
    first element's half-Chebyshev operators on [0, 1], each other element's Lobatto operators on
    [-1, 1], and where each element's nodes lie in the whole vector. The elements move affinely
    (x = a + (b - a) xi), so the operators at any bounds are these, each element's scaled by its
    length: ``PiecewiseChebyshev`` assembles them without building anything else."""

    def __init__(self, sizes: tuple):
        self.sizes = list(sizes)
        self.half = half_chebyshev(sizes[0])
        self.lobatto = [_lobatto_element(m - 1) for m in sizes[1:]]
        self.unit = [el[0][1:] + 1.0 for el in self.lobatto]  # 2 xi of each element's nodes but its first
        starts = np.cumsum([0] + [m - 1 for m in sizes])
        self.starts = [int(s) for s in starts[:-1]]
        self.n = int(starts[-1]) + 1
        self.nodes = [np.arange(s, s + m) for s, m in zip(self.starts, sizes)]  # node indices per element
        self.boundary_nodes = [int(ix[-1]) for ix in self.nodes[:-1]]
        self.first = ((ODD, self.half.d_odd, self.half.int_odd), (EVEN, self.half.d_even, self.half.int_even))


@lru_cache(maxsize=16)
def _reference(sizes: tuple) -> _Reference:
    return _Reference(sizes)


class PiecewiseChebyshev:
    """Collocation operators on elements [b_0 = 0, b_1], ..., [b_k, 1] (n nodes in all, each
    element boundary a shared node): the same names as ``chebyshev.HalfChebyshev`` (``x``,
    ``d_odd``, ``d_even``, ``int_even``, ``int_odd``, ``interpolation``), the parity used in the
    first element only. Derivative rows at a boundary node average its two sides; ``left`` and
    ``right`` hold each side's own row (the same as ``d_odd`` away from the boundaries).

    Each element's operators are its reference element's (``_Reference``, built once per layout
    of sizes) scaled by its length: elements that move (``moved``) cost an assembly, no more."""

    def __init__(self, bounds: list, sizes: list):
        ref = _reference(tuple(int(m) for m in sizes))
        self._ref = ref
        self.bounds = [float(b) for b in bounds]
        self.sizes, self.half, self.lobatto = ref.sizes, ref.half, ref.lobatto
        self.n, self.nodes, self.boundary_nodes = ref.n, ref.nodes, ref.boundary_nodes
        self._assemble()

    def moved(self, bounds: list) -> "PiecewiseChebyshev":
        """The same elements with their boundaries at ``bounds``."""
        out = object.__new__(PiecewiseChebyshev)
        out.__dict__.update({k: v for k, v in self.__dict__.items() if k in _SHARED})
        out.bounds = [float(b) for b in bounds]
        out._assemble()
        return out

    # whole: one assembly, each element's reference blocks scaled by its length into the rows of its nodes
    def _assemble(self) -> None:
        ref, bounds, n = self._ref, self.bounds, self.n
        b0 = bounds[1]
        xs = [b0 * self.half.x]
        for (a, b), unit in zip(zip(bounds[1:-1], bounds[2:]), ref.unit):
            xs.append(a + (b - a) * 0.5 * unit)
        self.x = np.concatenate(xs)
        self.x[-1] = 1.0
        left = {ODD: np.zeros((n, n)), EVEN: np.zeros((n, n))}
        right = {ODD: np.zeros((n, n)), EVEN: np.zeros((n, n))}
        ints = {ODD: np.zeros((n, n)), EVEN: np.zeros((n, n))}
        m0 = ref.sizes[0]
        for parity, d, integral in ref.first:
            # d_odd differentiates an odd function; int_even integrates an even one (-> odd values)
            left[parity][:m0, :m0] = d / b0
            right[parity][:m0, :m0] = d / b0
        ints[EVEN][:m0, :m0] = self.half.int_even * b0
        ints[ODD][:m0, :m0] = self.half.int_odd * b0
        for (a, b), el, s, m in zip(zip(bounds[1:-1], bounds[2:]), ref.lobatto, ref.starts[1:], ref.sizes[1:]):
            _, _, D, Q, _ = el
            block = D * (2.0 / (b - a))
            rows, cols = slice(s + 1, s + m), slice(s, s + m)
            grown = Q[1:] * (0.5 * (b - a))
            for parity in (ODD, EVEN):
                left[parity][rows, cols] = block[1:]
                right[parity][s] = 0.0
                right[parity][cols, cols] = block
                ints[parity][rows] = ints[parity][s]  # the integral up to the element's start
                ints[parity][rows, cols] += grown
        self.left, self.right = left, right
        self.d_odd = 0.5 * (left[ODD] + right[ODD])
        self.d_even = 0.5 * (left[EVEN] + right[EVEN])
        self.d_even[0] = 0.0  # an odd result vanishes at the pole
        self.int_even, self.int_odd = ints[EVEN], ints[ODD]
        self.int_even[0] = 0.0
        for v in (self.d_odd, self.d_even, self.int_even, self.int_odd, *left.values(), *right.values()):
            v.setflags(write=False)

    def element_of(self, xq: np.ndarray) -> np.ndarray:
        """The element each x lies in (the last for x >= 1, the first for x <= 0)."""
        return np.clip(np.searchsorted(self.bounds, xq, side="right") - 1, 0, len(self.sizes) - 1)

    def interpolation(self, xq, parity: int) -> np.ndarray:
        """Matrix giving the piecewise interpolant of a function of ``parity`` at the points xq."""
        xq = np.asarray(xq, dtype=float)
        flat = xq.reshape(-1)
        out = np.zeros((flat.size, self.n))
        which = self.element_of(flat)
        for e in np.unique(which):
            rows = np.flatnonzero(which == e)
            ix = self.nodes[e]
            if e == 0:
                out[np.ix_(rows, ix)] = self.half.interpolation(flat[rows] / self.bounds[1], parity)
            else:
                a, b = self.bounds[e], self.bounds[e + 1]
                t, w = self.lobatto[e - 1][0], self.lobatto[e - 1][1]
                out[np.ix_(rows, ix)] = barycentric_rows(2.0 * (flat[rows] - a) / (b - a) - 1.0, t, w)
        return out.reshape(xq.shape + (self.n,))

    def interpolations(self, xq) -> tuple[np.ndarray, np.ndarray]:
        """(``interpolation(xq, ODD)``, ``interpolation(xq, EVEN)``): the parity matters in the
        first element only, so each other element's rows are computed once for both."""
        flat = np.asarray(xq, dtype=float).reshape(-1)
        odd, even = np.zeros((flat.size, self.n)), np.zeros((flat.size, self.n))
        which = self.element_of(flat)
        for e in np.unique(which):
            rows = np.flatnonzero(which == e)
            at = np.ix_(rows, self.nodes[e])
            if e == 0:
                odd[at] = self.half.interpolation(flat[rows] / self.bounds[1], ODD)
                even[at] = self.half.interpolation(flat[rows] / self.bounds[1], EVEN)
            else:
                a, b = self.bounds[e], self.bounds[e + 1]
                t, w = self.lobatto[e - 1][0], self.lobatto[e - 1][1]
                odd[at] = even[at] = barycentric_rows(2.0 * (flat[rows] - a) / (b - a) - 1.0, t, w)
        return odd, even

    def interpolate(self, values: np.ndarray, xq, parity: int) -> np.ndarray:
        return self.interpolation(xq, parity) @ values

    def pieces(self, values: np.ndarray, parity: int) -> list:
        """The Chebyshev coefficients of each element's interpolant (the first with ``parity``)."""
        out = [self.half.coefficients(values[self.nodes[0]], parity)]
        for e, el in enumerate(self.lobatto, start=1):
            out.append(el[4] @ values[self.nodes[e]])
        return out


_SHARED = ("_ref", "sizes", "half", "lobatto", "n", "nodes", "boundary_nodes")  # what ``moved`` keeps


class SplitChebyshev:
    """``PiecewiseChebyshev`` with two nodes at each ``JUMP`` boundary, one for each element, so
    that a function may jump there (kappa_s at the edge of a rigid cap): the same names and
    meaning, on n + (jumps) nodes. The two nodes of a jump share their x; each has its own
    element's derivative rows (``left`` and ``right`` alike), and each element integrates and
    interpolates its own nodes, so an integral (phi of q) is continuous across the jump."""

    def __init__(self, base: PiecewiseChebyshev, split: list):
        self.base = base
        self.bounds, self.sizes, self.half, self.lobatto = base.bounds, base.sizes, base.half, base.lobatto
        nodes, owner, boundary_nodes = [], [], []
        for e, ix in enumerate(base.nodes):
            start = 0 if e == 0 else len(owner) - (0 if split[e - 1] else 1)
            own = np.arange(start, start + len(ix))
            owner.extend(ix[len(owner) - start:].tolist())
            nodes.append(own)
            if e < len(base.nodes) - 1:
                boundary_nodes.append(int(own[-1]))
        self.nodes, self.boundary_nodes = nodes, boundary_nodes
        self.owner = np.array(owner)
        self.x = base.x[self.owner]
        self.n = n = len(self.owner)
        shared = {i for i, cut in zip(boundary_nodes, split) if not cut}
        last = len(base.nodes) - 1
        self.left, self.right = {}, {}
        for parity in (ODD, EVEN):
            left, right = np.zeros((n, n)), np.zeros((n, n))
            for e, (ix, own) in enumerate(zip(base.nodes, nodes)):
                block = np.array(base.left[parity][np.ix_(ix, ix)])  # element e's own derivative rows
                if e > 0:
                    block[0] = base.right[parity][ix[0], ix]
                for k, node in enumerate(own):
                    if k == 0 and e > 0 and node in shared:
                        right[node, own] = block[0]  # a shared boundary's right side
                    elif k == len(own) - 1 and e < last and node in shared:
                        left[node, own] = block[-1]  # its left side
                    else:
                        left[node, own] = right[node, own] = block[k]
            self.left[parity], self.right[parity] = left, right
        self.d_odd = 0.5 * (self.left[ODD] + self.right[ODD])
        self.d_even = 0.5 * (self.left[EVEN] + self.right[EVEN])
        self.d_even[0] = 0.0
        self.int_even = self._integral(base.int_even)
        self.int_odd = self._integral(base.int_odd)
        self.int_even[0] = 0.0
        for v in (self.d_odd, self.d_even, self.int_even, self.int_odd, *self.left.values(), *self.right.values()):
            v.setflags(write=False)

    def _integral(self, base_int: np.ndarray) -> np.ndarray:
        """The base's integral operator, each element integrating its own nodes from where the
        element before it ends."""
        out = np.zeros((self.n, self.n))
        for e, (ix, own) in enumerate(zip(self.base.nodes, self.nodes)):
            local = np.array(base_int[np.ix_(ix, ix)])
            if e > 0:
                local -= base_int[ix[0], ix][None, :]  # the element's own part, from its start
                out[own] = out[self.nodes[e - 1][-1]].copy()[None, :]  # the integral up to its start
            out[np.ix_(own, own)] += local
        return out

    def element_of(self, xq: np.ndarray) -> np.ndarray:
        return self.base.element_of(xq)

    def interpolation(self, xq, parity: int) -> np.ndarray:
        xq = np.asarray(xq, dtype=float)
        flat = xq.reshape(-1)
        rows = self.base.interpolation(flat, parity)
        out = np.zeros((flat.size, self.n))
        which = self.element_of(flat)
        for e in np.unique(which):
            at = np.flatnonzero(which == e)
            out[np.ix_(at, self.nodes[e])] = rows[np.ix_(at, self.base.nodes[e])]
        return out.reshape(xq.shape + (self.n,))

    # the same as the base's on these nodes: each element's own nodes, the same element operators
    interpolate = PiecewiseChebyshev.interpolate
    pieces = PiecewiseChebyshev.pieces


def patching(ops: PiecewiseChebyshev, kinds: list) -> tuple[np.ndarray, np.ndarray]:
    """(free node indices, P): the full slope vector is P @ (its values at the free nodes). Each
    ``PATCHED`` boundary node's slope is set by continuity of its derivative (a linear condition
    on its elements' nodes)."""
    n = ops.n
    patched = [i for i, kind in zip(ops.boundary_nodes, kinds) if kind in (PATCHED, KINKED)]
    keep = np.ones(n, dtype=bool)
    keep[patched] = False
    free = np.flatnonzero(keep)
    P = np.zeros((n, len(free)))
    P[free, np.arange(len(free))] = 1.0
    if patched:
        cond = ops.left[EVEN][patched] - ops.right[EVEN][patched]  # dq/dx from the left minus from the right
        P[patched] = -np.linalg.solve(cond[:, patched], cond[:, free])
    P.setflags(write=False)
    return free, P


def kink_offsets(ops: PiecewiseChebyshev, kinds: list) -> np.ndarray:
    """S, one column per ``KINKED`` boundary: the full slope vector is P @ q_free + S @ J
    (``patching``'s P), where J holds the jump of dq/dx across each kinked boundary, right side
    minus left. Like a patched boundary's, a kinked boundary's slope has no equation of its own;
    it is set by that jump instead of by a continuous derivative."""
    held = [(i, kind) for i, kind in zip(ops.boundary_nodes, kinds) if kind in (PATCHED, KINKED)]
    patched = [i for i, _ in held]
    kinked = [k for k, (_, kind) in enumerate(held) if kind == KINKED]
    S = np.zeros((ops.n, len(kinked)))
    if kinked:
        cond = ops.left[EVEN][patched] - ops.right[EVEN][patched]  # cond @ q = -J at a kinked node, 0 at a patched
        S[patched] = -np.linalg.inv(cond[:, patched])[:, kinked]
    S.setflags(write=False)
    return S


# A run's own yield front, followed by a boundary of the jump kind where the wall leaves the band
# there (``spectral.followed_front``; docs/model.md section 14, "One yield front ahead of a resting
# end"): on an oblate tip whose wall yields from the pole to the front and rests beyond it, starts
# 3e-4, 1e-3 and 3e-3 inside the band gave the tip speed at t = 0.3 within 1e-7 of each other and
# the front within 2e-7.
FRONT_INSET = 1e-3   # x: where the front's boundary starts inside the band (its first speed finite)
FRONT_MARGIN = 0.05  # x: how near the pole or the zone's end a followed front may be
FRONT_SAMPLES = 401  # uniform points on which the initial excess stress is read for its signs
FRONT_REACH = 0.03  # x: a yield front found on the output grid (41 points: spacing 0.025) lies this near its boundary


def covered(place, breaks: list) -> bool:
    """Whether an element boundary sits at ``place`` (a ``nonsmooth.Place``): a support edge at a
    boundary, a neck formed beside one (within ``nonsmooth.NECK_REACH``), or a yield front at a
    boundary that moves with it (within FRONT_REACH)."""
    reach = NECK_REACH if place.cause == NECK else 1e-3
    if place.cause in YIELD_CAUSES:  # a boundary that moves with the front (located on the output grid)
        return any(abs(place.x - b.x) < FRONT_REACH and b.kind == FRONT for b in breaks)
    if place.cause == PROFILE_KINK:
        return any(abs(place.x - b.x) < reach and b.kind == KINKED for b in breaks)
    return place.cause in (SUPPORT_EDGE, NECK) and any(abs(place.x - b.x) < reach for b in breaks)


PATH_WHAT = "material path"  # ``Break.what`` of the boundary on the wall that left an upwind support edge at t = 0


def follows_material_path(breaks: list, t0: float) -> bool:
    """Whether the spectral scheme puts a boundary on the material path of the wall that sat at
    the outermost of these (fixed) boundaries at t = 0: that one upwind (the wall flows on its pole
    side only, so beyond it the wall keeps its shape and carries the kink in kappa_s's slope that
    the edge's start of flow leaves), the others patched or upwind, the run from t = 0, and room
    beyond the edge for an element between it and the path and one beyond the path."""
    kinds = [b.kind for b in breaks]
    return bool(kinds and kinds[-1] == UPWIND and all(k in (PATCHED, UPWIND) for k in kinds) and t0 == 0.0
                and breaks[-1].x < 1.0 - 3.0 * EDGE_MARGIN)


def auto_reason(model, state, follows_tip: bool, places: list, horizon: Optional[float] = None) -> str:
    """Why ``numerics.scheme = "auto"`` keeps the spectral scheme where the solution is not smooth
    at ``places`` (``nonsmooth.Place``s inside the zone): the scheme puts element boundaries at
    every one of them (for profiles that change in time, at each place's time over the run up to
    ``horizon``). Empty when it does not (a yield front, a slope kink, a material zone...)."""
    if not follows_tip or state.closed:
        return ""
    breaks, _ = element_breaks(model, float(state.growth_length))
    if not breaks and horizon is not None and np.isfinite(horizon) and state.time == 0.0:
        return _changing_reason(model, float(state.growth_length), places, float(horizon))
    if not breaks or not all(covered(p, breaks) for p in places):
        return ""
    # measured: the paper scheme at about second order at support edges, first order at kinks (section 14)
    paper = "first order at a kink" if any(b.kind == KINKED for b in breaks) else "second order"
    path = ""
    if follows_material_path(breaks, float(state.time)):
        path = (f", and one on the material path of the wall that sat at the support edge at x = {breaks[-1].x:.3f} "
                "at t = 0, which carries outward the kink in kappa_s's slope that the edge's start of flow leaves "
                f"(from when that wall is {EDGE_MARGIN:g} of the zone beyond the edge to {EDGE_MARGIN:g} before its "
                "end)")
    return ("auto: the spectral scheme, on spectral elements whose boundaries sit where the solution is not smooth "
            "inside the growth zone, at " + "; ".join(p.describe() for p in places)
            + " (boundaries at " + describe_breaks(breaks, float(state.growth_length)) + path
            + f"): it converges there as on a smooth shape, the paper scheme at about {paper} "
              "(docs/stability.md)")


def _changing_reason(model, s_n: float, places: list, horizon: float) -> str:
    """``auto_reason`` for profiles that change in time: boundaries that stay put while their kinds
    change (``switching_breaks``) or that move with a support edge (``moving_breaks``), each
    covering every place at the place's own time."""
    switching, _ = switching_breaks(model, s_n, horizon)
    if switching is not None:
        if not all(covered(p, switching.breaks_at(p.t) or []) for p in places):
            return ""
        return ("auto: the spectral scheme, on spectral elements whose boundaries sit where the solution is not "
                "smooth inside the growth zone, at " + "; ".join(p.describe() for p in places)
                + " (boundaries that stay put while the profiles' amplitudes change, each patched or upwind as the "
                  "extensibility there is at each change: " + describe_breaks(switching.breaks_at(0.0) or [], s_n)
                + " at t = 0): it converges there at about second order, where the wall carries a kink outward from "
                  "an edge beyond which the flow has stopped (no boundary follows that kink's material path while "
                  "the profiles change), several times closer than the paper scheme at the same cost (docs/model.md "
                  "section 14)")
    motion, _ = moving_breaks(model, s_n, horizon)
    if motion is None:
        return ""
    if not all(covered(p, _breaks_at(motion, p.t)) for p in places):
        return ""
    moving = [b for i, b in enumerate(motion.breaks) if i not in motion.fixed]
    return ("auto: the spectral scheme, on spectral elements whose boundaries sit where the solution is not smooth "
            "inside the growth zone, at " + "; ".join(p.describe() for p in places)
            + " (boundaries that move with the profiles' support edges, the nodes on a moving frame: "
            + describe_breaks(moving, s_n) + " at t = 0, and one that stays put between them and the pole): it "
              "converges there as on a smooth shape, the paper scheme at about second order (docs/model.md section 14)")


def _breaks_at(motion: MovingBreaks, t: float) -> list:
    """The boundaries of ``motion`` where they are at time t."""
    x, _ = motion.at(t)
    return [Break(x=float(v), kind=b.kind, what=b.what) for v, b in zip(x, motion.breaks)]


def describe_breaks(breaks: list, s_n: float) -> str:
    """'x = 0.250 (patched), ...' for ``tipcli explain`` and a scheme reason."""
    def where(b: Break) -> str:
        if b.what == POLE_SIDE:
            return "where the pole's element ends"
        if b.what == PATH_WHAT:
            return "on the material path of the wall that sat at the support edge at t = 0"
        if b.kind == FRONT:
            return "on the yield front, moving with it"
        return f"kink in the slope of the {b.what}" if b.kind == KINKED else f"support edge of the {b.what}"

    return ", ".join(f"s = {b.x * s_n:.4g} (x = {b.x:.3f}, {b.kind}, {where(b)})" for b in breaks)


def tail_ratio(pieces: list) -> float:
    """The largest of the top eighth of each element's coefficients over that element's largest."""
    worst = 0.0
    for c in pieces:
        c = np.abs(c)
        top = c.max()
        if not np.isfinite(top):
            return float(top)
        if top > 0.0:
            worst = max(worst, float(c[-max(2, len(c) // 8):].max() / top))
    return worst


def tail_sum(pieces: list) -> float:
    """The largest over the elements of the sum of the top eighth of its coefficients' magnitudes."""
    return max(float(np.abs(c)[-max(2, len(c) // 8):].sum()) for c in pieces)
