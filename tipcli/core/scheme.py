"""The scheme contract: what every time-stepping scheme is, says and does.

A scheme owns a ``CellState`` and advances it with ``step``, which returns a ``StepReport``.
``Scheme`` declares everything the run loop, the builder, the outputs and the accuracy study
ask of a scheme (in the spirit of SciPy's ``OdeSolver``): whether its steps are error-controlled,
how its error falls with resolution (``convergence``, ``order``), the options it takes
(anything else is an error), its description, its work counters, its curvature at any arc
length, and how to make it finer or coarser for a work-precision ladder. Schemes are looked up
by name in ``tipcli.extensions.schemes.SCHEMES``; this module knows none of them.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .model import Evaluation, GrowthModel, NumericalInstability
from .shapes import Outline

ALGEBRAIC = "algebraic"  # error ~ spacing^order
SPECTRAL = "spectral"    # error falls geometrically with the number of points

FOLLOW_TIP = "follow-tip"
MATERIAL = "material"
BOUNDARY_MODES = (FOLLOW_TIP, MATERIAL)
# A pole curvature this far below its initial value means the pole has flattened: the
# membrane stress there grows without bound and the thin-shell model no longer applies.
FLAT_POLE_RATIO = 1e-3


def join_outline(r: np.ndarray, z: np.ndarray, shank_r: np.ndarray, shank_z: np.ndarray):
    """The growth zone's points followed by the shank's, each point once: where the zone's end
    has just laid the shank's first point (the same place, to rounding: within 1e-6 of the
    zone's last spacing), that point is the zone's end and is not repeated."""
    if len(shank_r) and len(r) >= 2:
        last = np.hypot(r[-1] - r[-2], z[-1] - z[-2])
        if np.hypot(shank_r[0] - r[-1], shank_z[0] - z[-1]) <= 1e-6 * last:
            shank_r, shank_z = shank_r[1:], shank_z[1:]
    return np.concatenate((r, shank_r)), np.concatenate((z, shank_z))


@dataclass
class CellState:
    """The cell at one time: growth zone p_0..p_N (pole first) and the shank behind it.

    time in the scenario's time unit, lengths in its length unit.
    """

    time: float
    r: np.ndarray
    z: np.ndarray
    growth_length: float
    shank_r: np.ndarray
    shank_z: np.ndarray
    closed: bool = False
    steps: int = 0

    @classmethod
    def from_outline(cls, outline: Outline, time: float = 0.0) -> "CellState":
        return cls(time=time, r=outline.r.copy(), z=outline.z.copy(), growth_length=outline.growth_length,
                   shank_r=outline.shank_r.copy(), shank_z=outline.shank_z.copy(), closed=outline.closed)

    @property
    def points(self) -> int:
        return len(self.r)

    @property
    def spacing(self) -> float:
        return self.growth_length / (len(self.r) - 1)

    @property
    def s(self) -> np.ndarray:
        """Nominal arc length of the grid points."""
        return np.linspace(0.0, self.growth_length, len(self.r))

    def outline(self) -> tuple[np.ndarray, np.ndarray]:
        """The whole meridian: growth zone then shank (``join_outline``)."""
        return join_outline(self.r, self.z, self.shank_r, self.shank_z)

    @property
    def tip_position(self) -> float:
        return float(self.z[0])


@dataclass(frozen=True)
class StepReport:
    """What one step did: its size, what limited it, and the state it started from."""

    dt: float
    limited_by: str
    limiting_s: float
    evaluation: Evaluation


def check_evaluation(ev: Evaluation, time: float, step: int) -> None:
    """Raise NumericalInstability when the state is no longer a valid outline."""
    g = ev.geom
    checks = (
        ("non-finite curvature", g.kappa_s),
        ("non-finite circumferential curvature", g.kappa_theta),
        ("non-finite stress", ev.sigma_theta),
        ("non-finite velocity", ev.velocity.normal),
        ("non-finite velocity", ev.velocity.tangential),
    )
    # one test of all five arrays first (a recorded step makes it on every state); which array
    # and where only when one of them is not finite
    if not np.isfinite(np.concatenate([np.ravel(arr) for _, arr in checks])).all():
        for what, arr in checks:
            bad = ~np.isfinite(arr)
            if np.any(bad):
                raise NumericalInstability(what, time, float(g.s[np.argmax(bad)]), step)
    raise_first_fault(outline_faults(g.r, g.kappa_s, g.kappa_theta, g.closed), g.s, time, step)


def outline_faults(r, kappa_s, kappa_theta, closed: bool = False) -> tuple:
    """The ways a meridian stops being a cell outline, as (what, first, bad) triples: ``bad`` marks
    the failing points from index ``first`` on (axis 0; further axes, one column per state, are
    kept). A flat or inverted pole (kappa_s(0) <= 0), a point on or across the axis (r <= 0 off
    the poles), a wall folded back (kappa_theta <= 0). The checks of every scheme, on its nodes or
    on its states' columns."""
    inner = slice(1, -1) if closed else slice(1, None)
    return (("the pole flattened (kappa_s(0) <= 0): the membrane stress at a flat pole is unbounded", 0,
             np.asarray(kappa_s)[:1] <= 0.0),
            ("the meridian crossed the cell axis", 1, np.asarray(r)[inner] <= 0.0),
            ("circumferential curvature became non-positive (wall folded back)", 0, np.asarray(kappa_theta) <= 0.0))


def raise_first_fault(faults, s: np.ndarray, time: float, step: int) -> None:
    """Raise NumericalInstability for the first of ``outline_faults`` found (1-D), at its first point."""
    for what, first, bad in faults:
        if bad.any():
            raise NumericalInstability(what, time, float(s[first + int(np.argmax(bad))]), step)


def check_pole(initial: Optional[float], pole: float, time: float, step: int,
               sigma: Optional[float] = None) -> float:
    """The flat-pole guard: raise NumericalInstability when kappa_s(0) has fallen below
    FLAT_POLE_RATIO x its initial value (the membrane stress at a flat pole is unbounded).
    Returns the initial pole curvature (``pole`` itself on the first call, ``initial`` None)."""
    if initial is None:
        return pole
    if pole < FLAT_POLE_RATIO * initial:
        extra = "" if sigma is None else f" (sigma = P / (2 delta kappa) = {sigma:.3g})"
        raise NumericalInstability(
            f"the pole flattened: kappa_s(0) fell to {pole:.3g}, below {FLAT_POLE_RATIO:g} x its initial "
            f"{initial:.3g}; the membrane stress at a flat pole is unbounded{extra}", time, 0.0, step)
    return initial


@dataclass(frozen=True)
class ValueSpec:
    """What a value a scenario gives may be: its default, kind ("number", "integer" or
    "string"), bounds and sign. A scheme's ``Option`` and a profile's or stopping rule's
    ``registry.Parameter`` add what each reads besides."""

    default: Any = None
    kind: str = "number"
    minimum: Optional[float] = None
    maximum: Optional[float] = None
    positive: bool = False


class OptionError(ValueError):
    """A scheme's option that does not fit the problem: ``key`` is its ``[numerics]`` key."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key = key


@dataclass(frozen=True)
class Option(ValueSpec):
    """One ``[numerics]`` key a scheme reads, as the scenario reader checks it.

    kind: "number", "integer" or "string"; ``time``: a number may also be a time quantity in a
    physical scenario; ``auto``: the string "auto" stands for the default (``dt = "auto"``);
    ``default`` None: unset unless the scenario gives it (the scheme's own default then holds).
    ``problem``: the key says which problem is solved (an end condition), not how finely; a
    cross-check run keeps it, where it replaces the options of resolution with its own.
    """

    choices: Optional[tuple] = None
    time: bool = False
    auto: bool = False
    problem: bool = False
    doc: str = ""


@dataclass(frozen=True)
class Ladder:
    """The resolutions a scheme runs at in a work-precision study: points (and, for a scheme
    with a time tolerance, tolerances), in full and in a quick variant. Tolerance None: the
    scheme has none."""

    points: tuple
    quick_points: tuple
    tolerances: tuple = (None,)
    quick_tolerances: tuple = (None,)

    def configs(self, quick: bool = False, points: Optional[tuple] = None,
                tolerances: Optional[tuple] = None) -> list:
        """(points, tolerance) of every run, tolerances outermost; ``points``/``tolerances``
        replace the declared ones."""
        pts = points if points is not None else (self.quick_points if quick else self.points)
        tols = tolerances if tolerances is not None else (self.quick_tolerances if quick else self.tolerances)
        if self.tolerances == (None,):
            tols = (None,)
        return [(int(n), tol) for tol in tols for n in pts]


# What a scheme may declare about itself besides its contract (``register_scheme`` takes them as
# keywords too): read by the scenario reader, the budget, the cross-check and the accuracy study.
CAPABILITIES = ("numerics", "cross_check_with", "cross_check_points", "ladder", "reference_runs", "auto_rank",
                "cost_model", "description")


class Scheme(ABC):
    """The contract every time-stepping scheme meets.

    Class attributes: ``name`` (its registry name), ``error_controlled`` (steps chosen by an
    error control, so the run loop records every step), ``convergence`` (ALGEBRAIC or SPECTRAL)
    and ``order`` (the nominal order in the spacing of an algebraic scheme), ``options`` (the
    keyword options it takes; any other is a ValueError), ``min_points``/``max_points``.

    Its capabilities (CAPABILITIES), which nothing outside the core and the registry reads by
    the scheme's name: ``numerics`` (the ``[numerics]`` keys it reads, name -> Option; the
    scenario's values reach the constructor as keywords), ``cross_check_with`` (the registry name
    of the scheme whose coarse run checks it) and ``cross_check_points`` (its points when it is the
    check), ``ladder`` (its work-precision ladder, a Ladder; None: not in the study),
    ``reference_runs`` ((points, tolerance) of a converged reference run and of its check; None:
    it makes none), ``auto_rank`` (its place in ``scheme = "auto"``'s preference, lowest first;
    None: auto never picks it), ``cost_model`` ((points, counters) -> core.cost.Cost; None: a
    default cost per step) and ``description`` (a few words for legends).
    """

    name = "abstract"
    error_controlled = False
    convergence = ALGEBRAIC
    order: Optional[float] = None
    options: tuple = ()
    min_points = 3
    max_points: Optional[int] = None
    numerics: dict = {}
    cross_check_with: Optional[str] = None
    cross_check_points = 21
    ladder: Optional[Ladder] = None
    reference_runs: Optional[tuple] = None
    auto_rank: Optional[int] = None
    cost_model = None
    description = ""

    def __init__(self, model: GrowthModel, state: CellState, boundary: str = FOLLOW_TIP, **options):
        unused = sorted(set(options) - set(self.options))
        if unused:
            takes = ", ".join(self.options) or "none"
            raise ValueError(f"scheme '{self.name}' takes no option {', '.join(map(repr, unused))} "
                             f"(its options: {takes})")
        if boundary not in BOUNDARY_MODES:
            raise ValueError(f"unknown growth-zone boundary mode {boundary!r}; choose from {BOUNDARY_MODES}")
        if state.closed and boundary == FOLLOW_TIP:
            raise ValueError("a closed meridian (whole sphere) needs the 'material' boundary mode")
        self.model = model
        self.state = state
        self.boundary = boundary
        self._cached = None
        self._initial_pole: Optional[float] = None

    @classmethod
    def takes(cls, option: str) -> bool:
        """Whether ``option`` is one of this scheme's options."""
        return option in cls.options

    def work_layout(self) -> dict:
        """What the run is made of beyond its points, for the work and cost predicted before it
        (``scenario.budget.predict_work``, told to the ``cost_model`` as ``layout=``): {} for a
        scheme whose cost model needs nothing more."""
        return {}

    def first_step(self) -> Optional[float]:
        """The size of the step it takes first from the current state, for the work predicted
        before a run (None: its error control chooses it, or it cannot say)."""
        return None

    @abstractmethod
    def step(self, t_max: float = np.inf) -> StepReport:
        """Advance the state by one step, never past t_max."""

    def evaluate(self) -> Evaluation:
        """The model evaluated on the current state, checked (NumericalInstability if invalid)
        and guarded against a flattening pole; cached until the state moves."""
        st = self.state
        if self._cached is not None and self._cached[0] == (st.steps, st.time):
            return self._cached[1]
        ev = self._evaluate_state()
        try:
            check_evaluation(ev, st.time, st.steps)
        except NumericalInstability as exc:
            raise self._diagnosis(exc) from None
        self._guard_pole(float(ev.geom.kappa_s[0]), st.time, float(ev.sigma_s[0]))
        self._cached = ((st.steps, st.time), ev)
        return ev

    @abstractmethod
    def _evaluate_state(self) -> Evaluation:
        """The model on the current state, unchecked (``evaluate`` checks and caches it)."""

    def _diagnosis(self, exc: NumericalInstability) -> NumericalInstability:
        """``exc``, with what this scheme can say about why the state failed (as it is here)."""
        return exc

    def _guard_pole(self, pole: float, time: float, sigma: Optional[float] = None) -> None:
        self._initial_pole = check_pole(self._initial_pole, pole, time, self.state.steps, sigma)

    def describe(self) -> dict:
        """Lines for ``tipcli explain``: "geometry" and "stepper"."""
        return {"geometry": f"geometry: {self.state.points} points", "stepper": f"stepper: {self.name}"}

    def counters(self) -> dict:
        """Work done so far; ``rhs_evaluations`` counts evaluations of the model."""
        return {"steps": self.state.steps, "rhs_evaluations": self.state.steps}

    def error_estimate(self) -> Optional[float]:
        """The scheme's own estimate of the relative error of kappa_s in the current state from
        its discretisation (a spectral series' tail, say), or None when it has none."""
        return None

    def largest_error_estimate(self) -> Optional[tuple]:
        """(value, time) of the largest ``error_estimate`` over the run's states so far, or None
        when the scheme has none. An error made while the state was poorly resolved can outlast
        it where nothing smooths it away (the zone's end, whose slope has no curvature diffusion;
        a resting wall, which keeps its curvature), so the final state's estimate alone does not
        speak for the run."""
        return None

    def unseen_by_own_estimate(self) -> str:
        """Why the run's error may be one that ``error_estimate`` does not see (an event of the
        run that left an error its state's series does not show), so that a coarser run must be
        compared; "" when there is none."""
        return ""

    def metrics(self) -> dict:
        """What a progress display should show of this scheme's own work and error control, as
        {label: number}; empty for a scheme with nothing beyond steps and step size."""
        return {}

    def notes(self) -> list:
        """What the run should tell its user about its own accuracy (e.g. slow convergence), with
        what to do about it; empty when there is nothing to say."""
        return []

    def places(self, times: Optional[tuple] = None) -> list:
        """Where the solution of the current state is not smooth (``nonsmooth.places``): the
        property profiles' kinks and support edges at ``times`` (default: the start and now), the
        state's yield fronts, yield jumps and necks."""
        from .nonsmooth import places

        st = self.state
        return places(self.model, self.evaluate(), st.s, st.time, times or (0.0, st.time))

    def error_grid(self) -> np.ndarray:
        """x = s / s_N of the points the scheme's curvature is compared on (its own nodes)."""
        return np.linspace(0.0, 1.0, self.state.points)

    def curvature_at(self, s: np.ndarray) -> np.ndarray:
        """kappa_s at arc lengths s: the nodes' curvature, by a cubic spline mirrored at the pole."""
        from .interpolation import CubicSpline

        k = np.asarray(self.evaluate().geom.kappa_s, dtype=float)
        xs = np.linspace(0.0, self.state.growth_length, len(k))
        s = np.asarray(s, dtype=float)
        if s.shape == xs.shape and np.allclose(s, xs):
            return k.copy()
        return CubicSpline(np.concatenate((-xs[:0:-1], xs)), np.concatenate((k[:0:-1], k)))(s)

    @classmethod
    def finer(cls, points: int, tolerance: Optional[float] = None) -> tuple[int, Optional[float]]:
        """The next rung up a work-precision ladder: (points, tolerance)."""
        if cls.convergence == SPECTRAL:
            return points + max(2, points // 4), tolerance
        return 2 * (points - 1) + 1, tolerance

    @classmethod
    def coarser(cls, points: int, tolerance: Optional[float] = None) -> tuple[int, Optional[float]]:
        """The next rung down a work-precision ladder (never below ``min_points``)."""
        if cls.convergence == SPECTRAL:
            return max(cls.min_points, points - max(2, points // 5)), tolerance
        return max(cls.min_points, (points - 1) // 2 + 1), tolerance
