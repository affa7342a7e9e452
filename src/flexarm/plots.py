"""Figures and animations from results (matplotlib, Agg backend). No physics here.

matplotlib is imported inside the functions, so ``import flexarm`` and ``flexarm --help``
never pay for it. A figure written to a file is a plain :class:`matplotlib.figure.Figure`
on an Agg canvas: pyplot (its global figure registry and backend machinery) is neither
imported nor touched, the caller's backend stays as it is, and nothing needs closing.
Without a path the figure is a pyplot one, for interactive use (``plt.show()``, notebooks).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_result", "plot_paper_figure", "animate", "plot_frequencies"]


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _figure(path, figsize):
    """A new figure: pyplot-free on an Agg canvas when it goes to ``path``, else a pyplot one."""
    if path is None:
        return _plt().figure(figsize=figsize)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path, dpi):
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


# plot_result's fixed margins (fractions of 7.5 in): room for tick labels of up to about eight
# characters on both sides (a tight layout costs a second pass over every tick label)
_RESULT_MARGINS = dict(left=0.14, right=0.86, bottom=0.075, top=0.94, hspace=0.12)


def plot_result(res, path=None, title=None):
    """Tip deflection [mm], joint motion (L [m], theta [rad]) and drive loads (F [N], T [N m])
    against time [s]. Returns the figure; writes it to ``path`` when given."""
    fig = _figure(path, (7.5, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    t = res.t
    axes[0].plot(t, res.tip_deflection * 1e3, color="C0")
    axes[0].set_ylabel("tip deflection [mm]")
    axes[0].grid(alpha=0.3)
    ax = axes[1]
    ax.plot(t, res.length, color="C1", label="L [m]")
    ax.set_ylabel("free length L [m]", color="C1")
    ax2 = ax.twinx()
    ax2.plot(t, res.angle, color="C2", label="θ [rad]")
    ax2.set_ylabel("hub angle θ [rad]", color="C2")
    ax.grid(alpha=0.3)
    ax = axes[2]
    ax.plot(t, res.force, color="C3")
    ax.set_ylabel("force F [N]", color="C3")
    ax2 = ax.twinx()
    ax2.plot(t, res.torque, color="C4")
    ax2.set_ylabel("torque T [N m]", color="C4")
    ax.set_xlabel("time [s]")
    ax.grid(alpha=0.3)
    status = "" if res.success else f"  (stopped: {res.message})"
    fig.suptitle((title or "flexarm simulation") + status, fontsize=10)
    fig.subplots_adjust(**_RESULT_MARGINS)
    return _save(fig, path, 110)


def _figure_worker() -> int:
    """``flexarm run``'s figure helper process (:class:`flexarm.cli._FigureWorker`): import
    matplotlib, then read one pickled job (curves, path, title) from stdin, draw it and say so
    on stdout."""
    import pickle
    import sys
    from types import SimpleNamespace

    import matplotlib.backends.backend_agg  # noqa: F401 - the imports are the point: before the job arrives
    import matplotlib.figure  # noqa: F401

    data = sys.stdin.buffer.read()
    if not data:  # the command ended without a figure to draw
        return 0
    job = pickle.loads(data)
    plot_result(SimpleNamespace(**job["res"]), job["path"], title=job["title"])
    sys.stdout.buffer.write(b"flexarm: figure written\n")  # flexarm.cli._WORKER_DONE
    sys.stdout.flush()
    return 0


def plot_paper_figure(figure, results, path=None):
    """One of the paper's figures: tip deflection [mm] against time [s], one line per curve,
    the caption's legend words; ``results`` maps curve key -> SimulationResult."""
    fig = _figure(path, (7.0, 4.0))
    ax = fig.subplots()
    for c in figure.curves:
        r = results[c.key]
        ax.plot(r.t, r.tip_deflection * 1e3, c.style, color="k", lw=1.2 if c.style == "-" else 1.5, label=c.label)
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("Tip deflection (mm)")
    ax.set_title(f"{figure.name.replace('fig', 'Figure ')}. {figure.caption}", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path, 100)


def plot_frequencies(x, freqs, reference=None, xlabel="", path=None, title=None):
    """Frequencies [rad/s] against a parameter (Campbell-style); ``freqs`` is (n_x, k)."""
    fig = _figure(path, (6.5, 4.0))
    ax = fig.subplots()
    freqs = np.atleast_2d(freqs)
    for i in range(freqs.shape[1]):
        ax.plot(x, freqs[:, i], "-", label=f"mode {i + 1}")
    if reference is not None:
        ax.plot(x, reference, "k:", label="reference")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("frequency [rad/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path, 100)


def _arm_geometry(res, i, scale, n_points=60):
    """Inertial-frame polylines (tail, flexible part) and tip position at output i [m]."""
    m = res.model
    L, th = res.length[i], res.angle[i]
    x = np.linspace(0.0, L, n_points)
    u = res.deflection(x, i) * scale
    c, s = np.cos(th), np.sin(th)
    X, Y = x * c - u * s, x * s + u * c
    xt = np.array([L - m.total_length, 0.0])
    return (xt * c, xt * s), (X, Y), (X[-1], Y[-1])


def animate(res, path, scale=10.0, fps=20, n_frames=None, dpi=80):
    """Animate the arm in the inertial frame: hub, rigid part behind the hub, flexible part
    with its deflection magnified by ``scale``, the tip mass, a time stamp.

    Writes a GIF (Pillow) or, for a ``.mp4`` path, an MP4 (needs ffmpeg). ``n_frames``
    defaults to one frame per 1/fps s of simulated time (at most 400). Returns the number of
    frames written.
    """
    from matplotlib import animation
    from matplotlib.patches import Circle

    path = Path(path)
    nt = len(res.t)
    if nt == 0:
        raise ValueError("the result holds no output to animate")
    if n_frames is None:
        n_frames = int(min(400, max(2, round((res.t[-1] - res.t[0]) * fps) + 1)))
    n_frames = int(min(n_frames, nt))
    idx = np.unique(np.linspace(0, nt - 1, n_frames).round().astype(int))
    m = res.model
    R = m.total_length * 1.05
    fig = _figure(path, (5.5, 5.5))
    ax = fig.subplots()
    ax.set_xlim(-R, R)
    ax.set_ylim(-R, R)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.add_patch(Circle((0, 0), 0.04 * R, color="0.4"))
    (tail_line,) = ax.plot([], [], color="0.5", lw=3, solid_capstyle="butt")
    (beam_line,) = ax.plot([], [], color="C0", lw=2)
    (tip_dot,) = ax.plot([], [], "o", color="C3", ms=4 + (6 if m.tip_mass > 0 else 0))
    stamp = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", family="monospace", fontsize=9)
    ax.set_title(f"deflection × {scale:g}", fontsize=9)

    def draw(k):
        i = idx[k]
        (tx, ty), (X, Y), (xe, ye) = _arm_geometry(res, i, scale)
        tail_line.set_data(tx, ty)
        beam_line.set_data(X, Y)
        tip_dot.set_data([xe], [ye])
        stamp.set_text(f"t = {res.t[i]:7.3f} s\nL = {res.length[i]:6.3f} m\ntip = {res.tip_deflection[i] * 1e3:7.2f} mm")
        return tail_line, beam_line, tip_dot, stamp

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), blit=True)
    if path.suffix.lower() == ".mp4":
        writer = animation.FFMpegWriter(fps=fps)
    else:
        writer = animation.PillowWriter(fps=fps)
    anim.save(str(path), writer=writer, dpi=dpi)
    return len(idx)
