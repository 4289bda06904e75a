"""Load a TOML scenario into a typed, validated ``Scenario``.

Every key is read through ``Section``, which checks its type and range, converts units,
fills defaults, records the resolved value and reports unknown keys with a suggestion.
"""
from __future__ import annotations

import copy
import difflib
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from ..common.names import check_name
from ..extensions.profiles import PROFILES, Profile, ProfileError, make_profile
from ..extensions.registry import Parameter, ParameterError
from ..extensions.schedule import Alternating, Factor, Phased, Static, TimeProfile
from ..common.errors import ScenarioError
from ..common.units import BASE, UnitError, Units, convert, unit_of

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SHAPES = ("hemisphere", "sphere", "ellipse", "table")
BOUNDARIES = ("follows-tip", "material")
UNIT_SYSTEMS = ("um-MPa-min", "nondimensional")
# Guards on what a scenario may contain: tables and arrays nested deeper than this are refused
# (no scenario key needs more than a few levels), and so are numbers whose magnitude lies
# outside [SMALLEST_NUMBER, LARGEST_NUMBER] (other than 0): their products, squares and unit
# conversions overflow or underflow in double precision.
MAX_NESTING = 32
LARGEST_NUMBER = 1e100
SMALLEST_NUMBER = 1e-100
MAX_POINTS = 2001            # the most numerics.points a scenario takes (every scheme; a scheme may take fewer)


class Section:
    """One TOML table being read: typed getters that record what they resolved."""

    def __init__(self, data: Any, path: str, file, physical: bool = True):
        self.file = file
        self.path = path
        self.physical = physical
        if not isinstance(data, dict):
            raise ScenarioError(file, path, f"'{path}' must be a table, got {type(data).__name__}")
        self.data = dict(data)
        self.seen: set[str] = set()
        self.resolved: dict[str, Any] = {}
        self.kinds: dict[str, Optional[str]] = {}  # dotted key -> the unit kind it was read in (None: a pure number)

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error(self, name: str, message: str) -> ScenarioError:
        return ScenarioError(self.file, self.key(name), message)

    def has(self, name: str) -> bool:
        return name in self.data

    def missing(self, name: str, what: str = "key") -> ScenarioError:
        """The error for a required ``name`` that is absent; points at a likely misspelling of it."""
        typo = difflib.get_close_matches(name, [k for k in self.data if k not in self.seen], n=1)
        if typo:
            return self.error(typo[0], f"unknown key '{typo[0]}'; did you mean '{name}'? "
                                       f"(the required {what} [{self.key(name)}] is missing)")
        if what == "section":
            return self.error(name, f"missing required section [{self.key(name)}]")
        return self.error(name, f"missing required key '{name}'")

    def raw(self, name: str, default: Any = None) -> Any:
        self.seen.add(name)
        return self.data.get(name, default)

    def _absent(self, name: str, default, required: bool):
        """The value of a key the table does not have: its default (recorded as resolved), or an
        error when it is required."""
        if required:
            raise self.missing(name)
        if default is not None:
            self.resolved[name] = default
        return default

    def number(self, name: str, default: Optional[float] = None, *, kind: Optional[str] = None,
               minimum: Optional[float] = None, maximum: Optional[float] = None, positive: bool = False,
               integer: bool = False, required: bool = False) -> Optional[float]:
        self.seen.add(name)
        self.kinds[self.key(name)] = kind
        if name not in self.data:
            return self._absent(name, default, required)
        value = self.data[name]
        if isinstance(value, str) and kind is not None:
            if not self.physical:
                try:
                    float(value)
                except ValueError:
                    raise self.error(name, f"'{name}' has a unit ({value!r}) but the scenario is "
                                           "nondimensional") from None
                raise self.error(name, f"'{name}' must be a number, not the text {value!r}: "
                                       f"{name} = {value.strip()}, without quotes")
            try:
                value = convert(value, kind)
            except UnitError as exc:
                raise self.error(name, str(exc)) from None
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            unit = f" (or a string with a {kind} unit)" if kind and self.physical else ""
            raise self.error(name, f"'{name}' must be a number{unit}, got {value!r}")
        # Type, finiteness and range: the same checks as profile and rule parameters.
        check = Parameter(kind="integer" if integer else "number", minimum=minimum, maximum=maximum,
                          positive=positive)
        try:
            value = check.read(name, value)
        except ParameterError as exc:
            raise self.error(name, str(exc)) from None
        problem = magnitude_problem(value)
        if problem:
            raise self.error(name, f"'{name}' = {value!r} {problem}")
        self.resolved[name] = value
        return value

    def string(self, name: str, default: Optional[str] = None, choices=None, required: bool = False) -> Optional[str]:
        self.seen.add(name)
        if name not in self.data:
            return self._absent(name, default, required)
        value = self.data[name]
        if not isinstance(value, str):
            raise self.error(name, f"'{name}' must be a string, got {value!r}")
        if choices is not None and value not in choices:
            close = difflib.get_close_matches(value, choices, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise self.error(name, f"'{name}' must be one of {', '.join(choices)}, got '{value}'{hint}")
        self.resolved[name] = value
        return value

    def section(self, name: str, required: bool = False) -> "Section":
        self.seen.add(name)
        if name not in self.data:
            if required:
                raise self.missing(name, "section")
            sub = Section({}, self.key(name), self.file, self.physical)
        else:
            sub = Section(self.data[name], self.key(name), self.file, self.physical)
        self.resolved[name] = sub.resolved
        sub.kinds = self.kinds
        return sub

    def finish(self) -> None:
        """Complain about keys nobody read."""
        unknown = [k for k in self.data if k not in self.seen]
        if unknown:
            k = unknown[0]
            close = difflib.get_close_matches(k, sorted(self.seen), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            known = ", ".join(sorted(self.seen))
            raise self.error(k, f"unknown key '{k}'{hint} (known here: {known})")


# ----------------------------------------------------------------------------- typed scenario


@dataclass
class CellSpec:
    shape: str
    radius: float
    aspect: float
    file: Optional[str]
    turgor: TimeProfile
    wall_thickness: float


@dataclass
class GrowthZoneSpec:
    arc_length: float
    boundary: str
    switches: list[tuple[float, str]]


@dataclass
class WallSpec:
    extensibility: TimeProfile
    flow_coupling: Optional[TimeProfile]
    yield_stress: Optional[TimeProfile]
    full: Optional[tuple[TimeProfile, TimeProfile, TimeProfile]]


def _option(key: str, doc: str) -> property:
    """A read-only attribute of NumericsSpec: the running scheme's option ``key`` (None where it has none)."""
    return property(lambda self: self.options.get(key), doc=doc)


@dataclass
class NumericsSpec:
    """[numerics]: the keys every scheme reads, and ``options``, the running scheme's own keys as it
    declares them (``Scheme.numerics``; None: unset, the scheme's default holds)."""

    scheme: str  # the scheme that runs ("auto" resolved)
    points: int
    scheme_reason: str = ""  # why this scheme runs (the scenario's choice, or what "auto" found)
    options: dict = field(default_factory=dict)  # the running scheme's options: key -> value
    given: tuple = ()  # the schemes' option keys the scenario sets (not "auto"), which "auto" went by
    accuracy: Optional[float] = None   # a requested error: the run picks points (and tolerance)
    max_seconds: Optional[float] = None    # wall-clock budget of the run (s); None: no limit
    max_memory_mb: Optional[float] = None  # memory budget (MiB); None: a share of the machine's memory
    points_given: bool = False  # numerics.points set by the scenario or an override (else tipcli's default)

    dt = _option("dt", "A fixed (or largest) time step; None: the scheme's own.")
    safety = _option("safety", "The fraction of its stable step an explicit scheme takes (None: a scheme without one).")
    tolerance = _option("tolerance", "The error tolerance of an error-controlled scheme (None: unset or none).")
    end_condition = _option("end_condition", "How the growth zone ends at s_N, for a scheme that reads it "
                                             "(None: its default).")


@dataclass
class StopSpec:
    t_end: float
    rules: list[dict]


@dataclass
class OutputSpec:
    every: float
    history_every: int
    outlines: bool
    reference_outline: Optional[str] = None  # CSV r,z next to the scenario; compared with the final outline
    max_mb: float = 1024.0  # the run's files (outline.csv, history.csv, ...) predicted larger are refused (MiB)
    fields: tuple = ()  # fields recorded along the meridian at every output time (tipcli.output.recording)


@dataclass
class Scenario:
    """A validated scenario: what ``tipcli.load`` returns, its values in the scenario's units.

    Parameters
    ----------
    name, description : str
        The scenario's name (its output folder's) and its one-line description.
    units : tipcli.common.units.Units
        The unit system ("um-MPa-min" or "nondimensional"; ``units["time"]`` is a kind's unit).
    cell, growth_zone, wall, numerics, stop, output
        The tables ``[cell]`` (shape, radius, turgor, wall thickness), ``[growth_zone]``,
        ``[wall]`` (the extensibility, flow coupling and yield stress as profiles),
        ``[numerics]`` (the scheme, resolved from "auto", with its options), ``[stop]`` and
        ``[output]``, typed and checked.
    file : pathlib.Path
        The TOML file it was read from (a dict scenario: a name for messages).
    resolved : dict
        The scenario as it runs, every default filled in and every quantity converted (what
        scenario.json records).
    sweep : dict
        The optional ``[sweep]`` table (``tipcli sweep``'s axes; a single run ignores it).
    overrides : tuple of str
        The ``--set`` values applied to the file, in order.
    unloaded_plugins : list
        Plugin files the scenario names that were not loaded (what was not checked).
    unit_kinds : dict
        Each dotted key read as a number ("cell.radius", "wall.extensibility.scale") -> the unit
        kind its reader took it in ("length", "extensibility"; None: a pure number);
        ``unit_of_key`` gives the unit.
    """

    name: str
    description: str
    units: Units  # the unit system (equal to its name, "um-MPa-min" or "nondimensional") and each kind's unit
    cell: CellSpec
    growth_zone: GrowthZoneSpec
    wall: WallSpec
    numerics: NumericsSpec
    stop: StopSpec
    output: OutputSpec
    file: Path
    resolved: dict = field(default_factory=dict)
    sweep: dict = field(default_factory=dict)
    overrides: tuple = ()  # the --set values applied to the file, in order
    unloaded_plugins: list = field(default_factory=list)  # what was not checked: plugin files not loaded
    unit_kinds: dict = field(default_factory=dict)  # dotted key -> the unit kind it was read in (None: a pure number)

    def __repr__(self) -> str:
        """One line (the dataclass's own repr is kilobytes): name, file, units, scheme, points,
        end time and the changed keys."""
        unit = self.unit("time")
        t_end = f"{self.stop.t_end:g}" if isinstance(self.stop.t_end, (int, float)) else str(self.stop.t_end)
        changed = f", set={list(self.overrides)!r}" if self.overrides else ""
        text = (f"<tipcli.Scenario {self.name!r} from {str(self.file)!r}: units {self.units}, scheme "
                f"{self.numerics.scheme}, {self.numerics.points} points, t_end {t_end}"
                f"{'' if unit == '1' else ' ' + unit}{changed}>")
        return text if len(text) < 990 else text[:985] + " ...>"

    @property
    def physical(self) -> bool:
        return self.units != "nondimensional"

    def unit(self, kind: str) -> str:
        """The label of a unit kind for outputs.

        Parameters
        ----------
        kind : str
            "length", "stress", "time" or "speed".

        Returns
        -------
        str
            Its unit ("um", "MPa", "min", "um/min"), or "1" in a nondimensional scenario.
        """
        return BASE[kind] if self.physical else "1"

    def unit_of_key(self, key: str) -> str:
        """The unit of the number at a dotted key, as the scenario's readers took it.

        Parameters
        ----------
        key : str
            A dotted key, e.g. "cell.radius" or "wall.extensibility.scale".

        Returns
        -------
        str
            Its unit in the scenario's units (e.g. "um", "1/(MPa min)"); "1" for a pure number, a
            key not read as a number, or any key of a nondimensional scenario.
        """
        kind = self.unit_kinds.get(key)
        return "1" if kind is None else unit_of(kind, self.units)


# ----------------------------------------------------------------------------- guards


def magnitude_problem(value) -> Optional[str]:
    """Why a number cannot be computed with (None when it can): too large or too small in
    magnitude for double precision to hold its squares and products."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value == 0:
        return None
    if not math.isfinite(value):
        return "is not finite"
    if abs(value) > LARGEST_NUMBER:
        return f"is too large to compute with (|value| must be at most {LARGEST_NUMBER:g})"
    if abs(value) < SMALLEST_NUMBER:
        return f"is too small to compute with (|value| must be 0 or at least {SMALLEST_NUMBER:g})"
    return None


def check_values(data: Any, file, path: str = "") -> None:
    """Refuse tables and arrays nested deeper than MAX_NESTING, naming the key.

    Iterative (an explicit stack), so a file nested thousands of levels deep is refused
    without a RecursionError. (The magnitude of the scenario's own numbers is checked where
    they are read; profile parameters may be extreme, since every value a profile returns is
    checked.)
    """
    stack = [(data, path, 0)]
    while stack:
        node, key, depth = stack.pop()
        if depth > MAX_NESTING:
            raise ScenarioError(file, key.split("[")[0] if key else "", f"tables or arrays are nested more than "
                                f"{MAX_NESTING} levels deep here; no scenario key needs that")
        if isinstance(node, dict):
            stack.extend((v, f"{key}.{k}" if key else str(k), depth + 1) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend((v, f"{key}[{i}]", depth + 1) for i, v in enumerate(node))


def read_scenario_data(path) -> dict:
    """The TOML data of the scenario file ``path``. A leading byte-order mark, which some editors
    write before UTF-8 text, is not part of it. Raises OSError, UnicodeDecodeError or
    tomllib.TOMLDecodeError for the caller to word."""
    return _parse_toml(Path(path).read_text(encoding="utf-8-sig"))


def _parse_toml(text: str):
    """tomllib.loads, with nesting too deep for the parser reported as a TOMLDecodeError."""
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise tomllib.TOMLDecodeError(f"tables or arrays are nested too deeply "
                                      f"(more than {MAX_NESTING} levels are refused)") from None


# ----------------------------------------------------------------------------- overrides


def _nesting(text: str) -> int:
    """The deepest bracket nesting in a TOML value (strings included: an upper bound)."""
    depth = deepest = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def apply_overrides(data: dict, overrides: list[str], file) -> dict:
    """Apply ``section.key=value`` overrides (value parsed as TOML, else taken as a string)."""
    data = copy.deepcopy(data)
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(file, item, f"--set needs section.key=value, got '{item}'")
        path, text = item.split("=", 1)
        path = path.strip()
        parts = [p for p in path.split(".") if p]
        if not parts:
            raise ScenarioError(file, path, "--set needs a key before '='")
        if text.count("[") + text.count("{") > MAX_NESTING and _nesting(text) > MAX_NESTING:
            raise ScenarioError(file, path, f"--set {path}: the value is nested more than {MAX_NESTING} levels "
                                            "deep; no scenario key needs that")
        try:
            value = _parse_toml(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        check_values(value, file, path)
        node = data
        for p in parts[:-1]:
            nxt = node.get(p)
            if nxt is None:
                nxt = node[p] = {}
            if not isinstance(nxt, dict):
                raise ScenarioError(file, path, f"--set {path}: '{p}' is not a table")
            node = nxt
        if isinstance(node.get(parts[-1]), dict) and not isinstance(value, dict):
            raise ScenarioError(file, path, f"--set {path}: that key is a table; set one of its keys instead")
        node[parts[-1]] = value
    return data


# ----------------------------------------------------------------------------- properties


def _factor(sec: Section) -> Optional[Factor]:
    if not sec.has("factor"):
        return None
    f = sec.section("factor")
    wave = f.string("wave", "sine", choices=("sine", "square"))
    period = f.number("period", kind="time", positive=True, required=True)
    amplitude = f.number("amplitude", required=True)
    mean = f.number("mean", 1.0)
    phase = f.number("phase", 0.0)
    f.finish()
    return Factor(wave=wave, period=period, amplitude=amplitude, mean=mean, phase=phase)


def _profile(spec: Any, key: str, file, allow_context: bool) -> Profile:
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        if not math.isfinite(spec):
            raise ScenarioError(file, key, f"'{key}' must be finite")
        problem = magnitude_problem(spec)
        if problem:
            raise ScenarioError(file, key, f"'{key}' = {spec!r} {problem}")
        return make_profile({"profile": "constant", "value": float(spec)})
    if not isinstance(spec, dict):
        raise ScenarioError(file, key, f"'{key}' must be a number or a profile table such as "
                                       "{ profile = \"constant\", value = 1.0 }")
    spec = dict(spec)
    if "profile" not in spec and "value" in spec:
        spec["profile"] = "constant"
    try:
        prof = make_profile(spec)
    except ProfileError as exc:
        sub = exc.key if exc.key != "profile" or "profile" in spec else "profile"
        raise ScenarioError(file, f"{key}.{sub}", str(exc)) from None
    if prof.needs_context and not allow_context and prof.profile_name != "table":
        raise ScenarioError(file, f"{key}.profile", f"profile '{prof.profile_name}' cannot be used for '{key}'")
    return prof


SCHEDULE_TIMES = ("at", "ramp", "every", "period")  # the time keys of phases, alternations and factors
SELF_READ = {"tip_speed": "speed"}  # quantities a profile reads itself (steady-extensibility), by unit kind


def _in_base_units(spec: Any) -> Any:
    """A property's table as scenario.json records it: every quantity string ("5 min", "1 um/min")
    converted to the scenario's units (the schedule's times, the profiles' declared parameters).
    A string that does not convert is kept as written: reading the property reports it."""
    if isinstance(spec, list):
        return [_in_base_units(v) for v in spec]
    if not isinstance(spec, dict):
        return spec
    name = spec.get("profile", "constant" if "value" in spec else None)
    declared = PROFILES[name].parameters if isinstance(name, str) and name in PROFILES else {}
    out = {}
    for key, value in spec.items():
        kind = "time" if key in SCHEDULE_TIMES else getattr(declared.get(key), "unit", None) or SELF_READ.get(key)
        if isinstance(value, str) and kind:
            try:
                value = convert(value, kind)
            except (UnitError, ValueError):
                pass
        out[key] = _in_base_units(value)
    return out


def _record_kinds(kinds: dict, key: str, spec: Any, kind: Optional[str]) -> None:
    """Record the unit kind of each number of a property's ``spec`` read at ``key``: a number
    is in the property's ``kind``; a profile's parameters as its class declares them."""
    if not isinstance(spec, dict):
        kinds[key] = kind
        return
    name = spec.get("profile", "constant" if "value" in spec else None)
    if isinstance(name, str) and name in PROFILES:
        cls = PROFILES[name]
        for par in (*cls.parameters, *(k for k in spec if k in SELF_READ)):
            kinds[f"{key}.{par}"] = SELF_READ.get(par) or cls.parameter_unit(par, kind)


def read_property(parent: Section, name: str, *, allow_context: bool = False, required: bool = False,
                  default: Any = None, kind: Optional[str] = None) -> Optional[TimeProfile]:
    """A property: a number, a profile table, or a table with ``phases`` or ``alternate``
    (each optionally with a periodic ``factor``); ``kind``: its unit kind (None: a pure number)."""
    parent.seen.add(name)
    if name not in parent.data:
        if required:
            raise parent.missing(name)
        if default is None:
            return None
        spec = default
    else:
        spec = parent.data[name]
    key = parent.key(name)
    file = parent.file
    _record_kinds(parent.kinds, key, spec, kind)
    parent.resolved[name] = _in_base_units(copy.deepcopy(spec)) if parent.physical else copy.deepcopy(spec)
    if isinstance(spec, dict) and ("phases" in spec or "alternate" in spec):
        sec = Section(spec, key, file, parent.physical)
        factor = _factor(sec)
        if sec.has("phases") and sec.has("alternate"):
            raise sec.error("phases", "give either 'phases' or 'alternate', not both")
        prop = _phased(sec, factor) if sec.has("phases") else _alternating(sec, factor)
        sec.finish()
        return prop
    factor = None
    if isinstance(spec, dict) and "factor" in spec:
        spec = dict(spec)
        fsec = Section({"factor": spec.pop("factor")}, key, file, parent.physical)
        factor = _factor(fsec)
    prof = _profile(spec, key, file, allow_context)
    return Static(prof, factor)


def _phased(sec: Section, factor: Optional[Factor]) -> Phased:
    """A property's ``phases``: profiles that take over at increasing times ``at`` (the first at 0),
    each blended in over its ``ramp``."""
    key, file = sec.path, sec.file
    phases = sec.raw("phases")
    if not isinstance(phases, list) or not phases:
        raise sec.error("phases", "'phases' must be a non-empty list of profile tables with 'at'")
    starts, ramps, profs = [], [], []
    for i, ph in enumerate(phases):
        pkey = f"{key}.phases[{i}]"
        if not isinstance(ph, dict):
            raise ScenarioError(file, pkey, "each phase must be a table")
        ph = dict(ph)
        psec = Section({k: ph.pop(k) for k in ("at", "ramp") if k in ph}, pkey, file, sec.physical)
        at = psec.number("at", 0.0 if i == 0 else None, kind="time", minimum=0.0, required=i > 0)
        ramp = psec.number("ramp", 0.0, kind="time", minimum=0.0)
        if starts and at <= starts[-1]:
            raise ScenarioError(file, f"{pkey}.at", "phase start times must increase")
        if i == 0 and at != 0.0:
            raise ScenarioError(file, f"{pkey}.at", "the first phase must start at t = 0")
        starts.append(at)
        ramps.append(ramp)
        profs.append(_profile(ph, pkey, file, False))
    return Phased(starts, ramps, profs, factor)


def _alternating(sec: Section, factor: Optional[Factor]) -> Alternating:
    """A property's ``alternate``: profiles that take turns, each held ``every``, blended over ``ramp``."""
    alt = sec.raw("alternate")
    if not isinstance(alt, list) or len(alt) < 2:
        raise sec.error("alternate", "'alternate' must list at least two profile tables")
    every = sec.number("every", kind="time", positive=True, required=True)
    ramp = sec.number("ramp", 0.0, kind="time", minimum=0.0)
    if ramp > every:
        raise sec.error("ramp", "'ramp' must not exceed 'every'")
    profs = [_profile(p, f"{sec.path}.alternate[{i}]", sec.file, False) for i, p in enumerate(alt)]
    return Alternating(profs, every, ramp, factor)


def _scalar_property(parent: Section, name: str, kind: str, required: bool) -> Optional[TimeProfile]:
    """Turgor and similar scalars: a number, a quantity string, or a time-varying table."""
    if parent.has(name) and isinstance(parent.data[name], str):
        value = parent.number(name, kind=kind, positive=True)
        return Static(make_profile({"profile": "constant", "value": value}))
    if parent.has(name) and isinstance(parent.data[name], (int, float)) and not isinstance(parent.data[name], bool):
        value = parent.number(name, kind=kind, positive=True)
        return Static(make_profile({"profile": "constant", "value": value}))
    prop = read_property(parent, name, required=required, kind=kind)
    if prop is not None:
        for p in prop.profiles():
            if p.profile_name != "constant":
                raise parent.error(name, f"'{name}' is one value at a time: use value = ... in each phase")
    return prop


# ----------------------------------------------------------------------------- loader


def load_scenario(path, overrides: Optional[list[str]] = None, trust_plugins: bool = True) -> Scenario:
    """Read, override and validate a scenario file; raises ScenarioError.

    The plugin files it names (``plugins``) are Python code: they are imported when
    ``trust_plugins``; otherwise they are only read, what they register stands in by name and
    ``Scenario.unloaded_plugins`` says what was not checked.
    """
    from ..common.tables import file_problem

    path = Path(path)
    problem = file_problem(path)
    if problem is not None:
        raise ScenarioError(path, "", f"scenario file {problem}")
    try:
        data = read_scenario_data(path)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(path, "", f"invalid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError(path, "", "the file is not UTF-8 text") from None
    check_values(data, path)
    data = apply_overrides(data, overrides or [], path)
    if trust_plugins:
        load_scenario_plugins(data, path)
        sc = parse_scenario(data, path)
    else:
        from ..extensions.loader import PluginError, unloaded

        files = [(item, (path.parent / item).resolve()) for item in scenario_plugin_files(data, path)]
        try:
            with unloaded(files) as notes:
                sc = parse_scenario(data, path)
        except PluginError as exc:
            raise ScenarioError(path, "plugins", str(exc)) from None
        sc.unloaded_plugins = notes
    sc.overrides = tuple(overrides or ())
    return sc


def scenario_plugin_files(data: dict, path: Path) -> list[str]:
    """The ``plugins`` list, checked; refused when plugins are disabled (TIPCLI_DISABLE_PLUGINS)."""
    items = data.get("plugins", [])
    if not isinstance(items, list) or not all(isinstance(i, str) for i in items):
        raise ScenarioError(path, "plugins", "'plugins' must be a list of plugin file paths (strings)")
    from ..extensions.loader import disabled_reason

    reason = disabled_reason()
    if items and reason:
        raise ScenarioError(path, "plugins", f"{reason}, but this scenario names plugin files "
                                             f"({', '.join(items)}), which are Python code: remove the "
                                             "'plugins' key or unset TIPCLI_DISABLE_PLUGINS to run them")
    return items


def load_scenario_plugins(data: dict, path: Path) -> list[str]:
    """Import the plugin files a scenario lists in ``plugins`` (relative to the scenario)."""
    items = scenario_plugin_files(data, path)
    from ..extensions.loader import PluginError, load_file

    sources = []
    for item in items:
        try:
            sources.append(load_file(item, relative_to=path.parent))
        except PluginError as exc:
            raise ScenarioError(path, "plugins", str(exc)) from None
    return sources


def parse_scenario(data: dict, path: Path) -> Scenario:
    """The typed scenario of TOML ``data`` read from ``path``: one reader per table."""
    check_values(data, path)
    top = Section(data, "", path)
    name, description, units = _read_top(top)
    cell = _read_cell(top.section("cell", required=True))
    growth_zone = _read_growth_zone(top.section("growth_zone"), cell)
    wall = _read_wall(top.section("wall", required=True))
    numerics = read_numerics(top.section("numerics"))
    stop = _read_stop(top.section("stop", required=True))
    output = _read_output(top.section("output"), stop.t_end)
    sweep = _sweep_table(top)
    top.finish()
    return Scenario(name=name, description=description, units=Units(units), cell=cell, growth_zone=growth_zone,
                    wall=wall, numerics=numerics, stop=stop, output=output, file=path, resolved=top.resolved,
                    sweep=sweep, unit_kinds=dict(top.kinds))


def _read_top(top: Section) -> tuple[str, str, str]:
    """The top-level keys: (name, description, units); sets whether the scenario is physical."""
    name = top.string("name", top.file.stem)
    bad_name = check_name(name, "scenario name")
    if bad_name:
        raise top.error("name", f"{bad_name}: the name becomes the folder runs/<name>/")
    description = top.string("description", "")
    units = top.string("units", "um-MPa-min", choices=UNIT_SYSTEMS)
    plugin_files = top.raw("plugins", [])
    if plugin_files:
        top.resolved["plugins"] = list(plugin_files)
    top.physical = units != "nondimensional"
    return name, description, units


def _read_cell(sec: Section) -> CellSpec:
    """[cell]: the initial shape, turgor and wall thickness."""
    shape = sec.string("shape", required=True, choices=SHAPES)
    radius = sec.number("radius", kind="length", positive=True, required=shape != "table")
    aspect = sec.number("aspect", 1.0, positive=True) if shape == "ellipse" else 1.0
    file = sec.string("file", required=True) if shape == "table" else None
    if shape == "ellipse" and not sec.has("aspect"):
        raise sec.error("aspect", "an ellipse needs 'aspect' (axial over radial semi-axis)")
    turgor = _scalar_property(sec, "turgor", "stress", required=True)
    thickness = sec.number("wall_thickness", kind="length", positive=True, required=True)
    sec.finish()
    if radius is not None and thickness >= radius:
        raise sec.error("wall_thickness", "the wall must be thinner than the cell radius (thin shell)")
    return CellSpec(shape=shape, radius=radius, aspect=aspect, file=file, turgor=turgor, wall_thickness=thickness)


def _read_growth_zone(gz: Section, cell: CellSpec) -> GrowthZoneSpec:
    """[growth_zone]: its arc length, boundary mode and the switches between modes."""
    shape, radius = cell.shape, cell.radius
    default_arc = None
    if shape in ("hemisphere", "ellipse") and radius is not None:
        default_arc = 0.5 * math.pi * radius
    arc = gz.number("arc_length", default_arc, kind="length", positive=True, required=default_arc is None)
    if shape == "sphere" and arc > math.pi * radius * (1 + 1e-9):
        raise gz.error("arc_length", f"the growth zone cannot be longer than the sphere's meridian "
                                     f"(pi * radius = {math.pi * radius:g})")
    boundary = gz.string("boundary", "follows-tip", choices=BOUNDARIES)
    raw_sw = gz.raw("switch", [])
    if not isinstance(raw_sw, list):
        raise gz.error("switch", "'switch' must be a list of { at = t, boundary = mode } tables")
    switches: list[tuple[float, str]] = []
    for i, item in enumerate(raw_sw):
        ssec = Section(item, f"growth_zone.switch[{i}]", gz.file, gz.physical)
        at = ssec.number("at", kind="time", minimum=0.0, required=True)
        mode = ssec.string("boundary", required=True, choices=BOUNDARIES)
        ssec.finish()
        if switches and at <= switches[-1][0]:
            raise ssec.error("at", "switch times must increase")
        switches.append((at, mode))
    gz.resolved["switch"] = [{"at": a, "boundary": m} for a, m in switches]
    gz.finish()
    return GrowthZoneSpec(arc_length=arc, boundary=boundary, switches=switches)


def _read_wall(sec: Section) -> WallSpec:
    """[wall]: extensibility, and a transversely isotropic (flow_coupling) or Hill (full) wall."""
    extensibility = read_property(sec, "extensibility", allow_context=True, required=True, kind="extensibility")
    _check_profile_kind(sec, "extensibility", extensibility, allowed_context=("steady-extensibility", "table"))
    full = flow = None
    if sec.has("full"):
        if sec.has("flow_coupling"):
            raise sec.error("full", "give either 'flow_coupling' (transverse wall) or 'full' (Hill F, G, H)")
        fsec = sec.section("full")
        full = tuple(read_property(fsec, c, required=True) for c in ("F", "G", "H"))
        fsec.finish()
    else:
        flow = read_property(sec, "flow_coupling", default=0.5)
        _check_profile_kind(sec, "flow_coupling", flow, allowed_context=("table",))
    yield_stress = read_property(sec, "yield_stress", allow_context=True, kind="stress")
    if yield_stress is not None:
        _check_profile_kind(sec, "yield_stress", yield_stress, allowed_context=("fraction-of-min-effective", "table"))
    sec.finish()
    return WallSpec(extensibility=extensibility, flow_coupling=flow, yield_stress=yield_stress, full=full)


def _read_stop(stop: Section) -> StopSpec:
    """[stop]: the end time and the stopping rules (read through the rule registry)."""
    from ..extensions.stopping import make_rule_spec

    t_end = stop.number("t_end", kind="time", positive=True, required=True)
    rules_raw = stop.raw("rules", [])
    if not isinstance(rules_raw, list):
        raise stop.error("rules", "'rules' must be a list of tables such as { rule = \"steady\", tolerance = 1e-3 }")
    rules = [make_rule_spec(item, f"stop.rules[{i}]", stop.file, stop.physical) for i, item in enumerate(rules_raw)]
    stop.resolved["rules"] = copy.deepcopy(rules)
    stop.finish()
    return StopSpec(t_end=t_end, rules=rules)


def _read_output(out: Section, t_end: float) -> OutputSpec:
    """[output]: what is recorded, how often, and the reference outline to compare with."""
    every = out.number("every", t_end / 10.0, kind="time", positive=True)
    history_every = out.number("history_every", 20, integer=True, minimum=1)
    outlines = out.raw("outlines", True)
    if not isinstance(outlines, bool):
        raise out.error("outlines", "'outlines' must be true or false")
    out.resolved["outlines"] = outlines
    max_mb = out.number("max_mb", 1024.0, positive=True)
    fields = _output_fields(out)
    reference = out.string("reference_outline")
    if reference is not None:
        from ..common.outlines import read_outline
        from ..common.tables import TableError

        try:
            read_outline(out.file.parent, reference)
        except TableError as exc:
            raise out.error("reference_outline", str(exc)) from None
    out.finish()
    return OutputSpec(every=every, history_every=history_every, outlines=outlines, reference_outline=reference,
                      max_mb=max_mb, fields=fields)


# ----------------------------------------------------------------------------- [numerics]


def read_numerics(num: Section) -> NumericsSpec:
    """[numerics]: the scheme (``auto`` resolved, ``schemes.choose_scheme``), the keys every
    scheme reads, and the running scheme's own options as it declares them (``Scheme.numerics``);
    a key only other schemes read is refused, naming the scheme that runs."""
    from ..extensions.schemes import SCHEMES, choose_scheme, scheme_options

    requested = _requested_scheme(num)
    declared = scheme_options()  # key -> the schemes that read it
    given = tuple(k for k in declared if num.has(k) and num.raw(k) != "auto")
    points_given = num.has("points")
    points = num.number("points", 41, integer=True, minimum=9, maximum=MAX_POINTS)
    try:
        scheme, scheme_reason = choose_scheme(requested, given, points)
    except ValueError:
        raise num.error(given[0], "no scheme reads all of " + ", ".join(f"numerics.{k}" for k in given)
                        + ": they are options of different schemes") from None
    num.resolved["scheme"] = scheme
    cls = SCHEMES[scheme]
    options = {key: _read_option(num, key, opt) for key, opt in cls.numerics.items()}
    for key in declared:
        if key in cls.numerics:
            continue
        num.seen.add(key)
        if num.has(key):
            raise num.error(key, _foreign_option(scheme, cls, key))
    if cls.max_points is not None and points > cls.max_points:
        raise num.error("points", f"scheme '{scheme}' takes at most {cls.max_points} points, got {points}")
    accuracy = num.number("accuracy", None, positive=True, maximum=0.1)
    max_seconds = num.number("max_seconds", None, positive=True)
    max_memory_mb = num.number("max_memory_mb", None, positive=True)
    num.finish()
    return NumericsSpec(scheme=scheme, points=points, scheme_reason=scheme_reason, options=options, given=given,
                        accuracy=accuracy, max_seconds=max_seconds, max_memory_mb=max_memory_mb,
                        points_given=points_given)


def _requested_scheme(num: Section) -> str:
    """numerics.scheme as written ("auto" by default), refused with the known names when unknown."""
    from ..extensions.schemes import AUTO, SCHEMES

    requested = num.string("scheme", AUTO)
    if requested not in SCHEMES and requested != AUTO:
        if requested in SCHEMES.broken:  # an installed scheme that failed to load: say why
            raise num.error("scheme", SCHEMES.unknown(requested))
        known = [AUTO, *SCHEMES]
        close = difflib.get_close_matches(requested, known, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise num.error("scheme", f"unknown scheme '{requested}'{hint} (known: {', '.join(known)})")
    return requested


def _foreign_option(scheme: str, cls, key: str) -> str:
    """Why a [numerics] key another scheme reads is refused for ``scheme``."""
    if key == "tolerance":
        return (f"'tolerance' is the error tolerance of an error-controlled scheme; scheme '{scheme}' has none: "
                f"its accuracy is set by 'points'")
    return f"scheme '{scheme}' does not use '{key}' (its options: {', '.join(cls.options)}); remove it"


def _read_option(num: Section, key: str, opt) -> Any:
    """One declared option (``core.scheme.Option``) of the running scheme, checked as it declares."""
    if opt.auto and num.raw(key, "auto") == "auto":
        num.resolved[key] = "auto"
        return None
    if opt.kind == "string":
        return num.string(key, opt.default, choices=opt.choices)
    raw = num.raw(key)
    if isinstance(raw, str) and not (opt.time and num.physical):
        if opt.auto:
            raise num.error(key, f"'{key}' must be a positive number or \"auto\", got {raw!r}")
        raise num.error(key, f"'{key}' must be a number, got {raw!r}")
    return num.number(key, opt.default, kind="time" if opt.time else None, minimum=opt.minimum, maximum=opt.maximum,
                      positive=opt.positive, integer=opt.kind == "integer")


def _output_fields(out: Section) -> tuple:
    """``[output] fields``: names of fields to record over time (tipcli.output.recording)."""
    from ..output.recording import DEFAULT_FIELDS, FIELDS, unknown_fields

    names = out.raw("fields", list(DEFAULT_FIELDS))
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise out.error("fields", "'fields' must be a list of field names, e.g. [\"kappa_s\", \"sigma_s\"]")
    bad = unknown_fields(names)
    if bad:
        raise out.error("fields", f"unknown field {bad[0]!r} (known: {', '.join(FIELDS)})")
    out.resolved["fields"] = list(dict.fromkeys(names))
    return tuple(dict.fromkeys(names))


def _sweep_table(top: Section) -> dict:
    """The optional [sweep] table (axes for ``tipcli sweep``; a single run ignores it).

    Returns {} or {"grid": {...}, "zip": {...}, "random": None | {"samples", "seed", "ranges"},
    "member_figures": bool}
    the axis values themselves are checked by ``tipcli.sweep.design``. The table is not part
    of ``resolved``: it does not describe one run.
    """
    if not top.has("sweep"):
        top.seen.add("sweep")
        return {}
    sec = Section(top.raw("sweep"), "sweep", top.file, top.physical)
    tables = {}
    for kind in ("grid", "zip"):
        value = sec.raw(kind, {})
        if not isinstance(value, dict):
            raise sec.error(kind, f"'{kind}' must be a table of key = [values], such as "
                                  f"{{ \"wall.flow_coupling\" = [0.2, 0.4] }}")
        tables[kind] = value
    tables["random"] = None
    if sec.has("random"):
        rnd = sec.section("random")
        samples = rnd.number("samples", integer=True, minimum=1, required=True)
        seed = rnd.number("seed", 0, integer=True, minimum=0)
        ranges = rnd.raw("ranges")
        if ranges is None:
            raise rnd.missing("ranges")
        if not isinstance(ranges, dict) or not ranges:
            raise rnd.error("ranges", "'ranges' must be a table of key = [low, high] or \"log:low:high\"")
        rnd.finish()
        tables["random"] = {"samples": samples, "seed": seed, "ranges": ranges}
    figures = sec.raw("member_figures", False)  # each member's PNGs (tables always)
    if not isinstance(figures, bool):
        raise sec.error("member_figures", "'member_figures' must be true or false")
    tables["member_figures"] = figures
    sec.finish()
    if not (tables["grid"] or tables["zip"] or tables["random"]):
        raise sec.error("grid", "the [sweep] table declares no axis: give grid, zip or random")
    return tables


def _check_profile_kind(sec: Section, name: str, prop: TimeProfile, allowed_context: tuple[str, ...]) -> None:
    for p in prop.profiles():
        if p.needs_context and p.profile_name not in allowed_context:
            raise sec.error(f"{name}.profile", f"profile '{p.profile_name}' cannot be used for '{name}'")
        if p.profile_name in ("steady-extensibility", "fraction-of-min-effective") and (
                not isinstance(prop, Static) or prop.factor is not None):
            raise sec.error(f"{name}.profile", f"profile '{p.profile_name}' cannot vary in time")


__all__ = ["Scenario", "load_scenario", "parse_scenario", "apply_overrides", "PROFILES"]
