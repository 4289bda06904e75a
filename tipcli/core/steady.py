"""The analytic steady state of a translating tip (MODEL.md section 7, Eqs. 11-13).

For a flow-coupling profile nu(s) on [0, s_N] the steady shape satisfies
kappa_s = (1 - 2 nu) kappa_theta, with nu(0) = 0 and nu(s_N) = 1/2, and reaches the
cylinder (phi = pi/2) at s_N. It is found by the paper's fixed-point iteration (Eq. 13).
The extensibility that makes the shape translate at speed U follows from V_n = U cos(phi).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import numpy as np

from .constitutive import TransverseWall
from .equilibrium import membrane_stresses
from .geometry import MeridianProfile, even_spline, mirrored_spline
from .kinematics import cumulative_trapezoid

QUADRATURES = ("quartic", "trapezoid")


def cumulative_quartic(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Running integral of y over the uniform grid x, starting at 0, fourth order in the spacing.

    Each interval [x_i, x_i+1] is integrated exactly for the cubic through the four nearest
    points: h/24 (-y_i-1 + 13 y_i + 13 y_i+1 - y_i+2) inside, the one-sided h/24 (9 y_0 + 19 y_1
    - 5 y_2 + y_3) in the first interval and its mirror in the last. Needs at least 4 points.
    """
    y = np.asarray(y, dtype=float)
    h = (x[-1] - x[0]) / (len(x) - 1)
    parts = np.empty(len(y) - 1)
    parts[1:-1] = -y[:-3] + 13.0 * y[1:-2] + 13.0 * y[2:-1] - y[3:]
    parts[0] = 9.0 * y[0] + 19.0 * y[1] - 5.0 * y[2] + y[3]
    parts[-1] = y[-4] - 5.0 * y[-3] + 19.0 * y[-2] + 9.0 * y[-1]
    return np.concatenate(([0.0], np.cumsum(parts * (h / 24.0))))


class SteadyStateError(ValueError):
    """The requested steady state does not exist or the iteration failed."""


@dataclass(frozen=True)
class SteadyShape(MeridianProfile):
    """The analytic steady tip on a uniform grid s (length unit)."""

    flow_coupling: np.ndarray
    iterations: int
    residual: float

    @property
    def growth_length(self) -> float:
        return float(self.s[-1])

    def curvature_at(self, s: np.ndarray) -> np.ndarray:
        """Meridional curvature interpolated (cubic, mirrored at the pole) at arc lengths s."""
        return self._curvature_spline(np.asarray(s, dtype=float))

    def outline_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r, z) interpolated (cubic) at arc lengths s."""
        out = self._outline_spline(np.asarray(s, dtype=float))
        return out[..., 0], out[..., 1]

    # The splines are made once per shape (a run compares itself with its reference at every
    # step; the reference has thousands of points).
    @cached_property
    def _curvature_spline(self):
        return even_spline(self.s, self.kappa_s)

    @cached_property
    def _outline_spline(self):
        return mirrored_spline(self.s, self.r, self.z)


def check_flow_coupling(nu: np.ndarray, tol: float = 1e-6) -> None:
    """Raise SteadyStateError unless nu(0) = 0, nu(s_N) = 1/2 and -1 < nu < 1."""
    nu = np.asarray(nu, dtype=float)
    if abs(nu[0]) > tol:
        raise SteadyStateError(
            f"a steady tip needs flow_coupling = 0 at the pole (kappa_s = kappa_theta there); got {nu[0]:.6g}")
    if abs(nu[-1] - 0.5) > tol:
        raise SteadyStateError(
            "a steady tip needs flow_coupling = 1/2 at the end of the growth zone so the curvature "
            f"vanishes where the dome meets the cylinder; got {nu[-1]:.6g}")
    if np.any(nu <= -1.0) or np.any(nu >= 1.0):
        raise SteadyStateError("flow_coupling must lie in (-1, 1) everywhere")
    if np.any(nu > 0.5 + tol):
        raise SteadyStateError("a steady tip needs flow_coupling <= 1/2 everywhere (kappa_s >= 0)")


def steady_shape(flow_coupling: Callable[[np.ndarray], np.ndarray] | np.ndarray, growth_length: float,
                 points: int = 2001, tol: float = 1e-12, max_iterations: int = 20000,
                 relaxation: float = 1.0, quadrature: str = "quartic") -> SteadyShape:
    """Iterate Eq. 13 from a hemisphere of arc length ``growth_length`` to the steady shape.

    ``flow_coupling`` is a function of arc length or an array on the uniform grid. With
    ``relaxation`` = 1 this is the paper's plain iteration; a smaller value blends each new
    curvature with the last (same fixed point) for profiles where the plain one oscillates.
    The integrals of Eq. 13 are taken by ``quadrature``: "quartic" (fourth order, the default:
    the shape is then an accurate reference, about 1e-12 at 4001 points for a smooth profile)
    or "trapezoid" (second order, about 1e-7 at 4001 points).
    """
    if quadrature not in QUADRATURES:
        raise ValueError(f"unknown quadrature {quadrature!r}; choose from {', '.join(QUADRATURES)}")
    cumulative = cumulative_quartic if quadrature == "quartic" else cumulative_trapezoid
    s = np.linspace(0.0, growth_length, points)
    nu = np.asarray(flow_coupling(s) if callable(flow_coupling) else flow_coupling, dtype=float)
    if nu.shape != s.shape:
        raise SteadyStateError("flow_coupling array does not match the number of points")
    check_flow_coupling(nu)
    target = 0.5 * np.pi
    kappa = np.full_like(s, target / growth_length)
    residual = np.inf
    for k in range(1, max_iterations + 1):
        phi = cumulative(kappa, s)
        r = cumulative(np.cos(phi), s)
        ratio = np.empty_like(s)
        ratio[1:] = np.sin(phi[1:]) / r[1:]
        ratio[0] = kappa[0]
        new = (1.0 - 2.0 * nu) * ratio
        new *= target / cumulative(new, s)[-1]
        residual = float(np.max(np.abs(new - kappa)) / new[0])
        kappa = relaxation * new + (1.0 - relaxation) * kappa
        if not np.all(np.isfinite(kappa)):
            raise SteadyStateError("steady-state iteration produced non-finite curvature")
        if residual < tol:
            break
    else:
        raise SteadyStateError(f"steady-state iteration did not converge in {max_iterations} iterations "
                               f"(residual {residual:.3g})")
    phi = cumulative(kappa, s)
    r = cumulative(np.cos(phi), s)
    z = -cumulative(np.sin(phi), s)
    z -= z[-1]
    kt = np.empty_like(s)
    kt[1:] = np.sin(phi[1:]) / r[1:]
    kt[0] = kappa[0]
    return SteadyShape(s=s, r=r, z=z, phi=phi, kappa_s=kappa, kappa_theta=kt, flow_coupling=nu,
                       iterations=k, residual=residual)


def steady_yield_stress(shape: SteadyShape, turgor: float, thickness: float, fraction: float) -> float:
    """A yield stress equal to ``fraction`` of the smallest effective stress of the shape."""
    sigma_s, sigma_theta = membrane_stresses(shape.kappa_s, shape.kappa_theta, turgor, thickness)
    sigma_e = TransverseWall(shape.flow_coupling).effective_stress(sigma_s, sigma_theta)
    return float(fraction * np.min(sigma_e))


def translation_extensibility(kappa_theta, phi, sigma_s, sigma_theta, wall, yield_stress, tip_speed: float):
    """The raw Phi(s) = U kappa_theta cos(phi) K / ((sigma_e - sigma_y)(sigma_theta - nu sigma_s)) for
    which a shape with these stresses translates at ``tip_speed`` (V_s = 0, eps_theta =
    U kappa_theta cos(phi)); also returns the excess sigma_e - sigma_y and the hoop flow direction
    (``d_t`` = df/dsigma_theta), whose signs say where it is meaningful. Not clipped."""
    sigma_e = wall.effective_stress(sigma_s, sigma_theta)
    d_s, d_t, d_n = wall.flow_direction(sigma_s, sigma_theta)
    K = np.sqrt(d_s * d_s + d_t * d_t + d_n * d_n)
    excess = sigma_e - yield_stress
    with np.errstate(divide="ignore", invalid="ignore"):
        phi_ext = tip_speed * kappa_theta * np.cos(phi) * K / (excess * d_t)
    return phi_ext, excess, d_t


def steady_extensibility(shape: SteadyShape, tip_speed: float, turgor: float, thickness: float,
                         yield_stress) -> np.ndarray:
    """Phi(s) = U kappa_theta cos(phi) K / ((sigma_e - sigma_y)(sigma_theta - nu sigma_s)).

    The extensibility (1/(stress time)) for which the steady shape translates at ``tip_speed``.
    ``yield_stress`` is a number or an array on the shape's grid.
    """
    sigma_s, sigma_theta = membrane_stresses(shape.kappa_s, shape.kappa_theta, turgor, thickness)
    phi_ext, excess, _ = translation_extensibility(shape.kappa_theta, shape.phi, sigma_s, sigma_theta,
                                                   TransverseWall(shape.flow_coupling), yield_stress, tip_speed)
    if np.any(excess <= 0.0):
        raise SteadyStateError("the yield stress reaches the effective stress of the steady shape; "
                               "no extensibility can make it grow there")
    phi_ext[-1] = 0.0 if abs(np.cos(shape.phi[-1])) < 1e-9 else phi_ext[-1]
    return np.maximum(phi_ext, 0.0)
