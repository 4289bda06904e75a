"""Viscoplastic constitutive law: Hill yield criterion and Prager flow rule (Eqs. 1-5).

Two wall models share one interface. ``TransverseWall`` is the transversely isotropic wall
with flow coupling nu (Eq. 5); ``HillWall`` is the fully anisotropic wall with Hill
coefficients F, G, H. Both give strain rates (1/time) from plane stresses (stress unit),
extensibility Phi (1/(stress time)) and yield stress sigma_y (stress unit).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .equilibrium import membrane_stresses

# The flow coupling of a transversely isotropic wall that sets none: the isotropic (von Mises) wall.
DEFAULT_FLOW_COUPLING = 0.5
_TINY = np.finfo(float).tiny


@dataclass(frozen=True)
class StrainRates:
    """Strain rates of the wall (1/time): meridional, circumferential, normal."""

    s: np.ndarray
    theta: np.ndarray
    n: np.ndarray
    effective_stress: np.ndarray
    excess_stress: np.ndarray

    def magnitude(self) -> np.ndarray:
        """|eps| = sqrt(eps_s^2 + eps_theta^2 + eps_n^2)."""
        return np.sqrt(self.s**2 + self.theta**2 + self.n**2)


def _flow(direction_s, direction_theta, direction_n, sigma_e, extensibility, yield_stress) -> StrainRates:
    norm = np.sqrt(direction_s * direction_s + direction_theta * direction_theta + direction_n * direction_n)
    excess = np.maximum(sigma_e - yield_stress, 0.0)
    # Where the wall does not yield, excess = 0 and so is the rate (norm > 0 wherever excess > 0).
    scale = extensibility * excess / np.maximum(norm, _TINY)
    return StrainRates(
        s=scale * direction_s,
        theta=scale * direction_theta,
        n=scale * direction_n,
        effective_stress=sigma_e,
        excess_stress=excess,
    )


@dataclass(frozen=True)
class HillWall:
    """Fully anisotropic wall: Hill coefficients F, G, H (dimensionless, scalars or arrays).

    sigma_e^2 = F sigma_theta^2 + G sigma_s^2 + H (sigma_s - sigma_theta)^2 under plane stress.
    """

    F: object
    G: object
    H: object

    @classmethod
    def from_yield_stresses(cls, yield_s, yield_theta, yield_n, reference=None) -> "HillWall":
        """Coefficients from the uniaxial yield stresses (Eq. 2); ``reference`` defaults to yield_s."""
        ref = yield_s if reference is None else reference
        a = (ref / yield_s) ** 2  # G + H
        b = (ref / yield_theta) ** 2  # F + H
        c = (ref / yield_n) ** 2  # F + G
        return cls(F=(b + c - a) / 2.0, G=(a + c - b) / 2.0, H=(a + b - c) / 2.0)

    def effective_stress(self, sigma_s, sigma_theta) -> np.ndarray:
        """Hill effective stress with sigma_n = 0 (stress unit)."""
        value = self.F * sigma_theta**2 + self.G * sigma_s**2 + self.H * (sigma_s - sigma_theta) ** 2
        return np.sqrt(np.maximum(value, 0.0))

    def flow_direction(self, sigma_s, sigma_theta):
        """Gradient of f = sigma_e^2 / 2 with respect to (sigma_s, sigma_theta, sigma_n)."""
        F, G, H = self.F, self.G, self.H
        return (
            (G + H) * sigma_s - H * sigma_theta,
            (F + H) * sigma_theta - H * sigma_s,
            -(G * sigma_s + F * sigma_theta),
        )

    def strain_rates(self, sigma_s, sigma_theta, extensibility, yield_stress) -> StrainRates:
        """eps_i = Phi (sigma_e - sigma_y)_+ (df/dsigma_i) / |grad f|."""
        sigma_s = np.asarray(sigma_s, dtype=float)
        sigma_theta = np.asarray(sigma_theta, dtype=float)
        ds, dt, dn = self.flow_direction(sigma_s, sigma_theta)
        return _flow(ds, dt, dn, self.effective_stress(sigma_s, sigma_theta), extensibility, yield_stress)


@dataclass(frozen=True)
class TransverseWall:
    """Transversely isotropic wall with flow coupling nu (dimensionless, scalar or array).

    nu = 1/2 is the isotropic (von Mises) wall; tip-growing walls have 0 <= nu < 1.
    """

    flow_coupling: object

    def as_hill(self) -> HillWall:
        """The same wall in Hill form: F = G = 1 - nu, H = nu."""
        nu = self.flow_coupling
        return HillWall(F=1.0 - np.asarray(nu), G=1.0 - np.asarray(nu), H=np.asarray(nu))

    def effective_stress(self, sigma_s, sigma_theta) -> np.ndarray:
        """sigma_e = sqrt(sigma_s^2 + sigma_theta^2 - 2 nu sigma_s sigma_theta) (stress unit)."""
        nu = self.flow_coupling
        value = sigma_s * sigma_s + sigma_theta * sigma_theta - 2.0 * nu * sigma_s * sigma_theta
        return np.sqrt(np.maximum(value, 0.0))

    def flow_direction(self, sigma_s, sigma_theta):
        """Gradient of f = sigma_e^2 / 2 with F = G = 1 - nu, H = nu."""
        nu = self.flow_coupling
        return (
            sigma_s - nu * sigma_theta,
            sigma_theta - nu * sigma_s,
            -(1.0 - nu) * (sigma_s + sigma_theta),
        )

    def strain_rates(self, sigma_s, sigma_theta, extensibility, yield_stress) -> StrainRates:
        """Eq. 5: eps = Phi (sigma_e - sigma_y)_+ (grad f) / K."""
        sigma_s = np.asarray(sigma_s, dtype=float)
        sigma_theta = np.asarray(sigma_theta, dtype=float)
        ds, dt, dn = self.flow_direction(sigma_s, sigma_theta)
        return _flow(ds, dt, dn, self.effective_stress(sigma_s, sigma_theta), extensibility, yield_stress)


def strain_rate_anisotropy(eps_s, eps_theta) -> np.ndarray:
    """A = (eps_theta - eps_s) / (eps_theta + eps_s)."""
    eps_s = np.asarray(eps_s, dtype=float)
    eps_theta = np.asarray(eps_theta, dtype=float)
    return (eps_theta - eps_s) / (eps_theta + eps_s)


def transverse_anisotropy(stress_anisotropy, flow_coupling) -> np.ndarray:
    """Eq. 17: A = S (1 + nu) / (1 - nu) for the transversely isotropic wall."""
    return np.asarray(stress_anisotropy) * (1.0 + np.asarray(flow_coupling)) / (1.0 - np.asarray(flow_coupling))


def flow_coupling_from_anisotropy(strain_anisotropy, stress_anisotropy) -> np.ndarray:
    """Eq. 11: nu = (A - S) / (A + S)."""
    A = np.asarray(strain_anisotropy, dtype=float)
    S = np.asarray(stress_anisotropy, dtype=float)
    return (A - S) / (A + S)


def yield_curvatures(wall, kappa_theta, turgor: float, thickness, yield_stress) -> tuple[np.ndarray, np.ndarray]:
    """The two meridional curvatures at which the wall is at its yield stress (length^-1), as
    (lower, upper), with kappa_theta, the turgor and the thickness held (equilibrium, Eqs. 9-10).

    sigma_s does not depend on kappa_s and sigma_theta falls linearly with it, so sigma_e^2 is a
    parabola in kappa_s whose least value is at sigma_theta = H sigma_s / (F + H) ((2 - nu)
    kappa_theta for a transversely isotropic wall). Between the two roots the wall is below its
    yield stress and rests; below the lower one its circumferential rate eps_theta is positive,
    above the upper one negative. NaN where the wall yields at every kappa_s (no root)."""
    hill = wall.as_hill() if hasattr(wall, "as_hill") else wall
    kappa_theta = np.asarray(kappa_theta, dtype=float)
    sigma_s, _ = membrane_stresses(0.0, kappa_theta, turgor, thickness)
    f, g, h = (np.asarray(c, dtype=float) for c in (hill.F, hill.G, hill.H))
    # (F + H) st^2 - 2 H ss st + (G + H) ss^2 - sy^2 = 0 for st = sigma_theta
    a = f + h
    disc = (h * sigma_s) ** 2 - a * ((g + h) * sigma_s**2 - np.asarray(yield_stress, dtype=float) ** 2)
    root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
    high_stress = (h * sigma_s + root) / a   # the larger sigma_theta: the smaller kappa_s
    low_stress = (h * sigma_s - root) / a
    return kappa_theta * (2.0 - high_stress / sigma_s), kappa_theta * (2.0 - low_stress / sigma_s)
