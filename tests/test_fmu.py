"""flexarm.fmu: FMU export for co-simulation (control issue §4).

An FMU of scenarios/force_driven.toml (both joints free) is built with pythonfmu, validated
with fmpy and simulated by fmpy (in a subprocess: see test_fmpy_round_trip) with (a) the
scenario's own constant loads and (b) ramped inputs F(t), T(t); the outputs are compared with
a flexarm.Simulator stepped with the same zero-order-hold inputs."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import flexarm
from flexarm import fast

pythonfmu = pytest.importorskip("pythonfmu", reason="pythonfmu not installed (pip install \"flexarm[fmu]\")")
fmpy = pytest.importorskip("fmpy", reason="fmpy not installed (the test extra)")
pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed")

from flexarm.fmu import FmuError, build_fmu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "force_driven.toml"
T_END, DT = 0.5, 0.005
OUTS = ["length", "angle", "length_rate", "angle_rate", "tip_deflection", "force", "torque"]


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu") / "arm.fmu"
    assert build_fmu(SCENARIO, out) == out
    return out


def test_model_description(fmu):
    md = fmpy.read_model_description(str(fmu), validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation is not None
    assert md.coSimulation.modelIdentifier == "FlexarmArm"
    by = {v.name: v for v in md.modelVariables}
    assert [n for n, v in by.items() if v.causality == "input"] == ["F", "T"]
    assert float(by["F"].start) == 5.0 and float(by["T"].start) == 2.0
    assert set(OUTS) <= {n for n, v in by.items() if v.causality == "output"}
    params = {n: float(v.start) for n, v in by.items() if v.causality == "parameter"}
    assert params == dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65, hub_inertia=1.0,
                          tip_mass=0.5, gravity=0.0)
    assert "[m]" in by["tip_deflection"].description and "[N m]" in by["T"].description
    assert float(md.defaultExperiment.stopTime) == 3.0 and float(md.defaultExperiment.stepSize) == 0.005


def test_prescribed_joint_is_no_input(tmp_path):
    sc = tmp_path / "hub.toml"
    text = SCENARIO.read_text().replace('profile = "free"\ninitial = 0.0               # rad\nrate = 0.0'
                                        '                  # rad/s\ntorque = 2.0                # N m',
                                        'profile = "constant_rate"\ninitial = 0.0\nrate = 0.5')
    assert text != SCENARIO.read_text()
    sc.write_text(text)
    md = fmpy.read_model_description(str(build_fmu(sc, tmp_path / "hub.fmu")), validate=True)
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["F"]


def test_build_errors(tmp_path):
    with pytest.raises(FmuError, match=r"\.fmu"):
        build_fmu(SCENARIO, tmp_path / "arm.zip")
    assert not list(tmp_path.iterdir())


_RUNNER = textwrap.dedent("""
    import json, sys
    import numpy as np
    import flexarm
    from flexarm.integrate.stepper import Simulator
    # warm the compiled kernels in this (the host) interpreter before the FMU loads: a first
    # numba compile inside pythonfmu's worker thread corrupts the heap at interpreter exit
    sc = flexarm.load_scenario(sys.argv[2])
    Simulator(sc.model(), *sc.drives()).step(1e-3)
    import fmpy
    args = json.loads(sys.argv[3])
    inp = None
    if args["ramp"]:
        inp = np.array([(0.0, 5.0, 2.0), (args["t_end"], -5.0, -2.0)],
                       dtype=[("time", float), ("F", float), ("T", float)])
    r = fmpy.simulate_fmu(sys.argv[1], start_time=0.0, stop_time=args["t_end"], output_interval=args["dt"],
                          input=inp, output=args["outs"] + ["status"], start_values=args["params"])
    np.save(sys.argv[4], np.column_stack([r[n] for n in ["time"] + args["outs"] + ["status"]]))
""")


def _fmpy_run(fmu, tmp_path, ramp, params=None):
    out = tmp_path / f"fmpy_{int(ramp)}.npy"
    args = json.dumps(dict(ramp=ramp, t_end=T_END, dt=DT, outs=OUTS, params=params or {}))
    env = dict(__import__("os").environ)
    env["PYTHONPATH"] = str(Path(flexarm.__file__).parents[1]) + (":" + env["PYTHONPATH"] if env.get("PYTHONPATH")
                                                                   else "")
    proc = subprocess.run([sys.executable, "-c", _RUNNER, str(fmu), str(SCENARIO), args, str(out)],
                          capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return np.load(out)


def _reference(ramp, changes=None):
    sc = flexarm.load_scenario(SCENARIO)
    if changes:
        sc = sc.replace(changes)
    sim = flexarm.Simulator(sc.model(), *sc.drives(), tip_deflection=0.0)
    n = int(round(T_END / DT))
    rows = [[0.0] + [getattr(sim.outputs, k) for k in OUTS]]
    for i in range(n):
        t = i * DT
        F, T = (5.0 - 10.0 * t / T_END, 2.0 - 4.0 * t / T_END) if ramp else (5.0, 2.0)
        out = sim.step(DT, force=F, torque=T)
        rows.append([out.t] + [getattr(out, k) for k in OUTS])
    return np.array(rows)


@pytest.mark.parametrize("ramp, params", [(False, None), (True, None), (False, {"tip_mass": 1.0, "gravity": 9.81})],
                         ids=["constant-loads", "ramped-inputs", "parameters-set"])
def test_fmpy_round_trip(fmu, tmp_path, ramp, params):
    """fmpy's run of the FMU is the Simulator's run with the same inputs (and parameters set
    through the FMU's start values: the scenario with them replaced)."""
    got = _fmpy_run(fmu, tmp_path, ramp, params)
    keys = {"tip_mass": "tip.mass", "gravity": "environment.gravity"}
    ref = _reference(ramp, {keys[k]: v for k, v in (params or {}).items()})
    assert got.shape == (ref.shape[0], ref.shape[1] + 1)
    assert np.all(got[:, -1] == 0)
    np.testing.assert_allclose(got[:, 0], ref[:, 0], atol=1e-12)
    tip = ref[:, 5]
    amp = float(np.max(np.abs(tip)))
    assert amp > 1e-4
    err = float(np.max(np.abs(got[:, 5] - tip)))
    print(f"FMU round trip ({'ramp' if ramp else 'constant'}): max |tip error| = {err:.3e} m, "
          f"{err / amp:.3e} of the tip amplitude {amp:.3e} m")
    assert err <= 1e-6 * amp
    for j, name in enumerate(OUTS, start=1):
        scale = max(float(np.max(np.abs(ref[:, j]))), 1e-12)
        assert np.max(np.abs(got[:, j] - ref[:, j])) <= 1e-6 * scale, name


def test_cli_fmu(tmp_path):
    from flexarm.cli import main

    out = tmp_path / "sub" / "arm.fmu"
    assert main(["fmu", str(SCENARIO), "--out", str(out), "-q"]) == 0
    assert fmpy.read_model_description(str(out), validate=True).coSimulation is not None


def test_cli_fmu_user_errors(tmp_path, capsys):
    from flexarm.cli import main

    assert main(["fmu", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "a.fmu")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("flexarm: error:") and len(err.splitlines()) == 1
    assert main(["fmu", str(SCENARIO), "--out", str(tmp_path / "a.txt")]) == 2
    err = capsys.readouterr().err.strip()
    assert ".fmu" in err and len(err.splitlines()) == 1


def test_missing_pythonfmu_names_the_extra(tmp_path, monkeypatch, capsys):
    import flexarm.fmu as fmu_mod
    from flexarm.cli import main

    monkeypatch.setattr(fmu_mod, "Fmi2Slave", None)
    with pytest.raises(FmuError, match=r'pip install "flexarm\[fmu\]"'):
        build_fmu(SCENARIO, tmp_path / "a.fmu")
    assert main(["fmu", str(SCENARIO), "--out", str(tmp_path / "a.fmu")]) == 2
    assert 'flexarm[fmu]' in capsys.readouterr().err
    assert not (tmp_path / "a.fmu").exists()


def test_a_load_profile_is_compiled_and_the_input_adds_to_it(tmp_path):
    """A tabulated torque (compiled, kind PPOLY): the FMU builds, its input T starts at 0 (it
    adds to the profile, as the Simulator's held load does)."""
    sc = tmp_path / "table.toml"
    text = SCENARIO.read_text().replace("torque = 2.0", 'torque = { profile = "table", times = [0.0, 1.0], '
                                                        'values = [0.0, 2.0] }')
    assert text != SCENARIO.read_text()
    sc.write_text(text)
    md = fmpy.read_model_description(str(build_fmu(sc, tmp_path / "table.fmu")), validate=True)
    by = {v.name: v for v in md.modelVariables}
    assert float(by["T"].start) == 0.0 and float(by["F"].start) == 5.0
