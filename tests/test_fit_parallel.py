"""tipcli fit on the sweep executors: the Jacobian's columns and the checks' runs at once, with
the estimates of the runs made one after another."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from tipcli import fitting
from tipcli.fitting.optimiser import difference_points
from tipcli.fitting.runs import FitRuns, problem_key, run_in_worker

EXAMPLE = Path(__file__).resolve().parent.parent / "scenarios" / "fit"
FREE = ["cell.radius=0.8:1.3", "wall.extensibility.width=0.2:1", "wall.flow_coupling=0.1:0.9"]


def _problem(**kw):
    return fitting.prepare(EXAMPLE / "cell.toml", EXAMPLE / "obs.csv", kw.pop("free", FREE),
                           speeds=EXAMPLE / "speeds.csv", align="none", **kw)


def test_the_jacobian_points_are_the_ones_least_squares_evaluates():
    # A cheap residual function: every point least_squares evaluates is recorded, and the points of
    # each Jacobian must be the ones difference_points predicts (so that they start in advance).
    seen = []

    def fun(x):
        seen.append(np.array(x))
        return np.array([x[0] - 0.3, 2.0 * (x[1] - 0.7) + x[0] ** 2, np.sin(x[0] * x[1]), 0.1 * x[1]])

    lo, hi = np.array([0.0, 0.5]), np.array([1.0, 0.60001])  # the start is near a bound: its step flips
    res = least_squares(fun, [0.9, 0.6], jac="2-point", bounds=(lo, hi), diff_step=1e-4, method="trf")
    assert res.success
    predicted = {p.tobytes() for x in seen for p in difference_points(x, 1e-4, (lo, hi), 4)}
    # each column point least_squares asked for was predicted from a point it evaluated before
    columns = [x for x in seen if x.tobytes() in predicted]
    assert len(columns) >= 2 * res.njev
    near_bound = [p for x in seen for p in difference_points(x, 1e-4, (lo, hi), 4) if p[1] < x[1]]
    assert near_bound  # the rule steps backwards at the high bound, as scipy does


def test_a_worker_run_gives_the_runs_here_and_keeps_its_problem():
    problem = _problem()
    spec = problem.spec()
    x = [1.05, 0.55, 0.45]
    record = run_in_worker(problem_key(spec), spec, x)
    dist, dv = problem.raw_residuals(problem.simulate(x))
    np.testing.assert_array_equal(record["dist"], dist)
    np.testing.assert_array_equal(record["dv"], dv)
    again = run_in_worker(problem_key(spec), spec, x)  # the worker's problem kept its run
    assert again["sim"] is record["sim"]
    spec_fine = {**spec, "run_overrides": spec["run_overrides"] + ["numerics.points=25"]}
    assert problem_key(spec_fine) != problem_key(spec)
    assert problem_key({**spec, "weights": [[1.0], [2.0]]}) == problem_key(spec)  # raw runs ignore weights


def test_a_failed_or_invalid_run_in_a_worker_is_a_record_not_an_exception():
    problem = _problem()
    spec = problem.spec()
    record = run_in_worker(problem_key(spec), spec, [1.0, 0.5, 1.5])  # flow coupling outside (-1, 1)
    assert "scenario_error" in record and "flow_coupling" in record["scenario_error"][1]


@pytest.mark.slow
def test_the_shipped_fit_on_two_workers_gives_the_estimates_of_one(tmp_path):
    serial = fitting.run_fit(_problem())
    parallel = fitting.run_fit(_problem(), workers=2)
    for key in serial.estimates:
        assert parallel.estimates[key] == pytest.approx(serial.estimates[key], rel=1e-6, abs=0)
        assert parallel.errors[key] == pytest.approx(serial.errors[key], rel=1e-6, abs=0)
        assert parallel.noise_errors[key] == pytest.approx(serial.noise_errors[key], rel=1e-6, abs=0)
    np.testing.assert_allclose(parallel.best["jac"], serial.best["jac"], rtol=1e-6, atol=0)
    np.testing.assert_allclose(parallel.discretisation["shift"], serial.discretisation["shift"], rtol=1e-6)
    assert parallel.jacobian_check["relative_difference"] == pytest.approx(
        serial.jacobian_check["relative_difference"], rel=1e-6)
    assert [s["iterations"] for s in parallel.best["stages"]] == [s["iterations"] for s in serial.best["stages"]]
    assert parallel.statements == serial.statements
    assert parallel.per_time == serial.per_time
    # one after another every run is on the critical path; on two workers a point and its three
    # columns are two runs' time, so about half (the first run, each point, the checks)
    assert serial.critical_path_runs == serial.runs and serial.unused_runs == 0
    assert parallel.critical_path_runs <= 0.55 * serial.runs


def test_serial_runs_are_made_here_and_count():
    problem = _problem(free=["wall.flow_coupling=0.1:0.9"])
    runs = FitRuns()
    assert not runs.parallel
    before = problem.runs
    out = runs.raw(problem, [[0.45], [0.45], [0.5]])
    assert problem.runs == before + 2  # the repeated point is the problem's kept run
    np.testing.assert_array_equal(out[0][0], out[1][0])


# ----------------------------------------------------------------------------- fit.png off the critical path

FIGURE_SCRIPT = """
import sys
from pathlib import Path
import numpy as np
from tipcli.fitting.figure import FitFigure, FitFigureProcess, draw_problems
a = np.linspace(0.0, 1.2, 30)
outlines = [(t, np.sin(a), np.cos(a) + t, np.sin(a[::3]), np.cos(a[::3]) + t + 0.01) for t in (0.1, 0.2)]
rows = [{"t": t, "rms_distance": 0.01, "max_distance": 0.02} for t in (0.1, 0.2)]
data = FitFigure("cell", {"length": "um", "time": "min", "speed": "um/min"}, outlines, rows,
                 np.array([0.1, 0.2]), np.array([1.0, 1.1]), np.array([1.01, 1.09]), "a = 1 +- 0.1")
here, there = Path(sys.argv[1]) / "here", Path(sys.argv[1]) / "there"
here.mkdir(); there.mkdir()
print(draw_problems(data, here))
print(FitFigureProcess().draw(data, there))
print(FitFigureProcess().draw("not figure data", there))
"""


def test_the_fit_figure_process_draws_what_this_process_draws(tmp_path):
    res = subprocess.run([sys.executable, "-c", FIGURE_SCRIPT, str(tmp_path)], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[:2] == ["[]", "[]"]
    assert (tmp_path / "here" / "fit.png").read_bytes() == (tmp_path / "there" / "fit.png").read_bytes()
    assert lines[2].startswith("[\"fit.png: AttributeError")  # a failure is named, not raised


@pytest.mark.slow
def test_the_command_line_draws_fit_png_in_its_figure_process(tmp_path):
    out = tmp_path / "fit"
    res = subprocess.run([sys.executable, "-m", "tipcli", "fit", str(EXAMPLE / "cell.toml"), "--data",
                          str(EXAMPLE / "obs.csv"), "--free", "wall.flow_coupling=0.1:0.9", "--out", str(out),
                          "--progress", "none"], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (out / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "output_problems" not in json.loads((out / "fit.json").read_text())


def test_every_name_of_the_package_is_what_its_module_defines_after_every_module_is_imported():
    import importlib
    import pkgutil
    import types

    for info in pkgutil.iter_modules(fitting.__path__):
        importlib.import_module(f"tipcli.fitting.{info.name}")  # sets the package's attribute of that name
    for name in fitting.__all__:
        assert not isinstance(getattr(fitting, name), types.ModuleType), name


# ----------------------------------------------------------------------------- the first run


class _ThreadSlots:
    """A stand-in for a SweepExecutor: two slots, the runs on threads of this process."""

    def __init__(self):
        from concurrent.futures import ThreadPoolExecutor

        self.slots = 2
        self.executor = ThreadPoolExecutor(1)
        self.submitted = []
        submit = self.executor.submit

        def recorded(fn, *args):
            self.submitted.append(list(args[-1]))
            return submit(fn, *args)

        self.executor.submit = recorded


def test_on_workers_the_first_run_starts_with_the_jacobians_columns_there():
    from tipcli.fitting.optimiser import Objective
    from tipcli.fitting.procedure import _first_run

    problem = _problem()
    pool = _ThreadSlots()
    runs = FitRuns(pool)
    step = problem.diff_step()
    x0 = [p.start for p in problem.free]
    _first_run(problem, runs, 1, step)
    bounds = (np.array([p.low for p in problem.free]), np.array([p.high for p in problem.free]))
    columns = [c.tolist() for c in Objective(problem, runs, step, bounds).columns(x0)]
    assert pool.submitted == [x0, columns[0]]  # both slots busy from the start: the start and a column
    runs.raw(problem, columns)  # what the optimiser asks for next: queued already, in this order
    assert pool.submitted == [x0] + columns
    assert problem.cached(x0) is not None  # kept here: the optimiser's first misfit costs no run
    here = _problem()
    np.testing.assert_array_equal(problem.raw_residuals(problem.cached(x0))[0],
                                  here.raw_residuals(here.simulate(x0))[0])
    several = _ThreadSlots()
    _first_run(_problem(), FitRuns(several), 4, step)
    assert several.submitted == [x0]  # several starts: each start's fit is a worker's
    pool.executor.shutdown()
    several.executor.shutdown()


# ----------------------------------------------------------------------------- the critical path, in runs


def test_the_critical_path_counts_a_point_and_its_columns_as_one_wave_on_two_slots():
    # One free key: each point the optimiser accepts is its run and one column. On two slots they
    # run together (one unit of the critical path); one after another they are two.
    from tipcli.fitting.optimiser import fit_stages

    free = ["wall.flow_coupling=0.1:0.9"]
    serial_problem = _problem(free=free)
    serial = fit_stages(serial_problem, [0.4])
    pool = _ThreadSlots()
    problem = _problem(free=free)
    runs = FitRuns(pool)
    parallel = fit_stages(problem, [0.4], runs=runs)
    pool.executor.shutdown()
    assert parallel["x"] == serial["x"]  # the same floats
    made = len(pool.submitted)
    assert problem.runs == made
    assert made >= serial_problem.runs  # the same runs, and the columns of points not accepted
    # the runs the optimiser waited for: about half of them, each accepted point's pair at once
    assert runs.critical_path <= 0.5 * made + runs.unused + 1
    assert runs.critical_path < 0.75 * serial_problem.runs
    assert runs.unused == made - serial_problem.runs  # speculative runs never asked for


def test_one_after_another_the_critical_path_is_every_run():
    problem = _problem(free=["wall.flow_coupling=0.1:0.9"])
    runs = FitRuns()
    runs.raw(problem, [[0.45], [0.5], [0.45]])  # the third is the problem's kept run: no run
    assert problem.runs == 2 and runs.critical_path == 2
    runs.run_at(problem, [0.55])
    assert runs.critical_path == 3 and runs.unused == 0
