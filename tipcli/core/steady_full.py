"""The steady translating tip of the full model, solved directly (``tipcli steady --mode full``).

A tip translates without changing shape at speed U when the normal velocity of its wall,
computed from the wall properties exactly as in a time-dependent run (extensibility, flow
coupling or Hill wall, yield stress; frame V_s(s_N) = 0), is that of a rigid translation,
V_n(s) = U cos(phi(s)). On the arc-length frame of the spectral scheme that is the same as

    d phi/dt = kappa_s W - dV_n/ds = 0,    W = -integral_0^s kappa_s V_n      (then U = V_n(0))

(V_n' = kappa_s W and W' = -kappa_s V_n with W(0) = 0 give V_n = U cos(phi), W = -U sin(phi)).
The unknowns are those of ``spectral.ShapeEquations`` (phi at the half-Chebyshev points but
the pole, or with the extrapolated end condition the slopes q = d phi/dx = s_N kappa_s at all of
them);
the equations are the spectral scheme's right-hand side = 0, the last row being the end
condition of the growth zone, so the solution is exactly the steady state a time-dependent
spectral run with the same points and end condition settles to. They are solved by Newton's
method with a finite-difference
Jacobian computed in one vectorised call and a backtracking line search, from a quarter circle
of the zone's arc length; ``residual`` reports max |V_n - U cos(phi)| / U of the solution. Unlike the analytic
path (``steady.steady_shape``) nothing assumes normal growth or builds the extensibility from
the shape: the wall properties are the scenario's and U is an outcome.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .chebyshev import EVEN, ODD
from .model import GrowthModel
from .spectral import EXTRAPOLATED, ShapeEquations
from .steady import SteadyShape, SteadyStateError


@dataclass(frozen=True)
class TranslatingTip:
    """The solution on the collocation points (pole first) and what it took."""

    s: np.ndarray
    phi: np.ndarray
    kappa_s: np.ndarray
    tip_speed: float
    iterations: int
    residual: float
    wall_seconds: float
    points: int
    equations: ShapeEquations

    @property
    def growth_length(self) -> float:
        return float(self.s[-1])

    def curvature_at(self, s) -> np.ndarray:
        """kappa_s at arc lengths s (spectral interpolation)."""
        return self.equations.ops.interpolate(self.kappa_s, np.asarray(s, dtype=float) / self.growth_length, EVEN)

    def on_grid(self, points: int, flow_coupling: Optional[np.ndarray] = None) -> SteadyShape:
        """The shape at ``points`` uniform arc lengths, as a ``SteadyShape`` (z = 0 at s_N)."""
        ops = self.equations.ops
        s_n = self.growth_length
        x = np.linspace(0.0, 1.0, points)
        p_odd, p_even = ops.interpolation(x, ODD), ops.interpolation(x, EVEN)
        phi = p_odd @ self.phi
        r = (p_odd @ (ops.int_even @ np.cos(self.phi))) * s_n
        r[0] = 0.0
        z = -(p_even @ (ops.int_odd @ np.sin(self.phi))) * s_n
        z -= z[-1]
        kappa = p_even @ self.kappa_s
        kt = np.empty_like(kappa)
        kt[1:] = np.sin(phi[1:]) / r[1:]
        kt[0] = kappa[0]
        nu = flow_coupling if flow_coupling is not None else np.full(points, np.nan)
        return SteadyShape(s=x * s_n, r=r, z=z, phi=phi, kappa_s=kappa, kappa_theta=kt, flow_coupling=nu,
                           iterations=self.iterations, residual=self.residual)


def translating_tip(model: GrowthModel, growth_length: float, points: int = 17, time: float = 0.0,
                    tol: float = 1e-12, max_iterations: int = 60, guess: Optional[np.ndarray] = None,
                    relax: bool = True, end_condition: str = EXTRAPOLATED) -> TranslatingTip:
    """Solve V_n = U cos(phi) for the shape phi and the tip speed U (properties at ``time``).

    ``tol`` bounds the final Newton update (rad) and the residual relative to U. If Newton's
    method does not converge from the quarter circle (or ``guess``), the time-dependent spectral
    scheme first relaxes the quarter circle towards the steady state and Newton starts again from
    there (``relax``). Raises SteadyStateError when that fails too or the tip does not grow.
    """
    start = _time.perf_counter()
    try:
        tip = _newton(model, growth_length, points, time, tol, max_iterations, guess, end_condition)
    except SteadyStateError as first:
        if not relax:
            raise
        tip = None
        # Relax further each time: the closer the start, the surer Newton's convergence.
        for settle in RELAXATION:
            try:
                tip = _newton(model, growth_length, points, time, tol, max_iterations,
                              _relaxed_guess(model, growth_length, points, time, end_condition, settle), end_condition)
                break
            except SteadyStateError as exc:
                last = exc
        if tip is None:
            raise SteadyStateError(f"{first}; from shapes relaxed by the time-dependent spectral scheme: {last}. "
                                   f"Try other points (--collocation, now {points}), or run the scenario with "
                                   "tipcli run and a steady stopping rule") from None
    return _replace_wall(tip, _time.perf_counter() - start)


# The relaxations tried in turn when Newton fails: the relative rate of shape change (per time
# of one zone length at the tip speed) below which the time-dependent run is stopped.
RELAXATION = (1e-3, 1e-6)


def _replace_wall(tip: "TranslatingTip", wall: float) -> "TranslatingTip":
    from dataclasses import replace

    return replace(tip, wall_seconds=wall)


def _relaxed_guess(model: GrowthModel, growth_length: float, points: int, time: float, end_condition: str,
                   settle: float = 1e-3):
    """(phi, d phi/dx) after the time-dependent spectral scheme has nearly settled, from a
    quarter circle, once its relative rate of shape change falls below ``settle``."""
    from .shapes import hemisphere_tip
    from .spectral import SpectralStepper
    from .stepper import CellState

    radius = 2.0 * growth_length / np.pi
    outline = hemisphere_tip(radius, growth_length, 201)
    frozen = GrowthModel(extensibility=_at(model.extensibility, time), flow_coupling=_at(model.flow_coupling, time),
                         hill=None if model.hill is None else tuple(_at(p, time) for p in model.hill),
                         yield_stress=_at(model.yield_stress, time), turgor=lambda t: model.turgor(time),
                         thickness=model.thickness)
    stepper = SpectralStepper(frozen, CellState.from_outline(outline), tolerance=1e-6, points=points,
                              end_condition=end_condition)
    last = None
    try:
        for _ in range(20000):
            stepper.step()
            k = stepper.curvature()
            if last is not None:
                t_scale = growth_length / max(abs(stepper.evaluate().velocity.normal[0]), 1e-300)
                change = np.sqrt(np.mean((k - last[0]) ** 2)) / abs(k[0]) * t_scale / max(
                    stepper.state.time - last[1], 1e-300)
                if change < settle:
                    break
            last = (k, stepper.state.time)
    except Exception as exc:  # a failed relaxation leaves nothing better to start from
        raise SteadyStateError(f"no steady translating tip found: relaxing towards it failed ({exc})") from None
    return stepper._phi.copy(), None if stepper._q is None else stepper._q.copy()


def _jacobian_floor(eq: ShapeEquations, u: np.ndarray, time: float, s_n: float, m: int) -> float:
    """The residual norm below which a stalled line search counts as converged: rates of shape
    change of 1e-6 of the tip speed over the zone length at every point, times (n / 17)^2 above
    17 points, as the rows' round-off grows with the square of the points (the finite-difference
    Jacobian is then no longer accurate enough to find a descent direction)."""
    y = np.append(u, 0.0)
    phi, q, _, _ = eq.unpack_slope(y, False, s_n, time)
    kin = eq.kinematics(phi, np.array([s_n]), time, slope=q)
    speed = abs(float(kin.v_n[0, 0]))
    scale = eq.n ** 2 if eq.slope_form else 1.0  # the slope rows are d/dx of d phi/dt
    return 1e-6 * speed / s_n * scale * np.sqrt(m) * max(1.0, (eq.n / 17.0) ** 2)


def _at(profile, time):
    """A profile frozen at ``time`` (None stays None)."""
    if profile is None:
        return None
    from .model import Field

    if isinstance(profile, Field):
        fn = profile.fn
        return lambda s, t, s_n: fn(s, time, s_n, None)
    return lambda s, t, s_n: profile(s, time, s_n)


# whole: a numerical kernel (Newton's iteration with its line search and its convergence tests)
def _newton(model: GrowthModel, growth_length: float, points: int, time: float, tol: float, max_iterations: int,
            guess, end_condition: str = EXTRAPOLATED) -> "TranslatingTip":
    """Newton's method on the scheme's right-hand side = 0 for its shape unknowns (``guess``:
    phi, or (phi, d phi/dx), on the points; default the quarter circle)."""
    start = _time.perf_counter()
    eq = ShapeEquations(model, points, end_condition=end_condition, growth_length=growth_length)
    m = eq.shape_unknowns
    s_n = float(growth_length)
    if guess is None:
        guess = 0.5 * np.pi * eq.x
    phi0, q0 = guess if isinstance(guess, tuple) else (guess, None)
    u = eq.shape_vector(np.asarray(phi0, dtype=float), q0)

    def f(u: np.ndarray) -> np.ndarray:
        """The shape rows of the right-hand side for the columns of u (z_tip does not enter)."""
        y = np.vstack((u, np.zeros((1,) + u.shape[1:]))) if u.ndim == 2 else np.append(u, 0.0)
        return eq.rhs(time, y, False, s_n)[:m]

    r = f(u)
    if not np.all(np.isfinite(r)):
        raise SteadyStateError("the starting shape is not a valid outline for these wall properties")
    norm = float(np.linalg.norm(r))
    # A residual this far below the starting one is round-off: no step can reduce it further.
    round_off = 1e-10 * max(norm, 1.0)
    it = 0
    for it in range(1, max_iterations + 1):
        if norm <= round_off:
            break
        h = 1e-7 * np.maximum(np.abs(u), 1e-2)
        jac = (f(u[:, None] + np.diag(h)) - r[:, None]) / h
        if not np.all(np.isfinite(jac)):
            raise SteadyStateError("the Newton iteration left the valid shapes (non-finite Jacobian)")
        try:
            du = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            raise SteadyStateError("singular Jacobian in the steady-state Newton iteration") from None
        lam = 1.0
        while True:
            trial = u + lam * du
            rt = f(trial)
            nt = float(np.linalg.norm(rt))
            if np.isfinite(nt) and (nt < (1.0 - 1e-4 * lam) * norm or nt < 1e-13):
                break
            lam *= 0.5
            if lam < 1e-6:
                if norm <= round_off or norm <= _jacobian_floor(eq, u, time, s_n, m):
                    break
                raise SteadyStateError(f"the steady-state Newton iteration stalled (residual {norm:.3g})")
        if lam < 1e-6:  # converged to round-off: the line search found nothing left to remove
            break
        step = float(np.max(np.abs(lam * du)))
        u, r, norm = trial, rt, nt
        if step < tol:
            break
    else:
        raise SteadyStateError(f"the steady-state Newton iteration did not converge in {max_iterations} "
                               f"iterations (residual {norm:.3g})")
    phi, q, _, _ = eq.unpack_slope(np.append(u, 0.0), False, s_n, time)
    kin = eq.kinematics(phi, np.array([s_n]), time, slope=q)
    phi = phi[:, 0]
    speed = float(kin.v_n[0, 0])
    if not speed > 0.0:
        raise SteadyStateError("the steady shape does not grow at the pole (V_n(0) <= 0): no translating tip")
    # How far the solution is from a rigid translation, relative to the tip speed.
    translation = float(np.max(np.abs(kin.v_n[:, 0] - speed * np.cos(phi))) / speed)
    return TranslatingTip(s=eq.x * s_n, phi=phi, kappa_s=kin.kappa_s[:, 0], tip_speed=speed, iterations=it,
                          residual=translation, wall_seconds=_time.perf_counter() - start, points=eq.n, equations=eq)


FULL_TOLERANCE = 1e-5   # default relative error of the tip speed that the full solve refines to
ROUND_OFF = 1e-11       # relative floor of the estimate: Newton's tolerance (1e-12) and round-off
MAX_COLLOCATION = 129   # the most points refinement goes to (a 241-point solve was off by 1% in round-off)
SAFETY = 2.0            # the estimate is SAFETY x |U(N) - U(2N-1)|: it bounds U(N)'s error when the
                        # error falls at least like 1/N (algebraic convergence at a kink, yield front)


@dataclass(frozen=True)
class SteadyAccuracy:
    """The error estimate of a full steady solve: from the solution at ``points`` and at
    ``check_points`` (2 points - 1). ``tip_speed``: SAFETY |U(N) - U(2N-1)| / U(2N-1), at least
    ROUND_OFF; ``curvature``: SAFETY rms |kappa_N - kappa_2N-1| / |kappa(0)| over the zone (stated,
    not refined on); ``met``: tip_speed <= tolerance; ``steps``: (points, tip speed, estimate)
    of each level tried."""

    points: int
    check_points: Optional[int]
    tip_speed: float
    curvature: float
    tolerance: float
    met: bool
    steps: tuple

    def to_dict(self) -> dict:
        return {"points": self.points, "check_points": self.check_points, "tip_speed": self.tip_speed,
                "curvature": self.curvature, "tolerance": self.tolerance, "met": self.met,
                "safety_factor": SAFETY, "steps": [list(s) for s in self.steps]}


def estimate_error(coarse: TranslatingTip, fine: TranslatingTip) -> tuple[float, float]:
    """(relative tip-speed error, relative rms curvature error) of ``coarse``, from ``fine``."""
    speed = SAFETY * abs(coarse.tip_speed - fine.tip_speed) / abs(fine.tip_speed)
    s = np.linspace(0.0, fine.growth_length, 201)
    kf = fine.curvature_at(s)
    curv = SAFETY * float(np.sqrt(np.mean((coarse.curvature_at(s) - kf) ** 2)) / max(abs(kf[0]), 1e-300))
    return max(speed, ROUND_OFF), curv


def refined_translating_tip(model: GrowthModel, growth_length: float, points: int,
                            tolerance: float = FULL_TOLERANCE, max_points: int = MAX_COLLOCATION,
                            **options) -> tuple[TranslatingTip, SteadyAccuracy]:
    """``translating_tip`` at ``points`` with its error estimated from a solve at 2 points - 1;
    while the estimate of the tip speed's relative error exceeds ``tolerance``, the finer solve
    becomes the answer and is checked in turn, up to ``max_points``. Returns the last solution
    checked and its SteadyAccuracy (``met`` False when ``max_points`` came first)."""
    tip = translating_tip(model, growth_length, points=points, **options)
    steps = []
    while True:
        m = 2 * tip.points - 1
        if m > max_points:
            last = steps[-1] if steps else (tip.points, tip.tip_speed, None)
            return tip, SteadyAccuracy(tip.points, None, last[2] if last[2] is not None else float("nan"), float("nan"),
                                       tolerance, False, tuple(steps))
        fine = translating_tip(model, growth_length, points=m, **options)
        speed, curv = estimate_error(tip, fine)
        steps.append((tip.points, tip.tip_speed, speed))
        if speed <= tolerance or 2 * m - 1 > max_points:
            return tip, SteadyAccuracy(tip.points, m, speed, curv, tolerance, speed <= tolerance, tuple(steps))
        tip = fine
