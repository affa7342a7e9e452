"""The gallery in examples/ runs (smoke test: exit code and the files it promises)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[1] / "examples"


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_example_runs(script, tmp_path):
    out = subprocess.run([sys.executable, str(EXAMPLES / script), "--quick"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    if script == "sweep_deployment_rate.py":
        assert (tmp_path / "sweep_deployment_rate.png").stat().st_size > 10_000
        assert (tmp_path / "sweep_deployment_rate.csv").read_text().startswith("rate_m_s")
