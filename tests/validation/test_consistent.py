"""The consistent second-order model against closed-form limits and published values
(validation-cases V5, V6), and each switchable effect doing what it should."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import flexarm
from flexarm.analysis import frozen_frequencies, modal_analysis, static_equilibrium
from flexarm.drives import Constant
from flexarm.integrate import Problem, initial_state

RHO, EI, LT = 4.015, 756.65, 3.657


def tip_of(model, L, q):
    return q @ model.integrals.tip / math.sqrt(model.mass_per_length * L)


@pytest.mark.parametrize("me", [0.0, 2.0])
def test_self_weight_sag(me):
    # V6: horizontal cantilever (theta = 0) in a vertical plane: tip sag
    # rho g L^4/(8 EI) + m_e g L^3/(3 EI) (Euler-Bernoulli closed form).
    # For the paper's beam at L = 1.8 m the self-weight part is 68.3 mm.
    g, L = 9.81, 1.8
    model = flexarm.Model(LT, RHO, EI, tip_mass=me, gravity=g, n_modes=12)
    exact = -(RHO * g * L**4 / (8 * EI) + me * g * L**3 / (3 * EI))
    tip = tip_of(model, L, static_equilibrium(model, L))
    # the point load converges as k^-3 (measured: 1.0e-5 at k = 12, 2.7e-7 at k = 40)
    assert tip == pytest.approx(exact, rel=2e-6 if me == 0 else 2e-5)
    if me == 0.0:
        assert exact == pytest.approx(-0.06831, abs=1e-5)
    # the paper's model has no sag (assumption 4)
    paper = model.replace(variant="paper")
    assert np.max(np.abs(static_equilibrium(paper, L))) < 1e-15


def test_sag_reached_dynamically_with_damping():
    # released straight from rest with 5 % modal damping, the beam settles on the sag
    g, L = 9.81, 1.8
    model = flexarm.Model(LT, RHO, EI, gravity=g, n_modes=4, modal_damping=0.05)
    res = flexarm.simulate(model, L, 0.0, 12.0, output_step=0.01, start="rest")
    assert res.success
    exact = -RHO * g * L**4 / (8 * EI)
    assert res.tip_deflection[-1] == pytest.approx(exact, rel=2e-3)  # 4 modes: 0.1 %; residual decay e^-ζωt
    # energy balance with dissipation: h(t) - h(0) = W - D
    assert res.dissipated[-1] > 0
    np.testing.assert_allclose(res.energy_balance_error, 0, atol=1e-7 * res.dissipated[-1])


def test_greenhill_self_weight_buckling():
    # V6: an upright cantilever buckles under its own weight at rho g L^3/EI = 7.837
    # (Greenhill 1881; Timoshenko & Gere, Theory of Elastic Stability, 2nd ed. 1961, sec. 2.10).
    L = 2.0

    def w1(load):
        g = load * EI / (RHO * L**3)
        model = flexarm.Model(LT, RHO, EI, gravity=g, n_modes=8)
        M, G, K = __import__("flexarm").analysis.linearized_modal_matrices(model, L, 0.0, math.pi / 2)
        return np.linalg.eigvals(np.linalg.solve(M, K)).real.min()  # omega_1^2, signed

    crit = brentq(w1, 5.0, 10.0, xtol=1e-8)
    assert crit == pytest.approx(7.837, abs=1.5e-3)  # published to 4 significant figures
    # the first frequency goes to zero there, and hanging (theta = -pi/2) stiffens
    g = 0.99 * crit * EI / (RHO * L**3)
    model = flexarm.Model(LT, RHO, EI, gravity=g, n_modes=8)
    w_up = frozen_frequencies(model, L, 0.0, math.pi / 2)[0]
    w_free = frozen_frequencies(model.replace(gravity=0.0), L)[0]
    w_hang = frozen_frequencies(model, L, 0.0, -math.pi / 2)[0]
    assert w_up < 0.15 * w_free < w_free < w_hang
    assert frozen_frequencies(model.replace(gravity_axial=False), L, 0.0, math.pi / 2)[0] == pytest.approx(w_free)


def test_axial_inertia_equals_gravity_along_the_beam():
    # Equivalence principle: accelerating the clamp outward at a (L_ddot = a, L_dot = 0) loads
    # the beam axially like gravity a pointing to the hub (an upright beam, theta = pi/2). The
    # axial-inertia effect (on minus off, under L_ddot = a) must equal the gravity-axial effect
    # (on minus off, under g = a); the shape-stretch coupling N q / L of the paper's model
    # is common to both and cancels in the differences.
    a, L = 6.0, 2.2
    k = 5
    q = 1e-3 * np.array([1.0, -0.3, 0.1, 0.05, -0.02])

    def qddot(g, accel, **switches):
        model = flexarm.Model(LT, RHO, EI, tip_mass=0.7, gravity=g, n_modes=k, gravity_transverse=False,
                              **switches)
        drive_L = flexarm.drives.UserProfile(lambda t, A=accel: (L + 0.5 * A * t * t, A * t, A))
        sysm = Problem(model, drive_L, Constant(math.pi / 2))
        y = initial_state(model, drive_L, Constant(math.pi / 2), q0=q)
        n = k + 2
        return sysm.rhs(0.0, y)[n + 2:2 * n]  # the modal accelerations

    d_axial = qddot(0.0, a) - qddot(0.0, a, axial_inertia=False)
    d_gravity = qddot(a, 0.0) - qddot(a, 0.0, gravity_axial=False)
    assert np.max(np.abs(d_axial)) > 1e-3 * np.max(np.abs(qddot(0.0, a)))  # a real effect
    np.testing.assert_allclose(d_axial, d_gravity, rtol=1e-9, atol=1e-12 * np.abs(d_gravity).max())
    # with all consistent-only effects off, the consistent model is the paper's (with the
    # consistent tip term)
    off = dict(axial_inertia=False, gravity_axial=False, gravity_transverse=False)
    model = flexarm.Model(LT, RHO, EI, tip_mass=0.7, gravity=9.81, n_modes=k, **off)
    paper_like = flexarm.Model(LT, RHO, EI, tip_mass=0.7, gravity=9.81, n_modes=k, variant="paper",
                               tip_stiffening="consistent")
    s = np.r_[L, 0.3, q]
    sd = np.r_[0.4, 0.2, 0.01 * np.ones(k)]
    np.testing.assert_allclose(flexarm.dynamics.equations(model, s, sd)[1],
                               flexarm.dynamics.equations(paper_like, s, sd)[1], rtol=1e-12, atol=1e-14)


def test_rotating_effects_switch():
    # In-plane rotating cantilever (V3): with centrifugal stiffening off the in-plane frequency
    # is sqrt(omega^2 - Omega^2) exactly (mass-normalized modes, M_qq = I); with softening off
    # it is the flapwise value; both on: between.
    L, lam = 2.0, 3.0
    unit = math.sqrt(EI / (RHO * L**4))
    W = lam * unit
    base = flexarm.Model(LT, RHO, EI, n_modes=10)
    w0 = frozen_frequencies(base, L)[0]
    both = frozen_frequencies(base, L, W)[0]
    no_stiff = frozen_frequencies(base.replace(centrifugal_stiffening=False), L, W)[0]
    no_soft = frozen_frequencies(base.replace(centripetal_softening=False), L, W)[0]
    assert no_stiff == pytest.approx(math.sqrt(w0**2 - W**2), rel=1e-8)
    assert both == pytest.approx(math.sqrt(no_soft**2 - W**2), rel=1e-6)
    assert no_stiff < both < no_soft


@pytest.mark.parametrize("backend", ["plain", "fast"])
def test_modal_damping_decay_rate(backend):
    # a single mode with ratio zeta decays as exp(-zeta omega t): logarithmic decrement
    # delta = 2 pi zeta / sqrt(1 - zeta^2) per damped period; the underdamped oscillator's free
    # response from rest, q(t) = q0 e^(-zeta w t)(cos w_d t + zeta/sqrt(1-zeta^2) sin w_d t),
    # w_d = w sqrt(1 - zeta^2) (e.g. Meirovitch, Elements of Vibration Analysis, 1986, sec. 1.7),
    # with w_1 = eps_1^2 sqrt(EI/(rho L^4)), eps_1 = 1.8751040687 (Blevins 1979, table 8-1).
    # Both backends: the plain path's damping has its own implementation.
    L, zeta = 2.0, 0.02
    model = flexarm.Model(LT, RHO, EI, n_modes=3, modal_damping=[zeta, 0.0, 0.0])
    w1 = 1.8751040687**2 * math.sqrt(EI / (RHO * L**4))
    t = np.linspace(0, 3.0, 3001)
    res = flexarm.simulate(model, L, 0.0, 3.0, q0=[1e-3, 0, 0], t_eval=t, backend=backend)
    assert res.status == 0 and res.backend == backend
    wd = w1 * math.sqrt(1 - zeta**2)
    expected = 1e-3 * np.exp(-zeta * w1 * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    np.testing.assert_allclose(res.q[:, 0], expected, atol=1e-9)
    # the logarithmic decrement between successive maxima (every damped period T_d = 2 pi / w_d)
    i = np.rint(np.arange(1, 5) * (2 * math.pi / wd) / (t[1] - t[0])).astype(int)
    peaks = np.array([res.q[j - 3:j + 4, 0].max() for j in i])
    delta = np.log(peaks[:-1] / peaks[1:])
    np.testing.assert_allclose(delta, 2 * math.pi * zeta / math.sqrt(1 - zeta**2), rtol=2e-3)
    # the dissipated energy equals the loss of the Jacobi integral (no joint work: joints locked)
    h = res.jacobi_integral
    np.testing.assert_allclose(h[0] - h, res.dissipated, rtol=0, atol=1e-7 * h[0])
    assert res.dissipated[-1] > 0.5 * h[0]  # e^(-2 zeta w_1 t_end) = 0.23 of it is left
    # stiffness-proportional: c_1 = beta_K omega_1^2
    model = flexarm.Model(LT, RHO, EI, n_modes=3, stiffness_damping=1e-3)
    ma = modal_analysis(model, L)
    assert ma.damping_ratios[0] == pytest.approx(0.5e-3 * w1, rel=1e-3)


def test_free_hub_frequency_approaches_locked():
    # full coupled modal analysis: a free hub with Jh -> infinity gives the locked frequencies;
    # a light free hub raises the first frequency (the beam vibrates against the hub)
    L, W = 2.0, 1.0
    model = flexarm.Model(LT, RHO, EI, n_modes=6)
    locked = modal_analysis(model, L, W).frequencies
    heavy = modal_analysis(model.replace(hub_inertia=1e8), L, W, hub="free").frequencies
    light = modal_analysis(model.replace(hub_inertia=0.1), L, W, hub="free").frequencies
    np.testing.assert_allclose(heavy[:3], locked[:3], rtol=1e-5)
    assert light[0] > 1.3 * locked[0]
    # pinned-free-with-hub limit at Omega = 0 and Jh = 0: the beam's first flexible frequency
    # becomes the pinned-free one, beta = 3.9266 (Blevins 1979, table 8-1)
    pinned = modal_analysis(model.replace(hub_inertia=0.0, total_length=L * (1 + 1e-9)), L, 0.0, hub="free")
    assert pinned.frequencies[0] == pytest.approx(3.9266**2 * math.sqrt(EI / (RHO * L**4)), rel=2e-3)
