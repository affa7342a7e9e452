"""The paper's simulated cases (AK96 Figures 2-7), their statements, and the measures that
test each statement.

Every curve is a scenario file in ``flexarm/data/paper`` (also ``scenarios/paper`` in the
repository); choices the paper leaves open are recorded in each file and in docs/paper.md.
Each figure's :attr:`PaperFigure.check` turns simulation results into :class:`Finding`s:
the paper's sentence, the measure used, the numbers, and whether they support it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from typing import Callable

import numpy as np

from .measure import measure_window

__all__ = ["Curve", "Finding", "PaperFigure", "FIGURES", "scenario_path", "load_paper_scenario"]


@dataclass(frozen=True)
class Curve:
    key: str       # scenario file stem in data/paper
    label: str     # legend words of the paper's caption
    style: str     # matplotlib line style: the paper's solid / dotted / dashed


@dataclass
class Finding:
    statement: str
    measure: str
    table: list = field(default_factory=list)   # rows: (quantity, window, values...)
    supported: bool | None = None
    detail: str = ""


@dataclass(frozen=True)
class PaperFigure:
    name: str
    caption: str
    curves: tuple
    statement: str
    check: Callable
    baselines: tuple = ()   # extra runs needed by the measures only (key, scenario overrides)


def scenario_path(key: str):
    """Path of a paper scenario file (inside the installed package)."""
    return resources.files("flexarm") / "data" / "paper" / f"{key}.toml"


def load_paper_scenario(key: str):
    from ..scenario import load_scenario

    with resources.as_file(scenario_path(key)) as p:
        return load_scenario(p)


def _mm(x):
    return f"{x * 1e3:.3f}"


def _windows(res_by_key, keys, windows):
    """Measures of tip deflection per key and window."""
    out = {}
    for k in keys:
        r = res_by_key[k]
        out[k] = [measure_window(r.t, r.tip_deflection, a, b) for a, b in windows]
    return out


def _compare_two(res, a, b, labels, windows, statement, expect_period, expect_amp, decisive=-1):
    m = _windows(res, (a, b), windows)
    table = []
    for i, (w0, w1) in enumerate(windows):
        ma, mb = m[a][i], m[b][i]
        table.append((f"[{w0:g}, {w1:g}] s", f"{ma.period:.4f}", f"{mb.period:.4f}", _mm(ma.amplitude), _mm(mb.amplitude)))
    da, db = m[a][decisive], m[b][decisive]
    ok_p = (da.period > db.period) == expect_period
    ok_a = (da.amplitude > db.amplitude) == expect_amp
    undecided = not np.all(np.isfinite([da.period, db.period, da.amplitude, db.amplitude]))
    f = Finding(
        statement=statement,
        measure=(f"local period (twice the mean spacing of crossings of the window's mid-level) and amplitude "
                 f"(half peak-to-peak) of the tip deflection; columns: period {labels[0]} [s], period "
                 f"{labels[1]} [s], amplitude {labels[0]} [mm], amplitude {labels[1]} [mm]; decisive window "
                 f"{table[decisive][0]}"),
        table=table,
        supported=None if undecided else bool(ok_p and ok_a),
        detail=(f"period ratio {labels[0]}/{labels[1]} = {da.period / db.period:.3f}, amplitude ratio = "
                f"{da.amplitude / db.amplitude:.3f} in {table[decisive][0]}"),
    )
    return [f]


def _check_fig2(res):
    # windows span >= 1 period of the slowest curve (about 1.4 s at L = 3.3 m)
    return _compare_two(res, "fig2_fast", "fig2_slow", ("fast", "slow"), [(0.0, 1.8), (1.2, 3.6)],
                        "As the deployment rate is increased, the frequency of oscillation decreases and the "
                        "amplitude increases.", True, True)


def _check_fig3(res):
    return _compare_two(res, "fig3_end_mass", "fig3_no_mass", ("with mass", "without"),
                        [(0.0, 1.8), (1.2, 3.6)],
                        "A 2 kg end mass is shown to increase both the period and the amplitude of oscillation.",
                        True, True)


def _check_fig4(res):
    findings = []
    rows = []
    ok = True
    for key, rate, late in (("fig4_fast", 0.2, (7.0, 8.5)), ("fig4_slow", 0.1, (14.0, 17.0))):
        r = res[key]
        early = measure_window(r.t, r.tip_deflection, 0.0, 1.5)
        lw = measure_window(r.t, r.tip_deflection, *late)
        L_e = 3.0 - rate * 0.75
        L_l = 3.0 - rate * 0.5 * sum(late)
        rows.append((key, f"[0, 1.5] s vs [{late[0]:g}, {late[1]:g}] s", f"{lw.period / early.period:.3f}",
                     f"{(L_l / L_e) ** 2:.3f}", f"{lw.amplitude / early.amplitude:.3f}", f"{(L_l / L_e) ** 0.5:.3f}"))
        ok &= (lw.amplitude < early.amplitude) and (lw.period < early.period)
    findings.append(Finding(
        statement=("Figure 4 shows the tip deflection of a retracted beam with two retraction velocities "
                   "(no further statement). Expected from adiabatic theory (validation-cases V7): while "
                   "retracting, the period shrinks as L^2 and the tip amplitude as L^(1/2)."),
        measure=("ratios late/early window of local period and amplitude, against the adiabatic predictions "
                 "(L_late/L_early)^2 and (L_late/L_early)^(1/2); columns: case, windows, period ratio, L^2 "
                 "prediction, amplitude ratio, L^(1/2) prediction"),
        table=rows, supported=bool(ok),
        detail="amplitude and period both decrease during retraction" if ok else "trend not found",
    ))
    return findings


def _rms_diff(a, b):
    n = min(len(a.t), len(b.t))
    return float(np.sqrt(np.mean((a.tip_deflection[:n] - b.tip_deflection[:n]) ** 2)))


def _check_fig5(res):
    base = res["fig5_none"]
    rows = []
    vals = {}
    for key, label in (("fig5_fast", "fast 0.785 rad/s"), ("fig5_slow", "slow 0.157 rad/s")):
        r = res[key]
        vals[key] = _rms_diff(r, base)
        m = measure_window(r.t, r.tip_deflection, 6.0, 10.0)
        rows.append((label, _mm(vals[key]), _mm(m.offset), _mm(m.amplitude), f"{m.period:.4f}"))
    mb = measure_window(base.t, base.tip_deflection, 6.0, 10.0)
    rows.append(("no rotation (reference)", "0", _mm(mb.offset), _mm(mb.amplitude), f"{mb.period:.4f}"))
    ok = vals["fig5_fast"] > vals["fig5_slow"]
    return [Finding(
        statement="This shows how the effect of the reference rotation becomes more pronounced as the rate of "
                  "rotation increases.",
        measure=("RMS over 0-10 s of the difference from the same deployment without rotation [mm]; and, in "
                 "[6, 10] s, the offset (mid-level) [mm], amplitude [mm] and local period [s]"),
        table=rows, supported=bool(ok),
        detail=f"RMS difference fast/slow = {vals['fig5_fast'] / vals['fig5_slow']:.2f}",
    )]


def _check_fig6(res):
    windows = [(0.0, 2.0), (4.0, 6.0), (8.0, 10.0)]
    keys = ("fig6_fast", "fig6_slow", "fig6_none")
    m = _windows(res, keys, windows)
    rows = []
    ok = True
    for i, (a, b) in enumerate(windows):
        amps = [m[k][i].amplitude for k in keys]
        rows.append((f"[{a:g}, {b:g}] s",) + tuple(_mm(x) for x in amps) + tuple(_mm(m[k][i].offset) for k in keys))
        if i > 0:
            ok &= amps[0] > amps[1] > amps[2]
    return [Finding(
        statement="For the same rate of retraction, the vibrational amplitude increases as the rotational rate "
                  "increases.",
        measure=("amplitude (half peak-to-peak) of the tip deflection per window [mm] for fast, slow, no rotation; "
                 "then the offsets (mid-levels) [mm] in the same order; supported if fast > slow > none after "
                 "the first window"),
        table=rows, supported=bool(ok),
        detail="" if ok else "ordering fast > slow > none not found in every window",
    )]


def _check_fig7(res):
    windows = [(2.0, 4.0), (6.0, 8.0), (8.0, 10.0)]
    m = _windows(res, ("fig7_end_mass", "fig7_no_mass"), windows)
    rows = []
    ok = True
    for i, (a, b) in enumerate(windows):
        pm, p0 = m["fig7_end_mass"][i].period, m["fig7_no_mass"][i].period
        am, a0 = m["fig7_end_mass"][i].amplitude, m["fig7_no_mass"][i].amplitude
        rows.append((f"[{a:g}, {b:g}] s", f"{pm / p0:.3f}", f"{am / a0:.3f}"))
        ok &= (pm > p0) and (abs(pm / p0 - 1) > abs(am / a0 - 1))
    return [Finding(
        statement="The effect [of the end mass on the deploying, rotating beam] has mainly increased the period "
                  "of oscillation.",
        measure=("period ratio and amplitude ratio (with/without end mass) per window; supported if the period "
                 "grows and changes more than the amplitude"),
        table=rows, supported=bool(ok),
    )]


FIGURES = {
    "fig2": PaperFigure("fig2", "Tip deflection of a deploying beam",
                        (Curve("fig2_fast", "Fast deployment (L=1.8+0.5t m)", "-"),
                         Curve("fig2_slow", "Slow deployment (L=1.8+0.1t m)", ":")),
                        "As the deployment rate is increased, the frequency decreases and the amplitude increases.",
                        _check_fig2),
    "fig3": PaperFigure("fig3", "Tip deflection of a deploying beam",
                        (Curve("fig3_end_mass", "With 2 kg end mass", "-"), Curve("fig3_no_mass", "Without end mass", ":")),
                        "A 2 kg end mass increases both the period and the amplitude.", _check_fig3),
    "fig4": PaperFigure("fig4", "Tip deflection of a retracted beam",
                        (Curve("fig4_fast", "Fast retraction (L=3-0.2t m)", "-"),
                         Curve("fig4_slow", "Slow retraction (L=3-0.1t m)", ":")),
                        "Two retraction rates.", _check_fig4),
    "fig5": PaperFigure("fig5", "Tip deflection of a deploying beam (L=1.8+0.1t m)",
                        (Curve("fig5_fast", "Fast rotation (θ̇=0.785 rad/s)", "-"),
                         Curve("fig5_slow", "Slow rotation (θ̇=0.157 rad/s)", ":")),
                        "The effect of the rotation grows with its rate.", _check_fig5,
                        baselines=(("fig5_none", "fig5_slow", {"motion.angle": {"profile": "constant", "initial": 0.0}}),)),
    "fig6": PaperFigure("fig6", "Tip deflection of a retracted beam (L=3-0.2t m)",
                        (Curve("fig6_fast", "Fast rotation (θ̇=0.785 rad/s)", "-"),
                         Curve("fig6_slow", "Slow rotation (θ̇=0.157 rad/s)", ":"),
                         Curve("fig6_none", "No rotation", "--")),
                        "During retraction the amplitude grows with the rotation rate.", _check_fig6),
    "fig7": PaperFigure("fig7", "Tip deflection of a deploying beam (L=1.8+0.1t m, θ̇=0.785 rad/s)",
                        (Curve("fig7_no_mass", "Without end mass", "-"), Curve("fig7_end_mass", "With 2 kg end mass", ":")),
                        "An end mass mainly lengthens the period.", _check_fig7),
}
