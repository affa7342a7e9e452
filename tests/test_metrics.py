"""The study metrics (flexarm.metrics) against closed forms.

At frozen joints (L and theta constant, g = 0, no tip mass) the modal equations of the
mass-normalized cantilever modes decouple: q_i'' + 2 zeta w_i q_i' + w_i^2 q_i = 0 with
w_i = eps_i^2 sqrt(EI/(rho L^4)) (eq 43). The normalized clamped-free shapes have
|phi_i(1)| = 2 and phi_i''(0) = 2 eps_i^2 (from phi = cosh - cos - sigma (sinh - sin)), so a
mode released from q0 gives a tip amplitude 2 |q0|/sqrt(rho L) and a root moment amplitude
2 eps^2 EI |q0|/(sqrt(rho L) L^2) -- numbers from the beam's closed form, not from this code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import flexarm
from flexarm import metrics
from flexarm.drives import Constant, Sinusoid, Smooth

BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)
EPS1, EPS2 = 1.8751040687119611, 4.694091132974175
L0 = 2.0


def omega(eps, L=L0):
    return eps**2 * math.sqrt(BEAM["flexural_rigidity"] / (BEAM["mass_per_length"] * L**4))


def free_run(q0, periods=5.0, zeta=0.0, n_modes=1, per_period=400):
    model = flexarm.Model(**BEAM, n_modes=n_modes, modal_damping=zeta)
    T = 2 * math.pi / omega(EPS1)
    res = flexarm.simulate(model, Constant(L0), Constant(0.0), periods * T, q0=q0, output_step=T / per_period,
                           rtol=1e-10, atol=1e-13)
    assert res.status == 0
    return res


def test_undamped_single_mode_amplitudes_rms_and_root_moment():
    q0 = 2e-3
    res = free_run([q0])
    U0 = 2 * q0 / math.sqrt(BEAM["mass_per_length"] * L0)
    m = metrics.evaluate([res], ["residual_vibration", "residual_amplitude", "rms_tip_deflection",
                                 "max_abs_tip_deflection", "max_abs_root_moment", "energy_dissipated"],
                         window_start=0.0)
    assert m["residual_vibration"][0] == pytest.approx(U0, rel=1e-6)
    assert m["residual_amplitude"][0] == pytest.approx(U0, rel=1e-9)  # read from the first state
    assert m["max_abs_tip_deflection"][0] == pytest.approx(U0, rel=1e-6)
    assert m["rms_tip_deflection"][0] == pytest.approx(U0 / math.sqrt(2), rel=1e-4)  # whole periods
    M0 = 2 * EPS1**2 * BEAM["flexural_rigidity"] * q0 / (math.sqrt(BEAM["mass_per_length"] * L0) * L0**2)
    assert m["max_abs_root_moment"][0] == pytest.approx(M0, rel=1e-6)
    assert m["energy_dissipated"][0] == 0.0


def test_energy_amplitude_is_the_same_later_in_the_run_and_from_a_rate():
    """The modal energy is conserved: started from a rate, read at a later window start."""
    v0 = 0.05
    model = flexarm.Model(**BEAM, n_modes=3)
    w2 = omega(EPS2)
    res = flexarm.simulate(model, Constant(L0), Constant(0.0), 2.0, q0=[0, 0, 0], q_rate0=[0, v0, 0],
                           output_step=1e-3, rtol=1e-10, atol=1e-13)
    U = 2 * (v0 / w2) / math.sqrt(BEAM["mass_per_length"] * L0)
    for t_w in (0.0, 0.7371):
        m = metrics.evaluate([res], ["residual_amplitude", "residual_vibration"], window_start=t_w)
        assert m["residual_amplitude"][0] == pytest.approx(U, rel=1e-7)
        assert m["residual_vibration"][0] == pytest.approx(U, rel=2e-3)  # sampled peaks (w2 T/2pi ~ 1e-3 s grid)


def test_two_modes_energy_amplitude_is_the_bound_of_the_half_peak_to_peak():
    a, b = 1e-3, -4e-4
    res = free_run([a, b, 0.0], periods=20, n_modes=3)
    m = metrics.evaluate([res], ["residual_amplitude", "residual_vibration"], window_start=0.0)
    bound = 2 * (abs(a) + abs(b)) / math.sqrt(BEAM["mass_per_length"] * L0)
    assert m["residual_amplitude"][0] == pytest.approx(bound, rel=1e-8)
    assert 2 * abs(a) / math.sqrt(BEAM["mass_per_length"] * L0) < m["residual_vibration"][0] <= bound * (1 + 1e-9)


def test_settling_time_and_dissipation_of_a_damped_mode():
    zeta, q0 = 0.02, 2e-3
    res = free_run([q0], periods=40, zeta=zeta, per_period=200)
    w = omega(EPS1)
    wd = w * math.sqrt(1 - zeta**2)
    U0 = 2 * q0 / math.sqrt(BEAM["mass_per_length"] * L0)
    band = 0.05 * U0
    m = metrics.evaluate([res], ["settling_time", "energy_dissipated"], window_start=0.0, settling_band=band)
    # |u| <= U0 e^{-zeta w t}/sqrt(1 - zeta^2): the last exit from the band lies within half a damped
    # period before the envelope crosses it
    t_env = math.log(U0 / (band * math.sqrt(1 - zeta**2))) / (zeta * w)
    dt = res.t[1] - res.t[0]
    assert t_env - math.pi / wd - dt <= m["settling_time"][0] <= t_env + dt
    # dissipated = initial energy - final energy of the closed-form decay
    t = res.t[-1]
    phi = math.atan2(zeta * w, wd)
    q = q0 * math.exp(-zeta * w * t) * math.cos(wd * t - phi) / math.cos(phi)
    qd = -q0 * w * math.exp(-zeta * w * t) * math.sin(wd * t) / math.sqrt(1 - zeta**2)
    E0, E1 = 0.5 * w**2 * q0**2, 0.5 * qd**2 + 0.5 * w**2 * q**2
    assert m["energy_dissipated"][0] == pytest.approx(E0 - E1, rel=1e-6)


def test_settling_nan_when_not_settled_and_zero_when_inside():
    res = free_run([2e-3], periods=3)  # undamped: never settles
    assert math.isnan(metrics.evaluate([res], ["settling_time"], window_start=0.0)["settling_time"][0])
    huge = metrics.evaluate([res], ["settling_time"], window_start=0.0, settling_band=1.0)
    assert huge["settling_time"][0] == 0.0


def test_gravity_equilibrium_start_has_no_residual_vibration():
    model = flexarm.Model(**BEAM, gravity=9.81)
    res = flexarm.simulate(model, Constant(L0), Constant(0.0), 1.0, output_step=1e-3, start="equilibrium",
                           rtol=1e-10, atol=1e-13)
    sag = abs(res.tip_deflection[0])
    assert sag > 1e-3
    m = metrics.evaluate([res], ["residual_amplitude", "residual_vibration"], window_start=0.5)
    assert m["residual_amplitude"][0] < 1e-8 * sag
    assert m["residual_vibration"][0] < 1e-6 * sag


def test_window_from_the_motion_end():
    model = flexarm.Model(**BEAM)
    move = Smooth(0.0, 0.5, 1.5, start=0.25)
    assert metrics.motion_end(move) == 1.75
    assert metrics.case_motion_end(Constant(L0), move) == 1.75
    assert metrics.case_motion_end(Constant(L0), Sinusoid(0.0, 0.1, 1.0)) is None
    res = flexarm.simulate(model, Constant(L0), move, 4.0, output_step=2e-3)
    m = metrics.evaluate([res], drives=[(Constant(L0), move)])
    assert set(metrics.WINDOW_METRICS) <= set(m)
    u = res.tip_deflection[res.t >= 1.75 - 1e-12]
    assert m["residual_vibration"][0] == pytest.approx(0.5 * (u.max() - u.min()), rel=1e-12)
    # the motion excites the beam: the window's vibration is a real fraction of the peak
    assert 0 < m["residual_vibration"][0] < m["max_abs_tip_deflection"][0]
    # no motion end: the default set leaves the window metrics out, asking for them names the case
    res2 = flexarm.simulate(model, Constant(L0), Sinusoid(0.0, 0.1, 1.0), 0.5)
    assert "residual_vibration" not in metrics.evaluate([res, res2], drives=[(Constant(L0), move),
                                                                             (Constant(L0), Sinusoid(0.0, 0.1, 1.0))])
    with pytest.raises(ValueError, match=r"case 1 .*motion.angle \(Sinusoid\) never stops"):
        metrics.evaluate([res, res2], ["residual_vibration"], drives=[(Constant(L0), move),
                                                                       (Constant(L0), Sinusoid(0.0, 0.1, 1.0))])


def test_custom_metrics_and_bad_names():
    res = free_run([1e-3], periods=1)

    def final_q1(result):
        """q1 at the end [m kg^1/2]"""
        return result.q[-1, 0]

    final_q1.unit = "m kg^1/2"
    m = metrics.evaluate([res], ["final_time", final_q1])
    assert m["final_q1"][0] == res.q[-1, 0]
    assert metrics.resolve([final_q1])[0].unit == "m kg^1/2"
    with pytest.raises(ValueError, match="unknown metric .max_tip_deflection.*did you mean"):
        metrics.evaluate([res], ["max_tip_deflection"])
    with pytest.raises(ValueError, match="needs a name"):
        metrics.resolve([lambda r: 1.0])
    with pytest.raises(ValueError, match="'bad' failed on case 0"):
        metrics.evaluate([res], [metrics.Metric("bad", "", "", lambda r, o: "x")])
    with pytest.raises(ValueError, match="given twice"):
        metrics.resolve(["final_time", "final_time"])


def test_registry_is_documented():
    for name, m in metrics.METRICS.items():
        assert m.name == name and m.description and isinstance(m.unit, str)
        assert f"``{name}``" in metrics.__doc__


def test_docs_studies_lists_the_registry():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "studies.md").read_text()
    assert metrics.metric_table_markdown() in text
    assert "metrics.evaluate(results, names=None, *, window_start=None, drives=None, settling_band=None)" in text


def test_motion_end_of_a_table_profile():
    from flexarm.drives import Table

    table = Table([0.0, 0.5, 1.25], [0.0, 0.2, 0.3])
    assert metrics.motion_end(table) == 1.25
    # after the last breakpoint the profile holds: no motion
    assert table.evaluate(2.0) == (0.3, 0.0, 0.0)


def test_energy_amplitude_with_a_tip_mass_coupling_the_modes():
    """With a tip mass the assumed modes couple (M = I + beta p p^T, eq 40): released in a frozen
    eigenvector the beam vibrates in that one mode, a sinusoid whose half peak-to-peak (from the
    time integration) is the energy amplitude read from the first state."""
    import scipy.linalg

    model = flexarm.Model(**BEAM, n_modes=3, tip_mass=0.6)
    from flexarm.analysis import linearized_modal_matrices

    M, _, K = linearized_modal_matrices(model, L0)
    assert abs(M[0, 1]) > 0.1  # coupled
    w2, V = scipy.linalg.eigh(K, M)
    for j in (0, 1):
        q0 = 1e-3 * V[:, j] / np.linalg.norm(V[:, j])
        T = 2 * math.pi / math.sqrt(w2[j])
        res = flexarm.simulate(model, Constant(L0), Constant(0.0), 4 * T, q0=q0, output_step=T / 2000,
                               rtol=1e-11, atol=1e-14)
        m = metrics.evaluate([res], ["residual_amplitude", "residual_vibration"], window_start=0.0)
        assert m["residual_vibration"][0] == pytest.approx(m["residual_amplitude"][0], rel=1e-5)
