"""The neck's outgoing kink (tests/stability/cases/neck.toml): does an element boundary that moves
with the wall from the support edge make the spectral elements converge spectrally there?

Pass 1 runs the neck on the edge's elements alone (one upwind boundary at the extensibility's
support edge x_e: ``material_path=False``, the scheme's default before it followed the path
itself) and, on a time grid, integrates the material path x_m(t) of
the wall point that sat at x_e at t = 0 (dx_m/dt = u(x_m, t) / s_N, u = V_s - W the meridional
velocity from the stepper's own kinematics, interpolated at x_m; classical Runge-Kutta on the
grid, its stages at the grid's half steps). It prints x_m(t_end) and its change with the nodes.

Pass 2 runs again on three elements: the support edge (fixed, upwind) and a second upwind
boundary on the tabulated x_m(t) (a cubic Hermite interpolant of the path and its velocity).
At t = 0 the two boundaries coincide, so pass 2 starts at a small time t_s from pass 1's state
at t_s (pass 1 at the same nodes unless ``--start-fine`` takes the finest pass-1 run): on the
pole side its slopes interpolated onto pass 2's nodes; beyond the edge from the
characteristics of the wall that does not grow there (``along_characteristics``), or with
``--interpolated-start`` pass 1's slopes interpolated there too (they carry its smeared kink).
The pole's element gets as many nodes as pass 1 gives it at the same total and the two others
share the rest (the rule swapped in while the stepper is built, from this script), or with
``--equal-share`` the scheme's rule (the same degree on each element).

For W = 0.6 and 0.4 (``wall.extensibility.width``) it prints, at each number of nodes, the rms
kappa_s error (``stepper.curvature_at`` on 2001 points of the zone) and the tip speed against
the finest run of the same pass and against the finest run of the other, with the CPU seconds
and the load average (the machine may be shared); the rms is also given on the pole side of
x_e, between x_e and x_m(t_end), and beyond x_m(t_end).

Usage: python benchmarks/bench_neck_material.py [--quick] [--widths 0.6 0.4]
       [--nodes 41 61 81 121] [--fine 241] [--tolerance 1e-9] [--t-start 0.02] [--start-fine]
       [--interpolated-start] [--equal-share]
"""
from __future__ import annotations

import argparse
import copy
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "tests" / "stability" / "cases" / "neck.toml"
SAMPLES = np.linspace(0.0, 1.0, 2001)


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def built_case(width: float):
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build, initial_outline

    sc = load_scenario(CASE, [f"wall.extensibility.width={width}", 'numerics.scheme="spectral"'])
    built = build(sc)
    return built, initial_outline(built.scenario, points=1001)


class MaterialPath:
    """The motion object of pass 2 (``elements.MovingBreaks``' interface): the support edge,
    fixed, and an upwind boundary on the material path x_m(t), from t_s on."""

    def __init__(self, edge, path, t_start: float):
        from tipcli.core.elements import UPWIND, Break

        self.path = path
        self.speed = path.derivative()
        self.t_start = float(t_start)
        self.breaks = [edge, Break(x=float(path(t_start)), kind=UPWIND, what="material path")]
        self.fixed = (0,)
        self.calls = 0

    def restart(self) -> None:
        pass

    def positions(self, t: float) -> np.ndarray:
        t = max(float(t), self.t_start)
        return np.array([self.breaks[0].x, float(self.path(t))])

    def at(self, t: float) -> tuple:
        t = max(float(t), self.t_start)
        return self.positions(t), np.array([0.0, float(self.speed(t))])


def material_stepper_class():
    from tipcli.core.spectral import SpectralStepper

    class MaterialStepper(SpectralStepper):
        """The spectral scheme on the boundaries of a given motion object."""

        def __init__(self, motion, *args, **kwargs):
            self._given_motion = motion
            super().__init__(*args, **kwargs)

        def _element_breaks(self, model, state, boundary, end_condition) -> list:
            return []

        def _changing_breaks(self, model, state, boundary, end_condition, horizon, moving_edges) -> tuple:
            return self._given_motion, None

    return MaterialStepper


def meridional_velocity(stepper, x: float) -> float:
    """u = V_s - W at x = s / s_N of the stepper's current state (its kinematics on its nodes,
    interpolated on its elements)."""
    from tipcli.core.chebyshev import ODD

    eq = stepper.eq
    phi, q = stepper._phi[:, None], stepper._q[:, None]
    s_n = np.full(1, stepper._s_n)
    kin = eq.kinematics(phi, s_n, stepper.state.time, z_tip=np.full(1, stepper._z_tip), slope=q, end=False,
                        continuation=not eq.end_inert)
    u = np.asarray(kin.v_s[:, 0] - kin.w[:, 0])
    return float(eq.ops.interpolate(u, np.array([x]), ODD)[0])


def advance(stepper, t: float) -> None:
    st = stepper.state
    while st.time < t * (1 - 1e-13):
        stepper.step(t)


def result(stepper, cpu: float, **extra) -> dict:
    st = stepper.state
    ev = stepper.evaluate()
    ops = stepper.eq.ops
    sizes = [len(ix) for ix in ops.nodes]
    return dict(extra, cpu=cpu, load=load(), sizes=sizes, s_n=float(st.growth_length),
                tip_speed=float(ev.velocity.normal[0]),
                kappa=np.asarray(stepper.curvature_at(SAMPLES * st.growth_length), dtype=float))


def pass_one(built, initial, nodes: int, tolerance: float, t_end: float, steps: int, t_start: float) -> dict:
    """Pass 1 at ``nodes`` nodes, with the material path of the support edge on ``steps`` steps."""
    from scipy.interpolate import CubicHermiteSpline

    from tipcli.core.elements import element_breaks
    from tipcli.core.spectral import SpectralStepper

    state = copy.deepcopy(built.state)
    s_n = float(state.growth_length)
    edge = element_breaks(built.model, s_n)[0][0]
    stepper = SpectralStepper(built.model, state, boundary=built.stepper.boundary, tolerance=tolerance,
                              points=nodes, initial=initial, horizon=t_end, material_path=False)
    h = t_end / steps
    times = np.linspace(0.0, t_end, steps + 1)
    xs, vs = [edge.x], []
    v_next = None
    start = None
    began = time.process_time()

    edge_node = stepper.eq.ops.boundary_nodes[0]
    history = {0.0: float(stepper._q[edge_node])}  # q = s_N kappa_s at the edge up to t_s
    initial_q = (stepper.eq.ops, stepper._q.copy())

    def v_at(t, x):
        advance(stepper, t)
        if t <= t_start + 1e-12:
            history[float(t)] = float(stepper._q[edge_node])
        return meridional_velocity(stepper, x) / stepper._s_n

    for k in range(steps):
        t0, x0 = times[k], xs[-1]
        k1 = v_at(t0, x0) if v_next is None else v_next
        vs.append(k1)
        k2 = v_at(t0 + 0.5 * h, x0 + 0.5 * h * k1)
        k3 = v_at(t0 + 0.5 * h, x0 + 0.5 * h * k2)
        k4 = v_at(t0 + h, x0 + h * k3)
        x1 = x0 + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
        xs.append(x1)
        v_next = v_at(t0 + h, x1)
        if start is None and abs(times[k + 1] - t_start) < 1e-12:
            start = dict(state=copy.deepcopy(stepper.state), ops=stepper.eq.ops, q=stepper._q.copy(),
                         z_tip=stepper._z_tip, s_n=stepper._s_n, history=dict(history), initial_q=initial_q)
    vs.append(v_next)
    cpu = time.process_time() - began
    path = CubicHermiteSpline(times, np.array(xs), np.array(vs))
    out = result(stepper, cpu, nodes=stepper.collocation, edge=edge, path=path, start=start)
    out["x_end"] = float(xs[-1])
    return out


def along_characteristics(q: np.ndarray, x: np.ndarray, start: dict, x_e: float, path) -> np.ndarray:
    """The slopes at t_s beyond the support edge from the characteristics of the wall that does not
    grow there (kappa_s is carried at the uniform velocity dx_m/dt): between x_e and x_m(t_s) the
    edge's own value when that wall left it (pass 1's edge node, a cubic spline in time), beyond
    x_m(t_s) the initial slopes moved out by x_m(t_s) - x_e; ``q`` (pass 1's, interpolated) is kept
    on the pole side."""
    from scipy.interpolate import CubicSpline
    from scipy.optimize import brentq

    from tipcli.core.chebyshev import EVEN

    t_s = float(start["state"].time)
    times = np.array(sorted(start["history"]))
    edge = CubicSpline(times, np.array([start["history"][t] for t in times]))
    moved = float(path(t_s)) - x_e
    out = q.copy()
    for j, xj in enumerate(x):
        d = xj - x_e
        if d <= 0.0:
            continue
        if d < moved:
            left = brentq(lambda t: float(path(t)) - x_e - (moved - d), 0.0, t_s, xtol=1e-15)
            out[j] = float(edge(left))
    ops0, q0 = start["initial_q"]
    beyond = x - x_e >= moved
    out[beyond] = ops0.interpolate(q0, x[beyond] - moved, EVEN)
    return out


def pass_two(built, initial, nodes: int, tolerance: float, t_end: float, first: dict, path,
             pole_rule: bool = False, characteristics: bool = False) -> dict:
    """Pass 2 at ``nodes`` nodes from ``first``'s state at t_s, the second boundary on ``path``;
    ``pole_rule``: the nodes shared as pass 1 shares them on the pole's element (else the scheme's
    rule, the same degree on each element)."""
    from tipcli.core.chebyshev import EVEN

    start = first["start"]
    motion = MaterialPath(first["edge"], path, start["state"].time)
    state = copy.deepcopy(start["state"])
    cls = material_stepper_class()
    from tipcli.core import spectral

    shared = spectral.element_sizes
    if pole_rule:  # the pole's element as large as pass 1's at these nodes, the rest shared by the two others
        def sizes(points: int, bounds: list) -> list:
            first = shared(points, [0.0, bounds[1], 1.0])[0]
            rest = points + 2 - first
            return [first, rest - rest // 2, rest // 2]

        spectral.element_sizes = sizes
    try:
        stepper = cls(motion, built.model, state, boundary=built.stepper.boundary, tolerance=tolerance,
                      points=nodes, initial=initial, horizon=t_end)
    finally:
        spectral.element_sizes = shared
    eq = stepper.eq
    q = start["ops"].interpolate(start["q"], eq.x, EVEN)  # pass 1's slopes on pass 2's nodes
    if characteristics:
        q = along_characteristics(q, eq.x, start, first["edge"].x, path)
    stepper._q = eq.full_slopes(eq.shape_vector(None, q), state.time)
    stepper._phi = eq.ops.int_even @ stepper._q
    stepper._z_tip, stepper._s_n = start["z_tip"], start["s_n"]
    stepper._sync_state()
    began = time.process_time()
    advance(stepper, t_end)
    return result(stepper, time.process_time() - began, nodes=stepper.collocation,
                  tail=stepper.resolution(), steps=stepper.solver_steps)


def rms(a: dict, b: dict) -> float:
    return float(np.sqrt(np.mean((a["kappa"] - b["kappa"]) ** 2)))


def table(name: str, runs: list, ref: dict, other: dict, x_e: float, x_m: float) -> None:
    print(f"  {name}: rms kappa_s and tip speed against its own finest run ({ref['nodes']} nodes) "
          f"and the other pass's ({other['nodes']})")
    parts = (SAMPLES < x_e, (SAMPLES >= x_e) & (SAMPLES <= x_m), SAMPLES > x_m)
    for r in runs:
        e = r["kappa"] - ref["kappa"]
        worst = float(SAMPLES[int(np.argmax(np.abs(e)))])
        where = " / ".join(f"{np.sqrt(np.mean(e[p] ** 2)):.1e}" for p in parts)
        print(f"    {r['nodes']:4d} nodes {str(r['sizes']):>14}  rms {rms(r, ref):.2e} (other {rms(r, other):.2e}; "
              f"pole side / between / beyond {where}; largest at x {worst:.3f})  "
              f"tip speed {r['tip_speed']:.8f} d {r['tip_speed'] - ref['tip_speed']:+.1e}  "
              f"cpu {r['cpu']:5.1f} s  load {r['load']}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="W = 0.6 only, 41 and 61 nodes against 81, t_end 0.3")
    ap.add_argument("--widths", type=float, nargs="+", default=[0.6, 0.4])
    ap.add_argument("--nodes", type=int, nargs="+", default=[41, 61, 81, 121])
    ap.add_argument("--fine", type=int, default=241)
    ap.add_argument("--tolerance", type=float, default=1e-9)
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--path-steps", type=int, default=200)
    ap.add_argument("--t-start", type=float, default=0.02)
    ap.add_argument("--start-fine", action="store_true", help="pass 2 starts from the finest pass-1 run")
    ap.add_argument("--interpolated-start", action="store_true",
                    help="pass 2 starts from pass 1's state interpolated (else from the characteristics)")
    ap.add_argument("--equal-share", action="store_true",
                    help="pass 2's nodes by the scheme's rule (else the pole's element gets as many as in pass 1)")
    args = ap.parse_args()
    if args.quick:
        args.widths, args.nodes, args.fine = [0.6], [41, 61], 81
        args.tolerance, args.t_end, args.path_steps, args.t_start = 1e-7, 0.3, 30, 0.02
    step = args.t_end / args.path_steps
    if abs(round(args.t_start / step) * step - args.t_start) > 1e-12:
        raise SystemExit("--t-start must be a multiple of t_end / --path-steps")
    print(f"neck.toml to t = {args.t_end}, tolerance {args.tolerance:g}, path on {args.path_steps} steps, "
          f"pass 2 from t_s = {args.t_start}; shared machine, load {load()}")
    for width in args.widths:
        built, initial = built_case(width)
        print(f"W = {width}")
        ones = [pass_one(built, initial, n, args.tolerance, args.t_end, args.path_steps, args.t_start)
                for n in args.nodes + [args.fine]]
        fine1 = ones[-1]
        print(f"  support edge x_e = {fine1['edge'].x:.10f}; material path x_m(t_end):")
        for r in ones:
            print(f"    {r['nodes']:4d} nodes  x_m = {r['x_end']:.10f}  d {r['x_end'] - fine1['x_end']:+.1e}")
        twos = []
        for n, first in zip(args.nodes + [args.fine], ones):
            seed = fine1 if args.start_fine else first
            twos.append(pass_two(built, initial, n, args.tolerance, args.t_end, seed, first["path"],
                                 not args.equal_share, not args.interpolated_start))
        fine2 = twos[-1]
        places = (fine1["edge"].x, fine1["x_end"])
        table("before (one upwind boundary at x_e)", ones[:-1], fine1, fine2, *places)
        table("after (and one on x_m(t))", twos[:-1], fine2, fine1, *places)
        print(f"  the finest runs apart: rms {rms(fine1, fine2):.2e}, tip speed "
              f"{fine2['tip_speed'] - fine1['tip_speed']:+.1e}; pass 2's coefficient tails "
              + " ".join(f"{r['tail']:.1e}" for r in twos))


if __name__ == "__main__":
    main()
