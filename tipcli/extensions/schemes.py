"""The scheme registry: name -> ``Scheme`` class, like the profile and stopping-rule registries.

A third scheme is one module with a ``Scheme`` subclass and one ``register_scheme`` line (or an
entry point in the ``tipcli.schemes`` group). It declares its capabilities (``core.scheme``:
its ``[numerics]`` options, its cross-check partner, its accuracy-study ladder, its cost model,
its place in ``auto``), and the layers above ask for them through this registry: nothing
outside the core and this module compares scheme names.
"""
from __future__ import annotations

from typing import Optional, Sequence

from ..core import fronts as _fronts  # noqa: F401 - registers the equations of boundaries on yield fronts
from ..core.nonsmooth import YIELD_FRONT
from ..core.scheme import ALGEBRAIC, CAPABILITIES, SPECTRAL, Ladder, Option, Scheme
from ..core.elements import UNIFORM
from ..core.spectral import END_CONDITIONS, SpectralStepper
from ..core.stepper import PaperStepper
from .registry import PluginError, Registry

SCHEMES = Registry("scheme")


def register_scheme(name: str, **declared):
    """Class decorator: register a ``Scheme`` subclass under ``name`` (sets ``cls.name``).

    Parameters
    ----------
    name : str
        The name a scenario gives as ``[numerics] scheme = "name"``.
    **declared
        Capabilities (``core.scheme.CAPABILITIES``) for a class that does not declare them
        itself; they are checked (PluginError for a malformed declaration).

    Returns
    -------
    Callable[[type], type]
        The decorator: it registers the class and returns it.
    """
    unknown = sorted(set(declared) - set(CAPABILITIES))
    if unknown:
        raise TypeError(f"register_scheme('{name}'): unknown capabilities {', '.join(unknown)} "
                        f"(known: {', '.join(CAPABILITIES)})")

    def deco(cls):
        if not (isinstance(cls, type) and issubclass(cls, Scheme)):
            raise TypeError(f"scheme '{name}' must be a subclass of tipcli.core.scheme.Scheme, got {cls!r}")
        cls.name = name
        for key, value in declared.items():
            setattr(cls, key, staticmethod(value) if key == "cost_model" and value is not None else value)
        problem = declaration_problem(cls)
        if problem:
            raise PluginError(f"scheme '{name}' ({cls.__qualname__}): {problem}")
        return SCHEMES.add(name, cls)

    return deco


def declaration_problem(cls) -> str:
    """What is wrong with a scheme's declared capabilities, in words ("" when they are usable)."""
    return _numerics_problem(cls) or _capability_problem(cls)


def _numerics_problem(cls) -> str:
    if not isinstance(cls.numerics, dict) or not all(isinstance(k, str) and isinstance(v, Option)
                                                     for k, v in cls.numerics.items()):
        return "'numerics' must be a dict of [numerics] key -> tipcli.core.scheme.Option(...)"
    if set(cls.numerics) & set(COMMON_NUMERICS):
        return f"'numerics' may not redeclare the keys every scheme reads ({', '.join(COMMON_NUMERICS)})"
    missing = [k for k in cls.numerics if not cls.takes(k)]
    if missing:
        return (f"it declares [numerics] keys its constructor does not take ({', '.join(missing)}): "
                "add them to 'options'")
    return ""


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _capability_problem(cls) -> str:
    checks = (
        (cls.ladder is None or isinstance(cls.ladder, Ladder), "'ladder' must be a tipcli.core.scheme.Ladder or None"),
        (cls.cross_check_with is None or isinstance(cls.cross_check_with, str),
         "'cross_check_with' must be the registry name of another scheme or None"),
        (_whole(cls.cross_check_points) and cls.cross_check_points >= cls.min_points,
         f"'cross_check_points' must be a whole number of at least min_points ({cls.min_points})"),
        (cls.auto_rank is None or _whole(cls.auto_rank), "'auto_rank' must be a whole number or None"),
        (cls.convergence in (ALGEBRAIC, SPECTRAL), f"'convergence' must be {ALGEBRAIC!r} or {SPECTRAL!r}"),
    )
    return next((message for ok, message in checks if not ok), "")


# The [numerics] keys every scheme reads (the scenario reader reads them itself); each scheme's
# own keys are its ``numerics`` declaration.
COMMON_NUMERICS = ("scheme", "points", "accuracy", "max_seconds", "max_memory_mb")

register_scheme("paper")(PaperStepper)
register_scheme(
    "spectral",
    numerics={
        "tolerance": Option(None, positive=True, maximum=0.1,
                            doc="relative tolerance of the error-controlled time integration"),
        "dt": Option(None, positive=True, time=True, auto=True, doc="the largest time step (\"auto\": none)"),
        "end_condition": Option(None, kind="string", choices=END_CONDITIONS, problem=True,
                                doc="how the growth zone ends at s_N where the wall flows there"),
        "elements": Option(None, kind="string", choices=(UNIFORM,),
                           doc="\"uniform\": equal elements of degree 20, (points - 1) / 5 of them, in place of the "
                               "scheme's own (for a yield band, docs/model.md section 14)"),
    },
    cross_check_with="paper", cross_check_points=17,
    ladder=Ladder(points=(9, 11, 13, 15, 17, 21), quick_points=(9, 11, 13, 17), tolerances=(1e-4, 1e-6, 1e-8),
                  quick_tolerances=(1e-4, 1e-7)),
    reference_runs=((41, 1e-10), (33, 1e-9)),
    auto_rank=0,  # auto's first choice wherever it supports the scenario (docs/performance.md)
    description="Chebyshev + BDF",
)(SpectralStepper)


AUTO = "auto"


def auto_preference() -> tuple:
    """What ``scheme = "auto"`` tries, best first: the registered schemes that declare an
    ``auto_rank``, lowest first (the error-controlled spectral scheme, then the paper's)."""
    ranked = [(cls.auto_rank, name) for name, cls in SCHEMES.items() if cls.auto_rank is not None]
    return tuple(name for _, name in sorted(ranked))


class _Preference(Sequence):
    """``auto_preference()`` as a sequence that follows the registry."""

    def __getitem__(self, index):
        return auto_preference()[index]

    def __len__(self) -> int:
        return len(auto_preference())


AUTO_PREFERENCE = _Preference()


def preferred_scheme() -> str:
    """The scheme ``auto`` runs where every scheme supports the scenario (for runs that name
    their scheme explicitly, such as the paper's figures)."""
    return auto_preference()[0]


def tolerance_controlled(name: str) -> bool:
    """Whether scheme ``name`` chooses its steps by an error control whose tolerance the scenario
    sets (``numerics.tolerance``): its runs are smooth in their parameters at a fixed tolerance."""
    cls = SCHEMES[name]
    return bool(cls.error_controlled and "tolerance" in cls.numerics)


def reads(name: str, key: str) -> bool:
    """Whether scheme ``name`` reads the ``[numerics]`` key ``key`` (one of its declared options)."""
    return key in SCHEMES[name].numerics


def scheme_options() -> dict:
    """Every registered scheme's [numerics] keys: key -> the names of the schemes that read it."""
    out: dict = {}
    for name, cls in SCHEMES.items():
        for key in cls.numerics:
            out.setdefault(key, []).append(name)
    return out


def foreign_options(name: str) -> list:
    """The [numerics] keys of the other schemes' resolution that scheme ``name`` does not read: a
    scenario written for another scheme drops them when it is run with ``name`` (the keys that say
    which problem is solved, ``Option.problem``, stay, and ``name`` refuses them if it must)."""
    own = SCHEMES[name].numerics
    out = []
    for other, cls in SCHEMES.items():
        out += [k for k, opt in cls.numerics.items() if k not in own and not opt.problem and k not in out]
    return out


def _why_first(name: str) -> str:
    cls = SCHEMES[name]
    traits = []
    if cls.error_controlled:
        traits.append("error-controlled time steps")
    traits.append("spectral convergence in the points" if cls.convergence == SPECTRAL
                  else f"convergence of order {cls.order:g} in the spacing")
    return f"auto: the {name} scheme supports this scenario ({', '.join(traits)}; docs/performance.md)"


def _takes_points(name: str, points: Optional[int]) -> bool:
    most = SCHEMES[name].max_points
    return points is None or most is None or points <= most


def choose_scheme(requested: str, given: tuple = (), points: Optional[int] = None) -> tuple[str, str]:
    """The scheme that runs for ``numerics.scheme = requested`` and why, as (name, reason).

    ``given`` lists the schemes' numerics options the scenario sets (``dt``, ``safety``,
    ``tolerance``): "auto" takes the first scheme of ``auto_preference()`` that reads all of
    them, since an option says which scheme the scenario was written for, and that takes
    ``points`` (its ``max_points``; the first that reads them all is returned where none does,
    for the loader to refuse the points naming it).
    """
    if requested != AUTO:
        return requested, f"numerics.scheme = \"{requested}\" in the scenario"
    order = auto_preference()
    readers = [name for name in order if all(reads(name, key) for key in given)]
    if not readers:
        raise ValueError("no scheme takes all of " + ", ".join(given))
    name = next((n for n in readers if _takes_points(n, points)), readers[0])
    if name != readers[0]:
        return name, (f"auto: numerics.points = {points} is more than the {readers[0]} scheme takes "
                      f"({SCHEMES[readers[0]].max_points})")
    if name == order[0]:
        own = ", ".join(f"numerics.{k}" for k in given)
        return name, _why_first(name) + (f"; the scenario sets {own}" if own else "")
    opts = ", ".join(f"numerics.{k}" for k in given if not reads(order[0], k))
    return name, f"auto: {opts} {'is an option' if ',' not in opts else 'are options'} of the {name} scheme only"


# What makes ``auto`` leave the spectral scheme: places inside the zone where the solution is not
# smooth (core.nonsmooth). A global Chebyshev basis converges only algebraically there and to the
# wrong answer at practical resolutions (a ring two 41-point spacings wide: tip speed 1.8% off at
# 161 points; a yield band: 3%), while the paper scheme's uniform points converge at about its
# design order (docs/stability.md, "Where the solution is not smooth"). A kink at the pole alone
# does not (the spectral scheme's note says so, and it converges there).
AUTO_AVOIDS = ("yield front", "profile kink", "support edge")


def _places_inside(sc, model, state) -> tuple[list, list]:
    """(every place where the initial solution is not smooth, those of them AUTO_AVOIDS inside the
    zone where the wall grows)."""
    import numpy as np

    from ..core.nonsmooth import places as find_places

    ev = model.evaluate(state.r, state.z, state.time, state.closed, s_grid=state.s)
    found = find_places(model, ev, state.s, state.time, (0.0, sc.stop.t_end))
    ext = np.asarray(ev.extensibility, dtype=float)
    inside = [p for p in found if p.cause in AUTO_AVOIDS and 0.0 < p.x < 1.0
              and (p.what == "extensibility" or float(np.interp(p.x, state.s / state.s[-1], ext)) > 0.0)]
    return found, inside


def _fallback(num) -> str:
    """The scheme auto falls back to where the solution is not smooth: the next of its
    preference that converges algebraically, when its first converges spectrally and the
    scenario gave none of the first's own options ("" when there is none)."""
    order = auto_preference()
    if len(order) < 2 or num.scheme != order[0] or SCHEMES[order[0]].convergence != SPECTRAL:
        return ""
    nxt = next((n for n in order[1:] if SCHEMES[n].convergence == ALGEBRAIC), "")
    if not nxt or any(not reads(nxt, key) for key in num.given):
        return ""
    return nxt


def reconsider_auto(sc, model, state, fallback_accepts) -> list:
    """``numerics.scheme = "auto"`` once the model is built: where the scenario holds places inside
    the zone at which the solution is not smooth, run the paper scheme instead of the spectral one
    and say why (``sc.numerics`` and ``sc.resolved`` are updated: give it the scenario to run, not
    the caller's). Only when auto chose the spectral scheme for want of any option, and
    ``fallback_accepts()`` (the paper scheme's own limits) holds. Returns the places found (all of
    them, whichever scheme runs)."""
    num = sc.numerics
    if not num.scheme_reason.startswith("auto:") or "not smooth" in num.scheme_reason:
        return []
    found, inside = _places_inside(sc, model, state)
    fallback = _fallback(num)
    if not inside or not fallback:
        return found
    # a scheme that puts its own discretisation at the places keeps them (the spectral scheme's elements)
    keeps = getattr(SCHEMES[num.scheme], "keeps_places", None)
    kept = keeps(model, state, sc.growth_zone.boundary == "follows-tip", inside, sc.stop.t_end) if keeps else ""
    if kept:
        num.scheme_reason = kept
        return found
    where = "; ".join(p.describe() for p in inside)
    if not fallback_accepts():
        num.scheme_reason += (f"; the solution is not smooth at {where}, where the {num.scheme} scheme converges "
                              f"slowly, but the {fallback} scheme does not take this scenario: the run's error "
                              "estimate says how far off it is")
        return found
    # docs/model.md section 14: where a yield band closes, kappa_s jumps, and an rms error across a
    # jump falls only as the square root of the spacing, whatever a scheme's order elsewhere
    fronts = any(p.cause == YIELD_FRONT for p in inside)
    how = ("at about its design order away from a yield front, and at about order 1/2 in the rms curvature where a "
           "yield band leaves a jump in it (docs/model.md section 14; the run's error estimate says how far off it is; "
           "numerics.elements = \"uniform\" runs the spectral scheme on equal elements instead, whose tip speed "
           "converges faster there)"
           if fronts else "at about its design order (docs/stability.md)")
    _switch(sc, fallback, f"auto: the {fallback} scheme, because the solution is not smooth inside the growth zone "
                          f"at {where}: a global spectral basis converges only algebraically there, the {fallback} "
                          f"scheme's uniform points {how}")
    return found


def _switch(sc, name: str, reason: str) -> None:
    """Make ``sc`` (a scenario that building may change) run the scheme ``name`` for ``reason``,
    with that scheme's own options at their defaults."""
    num = sc.numerics
    num.scheme, num.scheme_reason = name, reason
    declared = SCHEMES[name].numerics
    num.options = {k: (num.options.get(k) if k in num.given else opt.default) for k, opt in declared.items()}
    resolved = sc.resolved.setdefault("numerics", {})
    resolved["scheme"] = name
    for key, value in num.options.items():
        if value is not None:
            resolved.setdefault(key, value)


def scheme_after_limit(sc) -> str:
    """The scheme that runs a scenario again, from its start, after ``auto``'s first choice
    stopped at a limit of its own discretisation (``NumericalInstability.scheme_limit``: the
    spectral scheme's followed yield front turned or reached an end), or "": only where ``auto``
    chose the scheme and its fallback takes the scenario's options."""
    num = sc.numerics
    return _fallback(num) if num.scheme_reason.startswith("auto:") else ""


def yield_places_unresolved(sc, stepper) -> list:
    """The yield fronts and jumps inside the growth zone of ``stepper``'s current state that a run
    ``auto`` gave to a spectrally converging scheme does not resolve (one that does not follow
    them: a global basis, or elements whose boundaries are elsewhere); [] where auto did not
    choose the scheme, the scheme converges algebraically or follows its front, or the state is
    not an outline."""
    from ..core.model import NumericalInstability
    from ..core.nonsmooth import YIELD_CAUSES

    num = sc.numerics
    if not num.scheme_reason.startswith("auto:") or SCHEMES[num.scheme].convergence != SPECTRAL:
        return []
    if getattr(stepper, "follows_front", False):
        return []
    try:
        return [p for p in stepper.places() if p.cause in YIELD_CAUSES and 0.0 < p.x < 1.0]
    except NumericalInstability:
        return []


def run_as(sc, ran) -> None:
    """Make ``sc`` (a scenario not yet built) run the scheme that the scenario ``ran`` ended with,
    for the same reason (a run made again at other points keeps ``auto``'s final choice)."""
    if sc.numerics.scheme != ran.numerics.scheme:
        _switch(sc, ran.numerics.scheme, ran.numerics.scheme_reason)


def switch_after_places(sc, name: str, where: str) -> None:
    """Make ``sc`` (a copy building may change) run ``name`` because a yield front or jump
    appeared during the run (``where``, described), saying so in its scheme_reason."""
    first = sc.numerics.scheme
    _switch(sc, name, f"auto: the {name} scheme, because the solution of the {first} scheme's run was not smooth "
                      f"inside the growth zone at its end ({where}), where there was no yield front at the start: "
                      f"a global spectral basis converges only algebraically there; the run was made again from "
                      f"its start on the {name} scheme")


def switch_after_limit(sc, name: str, what: str, time_text: str) -> None:
    """Make ``sc`` (a copy building may change) run ``name`` after the limit ``what`` at
    ``time_text``, saying so in its scheme_reason."""
    first = sc.numerics.scheme
    _switch(sc, name, f"auto: the {name} scheme, because the {first} scheme stopped at {time_text} at a limit of its "
                      f"own discretisation ({what}); the run was made again from its start on the {name} scheme, "
                      "which has no such limit")
