"""Work-precision sweep of scipy's RK45 and DOP853 on the ESO-SMC closed loops.

For each case (case1, case4, arm):
  * reference: DOP853, rtol = 1e-13, atol = 1e-13, for both controllers (PIDSMC, SMC);
    also a self-check run at rtol = atol = 1e-12 whose relative difference to the
    reference is recorded ("self_check_rel_diff") as an estimate of the reference's
    own error;
  * sweep (PIDSMC only): method in {RK45, DOP853}, rtol in {1e-3, ..., 1e-11},
    atol = rtol * 1e-3; wall_s = best of REPEATS runs of closed_loop.simulate
    (time.perf_counter, integration + dense-output sampling, metric excluded);
    rel_error = |mean_abs_error_deg - ref| / |ref|.
Writes scipy_results.json next to this file (or --out PATH).

Run:  /tmp/benchenv/bin/python bench/python/work_precision.py [--quick]
          [--case CASE]... [--out PATH]
      (--quick: 1 repeat instead of 3; --case: only these cases, so that
       bench/compare.sh can interleave them with the other sides)
"""

import json
import os
import platform
import sys
import time

import numpy as np
import scipy

import closed_loop as cl

CASES = ("case1", "case4", "arm")
METHODS = ("RK45", "DOP853")
RTOLS = [10.0 ** -k for k in range(3, 12)]
ATOL_FACTOR = 1e-3
REF = dict(method="DOP853", rtol=1e-13, atol=1e-13)
CHECK = dict(method="DOP853", rtol=1e-12, atol=1e-12)
# skip a run if one repetition of the same method at the previous rtol took longer
# than this (keeps the sweep bounded); skipped runs are listed in "skipped"
MAX_SINGLE_RUN_S = 30.0


def timed(case, controller, method, rtol, atol, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        t, y, nfev = cl.simulate(case, controller, method, rtol, atol)
        best = min(best, time.perf_counter() - t0)
    return best, cl.metrics(case, t, y), nfev


def main(argv):
    repeats = 1 if "--quick" in argv else 3
    cases = [argv[i + 1] for i, a in enumerate(argv) if a == "--case"] or list(CASES)
    out = dict(
        meta=dict(
            python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
            machine=platform.machine(), cpu_count=os.cpu_count(),
            reference=REF, self_check=CHECK, atol_rule="atol = rtol * 1e-3",
            sweep_controller="pidsmc", repeats=repeats, timing="best of repeats, time.perf_counter",
            sample_dt=cl.SAMPLE_DT, t_end=cl.T_END,
            segments=dict(case1="[0,10]", case4="[0,5],[5,10]", arm="[0,4],[4,10]"),
        )
    )
    t_start = time.perf_counter()
    for case in cases:
        res = dict(reference={}, runs=[], skipped=[])
        for ctrl in ("pidsmc", "smc"):
            wall, m, nfev = timed(case, ctrl, REF["method"], REF["rtol"], REF["atol"], 1)
            _, mc, _ = timed(case, ctrl, CHECK["method"], CHECK["rtol"], CHECK["atol"], 1)
            m.update(REF, wall_s=wall, nfev=nfev,
                     self_check_rel_diff=abs(mc["mean_abs_error_deg"] - m["mean_abs_error_deg"])
                     / abs(m["mean_abs_error_deg"]))
            res["reference"][ctrl] = m
            print(f"{case} ref {ctrl}: mean={m['mean_abs_error_deg']!r} nfev={nfev} "
                  f"wall={wall:.2f}s self_check={m['self_check_rel_diff']:.2e}", flush=True)
        ref = res["reference"]["pidsmc"]["mean_abs_error_deg"]
        for method in METHODS:
            prev_single = 0.0
            for rtol in RTOLS:
                atol = rtol * ATOL_FACTOR
                if prev_single > MAX_SINGLE_RUN_S:
                    res["skipped"].append(dict(method=method, rtol=rtol, atol=atol,
                                               reason=f"previous rtol took {prev_single:.1f}s"))
                    continue
                t0 = time.perf_counter()
                wall, m, nfev = timed(case, "pidsmc", method, rtol, atol, repeats)
                prev_single = (time.perf_counter() - t0) / repeats
                run = dict(method=method, rtol=rtol, atol=atol, wall_s=wall,
                           mean_abs_error_deg=m["mean_abs_error_deg"],
                           rel_error=abs(m["mean_abs_error_deg"] - ref) / abs(ref),
                           nfev=nfev,
                           max_abs_error_deg=m["max_abs_error_deg"],
                           rms_error_deg=m["rms_error_deg"])
                if case == "arm":
                    run["joints_mean_abs_error_deg"] = [j["mean_abs_error_deg"] for j in m["joints"]]
                res["runs"].append(run)
                print(f"{case} {method:6s} rtol={rtol:.0e} wall={wall:.4f}s nfev={nfev:7d} "
                      f"rel_err={run['rel_error']:.2e}", flush=True)
        out[case] = res
    out["meta"]["total_sweep_s"] = time.perf_counter() - t_start
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scipy_results.json")
    if "--out" in argv:
        path = argv[argv.index("--out") + 1]
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
    print("wrote", path, f"total {out['meta']['total_sweep_s']:.1f}s")


if __name__ == "__main__":
    main(sys.argv)
