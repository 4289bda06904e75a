"""Example profile plugin: a ring of high extensibility that moves from the pole to the flank.

Use it in a scenario with ``plugins = ["../plugins/ring.py"]`` and
``extensibility = { profile = "moving-ring", scale = 1.0, start = 0.0, speed = 0.2, width = 0.4 }``.
"""
import numpy as np

from tipcli.plugins import Parameter, Profile, register_profile


@register_profile("moving-ring")
class MovingRing(Profile):
    """A cos^2 ring of extensibility whose centre moves from start towards the flank at speed."""

    parameters = {
        "scale": Parameter(1.0, positive=True, doc="peak extensibility, 1/(stress time)"),
        "start": Parameter(0.0, minimum=0.0, maximum=1.0, doc="centre at t = 0, as x = s / s_N"),
        "speed": Parameter(0.1, doc="how fast the centre moves, in x per unit time"),
        "stop_at": Parameter(0.6, minimum=0.0, maximum=1.0, doc="the centre stops here"),
        "width": Parameter(0.4, positive=True, doc="half-width of the ring, as x = s / s_N"),
        "floor": Parameter(0.0, minimum=0.0, doc="extensibility everywhere else"),
    }

    def values(self, x, t):
        center = min(self.start + self.speed * t, self.stop_at)
        ring = np.zeros_like(x)
        for c in (center, -center):  # mirrored at the pole so the profile stays smooth there
            u = (x - c) / self.width
            ring += np.where(np.abs(u) < 1.0, np.cos(0.5 * np.pi * u) ** 2, 0.0)
        if center == 0.0:
            ring *= 0.5
        return self.floor + self.scale * ring
