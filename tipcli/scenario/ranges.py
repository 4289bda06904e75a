"""Values far outside what walled cells show: a warning (not an error) naming the usual range.

Only physical scenarios (um, MPa, min) are checked; a nondimensional scenario has no scale to
compare with. The ranges are deliberately wide: turgor in tip-growing cells is about 0.1 to
1 MPa (a few MPa in fungi), walls are tens to hundreds of nanometres thick, tips grow at
0.01 to 100 um/min.
"""
from __future__ import annotations

import numpy as np

MAX_TURGOR = 10.0  # MPa
MAX_SPEED = 1000.0  # um/min (1 mm/min)
MAX_THICKNESS_FRACTION = 0.25  # of the cell radius: beyond it the thin-shell model is doubtful
MAX_RADIUS = 1000.0  # um


def turgor_warning(turgor: float) -> list[str]:
    if turgor > MAX_TURGOR:
        return [f"turgor {turgor:g} MPa is far above the usual range of walled cells (0.1 to a few MPa, "
                f"at most {MAX_TURGOR:g}); is the unit right?"]
    return []


def speed_warning(speed: float, what: str = "tip speed") -> list[str]:
    if speed > MAX_SPEED:
        return [f"{what} {speed:g} um/min is far above the usual range of tip growth (0.01 to 100 um/min, "
                f"at most 1 mm/min); is the unit right?"]
    return []


def range_warnings(sc) -> list[str]:
    """Warnings for the values of a physical scenario outside the usual ranges."""
    if not sc.physical:
        return []
    out: list[str] = []
    turgor = float(np.max(sc.cell.turgor(np.zeros(1), 0.0)))
    out += turgor_warning(turgor)
    radius = sc.cell.radius
    if radius is not None:
        if sc.cell.wall_thickness > MAX_THICKNESS_FRACTION * radius:
            out.append(f"the wall ({sc.cell.wall_thickness:g} um) is thicker than {MAX_THICKNESS_FRACTION:g} of the "
                       f"cell radius ({radius:g} um): the thin-shell model assumes a much thinner wall")
        if radius > MAX_RADIUS:
            out.append(f"cell radius {radius:g} um is far above the usual range (1 to 100 um; at most 1 mm)")
    ext = sc.wall.extensibility.profiles()[0]
    speed = getattr(ext, "tip_speed", None)
    if isinstance(speed, (int, float)):
        out += speed_warning(float(speed))
    return out
