"""The Python API: load a scenario, change it, run it and look at the arrays.

The command line is a thin layer over these functions, so a notebook and ``tipcli run`` give
the same numbers and write the same files::

    import tipcli

    sc = tipcli.load("fucus", set={"stop.t_end": 1.0})  # a shipped scenario's name, or a file
    result = tipcli.simulate(sc)
    result.profile["kappa_s"]          # a NumPy array along the final meridian
    result.write("runs/fucus-notebook")

Every function raises ``tipcli.ScenarioError`` for invalid input (the CLI turns it into exit
code 2). Quantities are in the scenario's units (``result.units``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from .scenario import ScenarioError
from .scenario.load import Scenario

PathLike = Union[str, Path]
Overrides = Union[Mapping[str, Any], Sequence[str], None]


def _plain_set_value(key: str, value: Any) -> Any:
    """A ``set`` value as a scenario file holds it: a number (numpy scalars become Python ones), a
    string, a boolean, or a list or table of them; raises ScenarioError for anything else."""
    import numbers

    from .errors import ScenarioError

    import numpy as np

    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (list, tuple)):
        return [_plain_set_value(key, item) for item in value]
    if isinstance(value, Mapping):
        out = {}
        for k, item in value.items():
            if not isinstance(k, str):
                raise ScenarioError("set", key, f"the table given for '{key}' has a key {k!r} that is not a string")
            out[k] = _plain_set_value(f"{key}.{k}", item)
        return out
    kind = type(value).__name__
    raise ScenarioError("set", key, f"'{key}' is given a value of type {kind}; a scenario value is a number, "
                                    "a string, a boolean, or a list or table of them")


def _override_list(values: Overrides) -> list[str]:
    """``{"wall.flow_coupling": 0.3}`` or ``["wall.flow_coupling=0.3"]`` as ``--set`` strings."""
    if values is None:
        return []
    if isinstance(values, Mapping):
        from .sweep.design import toml_value

        return [f"{key}={toml_value(_plain_set_value(str(key), value))}" for key, value in values.items()]
    if isinstance(values, str):
        return [values]
    return [str(v) for v in values]


def _scenario_file(source: PathLike) -> Path:
    """The scenario file ``source`` names: a file, or the name of a shipped scenario
    (``tipcli scenarios`` lists them) where no such file exists."""
    from .shipped import ShippedError, scenario_path

    try:
        return scenario_path(source)
    except ShippedError as exc:
        message = str(exc)
        raise ScenarioError(source, "", message.split(": ", 1)[1] if message.startswith(f"{source}: ") else message) from None


def load(source: Union[PathLike, Mapping[str, Any], Scenario], set: Overrides = None, *,
         plugins: Sequence[PathLike] = (), base_dir: Optional[PathLike] = None) -> Scenario:
    """A validated scenario from a TOML file (or a shipped scenario's name: "fucus"), a dict of the
    same tables, or another scenario.

    ``set``: values changed by their dotted keys, as ``--set`` takes them: a dict
    (``{"stop.t_end": 2.0}``) or strings (``["stop.t_end=2"]``). ``plugins``: plugin files to
    load first (they run Python code). ``base_dir``: where a dict scenario's relative files
    (tables, plugins) are looked up (default: the working directory).
    """
    from .plugins import PluginError, load_file
    from .scenario.load import apply_overrides, load_scenario, load_scenario_plugins, parse_scenario

    for f in plugins:
        try:
            load_file(f)
        except PluginError as exc:
            raise ScenarioError(Path(f), "plugins", str(exc)) from None
    overrides = _override_list(set)
    if isinstance(source, Scenario):
        if source.file.is_file():
            return load_scenario(source.file, list(source.overrides) + overrides)
        return load(source.resolved, set=list(source.overrides) + overrides, base_dir=source.file.parent)
    if isinstance(source, Mapping):
        name = str(source.get("name", "scenario"))
        path = Path(base_dir if base_dir is not None else Path.cwd()) / f"{name}.toml"
        data = apply_overrides(dict(source), overrides, path)
        load_scenario_plugins(data, path)
        sc = parse_scenario(data, path)
    else:
        sc = load_scenario(_scenario_file(source), overrides)
    sc.overrides = tuple(overrides)
    return sc


@dataclass(repr=False)
class Result:
    """A finished run: its status, the arrays of its last state and its history.

    ``profile``: name -> array along the final meridian (the columns of profile.csv);
    ``history``: name -> array over the recorded steps (history.csv); ``outlines``: the
    recorded outlines as ``(t, r, z)``; ``units``: the scenario's ``tipcli.units.Units`` (its
    system, and the unit of length, stress, time and speed: ``units["time"]``);
    ``summary``: what summary.json holds (``summary["columns"]``: the unit of every column).
    A result read back from a folder (``tipcli.open``) has no ``built``/``run``.
    """

    status: str
    stop_reason: str
    scheme: str
    units: Any  # tipcli.units.Units
    profile: dict
    history: dict
    outlines: list
    summary: dict
    built: Any = None
    run: Any = None
    written: Optional[Path] = None
    fields: dict = field(default_factory=dict)  # [output] fields over time: t; arc_length and each field on (t, s)

    def __repr__(self) -> str:
        from .results import result_repr

        return result_repr(self)

    def _repr_html_(self) -> str:
        from .results import result_html

        return result_html(self)

    @property
    def ok(self) -> bool:
        return self.status in ("completed", "stopped")

    @property
    def tip_speed(self) -> Optional[float]:
        """The tip speed of the last state (``units["speed"]``)."""
        if self.run is not None:
            return self.run.tip_speed
        return self.summary.get("tip_speed")

    def to_dataframe(self, table: str = "history"):
        """``table`` ("history" or "profile") as a pandas DataFrame (units in ``df.attrs["units"]``);
        needs pandas (``pip install "tipcli[xarray]"``)."""
        from .results import to_dataframe

        return to_dataframe(self, table)

    def to_xarray(self):
        """An xarray Dataset: the fields of ``[output] fields`` over time on ``(t, s)``, the rest
        of the final profile along ``s``, the history along ``step`` (times in ``t_step``), every
        variable's ``units`` and ``long_name`` in its attrs, the scenario and provenance in the
        Dataset's attrs; needs xarray (``pip install "tipcli[xarray]"``)."""
        from .output.fields import dataset

        return dataset(self.profile, self.history, self.summary, self.fields)

    def plot(self) -> dict:
        """The run's figures (shape, curvature, convergence) as matplotlib Figures, made directly
        (not through pyplot), by the file name a run folder gives them: ``r.plot()["shape.png"]``.
        A result read back (``tipcli.open``) draws them from its folder's tables and outlines
        (without the analytic reference curve, which needs the scenario built)."""
        from .output.plots import figures
        from .results import figure_data

        return figures(figure_data(self))

    def movie(self, out: Optional[PathLike] = None) -> Path:
        """Write growth.gif of this run into ``out`` (default: where the run was written); see
        ``tipcli.movie``."""
        return movie(self, out)

    def write(self, out: PathLike, overwrite: bool = False, plots: bool = True) -> Path:
        """Write the files of ``tipcli run`` into ``out`` (see docs/outputs.md: an earlier result
        is kept unless ``overwrite``), and fields.nc where xarray is installed; returns the folder
        written."""
        from .output.folders import claim
        from .output.writer import write_run_folder

        if self.built is None or self.run is None:
            raise ValueError(f"this result was read from {self.written}: it is written there already "
                             "(tipcli writes a run folder from the run itself)")
        folder = claim(Path(out), "run", overwrite=overwrite)
        try:
            self.written = write_run_folder(self.built, self.run, folder, plots=plots, fields=True,
                                            provenance=self.summary.get("provenance")).path
        finally:
            folder.abandon()
        return self.written


def _result(built, run) -> Result:
    from .output.writer import run_tables, summary_dict

    sc = built.scenario
    profile, history = run_tables(built, run)
    outlines = [(snap.time, snap.r.copy(), snap.z.copy()) for snap in run.snapshots]
    return Result(status=run.status, stop_reason=run.stop_reason, scheme=sc.numerics.scheme,
                  units=sc.units, profile=profile,
                  history=history, outlines=outlines, summary=summary_dict(built, run), built=built, run=run,
                  fields=run.fields)


def open_run(path: PathLike) -> Result:
    """A run folder tipcli wrote (``tipcli run``, ``simulate(out=...)``, ``Result.write``) read
    back as a Result: its tables, summary, units and outlines (``tipcli.open``). Raises
    ``tipcli.results.ResultsError`` (a ValueError) for a folder that is not one."""
    from .results import read_run

    return Result(**read_run(path))


def movie(run: Union[PathLike, "Result"], out: Optional[PathLike] = None) -> Path:
    """growth.gif of a run (``tipcli movie RUN_DIR``): the outline over time, the growth zone
    coloured by its extensibility (growth.mp4 too where ffmpeg is installed). ``run``: a run
    folder tipcli wrote, or a Result; ``out``: the folder for the movie (default: the run's).
    Returns the movie's path; raises ``tipcli.results.ResultsError`` (a ValueError) for a folder
    that is not a run folder."""
    from .results import make_movie

    return make_movie(run, None if out is None else Path(out))


def simulate(scenario: Union[PathLike, Mapping[str, Any], Scenario], set: Overrides = None, *,
        progress: Optional[str] = None, out: Optional[PathLike] = None, overwrite: bool = False,
        plots: bool = True) -> Result:
    """Run a scenario (a path, a dict or a loaded Scenario) and return its Result.

    ``progress``: None (quiet), "auto", "rich" (also in Jupyter) or "plain". ``out``: also write
    the files of ``tipcli run`` there (the folder is claimed before the run starts).
    """
    from .progress import make_progress
    from .run import simulate as step_loop
    from .scenario.build import build

    sc = scenario if isinstance(scenario, Scenario) and set is None else load(scenario, set)
    built = build(sc)
    folder = None
    if out is not None:
        from .output.folders import claim

        folder = claim(Path(out), "run", overwrite=overwrite)
    try:
        cb = make_progress(progress or "none")
        run = step_loop(built, callbacks=(cb,) if cb else ())
        _estimate(scenario, set, built, run)
        result = _result(built, run)
        if folder is not None:
            from .output.writer import write_run_folder

            result.written = write_run_folder(built, result.run, folder, plots=plots, fields=True,
                                              provenance=result.summary.get("provenance")).path
    finally:
        if folder is not None:
            folder.abandon()
    return result


def _estimate(source, overrides, built, run) -> None:
    """The run's own error estimate (accuracy.run_error_estimate) on ``run``: with coarser runs of
    the same file where the scheme needs them (a dict scenario has only the scheme's own estimate)."""
    from .accuracy import rerun_from, run_error_estimate

    rerun = None
    if isinstance(source, (str, Path)) and (overrides is None or not isinstance(overrides, Mapping)):
        rerun = rerun_from(Path(source), [str(o) for o in (overrides or [])])
    try:
        places = built.stepper.places() if run.final is not None and run.status != "failed" else ()
        run.error_estimate = run_error_estimate(built, run, rerun, places)
    except Exception as exc:  # the estimate never breaks a finished run: it says it has none
        run.error_estimate = {"value": None, "basis": f"none: the estimate failed ({type(exc).__name__}: {exc})",
                              "met": None, "non_smooth": []}


@dataclass
class SteadyResult:
    """A steady tip: the shape along the meridian and its tip speed.

    ``mode``: "analytic" (the normal-growth shape of the flow coupling, Eq. 13, and the
    extensibility that makes it translate at ``tip_speed``) or "full" (the translating shape
    and tip speed of the whole model with the scenario's wall properties).
    """

    mode: str
    scenario: Scenario
    shape: Any
    extensibility: Optional[np.ndarray]
    tip_speed: float
    yield_stress: Any
    extra: dict = field(default_factory=dict)

    @property
    def profile(self) -> dict:
        sh = self.shape
        out = {k: np.asarray(getattr(sh, k)) for k in ("s", "r", "z", "phi", "kappa_s", "kappa_theta",
                                                       "flow_coupling")}
        if self.extensibility is not None:
            out["extensibility"] = np.asarray(self.extensibility)
        return out

    def write(self, out: PathLike, overwrite: bool = False) -> Path:
        """Write profile.csv, summary.json and shape.png into ``out``; returns the folder."""
        from .output.folders import claim
        from .output.writer import write_steady

        folder = claim(Path(out), "steady", overwrite=overwrite)
        try:
            return write_steady(self.scenario, self.shape, self.extensibility, self.tip_speed, folder,
                                extra=self.extra).path
        finally:
            folder.abandon()


FULL_STEADY_MAX_DEFAULT_POINTS = 65  # a scenario of the paper scheme may have hundreds of points


def steady(scenario: Union[PathLike, Mapping[str, Any], Scenario], set: Overrides = None, *,
           mode: str = "analytic", tip_speed: Optional[float] = None, points: int = 2001,
           collocation: Optional[int] = None, tolerance: Optional[float] = None) -> SteadyResult:
    """The steady tip of a scenario (see SteadyResult); raises ScenarioError when it has none.
    ``collocation``: the points of the full solve (default: the scenario's numerics.points, so
    that it solves the steady state of the scenario's own spectral run, at most 65).
    ``tolerance``: the full solve's relative tip-speed error (default 1e-5): estimated from a
    solve at 2N - 1 points, refined until it is met, up to 129 points (``extra["error_estimate"]``
    says whether)."""
    sc = scenario if isinstance(scenario, Scenario) and set is None else load(scenario, set)
    if mode == "full":
        default = min(max(sc.numerics.points, 5), FULL_STEADY_MAX_DEFAULT_POINTS)
        return _steady_full(sc, points, default if collocation is None else collocation, tolerance)
    if mode != "analytic":
        raise ScenarioError(sc.file, "mode", f"unknown steady mode {mode!r} (known: analytic, full)")
    return _steady_analytic(sc, tip_speed, points)


def _steady_analytic(sc: Scenario, tip_speed: Optional[float], points: int) -> SteadyResult:
    from .core.steady import SteadyStateError, steady_extensibility, steady_shape, steady_yield_stress
    from .profiles import FractionOfMinEffective, SteadyExtensibility
    from .scenario.build import build

    w = sc.wall
    if w.flow_coupling is None or not w.flow_coupling.time_constant:
        raise ScenarioError(sc.file, "wall.flow_coupling",
                            "the steady state needs a flow_coupling that does not change in time")
    built = build(sc)  # reads the table files and fixes the yield stress as a run would
    s_n = sc.growth_zone.arc_length
    ext = w.extensibility.profiles()[0]
    speed = tip_speed
    if speed is None:
        speed = float(ext.tip_speed) if isinstance(ext, SteadyExtensibility) and not isinstance(ext.tip_speed, str) else 1.0
    try:
        shape = steady_shape(lambda s: w.flow_coupling(s / s_n, 0.0), s_n, points=points)
        turgor = float(sc.cell.turgor(np.zeros(1), 0.0)[0])
        ys: Any = 0.0
        yprof = w.yield_stress.profiles()[0] if w.yield_stress is not None else None
        if isinstance(yprof, FractionOfMinEffective) and yprof.on == "steady":
            ys = steady_yield_stress(shape, turgor, sc.cell.wall_thickness, yprof.fraction)
        elif built.model.yield_stress is not None:  # on the initial shape, or a profile of s
            ys = np.asarray(built.model.yield_stress(shape.s, 0.0, s_n), dtype=float)
        implied = steady_extensibility(shape, speed, turgor, sc.cell.wall_thickness, ys)
    except SteadyStateError as exc:
        raise ScenarioError(sc.file, "wall.flow_coupling", str(exc)) from None
    return SteadyResult(mode="analytic", scenario=sc, shape=shape, extensibility=implied, tip_speed=speed,
                        yield_stress=ys)


def _steady_full(sc: Scenario, points: int, collocation: int, tolerance: Optional[float] = None) -> SteadyResult:
    from .core.steady import SteadyStateError
    from .core.steady_full import FULL_TOLERANCE, refined_translating_tip
    from .scenario.build import build

    built = build(sc)
    w = sc.wall
    props = [("wall.extensibility", w.extensibility), ("wall.flow_coupling", w.flow_coupling),
             ("wall.yield_stress", w.yield_stress), ("cell.turgor", sc.cell.turgor)]
    props += [(f"wall.full.{k}", p) for k, p in zip("FGH", w.full or ())]
    for key, prop in props:
        if prop is not None and not prop.time_constant:
            raise ScenarioError(sc.file, key, "a steady translating tip needs wall properties and turgor that do "
                                              "not change in time (nor depend on the shape)")
    if built.state.closed:
        raise ScenarioError(sc.file, "growth_zone.arc_length", "a closed meridian has no translating steady state")
    try:
        tip, accuracy = refined_translating_tip(built.model, sc.growth_zone.arc_length, collocation,
                                                tolerance=FULL_TOLERANCE if tolerance is None else tolerance)
    except SteadyStateError as exc:
        raise ScenarioError(sc.file, "wall", str(exc)) from None
    s = np.linspace(0.0, sc.growth_zone.arc_length, points)
    model = built.model
    nu = None
    if model.hill is None and model.flow_coupling is not None:
        nu = np.asarray(model.flow_coupling.fn(s, 0.0, s[-1], None), dtype=float)
    shape = tip.on_grid(points, nu)
    ext = np.asarray(model.extensibility.fn(s, 0.0, s[-1], None), dtype=float)
    extra = {"mode": "full", "collocation_points": tip.points, "newton_iterations": tip.iterations,
             "solve_seconds": tip.wall_seconds, "error_estimate": accuracy.to_dict()}
    if built.reference is not None:
        ref = built.reference
        extra["error_vs_analytic"] = float(np.sqrt(np.mean((tip.curvature_at(ref.s) - ref.kappa_s) ** 2))
                                           / ref.kappa_s[0])
    ys = model.yield_stress(s, 0.0, s[-1]) if model.yield_stress is not None else 0.0
    return SteadyResult(mode="full", scenario=sc, shape=shape, extensibility=ext, tip_speed=tip.tip_speed,
                        yield_stress=ys, extra=extra)


def work_precision(scenario: PathLike, set: Overrides = None, *, quick: bool = False, t_end: Optional[float] = None,
             target: float = 1e-4, log=None):
    """A work-precision study of both schemes (tipcli.accuracy.Study: rows, reference, report)."""
    from . import accuracy as acc

    return acc.study(_scenario_file(scenario), _override_list(set),
                     acc.QUICK_PAPER if quick else acc.DEFAULT_PAPER,
                     acc.QUICK_SPECTRAL if quick else acc.DEFAULT_SPECTRAL,
                     acc.QUICK_TOLERANCES if quick else acc.DEFAULT_TOLERANCES,
                     t_end=t_end, target=target, log=log or (lambda message: None))


def parameter_sweep(scenario: PathLike, *, grid: Optional[Mapping[str, Sequence]] = None,
          zipped: Optional[Mapping[str, Sequence]] = None, set: Overrides = None, out: Optional[PathLike] = None,
          workers: Optional[int] = None, executor: str = "local", resume: bool = False, overwrite: bool = False,
          plots: Optional[bool] = None, gallery: bool = True, progress: str = "none"):
    """Run a parameter sweep (tipcli.sweep.command.SweepOutcome: its folder, members and records).

    ``grid``/``zipped``: dotted key -> values, as ``--grid``/``--zip``; without either, the
    scenario's own ``[sweep]`` table. ``plots``: each member's PNGs (None: the ``[sweep]``
    table's ``member_figures``, false by default); ``gallery``: the sweep's gallery.png.
    """
    from .sweep.command import SweepOptions, run_sweep
    from .sweep.design import toml_value

    def axes(table):
        return [f"{k}={','.join(toml_value(v) for v in values)}" for k, values in (table or {}).items()]

    opts = SweepOptions(scenario=_scenario_file(scenario), out=Path(out) if out is not None else None, grid=axes(grid),
                        zipped=axes(zipped), sets=_override_list(set), workers=workers, executor=executor,
                        resume=resume, overwrite=overwrite, plots=plots, gallery=gallery, progress=progress)
    return run_sweep(opts)


def infer(outline: PathLike, tip_speed: float, *, turgor: float, wall_thickness: float,
          growth_length: Optional[float] = None, yield_fraction: float = 0.5, smoothing="auto",
          table_points: int = 201):
    """The flow coupling and extensibility a measured steady outline implies
    (tipcli.analysis.infer.Inference); the outline is a CSV with columns r,z, pole first."""
    from .analysis.infer import infer as run_inference
    from .outlines import read_outline

    path = Path(outline)
    r, z = read_outline(path.parent, path.name)
    return run_inference(r, z, tip_speed, turgor, wall_thickness, growth_length=growth_length,
                         yield_fraction=yield_fraction, smoothing=smoothing, points=table_points)


def anisotropy(run_dirs: Sequence[PathLike], observed: Optional[PathLike] = None, *,
               out: PathLike = Path("runs") / "anisotropy", overwrite: bool = False) -> dict:
    """Fig. 11 for finished runs: writes anisotropy.png/.csv into ``out``; returns what was found."""
    from .analysis.anisotropy import anisotropy_report
    from .output.folders import claim

    folder = claim(Path(out), "anisotropy", overwrite=overwrite)
    try:
        return anisotropy_report([Path(d) for d in run_dirs], Path(observed) if observed else None, folder)
    finally:
        folder.abandon()


def fit(scenario: PathLike, data: PathLike, free: Union[Mapping[str, Sequence[float]], Sequence[str]], *,
        set: Overrides = None, tip_speeds: Optional[PathLike] = None, align: str = "shift", starts: int = 1,
        seed: int = 0, workers: Optional[int] = None, executor: str = "local", sigma: Optional[float] = None,
        speed_sigma: Optional[float] = None, out: Optional[PathLike] = None, overwrite: bool = False,
        plots: bool = True):
    """Fit scenario keys to observed outlines at several times (tipcli.fitting.FitResult).

    ``free``: {"wall.flow_coupling": (0.1, 0.9)} or ["wall.flow_coupling=0.1:0.9"] (bounds in
    the scenario's units; the start is the scenario's value). ``data``: CSV t,r,z[,sigma];
    ``tip_speeds``: CSV t,speed[,sigma]. ``out``: also write fit.json, fit.csv, residuals.csv,
    scenario.toml and fit.png there (see docs/fitting.md).
    """
    from . import fitting

    if isinstance(free, Mapping):
        items = [f"{k}={float(lo)!r}:{float(hi)!r}" for k, (lo, hi) in free.items()]
    else:
        items = [free] if isinstance(free, str) else [str(v) for v in free]
    folder = None
    if out is not None:
        from .output.folders import claim

        folder = claim(Path(out), "fit", overwrite=overwrite)
    try:
        result = fitting.fit(_scenario_file(scenario), Path(data), items, set=_override_list(set), speeds=tip_speeds,
                             align=align, starts=starts, seed=seed, workers=workers, executor=executor,
                             sigma=sigma, speed_sigma=speed_sigma)
        if folder is not None:
            result.written = fitting.write_fit(result, folder, plots=plots).path
    finally:
        if folder is not None:
            folder.abandon()
    return result
