"""A value given to a scenario key from Python (``overrides={"stop.t_end": 2.0}``) as a
scenario file holds it."""
from __future__ import annotations

import numbers
from typing import Any, Mapping

import numpy as np

from ..common.errors import ScenarioError


def plain_value(key: str, value: Any) -> Any:
    """``value`` as a scenario file holds it: a number (numpy scalars become Python ones), a
    string, a boolean, or a list or table of them; raises ScenarioError for anything else."""
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (list, tuple)):
        return [plain_value(key, item) for item in value]
    if isinstance(value, Mapping):
        out = {}
        for k, item in value.items():
            if not isinstance(k, str):
                raise ScenarioError("set", key, f"the table given for '{key}' has a key {k!r} that is not a string")
            out[k] = plain_value(f"{key}.{k}", item)
        return out
    kind = type(value).__name__
    raise ScenarioError("set", key, f"'{key}' is given a value of type {kind}; a scenario value is a number, "
                                    "a string, a boolean, or a list or table of them")
