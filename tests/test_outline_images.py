"""tipcli outline: meridian outlines from micrographs. A known shape rendered into a synthetic
micrograph comes back to a fraction of a pixel; asymmetry is measured; stacks, units and bad
images; and the round trip simulate -> render -> outline -> fit recovers the wall property."""
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import cell_toml, dense_outline
from typer.testing import CliRunner

pytest.importorskip("skimage")
tifffile = pytest.importorskip("tifffile")

import tipcli  # noqa: E402
from tipcli import fitting  # noqa: E402
from tipcli.analysis import micrographs as mg  # noqa: E402
from tipcli.cli import app  # noqa: E402

runner = CliRunner()
PX = 0.05  # length per pixel: a radius of 1 is 20 px


def capped_cylinder(radius=1.0, length=4.0):
    """r(z) of a hemisphere on a cylinder, pole first at z = radius (the cap's centre at z = 0)."""
    th = np.linspace(0.0, 0.5 * np.pi, 200)
    shank = np.linspace(0.0, -length, 200)[1:]
    return (np.concatenate((radius * np.sin(th), np.full(len(shank), radius))),
            np.concatenate((radius * np.cos(th), shank)))


def distance_to_capped_cylinder(r, z, radius=1.0):
    """Normal distance of measured points (z from the pole) to the true capped cylinder."""
    zc = z + radius  # the cap's centre is one radius below the pole
    return np.where(zc > 0, np.hypot(r, zc) - radius, r - radius)


def to_uint16(img):
    return np.clip(img * 25000.0, 0, 65535).astype(np.uint16)


def save_png(path, img):
    from skimage import io

    io.imsave(path, to_uint16(img), check_contrast=False)
    return path


def frame(angle=-90.0, pole=(60.3, 85.6), shape=(110, 120), noise=0.0, seed=0, skew=0.0, blur=1.5):
    r, z = capped_cylinder()
    return mg.render_micrograph(r, z, pixel_size=PX, shape=shape, pole=pole, angle=angle, blur=blur, noise=noise,
                                rng=np.random.default_rng(seed), skew=skew)


def outline_cli(*args):
    return runner.invoke(app, ["outline", *map(str, args)])


# ----------------------------------------------------------------------------- one frame


@pytest.mark.parametrize("angle, pole", [(-90.0, (60.3, 85.6)), (35.0, (80.2, 45.7)), (160.0, (30.6, 50.1))])
def test_a_tilted_capped_cylinder_comes_back_to_a_fraction_of_a_pixel(angle, pole):
    o = mg.measure_frame(frame(angle, pole, noise=0.02), mg.Settings(pixel_size=PX))
    d = distance_to_capped_cylinder(o.r * PX, o.z * PX) / PX  # in pixels
    assert len(o.r) > 40 and -o.z[-1] * PX > 2.0  # the tip and two radii of shank
    assert np.sqrt(np.mean(d ** 2)) < 0.04 and np.max(np.abs(d)) < 0.1, (np.sqrt(np.mean(d ** 2)), np.abs(d).max())
    assert np.hypot(*(o.pole - pole)) < 0.08
    a = np.radians(angle)
    assert o.direction @ np.array([np.cos(a), -np.sin(a)]) > np.cos(np.radians(0.1))
    assert o.tip_rule == "away from where the cell leaves the image"
    assert o.r[0] == 0.0 and o.z[0] == 0.0 and np.all(np.diff(o.z) < 0)


def test_an_uneven_illumination_as_bright_as_the_wall_changes_nothing():
    img = frame(35.0, (80.2, 45.7), noise=0.02)
    yy, xx = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    lit = img + xx / img.shape[1] + 0.5 * yy / img.shape[0]  # a ramp of 1.5 times the wall's brightness
    flat = mg.measure_frame(img, mg.Settings(pixel_size=PX))
    ramp = mg.measure_frame(lit, mg.Settings(pixel_size=PX))
    d = distance_to_capped_cylinder(ramp.r * PX, ramp.z * PX) / PX
    assert np.sqrt(np.mean(d ** 2)) < 0.04 and len(ramp.r) == len(flat.r)
    assert np.hypot(*(ramp.pole - flat.pole)) < 0.05


def test_a_symmetric_cell_has_no_asymmetry_and_a_skewed_one_is_detected(tmp_path):
    sym = mg.measure_frame(frame(35.0, (80.2, 45.7)), mg.Settings(pixel_size=PX))
    assert sym.asymmetry_max < 0.005 * sym.radius  # under 0.1 px on a 20 px radius
    # a tip bent sideways by a fifth of the radius: the best mirror line takes part of it
    skewed = mg.measure_frame(frame(35.0, (80.2, 45.7), skew=0.2), mg.Settings(pixel_size=PX))
    assert 0.05 * skewed.radius < skewed.asymmetry_max < 0.1 * skewed.radius
    assert skewed.radius == pytest.approx(20.0, abs=0.3)
    png = save_png(tmp_path / "skewed.png", frame(35.0, (80.2, 45.7), skew=0.2))
    res = outline_cli(png, "--pixel-size", "0.05um", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert "the two sides differ by up to" in res.output and "the outline is their mean" in res.output
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["frames"][0]["asymmetry_max"] == pytest.approx(skewed.asymmetry_max * 0.05, rel=0.02)  # um, 16-bit
    assert any("differ by up to" in n for n in summary["notes"])


def test_a_dark_wall_with_invert_and_a_shorter_depth():
    img = frame(35.0, (80.2, 45.7), noise=0.02)
    bright = mg.measure_frame(img, mg.Settings(pixel_size=PX))
    dark = mg.measure_frame(2.0 - img, mg.Settings(pixel_size=PX, invert=True))  # bright field: a dark wall
    np.testing.assert_allclose(dark.r, bright.r, atol=1e-9)
    with pytest.raises(mg.FrameRefused):  # taken for a bright wall, the dark wall is not found as a cell
        mg.measure_frame(2.0 - img, mg.Settings(pixel_size=PX, contrast="bright-wall"))
    found = mg.measure_frame(2.0 - img, mg.Settings(pixel_size=PX))  # auto finds it a dark wall
    assert found.contrast == "dark-wall" and "darker part is a line" in found.contrast_reason
    np.testing.assert_allclose(found.r, bright.r, atol=1e-9)
    short = mg.measure_frame(img, mg.Settings(pixel_size=PX, depth=1.5))  # 1.5 length units = 30 px
    assert 1.5 - 2 * PX <= -short.z[-1] * PX <= 1.5
    np.testing.assert_allclose(short.r, bright.r[:len(short.r)], atol=0.02)


def test_tip_direction_without_a_border_and_as_given():
    r, z = capped_cylinder(length=1.5)
    closed_r = np.concatenate((r, np.linspace(1.0, 0.0, 40)[1:]))  # a flat base closes the cell
    closed_z = np.concatenate((z, np.full(39, z[-1])))
    img = mg.render_micrograph(closed_r, closed_z, pixel_size=PX, shape=(120, 120), pole=(60.0, 20.0), angle=90.0,
                               blur=1.5, open_end=False)
    # the flat base is wider than the cap: the narrower end is the tip (pointing up)
    o = mg.measure_frame(img, mg.Settings(pixel_size=PX))
    assert o.tip_rule == "the narrower end" and o.direction[1] < -0.99
    o = mg.measure_frame(frame(), mg.Settings(pixel_size=PX, tip="down"))
    assert o.tip_rule == "given (down)" and o.direction[1] > 0.99
    with pytest.raises(mg.FrameRefused, match="near its tip"):  # told the wrong end: the shank is cut off there
        mg.measure_frame(frame(), mg.Settings(pixel_size=PX, tip="up"))


# ----------------------------------------------------------------------------- series, stacks, units


def test_a_tiff_stack_gives_one_outline_per_page_with_times_and_tip_speeds_in_units(tmp_path):
    poles = [(60.3, 70.6 + 3.0 * k) for k in range(3)]  # the tip advances 3 px per frame, down the image
    stack = np.stack([to_uint16(frame(pole=p)) for p in poles])
    tifffile.imwrite(tmp_path / "stack.tif", stack, photometric="minisblack")
    res = outline_cli(tmp_path / "stack.tif", "--pixel-size", "50 nm", "--interval", "30 s", "--start", "1 min",
                      "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert "3 of 3 frames measured" in res.output and "2 tip speeds" in res.output
    assert f"--data {tmp_path / 'o' / 'obs.csv'}" in res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv", tmp_path / "o" / "speeds.csv")  # fit's reader
    assert sorted(set(obs.t)) == pytest.approx([1.0, 1.5, 2.0])  # min
    sel = obs.t == 1.0
    assert obs.r[sel][0] == 0.0 and obs.z[sel][0] == 0.0
    assert np.max(obs.r[sel]) == pytest.approx(1.0, abs=0.01)  # um
    assert obs.speed_t == pytest.approx([1.25, 1.75])
    assert obs.speed == pytest.approx([3 * 0.05 / 0.5] * 2, rel=0.03)  # 3 px of 50 nm per 30 s, in um/min
    from tipcli.common.outlines import read_outline

    r, z = read_outline(tmp_path / "o", "obs.csv", time=1.5)  # infer's reader, one time of the file
    assert r[0] == 0.0 and len(r) == np.sum(obs.t == 1.5)
    frames = (tmp_path / "o" / "frames.csv").read_text().splitlines()
    assert frames[0].startswith("frame [1],file,page [1],t [min],status,") and len(frames) == 4
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["columns"]["obs.csv"] == {"t": "min", "r": "um", "z": "um"} and summary["pixel_size"] == 0.05
    assert summary["provenance"]["command"] and summary["frames_measured"] == 3
    from skimage import io

    overlays = sorted((tmp_path / "o" / "overlays").glob("*.png"))
    assert [p.name for p in overlays] == ["frame-0001.png", "frame-0002.png", "frame-0003.png"]
    assert io.imread(overlays[0]).ndim == 3  # a picture, in colour


def test_a_stack_is_read_page_by_page_and_a_large_frame_keeps_only_a_preview(tmp_path):
    stack = np.stack([to_uint16(frame(pole=(60.3, 70.6 + 3.0 * k))) for k in range(3)])
    tifffile.imwrite(tmp_path / "s.tif", stack, imagej=True, metadata={"axes": "TYX"})
    frames = list(mg.iter_frames([tmp_path / "s.tif"]))
    assert [(f.page, f.pages) for f in frames] == [(0, 3), (1, 3), (2, 3)]
    np.testing.assert_array_equal(frames[2].pixels, stack[2].astype(float))
    small = mg._preview(np.random.default_rng(0).random((1100, 1300)))  # blocks of 3 x 3 pixels
    assert small.dtype == np.uint8 and small.shape == (366, 433)


def test_a_png_and_the_same_frame_in_a_stack_agree_and_a_folder_is_read_in_numeric_order(tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in (1, 2, 10):  # text order would put frame-10 before frame-2
        save_png(folder / f"frame-{k}.png", frame(pole=(60.3, 70.6 + 3.0 * k)))
    res = outline_cli(folder, "--units", "nondimensional", "--pixel-size", PX, "--interval", 1, "--out",
                      tmp_path / "o", "--no-overlays")
    assert res.exit_code == 0, res.output
    rows = (tmp_path / "o" / "frames.csv").read_text().splitlines()[1:]
    assert [row.split(",")[1].rsplit("/", 1)[-1] for row in rows] == ["frame-1.png", "frame-2.png", "frame-10.png"]
    assert not (tmp_path / "o" / "overlays").exists()
    speeds = np.loadtxt(tmp_path / "o" / "speeds.csv", delimiter=",", skiprows=1)
    assert speeds[:, 1] == pytest.approx([3 * PX, 8 * 3 * PX], rel=0.03)  # per unit time, one frame per unit
    tifffile.imwrite(tmp_path / "one.tif", to_uint16(frame(pole=(60.3, 73.6)))[None], photometric="minisblack")
    a = mg.measure_series([folder / "frame-1.png"], mg.Settings(pixel_size=PX)).measured[0].outline
    b = mg.measure_series([tmp_path / "one.tif"], mg.Settings(pixel_size=PX)).measured[0].outline
    np.testing.assert_allclose(a.r, b.r, atol=1e-9)


# ----------------------------------------------------------------------------- bad images


def _two_cells():
    r, z = capped_cylinder()
    a = mg.render_micrograph(r, z, pixel_size=PX, shape=(110, 160), pole=(40.0, 85.0), angle=-90.0)
    b = mg.render_micrograph(r, z, pixel_size=PX, shape=(110, 160), pole=(115.0, 85.0), angle=-90.0)
    return a + b - 0.1


BAD = {
    "uniform": (lambda: np.full((80, 80), 0.3), "no cell found: the image is uniform"),
    "noise": (lambda: 0.3 + 0.05 * np.random.default_rng(1).standard_normal((80, 80)), "no cell found: no "),
    # a few photons a pixel: most neighbours are equal, and the contrast is still said in a few digits
    "photons": (lambda: np.random.default_rng(2).poisson(0.3, (80, 80)) / 4.0, "no cell found: no "),
    "tip-cut": (lambda: frame(pole=(60.3, 106.0)), "touches the image border near its tip"),
    "two-cells": (_two_cells, "two cells: 2 objects of similar size are in view as a bright wall"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_image_is_refused_with_its_reason_and_exit_2_when_nothing_is_left(tmp_path, case):
    make, reason = BAD[case]
    png = save_png(tmp_path / f"{case}.png", make())
    res = outline_cli(png, "--pixel-size", "0.1um", "--out", tmp_path / "o")
    assert res.exit_code == 2, res.output
    assert f"refused: {case}.png (frame 1, t = 0): " in res.output and reason in res.output
    assert "error: no frame could be measured (1 refused); nothing was written" in res.output
    assert "Traceback" not in res.output and not (tmp_path / "o").exists()
    assert not re.search(r"\d{6}", res.output.split(": ", 1)[1]), res.output  # no 300-digit contrast
    if case in ("noise", "photons"):  # auto says what it took the image for, and that no other kind fits
        assert "(--contrast auto took it for a " in res.output and "finds a cell either)" in res.output


def test_bad_frames_are_skipped_the_others_written_and_strict_refuses_the_series(tmp_path):
    good = save_png(tmp_path / "a-good.png", frame(pole=(60.3, 80.0)))
    bad = save_png(tmp_path / "b-blank.png", np.full((110, 120), 0.2))
    good2 = save_png(tmp_path / "c-good.png", frame(pole=(60.3, 84.0)))
    res = outline_cli(good, bad, good2, "--pixel-size", "0.05um", "--interval", "1 min", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    assert "refused: b-blank.png (frame 2, t = 1): no cell found: the image is uniform" in res.output
    assert "2 of 3 frames measured (1 refused)" in res.output
    obs = fitting.read_observations(tmp_path / "o" / "obs.csv", tmp_path / "o" / "speeds.csv")
    assert sorted(set(obs.t)) == [0.0, 2.0]  # the refused frame keeps its place in time
    assert obs.speed_t == pytest.approx([1.0]) and obs.speed == pytest.approx([4 * 0.05 / 2.0], rel=0.03)
    rows = (tmp_path / "o" / "frames.csv").read_text().splitlines()
    assert ",refused,no cell found: the image is uniform," in rows[2]
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert [f["status"] for f in summary["frames"]] == ["measured", "refused", "measured"]
    assert (tmp_path / "o" / "overlays" / "frame-0002.png").stat().st_size > 1000  # the refused frame drawn too
    res = outline_cli(good, bad, "--pixel-size", "0.05um", "--interval", "1 min", "--strict", "--out", tmp_path / "s")
    assert res.exit_code == 2 and "--strict: 1 of 2 frames refused; nothing was written" in res.output
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("content, needle", [
    (b"this is not an image\n", "cannot be read as an image"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", "cannot be read as an image"),
])
def test_a_file_that_is_not_an_image_refuses_the_series(tmp_path, content, needle):
    good = save_png(tmp_path / "good.png", frame())
    bad = tmp_path / "bad.png"
    bad.write_bytes(content)
    res = outline_cli(good, bad, "--pixel-size", "0.05um", "--interval", "10s", "--out", tmp_path / "o")
    assert res.exit_code == 2, res.output
    assert res.output.startswith("contrast: bright-wall from good.png (frame 1): its brighter part is a line")
    lines = [line for line in res.output.splitlines() if line.strip() and not line.startswith("contrast: ")]
    assert len(lines) == 1 and lines[0].startswith(f"error: {bad}: {needle}"), res.output
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args, needle", [
    (["--pixel-size", "0.1 parsec"], "--pixel-size: unknown length unit 'parsec'"),
    (["--pixel-size", "-0.1"], "--pixel-size: must be a positive, finite length"),
    (["--pixel-size", "0.1um", "--units", "nondimensional"], "give a plain number"),
    (["--pixel-size", "0.1", "--interval", "0 s"], "--interval: must be a positive, finite time"),
    (["--pixel-size", "0.1", "--out", "obs.csv"], "--out obs.csv: give a folder"),
    (["--pixel-size", "0.1", "--spacing", "0.1"], "--spacing: must be at least 0.5 pixels"),
])
def test_bad_options_exit_2_with_one_message(tmp_path, args, needle):
    png = save_png(tmp_path / "cell.png", frame())
    res = outline_cli(png, *args)
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], res.output


def test_several_frames_need_an_interval_and_missing_files_are_named(tmp_path):
    png = save_png(tmp_path / "cell.png", frame())
    res = outline_cli(png, png, "--pixel-size", "0.1um", "--out", tmp_path / "o")
    assert res.exit_code == 2
    assert "the series holds more than one frame: give the time between them with --interval" in res.output
    res = outline_cli(tmp_path / "none.png", "--pixel-size", "0.1um", "--out", tmp_path / "o")
    assert res.exit_code == 2 and f"error: {tmp_path / 'none.png'}: no such file or folder" in res.output


def test_without_scikit_image_the_command_says_how_to_install_it(tmp_path, monkeypatch):
    png = save_png(tmp_path / "cell.png", frame())
    monkeypatch.setitem(sys.modules, "skimage", None)  # import skimage now raises ImportError
    res = outline_cli(png, "--pixel-size", "0.1um", "--out", tmp_path / "o")
    assert res.exit_code == 2, res.output
    assert 'needs scikit-image, which is not installed: pip install "tipcli[images]"' in res.output
    assert not (tmp_path / "o").exists()


def test_help_does_not_import_scikit_image_or_tifffile():
    code = ("import sys; from tipcli.cli import app\n"
            "try:\n    app(['outline', '--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'skimage', 'tifffile', 'scipy', 'matplotlib'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"
    assert "tipcli outline" in out.stdout  # the help was printed, with its examples


def test_a_second_run_keeps_the_first_and_a_foreign_folder_is_refused(tmp_path):
    png = save_png(tmp_path / "cell.png", frame())
    assert outline_cli(png, "--pixel-size", "0.1um", "--out", tmp_path / "o", "--no-overlays").exit_code == 0
    res = outline_cli(png, "--pixel-size", "0.2um", "--out", tmp_path / "o", "--no-overlays")
    assert res.exit_code == 0 and "o-2" in res.output
    first = json.loads((tmp_path / "o" / "summary.json").read_text())
    second = json.loads((tmp_path / "o-2" / "summary.json").read_text())
    assert first["pixel_size"] == 0.1 and second["pixel_size"] == 0.2
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    res = outline_cli(png, "--pixel-size", "0.1um", "--out", mine)
    assert res.exit_code == 2 and "holds files tipcli did not write" in res.output
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


# ----------------------------------------------------------------------------- round trip

def scenario(path: Path, width=0.5, nu=0.5) -> Path:
    path.write_text(cell_toml(width=width, nu=nu, every=0.05), encoding="utf-8")
    return path


def micrographs(folder: Path, seed: int, noise: float = 0.15, first: float = 0.05, last: float = 0.2) -> dict:
    """Frames of the true scenario at t = first, ..., last as a fixed, tilted camera sees them:
    each outline (a smooth curve through the simulated points) drawn as a bright line (height 1)
    blurred by 1.5 px on a background of 0.6 with noise (its standard deviation); the scenario's
    z = 0 lies at one image point, so the pole moves from frame to frame. Returns the true
    outlines by time."""
    truth = tipcli.simulate(scenario(folder / "truth.toml"), set={"numerics.tolerance": 1e-7})
    rng = np.random.default_rng(seed)
    angle = 20.0
    u = np.array([np.cos(np.radians(angle)), -np.sin(np.radians(angle))])
    origin = np.array([30.0, 75.0])  # px of the scenario's z = 0 on the axis
    outlines, frames = {}, []
    for t, r, z in truth.outlines:
        if not first - 1e-9 < t < last + 1e-9:
            continue
        dense = dense_outline(r, z)
        img = mg.render_micrograph(dense[:, 0], dense[:, 1], pixel_size=PX, shape=(120, 140),
                                   pole=tuple(origin + z[0] / PX * u), angle=angle, blur=1.5, background=0.6,
                                   noise=noise, rng=rng)
        frames.append(to_uint16(img))
        outlines[round(float(t), 9)] = (r, z)
    tifffile.imwrite(folder / "cell.tif", np.stack(frames), photometric="minisblack")
    return outlines


def round_trip(folder: Path, seed: int, free: list, speeds: bool, last: float = 0.2):
    """simulate -> micrographs -> tipcli outline -> tipcli fit from a perturbed start."""
    truth = micrographs(folder, seed, last=last)
    res = outline_cli(folder / "cell.tif", "--units", "nondimensional", "--pixel-size", PX, "--interval", 0.05,
                      "--start", 0.05, "--out", folder / "outline", "--no-overlays")
    assert res.exit_code == 0, res.output
    obs = fitting.read_observations(folder / "outline" / "obs.csv")
    for t, (r, z) in truth.items():  # the measured outlines lie on the true ones, to a fraction of a pixel
        sel = np.isclose(obs.t, t)
        d = fitting.signed_distances(r, z, obs.r[sel], obs.z[sel] + z[0]) / PX
        assert np.sqrt(np.mean(d ** 2)) < 0.3 and np.max(np.abs(d)) < 1.0, (t, d)
    start = scenario(folder / "start.toml", width=0.6, nu=0.4 if "wall.flow_coupling" in " ".join(free) else 0.5)
    args = ["fit", str(start), "--data", str(folder / "outline" / "obs.csv"), "--out", str(folder / "fit"),
            "--progress", "none", "--no-plots"]
    if speeds:
        args += ["--tip-speed", str(folder / "outline" / "speeds.csv")]
    for item in free:
        args += ["--free", item]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return json.loads((folder / "fit" / "fit.json").read_text())["parameters"]


def test_round_trip_from_micrographs_recovers_the_extensibility_width(tmp_path):
    t0 = time.perf_counter()
    par = round_trip(tmp_path, seed=0, free=["wall.extensibility.width=0.2:1"], speeds=False, last=0.15)
    seconds = time.perf_counter() - t0
    p = par["wall.extensibility.width"]
    assert p["start"] == 0.6 and 0 < p["standard_error"] < 0.01
    assert abs(p["estimate"] - 0.5) < 3 * p["standard_error"], p
    print(f"round trip (3 frames, outline + fit of 1 key): {seconds:.1f} s")


@pytest.mark.slow
def test_round_trip_standard_errors_cover_the_truth_over_noise_seeds(tmp_path):
    within2, total, worst = 0, 0, 0.0
    for seed in range(1, 7):
        folder = tmp_path / f"s{seed}"
        folder.mkdir()
        par = round_trip(folder, seed, ["wall.extensibility.width=0.2:1", "wall.flow_coupling=0.1:0.9"], speeds=True)
        for key in ("wall.extensibility.width", "wall.flow_coupling"):
            z = abs(par[key]["estimate"] - 0.5) / par[key]["standard_error"]
            worst = max(worst, z)
            within2 += z < 2
            total += 1
    print(f"round trip over 6 seeds: {within2} of {total} estimates within 2 standard errors, worst {worst:.2f}")
    assert worst < 4
    assert within2 >= 0.75 * total  # about 95% expected; 75% of 12 leaves room for chance


def test_the_help_page_has_examples_and_readable_types():
    res = runner.invoke(app, ["outline", "--help"], env={"COLUMNS": "140"})
    assert res.exit_code == 0, res.output
    examples = res.output[res.output.index("Examples:"):]
    assert "tipcli outline micrographs/ --pixel-size 0.1um --interval 10s" in examples
    # what each option takes, whatever typer's layout (`<bool>`, `{IMAGES}` from typer 0.27 on)
    flat = " ".join(res.output.replace("│", " ").split())
    for metavar in ("IMAGES", "LENGTH", "TIME", "PIXELS", "auto|up|down|left|right", "um-MPa-min|nondimensional"):
        assert metavar in flat, metavar
