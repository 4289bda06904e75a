"""Property-based checks over random smooth profiles and shapes within the documented ranges."""
import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings, strategies as st  # noqa: E402

from tipcli.core.constitutive import strain_rate_anisotropy  # noqa: E402
from tipcli.core.equilibrium import stress_anisotropy  # noqa: E402
from tipcli.core.model import GrowthModel, constant  # noqa: E402
from tipcli.core.shapes import ellipse_tip  # noqa: E402
from tipcli.core.stepper import CellState  # noqa: E402
from tipcli.extensions.schemes import SCHEMES as STEPPERS  # noqa: E402
from tipcli.extensions.profiles import make_profile  # noqa: E402

profiles = st.one_of(
    st.builds(lambda c, w, a: {"profile": "gaussian", "scale": a, "center": c, "width": w},
              st.floats(0.0, 0.6), st.floats(0.1, 0.6), st.floats(0.2, 3.0)),
    st.builds(lambda c, w, a: {"profile": "cos2", "scale": a, "center": c, "width": w},
              st.floats(0.0, 0.4), st.floats(0.3, 1.0), st.floats(0.2, 3.0)),
)


@pytest.mark.parametrize("scheme", sorted(STEPPERS))
@settings(max_examples=25, deadline=None)
@given(aspect=st.floats(0.6, 2.0), points=st.integers(15, 45), ext=profiles,
       nu_pole=st.floats(0.0, 0.9), nu_end=st.floats(0.0, 0.9), yield_fraction=st.floats(0.0, 0.8))
def test_random_smooth_cases_stay_finite_and_obey_the_identities(scheme, aspect, points, ext, nu_pole, nu_end,
                                                                 yield_fraction):
    prof = make_profile(ext)
    nu_prof = make_profile({"profile": "linear", "at_pole": nu_pole, "at_end": nu_end})
    out = ellipse_tip(0.5 * np.pi, aspect, points)
    model = GrowthModel(extensibility=lambda s, t, sn: prof(s / sn), flow_coupling=lambda s, t, sn: nu_prof(s / sn),
                        turgor=lambda t: 1.0, thickness=0.05)
    ev0 = model.evaluate(out.r, out.z, 0.0)
    model.yield_stress = constant(yield_fraction * float(ev0.rates.effective_stress.min()))
    state = CellState.from_outline(out)
    stepper = STEPPERS[scheme](model, state)
    for _ in range(15):
        report = stepper.step()
        ev = report.evaluation
        for arr in (ev.geom.kappa_s, ev.sigma_theta, ev.rates.s, ev.rates.theta, ev.velocity.normal):
            assert np.all(np.isfinite(arr))
        r = ev.rates
        assert np.allclose(r.s + r.theta + r.n, 0.0, atol=1e-10 * max(1.0, np.abs(r.n).max()))
        phi_ext = ev.extensibility
        assert np.allclose(r.magnitude(), phi_ext * np.maximum(r.effective_stress - ev.yield_stress, 0.0),
                           rtol=1e-9, atol=1e-12)
        growing = (r.excess_stress > 0) & (phi_ext > 0)
        nu = np.asarray(ev.wall.flow_coupling)
        with np.errstate(invalid="ignore", divide="ignore"):  # A is 0/0 where nothing grows
            S = stress_anisotropy(ev.sigma_s, ev.sigma_theta)[growing]
            A = strain_rate_anisotropy(r.s, r.theta)[growing]
        assert np.allclose(A, S * (1 + nu[growing]) / (1 - nu[growing]), atol=1e-9)
        assert ev.velocity.tangential[-1] == 0.0
    assert state.r[0] == 0.0
    length = np.sum(np.hypot(np.diff(state.r), np.diff(state.z)))
    assert length == pytest.approx(0.5 * np.pi, rel=1e-3)
