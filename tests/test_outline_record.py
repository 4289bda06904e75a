"""The recorded outline lists each point of the meridian once, where the zone's end has just laid
the shank's first point too."""
from __future__ import annotations

import numpy as np

import tipcli
from tipcli.core.scheme import join_outline


def test_join_outline_drops_a_shank_start_that_is_the_zones_end_and_keeps_a_distinct_one():
    r, z = np.array([0.0, 0.5, 1.0]), np.array([1.0, 0.8, 0.0])
    same = join_outline(r, z, np.array([1.0 + 1e-12, 1.0]), np.array([0.0, -0.5]))
    assert same[0].tolist() == [0.0, 0.5, 1.0, 1.0] and same[1].tolist() == [1.0, 0.8, 0.0, -0.5]
    apart = join_outline(r, z, np.array([1.0, 1.0]), np.array([-0.01, -0.5]))
    assert len(apart[0]) == 5 and apart[1][3] == -0.01


def test_every_recorded_outline_of_a_moving_zone_end_has_no_repeated_point():
    # The fit's cell: a zone on a sphere whose end lays the shank as it moves, recorded often.
    res = tipcli.simulate("scenarios/fit/cell.toml")
    assert len(res.outlines) >= 5
    for t, r, z in res.outlines:
        steps = np.hypot(np.diff(r), np.diff(z))
        assert steps.min() > 1e-3 * np.median(steps), f"a repeated point at t = {t}"
