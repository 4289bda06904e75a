"""Wall-property profiles: functions of the position x = s / s_N along the growth zone.

s_N is the growth zone's current arc length: x = 0 is the pole and x = 1 the end of the
growth zone. When the boundary is fixed to the material the zone lengthens and a profile
stretches with it; the wall keeps the same properties relative to its growth zone. Every
built-in profile is registered with ``@register_profile``; plugins use the same table.

A profile class takes its parameters as keyword arguments (validated in ``__init__``,
raising ``ProfileError`` with the parameter's name) and returns values from ``__call__(x)``.
Profiles positioned away from the pole are mirrored about it so they stay smooth there.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np


class ProfileError(ValueError):
    """A profile's parameters are wrong; ``key`` names the offending parameter."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


PROFILES: dict[str, type] = {}


def register_profile(name: str) -> Callable[[type], type]:
    """Class decorator: make a profile available under ``name`` in scenarios."""

    def deco(cls: type) -> type:
        cls.profile_name = name
        PROFILES[name] = cls
        return cls

    return deco


def _number(params: dict, key: str, default=None, minimum=None, maximum=None, positive=False) -> float:
    if key not in params:
        if default is None:
            import difflib

            typo = difflib.get_close_matches(key, list(params), n=1)
            if typo:
                raise ProfileError(typo[0], f"unknown parameter '{typo[0]}'; did you mean '{key}'? "
                                            f"(the required parameter '{key}' is missing)")
            raise ProfileError(key, f"missing parameter '{key}'")
        return float(default)
    value = params.pop(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProfileError(key, f"'{key}' must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ProfileError(key, f"'{key}' must be finite")
    if positive and value <= 0:
        raise ProfileError(key, f"'{key}' must be positive, got {value:g}")
    if minimum is not None and value < minimum:
        raise ProfileError(key, f"'{key}' must be at least {minimum:g}, got {value:g}")
    if maximum is not None and value > maximum:
        raise ProfileError(key, f"'{key}' must be at most {maximum:g}, got {value:g}")
    return value


class Profile:
    """Base class: subclasses read their parameters in ``setup`` and implement ``values``."""

    profile_name = "abstract"
    needs_context = False

    def __init__(self, **params):
        params = dict(params)
        self.setup(params)
        if params:
            key = sorted(params)[0]
            raise ProfileError(key, f"unknown parameter '{key}' for profile '{self.profile_name}'")

    def setup(self, params: dict) -> None:  # pragma: no cover - overridden
        pass

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.values(np.asarray(x, dtype=float)), dtype=float), np.shape(x))

    def values(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError


@register_profile("constant")
class Constant(Profile):
    """value everywhere."""

    def setup(self, p):
        self.value = _number(p, "value")

    def values(self, x):
        return np.full(x.shape, self.value)


@register_profile("linear")
class Linear(Profile):
    """Straight line from ``at_pole`` (x = 0) to ``at_end`` (x = 1)."""

    def setup(self, p):
        self.at_pole = _number(p, "at_pole")
        self.at_end = _number(p, "at_end")

    def values(self, x):
        return self.at_pole + (self.at_end - self.at_pole) * x


@register_profile("power")
class Power(Profile):
    """offset + scale * x^exponent."""

    def setup(self, p):
        self.scale = _number(p, "scale")
        self.exponent = _number(p, "exponent", positive=True)
        self.offset = _number(p, "offset", 0.0)

    def values(self, x):
        return self.offset + self.scale * np.abs(x) ** self.exponent


@register_profile("gaussian")
class Gaussian(Profile):
    """offset + scale * bump of standard deviation ``width`` at ``center`` (mirrored at the pole)."""

    def setup(self, p):
        self.scale = _number(p, "scale")
        self.center = _number(p, "center", 0.0, minimum=0.0)
        self.width = _number(p, "width", positive=True)
        self.offset = _number(p, "offset", 0.0)

    def values(self, x):
        def g(u):
            with np.errstate(over="ignore"):  # a bump far from the grid underflows to 0
                return np.exp(-0.5 * np.square(np.asarray(u, dtype=float) / self.width))

        norm = 1.0 + g(2.0 * self.center)
        return self.offset + self.scale * (g(x - self.center) + g(x + self.center)) / norm


@register_profile("cos2")
class CosineSquared(Profile):
    """offset + scale * cos^2(pi (x - center) / (2 width)) within ``width`` of ``center``, 0 beyond."""

    def setup(self, p):
        self.scale = _number(p, "scale")
        self.center = _number(p, "center", 0.0, minimum=0.0)
        self.width = _number(p, "width", positive=True)
        self.offset = _number(p, "offset", 0.0)

    def _window(self, u):
        inside = np.abs(u) < self.width
        return np.where(inside, np.cos(0.5 * np.pi * u / self.width) ** 2, 0.0)

    def values(self, x):
        w = self._window(x - self.center)
        if self.center > 0:
            w = w + self._window(x + self.center)
        return self.offset + self.scale * w


@register_profile("sigmoid")
class Sigmoid(Profile):
    """Logistic step from ``at_pole`` to ``at_end`` centred at ``center`` with ``width``."""

    def setup(self, p):
        self.at_pole = _number(p, "at_pole")
        self.at_end = _number(p, "at_end")
        self.center = _number(p, "center", 0.5)
        self.width = _number(p, "width", positive=True)

    def values(self, x):
        return self.at_pole + (self.at_end - self.at_pole) / (1.0 + np.exp(-(x - self.center) / self.width))


@register_profile("table")
class Table(Profile):
    """Values read from a CSV with columns s,value (s in the scenario's length unit, measured
    on the initial growth zone, so x = s / s_N at the start), interpolated with a
    shape-preserving cubic (PCHIP). ``file`` is resolved relative to the scenario file.
    Beyond the table the end values hold."""

    needs_context = True

    def setup(self, p):
        if "file" not in p:
            raise ProfileError("file", "missing parameter 'file'")
        self.file = p.pop("file")
        if not isinstance(self.file, str):
            raise ProfileError("file", "'file' must be a path string")
        self.s = None
        self.v = None

    def bind(self, base_dir, growth_length: float) -> None:
        """Read the table (relative to ``base_dir``) and scale s by the growth zone length."""
        from .scenario.tables import read_table

        s, v = read_table(base_dir, self.file, ("s", "value"))
        self.s = s / growth_length
        self.v = v

    def values(self, x):
        if self.s is None:
            raise ProfileError("file", "table profile used before its file was read")
        from scipy.interpolate import PchipInterpolator

        if not hasattr(self, "_interp"):
            self._interp = PchipInterpolator(self.s, self.v, extrapolate=False)
        y = self._interp(np.clip(x, self.s[0], self.s[-1]))
        return y


class Precomputed(Profile):
    """A profile tabulated on a uniform grid of x in [0, 1] (built by the scenario layer)."""

    profile_name = "precomputed"

    def __init__(self, values: np.ndarray, label: str):
        self.table = np.asarray(values, dtype=float)
        self.label = label
        self.x = np.linspace(0.0, 1.0, len(self.table))

    def values(self, x):
        return np.interp(x, self.x, self.table)


# Context-dependent profiles: resolved by the scenario layer (they need the whole scenario).
@register_profile("steady-extensibility")
class SteadyExtensibility(Profile):
    """The extensibility that makes the analytic steady shape translate at ``tip_speed``
    (MODEL.md section 7); only for ``extensibility``."""

    needs_context = True

    def setup(self, p):
        self.tip_speed = p.pop("tip_speed", 1.0)

    def values(self, x):  # pragma: no cover - replaced by a Precomputed profile on load
        raise ProfileError("profile", "steady-extensibility must be resolved by the scenario loader")


@register_profile("fraction-of-min-effective")
class FractionOfMinEffective(Profile):
    """A uniform yield stress equal to ``fraction`` of the smallest effective stress on a
    stated shape: ``on = "initial"`` (the initial cell) or ``"steady"`` (the analytic steady
    state); only for ``yield_stress``."""

    needs_context = True

    def setup(self, p):
        self.fraction = _number(p, "fraction", minimum=0.0, maximum=1.0)
        self.on = p.pop("on", "initial")
        if self.on not in ("initial", "steady"):
            raise ProfileError("on", f"'on' must be \"initial\" or \"steady\", got {self.on!r}")

    def values(self, x):  # pragma: no cover - replaced on load
        raise ProfileError("profile", "fraction-of-min-effective must be resolved by the scenario loader")


def make_profile(spec: dict) -> Profile:
    """Build a profile from its table, e.g. {profile = "gaussian", scale = 1, width = 0.4}."""
    spec = dict(spec)
    name = spec.pop("profile", None)
    if name is None:
        raise ProfileError("profile", "missing 'profile' (the profile's name)")
    if not isinstance(name, str):
        raise ProfileError("profile", f"'profile' must be a profile name (a string), got {name!r}")
    if name not in PROFILES:
        import difflib

        close = difflib.get_close_matches(str(name), PROFILES, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ProfileError("profile", f"unknown profile '{name}'{hint} (known: {', '.join(sorted(PROFILES))})")
    return PROFILES[name](**spec)
