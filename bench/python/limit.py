"""How close each run is to the limit of the work it must do, level by level.

    python limit.py SCIPY_JSON ESOSMC_JSON ALTERNATIVES_JSON [--json OUT]

A run that reaches an accuracy level must take at least the evaluations of the
closed loop's right-hand side that the most frugal method here needs for that
level, and it must produce the 10 001 samples its metrics read. Its limit is

    limit = N_min * e + samples * s

* N_min: the fewest evaluations any run of any side reaching the level took
  (esosmc's RK4, Dormand-Prince 5(4), DOP853 and RODAS4; scipy's RK45 and
  DOP853; odeint's LSODA, with the Python or the numba right-hand side; the
  numba Dormand-Prince loop), so a method that needs fewer evaluations than
  esosmc's own lowers esosmc's limit;
* e: the measured cost of one evaluation, in esosmc's cheapest loop: the least
  over its RK4 runs (40 000 to 4 000 000 evaluations; the 10 001 samples, at
  most 7 % of the time at the coarsest step and under 1 % at the finest, taken
  off) of the time per evaluation, the stages' arithmetic and the state check
  included. The least, because the machine's noise only ever adds time;
* s: the measured cost of one sample: for the tracking metrics, (tracking-only
  time - integration-only time) / (10 001 - 2) of esosmc's Dormand-Prince 5(4),
  the median of its three loosest runs (the fewest evaluations, so the samples
  are the largest share of the time and the difference of two timings is least
  noisy): the dense output and the reference at the sample and the metrics'
  sums; for every metric, the same with the all-metrics time (the law and the
  plant evaluated again at each sample for u, x3 - x^3 and eq 44's margin).

The ratio is esosmc's best time reaching the level (tracking metrics: its
tracking-only runs; every metric: its all-metrics runs) over the limit.
Targets: at most 1.5 for the tracking metrics, at most 2 for every metric.
The tracking ratio is the product of two factors: "evals", the best run's own
limit (its evaluations * e + samples * s) over the limit (what a method as
frugal as the most frugal one would save), and "own", its time over its own
limit (what its loop costs beyond its evaluations and samples). "count" is its
evaluations over N_min. s is a median, not a least value, so the limit is an
estimate, not a bound: a run may beat it.

The accuracy of a run is the relative error of its mean |e| against the
reference (scipy DOP853 at rtol = atol = 1e-13), as in plot_work_precision.py.
"""

import json
import statistics
import sys

LEVELS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
CASES = ["case1", "case4", "arm"]
SAMPLES = 10_001
TRACKING_TARGET = 1.5
FULL_TARGET = 2.0
NAMES = {"rk4": "RK4", "dopri5": "Dormand-Prince", "dop853": "DOP853", "rodas4": "RODAS4",
         "odeint": "odeint", "odeint_numba": "odeint+numba", "numba_dopri5": "numba DP5"}


def load(path):
    with open(path) as f:
        return json.load(f)


def per_evaluation_ns(ours, s_track):
    """The least time per evaluation of the RK4 runs, their samples taken off."""
    return min((r["tracking_s"] - SAMPLES * s_track * 1e-9) / r["evaluations"] * 1e9
               for r in ours if r["method"] == "rk4")


def per_sample_ns(ours, key):
    """(time `key` - integration-only time) per sample: the median of the three
    loosest Dormand-Prince runs."""
    loosest = sorted((r for r in ours if r["method"] == "dopri5"),
                     key=lambda r: -r["param"])[:3]
    return statistics.median((r[key] - r["integration_only_s"]) / (SAMPLES - 2) * 1e9
                             for r in loosest)


def frugal_runs(case, scipy, esosmc, alternatives, err):
    """(evaluations, relative error, who) of every run of every side."""
    runs = [(r["evaluations"], err(r["mean_abs_error_deg"]),
             f"esosmc {NAMES[r['method']]} {r['param']:.0e}")
            for r in esosmc["runs"] if r["case"] == case]
    runs += [(r["nfev"], err(r["mean_abs_error_deg"]), f"scipy {r['method']} {r['rtol']:.0e}")
             for r in scipy[case]["runs"]]
    runs += [(r["nfev"], err(r["mean_abs_error_deg"]), f"{NAMES[r['method']]} {r['rtol']:.0e}")
             for r in alternatives[case]["runs"]]
    return runs


def best(runs, eps, key):
    ok = [r for r in runs if r[1] <= eps]
    return min(ok, key=key) if ok else None


def case_rows(case, scipy, esosmc, alternatives):
    ref = scipy[case]["reference"]["pidsmc"]["mean_abs_error_deg"]
    err = lambda m: abs(m - ref) / abs(ref)  # noqa: E731
    ours = [r for r in esosmc["runs"] if r["case"] == case
            and not (r["method"] == "dopri5" and r["param"] < 1e-12)]
    s_track = per_sample_ns(ours, "tracking_s")
    s_full = per_sample_ns(ours, "wall_s")
    e = per_evaluation_ns(ours, s_track)
    print(f"{case}: one evaluation e = {e:.1f} ns; one sample s = {s_track:.1f} ns "
          f"(tracking metrics), {s_full:.1f} ns (every metric); {SAMPLES} samples")
    print(f"  {'level':>7} {'N_min':>7} {'by':<26} {'limit':>9} {'tracking':>9} {'ratio':>6}"
          f" {'count':>6} {'evals':>6} {'own':>5}  {'limit':>9} {'every':>9} {'ratio':>6}")
    frugal = frugal_runs(case, scipy, esosmc, alternatives, err)
    tracking = [(r["tracking_s"], err(r["mean_abs_error_deg"]),
                 f"{NAMES[r['method']]} {r['param']:.0e}", r["evaluations"]) for r in ours]
    full = [(r["wall_s"], err(r["mean_abs_error_deg"]),
             f"{NAMES[r['method']]} {r['param']:.0e}", r["evaluations"]) for r in ours]
    rows = []
    for eps in LEVELS:
        n = best(frugal, eps, key=lambda r: r[0])
        t = best(tracking, eps, key=lambda r: r[0])
        f = best(full, eps, key=lambda r: r[0])
        if n is None or t is None or f is None:
            print(f"  {eps:7.0e} (no esosmc run, or no run of any side, reaches this level)")
            continue
        lim_t = (n[0] * e + SAMPLES * s_track) * 1e-9
        lim_f = (n[0] * e + SAMPLES * s_full) * 1e-9
        own = (t[3] * e + SAMPLES * s_track) * 1e-9
        row = dict(level=eps, fewest_evaluations=n[0], fewest_by=n[2],
                   limit_tracking_s=lim_t, tracking_s=t[0], tracking_by=t[2],
                   tracking_evaluations=t[3], tracking_ratio=t[0] / lim_t,
                   count_ratio=t[3] / n[0], evaluations_ratio=own / lim_t,
                   own_ratio=t[0] / own,
                   limit_full_s=lim_f, full_s=f[0], full_by=f[2], full_ratio=f[0] / lim_f)
        rows.append(row)
        print(f"  {eps:7.0e} {n[0]:7d} {n[2]:<26} {lim_t * 1e3:7.3f}ms {t[0] * 1e3:7.3f}ms "
              f"{row['tracking_ratio']:6.2f} {row['count_ratio']:6.2f} "
              f"{row['evaluations_ratio']:6.2f} {row['own_ratio']:5.2f}"
              f"  {lim_f * 1e3:7.3f}ms {f[0] * 1e3:7.3f}ms {row['full_ratio']:6.2f}"
              f"   (tracking by {t[2]}, {t[3]} evaluations)")
    return dict(evaluation_ns=e, sample_tracking_ns=s_track, sample_full_ns=s_full, levels=rows)


def main(argv):
    scipy, esosmc, alternatives = load(argv[1]), load(argv[2]), load(argv[3])
    out = argv[argv.index("--json") + 1] if "--json" in argv else None
    report = {"samples": SAMPLES, "tracking_target": TRACKING_TARGET,
              "full_target": FULL_TARGET, "cases": {}}
    for case in CASES:
        report["cases"][case] = case_rows(case, scipy, esosmc, alternatives)
    levels = [r for c in report["cases"].values() for r in c["levels"]]
    worst_t = max(r["tracking_ratio"] for r in levels)
    worst_f = max(r["full_ratio"] for r in levels)
    met_t = sum(r["tracking_ratio"] <= TRACKING_TARGET for r in levels)
    met_f = sum(r["full_ratio"] <= FULL_TARGET for r in levels)
    report.update(worst_tracking_ratio=worst_t, worst_full_ratio=worst_f)
    print(f"worst ratio to the limit: tracking metrics {worst_t:.2f} (target <= "
          f"{TRACKING_TARGET}, met in {met_t} of {len(levels)}), every metric {worst_f:.2f} "
          f"(target <= {FULL_TARGET}, met in {met_f} of {len(levels)})")
    if out:
        with open(out, "w") as f:
            json.dump(report, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main(sys.argv)
