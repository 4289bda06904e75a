"""A second time stepper: the shape equation on a fixed arc-length frame, integrated implicitly.

The growth zone is represented by its normal angle phi(s, t) on [0, s_N], collocated at the
half-Chebyshev points of ``chebyshev.half_chebyshev`` (phi is odd about the pole, so the pole is
an interior point of the mirrored interval: no patch and no smoothing). The frame moves with the
curve so that s stays the arc length from the pole. Every point of the frame moves with the
normal velocity V_n of the wall (the same V_n as ``kinematics.velocities``) plus a tangential
re-parametrisation velocity W, with dW/ds = -kappa_s V_n and W(0) = 0. Then

    d phi / dt |_s = kappa_s W - dV_n/ds,         d z_tip / dt = V_n(0)

and r = integral cos(phi), z = z_tip - integral sin(phi). When the boundary follows the material
the zone length changes, d s_N/dt = integral_0^{s_N} eps_s ds = integral kappa_s V_n ds, and the
frame is the scaled coordinate x = s / s_N, which adds x ds_N/dt to W. The method of lines gives
a stiff system of ODEs (the shape equation is parabolic), integrated by an error-controlled
implicit solver (``integrator.BDF`` by default, or SciPy's Radau), with a finite-difference
Jacobian computed in one vectorised call. See docs/model.md, section 11.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import fields as dataclass_fields
from typing import NoReturn, Optional

import numpy as np

from .chebyshev import EVEN, ODD, half_chebyshev
from .elements import (CARRIED, EDGE_MARGIN, ENTERING, FRONT, JUMP, KINKED, LEAVING, PATCHED, PATH_WHAT, STICKING,
                       SWITCH_RULES, UPWIND, PiecewiseChebyshev, SplitChebyshev, element_sizes, follows_material_path,
                       kink_offsets, patching)
from .cost import spectral_cost
from .constitutive import DEFAULT_FLOW_COUPLING, HillWall, TransverseWall
from .equilibrium import hoop_stress_ratio, membrane_stresses
from .geometry import Geometry, mirrored_spline, spline_geometry
from .integrator import BDF
from .kinematics import Velocities, velocities_from_integral, velocity_integrand
from .trigonometric import closed_trigonometric
from .model import Evaluation, Field, GrowthModel, NumericalInstability, shaped
from .nonsmooth import YIELD_CAUSES, YIELD_FRONT
from .scheme import (FOLLOW_TIP, MATERIAL, SPECTRAL, CellState, OptionError, Scheme, StepReport,
                     outline_faults, raise_first_fault)

DEFAULT_TOLERANCE = 1e-6
UNRESOLVED_TAIL = 1e-3  # see SpectralStepper.resolution
CLOSURE_TOLERANCE = 1e-6  # a closed meridian's far pole may drift off the axis by this much of s_N
METHODS = ("BDF", "Radau")
INTEGRATORS = {"BDF": "variable-order BDF", "Radau": "Radau IIA from scipy.integrate"}
# The end of the growth zone where the wall flows there (docs/model.md section 11):
EXTRAPOLATED = "extrapolated"  # the paper's (the default): d kappa_s/dt at s_N without the curvature diffusion
OUTFLOW = "outflow"            # d phi/dt at s_N without the curvature-gradient term of dV_n/ds
END_CONDITIONS = (EXTRAPOLATED, OUTFLOW)
# The end condition's local derivatives along the meridian at s_N (``ShapeEquations._end_rate``).
# The wall properties' slope and curvature at s_N: one-sided differences of the profiles over
# s_N (1 - k PROPERTY_STEP), k = 0..4 (fourth and third order; they do not depend on the state).
PROPERTY_STEP = 1e-3
# The derivatives of the strain rates along the local continuation of the shape: central
# differences of sixth order over s_N + k END_SPAN l, k = -3..3, with the local length at s_N
# l = ((kappa_s^2 (1 + 1/sin(phi)^2) + 1/r^2 + 1/s_N^2)^2 + kappa_s'^2)^(-1/4): over the points the
# continuation's angle, radius, sin(phi) and curvature change by a few percent at most. The
# continuation is a polynomial in s, so the points may lie beyond s_N, and they are far enough
# apart for round-off not to make the end row noisy (about 1e-14 relative), which an implicit
# solver's Newton iteration would see.
END_SPAN = 0.05


def _stencil(offsets: np.ndarray, order: int) -> np.ndarray:
    """Weights w with sum_k w_k f(k h) = h^order f^(order)(0) + O(h^len(offsets))."""
    powers = np.vander(offsets, len(offsets), increasing=True).T
    rhs = np.zeros(len(offsets))
    rhs[order] = math.factorial(order)
    return np.linalg.solve(powers, rhs)


_PROPERTY_OFFSETS = -np.arange(5.0)
_PROPERTY_WEIGHTS = (_stencil(_PROPERTY_OFFSETS, 1), _stencil(_PROPERTY_OFFSETS, 2))
_END_OFFSETS = np.arange(-3.0, 4.0)
_END_FIRST, _END_SECOND = _stencil(_END_OFFSETS, 1), _stencil(_END_OFFSETS, 2)


# --------------------------------------------------------------------------- properties


class _Property:
    """One property profile evaluated on a fixed set of x = s / s_N points.

    A ``Field`` that is constant in time is computed once per (grid, s_N) and reused; other
    profiles are computed at every call. The ``Field``'s own cache is bypassed (it is keyed by
    the number of points only, and this scheme uses two grids), but its evaluation count is kept.
    """

    def __init__(self, fn):
        self.field = fn if isinstance(fn, Field) else None
        self.fn = fn.fn if isinstance(fn, Field) else fn
        self.constant = bool(self.field is not None and self.field.time_constant)
        self.uses_shape = bool(self.field is not None and self.field.uses_shape)
        self._cache: dict = {}

    def __call__(self, grid: str, s: np.ndarray, t: float, s_n: float, geom: Optional[Geometry] = None) -> np.ndarray:
        if self.uses_shape:
            return self._compute(s, t, s_n, geom)
        key = (grid, float(s_n)) if self.constant else (grid, float(s_n), float(t))
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        value = self._compute(s, t, s_n, None)
        if len(self._cache) > 8:
            self._cache.clear()
        self._cache[key] = value
        return value

    def _compute(self, s, t, s_n, geom):
        raw = self.fn(s, t, s_n, geom) if self.field is not None else self.fn(s, t, s_n)
        if self.field is not None:
            self.field.evaluations += 1
        return np.array(shaped(raw, np.shape(s)))



def schedule_breakpoints(model: GrowthModel) -> list:
    """Times at which a property schedule switches or a ramp ends (kinks or jumps in time).

    Read from each ``Field``'s declared ``breakpoints``; a model built of plain functions has
    none, and the error control then finds the kinks by itself.
    """
    out = []
    fields = [model.extensibility, model.flow_coupling, model.yield_stress]
    if model.hill is not None:
        fields += list(model.hill)
    for f in fields:
        if isinstance(f, Field):
            out += list(f.breakpoints)
    return out


MAX_BREAKPOINTS_AHEAD = 100000  # breakpoints a prediction counts at most (a fast periodic schedule has many)


def next_breakpoint(points: list, t: float) -> float:
    """The first breakpoint strictly after t (np.inf if none)."""
    best = np.inf
    eps = 1e-12 * max(1.0, abs(t))
    for p in points:
        if isinstance(p, tuple):
            every, ramp = p[1], p[2]
            shift = p[3] if len(p) > 3 else 0.0
            k = math.floor((t - shift) / every)
            for cand in (shift + k * every + ramp, shift + (k + 1) * every, shift + (k + 1) * every + ramp):
                if cand > t + eps:
                    best = min(best, cand)
                    break
        elif p > t + eps:
            best = min(best, p)
    return best


# --------------------------------------------------------------------------- the shape equations


@dataclass
class Kinematics:
    """What the shape equations compute on the collocation points (one column per state)."""

    kappa_s: np.ndarray
    kappa_theta: np.ndarray
    r: np.ndarray
    eps_s: np.ndarray
    eps_theta: np.ndarray
    v_s: np.ndarray
    v_n: np.ndarray
    w: np.ndarray
    turgor: float
    end_diffusion: np.ndarray
    properties: tuple = ()  # (extensibility, wall parameters, yield stress) on the points
    # The local continuation at s_N (``ShapeEquations._continuation``), when asked for:
    # (kappa_s'(s_N), the step l END_SPAN, eps_theta / kappa_theta and the velocity integrand on
    # its seven points, cos(phi) and sin(phi) at s_N), one column per state.
    continuation: Optional[tuple] = None


class ShapeEquations:
    """d phi/dt, d z_tip/dt (and d s_N/dt) on ``points`` half-Chebyshev points.

    The unknown vector is y = (q_0 .. q_{n-1}, z_tip[, s_N]) with the extrapolated end condition
    of an open zone: the slopes q = d phi/dx = s_N kappa_s at all points (phi = integral of q, an
    odd polynomial of degree 2n - 1); with the outflow condition and on a closed meridian it is
    (phi_1 .. phi_{n-1}, z_tip[, s_N]), phi at every point but the pole (where it is 0). ``rhs``
    accepts y of shape (m,) or (m, k): k states at once, which is how the solvers build their
    finite-difference Jacobian in one call.
    """

    moving_fronts: Optional[str] = None  # boundaries on the state's yield fronts ("continuous", "jump"): ``fronts``

    def __init__(self, model: GrowthModel, points: int, closed: bool = False, end_condition: str = EXTRAPOLATED,
                 growth_length: Optional[float] = None):
        self.model = model
        self.n = int(points)
        if self.n < 5:
            raise ValueError("the spectral scheme needs at least 5 points")
        if end_condition not in END_CONDITIONS:
            raise ValueError(f"unknown end condition {end_condition!r}; choose from {', '.join(END_CONDITIONS)}")
        self.closed = bool(closed)
        self.end_condition = end_condition
        self.ops = closed_trigonometric(self.n) if self.closed else half_chebyshev(self.n)
        self.x = self.ops.x
        self.props = {"extensibility": _Property(model.extensibility)}
        # Where the wall cannot flow at s_N (an extensibility constant in time and 0 at s_N) the
        # end condition is empty: the angle unknowns then solve the same problem, more cheaply.
        ext = self.props["extensibility"]
        self.end_inert = bool(growth_length is not None and ext.constant and not ext.uses_shape
                              and ext("s_N", np.array([float(growth_length)]), 0.0, float(growth_length))[0] == 0.0)
        if self.slope_form:
            # d phi/dx of the odd polynomial of degree 2n - 1 that vanishes at the points and has
            # slope 1 at x = 1, (1 - x^2) U_{2n-3}(x) / (-2 (2n - 2)): 1/2 (-1)^(n-1-k) at x_k, 1 at x_{n-1}.
            k = np.arange(self.n)
            self._hermite = 0.5 * (-1.0) ** (self.n - 1 - k)
            self._hermite[-1] = 1.0
        self._end_gradient = self.ops.d_even[-1]  # d/dx of an even function at x = 1 (a row)
        self.hill = model.hill is not None
        if self.hill:
            self.props.update({k: _Property(p) for k, p in zip("FGH", model.hill)})
        elif model.flow_coupling is not None:
            self.props["flow_coupling"] = _Property(model.flow_coupling)
        if model.yield_stress is not None:
            self.props["yield_stress"] = _Property(model.yield_stress)
        self.shape_dependent = any(p.uses_shape for p in self.props.values())
        # every property constant in time: the properties on the points depend on s_N only
        self.time_constant = all(p.constant for p in self.props.values())
        self.evaluations = 0
        self._grid = "colloc"  # the collocation points' name in the properties' caches
        self._last_props = None
        self._fixed_lengths: dict = {}  # s_N of a fixed zone as the read-only array of one state
        self._end_models: dict = {}

    # -- state vector ------------------------------------------------------------------------
    @property
    def slope_form(self) -> bool:
        """Whether the unknowns are the slopes q = s_N kappa_s at all points (the extrapolated end
        condition of an open zone) or the angles (outflow; a closed meridian, which has no end;
        and an end where the wall cannot flow, ``end_inert``, where the condition is empty)."""
        return not self.closed and self.end_condition == EXTRAPOLATED and not self.end_inert

    @property
    def slopes_read_turgor(self) -> bool:
        """Whether unpacking a state reads the turgor at its time (kinked element boundaries)."""
        return False

    @property
    def shape_unknowns(self) -> int:
        """How many entries of y describe the shape (before z_tip and s_N)."""
        return self.n if self.slope_form else self.n - 1

    def shape_vector(self, phi: np.ndarray, slope: Optional[np.ndarray] = None) -> np.ndarray:
        """The shape part of y for the angles phi on the points (``slope`` = d phi/dx = s_N kappa_s
        on the points, if known more accurately than by differentiating phi)."""
        phi = np.asarray(phi, dtype=float)
        if not self.slope_form:
            return phi[1:].copy()
        return (self.ops.d_odd @ phi) if slope is None else np.array(slope, dtype=float)

    def pack(self, phi: np.ndarray, z_tip: float, s_n: Optional[float] = None,
             slope: Optional[np.ndarray] = None) -> np.ndarray:
        """The unknown vector of the shape phi (``slope`` as for ``shape_vector``)."""
        tail = [z_tip] if s_n is None else [z_tip, s_n]
        return np.concatenate((self.shape_vector(phi, slope), tail))

    def slopes(self, phi: np.ndarray, q_end: np.ndarray) -> np.ndarray:
        """d phi/dx on the points of the odd polynomial of degree 2n - 1 through the angles
        ``phi`` (columns) with slope ``q_end`` at x = 1: the degree 2n - 3 interpolant's
        derivative plus the multiple of the polynomial vanishing at all points that gives q_end.
        (Applied to rates: the rates of the slopes when the angles change at d phi/dt and the end
        slope at d q_N/dt.)"""
        d = self.ops.d_odd @ phi
        return d + self._hermite[:, None] * (q_end - d[-1])

    def unpack_slope(self, y: np.ndarray, material: bool, s_n_fixed: float, t: float):
        """(phi, d phi/dx or None, z_tip, s_N), each with one column per state, for states at
        time ``t`` (a kinked element boundary's slope depends on the turgor then)."""
        y2 = y if y.ndim == 2 else y[:, None]
        m = self.shape_unknowns
        if self.slope_form:
            q = y2[:m]
            phi = self.ops.int_even @ q
        else:
            q = None
            phi = np.empty((self.n, y2.shape[1]))
            phi[0] = 0.0
            phi[1:] = y2[:m]
        z_tip = y2[m]
        s_n = y2[m + 1] if material else self._fixed_length(y2.shape[1], s_n_fixed)
        return phi, q, z_tip, s_n

    def _fixed_length(self, states: int, s_n_fixed: float) -> np.ndarray:
        """``np.full(states, s_n_fixed)``, read-only and kept for one state (a Newton iteration's
        call makes it at every right-hand side)."""
        if states != 1:
            return np.full(states, float(s_n_fixed))
        key = float(s_n_fixed)
        hit = self._fixed_lengths.get(key)
        if hit is None:
            if len(self._fixed_lengths) > 8:
                self._fixed_lengths.clear()
            hit = self._fixed_lengths[key] = np.full(1, key)
            hit.flags.writeable = False
        return hit

    def unpack(self, y: np.ndarray, material: bool, s_n_fixed: float, t: float):
        """(phi on all points, z_tip, s_N), each with one column per state, at time ``t``."""
        phi, _, z_tip, s_n = self.unpack_slope(y, material, s_n_fixed, t)
        return phi, z_tip, s_n

    # -- properties --------------------------------------------------------------------------
    def properties(self, grid: str, s: np.ndarray, t: float, s_n: float, geom: Optional[Geometry] = None):
        """(extensibility, wall parameters, yield stress) on the arc lengths s at time t; ``geom``
        is the current shape, for profiles that read it."""
        return self._properties(lambda prop: prop(grid, s, t, s_n, geom), s)

    def properties_at(self, s: np.ndarray, t: float, s_n: float, geom: Optional[Geometry] = None):
        """``properties`` at arc lengths s that belong to no grid (computed, not cached)."""
        return self._properties(lambda prop: prop._compute(s, t, s_n, geom if prop.uses_shape else None), s)

    def _properties(self, value, s: np.ndarray):
        p = self.props
        ext = value(p["extensibility"])
        if self.hill:
            wp = (value(p["F"]), value(p["G"]), value(p["H"]))
        else:
            wp = (value(p["flow_coupling"]) if "flow_coupling" in p else np.full(np.shape(s), DEFAULT_FLOW_COUPLING),)
        ys = value(p["yield_stress"]) if "yield_stress" in p else np.zeros(np.shape(s))
        return ext, wp, ys

    def wall(self, wp: tuple):
        """The constitutive object for wall parameters ``wp``."""
        if self.hill:
            return HillWall(F=wp[0], G=wp[1], H=wp[2])
        return TransverseWall(wp[0])

    def _column_properties(self, t: float, s_n: np.ndarray, shapes=None):
        """Properties on the collocation points, shaped to broadcast against the columns.

        ``shapes(j)`` gives the Geometry of column j, for profiles that read the shape (they
        are evaluated column by column and never cached)."""
        if self.shape_dependent and shapes is not None:
            return self._shape_properties(t, s_n, shapes)
        key = (self._grid, None if self.time_constant else t, s_n.tobytes())
        if self._last_props is not None and self._last_props[0] == key:
            return self._last_props[1]
        uniq = s_n[:1] if s_n.min() == s_n.max() else sorted(set(s_n.tolist()))
        if len(uniq) == 1:
            ext, wp, ys = self.properties(self._grid, uniq[0] * self.x, t, float(uniq[0]))
            out = (ext[:, None], tuple(v[:, None] for v in wp), ys[:, None])
        else:
            k = len(s_n)
            ext = np.empty((self.n, k))
            ys = np.empty((self.n, k))
            wps = [np.empty((self.n, k)) for _ in range(3 if self.hill else 1)]
            for v in uniq:
                cols = s_n == v
                e, wp, y_ = self.properties(self._grid, v * self.x, t, float(v))
                ext[:, cols] = e[:, None]
                ys[:, cols] = y_[:, None]
                for dst, src in zip(wps, wp):
                    dst[:, cols] = src[:, None]
            out = (ext, tuple(wps), ys)
        self._last_props = (key, out)
        return out

    def _shape_properties(self, t: float, s_n: np.ndarray, shapes):
        k = len(s_n)
        ext = np.empty((self.n, k))
        ys = np.empty((self.n, k))
        wps = [np.empty((self.n, k)) for _ in range(3 if self.hill else 1)]
        for j in range(k):
            e, wp, y_ = self.properties("colloc", s_n[j] * self.x, t, float(s_n[j]), shapes(j))
            ext[:, j], ys[:, j] = e, y_
            for dst, src in zip(wps, wp):
                dst[:, j] = src
        return ext, tuple(wps), ys

    # -- the equations -----------------------------------------------------------------------
    def kinematics(self, phi: np.ndarray, s_n: np.ndarray, t: float, end: bool = True,
                   z_tip: Optional[np.ndarray] = None, slope: Optional[np.ndarray] = None,
                   continuation: bool = False) -> Kinematics:
        """Curvatures, strain rates and velocities of the states ``phi`` (columns); ``slope`` is
        d phi/dx = s_N kappa_s on the points where it is an unknown (else phi is differentiated).
        ``end``: also compute the end row's curvature-diffusion coefficient; ``continuation``: also
        the strain rates on the local continuation of the state at s_N (for ``_end_rate``), in
        the same calls to the stresses, the flow rule and the velocity integrand."""
        ops = self.ops
        n = self.n
        self.evaluations += phi.shape[1]
        kappa = (ops.d_odd @ phi if slope is None else slope) / s_n
        c, sn = np.cos(phi), np.sin(phi)
        r = (ops.int_even @ c) * s_n
        turgor = float(self.model.turgor(t))
        shapes = None
        if self.shape_dependent:  # the profiles read the shape: kappa_theta before them
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                kt = self._hoop_curvature(kappa, sn, r)
            z0 = np.zeros(phi.shape[1]) if z_tip is None else z_tip
            z = z0 - (ops.int_odd @ sn) * s_n

            def shapes(j):
                return Geometry(r=r[:, j], z=z[:, j], s=s_n[j] * self.x, phi=phi[:, j], kappa_s=kappa[:, j],
                                kappa_theta=kt[:, j], closed=self.closed)

        # (the profiles are evaluated outside the errstate below: their own warnings are theirs)
        props = self._column_properties(t, s_n, shapes)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if shapes is None:
                kt = self._hoop_curvature(kappa, sn, r)
            if continuation:
                rows, *at_end = self._continuation(t, phi, kappa, kt, r, c, sn, s_n, props)
                kappa_all, kt_all, sin_all, ext, wp, ys = (rows[0], rows[1], rows[2], rows[3],
                                                           tuple(rows[4:-1]), rows[-1])
            else:
                kappa_all, kt_all, sin_all, (ext, wp, ys) = kappa, kt, sn, props
            sigma_s, sigma_theta = membrane_stresses(kappa_all, kt_all, turgor, self.model.thickness)
            rates = self.wall(wp).strain_rates(sigma_s, sigma_theta, ext, ys)
            h_all = velocity_integrand(rates.s, rates.theta, kappa_all, kt_all, sin_all, self.closed)
            eps_s, eps_t, h = rates.s[:n], rates.theta[:n], h_all[:n]
            big_h = (ops.int_odd @ h) * s_n
            v_s, v_n = velocities_from_integral(big_h - big_h[-1], eps_t, kt, sn, c)
            w = -(ops.int_even @ (kappa * v_n)) * s_n
            end_term = 0.0
            if end and not self.closed and np.any(props[0][-1] != 0.0):
                end_term = self._end_diffusion(props[1], props[0], props[2], sigma_s[:n], kappa, kt)
            cont = None
            if continuation:
                dk, step, ce, se = at_end
                cont = (dk, step, rates.theta[n:] / kt_all[n:], h_all[n:], ce, se)
        return Kinematics(kappa_s=kappa, kappa_theta=kt, r=r, eps_s=eps_s, eps_theta=eps_t, v_s=v_s, v_n=v_n,
                          w=w, turgor=turgor, end_diffusion=end_term, properties=props, continuation=cont)

    def _hoop_curvature(self, kappa, sn, r) -> np.ndarray:
        """kappa_theta = sin(phi) / r on the points, kappa_s at the pole (and at a far pole); call
        it under ``np.errstate(divide="ignore", invalid="ignore")`` (r may be 0 at a pole)."""
        kt = sn / r
        kt[0] = kappa[0]
        if self.closed:  # the far pole: kappa_theta = kappa_s there as well
            kt[-1] = kappa[-1]
        return kt

    def _end_diffusion(self, wp, ext, ys, sigma_s, kappa, kt):
        """The curvature-diffusion coefficient at s_N: a = d V_n / d kappa_s at fixed kappa_theta.

        V_n = (eps_theta - V_s cos(phi) / r) / kappa_theta, and only eps_theta depends on the
        local kappa_s (V_s is an integral), so a = (d eps_theta / d kappa_s) / kappa_theta < 0
        wherever the wall flows. The rate of the curvature, d kappa_s/dt = d/ds (d phi/dt),
        contains -a d^2 kappa_s/ds^2: a diffusion of the curvature along the meridian. The end
        condition of the growth zone (docs/model.md section 11) is the shape equation at s_N
        without it. a = 0 where the wall does not flow at s_N (then there is nothing to remove).
        """
        e = -1
        wall = self.wall(tuple(v[e] for v in wp))
        h = 1e-6 * np.abs(kt[e])
        ss = sigma_s[e]
        # d eps_theta / d kappa_s at fixed kappa_theta: sigma_theta = sigma_s (2 - kappa_s / kappa_theta).
        rates = wall.strain_rates(np.stack((ss, ss)), np.stack((ss * hoop_stress_ratio(kappa[e], kt[e]),
                                                                ss * hoop_stress_ratio(kappa[e] + h, kt[e]))),
                                  ext[e], ys[e])
        return (rates.theta[1] - rates.theta[0]) / h / kt[e]

    def _end_properties(self, t: float, s_n: np.ndarray, props: tuple) -> np.ndarray:
        """(p, dp/ds, d^2p/ds^2) at s_N of the extensibility, the wall parameters and the yield
        stress: an array (properties, 3, states or 1). From the profiles themselves
        (``PROPERTY_STEP``): the collocation points need not resolve a property for its
        derivatives at s_N to be right. Profiles that read the shape are differentiated on the
        collocation points instead (``props``, the properties there)."""
        if self.shape_dependent:
            ext, wp, ys = props
            d1, d2 = self._end_gradient, self.ops.d_odd[-1] @ self.ops.d_even
            shape = (self.n, len(s_n))
            return np.array([(a[-1], (d1 @ a) / s_n, (d2 @ a) / s_n ** 2)
                             for a in (np.broadcast_to(a, shape) for a in (ext, *wp, ys))])
        values = sorted(set(s_n.tolist()))
        if len(values) == 1:
            return self._end_property_models(t, values[0])
        out = np.empty(self._end_property_models(t, values[0]).shape[:2] + (len(s_n),))
        for v in values:
            out[:, :, s_n == v] = self._end_property_models(t, v)
        return out

    def _end_property_models(self, t: float, s_n: float) -> np.ndarray:
        """``_end_properties`` for one zone length, shape (properties, 3, 1); the last few are kept
        (by the zone length alone when no property changes in time)."""
        key = (None if self.time_constant else float(t), float(s_n))
        hit = self._end_models.get(key)
        if hit is not None:
            return hit
        x = 1.0 + PROPERTY_STEP * _PROPERTY_OFFSETS
        ext, wp, ys = self.properties("end", s_n * x, t, s_n)
        h = PROPERTY_STEP * s_n
        values = np.array([shaped(b, x.shape) for b in (ext, *wp, ys)])
        rise = values - values[:, :1]  # the weights sum to 0: a constant has no slope, not a round-off one
        out = np.stack((values[:, 0], rise @ _PROPERTY_WEIGHTS[0] / h, rise @ _PROPERTY_WEIGHTS[1] / h ** 2),
                       axis=1)[:, :, None]
        if len(self._end_models) > 8:
            self._end_models.clear()
        self._end_models[key] = out
        return out

    def _continuation(self, t: float, phi, kappa, kt, r, c, sn, s_n, props):
        """The local continuation of the states at s_N for the end condition (``_end_rate``).

        On s_N + k END_SPAN l, k = -3..3, the curvature on its tangent line (kappa_s'' = 0),
        kappa_theta and phi on their Taylor polynomials of second order (kappa_theta' = cos(phi)
        (kappa_s - kappa_theta) / r, and its derivative) and the wall properties on theirs
        (``_end_properties``). Returns (rows, kappa_s'(s_N), the step l END_SPAN, cos(phi) and
        sin(phi) at s_N): rows is an
        array (kappa_s, kappa_theta, sin(phi), extensibility, wall parameters..., yield stress) x
        (the n points, then the seven of the continuation) x states, so that the stresses, the
        flow rule and the velocity integrand are computed once on both."""
        n = self.n
        dk = (self._end_gradient @ kappa) / s_n
        if phi.shape[1] == 1:  # one state (a Newton iteration's call): the same formulas on Python floats
            k, kte, re, ph = float(kappa[-1, 0]), float(kt[-1, 0]), float(r[-1, 0]), float(phi[-1, 0])
            se, ce, dk, length = float(sn[-1, 0]), float(c[-1, 0]), float(dk[0]), float(s_n[0])
        else:
            k, kte, re, ph, se, ce, length = kappa[-1], kt[-1], r[-1], phi[-1], sn[-1], c[-1], s_n
        gap = k - kte
        dkt = ce * gap / re
        d2kt = (ce * (dk - 2.0 * dkt) - se * k * gap) / re
        step = END_SPAN * ((k * k * (1.0 + 1.0 / (se * se)) + 1.0 / (re * re) + 1.0 / (length * length)) ** 2
                           + dk * dk) ** -0.25
        ds = _END_OFFSETS[:, None] * step
        ext, wp, ys = props
        # (value, slope, curvature) at s_N of kappa_s, kappa_theta, phi and the properties, then
        # their polynomials on the continuation's points, all at once
        taylor = np.empty((5 + len(wp), 3, phi.shape[1]))
        taylor[0, 0], taylor[0, 1], taylor[0, 2] = k, dk, 0.0
        taylor[1, 0], taylor[1, 1], taylor[1, 2] = kte, dkt, d2kt
        taylor[2, 0], taylor[2, 1], taylor[2, 2] = ph, k, dk
        taylor[3:] = self._end_properties(t, s_n, props)
        rows = np.empty((5 + len(wp), n + len(_END_OFFSETS), phi.shape[1]))
        rows[:, n:] = taylor[:, 0, None] + taylor[:, 1, None] * ds + taylor[:, 2, None] * (0.5 * ds * ds)
        np.sin(rows[2, n:], out=rows[2, n:])
        rows[0, :n] = kappa
        rows[1, :n] = kt
        rows[2, :n] = sn
        rows[3, :n] = ext
        for i, a in enumerate(wp):
            rows[4 + i, :n] = a
        rows[-1, :n] = ys
        return rows, dk, step, ce, se

    def _end_rate(self, kin: Kinematics, w_end: np.ndarray, dw_end: np.ndarray) -> np.ndarray:
        """d kappa_s/dt at s_N without the curvature diffusion (1/(length time)), one per column:
        d/ds (d phi/dt) + (dV_n/d kappa_s) d^2 kappa_s/ds^2 at s_N, the end condition.

        With d phi/dt = kappa_s W - dV_n/ds and V_n = E - cos(phi) I (E = eps_theta / kappa_theta,
        I = integral_{s_N}^s of the velocity integrand h, so I(s_N) = 0 and I' = h):

            d/ds (d phi/dt) = kappa_s' W + kappa_s W' - E'' + (cos(phi) I)'',
            (cos(phi) I)'' = -2 sin(phi) kappa_s h + cos(phi) h'

        E depends on kappa_s only locally, so E'' = (d E/d kappa_s) kappa_s'' + (the rest), and
        the end condition is the rest: E'' along the local continuation of the state at s_N
        (``_continuation``: the curvature on its tangent line, kappa_s'' = 0). Only kappa_s'(s_N)
        is a spectral derivative; E'' and h' are central differences along the continuation
        (``END_SPAN``, in units of the local length at s_N). ``w_end`` and ``dw_end`` are the
        frame velocity W and its derivative W' at s_N.
        """
        dk, step, e_rate, h, c, sn = kin.continuation
        k = kin.kappa_s[-1]
        d2e = (_END_SECOND @ e_rate) / (step * step)
        dh = (_END_FIRST @ h) / step
        return dk * w_end + k * dw_end - d2e - 2.0 * sn * k * h[3] + c * dh

    def rhs(self, t: float, y: np.ndarray, material: bool, s_n_fixed: float) -> np.ndarray:
        """dy/dt for the states y (one column each, or a single vector).

        The angles obey the shape equation d phi/dt|_x = kappa_s (W + x ds_N/dt) - dV_n/ds at
        every point, s_N included. With the extrapolated end condition (an open zone) the end
        slope q_N = s_N kappa_s(s_N) obeys the end condition, dq_N/dt = s_N ``_end_rate``, and
        the rows are the rates of the slopes q of the odd polynomial of degree 2n - 1 through
        these angles and this end slope (``slopes``). With the outflow condition the rows are
        d phi/dt, whose end row leaves out the curvature-gradient part a kappa_s' of dV_n/ds.
        A closed meridian has no end.
        """
        phi, q, z_tip, s_n = self.unpack_slope(y, material, s_n_fixed, t)
        slope_form = self.slope_form
        kin = self.kinematics(phi, s_n, t, z_tip=z_tip, slope=q, end=not slope_form, continuation=slope_form)
        m = self.shape_unknowns
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            dvn, w, s_dot = self._wall_rates(kin, s_n, material)
            dphi = kin.kappa_s * w - dvn
            out = np.empty((len(y), phi.shape[1]))
            if q is None:
                if not np.isscalar(kin.end_diffusion):  # outflow: no curvature gradient in dV_n/ds at s_N
                    dphi[-1] += kin.end_diffusion * ((self.ops.d_even[-1] @ kin.kappa_s) / s_n)
                out[:m] = dphi[1:]
            else:
                dphi[0] = 0.0
                dw_end = -kin.kappa_s[-1] * kin.v_n[-1] + s_dot / s_n
                out[:m] = self.slopes(dphi, s_n * self._end_rate(kin, w[-1], dw_end))
        return self._finish(out, kin, s_dot, material, y)

    def _wall_rates(self, kin: Kinematics, s_n, material: bool) -> tuple:
        """(dV_n/ds, the wall's speed w relative to the grid, ds_N/dt): ds_N/dt = -w(s_N) on a
        material zone, which moves the grid x s_N with it; 0 with s_N fixed."""
        dvn = (self.ops.d_even @ kin.v_n) / s_n
        w = kin.w
        s_dot = 0.0
        if material:
            s_dot = -w[-1]
            w = w + self.x[:, None] * s_dot
        return dvn, w, s_dot

    def _finish(self, out: np.ndarray, kin: Kinematics, s_dot, material: bool, y: np.ndarray) -> np.ndarray:
        """The rates ``out`` with the rows of z_tip (and s_N) filled in, NaN in the columns that
        are not a valid outline, in the shape of the states ``y``."""
        m = self.shape_unknowns
        out[m] = kin.v_n[0]
        if material:
            out[m + 1] = s_dot
        ok = valid_columns(kin, self.closed)
        if not np.logical_and.reduce(ok):
            out[:, ~ok] = np.nan
        return out if y.ndim == 2 else out[:, 0]


# --------------------------------------------------------------------------- on spectral elements


class ElementShapeEquations(ShapeEquations):
    """``ShapeEquations`` on elements with boundaries at ``breaks`` (``elements.Break``), on
    ``points`` nodes in all, for an open zone with the extrapolated end condition.

    The unknowns are the slopes q = d phi/dx = s_N kappa_s at the free nodes (all but the patched
    and kinked element boundaries, whose q follows by ``elements.patching``, at a kinked one with
    the jump of dq/dx that ``_kink_jumps`` gives), then z_tip (and s_N). At every
    free node q obeys d q/dt = d/dx (d phi/dt), the derivative of the element's interpolant of
    d phi/dt = kappa_s W - dV_n/ds: at an upwind boundary the element the wall comes from (the sign
    of u = V_s - W there), at the pole the first element's (phi is odd), at s_N the last element's,
    or, where the wall flows at s_N, the extrapolated end condition of the global scheme
    (``ShapeEquations._end_rate``: MODEL.md section 10).
    """

    def __init__(self, model, points: int, breaks: list, growth_length: Optional[float] = None, motion=None,
                 sizes: Optional[list] = None):
        super().__init__(model, points, closed=False, end_condition=EXTRAPOLATED, growth_length=growth_length)
        self.breaks = list(breaks)
        self.motion = motion  # ``elements.MovingBreaks``, or None where the boundaries stay put
        bounds = [0.0] + [b.x for b in self.breaks] + [1.0]
        self._sizes = element_sizes(self.n, bounds) if sizes is None else [int(m) for m in sizes]
        self._placed = None  # (the boundaries, their velocities) where the nodes were last put
        self._prior = None   # the operators of the place before (a step's evaluation goes back to its start)
        self.placements = 0  # layouts assembled for moving boundaries (the cost model counts them)
        ops = PiecewiseChebyshev(bounds, self._sizes)
        if any(b.kind == JUMP for b in self.breaks):  # two nodes at each jump of kappa_s, one per element
            if motion is not None:
                raise ValueError("a jump element boundary needs boundaries that stay put")
            ops = SplitChebyshev(ops, [b.kind == JUMP for b in self.breaks])
        self._use(ops, np.zeros(len(self.breaks)))
        self.n = self.ops.n
        self._upwind = [(i, b) for i, b in zip(self.ops.boundary_nodes, self.breaks) if b.kind == UPWIND]
        self._kinked = [(i, b) for i, b in zip(self.ops.boundary_nodes, self.breaks) if b.kind == KINKED]
        if self._kinked:
            if motion is not None or growth_length is None or not self.time_constant or self.shape_dependent:
                raise ValueError("a kinked element boundary needs profiles that stay put on a zone of fixed length")
            self._kink_offsets = kink_offsets(self.ops, [b.kind for b in self.breaks])
            sides = [self._property_sides(b.x, float(growth_length)) for _, b in self._kinked]
            self._kink_sides = tuple(np.array(v) for v in zip(*sides))
            self._kink_nodes = [i for i, _ in self._kinked]

    def _use(self, ops: PiecewiseChebyshev, velocity: np.ndarray) -> None:
        """Collocate on ``ops``, whose boundaries move at ``velocity`` (dx_b/dt, one per boundary)."""
        self.ops = ops
        self.x = ops.x
        self._end_gradient = ops.left[EVEN][-1]
        self.free, self.patch = patching(ops, [b.kind for b in self.breaks])
        # d/dx of an odd function (d phi/dt -> d q/dt), each row from one element: the left one
        # by default (the pole's element at the pole, the last at s_N)
        self._rate_rows = np.array(ops.left[ODD])
        self._right_rows = ops.right[ODD]
        # each node's velocity dx/dt, at a fixed place in its element (an ALE frame): the pole and
        # s_N stay put, a boundary node moves with its boundary
        ends = np.concatenate(([0.0], velocity, [0.0]))
        self.node_velocity = np.zeros(ops.n)
        for e, ix in enumerate(ops.nodes):
            a, b = ops.bounds[e], ops.bounds[e + 1]
            frac = (ops.x[ix] - a) / (b - a)
            self.node_velocity[ix] = ends[e] + (ends[e + 1] - ends[e]) * frac
        self.moving = bool(np.any(velocity != 0.0))
        self._grid = ("colloc",) + tuple(ops.bounds) if self.motion is not None else "colloc"

    def at(self, t: float) -> None:
        """Put the nodes where the boundaries are at time t (nothing where they stay put)."""
        if self.motion is None:
            return
        xb, velocity = self.motion.at(t)
        key = (xb.tobytes(), velocity.tobytes())
        if key == self._placed:
            return
        here = xb.tolist()
        if self.ops.bounds[1:-1] == here:  # moved no further: the operators stand, the velocities change
            self._use(self.ops, velocity)
        elif self._prior is not None and self._prior.bounds[1:-1] == here:  # back where it was (an evaluation's time)
            self._prior, ops = self.ops, self._prior
            self._use(ops, velocity)
        else:
            self._prior = self.ops
            self._use(self.ops.moved([0.0, *here, 1.0]), velocity)
            self.placements += 1
        self._placed = key

    def layout(self, t: float) -> tuple:
        """(the operators, P of ``elements.patching``) of the nodes where the boundaries are at
        time t: their positions only (no velocity), for the zone's end between two steps."""
        if self.motion is None:
            return self.ops, self.patch
        where = getattr(self.motion, "positions", None)  # a motion may tell its velocities only with its places
        xb = where(t) if where is not None else self.motion.at(t)[0]
        if xb is None:
            raise ValueError(f"a moving element boundary lost its support edge at t = {float(t):.6g}")
        if self.ops.bounds[1:-1] == xb.tolist():
            return self.ops, self.patch
        if self._prior is not None and self._prior.bounds[1:-1] == xb.tolist():  # the step's start
            return self._prior, patching(self._prior, [b.kind for b in self.breaks])[1]
        ops = self.ops.moved([0.0, *xb.tolist(), 1.0])
        self.placements += 1
        return ops, patching(ops, [b.kind for b in self.breaks])[1]

    @property
    def slope_form(self) -> bool:
        return True

    @property
    def slopes_read_turgor(self) -> bool:
        return bool(self._kinked)

    @property
    def shape_unknowns(self) -> int:
        return len(self.free)

    def shape_vector(self, phi: np.ndarray, slope: Optional[np.ndarray] = None) -> np.ndarray:
        q = self.ops.d_odd @ np.asarray(phi, dtype=float) if slope is None else np.asarray(slope, dtype=float)
        return q[self.free].copy()

    def full_slopes(self, q_free: np.ndarray, t: float) -> np.ndarray:
        """q at every node from its values at the free nodes, for a state at time ``t``."""
        q = self.patch @ q_free
        if self._kinked:
            q = self._kink_patch(q[:, None], np.full(1, self._kink_length), t)[:, 0]
        return q

    # -- kinked boundaries: a kink in a profile's slope where the wall flows on both sides ------
    KINK_STEP = 1e-5     # one-sided differences of the profiles at a kink, and of E in them (in x)
    KINK_SWEEPS = 4      # fixed-point sweeps of a kinked boundary's slope (each gains about three digits)

    def _property_sides(self, x_b: float, s_n: float) -> tuple:
        """(p, dp/ds from the left, dp/ds from the right) of the extensibility, the wall parameters
        and the yield stress at a kink x_b: second-order one-sided differences over ``KINK_STEP``."""
        self._kink_length = s_n
        h = self.KINK_STEP
        s = s_n * (x_b + h * np.arange(-2.0, 3.0))
        ext, wp, ys = self.properties_at(s, 0.0, s_n)
        p = np.array([shaped(v, s.shape) for v in (ext, *wp, ys)])
        left = (3.0 * p[:, 2] - 4.0 * p[:, 1] + p[:, 0]) / (2.0 * h * s_n)
        right = (-3.0 * p[:, 2] + 4.0 * p[:, 3] - p[:, 4]) / (2.0 * h * s_n)
        return p[:, 2], left, right

    def _kink_jumps(self, q: np.ndarray, phi: np.ndarray, s_n: np.ndarray, t: float) -> np.ndarray:
        """J: the jump (right minus left) of dq/dx = s_N^2 kappa_s' at each kinked boundary, one
        column per state. Across a kink of the properties, d phi/dt = kappa_s W - dV_n/ds stays
        continuous (phi is the integral of q) and so does dV_n/ds. V_n = E - cos(phi) I with
        E = eps_theta / kappa_theta: the velocity integral I and its integrand are continuous with
        the properties, and E depends on the place through the properties and through the local
        kappa_s (at fixed kappa_theta, d E/d kappa_s = a, the curvature-diffusion coefficient).
        So [dE/ds at fixed curvatures] + a [kappa_s'] = 0: J = -s_N^2 [dE/ds] / a, from the
        stresses and the flow rule of ``equilibrium`` and ``constitutive`` at the boundary's state
        (J = 0 where the wall does not flow there, a = 0)."""
        ib = self._kink_nodes
        kappa = q[ib] / s_n
        r = (self.ops.int_even[ib] @ np.cos(phi)) * s_n
        kt = np.sin(phi[ib]) / r
        turgor = float(self.model.turgor(t))
        ds = self.KINK_STEP * float(s_n[0])  # one zone length for all states (follow-tip)
        p0, left, right = self._kink_sides  # (boundaries, properties) each
        # rows: the properties moved along the right slope (+, -), the left slope (+, -), then at
        # the boundary with kappa_s and kappa_s + dk (for a); each row (boundaries, states)
        moved = np.stack((p0 + ds * right, p0 - ds * right, p0 + ds * left, p0 - ds * left, p0, p0))
        dk = 1e-6 * np.abs(kt)
        k = np.stack((kappa,) * 5 + (kappa + dk,))
        t = np.broadcast_to(kt, k.shape)
        sigma_s, sigma_theta = membrane_stresses(k, t, turgor, self.model.thickness)
        wp = tuple(moved[:, :, 1 + i, None] for i in range(p0.shape[1] - 2))
        e = self.wall(wp).strain_rates(sigma_s, sigma_theta, moved[:, :, 0, None], moved[:, :, -1, None]).theta / t
        jump = ((e[0] - e[1]) - (e[2] - e[3])) / (2.0 * ds)
        a = (e[5] - e[4]) / dk
        ok = np.isfinite(a) & (a != 0.0)
        return np.where(ok, -s_n ** 2 * jump / np.where(ok, a, 1.0), 0.0)

    def _kink_patch(self, q: np.ndarray, s_n: np.ndarray, t: float) -> np.ndarray:
        """The slopes q (columns) of states at time ``t`` with each kinked boundary's slope set so
        that dq/dx jumps there by ``_kink_jumps`` of the state (a fixed point: the jump depends on the boundary's own
        curvature; its weight on it is the element's spacing over its degree squared, so each of
        ``KINK_SWEEPS`` sweeps gains about three digits)."""
        base = q
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for _ in range(self.KINK_SWEEPS):
                q = base + self._kink_offsets @ self._kink_jumps(q, self.ops.int_even @ q, s_n, t)
        return q

    def unpack_slope(self, y: np.ndarray, material: bool, s_n_fixed: float, t: float):
        y2 = y if y.ndim == 2 else y[:, None]
        m = self.shape_unknowns
        q = self.patch @ y2[:m]
        if self._kinked:
            q = self._kink_patch(q, np.full(y2.shape[1], float(s_n_fixed)), t)
        phi = self.ops.int_even @ q
        z_tip = y2[m]
        s_n = y2[m + 1] if material else np.full(y2.shape[1], float(s_n_fixed))
        return phi, q, z_tip, s_n

    def rhs(self, t: float, y: np.ndarray, material: bool, s_n_fixed: float) -> np.ndarray:
        """dy/dt at the free nodes. Where the boundaries move (``motion``) each node keeps its place
        in its element, so dq/dt at the node is d/dx (d phi/dt) + (dx/dt) dq/dx (an ALE frame), and
        an upwind boundary takes the side the wall comes from relative to the moving boundary."""
        self.at(t)
        phi, q, z_tip, s_n = self.unpack_slope(y, material, s_n_fixed, t)
        flows = not self.end_inert
        kin = self.kinematics(phi, s_n, t, z_tip=z_tip, slope=q, end=False, continuation=flows)
        m = self.shape_unknowns
        ops = self.ops
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            dvn, w, s_dot = self._wall_rates(kin, s_n, material)
            inward = {i: (kin.v_s[i] - w[i] - s_n * self.node_velocity[i]) < 0.0 for i, _ in self._upwind}
            for i, _ in self._upwind:  # dV_n/ds from the side the wall comes from
                dvn[i] = np.where(inward[i], ops.right[EVEN][i] @ kin.v_n, ops.left[EVEN][i] @ kin.v_n) / s_n
            dphi = kin.kappa_s * w - dvn
            dphi[0] = 0.0
            qdot = self._rate_rows @ dphi
            for i, _ in self._upwind:
                qdot[i] = np.where(inward[i], self._right_rows[i] @ dphi, qdot[i])
            if self.moving:
                slope = ops.left[EVEN] @ q
                for i, _ in self._upwind:
                    slope[i] = np.where(inward[i], ops.right[EVEN][i] @ q, slope[i])
                qdot += self.node_velocity[:, None] * slope
            if flows:
                dw_end = -kin.kappa_s[-1] * kin.v_n[-1] + s_dot / s_n
                qdot[-1] = s_n * self._end_rate(kin, w[-1], dw_end)
            out = np.empty((len(y), phi.shape[1]))
            out[:m] = qdot[self.free]
        return self._finish(out, kin, s_dot, material, y)


class MaterialShapeEquations(ElementShapeEquations):
    """``ElementShapeEquations`` on boundaries that stay put, the last an upwind support edge x_e
    of the extensibility, with one more unknown: the place x_m of the wall that sat at the edge
    at t = 0, y = (q at the free nodes, x_m, z_tip). Beyond the edge the wall does not grow and
    moves outward at the uniform u = V_s - W, so dx_m/dt = u / s_N, read at the edge node. The
    edge's start of flow at t = 0 leaves a kink in kappa_s's slope there, which the wall carries
    along x_m (docs/model.md section 14).

    Without ``PATH`` among ``breaks`` x_m is integrated alone, on the edge's elements. With it
    (its x the state's x_m) an upwind boundary sits on x_m, placed from each state's own x_m: the
    elements between the edge and x_m and beyond it move affinely with it (the ALE frame of moving
    boundaries, dq/dt = d/dx (d phi/dt) + (dx/dt) dq/dx), and its node takes the pole side's
    equation (the wall keeps its curvature on both sides, and moves with the boundary, so either
    side's rate is right: one is chosen, always the same). ``sizes``: the nodes of each element
    (by default ``element_sizes``)."""

    PATH = PATH_WHAT
    PATH_ROOM = 1e-3  # the least length (in x) of an element beside the path's boundary; a state closer is refused

    def __init__(self, model, points: int, breaks: list, growth_length: float, x_m: float,
                 sizes: Optional[list] = None):
        fixed = [b for b in breaks if b.what != self.PATH]
        if not fixed or fixed[-1].kind != UPWIND or any(b.kind not in (PATCHED, UPWIND) for b in breaks):
            raise ValueError("a material path starts at an upwind support edge, beyond patched or upwind ones")
        super().__init__(model, points, breaks, growth_length=growth_length, sizes=sizes)
        self.edge = fixed[-1]
        self.edge_node = int(self.ops.boundary_nodes[len(fixed) - 1])
        self.born = len(fixed) < len(self.breaks)
        self._fixed_x = [b.x for b in fixed]
        self._fixed_upwind = [i for i, b in zip(self.ops.boundary_nodes, self.breaks)
                              if b.kind == UPWIND and b.what != self.PATH]
        self.x_m = float(x_m)
        self._base = self.ops
        self._placed_at = {}  # x_m -> the layout's attributes there (a Newton iteration asks for the same again)
        if self.born:
            self.path_node = int(self.ops.boundary_nodes[-1])
            self.place(self.x_m)

    _LAYOUT = ("ops", "x", "_end_gradient", "free", "patch", "_rate_rows", "_right_rows", "node_velocity",
               "moving", "_grid")

    def place(self, x_m: float) -> None:
        """Put the nodes where the path's boundary is at ``x_m`` (``node_velocity`` is then each
        node's velocity per unit dx_m/dt)."""
        x_m = float(x_m)
        if not self.born or (self.ops.bounds[-2] == x_m and self._grid != "colloc"):
            return
        hit = self._placed_at.get(x_m)
        if hit is None:
            if len(self._placed_at) > 16:
                self._placed_at.clear()
            unit = np.zeros(len(self.breaks))
            unit[-1] = 1.0
            self._use(self._base.moved([0.0, *self._fixed_x, x_m, 1.0]), unit)
            self._grid = ("colloc",) + tuple(self.ops.bounds)  # the properties' cache: these nodes
            self.placements += 1
            hit = self._placed_at[x_m] = {k: getattr(self, k) for k in self._LAYOUT}
        self.__dict__.update(hit)

    @property
    def shape_unknowns(self) -> int:
        return len(self.free) + 1

    def shape_vector(self, phi: np.ndarray, slope: Optional[np.ndarray] = None) -> np.ndarray:
        q = self.ops.d_odd @ np.asarray(phi, dtype=float) if slope is None else np.asarray(slope, dtype=float)
        return np.concatenate((q[self.free], [self.x_m]))

    def full_slopes(self, q_free: np.ndarray, t: float) -> np.ndarray:
        return self.patch @ np.asarray(q_free, dtype=float)[: len(self.free)]

    def unpack_slope(self, y: np.ndarray, material: bool, s_n_fixed: float, t: float):
        """As ``ElementShapeEquations.unpack_slope``; the nodes (and ``x_m``) are the last state's."""
        if material:
            raise ValueError("a material path's boundary needs a zone that follows the tip")
        y2 = y if y.ndim == 2 else y[:, None]
        nf = len(self.free)
        self.x_m = float(y2[nf, -1])
        self.place(self.x_m)
        q = self.patch @ y2[:nf]
        return self.ops.int_even @ q, q, y2[nf + 1], np.full(y2.shape[1], float(s_n_fixed))

    def end_points(self, y: np.ndarray, s_n: float) -> tuple[np.ndarray, np.ndarray]:
        """(r, z) at s_N of the states y (columns), each on the nodes of its own x_m."""
        nf, here = len(self.free), self.ops.bounds[-2]
        r, z = np.empty(y.shape[1]), np.empty(y.shape[1])
        for j in range(y.shape[1]):
            self.place(y[nf, j])
            phi = self.ops.int_even @ (self.patch @ y[:nf, j])
            r[j] = (self.ops.int_even[-1] @ np.cos(phi)) * s_n
            z[j] = y[nf + 1, j] - (self.ops.int_odd[-1] @ np.sin(phi)) * s_n
        self.place(here)
        return r, z

    def rhs(self, t: float, y: np.ndarray, material: bool, s_n_fixed: float) -> np.ndarray:
        """dy/dt; the states with the same x_m in one call, on the nodes of that x_m."""
        if material:
            raise ValueError("a material path's boundary needs a zone that follows the tip")
        y2 = y if y.ndim == 2 else y[:, None]
        if not self.born:
            out = self._rates(t, y2, s_n_fixed)
        else:
            here = self.ops.bounds[-2]
            xm = y2[len(self.free)]
            out = np.empty((len(y2), y2.shape[1]))
            for v in np.unique(xm):
                cols = xm == v
                if not self.edge.x + self.PATH_ROOM < v < 1.0 - self.PATH_ROOM:
                    out[:, cols] = np.nan  # a trial state whose path leaves no element: the step shrinks
                    continue
                self.place(v)
                out[:, cols] = self._rates(t, y2[:, cols], s_n_fixed)
            self.place(here)
        return out if y.ndim == 2 else out[:, 0]

    def _rates(self, t: float, y2: np.ndarray, s_n_fixed: float) -> np.ndarray:
        nf, k = len(self.free), y2.shape[1]
        ops = self.ops
        q = self.patch @ y2[:nf]
        phi = ops.int_even @ q
        s_n = self._fixed_length(k, s_n_fixed)
        flows = not self.end_inert
        kin = self.kinematics(phi, s_n, t, z_tip=y2[nf + 1], slope=q, end=False, continuation=flows)
        out = np.empty((nf + 2, k))
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            dvn, w, s_dot = self._wall_rates(kin, s_n, False)
            u = kin.v_s - w
            speed = u[self.edge_node] / s_n  # dx_m/dt: beyond the edge u is uniform
            inward = {i: u[i] < 0.0 for i in self._fixed_upwind}
            for i in self._fixed_upwind:  # dV_n/ds from the side the wall comes from
                dvn[i] = np.where(inward[i], ops.right[EVEN][i] @ kin.v_n, ops.left[EVEN][i] @ kin.v_n) / s_n
            if self.born:  # the path's node: its pole side
                dvn[self.path_node] = (ops.left[EVEN][self.path_node] @ kin.v_n) / s_n
            dphi = kin.kappa_s * w - dvn
            dphi[0] = 0.0
            qdot = self._rate_rows @ dphi
            for i in self._fixed_upwind:
                qdot[i] = np.where(inward[i], self._right_rows[i] @ dphi, qdot[i])
            if self.born:
                slope = ops.left[EVEN] @ q
                for i in self._fixed_upwind:
                    slope[i] = np.where(inward[i], ops.right[EVEN][i] @ q, slope[i])
                qdot += self.node_velocity[:, None] * speed[None, :] * slope
            if flows:
                dw_end = -kin.kappa_s[-1] * kin.v_n[-1] + s_dot / s_n
                qdot[-1] = s_n * self._end_rate(kin, w[-1], dw_end)
            out[:nf] = qdot[self.free]
            out[nf] = speed
            out[nf + 1] = kin.v_n[0]
        ok = valid_columns(kin, False)
        if not np.logical_and.reduce(ok):
            out[:, ~ok] = np.nan
        return out


# The equations of boundaries on the state's own yield fronts, by ``front_side``: filled by
# ``fronts`` when it is imported (an experiment, kept apart from the scheme; docs/model.md section 14).
FRONT_EQUATIONS: dict = {}


def _front_equations(side: str):
    if not FRONT_EQUATIONS:
        raise ValueError("boundaries on yield fronts (elements.FRONT) need tipcli.core.fronts imported")
    return FRONT_EQUATIONS.get("jump" if side == "jump" else "continuous")


def _cubic_through(xs: np.ndarray, ys: np.ndarray, xq: np.ndarray) -> np.ndarray:
    """The values at xq of the cubic through the four samples (xs ascending) nearest each of
    them (fewer where there are fewer)."""
    xs, ys, xq = (np.asarray(v, dtype=float) for v in (xs, ys, xq))
    m = min(4, len(xs))
    first = np.clip(np.searchsorted(xs, xq) - m // 2, 0, len(xs) - m)
    out = np.zeros_like(xq)
    for a in range(m):
        weight = np.ones_like(xq)
        for b in range(m):
            if b != a:
                weight *= (xq - xs[first + b]) / (xs[first + a] - xs[first + b])
        out += weight * ys[first + a]
    return out


def valid_columns(kin: Kinematics, closed: bool = False) -> np.ndarray:
    """Columns that are a valid outline: finite, and none of ``scheme.outline_faults`` (the
    ufuncs' reductions themselves: a right-hand side makes five)."""
    ok = np.logical_and.reduce(np.isfinite(kin.v_n), axis=0)
    ok &= np.logical_and.reduce(np.isfinite(kin.kappa_s), axis=0)
    for _, _, bad in outline_faults(kin.r, kin.kappa_s, kin.kappa_theta, closed)[1:]:
        ok &= ~np.logical_or.reduce(bad, axis=0)
    return ok


# The last few initial angles (``phi_from_outline``), by everything they are made of: a fit's runs
# start the scheme again from the same outline wherever its free keys leave the shape as it is.
_INITIAL_PHI: dict = {}
_INITIAL_PHI_KEPT = 4


def phi_from_outline(r: np.ndarray, z: np.ndarray, growth_length: float, x: np.ndarray,
                     closed: bool = False) -> np.ndarray:
    """The normal angle at x * s_N of an outline sampled at uniform arc length (pole first).

    A cubic spline through the points, mirrored at the pole (r odd, z even), and for a closed
    meridian at the far pole as well, is differentiated. (Kept for the last few outlines, named by
    their values: a copy of the same numbers.)
    """
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    x = np.asarray(x, dtype=float)
    key = (r.tobytes(), z.tobytes(), float(growth_length), x.tobytes(), bool(closed))
    hit = _INITIAL_PHI.get(key)
    if hit is None:
        hit = _phi_from_outline(r, z, growth_length, x, closed)
        if len(_INITIAL_PHI) >= _INITIAL_PHI_KEPT:
            _INITIAL_PHI.pop(next(iter(_INITIAL_PHI)))
        _INITIAL_PHI[key] = hit
    return hit.copy()


def _phi_from_outline(r, z, growth_length: float, x, closed: bool) -> np.ndarray:
    spline = mirrored_spline(np.linspace(0.0, growth_length, len(r)), r, z, closed)
    d = spline(np.asarray(x) * growth_length, 1)
    phi = np.unwrap(np.arctan2(-d[:, 1], d[:, 0]))
    phi[0] = 0.0
    if closed:
        phi[-1] = np.pi
    return phi


SMOOTH_START = 2e-2  # the two initial slopes agree to this fraction where the outline is smooth (_start_slopes)


def _initial_slopes(outline, x: np.ndarray) -> np.ndarray:
    """s_N kappa_s at x * s_N of a finely sampled outline, from its own spline's curvature.

    Where the slopes are the unknowns, the end slope's rate has no curvature diffusion (the end
    condition, docs/model.md section 11), so an error in its initial value stays with the run.
    Differentiating the interpolant of the initial angles instead amplifies their small error
    near x = 1 (the spline's) about n^2 times: on an oblate tip (aspect 0.7) kappa_s(s_N) started
    8.9e-4 off at 41 points and 1.7e-3 at 161, where the spline's curvature is right to 2e-5."""
    s_n = float(outline.growth_length)
    geom = spline_geometry(outline.r, outline.z, np.asarray(x, dtype=float) * s_n, closed=False)
    return s_n * np.asarray(geom.kappa_s, dtype=float)


# --------------------------------------------------------------------------- the stepper


class _LazyEvaluation(Evaluation):
    """The ``Evaluation`` of a StepReport (the state the step started from), computed on first
    use: the run loop keeps it only in case the next step fails, and computing it for every step
    would cost as much as a solver stage."""

    def __init__(self, make):  # the dataclass fields are filled in on first access
        object.__setattr__(self, "_make", make)

    def __getattr__(self, name):
        make = self.__dict__.get("_make")
        if make is None or name.startswith("__"):
            raise AttributeError(name)
        ev = make()
        for f in dataclass_fields(Evaluation):
            object.__setattr__(self, f.name, getattr(ev, f.name))
        object.__setattr__(self, "_make", None)
        return getattr(self, name)


class SpectralStepper(Scheme):
    """Chebyshev collocation in s (the pole exact by symmetry) and an implicit, error-controlled
    integrator in time (``method`` "BDF", ``integrator.BDF``, or "Radau", SciPy's;
    ``tolerance`` is its rtol, and its atol in units of the angle and of the zone length).

    ``points`` is the number of collocation points on [0, s_N] (default: the state's). The state
    keeps ``state.points`` points at uniform arc length, computed from the collocated solution,
    so the run loop and the outputs see the same kind of state as with the paper's scheme. Each
    ``step`` is one internal solver step, or the part of it up to ``t_max`` (the solver may then
    be ahead, and the state is its dense output at t_max). ``initial`` may give the initial
    outline more finely than the state does (it sets the initial phi); ``dt`` caps the step.
    ``end_condition`` closes the growth zone at s_N where the wall flows there: "extrapolated"
    (the default), the paper scheme's, or "outflow", a different problem (docs/model.md section 11).
    ``breaks`` (``elements.Break``s) puts element boundaries at x = s/s_N; by default they are
    the support edges of the profiles that ``elements.element_breaks`` takes (none where it takes
    none), with ``elements.default_points`` nodes unless ``points`` is given (docs/model.md
    section 14). Boundaries of the ``elements.FRONT`` kind in ``breaks`` move with the state's
    own yield fronts: ``front_side`` "band" (or "flow", "upwind") keeps kappa_s continuous there
    (``fronts.FrontShapeEquations``), "jump" lets it jump (``fronts.JumpFrontShapeEquations``).
    Without ``breaks``, where one yield front parts the yielding wall from a resting one that
    reaches the zone's end (``followed_front``), the scheme puts a boundary of the jump kind on
    it (``follows_front``; docs/model.md section 14, "One yield front ahead of a resting end"); on
    a yield band it puts none (section 14, "The yield band").
    """

    name = "spectral"
    error_controlled = True
    convergence = SPECTRAL
    options = ("tolerance", "points", "method", "initial", "dt", "end_condition", "horizon", "moving_edges",
               "elements")
    min_points = 5
    # Beyond 1025 points one Jacobian costs seconds and the main job's steps collapse already at
    # 1025 (core/cost.py); ``cost_model`` predicts a run's computer time for check and run.
    max_points = 1025
    cost_model = staticmethod(spectral_cost)
    samples = 201  # uniform points its curvature is compared on (``error_grid``)

    # whole: each option checked and wired once, in the order the next one needs it (the elements,
    # fixed, switching or moving, decide which shape equations are built and on how many nodes)
    def __init__(self, model: GrowthModel, state: CellState, boundary: str = FOLLOW_TIP,
                 tolerance: Optional[float] = None, points: Optional[int] = None, method: str = "BDF",
                 initial=None, dt: Optional[float] = None, end_condition: str = EXTRAPOLATED,
                 breaks: Optional[list] = None, horizon: Optional[float] = None, moving_edges: bool = True,
                 front_side: str = "band", front_switch=None, material_path: bool = True,
                 elements: Optional[str] = None, **unused):
        super().__init__(model, state, boundary, **unused)
        self.closed = bool(state.closed)
        self.elements = elements
        if elements is not None:
            breaks, points = self._uniform_elements(elements, state, boundary, end_condition, breaks, points)
        if method not in METHODS:
            raise ValueError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
        self.tolerance = DEFAULT_TOLERANCE if tolerance is None else float(tolerance)
        if not 0.0 < self.tolerance < 1.0:
            raise ValueError("the tolerance must lie between 0 and 1")
        self.method = method
        self.max_step = np.inf if dt is None else float(dt)
        self.collocation = int(points) if points is not None else state.points
        self.breaks = self._element_breaks(model, state, boundary, end_condition) if breaks is None else list(breaks)
        motion = None
        # the material path of the wall that sat at an upwind support edge at t = 0: "before" its
        # boundary is born, "on" it, "after" it ended near s_N; None where it is not followed
        self._path = None
        self._path_due = False
        self.path_changes = []  # (t, x_m, "born", "ended" or "dropped")
        self._path_last = None  # (t, x_m) after the last step, for ``_path_pace``
        self._switching = None  # ``elements.SwitchingBreaks``: boundaries that stay put, their kinds changing
        if breaks is None and not self.breaks:
            motion, self._switching = self._changing_breaks(model, state, boundary, end_condition, horizon,
                                                            moving_edges)
            if motion is not None:
                self.breaks = list(motion.breaks)
            elif self._switching is not None:
                self.breaks = self._switching.breaks_at(self._interval_time(state.time))
        # a boundary of the jump kind on the run's own yield front, where one front parts the
        # yielding wall from a resting one that reaches the zone's end (``followed_front``)
        self.follows_front = False
        self.front_entered = None  # when the wall entered the resting part at that front (the run stops there)
        self._entering = []  # the times of the steps since then, each with the wall entering
        if (breaks is None and not self.breaks and motion is None and self._switching is None
                and not self.closed and boundary == FOLLOW_TIP and end_condition == EXTRAPOLATED):
            self.breaks = self._own_front(model, state, initial)
            if self.breaks:
                front_side, self.follows_front = "jump", True
        self.eq = self._equations(model, state, points, end_condition, breaks is None and motion is None,
                                  motion, front_side, material_path)
        self.x_out = np.linspace(0.0, 1.0, state.points)
        self._out_ops = None
        self._out_prior = None  # the output matrices of the nodes' place before (moving boundaries)
        self._output_operators()
        src = initial if initial is not None else state
        self._phi = phi_from_outline(src.r, src.z, src.growth_length, self.eq.x, closed=self.closed)
        # d phi/dx = s_N kappa_s on the points, where the slopes are the unknowns (else None)
        self._q = self._start_slopes(src) if self.eq.slope_form else None
        if self.breaks:  # the patched element boundaries' slopes follow from the others
            self._q = self.eq.full_slopes(self.eq.shape_vector(self._phi, self._q), state.time)
        if self._path is not None:  # the edge's slope as the wall leaves it, and the start's slopes
            self._path_history = {0.0: (0.0, float(self._q[self.eq.edge_node]))}
            self._path_start = (self.eq.ops, self._q.copy())
            self._path_nodes = self.eq.n  # the nodes without the path's boundary
        self._z_tip = float(state.z[0])
        self._s_n = float(state.growth_length)
        self._solver = None
        self._solver_mode = None
        self._dense = None
        self._solved = None  # (the solver's y, its unpack_slope) after its last step
        self._breaks = schedule_breakpoints(model)
        self._horizon = np.inf if horizon is None else float(horizon)  # the run's end, where given
        # jump fronts whose kind (the wall leaving the band, entering it, or moving with the front)
        # changes: "auto" by the sign of the wall's speed relative to each front (leaving <->
        # entering), "sticky" the same with a leaving front sticking to the wall where that sign
        # turns and leaving again where its jump condition lets the wall leave, or a time for each
        # front (None: none; or (time, kind), or (time, kind, rule)) at which it changes, and then
        # as with "auto" (or the rule named); "detach" is "sticky" with a sticking front whose
        # flowing side's g dips below zero next to it splitting into a carried jump and an
        # entering front (``fronts.JumpFrontShapeEquations.detach``)
        self._front_switch = front_switch
        self.front_switches = []  # (t, front, new kind)
        self._restart = False
        self._front_switches(front_switch)
        self._switched = set()  # the fronts whose given time has come
        self._kind_times = [0.0] * len(self.breaks)  # when each front last changed kind
        self.solver_steps = 0
        self.rhs_evaluations = 0
        self.jacobian_evaluations = 0
        self.lu_decompositions = 0
        self.restarts = 0
        self._worst_tail = 0.0
        self._last_tail = 0.0  # ``resolution`` at the last solver step
        self._sync_state()
        self._largest_estimate = (self.curvature_error_estimate(), self.state.time)  # ``largest_error_estimate``

    def _equations(self, model, state: CellState, points: Optional[int], end_condition: str, own_breaks: bool,
                   motion, front_side: str, material_path: bool) -> ShapeEquations:
        """The shape equations on ``self.breaks``: a global basis without them, the yield fronts'
        (``fronts``), elements with a boundary on the material path of an upwind edge's outgoing
        kink (where the scheme found its own fixed boundaries), or plain elements (moving with
        ``motion``)."""
        if not self.breaks:
            return ShapeEquations(model, self.collocation, closed=self.closed, end_condition=end_condition,
                                  growth_length=state.growth_length)
        from .elements import default_points

        if points is None:
            self.collocation = default_points(self.collocation, len(self.breaks) + 1)
        s_n = float(state.growth_length)
        if any(b.kind == FRONT for b in self.breaks):  # boundaries on the state's own yield fronts
            equations = _front_equations(front_side)
            at = (model, self.collocation, self.breaks, s_n)
            eq = equations(*at) if front_side == "jump" else equations(*at, side=front_side)
        elif material_path and own_breaks and self._switching is None and self._path_applies(state):
            # and one boundary on the edge's outgoing kink, from t_s on
            eq = MaterialShapeEquations(model, self.collocation, self.breaks, s_n, x_m=self.breaks[-1].x,
                                        sizes=self._path_sizes())
            self._path = "before"
        else:
            eq = ElementShapeEquations(model, self.collocation, self.breaks, growth_length=s_n, motion=motion)
        self.collocation = eq.n
        return eq

    @staticmethod
    def _own_front(model, state, initial) -> list:
        """The element boundary on the state's own yield front that the scheme follows
        (``followed_front``), started ``elements.FRONT_INSET`` inside the band; [] where
        there is none to follow."""
        from .elements import FRONT_INSET, Break

        x_f = followed_front(model, state, initial)
        if x_f is None:
            return []
        return [Break(x=x_f + FRONT_INSET, kind=FRONT, what="yield front")]

    def _watch_front(self, y: np.ndarray) -> None:
        """After a step of a run that follows its own yield front: the front must stay inside the
        zone, and the wall must keep leaving the resting part there, entering it at no more than
        ``FRONT_TURN_STEPS`` - 1 steps in a row (else NumericalInstability, saying what to run
        instead: the boundary's kind would no longer be the wall's, and a coarser run would share
        the fault; ``front_entered`` keeps the time). In the first ``FRONT_HOLD`` the
        front, started just inside the band, may move either way (its first two steps on an oblate
        tip: the wall entering at +1.8 and +1.6, then leaving at -0.16 to -18)."""
        from .elements import FRONT_MARGIN

        eq, st = self.eq, self.state
        x_b = float(eq.fronts()[0])
        if not 0.5 * FRONT_MARGIN < x_b < 1.0 - 0.5 * FRONT_MARGIN:
            end = "the pole" if x_b < 0.5 else "the end of the growth zone"
            self._lost_front(f"the yield front that the spectral elements follow reached x = s/s_N = {x_b:.3f}, "
                             f"{min(x_b, 1.0 - x_b):.3f} from {end}, where the scheme no longer follows it (its "
                             "elements take one front inside the zone)", x_b)
        if st.time >= self.FRONT_HOLD:  # past the start's first steps
            eq.rhs(st.time, y, False, self._s_n)  # the wall's speed relative to the front, here
            if eq.leaves[0]:
                self._entering = []
                return
            self._entering.append(float(st.time))
            if len(self._entering) >= self.FRONT_TURN_STEPS:
                self.front_entered = self._entering[0]
                self._lost_front(f"the yield front that the spectral elements follow at x = s/s_N = {x_b:.3f} stopped "
                                 "moving out into the resting wall faster than the wall moves (the wall now enters "
                                 "the resting part there, as where growth comes to a halt), where the scheme's "
                                 "boundary, one the wall leaves, no longer applies", x_b)

    def _lost_front(self, what: str, x_b: float) -> NoReturn:
        """Raise the NumericalInstability of a followed front the elements can no longer follow:
        a limit of this discretisation (``scheme_limit``), not of the cell."""
        st = self.state
        raise NumericalInstability(f"{what}: run this scenario with numerics.scheme = \"paper\"", st.time,
                                   x_b * self._s_n, st.steps, scheme_limit=what)

    def _front_switches(self, front_switch) -> None:
        """Check ``front_switch`` (see ``__init__``) and add its times to the breakpoints."""
        if front_switch is None:
            return
        if self.eq.moving_fronts != "jump":
            raise ValueError("front_switch needs fronts of the jump kind")
        if front_switch in SWITCH_RULES:
            return
        if len(front_switch) != len(self.breaks):
            raise ValueError("front_switch: one time (or None) for each front")
        rules = [v[2] for v in front_switch if v is not None and not np.isscalar(v) and len(v) > 2]
        if any(r not in SWITCH_RULES for r in rules):
            raise ValueError(f"front_switch: a rule of {', '.join(SWITCH_RULES)} after a time and a kind")
        self._breaks = sorted(set(self._breaks) | {float(v if np.isscalar(v) else v[0])
                                                    for v in front_switch if v is not None})

    def _output_operators(self) -> None:
        """The matrices from the nodes to the uniform output grid (again where the nodes moved)."""
        ops = self.eq.ops
        if ops is self._out_ops:
            return
        if self._out_prior is not None and self._out_prior[0] is ops:  # back at the place before
            self._out_prior, (_, self._p_odd, self._p_even, self._r_out, self._z_out) = (
                (self._out_ops, self._p_odd, self._p_even, self._r_out, self._z_out), self._out_prior)
            self._out_ops = ops
            return
        if self._out_ops is not None:
            self._out_prior = (self._out_ops, self._p_odd, self._p_even, self._r_out, self._z_out)
        if hasattr(ops, "interpolations"):  # elements: both parities at once
            self._p_odd, self._p_even = ops.interpolations(self.x_out)
        else:
            self._p_odd = ops.interpolation(self.x_out, ODD)
            self._p_even = ops.interpolation(self.x_out, EVEN)
        self._r_out = self._p_odd @ ops.int_even
        self._z_out = self._p_even @ ops.int_odd
        self._out_ops = ops

    def _place(self, t: float) -> None:
        """The nodes where the element boundaries are at time t (the output matrices follow when
        next used)."""
        if getattr(self.eq, "motion", None) is not None:
            self.eq.at(t)

    def current_breaks(self) -> list:
        """The element boundaries where they are now (``breaks`` are where they were at the start)."""
        from .elements import Break

        if self.eq.moving_fronts is not None:
            return [Break(x=float(x), kind=b.kind, what=b.what) for x, b in zip(self.eq.fronts(), self.breaks)]
        if isinstance(self.eq, MaterialShapeEquations):
            return [Break(x=float(x), kind=b.kind, what=b.what) for x, b in zip(self.eq.ops.bounds[1:-1], self.breaks)]
        if not self.moving:
            return list(self.breaks)

        return [Break(x=float(x), kind=b.kind, what=b.what) for x, b in zip(self.eq.ops.bounds[1:-1], self.breaks)]

    @property
    def moving(self) -> bool:
        """Whether the element boundaries move (with a profile that changes in time)."""
        return getattr(self.eq, "motion", None) is not None

    @staticmethod
    def keeps_places(model, state, follows_tip: bool, places: list, horizon: Optional[float] = None) -> str:
        """Why ``auto`` keeps this scheme at ``places`` where the solution is not smooth (its
        elements put boundaries at every one of them, over the run up to ``horizon``:
        ``elements.auto_reason``), or ""."""
        from .elements import auto_reason

        reason = auto_reason(model, state, follows_tip, places, horizon)
        if reason or not follows_tip or not places or any(p.cause != YIELD_FRONT for p in places):
            return reason
        x_f = followed_front(model, state)
        if x_f is None:
            return ""
        s_n = float(state.growth_length)
        return ("auto: the spectral scheme, on two spectral elements whose boundary moves with the "
                + "; ".join(p.describe() for p in places)
                + f" (the wall yields from the pole to it and rests beyond it to the zone's end; at x = {x_f:.3f}, "
                  f"s = {x_f * s_n:.4g} at t = 0), where kappa_s jumps: the boundary keeps the resting wall's "
                  "curvature on its side and the yielding wall at its yield stress on the other, and moves by the "
                  "jump condition; it converges there as on a smooth shape, the paper scheme at about order 1/2 in the "
                  "rms curvature (docs/model.md section 14)")

    def _start_slopes(self, outline) -> np.ndarray:
        """The initial slopes: the outline's own curvature (``_initial_slopes``) where the outline
        is smooth at the nodes' resolution, else the derivative of the angles' interpolant.

        Where kappa_s jumps inside the zone (a hemisphere's zone onto its cylinder) the angles are
        the better start (phi is continuous there, and the slopes' integral would carry the jump's
        interpolation error into the shape): against 161 points, 1.0e-3 rms kappa_s at t = 0.3 at
        41 points, where the outline's curvature gives 8.4e-3. The two differ there by 0.15 to 0.4
        of the largest slope at 21 to 321 points, and by at most 1e-3 on smooth outlines (an oblate
        tip, a narrow ring on elements), hence SMOOTH_START. The run's own followed yield front
        (``follows_front``) starts from the outline too: on an oblate tip its resting end's
        kappa_s was 9.8e-5 off at t = 0.3 at 41 points from the angles, 3.7e-6 from the outline.
        The other boundaries that split a node in two (a jump's, the experiments' fronts) start
        from the angles."""
        from_angles = self.eq.ops.d_odd @ self._phi
        smooth = (PATCHED, UPWIND, KINKED) + ((FRONT,) if self.follows_front else ())
        if not all(b.kind in smooth for b in self.breaks or ()):
            return from_angles
        from_outline = _initial_slopes(outline, self.eq.x)
        scale = float(np.max(np.abs(from_outline)))
        if not np.max(np.abs(from_outline - from_angles)) <= SMOOTH_START * scale:
            return from_angles
        return from_outline

    def work_layout(self) -> dict:
        """Its nodes, elements (1: the global basis; with a material path's boundary still to be
        born, those it will have), whether the boundaries move, the schedule's breakpoints ahead
        (the integrator restarts at each) and, on elements, the steps of a start (``core.cost``:
        what the cost model and the predicted steps need)."""
        from .cost import ELEMENT_STARTUP_STEPS

        elements = len(self.breaks) + 1 if self.breaks else 1
        nodes = self.collocation
        if self._path == "before":  # most of the run is on the path's boundary too
            elements += 1
            nodes += self.eq._sizes[-1] - 1
        ahead, t = [], self.state.time
        while len(ahead) < MAX_BREAKPOINTS_AHEAD:
            t = next_breakpoint(self._breaks, t)
            if not t < self._horizon:
                break
            ahead.append(float(t))
        return {"nodes": nodes, "elements": elements, "moving": self.moving, "fronts": self.follows_front,
                "breakpoints": ahead,
                "startup_steps": ELEMENT_STARTUP_STEPS if elements > 1 else None}

    def _uniform_elements(self, elements: str, state, boundary, end_condition, breaks, points) -> tuple:
        """(breaks, nodes) of ``numerics.elements = "uniform"``: equal elements of degree
        ``elements.UNIFORM_DEGREE``, as many as ``elements.uniform_count`` gives the scenario's
        points (``elements.uniform_breaks``), in place of the scheme's own boundaries."""
        from .elements import UNIFORM, UNIFORM_DEGREE, default_points, uniform_breaks

        key = "numerics.elements"
        if elements != UNIFORM:
            raise OptionError(key, f"unknown layout {elements!r}; choose {UNIFORM!r} (or leave it unset for the "
                                   "scheme's own elements)")
        if breaks is not None:
            raise OptionError(key, "give element boundaries or a layout, not both")
        if self.closed or boundary != FOLLOW_TIP or end_condition != EXTRAPOLATED:
            raise OptionError(key, "\"uniform\" needs an open meridian, a growth zone that follows the tip "
                                   "(growth_zone.boundary = \"follows-tip\") and the extrapolated end condition")
        breaks = uniform_breaks(state.points)
        return breaks, (default_points(UNIFORM_DEGREE + 1, len(breaks) + 1) if points is None else points)

    def _element_breaks(self, model, state, boundary, end_condition) -> list:
        """Element boundaries at the support edges of the property profiles (``core.elements``)
        for a zone of fixed length (follow-tip) with the extrapolated end condition; none where
        the profiles have places the elements cannot take, which then stay with the global basis."""
        if self.closed or boundary != FOLLOW_TIP or end_condition != EXTRAPOLATED:
            return []
        from .elements import element_breaks

        return element_breaks(model, float(state.growth_length))[0]

    def _changing_breaks(self, model, state, boundary, end_condition, horizon, moving_edges: bool) -> tuple:
        """(moving, switching): element boundaries for profiles that change in time, on a zone of
        fixed length with the extrapolated end condition, surveyed up to ``horizon`` (the run's
        end): boundaries that move with the profiles' support edges (``elements.moving_breaks``;
        unless ``moving_edges`` is False), or, where the edges stay put while amplitudes change,
        boundaries whose kinds change (``elements.switching_breaks``); (None, None) where there
        are neither."""
        if (self.closed or boundary != FOLLOW_TIP or end_condition != EXTRAPOLATED or horizon is None
                or not np.isfinite(horizon) or state.time != 0.0):
            return None, None
        from .elements import moving_breaks, switching_breaks

        s_n = float(state.growth_length)
        motion = moving_breaks(model, s_n, float(horizon))[0] if moving_edges else None
        if motion is not None:
            return motion, None
        return None, switching_breaks(model, s_n, float(horizon))[0]

    def _interval_time(self, t0: float) -> float:
        """A time inside the integrator's interval from t0 (to the next schedule breakpoint, where
        an amplitude may reach zero): where a boundary's kind is read for that interval."""
        t1 = next_breakpoint(schedule_breakpoints(self.model), t0)
        return 0.5 * (t0 + min(t1, t0 + 1.0))

    def _switch_kinds(self, t0: float) -> None:
        """Rebuild the element equations where a boundary's kind changes for the interval from t0
        (the slopes carried over; a boundary that becomes patched takes the slope that makes its
        derivative continuous)."""
        if self._switching is None:
            return
        breaks = self._switching.breaks_at(self._interval_time(t0))
        if breaks is None or [b.kind for b in breaks] == [b.kind for b in self.breaks]:
            return
        self.breaks = breaks
        self.eq = ElementShapeEquations(self.model, self.collocation, breaks, growth_length=self._s_n)
        self._q = self.eq.full_slopes(self._q[self.eq.free], t0)
        self._phi = self.eq.ops.int_even @ self._q

    # -- the material path of the support edge's outgoing kink (``MaterialShapeEquations``) ---
    PATH_SAMPLES = 4  # the edge's slope recorded at this many times of each solver step before the birth
    PATH_BIRTH = EDGE_MARGIN  # how far (in x) beyond the edge the path's boundary is born
    PATH_END = 0.005  # how far (in x) from s_N the path's boundary ends
    PATH_NEAR = 4 * EDGE_MARGIN  # within this of s_N the path's boundary moves ...
    PATH_STEP = 0.25  # ... at most this share of PATH_END in one solver step

    def _path_applies(self, state) -> bool:
        """Whether a boundary follows the wall that left the outermost support edge at t = 0
        (``elements.follows_material_path``; the profiles stay put: ``element_breaks``)."""
        return not self.closed and follows_material_path(self.breaks, float(state.time))

    def _path_sizes(self) -> list:
        """The nodes of each element where the path is followed: ``element_sizes``' share with twice
        the pole's element's degree and half the last one's (the same nodes in all). What flows
        beyond the edge is the edge node's slope, set by the pole's element, and beyond it the wall
        keeps its shape (measured: docs/model.md section 14)."""
        sizes = element_sizes(self.collocation, [0.0] + [b.x for b in self.breaks] + [1.0])
        return [2 * sizes[0] - 1] + sizes[1:-1] + [(sizes[-1] + 1) // 2]

    @property
    def material_path(self) -> Optional[float]:
        """x_m = s / s_N of the wall that sat at the outermost support edge at t = 0 (integrated
        with the state), or None where the scheme does not follow it."""
        return None if self._path is None else float(self.eq.x_m)

    def _record_path(self, t0: float, t1: float) -> None:
        """The edge node's slope and the path's distance from the edge at times of the solver's
        step (t0, t1], for the path's boundary's start from the characteristics."""
        eq = self.eq
        times = np.linspace(t0, t1, self.PATH_SAMPLES + 1)[1:]
        y = np.asarray(self._dense(times), dtype=float).reshape(len(self._solver.y), -1)
        nf = len(eq.free)
        q_edge = (eq.patch @ y[:nf])[eq.edge_node]
        for t, xi, qe in zip(times.tolist(), (y[nf] - eq.edge.x).tolist(), q_edge.tolist()):
            self._path_history[t] = (xi, qe)

    def _path_watch(self) -> None:
        """After a step: the path's boundary is due where x_m is ``PATH_BIRTH`` beyond the edge
        (born), and to end where it is ``PATH_END`` from s_N or back within half of ``EDGE_MARGIN``
        from the edge; the change is made as the next step starts."""
        x_m = float(self.eq.x_m)
        self._path_pace(x_m)
        beyond = x_m - self.eq.edge.x
        if (self._path == "before" and beyond >= self.PATH_BIRTH and x_m < 1.0 - EDGE_MARGIN) or (
                self._path == "on" and (x_m >= 1.0 - self.PATH_END or beyond < 0.5 * EDGE_MARGIN)):
            self._path_due = True  # (back towards the edge: where the wall beyond it moves inward)

    def _path_pace(self, x_m: float) -> None:
        """Near s_N, limit the solver's steps so that the path's boundary moves at most
        ``PATH_STEP`` x ``PATH_END`` in one (its speed from the last two steps): its end is seen
        only after a step, and a step that carried it past s_N would leave an element of negative
        width. Its end restarts the solver without the limit."""
        t = float(self.state.time)
        last, self._path_last = self._path_last, (t, x_m)
        if self._path != "on" or self._solver is None or last is None or not t > last[0]:
            return
        speed = (x_m - last[1]) / (t - last[0])
        if speed > 0.0 and x_m > 1.0 - self.PATH_NEAR:
            self._solver.max_step = min(self.max_step, self.PATH_STEP * self.PATH_END / speed)

    def _path_change(self) -> None:
        """Give the path its boundary (its start from the characteristics of the wall beyond the
        edge, which does not grow: between the edge and x_m the edge's own slope when that wall
        left it, beyond x_m the slopes of t = 0 moved out with it; the pole side as it is), or
        take it away near s_N (the slopes interpolated); the integrator restarts."""
        from .elements import Break

        self._path_due = False
        old, t = self.eq, self.state.time
        x_e, x_m = old.edge.x, float(old.x_m)
        fixed = [b for b in self.breaks if b.what != MaterialShapeEquations.PATH]
        if self._path == "before":
            sizes = list(old._sizes) + [old._sizes[-1]]  # the pole's element keeps its degree; one more like the last
            breaks = fixed + [Break(x=x_m, kind=UPWIND, what=MaterialShapeEquations.PATH)]
            eq = MaterialShapeEquations(self.model, sum(sizes) - len(breaks), breaks, self._s_n, x_m=x_m, sizes=sizes)
            q = self._path_characteristics(old, eq, x_e, x_m)
            self._path, what = "on", "born"
            # the tails so far were of the kink inside the edge's outer element, which the start above replaces
            self._worst_tail = 0.0
            self._largest_estimate = (0.0, self.state.time)
        else:
            sizes = list(old._sizes[:-1])
            breaks = fixed
            eq = MaterialShapeEquations(self.model, sum(sizes) - len(breaks), breaks, self._s_n, x_m=x_m, sizes=sizes)
            q = old.ops.interpolate(self._q, eq.x, EVEN)
            self._path, what = "after", "ended"
        self.path_changes.append((float(t), x_m, what))
        self._take_layout(eq, breaks, q, t)

    def _take_layout(self, eq, breaks: list, q: np.ndarray, t: float) -> None:
        """Go on on ``eq`` (boundaries ``breaks``) from the slopes ``q`` on its nodes at time t: the
        integrator restarts."""
        self.eq, self.breaks = eq, breaks
        self.collocation = eq.n
        self._q = eq.full_slopes(q[eq.free], t)
        self._phi = eq.ops.int_even @ self._q
        self._solved = None
        self._restart = True

    def _path_drop(self) -> None:
        """Stop following the path where the zone stops following the tip (``growth_zone.switch``):
        the edge's elements as without it (the slopes interpolated; the integrator restarts)."""
        old, t = self.eq, self.state.time
        fixed = [b for b in self.breaks if b.what != MaterialShapeEquations.PATH]
        eq = ElementShapeEquations(self.model, self._path_nodes, fixed, growth_length=self._s_n)
        q = old.ops.interpolate(self._q, eq.x, EVEN)
        self.path_changes.append((float(t), float(old.x_m), "dropped"))
        self._path = None
        self._take_layout(eq, fixed, q, t)

    def _path_characteristics(self, old, eq, x_e: float, x_m: float) -> np.ndarray:
        """The slopes on ``eq``'s nodes at the path's birth (``_path_change``)."""
        moved = x_m - x_e
        x = eq.x
        q = old.ops.interpolate(self._q, np.minimum(x, x_e), EVEN)  # the pole side as it is
        xi, qe = (np.array(v) for v in zip(*sorted(v for v in self._path_history.values() if v[0] <= moved)))
        keep = np.concatenate(([True], np.diff(xi) > 1e-14))
        between = (x > x_e) & (x < x_m)
        # the edge's slope against how far its t = 0 wall had gone, where that wall is now
        q[between] = _cubic_through(xi[keep], qe[keep], moved - (x[between] - x_e))
        ops0, q0 = self._path_start
        beyond = x >= x_m
        q[beyond] = ops0.interpolate(q0, x[beyond] - moved, EVEN)
        return q

    # -- state <-> vector --------------------------------------------------------------------
    @property
    def material(self) -> bool:
        return self.boundary == MATERIAL

    def _vector(self) -> np.ndarray:
        return self.eq.pack(self._phi, self._z_tip, self._s_n if self.material else None, slope=self._q)

    def _set_vector(self, y: np.ndarray, t: float) -> None:
        y = np.asarray(y, dtype=float)
        if self._solved is not None and y is self._solved[0]:  # the solver's own step, unpacked once
            phi, q, z_tip, s_n = self._solved[1]
        else:
            phi, q, z_tip, s_n = self.eq.unpack_slope(y, self._solver_mode == MATERIAL, self._s_n, t)
        self._phi = phi[:, 0].copy()
        self._q = None if q is None else q[:, 0].copy()
        self._z_tip = float(z_tip[0])
        self._s_n = float(s_n[0])

    def _outline(self, phi: np.ndarray, z_tip: float, s_n: float) -> tuple[np.ndarray, np.ndarray]:
        self._output_operators()
        r = (self._r_out @ np.cos(phi)) * s_n
        r[0] = 0.0
        if self.closed:  # the far pole is on the axis (``_check`` watches the closure)
            r[-1] = 0.0
        z = z_tip - (self._z_out @ np.sin(phi)) * s_n
        return r, z

    def _sync_state(self) -> None:
        st = self.state
        st.r, st.z = self._outline(self._phi, self._z_tip, self._s_n)
        st.growth_length = self._s_n

    # -- the solver --------------------------------------------------------------------------
    FRONT_HOLD = 1e-3  # the least time a jump front keeps its kind ("auto": no chatter at a start)
    # A followed front the wall enters at this many steps in a row has turned (where growth halts, on a
    # random variant: runs of 3 to 35 steps from t = 0.9509, at relative speeds +0.1 to +9, the steps
    # falling below 1e-9); one step alone is a front moving with the wall (once, at +1e-3, at t = 0.19).
    FRONT_TURN_STEPS = 3

    def _set_front_kinds(self, kinds: list) -> None:
        """Give the jump fronts new kinds at the present time (an entering front's two nodes take
        the slope where g = 0; the integrator restarts)."""
        eq, t = self.eq, self.state.time
        for k, (old, new) in enumerate(zip(eq.kinds, kinds)):
            if old != new:
                self.front_switches.append((float(t), k, new))
                self._kind_times[k] = float(t)
        eq.set_kinds(kinds)
        eq._time = t
        self._q = eq._complete(self._q, self._s_n, t)
        self._phi = eq.ops.int_even @ self._q
        self._restart = True

    def _timed_front_kinds(self) -> None:
        """Fronts switched at given times: a front whose time is now changes kind (from then on
        it changes as with "auto")."""
        if self._front_switch is None or self._front_switch in SWITCH_RULES or len(self._switched) == len(
                self._front_switch):
            return
        t = self.state.time
        when = [None if v is None else v if np.isscalar(v) else v[0] for v in self._front_switch]
        due = [ts is not None and abs(t - ts) <= 1e-12 * max(1.0, t) and k not in self._switched
               for k, ts in enumerate(when)]
        self._switched |= {k for k, d in enumerate(due) if d}
        kinds = [((ENTERING if kind == LEAVING else LEAVING) if np.isscalar(v) else v[1]) if d else kind
                 for kind, d, v in zip(self.eq.kinds, due, self._front_switch)]
        if kinds != self.eq.kinds:
            self._set_front_kinds(kinds)
            self._restart = False  # called as the integrator starts

    def _auto_switch_fronts(self, y: np.ndarray) -> None:
        """After a step: a front whose wall now moves the other way relative to it changes kind."""
        eq, t = self.eq, self.state.time
        eq.rhs(t, y, False, self._s_n)  # the wall's speeds relative to the fronts, here
        kinds = []
        rules = self._front_rules()
        for k, (kind, t0) in enumerate(zip(eq.kinds, self._kind_times)):
            if t - t0 < self.FRONT_HOLD or kind == CARRIED:
                kinds.append(kind)
            elif kind == STICKING and eq.jump_leaves[k]:  # back to leaving where the jump condition lets the wall leave
                kinds.append(LEAVING)
            elif kind == STICKING and rules[k] == "detach" and self._detaches(k):
                return
            elif kind == STICKING:
                kinds.append(STICKING)
            elif kind == LEAVING and not eq.leaves[k]:
                kinds.append(STICKING if rules[k] in ("sticky", "detach") else ENTERING)
            elif kind == ENTERING and eq.leaves[k] and rules[k] != "detach":  # "detach": it stays (its [q] = 0)
                kinds.append(LEAVING)
            else:
                kinds.append(kind)
        if kinds != eq.kinds:
            self._set_front_kinds(kinds)

    def _front_rules(self) -> list:
        """The rule each front changes kind by after a step ("auto", "sticky" or "detach")."""
        v = self._front_switch
        if isinstance(v, str):
            return [v] * len(self.eq.kinds)
        return ["auto" if w is None or np.isscalar(w) or len(w) < 3 else w[2] for w in v]

    def _detaches(self, k: int) -> bool:
        """A sticking front whose flowing side's g dips below zero over ``DETACH_GAP`` next to it
        splits: its jump stays with the material, an entering front starts at the dip's far end
        (``fronts.JumpFrontShapeEquations.detach``). Whether it did."""
        eq, t = self.eq, self.state.time
        gap = eq.dip(k, self._q, eq.ops.int_even @ self._q, self._s_n, t)
        if gap < eq.DETACH_GAP:
            return False
        at = k if eq._band_right[k] else k + 1  # the new entering front's index
        carried = k + 1 if at == k else k        # the old front's, now the carried jump's
        q = eq.detach(k, self._q, gap)
        self.front_switches += [(float(t), at, ENTERING), (float(t), carried, CARRIED)]
        self._kind_times.insert(at, float(t))
        self._kind_times[carried] = float(t)
        if not isinstance(self._front_switch, str):  # the new front: its time has come, the old one's rule
            rule = self._front_rules()[k]
            self._front_switch = self._front_switch[:at] + [(float(t), ENTERING, rule)] + self._front_switch[at:]
            self._switched = {j + (1 if j >= at else 0) for j in self._switched} | {at}
        self.breaks = list(eq.breaks)
        self.collocation = eq.n
        eq._time = t
        self._q = eq._complete(q, self._s_n, t)
        self._phi = eq.ops.int_even @ self._q
        self._restart = True
        return True

    def _start_solver(self) -> None:
        if self._solver is not None:
            self._count(self._solver)
            self.restarts += 1
        self._switch_kinds(self.state.time)
        self._timed_front_kinds()
        material = self.material
        s_fixed = self._s_n
        eq = self.eq
        t0 = self.state.time
        t_bound = next_breakpoint(self._breaks, t0)

        def fun(t, y):
            return eq.rhs(t, y, material, s_fixed)

        y0 = self._vector()
        scale = np.ones_like(y0)
        scale[eq.shape_unknowns:] = self._s_n  # z_tip and s_N are lengths
        if self.method == "BDF":
            self._solver = BDF(fun, t0, y0, t_bound, rtol=self.tolerance, atol=self.tolerance * scale,
                               max_step=self.max_step)
        else:
            from scipy.integrate import Radau

            self._solver = Radau(fun, t0, y0, t_bound, rtol=self.tolerance, atol=self.tolerance * scale,
                                 vectorized=True, max_step=self.max_step)
        self._solver_mode = self.boundary
        self._dense = None
        self._dense_start = t0
        if self._path == "before":  # what a solver ahead of the state recorded is done again
            self._path_history = {t: v for t, v in self._path_history.items() if t <= t0}

    def _count(self, solver) -> None:
        self.rhs_evaluations += solver.nfev
        self.jacobian_evaluations += solver.njev
        self.lu_decompositions += solver.nlu
        solver.nfev = solver.njev = solver.nlu = 0

    def counters(self) -> dict:
        """Work done so far: solver steps, right-hand-side calls, Jacobians, LU factorisations."""
        if self._solver is not None:
            self._count(self._solver)
        return {"solver_steps": self.solver_steps, "rhs_evaluations": self.rhs_evaluations,
                "jacobian_evaluations": self.jacobian_evaluations, "lu_decompositions": self.lu_decompositions,
                "restarts": self.restarts, "collocation_points": self.collocation, "tolerance": self.tolerance,
                "method": self.method}

    def metrics(self) -> dict:
        """Right-hand-side evaluations so far, and phi's coefficient tail (``resolution``) at the
        last solver step: the error estimate of the collocation, to set beside the tolerance that
        controls the steps."""
        c = self.counters()
        return {"rhs evaluations": c["rhs_evaluations"], "jacobians": c["jacobian_evaluations"],
                "coefficient tail": self._last_tail}

    def step(self, t_max: float = np.inf) -> StepReport:
        st = self.state
        if not t_max > st.time:
            raise ValueError("t_max must lie after the current time")
        eps = 1e-12 * max(1.0, abs(st.time))
        if self._path_due:
            self._path_change()
        if self._path is not None and self.boundary != FOLLOW_TIP:
            self._path_drop()
        start = (self._phi.copy(), None if self._q is None else self._q.copy(), self._z_tip, self._s_n, st.time,
                 st.steps, (self.eq, self.eq.ops.bounds[-2]) if self._path is not None else None)
        if self._solver is None or self._solver_mode != self.boundary or self._restart:
            self._restart = False
            self._start_solver()
        if self._solver.t <= st.time + eps:
            if self._solver.status == "finished":  # reached a schedule breakpoint
                self._start_solver()
            try:
                self._advance_solver()
            except NumericalInstability as exc:
                raise self._diagnosis(exc) from None
        solver = self._solver
        if solver.t <= t_max + eps:
            t_new, y_new, limit = solver.t, solver.y, "error control"
        else:
            t_new, y_new, limit = t_max, self._dense(t_max), "end time"
        if not self.material:
            self._lay_shank(st.time, t_new)
        dt = float(t_new - st.time)
        self._place(t_new)
        self._set_vector(y_new, t_new)
        st.time = float(t_new)
        st.steps += 1
        if self.follows_front and limit == "error control":
            self._watch_front(y_new)
        if self._front_switch is not None and limit == "error control":
            self._auto_switch_fronts(y_new)
            if len(self._phi) != len(start[0]):  # a front detached: the start's nodes are gone (its end instead)
                start = (self._phi.copy(), self._q.copy(), self._z_tip, self._s_n, st.time, st.steps, None)
        if self._path is not None:
            self._path_watch()
        self._sync_state()
        estimate = self.curvature_error_estimate()
        if not estimate <= self._largest_estimate[0]:  # (a NaN is the largest too)
            self._largest_estimate = (estimate, st.time)
        return StepReport(dt=dt, limited_by=limit, limiting_s=0.0,
                          evaluation=_LazyEvaluation(lambda: self._start_evaluation(start)))

    def _advance_solver(self) -> None:
        """One internal step of the implicit solver, checked (NumericalInstability if it fails)."""
        st = self.state
        try:
            msg = self._solver.step()
        except ValueError as exc:  # a non-finite Jacobian: perturbed states are no longer outlines
            raise NumericalInstability(f"the implicit solver met a non-finite Jacobian ({exc}): the outline "
                                       "is about to stop being valid", st.time, None, st.steps) from None
        if self._solver.status == "failed":
            raise NumericalInstability(f"the implicit solver failed ({msg})", st.time, None, st.steps)
        self.solver_steps += 1
        t_before = self._dense_start
        self._dense = self._solver.dense_output()
        self._dense_start = self._solver.t
        if self._path == "before":
            self._record_path(t_before, self._solver.t)
        self._place(self._solver.t)
        y = self._solver.y
        parts = self.eq.unpack_slope(y, self._solver_mode == MATERIAL, self._s_n, self._solver.t)
        self._solved = (y, parts)  # for the resolution, the check and the state (``_set_vector``)
        self._last_tail = self.resolution(parts[0][:, 0])
        self._worst_tail = max(self._worst_tail, self._last_tail)
        self._check(parts, self._solver.t)

    def resolution(self, phi: Optional[np.ndarray] = None) -> float:
        """How well the collocation points resolve phi: the largest of the top eighth of its
        series coefficients (Chebyshev; trigonometric on a closed meridian) over the largest one
        (about 1e-6 or less for a resolved shape)."""
        phi = self._phi if phi is None else phi
        if self.breaks:  # on elements: the worst element's tail over its own largest coefficient
            from .elements import tail_ratio

            return tail_ratio(self.eq.ops.pieces(phi, ODD))
        c = np.abs(self.eq.ops.coefficients(phi, ODD))
        top = c.max()
        if not np.isfinite(top) or top == 0.0:
            return float(top)
        return float(c[-max(2, len(c) // 8):].max() / top)

    def error_estimate(self) -> Optional[float]:
        """``curvature_error_estimate`` (the Scheme contract's name for it)."""
        return self.curvature_error_estimate()

    def largest_error_estimate(self) -> Optional[tuple]:
        """(value, time) of the largest ``curvature_error_estimate`` after any step so far (the
        Scheme contract's). On tests/stability/cases/zone-shrink.toml with an aspect of 2.5 and a
        flow coupling of 0.95 the tail reaches 4.8e-3 at t = 0.23 at 41 points and falls to 5.1e-5
        by t = 1, while the zone's end keeps an error of 1.7e-3 made on the way (2.6e-4 rms)."""
        return self._largest_estimate

    def unseen_by_own_estimate(self) -> str:
        """Where the boundary on the support edge's material path ended near s_N in this run: its
        slopes were interpolated across the kink onto one element there, an error that the
        wall carries out of the zone over time and the series' tail does not show (a neck at
        t_end just after the end: 5.1e-4 rms at 41 points, the tail 4.5e-5; the coarser run
        differs by 6.5e-4)."""
        ended = [(t, x) for t, x, what in self.path_changes if what == "ended"]
        if not ended:
            return ""
        t, x = ended[-1]
        return (f"the boundary on the support edge's material path ended at x = {x:.3f}, t = {t:.4g}, its slopes "
                "interpolated across the kink there, which the series' tail does not show")

    def curvature_error_estimate(self) -> float:
        """The error of kappa_s at the current state estimated from its own series, relative to
        max |kappa_s|: the sum of the absolute values of the top eighth of kappa_s's Chebyshev
        (trigonometric on a closed meridian) coefficients over max |kappa_s| on the points. It
        bounds the truncation error when the coefficients decay geometrically; the time
        integrator's error (about ``tolerance``) comes on top of it."""
        kappa = self.curvature()
        if self.breaks:  # on elements: the worst element's tail
            from .elements import tail_sum

            top = float(np.max(np.abs(kappa)))
            if not np.isfinite(top) or top == 0.0:
                return float("inf")
            return tail_sum(self.eq.ops.pieces(kappa, EVEN)) / top
        c = np.abs(self.eq.ops.coefficients(kappa, EVEN))
        if self._q is None and not self.closed:  # kappa = d phi/ds has two degrees fewer than its interpolant
            c = c[:-2]
        top = float(np.max(np.abs(kappa)))
        if not np.isfinite(top) or top == 0.0:
            return float("inf")
        return float(c[-max(2, len(c) // 8):].sum() / top)

    def suggested_points(self, phi: Optional[np.ndarray] = None) -> int:
        """Points at which phi's coefficient tail would fall to the tolerance, extrapolating the
        geometric decay of its odd Chebyshev coefficients over the upper half of the series."""
        phi = self._phi if phi is None else phi
        if self.breaks:
            return 2 * self.collocation
        c = np.abs(self.eq.ops.coefficients(phi, ODD))[1::2]
        top = c.max()
        tail = c[len(c) // 2:] / top
        k = np.arange(len(c))[len(c) // 2:]
        ok = tail > 0
        slope = np.polyfit(k[ok], np.log(tail[ok]), 1)[0] if np.count_nonzero(ok) >= 2 else 0.0
        n = self.collocation
        if not slope < -1e-3:
            return 2 * n
        extra = math.log(max(tail.max(), 1e-300) / self.tolerance) / -slope  # odd coefficients = points
        return int(min(max(n + math.ceil(extra), n + 2), 8 * n))

    # whole: one note built from the run's figures; its branches are the cases it words
    def notes(self) -> list:
        """A note when phi's coefficient tail stayed above the tolerance (``resolution``): the run's
        error is then set by the points, not the tolerance, with the resolution suggested."""
        if not self._worst_tail > self.tolerance:
            return []
        head = (f"slow convergence: phi's spectral coefficient tail reached {self._worst_tail:.1g} of the largest, "
                f"above the tolerance {self.tolerance:g}, so {self.collocation} points do not resolve the shape to it")
        try:
            found = [p for p in self.places() if p.x > 0.0 or p.cause != "neck"]
        except NumericalInstability:  # the last state is not an outline: nothing to locate on it
            found = []
        inside = [p for p in found if 0.0 < p.x < 1.0 and p.cause != "kink at the pole"]
        if self.breaks:  # the places at an element boundary are where the basis has its break
            from .elements import covered

            # a place found at the start against the boundaries where they were then (moving ones
            # have left it since), one found now against where they are now
            start, now = list(self.breaks), self.current_breaks()
            inside = [p for p in inside if not covered(p, start if p.t == 0.0 else now)]
        if inside and self.elements is not None:
            fronts = any(p.cause in YIELD_CAUSES for p in inside)
            how = ("across a yield band's jump of kappa_s the rms curvature converges at about order 1/2 on any fixed "
                   "layout, the tip speed faster (docs/model.md section 14)" if fronts
                   else "uniform elements converge there only algebraically; leave numerics.elements unset for "
                        "elements with their boundaries on these places")
            return [f"{head}: the solution is not smooth at " + "; ".join(p.describe() for p in found)
                    + f", inside the {len(self.breaks) + 1} uniform elements (numerics.elements = \"uniform\"), whose "
                      f"oscillations about it stay inside its element; {how}; double numerics.points to check it"]
        if inside:
            # docs/stability.md, "Where the solution is not smooth": measured on the cases of
            # tests/stability/cases, the paper scheme converges at about order 2 at a profile's
            # breaks and slowly at a yield front, this one at neither.
            fronts = any(p.cause in YIELD_CAUSES for p in inside)
            how = ("it converges there, slowly at a yield front (about order 0.5 to 1 in the spacing on a measured "
                   "case)" if fronts else "it converges there at about second order in the spacing")
            also = ("; or numerics.elements = \"uniform\", equal elements that keep the oscillations about a jump "
                    "inside one and whose tip speed converges fast, docs/model.md section 14" if fronts else "")
            return [f"{head}: the solution is not smooth at " + "; ".join(p.describe() for p in found)
                    + "; a global spectral basis converges only algebraically there, and more points barely help: "
                      f"use the paper scheme (numerics.scheme = \"paper\"; {how}; double numerics.points to "
                      f"check it{also})"]
        why = "; ".join(p.describe() for p in found) if found else "a sharp feature or too few points"
        if self.breaks:
            at = ", ".join(f"{b.x:.3f}" for b in self.current_breaks())
            why = f"on spectral elements with boundaries at x = {at}; {why}"
        return [f"{head} ({why}); numerics.points = {self.suggested_points()} or more is suggested"]

    def _diagnosis(self, exc: NumericalInstability) -> NumericalInstability:
        """``exc``, saying so when the last good shape was no longer resolved: then the failure
        may be the grid's rather than the cell's."""
        tail = self.resolution()
        if not tail > UNRESOLVED_TAIL:
            return exc
        what = (f"{exc.what}; by then the shape was no longer resolved at {self.collocation} points (the top "
                f"eighth of phi's spectral coefficients reached {tail:.1g} of the largest), so this may be the "
                "grid's failure rather than the cell's: rerun with more points, or with scheme = \"paper\"")
        return NumericalInstability(what, exc.time, exc.where, exc.step)

    def _start_evaluation(self, start) -> Evaluation:
        phi, q, z_tip, s_n, time, steps, path = start
        if self._cached is not None and self._cached[0] == (steps, time):
            return self._cached[1]
        if path is not None:  # on the nodes of that state's material path
            eq_now, here = self.eq, self.eq.ops.bounds[-2]
            self.eq = path[0]
            path[0].place(path[1])
            try:
                return self._evaluation(phi, z_tip, s_n, time, q)
            finally:
                self.eq = eq_now
                eq_now.place(here)
        return self._evaluation(phi, z_tip, s_n, time, q)

    def _check(self, parts: tuple, t) -> None:
        """Raise NumericalInstability unless the solver's new state (``parts``, its
        ``ShapeEquations.unpack_slope``) is a valid outline."""
        phi, q, _, s_n = parts
        phi, s_n = phi[:, 0], float(s_n[0])
        ops = self.eq.ops
        s = self.eq.x * s_n
        if not np.all(np.isfinite(phi)) or not np.isfinite(s_n):
            raise NumericalInstability("non-finite state", float(t), None, self.state.steps)
        kappa = (ops.d_odd @ phi if q is None else q[:, 0]) / s_n
        r = (ops.int_even @ np.cos(phi)) * s_n
        with np.errstate(divide="ignore", invalid="ignore"):
            kt = np.sin(phi) / r
        kt[0] = kappa[0]
        if self.closed:
            kt[-1] = kappa[-1]
        raise_first_fault(outline_faults(r, kappa, kt, self.closed), s, float(t), self.state.steps)
        self._guard_pole(float(kappa[0]), float(t))
        if self.closed:
            if kappa[-1] <= 0.0:
                raise NumericalInstability("the far pole flattened (kappa_s(s_N) <= 0): the membrane stress there "
                                           "is unbounded", float(t), float(s_n), self.state.steps)
            gap = abs(float(r[-1]))
            if gap > CLOSURE_TOLERANCE * s_n:
                raise NumericalInstability(f"the meridian no longer closes on the axis: the far pole is {gap:.3g} "
                                           "off it", float(t), float(s_n), self.state.steps)

    def _end_points(self, y: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if isinstance(self.eq, MaterialShapeEquations) and self.eq.born:  # each state on its own nodes
            return self.eq.end_points(y, self._s_n)
        if self.moving:  # the nodes where each time's boundaries are
            r, z = np.empty(len(times)), np.empty(len(times))
            m = self.eq.shape_unknowns
            for j, t in enumerate(times):
                ops, patch = self.eq.layout(float(t))
                phi = ops.int_even @ (patch @ y[:m, j])
                r[j] = (ops.int_even[-1] @ np.cos(phi)) * self._s_n
                z[j] = y[m, j] - (ops.int_odd[-1] @ np.sin(phi)) * self._s_n
            return r, z
        material = self._solver_mode == MATERIAL
        if self.eq.slopes_read_turgor:  # each state's kinked slopes at its own time's turgor
            parts = [self.eq.unpack(y[:, j:j + 1], material, self._s_n, float(t)) for j, t in enumerate(times)]
            phi, z_tip, s_n = (np.concatenate(p, axis=-1) for p in zip(*parts))
        else:
            phi, z_tip, s_n = self.eq.unpack(y, material, self._s_n, float(times[0]))
        ops = self.eq.ops
        return (ops.int_even[-1] @ np.cos(phi)) * s_n, z_tip - (ops.int_odd[-1] @ np.sin(phi)) * s_n

    def _lay_shank(self, t0: float, t1: float) -> None:
        """Follow-tip: the outline beyond s_N is at rest; add the path of the zone's end to it."""
        st = self.state
        if self._dense is None or t1 <= t0:
            return
        spacing = st.spacing
        times = np.array([t0, t1])
        r, z = self._end_points(self._dense(times), times)
        m = int(min(max(math.ceil(2.0 * math.hypot(r[1] - r[0], z[1] - z[0]) / spacing), 1), 400))
        if m > 1:
            times = np.linspace(t0, t1, m + 1)
            r, z = self._end_points(self._dense(times), times)
        # Python floats and math's functions: the same values, quicker to walk one at a time
        sr, sz = st.shank_r.tolist(), st.shank_z.tolist()
        hypot, half = math.hypot, 0.5 * spacing
        changed = False
        for pr, pz in zip(r[1:].tolist(), z[1:].tolist()):
            # A zone that got shorter retreats onto its shank: drop what it covers again.
            while len(sr) >= 2 and hypot(pr - sr[1], pz - sz[1]) < hypot(sr[0] - sr[1], sz[0] - sz[1]):
                sr.pop(0)
                sz.pop(0)
                changed = True
            if not sr or hypot(pr - sr[0], pz - sz[0]) >= half:
                sr.insert(0, pr)
                sz.insert(0, pz)
                changed = True
        if changed:  # (most steps move the end by less than half a spacing: the shank stays as it is)
            st.shank_r, st.shank_z = np.array(sr), np.array(sz)

    # -- evaluation on the state's grid -------------------------------------------------------
    def _evaluate_state(self) -> Evaluation:
        st = self.state  # its outline is the one ``_sync_state`` interpolated from this state (copied: its own)
        return self._evaluation(self._phi, self._z_tip, self._s_n, st.time, self._q, outline=(st.r.copy(), st.z.copy()))

    def _evaluation(self, phi_c: np.ndarray, z_tip: float, s_n: float, time: float,
                    q: Optional[np.ndarray] = None, outline: Optional[tuple] = None) -> Evaluation:
        """The model on the uniform output grid: geometry and velocities interpolated from the
        collocation points, stresses and strain rates from the interpolated geometry (``outline``:
        its (r, z) there, when already known)."""
        if not self.moving:
            return self._evaluation_here(phi_c, z_tip, s_n, time, q, outline)
        self._place(time)  # the nodes of that time (a step's start: the nodes had moved since)
        try:
            return self._evaluation_here(phi_c, z_tip, s_n, time, q, outline)
        finally:
            self._place(self.state.time)

    def _evaluation_here(self, phi_c: np.ndarray, z_tip: float, s_n: float, time: float,
                         q: Optional[np.ndarray] = None, outline: Optional[tuple] = None) -> Evaluation:
        self._output_operators()
        kin = self.eq.kinematics(phi_c[:, None], np.array([s_n]), time, end=False, z_tip=np.array([z_tip]),
                                 slope=None if q is None else q[:, None])
        s = self.x_out * s_n
        r, z = self._outline(phi_c, z_tip, s_n) if outline is None else outline
        phi = self._p_odd @ phi_c
        kappa = self._p_even @ kin.kappa_s[:, 0]
        kt = np.empty_like(kappa)
        with np.errstate(divide="ignore", invalid="ignore"):
            kt[1:] = np.sin(phi[1:]) / r[1:]
            kt[0] = kappa[0]
            if self.closed:
                kt[-1] = kappa[-1]
            # the stresses need the geometry only (the profiles below are evaluated outside the errstate)
            sig_s, sig_t = membrane_stresses(kappa, kt, kin.turgor, self.model.thickness)
        geom = Geometry(r=r, z=z, s=s, phi=phi, kappa_s=kappa, kappa_theta=kt, closed=self.closed)
        ext, wp, ys = self.eq.properties("output", s, time, s_n, geom)
        wall = self.eq.wall(wp)
        rates = wall.strain_rates(sig_s, sig_t, ext, ys)
        v_s = self._p_odd @ kin.v_s[:, 0]
        v_n = self._p_even @ kin.v_n[:, 0]
        v_s[0] = v_s[-1] = 0.0
        return Evaluation(geom=geom, sigma_s=sig_s, sigma_theta=sig_t, rates=rates,
                          velocity=Velocities(tangential=v_s, normal=v_n), extensibility=np.asarray(ext),
                          yield_stress=np.asarray(ys), wall=wall, turgor=kin.turgor, thickness=self.model.thickness)

    def _excess_at(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(sigma_e - sigma_y, the extensibility) of the current state at x = s / s_N, from the
        collocated solution's interpolant (phi, r and kappa_s at x; stresses and the wall's
        effective stress from the core's equilibrium and constitutive law, as on any grid)."""
        ops, s_n, t = self.eq.ops, self._s_n, self.state.time
        x = np.atleast_1d(np.asarray(x, dtype=float))
        p_odd, p_even = ops.interpolation(x, ODD), ops.interpolation(x, EVEN)
        phi = p_odd @ self._phi
        r = (p_odd @ (ops.int_even @ np.cos(self._phi))) * s_n
        z = self._z_tip - (p_even @ (ops.int_odd @ np.sin(self._phi))) * s_n
        kappa = p_even @ self.curvature()
        with np.errstate(divide="ignore", invalid="ignore"):
            kt = np.where(x > 0.0, np.sin(phi) / np.where(x > 0.0, r, 1.0), kappa)
            geom = Geometry(r=r, z=z, s=x * s_n, phi=phi, kappa_s=kappa, kappa_theta=kt, closed=False)
            ext, wp, ys = self.eq.properties_at(x * s_n, t, s_n, geom)
            sig_s, sig_t = membrane_stresses(kappa, kt, float(self.model.turgor(t)), self.model.thickness)
            excess = self.eq.wall(wp).effective_stress(sig_s, sig_t) - np.broadcast_to(ys, x.shape)
        return excess, np.broadcast_to(np.asarray(ext, dtype=float), x.shape)

    def yield_fronts(self) -> list:
        """Arc lengths of the current state's yield fronts inside the zone (where sigma_e crosses
        sigma_y and the wall can flow), each by bisection on the collocated solution's interpolant
        (``elements.locate_fronts``): to round-off in the interpolant, where the output grid's
        linear guess (``nonsmooth.state_places``) is off by a fraction of its spacing squared."""
        if self.model.yield_stress is None or self.closed:
            return []
        from .elements import locate_fronts

        x = self.eq.x
        g, ext = self._excess_at(x)
        return [xf * self._s_n for xf in locate_fronts(lambda xq: self._excess_at(xq)[0], x, g, ext > 0.0)]

    def describe(self) -> dict:
        """Lines for ``tipcli explain``."""
        n = self.collocation
        where = ("uniform points of a trigonometric series (closed meridian; both poles exact by symmetry)"
                 if self.closed else "half-Chebyshev points (spectral; pole exact by symmetry)")
        if self.elements is not None:
            from .elements import UNIFORM_DEGREE

            where = (f"nodes of {len(self.breaks) + 1} equal spectral elements of degree {UNIFORM_DEGREE} "
                     "(numerics.elements = \"uniform\"; pole exact by symmetry)")
        elif self.breaks:
            from .elements import describe_breaks

            where = (f"nodes of {len(self.breaks) + 1} spectral elements (pole exact by symmetry) with boundaries at "
                     + describe_breaks(self.current_breaks(), self._s_n))
            if self.moving:
                where += " at this time, moving with the profile's support edge (the nodes on a moving frame)"
            elif self._switching is not None:
                where += " at this time, each boundary's kind read again where a schedule's amplitude changes"
            elif self._path == "before":
                later = self.work_layout()
                where += (f", and one on the material path of the wall that sat at the support edge at t = 0 "
                          f"once it is {self.PATH_BIRTH:g} beyond it (then {later['nodes']} nodes on "
                          f"{later['elements']} elements; the path now at x = {self.eq.x_m:.3f})")
            elif self._path == "on":
                where += " at this time (the last moving with the wall, the nodes beyond the edge on a moving frame)"
        return {"geometry": f"geometry: phi(s) at {n} {where}, written out at {self.state.points} uniform points",
                "stepper": f"stepper: spectral (method of lines on the arc-length frame, {INTEGRATORS[self.method]}, "
                           f"tolerance {self.tolerance:g})"
                           + ("" if not np.isfinite(self.max_step) else f", step at most {self.max_step:g}")}

    def error_grid(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, self.samples)

    def curvature_at(self, s: np.ndarray) -> np.ndarray:
        """kappa_s of the collocated solution at arc lengths s (spectral interpolation)."""
        return self.eq.ops.interpolate(self.curvature(), np.asarray(s, dtype=float) / self._s_n, EVEN)

    def curvature(self) -> np.ndarray:
        """kappa_s on the collocation points (1/length)."""
        q = self.eq.ops.d_odd @ self._phi if self._q is None else self._q
        return q / self._s_n


def followed_front(model, state, initial=None) -> Optional[float]:
    """x = s/s_N of the initial yield front that ``SpectralStepper`` follows as an element
    boundary of the jump kind (``fronts.JumpFrontShapeEquations``, the wall leaving the band), or None.

    That is where, at t = 0, the wall yields (sigma_e > sigma_y) from the pole to one front and
    rests beyond it to the zone's end, the front at least FRONT_MARGIN from both, the extensibility
    positive on the whole zone, the profiles fixed in time and not reading the shape, on an open
    meridian whose zone follows the tip with the extrapolated end condition (the caller's part).
    A yield band (two fronts, the end flowing) or a resting tip is not taken: no kind of front
    converges at a band's inner edge (section 14). ``initial``: the outline sampled finely (the
    state's own points otherwise). None too where the boundary's equations are not registered
    (``tipcli.core.fronts`` not imported; the scheme registry imports it)."""
    import copy

    from .elements import FRONT_MARGIN, FRONT_SAMPLES

    if not FRONT_EQUATIONS or model.yield_stress is None or state.closed or state.time != 0.0:
        return None
    probe = SpectralStepper(model, copy.deepcopy(state), FOLLOW_TIP, breaks=[], initial=initial)
    eq = probe.eq
    if not eq.time_constant or eq.shape_dependent or eq.end_inert:
        return None
    found = probe.yield_fronts()
    if len(found) != 1:
        return None
    x_f = found[0] / float(state.growth_length)
    if not FRONT_MARGIN < x_f < 1.0 - FRONT_MARGIN:
        return None
    x = np.linspace(0.0, 1.0, FRONT_SAMPLES)
    g, ext = probe._excess_at(x)
    near = np.abs(x - x_f) < 1e-6
    if not (np.all(ext > 0.0) and np.all(g[(x < x_f) & ~near] > 0.0) and np.all(g[(x > x_f) & ~near] < 0.0)):
        return None
    return float(x_f)
