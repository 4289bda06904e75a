"""The paper's scheme, ``PaperStepper``: its algorithm, steps i-v (MODEL.md section 6).

The contract it meets (``Scheme``) and the state it advances (``CellState``) are in
``scheme.py``; they are re-exported here for the callers that import them from this module.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from .cost import paper_cost
from .geometry import mirrored_spline
from .model import Evaluation, GrowthModel, NumericalInstability
from .scheme import (BOUNDARY_MODES, FLAT_POLE_RATIO, FOLLOW_TIP, MATERIAL, CellState, Scheme, Stepper,  # noqa: F401
                     StepReport, check_pole)

# The largest ``safety`` of the paper scheme's automatic step. At 1.0 the step is the classical
# explicit-diffusion limit ds^2 / (2 D) for the estimate D of ``stable_time_step`` (which counts
# the excess-stress term twice when there is no yield stress); up to it, runs agree with runs at
# safety 0.25 to well within the scheme's spatial error, and at 1.5 they are 20% off
# (docs/stability.md, "Limits and guards").
SAFETY_MAX = 1.0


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


BANDED_REMESH = 100  # points from which ``remesh`` solves its spline with scipy.linalg


def remesh(r: np.ndarray, z: np.ndarray, new_length: Optional[float], points: int, closed: bool):
    """Fit a cubic spline through (r, z) by chord length, mirrored at the pole (and at a
    closing second pole), and sample ``points`` points uniformly on [0, new_length].

    Returns (r, z, u, total) where u is the chord length of the input points and total its end.
    """
    u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    total = float(u[-1])
    length = total if new_length is None else new_length
    # At every step of a long run: from 100 points SciPy's banded solver pays for its import.
    out = mirrored_spline(u, r, z, closed, banded=points >= BANDED_REMESH)(np.linspace(0.0, length, points))
    new_r, new_z = out[:, 0].copy(), out[:, 1].copy()
    new_r[0] = 0.0
    if closed:
        new_r[-1] = 0.0
    return new_r, new_z, u, total


class PaperStepper(Scheme):
    """The paper's explicit scheme: move every point by (V_s t + V_n n) dt, then re-mesh.

    ``safety`` scales the state-based stable step (see ``stable_time_step``); ``dt`` fixes
    the step instead (still capped by the stable step unless ``unsafe`` is set).
    """

    name = "paper"
    order = 2.0
    options = ("safety", "dt", "unsafe")
    cost_model = staticmethod(paper_cost)  # a run's computer time from its steps (core/cost.py)

    def __init__(self, model: GrowthModel, state: CellState, boundary: str = FOLLOW_TIP,
                 safety: float = 0.5, dt: Optional[float] = None, unsafe: bool = False, **unused):
        super().__init__(model, state, boundary, **unused)
        self.safety = safety
        self.fixed_dt = dt
        self.unsafe = unsafe

    def _evaluate_state(self) -> Evaluation:
        st = self.state
        return self.model.evaluate(st.r, st.z, st.time, st.closed, s_grid=st.s)

    def _diagnosis(self, exc: NumericalInstability) -> NumericalInstability:
        """``exc``, saying so when the last good state's pole was within twice the flat-pole
        limit: a flattening pole's unbounded stress blows the growth up in finite time, and the
        explicit step can break elsewhere (a wall folded back at the far end of the zone) in
        the last steps before the pole guard fires."""
        last = None if self._cached is None else float(self._cached[1].geom.kappa_s[0])
        initial = self._initial_pole
        if last is None or initial is None or not last < 2.0 * FLAT_POLE_RATIO * initial:
            return exc
        return NumericalInstability(f"{exc.what}, while the pole was flattening: kappa_s(0) had fallen to {last:.3g}, "
                                    f"{last / initial:.2g} of its initial {initial:.3g} (the flat-pole limit is "
                                    f"{FLAT_POLE_RATIO:g}); the membrane stress at a flat pole is unbounded",
                                    exc.time, exc.where, exc.step)

    def describe(self) -> dict:
        closed = ", closed meridian (two poles)" if self.state.closed else ""
        return {"geometry": f"geometry: {self.state.points} points, three-point curvature{closed}",
                "stepper": f"stepper: {self.name} (explicit move + cubic-spline re-mesh, "
                           + ("dt auto: state-based stable step, safety %g)" % self.safety if self.fixed_dt is None
                              else f"dt {self.fixed_dt:g})")}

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


