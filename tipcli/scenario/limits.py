"""Limits that follow from the model and its schemes, checked before a run starts.

Each check either refuses the scenario (a ScenarioError naming the key and the reason) or
returns notes: the run goes ahead, and the notes say in ``summary.json`` and on stderr why its
answer is to be read with care. The limits are stated in docs/scenarios.md next to their keys.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..common.errors import ScenarioError

# The yield function's coupling: nu for a transversely isotropic wall, H / sqrt((G+H)(F+H))
# for a Hill wall (the off-diagonal of its plane-stress quadratic form, normalised). At 1 the
# form is no longer positive definite: an equal-biaxial stress (the pole's) does not yield
# the wall, and the meridional rate, proportional to sigma_s - nu sigma_theta, changes sign
# ever closer to the pole. Measured on a cos^2 hemisphere (docs/stability.md, "Limits and
# guards"): the paper scheme at 41 and 81 points agrees at 0.92 and disagrees by 7% at 0.94
# (sign of the tip speed at 0.95); the spectral scheme converges up to 0.999 (17, 33 and 65
# points within 0.8%). Above COUPLING_WARN a run carries a note; above PAPER_COUPLING_MAX the
# paper scheme is refused.
COUPLING_WARN = 0.9
PAPER_COUPLING_MAX = 0.92
# Beyond the largest coupling any scheme was shown to converge at, every scheme is refused: at
# 1 - 1e-18 (a Hill H of 9.2e18) the spectral scheme's steps shrank to 3e-11 and the run would
# have taken about 1e11 of them.
COUPLING_MAX = 0.999
# F and G must agree at the pole (the meridional and circumferential directions coincide
# there); relative tolerance of that check.
POLE_FG_TOLERANCE = 1e-6
# The growth zone may reach at most this many radii past the dome onto the cylinder (the
# length of the outline's shank), for every shape: beyond, the "tip" is a long growing tube.
CYLINDER_RADII = 2.0
# The initial outline may turn at most this much (radians) between neighbouring grid points.
MAX_TURN_PER_SPACING = 0.5
# A periodic factor whose run spans more periods than this has lost its phase to round-off.
MAX_PERIODS = 1e9
# The largest magnitude of a property value (extensibility, yield stress, turgor, Hill
# coefficient): the model multiplies at most three such numbers together (sigma_e^2 is a
# coefficient times a stress squared, the rates are Phi times a stress over the radius), so at
# 1e100 every product stays below 1e300, finite in double precision.
MAX_PROPERTY_VALUE = 1e100


def check_stress_scale(sc, table=None) -> None:
    """The wall stress scale P R / (2 delta) (R the outline's radius) must stay within
    MAX_PROPERTY_VALUE: the effective stress squares it (turgor 1e100 on a wall of 1e-99 once
    passed check with overflow warnings and no prediction)."""
    c = sc.cell
    if c.shape == "table" and table is not None:
        radius = float(np.max(np.abs(table[0])))
    elif c.shape == "ellipse":
        radius = sc.growth_zone.arc_length / quarter_ellipse_length(1.0, c.aspect)
    else:
        radius = c.radius
    turgor = c.turgor
    if radius is None or turgor is None or any(p.needs_context for p in turgor.profiles()):
        return
    times = np.linspace(0.0, sc.stop.t_end, 41)
    with np.errstate(over="ignore"):
        pressure = max(abs(float(turgor(np.zeros(1), t)[0])) for t in times)
        scale = pressure * radius / (2.0 * c.wall_thickness)
    if not scale <= MAX_PROPERTY_VALUE:
        raise ScenarioError(sc.file, "cell.turgor",
                            f"the wall stress P R / (2 delta) reaches {scale:.3g} (turgor {pressure:.3g}, radius "
                            f"{radius:.3g}, wall {c.wall_thickness:.3g}), above {MAX_PROPERTY_VALUE:g}: the effective "
                            f"stress squares it and would overflow; check the turgor and the wall thickness")


def check_magnitude(file, key: str, values, where: str) -> None:
    """Refuse property values beyond MAX_PROPERTY_VALUE (``where`` says which values)."""
    v = np.abs(np.asarray(values, dtype=float))
    if v.size and float(np.max(v)) > MAX_PROPERTY_VALUE:
        raise ScenarioError(file, key, f"{where} reach {float(np.max(v)):.3g}, above {MAX_PROPERTY_VALUE:g}: the "
                                       f"model multiplies such values together (stresses squared, extensibility "
                                       f"times stress) and their products would overflow")


def quarter_ellipse_length(radius: float, aspect: float) -> float:
    """Arc length from the pole to the equator of the ellipse r = radius sin t, z = aspect radius cos t."""
    t = np.linspace(0.0, 0.5 * math.pi, 4097)
    return float(radius * np.sum(np.hypot(np.diff(np.sin(t)), aspect * np.diff(np.cos(t)))))


def tip_extent(r: np.ndarray, z: np.ndarray) -> tuple[float, float, float]:
    """The part of an outline (pole first) that the tip model describes, as (longest growth
    zone, the outline's radius, length of its dome).

    The dome runs from the pole to where the outline first comes within 1e-3 of its largest
    radius; the tip goes on CYLINDER_RADII of that radius along the outline. An outline that
    closes on the axis again (a sphere) is a tip over its whole length.
    """
    r, z = np.asarray(r, dtype=float), np.asarray(z, dtype=float)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    radius = float(np.max(r))
    if radius <= 0 or r[-1] < 1e-3 * radius:
        return float(s[-1]), radius, float(s[-1])
    dome = float(s[int(np.argmax(r >= (1 - 1e-3) * radius))])
    return dome + CYLINDER_RADII * radius, radius, dome


def _stated_extent(sc, table=None) -> tuple[float, float, float, str]:
    """tip_extent of the outline the scenario states: the dome of ``cell.radius`` (a hemisphere,
    or an ellipse of ``cell.aspect``) on its cylinder, or the table's own outline."""
    c = sc.cell
    if c.shape == "table":
        longest, radius, dome = tip_extent(*table)
        return longest, radius, dome, f"the outline in {c.file} (radius {radius:.4g})"
    if c.shape == "sphere":
        return math.pi * c.radius, c.radius, math.pi * c.radius, f"the sphere of radius {c.radius:g}"
    aspect = c.aspect if c.shape == "ellipse" else 1.0
    dome = quarter_ellipse_length(c.radius, aspect) if c.shape == "ellipse" else 0.5 * math.pi * c.radius
    what = (f"the ellipse of radius {c.radius:g} and aspect {aspect:g}, whose dome is {dome:.4g} long"
            if c.shape == "ellipse" else f"the hemisphere of radius {c.radius:g}")
    return dome + CYLINDER_RADII * c.radius, c.radius, dome, what


def check_growth_zone(sc, table=None) -> None:
    """Growth-zone length against the outline and the thin-shell model (before any outline
    is built): the zone must lie within the tip of the outline the scenario states (its dome and
    at most CYLINDER_RADII of its radius onto the cylinder; the whole of a sphere), for every
    shape. ``table``: the (r, z) points of a table outline."""
    c, arc = sc.cell, sc.growth_zone.arc_length
    if c.shape != "table" or table is not None:
        longest, radius, dome, what = _stated_extent(sc, table)
        if arc > longest * (1 + 1e-9) and c.shape != "sphere":
            raise ScenarioError(sc.file, "growth_zone.arc_length",
                                f"a growth zone of {arc:g} reaches {(arc - dome) / radius:.3g} radii onto the "
                                f"cylinder of {what}; the tip model allows at most {CYLINDER_RADII:g} "
                                f"(arc_length <= {longest:.6g})")
        if c.shape == "table" and radius > 0 and c.wall_thickness >= radius:
            raise ScenarioError(sc.file, "cell.wall_thickness",
                                f"the wall ({c.wall_thickness:g}) is not thinner than the radius of {what}: "
                                f"the thin-shell model needs a wall much thinner than the cell")
    if c.shape == "ellipse":
        # The ellipse is shaped so that its quarter has the growth zone's arc length: its radius.
        built = arc / quarter_ellipse_length(1.0, c.aspect)
        if c.wall_thickness >= built:
            raise ScenarioError(sc.file, "growth_zone.arc_length",
                                f"a growth zone of {arc:g} makes an ellipse of radius {built:.4g} (its quarter has "
                                f"the zone's arc length), not thicker than its wall ({c.wall_thickness:g}): the "
                                f"thin-shell model needs a wall much thinner than the cell")
    if arc <= c.wall_thickness:
        raise ScenarioError(sc.file, "growth_zone.arc_length",
                            f"a growth zone of {arc:g} is not longer than the wall is thick ({c.wall_thickness:g}): "
                            f"the thin-shell model needs lengths much larger than the thickness")


def dome_junction(sc, geom, table=None) -> Optional[tuple[float, float]]:
    """(s, kappa_s before it) where the growth zone reaches past the end of a dome whose curvature
    does not fall to 0 there (a hemisphere's zone onto its cylinder, a table outline's dome meeting
    its cylinder) and the wall grows: the initial curvature jumps inside the zone, and every scheme
    converges only algebraically there (a table of aspect 0.5 with a zone of 3: tip speeds 2.5066
    and 2.5001 at 41 and 81 points). None elsewhere. ``geom``: the initial shape finely sampled
    over the zone."""
    c, arc = sc.cell, sc.growth_zone.arc_length
    if c.shape == "hemisphere":
        dome = 0.5 * math.pi * c.radius
    elif c.shape == "table" and table is not None:
        _, _, dome = tip_extent(*table)
    else:
        return None  # an ellipse's zone is its dome; a sphere's curvature is constant
    if not arc > dome * (1 + 1e-6):
        return None
    s, kappa = np.asarray(geom.s, dtype=float), np.abs(np.asarray(geom.kappa_s, dtype=float))
    on_dome = s <= dome
    if not on_dome.any():
        return None
    top = float(np.max(kappa[on_dome]))
    before = float(np.interp(0.98 * dome, s, kappa))
    if not (top > 0 and before > 0.1 * top):
        return None  # the dome blends into its cylinder smoothly
    x = np.linspace(0.0, 1.0, 201)
    phi = _values(sc.wall.extensibility, x, 0.0, None)  # a steady-extensibility is built by now
    if phi is not None and np.max(np.abs(phi)) > 0:
        near = np.abs(x - dome / arc) <= 0.05
        if float(np.max(np.abs(phi[near]))) < 1e-2 * float(np.max(np.abs(phi))):
            return None  # the wall hardly grows there: the jump does not move
    return float(dome), before


def dome_junction_notes(found: Optional[tuple[float, float]]) -> list[str]:
    """The note of a ``dome_junction`` found (none where there is none)."""
    if found is None:
        return []
    dome, before = found
    return [f"growth_zone.arc_length: the zone reaches past the end of the dome (s = {dome:.4g}), where the "
            f"initial curvature drops from {before:.3g} to 0: there every scheme converges only slowly with "
            f"the points; confirm the answer with a finer run (numerics.points)"]


def check_resolution(sc, geom) -> None:
    """The grid must resolve the initial outline: it may turn at most MAX_TURN_PER_SPACING
    radians between neighbouring points."""
    ds = sc.growth_zone.arc_length / (sc.numerics.points - 1)
    kappa = np.abs(np.asarray(geom.kappa_s, dtype=float))
    turn = float(np.max(kappa)) * ds if kappa.size else 0.0
    if not math.isfinite(turn) or turn > MAX_TURN_PER_SPACING:
        need = int(math.ceil(sc.growth_zone.arc_length * float(np.max(kappa)) / MAX_TURN_PER_SPACING)) + 1
        raise ScenarioError(sc.file, "numerics.points",
                            f"{sc.numerics.points} points do not resolve the initial outline: it turns "
                            f"{turn:.3g} rad between neighbouring points (at most {MAX_TURN_PER_SPACING:g}); "
                            f"give at least {need} points or a shorter growth_zone.arc_length")


def _values(prop, x, t, shape) -> Optional[np.ndarray]:
    if prop is None or any(p.needs_context and p.profile_name != "table" for p in prop.profiles()):
        return None
    return np.broadcast_to(np.asarray(prop(x, t, shape), dtype=float), x.shape)


def _hill_coupling(sc, x: np.ndarray, t: float, F: np.ndarray, G: np.ndarray, H: np.ndarray) -> np.ndarray:
    """The Hill wall's coupling H / sqrt((G + H)(F + H)) at x and time t, once its yield function is
    checked positive definite and isotropic in the plane at the pole (ScenarioError otherwise)."""
    gh, fh = G + H, F + H
    det = F * G + G * H + H * F
    if np.any(gh <= 0) or np.any(fh <= 0) or np.any(det <= 0):
        i = int(np.argmin(np.minimum(np.minimum(gh, fh), det)))
        raise ScenarioError(sc.file, "wall.full",
                            f"the Hill coefficients do not make a positive definite yield function at "
                            f"x = {x[i]:.3g}, t = {t:g} (F = {F[i]:.4g}, G = {G[i]:.4g}, H = {H[i]:.4g}): "
                            f"it needs G + H > 0, F + H > 0 and FG + GH + HF > 0, or some stresses "
                            f"would not yield the wall at all")
    scale = max(abs(F[0]), abs(G[0]), 1e-300)
    if abs(F[0] - G[0]) > POLE_FG_TOLERANCE * scale:
        raise ScenarioError(sc.file, "wall.full",
                            f"F = {F[0]:.6g} and G = {G[0]:.6g} differ at the pole (t = {t:g}): the meridional "
                            f"and circumferential directions coincide there, so the wall must be "
                            f"isotropic in its plane (F = G), or the velocities are singular at the pole")
    return H / np.sqrt(gh * fh)


def check_wall(sc, x: np.ndarray, times: np.ndarray, shape, error_controlled: bool = False) -> list[str]:
    """Positive definite yield function, F = G at the pole, and the coupling below its limits.

    Returns notes for a coupling above COUPLING_WARN; raises ScenarioError beyond the limits
    (COUPLING_MAX for every scheme, PAPER_COUPLING_MAX for a scheme that is not ``error_controlled``).
    """
    w = sc.wall
    worst, worst_t = -np.inf, 0.0
    for t in times:
        if w.full is not None:
            vals = [_values(p, x, t, shape) for p in w.full]
            coupling = None if any(v is None for v in vals) else _hill_coupling(sc, x, t, *vals)
        else:
            coupling = _values(w.flow_coupling, x, t, shape)
        if coupling is None:
            continue
        i = int(np.argmax(coupling))
        if coupling[i] > worst:
            worst, worst_t = float(coupling[i]), float(t)
    key = "wall.full" if w.full is not None else "wall.flow_coupling"
    what = ("the Hill wall's coupling H / sqrt((G + H)(F + H))" if w.full is not None else "the flow coupling")
    if worst > COUPLING_MAX * (1 + 1e-12):
        raise ScenarioError(sc.file, key,
                            f"{what} reaches {worst:.10g} (t = {worst_t:g}); every scheme takes at most "
                            f"{COUPLING_MAX:g}: at 1 the yield function degenerates (an equal-biaxial stress does "
                            f"not yield the wall) and near it the shape changes so fast that a run would "
                            f"take a practically endless number of tiny steps")
    if worst > PAPER_COUPLING_MAX and not error_controlled:
        from ..extensions.schemes import preferred_scheme

        raise ScenarioError(sc.file, key,
                            f"{what} reaches {worst:.4g} (t = {worst_t:g}); the paper scheme takes at most "
                            f"{PAPER_COUPLING_MAX:g}: near 1 the yield function degenerates (an equal-biaxial stress "
                            f"barely yields the wall), the meridional rate changes sign close to the pole and the "
                            f"paper scheme's answer depends on its grid there; use numerics.scheme = "
                            f"\"{preferred_scheme()}\"")
    if worst > COUPLING_WARN:
        return [f"{key}: {what} reaches {worst:.4g} (above {COUPLING_WARN:g}): the meridional rate changes sign "
                f"close to the pole and the answer depends on the resolution more than elsewhere; confirm it "
                f"with a finer run"]
    return []


def check_factors(sc) -> None:
    """A periodic factor must keep its phase over the whole run."""
    props = [("cell.turgor", sc.cell.turgor), ("wall.extensibility", sc.wall.extensibility),
             ("wall.flow_coupling", sc.wall.flow_coupling), ("wall.yield_stress", sc.wall.yield_stress)]
    props += [(f"wall.full.{k}", p) for k, p in zip("FGH", sc.wall.full or ())]
    for key, prop in props:
        factor = getattr(prop, "factor", None)
        if factor is None:
            continue
        periods = sc.stop.t_end / factor.period
        if periods > MAX_PERIODS:
            raise ScenarioError(sc.file, f"{key}.factor.period",
                                f"the run spans {periods:.3g} periods of the factor (t_end {sc.stop.t_end:g}, period "
                                f"{factor.period:g}); at most {MAX_PERIODS:g}: beyond, round-off loses its phase")
