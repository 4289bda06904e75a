"""Wall-property profiles: functions of the position x = s / s_N along the growth zone.

s_N is the growth zone's current arc length: x = 0 is the pole and x = 1 the end of the
growth zone. When the boundary is fixed to the material the zone lengthens and a profile
stretches with it; the wall keeps the same properties relative to its growth zone.

Every built-in profile is registered with ``@register_profile`` and declares its typed
``parameters``; plugins use the same decorator and the same declarations. A profile's
``values`` takes ``(x)``, ``(x, t)`` or ``(x, t, shape)``: it sees the time and, read-only,
the current geometry (``Shape``) only when it asks for them, and a run re-evaluates it only
as often as that requires. Profiles positioned away from the pole are mirrored about it so
they stay smooth there.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

from ..core.model import shaped
from ..common.plugin_failures import PluginFailure, Running, failure
from .registry import Parameter, ParameterError, Registered, Registry, read_parameters, unknown_parameter


class ProfileError(ParameterError):
    """A profile's parameters are wrong; ``key`` names the offending parameter."""


PROFILES = Registry("profile")


def register_profile(name: str):
    """Class decorator: make a profile available under ``name`` in scenarios.

    Parameters
    ----------
    name : str
        The name a scenario gives as ``profile = "name"`` (unique among the profiles).

    Returns
    -------
    Callable[[type], type]
        The decorator: it registers a ``Profile`` subclass under ``name`` (setting its
        ``profile_name``) and returns the class unchanged otherwise.
    """
    return PROFILES.register(name, "profile_name")


@dataclass(frozen=True)
class Shape:
    """Read-only view of the current growth zone for profiles that depend on the shape.

    s: arc length (length unit), x = s / s_N, r, z, phi (rad), kappa_s, kappa_theta (1/length).
    """

    s: np.ndarray
    x: np.ndarray
    r: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    kappa_s: np.ndarray
    kappa_theta: np.ndarray
    growth_length: float

    @classmethod
    def from_geometry(cls, geom, s_grid) -> "Shape":
        arrays = {}
        for name in ("r", "z", "phi", "kappa_s", "kappa_theta"):
            a = np.array(getattr(geom, name), dtype=float)
            a.flags.writeable = False
            arrays[name] = a
        s = np.array(s_grid, dtype=float)
        x = s / s[-1]
        s.flags.writeable = False
        x.flags.writeable = False
        return cls(s=s, x=x, growth_length=float(s[-1]), **arrays)


class Profile(Registered):
    """Base class of profiles. Subclasses declare ``parameters`` (name -> Parameter) and
    implement ``values(x)``, ``values(x, t)`` or ``values(x, t, shape)``; ``setup`` may read
    parameters that need more than a type check."""

    profile_name = "abstract"
    entry_kind, name_attribute = "profile", "profile_name"
    parameters: dict = {}
    # The parameters that are values of the property the profile shapes, in its unit (an
    # extensibility's scale is in 1/(MPa min)); the others (positions along x, widths,
    # exponents) are pure numbers unless their Parameter declares a unit.
    property_valued: tuple = ("value", "scale", "offset", "at_pole", "at_end")
    needs_context = False
    uses_time = False
    uses_shape = False

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "values" in cls.__dict__:
            n = len(inspect.signature(cls.values).parameters) - 1
            cls.uses_time = n >= 2
            cls.uses_shape = n >= 3

    def __init__(self, **params):
        params = dict(params)
        owner = f"profile '{self.profile_name}'"
        try:
            for key, value in read_parameters(self.parameters, params, owner).items():
                setattr(self, key, value)
        except ParameterError as exc:
            raise ProfileError(exc.key, str(exc)) from None
        self.setup(params)
        if params:
            exc = unknown_parameter(params, self.parameters, owner)
            raise ProfileError(exc.key, str(exc))

    @classmethod
    def parameter_unit(cls, name: str, property_unit: str | None) -> str | None:
        """The unit kind of parameter ``name`` when the profile shapes a property whose unit
        kind is ``property_unit`` (None: a pure number)."""
        declared = cls.parameters.get(name)
        if declared is not None and declared.unit:
            return declared.unit
        return property_unit if name in cls.property_valued else None

    def setup(self, params: dict) -> None:
        """Read parameters beyond the declared ones (pop them from ``params``)."""

    def knots(self) -> tuple:
        """x = s / s_N (on the initial zone) of the places where the profile's curvature jumps by
        its construction, not found by sampling (a table's rows); () for none declared."""
        return ()

    def __call__(self, x, t: float = 0.0, shape: Shape | None = None) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self.source == "built-in":
            return shaped(self._values(x, t, shape), x.shape)
        # Plugin code: whatever it raises (sys.exit included) and whatever it returns is checked.
        label = self.display_name()
        try:
            with Running(label):
                v = self._values(x, t, shape)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            raise failure(label, exc, self.info()) from None
        return self._checked(v, x, label)

    def _values(self, x, t, shape):
        if self.uses_shape:
            return self.values(x, t, shape)
        if self.uses_time:
            return self.values(x, t)
        return self.values(x)

    def _checked(self, v, x: np.ndarray, label: str) -> np.ndarray:
        """A plugin's answer as floats shaped like x, or a PluginFailure that says, in words, why not."""
        want = (f"values() must return one number per point of x ({x.size} here) or a single number")
        if v is None:
            raise PluginFailure(f"{label} returned None; {want}", self.info())
        try:
            arr = np.asarray(v)
        except Exception:
            arr = np.asarray(None, dtype=object)
        kinds = {"b": "true/false values", "c": "complex numbers", "U": "text", "S": "bytes", "O": "Python objects",
                 "M": "dates", "m": "time spans", "V": "raw records"}
        if arr.dtype.kind not in "iuf":
            what = kinds.get(arr.dtype.kind, f"values of type {arr.dtype}")
            raise PluginFailure(f"{label} returned {what} ({type(v).__name__}), not real numbers; {want}", self.info())
        if arr.size == 1:
            return np.broadcast_to(arr.astype(float).reshape(()), x.shape)
        if arr.shape != x.shape:
            shape_text = "x".join(map(str, arr.shape))
            raise PluginFailure(f"{label} returned an array of shape {shape_text} ({arr.size} values) for "
                                f"{x.size} points; {want}", self.info())
        return arr.astype(float)

    def values(self, x):  # pragma: no cover - overridden
        raise NotImplementedError


def _check_profile_class(cls: type) -> str | None:
    n = len(inspect.signature(cls.values).parameters) - 1
    if n not in (1, 2, 3):
        return f"values() must take (self, x), (self, x, t) or (self, x, t, shape); it takes {n} argument(s) after self"
    return None


PROFILES.base, PROFILES.method, PROFILES.validate = Profile, "values", _check_profile_class


@register_profile("constant")
class Constant(Profile):
    """value everywhere."""

    parameters = {"value": Parameter(doc="the value")}

    def values(self, x):
        return np.full(x.shape, self.value)


@register_profile("linear")
class Linear(Profile):
    """Straight line from at_pole (x = 0) to at_end (x = 1)."""

    parameters = {"at_pole": Parameter(doc="value at the pole"), "at_end": Parameter(doc="value at s_N")}

    def values(self, x):
        return self.at_pole + (self.at_end - self.at_pole) * x


@register_profile("power")
class Power(Profile):
    """offset + scale * x^exponent."""

    parameters = {"scale": Parameter(), "exponent": Parameter(positive=True), "offset": Parameter(0.0)}

    def values(self, x):
        return self.offset + self.scale * np.abs(x) ** self.exponent


@register_profile("gaussian")
class Gaussian(Profile):
    """offset + scale * bump of standard deviation width at center (mirrored at the pole)."""

    parameters = {"scale": Parameter(), "center": Parameter(0.0, minimum=0.0), "width": Parameter(positive=True),
                  "offset": Parameter(0.0)}

    def values(self, x):
        def g(u):
            with np.errstate(over="ignore"):  # a bump far from the grid underflows to 0
                return np.exp(-0.5 * np.square(np.asarray(u, dtype=float) / self.width))

        norm = 1.0 + g(2.0 * self.center)
        return self.offset + self.scale * (g(x - self.center) + g(x + self.center)) / norm


@register_profile("cos2")
class CosineSquared(Profile):
    """offset + scale * cos^2(pi (x - center) / (2 width)) within width of center, 0 beyond."""

    parameters = {"scale": Parameter(), "center": Parameter(0.0, minimum=0.0), "width": Parameter(positive=True),
                  "offset": Parameter(0.0)}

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
    """Logistic step from at_pole to at_end centred at center with width."""

    parameters = {"at_pole": Parameter(), "at_end": Parameter(), "center": Parameter(0.5),
                  "width": Parameter(positive=True)}

    def values(self, x):
        with np.errstate(over="ignore"):
            return self.at_pole + (self.at_end - self.at_pole) / (1.0 + np.exp(-(x - self.center) / self.width))


@register_profile("table")
class Table(Profile):
    """Values from a CSV with columns s,value, interpolated by a shape-preserving cubic.

    s is in the scenario's length unit, measured on the initial growth zone (so x = s / s_N
    at the start); ``file`` is resolved relative to the scenario file; beyond the table the
    end values hold.
    """

    parameters = {"file": Parameter(kind="string", doc="CSV file with columns s,value")}
    needs_context = True

    def setup(self, p):
        self.s = None
        self.v = None

    def bind(self, base_dir, growth_length: float) -> None:
        """Read the table (relative to ``base_dir``) and scale s by the growth zone length."""
        from ..common.tables import read_table

        s, v = read_table(base_dir, self.file, ("s", "value"))
        self.s = s / growth_length
        self.v = v

    def knots(self) -> tuple:
        """The table's rows inside the zone (0 < x < 1): the shape-preserving cubic is continuous
        with its slope there, its curvature jumps (or its slope, where a row ends the table)."""
        if self.s is None:
            return ()
        return tuple(float(x) for x in self.s if 0.0 < x < 1.0)

    def values(self, x):
        if self.s is None:
            raise ProfileError("file", "table profile used before its file was read")
        from scipy.interpolate import PchipInterpolator

        if not hasattr(self, "_interp"):
            self._interp = PchipInterpolator(self.s, self.v, extrapolate=False)
        y = self._interp(np.clip(x, self.s[0], self.s[-1]))
        # PCHIP never overshoots the data; clamp away round-off below or above the table's range.
        return np.clip(y, self.v.min(), self.v.max())


class Precomputed(Profile):
    """A profile tabulated on a uniform grid of x in [0, 1] (built by the scenario layer), read
    between its points by a cubic spline mirrored at the pole (a property is even in s there):
    fourth order in the spacing, so that a table on the steady reference's grid is as accurate
    as the reference itself (linear interpolation would leave an error of about 1e-7)."""

    profile_name = "precomputed"

    def __init__(self, values: np.ndarray, label: str):
        self.table = np.asarray(values, dtype=float)
        self.label = label
        self.x = np.linspace(0.0, 1.0, len(self.table))
        self._spline = None

    def values(self, x):
        if self._spline is None:
            from ..core.geometry import even_spline

            self._spline = even_spline(self.x, self.table)
        # Within the table's range: where the table reaches a bound (an extensibility falling to
        # 0 at s_N) the cubic may overshoot it by round-off.
        return np.clip(self._spline(np.clip(x, 0.0, 1.0)), self.table.min(), self.table.max())


# Context-dependent profiles: resolved by the scenario layer (they need the whole scenario).
@register_profile("steady-extensibility")
class SteadyExtensibility(Profile):
    """Extensibility that makes the analytic steady shape translate at tip_speed (extensibility only)."""

    parameters = {"tip_speed": Parameter(1.0, doc="length/time; a number or a speed string")}
    needs_context = True

    def __init__(self, **params):
        # tip_speed may be a quantity string; the scenario layer converts it.
        self.tip_speed = params.pop("tip_speed", 1.0)
        if params:
            exc = unknown_parameter(params, self.parameters, "profile 'steady-extensibility'")
            raise ProfileError(exc.key, str(exc))

    def values(self, x):  # pragma: no cover - replaced by a Precomputed profile on load
        raise ProfileError("profile", "steady-extensibility must be resolved by the scenario loader")


@register_profile("fraction-of-min-effective")
class FractionOfMinEffective(Profile):
    """Uniform yield stress: fraction of the smallest effective stress on the initial or steady shape."""

    parameters = {"fraction": Parameter(minimum=0.0, maximum=1.0),
                  "on": Parameter("initial", kind="string", choices=("initial", "steady"))}
    needs_context = True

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
        raise ProfileError("profile", PROFILES.unknown(name))
    cls = PROFILES[name]
    try:
        with Running(cls.display_name()):
            return cls(**spec)
    except (ProfileError, KeyboardInterrupt):
        raise
    except BaseException as exc:  # a plugin's own validation failed, or its setup raised or exited
        if cls.source == "built-in":
            raise ProfileError("profile",
                               f"profile '{name}' rejected its parameters: {type(exc).__name__}: {exc}") from None
        raise ProfileError("profile",
                           "plugin error: " + str(failure(f"{cls.display_name()}, setting up,", exc))) from None
