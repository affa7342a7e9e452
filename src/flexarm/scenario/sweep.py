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

__all__ = ["SweepResult", "run_sweep"]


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
                 n_planned=None):
        self.scenario = scenario
        sweep = scenario.sweep or {"mode": "grid"}
        self.mode = sweep["mode"]
        self.keys = [k for k in sweep if k != "mode"]
        n = len(results)
        self.params, self.scenarios, self.results = list(params)[:n], list(scenarios)[:n], results
        self.backend, self.reason, self.wall_time = backend, reason, wall_time
        self.interrupted = bool(interrupted)
        self.n_planned = len(params) if n_planned is None else n_planned

    def __len__(self):
        return len(self.results)

    def __iter__(self):
        return iter(zip(self.params, self.results))

    def __getitem__(self, i):
        return self.params[i], self.results[i]

    @property
    def stopped(self) -> list[int]:
        """Indices of the cases that stopped early (status != 0)."""
        return [i for i, r in enumerate(self.results) if r.status != 0]

    @property
    def success(self) -> bool:
        """Whether every case reached its t_end."""
        return not self.stopped

    def table(self) -> list[dict]:
        """One row (a dict) per case: ``case`` (index), the swept keys, ``status``, ``message``,
        ``final_time`` [s], ``max_abs_tip_deflection`` [m] (max |u(L, t)| over the output
        grid), ``final_tip_deflection`` [m], ``max_abs_force`` [N] (prismatic joint),
        ``max_abs_torque`` [N m] (revolute joint), ``final_length`` [m] and ``nfev``. A case that
        stopped early gives the values up to its stop (NaN if it has no output point)."""
        def peak(x):
            return float(np.max(np.abs(x))) if len(x) else math.nan

        def last(x):
            return float(x[-1]) if len(x) else math.nan

        rows = []
        for i, (params, res) in enumerate(self):
            tip = res.tip_deflection
            row = {"case": i, **params}
            row.update(status=res.status, message=res.message, final_time=last(res.t),
                       max_abs_tip_deflection=peak(tip), final_tip_deflection=last(tip),
                       max_abs_force=peak(res.force), max_abs_torque=peak(res.torque),
                       final_length=last(res.length), nfev=res.nfev)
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


def run_sweep(scenario, *, batch=None, on_case=None, **overrides) -> SweepResult:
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
        Called as ``on_case(i, n_cases)`` when case ``i`` is done (for a progress bar).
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
    sc = load_scenario(scenario)
    changes, passthrough = split_overrides(overrides)
    if changes:
        swept = [k for k in (sc.sweep or {}) if k != "mode"]
        for key in changes:
            for k in swept:
                if covers(k, key) or covers(key, k):
                    raise ScenarioError(f"sweep.{k}", f"is swept: it cannot also be overridden (by {key})",
                                        str(sc.source) if sc.source else None)
        sc = sc.replace(changes)
    wall0 = time.perf_counter()
    cases = sc.cases()
    params = [p for p, _ in cases]
    scenarios = [c for _, c in cases]
    n = len(cases)
    t_start = float(passthrough.get("t_start", 0.0))
    for i, case in enumerate(scenarios):  # simulate's own checks, before anything is integrated
        try:
            check_initial_state(case.model(), *case.drives(), **_initial_kwargs(case, t_start))
        except ValueError as exc:
            raise _case_failure(i, params[i], exc, sc) from exc
    if batch is False:
        reason = "batch=False"
    else:
        reason = _batch_obstacle(scenarios, passthrough)
    if batch is True and reason is not None:
        raise ValueError(f"run_sweep(batch=True): the cases cannot run as one batch: {reason}")
    results: list = []
    interrupted = False
    try:
        if reason is None:
            backend = "batch"
            step = _shared_output_step(scenarios, t_start)
            for lo in range(0, n, _chunk_size(n)):
                chunk = scenarios[lo:lo + _chunk_size(n)]
                done = _run_batch(chunk, passthrough, t_start, step)
                results.extend(done)
                if on_case is not None:
                    for i in range(lo, lo + len(done)):
                        on_case(i, n)
                if any(r.status == 2 for r in done):
                    interrupted = True
                    break
        else:
            backend = "loop"
            for i in range(n):
                res = _run_case(i, params[i], scenarios[i], passthrough, sc)
                results.append(res)
                if on_case is not None:
                    on_case(i, n)
                if res.status == 2:  # the run saw Ctrl-C: it kept its rows; the sweep stops here
                    interrupted = True
                    break
    except KeyboardInterrupt:
        interrupted = True
    return SweepResult(sc, params, scenarios, results, backend, reason, time.perf_counter() - wall0,
                       interrupted=interrupted, n_planned=n)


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
    if any(c.control is not None for c in cases):
        return "the [control] table (a sampled controller runs in Python between samples)"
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


def _chunk_size(n: int) -> int:
    """Cases per :func:`flexarm.simulate_batch` call: about 8 chunks (Ctrl-C is seen between
    them and loses at most the current one), at least 16 cases (the cores stay busy)."""
    return max(16, math.ceil(n / 8))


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
def _run_case(i, params, case, passthrough, sweep) -> SimulationResult:
    try:
        return case.run(**passthrough)
    except ScenarioError:
        raise
    except ValueError as exc:
        raise _case_failure(i, params, exc, sweep) from exc


def _case_failure(i, params, exc: ValueError, sweep) -> ScenarioError:
    """A case that :func:`flexarm.simulate` rejects, as a ScenarioError naming the case."""
    where = ", ".join(f"{k} = {format_value(v)}" for k, v in params.items())
    return ScenarioError("sweep", f"case {i} ({where}): {exc}", str(sweep.source) if sweep.source else None)
