"""Command line front end: thin over the library (each subcommand is one library call)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__


def _run(args) -> int:
    from .scenario import ScenarioError, default_scenario, load_scenario

    try:
        sc = load_scenario(args.scenario) if args.scenario else default_scenario()
    except (ScenarioError, OSError) as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 2
    res = sc.run(progress=None)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(args.scenario).stem if args.scenario else "default"
    csv = res.to_csv(out / f"{stem}.csv")
    if not args.quiet:
        print(sc.title or stem)
        print(res.summary())
        print(f"wrote {csv}")
    if not res.success:
        print(f"flexarm: run stopped early: {res.message}", file=sys.stderr)
        return 1
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flexarm", description="Elastic beam on prismatic and revolute joints "
                                "(Al-Bedoor & Khulief 1996).")
    p.add_argument("--version", action="version", version=f"flexarm {__version__}")
    sub = p.add_subparsers(dest="command")
    r = sub.add_parser("run", help="run one scenario file (default: the built-in Fig. 2 fast deployment)")
    r.add_argument("scenario", nargs="?", help="scenario TOML file")
    r.add_argument("--out", default="flexarm-out", help="output directory (default ./flexarm-out)")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    r.set_defaults(func=_run)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["run"] + ([] if argv is None else list(argv)))
    return args.func(args)
