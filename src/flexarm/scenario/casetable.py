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

import numpy as np

from .scenario import Scenario, SweepLayout, load_scenario, plain_value
from .schema import ScenarioError
from .tomlio import format_value

__all__ = ["CaseTable"]


class CaseTable:
    """The cases of a study as columns: case ``i`` is ``base.replace(**{k: columns[k][i]})``.

    Parameters
    ----------
    base : Scenario, path or dict
        The base case (without a ``[sweep]`` table; one given is ignored: its base is used).
    columns : mapping of dotted key -> 1-D sequence
        The values per case (all of one length), e.g. ``{"beam.flexural_rigidity": EI, "tip.mass":
        m}`` from :mod:`scipy.stats.qmc` samples; numbers in SI as in the file.
    metrics, window_start, settling_band : optional
        The study's metric settings, as ``[sweep] metrics``, ``window_start`` [s] and
        ``settling_band`` [m] of a file (:mod:`flexarm.metrics`).

    Attributes
    ----------
    base : Scenario
    keys : list of str
    mode : str
        ``"zip"`` (the i-th value of every column).
    """

    def __init__(self, base, columns, *, metrics=None, window_start=None, settling_band=None):
        base = load_scenario(base).base()
        if not columns:
            raise ValueError("CaseTable: columns must name at least one key")
        cols = {}
        for key, values in dict(columns).items():
            a = np.asarray(values)
            if a.ndim != 1 or a.size == 0:
                raise ValueError(f"CaseTable: column {key!r} must be a non-empty 1-D sequence, got shape {a.shape}")
            cols[str(key)] = a
        sizes = {k: a.size for k, a in cols.items()}
        if len(set(sizes.values())) > 1:
            raise ValueError(f"CaseTable: the columns must have one length, got {sizes}")
        self.base, self._cols = base, cols
        self.keys = list(cols)
        self.mode = "zip"
        self._n = next(iter(sizes.values()))
        self._offset = 0
        self._layout = SweepLayout("zip", tuple(self.keys), (tuple(self.keys),), (self._n,),
                                   metrics=tuple(metrics) if metrics is not None else None,
                                   window_start=window_start, settling_band=settling_band)
        self.case(0)  # the first and the last case now, every other when its chunk is built
        self.case(self._n - 1)

    def __len__(self) -> int:
        return self._n

    def rows(self, lo: int, hi: int) -> "CaseTable":
        """Cases ``lo .. hi-1`` as a small table of their own (the same case numbers: ``params``,
        ``case`` and ``chunk`` take the indices of the whole table): what a Dask task carries, so
        that a worker builds and validates its chunk's cases."""
        obj = object.__new__(CaseTable)
        obj.__dict__.update(self.__dict__)
        a, b = lo - self._offset, hi - self._offset
        obj._cols = {k: v[a:b].copy() for k, v in self._cols.items()}
        obj._offset, obj._n = lo, hi - lo
        return obj

    def params(self, i: int) -> dict:
        """Case ``i``'s values, ``{key: value}`` (plain Python numbers)."""
        j = i - self._offset
        return {k: plain_value(a[j].item() if hasattr(a[j], "item") else a[j]) for k, a in self._cols.items()}

    def case(self, i: int) -> Scenario:
        """Case ``i`` as a validated Scenario (ScenarioError naming the case when it is not valid)."""
        p = self.params(i)
        try:
            return self.base.replace(p)
        except ScenarioError as exc:
            where = ", ".join(f"{k} = {format_value(v)}" for k, v in p.items())
            raise ScenarioError("sweep", f"case {i} ({where}): {exc}",
                                str(self.base.source) if self.base.source else None) from None

    def chunk(self, lo: int, hi: int) -> tuple[list, list]:
        """``(params, scenarios)`` of cases ``lo .. hi-1``."""
        params = [self.params(i) for i in range(lo, hi)]
        return params, [self.case(i) for i in range(lo, hi)]

    def column(self, key: str) -> np.ndarray:
        """The values of one column (a read-only view; of this table's rows)."""
        a = self._cols[key].view()
        a.flags.writeable = False
        return a

    def cases(self) -> list:
        """Every case as ``(params, scenario)`` (builds them all: for a partial result's labels;
        a study runs them chunk by chunk)."""
        return [(self.params(i), self.case(i)) for i in range(self._n)]

    # ---- what SweepResult and the store read of a scenario
    def sweep_layout(self) -> SweepLayout:
        """A zip of the columns (:class:`~flexarm.scenario.scenario.SweepLayout`)."""
        return self._layout

    def to_toml(self) -> str:
        """The base case as TOML (the columns are not written)."""
        return self.base.to_toml()

    @property
    def sweep(self) -> dict:
        return {"mode": "zip", **{k: self.column(k) for k in self.keys}}

    @property
    def data(self) -> dict:
        """The base's data with the columns as its ``sweep`` table (arrays): the study's definition."""
        d = self.base.data
        d["sweep"] = self.sweep
        lay = self._layout
        d["sweep"].update(metrics=lay.metrics, window_start=lay.window_start, settling_band=lay.settling_band)
        return d

    @property
    def source(self):
        return self.base.source

    @property
    def title(self):
        return self.base.title

    def max_t_end(self) -> float:
        """The largest ``simulation.t_end`` of the cases [s]."""
        if "simulation.t_end" in self._cols:
            return float(np.max(self._cols["simulation.t_end"]))
        return float(self.base.simulate_kwargs()["t_end"])

    def __repr__(self):
        return f"CaseTable(cases={self._n}, keys={self.keys!r})"
