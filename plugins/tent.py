"""Example profile plugin: a tent, a property that rises and falls linearly on an offset.

Its slope jumps at three places (where the tent leaves the offset, at its peak, where it meets the
offset again) while the profile itself is continuous: kinks in a profile's slope inside the zone.
Use it in a scenario with ``plugins = ["../plugins/tent.py"]`` and, for example,
``extensibility = { profile = "tent", scale = 1.0, center = 0.35, width = 0.25, offset = 0.3 }``.
It is mirrored at the pole (the profile stays flat there as long as center > width).
"""
import numpy as np

from tipcli.plugins import Parameter, Profile, register_profile


@register_profile("tent")
class Tent(Profile):
    """offset + scale * max(0, 1 - |x - center| / width), with its mirror image about the pole."""

    parameters = {
        "scale": Parameter(1.0, minimum=0.0, doc="height of the tent above the offset"),
        "center": Parameter(0.4, minimum=0.0, maximum=1.0, doc="the peak, as x = s / s_N"),
        "width": Parameter(0.25, positive=True, doc="half-width of the tent, as x = s / s_N"),
        "offset": Parameter(0.2, minimum=0.0, doc="the value away from the tent"),
    }

    def values(self, x):
        tent = np.zeros_like(np.asarray(x, dtype=float))
        for c in (self.center, -self.center):
            tent += np.maximum(0.0, 1.0 - np.abs(x - c) / self.width)
        return self.offset + self.scale * tent
