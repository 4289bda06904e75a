"""The cubic spline interpolant with not-a-knot ends, in NumPy.

The outlines, the initial shapes and the tabulated wall properties are read through this
interpolant (mirrored at the pole by ``geometry.even_spline`` and ``geometry.mirrored_spline``,
so that the pole is an interior point and only the far ends use the not-a-knot rule). It is the
same interpolant as ``scipy.interpolate.CubicSpline``'s default (the test suite checks the two
to round-off); having it here keeps SciPy out of a run's start-up.
"""
from __future__ import annotations

import numpy as np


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
    if banded:
        from scipy.linalg import solve_banded

        bands = np.zeros((3, m))
        bands[0, 1:] = upper[:-1]
        bands[1] = diag
        bands[2, :-1] = lower[1:]
        return solve_banded((1, 1), bands, rhs, check_finite=False)
    return _tridiagonal(lower, diag, upper, rhs)


def _tridiagonal(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve the tridiagonal system (row i: lower[i] u[i-1] + diag[i] u[i] + upper[i] u[i+1] =
    rhs[i]) by elimination without pivoting (the spline's systems are diagonally dominant but for
    their end rows, whose pivots stay positive). The recurrences run over Python floats: for the
    few thousand knots of a spline that is faster than NumPy row by row, and needs no SciPy."""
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
