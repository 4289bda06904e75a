"""Shared builders for the tests."""
import numpy as np


def ellipse_points(a, b, t_end, n):
    """Points on the ellipse r = a sin t, z = b cos t, uniform in arc length, with exact curvatures."""
    tt = np.linspace(0.0, t_end, 200001)
    ss = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(a * np.sin(tt)), np.diff(b * np.cos(tt))))))
    t = np.interp(np.linspace(0.0, ss[-1], n), ss, tt)
    r, z = a * np.sin(t), b * np.cos(t)
    r[0] = 0.0
    q = np.sqrt(a**2 * np.cos(t) ** 2 + b**2 * np.sin(t) ** 2)
    kappa_s = a * b / q**3
    kappa_theta = b / (a * q)
    return r, z, kappa_s, kappa_theta


def observed_order(e_coarse, e_fine):
    return float(np.log2(e_coarse / e_fine))


def ctrl_c_default() -> None:
    """For subprocesses that the tests interrupt: Ctrl-C (SIGINT) raises KeyboardInterrupt in the
    child even when the test runner itself was started with SIGINT ignored (as a shell's
    background job is), which Python would otherwise pass on to the child."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def toml_value(v, custom=None) -> str:
    """A TOML value for ``v`` (bool, number with nan/inf, string, list, inline table); ``custom(v)``
    may spell values of the caller's own types (None: not one of them)."""
    import json
    import math

    if custom is not None:
        spelt = custom(v)
        if spelt is not None:
            return spelt
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v)))
    if isinstance(v, int):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x, custom) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {toml_value(x, custom)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def dump_toml(data: dict, custom=None) -> str:
    """Top-level keys, then one [table] per top-level table (deeper tables inline); keys quoted."""
    import json

    lines = [f"{json.dumps(k)} = {toml_value(v, custom)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, table in data.items():
        if isinstance(table, dict):
            lines += ["", f"[{json.dumps(name)}]"] + [f"{json.dumps(str(k))} = {toml_value(v, custom)}"
                                                     for k, v in table.items()]
    return "\n".join(lines) + "\n"


def cell_toml(width=0.5, nu=0.5, scale=1.0, turgor=1.0, scheme="spectral", points=9, numerics="", t_end=0.2,
              every=0.1) -> str:
    """The small cell the round-trip tests simulate and fit: a nondimensional hemisphere of radius 1
    with a Gaussian extensibility centred on the pole; ``numerics``: more lines of its [numerics]."""
    return f"""name = "cell"
units = "nondimensional"

[cell]
shape = "hemisphere"
radius = 1.0
turgor = {turgor}
wall_thickness = 0.05

[wall]
extensibility = {{ profile = "gaussian", scale = {scale}, center = 0.0, width = {width} }}
flow_coupling = {nu}

[numerics]
scheme = "{scheme}"
points = {points}
{numerics}
[stop]
t_end = {t_end}

[output]
every = {every}
"""


def plugin_cell_toml(name, extensibility, rules, t_end, top="", output=None) -> str:
    """The cell the plugin tests run (21 points, the default scheme): ``extensibility`` an inline
    table, ``rules`` the stopping rules' inline tables, ``top`` lines before [cell] (such as a
    ``plugins`` key) and ``output`` a last line (none when None)."""
    text = f"""
name = "{name}"
units = "nondimensional"
{top}
[cell]
shape = "hemisphere"
radius = 1.0
turgor = 1.0
wall_thickness = 0.05
[wall]
extensibility = {extensibility}
flow_coupling = 0.5
[numerics]
points = 21
[stop]
t_end = {t_end}
rules = [{rules}]
"""
    return text if output is None else text + f"{output}\n"


def dense_outline(r, z, points=400):
    """The outline (r, z) (pole first) as a smooth curve: a cubic spline in arc length through its
    points and their mirror images across the axis, at ``points`` arc lengths, the first on the axis."""
    from scipy.interpolate import CubicSpline

    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    spline = CubicSpline(np.concatenate((-s[4:0:-1], s)), np.column_stack((np.concatenate((-r[4:0:-1], r)),
                                                                            np.concatenate((z[4:0:-1], z)))),
                         axis=0)
    dense = spline(np.linspace(0.0, s[-1], points))
    dense[0, 0] = 0.0
    return dense


def run_quietly(tmp_path, path, *sets, name: str = "out"):
    """``tipcli run PATH --set ...`` in-process, no figures or progress: (result, summary.json)."""
    import json

    from typer.testing import CliRunner

    from tipcli.cli import app

    out = tmp_path / name
    args = ["run", str(path), "--out", str(out), "--no-plots", "--progress", "none"]
    for s in sets:
        args += ["--set", s]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    return res, json.loads((out / "summary.json").read_text())
