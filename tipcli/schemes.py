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
