"""Each figure check of tipcli.paper fed a wrong result fails (and the right one holds).

No runs: the checks take measured numbers or shapes, and these tests give them made ones (a
hemisphere's steady field, tips that start alike or stall, bursts at another pace, a sphere that
swells instead of growing a tip, ...). The checks of Figs. 5, 8, 10B, 10C, 10E and 11 are tested
the same way in tests/test_paper.py.
"""
import numpy as np
import pytest

from tipcli.core.geometry import three_point_curvature
from tipcli.paper import PaperError, fig6, fig7, fig8, fig9, fig10a, fig10d

# ----------------------------------------------------------------------------- Fig. 6


def _hemisphere_field(n=201, U=1.0, v_n_factor=1.0, v_s=0.0):
    """A hemispherical tip of radius 1 translating at U: V_n = U cos phi, V_s = 0 when steady."""
    s = np.linspace(0.0, np.pi / 2, n)
    return {"s": s, "r": np.sin(s), "z": np.cos(s), "phi": s, "v_n": v_n_factor * U * np.cos(s),
            "v_s": v_s * U * np.sin(s)}


STARTS = (np.pi / 2) * np.array([0.02, 0.05, 0.1, 0.3, 0.6])


def test_fig6_trajectories_hold_for_a_steady_tip_and_fail_short_straight_or_off_the_shank():
    p = _hemisphere_field()
    tracks = fig6.material_tracks(p, 1.0, STARTS)
    text, holds = fig6.trajectory_check(tracks, np.pi / 2, 1.0)
    assert holds, text
    assert fig6.path_turn(tracks[0]) > 80  # from along the axis to across it
    # points that stop short of the shank
    short = [tuple(a[: len(a) // 2] for a in tr) for tr in tracks]
    assert not fig6.trajectory_check(short, np.pi / 2, 1.0)[1]
    # ending beside the shank (its radius is another)
    assert not fig6.trajectory_check(tracks, np.pi / 2, 1.1)[1]
    # straight paths from the start to the end point of each
    straight = []
    for t, s, r, z in tracks:
        w = np.linspace(0.0, 1.0, len(t))
        straight.append((t, s, r[0] + w * (r[-1] - r[0]), z[0] + w * (z[-1] - z[0])))
    assert not fig6.trajectory_check(straight, np.pi / 2, 1.0)[1]


def test_fig6_steady_motion_fails_for_a_tip_still_changing_or_a_wall_sliding_along_itself():
    assert all(c[2] for c in fig6.steady_motion_checks(_hemisphere_field(), 1.0))
    changing = fig6.steady_motion_checks(_hemisphere_field(v_n_factor=0.9), 1.0)
    assert not changing[0][2] and changing[1][2]
    sliding = fig6.steady_motion_checks(_hemisphere_field(v_s=0.05), 1.0)
    assert sliding[0][2] and not sliding[1][2]


def test_fig6_retrace_fails_for_paths_displaced_or_at_another_pace():
    tracks = fig6.material_tracks(_hemisphere_field(), 1.0, STARTS)
    recorded = [(t + 3.0, r, z + 5.0) for t, _, r, z in tracks]  # later, higher: the same paths
    text, holds, deviation = fig6.retrace_check(recorded, tracks, np.pi / 2)
    assert holds and deviation < 1e-12, text
    displaced = [(t, r + 0.05, z) for t, r, z in recorded]
    assert not fig6.retrace_check(displaced, tracks, np.pi / 2)[1]
    slower = [(3.0 + 1.2 * (t - 3.0), r, z) for t, r, z in recorded]
    assert not fig6.retrace_check(slower, tracks, np.pi / 2)[1]


# ----------------------------------------------------------------------------- Fig. 7


def _tips(firsts=(0.16, 0.35, 0.52), finals=(3.4e-5, 4.1e-5, 3.9e-5), speeds=(1.0, 1.0, 1.0)):
    return [(f"tip {i}", np.geomspace(a, b, 50), v) for i, (a, b, v) in enumerate(zip(firsts, finals, speeds))]


def test_fig7_convergence_fails_for_tips_alike_stalled_barely_moving_or_at_another_speed():
    assert all(c[2] for c in fig7.convergence_checks(_tips(), 5e-4))
    alike = fig7.convergence_checks(_tips(firsts=(0.35, 0.35, 0.36)), 5e-4)
    assert [c[2] for c in alike] == [False, True, True, True]
    stalled = fig7.convergence_checks(_tips(finals=(3.4e-5, 2e-2, 3.9e-5)), 5e-4)  # tip 2 ends on another shape
    assert not stalled[1][2] and not stalled[2][2]
    barely = fig7.convergence_checks(_tips(firsts=(4e-4, 9e-4, 1.3e-3)), 5e-3)  # near the shape from the start
    assert [c[2] for c in barely] == [True, True, False, True]
    fast = fig7.convergence_checks(_tips(speeds=(1.0, 1.01, 1.0)), 5e-4)
    assert [c[2] for c in fast] == [True, True, True, False]


# ----------------------------------------------------------------------------- Fig. 9

# The dome measures of fig9-sweep.toml's members at 41 points (tipcli paper).
FIG9 = {(0.0, 0.0): (1.246, 1.306, 0.0, 0.167, 0.425), (0.25, 0.25): (1.205, 1.270, 0.0, 0.154, 0.417),
        (0.5, 0.5): (1.144, 1.213, 0.0, 0.134, 0.408), (0.0, 0.5): (1.319, 1.437, 0.0, 0.212, 0.394),
        (0.5, 0.0): (1.161, 1.156, 0.20, 0.119, 0.426)}


def _fig9(changes=None):
    names = ("aspect", "pole_curvature", "peak_x", "curvature_cv", "curvature_centroid")
    table = {k: dict(zip(names, v)) for k, v in FIG9.items()}
    for key, values in (changes or {}).items():
        table[key].update(values)
    return table


def test_fig9_checks_fail_where_nu_does_not_act_as_the_paper_says():
    assert [c[2] for c in fig9.flow_coupling_checks(_fig9())] == [True] * 4
    # a larger constant nu making the curvature less uniform
    uneven = _fig9({(0.0, 0.0): {"curvature_cv": 0.12}, (0.5, 0.5): {"curvature_cv": 0.17}})
    assert not fig9.flow_coupling_checks(uneven)[0][2]
    # a constant nu that changes the tip as much as grading it
    sensitive = _fig9({(0.5, 0.5): {"aspect": 0.9}})
    assert not fig9.flow_coupling_checks(sensitive)[1][2]
    # rising and falling exchanged: the pole sharpens where nu falls
    swapped = _fig9({(0.0, 0.5): dict(zip(("aspect", "pole_curvature", "peak_x", "curvature_cv", "curvature_centroid"),
                                          FIG9[(0.5, 0.0)])),
                     (0.5, 0.0): dict(zip(("aspect", "pole_curvature", "peak_x", "curvature_cv", "curvature_centroid"),
                                          FIG9[(0.0, 0.5)]))})
    assert [c[2] for c in fig9.flow_coupling_checks(swapped)[2:]] == [False, False]
    # a falling nu whose curvature peak stays at the pole
    assert not fig9.flow_coupling_checks(_fig9({(0.5, 0.0): {"peak_x": 0.0}}))[3][2]
    # nu without effect: every member the same tip
    same = {k: dict(_fig9()[(0.25, 0.25)]) for k in FIG9}
    assert not any(c[2] for c in fig9.flow_coupling_checks(same))
    with pytest.raises(PaperError, match="needs three constant"):
        fig9.flow_coupling_checks({k: v for k, v in _fig9().items() if k != (0.5, 0.0)})


# ----------------------------------------------------------------------------- Fig. 10A


def _sphere(radius=1.0, lift=0.0, n=181):
    a = np.linspace(0.0, np.pi, n)
    return radius * np.sin(a), lift + radius * np.cos(a)


def _pole_curvature(r, z):
    return float(three_point_curvature(r[:20], z[:20])[0])


def _grown_tip(tip_radius=0.5, length=3.0):
    """The sphere of radius 1 with a tip of radius ``tip_radius`` grown out of its top by ``length``."""
    a = np.linspace(0.0, np.pi / 2, 60)
    cap_r, cap_z = tip_radius * np.sin(a), 1.0 + length + tip_radius * np.cos(a)
    shank_z = np.linspace(cap_z[-1], np.sqrt(1.0 - tip_radius ** 2), 40)[1:]
    b = np.linspace(np.arcsin(tip_radius), np.pi, 120)[1:]
    r = np.concatenate((cap_r, np.full(len(shank_z), tip_radius), np.sin(b)))
    z = np.concatenate((cap_z, shank_z, np.cos(b)))
    return r, z


def _initiation(first, last):
    m = fig10a.initiation_measures(first, last, _pole_curvature(*first), _pole_curvature(*last))
    return m, [c[2] for c in fig10a.initiation_checks(m)]


def test_fig10a_checks_fail_for_a_sphere_that_swells_moves_or_stays():
    sphere = _sphere()
    m, holds = _initiation(sphere, _grown_tip())
    assert holds == [True, True] and m["advance"] == pytest.approx(3.5) and m["pole_ratio"] == pytest.approx(2, rel=1e-3)
    assert _initiation(sphere, _sphere(radius=2.5, lift=1.5))[1] == [False, False]  # swells (its pole rises 3)
    assert _initiation(sphere, _sphere(lift=2.0))[1] == [True, False]  # moves whole, no new tip
    assert _initiation(sphere, sphere)[1] == [False, False]  # stays
    assert _initiation(sphere, _grown_tip(tip_radius=0.9))[1] == [True, False]  # a tip as wide as the sphere


# ----------------------------------------------------------------------------- Fig. 10D


def _pulsing(period=0.5, amplitude=0.9, t_end=2.5, aspect=lambda t: 1.0):
    t = np.linspace(0.0, t_end, 400)
    speed = 1.0 + amplitude * np.sin(2 * np.pi * t / period)
    a = np.linspace(0.0, np.pi / 2, 40)
    shapes = [(tt, np.sin(a), aspect(tt) * np.cos(a) + tt) for tt in np.arange(0.0, t_end + 1e-9, 0.125)]
    return t, speed, shapes


def test_fig10d_checks_fail_for_steady_growth_one_burst_another_pace_or_a_changing_tip():
    m = fig10d.pulsation_measures(*_pulsing())
    assert [c[2] for c in fig10d.pulsation_checks(m, 0.5)] == [True, True]
    assert len(m["bursts"]) >= 4 and m["shape_change"] < 1e-12
    steady = fig10d.pulsation_measures(*_pulsing(amplitude=0.0))
    assert not fig10d.pulsation_checks(steady, 0.5)[0][2]
    t, _, shapes = _pulsing()
    one = 0.1 + 3.0 * np.exp(-((t - 1.8) / 0.1) ** 2)  # a single burst, 31-fold
    assert not fig10d.pulsation_checks(fig10d.pulsation_measures(t, one, shapes), 0.5)[0][2]
    slower = fig10d.pulsation_measures(*_pulsing(period=0.6))
    assert not fig10d.pulsation_checks(slower, 0.5)[0][2]
    cycling = fig10d.pulsation_measures(*_pulsing(aspect=lambda t: 1.0 + 0.2 * np.sin(2 * np.pi * t / 0.5)))
    assert [c[2] for c in fig10d.pulsation_checks(cycling, 0.5)] == [True, False]


# ----------------------------------------------------------------------------- Fig. 8 (the series)


def _fig8(aspects=(1.71, 1.37, 1.05, 1.04, 0.79), peaks=(0.0, 0.0, 0.4, 0.4, 0.57), stopped=(True,) * 5,
          speeds=(1.0,) * 5):
    return [{"aspect": a, "peak_x": x, "stopped": s, "tip_speed": v, "steady_tip_speed": 1.0}
            for a, x, s, v in zip(aspects, peaks, stopped, speeds)]


def test_fig8_series_checks_fail_for_an_unsteady_member_no_oblate_tip_or_a_peak_left_at_the_pole():
    assert [c[2] for c in fig8.extensibility_checks(_fig8())] == [True] * 3
    assert not fig8.extensibility_checks(_fig8(stopped=(True, True, False, True, True)))[0][2]
    assert not fig8.extensibility_checks(_fig8(speeds=(1.0, 1.0, 1.0, 1.02, 1.0)))[0][2]
    assert not fig8.extensibility_checks(_fig8(aspects=(1.71, 1.37, 1.2, 1.1, 1.0)))[1][2]  # never oblate
    assert not fig8.extensibility_checks(_fig8(peaks=(0.0,) * 5))[2][2]  # the curvature stays at the pole
