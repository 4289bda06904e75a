"""Chebyshev collocation on the half interval [0, 1] for functions of known parity.

A function on the meridian that is odd in s about the pole (phi, r, V_s) or even (kappa_s,
kappa_theta, z, V_n) is represented by its values at the non-negative half of the
Chebyshev-Gauss-Lobatto points of [-1, 1] with an even number M = 2 (n - 1) of intervals:

    x_k = sin(k pi / (2 (n - 1))),   k = 0 .. n - 1,   x_0 = 0 (the pole), x_{n-1} = 1

The mirror half follows from the parity, so the pole is an ordinary interior point of the full
interval and needs no boundary treatment: derivatives, integrals and interpolants are those of
the degree-M polynomial interpolant of the mirrored function. All operators are dense
(n x n) matrices; every matrix acts on the values of one parity and returns values of the
stated parity, pole first.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as C

ODD, EVEN = -1, +1


def _cheb_diff(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Lobatto points y_j = cos(pi j / m), j = 0..m (descending) and the collocation
    derivative matrix (Trefethen's cheb, with the negative-sum diagonal)."""
    j = np.arange(m + 1)
    y = np.cos(np.pi * j / m)
    c = np.ones(m + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** j
    dy = y[:, None] - y[None, :]
    D = np.outer(c, 1.0 / c) / (dy + np.eye(m + 1))
    D -= np.diag(D.sum(axis=1))
    return y, D


@dataclass(frozen=True)
class HalfChebyshev:
    """Parity-restricted collocation operators on n points of [0, 1] (n >= 3)."""

    n: int
    x: np.ndarray = field(repr=False)
    _expand: dict = field(repr=False)
    _vinv: np.ndarray = field(repr=False)
    d_odd: np.ndarray = field(repr=False)    # d/dx of an odd function -> even values
    d_even: np.ndarray = field(repr=False)   # d/dx of an even function -> odd values
    int_even: np.ndarray = field(repr=False)  # integral_0^x of an even function -> odd values
    int_odd: np.ndarray = field(repr=False)   # integral_0^x of an odd function -> even values

    @property
    def intervals(self) -> int:
        return 2 * (self.n - 1)

    def interpolation(self, xq, parity: int) -> np.ndarray:
        """Matrix giving the interpolant of a function of ``parity`` at the points ``xq`` in [0, 1]."""
        xq = np.asarray(xq, dtype=float)
        return C.chebvander(xq, self.intervals) @ self._vinv @ self._expand[parity]

    def interpolate(self, values: np.ndarray, xq, parity: int) -> np.ndarray:
        return self.interpolation(xq, parity) @ values

    def coefficients(self, values: np.ndarray, parity: int) -> np.ndarray:
        """Chebyshev coefficients (degree 0..M) of the mirrored interpolant."""
        return self._vinv @ (self._expand[parity] @ values)


@lru_cache(maxsize=64)
def half_chebyshev(n: int) -> HalfChebyshev:
    """The operators for n points on [0, 1] (cached: they depend on n only)."""
    if n < 3:
        raise ValueError("half-interval Chebyshev collocation needs at least 3 points")
    N = n - 1
    M = 2 * N
    y, D = _cheb_diff(M)
    # Half point k (pole first) is full point j = N - k.
    R = np.zeros((n, M + 1))
    R[np.arange(n), N - np.arange(n)] = 1.0
    expand = {}
    for parity in (ODD, EVEN):
        E = np.zeros((M + 1, n))
        for j in range(M + 1):
            if j <= N:
                E[j, N - j] = 1.0
            else:
                E[j, j - N] = float(parity)
        if parity == ODD:
            E[:, 0] = 0.0  # an odd function vanishes at the pole
        expand[parity] = E
    V = C.chebvander(y, M)
    vinv = np.linalg.inv(V)
    # Antiderivative of the interpolant, zero at x = 0, sampled at the points.
    integ = np.zeros((M + 2, M + 1))
    for i in range(M + 1):
        e = np.zeros(M + 1)
        e[i] = 1.0
        integ[:, i] = C.chebint(e)
    A = C.chebvander(y, M + 1) @ integ @ vinv
    A0 = C.chebvander(np.zeros(1), M + 1) @ integ @ vinv
    A = A - A0
    x = np.sin(np.pi * np.arange(n) / (2 * N))
    x[0], x[-1] = 0.0, 1.0
    ops = dict(
        d_odd=R @ D @ expand[ODD], d_even=R @ D @ expand[EVEN],
        int_even=R @ A @ expand[EVEN], int_odd=R @ A @ expand[ODD],
    )
    ops["d_even"][0] = 0.0             # odd result vanishes at the pole
    ops["int_even"][0] = 0.0
    for v in ops.values():
        v.setflags(write=False)
    return HalfChebyshev(n=n, x=x, _expand=expand, _vinv=vinv, **ops)
