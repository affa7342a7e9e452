"""``simulate()``: integrate the k+2 equations of motion with either drive type per joint.

Feels like :func:`scipy.integrate.solve_ivp` (whose solver classes it steps), with two
differences that matter for this problem:

* the defaults are tight (``rtol = 1e-9``, ``atol = 1e-12``): SciPy's ``rtol = 1e-3`` is far
  too loose for millimetre vibrations riding on metres of rigid motion;
* leaving the valid domain (L below ``min_length`` or above Lt, a tip deflection beyond the
  small-deflection range) is a terminal event with a message, and the result keeps every
  output computed up to that point, as it does on a step failure or Ctrl-C.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from . import drives as _drives
from .dynamics import Assembler
from .model import Model, _check_real
from .results import SimulationResult

__all__ = ["simulate", "METHODS", "initial_state", "select_dynamic_modes", "DEFAULT_MIN_LENGTH_RATIO", "DEFAULT_MAX_DEFLECTION_RATIO"]

#: default smallest free length as a fraction of Lt (the modal frequencies grow as L^-2)
DEFAULT_MIN_LENGTH_RATIO = 0.05
#: default largest |u(L)| / L before the small-deflection assumption is declared violated
DEFAULT_MAX_DEFLECTION_RATIO = 0.25

#: integration methods: SciPy's OdeSolver classes of the same names (imported on first use)
METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")
#: the methods that use a Jacobian: they get the analytic one (:func:`flexarm.jacobian.rhs_jacobian`)
#: whenever all modes are dynamic (SciPy's finite differences otherwise)
IMPLICIT_METHODS = ("Radau", "BDF", "LSODA")


def _solver_class(name):
    import scipy.integrate

    return getattr(scipy.integrate, name)


def _as_drive(value, name):
    if isinstance(value, _drives.Drive):
        return value
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return _drives.Constant(float(value))
    if callable(value):
        return _drives.UserProfile(value)
    raise ValueError(f"{name} must be a drive (flexarm.drives), a number or a callable, got {value!r}")


class _System:
    """Per-call data: the model, the two drives and index sets, the ODE right-hand side.

    ODE state y = [s_r, sdot_r, W, D] with s_r = [L, theta, q_1..q_nd] the integrated
    coordinates (nd = ``dynamic_modes``, all k modes by default), W = work of F and T [J],
    D = energy dissipated by damping [J]. W and D are integrated with the state so the energy
    balance h(t) - h(0) = W - D closes to the integration tolerance.
    For a prescribed joint the profile's exact position/rate/acceleration replace the
    integrated components wherever the equations are evaluated.

    Quasi-static modes (nd < k, :func:`select_dynamic_modes`): the modes nd+1..k keep their
    stiffness but lose their inertia and rates (q_ddot_h = q_dot_h = 0). Their rows of the
    equations of motion become algebraic, r_h(q_h) = (Q - b - Mt sddot)_h = 0, and are
    solved at every evaluation by the fixed-point iteration q_h <- q_h + r_h / omega_h^2
    (omega_h the clamped-free frequencies at the current L, eq 43) to a relative 1e-13:
    the mode-acceleration method.
    """

    def __init__(self, model: Model, length, angle, dynamic_modes=None):
        self.model = model
        self.drives = (length, angle)
        n = model.n_dof
        k = model.n_modes
        self.n = n
        nd = k if dynamic_modes is None else int(dynamic_modes)
        self.nd = nd
        self.nr = nr = 2 + nd
        self.quasi_static = nd < k
        self.known = np.array([j for j in (0, 1) if self.drives[j].prescribed], dtype=int)
        self.free_joints = [j for j in (0, 1) if not self.drives[j].prescribed]
        self.unknown = np.array(self.free_joints + list(range(2, nr)), dtype=int)
        self.hidden = np.arange(nr, n)
        self.ix_uu = np.ix_(self.unknown, self.unknown)
        self.ix_uk = np.ix_(self.unknown, self.known)
        self.L_floor = 1e-6 * model.total_length
        self.assemble = Assembler(model)
        self.free_drives = [(j, self.drives[j]) for j in self.free_joints]
        self.has_known = self.known.size > 0
        self.damped = model.damped
        # omega_h^2 L^4 [m^4/s^2] of the quasi-static modes (eq 43)
        self.stiffness_l4 = (model.integrals.eps[nd:] ** 4 * model.flexural_rigidity / model.mass_per_length)

    def reduce(self, y_full):
        """The ODE state of this system from a full state [s, sdot, W, D]."""
        return reduce_state(y_full, self.n, self.nr)

    def joint_state(self, t, y):
        n, nr = self.n, self.nr
        s = np.zeros(n)
        sdot = np.zeros(n)
        s[:nr] = y[:nr]
        sdot[:nr] = y[nr:2 * nr]
        acc = np.zeros(2)
        for j in self.known:
            s[j], sdot[j], acc[j] = self.drives[j].evaluate(t)
        # a step may probe a little past a terminal event (L -> 0); keep the equations finite
        if s[0] < self.L_floor:
            s[0] = self.L_floor
        return s, sdot, acc

    def _solve(self, t, s, sdot, acc):
        Mt, b = self.assemble(s, sdot)
        Q = np.zeros(2)
        for j, d in self.free_drives:
            Q[j] = d.value(t, s, sdot)
        rhs = -b
        rhs[:2] += Q
        sddot = np.zeros(self.n)
        U = self.unknown
        if self.has_known or self.quasi_static:
            K = self.known
            sddot[K] = acc[K]
            sddot[U] = np.linalg.solve(Mt[self.ix_uu], rhs[U] - Mt[self.ix_uk] @ acc[K])
        else:
            sddot[U] = np.linalg.solve(Mt, rhs)
        return Mt, b, rhs, sddot, Q

    def accelerations(self, t, s, sdot, acc):
        """sddot and joint loads Q = (F, T) at one state; with quasi-static modes, also
        solves for their coordinates and writes them into ``s`` (in place)."""
        if not self.quasi_static:
            Mt, b, rhs, sddot, Q = self._solve(t, s, sdot, acc)
        else:
            H = self.hidden
            kappa = self.stiffness_l4 / s[0] ** 4
            s[H] = 0.0
            for _ in range(60):
                Mt, b, rhs, sddot, Q = self._solve(t, s, sdot, acc)
                dq = (rhs[H] - Mt[H] @ sddot) / kappa
                if np.max(np.abs(dq)) <= 1e-13 * max(np.max(np.abs(s[2:])), 1e-300):
                    break
                s[H] += dq
            else:
                raise FloatingPointError("the quasi-static modes did not converge (a quasi-static mode is not "
                                         "stiff here: raise dynamic_modes)")
        K = self.known
        if K.size:
            Q[K] = Mt[K] @ sddot + b[K]
        return sddot, Q

    def definite(self, t, y) -> bool:
        """Whether the solved block of Mt is positive definite at y (a Cholesky test).

        The second-order energies can lose definiteness far outside the small-deflection
        domain (a free hub with Jh ~ 0, a tip mass much heavier than the free part, large
        high-mode slopes; docs/theory.md): the equations are then ill-posed."""
        s, sdot, acc = self.joint_state(t, y)
        if self.quasi_static:
            try:
                self.accelerations(t, s, sdot, acc)
            except (np.linalg.LinAlgError, FloatingPointError):
                return False
        Mt, _ = self.assemble(s, sdot)
        try:
            np.linalg.cholesky(Mt[self.ix_uu] if (self.has_known or self.quasi_static) else Mt)
        except np.linalg.LinAlgError:
            return False
        return True

    def rhs(self, t, y):
        s, sdot, acc = self.joint_state(t, y)
        sddot, Q = self.accelerations(t, s, sdot, acc)
        nr = self.nr
        out = np.empty_like(y)
        out[:nr] = sdot[:nr]
        out[nr: 2 * nr] = sddot[:nr]
        out[-2] = Q[0] * sdot[0] + Q[1] * sdot[1]
        out[-1] = self.assemble.dissipation(s, sdot) if self.damped else 0.0
        return out


#: auto selection (:func:`select_dynamic_modes`): modes up to this multiple of omega_1 stay dynamic
AUTO_DYNAMIC_RATIO = 50.0
#: ... and quasi-static modes are used only if they shorten the explicit step by at least this factor
AUTO_STIFFNESS_GAIN = 10.0


def select_dynamic_modes(model: Model, dynamic_modes="auto") -> int:
    """The number nd of modes integrated dynamically; modes nd+1..k are quasi-static.

    ``"all"`` (or None) integrates every mode; an int 1 <= nd <= k is taken as given.
    ``"auto"``: an explicit integrator's step is bounded by the highest frequency,
    omega_k = eps_k^2 sqrt(EI/(rho L^4)) (eq 43), so its cost grows as eps_k^2 ~ k^2 while the
    tip response of modes far above the excitation is quasi-static. Modes with
    omega_i <= 50 omega_1 (eps_i^2 <= 50 eps_1^2, the first four clamped-free modes, at any L)
    stay dynamic, and the rest become quasi-static when that makes the problem at least 10x
    less stiff (omega_k >= 10 omega_nd, i.e. k >= 12); otherwise all modes stay dynamic.
    """
    k = model.n_modes
    if dynamic_modes is None or (isinstance(dynamic_modes, str) and dynamic_modes == "all"):
        return k
    if isinstance(dynamic_modes, str):
        if dynamic_modes != "auto":
            raise ValueError(f"dynamic_modes must be 'auto', 'all' or an int in [1, n_modes={k}], "
                             f"got {dynamic_modes!r}")
        e2 = model.integrals.eps ** 2
        nd = int(np.sum(e2 <= AUTO_DYNAMIC_RATIO * e2[0]))
        if nd < k and e2[-1] >= AUTO_STIFFNESS_GAIN * e2[nd - 1]:
            return nd
        return k
    if isinstance(dynamic_modes, bool) or not isinstance(dynamic_modes, (int, np.integer)) \
            or not 1 <= dynamic_modes <= k:
        raise ValueError(f"dynamic_modes must be 'auto', 'all' or an int in [1, n_modes={k}], got {dynamic_modes!r}")
    return int(dynamic_modes)


def reduce_state(y_full, n: int, nr: int) -> np.ndarray:
    """[s_r, sdot_r, W, D] of the first nr of n coordinates from a full state [s, sdot, W, D]
    (the ODE state with quasi-static modes, which are not integrated)."""
    return np.concatenate([y_full[:nr], y_full[n:n + nr], y_full[2 * n:]])


def initial_state(model: Model, length, angle, *, q0=None, q_rate0=None, tip_deflection=None,
                  t0: float = 0.0) -> np.ndarray:
    """ODE state y0 = [s0, sdot0, 0, 0] consistent with the drives at t0.

    Modal coordinates come from a static tip deflection D (eqs 47-48) or from ``q0``
    (default zero). ``q_rate0`` defaults to zero: the modal rates vanish, which is *not* a
    deflection at rest when L_dot != 0, since du/dt = sum(Y_i qdot_i + (L_dot/L) g_i q_i /
    sqrt(rho L)) (eq 12) and the shape itself stretches with the length.
    """
    length = _as_drive(length, "length")
    angle = _as_drive(angle, "angle")
    k = model.n_modes
    vals = []
    for d in (length, angle):
        if d.prescribed:
            p, v, _ = d.evaluate(t0)
        else:
            p, v = d.initial, d.rate
        vals.append((p, v))
    (L0, Ld0), (th0, thd0) = vals
    model.check_length(L0, "initial length")
    if tip_deflection is not None and q0 is not None:
        raise ValueError("give either tip_deflection or q0, not both")
    if tip_deflection is not None:
        q = model.static_modal_coordinates(L0, tip_deflection)
    elif q0 is not None:
        q = _vector("q0", q0, k)
    else:
        q = np.zeros(k)
    qd = np.zeros(k) if q_rate0 is None else _vector("q_rate0", q_rate0, k)
    return np.concatenate([[L0, th0], q, [Ld0, thd0], qd, [0.0, 0.0]])


def _vector(name, value, k):
    arr = np.asarray(value, dtype=float).ravel()
    if arr.size != k:
        raise ValueError(f"{name} must have n_modes = {k} entries, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr!r}")
    return arr


def _text_progress(t, t0, t_end):
    frac = (t - t0) / (t_end - t0) if t_end > t0 else 1.0
    bar = int(30 * frac)
    sys.stderr.write(f"\r[{'#' * bar}{'.' * (30 - bar)}] {100 * frac:5.1f}%  t = {t:.4g} s")
    if frac >= 1.0:
        sys.stderr.write("\n")
    sys.stderr.flush()


def simulate(model: Model, length, angle, t_end: float, *, t_start: float = 0.0,
             q0=None, q_rate0=None, tip_deflection=None, output_step=None, t_eval=None,
             method: str = "DOP853", rtol: float = 1e-9, atol=1e-12, max_step: float = np.inf,
             min_length: float | None = None, max_deflection_ratio: float = DEFAULT_MAX_DEFLECTION_RATIO,
             progress=None, backend: str = "auto", dynamic_modes="auto") -> SimulationResult:
    """Simulate the beam on its prismatic (L) and revolute (theta) joints.

    Parameters
    ----------
    model : Model
        The immutable model.
    length, angle : Drive, float or callable
        Drive of the prismatic joint (L [m]) and of the revolute joint (theta [rad]):
        a prescribed profile from :mod:`flexarm.drives`, a number (joint locked there), a
        callable ``f(t) -> (pos, vel, acc)``, or :class:`flexarm.drives.Free` for a
        force-driven joint.
    t_end : float
        Final time [s].
    t_start : float, default 0
        Initial time [s].
    q0, q_rate0 : array_like (k,), optional
        Initial modal coordinates [m kg^1/2] and rates; default zero.
    tip_deflection : float, optional
        Initial static tip deflection D [m]; q0 from eqs (47)-(48). Excludes ``q0``.
    output_step : float, optional
        Spacing of the output grid [s]; default (t_end - t_start)/1000.
    t_eval : array_like, optional
        Explicit output times (overrides ``output_step``).
    method : str, default "DOP853"
        One of ``METHODS`` (SciPy's solver classes). The implicit ones (Radau, BDF, LSODA) get
        the analytic Jacobian of :mod:`flexarm.jacobian` when all modes are dynamic.
    rtol, atol : float
        Relative and absolute tolerances (defaults 1e-9 and 1e-12; measured convergence of
        the tip deflection in ``tests/test_simulate.py``).
    max_step : float
        Largest step [s].
    min_length : float, optional
        Smallest admissible free length [m]; default 0.05 Lt. L reaching it, or reaching Lt,
        stops the run (status 1).
    max_deflection_ratio : float, default 0.25
        Stop (status 1) when |u(L)| exceeds this fraction of L: beyond it the
        small-deflection assumption (the paper's assumption 3) no longer holds.
    progress : bool or callable, optional
        True draws a text bar on stderr; a callable is called as ``progress(t, t_end)``
        after every step.
    backend : {"auto", "fast", "plain"}
        ``"fast"``: the compiled path (:mod:`flexarm.fast`: numba right-hand side and
        integrator loop; DOP853, built-in drives, no progress callback). ``"plain"``: SciPy's
        solver classes stepping a NumPy right-hand side (any drive, any method).
        ``"auto"`` (default) takes the compiled path whenever it applies.
    dynamic_modes : "auto", "all" or int, default "auto"
        How many modes are integrated dynamically; the higher ones are quasi-static (their
        inertia and rates neglected, their coordinates solved from their own equations at every
        evaluation: the mode-acceleration method, see :class:`_System`). ``"auto"`` keeps all
        modes dynamic unless the problem is stiff (k >= 12 for the clamped-free spectrum;
        :func:`select_dynamic_modes`). The quasi-static modes' rates in the result are the
        time derivative of their coordinates on the output grid (``numpy.gradient``).

    Returns
    -------
    SimulationResult
        With ``status``/``message``/``success`` as in SciPy; partial data is kept on early
        termination.
    """
    if not isinstance(model, Model):
        raise ValueError(f"model must be a flexarm.Model, got {type(model).__name__}")
    length = _as_drive(length, "length")
    angle = _as_drive(angle, "angle")
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    rtol = _check_real("rtol", rtol, positive=True)
    if np.ndim(atol) == 0:
        atol = _check_real("atol", atol, positive=True)
    t0 = float(t_start)
    t_end = float(t_end)
    if not (math.isfinite(t0) and math.isfinite(t_end) and t_end > t0):
        raise ValueError(f"t_end must be finite and > t_start = {t0}, got {t_end!r}")
    Lt = model.total_length
    if min_length is None:
        min_length = DEFAULT_MIN_LENGTH_RATIO * Lt
    else:
        min_length = _check_real("min_length", min_length, positive=True)
    if min_length >= Lt:
        raise ValueError(f"min_length must be < total_length = {Lt}, got {min_length}")
    max_deflection_ratio = _check_real("max_deflection_ratio", max_deflection_ratio, positive=True)

    y0 = initial_state(model, length, angle, q0=q0, q_rate0=q_rate0, tip_deflection=tip_deflection, t0=t0)
    if not (min_length <= y0[0] <= Lt):
        raise ValueError(f"initial length {y0[0]:g} m is outside [min_length={min_length:g}, total_length={Lt:g}] m")
    if t_eval is None:
        step = ((t_end - t0) / 1000.0 if output_step is None
                else _check_real("output_step", output_step, positive=True))
        n_out = int(math.floor((t_end - t0) / step + 1e-9))
        t_eval = np.minimum(t0 + step * np.arange(n_out + 1), t_end)  # round-off may overshoot t_end
        if t_eval[-1] < t_end - 1e-12 * max(1.0, abs(t_end)):
            t_eval = np.append(t_eval, t_end)
        else:
            t_eval[-1] = t_end
    else:
        t_eval = np.asarray(t_eval, dtype=float)
        if t_eval.ndim != 1 or t_eval.size == 0 or np.any(np.diff(t_eval) <= 0) or t_eval[0] < t0 or t_eval[-1] > t_end:
            raise ValueError("t_eval must be increasing and lie within [t_start, t_end]")

    if backend not in ("auto", "fast", "plain"):
        raise ValueError(f"backend must be 'auto', 'fast' or 'plain', got {backend!r}")
    nd = select_dynamic_modes(model, dynamic_modes)
    system = _System(model, length, angle, nd)
    n, nr = system.n, system.nr
    rho = model.mass_per_length
    tip = model.integrals.tip[:nd]
    y0 = system.reduce(y0)

    def event_values(t, y):
        # the small-deflection event watches the dynamic modes' tip deflection
        L = length.evaluate(t)[0] if length.prescribed else y[0]
        u_tip = (tip @ y[2:nr]) / math.sqrt(rho * max(L, 1e-300))
        return np.array([L - min_length, Lt - L, max_deflection_ratio * L - abs(u_tip)])

    event_text = (
        "free length reached min_length = {:.6g} m at t = {:.6g} s",
        "free length reached total_length = {:.6g} m at t = {:.6g} s (beam fully deployed)",
        "tip deflection exceeded max_deflection_ratio = {:.6g} of L at t = {:.6g} s (small-deflection limit)",
    )
    event_param = (min_length, Lt, max_deflection_ratio)
    if not system.definite(t0, y0):
        raise ValueError("the mass matrix is not positive definite at the initial state (outside the model's "
                         "validity domain: check hub_inertia, tip_mass and the initial deflection)")

    ts, ys = [], []
    i_out = 0
    if t_eval[0] == t0:
        ts.append(t0)
        ys.append(y0.copy())
        i_out = 1
    g_prev = event_values(t0, y0)
    if g_prev[2] <= 0:
        raise ValueError(
            f"initial tip deflection exceeds max_deflection_ratio = {max_deflection_ratio:g} of the initial length"
        )
    status, message, t_event = None, "", None
    if backend != "plain":
        from . import fast

        ok = fast.eligible(length, angle, method, progress, atol)
        if backend == "fast" and not ok:
            raise ValueError("backend='fast' needs numba, method='DOP853', a scalar atol, built-in drives "
                             "(Free only with a constant load) and no progress callback")
        if ok:
            out = fast.simulate_fast(model, length, angle, y0, t0, t_eval, rtol, float(atol), max_step, min_length,
                                     max_deflection_ratio, dynamic_modes=nd)
            _quasi_static_rates(out["t"], out["s"], out["sdot"], nd)
            res = SimulationResult(model=model, method=method, rtol=rtol, atol=atol, backend="fast", **out)
            res.dynamic_modes = nd
            return res

    extra = {}
    if method in IMPLICIT_METHODS and not system.quasi_static:
        from .jacobian import rhs_jacobian

        extra["jac"] = lambda t, y: rhs_jacobian(system, t, y)
    solver = _solver_class(method)(system.rhs, t0, y0, t_end, rtol=rtol, atol=atol, max_step=max_step, **extra)
    if progress is True:
        progress_fn = lambda t, te: _text_progress(t, t0, te)  # noqa: E731
    else:
        progress_fn = progress if callable(progress) else None
    wall0 = time.perf_counter()
    try:
        while status is None:
            status, message, t_event, g_prev, i_out = _advance(
                solver, event_values, event_text, event_param, g_prev, t_eval, i_out, ts, ys, progress_fn, t_end,
                system.definite)
    except KeyboardInterrupt:
        status, message = 2, STATUS_INTERRUPTED.format(ts[-1] if ts else t0)
    wall = time.perf_counter() - wall0

    # exact prescribed values, and the joint loads at the outputs (inverse dynamics)
    Y = np.array(ys).reshape(len(ts), 2 * nr + 2)
    S = np.empty((len(ts), n))
    SD = np.empty((len(ts), n))
    F = np.empty(len(ts))
    T = np.empty(len(ts))
    for i, (t, y) in enumerate(zip(ts, Y)):
        s, sdot, acc = system.joint_state(t, y)
        _, Q = system.accelerations(t, s, sdot, acc)
        S[i], SD[i] = s, sdot
        F[i], T[i] = Q
    _quasi_static_rates(np.array(ts), S, SD, nd)
    res = SimulationResult(
        model=model, t=np.array(ts), s=S, sdot=SD, work=Y[:, -2], dissipated=Y[:, -1], force=F, torque=T,
        status=status, message=message, nfev=solver.nfev, njev=getattr(solver, "njev", 0),
        nlu=getattr(solver, "nlu", 0), method=method, rtol=rtol, atol=atol, wall_time=wall,
        t_event=t_event,
    )
    res.dynamic_modes = nd
    return res


def _quasi_static_rates(t, S, SD, nd):
    """Rates of the quasi-static modes (columns 2+nd..) as d/dt of their coordinates on the
    output grid, in place (they are not integrated)."""
    if S.shape[1] > 2 + nd and len(t) > 1:
        SD[:, 2 + nd:] = np.gradient(S[:, 2 + nd:], t, axis=0, edge_order=2 if len(t) > 2 else 1)


def _advance(solver, event_values, event_text, event_param, g_prev, t_eval, i_out, ts, ys, progress_fn, t_end,
             definite):
    """One solver step: events, dense output onto the output grid, progress.

    Returns (status or None, message, t_event, g_prev, i_out); appends to ts / ys.
    """
    from scipy.optimize import brentq

    status, message, t_event = None, "", None
    try:
        msg = solver.step()
    except (np.linalg.LinAlgError, FloatingPointError) as exc:
        return -1, f"integration failed at t = {solver.t:.6g} s: {exc}", None, g_prev, i_out
    if solver.status == "failed":
        return -1, f"integration failed at t = {solver.t:.6g} s: {msg}", None, g_prev, i_out
    t_new = solver.t
    if not np.all(np.isfinite(solver.y)):
        return -1, f"non-finite state at t = {t_new:.6g} s", None, g_prev, i_out
    if not definite(t_new, solver.y):
        # keep the outputs of the last valid step only
        return (1, f"mass matrix lost positive definiteness between t = {solver.t_old:.6g} and {t_new:.6g} s "
                   "(the second-order model left its validity domain)", solver.t_old, g_prev, i_out)
    sol = solver.dense_output()
    g_new = event_values(t_new, solver.y)
    crossed = np.nonzero((g_prev > 0) & (g_new <= 0))[0]
    t_stop = t_new
    if crossed.size:
        roots = []
        for e in crossed:
            fe = lambda tt, e=e: event_values(tt, sol(tt))[e]  # noqa: E731
            roots.append(brentq(fe, solver.t_old, t_new, xtol=1e-12) if fe(solver.t_old) > 0 else solver.t_old)
        e_first = int(crossed[int(np.argmin(roots))])
        t_event = t_stop = float(min(roots))
        status = 1
        message = event_text[e_first].format(event_param[e_first], t_event)
    j = i_out
    while j < t_eval.size and t_eval[j] <= t_stop:
        j += 1
    if j > i_out:
        ts.extend(t_eval[i_out:j])
        ys.extend(sol(t_eval[i_out:j]).T)
        i_out = j
    if status == 1 and (not ts or ts[-1] < t_event):
        ts.append(t_event)
        ys.append(sol(t_event))
    if progress_fn is not None:
        progress_fn(t_stop, t_end)
    if status is None and solver.status == "finished":
        status, message = 0, "The solver successfully reached the end of the integration interval."
    return status, message, t_event, g_new, i_out


STATUS_INTERRUPTED = "interrupted at t = {:.6g} s; the result holds everything computed so far"
