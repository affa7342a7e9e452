"""Write docs/scenarios.md, the scenario key reference, from the schema itself
(:func:`flexarm.scenario.schema.reference_markdown`). tests/test_traps_cli.py fails when the
committed file differs from what this writes.

    PYTHONPATH=src python docs/scripts/scenario_reference.py
"""

from pathlib import Path

from flexarm.scenario.schema import reference_markdown

if __name__ == "__main__":
    out = Path(__file__).resolve().parents[1] / "scenarios.md"
    out.write_text(reference_markdown() + "\n")
    print(f"wrote {out}")
