"""Where the traced outline's own bias comes from, on noise-free rendered frames: the tracer
follows a jump of the curvature (a hemisphere on a cylinder) to about a hundredth of a pixel,
but the blur of the image rounds a corner of the outline (the tangent turning at a point, as the
simulated cell's does where the growth zone meets the shank), and no tracing of the blurred
image can give the corner back."""
import numpy as np
import pytest

pytest.importorskip("skimage")

from tipcli.analysis import micrographs as mg  # noqa: E402

PX = 0.04     # length per pixel: a radius of 1 is 25 px
POSES = [(-90.0, (85.3, 125.6)), (35.0, (117.9, 62.4))]


def cap_and_shank(turn_degrees: float):
    """A hemisphere of radius 1 on a shank that leaves its equator turned inward by
    ``turn_degrees`` (0: a cylinder, the tangent continuous; else a corner there), pole first,
    with the equator's depth (length units) and the shank's inward slope."""
    th = np.linspace(0.0, 0.5 * np.pi, 400)
    down = np.linspace(0.0, 3.0, 300)[1:]
    slope = np.tan(np.radians(turn_degrees))
    return (np.concatenate((np.sin(th), 1.0 - slope * down)), np.concatenate((np.cos(th), -down))), slope


def bias_near_the_junction(turn_degrees: float) -> float:
    """The largest |mean bias| (px, over the poses) of the traced points within 2 px of arc
    length before the junction, where the rounding of a corner shows."""
    (r, z), slope = cap_and_shank(turn_degrees)
    found = []
    for angle, pole in POSES:
        img = mg.render_micrograph(r, z, pixel_size=PX, shape=(170, 170), pole=pole, angle=angle)
        o = mg.measure_frame(img, mg.Settings(pixel_size=PX))
        rr, zc = o.r * PX, o.z * PX + 1.0  # zc: height above the cap's centre
        # signed distance (+ outside) from the cap, or from the shank's straight line
        on_cap = zc > 0
        d_cap = np.hypot(rr, zc) - 1.0
        d_shank = (rr - (1.0 + slope * zc)) / np.hypot(1.0, slope)
        d = np.where(on_cap, d_cap, d_shank) / PX
        arc = np.arctan2(rr, zc) / PX  # px of arc along the cap
        before = on_cap & (arc > 0.5 * np.pi / PX - 2.0)
        assert before.any()
        found.append(d[before])
    return float(np.max(np.abs([np.mean(x) for x in found])))


def test_a_jump_of_the_curvature_is_traced_to_a_hundredth_of_a_pixel_but_a_corner_is_rounded():
    smooth = bias_near_the_junction(0.0)
    corner = bias_near_the_junction(10.0)  # the simulated example's outline turns by 14 to 16 degrees there
    assert smooth < 0.03, smooth
    assert corner > 0.05 and corner > 3 * smooth, (corner, smooth)
