"""``python -m pneu``: the paper's experiments from Python.

    python -m pneu reproduce [--plots DIR] [--compare] [--rig R] [--seed N] [--quiet]
        Run every scenario (DIARC with the paper's gains), print the metrics
        beside the paper's figures and, with --plots, write Figs. 4-11 as PNG
        (DIR is checked before anything runs). Progress goes to stderr
        unless --quiet.
    python -m pneu simulate --scenario sine-0.25 [--controller diarc] [--format json]
        One run; --format json prints the entry the Rust CLI prints in
        ``runs[0]``.
    python -m pneu maps [--plots DIR] [--format json] [--config C ...] [--hz F ...] [--friction S ...]
        Robustness maps (every DIARC configuration over valve natural
        frequency x friction scale, default 5 x 4 grid); print the tables
        and, with --plots, write the colour maps of L2[sigma] and of the
        valve at-limit fraction as PNG.
    python -m pneu scenarios
        The scenario presets.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import List, Optional, Sequence


def _fmt_pair(v: Optional[Sequence[float]]) -> str:
    return "-" if v is None else f"{v[0]:.2f}/{v[1]:.2f}"


def _fmt(v: Optional[float]) -> str:
    return "-" if v is None else f"{v:.2f}"


def _table(results) -> str:
    lines = [
        f"{'scenario':<12} {'controller':<16} {'L2[e1/e2]':>11} {'max|e1/e2|':>11} "
        f"{'L2[sig]':>8} {'max|sig|':>8} {'limit%':>7} {'air g/s':>8}"
    ]
    seen = set()
    for r in results:
        m = r.metrics()
        if not m:
            lines.append(f"{r.scenario:<12} {r.controller:<16} DIVERGED: {r.outcome}")
        else:
            lines.append(
                f"{r.scenario:<12} {r.controller:<16} {_fmt_pair(m['l2_e']):>11} "
                f"{_fmt_pair(m['max_e']):>11} {_fmt(m['l2_sigma']):>8} {_fmt(m['max_sigma']):>8} "
                f"{m['valve']['at_limit_fraction'] * 100:>7.1f} {m['valve']['air_g_per_s']:>8.2f}"
            )
        if r.scenario not in seen and r.paper:
            seen.add(r.scenario)
            p = r.paper
            lines.append(
                f"{r.scenario:<12} {'paper (exp.)':<16} {_fmt_pair(p['l2_e']):>11} "
                f"{_fmt_pair(p['max_e']):>11} {_fmt(p['l2_sigma']):>8} {_fmt(p['max_sigma']):>8} "
                f"{'-':>7} {'-':>8}"
            )
    return "\n".join(lines)


class UsageError(Exception):
    """A problem with the command line found before anything ran (one line
    on stderr, exit status 2)."""


def _plots_dir(command: str, directory: str) -> None:
    """Check, before any run, that the figures can be written: matplotlib
    is there and ``directory`` exists (or can be made) and is writable."""
    import os
    import tempfile

    try:
        import matplotlib

        matplotlib.use("Agg")
    except ImportError:
        raise UsageError(f"{command} --plots needs matplotlib: "
                         "pip install 'pneu[plot]'") from None
    try:
        os.makedirs(directory, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as e:
        reason = e.strerror or str(e)
        raise UsageError(f"{command} --plots {directory}: cannot write there ({reason})") from None


def _progress(args) -> object:
    return None if args.quiet else True


def _reproduce(args) -> int:
    import pneu

    if args.plots:
        _plots_dir("reproduce", args.plots)
    kinds: List[str] = ["diarc"]
    if args.compare:
        kinds += ["diarc-uncoupled", "pid"]
    results = pneu.run_suite(None, kinds, args.rig, ts=args.ts, seed=args.seed,
                             progress=_progress(args))
    print(f"rig {args.rig}, Ts = {args.ts * 1e3:g} ms, seed {args.seed}; "
          f"errors in mm over t >= 2 s")
    print(_table(results))
    if args.plots:
        from . import plot

        written = plot.reproduce(
            args.plots, rig=args.rig, seed=args.seed, ts=args.ts, dpi=args.dpi,
            compare_controllers=kinds if args.compare else (), results=results,
        )
        for path in written.values():
            print(f"wrote {path}")
    return 0 if all(r.completed for r in results) else 1


def _simulate(args) -> int:
    import pneu

    r = pneu.simulate(args.scenario, controller=args.controller, rig=args.rig,
                      ts=args.ts, seed=args.seed, settle=args.settle,
                      duration=args.duration)
    if args.format == "json":
        print(json.dumps(r.to_json(), indent=2, sort_keys=True))
    else:
        print(_table([r]))
    if args.csv:
        r.to_csv(args.csv)
    return 0 if r.completed else 1


def _maps_table(result) -> str:
    freqs = [float(f) for f in result["frequencies"]]
    lines = []
    for key, title, scale in (("l2_sigma", "L2[sigma], mm", 1.0),
                              ("at_limit", "valve at a limit, % of periods", 100.0)):
        lines.append(f"{result['scenario']}: {title} "
                     "(rows: F_c, F_s scale; columns: valve natural frequency)")
        for c in result["configs"]:
            lines.append(f"{c:<12} {'Hz:':>6}" + "".join(f" {f:>8g}" for f in freqs))
            grid = result["maps"][c][key]
            for i, s in enumerate(result["friction_scales"]):
                cells = "".join(
                    f" {v * scale:>8.2f}" if v == v else f" {'DIVERGED':>8}"
                    for v in grid[i])
                lines.append(f"{'':<12} {'x%g' % s:>6}" + cells)
        lines.append("")
    return "\n".join(lines)


def _maps(args) -> int:
    import numpy as np

    import pneu

    if args.plots:
        _plots_dir("maps", args.plots)
    result = pneu.robustness_map(args.hz, args.friction, args.config, args.scenario, args.seed,
                                 progress=_progress(args))
    if args.format == "json":
        doc = {k: (v.tolist() if isinstance(v, np.ndarray) else v)
               for k, v in result.items() if k != "maps"}
        doc["maps"] = {c: {k: [[None if x != x else x for x in row] for row in g.tolist()]
                           if g.dtype != bool else g.tolist()
                           for k, g in m.items()}
                       for c, m in result["maps"].items()}
        print(json.dumps(doc, indent=2, sort_keys=True))
    else:
        print(_maps_table(result))
    if args.plots:
        from . import plot

        for path in plot.robustness_maps(result, args.plots, dpi=args.dpi).values():
            print(f"wrote {path}", file=sys.stderr if args.format == "json" else sys.stdout)
    return 0 if all(m["completed"].all() for m in result["maps"].values()) else 1


def main(argv: Optional[Sequence[str]] = None) -> int:
    import pneu

    ap = argparse.ArgumentParser(prog="python -m pneu", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)

    rp = sub.add_parser("reproduce", help="run every scenario, print metrics, write figures")
    rp.add_argument("--plots", metavar="DIR", help="write the paper's Figs. 4-11 as PNG into DIR")
    rp.add_argument("--compare", action="store_true",
                    help="also run diarc-uncoupled and pid (and plot comparisons)")
    rp.add_argument("--rig", default="paper-like", choices=list(pneu.RIG_PRESETS))
    rp.add_argument("--seed", type=int, default=1)
    rp.add_argument("--ts", type=float, default=1e-3)
    rp.add_argument("--dpi", type=int, default=110)
    rp.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    rp.set_defaults(func=_reproduce)

    sp = sub.add_parser("simulate", help="one closed-loop run")
    sp.add_argument("--scenario", default="sine-0.25", choices=pneu.scenarios())
    sp.add_argument("--controller", default="diarc", choices=list(pneu.CONTROLLERS))
    sp.add_argument("--rig", default="paper-like", choices=list(pneu.RIG_PRESETS))
    sp.add_argument("--seed", type=int, default=1)
    sp.add_argument("--ts", type=float, default=1e-3)
    sp.add_argument("--settle", type=float, default=2.0)
    sp.add_argument("--duration", type=float, default=None)
    sp.add_argument("--format", choices=["table", "json"], default="table")
    sp.add_argument("--csv", metavar="FILE", help="write every signal as CSV")
    sp.set_defaults(func=_simulate)

    mp = sub.add_parser("maps", help="robustness maps: valve Hz x friction scale")
    mp.add_argument("--plots", metavar="DIR",
                    help="write the colour maps (l2_sigma_<config>.png, at_limit_<config>.png) into DIR")
    mp.add_argument("--config", action="append", choices=list(pneu.MAP_CONFIGS), default=None,
                    help="a configuration (repeatable; default all)")
    mp.add_argument("--hz", action="append", type=float, default=None,
                    help="a valve natural frequency, Hz (repeatable; default 60 100 150 200 250)")
    mp.add_argument("--friction", action="append", type=float, default=None,
                    help="a friction scale (repeatable; default 0.5 1 1.5 2)")
    mp.add_argument("--scenario", default="sine-0.25", choices=pneu.scenarios())
    mp.add_argument("--seed", type=int, default=1)
    mp.add_argument("--format", choices=["table", "json"], default="table")
    mp.add_argument("--dpi", type=int, default=110)
    mp.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    mp.set_defaults(func=_maps)

    sc = sub.add_parser("scenarios", help="list the scenario presets")
    sc.set_defaults(func=lambda a: (print("\n".join(
        f"{n:<12} {pneu.Scenario(n).duration:>5.0f} s  {pneu.Scenario(n).description}"
        for n in pneu.scenarios())), 0)[1])

    args = ap.parse_args(argv)
    try:
        return int(args.func(args))
    except (UsageError, ValueError, TypeError) as e:
        print(f"python -m pneu: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
