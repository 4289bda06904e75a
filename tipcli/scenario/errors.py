"""Moved to ``tipcli.errors`` (a module at the bottom of the import graph); kept for plugins."""
from ..errors import ScenarioError  # noqa: F401
