"""Natural frequencies against published and independent references (validation-cases V2, V3)."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import flexarm
from flexarm.analysis import frozen_frequencies

from .ritz import rotating_cantilever_frequencies

L = 2.0
RHO, EI = 4.015, 756.65


def unit(L=L):
    return math.sqrt(EI / (RHO * L**4))


def test_fixed_joints_give_cantilever_frequencies():
    # V2: omega_i = eps_i^2 sqrt(EI/(rho L^4)); eps from 1 + cos e cosh e = 0
    # (1.875104, 4.694091, 7.854757: validation-cases V2; Blevins 1979 table 8-1)
    model = flexarm.Model(3.657, RHO, EI, n_modes=5)
    w = frozen_frequencies(model, L)
    np.testing.assert_allclose(w[:3] / unit(), np.array([1.875104, 4.694091, 7.854757]) ** 2, rtol=2e-6)


def _tip_mass_root(mu):
    """First root of 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0
    (Laura, Pombo & Susemihl, JSV 37(2), 1974), bracketed below the bare cantilever root."""
    f = lambda b: 1 + math.cos(b) * math.cosh(b) + mu * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b))  # noqa: E731
    return brentq(f, 0.3, 1.8751, xtol=1e-14)


@pytest.mark.parametrize("mu", [0.2, 1.0, 5.0])
def test_tip_mass_converges_from_above(mu):
    exact = _tip_mass_root(mu) ** 2 * unit()
    errs = []
    for k in (1, 3, 6, 12):
        model = flexarm.Model(3.657, RHO, EI, tip_mass=mu * RHO * L, n_modes=k)
        errs.append(frozen_frequencies(model, L)[0] / exact - 1)
    errs = np.array(errs)
    # Rayleigh-Ritz: upper bounds that decrease monotonically to the exact root
    assert np.all(errs > -1e-12) and np.all(np.diff(errs) < 0)
    assert errs[1] < 2e-3  # k = 3: within 0.2 % (measured 1.1e-4 .. 1.3e-3 for these mu)
    assert errs[-1] < 2e-5


# V3: Wright, Smith, Thresher & Wang, J. Appl. Mech. 49 (1982), table 1, and Hodges &
# Rutkowski, AIAA J. 19(11) (1981): first flapwise frequency of a uniform cantilever rotating
# about its root, omega / sqrt(EI/(rho L^4)) against lambda = Omega sqrt(rho L^4/EI).
WRIGHT_1982 = {1.0: 3.6816, 2.0: 4.1373, 5.0: 6.4495, 10.0: 11.2023}


@pytest.mark.parametrize("lam,ref", sorted(WRIGHT_1982.items()))
def test_rotating_beam_flapwise_equivalent(lam, ref):
    # The model's motion is in-plane: omega_c^2 = omega_f^2 - Omega^2 (centripetal softening,
    # inextensible beam); sqrt(omega_c^2 + Omega^2) must reproduce the flapwise table.
    model = flexarm.Model(3.657, RHO, EI, n_modes=14)
    Omega = lam * unit()
    w_c = frozen_frequencies(model, L, Omega)[0] / unit()
    # published to 5 significant figures; k = 14 is converged to < 3e-6 relative at lambda = 10
    assert math.sqrt(w_c**2 + lam**2) == pytest.approx(ref, abs=1.5e-4 * ref)
    # the softening on its own, against the independent Ritz solution
    ritz = rotating_cantilever_frequencies(L, RHO, EI, Omega)[0] / unit()
    assert w_c == pytest.approx(math.sqrt(ritz**2 - lam**2), rel=2e-5)
    assert ritz == pytest.approx(ref, abs=1.5e-4 * ref)


@pytest.mark.parametrize("lam", [1.0, 5.0])
def test_rotating_beam_with_tip_mass(lam):
    # Tip mass mu = m_e/(rho L) = 1 on the rotating beam. The consistent tip term
    # 1/2 m_e Omega^2 L int u'^2 is the axial force m_e Omega^2 L acting along the whole span
    # and converges to the independent Ritz solution. The paper's term m_e Omega^2 L^2 u'(L)^2
    # (eqs 28, 41) concentrates it at the tip slope with coefficient 1: it over-stiffens shapes
    # with a tip slope and leaves shapes without one exposed to the tip mass's centripetal
    # softening -Omega^2 m_e u(L)^2, so at lambda = 5 it predicts a spurious in-plane
    # instability (the exact in-plane frequency is real: omega_f > Omega).
    mu = 1.0
    Omega = lam * unit()
    ritz = rotating_cantilever_frequencies(L, RHO, EI, Omega, tip_mass=mu * RHO * L)[0]
    ref_c = math.sqrt(ritz**2 - Omega**2)
    cons = flexarm.Model(3.657, RHO, EI, tip_mass=mu * RHO * L, n_modes=12, tip_stiffening="consistent")
    paper = cons.replace(variant="paper", tip_stiffening="paper")
    w_cons = frozen_frequencies(cons, L, Omega)[0]
    w_paper = frozen_frequencies(paper, L, Omega)[0]
    assert w_cons == pytest.approx(ref_c, rel=5e-5)
    if lam == 1.0:
        assert w_paper > 1.2 * w_cons  # measured +24 % (k = 12)
    else:
        assert ref_c > 0 and np.isnan(w_paper)


def test_ritz_reference_reproduces_cantilever_roots():
    # sanity of the independent route: at Omega = 0 it gives eps_i^2
    w = rotating_cantilever_frequencies(L, RHO, EI, 0.0)[:3] / unit()
    np.testing.assert_allclose(w, np.array([1.8751040687, 4.6940911330, 7.8547574382]) ** 2, rtol=1e-9)
