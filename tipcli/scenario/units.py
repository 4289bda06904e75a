"""Moved to ``tipcli.units`` (a module at the bottom of the import graph); kept for plugins."""
from ..units import *  # noqa: F401,F403
from ..units import BASE, KINDS, UnitError, convert  # noqa: F401
