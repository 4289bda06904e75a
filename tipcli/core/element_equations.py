"""The shape equations of ``spectral.ShapeEquations`` on spectral elements (``core.elements``).

The unknowns are the slopes q = d phi/dx = s_N kappa_s at the free nodes (all but the patched
element boundaries, whose q follows by ``elements.patching``), then z_tip (and s_N). At every
free node q obeys d q/dt = d/dx (d phi/dt), the derivative of the element's interpolant of
d phi/dt = kappa_s W - dV_n/ds: at an upwind boundary the element the wall comes from (the sign
of u = V_s - W there), at the pole the first element's (phi is odd), at s_N the last element's,
or, where the wall flows at s_N, the extrapolated end condition of the global scheme
(``ShapeEquations._end_rate``: MODEL.md section 10).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from .chebyshev import EVEN, ODD
from .elements import UPWIND, PiecewiseChebyshev, element_sizes, patching
from .spectral import EXTRAPOLATED, ShapeEquations, valid_columns


class ElementShapeEquations(ShapeEquations):
    """``ShapeEquations`` on elements with boundaries at ``breaks`` (``elements.Break``), on
    ``points`` nodes in all, for an open zone with the extrapolated end condition."""

    def __init__(self, model, points: int, breaks: list, growth_length: Optional[float] = None):
        super().__init__(model, points, closed=False, end_condition=EXTRAPOLATED, growth_length=growth_length)
        self.breaks = list(breaks)
        bounds = [0.0] + [b.x for b in self.breaks] + [1.0]
        self.ops = PiecewiseChebyshev(bounds, element_sizes(self.n, bounds))
        self.n = self.ops.n
        self.x = self.ops.x
        self._end_gradient = self.ops.left[EVEN][-1]
        self.free, self.patch = patching(self.ops, [b.kind for b in self.breaks])
        self._upwind = [(i, b) for i, b in zip(self.ops.boundary_nodes, self.breaks) if b.kind == UPWIND]
        # d/dx of an odd function (d phi/dt -> d q/dt), each row from one element: the left one
        # by default (the pole's element at the pole, the last at s_N)
        self._rate_rows = np.array(self.ops.left[ODD])
        self._right_rows = self.ops.right[ODD]

    @property
    def slope_form(self) -> bool:
        return True

    @property
    def shape_unknowns(self) -> int:
        return len(self.free)

    def shape_vector(self, phi: np.ndarray, slope: Optional[np.ndarray] = None) -> np.ndarray:
        q = self.ops.d_odd @ np.asarray(phi, dtype=float) if slope is None else np.asarray(slope, dtype=float)
        return q[self.free].copy()

    def full_slopes(self, q_free: np.ndarray) -> np.ndarray:
        """q at every node from its values at the free nodes."""
        return self.patch @ q_free

    def unpack_slope(self, y: np.ndarray, material: bool, s_n_fixed: float):
        y2 = y if y.ndim == 2 else y[:, None]
        m = self.shape_unknowns
        q = self.patch @ y2[:m]
        phi = self.ops.int_even @ q
        z_tip = y2[m]
        s_n = y2[m + 1] if material else np.full(y2.shape[1], float(s_n_fixed))
        return phi, q, z_tip, s_n

    def rhs(self, t: float, y: np.ndarray, material: bool, s_n_fixed: float) -> np.ndarray:
        phi, q, z_tip, s_n = self.unpack_slope(y, material, s_n_fixed)
        flows = not self.end_inert
        kin = self.kinematics(phi, s_n, t, z_tip=z_tip, slope=q, end=False, continuation=flows)
        m = self.shape_unknowns
        s_dot = 0.0
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            dvn = (self.ops.d_even @ kin.v_n) / s_n
            w = kin.w
            if material:
                s_dot = -w[-1]
                w = w + self.x[:, None] * s_dot
            for i, _ in self._upwind:  # dV_n/ds from the side the wall comes from
                inward = (kin.v_s[i] - w[i]) < 0.0
                dvn[i] = np.where(inward, self.ops.right[EVEN][i] @ kin.v_n, self.ops.left[EVEN][i] @ kin.v_n) / s_n
            dphi = kin.kappa_s * w - dvn
            dphi[0] = 0.0
            qdot = self._rate_rows @ dphi
            for i, _ in self._upwind:
                inward = (kin.v_s[i] - w[i]) < 0.0
                qdot[i] = np.where(inward, self._right_rows[i] @ dphi, qdot[i])
            if flows:
                dw_end = -kin.kappa_s[-1] * kin.v_n[-1] + s_dot / s_n
                qdot[-1] = s_n * self._end_rate(kin, w[-1], dw_end)
            out = np.empty((len(y), phi.shape[1]))
            out[:m] = qdot[self.free]
        out[m] = kin.v_n[0]
        if material:
            out[m + 1] = s_dot
        ok = valid_columns(kin, self.closed)
        if not ok.all():
            out[:, ~ok] = np.nan
        return out if y.ndim == 2 else out[:, 0]
