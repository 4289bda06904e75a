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

The operators are built in O(n^2) operations besides one product of two n x n matrices per
parity (about 0.15 s of CPU at 513 points): the Vandermonde inverse at the Lobatto points is
a discrete cosine transform, the antiderivative acts on all coefficient columns at once,
interpolants are barycentric, and only the Chebyshev degrees of a function's parity are kept
(the others vanish).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as C

ODD, EVEN = -1, +1


def _lobatto_points(m: int) -> np.ndarray:
    """Gauss-Lobatto points y_j = cos(pi j / m), j = 0..m (descending)."""
    return np.cos(np.pi * np.arange(m + 1) / m)


def _signs(m: int) -> np.ndarray:
    """c_j (-1)^j of the Lobatto points, c = 2 at both ends and 1 between."""
    c = np.ones(m + 1)
    c[0] = c[-1] = 2.0
    return c * (-1.0) ** np.arange(m + 1)


def _half_derivative(y: np.ndarray, n: int) -> np.ndarray:
    """The rows at the half points (full points N, N - 1, ..., 0) of the collocation derivative
    matrix on the full interval (Trefethen's cheb, with the negative-sum diagonal): n x (M + 1)."""
    m = y.size - 1
    rows = np.arange(n - 1, -1, -1)
    c = _signs(m)
    dy = y[rows, None] - y[None, :]
    diagonal = (np.arange(n), rows)
    dy[diagonal] = 1.0
    D = np.outer(c[rows], 1.0 / c)
    D /= dy
    D[diagonal] = 0.0
    D[diagonal] = -D.sum(axis=1)
    return D


def _lobatto_inverse(m: int, degrees: np.ndarray) -> np.ndarray:
    """Rows ``degrees`` of the inverse of the Chebyshev Vandermonde matrix T_k(y_j) at the m + 1
    Lobatto points (values -> coefficients): the discrete cosine transform
    c_k = 2 / (m w_k) sum_j f_j T_k(y_j) / w_j, with w = 2 at both ends and 1 between."""
    cosines = np.cos((np.pi / m) * np.arange(2 * m))  # T_k(y_j) = cos(pi (k j mod 2m) / m)
    w = np.ones(m + 1)
    w[0] = w[-1] = 0.5
    out = cosines[np.outer(degrees, np.arange(m + 1)) % (2 * m)]
    out *= (2.0 / m) * w[degrees, None]
    out *= w
    return out


def _fold(full: np.ndarray, n: int, parity: int) -> np.ndarray:
    """``full @ E``: a matrix acting on the M + 1 values of the full interval (descending points,
    the pole at column n - 1), made to act on the n half values of a function of ``parity``."""
    N = n - 1
    out = full[:, N::-1].copy()  # half point k is full point N - k ...
    out[:, 1:] += parity * full[:, N + 1:]  # ... and its mirror, full point N + k
    if parity == ODD:
        out[:, 0] = 0.0  # an odd function vanishes at the pole
    return out


def _degrees(m: int, parity: int) -> np.ndarray:
    """The Chebyshev degrees 0..m of a function of ``parity``: even degrees or odd ones."""
    return np.arange(0 if parity == EVEN else 1, m + 1, 2)


def _series_at_lobatto(m: int, a: np.ndarray) -> np.ndarray:
    """Values at the Lobatto points y_j, j = 0..m, of the Chebyshev series whose coefficients of
    degrees 0..m are the rows of ``a`` (each column a series): a discrete cosine transform, done by
    an FFT of the series' even extension (a_0, ..., a_m, a_{m-1}, ..., a_1)."""
    at = a.T
    ext = np.concatenate((at, at[:, -2:0:-1]), axis=1)  # one series a row: contiguous transforms
    # The FFT gives a_0 + (-1)^j a_m + 2 sum_{0<k<m} a_k cos(pi k j / m).
    values = np.fft.rfft(ext, axis=1).real.T
    values += a[0]
    values[0::2] += a[m]
    values[1::2] -= a[m]
    values *= 0.5
    return values


def _antiderivative_at_half_points(n: int, degrees: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Values at the half points (pole first) of the antiderivatives, zero at 0, of the Chebyshev
    series whose coefficients of degrees ``degrees`` (every other degree up to M = 2 (n - 1)) are
    the rows of ``coef`` (each column a series), the others zero.

    numpy's ``chebint`` on all columns at once: b_1 = c_0 - c_2 / 2, b_i = (c_{i-1} - c_{i+1}) / (2 i),
    and b_0 such that the series vanishes at 0, where T_i(0) = cos(i pi / 2).
    """
    N = n - 1
    m = 2 * N
    nxt = np.zeros_like(coef)
    nxt[:-1] = coef[1:]  # c_{k+2}, zero past the last degree
    up = degrees + 1  # the degrees of the antiderivative, besides the constant
    b = (coef - nxt) / (2.0 * up)[:, None]
    if degrees[0] == 0:
        b[0] = coef[0] - 0.5 * nxt[0]
    t_zero = np.where(up % 2 == 0, np.where(up % 4 == 0, 1.0, -1.0), 0.0)
    full = np.zeros((m + 1, coef.shape[1]))
    full[0] = -(t_zero @ b)
    inside = up <= m
    full[up[inside]] = b[inside]
    # Degree m + 1 at the Lobatto points of degree m: T_{m+1}(y_j) = T_{m-1}(y_j).
    full[m - 1] += b[~inside].sum(axis=0)
    return _series_at_lobatto(m, full)[N::-1]


def _barycentric(xq: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The matrix of the polynomial interpolant through the Lobatto points ``y`` at ``xq``
    (barycentric formula, weights (-1)^j halved at both ends): len(xq) x (M + 1)."""
    return barycentric_rows(xq, y, 1.0 / _signs(y.size - 1))


def barycentric_rows(xq: np.ndarray, y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The matrix of the interpolant through the points ``y`` with barycentric weights ``w`` at
    ``xq`` (the global basis's and each element's): len(xq) x len(y)."""
    dx = xq[:, None] - y[None, :]
    hit = dx == 0.0
    dx[hit] = 1.0
    L = w / dx
    L /= L.sum(axis=1, keepdims=True)
    rows = np.flatnonzero(hit.any(axis=1))
    if rows.size:  # a query point on a collocation point takes its value
        L[rows] = hit[rows]
    return L


@dataclass(frozen=True)
class HalfChebyshev:
    """Parity-restricted collocation operators on n points of [0, 1] (n >= 3)."""

    n: int
    x: np.ndarray = field(repr=False)
    _coef: dict = field(repr=False)   # parity -> its degrees' rows of (half values -> coefficients)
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
        flat = xq.reshape(-1)
        if flat.size and np.all(np.abs(flat) <= 1.0):
            L = _fold(_barycentric(flat, _lobatto_points(self.intervals)), self.n, parity)
        else:  # outside the interval: the Chebyshev series itself
            degrees = _degrees(self.intervals, parity)
            L = C.chebvander(flat, self.intervals)[:, degrees] @ self._coef[parity]
        return L.reshape(xq.shape + (self.n,))

    def interpolate(self, values: np.ndarray, xq, parity: int) -> np.ndarray:
        return self.interpolation(xq, parity) @ values

    def coefficients(self, values: np.ndarray, parity: int) -> np.ndarray:
        """Chebyshev coefficients (degree 0..M) of the mirrored interpolant."""
        out = np.zeros((self.intervals + 1,) + np.shape(values)[1:])
        out[_degrees(self.intervals, parity)] = self._coef[parity] @ values
        return out


@lru_cache(maxsize=64)
def half_chebyshev(n: int) -> HalfChebyshev:
    """The operators for n points on [0, 1] (cached: they depend on n only)."""
    if n < 3:
        raise ValueError("half-interval Chebyshev collocation needs at least 3 points")
    N = n - 1
    M = 2 * N
    y = _lobatto_points(M)
    D = _half_derivative(y, n)
    coef, ints = {}, {}
    for parity in (ODD, EVEN):
        degrees = _degrees(M, parity)
        coef[parity] = _fold(_lobatto_inverse(M, degrees), n, parity)
        # The antiderivative of the interpolant, zero at x = 0, at the half points.
        ints[parity] = _antiderivative_at_half_points(n, degrees, coef[parity])
    x = np.sin(np.pi * np.arange(n) / (2 * N))
    x[0], x[-1] = 0.0, 1.0
    ops = dict(
        d_odd=_fold(D, n, ODD), d_even=_fold(D, n, EVEN),
        int_even=ints[EVEN], int_odd=ints[ODD],
    )
    ops["d_even"][0] = 0.0             # odd result vanishes at the pole
    ops["int_even"][0] = 0.0
    for v in list(ops.values()) + list(coef.values()):
        v.setflags(write=False)
    return HalfChebyshev(n=n, x=x, _coef=coef, **ops)
