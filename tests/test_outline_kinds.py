"""tipcli outline on the kinds of images labs take: filled cells (brighter or darker than the
background, with shot noise, a bright apex, dark vacuoles, speckle, uneven light), bright-field
walls with a halo, the kind found automatically; contours traced elsewhere (--contour); times
that need a unit; and the refusals of bad input (#32: --spacing, damaged TIFFs, noise, huge
pixel sizes)."""
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("skimage")
tifffile = pytest.importorskip("tifffile")

from tipcli import fitting  # noqa: E402
from tipcli.analysis import contours as ct  # noqa: E402
from tipcli.analysis import micrographs as mg  # noqa: E402
from tipcli.cli import app  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from test_outline_images import capped_cylinder, distance_to_capped_cylinder, save_png, to_uint16  # noqa: E402

runner = CliRunner()
PX = 0.05  # a radius of 1 is 20 px
ROOT = Path(__file__).resolve().parents[1]


def outline_cli(*args):
    return runner.invoke(app, ["outline", *map(str, args)])


def elliptic_tip(radius=1.0, aspect=1.5, length=20.0):
    """r(z) of a half-ellipse (semi-axes radius, aspect x radius) on a cylinder, pole first (z = 0
    at the pole), and the true half-width at a depth below the pole."""
    t = np.linspace(0.0, 0.5 * np.pi, 300)
    shank = np.linspace(0.0, length, 300)[1:]
    r = np.concatenate((radius * np.sin(t), np.full(len(shank), radius)))
    depth = np.concatenate((aspect * radius * (1 - np.cos(t)), aspect * radius + shank))
    return r, -depth, (lambda d: np.interp(d, depth, r))


def half_width_at(obs_r, obs_z, depth):
    return float(np.interp(depth, -obs_z, obs_r))


def fluorescent_tube(seed, photons=30.0, px=0.04):
    """A frame like a cytoplasmic-fluorescence pollen tube: 366 x 100 px, the tip (radius 25 px)
    wholly in view on the left, the shank leaving on the right; a clear zone at the apex 60%
    brighter, three dark vacuoles down the shank, speckle, a light falling off by 30% across the
    image, and shot noise of ``photons`` counts in the cytoplasm (3 in the background)."""
    r, z, width = elliptic_tip()
    img = mg.render_cell(r, z, pixel_size=px, shape=(100, 366), pole=(40.0, 50.3), angle=180.0, blur=1.5,
                         cell=1.0, background=0.1, apex=0.6, vacuoles=3, speckle=0.3, illumination=0.3,
                         photons=photons, rng=np.random.default_rng(seed))
    return img, width


# ----------------------------------------------------------------------------- filled cells


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_speckled_fluorescent_tube_leaving_the_image_is_traced_with_no_option_but_the_pixel_size(tmp_path, seed):
    img, width = fluorescent_tube(seed)
    png = tmp_path / "tube.png"
    from skimage import io

    io.imsave(png, np.clip(img, 0, 255).astype(np.uint8), check_contrast=False)  # 8-bit counts, as a camera saves
    res = outline_cli(png, "--pixel-size", "0.04um", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert "contrast: bright-cell from tube.png (frame 1): its brighter part is" in res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv")
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    f = summary["frames"][0]
    assert f["contrast"] == "bright-cell" and "px across" in f["contrast_reason"]
    radius = 1.0  # um: 25 px
    assert np.hypot(f["pole_x"] - 40.0, f["pole_y"] - 50.3) * 0.04 < 0.05 * radius  # the pole within 5%
    assert abs(f["axis_angle"] - 180.0) < 2.0 or abs(f["axis_angle"] + 180.0) < 2.0
    for k in (1, 2, 3):  # the half-widths one, two and three radii behind the pole
        assert half_width_at(obs.r, obs.z, k * radius) == pytest.approx(width(k * radius), rel=0.05), k
    assert -obs.z.min() > 4.0  # the shank traced over more than four radii


CELLS = {
    # kind: (render keywords, contrast found, rms and largest distance to the truth in px)
    "clean": (dict(), "bright-cell", 0.05, 0.1),
    "dark": (dict(cell=0.1, background=1.0), "dark-cell", 0.05, 0.1),
    "shot-noise": (dict(photons=20.0), "bright-cell", 0.5, 1.2),
    "lab": (dict(photons=20.0, apex=0.6, vacuoles=2, speckle=0.3, illumination=0.5), "bright-cell", 0.8, 2.5),
}


@pytest.mark.parametrize("case", sorted(CELLS))
@pytest.mark.parametrize("angle, pole", [(-90.0, (60.3, 85.6)), (35.0, (80.2, 45.7)), (160.0, (30.6, 50.1))])
def test_a_filled_cell_is_found_and_traced_to_a_fraction_of_a_pixel(case, angle, pole):
    kw, kind, rms, worst = CELLS[case]
    r, z = capped_cylinder()
    img = mg.render_cell(r, z, pixel_size=PX, shape=(110, 120), pole=pole, angle=angle, blur=1.5,
                         rng=np.random.default_rng(1), **kw)
    o = mg.measure_frame(img, mg.Settings(pixel_size=PX))
    assert o.contrast == kind
    d = distance_to_capped_cylinder(o.r * PX, o.z * PX) / PX
    assert np.sqrt(np.mean(d ** 2)) < rms and np.max(np.abs(d)) < worst, (np.sqrt(np.mean(d ** 2)), np.abs(d).max())
    assert -o.z[-1] * PX > 1.5  # the tip and half a radius of shank at least
    a = np.radians(angle)
    assert o.direction @ np.array([np.cos(a), -np.sin(a)]) > np.cos(np.radians(1.0))


def test_a_wall_line_given_as_a_filled_cell_is_refused_with_the_option_that_reads_it():
    r, z = capped_cylinder()
    img = mg.render_micrograph(r, z, pixel_size=PX, shape=(110, 120), pole=(60.3, 85.6), angle=-90.0)
    with pytest.raises(mg.FrameRefused, match=r"try --contrast bright-wall"):
        mg.measure_frame(img, mg.Settings(pixel_size=PX, contrast="bright-cell"))


# ----------------------------------------------------------------------------- bright field


def bright_field(pole, seed=0, noise=0.03):
    r, z = capped_cylinder()
    return mg.render_bright_field(r, z, pixel_size=PX, shape=(110, 120), pole=pole, angle=-90.0, blur=1.5, wall=0.5,
                                  halo=0.25, halo_offset=3.0, noise=noise, rng=np.random.default_rng(seed))


@pytest.mark.parametrize("angle, pole", [(-90.0, (60.3, 85.6)), (35.0, (80.2, 45.7)), (160.0, (30.6, 50.1))])
def test_a_bright_field_wall_with_a_halo_is_found_dark_and_traced_to_a_tenth_of_a_pixel(angle, pole):
    r, z = capped_cylinder()
    img = mg.render_bright_field(r, z, pixel_size=PX, shape=(110, 120), pole=pole, angle=angle, noise=0.03)
    o = mg.measure_frame(img, mg.Settings(pixel_size=PX))
    assert o.contrast == "dark-wall" and "darker part is a line" in o.contrast_reason
    d = distance_to_capped_cylinder(o.r * PX, o.z * PX) / PX
    assert np.sqrt(np.mean(d ** 2)) < 0.1 and abs(np.mean(d)) < 0.06, (np.sqrt(np.mean(d ** 2)), np.mean(d))
    # the halo pulls the ridge inward by about a third of a pixel: that is what the mean profile corrects
    uncorrected = mg.LOBE_MIN
    try:
        mg.LOBE_MIN = np.inf
        raw = mg.measure_frame(img, mg.Settings(pixel_size=PX))
    finally:
        mg.LOBE_MIN = uncorrected
    d_raw = distance_to_capped_cylinder(raw.r * PX, raw.z * PX) / PX
    assert -0.45 < np.mean(d_raw) < -0.2


def test_a_wall_around_a_darker_inside_and_a_membrane_marker_are_walls_not_filled_cells():
    r, z = capped_cylinder()
    where = dict(pixel_size=PX, shape=(110, 120), pole=(80.2, 45.7), angle=35.0)
    # bright field, the inside a fifth darker than the background: the dark part is thick, yet a wall
    o = mg.measure_frame(mg.render_bright_field(r, z, noise=0.03, inside=0.2, **where), mg.Settings(pixel_size=PX))
    assert o.contrast == "dark-wall" and "but its edge is a line" in o.contrast_reason
    d = distance_to_capped_cylinder(o.r * PX, o.z * PX) / PX
    assert np.sqrt(np.mean(d ** 2)) < 0.25  # the darker inside pulls the ridge inward by 0.15 px
    as_cell = mg.measure_frame(mg.render_bright_field(r, z, noise=0.03, inside=0.2, **where),
                               mg.Settings(pixel_size=PX, contrast="dark-cell"))
    d_cell = distance_to_capped_cylinder(as_cell.r * PX, as_cell.z * PX) / PX
    assert np.mean(d_cell) > 0.5  # the region's edge is the wall's outer flank: what auto avoids
    # a membrane marker: a bright line around a dimmer cytoplasm
    img = mg.render_micrograph(r, z, background=0.0, **where) + mg.render_cell(r, z, cell=0.4, background=0.1, **where)
    o = mg.measure_frame(img, mg.Settings(pixel_size=PX))
    assert o.contrast == "bright-wall" and "but its edge is a line" in o.contrast_reason


def test_a_bright_field_series_is_measured_with_no_option_but_the_pixel_size_and_the_interval(tmp_path):
    folder = tmp_path / "bf"
    folder.mkdir()
    for k in range(4):  # the tip advances 4 px a frame, down the image
        save_png(folder / f"t{k}.png", 0.5 * bright_field((60.3, 68.6 + 4.0 * k), seed=k))
    res = outline_cli(folder, "--pixel-size", "0.05um", "--interval", "20 s", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert res.output.count("contrast: dark-wall") == 1  # said once for the series
    assert "4 of 4 frames measured" in res.output and "3 tip speeds" in res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv", tmp_path / "o" / "speeds.csv")
    # um/min: 4 px of 50 nm per 20 s; each pole within about 0.1 px
    assert obs.speed == pytest.approx([4.0 * 0.05 * 3.0] * 3, rel=0.04)
    assert np.max(obs.r[obs.t == 0]) == pytest.approx(1.0, abs=0.03)
    rows = (tmp_path / "o" / "frames.csv").read_text().splitlines()
    assert rows[0].endswith(",contrast,contrast_reason") and all(",dark-wall," in row for row in rows[1:])


# ----------------------------------------------------------------------------- contours in


def true_contour(r, z, pole, angle, shape):
    """Both flanks of the outline in image coordinates (px), clipped to the image: what another tool
    exports."""
    pts, _, _ = mg._cell_polygon(r, z, PX, shape, pole, angle)
    h, w = shape
    inside = (pts[:, 0] >= 0) & (pts[:, 0] <= w - 1) & (pts[:, 1] >= 0) & (pts[:, 1] <= h - 1)
    return pts[inside]


def test_a_contour_comes_back_exactly_and_asymmetry_is_reported():
    r, z = capped_cylinder()
    for angle, pole in [(-90.0, (60.3, 85.6)), (35.0, (80.2, 45.7)), (160.0, (30.6, 50.1))]:
        o = ct.measure_contour(true_contour(r, z, pole, angle, (110, 120)), mg.Settings(pixel_size=PX))
        d = distance_to_capped_cylinder(o.r * PX, o.z * PX) / PX
        assert np.max(np.abs(d)) < 0.002 and np.hypot(*(o.pole - pole)) < 0.02 and o.asymmetry_max < 0.02
        assert o.tip_rule == "away from the contour's open ends"
    # one flank bulging by up to 1 px near the tip: the half difference says so
    c = true_contour(r, z, (60.3, 85.6), -90.0, (110, 120))
    right = c[:, 0] > 60.3
    c[right, 0] += np.exp(-0.5 * ((c[right, 1] - 75.0) / 4.0) ** 2)
    o = ct.measure_contour(c, mg.Settings(pixel_size=PX))
    assert 0.3 < o.asymmetry_max < 0.7


def test_a_closed_contour_grows_at_its_narrower_end():
    th = np.linspace(0.0, np.pi, 200)
    cap = np.column_stack((20 * np.cos(th), 20 * np.sin(th)))  # the pole at (0, 20), the cap's centre at 0
    flank_a = np.column_stack((np.full(80, -20.0), np.linspace(0, -40, 80)))
    base = np.column_stack((np.linspace(-20, 20, 60), np.full(60, -40.0)))  # a flat base, wider than the tip
    flank_b = np.column_stack((np.full(80, 20.0), np.linspace(-40, 0, 80)))
    loop = np.vstack((cap, flank_a[1:], base[1:], flank_b[1:-1]))
    a = np.radians(30.0)
    pts = loop @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]).T + [70.0, 70.0]
    o = ct.measure_contour(pts, mg.Settings(pixel_size=PX))
    assert o.tip_rule == "the narrower end"
    assert o.direction @ np.array([-np.sin(a), np.cos(a)]) > np.cos(np.radians(0.05))
    d = distance_to_capped_cylinder(o.r * PX, o.z * PX) / PX
    assert np.max(np.abs(d)) < 0.005 and 50 < -o.z[-1] < 60  # down to the base's corner


def test_images_and_their_contours_give_the_same_obs_csv_within_the_tracing_error(tmp_path):
    r, z = capped_cylinder(length=6.0)
    shape = (110, 120)
    poles = [(60.3, 70.6 + 3.0 * k) for k in range(3)]
    rows = []
    for k, p in enumerate(poles):
        img = mg.render_cell(r, z, pixel_size=PX, shape=shape, pole=p, angle=-90.0, photons=50.0,
                             rng=np.random.default_rng(k))
        save_png(tmp_path / f"frame-{k}.png", img / 50.0)
        rows += [(k + 1, x, y) for x, y in true_contour(r, z, p, -90.0, shape)]
    table = tmp_path / "contour.csv"
    table.write_text("frame,x,y\n" + "".join(f"{f},{x:.4f},{y:.4f}\n" for f, x, y in rows))
    images = [tmp_path / f"frame-{k}.png" for k in range(3)]
    res = outline_cli(*images, "--pixel-size", "0.05um", "--interval", "1 min", "--out", tmp_path / "img")
    assert res.exit_code == 0, res.output
    res = outline_cli("--contour", table, "--pixel-size", "0.05um", "--interval", "1 min", "--out", tmp_path / "ct")
    assert res.exit_code == 0, res.output
    assert "3 of 3 frames measured" in res.output and "2 tip speeds" in res.output
    a = fitting.read_observations(tmp_path / "img" / "obs.csv", tmp_path / "img" / "speeds.csv")
    b = fitting.read_observations(tmp_path / "ct" / "obs.csv", tmp_path / "ct" / "speeds.csv")
    assert sorted(set(a.t)) == sorted(set(b.t)) == [0.0, 1.0, 2.0]
    for t in (0.0, 1.0, 2.0):
        ia, ib = a.t == t, b.t == t
        d_img = fitting.signed_distances(b.r[ib], b.z[ib], a.r[ia], a.z[ia]) / 0.05  # px
        assert np.sqrt(np.mean(d_img ** 2)) < 0.5, t  # the images' tracing error (shot noise, 50 counts)
        d_true = distance_to_capped_cylinder(b.r[ib], b.z[ib]) / 0.05
        assert np.max(np.abs(d_true)) < 0.005
    assert b.speed == pytest.approx([3 * 0.05] * 2, rel=1e-3)
    # the images' poles with shot noise: each within about 0.15 px, so a speed within 0.25 px a frame
    assert np.max(np.abs(a.speed - b.speed)) < 0.25 * 0.05
    summary = json.loads((tmp_path / "ct" / "summary.json").read_text())
    assert [f["contrast"] for f in summary["frames"]] == ["contour"] * 3
    overlay = tmp_path / "ct" / "overlays" / "frame-0002.png"
    assert overlay.stat().st_size > 5000


def test_a_contour_in_a_length_unit_with_a_time_column_needs_no_pixel_size(tmp_path):
    r, z = capped_cylinder()
    lines = ["X [µm],Y [µm],t [s]"]
    for k in range(2):
        for x, y in true_contour(r, z, (60.3, 70.6 + 4.0 * k), -90.0, (110, 120)):
            lines.append(f"{x * 0.1:.5f},{y * 0.1:.5f},{30 * k}")
    table = tmp_path / "xy.csv"
    table.write_text("\n".join(lines) + "\n")
    res = outline_cli("--contour", table, "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert "no --pixel-size: the contour's median point spacing" in res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv", tmp_path / "o" / "speeds.csv")
    assert sorted(set(obs.t)) == [0.0, 0.5]  # min
    assert np.max(obs.r) == pytest.approx(2.0, abs=1e-3)  # 20 px of 0.1 um
    assert obs.speed == pytest.approx([0.4 / 0.5], rel=1e-3)  # 4 px of 0.1 um in 30 s


def test_an_imagej_roi_file_is_read(tmp_path):
    roifile = pytest.importorskip("roifile")
    r, z = capped_cylinder()
    c = true_contour(r, z, (60.3, 85.6), -90.0, (110, 120))
    roi = roifile.ImagejRoi.frompoints(c)
    roi.roitype = roifile.ROI_TYPE.POLYLINE
    roi.tofile(tmp_path / "tip.roi")
    res = outline_cli("--contour", tmp_path / "tip.roi", "--pixel-size", "0.05um", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv")
    d = distance_to_capped_cylinder(obs.r, obs.z) / 0.05
    assert np.max(np.abs(d)) < 0.01  # ImageJ keeps sub-pixel coordinates as floats


def test_images_or_a_contour_not_both_and_a_bad_contour_in_a_series_keeps_its_place(tmp_path):
    r, z = capped_cylinder()
    good = true_contour(r, z, (60.3, 85.6), -90.0, (110, 120))
    table = tmp_path / "c.csv"
    rows = [(1, x, y) for x, y in good] + [(2, x, 30.0) for x in np.linspace(10, 100, 30)]  # frame 2: a straight line
    rows += [(3, x, y + 3.0) for x, y in good]
    table.write_text("frame,x,y\n" + "".join(f"{f},{x:.4f},{y:.4f}\n" for f, x, y in rows))
    res = outline_cli("--contour", table, "--pixel-size", "0.05um", "--interval", "1 min", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert "refused: c.csv contour 2 (frame 2, t = 1): " in res.output and "2 of 3 frames measured" in res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv", tmp_path / "o" / "speeds.csv")
    assert sorted(set(obs.t)) == [0.0, 2.0] and obs.speed == pytest.approx([3 * 0.05 / 2], rel=1e-3)
    res = outline_cli(tmp_path / "x.png", "--contour", table, "--pixel-size", "0.05um")
    assert res.exit_code == 2 and "give images or --contour FILE, not both" in res.output
    res = outline_cli("--pixel-size", "0.05um")
    assert res.exit_code == 2 and "give the micrographs (IMAGES), or --contour FILE" in res.output
    res = outline_cli("--contour", table, "--interval", "1 min")
    assert res.exit_code == 2 and "--pixel-size: the x, y of c.csv are in pixels" in res.output


def test_a_zip_of_imagej_rois_is_a_series_in_the_order_of_their_time_positions(tmp_path):
    roifile = pytest.importorskip("roifile")
    r, z = capped_cylinder()
    rois = []
    for k in (2, 1):  # written out of order: the time position orders them
        roi = roifile.ImagejRoi.frompoints(true_contour(r, z, (60.3, 70.6 + 4.0 * k), -90.0, (110, 120)))
        roi.roitype = roifile.ROI_TYPE.POLYLINE
        roi.t_position = k
        rois.append(roi)
    roifile.roiwrite(tmp_path / "tips.zip", rois, name=["b", "a"])
    res = outline_cli("--contour", tmp_path / "tips.zip", "--pixel-size", "0.05um", "--interval", "10 s", "--out",
                      tmp_path / "o")
    assert res.exit_code == 0, res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv", tmp_path / "o" / "speeds.csv")
    assert obs.speed == pytest.approx([4 * 0.05 * 6.0], rel=1e-3)  # 4 px of 50 nm in 10 s, forward in time


@pytest.mark.parametrize("text, needle", [
    ("x,y\n1,2\n", "has 1 distinct points"),
    ("a,b\n1,2\n", "no 'x' column (the header has: a, b)"),
    ("x,y\n1,nan\n", "line 2: y = 'nan' is not a finite number"),
    ("x,y,t\n1,2,0\n", "the t column has no unit: name it in the header, e.g. 't [s]'"),
    ("1,2,3,4\n", "a table without a header has two columns (x, y) or three"),
    ("x [um],y [px]\n1,2\n", "x is in um and y in px"),
])
def test_a_bad_contour_file_is_refused_in_one_line(tmp_path, text, needle):
    f = tmp_path / "c.csv"
    f.write_text(text)
    res = outline_cli("--contour", f, "--pixel-size", "0.1um", "--out", tmp_path / "o")
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert needle in res.output and "Traceback" not in res.output, res.output
    assert len(lines) <= 2 and not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------- options and bad input


@pytest.mark.parametrize("args, needle", [
    (["--interval", "10"], "--interval 10: give the unit, e.g. '10 s' or '10 min'"),
    (["--interval", "10s", "--start", "2"], "--start 2: give the unit"),
    (["--pixel-size", "1e300"], "--pixel-size 1e+300 um: a pixel of a micrograph of a growing tip lies between"),
    (["--pixel-size", "1e300", "--units", "nondimensional"], "--pixel-size 1e+300: a pixel"),
    (["--contrast", "bright-cell", "--invert"], "--invert says the wall is dark; --contrast bright-cell"),
])
def test_bad_options_are_refused_in_one_line_naming_the_option(tmp_path, args, needle):
    folder = ROOT / "scenarios" / "fit" / "micrographs"
    base = ["--pixel-size", "0.05um"] if "--pixel-size" not in args else []
    if "--interval" not in args:
        base += ["--interval", "0.1"] if "nondimensional" in args else ["--interval", "6 s"]
    res = outline_cli(folder, *base, *args, "--out", tmp_path / "o")
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert needle in res.output and len(lines) <= 3, res.output  # typer's usage lines for a bad choice
    assert not (tmp_path / "o").exists()


def test_a_start_of_zero_and_nondimensional_times_need_no_unit(tmp_path):
    png = save_png(tmp_path / "c.png", mg.render_micrograph(*capped_cylinder(), pixel_size=PX, shape=(110, 120),
                                                            pole=(60.3, 85.6), angle=-90.0))
    assert outline_cli(png, "--pixel-size", "0.05um", "--start", "0", "--out", tmp_path / "a").exit_code == 0


def test_a_spacing_too_coarse_for_the_tip_is_one_line_naming_it(tmp_path):
    res = outline_cli(ROOT / "scenarios" / "fit" / "micrographs", "--pixel-size", "0.05", "--units", "nondimensional",
                      "--interval", "0.1", "--spacing", "150", "--out", tmp_path / "o")
    assert res.exit_code == 2, res.output
    err = [line for line in res.output.splitlines() if line.startswith("error: ")]
    assert len(err) == 1 and re.search(r"error: frame-1.png: --spacing 150 px is too coarse for a tip of radius "
                                       r"[\d.]+ px: give at most [\d.]+", err[0]), res.output
    assert "Traceback" not in res.output and not (tmp_path / "o").exists()


def _damaged_tiffs(folder: Path) -> list:
    stack = np.stack([to_uint16(mg.render_micrograph(*capped_cylinder(), pixel_size=PX, shape=(110, 120),
                                                     pole=(60.3, 80.6 + k), angle=-90.0)) for k in range(4)])
    tifffile.imwrite(folder / "good.tif", stack, photometric="minisblack")
    data = (folder / "good.tif").read_bytes()
    broken_offset = bytearray(data)
    broken_offset[4:8] = b"\xff\xff\xff\x00"  # the first page's offset points past the end
    cases = {"offset.tif": bytes(broken_offset), "truncated.tif": data[: len(data) - 300],
             "half.tif": data[: len(data) // 2]}
    for name, content in cases.items():
        (folder / name).write_bytes(content)
    return sorted(cases)


def test_a_damaged_tiff_is_named_in_one_line_without_the_readers_log(tmp_path):
    for name in _damaged_tiffs(tmp_path):
        res = outline_cli(tmp_path / name, "--pixel-size", "0.05um", "--interval", "1 min", "--out", tmp_path / "o")
        assert res.exit_code == 2, (name, res.output)
        lines = [line for line in res.output.splitlines() if line.strip() and not line.startswith("contrast: ")]
        assert len(lines) == 1 and lines[0].startswith(f"error: {tmp_path / name}: cannot be read as an image ("), \
            (name, res.output)
        assert "list index out of range" not in res.output and "TiffPages" not in res.output.split("(", 1)[0]
        assert not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------- through the fit


def kind_frames(folder: Path, kind: str, seed: int, first=0.05, last=0.15) -> dict:
    """Frames of the true scenario (test_outline_images.scenario) as a tilted camera sees it, drawn
    as ``kind``: a filled fluorescent cell (shot noise of 40 counts, a bright apex, a vacuole,
    speckle, uneven light), the same cell darker than the background, or a bright-field wall
    with a halo. Returns the true outlines by time."""
    import tipcli
    from helpers import dense_outline
    from test_outline_images import scenario

    truth = tipcli.simulate(scenario(folder / "truth.toml"), set={"numerics.tolerance": 1e-7})
    rng = np.random.default_rng(seed)
    angle = 20.0
    u = np.array([np.cos(np.radians(angle)), -np.sin(np.radians(angle))])
    origin = np.array([30.0, 75.0])
    outlines, frames = {}, []
    for t, r, z in truth.outlines:
        if not first - 1e-9 < t < last + 1e-9:
            continue
        dense = dense_outline(r, z)
        pole = tuple(origin + z[0] / PX * u)
        if kind.endswith("cell"):
            img = mg.render_cell(dense[:, 0], dense[:, 1], pixel_size=PX, shape=(120, 140), pole=pole, angle=angle,
                                 blur=1.5, apex=0.5, vacuoles=1, speckle=0.2, illumination=0.3, photons=40.0,
                                 rng=rng) / 40.0
            if kind == "dark-cell":  # a cell darker than the background, the same shot noise
                img = 2.0 - img
        else:
            img = mg.render_bright_field(dense[:, 0], dense[:, 1], pixel_size=PX, shape=(120, 140), pole=pole,
                                         angle=angle, noise=0.05, rng=rng)
        frames.append(to_uint16(0.5 * img))
        outlines[round(float(t), 9)] = (r, z)
    tifffile.imwrite(folder / "cell.tif", np.stack(frames), photometric="minisblack")
    return outlines


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["bright-cell", "dark-cell", "dark-wall"])
def test_through_the_fit_each_kind_recovers_the_extensibility_width(tmp_path, kind):
    from test_outline_images import scenario

    truth = kind_frames(tmp_path, kind, seed=0)
    res = outline_cli(tmp_path / "cell.tif", "--units", "nondimensional", "--pixel-size", PX, "--interval", 0.05,
                      "--start", 0.05, "--out", tmp_path / "outline", "--no-overlays")
    assert res.exit_code == 0, res.output
    assert f"contrast: {kind}" in res.output
    obs = fitting.read_observations(tmp_path / "outline" / "obs.csv")
    for t, (r, z) in truth.items():
        sel = np.isclose(obs.t, t)
        d = fitting.signed_distances(r, z, obs.r[sel], obs.z[sel] + z[0]) / PX
        print(f"{kind} t = {t}: {np.sqrt(np.mean(d ** 2)):.3f} px rms, largest {np.abs(d).max():.3f}, "
              f"mean {d.mean():+.3f}")
        assert np.sqrt(np.mean(d ** 2)) < 0.6 and np.max(np.abs(d)) < 2.0, (t, d)
    start = scenario(tmp_path / "start.toml", width=0.6, nu=0.5)
    res = runner.invoke(app, ["fit", str(start), "--data", str(tmp_path / "outline" / "obs.csv"), "--out",
                              str(tmp_path / "fit"), "--progress", "none", "--no-plots", "--free",
                              "wall.extensibility.width=0.2:1"])
    assert res.exit_code == 0, res.output
    p = json.loads((tmp_path / "fit" / "fit.json").read_text())["parameters"]["wall.extensibility.width"]
    print(f"{kind}: width {p['estimate']:.4f} +- {p['standard_error']:.4f} (truth 0.5)")
    assert abs(p["estimate"] - 0.5) < 3 * p["standard_error"], p
