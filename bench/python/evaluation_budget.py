"""What 300x faster than scipy would take, level by level: an evaluation budget.

    python evaluation_budget.py SCIPY_JSON ESOSMC_JSON CRITERION_DIR [--json OUT]

A run that is 300x faster than scipy's best at an accuracy level has
T* = (scipy's best time) / 300 to spend. Every evaluation of the closed loop's
right-hand side costs at least its platform libm calls (`benches/libm.rs`) and
the control law's output per channel (`benches/controller.rs`,
`pidsmc_output_f64`): the floor. Nothing else is counted (not the observer's
derivative, not the integrator's arithmetic, not the 10 001 samples), so the
budget N* = T* / floor is generous: a run that needs more evaluations than N*
to reach the level cannot be 300x faster than scipy on this machine while it
calls the platform's libm for its sines and cosines, however the rest of its
code is written.

For each case and level the table gives T*, N*, the fewest evaluations any
esosmc run reaching the level used (and which), and the evaluations of scipy's
fastest run at that level. Where the fewest exceed N*, 300x needs a method
that reaches the level in fewer evaluations than any tried here, by the factor
shown. Where they do not, it gives, for the esosmc run nearest to the target,
what T* leaves per evaluation for everything but the floor (the observer's
derivative, the integrator's arithmetic, the samples: "rest"), beside what that
run spends on it.

Criterion's estimates are read from CRITERION_DIR (target/criterion): the
slope estimate, the middle figure criterion prints.
"""

import json
import math
import os
import sys

LEVELS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
CASES = [("case1", 1), ("case4", 1), ("arm", 2)]  # (case, controlled channels)
TARGET = 300.0
NAMES = {"rk4": "RK4", "dopri5": "Dormand-Prince", "dop853": "DOP853", "rodas4": "RODAS4"}


def load(path):
    with open(path) as f:
        return json.load(f)


def criterion_ns(root, *parts, per=1):
    """Criterion's slope (or mean) estimate in ns, divided by `per`."""
    est = load(os.path.join(root, *parts, "new", "estimates.json"))
    key = "slope" if est.get("slope") else "mean"
    return est[key]["point_estimate"] / per


def main(argv):
    scipy, esosmc, crit = load(argv[1]), load(argv[2]), argv[3]
    out = argv[argv.index("--json") + 1] if "--json" in argv else None
    law = criterion_ns(crit, "pidsmc_output_f64")
    report = {"target_ratio": TARGET, "law_output_ns": law, "cases": {}}
    print(f"floor per evaluation = libm calls + control-law output ({law:.2f} ns) per channel")
    for case, channels in CASES:
        libm = criterion_ns(crit, "libm_per_evaluation", case, per=1000)
        floor = libm + channels * law
        ref = scipy[case]["reference"]["pidsmc"]["mean_abs_error_deg"]
        err = lambda m: abs(m - ref) / abs(ref)  # noqa: E731
        sp = [(r["wall_s"], err(r["mean_abs_error_deg"]), r["nfev"], r["method"], r["rtol"])
              for r in scipy[case]["runs"]]
        ours = [(r["tracking_s"], err(r["mean_abs_error_deg"]), r["evaluations"],
                 NAMES[r["method"]], r["param"])
                for r in esosmc["runs"] if r["case"] == case
                and not (r["method"] == "dopri5" and r["param"] < 1e-12)]
        print(f"{case}: libm {libm:.2f} ns + {channels} x law = floor {floor:.2f} ns per evaluation")
        print(f"  {'level':>7} {'T* (us)':>9} {'budget N*':>10} {'fewest esosmc':>14}"
              f"  {'by':<20} {'scipy best':>10}  verdict")
        rows = []
        for eps in LEVELS:
            s_ok = [p for p in sp if p[1] <= eps]
            o_ok = [p for p in ours if p[1] <= eps]
            if not s_ok or not o_ok:
                continue
            s_best = min(s_ok)
            t_star = s_best[0] / TARGET
            budget = t_star / (floor * 1e-9)
            fewest = min(o_ok, key=lambda p: p[2])
            row = dict(level=eps, target_s=t_star, floor_ns=floor, budget_evaluations=budget,
                       fewest_evaluations=fewest[2], fewest_by=f"{fewest[3]} {fewest[4]:.0e}",
                       scipy_best_evaluations=s_best[2],
                       scipy_best_by=f"{s_best[3]} {s_best[4]:.0e}")
            if fewest[2] > budget:
                row["needs_fewer_evaluations_by"] = fewest[2] / budget
                verdict = f"out of reach: needs {fewest[2] / budget:.2f}x fewer evaluations"
            else:
                # Per evaluation, what the target leaves beyond the floor and what
                # the run is spending on it; the run nearest to the target.
                def rest(p):
                    return t_star * 1e9 / p[2] - floor, p[0] * 1e9 / p[2] - floor
                near = max((p for p in o_ok if rest(p)[0] >= 0),
                           key=lambda p: rest(p)[0] / max(rest(p)[1], 1e-12))
                left, spent = rest(near)
                row.update(left_per_evaluation_ns=left, spent_per_evaluation_ns=spent,
                           nearest_by=f"{near[3]} {near[4]:.0e}")
                verdict = (f"rest <= {left:.1f} ns/eval; nearest ({near[3]} {near[4]:.0e}, "
                           f"{near[2]} evaluations) spends {spent:.1f}")
            rows.append(row)
            print(f"  {eps:7.0e} {t_star * 1e6:9.1f} {budget:10.0f} {fewest[2]:14d}"
                  f"  {row['fewest_by']:<20} {s_best[2]:10d}  {verdict}")
        report["cases"][case] = dict(libm_ns=libm, floor_ns=floor, levels=rows)
    if out:
        with open(out, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main(sys.argv)
