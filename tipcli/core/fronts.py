"""Yield fronts as moving element boundaries.

The spectral elements of ``spectral.ElementShapeEquations`` with inner boundaries on the yield
fronts of the state itself (where g = sigma_e - sigma_y = 0 on the collocated solution), their
places unknowns of the system. Importing this module registers their equations with
``spectral.SpectralStepper`` (the scheme registry does). The scheme uses one of them by itself:
a boundary of the jump kind on one front where the wall leaves a resting band that reaches the
zone's end (``spectral.followed_front``; docs/model.md section 14, "One yield front ahead of a
resting end"). The rest is an experiment, reachable only through a ``breaks`` list of the
``elements.FRONT`` kind given to ``SpectralStepper`` (``front_side``, ``front_switch``): ``auto``
runs the paper scheme on a yield band, because none of these kinds converges at the band's inner
edge (docs/model.md section 14, from "Boundaries on the fronts", gives what each does, measured).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from .chebyshev import EVEN, ODD
from .elements import (CARRIED, ENTERING, FRONT, FRONT_KINDS, JUMP, LEAVING, MIN_NODES, STICKING,
                       PiecewiseChebyshev, SplitChebyshev)
from .equilibrium import membrane_stresses
from .spectral import FRONT_EQUATIONS, ElementShapeEquations, valid_columns


class FrontShapeEquations(ElementShapeEquations):
    """``ElementShapeEquations`` whose boundaries (all of the ``FRONT`` kind) move with the yield
    fronts of the state itself: where g = sigma_e - sigma_y = 0 on the collocated solution.

    Their places x_b are unknowns of the system, after the slopes: y = (q at every node, x_b,
    z_tip). Each moves at dx_b/dt = -(dg/dt + g / ``FRONT_RELAX``) / (dg/dx), both from the band's
    side of the front (the side where g < 0: its element's interpolant, to which the front is an
    end), dg/dt from the state's own rates at the boundary node at its fixed place, the second term
    holding the front on g = 0 against the integration's error. The nodes keep their places in
    their elements (the ALE frame of moving boundaries, dq/dt = d/dx (d phi/dt) + (dx/dt) dq/dx).

    At a front kappa_s is continuous (one node) and its slope free to jump; the node's own
    equation is that of the side ``side`` names: "band" (the element where the wall does not
    flow), "flow" (the other), or "upwind" (where the wall comes from relative to the moving
    front, as at an upwind boundary)."""

    moving_fronts = "continuous"
    FRONT_RELAX = 1e-2   # the time over which a front's drift off g = 0 is undone
    FRONT_STEP = 1e-5    # one-sided differences of g along x into the band's element
    RATE_STEP = 1e-6     # the difference in time of g at the front along the state's rates

    def __init__(self, model, points: int, breaks: list, growth_length: float, side: str = "band"):
        if any(b.kind != FRONT for b in breaks) or not breaks:
            raise ValueError("front element boundaries only")
        if side not in ("band", "flow", "upwind"):
            raise ValueError(f"unknown side {side!r}")
        super().__init__(model, points, breaks, growth_length=growth_length)
        if not self.time_constant or self.shape_dependent or self.end_inert:
            raise ValueError("fronts as element boundaries need profiles that stay put and an end that flows")
        self.side = side
        self._base = self.ops
        self._fronts = len(self.breaks)
        self._front_nodes = list(self.ops.boundary_nodes)
        self._band_right = None  # per front: whether the band (g < 0) lies on its right
        self._cached = {}
        self._time = 0.0  # the time of the last right-hand side (the first state's is the start's)

    # -- the state vector: slopes at every node, then the fronts' places ---------------------
    @property
    def shape_unknowns(self) -> int:
        return self.ops.n + self._fronts

    def fronts(self) -> np.ndarray:
        return np.array(self.ops.bounds[1:-1])

    def shape_vector(self, phi: np.ndarray, slope: Optional[np.ndarray] = None) -> np.ndarray:
        q = self.ops.d_odd @ np.asarray(phi, dtype=float) if slope is None else np.asarray(slope, dtype=float)
        return np.concatenate((q, self.fronts()))

    def full_slopes(self, q_free: np.ndarray, t: float) -> np.ndarray:
        return np.asarray(q_free, dtype=float)[: self.ops.n]

    def place(self, xb) -> None:
        """Put the nodes where the fronts are at ``xb``."""
        xb = [float(v) for v in np.asarray(xb, dtype=float)]
        if self.ops.bounds[1:-1] == xb:
            return
        key = tuple(xb)
        ops = self._cached.get(key)
        if ops is None:
            if len(self._cached) > 16:
                self._cached.clear()
            ops = self._cached[key] = self._operators_at(xb)
            self.placements += 1
        self.ops = ops
        self.x = ops.x
        self._end_gradient = ops.left[EVEN][-1]
        self._rate_rows = ops.left[ODD]
        self._right_rows = ops.right[ODD]
        self._grid = ("colloc",) + tuple(ops.bounds)

    def _operators_at(self, xb: list):
        """The elements' operators with the fronts at ``xb``."""
        return self._base.moved([0.0, *xb, 1.0])

    def _node_velocities(self, velocity: np.ndarray) -> np.ndarray:
        """Each node's velocity at its fixed place in its element, the fronts moving at
        ``velocity`` (the ends at rest); kept as ``node_velocity``."""
        ops = self.ops
        ends = np.concatenate(([0.0], velocity, [0.0]))
        node_v = np.zeros(ops.n)
        for e, ix in enumerate(ops.nodes):
            a, b = ops.bounds[e], ops.bounds[e + 1]
            node_v[ix] = ends[e] + (ends[e + 1] - ends[e]) * (ops.x[ix] - a) / (b - a)
        self.node_velocity = node_v
        return node_v

    def layout(self, t: float) -> tuple:
        return self.ops, self.patch

    def unpack_slope(self, y: np.ndarray, material: bool, s_n_fixed: float, t: float):
        if material:
            raise ValueError("fronts as element boundaries follow the tip")
        y2 = y if y.ndim == 2 else y[:, None]
        n = self.ops.n
        self.place(y2[n:n + self._fronts, -1])
        q = y2[:n]
        phi = self.ops.int_even @ q
        return phi, q, y2[n + self._fronts], np.full(y2.shape[1], float(s_n_fixed))

    # -- the excess stress g on the band's side of a front -----------------------------------
    def _excess(self, kappa, phi, r, s, t: float, s_n: float, kt=None) -> np.ndarray:
        """g = sigma_e - sigma_y at arc lengths s of the shape (kappa_s, phi, r) there (kappa_theta
        sin(phi) / r unless given)."""
        kappa, phi, r = (np.asarray(v, dtype=float) for v in (kappa, phi, r))
        kt = np.sin(phi) / r if kt is None else np.asarray(kt, dtype=float)
        _, wp, ys = self.properties_at(np.asarray(s, dtype=float), t, s_n)
        sig_s, sig_t = membrane_stresses(kappa, kt, float(self.model.turgor(t)), self.model.thickness)
        return self.wall(wp).effective_stress(sig_s, sig_t) - ys

    def _band_sides(self, q, phi, s_n: float, t: float) -> list:
        """Whether the band (g < 0) lies on the right of each front, read once, at the start."""
        if self._band_right is None:
            out = []
            for xb in self.fronts():
                g = self.excess_near(q, phi, s_n, t, np.array([xb - 1e-3, xb + 1e-3]))
                out.append(bool(g[1] < g[0]))
            self._band_right = out
        return self._band_right

    def excess_near(self, q, phi, s_n: float, t: float, xq: np.ndarray) -> np.ndarray:
        """g at the places xq on the collocated solution's interpolant (each x in its element)."""
        ops = self.ops
        p_odd, p_even = ops.interpolation(xq, ODD), ops.interpolation(xq, EVEN)
        r = (p_odd @ (ops.int_even @ np.cos(phi))) * s_n
        return self._excess(p_even @ q / s_n, p_odd @ phi, r, xq * s_n, t, s_n)

    # -- the right-hand side, one state at a time (each has its own nodes) --------------------
    def rhs(self, t: float, y: np.ndarray, material: bool, s_n_fixed: float) -> np.ndarray:
        y2 = y if y.ndim == 2 else y[:, None]
        out = np.empty_like(y2, dtype=float)
        for j in range(y2.shape[1]):
            out[:, j] = self._column(t, y2[:, j], material, s_n_fixed)
        return out if y.ndim == 2 else out[:, 0]

    def _column(self, t: float, y: np.ndarray, material: bool, s_n_fixed: float) -> np.ndarray:
        self._time = t
        phi, q, z_tip, s_n = self.unpack_slope(y[:, None], material, s_n_fixed, t)
        ops = self.ops
        n, sn = ops.n, float(s_n[0])
        kin = self.kinematics(phi, s_n, t, z_tip=z_tip, slope=q, end=False, continuation=True)
        out = np.empty((len(y), 1))
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            dvn, w, s_dot = self._wall_rates(kin, s_n, material)
            band_right = self._band_sides(q[:, 0], phi[:, 0], sn, t)
            u = kin.v_s[:, 0] - w[:, 0]
            rows = []
            for i, right in zip(self._front_nodes, band_right):
                rows.append(right if self.side == "band" else (not right) if self.side == "flow" else None)
            # first the fixed-place rates: each front node's from its band side, for its velocity
            dvn_band = dvn.copy()
            for i, right in zip(self._front_nodes, band_right):
                dvn_band[i] = (ops.right[EVEN][i] if right else ops.left[EVEN][i]) @ kin.v_n / s_n
            dphi_band = kin.kappa_s * w - dvn_band
            dphi_band[0] = 0.0
            velocity = np.empty(self._fronts)
            xb = self.fronts()
            for k, (i, right) in enumerate(zip(self._front_nodes, band_right)):
                qdot_b = (self._right_rows[i] if right else self._rate_rows[i]) @ dphi_band[:, 0]
                rdot = -sn * (ops.int_even[i] @ (np.sin(phi[:, 0]) * dphi_band[:, 0]))
                r_i = sn * (ops.int_even[i] @ np.cos(phi[:, 0]))
                h = self.RATE_STEP
                pair = np.array([-h, h])
                g_pm = self._excess((q[i, 0] + pair * qdot_b) / sn, phi[i, 0] + pair * dphi_band[i, 0],
                                    r_i + pair * rdot, np.full(2, sn * xb[k]), t, sn)
                g_t = (g_pm[1] - g_pm[0]) / (2.0 * h)
                d = self.FRONT_STEP * (1.0 if right else -1.0)
                g3 = self.excess_near(q[:, 0], phi[:, 0], sn, t, xb[k] + d * np.arange(3.0))
                g_x = (-3.0 * g3[0] + 4.0 * g3[1] - g3[2]) / (2.0 * d)
                velocity[k] = -(g_t + g3[0] / self.FRONT_RELAX) / g_x
            node_v = self._node_velocities(velocity)
            # the fronts' own equations: the side chosen, or the side the wall comes from
            for k, (i, right) in enumerate(zip(self._front_nodes, band_right)):
                use_right = rows[k] if rows[k] is not None else bool(u[i] - sn * velocity[k] < 0.0)
                rows[k] = use_right
                dvn[i] = (ops.right[EVEN][i] if use_right else ops.left[EVEN][i]) @ kin.v_n / s_n
            dphi = kin.kappa_s * w - dvn
            dphi[0] = 0.0
            qdot = self._rate_rows @ dphi
            slope = ops.left[EVEN] @ q
            for k, i in enumerate(self._front_nodes):
                if rows[k]:
                    qdot[i] = self._right_rows[i] @ dphi
                    slope[i] = ops.right[EVEN][i] @ q
            qdot += node_v[:, None] * slope
            dw_end = -kin.kappa_s[-1] * kin.v_n[-1] + s_dot / s_n
            qdot[-1] = s_n * self._end_rate(kin, w[-1], dw_end)
            out[:n] = qdot
            out[n:n + self._fronts, 0] = velocity
            m = self.shape_unknowns
            out[m] = kin.v_n[0]
        ok = valid_columns(kin, False)
        if not np.logical_and.reduce(ok):
            out[:] = np.nan
        return out[:, 0]


class JumpFrontShapeEquations(FrontShapeEquations):
    """The fronts as boundaries of the jump kind (a front of Stefan's kind, docs/model.md section
    14): two nodes at each front (``elements.SplitChebyshev`` on moving elements), the band's node
    with its own element's equation, the flowing side's set by g = 0 there (no equation of its
    own: Newton on its slope, phi and r continuous), and each front moving by the jump condition
    of a continuous phi, dx_b/dt [q] = -[d phi/dt] ([.] the flowing side's value less the band's;
    ``JUMP_FLOOR`` keeps it finite where the jump is still nought). That is a front where the
    wall LEAVES the band (``LEAVING``). A front where flowing wall ENTERS the band (``ENTERING``)
    keeps kappa_s continuous: both its nodes take the slope where g = 0, and it moves so that
    the flux is continuous too, g' = 0 on the flowing side (its rate -(d g'/dt + g'/tau) / g'', all
    from the flowing element's derivative rows). ``kinds`` names each front's kind; ``relative``
    holds, after each evaluation, the wall's speed relative to each front (u - s_N dx_b/dt) and
    ``leaves`` whether the wall then leaves the band there (``set_kinds`` changes them). A
    ``STICKING`` front is a leaving one that moves with the wall (its jump carried with the
    material)."""

    moving_fronts = "jump"
    JUMP_FLOOR = 1e-6    # |[q]| below which a front's speed is held finite: [q] / ([q]^2 + floor^2)
    NEWTON = 8           # iterations for the flowing side's slope at each front
    CURVE_FLOOR = 1e-8   # |g''| below which an entering front's speed is held finite

    def __init__(self, model, points: int, breaks: list, growth_length: float, band_right: Optional[list] = None,
                 kinds: Optional[list] = None):
        from .elements import Break

        if any(b.kind != FRONT for b in breaks) or not breaks:
            raise ValueError("front element boundaries only")
        jumps = [Break(x=b.x, kind=JUMP, what=b.what) for b in breaks]
        ElementShapeEquations.__init__(self, model, points, jumps, growth_length=growth_length)
        self.breaks = list(breaks)
        if not self.time_constant or self.shape_dependent or self.end_inert:
            raise ValueError("fronts as element boundaries need profiles that stay put and an end that flows")
        self.side = "jump"
        self._base = self.ops.base
        self._fronts = len(self.breaks)
        self._cached = {}
        self._s_n0 = float(growth_length)
        self._band_right = None
        self._time = 0.0  # the time of the last right-hand side (the first state's is the start's)
        self.kinds = [LEAVING] * self._fronts if kinds is None else list(kinds)
        if any(k not in FRONT_KINDS for k in self.kinds) or len(self.kinds) != self._fronts:
            raise ValueError(f"one kind of {', '.join(FRONT_KINDS)} for each front")
        self.relative = np.zeros(self._fronts)
        self.leaves = [True] * self._fronts
        # entering fronts whose d g'/dt takes the fronts' nodes where g = 0 (as the state does), not
        # along their own rate rows: those a detachment made
        self.slaved = set()
        if band_right is not None:
            self._sides(band_right)

    def _sides(self, band_right: list) -> None:
        """Which node of each front is the band's and which the flowing side's."""
        self._band_right = list(band_right)
        bn = self.ops.boundary_nodes
        self._flow_nodes = [i if right else i + 1 for i, right in zip(bn, self._band_right)]
        self._band_nodes = [i + 1 if right else i for i, right in zip(bn, self._band_right)]
        self._front_nodes = self._band_nodes
        keep = np.ones(self.ops.n, dtype=bool)
        for f, b, kind in zip(self._flow_nodes, self._band_nodes, self.kinds):
            if kind != CARRIED:  # a carried jump's two nodes are both the band's, each on its own equation
                keep[f] = False
            if kind == ENTERING:  # the band's node takes the flowing side's slope
                keep[b] = False
        self._free = np.flatnonzero(keep)

    def set_kinds(self, kinds: list) -> None:
        """Change the fronts' kinds (the free unknowns change with them: restart the integrator)."""
        if any(k not in FRONT_KINDS for k in kinds) or len(kinds) != self._fronts:
            raise ValueError(f"one kind of {', '.join(FRONT_KINDS)} for each front")
        self.kinds = list(kinds)
        if self._band_right is not None:
            self._sides(self._band_right)

    @property
    def shape_unknowns(self) -> int:
        return len(self._free) + self._fronts

    def shape_vector(self, phi: np.ndarray, slope: Optional[np.ndarray] = None) -> np.ndarray:
        q = self.ops.d_odd @ np.asarray(phi, dtype=float) if slope is None else np.asarray(slope, dtype=float)
        if self._band_right is None:  # read from the first state: the band is where g < 0
            right = []
            for k, xb in enumerate(self.fronts()):
                g = self.excess_near(q, np.asarray(phi, dtype=float), self._s_n0, self._time,
                                     np.array([xb - 1e-3, xb + 1e-3]))
                right.append(bool(g[1] < g[0]))
            self._sides(right)
        return np.concatenate((q[self._free], self.fronts()))

    def full_slopes(self, q_free: np.ndarray, t: float) -> np.ndarray:
        q = np.zeros(self.ops.n)
        q[self._free] = np.asarray(q_free, dtype=float)[: len(self._free)]
        return self._complete(q, self._s_n0, t)

    def _operators_at(self, xb: list):
        """Two nodes at each front: the moved elements split there."""
        return SplitChebyshev(self._base.moved([0.0, *xb, 1.0]), [True] * self._fronts)

    def _complete(self, q: np.ndarray, s_n: float, t: float) -> np.ndarray:
        """q with each flowing side's node set where g = 0 (Newton, its derivative by a difference)."""
        ops = self.ops
        q = np.array(q, dtype=float)
        xb = self.fronts()

        def g_at(k):
            i = self._flow_nodes[k]
            phi = ops.int_even @ q
            r = s_n * (ops.int_even[i] @ np.cos(phi))
            return float(self._excess(q[i] / s_n, phi[i], r, s_n * xb[k], t, s_n))

        for k, i in enumerate(self._flow_nodes):
            if self.kinds[k] == CARRIED:
                continue
            b = self._band_nodes[k]
            entering = self.kinds[k] == ENTERING
            if not np.isfinite(q[i]) or q[i] == 0.0:  # start from the nearest free node
                q[i] = q[b] if not entering else q[i - 1] if self._band_right[k] else q[i + 1]
            for _ in range(self.NEWTON):
                if entering:
                    q[b] = q[i]
                g0 = g_at(k)
                h = 1e-7 * max(abs(q[i]), 1.0)
                q[i] += h
                if entering:
                    q[b] = q[i]
                dg = (g_at(k) - g0) / h
                q[i] -= h
                if not np.isfinite(dg) or dg == 0.0:
                    break
                q[i] -= g0 / dg
            if entering:
                q[b] = q[i]
        return q

    def excess_nodes(self, q: np.ndarray, phi: np.ndarray, s_n: float, t: float) -> np.ndarray:
        """g = sigma_e - sigma_y at every node (each node with its own element's slope)."""
        r = s_n * (self.ops.int_even @ np.cos(phi))
        kappa = q / s_n
        with np.errstate(invalid="ignore", divide="ignore"):
            kt = np.sin(phi) / r
        kt[0] = kappa[0]  # at the pole the hoop curvature is the meridional one
        return self._excess(kappa, phi, r, self.x * s_n, t, s_n, kt=kt)

    def flux_terms(self, k: int, q: np.ndarray, phi: np.ndarray, s_n: float, t: float) -> tuple:
        """(g', g'') on the flowing side of front k, in x, from that element's derivative rows."""
        g = self.excess_nodes(q, phi, s_n, t)
        f = self._flow_nodes[k]
        own = self.ops.nodes[k if self._band_right[k] else k + 1]  # boundary k ends element k, starts k + 1
        gx = self.ops.left[EVEN] @ np.where(np.isin(np.arange(self.ops.n), own), g, 0.0)
        return float(gx[f]), float(self.ops.left[ODD][f] @ np.where(np.isin(np.arange(self.ops.n), own), gx, 0.0))

    def _entering_speed(self, k: int, q, phi, dphi, s_n: float, t: float) -> float:
        """dx_b/dt of an entering front k: holds g' = 0 on its flowing side (d g'/dt at the front's
        fixed place along the state's own rates, a central difference in time, and g' relaxed over
        ``FRONT_RELAX``)."""
        ops = self.ops
        qdot = self._rate_rows @ dphi
        h = self.RATE_STEP
        q_up, q_down = q + h * qdot, q - h * qdot
        if k in self.slaved:  # the fronts' nodes as the state has them: where g = 0, not by their rate rows
            q_up, q_down = self._complete(q_up, s_n, t + h), self._complete(q_down, s_n, t - h)
        up = self.flux_terms(k, q_up, ops.int_even @ q_up, s_n, t + h)[0]
        down = self.flux_terms(k, q_down, ops.int_even @ q_down, s_n, t - h)[0]
        gx, gxx = self.flux_terms(k, q, phi, s_n, t)
        gxx = gxx if abs(gxx) > self.CURVE_FLOOR else np.copysign(self.CURVE_FLOOR, gxx)
        return -((up - down) / (2.0 * h) + gx / self.FRONT_RELAX) / gxx

    def dip(self, k: int, q: np.ndarray, phi: np.ndarray, s_n: float, t: float) -> float:
        """How far (in x) g dips below zero on the flowing side of jump front k, next to it: with
        g = 0 at the front, g' and g'' there from ``flux_terms``, the width 2 |g'| / g'' of the
        parabola's negative part where g' has the sign that takes g below zero into the flowing
        side (0 where it has the other; ``DETACH_GAP`` where g'' does not bring g back up)."""
        gx, gxx = self.flux_terms(k, q, phi, s_n, t)
        inwards = gx if self._band_right[k] else -gx  # the slope of g going into the flowing side, negated
        if not inwards > 0.0:
            return 0.0
        return 2.0 * inwards / gxx if gxx > 0.0 else self.DETACH_GAP

    DETACH_GAP = 1e-3  # the width (in x) of the flowing side's dip at which a front detaches

    def detach(self, k: int, q: np.ndarray, gap: float) -> np.ndarray:
        """Front k (leaving or sticking) splits in two: its jump of kappa_s stays with the
        material (``CARRIED``, moving with the wall), and an ``ENTERING`` front starts ``gap`` (in
        x) into the flowing side, a new element of the band between them (``MIN_NODES`` nodes).
        Returns the slopes on the new nodes: each element's interpolant of the old ones (at the
        carried jump each side its own node; the entering front's two nodes are set where g = 0
        by ``_complete``). The new entering front's speed is ``slaved``. The integrator must
        restart."""
        old, xb = self.ops, self.fronts().tolist()
        right = self._band_right[k]
        flowing = k if right else k + 1  # the element the new one is cut from
        sizes = list(old.sizes)
        new_size = MIN_NODES  # a short element: more nodes would only amplify round-off in its derivative rows
        at = k if right else k + 1  # the entering front's index among the new boundaries
        x_e = xb[k] - gap if right else xb[k] + gap
        far = old.bounds[flowing] if right else old.bounds[flowing + 1]  # the flowing element's other end
        if not gap > 0.0 or abs(x_e - far) < 0.5 * abs(xb[k] - far):
            raise ValueError(f"front {k} cannot detach: its flowing element is too short")
        from .elements import Break

        pair = [ENTERING, CARRIED] if right else [CARRIED, ENTERING]
        marks = [Break(x=x_e, kind=FRONT, what="yield front"), Break(x=xb[k], kind=FRONT, what="material jump")]
        marks = marks if right else marks[::-1]
        self.kinds = self.kinds[:k] + pair + self.kinds[k + 1:]
        self.breaks = self.breaks[:k] + marks + self.breaks[k + 1:]
        sides = self._band_right[:k] + [right, right] + self._band_right[k + 1:]
        xb = xb[:at] + [x_e] + xb[at:]
        sizes.insert(k + 1, new_size)
        self._base = PiecewiseChebyshev([0.0, *xb, 1.0], sizes)
        self._cached = {}
        self._fronts += 1
        self.relative = np.insert(self.relative, at, 0.0)
        self.slaved = {j + (1 if j >= at else 0) for j in self.slaved} | {at}
        self.leaves.insert(at, False)  # read again at the next evaluation
        self.place(xb)
        self.n = self.ops.n
        self._sides(sides)
        new = self.ops
        q_new = np.empty(new.n)
        for e, own in enumerate(new.nodes):
            a, b = new.bounds[e], new.bounds[e + 1]
            e_old = int(old.element_of(np.array([0.5 * (a + b)]))[0])
            ends = old.nodes[e_old][[0, -1]]
            ea, eb = old.bounds[e_old], old.bounds[e_old + 1]
            for j in own:
                if new.x[j] == ea or new.x[j] == eb:  # an old boundary: that side's own node
                    q_new[j] = q[ends[0] if new.x[j] == ea else ends[1]]
                else:
                    q_new[j] = old.interpolation(np.array([new.x[j]]), EVEN)[0] @ q
        return q_new

    def unpack_slope(self, y: np.ndarray, material: bool, s_n_fixed: float, t: float):
        if material:
            raise ValueError("fronts as element boundaries follow the tip")
        y2 = y if y.ndim == 2 else y[:, None]
        m = len(self._free)
        self.place(y2[m:m + self._fronts, -1])
        q = np.empty((self.ops.n, y2.shape[1]))
        for j in range(y2.shape[1]):
            col = np.zeros(self.ops.n)
            col[self._free] = y2[:m, j]
            q[:, j] = self._complete(col, float(s_n_fixed), t)
        phi = self.ops.int_even @ q
        return phi, q, y2[m + self._fronts], np.full(y2.shape[1], float(s_n_fixed))

    def _column(self, t: float, y: np.ndarray, material: bool, s_n_fixed: float) -> np.ndarray:
        self._time = t
        phi, q, z_tip, s_n = self.unpack_slope(y[:, None], material, s_n_fixed, t)
        ops = self.ops
        kin = self.kinematics(phi, s_n, t, z_tip=z_tip, slope=q, end=False, continuation=True)
        out = np.empty((len(y), 1))
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            dvn, w, s_dot = self._wall_rates(kin, s_n, material)
            dphi = kin.kappa_s * w - dvn
            dphi[0] = 0.0
            velocity = np.empty(self._fronts)
            u = kin.v_s[:, 0] - w[:, 0]
            for k, (f, b) in enumerate(zip(self._flow_nodes, self._band_nodes)):
                if self.kinds[k] == CARRIED:  # the material's own jump, with the wall
                    velocity[k] = u[b] / float(s_n[0])
                    continue
                if self.kinds[k] == ENTERING:
                    velocity[k] = self._entering_speed(k, q[:, 0], phi[:, 0], dphi[:, 0], float(s_n[0]), t)
                    continue
                jump = q[f, 0] - q[b, 0]
                velocity[k] = -(dphi[f, 0] - dphi[b, 0]) * jump / (jump * jump + self.JUMP_FLOOR ** 2)
            self.jump_leaves = list(self.leaves)  # where the jump condition would let the wall leave
            for k, (f, b, right) in enumerate(zip(self._flow_nodes, self._band_nodes, self._band_right)):
                if self.kinds[k] == STICKING:  # with the wall at the band's node
                    jump = q[f, 0] - q[b, 0]
                    v_jump = -(dphi[f, 0] - dphi[b, 0]) * jump / (jump * jump + self.JUMP_FLOOR ** 2)
                    rel = u[b] - float(s_n[0]) * v_jump
                    self.jump_leaves[k] = bool(rel < 0.0) if right else bool(rel > 0.0)
                    velocity[k] = u[b] / float(s_n[0])
            for k, (b, right) in enumerate(zip(self._band_nodes, self._band_right)):
                self.relative[k] = u[b] - float(s_n[0]) * velocity[k]
                self.leaves[k] = bool(self.relative[k] < 0.0) if right else bool(self.relative[k] > 0.0)
            node_v = self._node_velocities(velocity)
            qdot = self._rate_rows @ dphi + node_v[:, None] * (ops.left[EVEN] @ q)
            dw_end = -kin.kappa_s[-1] * kin.v_n[-1] + s_dot / s_n
            qdot[-1] = s_n * self._end_rate(kin, w[-1], dw_end)
            m = len(self._free)
            out[:m] = qdot[self._free]
            out[m:m + self._fronts, 0] = velocity
            out[m + self._fronts] = kin.v_n[0]
        ok = valid_columns(kin, False)
        if not np.logical_and.reduce(ok):
            out[:] = np.nan
        return out[:, 0]


FRONT_EQUATIONS["continuous"] = FrontShapeEquations
FRONT_EQUATIONS["jump"] = JumpFrontShapeEquations
