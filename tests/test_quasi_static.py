"""Quasi-static high modes (``dynamic_modes``): the automatic choice, the plain-path iteration
against the compiled one, a static limit solved independently (analysis.static_equilibrium),
and the accuracy against fully dynamic references with more modes."""

import numpy as np
import pytest

import flexarm
from flexarm import fast
from flexarm.analysis import static_equilibrium
from flexarm.drives import Constant, ConstantRate, Free, Sinusoid, Smooth
from flexarm.integrate import select_dynamic_modes

PAPER_BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)
needs_numba = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed")


def rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize("k, expected", [(1, 1), (3, 3), (4, 4), (11, 11), (12, 4), (20, 4), (40, 4)])
def test_auto_selection(k, expected):
    # eps_i^2 / eps_1^2 = 1, 6.27, 17.5, 34.4, 56.8, ... (clamped-free roots): four modes lie
    # within 50 omega_1; eps_12^2 / eps_4^2 = 10.8 >= 10 is the first 10x gain in stiffness
    model = flexarm.Model(**PAPER_BEAM, n_modes=k)
    assert select_dynamic_modes(model, "auto") == expected
    assert select_dynamic_modes(model, "all") == k
    assert select_dynamic_modes(model, None) == k
    assert select_dynamic_modes(model, 1) == 1


@pytest.mark.parametrize("bad", [0, 13, -1, 2.5, True, "some", "ALL"])
def test_bad_dynamic_modes_named(bad):
    model = flexarm.Model(**PAPER_BEAM, n_modes=12)
    with pytest.raises(ValueError, match="dynamic_modes"):
        flexarm.simulate(model, 2.0, 0.0, 0.1, dynamic_modes=bad)


def test_result_reports_dynamic_modes():
    model = flexarm.Model(**PAPER_BEAM, n_modes=12)
    r = flexarm.simulate(model, ConstantRate(1.8, 0.5), 0.0, 0.2, tip_deflection=-0.005, rtol=1e-8)
    assert r.dynamic_modes == 4 and r.q.shape == (r.t.size, 12)
    # the quasi-static coordinates are solved, not left at zero
    assert np.all(np.max(np.abs(r.q[:, 4:]), axis=0) > 0)


@pytest.mark.parametrize("backend", ["plain", pytest.param("fast", marks=needs_numba)])
def test_static_limit_matches_static_equilibrium(backend):
    # joints locked, gravity on the deflection, tip mass: starting from the dynamic modes'
    # part of the static solution (an independent k x k solve), the quasi-static modes must
    # come out as the rest of it, and nothing may move.
    model = flexarm.Model(**PAPER_BEAM, tip_mass=0.7, gravity=9.81, n_modes=12)
    L, th = 2.5, 0.3
    q_star = static_equilibrium(model, L, th)
    r = flexarm.simulate(model, L, th, 0.3, q0=q_star, dynamic_modes=3, rtol=1e-10, atol=1e-14,
                         output_step=0.05, backend=backend)
    assert r.status == 0 and r.dynamic_modes == 3
    np.testing.assert_allclose(r.q, np.tile(q_star, (r.t.size, 1)), rtol=0, atol=1e-9 * np.max(np.abs(q_star)))


CASES = {
    # Fig 2 fast deployment from a static tip deflection
    "deploy": dict(model=dict(), length=ConstantRate(1.8, 0.5), angle=Constant(0.0), t_end=1.0,
                   init=dict(tip_deflection=-0.005)),
    # rotating retraction with a tip mass, gravity and damping
    "rotate-retract": dict(model=dict(tip_mass=0.8, gravity=0.5, hub_inertia=0.5, modal_damping=0.01,
                                      stiffness_damping=1e-4),
                           length=Sinusoid(3.0, -0.4, 0.3), angle=Smooth(0.0, 0.3, 2.0), t_end=1.0, init={}),
    # the paper variant, with its tip stiffening
    "paper": dict(model=dict(variant="paper", tip_mass=1.5, gravity=0.5), length=ConstantRate(2.0, 0.3),
                  angle=ConstantRate(0.0, 0.8), t_end=0.8, init=dict(tip_deflection=0.003)),
    # both joints free: constant force and torque
    "free": dict(model=dict(hub_inertia=2.0, tip_mass=0.5), length=Free(2.0, rate=0.1, load=3.0),
                 angle=Free(0.0, load=4.0), t_end=0.8, init=dict(tip_deflection=-0.004)),
}


@needs_numba
@pytest.mark.parametrize("name", sorted(CASES))
def test_fast_matches_plain(name):
    c = CASES[name]
    model = flexarm.Model(**PAPER_BEAM, n_modes=9, **c["model"])
    kw = dict(dynamic_modes=3, rtol=1e-10, atol=1e-13, output_step=0.01, **c["init"])
    a = flexarm.simulate(model, c["length"], c["angle"], c["t_end"], backend="fast", **kw)
    b = flexarm.simulate(model, c["length"], c["angle"], c["t_end"], backend="plain", **kw)
    assert a.status == b.status == 0, (a.message, b.message)
    for name_ in ("tip_deflection", "length", "angle", "force", "torque", "work"):
        x, y = getattr(a, name_), getattr(b, name_)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-7 * max(np.max(np.abs(y)), 1e-12), err_msg=name_)
    # every quasi-static coordinate, against its own amplitude
    for i in range(3, 9):
        assert rel(a.q[:, i], b.q[:, i]) < 1e-5, i


@needs_numba
def test_batch_matches_single():
    model = flexarm.Model(**PAPER_BEAM, n_modes=12, tip_mass=0.5)
    rates = [0.1, 0.3, 0.5]
    batch = flexarm.simulate_batch(model, [ConstantRate(1.8, v) for v in rates], ConstantRate(0.0, 0.5), 1.0,
                                   tip_deflection=-0.005, rtol=1e-10, atol=1e-13)
    for v, rb in zip(rates, batch):
        rs = flexarm.simulate(model, ConstantRate(1.8, v), ConstantRate(0.0, 0.5), 1.0, tip_deflection=-0.005,
                              rtol=1e-10, atol=1e-13)
        assert rb.dynamic_modes == rs.dynamic_modes == 4
        np.testing.assert_allclose(rb.q, rs.q, rtol=0, atol=1e-8 * np.max(np.abs(rs.q)))


@needs_numba
def test_many_modes_within_1e3_of_dynamic_reference():
    # The performance target's accuracy criterion (Fig 2 fast): the tip deflection with k = 40
    # and the automatic choice (4 dynamic modes, 36 quasi-static) within 1e-3 of the amplitude
    # of a converged, fully dynamic reference. k = 20 all-dynamic at rtol 1e-10 serves as that
    # reference: its own distance to k = 40 is ~3e-6 (benchmarks/modal_convergence.py).
    common = dict(tip_deflection=-0.005, output_step=0.01)
    ref = flexarm.simulate(flexarm.Model(**PAPER_BEAM, n_modes=20), ConstantRate(1.8, 0.5), 0.0, 3.6,
                           dynamic_modes="all", rtol=1e-10, atol=1e-13, **common)
    qs = flexarm.simulate(flexarm.Model(**PAPER_BEAM, n_modes=40), ConstantRate(1.8, 0.5), 0.0, 3.6,
                          rtol=1e-8, atol=1e-11, **common)
    assert qs.dynamic_modes == 4 and qs.status == 0
    assert rel(qs.tip_deflection, ref.tip_deflection) < 1e-3


def test_quasi_static_modes_no_inertia_limit_converges():
    # As the high modes stiffen (EI x 4 at fixed mass: frequencies x 2), quasi-static and
    # dynamic treatment of modes 2-3 converge. The cycloidal drive starts with a jump in jerk,
    # which leaves a free vibration of relative size ~ (jerk / omega) / acceleration in the
    # dynamic modes: the relative error of the quasi-static ones falls like 1 / omega.
    errs = []
    for scale in (1.0, 4.0):
        model = flexarm.Model(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65 * scale,
                              n_modes=3)
        kw = dict(rtol=1e-10, atol=1e-13, output_step=0.01, backend="plain")
        drive = Smooth(0.0, 0.5, 2.0)
        a = flexarm.simulate(model, 2.5, drive, 2.0, dynamic_modes=1, **kw)
        b = flexarm.simulate(model, 2.5, drive, 2.0, dynamic_modes="all", **kw)
        errs.append(rel(a.q[:, 1:], b.q[:, 1:]))
    assert errs[0] < 0.1
    assert errs[1] < 0.6 * errs[0]
