"""Shared builders for the tests."""
import numpy as np


def ellipse_points(a, b, t_end, n):
    """Points on the ellipse r = a sin t, z = b cos t, uniform in arc length, with exact curvatures."""
    tt = np.linspace(0.0, t_end, 200001)
    ss = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(a * np.sin(tt)), np.diff(b * np.cos(tt))))))
    t = np.interp(np.linspace(0.0, ss[-1], n), ss, tt)
    r, z = a * np.sin(t), b * np.cos(t)
    r[0] = 0.0
    q = np.sqrt(a**2 * np.cos(t) ** 2 + b**2 * np.sin(t) ** 2)
    kappa_s = a * b / q**3
    kappa_theta = b / (a * q)
    return r, z, kappa_s, kappa_theta


def observed_order(e_coarse, e_fine):
    return float(np.log2(e_coarse / e_fine))


def ctrl_c_default() -> None:
    """For subprocesses that the tests interrupt: Ctrl-C (SIGINT) raises KeyboardInterrupt in the
    child even when the test runner itself was started with SIGINT ignored (as a shell's
    background job is), which Python would otherwise pass on to the child."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
