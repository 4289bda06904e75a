"""The paper's Fig. 7 check: different initial tips converge to the analytic steady state.

Nondimensional units: the reference hemisphere has radius 1, P / (2 delta) = 1, and the
prescribed tip speed is 1.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Field, GrowthModel, constant, tabulated
from .shapes import Outline, ellipse_tip
from .steady import SteadyShape, steady_extensibility, steady_shape, steady_yield_stress

GROWTH_LENGTH = 0.5 * np.pi
TURGOR = 1.0
THICKNESS = 0.5
TIP_SPEED = 1.0
YIELD_FRACTION = 0.5
INITIAL_ASPECTS = {"hemisphere": 1.0, "prolate": 1.5, "oblate": 0.7}


def fig7_flow_coupling(s, t=0.0, s_n=GROWTH_LENGTH):
    """nu(s) = sin^2(pi s / (2 s_N)) / 2: 0 at the pole, 1/2 at the end of the growth zone."""
    return 0.5 * np.sin(0.5 * np.pi * np.asarray(s) / s_n) ** 2


def _constant_in_time(profile, name: str) -> Field:
    """A profile (s, t, s_N) of the case as a Field that says it does not change in time (as a
    scenario's does), so that a scheme computes it once per grid."""
    return Field(lambda s, t, s_n, geom=None: profile(s, t, s_n), time_constant=True, name=name)


@dataclass(frozen=True)
class SteadyCase:
    """A model built so that ``analytic`` is its steady state, translating at ``tip_speed``."""

    model: GrowthModel
    analytic: SteadyShape
    tip_speed: float
    yield_stress: float

    def initial(self, shape: str, points: int) -> Outline:
        """One of the paper's initial tips (hemisphere, prolate, oblate) of the same arc length."""
        return ellipse_tip(self.analytic.growth_length, INITIAL_ASPECTS[shape], points)

    def curvature_error(self, s: np.ndarray, kappa_s: np.ndarray) -> float:
        """rms(kappa_s - analytic kappa_s) / analytic pole curvature."""
        diff = kappa_s - self.analytic.curvature_at(s)
        return float(np.sqrt(np.mean(diff**2)) / self.analytic.kappa_s[0])

    def squared_difference(self, s: np.ndarray, kappa_s: np.ndarray) -> float:
        """The paper's measure: sum of squared curvature differences."""
        return float(np.sum((kappa_s - self.analytic.curvature_at(s)) ** 2))


def steady_case(flow_coupling=fig7_flow_coupling, growth_length: float = GROWTH_LENGTH,
                tip_speed: float = TIP_SPEED, turgor: float = TURGOR, thickness: float = THICKNESS,
                yield_fraction: float = YIELD_FRACTION, reference_points: int = 4001) -> SteadyCase:
    """The analytic steady state for ``flow_coupling`` and the model that has it as steady state."""
    shape = steady_shape(lambda s: flow_coupling(s, 0.0, growth_length), growth_length, points=reference_points)
    sigma_y = steady_yield_stress(shape, turgor, thickness, yield_fraction)
    phi_ext = steady_extensibility(shape, tip_speed, turgor, thickness, sigma_y)
    model = GrowthModel(extensibility=_constant_in_time(tabulated(phi_ext), "extensibility"),
                        flow_coupling=_constant_in_time(flow_coupling, "flow_coupling"),
                        yield_stress=_constant_in_time(constant(sigma_y), "yield_stress"),
                        turgor=lambda t: turgor, thickness=thickness)
    return SteadyCase(model=model, analytic=shape, tip_speed=tip_speed, yield_stress=sigma_y)
