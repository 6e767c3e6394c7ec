"""Speed of the Python package (esosmc), measured side by side with a baseline.

    python bench/python/binding.py [--repeats N] [--cli PATH]

1. `SlidingMode.update` called from Python: ns per call, best of N loops of
   200 000 calls, beside an empty Python method call of the same arguments (the
   interpreter's own cost, the floor) on the same machine in the same run.
   Target: at most 500 ns per call.
2. `update_many`: channel-updates per second for 1 000 and 100 000 channels,
   best of N. Target: at least 20 M/s.
3. `Scenario.run` against the command line on case 1 (both controllers,
   T = 10 s, RK4 at dt = 1e-5, metrics only): the best of N of each,
   alternating, wall clock (the CLI's includes its process start). Target:
   Python within 10 % of the CLI.

Parts 1 and 2 count the process's CPU time (time.process_time), which a machine
loaded by other processes disturbs far less than the wall clock; part 3 gives
both. Every figure is a minimum over repeats, the runs of a pair interleaved.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import esosmc

ROOT = Path(__file__).resolve().parents[2]
CASE1 = "scenarios/paper/case1.toml"


class Empty:
    """A Python method with `update`'s arguments and nothing in it."""

    def update(self, y: float, r: float, dr: float = 0.0, ddr: float = 0.0, dt=None) -> float:
        return y


def per_call(obj, calls: int) -> float:
    """Seconds per `obj.update(y, r)` over `calls` calls."""
    update = obj.update
    y = 0.1
    start = time.process_time()
    for _ in range(calls):
        update(y, 1.0)
    return (time.process_time() - start) / calls


def bench_update(repeats: int) -> dict:
    law = esosmc.SlidingMode(observer_bandwidth=15.0, c1=5.0, c2=2.5, k=50.0, dt=1e-3)
    calls = 200_000
    best_law = best_empty = float("inf")
    for _ in range(repeats):
        best_law = min(best_law, per_call(law, calls))
        best_empty = min(best_empty, per_call(Empty(), calls))
        law.reset()
    return {"update_ns": best_law * 1e9, "empty_python_method_ns": best_empty * 1e9}


def bench_many(repeats: int, channels: int) -> float:
    law = esosmc.SlidingMode(
        observer_bandwidth=15.0, c1=5.0, c2=2.5, k=50.0, dt=1e-3, channels=channels
    )
    y = np.linspace(-0.1, 0.1, channels)
    r = np.ones(channels)
    calls = max(1, 2_000_000 // channels)
    best = float("inf")
    for _ in range(repeats):
        law.reset()
        start = time.process_time()
        for _ in range(calls):
            law.update_many(y, r)
        best = min(best, (time.process_time() - start) / calls)
    return channels / best


def child_cpu() -> float:
    """CPU seconds of the finished child processes so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def bench_run(repeats: int, cli: Path) -> dict:
    """Best of `repeats` of each side, interleaved: wall clock and CPU time
    (every thread of the run; the CLI's from the kernel's child accounting)."""
    best = {"py_wall": float("inf"), "py_cpu": float("inf"),
            "cli_wall": float("inf"), "cli_cpu": float("inf")}
    args = [str(cli), "run", CASE1, "--metrics-only", "--json"]
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        esosmc.Scenario.load(CASE1).run(metrics_only=True)
        best["py_wall"] = min(best["py_wall"], time.perf_counter() - wall)
        best["py_cpu"] = min(best["py_cpu"], time.process_time() - cpu)
        wall, cpu = time.perf_counter(), child_cpu()
        subprocess.run(args, cwd=ROOT, check=True, capture_output=True)
        best["cli_wall"] = min(best["cli_wall"], time.perf_counter() - wall)
        best["cli_cpu"] = min(best["cli_cpu"], child_cpu() - cpu)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cli", type=Path, default=ROOT / "target/release/esosmc",
                        help="the esosmc binary (default target/release/esosmc)")
    args = parser.parse_args()
    os.chdir(ROOT)
    u = bench_update(args.repeats)
    print(f"SlidingMode.update: {u['update_ns']:.0f} ns per call "
          f"(an empty Python method: {u['empty_python_method_ns']:.0f} ns; target <= 500 ns)")
    for n in (1_000, 100_000):
        rate = bench_many(args.repeats, n)
        print(f"update_many, {n} channels: {rate / 1e6:.1f} M channel-updates/s (target >= 20 M/s)")
    if not args.cli.exists():
        print(f"{args.cli}: missing: build it with `cargo build --release` for the run comparison")
        return 1
    b = bench_run(args.repeats, args.cli)
    for what in ("wall", "cpu"):
        py, cl = b[f"py_{what}"], b[f"cli_{what}"]
        print(f"case 1 run, metrics only, {what}: Python {py * 1e3:.1f} ms, CLI {cl * 1e3:.1f} ms, "
              f"ratio {py / cl:.3f} (target <= 1.10)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
