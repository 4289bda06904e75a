"""Turn a validated ``Scenario`` into the core's objects: outline, model, stepper, reference.

Only the stages the scenario declares are assembled; ``describe_pipeline`` lists them.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from dataclasses import fields as dataclass_fields
from typing import Optional

import numpy as np

from ..core import shapes
from ..core.model import Field, GrowthModel, PropertyFailure, shaped
from ..core.nonsmooth import outline_places
from ..core.steady import SteadyShape, SteadyStateError, steady_extensibility, steady_shape
from ..core.scheme import FOLLOW_TIP, MATERIAL, CellState, Scheme
from ..common.plugin_failures import PluginFailure
from ..extensions.schemes import (SCHEMES, reconsider_auto, scheme_after_limit, switch_after_limit,
                                  switch_after_places)
from ..extensions.profiles import FractionOfMinEffective, Precomputed, SteadyExtensibility, Shape, Table
from ..extensions.schedule import Alternating, Phased, Static, TimeProfile
from .budget import (MAX_OUTLINE_POINTS, RunBudget, WorkEstimate, default_memory_budget, predict_outline_points,
                      predict_work, refuse_or_note)
from ..common.errors import ScenarioError
from . import limits
from .load import Scenario
from ..common.tables import TableError, read_table
from ..common.units import nondimensional_note, with_unit

BOUNDARY = {"follows-tip": FOLLOW_TIP, "material": MATERIAL}
STEADY_POINTS = 4001


@dataclass
class BuiltScenario:
    """Everything a run needs, in the scenario's units."""

    scenario: Scenario
    model: GrowthModel
    state: CellState
    stepper: Scheme
    reference: Optional[SteadyShape]
    effects: list[str]
    notes: list[str] = field(default_factory=list)
    fields: dict = field(default_factory=dict)
    cautions: list[str] = field(default_factory=list)  # the notes that qualify the answer (also in notes)
    budget: Optional[RunBudget] = None   # wall-clock and memory budget (tipcli.scenario.budget)
    work: Optional[WorkEstimate] = None  # the work predicted before the run
    initial_places: list = field(default_factory=list)  # the initial outline's own (nonsmooth.outline_places)
    fell_back: str = ""  # why the run was made again on another scheme (rebuild_after_limit), or ""

    def error_vs_analytic(self, s: np.ndarray, kappa_s: np.ndarray) -> Optional[float]:
        """rms(kappa_s - analytic) / analytic pole curvature, when there is a reference."""
        if self.reference is None:
            return None
        diff = kappa_s - self.reference.curvature_at(s)
        return float(np.sqrt(np.mean(diff**2)) / self.reference.kappa_s[0])


# What a build makes of the cell's shape alone (its outlines at each resolution asked for, the
# fine initial shape and its samples), kept for the last few shapes: a fit builds the same shape
# again for every run whose free keys leave it as it is (a Jacobian's columns of the wall's keys).
# Named by every value it is made of; a table outline is read from its file at every build.
_SHAPES: dict = {}
_SHAPES_KEPT = 4


def shape_key(sc: Scenario) -> Optional[tuple]:
    """The values the initial outline is made of (None for a table outline: not kept)."""
    c = sc.cell
    if c.shape not in ("hemisphere", "ellipse", "sphere"):
        return None
    return tuple(None if v is None else float(v) for v in (c.radius, c.aspect, sc.growth_zone.arc_length)) + (c.shape,)


def _kept_shape(sc: Scenario) -> Optional[dict]:
    """The kept pieces of ``sc``'s shape (a dict, filled as they are made), or None (not kept)."""
    key = shape_key(sc)
    if key is None:
        return None
    kept = _SHAPES.get(key)
    if kept is None:
        if len(_SHAPES) >= _SHAPES_KEPT:
            _SHAPES.pop(next(iter(_SHAPES)))
        kept = _SHAPES[key] = {}
    return kept


def _read_only(*arrays) -> None:
    for a in arrays:
        a.flags.writeable = False


def initial_outline(sc: Scenario, points: Optional[int] = None) -> shapes.Outline:
    """The initial outline at ``points`` (default the scenario's) points of the growth zone; kept
    with its shape (read-only) and given again while the shape's values stay the same."""
    n = sc.numerics.points if points is None else points
    kept = _kept_shape(sc)
    if kept is None:
        return _make_outline(sc, n)
    hit = kept.get(("outline", n))
    if hit is None:
        hit = kept[("outline", n)] = _make_outline(sc, n)
        _read_only(hit.r, hit.z, hit.shank_r, hit.shank_z)
    return hit


def _make_outline(sc: Scenario, n: int) -> shapes.Outline:
    c = sc.cell
    arc = sc.growth_zone.arc_length
    try:
        if c.shape == "hemisphere":
            return shapes.hemisphere_tip(c.radius, arc, n)
        if c.shape == "ellipse":
            return shapes.ellipse_tip(arc, c.aspect, n)
        if c.shape == "sphere":
            return shapes.sphere(c.radius, arc, n)
        try:
            r, z = read_table(sc.file.parent, c.file, ("r", "z"), sorted_by=False)
        except TableError as exc:
            raise ScenarioError(sc.file, "cell.file", str(exc)) from None
        return shapes.from_table(r, z, arc, n)
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        key = "growth_zone.arc_length" if "arc length" in str(exc) else (
            "cell.file" if c.shape == "table" else "cell.shape")
        raise ScenarioError(sc.file, key, str(exc)) from None


def _bind_tables(sc: Scenario, prop: Optional[TimeProfile], key: str) -> None:
    if prop is None:
        return
    for p in prop.profiles():
        if isinstance(p, Table):
            try:
                p.bind(sc.file.parent, sc.growth_zone.arc_length)
            except TableError as exc:
                raise ScenarioError(sc.file, f"{key}.file", str(exc)) from None
            limits.check_magnitude(sc.file, f"{key}.file", p.v, f"the values of table file '{p.file}'")


class PluginPropertyFailure(PropertyFailure):
    """A plugin profile failed during the run (raised, exited, returned the wrong shape or type);
    ``plugin`` says which and where."""

    def __init__(self, what: str, time: float, plugin: dict):
        self.plugin = plugin
        super().__init__(what, time)


def _label(prop: TimeProfile) -> str:
    names = []
    for p in prop.profiles():
        src = getattr(p, "source", "built-in")
        names.append(f"'{p.profile_name}'" + ("" if src == "built-in" else f" ({src})"))
    return "profile " + " / ".join(dict.fromkeys(names))


def _field(prop: TimeProfile, name: str, key: str = "", minimum=None, maximum=None) -> Field:
    """Profiles are laid over the current growth zone: x = s / s_N (s_N grows in material mode).

    Every value is checked before the model sees it: right shape, finite and in range; a
    profile that raises is contained. Failures stop the run with a diagnosis naming the key
    and the profile (and its plugin).
    """
    key = key or name
    wants_shape = any(p.uses_shape for p in prop.profiles())

    def fn(s, t, s_n, geom=None):
        s = np.asarray(s, dtype=float)
        x = s / s_n
        shape = Shape.from_geometry(geom, s) if (wants_shape and geom is not None) else None
        try:
            v = np.asarray(prop(x, t, shape), dtype=float)
        except PropertyFailure:
            raise
        except PluginFailure as exc:
            raise PluginPropertyFailure(f"{key}: plugin error: {exc}", t, exc.info) from None
        except Exception as exc:
            raise PropertyFailure(f"{key}: {_label(prop)} raised {type(exc).__name__}: {exc}", t) from None
        if v.shape not in ((), x.shape):
            raise PropertyFailure(f"{key}: {_label(prop)} returned an array of shape {v.shape}, "
                                  f"expected {x.shape}", t)
        v = shaped(v, x.shape)
        if not np.isfinite(v).all():
            i = int(np.argmax(~np.isfinite(v)))
            raise PropertyFailure(f"{key}: {_label(prop)} returned a non-finite value", t, float(s[i]))
        if minimum is not None and (v < minimum).any():
            i = int(np.argmin(v))
            raise PropertyFailure(f"{key}: {_label(prop)} returned {v[i]:.4g}, below the allowed "
                                  f"minimum {minimum:g}", t, float(s[i]))
        if maximum is not None and (v >= maximum).any():
            i = int(np.argmax(v))
            raise PropertyFailure(f"{key}: {_label(prop)} returned {v[i]:.4g}, outside the allowed range "
                                  f"(must stay below {maximum:g})", t, float(s[i]))
        return v

    return Field(fn, time_constant=prop.time_constant, name=name, breakpoints=breakpoints(prop),
                 uses_shape=wants_shape, knots=knots(prop))


def knots(prop: TimeProfile) -> tuple:
    """The x of ``Field.knots``: a built-in profile's own (``Profile.knots``) where it is the
    property's one profile and does not change in time, else ()."""
    parts = list(prop.profiles())
    if not prop.time_constant or len(parts) != 1 or getattr(parts[0], "source", "built-in") != "built-in":
        return ()
    return tuple(parts[0].knots())


def breakpoints(prop: TimeProfile) -> tuple:
    """The times at which a property changes abruptly, as ``Field.breakpoints`` declares them: a
    phase's start and the end of its ramp; ("every", period, ramp) for alternation; ("every",
    half period, 0, shift) for a square-wave factor."""
    out: list = []
    if isinstance(prop, Phased):
        for start, ramp in zip(prop.starts, prop.ramps):
            out += [start, start + ramp] if ramp > 0 else [start]
    if isinstance(prop, Alternating):
        out.append(("every", float(prop.every), float(prop.ramp)))
    factor = prop.factor
    if factor is not None and factor.wave == "square":
        out.append(("every", 0.5 * factor.period, 0.0, -factor.phase * factor.period / (2 * math.pi)))
    return tuple(out)


def build(sc: Scenario) -> BuiltScenario:
    """Assemble the run for scenario ``sc`` (raises ScenarioError for inconsistent settings).

    ``sc`` itself is left as it is: the scenario that runs (auto's final choice of scheme, an
    extensibility computed for a steady shape) is ``BuiltScenario.scenario``, a copy."""
    sc = _own_copy(sc)
    _bind_all_tables(sc)
    limits.check_factors(sc)
    table = _outline_table(sc)
    limits.check_growth_zone(sc, table)
    error_controlled = SCHEMES[sc.numerics.scheme].error_controlled
    _check_outline_size(sc, max(1001, sc.numerics.points) if error_controlled else sc.numerics.points, table)
    outline = initial_outline(sc)
    x = np.linspace(0.0, 1.0, sc.numerics.points)
    fine_shape = _InitialShape.of(sc)
    initial_shape = _checked_initial_shape(sc, outline, fine_shape, x, table)
    cautions = limits.check_wall(sc, x, np.linspace(0.0, sc.stop.t_end, 41), initial_shape, error_controlled)
    notes: list[str] = list(cautions)
    model, reference = _assemble_model(sc, fine_shape, notes)
    dome = limits.dome_junction(sc, fine_shape.at(), table)
    junction = limits.dome_junction_notes(dome)
    notes.extend(junction)
    cautions.extend(junction)
    initial_places = outline_places([dome[0]] if dome else [], float(sc.growth_zone.arc_length))
    state = CellState.from_outline(outline)
    boundary = BOUNDARY[sc.growth_zone.boundary]
    if state.closed and boundary == FOLLOW_TIP:
        raise ScenarioError(sc.file, "growth_zone.boundary",
                            "a growth zone covering the whole sphere needs boundary = \"material\"")

    def fallback_accepts() -> bool:
        try:
            limits.check_wall(sc, x, np.linspace(0.0, sc.stop.t_end, 41), initial_shape, False)
        except ScenarioError:
            return False
        return True

    reconsider_auto(sc, model, state, fallback_accepts)  # "auto" where the solution is not smooth
    stepper = _make_stepper(sc, model, state, boundary)
    fields = {"extensibility": model.extensibility, "flow_coupling": model.flow_coupling,
              "yield_stress": model.yield_stress}
    memory = (int(sc.numerics.max_memory_mb * 2**20) if sc.numerics.max_memory_mb is not None
              else default_memory_budget())
    work = _predict(sc, stepper, len(state.r) + len(state.shank_r), memory)
    notes.extend(work.notes)
    cautions.extend(work.notes)
    built = BuiltScenario(scenario=sc, model=model, state=state, stepper=stepper, reference=reference,
                          effects=[], notes=notes, fields=fields, cautions=cautions,
                          budget=RunBudget(seconds=sc.numerics.max_seconds, memory=memory), work=work,
                          initial_places=initial_places)
    built.effects = describe_pipeline(built)
    return built


def rebuild_after_places(built: BuiltScenario, where: str) -> str:
    """As ``rebuild_after_limit``, where ``auto``'s spectral run ended with a yield front or jump
    inside the zone that it does not resolve (``extensions.schemes.yield_places_unresolved``;
    ``where`` describes it)."""
    name = scheme_after_limit(built.scenario)
    if not name:
        return ""
    sc = _own_copy(built.scenario)
    switch_after_places(sc, name, where)
    return _rebuilt(built, sc, name)


def rebuild_after_limit(built: BuiltScenario, what: str, time_text: str) -> str:
    """Where ``auto`` chose ``built``'s scheme and it stopped at a limit of its own
    discretisation (``what``, at ``time_text``): rebuild ``built`` in place, from the scenario's
    start, on the scheme ``auto`` falls back to, and return that scheme's name; "" where there is
    none or it refuses the scenario (``built`` is then as it was)."""
    name = scheme_after_limit(built.scenario)
    if not name:
        return ""
    sc = _own_copy(built.scenario)
    switch_after_limit(sc, name, what, time_text)
    return _rebuilt(built, sc, name)


def _rebuilt(built: BuiltScenario, sc: Scenario, name: str) -> str:
    """``built`` rebuilt in place from ``sc`` (switched to ``name``); "" where ``sc`` is refused."""
    try:
        again = build(sc)
    except ScenarioError:
        return ""
    again.notes.insert(0, sc.numerics.scheme_reason)
    again.fell_back = sc.numerics.scheme_reason
    if built.budget is not None and again.budget is not None:  # the budget bounds the command: both runs
        again.budget.carry(built.budget)
    for f in dataclass_fields(BuiltScenario):
        setattr(built, f.name, getattr(again, f.name))
    return name


def _own_copy(sc: Scenario) -> Scenario:
    """A copy of ``sc`` that building may change (its numerics, resolved record and wall) without
    changing the caller's scenario; the property profiles themselves are shared."""
    numerics = replace(sc.numerics, options=dict(sc.numerics.options))
    return replace(sc, numerics=numerics, wall=replace(sc.wall), resolved=copy.deepcopy(sc.resolved))


def _bind_all_tables(sc: Scenario) -> None:
    """Read the table files of every table profile (relative to the scenario)."""
    w = sc.wall
    for key, prop in (("wall.extensibility", w.extensibility), ("wall.flow_coupling", w.flow_coupling),
                      ("wall.yield_stress", w.yield_stress), ("cell.turgor", sc.cell.turgor)):
        _bind_tables(sc, prop, key)
    if w.full is not None:
        for key, prop in zip("FGH", w.full):
            _bind_tables(sc, prop, f"wall.full.{key}")


def _checked_initial_shape(sc: Scenario, outline, fine_shape: "_InitialShape", x: np.ndarray, table) -> Shape:
    """The initial shape the profiles see at x, once the outline's resolution, the properties'
    ranges and the stress scale are checked (ScenarioError otherwise)."""
    from ..core.geometry import geometry as _grid_geometry

    start = fine_shape.at(x)
    # Resolution is a property of the run's own points: their three-point curvature, which a
    # corner in a table outline (resolved or not by the grid) does not make unbounded.
    limits.check_resolution(sc, _grid_geometry(outline.r, outline.z, outline.closed))
    initial_shape = Shape.from_geometry(start, start.s)
    _check_ranges(sc, x, initial_shape)
    limits.check_stress_scale(sc, table)
    return initial_shape


def _assemble_model(sc: Scenario, fine_shape: "_InitialShape",
                    notes: list) -> tuple[GrowthModel, Optional[SteadyShape]]:
    """The growth model of the scenario's properties and its analytic steady reference (or None);
    appends what it decided (a yield stress, a computed extensibility) to ``notes``."""
    w = sc.wall
    turgor_prop = sc.cell.turgor
    if turgor_prop.time_constant:  # evaluated once, not at every right-hand side
        pressure = float(turgor_prop(np.zeros(1), 0.0)[0])

        def turgor(t):
            return pressure
    else:
        def turgor(t):
            return float(turgor_prop(np.zeros(1), t)[0])
    flow = (_field(w.flow_coupling, "flow_coupling", "wall.flow_coupling", None, 1.0)
            if w.flow_coupling is not None else None)
    hill = tuple(_field(p, n, f"wall.full.{n}") for p, n in zip(w.full, "FGH")) if w.full is not None else None
    model = GrowthModel(extensibility=lambda s, t, sn: 0.0, flow_coupling=flow, hill=hill, yield_stress=None,
                        turgor=turgor, thickness=sc.cell.wall_thickness)
    ext_profile = w.extensibility.profiles()[0]
    yield_profile = w.yield_stress.profiles()[0] if w.yield_stress is not None else None
    needs_steady = isinstance(ext_profile, SteadyExtensibility) or (
        isinstance(yield_profile, FractionOfMinEffective) and yield_profile.on == "steady")
    reference = _steady_reference(sc) if needs_steady else None
    if w.yield_stress is not None:
        model.yield_stress = _yield_field(sc, model, fine_shape, reference, notes)
    if isinstance(ext_profile, SteadyExtensibility):
        w.extensibility = _steady_extensibility(sc, model, reference, ext_profile)
        notes.append("extensibility built so the analytic steady shape translates at "
                     f"{with_unit(_tip_speed(sc, ext_profile), 'speed', sc.units)}{nondimensional_note(sc.units)}")
    model.extensibility = _field(w.extensibility, "extensibility", "wall.extensibility", 0.0)
    return model, reference


def _yield_field(sc: Scenario, model: GrowthModel, fine_shape: "_InitialShape", reference, notes: list) -> Field:
    """The yield stress: a profile, or a fraction of the least effective stress on a shape."""
    prop = sc.wall.yield_stress
    profile = prop.profiles()[0]
    if not isinstance(profile, FractionOfMinEffective):
        return _field(prop, "yield_stress", "wall.yield_stress", 0.0)
    sigma_y = _yield_fraction(fine_shape, model, reference, profile)
    unit = f" {sc.unit('stress')}" if sc.physical else ""
    notes.append(f"yield stress = {profile.fraction:g} x min effective stress on the "
                 f"{profile.on} shape = {sigma_y:.6g}{unit}")
    return Field(lambda s, t, sn, geom=None: np.full(np.shape(s), sigma_y), True, "yield_stress")


def _steady_extensibility(sc: Scenario, model: GrowthModel, reference: SteadyShape, prof) -> Static:
    """The extensibility under which the analytic steady shape translates at the profile's tip speed."""
    speed = _tip_speed(sc, prof)
    ys = 0.0
    if model.yield_stress is not None:
        ys = np.asarray(model.yield_stress(reference.s, 0.0, reference.growth_length), dtype=float)
    try:
        steady_table = steady_extensibility(reference, speed, model.turgor(0.0), sc.cell.wall_thickness, ys)
    except SteadyStateError as exc:
        raise ScenarioError(sc.file, "wall.extensibility", str(exc)) from None
    return Static(Precomputed(steady_table, f"steady-extensibility (tip speed {with_unit(speed, 'speed', sc.units)})"))


def _make_stepper(sc: Scenario, model: GrowthModel, state: CellState, boundary: str) -> Scheme:
    """The scheme that runs, given the scenario's values of the options it declares."""
    cls = SCHEMES[sc.numerics.scheme]
    kwargs = {k: v for k, v in sc.numerics.options.items() if k in cls.numerics and v is not None}
    if cls.takes("initial"):
        # A scheme that reads the initial shape between its points gets it finely sampled.
        kwargs["initial"] = initial_outline(sc, points=max(1001, sc.numerics.points))
    if cls.takes("horizon"):  # a scheme that follows what the profiles do over the run
        kwargs["horizon"] = sc.stop.t_end
    try:
        return cls(model, state, boundary=boundary, **kwargs)
    except ValueError as exc:
        raise ScenarioError(sc.file, getattr(exc, "key", "numerics.scheme"), str(exc)) from None


def _outline_table(sc: Scenario):
    """The (r, z) points of a table outline, checked as an outline (None for other shapes)."""
    if sc.cell.shape != "table":
        return None
    try:
        r, z = read_table(sc.file.parent, sc.cell.file, ("r", "z"), sorted_by=False)
        shapes.check_outline_points(r, z)
    except TableError as exc:
        raise ScenarioError(sc.file, "cell.file", str(exc)) from None
    except ValueError as exc:
        raise ScenarioError(sc.file, "cell.file", f"{sc.cell.file}: {exc}") from None
    return r, z


def _check_outline_size(sc: Scenario, initial_points: int, table=None) -> None:
    """Refuse an initial outline too large to build (the shank is sampled at the grid spacing)."""
    length = None
    if table is not None:
        r, z = table
        length = float(np.sum(np.hypot(np.diff(r), np.diff(z))))
    n = predict_outline_points(sc, initial_points, length)
    if n > MAX_OUTLINE_POINTS:
        raise ScenarioError(sc.file, "growth_zone.arc_length",
                            f"the initial outline would have {n:.3g} points (at most {MAX_OUTLINE_POINTS:g}): the "
                            f"shank is sampled at the grid spacing, and a growth zone of {sc.growth_zone.arc_length:g} "
                            f"is tiny next to the outline it sits on")


def _predict(sc: Scenario, stepper: Scheme, outline_points: int, memory: Optional[int]) -> WorkEstimate:
    """The run's work from its first state; refuses absurd work (ScenarioError).

    The initial state must evaluate to finite rates: the properties' products overflowing there
    (each value within its own range) are refused here, naming the keys, not at t = 0 of the run.
    """
    from ..core.model import NumericalInstability

    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            ev = stepper.evaluate()
    except PropertyFailure:  # a property (a plugin's, say) fails: the run stops at t = 0 with its diagnosis
        return WorkEstimate(outline_points, sc.stop.t_end / sc.output.every, None, None, 0.0)
    except NumericalInstability as exc:
        raise ScenarioError(sc.file, "wall", f"the initial state cannot be evaluated ({exc.what}): check the sizes "
                                             f"of cell.turgor and the wall's properties together") from None
    rates = np.concatenate((np.ravel(ev.rates.s), np.ravel(ev.rates.theta), np.ravel(ev.velocity.normal)))
    if not np.all(np.isfinite(rates)):
        raise ScenarioError(sc.file, "wall", "the strain rates on the initial shape are not finite: the values "
                                             "of cell.turgor and the wall's properties multiply to more than "
                                             "double precision holds; check their sizes together")
    first = stepper.first_step()
    rate = float(np.max(np.abs(np.concatenate((np.ravel(ev.rates.s), np.ravel(ev.rates.theta))))))
    work = predict_work(sc, outline_points, first, float(ev.velocity.normal[0]),
                        error_controlled=stepper.error_controlled, rate=rate,
                        growth_points=len(stepper.state.r), scheme=sc.numerics.scheme, layout=stepper.work_layout())
    work.notes = refuse_or_note(sc, work, memory)
    return work


def _check_ranges(sc: Scenario, x: np.ndarray, shape: Shape) -> None:
    """Property values must be physical over the growth zone at sample times (profiles that
    depend on the shape see the initial one)."""
    w = sc.wall
    times = np.linspace(0.0, sc.stop.t_end, 41)
    checks = [("wall.extensibility", w.extensibility, 0.0, None), ("wall.yield_stress", w.yield_stress, 0.0, None),
              ("wall.flow_coupling", w.flow_coupling, -1.0, 1.0), ("cell.turgor", sc.cell.turgor, 0.0, None)]
    checks += [(f"wall.full.{n}", p, None, None) for n, p in zip("FGH", w.full or ())]
    for key, prop, lo, hi in checks:
        if prop is None or any(p.needs_context and not isinstance(p, Table) for p in prop.profiles()):
            continue
        # a property constant in time (the run evaluates it once) has the same values at every time
        for t in (times[:1] if prop.time_constant else times):
            _check_range(sc, key, prop, _sampled(sc, key, prop, x, t, shape), t, lo, hi)
    if sc.cell.turgor is not None and all(not p.needs_context for p in sc.cell.turgor.profiles()):
        if min(float(sc.cell.turgor(np.zeros(1), t)[0]) for t in times) <= 0:
            raise ScenarioError(sc.file, "cell.turgor", "turgor must stay positive")


def _sampled(sc: Scenario, key: str, prop: TimeProfile, x: np.ndarray, t: float, shape: Shape) -> np.ndarray:
    """The values of property ``key`` at x and time t, of the right shape and finite (ScenarioError)."""
    try:
        v = np.asarray(prop(x, t, shape), dtype=float)
    except PluginFailure as exc:
        raise ScenarioError(sc.file, key, f"plugin error: {exc} (evaluated at t = {t:g} on the "
                                          "initial shape)") from None
    except Exception as exc:
        raise ScenarioError(sc.file, key, f"{_label(prop)} failed at t = {t:g}: "
                                          f"{type(exc).__name__}: {exc}") from None
    if v.shape not in ((), x.shape):
        raise ScenarioError(sc.file, key, f"{_label(prop)} returned an array of shape {v.shape}, "
                                          f"expected {x.shape}")
    if not np.all(np.isfinite(v)):
        raise ScenarioError(sc.file, key, f"'{key}' is not finite at t = {t:g}: {_label(prop)} "
                                          "returned a non-finite value")
    return v


def _check_range(sc: Scenario, key: str, prop: TimeProfile, v: np.ndarray, t: float, lo, hi) -> None:
    """Property ``key``'s values ``v`` at time t lie in its range: a magnitude that can be computed
    with, in (-1, 1) for the flow coupling, not below ``lo`` for the others (ScenarioError)."""
    limits.check_magnitude(sc.file, key, v, f"its values at t = {t:g} ({_label(prop)})")
    if key == "wall.flow_coupling":
        if np.any(v <= lo) or np.any(v >= hi):
            low, high = float(np.min(v)), float(np.max(v))
            values = f"is {low:.3g}" if low == high else f"ranges from {low:.3g} to {high:.3g}"
            raise ScenarioError(sc.file, key, f"flow coupling must lie in (-1, 1); it {values} at t = {t:g}")
    elif lo is not None and np.any(v < lo):
        raise ScenarioError(sc.file, key, f"'{key}' must not be negative; it reaches {v.min():.3g} at "
                                          f"t = {t:g} ({_label(prop)} returned a value below the allowed "
                                          f"minimum {lo:g})")


def _steady_reference(sc: Scenario) -> SteadyShape:
    w = sc.wall
    if w.flow_coupling is None or not w.flow_coupling.time_constant:
        raise ScenarioError(sc.file, "wall.flow_coupling",
                            "the analytic steady state needs a transversely isotropic wall with a "
                            "flow_coupling that does not change in time")
    if sc.growth_zone.boundary != "follows-tip" or sc.growth_zone.switches:
        raise ScenarioError(sc.file, "growth_zone.boundary",
                            "the analytic steady state needs boundary = \"follows-tip\"")
    nu = w.flow_coupling
    try:
        return steady_shape(lambda s: nu(s / sc.growth_zone.arc_length, 0.0), sc.growth_zone.arc_length,
                            points=STEADY_POINTS)
    except SteadyStateError as exc:
        raise ScenarioError(sc.file, "wall.flow_coupling", str(exc)) from None


def _tip_speed(sc: Scenario, prof: SteadyExtensibility) -> float:
    from ..common.units import UnitError, convert

    v = prof.tip_speed
    if isinstance(v, str):
        if not sc.physical:
            raise ScenarioError(sc.file, "wall.extensibility.tip_speed",
                                "a unit was given but the scenario is nondimensional")
        try:
            v = convert(v, "speed")
        except UnitError as exc:
            raise ScenarioError(sc.file, "wall.extensibility.tip_speed", str(exc)) from None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
        raise ScenarioError(sc.file, "wall.extensibility.tip_speed",
                            f"'tip_speed' must be a positive number, got {v!r}")
    return float(v)


# Samples of the initial shape for quantities that define the problem (independent of the grid).
SHAPE_SAMPLES = 8001


class _InitialShape:
    """The initial shape from the spline of a finely sampled outline (SHAPE_SAMPLES points), made
    once per build: its curvatures are not the three-point curvature of the run's own points."""

    def __init__(self, sc: Scenario):
        from ..core.geometry import outline_spline

        fine = initial_outline(sc, points=SHAPE_SAMPLES)
        self.length, self.closed = fine.growth_length, fine.closed
        self._spline = outline_spline(fine.r, fine.z, fine.closed)
        self._samples: dict = {}  # x's bytes (None: the default x) -> the Geometry there (read-only)

    @classmethod
    def of(cls, sc: Scenario) -> "_InitialShape":
        """The initial shape of ``sc``: the one kept with its shape's values, or a new one."""
        kept = _kept_shape(sc)
        if kept is None:
            return cls(sc)
        hit = kept.get("fine")
        if hit is None:
            hit = kept["fine"] = cls(sc)
        return hit

    def at(self, x: Optional[np.ndarray] = None):
        """The Geometry at x = s / s_N (default SHAPE_SAMPLES uniform points); read-only, made
        once for each x."""
        from ..core.geometry import geometry_on_spline

        key = None if x is None else np.asarray(x, dtype=float).tobytes()
        hit = self._samples.get(key)
        if hit is None:
            x = np.linspace(0.0, 1.0, SHAPE_SAMPLES) if x is None else np.asarray(x, dtype=float)
            hit = geometry_on_spline(self._spline, x * self.length, self.closed)
            _read_only(hit.r, hit.z, hit.s, hit.phi, hit.kappa_s, hit.kappa_theta)
            if len(self._samples) > 8:
                self._samples.clear()
            self._samples[key] = hit
        return hit


def _yield_fraction(fine_shape: _InitialShape, model, reference, prof: FractionOfMinEffective) -> float:
    """fraction x min sigma_e over the initial (or steady) shape, to the accuracy of a fine sampling:
    the same value at every resolution of every scheme."""
    from ..core.constitutive import TransverseWall
    from ..core.equilibrium import membrane_stresses
    from ..core.geometry import smallest

    if prof.on == "steady":
        ks, kt, s = reference.kappa_s, reference.kappa_theta, reference.s
        wall = TransverseWall(reference.flow_coupling)
    else:
        g = fine_shape.at()
        ks, kt, s = g.kappa_s, g.kappa_theta, g.s
        wall = model.wall_at(s, 0.0, float(s[-1]))
    sigma_s, sigma_theta = membrane_stresses(ks, kt, model.turgor(0.0), model.thickness)
    return float(prof.fraction * smallest(wall.effective_stress(sigma_s, sigma_theta), s))


def describe_pipeline(b: BuiltScenario) -> list[str]:
    """The per-step stages this run computes, in order, with what each one uses."""
    sc = b.scenario
    w = sc.wall

    def tc(prop):
        return "constant in time, evaluated once" if prop.time_constant else "varies in time"

    lines = b.stepper.describe()
    out = [lines["geometry"]]
    out.append("equilibrium: membrane stresses, turgor " + (tc(sc.cell.turgor)))
    if w.yield_stress is None:
        out.append("yield threshold: off (sigma_y = 0)")
    else:
        out.append(f"yield threshold: {w.yield_stress.describe()} ({tc(w.yield_stress)})")
    if w.full is not None:
        out.append("wall: fully anisotropic Hill wall F, G, H: " + ", ".join(p.describe() for p in w.full))
    else:
        out.append(f"wall: transversely isotropic, flow coupling {w.flow_coupling.describe()} ({tc(w.flow_coupling)})")
    out.append(f"flow rule: extensibility {w.extensibility.describe()} ({tc(w.extensibility)})")
    out.append("velocities: V_s(s_N) = 0, base at rest")
    mode = sc.growth_zone.boundary
    sw = "".join(f", switches to {m} at t={a:g}" for a, m in sc.growth_zone.switches)
    why = f" [{sc.numerics.scheme_reason}]" if sc.numerics.scheme_reason else ""
    out.append(lines["stepper"] + f", boundary {mode}{sw}{why}")
    out.append("wall thickness: constant")
    out.append("analytic reference: " + ("steady state (Eq. 13), error tracked" if b.reference is not None else "none"))
    return out
