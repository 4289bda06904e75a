"""Trigonometric collocation on [0, 1] for a closed meridian: both ends are poles.

On a meridian that closes on the axis at both ends (a whole sphere), every function has a parity
about each pole. With x = s / s_N, the normal angle phi runs from 0 to pi, is odd about x = 0 and
phi - pi is odd about x = 1; r and V_s share that parity (with r(1) = V_s(1) = 0); kappa_s,
kappa_theta, z and V_n are even about both poles. Mirrored at both poles such a function is
periodic with period 2, so it is represented by a trigonometric series on n = M + 1 uniform
points x_j = j / M (both poles included, as ordinary points of the periodic extension):

    "odd" functions  (phi, r):      a x + sum_{k=1}^{M-1} b_k sin(k pi x)    (values at j = 1..M)
    "even" functions (kappa, V_n):  sum_{k=0}^{M} a_k cos(k pi x)            (values at j = 0..M)

The linear term carries the value at the far pole (pi for phi; 0 for r on a closed outline).
The operators have the interface of ``chebyshev.HalfChebyshev``: dense n x n matrices acting on
the values of one parity, pole first; derivatives, integrals from the pole and interpolants are
those of the series.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .chebyshev import EVEN, ODD


def _odd_basis(x: np.ndarray, m: int, kind: str) -> np.ndarray:
    """The odd basis (x, sin(k pi x), k = 1..m-1), its derivative ("d") or its integral from 0 ("int")."""
    k = np.arange(1, m) * np.pi
    kx = np.outer(x, k)
    if kind == "value":
        return np.column_stack((x, np.sin(kx)))
    if kind == "d":
        return np.column_stack((np.ones_like(x), np.cos(kx) * k))
    return np.column_stack((0.5 * x * x, (1.0 - np.cos(kx)) / k))


def _even_basis(x: np.ndarray, m: int, kind: str) -> np.ndarray:
    """The even basis (cos(k pi x), k = 0..m), its derivative ("d") or its integral from 0 ("int")."""
    k = np.arange(0, m + 1) * np.pi
    kx = np.outer(x, k)
    if kind == "value":
        return np.cos(kx)
    if kind == "d":
        return -np.sin(kx) * k
    out = np.empty_like(kx)
    out[:, 0] = x
    out[:, 1:] = np.sin(kx[:, 1:]) / k[1:]
    return out


@dataclass(frozen=True)
class ClosedTrigonometric:
    """Double-parity collocation operators on n uniform points of [0, 1] (n >= 5)."""

    n: int
    x: np.ndarray = field(repr=False)
    _inverse: dict = field(repr=False)
    d_odd: np.ndarray = field(repr=False)    # d/dx of an odd function -> even values
    d_even: np.ndarray = field(repr=False)   # d/dx of an even function -> odd values (0 at both poles)
    int_even: np.ndarray = field(repr=False)  # integral_0^x of an even function -> odd values
    int_odd: np.ndarray = field(repr=False)   # integral_0^x of an odd function -> even values

    @property
    def intervals(self) -> int:
        return self.n - 1

    def _basis(self, xq, parity: int, kind: str = "value") -> np.ndarray:
        xq = np.atleast_1d(np.asarray(xq, dtype=float))
        return (_odd_basis if parity == ODD else _even_basis)(xq, self.intervals, kind)

    def interpolation(self, xq, parity: int) -> np.ndarray:
        """Matrix giving the interpolant of a function of ``parity`` at the points ``xq`` in [0, 1]."""
        return self._basis(xq, parity) @ self._inverse[parity]

    def interpolate(self, values: np.ndarray, xq, parity: int) -> np.ndarray:
        return self.interpolation(xq, parity) @ values

    def coefficients(self, values: np.ndarray, parity: int) -> np.ndarray:
        """Series coefficients (for ODD: the linear term first, then the sines by wavenumber)."""
        return self._inverse[parity] @ values


@lru_cache(maxsize=32)
def closed_trigonometric(n: int) -> ClosedTrigonometric:
    """The operators for n uniform points on [0, 1] (cached: they depend on n only)."""
    if n < 5:
        raise ValueError("closed-meridian collocation needs at least 5 points")
    m = n - 1
    x = np.arange(n) / m
    # Values -> coefficients. An odd function's value at the pole is 0 and is not used.
    odd_inv = np.zeros((m, n))
    odd_inv[:, 1:] = np.linalg.inv(_odd_basis(x[1:], m, "value"))
    even_inv = np.linalg.inv(_even_basis(x, m, "value"))
    inverse = {ODD: odd_inv, EVEN: even_inv}
    ops = dict(d_odd=_odd_basis(x, m, "d") @ odd_inv, d_even=_even_basis(x, m, "d") @ even_inv,
               int_even=_even_basis(x, m, "int") @ even_inv, int_odd=_odd_basis(x, m, "int") @ odd_inv)
    ops["d_even"][[0, -1]] = 0.0  # the derivative of an even function vanishes at both poles
    ops["int_even"][0] = 0.0
    for v in list(ops.values()) + [odd_inv, even_inv]:
        v.setflags(write=False)
    return ClosedTrigonometric(n=n, x=x, _inverse=inverse, **ops)
