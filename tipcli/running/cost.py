"""The cost of a large error-controlled run counted before it starts, for ``check`` (which
prints it) and ``run``; both refuse the run with it when it is too long or beyond what the scheme
was measured to finish, unless a wall-clock budget bounds it.

Every scheme's cost per step (``cost_model``, in ``core/cost.py``) is what ``budget`` predicts
the run's seconds with, from the steps it predicts before building anything. An error-controlled
scheme chooses its own steps, so above ``PILOT_ABOVE`` points their number (and its solver's
Jacobians and factorisations, which cost O(n^3) each) is counted on a pilot run of the same
scenario at ``PILOT_POINTS`` points, which the error control makes take about as many steps as
the run itself (measured on the main job from 65 to 769 points: benchmarks/bench_spectral_cost.py).
"""
from __future__ import annotations

from typing import Optional

from ..scenario.budget import MAX_SECONDS as DEFAULT_MAX_SECONDS  # the one limit of a run without a budget
PILOT_POINTS = 65            # points of the pilot run that counts an error-controlled scheme's work
PILOT_SECONDS = 30.0         # the pilot's own wall-clock budget (its counts are scaled up when it stops early)
PILOT_ABOVE = 129            # below this many points the run costs about what a pilot would: no pilot
UNSCALED = ("collocation_points", "tolerance")  # counters that are settings, not work done


def _pilot_counters(sc) -> Optional[dict]:
    """The work counters of the scheme on the scenario at PILOT_POINTS points, scaled to t_end
    when the pilot stops early on its budget (None when the pilot fails)."""
    from ..common.processes import one_blas_thread
    from .loop import simulate
    from ..scenario import ScenarioError, load_scenario
    from ..scenario.build import build

    sets = list(sc.overrides) + [f"numerics.points={PILOT_POINTS}", f"numerics.scheme={sc.numerics.scheme}",
                                 f"numerics.max_seconds={PILOT_SECONDS}"]
    try:
        pilot = build(load_scenario(sc.file, sets, trust_plugins=not sc.unloaded_plugins))
        with one_blas_thread():
            result = simulate(pilot)
    except ScenarioError:
        return None
    except Exception:  # a prediction never stops a check; the run reports its own failures
        return None
    counters = dict(pilot.stepper.counters())
    reached = result.state.time
    if result.status == "failed" and not (result.diagnosis or {}).get("what", "").startswith("the run went over"):
        return None  # it failed numerically: the run will say why, a prediction would not help
    if reached < sc.stop.t_end * (1.0 - 1e-9) and result.status != "stopped" and reached > 0:
        scale = sc.stop.t_end / reached
        counters = {k: (v * scale if isinstance(v, (int, float)) and not isinstance(v, bool)
                        and k not in UNSCALED else v) for k, v in counters.items()}
        counters["scaled_from_t"] = reached
    counters["steps"] = counters.get("solver_steps", result.state.steps)
    return counters


def predict_cost(sc, built):
    """The cost (``core.cost.Cost``) of an error-controlled run above PILOT_ABOVE points, counted
    on a pilot; None otherwise (``budget``'s prediction from the steps then stands alone)."""
    model = getattr(type(built.stepper), "cost_model", None)
    points = sc.numerics.points
    if model is None or not built.stepper.error_controlled or points <= PILOT_ABOVE or sc.unloaded_plugins:
        # A small run costs what its pilot would; plugin files not trusted are never run.
        return None
    counters = _pilot_counters(sc)
    if counters is None:
        return None
    layout = built.stepper.work_layout()  # the run's own nodes and elements, not the pilot's
    return model(points, counters, layout=layout) if layout else model(points, counters)


def refusal(sc, cost) -> Optional[str]:
    """Why the run is refused for its cost (None when it may run): its prediction is over
    DEFAULT_MAX_SECONDS, or is a lower bound beyond what the scheme was measured to finish, and
    neither numerics.max_seconds nor a max-steps or wall-clock stopping rule bounds it."""
    if cost is None or sc.numerics.max_seconds is not None:
        return None
    if {r.get("rule") for r in sc.stop.rules} & {"max-steps", "wall-clock"}:
        return None
    if cost.seconds <= DEFAULT_MAX_SECONDS and not cost.beyond:
        return None
    from ..scenario.budget import _duration

    why = (f"more than the {_duration(DEFAULT_MAX_SECONDS)} a run may take without a budget"
           if cost.seconds > DEFAULT_MAX_SECONDS else cost.beyond)
    return (f"the {sc.numerics.scheme} scheme at {sc.numerics.points} points would take {cost.describe()}: {why}. "
            f"Set numerics.max_seconds (or --max-seconds for tipcli run) to run it within that wall-clock "
            f"budget, or use fewer points")
