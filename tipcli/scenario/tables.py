"""Moved to ``tipcli.tables`` (a module at the bottom of the import graph); kept for plugins."""
from ..tables import TableError, read_table  # noqa: F401
