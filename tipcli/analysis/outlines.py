"""Moved to ``tipcli.outlines`` (read by the scenario, output and analysis layers alike)."""
from ..outlines import (align_at_pole, read_outline, run_reference_summary, scenario_reference,  # noqa: F401
                        shape_distance)
