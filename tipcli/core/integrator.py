"""A stiff, error-controlled time integrator: variable-order, variable-step BDF in NumPy.

The spectral scheme's method of lines is a small, dense, stiff system (a few dozen unknowns).
This integrates it with the numerical differentiation formulas (NDF) of orders 1 to 5, the
family of MATLAB's ode15s and ``scipy.integrate.BDF`` (Shampine and Reichelt, "The MATLAB ODE
suite", SIAM J. Sci. Comput. 18, 1997): backward differences at a quasi-constant step, a simplified
Newton iteration with a finite-difference Jacobian that is kept while Newton converges, a local
error estimate from the Newton correction, and a change of step and order from the error
estimates of the neighbouring orders. The differences are re-spaced to a new step by
evaluating their interpolating polynomial. Having it here keeps SciPy's integrate package
(about a second of imports on a small machine) out of every run.

Units: t is whatever the right-hand side's time is; rtol is relative, atol in the units of y.
"""
from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np

MAX_ORDER = 5
NEWTON_MAXITER = 4
MIN_FACTOR = 0.2  # the smallest and largest change of the step at once
MAX_FACTOR = 10.0
# The NDF's kappa (Shampine and Reichelt, Table 1; kappa = 0 is BDF), per order 0..5.
KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
GAMMA = np.concatenate(([0.0], np.cumsum(1.0 / np.arange(1, MAX_ORDER + 1))))
ALPHA = (1.0 - KAPPA) * GAMMA
ERROR_CONST = KAPPA * GAMMA + 1.0 / np.arange(1, MAX_ORDER + 2)
EPS = np.finfo(float).eps
INVERSE_MAX = 128  # unknowns up to which the iteration matrix is inverted rather than LU-factorised
# Above INVERSE_MAX unknowns a Jacobian's eigenvalues cost more than its factorisations (about 0.2 s
# at 401): they are computed only once the controller looks held at a stability edge, when
# STUCK_CHOICES choices in a row at an order above 2 have let the step grow by less than STUCK_GROWTH
# (a weakly damped oscillation among 128 more unknowns: 4,228 steps to t = 2 without, 512 with it;
# tests/test_integrator.py).
STUCK_CHOICES = 20
STUCK_GROWTH = 1.3
# The adaptive increments of the finite-difference Jacobian (relative to the size of f where a
# column changes most): below JAC_LOST the difference is round-off; below JAC_SMALL or above
# JAC_LARGE the next increment is ten times larger or smaller.
JAC_LOST, JAC_SMALL, JAC_LARGE = EPS ** 0.875, EPS ** 0.75, EPS ** 0.25
JAC_MIN_FACTOR = 1e3 * EPS


def _decaying(jac: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``jac`` with negative real part (the decaying modes: one that grows in the
    solution may grow in the step)."""
    spectrum = np.linalg.eigvals(jac)
    return spectrum[spectrum.real < 0.0]


def _characteristic(order: int) -> np.ndarray:
    """The coefficients of y_{n+1-m}, m = 0..order+1, in the NDF of this order at a constant step
    for dy/dt = lambda y (the h lambda term left out): sum_j (1/j) nabla^j y_{n+1} minus
    kappa gamma nabla^{order+1} y_{n+1}, the difference between the solution and the prediction."""
    coef = np.zeros(order + 2)
    for j in range(1, order + 1):
        for m in range(j + 1):
            coef[m] += (-1) ** m * math.comb(j, m) / j
    for m in range(order + 2):
        coef[m] -= KAPPA[order] * GAMMA[order] * (-1) ** m * math.comb(order + 1, m)
    return coef


_CHARACTERISTIC = [None] + [_characteristic(k) for k in range(1, MAX_ORDER + 1)]
FIRST_NOT_A_STABLE = 3  # orders 1 and 2 are A-stable
STABLE_ROOT = 1.0 + 1e-9  # a root of modulus 1 to round-off (lambda = 0) is stable


def _stable_sector(order: int) -> float:
    """The angle alpha (radians) of the order's A(alpha)-stability: every h lambda within alpha of
    the negative real axis is damped. Read off the boundary of its region of stability, the
    values of h lambda at which a root of the characteristic polynomial has modulus 1 (a fine
    sampling of the unit circle; its least angle from the negative real axis in the left half-plane)."""
    w = 1.0 - np.exp(-1j * np.linspace(1e-4, np.pi, 20001))  # nabla of exp(i theta n)
    locus = sum(w ** j / j for j in range(1, order + 1)) - KAPPA[order] * GAMMA[order] * w ** (order + 1)
    left = locus[locus.real < -1e-9]
    return 0.5 * np.pi if len(left) == 0 else float(np.min(np.pi - np.abs(np.angle(left))))


# From order 3 on a mode close enough to the imaginary axis (beyond 80 degrees from the negative
# real axis at order 3, 66 at 4, 52 at 5) grows where |h lambda| is in a band of moderate sizes,
# and the error control, which sees it grow, holds the step at the edge of that band at every
# order it tries.
SECTOR = [0.5 * np.pi] + [_stable_sector(k) for k in range(1, MAX_ORDER + 1)]


def unstable_modes(order: int, h_lambda: np.ndarray) -> bool:
    """Whether the NDF of this order at a constant step amplifies any of the modes h lambda (each
    decaying, Re lambda < 0): a root of its characteristic polynomial outside the unit circle.
    Only the modes outside the order's stable sector are tested (the companion matrices of those
    in one eigenvalue call; most spectra have none)."""
    if order < FIRST_NOT_A_STABLE or len(h_lambda) == 0:
        return False
    h_lambda = h_lambda[np.pi - np.abs(np.angle(h_lambda)) > SECTOR[order] - 1e-6]
    if len(h_lambda) == 0:
        return False
    coef = _CHARACTERISTIC[order].astype(complex)
    lead = coef[0] - h_lambda  # the coefficient of y_{n+1}
    companion = np.zeros((len(h_lambda), order + 1, order + 1), dtype=complex)
    companion[:, 0, :] = -coef[None, 1:] / lead[:, None]
    companion[:, np.arange(1, order + 1), np.arange(order)] = 1.0
    roots = np.linalg.eigvals(companion)
    return bool(np.abs(roots).max() > STABLE_ROOT)


class NonFiniteJacobian(ValueError):
    """The finite-difference Jacobian has a non-finite entry (the perturbed states left the
    region where the right-hand side is defined)."""


def _rms(x: np.ndarray) -> float:
    """The root mean square of x: the sum and the division of ``np.mean``, without its checks (the
    same float; a step computes a few)."""
    return math.sqrt(float(np.add.reduce(np.square(x), axis=None)) / x.size)


# Backward differencing of order+1 values: row j holds the coefficients (-1)^m C(j, m).
_DIFFERENCING = [np.array([[(-1) ** m * math.comb(j, m) if m <= j else 0.0 for m in range(k + 1)]
                           for j in range(k + 1)]) for k in range(MAX_ORDER + 1)]


def _respace(differences: np.ndarray, order: int, factor: float) -> None:
    """Re-space the backward differences D[0..order] (at step h) in place to the step
    factor * h: the values of their interpolating polynomial at t_n - m factor h, m = 0..order,
    and then their backward differences."""
    m = np.arange(order + 1)
    u = -factor * m  # in units of the old step
    basis = np.ones((order + 1, order + 1))
    for j in range(1, order + 1):  # Newton's backward form: prod_{l<j} (u + l) / (l + 1)
        basis[:, j] = basis[:, j - 1] * (u + j - 1) / j
    differences[:order + 1] = (_DIFFERENCING[order] @ basis) @ differences[:order + 1]


class BDF:
    """Integrate dy/dt = fun(t, y) from t0 towards t_bound, one step per ``step()`` call.

    ``fun(t, Y)`` is vectorised: Y has shape (n, m) (one state per column) and so has its value.
    After each step: ``t``, ``y``, ``status`` ("running", "finished" at t_bound, "failed"),
    ``dense_output()`` (the step's interpolant) and the counters ``nfev`` (calls of fun), ``njev``
    (Jacobians) and ``nlu`` (iteration matrices factorised). The same attributes as SciPy's
    ``OdeSolver``s, so either can drive a scheme.
    """

    def __init__(self, fun: Callable, t0: float, y0: np.ndarray, t_bound: float, rtol: float = 1e-3,
                 atol=1e-6, max_step: float = np.inf, first_step: Optional[float] = None):
        self._fun = fun
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.t_bound = float(t_bound)
        if not self.t_bound > self.t:
            raise ValueError("t_bound must lie after t0")
        self.rtol = max(float(rtol), 100.0 * EPS)
        self.atol = np.broadcast_to(np.asarray(atol, dtype=float), self.y.shape).copy()
        self.max_step = float(max_step)
        self.nfev = self.njev = self.nlu = 0
        self.status = "running"
        self.newton_tol = max(10.0 * EPS / self.rtol, min(0.03, self.rtol ** 0.5))
        n = len(self.y)
        self._jac_factor = np.full(n, math.sqrt(EPS))
        f0 = self._single(self.t, self.y)
        self.h = first_step if first_step is not None else self._initial_step(f0)
        self.order = 1
        self.D = np.zeros((MAX_ORDER + 3, n))
        self.D[0] = self.y
        self.D[1] = self.h * f0
        self.n_equal_steps = 0
        self.J = self._jacobian(self.t, self.y, f0)
        self.jac_current = True
        self.stability_limited = 0  # order choices whose best order was left out for its stability
        self.spectra_when_held = 0  # eigenvalue calls of a large system made once its controller looked held
        self._held = 0  # the choices in a row that looked held at a stability edge (STUCK_CHOICES)
        self._factors: Optional[np.ndarray] = None
        self._dense_state = None
        self._eye = np.eye(n)

    # -- evaluations ---------------------------------------------------------------------
    def _single(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        return np.asarray(self._fun(t, y[:, None]), dtype=float)[:, 0]

    def _jacobian(self, t: float, y: np.ndarray, f: np.ndarray) -> np.ndarray:
        """One-sided differences with adaptive increments (Salane's scheme, as in MATLAB's numjac;
        Shampine and Reichelt 1997, section 7), all columns in one call of fun.

        Unknown j is moved by factor_j max(|y_j|, atol_j) in the direction of f_j, the way the
        solution moves (so where the right-hand side has a kink, a yield front, the difference
        sees the side the step goes to). Each column's factor is kept from call to call and
        adapted by the size of its largest difference against the size of f there: a
        difference lost in round-off is retried at once with ten times the increment, a small
        one gets a larger increment next time, a large one (truncation) a smaller one.
        """
        self.njev += 1
        size = np.where(f >= 0.0, 1.0, -1.0) * np.maximum(np.abs(y), self.atol)
        factor = self._jac_factor
        step = (y + factor * size) - y
        while np.any(step == 0.0):  # below the resolution of y: grow until it moves
            zero = step == 0.0
            factor[zero] *= 10.0
            step[zero] = (y[zero] + factor[zero] * size[zero]) - y[zero]
        diff, biggest, level = self._differences(t, y, f, step)
        lost = np.flatnonzero(biggest < JAC_LOST * level)
        if len(lost):
            retry = (y[lost] + 10.0 * factor[lost] * size[lost]) - y[lost]
            wide = np.zeros_like(step)
            wide[lost] = retry
            new_diff, new_biggest, new_level = self._differences(t, y, f, wide, lost)
            better = new_biggest * level[lost] > biggest[lost] * new_level
            use = lost[better]
            factor[use] *= 10.0
            step[use] = retry[better]
            diff[:, use] = new_diff[:, better]
            biggest[use], level[use] = new_biggest[better], new_level[better]
        jac = diff / step
        factor[biggest < JAC_SMALL * level] *= 10.0
        factor[biggest > JAC_LARGE * level] *= 0.1
        np.maximum(factor, JAC_MIN_FACTOR, out=factor)
        if not np.all(np.isfinite(jac)):
            raise NonFiniteJacobian("the finite-difference Jacobian is not finite")
        # its eigenvalues, for the stability of the orders above 2 (above INVERSE_MAX unknowns only
        # where the controller looks held at a stability edge: they cost more than the factorisations)
        self._spectrum = None
        self._unsolved = None
        if len(y) <= INVERSE_MAX:
            self._spectrum = _decaying(jac)
        else:
            self._unsolved = jac  # its spectrum is taken where the controller looks held (_held_spectrum)
        return jac

    def _differences(self, t: float, y: np.ndarray, f: np.ndarray, step: np.ndarray,
                     columns: Optional[np.ndarray] = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """f(y + step_j e_j) - f for the columns j (all by default), each column's largest
        |difference| and the size of f in that row."""
        cols = np.arange(len(y)) if columns is None else columns
        moved = np.repeat(y[:, None], len(cols), axis=1)
        moved[cols, np.arange(len(cols))] += step[cols]
        self.nfev += 1
        values = np.asarray(self._fun(t, moved), dtype=float)
        diff = values - f[:, None]
        with np.errstate(invalid="ignore"):
            row = np.argmax(np.abs(np.nan_to_num(diff, nan=np.inf)), axis=0)
        k = np.arange(len(cols))
        biggest = np.abs(diff[row, k])
        level = np.maximum(np.abs(f[row]), np.abs(values[row, k]))
        return diff, biggest, level

    def _initial_step(self, f0: np.ndarray) -> float:
        """The starting step of Hairer, Norsett and Wanner (Solving ODEs I, II.4) for order 1."""
        scale = self.atol + np.abs(self.y) * self.rtol
        d0, d1 = _rms(self.y / scale), _rms(f0 / scale)
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, self.t_bound - self.t)
        f1 = self._single(self.t + h0, self.y + h0 * f0)
        d2 = _rms((f1 - f0) / scale) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** 0.5
        return min(100.0 * h0, h1, self.max_step, self.t_bound - self.t)

    def _solve(self, c: float, rhs: np.ndarray) -> np.ndarray:
        """Solve (I - c J) x = rhs with the iteration matrix's factorisation, made once per
        matrix: its inverse for a small system (no import, a product per Newton iteration), the
        LU factors of ``scipy.linalg`` above ``INVERSE_MAX`` unknowns, where the inverse would
        cost three times the factorisation."""
        if self._factors is None:
            matrix = self._eye - c * self.J
            if len(matrix) <= INVERSE_MAX:
                self._factors = np.linalg.inv(matrix)
            else:
                from scipy.linalg import lu_factor

                self._factors = lu_factor(matrix, check_finite=False)
            self.nlu += 1
        if isinstance(self._factors, tuple):
            from scipy.linalg import lu_solve

            return lu_solve(self._factors, rhs, check_finite=False)
        return self._factors @ rhs

    def _newton(self, t_new: float, y_predict: np.ndarray, psi: np.ndarray, c: float,
                scale: np.ndarray) -> tuple[bool, int, np.ndarray, np.ndarray]:
        """Solve the NDF's implicit equation (y - y_predict) + psi - c f(t_new, y) = 0 by the
        simplified Newton iteration. Returns (converged, iterations, y, y - y_predict)."""
        d = np.zeros_like(y_predict)
        y = y_predict.copy()
        old_norm = None
        for k in range(NEWTON_MAXITER):
            f = self._single(t_new, y)
            if not np.logical_and.reduce(np.isfinite(f)):  # (the ufunc's reduction: no wrapper per iteration)
                return False, k + 1, y, d
            dy = self._solve(c, c * f - psi - d)
            norm = _rms(dy / scale)
            rate = None if old_norm is None else norm / old_norm
            if rate is not None and (rate >= 1.0 or rate ** (NEWTON_MAXITER - k) / (1.0 - rate) * norm
                                     > self.newton_tol):
                return False, k + 1, y, d
            y = y + dy
            d = d + dy
            if norm == 0.0 or (rate is not None and rate / (1.0 - rate) * norm < self.newton_tol):
                return True, k + 1, y, d
            old_norm = norm
        return False, NEWTON_MAXITER, y, d

    def _change_step(self, factor: float) -> None:
        _respace(self.D, self.order, factor)
        self.h *= factor
        self.n_equal_steps = 0
        self._factors = None

    # -- stepping ------------------------------------------------------------------------
    # whole: a numerical kernel (one BDF step: predict, Newton, error test, order and step choice)
    def step(self) -> Optional[str]:
        """Take one accepted step (None), or fail ("failed" status; the reason is returned)."""
        if self.status != "running":
            raise RuntimeError("the integration has ended")
        t = self.t
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if self.h > self.max_step:
            self._change_step(self.max_step / self.h)
        elif self.h < min_step:
            self._change_step(min_step / self.h)
        while True:
            if self.h < min_step:
                self.status = "failed"
                return "the step size fell below the resolution of the time"
            order = self.order
            t_new = t + self.h
            if t_new >= self.t_bound:
                t_new = self.t_bound
                self._change_step((t_new - t) / self.h)
            D = self.D
            y_predict = D[:order + 1].sum(axis=0)
            scale = self.atol + self.rtol * np.abs(y_predict)
            psi = GAMMA[1:order + 1] @ D[1:order + 1] / ALPHA[order]
            c = self.h / ALPHA[order]
            while True:
                converged, iterations, y_new, d = self._newton(t_new, y_predict, psi, c, scale)
                if converged or self.jac_current:
                    break
                f_predict = self._single(t_new, y_predict)
                if not np.all(np.isfinite(f_predict)):  # no Jacobian there: a shorter step
                    break
                self.J = self._jacobian(t_new, y_predict, f_predict)
                self.jac_current = True
                self._factors = None
            if not converged:
                self._change_step(0.5)
                continue
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + iterations)
            scale = self.atol + self.rtol * np.abs(y_new)
            error_norm = _rms(ERROR_CONST[order] * d / scale)
            if error_norm > 1.0:
                # Newton converged with this iteration matrix: keep it for the shorter step
                # (refactorised only when Newton fails, the step is accepted or the order changes).
                matrix = self._factors
                self._change_step(max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1))))
                self._factors = matrix
                continue
            break
        # accepted: update the differences to the new point
        self.n_equal_steps += 1
        self.t, self.y = t_new, y_new
        self.jac_current = False
        D[order + 2] = d - D[order + 1]
        D[order + 1] = d
        for i in range(order, -1, -1):
            D[i] += D[i + 1]
        self._dense_state = (t_new, self.h, order, D[:order + 1].copy())
        if t_new >= self.t_bound:
            self.status = "finished"
            return None
        if self.n_equal_steps < order + 1:
            return None
        # a new step (and perhaps order) from the error estimates of the orders around this one
        lower = _rms(ERROR_CONST[order - 1] * D[order] / scale) if order > 1 else np.inf
        upper = _rms(ERROR_CONST[order + 1] * D[order + 2] / scale) if order < MAX_ORDER else np.inf
        with np.errstate(divide="ignore"):
            factors = np.array([lower, error_norm, upper]) ** (-1.0 / (order + np.arange(3)))
        factors = self._stable_choices(order, factors, safety)
        best = int(np.argmax(factors))
        self.order = order + best - 1
        self._change_step(min(MAX_FACTOR, safety * float(factors[best])))
        return None

    def _held_spectrum(self, order: int, factors: np.ndarray, safety: float) -> bool:
        """Whether a large system's last Jacobian now has its spectrum (``_spectrum``): taken once
        STUCK_CHOICES choices in a row at an order above 2 have let the step grow by less than
        STUCK_GROWTH, the controller's look when an order is held at the edge of its stability."""
        if order >= FIRST_NOT_A_STABLE and safety * float(factors.max()) < STUCK_GROWTH:
            self._held += 1
        else:
            self._held = 0
        if self._held < STUCK_CHOICES or self._unsolved is None:
            return False
        self._spectrum, self._unsolved = _decaying(self._unsolved), None
        self.spectra_when_held += 1
        return True

    def _stable_choices(self, order: int, factors: np.ndarray, safety: float) -> np.ndarray:
        """The step factors of orders order-1, order, order+1, with those left out (0) whose
        new step would amplify a mode of the last Jacobian (``unstable_modes``). Left to its error
        estimates, the controller would keep such an order at the step where the mode neither
        grows nor decays: the estimates of every order see that mode, none lets the step grow.
        Order 1 and 2 are never left out; where only order - 1 remains, it is taken. The orders
        are tested best first, down to the first that is kept (the choice)."""
        if order + 1 < FIRST_NOT_A_STABLE:
            return factors
        if self._spectrum is None and not self._held_spectrum(order, factors, safety):
            return factors
        out = factors.copy()
        for i in np.argsort(-factors, kind="stable"):  # the best first: the first kept is the choice
            q = order + int(i) - 1
            if q < FIRST_NOT_A_STABLE or not out[i] > 0.0:
                break
            if not unstable_modes(q, self.h * min(MAX_FACTOR, safety * float(out[i])) * self._spectrum):
                break
            out[i] = 0.0
        if not np.any(out > 0.0):
            out[0] = factors[0]
        if not np.array_equal(out, factors):
            self.stability_limited += 1
        return out

    def dense_output(self) -> Callable:
        """The last step's interpolant: the polynomial through its backward differences;
        y(t) of shape (n,) for a scalar t, (n, m) for m times."""
        if self._dense_state is None:
            raise RuntimeError("no step has been taken yet")
        t_new, h, order, D = self._dense_state

        def y_at(t):
            t = np.asarray(t, dtype=float)
            u = (np.atleast_1d(t) - t_new) / h
            weights = np.ones((order + 1, len(u)))
            for j in range(1, order + 1):
                weights[j] = weights[j - 1] * (u + j - 1) / j
            out = D.T @ weights
            return out[:, 0] if t.ndim == 0 else out

        return y_at
