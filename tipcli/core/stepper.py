"""Time steppers. ``PaperStepper`` is the paper's algorithm, steps i-v (MODEL.md section 6).

All steppers share one contract: they own a ``CellState`` and advance it with ``step``,
which returns a ``StepReport``. The run loop knows nothing else about them.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from .geometry import mirrored_spline
from .model import Evaluation, GrowthModel, NumericalInstability
from .shapes import Outline

FOLLOW_TIP = "follow-tip"
MATERIAL = "material"
BOUNDARY_MODES = (FOLLOW_TIP, MATERIAL)
# A pole curvature this far below its initial value means the pole has flattened: the
# membrane stress there grows without bound and the thin-shell model no longer applies.
FLAT_POLE_RATIO = 1e-3
# The largest ``safety`` of the paper scheme's automatic step. At 1.0 the step is the classical
# explicit-diffusion limit ds^2 / (2 D) for the estimate D of ``stable_time_step`` (which counts
# the excess-stress term twice when there is no yield stress); up to it, runs agree with runs at
# safety 0.25 to well within the scheme's spatial error, and at 1.5 they are 20% off
# (docs/stability.md, "Limits and guards").
SAFETY_MAX = 1.0


@dataclass
class CellState:
    """The cell at one time: growth zone p_0..p_N (pole first) and the shank behind it.

    time in the scenario's time unit, lengths in its length unit.
    """

    time: float
    r: np.ndarray
    z: np.ndarray
    growth_length: float
    shank_r: np.ndarray
    shank_z: np.ndarray
    closed: bool = False
    steps: int = 0

    @classmethod
    def from_outline(cls, outline: Outline, time: float = 0.0) -> "CellState":
        return cls(time=time, r=outline.r.copy(), z=outline.z.copy(), growth_length=outline.growth_length,
                   shank_r=outline.shank_r.copy(), shank_z=outline.shank_z.copy(), closed=outline.closed)

    @property
    def points(self) -> int:
        return len(self.r)

    @property
    def spacing(self) -> float:
        return self.growth_length / (len(self.r) - 1)

    @property
    def s(self) -> np.ndarray:
        """Nominal arc length of the grid points."""
        return np.linspace(0.0, self.growth_length, len(self.r))

    def outline(self) -> tuple[np.ndarray, np.ndarray]:
        """The whole meridian: growth zone then shank."""
        return np.concatenate((self.r, self.shank_r)), np.concatenate((self.z, self.shank_z))

    @property
    def tip_position(self) -> float:
        return float(self.z[0])


@dataclass(frozen=True)
class StepReport:
    """What one step did: its size, what limited it, and the state it started from."""

    dt: float
    limited_by: str
    limiting_s: float
    evaluation: Evaluation


def check_evaluation(ev: Evaluation, time: float, step: int) -> None:
    """Raise NumericalInstability when the state is no longer a valid outline."""
    g = ev.geom
    checks = (
        ("non-finite curvature", g.kappa_s),
        ("non-finite circumferential curvature", g.kappa_theta),
        ("non-finite stress", ev.sigma_theta),
        ("non-finite velocity", ev.velocity.normal),
        ("non-finite velocity", ev.velocity.tangential),
    )
    for what, arr in checks:
        bad = ~np.isfinite(arr)
        if np.any(bad):
            raise NumericalInstability(what, time, float(g.s[np.argmax(bad)]), step)
    if g.kappa_s[0] <= 0.0:
        raise NumericalInstability("the pole flattened (kappa_s(0) <= 0): the membrane stress at a flat pole "
                                   "is unbounded", time, 0.0, step)
    inner = g.r[1:-1] if g.closed else g.r[1:]
    if np.any(inner <= 0.0):
        i = int(np.argmax(inner <= 0.0)) + 1
        raise NumericalInstability("the meridian crossed the cell axis", time, float(g.s[i]), step)
    if np.any(g.kappa_theta <= 0.0):
        i = int(np.argmax(g.kappa_theta <= 0.0))
        raise NumericalInstability("circumferential curvature became non-positive (wall folded back)",
                                   time, float(g.s[i]), step)


def wall_stress_scale(wall) -> np.ndarray | float:
    """How much faster than a transversely isotropic wall this wall responds to a stress change.

    Under a uniaxial stress sigma_i the Hill effective stress is sqrt(G + H) |sigma_s| or
    sqrt(F + H) |sigma_theta|; the transversely isotropic wall has G + H = F + H = 1 for every
    flow coupling, so its scale is 1. A Hill wall F = G = H = 50 has scale 10: its effective
    stress, and so its strain rates and their sensitivity to the shape, are ten times larger.
    """
    if not hasattr(wall, "H"):
        return 1.0
    F, G, H = (np.asarray(c, dtype=float) for c in (wall.F, wall.G, wall.H))
    return np.sqrt(np.maximum(np.maximum(G + H, F + H), 0.0))


def stable_time_step(ev: Evaluation, spacing: float, safety: float = 0.5) -> tuple[float, str, float]:
    """A time step the explicit scheme can take from this state: (dt, limit name, s of the limit).

    A normal perturbation w of the wall changes kappa_s by -w'', the hoop stress by
    sigma_s w''/kappa_theta and so V_n by about Phi sigma_s / kappa_theta^2 * w'': the scheme
    is a diffusion with local coefficient D = Phi sigma_s (1 + excess/sigma_e) / kappa_theta^2,
    stable for dt < ds^2 / (2 D). A second limit keeps any point from moving more than a
    fraction of the spacing in one step. A Hill wall multiplies D by its stress scale
    (``wall_stress_scale``).
    """
    g = ev.geom
    sigma_e = np.maximum(ev.rates.effective_stress, 1e-300)
    active = ev.rates.excess_stress > 0.0
    stiffness = np.where(active, ev.extensibility * np.abs(ev.sigma_s) * (1.0 + ev.rates.excess_stress / sigma_e)
                         * wall_stress_scale(ev.wall) / g.kappa_theta**2, 0.0)
    i_d = int(np.argmax(stiffness))
    dt_diff = safety * spacing**2 / stiffness[i_d] if stiffness[i_d] > 0 else np.inf
    speed = np.hypot(ev.velocity.normal, ev.velocity.tangential)
    i_v = int(np.argmax(speed))
    dt_move = 0.25 * spacing / speed[i_v] if speed[i_v] > 0 else np.inf
    if dt_diff <= dt_move:
        return float(dt_diff), "diffusion", float(g.s[i_d])
    return float(dt_move), "displacement", float(g.s[i_v])


class Stepper(ABC):
    """The contract every time stepper meets."""

    name = "abstract"

    def __init__(self, model: GrowthModel, state: CellState, boundary: str = FOLLOW_TIP):
        if boundary not in BOUNDARY_MODES:
            raise ValueError(f"unknown growth-zone boundary mode {boundary!r}; choose from {BOUNDARY_MODES}")
        if state.closed and boundary == FOLLOW_TIP:
            raise ValueError("a closed meridian (whole sphere) needs the 'material' boundary mode")
        self.model = model
        self.state = state
        self.boundary = boundary
        self._cached = None
        self._initial_pole: Optional[float] = None

    def evaluate(self) -> Evaluation:
        """The model evaluated on the current state (cached until the state moves)."""
        st = self.state
        if self._cached is not None and self._cached[0] == (st.steps, st.time):
            return self._cached[1]
        ev = self.model.evaluate(st.r, st.z, st.time, st.closed, s_grid=st.s)
        check_evaluation(ev, st.time, st.steps)
        pole = float(ev.geom.kappa_s[0])
        if self._initial_pole is None:
            self._initial_pole = pole
        elif pole < FLAT_POLE_RATIO * self._initial_pole:
            raise NumericalInstability(
                f"the pole flattened: kappa_s(0) fell to {pole:.3g}, below {FLAT_POLE_RATIO:g} x its initial "
                f"{self._initial_pole:.3g}; the membrane stress at a flat pole is unbounded "
                f"(sigma = P / (2 delta kappa) = {ev.sigma_s[0]:.3g})", st.time, 0.0, st.steps)
        self._cached = ((st.steps, st.time), ev)
        return ev

    @abstractmethod
    def step(self, t_max: float = np.inf) -> StepReport:
        """Advance the state by one step, never past t_max."""


def _thin_append(r_new, z_new, shank_r, shank_z, spacing):
    """Prepend points leaving the growth zone to the shank (which is at rest), keeping only
    points at least half a spacing from the next kept point towards the base."""
    keep_r, keep_z = [], []
    if len(shank_r):
        lr, lz = shank_r[0], shank_z[0]
    else:
        lr, lz = np.inf, np.inf
    for pr, pz in zip(r_new[::-1], z_new[::-1]):
        if np.hypot(pr - lr, pz - lz) >= 0.5 * spacing:
            keep_r.append(pr)
            keep_z.append(pz)
            lr, lz = pr, pz
    return np.concatenate((keep_r[::-1], shank_r)), np.concatenate((keep_z[::-1], shank_z))


def remesh(r: np.ndarray, z: np.ndarray, new_length: Optional[float], points: int, closed: bool):
    """Fit a cubic spline through (r, z) by chord length, mirrored at the pole (and at a
    closing second pole), and sample ``points`` points uniformly on [0, new_length].

    Returns (r, z, u, total) where u is the chord length of the input points and total its end.
    """
    u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    total = float(u[-1])
    length = total if new_length is None else new_length
    out = mirrored_spline(u, r, z, closed)(np.linspace(0.0, length, points))
    new_r, new_z = out[:, 0].copy(), out[:, 1].copy()
    new_r[0] = 0.0
    if closed:
        new_r[-1] = 0.0
    return new_r, new_z, u, total


class PaperStepper(Stepper):
    """The paper's explicit scheme: move every point by (V_s t + V_n n) dt, then re-mesh.

    ``safety`` scales the state-based stable step (see ``stable_time_step``); ``dt`` fixes
    the step instead (still capped by the stable step unless ``unsafe`` is set).
    """

    name = "paper"

    def __init__(self, model: GrowthModel, state: CellState, boundary: str = FOLLOW_TIP,
                 safety: float = 0.5, dt: Optional[float] = None, unsafe: bool = False):
        super().__init__(model, state, boundary)
        self.safety = safety
        self.fixed_dt = dt
        self.unsafe = unsafe

    def step(self, t_max: float = np.inf) -> StepReport:
        st = self.state
        ev = self.evaluate()
        dt, limit, where = stable_time_step(ev, st.spacing, self.safety)
        if self.fixed_dt is not None and (self.unsafe or self.fixed_dt < dt):
            dt, limit, where = self.fixed_dt, "fixed", 0.0
        if t_max - st.time < dt:
            dt, limit, where = t_max - st.time, "end time", 0.0
        if not np.isfinite(dt):
            raise NumericalInstability("no part of the wall grows and no end time bounds the step", st.time)
        g = ev.geom
        v_s, v_n = ev.velocity.tangential, ev.velocity.normal
        t_r, t_z = g.tangent
        n_r, n_z = g.normal
        moved_r = st.r + (v_s * t_r + v_n * n_r) * dt
        moved_z = st.z + (v_s * t_z + v_n * n_z) * dt
        moved_r[0] = 0.0
        if st.closed:
            moved_r[-1] = 0.0
        self._advance(moved_r, moved_z)
        st.time += dt
        st.steps += 1
        return StepReport(dt=dt, limited_by=limit, limiting_s=where, evaluation=ev)

    def _advance(self, moved_r: np.ndarray, moved_z: np.ndarray) -> None:
        """Step v: re-mesh the moved growth zone and hand what left it to the shank."""
        st = self.state
        n = st.points
        if self.boundary == MATERIAL:
            r, z, _, total = remesh(moved_r, moved_z, None, n, st.closed)
            st.r, st.z, st.growth_length = r, z, total
            return
        fit_r, fit_z = moved_r, moved_z
        u_end = float(np.sum(np.hypot(np.diff(moved_r), np.diff(moved_z))))
        if u_end < st.growth_length and len(st.shank_r):
            # The zone shrank: borrow the start of the shank so the spline reaches s_N.
            fit_r = np.concatenate((moved_r, st.shank_r))
            fit_z = np.concatenate((moved_z, st.shank_z))
        r, z, u, _ = remesh(fit_r, fit_z, st.growth_length, n, False)
        leaving = u[:n] > st.growth_length
        if fit_r is moved_r:
            st.shank_r, st.shank_z = _thin_append(moved_r[leaving], moved_z[leaving], st.shank_r, st.shank_z,
                                                  st.spacing)
        else:
            # Drop the shank points now inside the growth zone.
            used = np.searchsorted(u, st.growth_length, side="right") - n
            st.shank_r, st.shank_z = st.shank_r[max(used, 0):], st.shank_z[max(used, 0):]
        st.r, st.z = r, z


STEPPERS: dict[str, type[Stepper]] = {PaperStepper.name: PaperStepper}


def _register_spectral() -> None:
    """The spectral scheme (tipcli.core.spectral) lives in its own module; it imports this one."""
    import sys

    partial = sys.modules.get(f"{__package__}.spectral")
    if partial is not None and not hasattr(partial, "SpectralStepper"):
        return  # tipcli.core.spectral is being imported first: it registers itself
    from .spectral import SpectralStepper

    STEPPERS[SpectralStepper.name] = SpectralStepper


_register_spectral()
