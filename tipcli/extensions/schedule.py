"""Time-varying properties: one profile held, phases in time, alternation, periodic factor.

Every wall property and the turgor is a ``TimeProfile``: value(x, t) with x = s / s_N0 and t
in the scenario's time unit. ``time_constant`` tells the run it may evaluate it once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .profiles import Profile


@dataclass(frozen=True)
class Factor:
    """A periodic multiplier mean + amplitude * wave(2 pi t / period + phase).

    wave is ``sine`` or ``square`` (the sign of the sine)."""

    wave: str
    period: float
    amplitude: float
    mean: float = 1.0
    phase: float = 0.0

    def __call__(self, t: float) -> float:
        arg = 2.0 * math.pi * t / self.period + self.phase
        w = math.sin(arg)
        if self.wave == "square":
            w = 1.0 if w >= 0 else -1.0
        return self.mean + self.amplitude * w

    @property
    def minimum(self) -> float:
        return self.mean - abs(self.amplitude)


class TimeProfile:
    """Base class of time-varying properties."""

    time_constant = False
    factor: Optional[Factor] = None

    def base(self, x: np.ndarray, t: float, shape=None) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError

    def __call__(self, x: np.ndarray, t: float, shape=None) -> np.ndarray:
        """Value at positions x = s / s_N and time t; ``shape`` is the current geometry
        (a profiles.Shape) for profiles that depend on it."""
        value = self.base(x, t, shape)
        if self.factor is not None:
            value = value * self.factor(t)
        return value

    def profiles(self) -> Sequence[Profile]:  # pragma: no cover - overridden
        raise NotImplementedError

    def describe(self) -> str:  # pragma: no cover - overridden
        raise NotImplementedError

    def _factor_text(self) -> str:
        if self.factor is None:
            return ""
        f = self.factor
        return f" x ({f.mean:g} + {f.amplitude:g} {f.wave}, period {f.period:g})"


class Static(TimeProfile):
    """One profile for the whole run (optionally with a periodic factor)."""

    def __init__(self, profile: Profile, factor: Optional[Factor] = None):
        self.profile = profile
        self.factor = factor
        self.time_constant = factor is None and not profile.uses_time and not profile.uses_shape

    def base(self, x, t, shape=None):
        return self.profile(x, t, shape)

    def profiles(self):
        return [self.profile]

    def describe(self):
        return _name(self.profile) + self._factor_text()


class Phased(TimeProfile):
    """Profiles that take over at given times; ``ramps[i]`` > 0 blends linearly from the
    previous phase over that long after ``starts[i]``."""

    def __init__(self, starts: Sequence[float], ramps: Sequence[float], phases: Sequence[Profile],
                 factor: Optional[Factor] = None):
        self.starts = list(starts)
        self.ramps = list(ramps)
        self.phases = list(phases)
        self.factor = factor

    def base(self, x, t, shape=None):
        i = max(int(np.searchsorted(self.starts, t, side="right")) - 1, 0)
        cur = self.phases[i](x, t, shape)
        if i > 0 and self.ramps[i] > 0 and t < self.starts[i] + self.ramps[i]:
            w = (t - self.starts[i]) / self.ramps[i]
            return (1.0 - w) * self.phases[i - 1](x, t, shape) + w * cur
        return cur

    def profiles(self):
        return self.phases

    def describe(self):
        parts = []
        for at, ramp, p in zip(self.starts, self.ramps, self.phases):
            parts.append(f"{_name(p)} from t={at:g}" + (f" (ramp {ramp:g})" if ramp > 0 else ""))
        return "phases: " + "; ".join(parts) + self._factor_text()


class Alternating(TimeProfile):
    """Profiles that take turns, each held for ``every``; ``ramp`` blends at each change."""

    def __init__(self, phases: Sequence[Profile], every: float, ramp: float = 0.0, factor: Optional[Factor] = None):
        self.phases = list(phases)
        self.every = every
        self.ramp = ramp
        self.factor = factor

    def base(self, x, t, shape=None):
        k = int(math.floor(t / self.every))
        n = len(self.phases)
        cur = self.phases[k % n](x, t, shape)
        since = t - k * self.every
        if k > 0 and self.ramp > 0 and since < self.ramp:
            w = since / self.ramp
            return (1.0 - w) * self.phases[(k - 1) % n](x, t, shape) + w * cur
        return cur

    def profiles(self):
        return self.phases

    def describe(self):
        names = " / ".join(_name(p) for p in self.phases)
        return f"alternating every {self.every:g}: {names}" + (f" (ramp {self.ramp:g})" if self.ramp else "") \
            + self._factor_text()


def _name(profile: Profile) -> str:
    label = getattr(profile, "label", None)
    name = label or getattr(profile, "profile_name", type(profile).__name__)
    source = getattr(profile, "source", "built-in")
    return name if source == "built-in" else f"{name} ({source})"
