"""A helper process that draws ``flexarm run``'s PNG while the command simulates.

Importing matplotlib costs ~0.3 s, about as much as loading a scenario and running a paper case
on the compiled path. :class:`FigureWorker` starts a second Python process first thing; it
imports numpy and matplotlib, then waits for the curves on its stdin, writes the PNG with
:func:`flexarm.plots.plot_result` and exits, so the import overlaps the simulation on a
second core::

    with FigureWorker() as worker:            # starts the helper (when worker_wanted())
        res = ...                             # load and simulate
        handed = worker.draw(res, png, title)
        ...                                   # e.g. print the summary while it draws
        worker.finish(handed, res, png, title)  # wait; draws in-process if the helper did not

Nothing outlives the ``with`` block: the helper is always waited for, or killed and reaped.
It is not used with a single CPU, when matplotlib is already imported (an in-process caller:
nothing to gain, and its rcParams stay in force) or with ``FLEXARM_PLOT_WORKER=0``; whenever
it fails the figure is drawn in this process instead, identical.

The helper loads this file and ``plots.py`` by their paths (:func:`serve`): it needs numpy and
matplotlib, not flexarm (numba, SciPy). So this module imports only the standard library at
module level.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["FigureWorker", "worker_wanted", "serve", "DONE"]

#: what the helper prints on its stdout (its only output there) once the figure is written
DONE = b"flexarm: figure written\n"

# the helper's program: this file loaded by its path, then serve(<path of plots.py>); no cyclic
# garbage collection in a throwaway process (see flexarm.cli.main)
_HELPER = ("import gc; gc.disable(); import importlib.util as u, sys; "
           "s = u.spec_from_file_location('flexarm_plot_worker', sys.argv[1]); m = u.module_from_spec(s); "
           "s.loader.exec_module(m); rc = m.serve(sys.argv[2]); gc.freeze(); sys.exit(rc)")


def worker_wanted() -> bool:
    """Whether a helper process is worth starting: two CPUs or more, matplotlib not imported
    yet, and ``FLEXARM_PLOT_WORKER`` not ``0``."""
    if "matplotlib" in sys.modules or os.environ.get("FLEXARM_PLOT_WORKER", "1") == "0":
        return False
    try:
        n_cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        n_cpus = os.cpu_count() or 1
    return n_cpus >= 2


class FigureWorker:
    """The helper process for one :func:`flexarm.plots.plot_result` figure (a context manager).

    ``proc`` is the helper's :class:`subprocess.Popen` (None when there is none: not wanted,
    could not start, or closed).
    """

    def __init__(self):
        self.proc = self.err = None
        if not worker_wanted():
            return
        import subprocess
        import tempfile

        plots = Path(__file__).with_name("plots.py")
        try:
            self.err = tempfile.TemporaryFile()  # a file, not a pipe: the helper can never block on it
            self.proc = subprocess.Popen([sys.executable, "-c", _HELPER, __file__, str(plots)],
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.err)
        except Exception:  # no usable interpreter (embedded Python, ...): draw in-process
            self.close()

    def draw(self, res, path, title, dpi=None) -> bool:
        """Hand the curves of ``res`` (a SimulationResult) to the helper; False if there is
        none or it went away. ``path``'s suffix chooses the format (png, pdf, svg)."""
        if self.proc is None:
            return False
        import pickle

        job = dict(path=os.path.abspath(path), title=title, dpi=dpi,
                   res=dict(t=res.t, tip_deflection=res.tip_deflection, length=res.length, angle=res.angle,
                            force=res.force, torque=res.torque, success=res.success, message=res.message))
        try:
            self.proc.stdin.write(pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL))
            self.proc.stdin.close()
        except OSError:  # BrokenPipeError: the helper died (e.g. no matplotlib)
            return False
        return True

    def wait(self) -> bool:
        """Wait for the helper; True if it wrote the figure (it says so on its stdout). Its
        warnings go to our stderr."""
        said = self.proc.stdout.read()  # until the helper exits
        ok = self.proc.wait() == 0 and said == DONE
        self.err.seek(0)
        text = self.err.read().decode(errors="replace")
        if ok and text:
            sys.stderr.write(text)
        return ok

    def finish(self, handed: bool, res, path, title, dpi=None) -> None:
        """Make sure the figure exists: wait for the helper if the job was ``handed`` to it
        (:meth:`draw`'s answer), and draw it here if not or if the helper failed."""
        if not (handed and self.wait()):
            from .plots import plot_result

            plot_result(res, path, title=title, dpi=dpi)

    def close(self):
        """Kill the helper if it still runs (an error, an early exit) and reap it."""
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            for fh in (self.proc.stdin, self.proc.stdout):
                try:
                    fh.close()
                except OSError:  # pragma: no cover - broken pipe on flush
                    pass
        if self.err is not None:
            self.err.close()
        self.proc = self.err = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def serve(plots_path) -> int:
    """The helper's main: load ``plots.py`` from ``plots_path``, import matplotlib, then read
    one pickled job (curves, path, title) from stdin, draw it and print :data:`DONE`. Returns
    the exit code."""
    import importlib.util
    import pickle
    from types import SimpleNamespace

    spec = importlib.util.spec_from_file_location("flexarm_plots", plots_path)
    plots = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(plots)
    import matplotlib.backends.backend_agg  # noqa: F401 - the imports are the point: before the job arrives
    import matplotlib.figure  # noqa: F401

    data = sys.stdin.buffer.read()
    if not data:  # the command ended without a figure to draw
        return 0
    job = pickle.loads(data)
    plots.plot_result(SimpleNamespace(**job["res"]), job["path"], title=job["title"], dpi=job.get("dpi"))
    sys.stdout.buffer.write(DONE)
    sys.stdout.flush()
    return 0
