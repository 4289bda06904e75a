"""What a run costs at the resolution it asks for, predicted before it starts.

Each scheme declares its cost model (``Scheme.cost_model``): the computer time of a run from
its points and the work its time integration will do (time steps, and for the implicit
spectral scheme the Jacobians, factorisations and right-hand sides of its solver). The unit
costs are measured on this project's machine by ``benchmarks/bench_spectral_cost.py``
(CPU seconds of one core, one BLAS thread), each as c2 m^2 + c3 m^3 in the m points:

- the spectral set-up is O(m^2) (``chebyshev.half_chebyshev`` and the output interpolants);
- a right-hand side is a few dense products of the n x n operators with the state: O(m^2);
- a Jacobian is the right-hand side of all m columns at once: O(m^3), as is a factorisation.

The prediction is as good as the work counts it is given; a slower or busier machine takes
longer (the wall-clock budget, ``numerics.max_seconds``, still bounds the run itself).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

# (c2, c3) of c2 m^2 + c3 m^3 CPU seconds, m = the points; fitted by bench_spectral_cost.py on the
# main job from 129 to 1025 points (2026-12-23, load average 9 on 2 cores: an upper side).
SPECTRAL_UNIT_COSTS = {
    "setup": (7.9e-7, 0.0),
    "rhs": (1.04e-8, 0.0),
    "jacobian": (1.06e-7, 6.6e-10),
    "lu": (8.5e-9, 4.0e-11),
}
# The explicit paper scheme: CPU seconds per step, and per step and point (vectorised along the
# meridian; overhead-bound below a few thousand points): the main job at 41, 161, 641 and 1281
# points 0.53, 0.48, 0.75, 1.03 ms a step, the yield band 0.61, 0.85, 0.95, 1.02 ms (2026-12-24,
# idle machine; at load average 9, 1.24-1.47 ms from 21 to 161 points).
PAPER_SECONDS_PER_POINT_STEP = 3.5e-7
PAPER_SECONDS_PER_STEP = 6.0e-4


# The main job (scenarios/fucus.toml) finishes in about 107 solver steps from 65 to 769 points; at
# 1025 its steps collapse near t = 0.65 (to 1e-6 and below: not finished after 500 s). Above this
# many points a prediction from a pilot's counts is only a lower bound.
SPECTRAL_VERIFIED_POINTS = 769
# Per-step work besides the solver's (the evaluation recorded at each step, the output outline,
# Python), as c0 + c1 m seconds (the main job's runs at 257 and 513 points against their solver
# work); and the solver's typical work per step, for a prediction without a pilot.
SPECTRAL_PER_STEP = (5.0e-4, 1.6e-5)
TYPICAL_PER_STEP = {"jacobian_evaluations": 0.04, "lu_decompositions": 0.24, "rhs_evaluations": 2.7}

# Runs on spectral elements (core/elements.py), counted at their nodes (not the scenario's points):
# their work per step besides the solver's (the element right-hand side's boundary rows, the end
# condition's property models, the evaluation at each recorded step), 3.2-3.9 ms a step, and the
# steps of each start of the integrator (at t = 0 and at every schedule breakpoint: 119-209),
# measured on narrow-ring, neck (tests/stability/cases/) and beaded.toml with
# benchmarks/bench_element_cost.py (2026-12-24, load average 4-5 on 2 cores: an upper side).
ELEMENT_PER_STEP = 3.5e-3
ELEMENT_STARTUP_STEPS = 170.0
# Boundaries that move with a profile's support edge: per step, the layouts assembled for the new
# places (0.23), the profile's evaluations that follow the edges (3.3) and the properties at every
# new place of the nodes; 4.5 ms a step more than the narrow ring's at the same 101 nodes on
# moving-ring.toml (10.3 ms a step; the same benchmark, load average 2.3-3.1).
MOVING_PER_STEP = 4.5e-3
# A run that follows its own yield front (``SpectralStepper.follows_front``): each right-hand side
# solves the flowing side's slope where g = 0 (Newton) and the front's speed, 5.8 ms at 32 and at
# 62 nodes on yield-front.toml (0.43 ms for the main job's at 41 points), and its Jacobian is made
# column by column of those, one per unknown (2026-12-24, load average 1.5 on 2 cores).
FRONT_RHS_SECONDS = 5.8e-3
# On spectral elements the error control takes more steps at more nodes (the neck: 213, 327 and
# 1,107 solver steps at 61, 97 and 241 nodes): a pilot's counts are scaled by the nodes, and the
# prediction made of them is a lower bound (1.7 times under on the neck at 241 nodes).
ELEMENT_GROWTH_LOWER = ("on spectral elements the solver's steps grow with the nodes faster than the pilot's counts "
                         "scaled by them (the neck took 1,107 steps at 241 nodes, 327 at 97)")
SOLVER_COUNTS = ("solver_steps", "steps", "rhs_evaluations", "jacobian_evaluations", "lu_decompositions")
MOVING_LOWER = ("the steps an implicit run takes while its element boundaries move, and after their motion "
                 "stops, are not predicted from the initial state (moving-ring.toml took 3.3 times the steps "
                 "predicted for it: 1,104 against 333)")


@dataclass(frozen=True)
class Cost:
    """A predicted run: computer time (s) and what it is made of."""

    seconds: float                # set-up and time integration (s of one core)
    setup_seconds: float          # building the operators (s)
    steps: Optional[float]        # time steps (None: not counted, ``seconds`` is the cost per step)
    basis: str                    # how the work was counted
    # why the prediction is only a lower bound (None: it is a prediction), ``beyond`` where the run
    # may go beyond what the scheme was measured to finish (``running.cost.refusal`` refuses it
    # without a budget), ``lower`` where that is no reason to refuse it
    beyond: Optional[str] = None
    lower: Optional[str] = None

    def describe(self) -> str:
        if self.steps is None:
            return (f"{_seconds(self.setup_seconds)} of set-up and about {_seconds(self.seconds)} of computer "
                    f"time per time step ({self.basis})")
        per = (self.seconds - self.setup_seconds) / self.steps if self.steps else 0.0
        bound = "at least " if self.beyond or self.lower else "about "
        return (f"{bound}{_seconds(self.seconds)} of computer time ({_seconds(self.setup_seconds)} set-up, "
                f"{self.steps:.3g} steps at {_seconds(per)} each; {self.basis})")


def _seconds(s: float) -> str:
    if s >= 3600:
        return f"{s / 3600:.3g} h"
    if s >= 60:
        return f"{s / 60:.3g} min"
    if s >= 0.1:
        return f"{s:.3g} s"
    return f"{s * 1e3:.3g} ms"


def _unit(key: str, m: int) -> float:
    c2, c3 = SPECTRAL_UNIT_COSTS[key]
    return c2 * m * m + c3 * m ** 3


def spectral_cost(points: int, counters: Optional[dict], layout: Optional[dict] = None) -> Cost:
    """The spectral scheme at ``points`` collocation points, from the work counters of its solver
    (``SpectralStepper.counters``: solver_steps, jacobian_evaluations, lu_decompositions,
    rhs_evaluations) of a pilot run; without them, the set-up and the cost of a typical step.
    ``layout`` (``SpectralStepper.work_layout``) says what the run is made of: on spectral elements
    the unit costs are those of its nodes, each step costs ``ELEMENT_PER_STEP`` more (and
    ``MOVING_PER_STEP`` where the boundaries move, whose steps are then only a lower bound); where
    it follows a yield front (``fronts``), each right-hand side costs ``FRONT_RHS_SECONDS``."""
    layout = layout or {}
    m = int(layout.get("nodes") or points)
    setup = _unit("setup", m)
    per_step_extra = SPECTRAL_PER_STEP[0] + SPECTRAL_PER_STEP[1] * m
    if layout.get("elements", 1) > 1:
        per_step_extra += ELEMENT_PER_STEP + (MOVING_PER_STEP if layout.get("moving") else 0.0)
    moving = MOVING_LOWER if layout.get("moving") else None

    fronts = bool(layout.get("fronts"))

    def solver_work(c: dict) -> float:
        if fronts:  # a right-hand side each, and each Jacobian one of them per unknown
            return (c["jacobian_evaluations"] * (m + 2) * FRONT_RHS_SECONDS + c["lu_decompositions"] * _unit("lu", m)
                    + c["rhs_evaluations"] * FRONT_RHS_SECONDS)
        return (c["jacobian_evaluations"] * _unit("jacobian", m) + c["lu_decompositions"] * _unit("lu", m)
                + c["rhs_evaluations"] * _unit("rhs", m))

    if counters is None:
        per = solver_work(TYPICAL_PER_STEP) + per_step_extra
        basis = "a typical step of the main job"
        if layout.get("elements", 1) > 1:
            basis = f"a typical step of a run on {layout['elements']} spectral elements, {m} nodes"
        return Cost(seconds=per, setup_seconds=setup, steps=None, basis=basis, lower=moving)
    pilot_nodes = counters.get("collocation_points")
    growth = None
    if layout.get("elements", 1) > 1 and isinstance(pilot_nodes, (int, float)) and 0 < pilot_nodes < m:
        growth = m / float(pilot_nodes)  # on elements the steps grow with the nodes: scaled, and a lower bound
        counters = {k: (v * growth if k in SOLVER_COUNTS else v) for k, v in counters.items()}
    steps = float(counters.get("solver_steps", counters.get("steps", 0)))
    total = setup + solver_work(counters) + steps * per_step_extra
    basis = f"the solver's work counted on a pilot run at {counters.get('collocation_points', '?')} points"
    if counters.get("scaled_from_t") is not None:
        basis += f", scaled from t = {counters['scaled_from_t']:.3g}"
    if growth is not None:
        basis += f", times {growth:.3g} for the run's {m} nodes"
    lower = moving or (ELEMENT_GROWTH_LOWER if growth is not None else None)
    beyond = None
    if m > SPECTRAL_VERIFIED_POINTS:
        beyond = (f"above {SPECTRAL_VERIFIED_POINTS} points the solver's steps can collapse where a pilot run's "
                  f"do not (the main job at 1025 points did not finish in 500 s)")
    return Cost(seconds=total, setup_seconds=setup, steps=steps, basis=basis, beyond=beyond, lower=lower)


def paper_cost(points: int, counters: Optional[dict]) -> Cost:
    """The paper's explicit scheme at ``points`` points taking ``counters["steps"]`` steps."""
    per = PAPER_SECONDS_PER_STEP + PAPER_SECONDS_PER_POINT_STEP * points
    if not counters or counters.get("steps") is None:
        return Cost(seconds=per, setup_seconds=0.0, steps=None, basis="the explicit step")
    steps = float(counters["steps"])
    return Cost(seconds=steps * per, setup_seconds=0.0, steps=steps,
                basis="steps from the stable step of the initial state")
