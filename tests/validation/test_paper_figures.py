"""The paper's qualitative statements about its Figures 2-7 (AK96 section 3), each tested
with the measure named in the test, on the scenario files of scenarios/paper.

Measures (flexarm.paper.measure): local period = twice the mean spacing of crossings of the window's
mid-level; amplitude = half the peak-to-peak range in the window. Fig. 4's expected trend is
the adiabatic (slowly varying length) result of validation-cases V7: period ~ L^2 and tip
amplitude ~ L^(1/2), an independent closed-form limit.
"""

import numpy as np
import pytest

from flexarm.paper.measure import measure_window
from flexarm.paper import FIGURES, load_paper_scenario
from flexarm.paper.reproduce import run_figure

_cache = {}


def results(fig):
    if fig not in _cache:
        _cache[fig] = run_figure(fig)
    return _cache[fig]


def tip(res, key, t0, t1):
    r = res[key]
    return measure_window(r.t, r.tip_deflection, t0, t1)


def test_fig2_faster_deployment_longer_period_larger_amplitude():
    # AK96: "As the deployment rate is increased, the frequency of oscillation decreases and the
    # amplitude increases." Window [1.2, 3.6] s (at least one period of the slower oscillation):
    # L = 2.4-3.6 m (fast) vs 1.92-2.16 m (slow).
    res = results("fig2")
    fast, slow = tip(res, "fig2_fast", 1.2, 3.6), tip(res, "fig2_slow", 1.2, 3.6)
    assert fast.period > 1.5 * slow.period
    assert fast.amplitude > 1.1 * slow.amplitude


def test_fig3_end_mass_lengthens_period_and_raises_amplitude():
    # AK96: "A 2 kg end mass is shown to increase both the period and the amplitude of oscillation."
    res = results("fig3")
    for t0, t1 in ((0.0, 1.8), (1.2, 3.6)):
        m, n = tip(res, "fig3_end_mass", t0, t1), tip(res, "fig3_no_mass", t0, t1)
        assert m.period > n.period
        assert m.amplitude > n.amplitude


def test_fig4_retraction_follows_adiabatic_trend():
    # V7: period ~ L^2, amplitude ~ L^(1/2) for slow length changes; 0.1 and 0.2 m/s are slow
    # against the first frequency (omega_1 L / (2 |L_dot|) > 20), so within 10 %.
    res = results("fig4")
    for key, rate, late in (("fig4_fast", 0.2, (7.0, 8.5)), ("fig4_slow", 0.1, (14.0, 17.0))):
        early = tip(res, key, 0.0, 1.5)
        lw = tip(res, key, *late)
        ratio_L = (3.0 - rate * 0.5 * sum(late)) / (3.0 - rate * 0.75)
        assert lw.period / early.period == pytest.approx(ratio_L**2, rel=0.10)
        assert lw.amplitude / early.amplitude == pytest.approx(ratio_L**0.5, rel=0.10)


def test_fig5_rotation_effect_grows_with_rate():
    # AK96: "the effect of the reference rotation becomes more pronounced as the rate of rotation
    # increases": RMS difference from the non-rotating deployment over 0-10 s.
    res = results("fig5")
    base = res["fig5_none"].tip_deflection
    d_fast = np.sqrt(np.mean((res["fig5_fast"].tip_deflection - base) ** 2))
    d_slow = np.sqrt(np.mean((res["fig5_slow"].tip_deflection - base) ** 2))
    assert d_fast > 2 * d_slow > 0


def test_fig6_retraction_amplitude_grows_with_hub_rate():
    # AK96: "for the same rate of retraction, the vibrational amplitude increases as the
    # rotational rate increases."
    res = results("fig6")
    for t0, t1 in ((4.0, 6.0), (8.0, 10.0)):
        a = [tip(res, k, t0, t1).amplitude for k in ("fig6_fast", "fig6_slow", "fig6_none")]
        assert a[0] > a[1] > a[2]


def test_fig7_end_mass_mainly_lengthens_period():
    # AK96: "The effect has mainly increased the period of oscillation."
    res = results("fig7")
    for t0, t1 in ((2.0, 4.0), (6.0, 8.0)):
        m, n = tip(res, "fig7_end_mass", t0, t1), tip(res, "fig7_no_mass", t0, t1)
        assert m.period / n.period - 1 > 0.2
        assert m.period / n.period - 1 > abs(m.amplitude / n.amplitude - 1)


@pytest.mark.parametrize("fig", sorted(FIGURES))
def test_report_findings_agree_with_tests(fig):
    # the report's verdicts (flexarm reproduce) say "supported" for every statement
    findings = FIGURES[fig].check(results(fig))
    assert findings and all(f.supported for f in findings), [f.detail for f in findings]


def test_paper_scenarios_stay_in_domain():
    # every paper case runs to its end time inside 0 < L < Lt (choices in docs/paper.md)
    for fig in FIGURES.values():
        for c in fig.curves:
            sc = load_paper_scenario(c.key)
            res = results(fig.name)[c.key]
            assert res.success, (c.key, res.message)
            assert res.t[-1] == pytest.approx(sc.data["simulation"]["t_end"])
