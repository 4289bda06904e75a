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
from .scheme import (BOUNDARY_MODES, FLAT_POLE_RATIO, FOLLOW_TIP, MATERIAL, CellState, Ladder, Option,  # noqa: F401
                     Scheme, StepReport, check_pole)

# The largest ``safety`` of the paper scheme's automatic step (its declared limit, ``PaperStepper.limits``).
# At 1.0 the step is the classical explicit-diffusion limit ds^2 / (2 D) for the estimate D of
# ``stable_time_step``, which takes the wall's own response to a hoop-stress change into account
# (``hoop_diffusion``): measured stable up to 1.0 for flow couplings 0 to 0.92 and Hill walls, and
# within the scheme's spatial error of runs at 0.25 (docs/stability.md, "The safety factor over the
# flow coupling"). Without that term a flow coupling of 0.9 was unstable from 0.75.
SAFETY_MAX = 1.0
# ``hoop_diffusion`` / HOOP_MARGIN bounds the diffusion coefficient of the step from below: the
# largest hoop response a stable run at safety 1 had, relative to the step's estimate, was 0.41
# (nu = 0.5), and the smallest unstable one 0.65 (nu = 0.8 at safety 1.0; 0.69 at nu = 0.9, 0.75).
HOOP_MARGIN = 0.4


def hoop_diffusion(ev: Evaluation) -> np.ndarray:
    """The local diffusion coefficient of the wall's normal motion (length^2 / time), from the
    constitutive law itself: a normal perturbation w changes kappa_s by -w'' and, at fixed
    kappa_theta, sigma_theta by sigma_s w'' / kappa_theta (equilibrium), so V_n changes by
    (d eps_theta / d sigma_theta) sigma_s / kappa_theta^2 w''. It grows with the flow coupling
    (3.5 times from nu = 0 to 0.92 at an isotropically stressed pole) and with a Hill wall's scale."""
    g = ev.geom
    sig_t = np.asarray(ev.sigma_theta, dtype=float)
    h = 1e-7 * np.maximum(np.abs(sig_t), 1e-300)
    rates = ev.wall.strain_rates(np.stack((ev.sigma_s, ev.sigma_s)), np.stack((sig_t, sig_t + h)),
                                 ev.extensibility, ev.yield_stress)
    slope = (rates.theta[1] - rates.theta[0]) / h
    return np.maximum(slope, 0.0) * np.abs(ev.sigma_s) / g.kappa_theta**2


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
    stable for dt < ds^2 / (2 D). A Hill wall multiplies D by its stress scale
    (``wall_stress_scale``). Where the wall's own hoop response (``hoop_diffusion``, which
    counts the flow coupling) exceeds HOOP_MARGIN x D, it sets D instead. A second limit keeps
    any point from moving more than a fraction of the spacing in one step.
    """
    g = ev.geom
    sigma_e = np.maximum(ev.rates.effective_stress, 1e-300)
    active = ev.rates.excess_stress > 0.0
    stiffness = np.where(active, ev.extensibility * np.abs(ev.sigma_s) * (1.0 + ev.rates.excess_stress / sigma_e)
                         * wall_stress_scale(ev.wall) / g.kappa_theta**2, 0.0)
    stiffness = np.maximum(stiffness, np.where(active, hoop_diffusion(ev) / HOOP_MARGIN, 0.0))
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
    limits = {"safety": SAFETY_MAX}  # the largest value of an option the scheme is stable at
    cost_model = staticmethod(paper_cost)  # a run's computer time from its steps (core/cost.py)
    description = "explicit move + re-mesh"
    numerics = {
        "safety": Option(0.5, positive=True, maximum=SAFETY_MAX,
                         doc="fraction of the state-based stable step the automatic step takes"),
        "dt": Option(None, positive=True, time=True, auto=True,
                     doc="a fixed time step (\"auto\": the state-based stable step)"),
    }
    cross_check_with = "spectral"  # a scheme that shares nothing with it but the model
    cross_check_points = 21
    ladder = Ladder(points=(11, 21, 41), quick_points=(11, 21))
    auto_rank = 1  # auto's choice where the spectral scheme converges slowly (extensions/schemes.py)

    def __init__(self, model: GrowthModel, state: CellState, boundary: str = FOLLOW_TIP,
                 safety: float = 0.5, dt: Optional[float] = None, unsafe: bool = False, **unused):
        super().__init__(model, state, boundary, **unused)
        if not 0.0 < safety <= self.limits["safety"]:
            raise ValueError(f"numerics.safety = {safety:g} is outside (0, {self.limits['safety']:g}]: above "
                             f"{self.limits['safety']:g} the paper scheme's step is unstable (docs/stability.md)")
        self.safety = safety
        self.fixed_dt = dt
        self.unsafe = unsafe

    def _evaluate_state(self) -> Evaluation:
        st = self.state
        return self.model.evaluate(st.r, st.z, st.time, st.closed, s_grid=st.s)

    def first_step(self) -> Optional[float]:
        """The stable step of the current state (``stable_time_step``), or the fixed ``dt`` when
        smaller; None when no part of the wall grows."""
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            dt, _, _ = stable_time_step(self.evaluate(), self.state.spacing, self.safety)
        if self.fixed_dt is not None:
            dt = min(dt, self.fixed_dt)
        return float(dt) if np.isfinite(dt) else None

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
        r, z, u, _ = remesh(moved_r, moved_z, st.growth_length, n, False)
        if u[-1] < st.growth_length:
            # The zone shrank (MODEL.md section 10): its end moved by V_n n like every point, and the
            # re-mesh continues the moved zone to s_N along its own end piece, so the end's curvature
            # is extrapolated from inside the zone; the resting shank stays out of the fit. The
            # shank points the continued zone now covers are dropped.
            st.shank_r, st.shank_z = _retreat(r[-1], z[-1], st.shank_r, st.shank_z)
        else:
            leaving = u[:n] > st.growth_length
            st.shank_r, st.shank_z = _thin_append(moved_r[leaving], moved_z[leaving], st.shank_r, st.shank_z,
                                                  st.spacing)
        st.r, st.z = r, z


def _retreat(end_r: float, end_z: float, shank_r: np.ndarray, shank_z: np.ndarray):
    """The shank without the points a zone ending at (end_r, end_z) covers: a point goes while the
    end is nearer its successor than it is itself (the rule the spectral scheme's shank follows)."""
    k = 0
    while (len(shank_r) - k >= 2 and np.hypot(end_r - shank_r[k + 1], end_z - shank_z[k + 1])
           < np.hypot(shank_r[k] - shank_r[k + 1], shank_z[k] - shank_z[k + 1])):
        k += 1
    return shank_r[k:], shank_z[k:]
