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


class NonFiniteJacobian(ValueError):
    """The finite-difference Jacobian has a non-finite entry (the perturbed states left the
    region where the right-hand side is defined)."""


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _respace(differences: np.ndarray, order: int, factor: float) -> None:
    """Re-space the backward differences D[0..order] (at step h) in place to the step
    factor * h: the values of their interpolating polynomial at t_n - m factor h, m = 0..order,
    and then their backward differences."""
    m = np.arange(order + 1)
    u = -factor * m  # in units of the old step
    basis = np.ones((order + 1, order + 1))
    for j in range(1, order + 1):  # Newton's backward form: prod_{l<j} (u + l) / (l + 1)
        basis[:, j] = basis[:, j - 1] * (u + j - 1) / j
    diff = np.array([[(-1) ** l * math.comb(j, l) if l <= j else 0.0 for l in range(order + 1)]
                     for j in range(order + 1)])
    differences[:order + 1] = (diff @ basis) @ differences[:order + 1]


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
        f0 = self._single(self.t, self.y)
        self.h = first_step if first_step is not None else self._initial_step(f0)
        self.order = 1
        self.D = np.zeros((MAX_ORDER + 3, n))
        self.D[0] = self.y
        self.D[1] = self.h * f0
        self.n_equal_steps = 0
        self.J = self._jacobian(self.t, self.y, f0)
        self.jac_current = True
        self._inverse: Optional[np.ndarray] = None
        self._dense_state = None
        self._eye = np.eye(n)

    # -- evaluations ---------------------------------------------------------------------
    def _single(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        return np.asarray(self._fun(t, y[:, None]), dtype=float)[:, 0]

    def _jacobian(self, t: float, y: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Forward differences, all columns in one call of fun; the step of each unknown is
        sqrt(eps) times its size, or times atol / rtol (its typical size) if it is smaller."""
        threshold = self.atol / self.rtol
        delta = math.sqrt(EPS) * np.maximum(np.abs(y), threshold)
        delta = (y + delta) - y  # exactly representable
        self.nfev += 1
        self.njev += 1
        values = np.asarray(self._fun(t, y[:, None] + np.diag(delta)), dtype=float)
        jac = (values - f[:, None]) / delta
        if not np.all(np.isfinite(jac)):
            raise NonFiniteJacobian("the finite-difference Jacobian is not finite")
        return jac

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
        if self._inverse is None:
            self._inverse = np.linalg.inv(self._eye - c * self.J)
            self.nlu += 1
        return self._inverse @ rhs

    def _newton(self, t_new: float, y_predict: np.ndarray, psi: np.ndarray, c: float,
                scale: np.ndarray) -> tuple[bool, int, np.ndarray, np.ndarray]:
        """Solve the NDF's implicit equation (y - y_predict) + psi - c f(t_new, y) = 0 by the
        simplified Newton iteration. Returns (converged, iterations, y, y - y_predict)."""
        d = np.zeros_like(y_predict)
        y = y_predict.copy()
        old_norm = None
        for k in range(NEWTON_MAXITER):
            f = self._single(t_new, y)
            if not np.all(np.isfinite(f)):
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
        self._inverse = None

    # -- stepping ------------------------------------------------------------------------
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
                self._inverse = None
            if not converged:
                self._change_step(0.5)
                continue
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + iterations)
            scale = self.atol + self.rtol * np.abs(y_new)
            error_norm = _rms(ERROR_CONST[order] * d / scale)
            if error_norm > 1.0:
                self._change_step(max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1))))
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
        best = int(np.argmax(factors))
        self.order = order + best - 1
        self._change_step(min(MAX_FACTOR, safety * float(factors[best])))
        return None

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
