#!/usr/bin/env python
"""Side-by-side speed comparison of two flexarm revisions, measured in one invocation.

    python benchmarks/compare_commits.py BASE [HEAD] [--quick] [--json FILE] [--timeout S]

BASE and HEAD are git revisions of the repository this script lives in; HEAD defaults to its
working tree (uncommitted changes included). Each revision is exported with ``git archive``
into a temporary directory (the working tree is used in place). Every measurement runs in its
own subprocess with ``PYTHONPATH=<tree>/src`` and the revision's own ``NUMBA_CACHE_DIR`` (a
temporary directory per revision), and the two revisions alternate (A, B, A, B, ...) so that
drift on a shared machine hits both columns alike. The temporary directories are removed at
the end, also on Ctrl-C.

Only the public API both revisions share is used: ``flexarm.Model``, ``flexarm.simulate``,
``flexarm.simulate_batch``, ``flexarm.drives.Constant/ConstantRate``, ``SimulationResult``
(``nfev``, ``tip_deflection``, ``wall_time``, ``status``). A measurement a revision cannot run
shows "n/a" (the reason is printed under the table). The cases are those of
``benchmarks/run.py`` (see benchmarks/README.md, "Comparing two revisions").
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
MARK = "@@FLEXARM-CMP@@"

# ------------------------------------------------------------------------------------ worker
# Runs inside each subprocess (written to the temp dir as cmp_worker.py). It imports flexarm from
# PYTHONPATH only, checks that it got the tree it was meant to, runs one measurement and prints
# one JSON line prefixed with MARK. Errors are reported as {"error": ...}, never raised.
WORKER = r'''
import json, sys, time
T_START = time.perf_counter()
MARK = "@@FLEXARM-CMP@@"
spec = json.loads(sys.argv[1])
out = {}


def emit():
    print(MARK + json.dumps(out), flush=True)


try:
    t0 = time.perf_counter()
    import flexarm
    out["import_s"] = time.perf_counter() - t0
    import inspect
    import os

    import numpy as np

    if not os.path.realpath(flexarm.__file__).startswith(os.path.realpath(spec["src"]) + os.sep):
        raise RuntimeError(f"imported flexarm from {flexarm.__file__}, expected it under {spec['src']}")
    try:
        from flexarm.drives import Constant, ConstantRate
    except ImportError:
        Constant, ConstantRate = None, flexarm.ConstantRate
    PAPER_BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)
    SIG = inspect.signature(flexarm.simulate).parameters

    def model(k, variant="paper", tip_mass=0.0):
        return flexarm.Model(**PAPER_BEAM, hub_inertia=0.0, tip_mass=tip_mass, gravity=0.0, n_modes=k,
                             variant=variant)

    def fig2(m, all_dynamic):
        """Fig 2 fast exactly as benchmarks/run.py times it (case "fig2", implementation "fast")."""
        kw = dict(tip_deflection=-0.005, t_eval=np.linspace(0.0, 3.6, 1001), rtol=1e-8, atol=1e-11,
                  method="DOP853")
        if "backend" in SIG:
            kw["backend"] = "fast"
        if all_dynamic and "dynamic_modes" in SIG:
            kw["dynamic_modes"] = "all"
        angle = Constant(0.0) if Constant is not None else 0.0
        t0 = time.perf_counter()
        res = flexarm.simulate(m, ConstantRate(1.8, 0.5), angle, 3.6, **kw)
        return time.perf_counter() - t0, res

    def describe(res):
        tip = np.asarray(res.tip_deflection, dtype=float)
        return dict(nfev=int(res.nfev), status=int(getattr(res, "status", 0)), backend=getattr(res, "backend", None),
                    dynamic_modes=getattr(res, "dynamic_modes", None), tip_end=float(tip[-1]),
                    n_out=int(len(tip)))

    what = spec["what"]
    n = int(spec.get("n", 1))
    if what == "cold":
        w, res = fig2(model(3), True)
        out.update(first_call_s=w, **describe(res))
    elif what in ("fig2", "k40"):
        m = model(3) if what == "fig2" else model(40, variant="consistent")
        w0, res = fig2(m, what == "fig2")                       # warm-up: numba cache load / compile
        walls, integ = [], []
        for _ in range(n):
            w, res = fig2(m, what == "fig2")
            walls.append(w)
            integ.append(getattr(res, "wall_time", None))
        out.update(warmup_s=w0, walls=walls, integration=integ, **describe(res))
        if what == "fig2":
            out["tip"] = [float(x) for x in np.asarray(res.tip_deflection)]
    elif what in ("batch", "prime"):
        if what == "prime":                                      # compile/cache everything, untimed
            for m, alld in ((model(3), True), (model(40, variant="consistent"), False)):
                t0 = time.perf_counter()
                try:
                    fig2(m, alld)
                    out[f"prime_k{m.n_modes}_s"] = time.perf_counter() - t0
                except Exception as exc:  # noqa: BLE001
                    out[f"prime_k{m.n_modes}_error"] = f"{type(exc).__name__}: {exc}"
            try:
                import numba

                out["numba_threads"] = int(numba.config.NUMBA_NUM_THREADS)
            except Exception:  # noqa: BLE001
                pass
            out["version"] = getattr(flexarm, "__version__", None)
        N = int(spec.get("N", 1000))
        rng = np.random.default_rng(20261213)                    # benchmarks/run.py, ENSEMBLE_SEED
        rates = rng.uniform(0.05, 0.5, 1000)[:N]
        hub = rng.uniform(0.0, 1.0, 1000)[:N]
        tipm = rng.uniform(0.0, 3.0, 1000)[:N]
        t_ends = np.minimum(3.6, 0.95 * (PAPER_BEAM["total_length"] - 1.8) / rates)
        step = float(t_ends.max()) / 1000.0
        models = [model(3, tip_mass=float(x)) for x in tipm]
        Ls = [ConstantRate(1.8, float(r)) for r in rates]
        As = [ConstantRate(0.0, float(w)) for w in hub]
        fn = flexarm.simulate_batch
        kw = dict(rtol=1e-8, atol=1e-11, tip_deflection=-0.005, output_step=step)

        def call(idx, tend):
            args = ([models[i] for i in idx], [Ls[i] for i in idx], [As[i] for i in idx], [float(t) for t in tend])
            try:
                return fn(*args, **kw)
            except TypeError:
                kw.pop("output_step", None)
                return fn(*args, **kw)

        t0 = time.perf_counter()
        call([0, 1], [0.1 * t_ends[0], 0.1 * t_ends[1]])         # warm-up (JIT compile or cache load)
        out["batch_warmup_s"] = time.perf_counter() - t0
        if what == "batch":
            walls = []
            for _ in range(n):
                t0 = time.perf_counter()
                res = call(range(N), t_ends)
                walls.append(time.perf_counter() - t0)
            out.update(N=N, walls=walls, nfev=int(sum(r.nfev for r in res)),
                       failed=int(sum(getattr(r, "status", 0) != 0 for r in res)),
                       tips_end=[float(np.asarray(r.tip_deflection)[-1]) for r in res])
    else:
        raise ValueError(f"unknown measurement {what!r}")
except Exception as exc:  # noqa: BLE001 - a missing feature is reported as n/a by the parent
    out["error"] = f"{type(exc).__name__}: {exc}"
out["process_inner_s"] = time.perf_counter() - T_START
try:
    import os as _os

    out["loadavg"] = list(_os.getloadavg())            # in the JSON: was the machine busy?
except (ImportError, OSError):
    pass
emit()
'''


# ------------------------------------------------------------------------------------ helpers
def git(repo, *args, **kw):
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True,
                          **kw).stdout.strip()


def machine_info():
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        avail = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        avail = None
    vers = {}
    for mod in ("numpy", "scipy", "numba"):
        try:
            vers[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001
            vers[mod] = "not installed"
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return dict(cpu=cpu, nproc=os.cpu_count(), nproc_available=avail, python=platform.python_version(),
                executable=sys.executable, platform=platform.platform(), **vers,
                date_utc=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                loadavg_start=load)


class Interrupted(Exception):
    pass


class Runner:
    """Starts the measurement subprocesses (one process group each, so a timeout or Ctrl-C kills
    the whole child) and parses their JSON line."""

    def __init__(self, tmp, timeout):
        self.tmp = tmp
        self.timeout = timeout
        self.worker = tmp / "cmp_worker.py"
        self.worker.write_text(WORKER)
        self.child = None

    def env(self, rev, cache_dir):
        env = dict(os.environ)
        env["PYTHONPATH"] = str(rev["src"])
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        env.setdefault("MKL_NUM_THREADS", "1")
        env.pop("PYTHONSTARTUP", None)
        return env

    def run(self, argv, env):
        """(wall of the whole process [s], stdout, stderr, error or None)."""
        t0 = time.perf_counter()
        p = subprocess.Popen(argv, cwd=self.tmp, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, start_new_session=True)
        self.child = p
        try:
            so, se = p.communicate(timeout=self.timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            so, se = p.communicate()
            return time.perf_counter() - t0, so, se, f"timeout after {self.timeout:g} s"
        finally:
            self.child = None if p.poll() is not None else p
        wall = time.perf_counter() - t0
        err = None if p.returncode == 0 else f"exit code {p.returncode}: {se.strip().splitlines()[-1:] or ''}"
        return wall, so, se, err

    def kill(self):
        p = self.child
        if p is not None and p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                p.kill()
            p.wait()

    def measure(self, rev, what, cache_dir, **spec):
        spec = dict(spec, what=what, src=str(rev["src"]))
        wall, so, se, err = self.run([sys.executable, str(self.worker), json.dumps(spec)], self.env(rev, cache_dir))
        line = next((ln for ln in reversed(so.splitlines()) if ln.startswith(MARK)), None)
        if line is None:
            tail = " | ".join(se.strip().splitlines()[-3:])
            return dict(error=err or f"no result printed ({tail})", process_s=wall)
        out = json.loads(line[len(MARK):])
        out["process_s"] = wall
        if err and "error" not in out:
            out["error"] = err
        return out


# ------------------------------------------------------------------------------------ main
def prepare(repo, spec, tmp, tag):
    """A revision: {'name', 'label', 'commit', 'src', 'cache'}; exported with git archive."""
    if spec is None:
        head = git(repo, "rev-parse", "--short", "HEAD")
        dirty = bool(git(repo, "status", "--porcelain", "--untracked-files=no", "--", "src"))
        return dict(name=tag, spec="working tree", label="working tree", commit=git(repo, "rev-parse", "HEAD"),
                    describe=f"working tree of {repo} (HEAD {head}{', src modified' if dirty else ''})",
                    src=repo / "src", cache=tmp / f"numba-{tag}")
    commit = git(repo, "rev-parse", "--verify", f"{spec}^{{commit}}")
    short = git(repo, "rev-parse", "--short", commit)
    dest = tmp / f"tree-{tag}"
    dest.mkdir()
    arch = subprocess.Popen(["git", "-C", str(repo), "archive", "--format=tar", commit], stdout=subprocess.PIPE)
    subprocess.run(["tar", "-x", "-C", str(dest)], stdin=arch.stdout, check=True)
    arch.stdout.close()
    if arch.wait() != 0:
        raise RuntimeError(f"git archive {commit} failed")
    subject = git(repo, "log", "-1", "--format=%s", commit)
    return dict(name=tag, spec=spec, label=short, commit=commit, describe=f"{spec + ' = ' if spec != short else ''}{short} {subject[:70]}",
                src=dest / "src", cache=tmp / f"numba-{tag}")


def best(xs):
    xs = [x for x in xs if x is not None]
    return min(xs) if xs else None


def collect(results, rev, key):
    """All samples of one measurement for one revision (errors collected separately)."""
    return [r for r in results[rev] if r.get("what") == key]


def main(argv=None):
    ap = argparse.ArgumentParser(description="compare the speed of two flexarm revisions side by side "
                                             "(see benchmarks/README.md)")
    ap.add_argument("base", metavar="BASE", help="git revision to compare against (e.g. a commit, HEAD~1)")
    ap.add_argument("head", metavar="HEAD", nargs="?", help="git revision (default: the working tree)")
    ap.add_argument("--quick", action="store_true", help="small repeat counts, 200-case batch (~1-2 min)")
    ap.add_argument("--json", metavar="FILE", help="write the raw numbers to FILE")
    ap.add_argument("--timeout", type=float, default=300.0, help="timeout per subprocess [s] (default 300)")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()

    repo = Path(git(HERE, "rev-parse", "--show-toplevel"))
    q = args.quick
    cfg = dict(cold_reps=1 if q else 2, rounds=2 if q else 5, fig2_inner=5 if q else 10,
               k40_inner=2 if q else 3, batch_N=200 if q else 1000, batch_rounds=2 if q else 3,
               import_reps=3 if q else 5, timeout_s=args.timeout)

    tmp = Path(tempfile.mkdtemp(prefix="flexarm-compare-"))
    runner = None
    def on_term(signum, frame):
        raise Interrupted("SIGTERM")

    old_term = signal.signal(signal.SIGTERM, on_term)
    try:
        try:
            revs = [prepare(repo, args.base, tmp, "base"), prepare(repo, args.head, tmp, "head")]
        except subprocess.CalledProcessError as exc:
            print(f"error: {' '.join(exc.cmd)}: {exc.stderr.strip()}", file=sys.stderr)
            return 2
        runner = Runner(tmp, args.timeout)
        info = machine_info()
        print(f"flexarm compare_commits{' --quick' if q else ''}: {info['date_utc']}", flush=True)
        for r in revs:
            print(f"  {r['name'].upper()}: {r['describe']}", flush=True)
        results = {r["name"]: [] for r in revs}

        def rec(rev, what, cache, **spec):
            t0 = time.perf_counter()
            out = runner.measure(rev, what, cache, **spec)
            out["what"] = what
            results[rev["name"]].append(out)
            status = f"error: {out['error']}" if "error" in out else "ok"
            print(f"    {rev['name']:<4} {what:<6} {time.perf_counter() - t0:6.1f} s  {status}", flush=True)
            return out

        # .pyc files as after an install, so that the cold runs time numba's compilation, not CPython's
        for r in revs:
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(r["src"])], capture_output=True)

        print("  first run, empty numba cache:", flush=True)
        for i in range(cfg["cold_reps"]):
            for r in revs:   # the first cold run fills the revision's own cache; later ones get fresh dirs
                rec(r, "cold", r["cache"] if i == 0 else tmp / f"numba-cold-{r['name']}-{i}")
        print("  compiling the other kernels into each revision's cache (untimed):", flush=True)
        for r in revs:
            rec(r, "prime", r["cache"], N=2)
        for rnd in range(cfg["rounds"]):
            print(f"  round {rnd + 1}/{cfg['rounds']}:", flush=True)
            for r in revs:
                rec(r, "fig2", r["cache"], n=cfg["fig2_inner"])
            for r in revs:
                rec(r, "k40", r["cache"], n=cfg["k40_inner"])
            if rnd < cfg["batch_rounds"]:
                for r in revs:
                    rec(r, "batch", r["cache"], n=1, N=cfg["batch_N"])
        print(f"  import flexarm, {cfg['import_reps']} fresh processes each:", flush=True)
        snippet = ("import time; t0 = time.perf_counter(); import flexarm; t1 = time.perf_counter(); "
                   "import os; assert os.path.realpath(flexarm.__file__).startswith(os.path.realpath(%r)); "
                   "print(%r + repr(t1 - t0))")
        for _ in range(cfg["import_reps"]):
            for r in revs:
                env = runner.env(r, r["cache"])
                w0, _, _, e0 = runner.run([sys.executable, "-c", "pass"], env)
                w1, so, se, e1 = runner.run([sys.executable, "-c", snippet % (str(r["src"]), MARK)], env)
                line = next((ln for ln in so.splitlines() if ln.startswith(MARK)), None)
                out = dict(what="import", empty_s=w0, process_s=w1)
                if e0 or e1 or line is None:
                    out["error"] = e1 or e0 or "no output"
                else:
                    out["import_s"] = float(line[len(MARK):])
                results[r["name"]].append(out)
    except (KeyboardInterrupt, Interrupted) as exc:
        if runner is not None:
            runner.kill()
        print(f"\ninterrupted ({type(exc).__name__}); removing {tmp}", file=sys.stderr)
        shutil.rmtree(tmp, ignore_errors=True)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old_term)
        shutil.rmtree(tmp, ignore_errors=True)

    return report(revs, results, info, cfg, args, t_start)


# ------------------------------------------------------------------------------------ report
def fmt_t(x):
    if x is None:
        return "n/a"
    if x >= 1:
        return f"{x:.2f} s"
    if x >= 1e-3:
        return f"{x * 1e3:.1f} ms" if x >= 0.1 else f"{x * 1e3:.2f} ms"
    return f"{x * 1e6:.0f} µs"


def report(revs, results, info, cfg, args, t_start):
    A, B = (r["name"] for r in revs)
    notes = []

    def samples(rev, what):
        ok, bad = [], []
        for r in results[rev]:
            if r.get("what") == what:
                (bad if "error" in r else ok).append(r)
        for r in bad[:1]:
            notes.append(f"{rev.upper()} {what}: {r['error']}")
        return ok

    def stat(what, fn):
        """{rev: value or None}: fn(list of successful samples) -> value."""
        out = {}
        for rev in (A, B):
            s = samples(rev, what)
            try:
                out[rev] = fn(s) if s else None
            except (TypeError, ValueError, KeyError):
                out[rev] = None
        return out

    def first(key):
        return lambda s: s[0].get(key)

    rows = []     # (label, {rev: value}, formatter, kind) kind: "time" | "count" | "rate"
    c = cfg
    rows.append(("first `simulate` (Fig 2 fast), empty numba cache: the call", stat("cold", lambda s: best(
        x["first_call_s"] for x in s)), fmt_t, "time"))
    rows.append(("fresh process: start, `import flexarm`, first call, exit", stat("cold", lambda s: best(
        x["process_s"] for x in s)), fmt_t, "time"))
    nf = c["rounds"] * c["fig2_inner"]
    rows.append((f"Fig 2 fast, k = 3, whole call (best of {nf})", stat("fig2", lambda s: best(
        w for x in s for w in x["walls"])), fmt_t, "time"))
    rows.append((f"Fig 2 fast, k = 3, integration `res.wall_time` (best of {nf})", stat("fig2", lambda s: best(
        w for x in s for w in x["integration"])), fmt_t, "time"))
    rows.append(("Fig 2 fast, k = 3, nfev", stat("fig2", first("nfev")), lambda v: "n/a" if v is None else f"{v}",
                 "count"))
    nk = c["rounds"] * c["k40_inner"]
    rows.append((f"Fig 2 fast, k = 40 consistent, default dynamic_modes, whole call (best of {nk})",
                 stat("k40", lambda s: best(w for x in s for w in x["walls"])), fmt_t, "time"))
    rows.append(("Fig 2 fast, k = 40, nfev", stat("k40", first("nfev")), lambda v: "n/a" if v is None else f"{v}",
                 "count"))
    N = c["batch_N"]
    bw = stat("batch", lambda s: best(w for x in s for w in x["walls"]))
    rows.append((f"`simulate_batch`, {N} Fig-2-like cases (best of {c['batch_rounds']})", bw, fmt_t, "time"))
    rows.append((f"`simulate_batch`, cases/s", {k: (N / v if v else None) for k, v in bw.items()},
                 lambda v: "n/a" if v is None else f"{v:.0f}", "rate"))
    ni = c["import_reps"]
    rows.append((f"`import flexarm`, timed in the process (best of {ni})", stat("import", lambda s: best(
        x["import_s"] for x in s)), fmt_t, "time"))
    rows.append((f"`python -c 'import flexarm'` minus `python -c pass` (best of {ni} each)", stat(
        "import", lambda s: best(x["process_s"] for x in s) - best(x["empty_s"] for x in s)), fmt_t, "time"))

    # correctness cross-check
    tips = stat("fig2", lambda s: s[-1]["tip_end"])
    traces = stat("fig2", lambda s: s[-1]["tip"])
    check = dict(tip_end=tips, tol=1e-6)
    mismatch = False
    if tips[A] is not None and tips[B] is not None:
        rel = abs(tips[B] - tips[A]) / max(abs(tips[A]), 1e-300)
        check["rel_diff_tip_end"] = rel
        if traces[A] and traces[B] and len(traces[A]) == len(traces[B]):
            scale = max(abs(x) for x in traces[A])
            check["max_rel_diff_trace"] = max(abs(a - b) for a, b in zip(traces[A], traces[B])) / scale
        mismatch = rel > 1e-6
        verdict = f"rel. diff {rel:.1e}: " + ("**MISMATCH (> 1e-6)**" if mismatch else "agree (≤ 1e-6)")
    else:
        verdict = "n/a (a revision did not run Fig 2)"
    bt = stat("batch", lambda s: s[-1]["tips_end"])
    if bt[A] and bt[B] and len(bt[A]) == len(bt[B]):
        check["batch_max_rel_diff_tip_end"] = max(abs(a - b) / max(abs(a), 1e-300) for a, b in zip(bt[A], bt[B]))

    def fmt_tip(v):
        return "n/a" if v is None else f"{v:.10e} m"

    heads = {A: f"BASE ({revs[0]['label']})", B: f"HEAD ({revs[1]['label']})"}
    lines = [f"| measurement | {heads[A]} | {heads[B]} | ratio HEAD/BASE |", "|---|---:|---:|---:|"]
    for label, vals, fmt, kind in rows:
        a, b = vals.get(A), vals.get(B)
        ratio = f"{b / a:.2f}" if a and b is not None else "n/a"
        lines.append(f"| {label} | {fmt(a)} | {fmt(b)} | {ratio} |")
    lines.append(f"| check: Fig 2 tip deflection at t_end = 3.6 s | {fmt_tip(tips[A])} | {fmt_tip(tips[B])} | "
                 f"{verdict} |")
    table = "\n".join(lines)

    total = time.perf_counter() - t_start
    try:
        load_end = list(os.getloadavg())
    except OSError:
        load_end = None
    prime = {r["name"]: next((x for x in results[r["name"]] if x.get("what") == "prime"), {}) for r in revs}
    print()
    print(table)
    print()
    print("ratio < 1: HEAD faster for times (> 1 for cases/s); the nfev ratio should be 1.00. Times are the best of "
          "all samples (each subprocess: a warm-up call, then timed calls), revisions alternating.")
    for r in revs:
        print(f"{r['name'].upper()}: {r['describe']}")
    xs = []
    if "max_rel_diff_trace" in check:
        xs.append(f"Fig 2 max |tip_HEAD - tip_BASE| / max |tip_BASE| over the 1001 outputs "
                  f"{check['max_rel_diff_trace']:.1e}")
    if "batch_max_rel_diff_tip_end" in check:
        xs.append(f"batch, largest relative difference of the final tips {check['batch_max_rel_diff_tip_end']:.1e}")
    if xs:
        print("cross-check: " + "; ".join(xs))
    nthr = {k: v.get("numba_threads") for k, v in prime.items()}
    print(f"machine: {info['cpu']}, nproc {info['nproc']} ({info['nproc_available']} available), numba threads "
          f"{nthr.get(A)}; Python {info['python']}, numpy {info['numpy']}, scipy {info['scipy']}, numba "
          f"{info['numba']}; {info['date_utc']}; load average {fmt_load(info['loadavg_start'])} at the start, "
          f"{fmt_load(load_end)} at the end; total {total:.0f} s")
    for what in ("cold", "fig2", "k40"):     # same call, different path or model reduction: say so
        for key in ("backend", "dynamic_modes"):
            v = stat(what, first(key))
            if v[A] is not None and v[B] is not None and v[A] != v[B]:
                notes.append(f"{what}: {key} BASE {v[A]!r}, HEAD {v[B]!r} (the rows compare different code paths)")
    if notes:
        print("n/a and errors:")
        for n_ in dict.fromkeys(notes):
            print(f"  {n_}")
    if mismatch:
        bar = "!" * 78
        print(f"\n{bar}\n!!! CORRECTNESS MISMATCH: Fig 2 tip deflection at t_end differs by "
              f"{check['rel_diff_tip_end']:.2e} relative (> 1e-6) between BASE and HEAD\n{bar}", file=sys.stderr)
    if args.json:
        doc = dict(machine=dict(info, loadavg_end=load_end), settings=cfg,
                   revisions=[{k: str(v) for k, v in r.items()} for r in revs],
                   table={label: {A: vals.get(A), B: vals.get(B)} for label, vals, _, _ in rows},
                   check=check, total_wall_s=total,
                   samples={k: [{f: v for f, v in x.items() if f != "tip"} for x in xs] for k, xs in results.items()})
        Path(args.json).write_text(json.dumps(doc, indent=1))
        print(f"wrote {args.json}")
    return 1 if mismatch else 0


def fmt_load(x):
    return "?" if not x else "/".join(f"{v:.2f}" for v in x)


if __name__ == "__main__":
    sys.exit(main())
