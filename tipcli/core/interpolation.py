"""The cubic spline interpolant with not-a-knot ends, in NumPy.

The outlines, the initial shapes and the tabulated wall properties are read through this
interpolant (mirrored at the pole by ``geometry.even_spline`` and ``geometry.mirrored_spline``,
so that the pole is an interior point and only the far ends use the not-a-knot rule). It is the
same interpolant as ``scipy.interpolate.CubicSpline``'s default (the test suite checks the two
to round-off); having it here keeps SciPy out of a run's start-up.
"""
from __future__ import annotations

import numpy as np

# From this many knots the slopes are found by cyclic reduction (NumPy operations on halving
# systems) rather than by recurrences over Python floats (faster below it).
# Kept: every build's 16 001-knot spline, 11 ms against 77 ms by recurrences, no SciPy import (docs/performance.md).
CYCLIC_REDUCTION = 500


class CubicSpline:
    """The C2 piecewise cubic through (x_i, y_i) whose third derivative is also continuous at
    x_1 and x_{m-2} (not-a-knot). ``y`` may have trailing dimensions (columns interpolated
    together). Beyond the knots the end pieces are extended. With 3 knots it is the parabola,
    with 2 the straight line through them. ``banded``: solve for the slopes with
    ``scipy.linalg.solve_banded``, faster from a few hundred knots but an import of a few
    tenths of a second (worth it where a spline is made at every step of a long run).
    """

    def __init__(self, x, y, banded: bool = False):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.ndim != 1 or len(x) < 2 or y.shape[0] != len(x):
            raise ValueError("a spline needs at least 2 knots and one value per knot")
        h = np.diff(x)
        if not np.all(h > 0):
            raise ValueError("the spline's knots must increase strictly")
        self.x = x
        self._tail = y.shape[1:]
        values = y.reshape(len(x), -1)
        delta = np.diff(values, axis=0) / h[:, None]
        slopes = _slopes(h, delta, banded)
        hh = h[:, None]
        # y = y_i + s_i t + c2 t^2 + c3 t^3 with t = x - x_i on piece i
        self._c = (values[:-1], slopes[:-1], (3.0 * delta - 2.0 * slopes[:-1] - slopes[1:]) / hh,
                   (slopes[:-1] + slopes[1:] - 2.0 * delta) / hh**2)

    def __call__(self, x, nu: int = 0) -> np.ndarray:
        """The spline (nu = 0) or its nu-th derivative (nu = 1, 2, 3) at x."""
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        i = np.clip(np.searchsorted(self.x, flat, side="right") - 1, 0, len(self.x) - 2)
        t = (flat - self.x[i])[:, None]
        c0, c1, c2, c3 = (c[i] for c in self._c)
        if nu == 0:
            out = c0 + t * (c1 + t * (c2 + t * c3))
        elif nu == 1:
            out = c1 + t * (2.0 * c2 + 3.0 * t * c3)
        elif nu == 2:
            out = 2.0 * c2 + 6.0 * t * c3
        elif nu == 3:
            out = 6.0 * c3
        else:
            raise ValueError("the derivative order nu must be 0, 1, 2 or 3")
        return out.reshape(x.shape + self._tail)


def _slopes(h: np.ndarray, delta: np.ndarray, banded: bool = False) -> np.ndarray:
    """The spline's first derivative at every knot (one column per interpolated column)."""
    m = len(h) + 1
    if m == 2:
        return np.vstack((delta, delta))
    if m == 3:  # the parabola through the three points
        curv = (delta[1] - delta[0]) / (h[0] + h[1])
        return np.vstack((delta[0] - curv * h[0], delta[0] + curv * h[0], delta[1] + curv * h[1]))
    # The tridiagonal system for the slopes: interior rows are the continuity of the second
    # derivative, the end rows the continuity of the third at the second and last-but-one knots.
    lower = np.empty(m)
    diag = np.empty(m)
    upper = np.empty(m)
    rhs = np.empty((m, delta.shape[1]))
    lower[1:-1] = h[1:]
    diag[1:-1] = 2.0 * (h[:-1] + h[1:])
    upper[1:-1] = h[:-1]
    rhs[1:-1] = 3.0 * (h[1:, None] * delta[:-1] + h[:-1, None] * delta[1:])
    a, b = h[0], h[1]
    diag[0], upper[0] = b, a + b
    rhs[0] = ((a + 2.0 * (a + b)) * b * delta[0] + a * a * delta[1]) / (a + b)
    a, b = h[-1], h[-2]
    lower[-1], diag[-1] = a + b, b
    rhs[-1] = (a * a * delta[-2] + (2.0 * (a + b) + a) * b * delta[-1]) / (a + b)
    if banded:  # kept: 0.25 ms against 0.62 ms by recurrences per remesh at 161 knots (docs/performance.md)
        from scipy.linalg import solve_banded

        bands = np.zeros((3, m))
        bands[0, 1:] = upper[:-1]
        bands[1] = diag
        bands[2, :-1] = lower[1:]
        return solve_banded((1, 1), bands, rhs, check_finite=False)
    if m > CYCLIC_REDUCTION:
        return _cyclic_reduction(lower, diag, upper, rhs)
    return _tridiagonal(lower, diag, upper, rhs)


def _tridiagonal(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve the tridiagonal system (row i: lower[i] u[i-1] + diag[i] u[i] + upper[i] u[i+1] =
    rhs[i]) by elimination without pivoting (the spline's systems are diagonally dominant but for
    their end rows, whose pivots stay positive). The recurrences run over Python floats: below
    ``CYCLIC_REDUCTION`` knots that is faster than NumPy operations, and needs no SciPy."""
    lo, up = lower.tolist(), upper.tolist()
    factors = [0.0]
    pivots = [float(diag[0])]
    pivot = pivots[0]
    for l_i, d_i, u_prev in zip(lo[1:], diag[1:].tolist(), up[:-1]):
        f = l_i / pivot
        pivot = d_i - f * u_prev
        factors.append(f)
        pivots.append(pivot)
    out = np.empty_like(rhs)
    for col in range(rhs.shape[1]):
        values = rhs[:, col].tolist()
        prev = values[0]
        forward = [prev]
        for f, v in zip(factors[1:], values[1:]):
            prev = v - f * prev
            forward.append(prev)
        u = forward[-1] / pivots[-1]
        back = [u]
        for w, p, u_i in zip(reversed(forward[:-1]), reversed(pivots[:-1]), reversed(up[:-1])):
            u = (w - u_i * u) / p
            back.append(u)
        out[:, col] = back[::-1]
    return out


def _cyclic_reduction(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """The spline's tridiagonal system (as for ``_tridiagonal``, m >= 4) by cyclic reduction. The
    two end rows, the only ones that are not diagonally dominant, are eliminated into their
    neighbours first; what is left is strictly diagonally dominant, which cyclic reduction
    keeps so at every level."""
    d = np.array(diag, dtype=float)
    r = np.array(rhs, dtype=float)
    f = lower[1] / d[0]  # row 1 -= f row 0: row 1 no longer refers to u[0]
    d[1] -= f * upper[0]
    r[1] -= f * r[0]
    g = upper[-2] / d[-1]  # row m-2 -= g row m-1: it no longer refers to u[m-1]
    d[-2] -= g * lower[-1]
    r[-2] -= g * r[-1]
    a = np.array(lower[1:-1], dtype=float)
    c = np.array(upper[1:-1], dtype=float)
    a[0] = c[-1] = 0.0
    out = np.empty_like(r)
    out[1:-1] = _reduce(a, d[1:-1], c, r[1:-1])
    out[0] = (r[0] - upper[0] * out[1]) / d[0]
    out[-1] = (r[-1] - lower[-1] * out[-2]) / d[-1]
    return out


def _reduce(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Solve a_i u_{i-1} + b_i u_i + c_i u_{i+1} = d_i (a_0 = c_{m-1} = 0, diagonally dominant):
    the even rows, freed of the odd unknowns by their odd neighbours, form a system of half the
    size; the odd unknowns follow from the even ones."""
    m = len(b)
    if m == 1:
        return d / b[0]
    if m == 2:
        det = b[0] * b[1] - c[0] * a[1]
        return np.stack(((b[1] * d[0] - c[0] * d[1]) / det, (b[0] * d[1] - a[1] * d[0]) / det))
    ae, be, ce, de = a[0::2], b[0::2], c[0::2], d[0::2]  # rows 0, 2, 4, ...
    ao, bo, co, do = a[1::2], b[1::2], c[1::2], d[1::2]  # rows 1, 3, 5, ...
    ne, no = len(be), len(bo)
    alpha = np.zeros(ne)  # even row 2j takes alpha x row 2j-1 and gamma x row 2j+1
    alpha[1:] = -ae[1:] / bo[:ne - 1]
    gamma = np.zeros(ne)
    gamma[:no] = -ce[:no] / bo
    a2 = np.zeros(ne)
    a2[1:] = alpha[1:] * ao[:ne - 1]
    c2 = np.zeros(ne)
    c2[:no] = gamma[:no] * co
    b2 = be.copy()
    b2[1:] += alpha[1:] * co[:ne - 1]
    b2[:no] += gamma[:no] * ao
    d2 = de.copy()
    d2[1:] += alpha[1:, None] * do[:ne - 1]
    d2[:no] += gamma[:no, None] * do
    even = _reduce(a2, b2, c2, d2)
    odd = do - ao[:, None] * even[:no]
    k = min(no, ne - 1)  # the odd rows that have an even row after them
    odd[:k] -= co[:k, None] * even[1:k + 1]
    out = np.empty_like(d)
    out[0::2] = even
    out[1::2] = odd / bo[:, None]
    return out
