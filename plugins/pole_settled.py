"""Example stopping-rule plugin: stop when the pole curvature has settled.

Use it in a scenario with ``plugins = ["../plugins/pole_settled.py"]`` and
``rules = [{ rule = "pole-settled", tolerance = 1e-3, window = 0.5 }]``.
"""
from tipcli.plugins import Parameter, StopRule, register_stop_rule


@register_stop_rule("pole-settled")
class PoleSettled(StopRule):
    """Stop when the pole curvature stayed within tolerance (relative) over the last window."""

    parameters = {
        "tolerance": Parameter(positive=True, doc="relative change of kappa_s(0)"),
        "window": Parameter(positive=True, unit="time", doc="time over which the change is measured"),
    }

    def setup(self):
        self.history = []  # (time, pole curvature)

    def check(self, m):
        self.history.append((m.time, m.pole_curvature))
        if self.history[0][0] > m.time - self.window:
            return None  # not a whole window of samples yet
        # Keep one sample at or before the window's start, and everything after it.
        while len(self.history) > 1 and self.history[1][0] <= m.time - self.window:
            self.history.pop(0)
        values = [k for _, k in self.history]
        change = (max(values) - min(values)) / abs(m.pole_curvature)
        if change < self.tolerance:
            return f"pole curvature settled: it varied {change:.2g} over the last {self.window:g}"
        return None
