"""fields.nc: a run's final profile along s and its history along t as a NetCDF file with CF-style
units and long names, written where xarray is installed (through SciPy's NetCDF 3 writer, so no
other library is needed). xarray is imported only inside these functions."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import numpy as np

FIELDS_FILE = "fields.nc"
EXTRA = "xarray"  # the optional dependency group: pip install "tipcli[xarray]"

# What each column of profile.csv and history.csv is (the Dataset's ``long_name`` attributes).
LONG_NAMES = {
    "profile": {
        "s": "arc length from the pole along the meridian",
        "r": "distance from the axis",
        "z": "axial position",
        "phi": "angle of the outward normal to the axis",
        "kappa_s": "meridional curvature",
        "kappa_theta": "circumferential curvature",
        "sigma_s": "meridional wall stress",
        "sigma_theta": "circumferential wall stress",
        "sigma_e": "effective wall stress",
        "eps_s": "meridional strain rate",
        "eps_theta": "circumferential strain rate",
        "v_s": "tangential wall velocity",
        "v_n": "normal wall velocity",
        "extensibility": "wall extensibility",
        "flow_coupling": "flow coupling",
        "yield_stress": "yield stress",
    },
    "history": {
        "step": "step number",
        "t": "time",
        "dt": "time step",
        "tip_z": "axial position of the tip",
        "tip_speed": "tip speed",
        "shape_change": "rms rate of change of the meridional curvature over its pole value",
        "growth_length": "arc length of the growth zone",
        "error_vs_analytic": "relative error of the meridional curvature against the analytic steady shape",
    },
}



def require(module: str):
    """Import pandas or xarray, or say which extra installs it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f"{module} is not installed: it is optional in tipcli; install it with "
                          f"pip install \"tipcli[{EXTRA}]\" (or pip install {module})") from None


def clean(value):
    """JSON-safe value: numpy scalars to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _json_attr(value) -> str:
    return json.dumps(clean(value))


def _attrs(summary: dict) -> dict:
    """The Dataset's attributes: how the run ended, the scenario and the provenance (as JSON text,
    which NetCDF attributes can hold)."""
    s = summary
    attrs = {"title": f"tipcli run of {(s.get('scenario') or {}).get('name', '?')}", "Conventions": "CF-1.8",
             "source": f"tipcli {s.get('tipcli_version', '?')}", "status": str(s.get("status", "")),
             "stop_reason": str(s.get("stop_reason") or ""), "scheme": str(s.get("scheme", ""))}
    for key in ("points", "steps", "t_end", "t_end_requested", "tip_speed", "tip_advance", "wall_seconds",
                "scenario_file"):
        value = s.get(key)
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, (int, float, str)) and not (isinstance(value, float) and not math.isfinite(value)):
            attrs[key] = value
    for key in ("units", "scenario", "provenance", "error_estimate"):
        if s.get(key) is not None:
            attrs[key] = _json_attr(s[key])
    return attrs


# whole: one Dataset built variable by variable, each optional table adding its own
def dataset(profile: dict, history: dict, summary: dict, fields: Optional[dict] = None):
    """The run as an xarray Dataset.

    - the fields of ``[output] fields`` over time on ``(t, s)``: ``t`` the output times, ``s`` the
      points along the meridian (pole first; its coordinate is the final state's arc length, and
      ``arc_length(t, s)`` each record's own, as the growth zone may lengthen);
    - the final profile's other columns (profile.csv) along ``s``;
    - the history (history.csv) along ``step``, its times in the coordinate ``t_step``.

    Each variable's ``units`` (UDUNITS strings as summary.json's ``columns`` has them, "1": a pure
    number) and ``long_name`` are in its attrs; the scenario and provenance (JSON) in the
    Dataset's attrs."""
    xr = require("xarray")
    data_vars, coords = {}, {}
    columns = summary.get("columns") or {}
    units = {**(columns.get("profile.csv") or {})}
    fields = fields or {}
    over_time = [k for k in fields if k not in ("t", "arc_length")]
    if "s" in profile:
        coords["s"] = xr.Variable(("s",), np.asarray(profile["s"], dtype=float), _var_attrs("profile", "s", units))
        for name, array in profile.items():
            if name != "s" and name not in over_time:
                data_vars[name] = xr.Variable(("s",), np.asarray(array, dtype=float),
                                              _var_attrs("profile", name, units))
    if over_time:
        t_unit = (columns.get("history.csv") or {}).get("t", "")
        coords["t"] = xr.Variable(("t",), np.asarray(fields["t"], dtype=float),
                                  {"units": t_unit, "long_name": "output time"})
        coords["arc_length"] = xr.Variable(("t", "s"), np.asarray(fields["arc_length"], dtype=float),
                                           {"units": units.get("s", ""),
                                            "long_name": "arc length from the pole of each point at each time"})
        if "s" not in coords or len(coords["s"]) != fields["arc_length"].shape[1]:  # points varied
            coords["s"] = xr.Variable(("s",), np.nanmax(fields["arc_length"], axis=0),
                                      _var_attrs("profile", "s", units))
        for name in over_time:
            attrs = _var_attrs("profile", name, units)
            attrs["long_name"] += " over time"
            data_vars[name] = xr.Variable(("t", "s"), np.asarray(fields[name], dtype=float), attrs)
    hist_units = columns.get("history.csv") or {}
    if "step" in history:
        coords["step"] = xr.Variable(("step",), np.asarray(history["step"]).astype(np.int64),
                                     _var_attrs("history", "step", hist_units))
        for name, array in history.items():
            if name == "step":
                continue
            attrs = _var_attrs("history", name, hist_units)
            if name == "t":
                attrs["long_name"] = "time of the recorded step"
                coords["t_step"] = xr.Variable(("step",), np.asarray(array, dtype=float), attrs)
            else:
                data_vars[name] = xr.Variable(("step",), np.asarray(array, dtype=float), attrs)
    return xr.Dataset(data_vars, coords=coords, attrs=_attrs(summary))


def _var_attrs(table: str, name: str, units: dict) -> dict:
    return {"units": units.get(name, ""), "long_name": LONG_NAMES[table].get(name, name)}


def available() -> bool:
    """True where xarray can be imported (fields.nc is written)."""
    try:
        import xarray  # noqa: F401
    except ImportError:
        return False
    return True


def write_fields(folder: Path, profile: dict, history: dict, summary: dict,
                 fields: Optional[dict] = None) -> Optional[Path]:
    """Write ``fields.nc`` (the ``dataset``) into ``folder`` where xarray is installed; None where
    it is not. NetCDF 3 through SciPy: readable by ``xarray.open_dataset`` with no other library."""
    if not available():
        return None
    path = Path(folder) / FIELDS_FILE
    dataset(profile, history, summary, fields).to_netcdf(path, engine="scipy", format="NETCDF3_64BIT")
    return path


def read_fields(path: Path) -> tuple[dict, dict, dict]:
    """The profile, history and fields over time of a ``fields.nc`` (exactly the numbers the run
    held), as ``tipcli.Result`` has them."""
    xr = require("xarray")
    with xr.open_dataset(path, engine="scipy") as ds:
        ds.load()
        over_time = [str(k) for k in ds.data_vars if ds[k].dims == ("t", "s")]
        fields = {}
        if over_time:
            fields = {"t": ds["t"].values.astype(float), "arc_length": ds["arc_length"].values.astype(float)}
            fields.update((k, ds[k].values.astype(float)) for k in over_time)
        profile = {str(k): ds[k].values.astype(float) for k in ds.variables if ds[k].dims == ("s",)}
        if over_time and "s" in profile:  # the final profile's recorded columns: the last record
            n = len(profile["s"])
            profile.update((k, fields[k][-1, :n].copy()) for k in over_time)
        history = {}
        if "step" in ds.variables:
            history["step"] = ds["step"].values.astype(float)
            history["t"] = ds["t_step"].values.astype(float)
            history.update((str(k), ds[k].values.astype(float)) for k in ds.data_vars if ds[k].dims == ("step",))
    return profile, history, fields
