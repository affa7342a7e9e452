"""A study too big to hold as scenarios: :class:`CaseTable`, the cases as columns of values
over a base scenario, built chunk by chunk when they run (:func:`flexarm.scenario.run_sweep`).

A scenario file's ``[sweep]`` table is expanded and validated when it is loaded, and every case
is kept as a :class:`~flexarm.scenario.Scenario` (a few kB each; at most ``MAX_SWEEP_CASES``).
A :class:`CaseTable` keeps only the columns (8 bytes per number) and builds case ``i`` as
``base.replace(**{key: column[i] for key in columns})`` when its chunk is about to run, so a
study of 10^5..10^6 cases with a store (``run_sweep(table, store=...)``) holds one chunk of
scenarios and one chunk of results at a time. Each case is validated when its chunk is built (an
invalid case stops the study there, its error naming the case); the first and the last case are
validated at construction.
"""

from __future__ import annotations

# (the classes live in scenario.py: a large scenario file's cases are a CaseTable, and the
# table builds them with the file's rule -- one module, no import cycle)
from .scenario import CaseParams, CaseTable

__all__ = ["CaseTable", "CaseParams"]
