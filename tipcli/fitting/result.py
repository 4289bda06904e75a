"""The result of a fit (``FitResult``) and the content of fit.json."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .problem import Problem, Simulated


@dataclass
class FitResult:
    """A finished fit: the estimates by key, their errors and correlations, the residuals.

    ``estimates``/``errors``: key -> value (scenario units; error None where the parameter is
    not identifiable); ``statements``: plain sentences about identifiability and agreement;
    ``per_time``: one row per observed time (rms distance, points, speed residual).
    """

    problem: Problem
    free: list
    estimates: dict
    errors: dict
    correlation: np.ndarray
    uncertainty: dict
    best: dict
    starts: list
    starts_agree: Optional[bool]
    statements: list
    per_time: list
    point_residuals: np.ndarray
    speed_residuals: np.ndarray
    simulated: Simulated
    runs: int
    seconds: float
    diff_step: float
    jacobian_check: Optional[dict]
    sigma: dict
    shifts: dict = field(default_factory=dict)
    noise_errors: dict = field(default_factory=dict)
    discretisation: Optional[dict] = None
    written: Optional[Path] = None
    notes: list = field(default_factory=list)
    profiles: dict = field(default_factory=dict)   # key -> profile-likelihood interval (profile.py)
    tracing: Optional[dict] = None   # the tracer's bias on the fitted outlines (tracing.py), or None
    # The runs on the critical path (each run one unit; FitRuns.critical_path) and the runs made on
    # speculation and not used; None for a fit from several starts.
    critical_path_runs: Optional[float] = None
    unused_runs: Optional[int] = None

    @property
    def scenario(self):
        return self.problem.scenario(self.best["x"])

    def estimate_texts(self, digits: int = 6, plus_minus: str = "+-") -> dict:
        """Each free key's estimate as text, with its standard error and its unit in the
        scenario's units (none for a pure number or a nondimensional scenario):
        ``{"cell.radius": "cell.radius = 1.00007 +- 0.00021 um", ...}``."""
        scenario, texts = self.scenario, {}
        for key, est in self.estimates.items():
            se, unit = self.errors[key], scenario.unit_of_key(key)
            unit = "" if unit == "1" else f" {unit}"
            texts[key] = f"{key} = {est:.{digits}g}" + (f" {plus_minus} {se:.2g}{unit}" if se is not None
                                                        else f"{unit} (not identifiable)")
        return texts

    def error_bars(self) -> dict:
        """What the standard errors include and what they do not (fit.json ``error_bars``)."""
        pr = self.problem
        given = "given" if pr.sigma_given else "estimated from the residuals (chi2 / degrees of freedom)"
        include = [f"the noise of the observed points and tip speeds, as independent errors, their sigmas {given}",
                   "the linearised (Jacobian) propagation of that noise: estimate +- 2 standard errors is an "
                   "approximate 95% interval where the misfit is nearly quadratic over it"]
        if not pr.sigma_given:
            include.append("noise correlated between neighbouring points of an outline (as a traced outline's is): "
                           "each standard error is the larger of the independent-noise one and a Newey-West "
                           "(Bartlett-weighted) sandwich estimate over neighbours along each outline")
        if pr.nuisance:
            include.append(f"the {pr.nuisance} axial shifts (one per time), solved inside the misfit: the Jacobian "
                           "is that of the misfit minimised over them, and they count in the degrees of freedom")
        if self.discretisation is not None:
            include.append(f"the runs' discretisation: the estimate's move from {self.discretisation['points']} to "
                           f"{self.discretisation['fine_points']} points, added in quadrature (error_budget)")
        if self.tracing is not None:
            include.append(f"the tracing's bias: the fitted model's outlines drawn as the {self.tracing['frames']} "
                           "frames were (their pole, axis and ridge width) and traced again; the estimate's move "
                           "were that bias taken off the observed points, added in quadrature (error_budget)")
        if self.profiles:
            include.append(f"a profile-likelihood interval for {', '.join(self.profiles)} (strongly correlated "
                           "or ended at a bound, where the linearised one is not honest): where chi2, minimised "
                           "over the other parameters, has risen by 4 residual variances (profile_interval; the "
                           "noise as independent, without the discretisation)")
        exclude = [("a bias of the observed outlines themselves beyond what a noise-free drawing of the model "
                    "shows (the microscope's own image of a wall, other than a blurred line)") if self.tracing else
                   ("a bias of the observed outlines themselves (an outline traced from micrographs: its error is "
                    "shared by neighbouring points, and the blur of an image rounds a corner of the outline, as the "
                    "simulated cell's where the growth zone meets the shank, the same in every frame; "
                    "docs/fitting.md measures it on synthetic images)"),
                   "errors of the scenario's fixed values and of the model itself"]
        if self.discretisation is None:
            exclude.append("the runs' discretisation (not checked)")
        return {"include": include, "exclude": exclude,
                "coverage": "measured by benchmarks/bench_coverage.py (docs/fitting.md, 'Do the error bars cover "
                            "the truth?')"}

    def summary(self) -> dict:
        """The content of fit.json (without provenance)."""
        sc = self.scenario
        units = {k: sc.unit(k) for k in ("length", "stress", "time", "speed")}
        params = {}
        for p in self.free:
            i = self.problem.keys.index(p.key)
            params[p.key] = {"estimate": self.estimates[p.key], "standard_error": self.errors[p.key],
                             "unit": sc.unit_of_key(p.key),
                             "error_budget": {"noise": self.noise_errors.get(p.key),
                                              "noise_if_independent": self.uncertainty.get(
                                                  "independent_standard_errors", [None] * len(self.free))[i],
                                              "discretisation": (self.discretisation["shift"][i]
                                                                 if self.discretisation else None),
                                              "tracing": self.tracing["shift"][i] if self.tracing else None},
                             "profile_interval": self.profiles.get(p.key),
                             "start": p.start, "low": p.low, "high": p.high}
        return {
            "status": "completed" if self.best.get("status", 0) > 0 else "stopped",
            "parameters": params,
            "correlation": {"keys": [p.key for p in self.free], "matrix": np.asarray(self.correlation).tolist()},
            "identifiable": self.uncertainty["identifiable"],
            "error_bars": self.error_bars(),
            "statements": self.statements,
            "misfit": {"cost": self.best["cost"], "chi2": self.uncertainty["chi2"],
                       "degrees_of_freedom": self.uncertainty["degrees_of_freedom"],
                       "rms_distance": float(np.sqrt(np.mean(self.point_residuals ** 2))),
                       "rms_speed": (float(np.sqrt(np.mean(self.speed_residuals ** 2)))
                                     if len(self.speed_residuals) else None),
                       "definition": MISFIT_DEFINITION},
            "sigma": self.sigma,
            "singular_values": self.uncertainty["relative_singular_values"],
            "residuals_per_time": self.per_time,
            "iterations": self.best.get("iterations"), "stages": self.best.get("stages"),
            "tracing": self.tracing,
            "discretisation": self.discretisation, "optimizer": {"method": "scipy.optimize.least_squares trf",
                                                                    "status": self.best.get("status"),
                                                                    "message": self.best.get("message"),
                                                                    "diff_step": self.diff_step,
                                                                    "function_evaluations": self.best.get("nfev")},
            "jacobian_check": self.jacobian_check,
            "starts": [{k: s.get(k) for k in ("x0", "x", "cost", "status", "message", "runs", "seconds")}
                       for s in self.starts],
            "starts_agree": self.starts_agree,
            "runs": self.runs, "failed_runs": self.problem.failures, "critical_path_runs": self.critical_path_runs,
            "unused_runs": self.unused_runs, "seconds": self.seconds,
            "alignment": self.problem.align, "scheme": sc.numerics.scheme, "points": sc.numerics.points,
            "tolerance": sc.numerics.tolerance, "units": units,
            "data": {"outlines": self.problem.obs.file, "tip_speeds": self.problem.obs.speed_file or None,
                     "times": self.problem.obs.times.tolist(), "points": int(len(self.problem.obs.t)),
                     "speeds": int(len(self.problem.obs.speed))},
            "scenario_file": str(self.problem.file), "overrides": self.problem.sets,
            "notes": self.notes,
        }


MISFIT_DEFINITION = ("sum of squares of: the signed distance of each observed outline point to the simulated "
                     "outline at the same time (positive outside; with alignment 'shift' each observed outline "
                     "first slides along the axis by its best least-squares shift), divided by the point's sigma; "
                     "and of each observed tip speed minus the simulated one, divided by its sigma; cost = half that "
                     "sum")

