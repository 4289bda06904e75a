"""Membrane equilibrium of a pressurised axisymmetric shell (Eqs. 9-10).

Stresses are in the unit of the turgor (MPa by default); the wall thickness and the
curvatures share one length unit.
"""
from __future__ import annotations

import numpy as np


def hoop_stress_ratio(kappa_s, kappa_theta) -> np.ndarray:
    """sigma_theta / sigma_s = 2 - kappa_s / kappa_theta (1 on a sphere, 2 on a cylinder).

    sigma_s is tensile wherever kappa_theta > 0, so the wall is in compression exactly where
    this is negative (kappa_s > 2 kappa_theta: at the equator of an oblate spheroid of aspect
    below 1/sqrt(2), for example). The membrane equilibrium assumes a wall in tension.
    """
    return 2.0 - np.asarray(kappa_s, dtype=float) / np.asarray(kappa_theta, dtype=float)


def membrane_stresses(kappa_s, kappa_theta, turgor: float, thickness) -> tuple[np.ndarray, np.ndarray]:
    """Meridional and circumferential wall stress (sigma_s, sigma_theta).

    sigma_s = P / (2 delta kappa_theta); sigma_theta = sigma_s (2 - kappa_s / kappa_theta).
    """
    kappa_s = np.asarray(kappa_s, dtype=float)
    kappa_theta = np.asarray(kappa_theta, dtype=float)
    sigma_s = turgor / (2.0 * np.asarray(thickness, dtype=float) * kappa_theta)
    sigma_theta = sigma_s * hoop_stress_ratio(kappa_s, kappa_theta)
    return sigma_s, sigma_theta


def stress_anisotropy(sigma_s, sigma_theta) -> np.ndarray:
    """S = (sigma_theta - sigma_s) / (sigma_theta + sigma_s); 0 at the pole, 1/3 on a cylinder."""
    sigma_s = np.asarray(sigma_s, dtype=float)
    sigma_theta = np.asarray(sigma_theta, dtype=float)
    return (sigma_theta - sigma_s) / (sigma_theta + sigma_s)

