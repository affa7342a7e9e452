"""Shared helpers for the Exudyn reference scripts (exudyn_spinup.py, exudyn_sliding.py).

Nothing here uses flexarm: these scripts build independent, geometrically nonlinear
finite-element models (Exudyn ANCF cable elements) whose results flexarm is compared with.

Requires the PyPI wheel ``exudyn`` (developed with 1.13.6) in the interpreter that runs the
scripts; it is deliberately not a dependency of flexarm (pyproject.toml).
"""

from __future__ import annotations

import csv
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # the machine is shared: one thread

import numpy as np  # noqa: E402

import exudyn as exu  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
DATA_DIR = REPO / "tests" / "data" / "exudyn"


def implicit_settings(t_end: float, h: float, *, rho_inf: float = 0.95, tol: float = 1e-10,
                      output_period: float | None = None, max_iter: int = 25):
    """Generalized-alpha (index-3 constraints), full Newton, increment-based stopping.

    ``newton.residualMode = 1`` stops Newton on the size of the ODE2 increment (relative and
    absolute tolerance ``tol``), which does not stall at round-off on these stiff meshes like
    the default residual criterion does.  Step reduction is left on as a safety net; every
    run reports the smallest step used, so a cut is visible in the metadata.
    """
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.endTime = t_end
    ti.numberOfSteps = int(round(t_end / h))
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = rho_inf
    ti.generalizedAlpha.useIndex2Constraints = False
    ti.generalizedAlpha.useNewmark = False
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.useModifiedNewton = False
    ti.newton.residualMode = 1
    ti.newton.relativeTolerance = tol
    ti.newton.absoluteTolerance = tol
    ti.newton.maxIterations = max_iter
    ti.adaptiveStep = True
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.parallel.numberOfThreads = 1
    s.solution.file.write = False
    s.solution.sensors.writePeriod = h if output_period is None else output_period
    s.displayStatistics = False
    s.displayComputationTime = False
    return s


def solve_dynamic(mbs, settings):
    """Run the implicit solver; return a dict of solver statistics (raises on failure).

    A pre-step user function records the start time of every step, so step-size cuts (if
    the Newton safety net ever triggers) show up as ``steps_reduced`` and ``min_step``."""
    step_t = []

    def pre_step(mbs_, t):
        step_t.append(t)
        return True

    mbs.SetPreStepUserFunction(pre_step)
    solver = exu.MainSolverImplicitSecondOrder()
    t0 = time.perf_counter()
    ok = solver.SolveSystem(mbs, settings)
    wall = time.perf_counter() - t0
    it = solver.it
    stats = {
        "success": bool(ok),
        "wall_time_s": round(wall, 2),
        "steps": int(it.currentStepIndex),
        "newton_iterations": int(it.newtonStepsCount),
        "jacobians": int(it.newtonJacobiCount),
        "end_time": float(it.currentTime),
    }
    h_nom = settings.timeIntegration.endTime / settings.timeIntegration.numberOfSteps
    dt = np.diff(np.asarray(step_t + [float(it.currentTime)]))
    dt = dt[dt > 0]
    stats["min_step"] = float(dt.min()) if len(dt) else None
    stats["steps_reduced"] = int(np.sum(dt < 0.999 * h_nom))
    if not ok:
        raise RuntimeError(f"Exudyn solver failed: {solver.GetErrorString()} {stats}")
    return stats


def write_csv(path: Path, header: list[str], columns: list[np.ndarray], fmt: str = "%.9g"):
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack(columns)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in data:
            w.writerow([fmt % v for v in row])


def write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        json.dump(obj, f, indent=1, default=_json_default)
        f.write("\n")


def _json_default(o):
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def resample(t: np.ndarray, y: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    return np.interp(t_new, t, y)


def peak_abs(t: np.ndarray, y: np.ndarray, t0: float = -np.inf, t1: float = np.inf):
    """Largest |y| in [t0, t1], refined with a parabola through the three samples around it."""
    m = (t >= t0) & (t <= t1)
    idx = np.flatnonzero(m)
    a = np.abs(y[idx])
    k = int(np.argmax(a))
    i = idx[k]
    val, tp = abs(y[i]), t[i]
    if 0 < k < len(idx) - 1:
        y0, y1, y2 = abs(y[i - 1]), abs(y[i]), abs(y[i + 1])
        den = y0 - 2 * y1 + y2
        if den < 0:
            d = 0.5 * (y0 - y2) / den
            val = y1 - 0.25 * (y0 - y2) * d
            tp = t[i] + d * (t[i + 1] - t[i])
    return float(val), float(tp)


def zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times of sign changes of y (linear interpolation)."""
    s = np.sign(y)
    i = np.flatnonzero(s[:-1] * s[1:] < 0)
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def local_period(t: np.ndarray, y: np.ndarray, t0: float, t1: float):
    """Local period in [t0, t1] from zero crossings z_i of y: the mean of the full periods
    z_{i+2} - z_i whose midpoints lie in the window (None if there is none).  Using
    same-direction crossings keeps this right for a signal with an offset."""
    z = zero_crossings(t, y)
    if len(z) < 3:
        return None
    p = z[2:] - z[:-2]
    mid = 0.5 * (z[2:] + z[:-2])
    m = (mid >= t0) & (mid <= t1)
    if not np.any(m):
        return None
    return float(np.mean(p[m]))


def local_half_period(t: np.ndarray, y: np.ndarray, t0: float, t1: float):
    """2 x the mean spacing z_{i+1} - z_i of consecutive zero crossings whose midpoints lie in
    [t0, t1] (None if none): the local period of a signal oscillating about zero."""
    z = zero_crossings(t, y)
    if len(z) < 2:
        return None
    mid = 0.5 * (z[1:] + z[:-1])
    m = (mid >= t0) & (mid <= t1)
    if not np.any(m):
        return None
    return float(2.0 * np.mean(np.diff(z)[m]))


def local_maxima(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """Times of the interior local maxima of y in [t0, t1] (parabolic refinement)."""
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    out = []
    for k in i:
        y0, y1, y2 = y[k - 1], y[k], y[k + 1]
        den = y0 - 2 * y1 + y2
        d = 0.5 * (y0 - y2) / den if den < 0 else 0.0
        tk = t[k] + d * (t[k + 1] - t[k])
        if t0 <= tk <= t1:
            out.append(tk)
    return np.asarray(out)


def richardson(h: list[float], f: list[float], order: float = 1.0):
    """Richardson extrapolation from the two finest (smallest h) results, assumed order p.

    Returns (extrapolated value, error estimate of the finest result = |extrap - finest|,
    observed order from the three finest results or None)."""
    h = np.asarray(h, float)
    f = np.asarray(f, float)
    o = np.argsort(h)
    h, f = h[o], f[o]
    r = h[1] / h[0]
    ext = f[0] + (f[0] - f[1]) / (r ** order - 1.0)
    p_obs = None
    if len(h) >= 3 and abs(f[0] - f[1]) > 0 and (f[1] - f[2]) / (f[0] - f[1]) > 0:
        r2 = h[2] / h[1]
        if abs(r2 - r) < 1e-9:
            p_obs = float(np.log((f[2] - f[1]) / (f[1] - f[0])) / np.log(r))
    return float(ext), float(abs(ext - f[0])), p_obs


def exudyn_version() -> str:
    return str(exu.__version__)
