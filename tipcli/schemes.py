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
        return SCHEMES.add(name, cls)

    return deco


register_scheme("paper")(PaperStepper)
register_scheme("spectral")(SpectralStepper)
