"""A third scheme from a plugin file: the paper's explicit move and re-mesh, taking a declared
``fraction`` of its stable step (its own [numerics] option), cross-checked by the spectral scheme
and with its own work-precision ladder. Nothing else in tipcli names it."""
from tipcli.core.scheme import FOLLOW_TIP, Ladder, Option
from tipcli.core.stepper import PaperStepper
from tipcli.plugins import register_scheme


@register_scheme("half-step")
class HalfStep(PaperStepper):
    """The paper's scheme at a fraction of its stable step (at most one half)."""

    options = ("fraction", "unsafe")
    numerics = {"fraction": Option(0.25, positive=True, maximum=0.5, doc="fraction of the stable step taken")}
    cross_check_with = "spectral"
    cross_check_points = 21
    ladder = Ladder(points=(11, 21), quick_points=(11, 21))
    auto_rank = None  # never chosen by "auto"
    description = "paper's move + re-mesh at a fraction of its step"

    def __init__(self, model, state, boundary=FOLLOW_TIP, fraction=0.25, **unused):
        super().__init__(model, state, boundary, safety=fraction, **unused)
        self.fraction = fraction

    def describe(self) -> dict:
        lines = super().describe()
        lines["stepper"] = f"stepper: {self.name} (the paper's move + re-mesh at {self.fraction:g} of its stable step)"
        return lines
