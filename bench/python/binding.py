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

Every figure is a minimum over repeats, the runs of the pair interleaved, so a
loaded machine shifts both sides alike; quote ratios, not absolute times.
"""

from __future__ import annotations

import argparse
import os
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
    start = time.perf_counter()
    for _ in range(calls):
        update(y, 1.0)
    return (time.perf_counter() - start) / calls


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
        start = time.perf_counter()
        for _ in range(calls):
            law.update_many(y, r)
        best = min(best, (time.perf_counter() - start) / calls)
    return channels / best


def bench_run(repeats: int, cli: Path) -> dict:
    best_py = best_cli = float("inf")
    env = {k: v for k, v in os.environ.items()}
    for _ in range(repeats):
        start = time.perf_counter()
        esosmc.Scenario.load(CASE1).run(metrics_only=True)
        best_py = min(best_py, time.perf_counter() - start)
        start = time.perf_counter()
        subprocess.run([str(cli), "run", CASE1, "--metrics-only", "--json"], cwd=ROOT,
                       check=True, capture_output=True, env=env)
        best_cli = min(best_cli, time.perf_counter() - start)
    return {"python_s": best_py, "cli_s": best_cli, "ratio": best_py / best_cli}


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
    run = bench_run(args.repeats, args.cli)
    print(f"case 1 run, metrics only: Python {run['python_s'] * 1e3:.1f} ms, "
          f"CLI {run['cli_s'] * 1e3:.1f} ms, ratio {run['ratio']:.3f} (target <= 1.10)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
