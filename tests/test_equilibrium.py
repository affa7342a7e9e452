"""Issue 13, traps 1 and 5 and the crane-boom case: the static-equilibrium start
(``start = "auto" | "rest" | "equilibrium"``), the modal analysis that keeps the k elastic modes
apart from the rigid hub mode, Campbell tracking and ranges, and scenarios/crane_boom.toml.

Each test says which trap it covers; each fails on the behaviour before the fix (no ``start``,
a dropped start under gravity, k + 1 mixed frequencies, a fixed 0-1.5 omega_1 rate axis).
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import flexarm
from flexarm import drives
from flexarm.analysis import campbell, modal_analysis, static_equilibrium
from flexarm.cli import EXIT_INPUT, EXIT_OK, main
from flexarm.integrate import Problem, initial_state
from flexarm.scenario import ScenarioError, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
CRANE = SCENARIOS / "crane_boom.toml"
# the crane boom: 6 m, 50 kg/m, EI = 2e6 N m^2, 200 kg payload
RHO, EI, ME, G, LT = 50.0, 2.0e6, 200.0, 9.81, 6.0


def crane_model(k=4, **kw):
    return flexarm.Model(LT, RHO, EI, **{**dict(hub_inertia=20.0, tip_mass=ME, gravity=G, n_modes=k), **kw})


def modal_accelerations(problem):
    """q_ddot(0) of a Problem's initial state (the dynamic modes)."""
    dy = problem.rhs(problem.t0, problem.y0)
    nr = problem.nr
    return dy[nr + 2:2 * nr]


# ----------------------------------------------------------------------------- trap 1
def test_crane_boom_starts_in_equilibrium_drop_free_and_matches_closed_form():
    """Trap 1 + the crane-boom case: scenarios/crane_boom.toml starts in static equilibrium by
    default, its initial modal accelerations vanish (a drop-free start), and q* agrees with the
    Euler-Bernoulli static tip deflection of a cantilever under its weight plus a tip mass,
    delta = (rho g L^4/8 + m g L^3/3)/EI (Roark's Formulas for Stress and Strain, 8th ed.,
    Table 8.1, cases 1a and 2a), horizontal (theta = 0)."""
    sc = load_scenario(CRANE)
    model = sc.model()
    assert model.variant == "consistent" and model.gravity == G and model.n_modes == 4
    assert sc.data["motion"]["length"]["initial"] == 2.0 and sc.data["motion"]["angle"]["final"] == 1.5708
    res = sc.run(t_end=1.0)
    assert res.success and res.start == "equilibrium"
    L0 = 2.0
    exact = -(RHO * G * L0**4 / 8 + ME * G * L0**3 / 3) / EI          # -3.1065 mm
    assert res.tip_deflection[0] == pytest.approx(exact, rel=1e-2)
    # the modal truncation error of q*, measured: 0.12 % (k = 3), 0.053 % (k = 4), 0.016 % (k = 6)
    errs = {}
    for k in (3, 4, 6):
        m = crane_model(k)
        q = static_equilibrium(m, L0, 0.0)
        errs[k] = abs(flexarm.dynamics.tip_deflection(m, np.r_[L0, 0.0, q]) / exact - 1)
    assert errs[4] < 1e-3 and errs[6] < errs[4] < errs[3] < 2e-3
    # drop-free: |q_ddot(0)| against the rest start's (the beam falling under its weight)
    length, angle = sc.drives()
    eq = Problem(model, length, angle, 8.0)
    rest = Problem(model, length, angle, 8.0, start="rest")
    assert eq.start == "equilibrium" and rest.start == "rest"
    a_eq, a_rest = modal_accelerations(eq), modal_accelerations(rest)
    assert np.max(np.abs(a_rest)) > 1.0
    assert np.max(np.abs(a_eq)) < 1e-9 * np.max(np.abs(a_rest))


def test_crane_boom_rest_start_overstates_torque_and_vibration():
    """Trap 1: the dropped start of the crane boom (start = "rest") overstates the peak drive
    torque (~38 %) and the residual vibration after the move (~22x) against the equilibrium
    start, which is the default."""
    sc = load_scenario(CRANE)
    eq, rest = sc.run(), sc.run(start="rest")
    assert eq.success and rest.success and (eq.start, rest.start) == ("equilibrium", "rest")
    ratio = np.max(np.abs(rest.torque)) / np.max(np.abs(eq.torque))
    assert 1.3 < ratio < 1.45
    after = eq.t >= 8.0
    assert np.ptp(rest.tip_deflection[after]) > 10 * np.ptp(eq.tip_deflection[after])


@pytest.mark.parametrize("kw,expected", [
    (dict(), "equilibrium"),                                        # consistent, g != 0
    (dict(gravity=0.0), "rest"),
    (dict(gravity_transverse=False), "rest"),                       # gravity does not load the modes
    (dict(variant="paper", tip_stiffening="paper"), "rest"),        # the paper's rigid-body gravity
])
def test_auto_start_rule(kw, expected):
    """Trap 1: start = "auto" is the equilibrium exactly when gravity acts on the deflection
    (consistent variant, g != 0, gravity_transverse on); elsewhere q* = 0, so rest."""
    model = crane_model(3, **kw)
    p = Problem(model, 2.0, 0.0, 1.0)
    assert p.start == expected
    q = p.y0[2:2 + 3]
    assert np.any(q != 0) == (expected == "equilibrium")
    # where auto means rest, the explicit equilibrium is the same state (q* = 0 exactly)
    np.testing.assert_array_equal(Problem(model, 2.0, ConstantRateOrZero(), 1.0, start="equilibrium").y0,
                                  Problem(model, 2.0, ConstantRateOrZero(), 1.0, start="auto").y0)


def ConstantRateOrZero():
    return drives.ConstantRate(0.0, 0.5)


def test_centrifugal_load_alone_gives_no_static_deflection():
    """Trap 1: a hub turning steadily in a horizontal plane loads no mode of the undeflected
    beam (V_r is quadratic in q), so the equilibrium is q = 0 at any rate; with gravity the
    rate stiffens the sag (centrifugal stiffening)."""
    m0 = crane_model(4, gravity=0.0)
    np.testing.assert_array_equal(static_equilibrium(m0, 4.0, 0.0, 3.0), np.zeros(4))
    m = crane_model(4)
    slow, fast = static_equilibrium(m, 4.0, 0.0, 0.0), static_equilibrium(m, 4.0, 0.0, 3.0)
    assert abs(flexarm.dynamics.tip_deflection(m, np.r_[4.0, 0.0, fast])) < \
        abs(flexarm.dynamics.tip_deflection(m, np.r_[4.0, 0.0, slow]))


def test_equilibrium_solves_the_modal_rows_and_holds_still():
    """Trap 1: q* is a root of the kernel's modal rows at theta = 0.8 (gravity's transverse and
    axial loads both act), and a run with locked joints started there does not move."""
    m = flexarm.Model(3.657, 4.015, 756.65, tip_mass=1.0, gravity=G, n_modes=4)
    L, th = 2.0, 0.8
    q = static_equilibrium(m, L, th)
    s = np.r_[L, th, q]
    b = flexarm.dynamics.bias_forces(m, s, np.zeros(6))[2:]
    f0 = flexarm.dynamics.bias_forces(m, np.r_[L, th, 0, 0, 0, 0], np.zeros(6))[2:]
    assert np.max(np.abs(b)) < 1e-12 * np.max(np.abs(f0))
    res = flexarm.simulate(m, L, th, 0.5, output_step=0.05)
    assert res.start == "equilibrium"
    np.testing.assert_allclose(res.q, np.tile(q, (res.t.size, 1)), rtol=0, atol=1e-9 * np.max(np.abs(q)))


def test_start_option_errors_and_overrides():
    """Trap 1: q0 / tip_deflection override start (recorded as such); start = "equilibrium"
    with them, or an unknown start, is a ValueError naming start."""
    m = crane_model(3)
    assert flexarm.simulate(m, 2.0, 0.0, 0.01, q0=[0, 0, 0]).start == "q0"
    assert flexarm.simulate(m, 2.0, 0.0, 0.01, tip_deflection=-0.001).start == "tip_deflection"
    assert flexarm.simulate(m, 2.0, 0.0, 0.01, tip_deflection=-0.001, start="rest").start == "tip_deflection"
    with pytest.raises(ValueError, match="start='equilibrium' excludes an explicit q0"):
        flexarm.simulate(m, 2.0, 0.0, 0.01, q0=[0, 0, 0], start="equilibrium")
    with pytest.raises(ValueError, match="start must be one of"):
        flexarm.simulate(m, 2.0, 0.0, 0.01, start="static")
    y = initial_state(m, 2.0, 0.0, start="equilibrium")
    np.testing.assert_allclose(y[2:5], static_equilibrium(m, 2.0, 0.0), rtol=1e-14)


def test_simulate_batch_takes_start_per_case():
    """Trap 1: simulate_batch starts like simulate (default auto = equilibrium here) and takes
    start per case."""
    m = crane_model(3)
    L, th = drives.Smooth(2.0, 3.0, 1.0), drives.Smooth(0.0, 0.5, 1.0)
    a, b = flexarm.simulate_batch(m, [L, L], [th, th], 0.5, start=["auto", "rest"], output_step=0.05)
    assert (a.start, b.start) == ("equilibrium", "rest")
    ref = flexarm.simulate(m, L, th, 0.5, output_step=0.05)
    np.testing.assert_allclose(a.s[0], ref.s[0], rtol=1e-14)
    assert np.all(b.s[0, 2:] == 0)


def test_scenario_initial_start_key():
    """Trap 1: [initial] start is a validated scenario key (default auto), passed to simulate,
    and "equilibrium" together with tip_deflection or q is an error naming initial.start."""
    raw = load_scenario(CRANE).data
    sc = load_scenario({**raw, "initial": {"start": "rest"}})
    assert sc.simulate_kwargs()["start"] == "rest" and sc.run(t_end=0.05).start == "rest"
    with pytest.raises(ScenarioError, match=r"^initial\.start"):
        load_scenario({**raw, "initial": {"start": "static"}})
    with pytest.raises(ScenarioError, match=r"^initial\.start.*initial\.tip_deflection"):
        load_scenario({**raw, "initial": {"start": "equilibrium", "tip_deflection": -0.01}})
    again = load_scenario({**raw, "initial": {}})
    assert "start" not in again.simulate_kwargs() and again.run(t_end=0.05).start == "equilibrium"
    from flexarm.scenario.schema import TABLES

    assert "auto" in TABLES["initial"]["start"].doc and TABLES["initial"]["start"].choices == (
        "auto", "rest", "equilibrium")


def test_vertical_gravity_example_text_and_settings_agree():
    """Trap 1: scenarios/vertical_gravity.toml says gravity acts on the rigid-body motion only
    (the paper's model); it used to run the consistent model, whose tip swung to -698 mm."""
    sc = load_scenario(SCENARIOS / "vertical_gravity.toml")
    assert sc.model().variant == "paper" and "paper" in (SCENARIOS / "vertical_gravity.toml").read_text()
    res = sc.run()
    assert res.success and res.start == "rest"
    assert np.max(np.abs(res.tip_deflection)) < 0.04


# ----------------------------------------------------------------------------- trap 5
def test_free_hub_modal_analysis_keeps_k_elastic_modes_and_the_rigid_mode_apart():
    """Trap 5: with gravity and a free hub, modal_analysis returns the k elastic modes (mode 1
    is not the 0.06 rad/s quasi-rigid pendulum) and the rigid hub mode separately."""
    m = crane_model(4)
    ma = modal_analysis(m, 2.0, 0.0, 0.0, hub="free")
    assert ma.frequencies.size == 4 and ma.rigid_frequencies.size == 1
    assert ma.rigid_frequencies[0] == pytest.approx(0.0599, rel=1e-2)
    assert ma.rigid_theta_share[0] > 0.99 and np.all(np.abs(ma.theta_share) < 1e-2)
    # elastic modes: gravity barely changes them (without gravity the rigid mode is the free
    # rotation, lambda = 0)
    m0 = modal_analysis(crane_model(4, gravity=0.0), 2.0, 0.0, 0.0, hub="free")
    assert m0.rigid_frequencies[0] == 0.0
    np.testing.assert_allclose(ma.frequencies, m0.frequencies, rtol=1e-4)
    assert ma.frequencies[0] > 50.0
    locked = modal_analysis(m, 2.0, 0.0, 0.0)
    assert locked.frequencies.size == 4 and locked.rigid_frequencies.size == 0
    # a divergent hub (the 5.7 m tail behind the hub outweighs the 0.3 m free part, hanging):
    # unstable, but the elastic modes keep their numbers
    d = modal_analysis(m, 0.3, 0.0, -1.2, hub="free")
    assert d.unstable and not np.any(d.mode_unstable) and d.rigid_eigenvalues[0].real > 0
    assert d.frequencies.size == 4


def test_campbell_keeps_all_elastic_modes_with_a_free_hub():
    """Trap 5: campbell() with gravity and a free hub: k columns of elastic modes at every
    point, none of them the pendulum mode, none dropped; the rigid mode comes apart."""
    m = crane_model(4)
    fL, fW, rL, rW = campbell(m, np.linspace(0.5, 5.9, 6), np.linspace(0, 1, 4), 2.0, 0.0, hub="free",
                              rigid=True)
    assert fL.shape == (6, 4) and fW.shape == (4, 4)
    assert np.all(np.isfinite(fL)) and np.all(fL > 10.0) and np.all(fW > 10.0)
    assert np.all(rW < 1.0) and rW[0] == pytest.approx(0.0599, rel=1e-2)
    assert rL.shape == (6,) and np.nanmax(rL) < 1.0


def test_campbell_tracks_modes_by_shape_continuity():
    """Trap 5: a mode keeps its column where two frequencies cross (matched by MAC between
    neighbouring points), where sorting would swap them."""
    from flexarm.analysis import _track

    e = np.eye(4, dtype=complex)

    def point(f, order):
        return SimpleNamespace(model=SimpleNamespace(n_modes=2), vectors=e[:, order],
                               frequencies=np.array(f), mode_unstable=np.zeros(2, bool))

    # mode "a" (shape e2) rises 1 -> 3 and crosses mode "b" (shape e3) falling 2 -> 1.5
    pts = [point([1.0, 2.0], [2, 3]), point([1.5, 1.8], [2, 3]), point([1.6, 2.4], [3, 2]),
           point([1.5, 3.0], [3, 2])]
    f = _track(pts)
    np.testing.assert_allclose(f[:, 0], [1.0, 1.5, 2.4, 3.0])
    np.testing.assert_allclose(f[:, 1], [2.0, 1.8, 1.6, 1.5])


def test_campbell_rate_axis_follows_the_scenario_and_cli_options(tmp_path, capsys):
    """Trap 5: the default hub-rate axis covers the crane's slew (0 .. twice its peak rate
    0.39 rad/s, not 0 .. 1.5 omega_1 = 87 rad/s); --rate-max/--length-min/--hz/--points set
    it; --points 0 is a clean usage error (exit 2)."""
    out = tmp_path / "o"
    assert main(["campbell", str(CRANE), "--out", str(out), "--points", "4", "--hub", "free", "-q"]) == EXIT_OK
    rows = (out / "crane_boom_campbell.csv").read_text().splitlines()
    assert rows[0] == "sweep,length,angle_rate,omega1,omega2,omega3,omega4,omega_rigid"
    rates = [float(r.split(",")[2]) for r in rows[1:] if r.startswith("angle_rate")]
    peak = 2 * 1.5708 / 8.0                                        # cycloidal move: twice the mean rate
    assert rates[0] == 0.0 and rates[-1] == pytest.approx(2 * peak, rel=1e-4)
    assert main(["campbell", str(CRANE), "--out", str(out), "--points", "3", "--rate-max", "2", "--length-min",
                 "1", "--length-max", "5", "--hz", "-q"]) == EXIT_OK
    rows = (out / "crane_boom_campbell.csv").read_text().splitlines()
    assert rows[0] == "sweep,length,angle_rate,f1_hz,f2_hz,f3_hz,f4_hz"
    cells = [r.split(",") for r in rows[1:]]
    assert [float(c[1]) for c in cells[:3]] == [1.0, 3.0, 5.0] and float(cells[-1][2]) == 2.0
    w1 = modal_analysis(crane_model(4), 1.0, 0.0).frequencies[0]
    assert float(cells[0][3]) == pytest.approx(w1 / (2 * math.pi), rel=1e-9)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["campbell", str(CRANE), "--out", str(out), "--points", "0"])
    assert exc.value.code == EXIT_INPUT and "--points" in capsys.readouterr().err
    assert main(["campbell", str(CRANE), "--out", str(out), "--points", "3", "--rate-min", "1", "--rate-max",
                 "0.5"]) == EXIT_INPUT
