"""Fields over time: the fields named in ``[output] fields`` recorded along the meridian at every
output time (``[output] every``, the times the outlines are recorded at) and at the run's last state.

The recorder is a run callback (``tipcli.running.loop.Callback``): it takes the evaluation the run loop
has just made (cached by the scheme, so nothing is computed twice) and copies the named arrays.
With an empty list there is no recorder at all: nothing is computed or stored.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

# name -> (what it is, where an Evaluation holds it: a path of attributes, read by ``field_values``).
# The units are column_units' (writer.py).
FIELDS: dict[str, tuple[str, str]] = {
    "r": ("distance from the axis", "geom.r"),
    "z": ("axial position", "geom.z"),
    "phi": ("angle of the outward normal to the axis", "geom.phi"),
    "kappa_s": ("meridional curvature", "geom.kappa_s"),
    "kappa_theta": ("circumferential curvature", "geom.kappa_theta"),
    "sigma_s": ("meridional wall stress", "sigma_s"),
    "sigma_theta": ("circumferential wall stress", "sigma_theta"),
    "sigma_e": ("effective wall stress", "rates.effective_stress"),
    "eps_s": ("meridional strain rate", "rates.s"),
    "eps_theta": ("circumferential strain rate", "rates.theta"),
    "v_s": ("tangential wall velocity", "velocity.tangential"),
    "v_n": ("normal wall velocity", "velocity.normal"),
    "extensibility": ("wall extensibility", "extensibility"),
    "flow_coupling": ("flow coupling", "wall.flow_coupling"),
    "yield_stress": ("yield stress", "yield_stress"),
}
# What the figures need: the curvature over time (curvature.png's quantity) and the extensibility
# along the outline (growth.gif's colours).
DEFAULT_FIELDS = ("kappa_s", "extensibility")


def unknown_fields(names) -> list:
    """The names of ``names`` that are not fields (for the scenario reader's message)."""
    return [n for n in names if n not in FIELDS]


def field_values(ev, name: str, points: int) -> np.ndarray:
    """The field ``name`` of an evaluation along its ``points`` points, as floats (a property
    given as one number is broadcast; one the model does not have is NaN)."""
    value = ev
    for attribute in FIELDS[name][1].split("."):
        value = getattr(value, attribute, None)
    if value is None:
        return np.full(points, np.nan)
    return np.array(np.broadcast_to(np.asarray(value, dtype=float), (points,)), dtype=float)


class FieldRecorder:
    """Records ``names`` at the start, at every output time and at the run's last state."""

    def __init__(self, names, every: float):
        self.names = tuple(names)
        self.every = float(every)
        self.next_time = self.every
        self.times: list[float] = []
        self.grids: list[np.ndarray] = []
        self.values: dict[str, list] = {n: [] for n in self.names}
        self.stepper = None

    @classmethod
    def for_run(cls, built) -> Optional["FieldRecorder"]:
        """The recorder of a built scenario, or None when its ``[output] fields`` is empty."""
        names = getattr(built.scenario.output, "fields", ())
        return cls(names, built.scenario.output.every) if names else None

    def _take(self, ev, s, t: float) -> None:
        if self.times and t <= self.times[-1]:  # a state is recorded once
            return
        s = np.asarray(s, dtype=float)
        self.times.append(float(t))
        self.grids.append(s.copy())
        for name in self.names:
            self.values[name].append(field_values(ev, name, len(s)))

    def on_start(self, built) -> None:
        from ..core.model import NumericalInstability

        self.stepper = built.stepper
        try:
            ev = self.stepper.evaluate()  # the loop's own first evaluation (cached)
        except NumericalInstability:  # the loop meets it at once and reports it
            return
        self._take(ev, self.stepper.state.s, self.stepper.state.time)

    def on_record(self, monitor, row) -> None:
        if monitor.time >= self.next_time * (1 - 1e-12):  # as the run loop's output times
            self.next_time += self.every
            state = self.stepper.state
            self._take(self.stepper.evaluate(), state.s, state.time)

    def on_end(self, result) -> None:
        if result.final is None:
            return
        t = result.state.time
        if result.diagnosis and result.diagnosis.get("last_good_time") is not None:
            t = result.diagnosis["last_good_time"]
        while self.times and self.times[-1] > t:  # recorded after the last valid state: not kept
            self.times.pop()
            self.grids.pop()
            for name in self.names:
                self.values[name].pop()
        s = result.final_s if result.final_s is not None else result.state.s
        self._take(result.final, s, t)

    def table(self) -> dict:
        """``{"t": (T,), "arc_length": (T, N), name: (T, N)}``: N the largest number of points
        (a record with fewer points is padded with NaN at its end)."""
        return stack(self.times, self.grids, self.values)


def stack(times, grids, values: dict) -> dict:
    """The records as arrays: times (T,), each field and the arc length (T, N)."""
    n = max((len(g) for g in grids), default=0)

    def rows(arrays):
        out = np.full((len(arrays), n), np.nan)
        for i, a in enumerate(arrays):
            out[i, :len(a)] = a
        return out

    if not times:
        return {}
    table = {"t": np.asarray(times, dtype=float), "arc_length": rows(grids)}
    table.update((name, rows(v)) for name, v in values.items())
    return table
