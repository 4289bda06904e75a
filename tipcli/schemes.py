"""The scheme registry: name -> ``Scheme`` class, like the profile and stopping-rule registries.

A third scheme is one module with a ``Scheme`` subclass and one ``register_scheme`` line (or an
entry point in the ``tipcli.schemes`` group). Nothing outside this registry compares scheme names.
"""
from __future__ import annotations

from .core.scheme import Scheme
from .core.spectral import SpectralStepper
from .core.stepper import PaperStepper
from .registry import Registry

SCHEMES = Registry("scheme")


def register_scheme(name: str):
    """Class decorator: register a ``Scheme`` subclass under ``name`` (sets ``cls.name``)."""
    def deco(cls):
        if not (isinstance(cls, type) and issubclass(cls, Scheme)):
            raise TypeError(f"scheme '{name}' must be a subclass of tipcli.core.scheme.Scheme, got {cls!r}")
        cls.name = name
        model = getattr(cls, "cost_model", None)
        if model is not None:  # its own cost per step replaces budget's default for the scheme
            from .budget import register_step_cost

            register_step_cost(name, lambda points, model=model: model(points, None).seconds)
        return SCHEMES.add(name, cls)

    return deco


register_scheme("paper")(PaperStepper)
register_scheme("spectral")(SpectralStepper)


AUTO = "auto"
# What ``scheme = "auto"`` tries, best first: the error-controlled spectral scheme wherever it
# supports the scenario, the paper's own explicit scheme otherwise.
AUTO_PREFERENCE = ("spectral", "paper")


def choose_scheme(requested: str, given: tuple = ()) -> tuple[str, str]:
    """The scheme that runs for ``numerics.scheme = requested`` and why, as (name, reason).

    ``given`` lists the numerics options the scenario sets (``dt``, ``safety``, ``tolerance``):
    "auto" takes the first scheme of AUTO_PREFERENCE that takes all of them, since an option
    says which scheme the scenario was written for.
    """
    if requested != AUTO:
        return requested, f"numerics.scheme = \"{requested}\" in the scenario"
    for name in AUTO_PREFERENCE:
        cls = SCHEMES[name]
        foreign = [key for key in given if not cls.takes(key)]
        if foreign:
            continue
        if name == AUTO_PREFERENCE[0]:
            why = ("auto: the spectral scheme supports this scenario (error-controlled time steps, "
                   "spectral convergence in the points; docs/performance.md)")
        else:
            opts = ", ".join(f"numerics.{k}" for k in given if not SCHEMES[AUTO_PREFERENCE[0]].takes(k))
            why = f"auto: {opts} {'is an option' if ',' not in opts else 'are options'} of the paper scheme only"
        return name, why
    raise ValueError("no scheme takes all of " + ", ".join(given))


# What makes ``auto`` leave the spectral scheme: places inside the zone where the solution is not
# smooth (core.nonsmooth). A global Chebyshev basis converges only algebraically there and to the
# wrong answer at practical resolutions (a ring two 41-point spacings wide: tip speed 1.8% off at
# 161 points; a yield band: 3%), while the paper scheme's uniform points converge at about its
# design order (docs/stability.md, "Where the solution is not smooth"). A kink at the pole alone
# does not (the spectral scheme's note says so, and it converges there).
AUTO_AVOIDS = ("yield front", "profile kink", "support edge")


def reconsider_auto(sc, model, state, paper_accepts) -> list:
    """``numerics.scheme = "auto"`` once the model is built: where the scenario holds places inside
    the zone at which the solution is not smooth, run the paper scheme instead of the spectral one
    and say why (``sc.numerics`` and ``sc.resolved`` are updated). Only when auto chose the spectral
    scheme for want of any option, and ``paper_accepts()`` (the paper scheme's own limits) holds.
    Returns the places found (all of them, whichever scheme runs)."""
    import numpy as np

    from .core.nonsmooth import places as find_places

    num = sc.numerics
    if not num.scheme_reason.startswith("auto:") or "not smooth" in num.scheme_reason:
        return []
    ev = model.evaluate(state.r, state.z, state.time, state.closed, s_grid=state.s)
    found = find_places(model, ev, state.s, state.time, (0.0, sc.stop.t_end))
    ext = np.asarray(ev.extensibility, dtype=float)
    inside = [p for p in found if p.cause in AUTO_AVOIDS and 0.0 < p.x < 1.0
              and (p.what == "extensibility" or float(np.interp(p.x, state.s / state.s[-1], ext)) > 0.0)]
    if not inside or num.scheme != AUTO_PREFERENCE[0] or num.tolerance is not None or num.end_condition is not None:
        return found
    from .core.elements import auto_reason  # the spectral scheme's elements take support edges

    kept = auto_reason(model, state, sc.growth_zone.boundary == "follows-tip", inside)
    if kept:
        num.scheme_reason = kept
        return found
    if not paper_accepts():
        num.scheme_reason += ("; the solution is not smooth at " + "; ".join(p.describe() for p in inside)
                              + ", where the spectral scheme converges slowly, but the paper scheme does not "
                                "take this scenario: the run's error estimate says how far off it is")
        return found
    num.scheme = AUTO_PREFERENCE[1]
    num.scheme_reason = ("auto: the paper scheme, because the solution is not smooth inside the growth zone at "
                         + "; ".join(p.describe() for p in inside)
                         + ": a global spectral basis converges only algebraically there, the paper scheme's "
                           "uniform points at about its design order (docs/stability.md)")
    sc.resolved.setdefault("numerics", {})["scheme"] = num.scheme
    sc.resolved["numerics"].setdefault("safety", num.safety)
    return found
