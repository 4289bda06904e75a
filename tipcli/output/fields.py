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


def dataset(profile: dict, history: dict, summary: dict):
    """The run as an xarray Dataset: the final profile's fields along ``s``, the history along
    ``t``; each variable's ``units`` (UDUNITS strings as summary.json's ``columns`` has them, "1":
    a pure number) and ``long_name`` in its attrs; the scenario and provenance (JSON) in the
    Dataset's attrs."""
    xr = require("xarray")
    data_vars, coords = {}, {}
    columns = summary.get("columns") or {}
    for table, values, dim in (("profile", profile, "s"), ("history", history, "t")):
        if dim not in values:  # a run that failed before its first state has no profile
            continue
        units = columns.get(f"{table}.csv") or {}
        names = LONG_NAMES[table]
        for name, array in values.items():
            attrs = {"units": units.get(name, ""), "long_name": names.get(name, name)}
            var = xr.Variable((dim,), np.asarray(array, dtype=float), attrs)
            (coords if name == dim else data_vars)[name] = var
    return xr.Dataset(data_vars, coords=coords, attrs=_attrs(summary))


def available() -> bool:
    """True where xarray can be imported (fields.nc is written)."""
    try:
        import xarray  # noqa: F401
    except ImportError:
        return False
    return True


def write_fields(folder: Path, profile: dict, history: dict, summary: dict) -> Optional[Path]:
    """Write ``fields.nc`` (the ``dataset``) into ``folder`` where xarray is installed; None where
    it is not. NetCDF 3 through SciPy: readable by ``xarray.open_dataset`` with no other library."""
    if not available():
        return None
    path = Path(folder) / FIELDS_FILE
    dataset(profile, history, summary).to_netcdf(path, engine="scipy", format="NETCDF3_64BIT")
    return path


def read_fields(path: Path) -> tuple[dict, dict]:
    """The profile and history arrays of a ``fields.nc`` (exactly the numbers the run held)."""
    xr = require("xarray")
    with xr.open_dataset(path, engine="scipy") as ds:
        ds.load()
        profile = {str(k): ds[k].values.astype(float) for k in ds.variables if ds[k].dims == ("s",)}
        history = {str(k): ds[k].values.astype(float) for k in ds.variables if ds[k].dims == ("t",)}
    return profile, history
