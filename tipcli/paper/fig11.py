"""Fig. 11: the stress and strain-rate anisotropies (S, A) of isotropic, transversely isotropic and
fully anisotropic walls.
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from .record import Figure
from .runs import Context, ROOT, SCENARIOS

TITLE = "Anisotropy space"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Models with isotropic mechanical properties are limited to a line passing through the origin "
         "[...] Models with transversely isotropic mechanical properties cover the shaded area [...] "
         "Nitella and Hydrodictyon lie clearly outside the range of strain and stress patterns accessible "
         "to an isotropic or transversely isotropic model.")

OBSERVED_EXAMPLE = SCENARIOS / "observed" / "fig11-illustrative.csv"  # illustrative cells, not data


def flow_coupling_check(S, A, nu_expected, tol: float = 2e-3) -> tuple[str, bool]:
    """Fig. 11, a transversely isotropic wall: Eq. 11 gives back its flow coupling from the run's
    own stress and strain-rate anisotropies, nu = (A - S) / (A + S) = the scenario's nu(s) at every
    growing point (the apex, S = A = 0, excluded), and the points lie in the wedge 0 <= nu < 1.
    A run whose strain rates came from another wall (an isotropic one, nu = 1/2) fails."""
    from ..analysis.anisotropy import implied_flow_coupling, in_transverse_wedge

    S, A, nu_expected = (np.asarray(v, dtype=float) for v in (S, A, nu_expected))
    nu = implied_flow_coupling(S, A)
    ok = np.isfinite(nu) & (np.abs(S) + np.abs(A) > 1e-6)
    worst = float(np.max(np.abs(nu[ok] - nu_expected[ok]))) if ok.any() else math.inf
    inside = int(np.sum(in_transverse_wedge(S, A)))
    return (f"largest |nu(Eq. 11) - nu(s)| {worst:.2g} over {int(ok.sum())} points; {inside} of {len(S)} in the wedge",
            bool(ok.any()) and worst <= tol and inside == len(S))


def anisotropic_check(S, A) -> tuple[str, bool]:
    """Fig. 11, a fully anisotropic (Hill) wall: some of its growing points lie where no
    transversely isotropic wall can (meridional contraction, A > 1 or A < S for S > 0: region
    'full' or 'negative-nu'), at least a tenth of them. An isotropic wall (A = 3 S) fails."""
    from ..analysis.anisotropy import region

    reg = region(np.asarray(S, dtype=float), np.asarray(A, dtype=float))
    out = int(np.sum(reg != "transverse"))
    return f"{out} of {len(reg)} points outside the wedge", len(reg) > 0 and out >= max(1, len(reg) // 10)


def figure_11(ctx: Context) -> Figure:
    """Anisotropy space: a transversely isotropic run (Fig. 9, nu rising), the Hill-wall run
    nitella.toml and the observed cells (an illustrative example file unless ``--observed``)."""
    from ..analysis.anisotropy import (arc_length_unit, curve_rows, plot_anisotropy, read_observations, run_curve,
                                      view_limits, write_curves_csv)

    fig = Figure("11", TITLE, QUOTE)
    observed = ctx.observed or OBSERVED_EXAMPLE
    runs = [("fig9 (nu 0 -> 0.5)", ctx.run(SCENARIOS / "fig9.toml")),
            ("nitella (Hill wall)", ctx.run(SCENARIOS / "nitella.toml"))]
    with tempfile.TemporaryDirectory(prefix="tipcli-fig11-") as tmp:
        curves = []
        for label, res in runs:
            folder = Path(tmp) / label.split()[0]
            res.write(folder, plots=False)
            curves.append(run_curve(folder, label=label))
    obs = read_observations(observed)
    s_range, _ = view_limits(curves, obs)
    s_unit = arc_length_unit(curves)  # name [unit] headers, as anisotropy.csv's
    write_curves_csv(ctx.work / "fig11-anisotropy.csv", curve_rows(curves, obs, s_range, s_unit), s_unit)
    plot_anisotropy(curves, obs, ctx.work / "fig11.png")
    fig.files += ["fig11.png", "fig11-anisotropy.csv"]
    transverse, hill = curves
    t_in = int(np.sum(transverse.regions == "transverse"))
    h_out = int(np.sum(hill.regions == "full"))
    fig.numbers["fig9 points in the transversely isotropic wedge"] = f"{t_in} of {len(transverse.S)}"
    fig.numbers["nitella points outside it (fully anisotropic only)"] = f"{h_out} of {len(hill.S)}"
    fig.numbers["largest S of the tip runs (expected up to 1/3 at the equator)"] = \
        f"{max(float(transverse.S.max()), float(hill.S.max())):.3f}"
    for o in obs:
        fig.numbers[f"observed {o.name}"] = f"S = {o.S:.3g}, A = {o.A:.3g}: {o.region}"
    fig9 = runs[0][1].profile
    nu_expected = np.interp(transverse.s, np.asarray(fig9["s"], dtype=float),
                            np.asarray(fig9["flow_coupling"], dtype=float))
    fig.check("a transversely isotropic wall lies in the wedge on the line of its own flow coupling (Eq. 11 gives "
              "back the scenario's nu(s) from the run's S and A at every growing point)",
              *flow_coupling_check(transverse.S, transverse.A, nu_expected))
    fig.check("a fully anisotropic (Hill) wall reaches the region no transversely isotropic wall can "
              "(meridional extension under S > 0, as in Nitella; at least a tenth of its growing points)",
              *anisotropic_check(hill.S, hill.A))
    fig.check("the stress anisotropy of a tip stays at or below 1/3",
              f"max S {max(float(transverse.S.max()), float(hill.S.max())):.4f}",
              max(float(transverse.S.max()), float(hill.S.max())) <= 1.0 / 3.0 + 1e-3)
    if ctx.observed is None:
        fig.notes.append(f"The observed points come from {OBSERVED_EXAMPLE.relative_to(ROOT)}, an ILLUSTRATIVE "
                         "example file (not the paper's data, which is not in its text); give your own with "
                         "--observed CELLS.csv (columns name,S,A).")
    else:
        fig.notes.append(f"Observed points from {ctx.observed}.")
    return fig

