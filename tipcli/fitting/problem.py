"""The model side of a fit: the scenario run at parameter values, and the weighted residuals.

``Problem.simulate`` runs the scenario from t = 0 to each observed time (exactly);
``Problem.residuals`` turns a run into the residual vector the optimiser minimises.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..core.model import NumericalInstability
from ..extensions.loader import load_file
from ..scenario.build import BOUNDARY, build
from ..scenario.load import apply_overrides, load_scenario_plugins, parse_scenario, read_scenario_data
from ..extensions.schemes import tolerance_controlled
from .distances import signed_distances
from .observations import Observations
from .parameters import FreeParameter

FIT_TOLERANCE = 1e-7         # the spectral scheme's tolerance inside a fit, unless the scenario sets one
PAPER_DIFF_STEP = 1e-2       # relative finite-difference step for a fixed-step scheme
CACHED_RUNS = 4              # runs a Problem keeps, by parameter values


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
        self.file = Path(scenario)
        self.sets = list(sets)
        self.free = list(free)
        self.obs = obs
        self.align = align
        self.plugins = [str(p) for p in plugins]
        for f in self.plugins:
            load_file(f)
        raw = read_scenario_data(self.file)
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
        numerics = parse_scenario(self.data, self.file).numerics
        # Runs inside the fit: an error-controlled scheme (named, or chosen by "auto") at a tight tolerance,
        # so that the misfit is smooth at the finite-difference step (the fitted scenario keeps the
        # scenario's own numerics).
        self.run_overrides: list[str] = []
        if tolerance_controlled(numerics.scheme) and numerics.tolerance is None:
            self.run_overrides.append(f"numerics.tolerance={FIT_TOLERANCE!r}")
        self.shifts: dict = {}  # time -> axial shift of the observed outline in the last residuals

    # the problem travels to worker processes as a plain dict
    def spec(self) -> dict:
        return {"scenario": str(self.file), "sets": self.sets, "align": self.align, "plugins": self.plugins,
                "free": [vars(p) for p in self.free], "obs": self.obs.to_dict(), "sigma": self.point_sigma,
                "speed_sigma": self.speed_sigma, "run_overrides": list(self.run_overrides),
                "weights": None if self._weights is None else [w.tolist() for w in self._weights]}

    @classmethod
    def from_spec(cls, spec: dict) -> "Problem":
        p = cls(spec["scenario"], spec["sets"], [FreeParameter(**f) for f in spec["free"]],
                Observations.from_dict(spec["obs"]), spec["align"], spec["plugins"], spec["sigma"], spec["speed_sigma"])
        if spec.get("run_overrides") is not None:
            p.run_overrides = list(spec["run_overrides"])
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
        extra = self.overrides(x) + self.run_overrides
        sc = parse_scenario(apply_overrides(self.data, extra, self.file), self.file)
        sc.overrides = tuple(self.sets + extra)
        return sc

    def cached(self, x) -> Optional[Simulated]:
        """The run at ``x`` when it is one of the last few made or remembered, else None."""
        key = tuple(float(v) for v in x)
        for k, hit in self._cache:
            if k == key:
                return hit
        return None

    def remember(self, x, sim: Simulated) -> None:
        """Keep the run ``sim`` at ``x`` (made here or by a worker) among the last few."""
        self._cache = [(tuple(float(v) for v in x), sim)] + self._cache[:CACHED_RUNS - 1]

    def simulate(self, x) -> Simulated:
        """Run the scenario at ``x`` to each observed time (exactly); RunFailed on a numerical failure."""
        hit = self.cached(x)
        if hit is not None:
            return hit
        start = time.perf_counter()
        self.runs += 1
        try:
            outlines, speeds = self._run(build(self.scenario(x)))
        except RunFailed:
            self.failures += 1
            raise
        finally:
            self.run_seconds += time.perf_counter() - start
        sim = Simulated(outlines, speeds, time.perf_counter() - start)
        self.remember(x, sim)
        return sim

    def _run(self, built) -> tuple[dict, dict]:
        """Step a built scenario to each observed time: its outlines and the tip speeds asked for."""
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
            raise RunFailed(f"{exc} (t = {state.time:g})") from None
        return outlines, speeds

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

    def weighted(self, dist: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """The weighted residual vector of a run's distances and speed differences."""
        wl, wv = self.weights()
        return np.concatenate((dist * wl, dv * wv))

    def residuals(self, x) -> np.ndarray:
        """The weighted residual vector at ``x`` (a failed run gives a large, flat penalty)."""
        try:
            dist, dv = self.raw_residuals(self.simulate(x))
        except RunFailed:
            return self.penalty()
        return self.weighted(dist, dv)

    def diff_step(self) -> float:
        """The relative finite-difference step: sqrt of the scheme's tolerance (the noise of a
        run is about the tolerance, so the step's truncation and noise errors balance there)."""
        sc = self.scenario([p.start for p in self.free])
        if tolerance_controlled(sc.numerics.scheme):
            return math.sqrt(sc.numerics.tolerance or FIT_TOLERANCE)
        return PAPER_DIFF_STEP
