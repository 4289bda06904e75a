"""Wall properties implied by a measured steady outline (MODEL.md section 7).

A tip that grows steadily by normal displacement (V_s = 0) has eps_s / eps_theta =
kappa_s / kappa_theta, which with the flow rule of the transversely isotropic wall gives
kappa_s = (1 - 2 nu) kappa_theta (Eq. 12), so the outline alone fixes the flow coupling

    nu(s) = (1 - kappa_s / kappa_theta) / 2,

and translation at the tip speed U (V_n = U cos(phi), so eps_theta = U kappa_theta cos(phi))
fixes the extensibility

    Phi(s) = U kappa_theta cos(phi) K / ((sigma_e - sigma_y)(sigma_theta - nu sigma_s)),

the formula of ``tipcli.core.steady.steady_extensibility``, with sigma_y a fraction of the
smallest effective stress on the growth zone.

Curvatures are second derivatives of measured data, so the outline is first fitted with a
smoothing spline. Both coordinates r(u) and z(u), u the chord length from the pole, are fitted
with the data mirrored at the pole ((-r, z) at -u), so the fit is symmetric: r odd, z even,
phi(0) = 0 and kappa_theta(0) = kappa_s(0) hold exactly. The fit minimises

    sum_i |p_i - f(u_i)|^2 + (ell^4 / h) integral |f''(u)|^2 du

(p_i the points, h their mean spacing): a cubic spline on uniform knots with a continuous
second-derivative penalty. Its smoothing strength is the length ell: a wiggle of wavenumber k
is damped by the factor 1 / (1 + (ell k)^4), so wavelengths below about 2 pi ell are removed.

- a number: ell itself (length unit);
- ``"gcv"``: ell minimising the generalised cross-validation score of both coordinates
  together, the best choice for the positions;
- ``"auto"`` (default): GCV first, which also estimates the noise of the points (the residual
  distance per point); then ell is increased from the GCV value until the noise that the fit
  passes on to the curvature (its standard error, rms over the outline) is at most 1% of 1/R,
  R the largest r of the outline. Curvature is a second derivative and needs more smoothing
  than the positions: GCV alone leaves it noisy.

One reparametrisation pass replaces the chord length by the arc length of the first fit and
fits again.
"""
from __future__ import annotations

import json
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ..core.constitutive import TransverseWall
from ..core.equilibrium import membrane_stresses
from ..core.geometry import MeridianProfile
from ..core.steady import translation_extensibility

NU_MIN, NU_MAX = 0.0, 0.5
END_ANGLE_TOL = math.radians(0.25)  # default s_N: where phi first comes within 0.25 deg of pi/2
TABLE_FLOOR = 1e-12  # extensibility tables: relative floor, keeps their PCHIP interpolation >= 0
CURVATURE_NOISE = 0.01  # auto smoothing: curvature standard error at most 1% of 1/R
FINE = 20001


class InferenceError(ValueError):
    """The outline or the options do not allow an inference."""


# ----------------------------------------------------------------------------- the smoothing fit


@dataclass
class OutlineFit:
    """A symmetric smoothing-spline fit of a meridian, parameter u in [0, u_max]."""

    spline: object            # BSpline with 2 columns (r, z), defined on [-u_max, u_max]
    u_max: float
    smoothing_length: float   # ell (length unit)
    lam: float                # the penalty weight ell^4 / h
    method: str               # "gcv" or "given"
    rms_residual: float       # rms distance of the points from the fit (length unit)
    points: int
    spacing: float            # mean spacing h of the points
    u_data: np.ndarray = field(repr=False, default=None)
    info: dict = field(default_factory=dict)

    def sample(self, u) -> dict:
        u = np.asarray(u, dtype=float)
        p0 = self.spline(u)
        p1 = self.spline.derivative(1)(u)
        p2 = self.spline.derivative(2)(u)
        return {"r": p0[:, 0], "z": p0[:, 1], "r1": p1[:, 0], "z1": p1[:, 1], "r2": p2[:, 0], "z2": p2[:, 1]}


def _penalised_fit(u, data, knots_per_side: int):
    """Matrices of the penalised spline on [-U, U] for mirrored parameters u (sorted)."""
    from scipy.interpolate import BSpline

    U = float(u[-1])
    m = 2 * knots_per_side
    interior = np.linspace(-U, U, m + 1)
    t = np.concatenate(([-U] * 3, interior, [U] * 3))
    nb = len(t) - 4
    B = BSpline.design_matrix(u, t, 3).tocsr()  # sparse: four B-splines overlap at any u
    # Exact Gram matrix of B'' (piecewise linear): two Gauss points per knot interval.
    g = np.array([-1.0, 1.0]) / math.sqrt(3.0)
    mid = 0.5 * (interior[:-1] + interior[1:])
    half = 0.5 * np.diff(interior)
    xg = (mid[:, None] + half[:, None] * g[None, :]).ravel()
    wg = np.repeat(half, 2)
    D2 = BSpline(t, np.eye(nb), 3).derivative(2)(xg)
    omega = D2.T @ (wg[:, None] * D2)
    return t, B, omega


def fit_outline(r, z, smoothing: Optional[float] = None, curvature_noise: Optional[float] = CURVATURE_NOISE
                ) -> OutlineFit:
    """Fit the outline (pole first) with the symmetric smoothing spline; see the module docstring."""
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    if len(r) < 6:
        raise InferenceError("an outline needs at least 6 points for a smoothing fit")
    if smoothing is not None and not (smoothing >= 0 and math.isfinite(smoothing)):
        raise InferenceError(f"the smoothing length must be >= 0, got {smoothing!r}")
    u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
    fit = None
    for _ in range(2):  # chord length, then the arc length of the first fit
        fit = _fit_once(u, r, z, smoothing, curvature_noise)
        uf = np.linspace(0.0, fit.u_max, FINE)
        d = fit.sample(uf)
        arc = _cumtrapz(np.hypot(d["r1"], d["z1"]), uf)
        u = np.interp(u, uf, arc)
    return fit


def _banded(a: np.ndarray, u: int = 3) -> np.ndarray:
    """Upper banded storage of a symmetric matrix with ``u`` off-diagonals (LAPACK layout)."""
    n = len(a)
    ab = np.zeros((u + 1, n))
    for k in range(u + 1):
        ab[u - k, k:] = np.diagonal(a, k)
    return ab


# whole: a numerical kernel (the penalised spline's banded system, set up and solved in one place)
def _fit_once(u, r, z, smoothing, curvature_noise):
    from scipy.interpolate import BSpline
    from scipy.linalg import cho_solve_banded, cholesky_banded

    uu = np.concatenate((-u[:0:-1], u))
    Y = np.column_stack((np.concatenate((-r[:0:-1], r)), np.concatenate((z[:0:-1], z))))
    n = len(uu)
    h = float(u[-1]) / (len(u) - 1)
    knots_per_side = int(min(max((len(u) - 1) // 2, 4), 150))
    t, B, omega = _penalised_fit(uu, Y, knots_per_side)
    BtB = np.asarray((B.T @ B).toarray())
    BtY = np.asarray(B.T @ Y)
    ridge = 1e-12 * np.trace(BtB) / len(BtB)
    band_btb, band_omega = _banded(BtB), _banded(omega)  # cubic B-splines: 3 off-diagonals

    def solve(ell):
        lam = ell**4 / h
        ab = band_btb + lam * band_omega
        ab[-1] += ridge
        cf = (cholesky_banded(ab), False)
        c = cho_solve_banded(cf, BtY)
        rss = float(np.sum((Y - np.asarray(B @ c)) ** 2))
        tr = float(np.trace(cho_solve_banded(cf, BtB)))
        return c, lam, rss, tr, cf

    radius = float(np.max(np.abs(r)))
    info = {}
    if smoothing is None:
        grid = np.geomspace(0.25 * h, 0.5 * float(u[-1]), 48)
        fits = []
        for ell in grid:
            try:
                fits.append((ell, *solve(ell)))
            except np.linalg.LinAlgError:
                continue
        if not fits:
            raise InferenceError("the smoothing fit failed for every smoothing length")
        gcv = [n * f[3] / max(n - f[4], 1e-9) ** 2 for f in fits]
        k = int(np.argmin(gcv))
        ell_gcv, rss, tr = fits[k][0], fits[k][3], fits[k][4]
        # The residual distance per point estimates the noise of the points (normal to the outline).
        noise = math.sqrt(rss / max(n - tr, 1e-9))
        info = {"gcv_smoothing_length": float(ell_gcv), "noise_estimate": noise}
        pick = fits[k]
        method = "gcv"
        if curvature_noise is not None:
            # Curvature is a second derivative: smooth further, until the noise that reaches it
            # through the fit (its standard error, rms over the outline) is at most
            # ``curvature_noise`` / radius.
            ug = np.linspace(0.0, float(u[-1]), 64)
            D2 = BSpline(t, np.eye(len(BtB)), 3).derivative(2)(ug)

            def curvature_se(f):
                # f''(u_g) = D2 A^-1 B^T y: its standard error is noise x the norm of each row,
                # |B X_j|^2 = X_j^T (B^T B) X_j (X = A^-1 D2^T): no product with the n data rows.
                X = cho_solve_banded(f[5], D2.T)
                norms = np.einsum("ij,ij->j", X, BtB @ X)
                return noise * radius * float(np.sqrt(np.mean(np.maximum(norms, 0.0))))

            # The standard error falls as ell grows: bisect for the first ell that meets the target.
            lo, hi = k, len(fits) - 1
            se_hi = curvature_se(fits[hi])
            se_lo = curvature_se(fits[lo])
            if se_lo <= curvature_noise:
                hi, se_hi = lo, se_lo
            while hi - lo > 1:
                mid = (lo + hi) // 2
                se_mid = curvature_se(fits[mid])
                if se_mid <= curvature_noise:
                    hi, se_hi = mid, se_mid
                else:
                    lo = mid
            pick = fits[hi]
            info["curvature_noise"] = se_hi
            method = "auto"
        ell, c, lam, rss = pick[0], pick[1], pick[2], pick[3]
    else:
        ell = float(smoothing)
        try:
            c, lam, rss, _, _ = solve(ell)
        except np.linalg.LinAlgError:
            raise InferenceError(f"the smoothing fit failed for smoothing length {ell:g}") from None
        method = "given"
    spline = BSpline(t, c, 3)
    return OutlineFit(spline=spline, u_max=float(u[-1]), smoothing_length=float(ell), lam=float(lam),
                      method=method, rms_residual=math.sqrt(rss / n), points=len(u), spacing=h, u_data=u,
                      info=info)


def _cumtrapz(y, x):
    return np.concatenate(([0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))))


# ----------------------------------------------------------------------------- the inference


@dataclass(frozen=True)
class Inference(MeridianProfile):
    """The inferred profiles on a uniform grid s of the growth zone [0, s_N]; ``written``: the
    folder the command wrote them into (None: not written)."""

    nu_raw: np.ndarray
    flow_coupling: np.ndarray
    sigma_s: np.ndarray
    sigma_theta: np.ndarray
    sigma_e: np.ndarray
    extensibility: np.ndarray
    yield_stress: float
    growth_length: float
    growth_length_source: str
    total_length: float
    fit: OutlineFit
    tip_speed: float
    turgor: float
    thickness: float
    yield_fraction: float
    clipped: dict
    notes: list
    data_r: np.ndarray = field(repr=False, default=None)
    data_z: np.ndarray = field(repr=False, default=None)
    written: Optional[Path] = None
    problems: list = field(default_factory=list)  # figures that could not be drawn
    units: Any = None  # the command's units (tipcli.common.units.Units), for what it prints

    @property
    def radius(self) -> float:
        return float(self.r[-1])


def _ranges(s, mask) -> list:
    """[[s_from, s_to], ...] of the runs of True in mask."""
    out = []
    idx = np.flatnonzero(mask)
    if not len(idx):
        return out
    start = prev = idx[0]
    for i in idx[1:]:
        if i != prev + 1:
            out.append([float(s[start]), float(s[prev])])
            start = i
        prev = i
    out.append([float(s[start]), float(s[prev])])
    return out


def _check_inputs(tip_speed: float, turgor: float, thickness: float, yield_fraction: float, points: int) -> None:
    """InferenceError for an input out of its range."""
    if not (tip_speed > 0 and math.isfinite(tip_speed)):
        raise InferenceError(f"the tip speed must be a positive, finite number, got {tip_speed:g}")
    if not (turgor > 0 and thickness > 0 and math.isfinite(turgor) and math.isfinite(thickness)):
        raise InferenceError("turgor and wall thickness must be positive, finite numbers")
    if not 0.0 <= yield_fraction < 1.0:
        raise InferenceError(f"the yield fraction must lie in [0, 1), got {yield_fraction:g} (at 1 the "
                             "least-stressed point could not grow)")
    if points < 9:
        raise InferenceError("at least 9 table points are needed")


def _fitted(r, z, smoothing) -> OutlineFit:
    """The smoothing spline through the outline, as ``smoothing`` asks (see ``infer``)."""
    if smoothing is None or smoothing == "auto":
        fit = fit_outline(r, z, None, CURVATURE_NOISE)
    elif smoothing == "gcv":
        fit = fit_outline(r, z, None, None)
    elif isinstance(smoothing, str):
        raise InferenceError(f"smoothing must be 'auto', 'gcv' or a length, got {smoothing!r}")
    else:
        radius = float(np.max(np.abs(np.asarray(r, dtype=float)))) if len(r) else 0.0
        if float(smoothing) > radius:
            raise InferenceError(f"a smoothing length of {float(smoothing):g} is longer than the outline's radius "
                                 f"{radius:.4g}: it would smooth the dome itself away (wavelengths below "
                                 f"2 pi x the smoothing length are removed)")
        fit = fit_outline(r, z, float(smoothing))
    return fit


def _growth_zone(fit: OutlineFit, growth_length: Optional[float], notes: list):
    """The fitted outline finely sampled (its parameter uf and arc length sf), its length, and the
    growth zone's arc length s_N with where it comes from (a note added where it is the whole outline)."""
    uf = np.linspace(0.0, fit.u_max, FINE)
    d = fit.sample(uf)
    sf = _cumtrapz(np.hypot(d["r1"], d["z1"]), uf)
    phif = np.arctan2(-d["z1"], d["r1"])
    total = float(sf[-1])
    if growth_length is None:
        target = 0.5 * np.pi - END_ANGLE_TOL
        cross = np.flatnonzero(phif >= target)
        if len(cross):
            i = int(cross[0])
            if i > 0:
                f = (target - phif[i - 1]) / (phif[i] - phif[i - 1])
                s_n = float(sf[i - 1] + f * (sf[i] - sf[i - 1]))
            else:
                s_n = float(sf[i])
            source = "where the fitted outline first comes within 0.25 deg of parallel to the axis"
        else:
            s_n = total
            source = "the whole outline (it never becomes parallel to the axis)"
            notes.append("the outline never reaches phi = pi/2 (a cylinder); the growth zone is the whole "
                         "outline and a steady tip may not exist for it")
    else:
        s_n = float(growth_length)
        source = "given"
        if not s_n > 0:
            raise InferenceError(f"the growth length must be positive, got {s_n:g}")
        if s_n > total * (1 + 1e-9):
            raise InferenceError(f"the growth length {s_n:g} exceeds the length of the fitted outline {total:.6g}")
        s_n = min(s_n, total)
    return uf, sf, total, s_n, source


def _extensibility(s, phi, kappa_s, kappa_theta, nu, turgor: float, thickness: float, yield_fraction: float,
                   tip_speed: float, clipped: dict):
    """The stresses, the yield stress and the extensibility steady translation needs, with the
    points where it is set to 0 recorded in ``clipped``."""
    sigma_s, sigma_theta = membrane_stresses(kappa_s, kappa_theta, turgor, thickness)
    wall = TransverseWall(nu)
    sigma_e = wall.effective_stress(sigma_s, sigma_theta)
    sigma_y = float(yield_fraction * np.min(sigma_e))
    ext, excess, d_t = translation_extensibility(kappa_theta, phi, sigma_s, sigma_theta, wall, sigma_y, tip_speed)
    cos_phi = np.cos(phi)
    bad_dt = ~(d_t > 0) | ~(excess > 0)
    if bad_dt.any():
        clipped["extensibility_singular"] = {
            "points": int(bad_dt.sum()), "s": _ranges(s, bad_dt), "to": 0.0,
            "why": "sigma_theta - nu sigma_s <= 0 or sigma_e <= sigma_y: the flow rule cannot give the "
                   "circumferential growth steady translation needs; set to 0"}
    neg = (cos_phi < 0) & ~bad_dt
    if neg.any():
        clipped["extensibility_negative"] = {
            "points": int(neg.sum()), "s": _ranges(s, neg), "to": 0.0,
            "why": "phi > pi/2 (the outline bulges past the equator): translation would need the wall to "
                   "shrink circumferentially; set to 0"}
    ext = np.where(bad_dt | ~np.isfinite(ext), 0.0, np.maximum(ext, 0.0))
    if abs(cos_phi[-1]) < 1e-6:
        ext[-1] = 0.0
    # A cubic (PCHIP) interpolation from a positive value down to an exact 0 can round to -1e-19,
    # which the scenario's range check rejects: floor the table at 1e-12 of its maximum.
    ext = np.maximum(ext, TABLE_FLOOR * float(ext.max()))
    return sigma_s, sigma_theta, sigma_e, sigma_y, ext


def infer(r, z, tip_speed: float, turgor: float, thickness: float, growth_length: Optional[float] = None,
          yield_fraction: float = 0.5, smoothing="auto", points: int = 201) -> Inference:
    """Flow coupling and extensibility implied by the steady outline (r, z) (pole first).

    ``smoothing``: "auto" (or None), "gcv" or a smoothing length; see the module docstring.
    """
    _check_inputs(tip_speed, turgor, thickness, yield_fraction, points)
    notes = []
    fit = _fitted(r, z, smoothing)
    uf, sf, total, s_n, source = _growth_zone(fit, growth_length, notes)
    s = np.linspace(0.0, s_n, points)
    uk = np.interp(s, sf, uf)
    g = fit.sample(uk)
    speed = np.hypot(g["r1"], g["z1"])
    rr = g["r"].copy()
    rr[0] = 0.0
    zz = g["z"]
    phi = np.arctan2(-g["z1"], g["r1"])
    phi[0] = 0.0
    kappa_s = (g["z1"] * g["r2"] - g["r1"] * g["z2"]) / speed**3
    kappa_theta = np.empty_like(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa_theta[1:] = np.sin(phi[1:]) / rr[1:]
    kappa_theta[0] = kappa_s[0]
    clipped = {}
    if not kappa_s[0] > 0:
        raise InferenceError(f"the fitted pole curvature is {kappa_s[0]:.3g}: the tip is not a dome "
                             "(try a different --smoothing)")
    floor = 1e-3 * float(np.nanmax(np.abs(kappa_theta)))
    bad_kt = ~np.isfinite(kappa_theta) | (kappa_theta < floor)
    if bad_kt.any():
        clipped["kappa_theta"] = {"points": int(bad_kt.sum()), "s": _ranges(s, bad_kt), "to": floor,
                                  "why": "kappa_theta = sin(phi)/r near zero or negative: stresses would be "
                                         "infinite; raised to 1e-3 of its largest value"}
        kappa_theta = np.where(bad_kt, floor, kappa_theta)
    nu_raw = 0.5 * (1.0 - kappa_s / kappa_theta)
    nu = np.clip(nu_raw, NU_MIN, NU_MAX)
    low, high = nu_raw < NU_MIN - 1e-12, nu_raw > NU_MAX + 1e-12
    if low.any():
        clipped["flow_coupling_below_0"] = {
            "points": int(low.sum()), "s": _ranges(s, low), "to": NU_MIN, "min": float(nu_raw.min()),
            "why": "kappa_s > kappa_theta (a flatter-than-spherical tip or noise) implies nu < 0; walls of "
                   "tip-growing cells have nu >= 0"}
    if high.any():
        clipped["flow_coupling_above_half"] = {
            "points": int(high.sum()), "s": _ranges(s, high), "to": NU_MAX, "max": float(nu_raw.max()),
            "why": "kappa_s < 0 (a neck, or noise near the cylinder) implies nu > 1/2; a steady tip that "
                   "meets its cylinder smoothly has nu <= 1/2"}
    sigma_s, sigma_theta, sigma_e, sigma_y, ext = _extensibility(s, phi, kappa_s, kappa_theta, nu, turgor,
                                                                thickness, yield_fraction, tip_speed, clipped)
    if abs(phi[-1] - 0.5 * np.pi) > 0.05:
        notes.append(f"the growth zone ends at phi = {np.degrees(phi[-1]):.1f} deg, not 90 deg: the shape is "
                     "not a tip on a cylinder there, so steady translation is only approximate")
    if abs(nu[-1] - 0.5) > 0.05:
        notes.append(f"the inferred flow coupling at the end of the growth zone is {nu[-1]:.3f}; a steady tip "
                     "meeting its cylinder smoothly has 1/2 there")
    return Inference(s=s, r=rr, z=zz, phi=phi, kappa_s=kappa_s, kappa_theta=kappa_theta, nu_raw=nu_raw,
                     flow_coupling=nu, sigma_s=sigma_s, sigma_theta=sigma_theta, sigma_e=sigma_e,
                     extensibility=ext, yield_stress=sigma_y, growth_length=s_n, growth_length_source=source,
                     total_length=total, fit=fit, tip_speed=tip_speed, turgor=turgor, thickness=thickness,
                     yield_fraction=yield_fraction, clipped=clipped, notes=notes,
                     data_r=np.asarray(r, dtype=float), data_z=np.asarray(z, dtype=float))


# ----------------------------------------------------------------------------- outputs


def _shank(inf: Inference, length: float, points: int):
    """A straight continuation of the growth zone along its end tangent (a cylinder when phi = pi/2)."""
    h = inf.growth_length / (len(inf.s) - 1)
    n = max(int(math.ceil(length / h)), 2)
    t = np.linspace(0.0, length, n + 1)[1:]
    return inf.r[-1] + np.cos(inf.phi[-1]) * t, inf.z[-1] - np.sin(inf.phi[-1]) * t


def _toml_number(v: float) -> str:
    return repr(float(v))


def scenario_text(inf: Inference, name: str, units: str, initial: str, points: int, t_end: float,
                  source: str) -> str:
    """A ready-to-run scenario that uses the inferred profiles."""
    L = "um" if units != "nondimensional" else "length units"
    lines = [
        f"name = {json.dumps(name)}",
        f"description = {json.dumps(f'Wall properties inferred by tipcli infer from the steady outline {source}')}",
        f'units = "{units}"',
        "",
        "[cell]",
    ]
    if initial == "table":
        lines += ['shape = "table"',
                  'file = "outline.csv"          # the smoothed outline, extended along its end tangent']
    else:
        lines += ['shape = "hemisphere"', f"radius = {_toml_number(inf.radius)}           # the radius at the end "
                                          "of the growth zone"]
    lines += [
        f"turgor = {_toml_number(inf.turgor)}",
        f"wall_thickness = {_toml_number(inf.thickness)}",
        "",
        "[growth_zone]",
        f"arc_length = {_toml_number(inf.growth_length)}    # s_N in {L}: {inf.growth_length_source}",
        'boundary = "follows-tip"',
        "",
        "[wall]",
        "# nu = (1 - kappa_s / kappa_theta) / 2 and the extensibility for steady translation at "
        f"{inf.tip_speed:g}{'' if units == 'nondimensional' else ' um/min'}, see summary.json",
        'flow_coupling = { profile = "table", file = "flow_coupling.csv" }',
        'extensibility = { profile = "table", file = "extensibility.csv" }',
        f"yield_stress = {_toml_number(inf.yield_stress)}   # {inf.yield_fraction:g} x the smallest effective "
        "stress on the outline",
        "",
        "[numerics]",
        f"points = {int(points)}",
        "",
        "[stop]",
        f"t_end = {_toml_number(t_end)}",
        f"rules = [{{ rule = \"steady\", tolerance = {_toml_number(1e-3 * inf.tip_speed / inf.growth_length)}, "
        f"after = {_toml_number(t_end / 3.0)} }}]",
        "",
        "[output]",
        f"every = {_toml_number(t_end / 10.0)}",
        'reference_outline = "measured.csv"   # summary.json reports the shape distance to it',
        "",
    ]
    return "\n".join(lines)


def summary(inf: Inference, outline_file, units: str, initial: str) -> dict:
    from .._version import __version__

    fit = inf.fit
    return {
        "status": "completed",
        "outline_file": str(outline_file),
        "units": units,
        "smoothing": {
            "method": fit.method,
            "smoothing_length": fit.smoothing_length,
            "relative_to_radius": fit.smoothing_length / max(inf.radius, 1e-300),
            "lambda": fit.lam,
            "point_spacing": fit.spacing,
            "points": fit.points,
            "rms_residual": fit.rms_residual,
            **fit.info,
            "definition": "symmetric cubic smoothing spline of r(u), z(u) with the outline mirrored at the pole; "
                          "minimises sum |p_i - f(u_i)|^2 + (ell^4/h) int |f''|^2 du; ell = smoothing_length, "
                          "h = point_spacing, lambda = ell^4/h. 'gcv': ell by generalised cross-validation; "
                          "'auto': from the GCV value up until the curvature noise passed on by the fit is at "
                          "most 1% of 1/R; 'given': set by --smoothing",
        },
        "growth_length": inf.growth_length,
        "growth_length_source": inf.growth_length_source,
        "outline_length": inf.total_length,
        "radius": inf.radius,
        "pole_curvature": float(inf.kappa_s[0]),
        "end_angle_deg": float(np.degrees(inf.phi[-1])),
        "tip_speed": inf.tip_speed,
        "turgor": inf.turgor,
        "wall_thickness": inf.thickness,
        "yield_fraction": inf.yield_fraction,
        "yield_stress": inf.yield_stress,
        "flow_coupling": {"formula": "nu = (1 - kappa_s/kappa_theta) / 2, clipped to [0, 1/2]",
                          "min": float(inf.flow_coupling.min()), "max": float(inf.flow_coupling.max()),
                          "at_pole": float(inf.flow_coupling[0]), "at_end": float(inf.flow_coupling[-1])},
        "extensibility": {"formula": "U kappa_theta cos(phi) K / ((sigma_e - sigma_y)(sigma_theta - nu sigma_s))",
                          "max": float(inf.extensibility.max()),
                          "at_max_s": float(inf.s[int(np.argmax(inf.extensibility))])},
        "clipped": inf.clipped,
        "notes": inf.notes,
        "table_points": len(inf.s),
        "initial_shape": initial,
        "files": ["scenario.toml", "flow_coupling.csv", "extensibility.csv", "outline.csv", "measured.csv",
                  "profile.csv", "summary.json", "infer.png"],
        "tipcli_version": __version__,
    }


def write_inference(inf: Inference, outline_path: Path, out_dir, *, name: str, units: str,
                    initial: str = "table", points: int = 41, t_end: Optional[float] = None) -> Path:
    """Write the tables, the scenario, summary.json and infer.png into out_dir (a claimed
    OutputFolder or a path; atomically); returns the folder written."""
    from ..output.plots import draw_figures
    from ..output.writer import write_csv, write_folder, write_json
    from ..extensions.provenance import provenance

    t_end = float(t_end) if t_end is not None else 3.0 * inf.growth_length / inf.tip_speed

    from ..output.columns import quantity_units
    from ..common.units import Units

    u = quantity_units(Units(units))  # every header names its unit: "s [um]" (docs/outputs.md)

    def fill(stage: Path) -> list:
        write_csv(stage / "flow_coupling.csv", ("s", "value"), zip(inf.s, inf.flow_coupling),
                  {"s": u["s"], "value": u["flow_coupling"]})
        write_csv(stage / "extensibility.csv", ("s", "value"), zip(inf.s, inf.extensibility),
                  {"s": u["s"], "value": u["extensibility"]})
        sr, sz = _shank(inf, 2.0 * max(inf.radius, inf.growth_length / 4), len(inf.s))
        write_csv(stage / "outline.csv", ("r", "z"), zip(np.concatenate((inf.r, sr)), np.concatenate((inf.z, sz))), u)
        shutil.copyfile(outline_path, stage / "measured.csv")
        cols = ("s", "r", "z", "phi", "kappa_s", "kappa_theta", "nu_raw", "flow_coupling", "sigma_s",
                "sigma_theta", "sigma_e", "extensibility")
        write_csv(stage / "profile.csv", cols, zip(*(getattr(inf, c) for c in cols)), u)
        (stage / "scenario.toml").write_text(
            scenario_text(inf, name, units, initial, points, t_end, Path(outline_path).name), encoding="utf-8")
        write_json(stage / "summary.json", {**summary(inf, outline_path, units, initial),
                                             "provenance": provenance()})
        return draw_figures((("infer.png", lambda path: plot_inference(inf, path, units)),), stage)

    return write_folder(out_dir, "infer", fill).path


def plot_inference(inf: Inference, path: Path, units: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    L = "" if units == "nondimensional" else " (um)"
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    a = axes[0, 0]
    u = inf.fit.u_data
    pts = inf.fit.sample(u)
    if inf.data_r is not None:
        a.plot(inf.data_r, inf.data_z, ".", color="0.55", ms=2.5, label="measured points")
    a.plot(pts["r"], pts["z"], color="k", lw=1.0, label="smoothing fit")
    a.plot(-pts["r"], pts["z"], color="k", lw=1.0)
    a.plot(inf.r[-1], inf.z[-1], "o", color="crimson", label="end of the growth zone s_N")
    a.plot(-inf.r[-1], inf.z[-1], "o", color="crimson")
    a.set_aspect("equal")
    a.set_xlabel(f"r{L}")
    a.set_ylabel(f"z{L}")
    a.set_title(f"outline ({inf.fit.points} points, rms residual {inf.fit.rms_residual:.2g})")
    a.legend(frameon=False, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3)
    a = axes[0, 1]
    a.plot(inf.s, inf.kappa_s, label="kappa_s")
    a.plot(inf.s, inf.kappa_theta, ls="--", label="kappa_theta = sin(phi)/r")
    a.axhline(0, color="0.8", lw=0.6)
    a.set_xlabel(f"s{L}")
    a.set_ylabel("curvature" + ("" if units == "nondimensional" else " (1/um)"))
    a.set_title(f"curvature, smoothing length {inf.fit.smoothing_length:.3g} ({inf.fit.method})")
    a.legend(frameon=False, fontsize=8)
    a = axes[1, 0]
    a.axhspan(NU_MIN, NU_MAX, color="#cfe3f5", lw=0, label="kept range [0, 1/2]")
    a.plot(inf.s, inf.nu_raw, color="0.5", lw=0.8, label="(1 - kappa_s/kappa_theta)/2")
    a.plot(inf.s, inf.flow_coupling, color="tab:blue", lw=1.8, label="flow coupling (clipped)")
    a.set_xlabel(f"s{L}")
    a.set_ylabel("flow coupling nu")
    a.set_title("flow coupling nu implied by normal growth")
    a.legend(frameon=False, fontsize=8)
    a = axes[1, 1]
    a.plot(inf.s, inf.extensibility, color="tab:green")
    a.set_xlabel(f"s{L}")
    a.set_ylabel("extensibility" + ("" if units == "nondimensional" else " (1/(MPa min))"))
    a.set_title(f"extensibility for steady translation at {inf.tip_speed:g}"
                + ("" if units == "nondimensional" else " um/min"))
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
