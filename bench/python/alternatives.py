"""Work-precision sweeps of the Python alternatives to solve_ivp on the ESO-SMC
closed loops: what a performance-minded Python user would pick instead.

Alternatives (PIDSMC, the same closed loops, segments, samples and metric as
closed_loop.py and work_precision.py):

  odeint        scipy.integrate.odeint (ODEPACK's LSODA: Adams / BDF with
                stiffness switching, stepping in Fortran) with closed_loop.py's
                plain-Python right-hand side (tfirst=True), the 10 001 sample
                times as its output times (LSODA interpolates to them);
  odeint_numba  the same call with numba_dopri.odeint_rhs: the right-hand side
                an @njit function (a numba dispatcher, which odeint calls like
                any Python callable; odeint has no LowLevelCallable interface,
                so numba.cfunc does not apply);
  numba_dopri5  numba_dopri.dopri5_tracking: a jitted Dormand-Prince 5(4) loop
                with dense output at the samples and the metric accumulated in
                the loop.

Each segment (closed_loop.segments) is one call; the next segment starts from
the state at the boundary. For odeint the timed region is the calls (the
integration and the state at the samples); mean |e| is computed from the
samples afterwards, untimed, as in work_precision.py. For numba_dopri5 the
timed region is the whole run, metric included (it is accumulated in the loop).

Timing: every configuration is run once untimed first (for the numba sides this
compiles the jitted code, so compile time is excluded), then at least 3 times
and until MIN_TIME seconds have been spent; wall_s is the best run
(time.perf_counter). rel_error = |mean_abs_error_deg - ref| / |ref| against the
reference of work_precision.py (scipy DOP853, rtol = atol = 1e-13), read from
--reference (default scipy_results.json next to this file). rtol = 1e-3 ...
1e-11 (numba_dopri5: ... 1e-12), atol = rtol * 1e-3.

Run:  /tmp/benchenv/bin/python bench/python/alternatives.py [--case CASE]...
          [--out PATH] [--reference SCIPY_JSON] [--min-time SECONDS] [--quick]
      (default: every case, bench/python/alternatives_results.json;
       --quick: one timed run per configuration)
"""

import json
import os
import platform
import sys
import time
import warnings

import numba
import numpy as np
import scipy
from scipy.integrate import odeint

import closed_loop as cl
import numba_dopri as nd

CASES = ("case1", "case4", "arm")
ALTERNATIVES = ("odeint", "odeint_numba", "numba_dopri5")
RTOLS = {"odeint": [10.0 ** -k for k in range(3, 12)],
         "odeint_numba": [10.0 ** -k for k in range(3, 12)],
         "numba_dopri5": [10.0 ** -k for k in range(3, 13)]}
ATOL_FACTOR = 1e-3
MAX_SINGLE_RUN_S = 30.0
HERE = os.path.dirname(os.path.abspath(__file__))


def odeint_segments(case, funs, rtol, atol):
    """Integrate the segments with odeint; returns (t, y (n_state, n), nfev)."""
    n = int(round(cl.T_END / cl.SAMPLE_DT))
    t_all = np.arange(n + 1) * cl.SAMPLE_DT
    segs, nx = cl.segments(case, "pidsmc")
    y0 = np.zeros(nx)
    ys = []
    nfev = 0
    k0 = 0
    for i, ((ta, tb, _), fun) in enumerate(zip(segs, funs)):
        last = i == len(segs) - 1
        k1 = n + 1 if last else int(round(tb / cl.SAMPLE_DT)) + 1
        te = t_all[k0:k1].copy()
        te[-1] = min(te[-1], tb)
        if i > 0:  # odeint's first time is the initial time: the boundary
            te = np.concatenate(([ta], te))
        y, info = odeint(fun, y0, te, tfirst=True, full_output=True, rtol=rtol,
                          atol=atol)
        if info["message"] != "Integration successful.":
            raise RuntimeError(f"{case} odeint: {info['message']}")
        nfev += int(info["nfe"][-1])
        ys.append(y[1:] if i > 0 else y)
        y0 = y[-1].copy()
        k0 = k1
    return t_all, np.vstack(ys).T, nfev


def make_runner(alt, case):
    """A function (rtol, atol) -> (mean_abs_error_deg, nfev, extra, timed seconds)."""
    if alt in ("odeint", "odeint_numba"):
        if alt == "odeint":
            funs = [f for _, _, f in cl.segments(case, "pidsmc")[0]]
        else:
            prob = nd.problem(case, "pidsmc")
            funs = [nd.odeint_rhs(prob, s) for s in range(prob.seg_ends.size)]

        def go(rtol, atol):
            t0 = time.perf_counter()
            t, y, nfev = odeint_segments(case, funs, rtol, atol)
            wall = time.perf_counter() - t0
            m = cl.metrics(case, t, y)
            return m, nfev, {}, wall

        return go
    prob = nd.problem(case, "pidsmc")

    def go(rtol, atol):
        t0 = time.perf_counter()
        m = nd.run(prob, rtol, atol)
        wall = time.perf_counter() - t0
        return m, m["nfev"], dict(steps=m["steps"], rejected=m["rejected"]), wall

    return go


def timed(go, rtol, atol, min_time, min_repeats):
    go(rtol, atol)  # untimed: compiles the jitted code on the first call
    best, total, n = float("inf"), 0.0, 0
    while n < min_repeats or total < min_time:
        m, nfev, extra, wall = go(rtol, atol)
        best = min(best, wall)
        total += wall
        n += 1
    return best, n, m, nfev, extra


def main(argv):
    def opt(name, default):
        return argv[argv.index(name) + 1] if name in argv else default

    cases = [argv[i + 1] for i, a in enumerate(argv) if a == "--case"] or list(CASES)
    out_path = opt("--out", os.path.join(HERE, "alternatives_results.json"))
    ref_path = opt("--reference", os.path.join(HERE, "scipy_results.json"))
    quick = "--quick" in argv
    min_time = 0.0 if quick else float(opt("--min-time", "0.3"))
    min_repeats = 1 if quick else 3
    with open(ref_path) as f:
        reference = json.load(f)
    warnings.simplefilter("error")  # an odeint warning (excess work, ...) is a failure
    out = dict(meta=dict(
        python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
        numba=numba.__version__, machine=platform.machine(), cpu_count=os.cpu_count(),
        controller="pidsmc", atol_rule="atol = rtol * 1e-3", reference=ref_path,
        timing=f"best of >= {min_repeats} runs and >= {min_time} s after one untimed run "
               "(numba compile excluded), time.perf_counter",
        odeint_numba_rhs="@njit dispatcher f(t, y) -> new array, odeint(tfirst=True)",
        sample_dt=cl.SAMPLE_DT, t_end=cl.T_END))
    t_start = time.perf_counter()
    for case in cases:
        ref = reference[case]["reference"]["pidsmc"]["mean_abs_error_deg"]
        res = dict(reference_mean_abs_error_deg=ref, runs=[], skipped=[])
        for alt in ALTERNATIVES:
            t0 = time.perf_counter()
            go = make_runner(alt, case)
            prev_single = 0.0
            for rtol in RTOLS[alt]:
                atol = rtol * ATOL_FACTOR
                if prev_single > MAX_SINGLE_RUN_S:
                    res["skipped"].append(dict(method=alt, rtol=rtol, atol=atol,
                                               reason=f"previous rtol took {prev_single:.1f}s"))
                    continue
                wall, n, m, nfev, extra = timed(go, rtol, atol, min_time, min_repeats)
                prev_single = wall
                run = dict(method=alt, rtol=rtol, atol=atol, wall_s=wall, repeats=n,
                           mean_abs_error_deg=m["mean_abs_error_deg"],
                           rel_error=abs(m["mean_abs_error_deg"] - ref) / abs(ref),
                           nfev=nfev, max_abs_error_deg=m["max_abs_error_deg"],
                           rms_error_deg=m["rms_error_deg"], **extra)
                res["runs"].append(run)
                print(f"{case} {alt:12s} rtol={rtol:.0e} wall={wall * 1e3:9.3f}ms "
                      f"nfev={nfev:7d} rel_err={run['rel_error']:.2e}", flush=True)
            res.setdefault("sweep_s", {})[alt] = time.perf_counter() - t0
        out[case] = res
    out["meta"]["total_sweep_s"] = time.perf_counter() - t_start
    with open(out_path, "w") as f:
        json.dump(out, f, indent=1)
    print("wrote", out_path, f"total {out['meta']['total_sweep_s']:.1f}s")


if __name__ == "__main__":
    main(sys.argv)
