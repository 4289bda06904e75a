"""A tiny installable plugin: one profile and one stopping rule, found through entry points."""
import numpy as np

from tipcli.plugins import Parameter, Profile, StopRule


class Ramp(Profile):
    """Extensibility falling linearly from peak at the pole to zero at s_N."""

    parameters = {"peak": Parameter(1.0, positive=True)}

    def values(self, x):
        return self.peak * np.clip(1.0 - x, 0.0, None)


class AfterSteps(StopRule):
    """Stop once the run has taken more than count steps."""

    parameters = {"count": Parameter(kind="integer", minimum=1)}

    def check(self, m):
        if m.steps > self.count:
            return f"demo rule: more than {self.count} steps"
        return None
