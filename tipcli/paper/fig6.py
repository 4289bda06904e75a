"""Fig. 6: material points of the wall followed from near the pole to the shank of a steady tip.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .drawing import pyplot, run_units, save, write_table
from .fig7 import convergence_runs
from .record import Figure
from .runs import checked, Context, SCENARIOS

TITLE = "Material-point trajectories at steady state"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Material point trajectories during steady-state growth. [...] As the cell elongates, the "
         "material point will be displaced along a curved trajectory until it becomes part of the "
         "non-growing region of the cell.")
# measured at more than one resolution: the index says where its counts and shapes have converged
RESOLUTION_NOTE = ("The count and the turns have converged: 7 of 7 points reach the shank and the paths from "
                   "x <= 0.1 turn by 86, 80 and 71 deg at 21 and at 41 points (measured).")


def material_tracks(profile: dict, tip_speed: float, starts, dt: float = 0.005, t_max: float = 30.0) -> list:
    """Paths of material points of a steadily translating tip, in the frame of the base.

    In the tip's frame a material point at arc length s moves along the meridian at
    ds/dt = V_s(s) + U sin(phi(s)) (V_s, phi from ``profile``, U = ``tip_speed``), and in the
    base's frame its position is (r(s), z(s) + U t). Each track runs (RK4) from s0 in ``starts``
    until it leaves the growth zone; returns (t, s, r, z) arrays per track.
    """
    s_grid = np.asarray(profile["s"], dtype=float)
    r_g, z_g, phi_g, vs_g = (np.asarray(profile[k], dtype=float) for k in ("r", "z", "phi", "v_s"))
    s_end = s_grid[-1]

    def rate(s):
        return np.interp(s, s_grid, vs_g) + tip_speed * np.sin(np.interp(s, s_grid, phi_g))

    tracks = []
    for s0 in starts:
        t, s = 0.0, float(s0)
        ts, ss = [t], [s]
        while s < s_end and t < t_max:
            k1 = rate(s)
            k2 = rate(s + 0.5 * dt * k1)
            k3 = rate(s + 0.5 * dt * k2)
            k4 = rate(s + dt * k3)
            s += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
            t += dt
            ts.append(t)
            ss.append(min(s, s_end))
        ts, ss = np.array(ts), np.array(ss)
        tracks.append((ts, ss, np.interp(ss, s_grid, r_g), np.interp(ss, s_grid, z_g) + tip_speed * ts))
    return tracks


class MaterialPoints:
    """A run callback (``tipcli.running.loop.simulate(built, callbacks=...)``) that follows chosen wall
    points as the run moves them, in the frame of the base.

    Once ``start(monitor)`` is true, points are placed at x = s / s_N in ``start_x`` on the current
    meridian; at each later record they move with the wall's velocity V_s t + V_n n (the stepper's
    own evaluation), by Heun's rule between records, and stop where they leave the growth zone
    (the shank is at rest). ``tracks``: per point, arrays (t, r, z).
    """

    def __init__(self, start_x, start=lambda monitor: True):
        self.start_x = np.asarray(start_x, dtype=float)
        self.start = start
        self.built = None
        self.t = None
        self.x = self.v = None
        self.rows: list = []

    def on_start(self, built) -> None:
        self.built = built

    def _velocity(self, X, ev):
        """Wall velocity (v_r, v_z) at lab points X (n x 2), from the nearest point of the meridian."""
        g = ev.geom
        vr = ev.velocity.tangential * np.cos(g.phi) + ev.velocity.normal * np.sin(g.phi)
        vz = -ev.velocity.tangential * np.sin(g.phi) + ev.velocity.normal * np.cos(g.phi)
        ar, az = g.r[:-1], g.z[:-1]
        dr, dz = np.diff(g.r), np.diff(g.z)
        out = np.zeros_like(X)
        for i, (r, z) in enumerate(X):
            u = np.clip(((r - ar) * dr + (z - az) * dz) / (dr**2 + dz**2), 0.0, 1.0)
            j = int(np.argmin(np.hypot(ar + u * dr - r, az + u * dz - z)))
            if j == len(dr) - 1 and u[j] >= 1.0 and z < g.z[-1]:
                continue  # beyond the end of the growth zone: the shank does not move
            out[i] = (vr[j] + u[j] * (vr[j + 1] - vr[j]), vz[j] + u[j] * (vz[j + 1] - vz[j]))
        return out

    def on_record(self, monitor, row) -> None:
        if self.built is None:
            return
        if self.x is None and not self.start(monitor):
            return
        ev = self.built.stepper.evaluate()
        if self.x is None:
            g = ev.geom
            s = g.s / g.s[-1]
            self.x = np.column_stack((np.interp(self.start_x, s, g.r), np.interp(self.start_x, s, g.z)))
        else:
            dt = monitor.time - self.t
            predicted = self.x + dt * self.v
            self.x = self.x + 0.5 * dt * (self.v + self._velocity(predicted, ev))
        self.t = monitor.time
        self.v = self._velocity(self.x, ev)
        self.rows += [(monitor.time, i, r, z) for i, (r, z) in enumerate(self.x)]

    def on_end(self, result) -> None:
        pass

    @property
    def tracks(self) -> list:
        rows = np.array(self.rows, dtype=float).reshape(-1, 4)
        return [(rows[rows[:, 1] == i, 0], rows[rows[:, 1] == i, 2], rows[rows[:, 1] == i, 3])
                for i in range(len(self.start_x))]


TURN_MIN = 30.0  # degrees: the least turn of a path from the pole's region (x <= 0.1) that counts as curved


def path_turn(track) -> float:
    """How far (degrees) a path's direction in the base frame turns from its first step to its last
    whole one (the very last is cut short at s_N): a point near the pole first moves along the
    axis, then out toward the shank."""
    _, _, r, z = track
    first = math.atan2(z[1] - z[0], r[1] - r[0])
    last = math.atan2(z[-2] - z[-3], r[-2] - r[-3])
    return abs(math.degrees(math.remainder(first - last, 2.0 * math.pi)))


def trajectory_check(tracks: list, s_n: float, shank_r: float) -> tuple[str, bool]:
    """Fig. 6's trajectories: every tracked point (``tracks``: (t, s, r, z) per point, pole side
    first) reaches the end of the growth zone ``s_n`` at the shank's radius ``shank_r``, and those
    that start near the pole move along a curved path (its direction turns by TURN_MIN degrees or
    more). A point that stops short, ends off the shank or moves in a straight line fails."""
    reached = [bool(tr[1][-1] >= s_n * (1 - 1e-9)) for tr in tracks]
    end_r = [float(tr[2][-1]) for tr in tracks]
    near_pole = [path_turn(tr) for tr in tracks if tr[1][0] <= 0.1 * s_n]
    text = (f"{sum(reached)} of {len(tracks)} reach s_N; end radius {min(end_r):.4f}..{max(end_r):.4f} (shank "
            f"{shank_r:.4f}); the paths from x <= 0.1 turn by " + ", ".join(f"{a:.0f}" for a in near_pole) + " deg")
    holds = (all(reached) and max(abs(r - shank_r) for r in end_r) < 1e-6 + 1e-3 * shank_r
             and bool(near_pole) and min(near_pole) >= TURN_MIN)
    return text, holds


def steady_motion_checks(profile: dict, tip_speed: float) -> list:
    """Fig. 6's steady wall, (claim, measured text, holds, number) each, from a final profile
    (phi, v_s, v_n along the meridian) and the tip speed U: the wall moves as the outline
    translating at U (|V_n - U cos phi| under 1% of U), and normal to it (|V_s| under 2% of U). A
    tip still changing shape, or a wall sliding along itself, fails."""
    U = float(tip_speed)
    tangential = float(np.max(np.abs(profile["v_s"])) / U)
    translating = float(np.max(np.abs(np.asarray(profile["v_n"]) - U * np.cos(profile["phi"]))) / U)
    return [("the tip is steady: the wall moves as the outline translating at the tip speed "
             "(|V_n - U cos phi| < 1% U)", f"{translating:.2g} U", translating < 0.01, translating),
            ("the trajectories are normal to the outline (normal displacement, |V_s| < 2% U)",
             f"{tangential:.2g} U", tangential < 0.02, tangential)]


def retrace_check(recorded: list, tracks: list, s_n: float) -> tuple[str, bool, float]:
    """The points the run loop moved (``recorded``: (t, r, z) per point, from when they were
    placed) retrace the steady-field paths (``tracks``) to 1% of ``s_n``, compared at equal
    elapsed times, heights from each path's start; returns (text, holds, the largest distance
    over s_n). Paths displaced or moving at another pace fail."""
    deviation = 0.0
    for (t, r, z), (ts, _, rs, zs) in zip(recorded, tracks):
        elapsed = t - t[0]
        keep = elapsed <= ts[-1]
        d = np.hypot(r[keep] - np.interp(elapsed[keep], ts, rs),
                     (z[keep] - z[0]) - np.interp(elapsed[keep], ts, zs - zs[0]))
        deviation = max(deviation, float(d.max()) / s_n)
    return f"{deviation:.2g} s_N", bool(recorded) and deviation < 0.01, deviation


def figure_6(ctx: Context) -> Figure:
    """Material points of the wall followed from near the pole to the shank, on Fig. 7's tip 1
    once it is steady (its own final velocities V_s, V_n)."""
    fig = Figure("6", TITLE, QUOTE)
    res = convergence_runs(ctx)[0][2]
    p = res.profile
    U = float(res.tip_speed)
    s_n = float(p["s"][-1])
    starts = s_n * np.array([0.02, 0.05, 0.1, 0.2, 0.3, 0.45, 0.6])
    tracks = material_tracks(p, U, starts)
    units = {**run_units(res), "point": "1"}
    write_table(ctx.work / "fig6-tracks.csv", ("point", "t", "s", "r", "z"),
                [(i, t, s, r, z) for i, tr in enumerate(tracks) for t, s, r, z in zip(*tr)], units)
    fig.numbers["tracked points"] = len(tracks)
    fig.numbers["time from s = 0.02 s_N to the shank"] = float(tracks[0][0][-1])
    fig.check("every tracked point moves from the dome to the non-growing shank (reaches s_N, at r = shank radius) "
              f"along a curved path (the paths from near the pole turn by at least {TURN_MIN:g} deg)",
              *trajectory_check(tracks, s_n, float(p["r"][-1])))
    motion = steady_motion_checks(p, U)
    fig.numbers["max |V_s| / U"] = motion[1][3]
    fig.numbers["max |V_n - U cos(phi)| / U"] = motion[0][3]
    for claim, measured, holds, _ in motion:
        fig.check(claim, measured, holds)
    # The same points followed by the run loop itself (a run callback), from the time tip 1 is
    # within 1e-3 of the analytic shape, must retrace the steady-field paths.
    recorded = _recorded_tracks(ctx, starts / s_n)
    write_table(ctx.work / "fig6-recorded.csv", ("point", "t", "r", "z"),
                [(i, t, r, z) for i, tr in enumerate(recorded) for t, r, z in zip(*tr)], units)
    text, holds, deviation = retrace_check(recorded, tracks, s_n)
    fig.numbers["largest distance between the run-recorded and steady-field paths / s_N"] = deviation
    fig.check("the points the run loop itself moves retrace these paths (within 1% of s_N)", text, holds)
    _draw(ctx.work / "fig6.png", p, U, tracks, recorded)
    fig.files += ["fig6.png", "fig6-tracks.csv", "fig6-recorded.csv"]
    fig.notes.append(RESOLUTION_NOTE)
    fig.notes.append("fig6-tracks.csv: the points followed in the steady velocity field of the converged run "
                     "(Fig. 7, tip 1). fig6-recorded.csv: the same points moved by the run loop (a run callback, "
                     "tipcli.paper.fig6.MaterialPoints) from the time the tip is within 1e-3 of the analytic shape.")
    return fig


def _draw(path: Path, p: dict, U: float, tracks: list, recorded: list) -> None:
    """fig6.png: the steady-field paths (lines), the run-moved points (dots) and the outline at
    equal time steps (grey)."""
    plt = pyplot()
    f, ax = plt.subplots(figsize=(5, 7))
    t_last = max(float(tr[0][-1]) for tr in tracks)
    for tk in np.linspace(0.0, t_last, 6):
        ax.plot(p["r"], p["z"] + U * tk, color="0.6", lw=0.8)
        ax.plot(-p["r"], p["z"] + U * tk, color="0.6", lw=0.8)
    for tr, rec in zip(tracks, recorded):
        line, = ax.plot(tr[2], tr[3], "-", lw=1.4)
        ax.plot(tr[2][0], tr[3][0], "o", ms=3, color="k")
        ax.plot(rec[1][::4], rec[2][::4] - rec[2][0] + tr[3][0], ".", ms=3, color=line.get_color())
    ax.set_aspect("equal")
    ax.set_xlabel("r")
    ax.set_ylabel("z (frame of the base)")
    ax.set_title("material points at steady state\n(lines: steady field; dots: moved by the run;\n"
                 "grey: the outline at equal time steps)")
    save(f, path)


def _recorded_tracks(ctx: Context, start_x) -> list:
    """Fig. 7's tip 1 run on past its steady state with ``MaterialPoints`` following the wall."""
    from ..running.loop import simulate
    from ..scenario.build import build
    from ..usecases.run import result_of
    from ..usecases.scenarios import load

    over = ctx.settings.overrides({"cell.aspect": 1.5, "stop.t_end": 7.0, "stop.rules": [], "output.every": 0.05})
    built = build(load(SCENARIOS / "steady-convergence.toml", overrides=over))
    points = MaterialPoints(start_x, start=lambda m: m.error is not None and m.error < 1e-3)
    checked(result_of(built, simulate(built, callbacks=(points,))), "steady-convergence.toml (tracked)")
    return points.tracks

