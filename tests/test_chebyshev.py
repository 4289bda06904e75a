"""The half-interval Chebyshev operators against their definition, built the slow way."""
import numpy as np
import pytest
from numpy.polynomial import chebyshev as C

from tipcli.core.chebyshev import EVEN, ODD, half_chebyshev


def reference_operators(n):
    """The operators as the definition reads: the full-interval collocation derivative, the
    inverse Vandermonde matrix by linear algebra and the antiderivative by ``chebint`` column by
    column, restricted to one parity by the mirror matrices (O(n^3): small n only)."""
    N, M = n - 1, 2 * (n - 1)
    j = np.arange(M + 1)
    y = np.cos(np.pi * j / M)
    c = np.ones(M + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** j
    D = np.outer(c, 1.0 / c) / (y[:, None] - y[None, :] + np.eye(M + 1))
    D -= np.diag(D.sum(axis=1))
    R = np.zeros((n, M + 1))
    R[np.arange(n), N - np.arange(n)] = 1.0
    E = {}
    for parity in (ODD, EVEN):
        e = np.zeros((M + 1, n))
        for jj in range(M + 1):
            if jj <= N:
                e[jj, N - jj] = 1.0
            else:
                e[jj, jj - N] = float(parity)
        if parity == ODD:
            e[:, 0] = 0.0
        E[parity] = e
    vinv = np.linalg.inv(C.chebvander(y, M))
    integ = np.column_stack([C.chebint(np.eye(M + 1)[i]) for i in range(M + 1)])
    A = C.chebvander(y, M + 1) @ integ @ vinv
    A -= C.chebvander(np.zeros(1), M + 1) @ integ @ vinv
    ops = {"d_odd": R @ D @ E[ODD], "d_even": R @ D @ E[EVEN],
           "int_even": R @ A @ E[EVEN], "int_odd": R @ A @ E[ODD]}
    ops["d_even"][0] = 0.0
    ops["int_even"][0] = 0.0
    return ops, vinv, E


@pytest.mark.parametrize("n", [3, 4, 5, 9, 16, 33, 65])
def test_operators_equal_the_definition_to_rounding(n):
    ops = half_chebyshev(n)
    ref, vinv, E = reference_operators(n)
    for name, want in ref.items():
        got = getattr(ops, name)
        assert got.shape == (n, n)
        scale = max(1.0, np.abs(want).max())
        assert np.abs(got - want).max() <= 50 * n * np.finfo(float).eps * scale, name
    xq = np.linspace(0.0, 1.0, 13)
    v = np.random.default_rng(n).normal(size=n)
    for parity in (ODD, EVEN):
        want = C.chebvander(xq, 2 * (n - 1)) @ vinv @ E[parity]
        assert np.allclose(ops.interpolation(xq, parity), want, rtol=0, atol=1e-13)
        assert np.allclose(ops.coefficients(v, parity), vinv @ (E[parity] @ v), rtol=0, atol=1e-13)


def test_large_operators_are_exact_for_polynomials_of_each_parity():
    """At 513 points (degree 1024): derivatives, integrals from the pole and interpolants of
    low-degree polynomials and of smooth functions are exact to rounding."""
    ops = half_chebyshev(513)
    x = ops.x
    odd, even = x ** 3 - 0.5 * x, 2 * x ** 4 - x ** 2 + 0.25
    assert np.allclose(ops.d_odd @ odd, 3 * x ** 2 - 0.5, atol=1e-9)
    assert np.allclose(ops.d_even @ even, 8 * x ** 3 - 2 * x, atol=1e-9)
    assert np.allclose(ops.int_odd @ odd, x ** 4 / 4 - x ** 2 / 4, atol=1e-13)
    assert np.allclose(ops.int_even @ even, 0.4 * x ** 5 - x ** 3 / 3 + 0.25 * x, atol=1e-13)
    assert ops.int_even[0].tolist() == [0.0] * 513 and ops.d_even[0].tolist() == [0.0] * 513
    xq = np.linspace(0.0, 1.0, 201)
    assert np.allclose(ops.interpolate(np.sin(2.0 * x), xq, ODD), np.sin(2.0 * xq), atol=1e-13)
    assert np.allclose(ops.interpolate(np.cos(2.0 * x), xq, EVEN), np.cos(2.0 * xq), atol=1e-13)
    coef = ops.coefficients(even, EVEN)
    assert np.allclose(coef[:5], C.poly2cheb([0.25, 0, -1, 0, 2]), atol=1e-13)
    assert np.abs(coef[5:]).max() < 1e-13


def test_interpolation_at_the_points_themselves_and_at_one_point():
    ops = half_chebyshev(9)
    v = np.cos(np.arange(9.0))
    # On a collocation point the interpolant takes the value there (no 0/0 in the formula).
    assert np.allclose(ops.interpolate(v, ops.x, EVEN), v, atol=1e-14)
    assert ops.interpolate(v, ops.x[0], EVEN) == pytest.approx(v[0], abs=1e-14)
    assert ops.interpolation(0.3, ODD).shape == (9,)
    assert ops.interpolation(np.zeros((2, 3)), EVEN).shape == (2, 3, 9)
    # Beyond [0, 1] the interpolant is the polynomial continued.
    x = ops.x
    assert ops.interpolate(x ** 3, 1.1, ODD) == pytest.approx(1.1 ** 3, rel=1e-12)
    assert ops.interpolate(x ** 2, np.array([-1.1, 1.1]), EVEN) == pytest.approx([1.21, 1.21], rel=1e-12)


def test_operators_are_read_only_and_cached():
    ops = half_chebyshev(17)
    assert half_chebyshev(17) is ops
    with pytest.raises(ValueError):
        ops.int_odd[1, 1] = 0.0
    with pytest.raises(ValueError):
        half_chebyshev(2)
