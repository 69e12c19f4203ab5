"""Benchmarks of the Python interface.

1. Per-call cost of ``Controller.step`` from Python (the real-time use
   case) with the measurement as a ``pneu.Measurement``, a dict and NumPy
   arrays, against the controller's own cost in Rust (``_bench_step``: the
   same steps without Python); the difference is the binding overhead.
2. ``Rig.measure`` / ``Rig.step`` per call, and a whole closed loop stepped
   from Python (20 s of sine-0.25: 20000 periods).
3. ``pneu.simulate("sine-0.25")`` (the loop in Rust, GIL released) against
   the Rust CLI ``pneu --scenario sine-0.25 --controller diarc --seed 1
   --format json`` (its own "runs in" time and the process wall time).

    python crates/pneu-py/bench/bench_step.py [--calls 200000] [--repeat 5]

Timings are best-of-``repeat``; machines are noisy, so nothing here is
asserted.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import re
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Sequence, Tuple

import numpy as np

import pneu
from pneu import _pneu
from pneu.types import ControllerName

ROOT = Path(__file__).resolve().parents[3]


def best(fn: Callable[[], object], repeat: int) -> float:
    out: List[float] = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def bench_step(calls: int, repeat: int) -> Dict[str, Any]:
    rig = pneu.Rig("paper-like", seed=1)
    ms = [rig.measure() for _ in range(64)]
    dicts = [m.to_dict() for m in ms]
    arrays = [{"x": np.asarray(m.x), "xdot": np.asarray(m.xdot), "pa": np.asarray(m.pa),
               "pb": np.asarray(m.pb), "p_supply": m.p_supply} for m in ms]
    sc = pneu.Scenario("sine-0.25")
    refs = [tuple(r) for r in sc.reference(np.arange(calls) * 1e-3)]
    ref_arrays = [np.asarray(r) for r in refs[:4096]]
    res: Dict[str, Any] = {}
    kinds: Tuple[ControllerName, ...] = ("diarc", "pid")
    for kind in kinds:
        rust = best(functools.partial(_pneu._bench_step, kind, calls), repeat) / calls

        def loop(meas: Sequence[Any], rr: Sequence[Any] = refs,
                 kind: ControllerName = kind) -> None:
            ctrl = pneu.Controller(kind)
            step = ctrl.step
            n = len(meas)
            nr = len(rr)
            for k in range(calls):
                step(meas[k % n], rr[k % nr])

        t_m = best(lambda: loop(ms), repeat) / calls
        t_d = best(lambda: loop(dicts), repeat) / calls
        t_a = best(lambda: loop(arrays, ref_arrays), repeat) / calls
        res[kind] = {
            "rust_step_us": rust * 1e6,
            "py_step_measurement_tuple_us": t_m * 1e6,
            "py_step_dict_us": t_d * 1e6,
            "py_step_numpy_us": t_a * 1e6,
            "overhead_us": (t_m - rust) * 1e6,
        }
    # Diagnostics dict (built on access).
    ctrl = pneu.Controller("diarc")
    ctrl.step(ms[0], refs[0])
    n = max(1, calls // 20)
    res["diagnostics_access_us"] = best(lambda: [ctrl.diagnostics for _ in range(n)], repeat) / n * 1e6
    res["estimates_access_us"] = best(lambda: [ctrl.estimates for _ in range(n)], repeat) / n * 1e6
    u = np.array([5.0, 5.0])
    r2 = pneu.Rig("paper-like", seed=1)
    res["rig_measure_us"] = best(lambda: [r2.measure() for _ in range(n)], repeat) / n * 1e6

    def steps() -> None:
        for _ in range(n):
            r2.step(u)

    res["rig_step_us"] = best(steps, repeat) / n * 1e6
    return res


def python_loop_20s() -> float:
    sc = pneu.Scenario("sine-0.25")
    rig = pneu.Rig("paper-like", seed=1)
    ctrl = pneu.Controller("diarc")
    ref = sc.reference
    t0 = time.perf_counter()
    for k in range(20000):
        t = k * 1e-3
        rig.load_force = sc.load_at(t)
        m = rig.measure()
        u = ctrl.step(m, ref(t))
        rig.step(u)
    return time.perf_counter() - t0


def cli_binary() -> Path:
    exe = ROOT / "target" / "release" / ("pneu.exe" if os.name == "nt" else "pneu")
    cargo = shutil.which("cargo")
    if cargo:
        subprocess.run([cargo, "build", "--release", "-q", "--bin", "pneu"], cwd=ROOT, check=True)
    if not exe.exists():
        raise SystemExit(f"the Rust CLI is not built ({exe}); run `cargo build --release`")
    return exe


def bench_simulate(repeat: int) -> Dict[str, Any]:
    res = {}
    res["simulate_s"] = best(lambda: pneu.simulate("sine-0.25", controller="diarc", seed=1), repeat)
    sc = pneu.Scenario("sine-0.25")
    res["simulate_trajectory_s"] = best(
        lambda: pneu.simulate(sc.reference, duration=20.0, seed=1), repeat)
    res["simulate_callable_s"] = best(
        lambda: pneu.simulate(lambda t: sc.reference(t), duration=20.0, seed=1), repeat)
    res["python_step_loop_s"] = min(python_loop_20s() for _ in range(max(1, repeat // 2)))
    exe = cli_binary()
    walls, inner = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = subprocess.run([str(exe), "--scenario", "sine-0.25", "--controller", "diarc",
                              "--seed", "1", "--format", "json"],
                             capture_output=True, text=True, check=True)
        walls.append(time.perf_counter() - t0)
        m = re.search(r"runs in ([0-9.]+) s", out.stderr)
        if m:
            inner.append(float(m.group(1)))
        doc = json.loads(out.stdout)
    res["cli_wall_s"] = min(walls)
    res["cli_reported_s"] = min(inner) if inner else float("nan")
    ours = pneu.simulate("sine-0.25", controller="diarc", seed=1).metrics()
    res["metrics_identical"] = ours == doc["runs"][0]["metrics"]
    res["ratio_simulate_over_cli_wall"] = res["simulate_s"] / res["cli_wall_s"]
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = ap.parse_args()
    step = bench_step(args.calls, args.repeat)
    sim = bench_simulate(args.repeat)
    if args.json:
        print(json.dumps({"step": step, "simulate": sim}, indent=2))
        return
    print(f"pneu {pneu.__version__}, Python {platform.python_version()}, NumPy {np.__version__}, "
          f"{platform.machine()} {platform.processor() or ''}".rstrip())
    print(f"\nController.step, best of {args.repeat} x {args.calls} calls (us per call):")
    print(f"{'':8} {'Rust only':>10} {'Measurement':>12} {'dict':>8} {'NumPy':>8} {'overhead':>9}")
    for kind in ("diarc", "pid"):
        s = step[kind]
        print(f"{kind:8} {s['rust_step_us']:>10.2f} {s['py_step_measurement_tuple_us']:>12.2f} "
              f"{s['py_step_dict_us']:>8.2f} {s['py_step_numpy_us']:>8.2f} {s['overhead_us']:>9.2f}")
    print(f"diagnostics dict {step['diagnostics_access_us']:.1f} us, estimates dict "
          f"{step['estimates_access_us']:.1f} us, Rig.measure {step['rig_measure_us']:.2f} us, "
          f"Rig.step {step['rig_step_us']:.2f} us")
    print("\n20 s of sine-0.25 (20000 periods), best of", args.repeat, "(s):")
    print(f"  pneu.simulate (preset, Rust runner)      {sim['simulate_s']:.4f}")
    print(f"  pneu.simulate (Trajectory, own loop)     {sim['simulate_trajectory_s']:.4f}")
    print(f"  pneu.simulate (Python callable ref.)     {sim['simulate_callable_s']:.4f}")
    print(f"  Python loop (Rig + Controller.step)      {sim['python_step_loop_s']:.4f}")
    print(f"  Rust CLI, its own 'runs in' (to 0.1 s)   {sim['cli_reported_s']:.1f}")
    print(f"  Rust CLI, process wall time              {sim['cli_wall_s']:.4f}")
    print(f"  simulate / CLI wall                      {sim['ratio_simulate_over_cli_wall']:.2f}")
    print(f"  metrics identical to the CLI             {sim['metrics_identical']}")


if __name__ == "__main__":
    main()
