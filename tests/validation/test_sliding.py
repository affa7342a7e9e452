"""A beam sliding through the hub's clamp against an independent nonlinear FE model (Exudyn
1.13.6: a Lagrangian ANCF cable model of the whole bar passing through a sliding joint with
rotation constrained, axial motion imposed at the inner end; meshes of 64-1024 elements,
Richardson-extrapolated in element length; tests/reference/exudyn_sliding.py, data in
tests/data/exudyn/). Both FE cases start with zero transverse velocity of every material
point; flexarm's matching initial modal rates are the mass projection of that condition on
the modes, qdot0 = -(L_dot/L) N q0 (eq 12 with u_dot = 0).
"""

import json
from pathlib import Path

import numpy as np
import pytest

import flexarm
from flexarm.drives import ConstantRate
from flexarm.paper.measure import measure_window

DATA = Path(__file__).parents[1] / "data" / "exudyn"
PAPER_BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)


def load(name):
    return (np.genfromtxt(DATA / f"{name}.csv", delimiter=",", names=True),
            json.loads((DATA / f"{name}.json").read_text()))


def at_rest_rates(model, L, Ldot, q0):
    return -(Ldot / L) * model.integrals.N @ q0


@pytest.mark.parametrize("variant", ["paper", "consistent"])
def test_paper_deployment_matches_fe(variant):
    # the paper's fast deployment: L = 1.8 + 0.5 t, hub fixed, D = -5 mm (eq 47), 3 modes
    ref, meta = load("sliding_deploy")
    assert meta["motion"]["Ldot_m_s"] == 0.5 and meta["initial_condition"]["velocity_field"] == "material"
    model = flexarm.Model(**PAPER_BEAM, n_modes=3, variant=variant)
    q0 = model.static_modal_coordinates(1.8, -0.005)
    res = flexarm.simulate(model, ConstantRate(1.8, 0.5), 0.0, 3.6, q0=q0,
                           q_rate0=at_rest_rates(model, 1.8, 0.5, q0), t_eval=ref["t_s"])
    assert res.success
    fe = ref["v_tip_extrap_m"]
    peak = np.max(np.abs(fe))
    # whole history within 1 % of the peak (measured 0.24 %; the finest single mesh, 512
    # elements, is itself 1.2 % off its extrapolation)
    assert np.max(np.abs(res.tip_deflection - fe)) < 0.01 * peak
    for t0, t1 in ((0, 1), (1, 2), (2, 3), (3, 3.6)):
        ours = measure_window(res.t, res.tip_deflection, t0, t1).peak
        theirs = measure_window(ref["t_s"], fe, t0, t1).peak
        assert ours == pytest.approx(theirs, rel=0.02)  # issue target 2 %; measured <= 0.12 %


@pytest.mark.parametrize("variant", ["paper", "consistent"])
def test_rotating_retraction_matches_fe(variant):
    # L = 3 - 0.2 t with the hub at 0.785 rad/s from t = 0, straight beam at rest in the hub frame
    ref, meta = load("sliding_retract")
    assert meta["motion"]["theta_dot_rad_s"] == 0.785
    model = flexarm.Model(**PAPER_BEAM, n_modes=3, variant=variant)
    res = flexarm.simulate(model, ConstantRate(3.0, -0.2), ConstantRate(0.0, 0.785), 5.0, t_eval=ref["t_s"])
    assert res.success
    fe = ref["v_tip_extrap_m"]
    peak = np.max(np.abs(fe))
    assert np.max(np.abs(res.tip_deflection - fe)) < 0.01 * peak  # measured 0.04 %
    for t0, t1 in ((0, 1), (1, 2), (2, 3), (3, 4), (4, 5)):
        ours = measure_window(res.t, res.tip_deflection, t0, t1).peak
        theirs = measure_window(ref["t_s"], fe, t0, t1).peak
        assert ours == pytest.approx(theirs, rel=0.02)


def test_default_zero_modal_rates_match_fe_with_the_implied_velocity_field():
    # flexarm's default qdot0 = 0 (docs/theory.md) means a non-zero material deflection rate
    # while deploying; the FE run sliding_deploy_ic_ak96 starts from that velocity field.
    ref, meta = load("sliding_deploy_ic_ak96")
    model = flexarm.Model(**PAPER_BEAM, n_modes=3, variant="paper")
    res = flexarm.simulate(model, ConstantRate(1.8, 0.5), 0.0, 3.6, tip_deflection=-0.005, t_eval=ref["t_s"])
    fe = ref["v_tip_extrap_m"]
    assert np.max(np.abs(res.tip_deflection - fe)) < 0.01 * np.max(np.abs(fe))


@pytest.mark.slow
@pytest.mark.parametrize("script", ["exudyn_spinup.py", "exudyn_sliding.py"])
def test_exudyn_reference_scripts_run(script):
    """The FE references are reproducible from their scripts (quick variants; -m slow, needs exudyn)."""
    pytest.importorskip("exudyn")
    import subprocess
    import sys

    root = Path(__file__).parents[2]
    subprocess.run([sys.executable, str(root / "tests" / "reference" / script), "--quick"], check=True, cwd=root,
                   timeout=1200)
