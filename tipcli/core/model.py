"""Assembly of the model's stages: geometry -> stresses -> strain rates -> velocities.

A ``GrowthModel`` holds only the stages a scenario calls for: the wall's anisotropy model
(transverse or Hill), its property profiles (functions of arc length and time), the yield
threshold (absent means sigma_y = 0 and no threshold test), and the turgor and thickness.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from .constitutive import DEFAULT_FLOW_COUPLING, HillWall, StrainRates, TransverseWall
from .equilibrium import membrane_stresses
from .geometry import Geometry, geometry
from .kinematics import Velocities, velocities

# A property profile: value(s, t, s_N) -> array on the grid s (or a scalar).
Profile = Callable[[np.ndarray, float, float], object]


class NumericalInstability(RuntimeError):
    """The state stopped being a valid cell outline; carries a diagnosis. ``scheme_limit``: where
    the scheme's own discretisation, not the cell, reached what it can take, what that limit is
    (another scheme may run the scenario); "" otherwise."""

    def __init__(self, what: str, time: float, where: Optional[float] = None, step: Optional[int] = None,
                 scheme_limit: str = ""):
        self.what = what
        self.time = time
        self.where = where
        self.step = step
        self.scheme_limit = scheme_limit
        place = "" if where is None else f" at s = {where:.4g}"
        at_step = "" if step is None else f" (step {step})"
        super().__init__(f"{what}{place}, t = {time:.6g}{at_step}")


@dataclass(frozen=True)
class Evaluation:
    """Everything the model computes from one state."""

    geom: Geometry
    sigma_s: np.ndarray
    sigma_theta: np.ndarray
    rates: StrainRates
    velocity: Velocities
    extensibility: np.ndarray
    yield_stress: np.ndarray
    wall: object
    turgor: float
    thickness: float


@dataclass
class GrowthModel:
    """The wall's properties and the loads on it.

    extensibility: Phi(s, t, s_N) in 1/(stress time); flow_coupling: nu(s, t, s_N), used when
    ``hill`` is None; hill: (F, G, H) profiles for the fully anisotropic wall; yield_stress:
    sigma_y(s, t, s_N) in stress units or None to leave the threshold out; turgor(t) in stress
    units; thickness in length units.
    """

    extensibility: Profile
    flow_coupling: Optional[Profile] = None
    hill: Optional[tuple[Profile, Profile, Profile]] = None
    yield_stress: Optional[Profile] = None
    turgor: Callable[[float], float] = field(default=lambda t: 1.0)
    thickness: float = 0.5

    def stages(self) -> list[str]:
        """Names of the stages this model runs, in order."""
        out = ["geometry", "equilibrium"]
        out.append("yield threshold" if self.yield_stress is not None else "no yield threshold")
        out.append("Hill anisotropic wall" if self.hill is not None else "transversely isotropic wall")
        out += ["flow rule", "velocities"]
        return out

    def wall_at(self, s: np.ndarray, t: float, s_n: float, geom: Optional[Geometry] = None):
        if self.hill is not None:
            F, G, H = (shaped(_call(p, s, t, s_n, geom), s.shape) for p in self.hill)
            return HillWall(F=F, G=G, H=H)
        nu = _call(self.flow_coupling, s, t, s_n, geom) if self.flow_coupling is not None else DEFAULT_FLOW_COUPLING
        return TransverseWall(shaped(nu, s.shape))

    def evaluate(self, r: np.ndarray, z: np.ndarray, t: float, closed: bool = False,
                 s_grid: Optional[np.ndarray] = None) -> Evaluation:
        """Stresses, strain rates and velocities of the meridian (r, z) at time t.

        Properties are evaluated on ``s_grid`` when given (the nominal uniform grid), else on
        the measured arc length.
        """
        geom = geometry(r, z, closed)
        s = geom.s if s_grid is None else s_grid
        s_n = float(s[-1])
        turgor = float(self.turgor(t))
        sigma_s, sigma_theta = membrane_stresses(geom.kappa_s, geom.kappa_theta, turgor, self.thickness)
        wall = self.wall_at(s, t, s_n, geom)
        phi_ext = shaped(_call(self.extensibility, s, t, s_n, geom), s.shape)
        if self.yield_stress is None:
            sigma_y = np.zeros_like(s)
        else:
            sigma_y = shaped(_call(self.yield_stress, s, t, s_n, geom), s.shape)
        rates = wall.strain_rates(sigma_s, sigma_theta, phi_ext, sigma_y)
        vel = velocities(geom, rates.s, rates.theta)
        return Evaluation(geom=geom, sigma_s=sigma_s, sigma_theta=sigma_theta, rates=rates, velocity=vel,
                          extensibility=np.asarray(phi_ext), yield_stress=np.asarray(sigma_y), wall=wall,
                          turgor=turgor, thickness=self.thickness)


def shaped(values, shape) -> np.ndarray:
    """``values`` as floats of ``shape``: the array itself when it has that shape already, else a
    read-only broadcast of it (a single number for every point). Never written into."""
    a = np.asarray(values, dtype=float)
    return a if a.shape == shape else np.broadcast_to(a, shape)


def _call(profile, s, t, s_n, geom):
    """Evaluate a Field (which may use the geometry) or a plain (s, t, s_N) callable."""
    if isinstance(profile, Field):
        return profile(s, t, s_n, geom)
    return profile(s, t, s_n)


class PropertyFailure(NumericalInstability):
    """A property profile returned something unusable (wrong shape, NaN, out of range) or raised."""


class Field:
    """A property profile with the bookkeeping the run needs.

    A ``time_constant`` field is computed once per grid (the grid is fixed by the number of
    points and s_N) and reused; ``evaluations`` counts how often it was really computed.
    ``fn(s, t, s_N, geom)`` also receives the current geometry (None when not known).
    What a scheme may ask of a time-varying property: ``breakpoints``, the times at which it
    changes abruptly (a time, or ("every", period, ramp[, shift]) for a periodic change), and
    ``uses_shape``, whether its values depend on the geometry it is given; ``knots``, the x = s / s_N
    at which a profile that does not change in time declares its curvature to jump (a table's rows).
    """

    def __init__(self, fn: Profile, time_constant: bool = False, name: str = "", breakpoints: tuple = (),
                 uses_shape: bool = False, knots: tuple = ()):
        self.fn = fn
        self.time_constant = time_constant
        self.name = name
        self.breakpoints = tuple(breakpoints)
        self.uses_shape = bool(uses_shape)
        self.knots = tuple(knots)
        self.evaluations = 0
        self._key = None
        self._value = None

    def __call__(self, s, t, s_n, geom: Optional[Geometry] = None):
        if self.time_constant:
            key = (len(s), float(s_n))
            if key == self._key:
                return self._value
        self.evaluations += 1
        value = shaped(self.fn(s, t, s_n, geom), np.shape(s))
        if self.time_constant:
            self._key, self._value = key, value
        return value


def constant(value: float) -> Profile:
    """A profile that is the same everywhere and always."""
    return lambda s, t, s_n: np.full(np.shape(s), float(value))


def tabulated(values: np.ndarray) -> Profile:
    """A profile given on a uniform grid of [0, s_N], interpolated linearly in s / s_N."""
    values = np.asarray(values, dtype=float)
    x = np.linspace(0.0, 1.0, len(values))
    return lambda s, t, s_n: np.interp(np.asarray(s) / s_n, x, values)
