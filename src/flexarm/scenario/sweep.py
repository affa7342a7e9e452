"""Running the cases of a scenario's ``[sweep]`` table: :func:`run_sweep` and its
:class:`SweepResult` (the per-case table, CSV, figure and summary).

The cases (:meth:`flexarm.scenario.Scenario.cases`) run in one parallel compiled call of
:func:`flexarm.simulate_batch` when they allow it (the batch prechecks:
:func:`_batch_obstacle`), else one :meth:`~flexarm.scenario.Scenario.run` after the other.
Every case's initial state is checked first (:func:`flexarm.integrate.check_initial_state`),
so a bad case fails before anything is integrated. The figure is drawn by
:func:`flexarm.plots.plot_sweep`.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from ..fileio import atomic_path
from ..results import SimulationResult
from ..integrate.problem import DEFAULTS, check_initial_state, compiled_path_obstacle
from .schema import ScenarioError, covers, key_unit
from .scenario import load_scenario, split_overrides
from .tomlio import format_value

__all__ = ["SweepResult", "run_sweep", "chunk_rows", "run_chunk", "default_chunk_size", "CHUNK_BYTES"]


class SweepResult:
    """The cases of a sweep and their results (:func:`run_sweep`); all values SI.

    Attributes
    ----------
    scenario : Scenario
        The swept scenario (with its ``[sweep]`` table).
    keys : list of str
        The swept dotted keys, in the order of the table.
    mode : str
        ``"grid"`` or ``"zip"``.
    params : list of dict
        Per case, swept key -> value (the order of :meth:`Scenario.cases`).
    scenarios : list of Scenario
        Per case, the validated case scenario.
    results : list of SimulationResult
        Per case, the simulation.
    backend : str
        ``"batch"`` (one call of :func:`flexarm.simulate_batch`, the cases in parallel on the
        compiled path) or ``"loop"`` (:meth:`Scenario.run` case after case).
    reason : str or None
        Why the loop was taken (None for the batch).
    wall_time : float
        Wall time of :func:`run_sweep` [s] (checks, integration and result assembly).
    interrupted : bool
        The sweep was stopped by Ctrl-C (or SIGTERM in the command line): ``params``,
        ``scenarios`` and ``results`` hold the cases that finished (a case cut short by the
        interruption has status 2, its rows so far), ``n_planned`` the number of cases of the table.
    n_planned : int
        The number of cases of the ``[sweep]`` table.

    ``len(sweep)`` is the number of cases run; iterating gives ``(params, result)`` pairs, as does
    ``sweep[i]``.
    """

    #: the per-case columns of :meth:`table` after the case index and the swept keys
    COLUMNS = ("status", "message", "final_time", "max_abs_tip_deflection", "final_tip_deflection",
               "max_abs_force", "max_abs_torque", "final_length", "nfev")

    def __init__(self, scenario, params, scenarios, results, backend, reason, wall_time, *, interrupted=False,
                 n_planned=None, rows=None, store=None):
        self.scenario = scenario
        sweep = scenario.sweep or {"mode": "grid"}
        self.mode = sweep["mode"]
        self.keys = [k for k in sweep if k != "mode"]
        if rows is None:  # (the rows of the results given, cases 0..n-1)
            rows = chunk_rows(0, results)
        self.rows = rows
        cases = [int(i) for i in rows["case"]]
        params, scenarios = list(params), list(scenarios)
        self.params = [params[i] for i in cases]
        self.scenarios = [scenarios[i] for i in cases] if scenarios else []
        self.results = results
        self.backend, self.reason, self.wall_time = backend, reason, wall_time
        self.interrupted = bool(interrupted)
        self.n_planned = len(params) if n_planned is None else n_planned
        self.store = store

    def __len__(self):
        return len(self.rows["case"])

    def _kept(self):
        if self.results is None:
            raise ValueError("this sweep kept no SimulationResult (a study with a store or on Dask keeps its "
                             "table only): run_sweep(..., keep_results=True) keeps them")
        return self.results

    def __iter__(self):
        return iter(zip(self.params, self._kept()))

    def __getitem__(self, i):
        return self.params[i], self._kept()[i]

    @property
    def stopped(self) -> list[int]:
        """Indices (rows of :meth:`table`) of the cases that stopped early (status != 0)."""
        return [int(i) for i in np.flatnonzero(np.asarray(self.rows["status"]) != 0)]

    @property
    def success(self) -> bool:
        """Whether every case reached its t_end."""
        return not self.stopped

    def table(self) -> list[dict]:
        """One row (a dict) per case: ``case`` (index), the swept keys, ``status``, ``message``,
        ``final_time`` [s], ``max_abs_tip_deflection`` [m] (max |u(L, t)| over the output
        grid), ``final_tip_deflection`` [m], ``max_abs_force`` [N] (prismatic joint),
        ``max_abs_torque`` [N m] (revolute joint), ``final_length`` [m] and ``nfev``. A case that
        stopped early gives the values up to its stop (NaN if it has no output point). Read from
        :attr:`rows` (:func:`chunk_rows` of each chunk, or the study store)."""
        rows = []
        cols = self.rows
        for j, params in enumerate(self.params):
            row = {"case": int(cols["case"][j]), **params}
            for name in self.COLUMNS:
                v = cols[name][j]
                row[name] = str(v) if name == "message" else (int(v) if name in ("status", "nfev") else float(v))
            rows.append(row)
        return rows

    def to_csv(self, path) -> Path:
        """Write :meth:`table` as CSV (header: the column names; numbers in full precision,
        strings as they are, arrays and tables of swept values as TOML text)."""
        path = Path(path)
        rows = self.table()
        names = ["case", *self.keys, *self.COLUMNS]

        def cell(v):
            if isinstance(v, str):
                return v
            if isinstance(v, (float, np.floating)):
                return repr(float(v))
            return format_value(v)

        with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for row in rows:
                w.writerow([cell(row[name]) for name in names])
        return path

    def plot(self, path=None, title=None, *, ax=None, dpi=None):
        """max |tip deflection| [mm] against the first swept key, one line per value of the
        other keys (grid; a single line for zip); cases that stopped early are marked with a
        red cross (:func:`flexarm.plots.plot_sweep`). Returns the matplotlib figure; writes it to
        ``path`` when given (without pyplot, as :mod:`flexarm.plots`)."""
        from ..plots import plot_sweep

        return plot_sweep(self, ax=ax, path=path, title=title, dpi=dpi)

    def unit(self, key: str) -> str:
        """The unit of a swept dotted key ('' for none, a table or ``"case"``)."""
        return key_unit(key, self.scenario.data) if key in self.keys else ""

    @staticmethod
    def format_value(value) -> str:
        """A swept value as written in the TOML file (for labels and CSV cells)."""
        return format_value(value)

    def summary(self) -> str:
        """One line: cases, mode, backend (and why the loop), wall time, cases stopped early."""
        sweep = self.scenario.sweep or {}
        sizes = " x ".join(str(len(sweep[k])) for k in self.keys)
        how = (f"{self.mode} {sizes} of {', '.join(self.keys)}" if self.mode == "grid" else
               f"zip of {', '.join(self.keys)}") if self.keys else "no sweep"
        backend = self.backend + (f" ({self.reason})" if self.reason else "")
        done = (f"INTERRUPTED after {len(self)} of {self.n_planned} cases" if self.interrupted else
                f"{len(self)} cases")
        return (f"{done} ({how}), backend {backend}, wall time {self.wall_time:.3g} s, "
                f"{len(self.stopped)} stopped early")

    def __repr__(self):
        return (f"SweepResult(cases={len(self)}, keys={self.keys!r}, mode={self.mode!r}, backend={self.backend!r}, "
                f"stopped={len(self.stopped)})")


def chunk_rows(lo: int, results) -> dict:
    """The table columns of a chunk of finished cases (``lo``, ``lo + 1``, ...): ``case`` and
    :attr:`SweepResult.COLUMNS`, each a 1-D array (``message`` an object array of str); the rows
    a study store keeps (:mod:`flexarm.scenario.store`)."""
    def peak(x):
        return float(np.max(np.abs(x))) if len(x) else math.nan

    def last(x):
        return float(x[-1]) if len(x) else math.nan

    n = len(results)
    out = {"case": np.arange(lo, lo + n, dtype=np.int64),
           "status": np.array([r.status for r in results], dtype=np.int64),
           "message": np.array([str(r.message) for r in results], dtype=object)}
    tips = [r.tip_deflection for r in results]
    out["final_time"] = np.array([last(r.t) for r in results], dtype=float)
    out["max_abs_tip_deflection"] = np.array([peak(t) for t in tips], dtype=float)
    out["final_tip_deflection"] = np.array([last(t) for t in tips], dtype=float)
    out["max_abs_force"] = np.array([peak(r.force) for r in results], dtype=float)
    out["max_abs_torque"] = np.array([peak(r.torque) for r in results], dtype=float)
    out["final_length"] = np.array([last(r.length) for r in results], dtype=float)
    out["nfev"] = np.array([r.nfev for r in results], dtype=np.int64)
    return out


def run_sweep(scenario, *, batch=None, on_case=None, store=None, resume=False, dask=None, chunk_size=None,
              on_chunk=None, keep_results=None, **overrides) -> SweepResult:
    """Run every case of a scenario's ``[sweep]`` table.

    Parameters
    ----------
    scenario : Scenario, path or dict
        The swept scenario (:func:`load_scenario` is applied). Without a ``[sweep]`` table it
        is one case with no swept key.
    batch : bool or None, default None
        None: one call of :func:`flexarm.simulate_batch` (the cases in parallel on the compiled
        path) when every case allows it, else a loop over :meth:`Scenario.run`. True: the
        batch or a ValueError saying why not. False: the loop.
    on_case : callable, optional
        Called as ``on_case(i, n_cases)`` when case ``i`` is done (for a progress bar; the
        cases of a chunk together, when the chunk is done).
    store : str or Path, optional
        A study store (:mod:`flexarm.scenario.store`, a Zarr v3 folder): every chunk's table
        rows are written to it as the chunk completes (its completion recorded after its rows),
        and the result's table is read back from it. Without ``resume`` the path must not exist.
    resume : bool, default False
        With ``store``: continue the study in it, skipping the chunks already complete (a study
        stopped at any moment -- Ctrl-C, ``kill -9``, a worker lost -- loses at most the chunks
        in flight); refused (:class:`~flexarm.scenario.store.StoreError`) when the store holds
        another study. The result equals an uninterrupted run's, every case exactly once.
    dask : int, str or distributed.Client, optional
        Run the chunks on Dask (:class:`~flexarm.scenario.distributed.DaskRunner`): N starts a
        ``LocalCluster`` of N worker processes, a string is a scheduler address, a Client is
        used as it is. Each chunk is one compiled batch on one worker; the numbers equal the
        local run's bitwise (every case is integrated on its own, whatever the chunk).
    chunk_size : int, optional
        Cases per chunk (default :func:`default_chunk_size`; a resumed store keeps its own).
    on_chunk : callable, optional
        Called as ``on_chunk(done, n_cases)`` after every chunk (``done``: cases complete so far,
        including those found in a resumed store) and once before the first chunk.
    keep_results : bool, optional
        Keep every case's :class:`~flexarm.SimulationResult` (time series) in
        :attr:`SweepResult.results`. Default: True without ``store`` and ``dask``, False with
        either (memory then stays bounded by one chunk per process, whatever the number of cases;
        :attr:`SweepResult.rows` holds the table).
    **overrides
        As in :meth:`Scenario.run`, applied to the base case before the sweep (``t_end=0.3``,
        ``**{"tip.mass": 1.0}``, ...; a swept key cannot be overridden), or keywords of
        :func:`flexarm.simulate` passed to every case (``max_step``, ``t_start``, ``progress``,
        ``backend``, ...; the batch takes ``max_step``, ``t_start`` and backend "auto"/"fast",
        any other sends the sweep to the loop).

    Returns
    -------
    SweepResult
        Ctrl-C (KeyboardInterrupt) during the runs does not lose the cases that finished: the
        result holds them, with ``interrupted = True`` (the batch runs in chunks of cases for
        this, each chunk one :func:`flexarm.simulate_batch` call on one shared output grid).

    Notes
    -----
    The batch needs, for every case, the compiled path (method DOP853, drives it takes --
    every scenario profile does -- and a scalar atol); and, shared by all cases:
    ``model.n_modes``, ``simulation.dynamic_modes``, ``rtol``, ``atol``,
    ``max_deflection_ratio``, ``output_step`` and one form of the initial deflection
    (``initial.tip_deflection`` or ``initial.q``). Its results equal those of
    :meth:`Scenario.run` per case to the integration tolerance, on the same output grid --
    except when the cases have different ``t_end`` and no ``simulation.output_step``: they then
    share the step (max t_end - t_start)/1000 where a single run would take (t_end -
    t_start)/1000 (give ``output_step`` for identical grids). Every case's initial state is
    checked before anything is integrated.

    Raises
    ------
    ScenarioError
        An invalid override, or a case that :func:`flexarm.simulate` rejects before
        integrating (key ``sweep``, the message names the case and its values).
    """
    from .casetable import CaseTable

    lazy = isinstance(scenario, CaseTable)
    sc = scenario if lazy else load_scenario(scenario)
    changes, passthrough = split_overrides(overrides)
    if changes and lazy:
        raise ValueError(f"run_sweep(CaseTable): scenario keys ({', '.join(changes)}) go into the table's base")
    if changes:
        swept = [k for k in (sc.sweep or {}) if k != "mode"]
        for key in changes:
            for k in swept:
                if covers(k, key) or covers(key, k):
                    raise ScenarioError(f"sweep.{k}", f"is swept: it cannot also be overridden (by {key})",
                                        str(sc.source) if sc.source else None)
        sc = sc.replace(changes)
    wall0 = time.perf_counter()
    t_start = float(passthrough.get("t_start", 0.0))
    source = str(sc.source) if sc.source else None
    if lazy:  # built and checked chunk by chunk (_lazy_chunk); the rules from the first cases
        n = len(sc)
        params, scenarios = [], []
        probe = sc.chunk(0, min(n, 16))[1]
    else:
        cases = sc.cases()
        params = [p for p, _ in cases]
        scenarios = [c for _, c in cases]
        n = len(cases)
        _check_initial(0, params, scenarios, t_start, source)
        probe = scenarios
    if batch is False:
        reason = "batch=False"
    else:
        reason = _batch_obstacle(probe, passthrough)
    if batch is True and reason is not None:
        raise ValueError(f"run_sweep(batch=True): the cases cannot run as one batch: {reason}")
    backend = "batch" if reason is None else "loop"
    step = None
    if reason is None:
        step = _shared_output_step(scenarios, t_start) if not lazy else _table_output_step(sc, t_start)
    keep = (store is None and dask is None) if keep_results is None else bool(keep_results)
    size = chunk_size
    if size is None:
        workers = dask if isinstance(dask, int) and not isinstance(dask, bool) else (2 if dask is not None else 1)
        size = default_chunk_size(n, workers, probe[0], t_start, step)
    elif isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
        raise ValueError(f"chunk_size must be an integer >= 1, got {size!r}")
    st = None
    if store is not None:
        from .store import StudyStore, study_identity

        run_kw = {**passthrough, "backend": backend}
        st = StudyStore.open(store, identity=study_identity(sc.data, run_kw, SweepResult.COLUMNS), n_cases=n,
                             chunk_size=int(size), columns=SweepResult.COLUMNS, resume=resume, keys=_swept_keys(sc),
                             description=sc.title)
        size = st.chunk_size
    elif resume:
        raise ValueError("run_sweep(resume=True) needs store=PATH (the study store to resume)")
    bounds = [(lo, min(lo + size, n)) for lo in range(0, n, size)]
    done = st.complete_chunks() if st is not None else set()
    todo = [j for j in range(len(bounds)) if j not in done]
    n_done = sum(bounds[j][1] - bounds[j][0] for j in done)
    rows_of, results_of = {}, {}
    interrupted = False
    if on_chunk is not None:
        on_chunk(n_done, n)

    def tasks():  # (lazily: a CaseTable's chunk is built when it is submitted)
        for j in todo:
            lo, hi = bounds[j]
            if lazy:
                ps, cs = _lazy_chunk(sc, lo, hi, passthrough, t_start, backend, source)
            else:
                ps, cs = params[lo:hi], scenarios[lo:hi]
            yield j, (lo, ps, cs, passthrough, t_start, step, backend, keep, source)

    try:
        if dask is None:
            finished = ((j, run_chunk(*args)) for j, args in tasks())
            runner = None
        else:
            from .distributed import DaskRunner

            runner = DaskRunner(dask, warmup=(run_chunk, (0, [{}], probe[:1], passthrough, t_start, step, backend,
                                                            False, source)))
            runner.__enter__()
            finished = runner.run(run_chunk, tasks())
        try:
            for j, (rows, res) in finished:
                lo, hi = bounds[j]
                partial = len(rows["case"]) < hi - lo or bool(np.any(rows["status"] == 2))
                if st is not None and not partial:
                    st.write_chunk(j, rows)  # (a chunk cut short by Ctrl-C is not complete: redone on resume)
                if st is None or keep:
                    rows_of[j] = rows
                if keep:
                    results_of[j] = res
                n_done += len(rows["case"])
                if on_case is not None:
                    for i in rows["case"]:
                        on_case(int(i), n)
                if partial:
                    interrupted = True
                    break
                if on_chunk is not None:
                    on_chunk(n_done, n)
        finally:
            if runner is not None:
                runner.__exit__(None, None, None)
    except KeyboardInterrupt:
        interrupted = True
    if st is not None and not keep:
        complete = sorted(st.complete_chunks()) if interrupted else None
        rows = st.read() if complete is None else st.read_chunks(complete)
        results = None
    else:
        order = sorted(rows_of)
        rows = _concat_rows([rows_of[j] for j in order])
        results = [r for j in order for r in results_of[j]] if keep else None
    if lazy:  # the params of the rows only; no scenario is kept
        params = {int(i): sc.params(int(i)) for i in rows["case"]}
        params = [params.get(i) for i in range(n)]
    return SweepResult(sc, params, scenarios, results, backend, reason, time.perf_counter() - wall0,
                       interrupted=interrupted, n_planned=n, rows=rows, store=st)


def _check_initial(lo, params, scenarios, t_start, source):
    """simulate's own checks of every case's initial state, before anything is integrated."""
    for i, case in enumerate(scenarios):
        try:
            check_initial_state(case.model(), *case.drives(), **_initial_kwargs(case, t_start))
        except ValueError as exc:
            raise _case_failure(lo + i, params[i], exc, source) from exc


def _lazy_chunk(table, lo, hi, passthrough, t_start, backend, source):
    """A CaseTable's cases lo..hi-1, validated and checked as the eager cases are at the start."""
    params, cases = table.chunk(lo, hi)
    _check_initial(lo, params, cases, t_start, source)
    if backend == "batch":
        why = _batch_obstacle(cases, passthrough)
        if why is not None:
            raise ScenarioError("sweep", f"cases {lo}..{hi - 1} cannot run in the batch of the first cases: {why} "
                                         f"(run_sweep(..., batch=False) runs them one by one)", source)
    return params, cases


def _table_output_step(table, t_start: float) -> float:
    """:func:`_shared_output_step` of a CaseTable (its largest t_end from the column, not the cases)."""
    kw = table.base.simulate_kwargs()
    if kw.get("output_step") is not None and "simulation.output_step" not in table.keys:
        return kw["output_step"]
    return (table.max_t_end() - t_start) / DEFAULTS["output_points"]


def _swept_keys(sc) -> list:
    """The swept keys of a scenario's ``[sweep]`` table (in order)."""
    return [k for k in (sc.sweep or {}) if k != "mode"]


def _concat_rows(parts: list) -> dict:
    names = ["case", *SweepResult.COLUMNS]
    if not parts:
        return {name: np.empty(0, dtype=object if name == "message" else float) for name in names}
    return {name: np.concatenate([p[name] for p in parts]) for name in names}


#: the memory a chunk may take for its output rows [bytes] (the batch's arrays and the results)
CHUNK_BYTES = 64 * 2 ** 20


def default_chunk_size(n: int, workers: int = 1, case=None, t_start: float = 0.0, step=None) -> int:
    """Cases per chunk: about 8 chunks per worker (Ctrl-C is seen between chunks and loses at most
    the current one; the workers stay busy to the end), at least 16 cases (the cores stay busy),
    and at most what keeps a chunk's output rows within :data:`CHUNK_BYTES` (estimated from
    ``case``: its output rows x 2 (state, rates, work, loads) x 8 bytes, twice)."""
    size = max(16, math.ceil(n / (8 * max(1, workers))))
    if case is not None:
        kw = case.simulate_kwargs()
        step = kw.get("output_step", step)
        if step:
            rows = (kw["t_end"] - t_start) / step + 2
            per_case = rows * (2 * (case.model().n_modes + 2) + 4) * 8 * 2
            size = min(size, max(1, int(CHUNK_BYTES // per_case)))
    return max(1, min(size, n))


def run_chunk(lo, params, cases, passthrough, t_start, step, backend, keep, source):
    """Run one chunk of cases (``lo`` the index of its first): one :func:`flexarm.simulate_batch`
    call (``backend == "batch"``) or :meth:`Scenario.run` case after case (``"loop"``; Ctrl-C
    stops it and returns the cases finished: fewer rows than cases tell the caller). Returns ``(rows, results)``: :func:`chunk_rows` and the results
    (None unless ``keep``). Module level: a Dask task pickles it by reference."""
    if backend == "batch":
        results = _run_batch(cases, passthrough, t_start, step)
    else:
        results = []
        try:
            for i, case in enumerate(cases):
                res = _run_case(lo + i, params[i], case, passthrough, source)
                results.append(res)
                if res.status == 2:
                    break
        except KeyboardInterrupt:  # between two cases: the chunk so far (shorter: the sweep stops)
            pass
    return chunk_rows(lo, results), (results if keep else None)


# ----------------------------------------------------------------------------- the batch
#: the simulate keywords the batch takes (any other sends the sweep to the loop)
_BATCH_KEYWORDS = ("max_step", "t_start")
#: the scenario keys every case of the batch shares (simulate_batch takes one value)
_SHARED = (("simulation.rtol", "rtol"), ("simulation.atol", "atol"),
           ("simulation.max_deflection_ratio", "max_deflection_ratio"), ("simulation.output_step", "output_step"),
           ("the number of dynamic modes (simulation.dynamic_modes)", "dynamic_modes"),
           ("simulation.max_steps", "max_steps"))


def _initial_kwargs(case, t_start: float) -> dict:
    """The initial-state keywords of one case, for :func:`check_initial_state`."""
    kw = case.simulate_kwargs()
    names = ("q0", "q_rate0", "tip_deflection", "min_length", "max_deflection_ratio", "dynamic_modes", "start")
    return dict(t_start=t_start, **{name: kw[name] for name in names if name in kw})


def _batch_obstacle(cases: list, passthrough: dict) -> str | None:
    """Why the cases cannot run together in :func:`flexarm.simulate_batch` (None: they can)."""
    for name, value in passthrough.items():
        if name == "backend":
            if value not in ("auto", "fast"):
                return f"backend={value!r}"
        elif name not in _BATCH_KEYWORDS:
            return f"simulate keyword {name!r}"
    kws = [c.simulate_kwargs() for c in cases]
    why = [compiled_path_obstacle(*c.drives(), method=kw.get("method", DEFAULTS["method"]), progress=None,
                                  atol=kw.get("atol", DEFAULTS["atol"])) for c, kw in zip(cases, kws)]
    for i, reason in enumerate(why):
        if reason is not None:  # (numba missing: every case says so, no case to name)
            return reason if all(w == reason for w in why) else f"case {i}: {reason}"
    if any("max_wall_time" in kw for kw in kws):
        return "simulation.max_wall_time (the batch has no wall-time cap)"
    if any("q0" in kw for kw in kws) and any("tip_deflection" in kw for kw in kws):
        return "the cases mix initial.tip_deflection and initial.q (the batch takes one form)"
    shared = {"model.n_modes": [c.model().n_modes for c in cases]}
    shared.update({key: [kw.get(name, DEFAULTS[name]) for kw in kws] for key, name in _SHARED})
    for name, values in shared.items():
        if any(v != values[0] for v in values):
            return f"{name} differs between cases (the batch shares it)"
    return None


def _shared_output_step(cases: list, t_start: float) -> float:
    """The output step every chunk of the batch shares: simulate_batch's own default over all
    cases ((max t_end - t_start)/output_points) unless the scenarios give one."""
    kw = cases[0].simulate_kwargs()
    if kw.get("output_step") is not None:
        return kw["output_step"]
    t_max = max(c.simulate_kwargs()["t_end"] for c in cases)
    return (t_max - t_start) / DEFAULTS["output_points"]


def _run_batch(cases: list, passthrough: dict, t_start: float, step=None) -> list:
    """The cases in one :func:`flexarm.simulate_batch` call (:func:`_batch_obstacle` said yes)."""
    from ..fast import simulate_batch

    kws = [c.simulate_kwargs() for c in cases]
    k = cases[0].model().n_modes
    initial = {}
    if any("q0" in kw for kw in kws):  # (a case without initial.q starts from q = 0)
        initial["q0"] = np.array([kw.get("q0", np.zeros(k)) for kw in kws], dtype=float)
    elif any("tip_deflection" in kw for kw in kws):
        initial["tip_deflection"] = [kw.get("tip_deflection") for kw in kws]
    if any("q_rate0" in kw for kw in kws):
        initial["q_rate0"] = np.array([kw.get("q_rate0", np.zeros(k)) for kw in kws], dtype=float)
    first = kws[0]
    return simulate_batch(
        [c.model() for c in cases], [c.drives()[0] for c in cases], [c.drives()[1] for c in cases],
        [kw["t_end"] for kw in kws], t_start=t_start, **initial,
        output_step=first.get("output_step", DEFAULTS["output_step"]) if step is None else step,
        rtol=first.get("rtol", DEFAULTS["rtol"]),
        atol=first.get("atol", DEFAULTS["atol"]), max_step=passthrough.get("max_step", DEFAULTS["max_step"]),
        min_length=[kw.get("min_length") for kw in kws],
        max_deflection_ratio=first.get("max_deflection_ratio", DEFAULTS["max_deflection_ratio"]),
        dynamic_modes=first.get("dynamic_modes", DEFAULTS["dynamic_modes"]),
        max_steps=first.get("max_steps", DEFAULTS["max_steps"]),
        start=[kw.get("start", "auto") for kw in kws])


# ----------------------------------------------------------------------------- the loop
def _run_case(i, params, case, passthrough, source) -> SimulationResult:
    try:
        return case.run(**passthrough)
    except ScenarioError:
        raise
    except ValueError as exc:
        raise _case_failure(i, params, exc, source) from exc


def _case_failure(i, params, exc: ValueError, source) -> ScenarioError:
    """A case that :func:`flexarm.simulate` rejects, as a ScenarioError naming the case (and
    the file, ``source``)."""
    where = ", ".join(f"{k} = {format_value(v)}" for k, v in params.items())
    return ScenarioError("sweep", f"case {i} ({where}): {exc}", source)
