"""The plugin API: register your own wall-property profiles, stopping rules and schemes.

A plugin is ordinary Python that uses the same decorators as tipcli's built-ins::

    from tipcli.plugins import Parameter, Profile, register_profile

    @register_profile("moving-ring")
    class MovingRing(Profile):
        \"\"\"A ring of high extensibility that moves from the pole to the flank.\"\"\"
        parameters = {"scale": Parameter(1.0, positive=True), "speed": Parameter(0.1)}
        def values(self, x, t):
            ...

This module is the face plugin authors import from; the code lives in ``tipcli.extensions``
(the registries and the loading of plugin files and packages, ``extensions/loader.py``) and
``tipcli.common.units`` (``with_unit``, ``Units``: a stopping rule's message in the scenario's
units). See docs/plugins.md.
"""
from .common.plugin_failures import PluginFailure
from .common.units import Units, with_unit
from .core.scheme import Scheme
from .extensions.loader import (catalogue, declared_names, disabled_reason, load_file, load_installed, provenance,
                                unloaded)
from .extensions.profiles import Profile, Shape, register_profile
from .extensions.registry import Parameter, PluginError
from .extensions.schemes import register_scheme
from .extensions.stopping import Monitor, StopRule, register_stop_rule

__all__ = ["Parameter", "Profile", "Shape", "register_profile", "StopRule", "Monitor", "register_stop_rule",
           "PluginError", "PluginFailure", "load_installed", "load_file", "catalogue", "provenance",
           "disabled_reason", "unloaded", "declared_names", "Scheme", "register_scheme", "with_unit", "Units"]
