"""Velocities of the wall from its strain rates (Eqs. 6-8 and 14-16).

Velocities are in length/time, in the frame where the end of the growth zone has no
tangential velocity (V_s(s_N) = 0): the base of the cell is at rest.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Geometry


@dataclass(frozen=True)
class Velocities:
    """Tangential (V_s) and normal (V_n) velocity of material points (length/time)."""

    tangential: np.ndarray
    normal: np.ndarray


def cumulative_trapezoid(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Running trapezoid integral of y over x, starting at 0."""
    return np.concatenate(([0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))))


def velocities(geom: Geometry, eps_s: np.ndarray, eps_theta: np.ndarray) -> Velocities:
    """V_s and V_n from the in-plane strain rates.

    V_s(s) = sin(phi) * I(s), I(s) = integral_{s_N}^{s} [eps_s - (kappa_s/kappa_theta) eps_theta] / sin(phi) ds'
    V_n(s) = eps_theta / kappa_theta - cos(phi) I(s)

    The second form of V_n uses V_s cos(phi) / r = kappa_theta cos(phi) I, which has no
    singularity at the pole. The integrand vanishes at a pole by symmetry (it is odd in s).
    """
    sin_phi = np.sin(geom.phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = velocity_integrand(eps_s, eps_theta, geom.kappa_s, geom.kappa_theta, sin_phi, geom.closed)
    running = cumulative_trapezoid(h, geom.s)
    v_s, v_n = velocities_from_integral(running - running[-1], eps_theta, geom.kappa_theta, sin_phi, np.cos(geom.phi))
    return Velocities(tangential=v_s, normal=v_n)


def velocity_integrand(eps_s, eps_theta, kappa_s, kappa_theta, sin_phi, closed: bool = False) -> np.ndarray:
    """[eps_s - (kappa_s/kappa_theta) eps_theta] / sin(phi), 0 at the pole (and at a closing far pole).

    Arrays along the meridian (axis 0), optionally with one column per state (axis 1). The pole
    divides 0 by 0 before it is set: call it under ``np.errstate(divide=..., invalid="ignore")``."""
    h = (eps_s - kappa_s / kappa_theta * eps_theta) / sin_phi
    h[0] = 0.0
    if closed:
        h[-1] = 0.0
    return h


def velocities_from_integral(integral, eps_theta, kappa_theta, sin_phi, cos_phi) -> tuple[np.ndarray, np.ndarray]:
    """(V_s, V_n) from I(s) = integral_{s_N}^{s} of ``velocity_integrand``: V_s = sin(phi) I and
    V_n = eps_theta / kappa_theta - cos(phi) I (Eqs. 14-16; the scheme chooses how to integrate)."""
    return sin_phi * integral, eps_theta / kappa_theta - cos_phi * integral


def strain_rates_from_velocities(geom: Geometry, v_s: np.ndarray, v_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. 6-7 evaluated with finite differences: (eps_s, eps_theta) (1/time).

    eps_s = dV_s/ds + kappa_s V_n; eps_theta = V_s cos(phi)/r + kappa_theta V_n
    (at the pole V_s cos(phi)/r is replaced by its limit dV_s/ds).
    """
    dv = np.gradient(v_s, geom.s, edge_order=2)
    eps_s = dv + geom.kappa_s * v_n
    hoop = np.empty_like(v_s)
    hoop[1:] = v_s[1:] * np.cos(geom.phi[1:]) / geom.r[1:]
    hoop[0] = dv[0]
    if geom.closed:
        hoop[-1] = dv[-1]
    eps_theta = hoop + geom.kappa_theta * v_n
    return eps_s, eps_theta
