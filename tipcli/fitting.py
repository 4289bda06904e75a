"""Fit a scenario to observed outlines at several times (and, optionally, a tip-speed series).

The scenario is the model. Each free parameter is a numeric scenario key, named by its dotted
path (as ``--set`` takes it), with bounds. Every evaluation of the misfit is a run of the
scenario at fixed resolution (its ``numerics.points`` and, for the spectral scheme, its
``numerics.tolerance``) from t = 0 to the last observed time, stopped exactly at each observed
time. The residuals (see docs/fitting.md) are

- for each observed outline point at time t: its signed distance to the simulated outline at t
  (positive outside the cell), in length units, divided by the point's sigma;
- for each observed tip speed: simulated minus observed speed, divided by its sigma.

``scipy.optimize.least_squares`` (bounded trust region, "trf") minimises their sum of squares.
Standard errors and correlations come from the Jacobian at the optimum. This module knows
nothing of the command line; ``tipcli fit`` and ``tipcli.fit`` call ``fit``.
(The module is ``fitting``, not ``fit``, so that it never hides the function ``tipcli.fit``.)
"""
from __future__ import annotations

import csv
import difflib
import math
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import numpy as np

from .errors import ScenarioError

CORRELATION_LIMIT = 0.99     # |correlation| above this: the two parameters are not told apart
SINGULAR_LIMIT = 1e-3        # smallest / largest singular value of the column-scaled Jacobian
FIT_TOLERANCE = 1e-7         # the spectral scheme's tolerance inside a fit, unless the scenario sets one
PAPER_DIFF_STEP = 1e-2       # relative finite-difference step for a fixed-step scheme
AGREE_COST = 1e-2            # starts agree: misfit within 1 % of the best ...
AGREE_SE = 2.0               # ... and every estimate within 2 standard errors of the best
ALIGNMENTS = ("shift", "none")


# ----------------------------------------------------------------------------- free parameters


@dataclass
class FreeParameter:
    """A free scenario key: its bounds and the start (the scenario's own value)."""

    key: str
    low: float
    high: float
    start: float


def parse_free(item: str, file) -> tuple[str, float, float]:
    """``KEY=LOW:HIGH`` as (key, low, high); raises ScenarioError naming the key."""
    if "=" not in item:
        raise ScenarioError(file, item, f"--free needs KEY=LOW:HIGH, got '{item}'")
    key, text = (p.strip() for p in item.split("=", 1))
    parts = [p.strip() for p in text.split(":")]
    if not key or len(parts) != 2:
        raise ScenarioError(file, key, f"--free needs KEY=LOW:HIGH, got '{item}'")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise ScenarioError(file, key, f"--free {item}: the bounds must be numbers (in the scenario's units)") from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ScenarioError(file, key, f"--free {item}: the bounds must be finite")
    if not low < high:
        raise ScenarioError(file, key, f"--free {item}: the low bound must be below the high bound")
    return key, low, high


def _number_of(value: Any) -> Optional[float]:
    """A number from a scenario value: a number, or a quantity string in base units."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        from .units import UnitError, convert

        for kind in ("length", "stress", "time", "speed"):
            try:
                return convert(value, kind)
            except UnitError:
                continue
    return None


def scenario_value(data: dict, resolved: dict, key: str, file) -> float:
    """The value of dotted ``key`` in the scenario (its file with --set applied, else its
    defaults); raises ScenarioError when there is none or it is not a number."""
    parts = key.split(".")
    for source in (data, resolved):
        node: Any = source
        for part in parts:
            if isinstance(node, dict) and part in node:
                node = node[part]
            else:
                node = None
                break
        if node is None:
            continue
        if isinstance(node, dict):
            inner = ", ".join(f"{key}.{k}" for k, v in node.items() if _number_of(v) is not None)
            raise ScenarioError(file, key, f"--free {key}: that key is a table, not a number"
                                + (f"; free one of its numbers: {inner}" if inner else ""))
        number = _number_of(node)
        if number is None:
            raise ScenarioError(file, key, f"--free {key}: the scenario's value {node!r} is not a number")
        return number
    # Say where the path stops matching.
    node, done = data, []
    for part in parts:
        if isinstance(node, dict) and part in node:
            node, done = node[part], done + [part]
            continue
        where = ".".join(done)
        if isinstance(node, dict):
            close = difflib.get_close_matches(part, [str(k) for k in node], n=1)
            if close:
                raise ScenarioError(file, key, f"--free {key}: no key '{part}'"
                                    + (f" in [{where}]" if where else "") + f"; did you mean '{close[0]}'?")
        break
    raise ScenarioError(file, key, f"--free {key}: the scenario has no value for this key; give its start with "
                                   f"--set {key}=VALUE (or check the spelling)")


# ----------------------------------------------------------------------------- observations


@dataclass
class Observations:
    """Observed outlines (points at several times) and, optionally, tip speeds.

    ``t, r, z, sigma``: one entry per outline point (length units; sigma None: not given);
    ``speed_t, speed, speed_sigma``: the tip-speed series (speed units), possibly empty.
    """

    t: np.ndarray
    r: np.ndarray
    z: np.ndarray
    sigma: Optional[np.ndarray]
    speed_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    speed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    speed_sigma: Optional[np.ndarray] = None
    file: str = ""
    speed_file: str = ""

    @property
    def times(self) -> np.ndarray:
        return np.unique(self.t)

    @property
    def all_times(self) -> np.ndarray:
        return np.unique(np.concatenate((self.t, self.speed_t)))

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("t", "r", "z", "sigma", "speed_t", "speed", "speed_sigma")}
        out = {k: (None if v is None else np.asarray(v).tolist()) for k, v in out.items()}
        out.update(file=self.file, speed_file=self.speed_file)
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Observations":
        arr = {k: (None if d[k] is None else np.asarray(d[k], dtype=float))
               for k in ("t", "r", "z", "sigma", "speed_t", "speed", "speed_sigma")}
        return cls(**arr, file=d.get("file", ""), speed_file=d.get("speed_file", ""))


# A header cell shown back in an error: a plain column name (anything else may be a file's contents).
_HEADER_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_ .()-]{0,31}$")


def _read_columns(path: Path, required: Sequence[str], optional: Sequence[str]) -> dict:
    """The numeric columns of a CSV file (``#`` comment lines allowed); ScenarioError otherwise."""
    from .tables import file_problem

    problem = file_problem(path)
    if problem is not None:
        raise ScenarioError(path, "", f"data file {problem}")
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            lines = [(i + 1, line) for i, line in enumerate(fh) if line.strip() and not line.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(path, "", f"cannot be read as UTF-8 text: {exc}") from None
    if not lines:
        raise ScenarioError(path, "", "the file is empty: it needs a header line with columns "
                                      f"{', '.join(required)}")
    from .tables import column_name

    header = [column_name(h) for h in next(csv.reader([lines[0][1]]))]  # "t [min]" -> "t"
    missing = [c for c in required if c not in header]
    if missing:
        named = all(_HEADER_NAME.match(h) for h in header) and len(header) <= 20
        has = f"the header has {', '.join(header)}" if named and header else \
            "its first line is not a header of column names"
        raise ScenarioError(path, "", f"needs the columns {', '.join(required)} (optional: {', '.join(optional)}) "
                                      f"named in its first line; {has}")
    wanted = [c for c in list(required) + list(optional) if c in header]
    index = {c: header.index(c) for c in wanted}
    out: dict = {c: [] for c in wanted}
    for lineno, line in lines[1:]:
        row = next(csv.reader([line]))
        if len(row) < len(header):
            raise ScenarioError(path, "", f"line {lineno}: {len(row)} values for {len(header)} columns")
        for c in wanted:
            text = row[index[c]].strip()
            try:
                value = float(text)
            except ValueError:
                shown = f"{text!r} " if len(text) <= 24 and text.isprintable() else ""
                raise ScenarioError(path, "", f"line {lineno}: column {c}: {shown}is not a number") from None
            if not math.isfinite(value):
                raise ScenarioError(path, "", f"line {lineno}: column {c}: {text!r} is not a finite number")
            out[c].append(value)
    if not out[required[0]]:
        raise ScenarioError(path, "", "the file has a header but no data rows")
    arrays = {c: np.asarray(v, dtype=float) for c, v in out.items()}
    if "sigma" in arrays and np.any(arrays["sigma"] <= 0):
        raise ScenarioError(path, "", "column sigma: every sigma must be positive")
    return arrays


def read_observations(path, speeds=None) -> Observations:
    """Observed outlines (CSV t,r,z[,sigma]: per time, pole first, one flank) and an optional
    tip-speed series (CSV t,speed[,sigma]); raises ScenarioError naming the file and the problem."""
    path = Path(path)
    cols = _read_columns(path, ("t", "r", "z"), ("sigma",))
    t, r, z = cols["t"], cols["r"], cols["z"]
    if np.any(t < 0):
        raise ScenarioError(path, "", f"column t: times must not be negative, got {t.min():g}")
    for tk in np.unique(t):
        sel = t == tk
        rk, zk = r[sel], z[sel]
        if len(rk) < 3:
            raise ScenarioError(path, "", f"the outline at t = {tk:g} has {len(rk)} point(s); each time needs "
                                          "at least 3")
        scale = max(float(np.max(np.abs(rk))), float(np.ptp(zk)), 1e-300)
        if abs(rk[0]) > 1e-6 * scale:
            raise ScenarioError(path, "", f"the outline at t = {tk:g} must start at the axis (r = 0, the pole), "
                                          f"got r = {rk[0]:g}")
        if np.any(rk < 0):
            raise ScenarioError(path, "", f"the outline at t = {tk:g} has negative r: give one flank, r >= 0")
    obs = Observations(t=t, r=r, z=z, sigma=cols.get("sigma"), file=str(path))
    if speeds is not None:
        spath = Path(speeds)
        sc = _read_columns(spath, ("t", "speed"), ("sigma",))
        if np.any(sc["t"] < 0):
            raise ScenarioError(spath, "", "column t: times must not be negative")
        if len(np.unique(sc["t"])) != len(sc["t"]):
            raise ScenarioError(spath, "", "column t: each time may have one tip speed only")
        if np.any(sc["speed"] < 0):
            i = int(np.argmin(sc["speed"]))
            raise ScenarioError(spath, "", f"column speed: tip speeds must not be negative (the tip advances "
                                           f"along +z in every run), got {sc['speed'][i]:g} at t = {sc['t'][i]:g}")
        obs.speed_t, obs.speed, obs.speed_sigma, obs.speed_file = sc["t"], sc["speed"], sc.get("sigma"), str(spath)
    return obs


# ----------------------------------------------------------------------------- distances


def _outline_spline(r: np.ndarray, z: np.ndarray, mirror: bool = True):
    """A smooth curve through an outline (pole first), parametrised by chord length, mirrored
    at the pole so that it stays symmetric there. Returns (spline, u of the last point)."""
    from .core.interpolation import CubicSpline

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
    spline, u_end, u, rs, zs = _outline_spline(np.asarray(r_sim, float), np.asarray(z_sim, float), mirror)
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


# ----------------------------------------------------------------------------- the model


class RunFailed(RuntimeError):
    """A run inside the fit failed numerically (the message says where)."""


@dataclass
class Simulated:
    """The simulated outlines (time -> (r, z, growth-zone points)) and tip speeds (time -> speed)
    of one run."""

    outlines: dict
    speeds: dict
    seconds: float


class Problem:
    """The fit problem: the scenario (file, --set values, plugins), the free keys and the data."""

    def __init__(self, scenario, sets: Sequence[str], free: Sequence[FreeParameter], obs: Observations,
                 align: str = "shift", plugins: Sequence[str] = (), sigma: Optional[float] = None,
                 speed_sigma: Optional[float] = None):
        from .scenario.load import apply_overrides, load_scenario_plugins
        import sys

        if sys.version_info >= (3, 11):
            import tomllib
        else:  # pragma: no cover
            import tomli as tomllib
        from .plugins import load_file

        self.file = Path(scenario)
        self.sets = list(sets)
        self.free = list(free)
        self.obs = obs
        self.align = align
        self.plugins = [str(p) for p in plugins]
        for f in self.plugins:
            load_file(f)
        raw = tomllib.loads(self.file.read_text(encoding="utf-8"))
        self.data = apply_overrides(raw, self.sets, self.file)
        load_scenario_plugins(self.data, self.file)
        self.runs = 0
        self.failures = 0
        self.run_seconds = 0.0
        self.point_sigma = sigma       # a common sigma of the outline points (length), when given
        self.speed_sigma = speed_sigma
        self._weights = None
        self._cache: list = []  # the last few runs, by parameter values
        self.notes: list[str] = []
        from .scenario.load import parse_scenario

        numerics = parse_scenario(self.data, self.file).numerics
        # Runs inside the fit: the spectral scheme (named, or chosen by "auto") at a tight tolerance,
        # so that the misfit is smooth at the finite-difference step (the fitted scenario keeps the
        # scenario's own numerics).
        self.run_overrides: list[str] = []
        if numerics.scheme == "spectral" and numerics.tolerance is None:
            self.run_overrides.append(f"numerics.tolerance={FIT_TOLERANCE!r}")
        self.shifts: dict = {}  # time -> axial shift of the observed outline in the last residuals

    # the problem travels to worker processes as a plain dict
    def spec(self) -> dict:
        return {"scenario": str(self.file), "sets": self.sets, "align": self.align, "plugins": self.plugins,
                "free": [vars(p) for p in self.free], "obs": self.obs.to_dict(), "sigma": self.point_sigma,
                "speed_sigma": self.speed_sigma, "weights": None if self._weights is None else
                [w.tolist() for w in self._weights]}

    @classmethod
    def from_spec(cls, spec: dict) -> "Problem":
        p = cls(spec["scenario"], spec["sets"], [FreeParameter(**f) for f in spec["free"]],
                Observations.from_dict(spec["obs"]), spec["align"], spec["plugins"], spec["sigma"], spec["speed_sigma"])
        if spec.get("weights") is not None:
            p._weights = tuple(np.asarray(w, dtype=float) for w in spec["weights"])
        return p

    @property
    def keys(self) -> list[str]:
        return [p.key for p in self.free]

    def overrides(self, x) -> list[str]:
        return [f"{p.key}={float(v)!r}" for p, v in zip(self.free, x)]

    def scenario(self, x):
        """The Scenario at parameter values ``x`` (ScenarioError when they are invalid)."""
        from .scenario.load import apply_overrides, parse_scenario

        extra = self.overrides(x) + self.run_overrides
        sc = parse_scenario(apply_overrides(self.data, extra, self.file), self.file)
        sc.overrides = tuple(self.sets + extra)
        return sc

    def simulate(self, x) -> Simulated:
        """Run the scenario at ``x`` to each observed time (exactly); RunFailed on a numerical failure."""
        from .core.model import NumericalInstability
        from .scenario.build import BOUNDARY, build

        cache_key = tuple(float(v) for v in x)
        for k, hit in self._cache:
            if k == cache_key:
                return hit
        start = time.perf_counter()
        self.runs += 1
        built = build(self.scenario(x))
        stepper, state = built.stepper, built.stepper.state
        switches = list(built.scenario.growth_zone.switches)
        speed_times = set(np.round(self.obs.speed_t, 15).tolist())
        outlines, speeds = {}, {}
        try:
            for tk in self.obs.all_times:
                tk = float(tk)
                while state.time < tk - 1e-12 * max(1.0, tk):
                    while switches and state.time >= switches[0][0] - 1e-12 * max(1.0, tk):
                        stepper.boundary = BOUNDARY[switches.pop(0)[1]]
                    stepper.step(min(tk, switches[0][0] if switches else tk))
                r, z = state.outline()
                if not (np.all(np.isfinite(r)) and np.all(np.isfinite(z))):
                    raise NumericalInstability("the outline is not finite", state.time, None, state.steps)
                outlines[tk] = (r.copy(), z.copy(), int(state.points))
                if round(tk, 15) in speed_times:
                    speeds[tk] = float(stepper.evaluate().velocity.normal[0])
        except NumericalInstability as exc:
            self.failures += 1
            raise RunFailed(f"{exc} (t = {state.time:g})") from None
        finally:
            self.run_seconds += time.perf_counter() - start
        sim = Simulated(outlines, speeds, time.perf_counter() - start)
        self._cache = [(cache_key, sim)] + self._cache[:3]
        return sim

    def raw_residuals(self, sim: Simulated) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances of the observed points (length) and speed differences (speed)."""
        o = self.obs
        dist = np.empty(len(o.t))
        for tk in o.times:
            sel = o.t == tk
            r_sim, z_sim, n_zone = sim.outlines[float(tk)]
            dist[sel], self.shifts[float(tk)] = self.distances(r_sim, z_sim, o.r[sel], o.z[sel],
                                                               None if o.sigma is None else o.sigma[sel], n_zone)
        dv = np.array([sim.speeds[float(tk)] - v for tk, v in zip(o.speed_t, o.speed)])
        return dist, dv

    def distances(self, r_sim, z_sim, r_obs, z_obs, sigma=None, zone: Optional[int] = None) -> tuple[np.ndarray, float]:
        """Signed distances of one observed outline and the axial shift applied to it.

        alignment "shift": the observed outline slides along the axis by the shift that
        minimises its weighted sum of squared distances (one nuisance parameter per time,
        solved by Gauss-Newton, starting with the poles together); "none": no shift.
        """
        if self.align == "none":
            return signed_distances(r_sim, z_sim, r_obs, z_obs, zone), 0.0
        w2 = np.ones(len(r_obs)) if sigma is None else 1.0 / np.asarray(sigma) ** 2
        shift = float(z_sim[0] - z_obs[0])
        for _ in range(6):
            d = signed_distances(r_sim, z_sim, r_obs, z_obs + shift, zone)
            h = 1e-6 * max(float(np.ptp(z_sim)), float(np.max(r_sim)), 1e-12)
            dd = (signed_distances(r_sim, z_sim, r_obs, z_obs + shift + h, zone) - d) / h
            den = float(np.sum(w2 * dd * dd))
            if den <= 0:
                break
            step = -float(np.sum(w2 * d * dd)) / den
            shift += step
            if abs(step) < 1e-12 * max(1.0, abs(shift)):
                break
        return signed_distances(r_sim, z_sim, r_obs, z_obs + shift, zone), shift

    @property
    def nuisance(self) -> int:
        """The nuisance parameters solved inside the misfit (one axial shift per time)."""
        return len(self.obs.times) if self.align == "shift" else 0

    def weights(self) -> tuple[np.ndarray, np.ndarray]:
        """1/sigma of every outline point and every speed (the fit's weights)."""
        if self._weights is not None:
            return self._weights
        o = self.obs
        scale_l = 0.01 * max(float(np.max(o.r)), 1e-300)
        sl = o.sigma if o.sigma is not None else np.full(len(o.t), self.point_sigma or scale_l)
        scale_v = 0.01 * max(float(np.max(np.abs(o.speed))) if len(o.speed) else 1.0, 1e-300)
        sv = o.speed_sigma if o.speed_sigma is not None else np.full(len(o.speed), self.speed_sigma or scale_v)
        self._weights = (1.0 / sl, 1.0 / sv)
        return self._weights

    @property
    def sigma_given(self) -> bool:
        o = self.obs
        outline = o.sigma is not None or self.point_sigma is not None
        speed = len(o.speed) == 0 or o.speed_sigma is not None or self.speed_sigma is not None
        return outline and speed

    def penalty(self) -> np.ndarray:
        """The residuals of a failed run: every point far away (ten cell radii)."""
        wl, wv = self.weights()
        o = self.obs
        big_l = 10.0 * max(float(np.max(o.r)), 1.0)
        big_v = 10.0 * max(float(np.max(np.abs(o.speed))) if len(o.speed) else 1.0, 1.0)
        return np.concatenate((np.full(len(wl), big_l) * wl, np.full(len(wv), big_v) * wv))

    def residuals(self, x) -> np.ndarray:
        """The weighted residual vector at ``x`` (a failed run gives a large, flat penalty)."""
        try:
            dist, dv = self.raw_residuals(self.simulate(x))
        except RunFailed:
            return self.penalty()
        wl, wv = self.weights()
        return np.concatenate((dist * wl, dv * wv))

    def diff_step(self) -> float:
        """The relative finite-difference step: sqrt of the scheme's tolerance (the noise of a
        run is about the tolerance, so the step's truncation and noise errors balance there)."""
        sc = self.scenario([p.start for p in self.free])
        if sc.numerics.scheme == "spectral":
            return math.sqrt(sc.numerics.tolerance or FIT_TOLERANCE)
        return PAPER_DIFF_STEP


# ----------------------------------------------------------------------------- one start


def solve(problem: Problem, x0, on_iteration: Optional[Callable[[dict], None]] = None,
          max_nfev: Optional[int] = None) -> dict:
    """One least-squares fit from ``x0``: estimate, cost, Jacobian, status, runs, seconds."""
    from scipy.optimize import least_squares

    lo = np.array([p.low for p in problem.free])
    hi = np.array([p.high for p in problem.free])
    x0 = np.clip(np.asarray(x0, dtype=float), lo, hi)
    start = time.perf_counter()
    runs0 = problem.runs
    it = {"n": 0}

    def callback(intermediate_result):
        it["n"] += 1
        if on_iteration is not None:
            on_iteration({"iteration": it["n"], "cost": float(intermediate_result.cost),
                          "x": np.asarray(intermediate_result.x).tolist(), "runs": problem.runs - runs0,
                          "seconds": time.perf_counter() - start})

    step = problem.diff_step()
    stop = max(1e-8, 10.0 * step * step)  # changes below ten times the scheme's tolerance are noise
    res = least_squares(problem.residuals, x0, jac="2-point", bounds=(lo, hi), method="trf",
                        diff_step=step, x_scale="jac", ftol=stop, xtol=stop, max_nfev=max_nfev or 100 * (len(x0) + 1),
                        callback=callback)
    return {"x": res.x.tolist(), "x0": x0.tolist(), "cost": float(res.cost), "jac": np.asarray(res.jac).tolist(),
            "fun": res.fun.tolist(), "status": int(res.status), "message": str(res.message),
            "nfev": int(res.nfev), "njev": int(res.njev or 0), "iterations": it["n"],
            "active_mask": res.active_mask.tolist(), "runs": problem.runs - runs0,
            "failed_runs": problem.failures, "seconds": time.perf_counter() - start}


def solve_start(spec: dict, x0: list) -> dict:
    """``solve`` in a worker process (a top-level function of plain arguments, for any
    ``concurrent.futures`` executor); never raises: a failure is returned as a record."""
    try:
        return solve(Problem.from_spec(spec), x0)
    except Exception as exc:  # the start fails, the other starts go on
        return {"x": None, "x0": list(x0), "cost": math.inf, "status": -99,
                "message": f"{type(exc).__name__}: {exc}", "runs": 0, "seconds": 0.0}


# ----------------------------------------------------------------------------- uncertainty


def newey_west_lags(n: int) -> int:
    """The Newey-West rule for the number of lags of a series of n residuals: floor(4 (n/100)^(2/9))."""
    return int(math.floor(4.0 * (max(n, 1) / 100.0) ** (2.0 / 9.0)))


def correlated_covariance(jac: np.ndarray, fun: np.ndarray, groups: Sequence[np.ndarray], dof: int) -> np.ndarray:
    """The sandwich covariance (J^T J)^-1 M (J^T J)^-1 of residuals that may be correlated with
    their neighbours inside each group (the points of one outline, in order): M sums the products
    of the score terms J_i e_i at lags up to the Newey-West number, with Bartlett weights (a
    positive semi-definite estimate); times m / dof."""
    jac = np.asarray(jac, dtype=float)
    m, n = jac.shape
    score = jac * np.asarray(fun, dtype=float)[:, None]
    meat = np.zeros((n, n))
    for g in groups:
        g = np.asarray(g, dtype=int)
        sg = score[g]
        meat += sg.T @ sg
        for lag in range(1, min(newey_west_lags(len(g)), len(g) - 1) + 1):
            w = 1.0 - lag / (newey_west_lags(len(g)) + 1.0)
            c = sg[lag:].T @ sg[:-lag]
            meat += w * (c + c.T)
    bread = np.linalg.pinv(jac.T @ jac)
    return bread @ meat @ bread * (m / max(dof, 1))


def uncertainty(jac: np.ndarray, fun: np.ndarray, keys: Sequence[str], x: np.ndarray, scaled: bool,
                active: Optional[Sequence[int]] = None, nuisance: int = 0,
                groups: Optional[Sequence[np.ndarray]] = None) -> dict:
    """Standard errors, correlations, singular values and plain statements from the Jacobian.

    ``scaled``: multiply the covariance by chi2/(m - n) (sigmas estimated from the residuals);
    otherwise the sigmas are taken as given (absolute). ``nuisance``: parameters solved inside
    the misfit (they use up degrees of freedom). ``groups`` (with ``scaled``): the rows of each
    series of neighbouring residuals (one outline, pole first); each standard error is then the
    larger of the independent-noise one and the one that allows each residual to correlate with
    its neighbours (``correlated_covariance``), as the points of a traced outline do.
    """
    jac = np.asarray(jac, dtype=float)
    fun = np.asarray(fun, dtype=float)
    m, n = jac.shape
    dof = m - n - nuisance
    chi2 = float(fun @ fun)
    factor = chi2 / dof if (scaled and dof > 0) else 1.0
    norms = np.linalg.norm(jac, axis=0)
    statements = []
    dead = norms <= 1e-12 * max(float(norms.max()) if n else 0.0, 1e-300)
    for i in np.flatnonzero(dead):
        statements.append(f"{keys[i]} is not identifiable: changing it does not change the misfit")
    live = np.flatnonzero(~dead)
    weak = set()
    corr = np.full((n, n), np.nan)
    se_all = np.full(n, np.nan)
    sv = np.zeros(0)
    ratio = np.zeros(0)
    if len(live):
        js = jac[:, live] / norms[live]  # each column scaled to unit length: the test is scale-free
        _, sv, vt = np.linalg.svd(js, full_matrices=False)
        ratio = sv / sv[0] if sv[0] > 0 else np.zeros_like(sv)
        for k in np.flatnonzero(ratio < SINGULAR_LIMIT):
            v = vt[k]
            involved = [int(live[i]) for i in np.argsort(-np.abs(v)) if abs(v[i]) > 0.1]
            weak.update(involved)
            combo = " ".join(f"{'+' if v[i] >= 0 else '-'} {abs(v[i]):.2f} {keys[live[i]]}"
                             for i in np.argsort(-np.abs(v)) if abs(v[i]) > 0.1).lstrip("+ ")
            statements.append(f"not identifiable: a near-zero singular value ({ratio[k]:.1e} of the largest); the data "
                              f"do not determine the combination {combo} (each key scaled by its effect on the "
                              f"misfit), so {', '.join(keys[i] for i in involved)} cannot be told apart")
        inv_sq = 1.0 / np.maximum(sv, 1e-300) ** 2
        cov_s = (vt.T * inv_sq) @ vt  # (js^T js)^-1
        d = np.sqrt(np.diag(cov_s))
        corr[np.ix_(live, live)] = cov_s / np.outer(d, d)
        se_all[live] = d / norms[live] * math.sqrt(factor)
        se_independent = se_all.copy()
        if groups is not None and scaled and dof > 0:
            hac = correlated_covariance(jac[:, live], fun, groups, dof)
            se_all[live] = np.maximum(se_all[live], np.sqrt(np.maximum(np.diag(hac), 0.0)))
    else:
        se_independent = se_all.copy()
    for i in range(n):
        for j in range(i + 1, n):
            if np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_LIMIT:
                statements.append(f"{keys[i]} and {keys[j]} are correlated ({corr[i, j]:+.4f}): the data "
                                  "constrain a combination of them, not each one")
                weak.update((i, j))
    se_full = se_all
    errors = []
    for i in range(n):
        if dead[i] or i in weak:
            errors.append(None)  # not identifiable: no meaningful standard error
        else:
            errors.append(float(se_full[i]))
    if active is not None:
        for i, a in enumerate(active):
            if a:
                statements.append(f"{keys[i]} ended at its {'low' if a < 0 else 'high'} bound: the optimum may lie "
                                  "outside the bounds and its standard error assumes an interior optimum")
    return {"standard_errors": errors, "independent_standard_errors": [
                None if e is None else float(v) for e, v in zip(errors, se_independent)],
            "correlation": corr.tolist(), "singular_values": sv.tolist(),
            "relative_singular_values": ratio.tolist(), "chi2": chi2, "degrees_of_freedom": dof,
            "residual_variance_factor": factor, "statements": statements,
            "identifiable": not weak and not bool(dead.any())}


# ----------------------------------------------------------------------------- the fit


@dataclass
class FitResult:
    """A finished fit: the estimates by key, their errors and correlations, the residuals.

    ``estimates``/``errors``: key -> value (scenario units; error None where the parameter is
    not identifiable); ``statements``: plain sentences about identifiability and agreement;
    ``per_time``: one row per observed time (rms distance, points, speed residual).
    """

    problem: Problem
    free: list
    estimates: dict
    errors: dict
    correlation: np.ndarray
    uncertainty: dict
    best: dict
    starts: list
    starts_agree: Optional[bool]
    statements: list
    per_time: list
    point_residuals: np.ndarray
    speed_residuals: np.ndarray
    simulated: Simulated
    runs: int
    seconds: float
    diff_step: float
    jacobian_check: Optional[dict]
    sigma: dict
    shifts: dict = field(default_factory=dict)
    noise_errors: dict = field(default_factory=dict)
    discretisation: Optional[dict] = None
    written: Optional[Path] = None
    notes: list = field(default_factory=list)

    @property
    def scenario(self):
        return self.problem.scenario(self.best["x"])

    def error_bars(self) -> dict:
        """What the standard errors include and what they do not (fit.json ``error_bars``)."""
        pr = self.problem
        given = "given" if pr.sigma_given else "estimated from the residuals (chi2 / degrees of freedom)"
        include = [f"the noise of the observed points and tip speeds, as independent errors, their sigmas {given}",
                   "the linearised (Jacobian) propagation of that noise: estimate +- 2 standard errors is an "
                   "approximate 95% interval where the misfit is nearly quadratic over it"]
        if not pr.sigma_given:
            include.append("noise correlated between neighbouring points of an outline (as a traced outline's is): "
                           "each standard error is the larger of the independent-noise one and a Newey-West "
                           "(Bartlett-weighted) sandwich estimate over neighbours along each outline")
        if pr.nuisance:
            include.append(f"the {pr.nuisance} axial shifts (one per time), solved inside the misfit: the Jacobian "
                           "is that of the misfit minimised over them, and they count in the degrees of freedom")
        if self.discretisation is not None:
            include.append(f"the runs' discretisation: the estimate's move from {self.discretisation['points']} to "
                           f"{self.discretisation['fine_points']} points, added in quadrature (error_budget)")
        exclude = ["a bias of the observed outlines themselves (an outline traced from micrographs: its error is "
                   "shared by neighbouring points; docs/fitting.md measures it on synthetic images)",
                   "errors of the scenario's fixed values and of the model itself"]
        if self.discretisation is None:
            exclude.append("the runs' discretisation (not checked)")
        return {"include": include, "exclude": exclude,
                "coverage": "measured by benchmarks/bench_coverage.py (docs/fitting.md, 'Do the error bars cover "
                            "the truth?')"}

    def summary(self) -> dict:
        """The content of fit.json (without provenance)."""
        sc = self.scenario
        units = {k: sc.unit(k) for k in ("length", "stress", "time", "speed")}
        params = {}
        for p in self.free:
            i = self.problem.keys.index(p.key)
            params[p.key] = {"estimate": self.estimates[p.key], "standard_error": self.errors[p.key],
                             "error_budget": {"noise": self.noise_errors.get(p.key),
                                              "noise_if_independent": self.uncertainty.get(
                                                  "independent_standard_errors", [None] * len(self.free))[i],
                                              "discretisation": (self.discretisation["shift"][i]
                                                                 if self.discretisation else None)},
                             "start": p.start, "low": p.low, "high": p.high}
        return {
            "status": "completed" if self.best.get("status", 0) > 0 else "stopped",
            "parameters": params,
            "correlation": {"keys": [p.key for p in self.free], "matrix": np.asarray(self.correlation).tolist()},
            "identifiable": self.uncertainty["identifiable"],
            "error_bars": self.error_bars(),
            "statements": self.statements,
            "misfit": {"cost": self.best["cost"], "chi2": self.uncertainty["chi2"],
                       "degrees_of_freedom": self.uncertainty["degrees_of_freedom"],
                       "rms_distance": float(np.sqrt(np.mean(self.point_residuals ** 2))),
                       "rms_speed": (float(np.sqrt(np.mean(self.speed_residuals ** 2)))
                                     if len(self.speed_residuals) else None),
                       "definition": MISFIT_DEFINITION},
            "sigma": self.sigma,
            "singular_values": self.uncertainty["relative_singular_values"],
            "residuals_per_time": self.per_time,
            "iterations": self.best.get("iterations"), "stages": self.best.get("stages"),
            "discretisation": self.discretisation, "optimizer": {"method": "scipy.optimize.least_squares trf",
                                                                    "status": self.best.get("status"),
                                                                    "message": self.best.get("message"),
                                                                    "diff_step": self.diff_step,
                                                                    "function_evaluations": self.best.get("nfev")},
            "jacobian_check": self.jacobian_check,
            "starts": [{k: s.get(k) for k in ("x0", "x", "cost", "status", "message", "runs", "seconds")}
                       for s in self.starts],
            "starts_agree": self.starts_agree,
            "runs": self.runs, "failed_runs": self.problem.failures, "seconds": self.seconds,
            "alignment": self.problem.align, "scheme": sc.numerics.scheme, "points": sc.numerics.points,
            "tolerance": sc.numerics.tolerance, "units": units,
            "data": {"outlines": self.problem.obs.file, "tip_speeds": self.problem.obs.speed_file or None,
                     "times": self.problem.obs.times.tolist(), "points": int(len(self.problem.obs.t)),
                     "speeds": int(len(self.problem.obs.speed))},
            "scenario_file": str(self.problem.file), "overrides": self.problem.sets,
            "notes": self.notes,
        }


MISFIT_DEFINITION = ("sum of squares of: the signed distance of each observed outline point to the simulated "
                     "outline at the same time (positive outside; with alignment 'shift' each observed outline first "
                     "slides along the axis by its best least-squares shift), divided by the point's sigma; and of each "
                     "observed tip speed minus the simulated one, divided by its sigma; cost = half that sum")


def _start_points(free: Sequence[FreeParameter], n: int, seed: int) -> list[list[float]]:
    """The scenario's own values, then n - 1 points of a Latin hypercube inside the bounds."""
    pts = [[p.start for p in free]]
    if n > 1:
        rng = np.random.default_rng(seed)
        k = n - 1
        u = (np.argsort(rng.random((len(free), k)), axis=1) + rng.random((len(free), k))) / k
        for j in range(k):
            pts.append([p.low + (p.high - p.low) * (0.05 + 0.9 * u[i, j]) for i, p in enumerate(free)])
    return pts


def _check_seed(seed, file) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ScenarioError(file, "", f"--seed must be a non-negative integer, got {seed!r}")


def _check_bound(file: Path, sets: list) -> None:
    """A bound is checked as ``tipcli check`` checks the scenario at it: loaded, then built (the
    model's limits, ranges and predicted work), not run. Raises ScenarioError."""
    from .scenario.build import build
    from .scenario.load import load_scenario

    build(load_scenario(file, sets))


def prepare(scenario, data, free: Sequence[str], *, set: Sequence[str] = (), speeds=None, align: str = "shift",
            plugins: Sequence[str] = (), sigma: Optional[float] = None, speed_sigma: Optional[float] = None,
            starts: int = 1, seed: int = 0) -> Problem:
    """Check the scenario, the free keys and the data and return the fit Problem (no run yet).

    ``free``: ``KEY=LOW:HIGH`` strings; the start is the scenario's own value of each key
    (refused when outside its bounds). Raises ScenarioError naming the file, key and problem.
    """
    from .scenario.load import load_scenario

    file = Path(scenario)
    if align not in ALIGNMENTS:
        raise ScenarioError(file, "", f"alignment must be one of {', '.join(ALIGNMENTS)}, got {align!r}")
    if not free:
        raise ScenarioError(file, "", "give at least one free parameter: --free KEY=LOW:HIGH")
    if starts < 1:
        raise ScenarioError(file, "", f"--starts must be at least 1, got {starts}")
    _check_seed(seed, file)
    for value, name in ((sigma, "--sigma"), (speed_sigma, "--speed-sigma")):
        if value is not None and not (value > 0 and math.isfinite(value)):
            raise ScenarioError(file, "", f"{name} must be a positive number, got {value:g}")
    from .plugins import PluginError, load_file

    for f in plugins:
        try:
            load_file(f)
        except PluginError as exc:
            raise ScenarioError(Path(f), "plugins", str(exc)) from None
    sc = load_scenario(file, list(set))
    import sys

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    from .scenario.load import apply_overrides

    raw = apply_overrides(tomllib.loads(file.read_text(encoding="utf-8")), list(set), file)
    params: list[FreeParameter] = []
    for item in free:
        key, low, high = parse_free(item, file)
        if key in [p.key for p in params]:
            raise ScenarioError(file, key, f"--free {key} is given twice")
        start = scenario_value(raw, sc.resolved, key, file)
        if not low <= start <= high:
            raise ScenarioError(file, key, f"--free {item}: the start, the scenario's value {start:g}, lies outside "
                                           f"the bounds; widen them or set a start with --set {key}=VALUE")
        for bound, which in ((low, "low"), (high, "high")):
            try:
                _check_bound(file, list(set) + [f"{key}={bound!r}"])
            except ScenarioError as exc:
                raise ScenarioError(file, key, f"--free {item}: the {which} bound {bound:g} is not a valid value: "
                                               f"{exc.message}") from None
        params.append(FreeParameter(key, low, high, start))
    obs = read_observations(data, speeds)
    t_end = sc.stop.t_end
    for times, where in ((obs.t, Path(data)), (obs.speed_t, Path(obs.speed_file or data))):
        late = times[times > t_end * (1 + 1e-12)] if times is not None else np.empty(0)
        if len(late):
            raise ScenarioError(where, "", f"the data hold times up to t = {late.max():g}, after the scenario's "
                                           f"t_end = {t_end:g}; raise it with --set stop.t_end=...")
    m = len(obs.t) + len(obs.speed)
    unknowns = len(params) + (len(obs.times) if align == "shift" else 0)
    if m <= unknowns:
        raise ScenarioError(Path(data), "", f"too few data: {m} observations for {len(params)} free parameters"
                                            + (f" and {len(obs.times)} axial shift{'s' * (len(obs.times) != 1)} (one per time)" if align == "shift"
                                               else "") + "; the fit needs more observations than unknowns")
    problem = Problem(file, list(set), params, obs, align, plugins, sigma, speed_sigma)
    if sc.numerics.scheme != "spectral":
        problem.notes.append(f"scheme '{sc.numerics.scheme}': each run is slow and its step sizes change with the "
                             "parameters; --set numerics.scheme=spectral is faster and smoother")
    if sc.numerics.accuracy is not None:
        problem.notes.append("numerics.accuracy is ignored: the fit runs at fixed resolution (numerics.points)")
    if sc.stop.rules:
        problem.notes.append("the stopping rules are ignored: each run goes to the last observed time")
    return problem


def fit(scenario, data, free: Sequence[str], *, set: Sequence[str] = (), speeds=None, align: str = "shift",
        starts: int = 1, seed: int = 0, workers: Optional[int] = None, executor: str = "local",
        scheduler: Optional[str] = None, plugins: Sequence[str] = (), sigma: Optional[float] = None,
        speed_sigma: Optional[float] = None, on_iteration: Optional[Callable[[dict], None]] = None,
        on_start_done: Optional[Callable[[int, dict], None]] = None, check_jacobian: bool = True,
        check_discretisation: bool = True) -> FitResult:
    """Fit the ``free`` keys (``KEY=LOW:HIGH`` strings) of ``scenario`` to the outlines in
    ``data`` (CSV t,r,z[,sigma]) and the tip speeds in ``speeds`` (CSV t,speed[,sigma]).

    The start is the scenario's own value of each key (refused when outside its bounds);
    ``starts`` > 1 adds starts inside the bounds, run on the sweep executors (``executor``
    "local" or "dask", ``workers``). Raises ScenarioError for invalid input and RunFailed
    when the scenario cannot be run at the start.
    """
    problem = prepare(scenario, data, free, set=set, speeds=speeds, align=align, plugins=plugins, sigma=sigma,
                      speed_sigma=speed_sigma, starts=starts)
    return run_fit(problem, starts=starts, seed=seed, workers=workers, executor=executor, scheduler=scheduler,
                   on_iteration=on_iteration, on_start_done=on_start_done, check_jacobian=check_jacobian,
                   check_discretisation=check_discretisation)


def run_fit(problem: Problem, *, starts: int = 1, seed: int = 0, workers: Optional[int] = None,
            executor: str = "local", scheduler: Optional[str] = None,
            on_iteration: Optional[Callable[[dict], None]] = None,
            on_start_done: Optional[Callable[[int, dict], None]] = None, check_jacobian: bool = True,
            check_discretisation: bool = True) -> FitResult:
    """Fit a prepared Problem (see ``fit``). ``check_discretisation``: one run at twice the points
    at the optimum; the estimate's move is carried in the standard errors (``discretisation``)."""
    _check_seed(seed, problem.file)
    t0 = time.perf_counter()
    params, obs = problem.free, problem.obs
    sigma, speed_sigma = problem.point_sigma, problem.speed_sigma
    notes = problem.notes
    x_start = [p.start for p in params]
    try:
        problem.simulate(x_start)
    except RunFailed as exc:
        raise RunFailed(f"the scenario fails at its own values: {exc}") from None
    diff_step = problem.diff_step()

    def refine(x0, on_it=None):
        two = not problem.sigma_given and len(obs.speed)
        first = ("outlines and tip speeds, each group weighted by 1% of its largest value" if two
                 else "the given weights")

        def staged(k):
            if on_it is None:
                return None
            return lambda info: on_it({**info, "stage": k, "stages": 2 if two else 1})

        rec = solve(problem, x0, on_iteration=staged(1))
        rec["stages"] = [_stage_record(problem, rec, 1, first)]
        if two:
            # Two groups of residuals in different units: estimate each group's sigma from its
            # residuals at the optimum, reweight, and go on from there (stage 2; its misfit is in
            # the new weights, so it is not comparable with stage 1's).
            dist, dv = problem.raw_residuals(problem.simulate(rec["x"]))
            n_l, n_v = len(dist), len(dv)
            share = len(params) * np.array([n_l, n_v]) / (n_l + n_v)
            s_l = math.sqrt(float(dist @ dist) / max(n_l - share[0], 1.0)) or 1e-12
            s_v = math.sqrt(float(dv @ dv) / max(n_v - share[1], 1.0)) or 1e-12
            problem._weights = (np.full(n_l, 1.0 / s_l) if obs.sigma is None and sigma is None else problem.weights()[0],
                                np.full(n_v, 1.0 / s_v) if obs.speed_sigma is None and speed_sigma is None
                                else problem.weights()[1])
            rec2 = solve(problem, rec["x"], on_iteration=staged(2))
            rec2["stages"] = rec["stages"] + [_stage_record(
                problem, rec2, 2, f"reweighted by the sigmas estimated at stage 1's optimum (outline {s_l:.3g}, "
                                  f"speed {s_v:.3g})")]
            for k in ("runs", "seconds", "nfev", "iterations"):
                rec2[k] = rec2.get(k, 0) + rec.get(k, 0)
            rec = rec2
        return rec

    points = _start_points(params, starts, seed)
    records: list[dict] = []
    if starts == 1:
        records.append(refine(points[0], on_iteration))
        if on_start_done:
            on_start_done(0, records[0])
    else:
        from concurrent.futures import as_completed

        from .sweep.execute import SweepExecutor

        spec = problem.spec()
        with SweepExecutor(executor, workers, scheduler) as pool:
            futures = {pool.executor.submit(solve_start, spec, x0): i for i, x0 in enumerate(points)}
            done: dict = {}
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    done[i] = fut.result()
                except Exception as exc:  # a worker died
                    done[i] = {"x": None, "x0": points[i], "cost": math.inf, "status": -99,
                               "message": f"worker error: {type(exc).__name__}: {exc}", "runs": 0, "seconds": 0.0}
                if on_start_done:
                    on_start_done(i, done[i])
        records = [done[i] for i in range(len(points))]
        problem.runs += sum(r.get("runs", 0) for r in records)
        ok = [r for r in records if r.get("x") is not None]
        if not ok:
            raise RunFailed("every start failed: " + records[0].get("message", ""))
        # Polish the best start here (its Jacobian and the group weights are this process's).
        best0 = min(ok, key=lambda r: r["cost"])
        polished = refine(best0["x"], on_iteration)
        records.append({**polished, "x0": best0["x"], "message": "polish of the best start: " + polished["message"]})
    ok = [r for r in records if r.get("x") is not None]
    best = min(ok, key=lambda r: r["cost"]) if len(records) == 1 else records[-1]
    x = np.asarray(best["x"], dtype=float)
    keys = [p.key for p in params]
    groups = [np.flatnonzero(obs.t == tk) for tk in obs.times]
    if len(obs.speed):
        groups.append(len(obs.t) + np.argsort(obs.speed_t))
    unc = uncertainty(np.asarray(best["jac"]), np.asarray(best["fun"]), keys, x, scaled=not problem.sigma_given,
                      active=best.get("active_mask"), nuisance=problem.nuisance, groups=groups)
    statements = list(unc["statements"])
    noise_se = list(unc["standard_errors"])
    se = list(noise_se)
    disc = (discretisation(problem, x, np.asarray(best["jac"]), np.asarray(best["fun"]))
            if check_discretisation else None)
    if disc is not None:
        for i, k in enumerate(keys):
            d = disc["shift"][i]
            if noise_se[i] is not None:
                se[i] = math.hypot(noise_se[i], d)
                if abs(d) > 0.5 * noise_se[i]:
                    statements.append(f"the runs' discretisation moves {k} by {d:+.2g} ({abs(d) / noise_se[i]:.1f} "
                                      f"noise standard errors) from {disc['points']} to {disc['fine_points']} points: "
                                      "carried in its standard error; raise numerics.points to shrink it")
    elif check_discretisation:
        statements.append("the runs' discretisation could not be checked (the run at twice the points failed or the "
                          "scheme takes no more points): the standard errors count the noise only")
    agree = None
    if starts > 1:
        finals = [r for r in records[:-1] if r.get("x") is not None]
        agree = True
        for r in finals:
            if r["cost"] > best["cost"] * (1 + AGREE_COST) + 1e-300:
                agree = False
                continue
            for i, k in enumerate(keys):
                tol = AGREE_SE * se[i] if se[i] else 1e-3 * max(abs(x[i]), params[i].high - params[i].low)
                if abs(r["x"][i] - x[i]) > tol:
                    agree = False
        failed = len(records) - 1 - len(finals)
        if agree:
            statements.append(f"the {len(finals)} starts agree: each reached the same misfit and estimates within "
                              f"{AGREE_SE:g} standard errors")
        else:
            worse = [r for r in finals if r["cost"] > best["cost"] * (1 + AGREE_COST)]
            statements.append(f"the starts do not agree: {len(worse)} of {len(finals)} ended at a higher misfit "
                              "(local minima) or at other estimates; the best is reported")
        if failed:
            statements.append(f"{failed} start(s) failed")
    if best.get("status") == 0:
        statements.append(f"the fit stopped at its limit of {best.get('nfev')} evaluations before converging: the "
                          "estimates are where it stopped")
    if problem.failures:
        statements.append(f"{problem.failures} run(s) failed numerically during the fit (they counted as a large "
                          "misfit)")
    jcheck = None
    if check_jacobian:
        jcheck = _check_jacobian(problem, x, np.asarray(best["jac"]), np.asarray(best["fun"]), diff_step)
        if jcheck["relative_difference"] > 0.05:
            statements.append(f"the finite-difference Jacobian changes by {100 * jcheck['relative_difference']:.0f}% "
                              "when the step is doubled: the misfit is not smooth at the scheme's tolerance "
                              "(lower numerics.tolerance); the standard errors are rough")
    sim = problem.simulate(x)
    dist, dv = problem.raw_residuals(sim)
    wl, wv = problem.weights()
    per_time = []
    for tk in obs.all_times:
        sel = obs.t == tk
        row = {"t": float(tk), "points": int(sel.sum()), "shift": problem.shifts.get(float(tk)) if sel.any() else None,
               "rms_distance": float(np.sqrt(np.mean(dist[sel] ** 2))) if sel.any() else None,
               "max_distance": float(np.max(np.abs(dist[sel]))) if sel.any() else None}
        vs = obs.speed_t == tk
        if vs.any():
            row["observed_speed"] = float(obs.speed[vs][0])
            row["simulated_speed"] = float(sim.speeds[float(tk)])
            row["speed_residual"] = float(dv[vs][0])
        per_time.append(row)
    sigma_info = {"source": "given" if problem.sigma_given else "estimated from the residuals",
                  "outline": float(1.0 / np.median(wl)) if len(wl) else None,
                  "speed": float(1.0 / np.median(wv)) if len(wv) else None}
    if not problem.sigma_given:
        s = math.sqrt(unc["residual_variance_factor"])
        sigma_info["outline"] = sigma_info["outline"] * s if sigma_info["outline"] else None
        if sigma_info["speed"]:
            sigma_info["speed"] *= s
    return FitResult(problem=problem, free=params, estimates=dict(zip(keys, x.tolist())),
                     errors=dict(zip(keys, se)), noise_errors=dict(zip(keys, noise_se)), discretisation=disc, correlation=np.asarray(unc["correlation"]), uncertainty=unc,
                     best=best, starts=records, starts_agree=agree, statements=statements, per_time=per_time,
                     point_residuals=dist, speed_residuals=dv, simulated=sim, runs=problem.runs,
                     seconds=time.perf_counter() - t0, diff_step=diff_step, jacobian_check=jcheck,
                     sigma=sigma_info, shifts=dict(problem.shifts), notes=notes)


def _stage_record(problem: Problem, rec: dict, stage: int, weights: str) -> dict:
    """One stage of a fit: its weights, iterations, runs and misfit (in that stage's weights)."""
    fun = np.asarray(rec["fun"], dtype=float)
    wl, wv = problem.weights()
    return {"stage": stage, "weights": weights, "sigma_outline": float(1.0 / np.median(wl)) if len(wl) else None,
            "sigma_speed": float(1.0 / np.median(wv)) if len(wv) else None, "iterations": rec.get("iterations"),
            "runs": rec.get("runs"), "function_evaluations": rec.get("nfev"), "start": rec.get("x0"),
            "estimate": rec.get("x"), "cost": rec.get("cost"), "chi2": float(fun @ fun), "status": rec.get("status")}


def discretisation(problem: Problem, x: np.ndarray, jac: np.ndarray, fun: np.ndarray) -> Optional[dict]:
    """How far the estimate moves when the runs are made at about twice the points (and a tenth
    of the spectral scheme's tolerance): one Gauss-Newton step from the optimum with the fine
    residuals, dx = -J^+ (r_fine - r). None when the finer run fails or cannot be made."""
    sc = problem.scenario(x)
    points = 2 * sc.numerics.points - 1
    from .schemes import SCHEMES

    limit = SCHEMES[sc.numerics.scheme].max_points
    if limit is not None:
        points = min(points, limit)
    if points <= sc.numerics.points:
        return None
    fine = Problem.from_spec(problem.spec())
    fine.run_overrides = [o for o in problem.run_overrides if not o.startswith("numerics.tolerance=")]
    fine.run_overrides.append(f"numerics.points={points}")
    if sc.numerics.scheme == "spectral":
        fine.run_overrides.append(f"numerics.tolerance={0.1 * (sc.numerics.tolerance or FIT_TOLERANCE)!r}")
    try:
        r_fine = fine.raw_residuals(fine.simulate(x))
    except (RunFailed, ScenarioError):
        return None
    wl, wv = problem.weights()
    delta = np.concatenate((r_fine[0] * wl, r_fine[1] * wv)) - fun
    dx = -np.linalg.lstsq(jac, delta, rcond=None)[0]
    problem.runs += fine.runs
    return {"points": int(sc.numerics.points), "fine_points": int(points), "shift": dx.tolist(),
            "residual_change_rms": float(np.sqrt(np.mean(delta ** 2))), "seconds": fine.run_seconds}


def _check_jacobian(problem: Problem, x: np.ndarray, jac: np.ndarray, fun: np.ndarray, step: float) -> dict:
    """Compare the Jacobian's columns with ones from twice the step (n more runs): a smooth
    misfit gives nearly the same columns."""
    diffs = []
    for i, p in enumerate(problem.free):
        h = 2.0 * step * max(1.0, abs(x[i]))
        sign = 1.0 if x[i] + h <= p.high else -1.0
        xp = x.copy()
        xp[i] += sign * h
        col = (problem.residuals(xp) - fun) / (sign * h)
        ref = np.linalg.norm(jac[:, i])
        diffs.append(float(np.linalg.norm(col - jac[:, i]) / ref) if ref > 0 else 0.0)
    return {"step": step, "doubled_step": 2 * step, "relative_difference": max(diffs) if diffs else 0.0,
            "per_parameter": dict(zip(problem.keys, diffs))}


# ----------------------------------------------------------------------------- outputs


def _bare(key: str) -> str:
    import re

    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else '"' + key.replace('"', '\\"') + '"'


def _absolute_files(data: dict, base: Path) -> dict:
    """The scenario with its relative file references (tables, plugins, a reference outline)
    made absolute, so that the fitted scenario runs from its own folder."""
    import copy

    data = copy.deepcopy(data)

    def fix(node):
        if isinstance(node, dict):
            for k, v in node.items():
                if k == "file" and isinstance(v, str) and not Path(v).is_absolute():
                    node[k] = str((base / v).resolve())
                else:
                    fix(v)
        elif isinstance(node, list):
            for v in node:
                fix(v)

    fix(data)
    if isinstance(data.get("plugins"), list):
        data["plugins"] = [p if Path(p).is_absolute() else str((base / p).resolve()) for p in data["plugins"]]
    out = data.get("output")
    if isinstance(out, dict) and isinstance(out.get("reference_outline"), str) and not Path(out["reference_outline"]).is_absolute():
        out["reference_outline"] = str((base / out["reference_outline"]).resolve())
    return data


def toml_text(data: dict, header: str = "") -> str:
    """A scenario dict as TOML: top-level values, then one [table] per section (inner tables inline)."""
    from .sweep.design import toml_value

    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for k, v in data.items():
        if not isinstance(v, dict):
            lines.append(f"{_bare(k)} = {toml_value(v)}")
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{_bare(k)}]"]
            lines += [f"{_bare(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


def fitted_scenario_text(result: FitResult) -> str:
    """The fitted scenario as a ready-to-run TOML file."""
    from .scenario.load import apply_overrides

    pr = result.problem
    data = apply_overrides(pr.data, pr.overrides(result.best["x"]), pr.file)
    data = _absolute_files(data, pr.file.parent.resolve())
    values = ", ".join(f"{k} = {v:.6g}" + (f" +- {result.errors[k]:.2g}" if result.errors[k] else "")
                       for k, v in result.estimates.items())
    header = (f"Fitted by tipcli fit from {pr.file} to {pr.obs.file}\n{values}\n"
              "Run it with: tipcli run scenario.toml")
    return toml_text(data, header)


def write_fit(result: FitResult, out, provenance: Optional[dict] = None, plots: bool = True):
    """Write fit.json, fit.csv, residuals.csv, scenario.toml and fit.png (tables first);
    ``out``: a claimed OutputFolder or a path. Returns the OutputFolder."""
    from .output.columns import fit_units
    from .output.writer import write_csv, write_folder, write_json

    if provenance is None:
        from .provenance import provenance as current

        provenance = current()
    summary = {**result.summary(), "provenance": provenance}

    def fill(stage: Path) -> list:
        o = result.problem.obs
        write_json(stage / "fit.json", summary)
        (stage / "scenario.toml").write_text(fitted_scenario_text(result), encoding="utf-8")
        rows = [(o.t[i], o.r[i], o.z[i], o.z[i] + result.shifts.get(float(o.t[i]), 0.0), result.point_residuals[i])
                for i in range(len(o.t))]
        units = fit_units(result.scenario)  # headers name [unit] (output/columns.py)
        write_csv(stage / "residuals.csv", ("t", "r", "z", "z_aligned", "distance"), rows, units)
        cols = ["t", "points", "rms_distance", "max_distance", "shift", "observed_speed", "simulated_speed", "speed_residual"]
        write_csv(stage / "fit.csv", cols, ([row.get(c) for c in cols] for row in result.per_time), units)
        if not plots:
            return []
        try:
            plot_fit(result, stage / "fit.png")
        except Exception as exc:  # a figure that fails loses nothing else
            problems = [f"fit.png: {type(exc).__name__}: {exc}"]
            write_json(stage / "fit.json", {**summary, "output_problems": problems})
            return problems
        return []

    return write_folder(out, "fit", fill, summary["status"])


def plot_fit(result: FitResult, path: Path) -> None:
    """fit.png: observed outlines (points) over the fitted outlines at each time, and the rms
    distance (and tip-speed residual) per time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .output.plots import literal

    pr = result.problem
    o = pr.obs
    sc = result.scenario
    L = sc.unit("length")
    lu = "" if L == "1" else f" ({L})"
    has_speed = len(o.speed) > 0
    fig, axes = plt.subplots(1, 3 if has_speed else 2, figsize=(13 if has_speed else 10, 5))
    ax = axes[0]
    cmap = plt.get_cmap("viridis")
    times = o.times
    for k, tk in enumerate(times):
        c = cmap(k / max(len(times) - 1, 1))
        r_sim, z_sim, _ = result.simulated.outlines[float(tk)]
        sel = o.t == tk
        z_obs = o.z[sel] + result.shifts.get(float(tk), 0.0)
        ax.plot(r_sim, z_sim, "-", color=c, lw=1.2, label=f"t = {tk:g}")
        ax.plot(-r_sim, z_sim, "-", color=c, lw=0.6, alpha=0.4)
        ax.plot(o.r[sel], z_obs, "o", ms=3, mfc="none", color=c)
    ax.set_aspect("equal")
    ax.set_xlabel(f"r{lu}")
    ax.set_ylabel(f"z{lu}")
    ax.set_title(literal(f"{sc.name}: observed (points) and fitted (lines)"))
    ax.legend(fontsize=7, loc="lower left")
    ax = axes[1]
    rows = [row for row in result.per_time if row["rms_distance"] is not None]
    ax.plot([row["t"] for row in rows], [row["rms_distance"] for row in rows], "o-", label="rms distance")
    ax.plot([row["t"] for row in rows], [row["max_distance"] for row in rows], "s--", ms=3, label="largest distance")
    ax.set_xlabel(f"t{'' if sc.unit('time') == '1' else ' (' + sc.unit('time') + ')'}")
    ax.set_ylabel(f"distance to the fitted outline{lu}")
    ax.set_title("residual per time")
    ax.legend(fontsize=8)
    if has_speed:
        ax = axes[2]
        V = sc.unit("speed")
        ax.plot(o.speed_t, o.speed, "o", label="observed")
        ax.plot(o.speed_t, o.speed + result.speed_residuals, "-", label="fitted")
        ax.set_xlabel("t")
        ax.set_ylabel("tip speed" + ("" if V == "1" else f" ({V})"))
        ax.set_title("tip speed")
        ax.legend(fontsize=8)
    text = "; ".join(f"{k} = {v:.4g}" + (f" ± {result.errors[k]:.2g}" if result.errors[k] else " (not identifiable)")
                     for k, v in result.estimates.items())
    fig.suptitle(literal(text), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
