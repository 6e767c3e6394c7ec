"""Work-precision diagrams and the equal-accuracy speed ratios, esosmc against scipy.

Inputs (JSON):
  scipy   bench/python/scipy_results.json      (bench/python/work_precision.py)
  esosmc  the output of `cargo run --release --example work_precision`
  --alternatives ALT (optional) bench/python/alternatives_results.json
          (bench/python/alternatives.py: odeint with a Python and a numba
          right-hand side, a numba Dormand-Prince loop)

esosmc's methods: RK4 (fixed steps), Dormand-Prince 5(4), DOP853 and RODAS4
(tolerances).

Error measure: relative error of the PIDSMC's mean |e| (for the arm, the mean over
the two joints) against the reference run of scipy's DOP853 at rtol = atol = 1e-13.
esosmc's own Dormand-Prince run at rtol = 1e-13 is checked against that reference
(and printed): it is a second, independent reference.

Like for like: scipy's timed region integrates and samples the state at the 10 001
output times (the metric is computed afterwards, untimed); esosmc's curves are its
tracking-only runs (`tracking_s`: integration, the state at the 10 001 samples, and
the tracking metrics accumulated, as `esosmc run --tracking-only`). A dashed curve
shows esosmc's Dormand-Prince with all ten metrics (`wall_s`: the law and the plant
evaluated at every sample, as `esosmc run --metrics-only`).

For each accuracy level eps in 1e-3 ... 1e-8, each side's best time is the fastest of
its runs whose error is <= eps (any method, any setting); the ratio is
scipy_best / esosmc_best; the same with all metrics and with the integration alone
is printed beside it.

With --alternatives, a second table per case: esosmc's best time at each level
beside the best time of each Python alternative (solve_ivp's best method,
odeint, odeint with the numba right-hand side, the numba Dormand-Prince loop),
and the ratio of the best of them to esosmc's best: the headline ratio
(ratios.json: "best_python" per level, "worst_ratio_best_python").

Writes one PNG and one SVG per case (log-log error against wall time per run, with
scipy's best / 300 dotted, and with --alternatives the best Python alternative / 3
dash-dotted) to OUTDIR, prints the ratio tables, and writes OUTDIR/ratios.json.

Run:  /tmp/benchenv/bin/python bench/python/plot_work_precision.py SCIPY ESOSMC OUTDIR
          [--alternatives ALT]
"""

import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

plt.rcParams["svg.hashsalt"] = "esosmc"  # deterministic element ids in the SVGs

CASES = (("case1", "Case 1 (r = 1 rad, d = 0)"),
         ("case4", "Case 4 (50 sin 9t, then 50 sin 24t)"),
         ("arm", "Two-link arm (quintic moves)"))
LEVELS = [10.0 ** -k for k in range(3, 9)]
FLOOR = 1e-16  # errors below this are plotted at the floor
NAMES = {"rk4": "esosmc RK4", "dopri5": "esosmc Dormand-Prince 5(4)",
         "dop853": "esosmc DOP853", "rodas4": "esosmc RODAS4 (Rosenbrock)"}
# The Python alternatives (alternatives.py), in the order of the table's columns.
ALT_NAMES = {"odeint": "odeint (LSODA), Python RHS",
             "odeint_numba": "odeint (LSODA), numba RHS",
             "numba_dopri5": "numba Dormand-Prince 5(4) loop"}
ALT_SHORT = {"solve_ivp": "solve_ivp", "odeint": "odeint", "odeint_numba": "odeint+numba",
             "numba_dopri5": "numba DP5"}


def load(path):
    with open(path) as f:
        return json.load(f)


def series(scipy, esosmc, case, alternatives=None):
    ref = scipy[case]["reference"]["pidsmc"]["mean_abs_error_deg"]
    out = {}
    if alternatives is not None:
        for r in alternatives[case]["runs"]:
            out.setdefault(ALT_NAMES[r["method"]], []).append(
                (r["wall_s"], abs(r["mean_abs_error_deg"] - ref) / abs(ref), r["rtol"]))
    for r in scipy[case]["runs"]:
        out.setdefault(f"scipy {r['method']}", []).append(
            (r["wall_s"], abs(r["mean_abs_error_deg"] - ref) / abs(ref), r["rtol"]))
    for r in esosmc["runs"]:
        if r["case"] != case:
            continue
        name = NAMES[r["method"]]
        err = abs(r["mean_abs_error_deg"] - ref) / abs(ref)
        out.setdefault(name, []).append((r["tracking_s"], err, r["param"]))
        if r["method"] == "dopri5":
            out.setdefault("esosmc Dormand-Prince 5(4), all metrics", []).append(
                (r["wall_s"], err, r["param"]))
    return ref, out


def best_time(points, eps):
    times = [p[0] for p in points if p[1] <= eps]
    return min(times) if times else math.inf


def best_setting(points, eps):
    """The method and parameter of the fastest point reaching eps."""
    ok = [p for p in points if p[1] <= eps]
    if not ok:
        return None
    t, _, param, name = min(ok)
    return f"{name.replace('esosmc ', '').split(' (')[0]} {param:.0e}"


def python_table(case, s, ours_pts, scipy_pts):
    """Per level: esosmc's best, each Python alternative's best, and the ratio of
    the best alternative to esosmc's best. Prints the table; returns its rows."""
    sides = {"solve_ivp": scipy_pts}
    for key, name in ALT_NAMES.items():
        sides[key] = s.get(name, [])
    print(f"  {case}: against each Python alternative (best time reaching the level)")
    print(f"  {'level':>7} {'esosmc':>10} " + " ".join(f"{ALT_SHORT[k]:>12}" for k in sides)
          + f"   {'best Python':>12} {'ratio':>7}   esosmc best by")
    rows = []
    for eps in LEVELS:
        ours = best_time(ours_pts, eps)
        times = {k: best_time(v, eps) for k, v in sides.items()}
        best_key = min(times, key=times.get)
        best = times[best_key]
        ratio = best / ours if math.isfinite(best) and math.isfinite(ours) else None
        rows.append(dict(level=eps, esosmc_best_s=ours,
                         esosmc_best_setting=best_setting(ours_pts, eps),
                         python_best_s={k: (v if math.isfinite(v) else None)
                                        for k, v in times.items()},
                         best_python=best_key, best_python_s=best, ratio=ratio))
        cells = " ".join(f"{v * 1e3:10.3f}ms" if math.isfinite(v) else f"{'n/a':>12}"
                         for v in times.values())
        rtxt = f"{ratio:7.2f}" if ratio is not None else "    n/a"
        print(f"  {eps:7.0e} {ours * 1e3:8.3f}ms {cells}   {ALT_SHORT[best_key]:>12} {rtxt}"
              f"   {best_setting(ours_pts, eps)}")
    return rows


def same_setting_table(case, ref, esosmc, alternatives):
    """esosmc's Dormand-Prince 5(4) against the numba Dormand-Prince loop at the
    same rtol (atol = rtol * 1e-3), 1e-3 ... 1e-8: time, evaluations, error.
    Prints the table; returns its rows."""
    ours = {r["param"]: r for r in esosmc["runs"]
            if r["case"] == case and r["method"] == "dopri5"}
    theirs = {r["rtol"]: r for r in alternatives[case]["runs"] if r["method"] == "numba_dopri5"}
    print(f"  {case}: the same method and setting, esosmc Dormand-Prince 5(4) against the numba loop")
    print(f"  {'rtol':>7} {'esosmc':>10} {'evals':>6} {'rel.err':>8}   {'numba':>10} {'evals':>6}"
          f" {'rel.err':>8}   {'ratio':>6}")
    rows = []
    for rtol in LEVELS:
        a = next((r for k, r in ours.items() if math.isclose(k, rtol)), None)
        b = next((r for k, r in theirs.items() if math.isclose(k, rtol)), None)
        if a is None or b is None:
            continue
        ea = abs(a["mean_abs_error_deg"] - ref) / abs(ref)
        eb = abs(b["mean_abs_error_deg"] - ref) / abs(ref)
        ratio = b["wall_s"] / a["tracking_s"]
        rows.append(dict(rtol=rtol, esosmc_s=a["tracking_s"], esosmc_evaluations=a["evaluations"],
                         esosmc_rel_error=ea, numba_s=b["wall_s"], numba_evaluations=b["nfev"],
                         numba_rel_error=eb, ratio=ratio))
        print(f"  {rtol:7.0e} {a['tracking_s'] * 1e3:8.3f}ms {a['evaluations']:6d} {ea:8.1e}   "
              f"{b['wall_s'] * 1e3:8.3f}ms {b['nfev']:6d} {eb:8.1e}   {ratio:6.2f}")
    return rows


def main(argv):
    alternatives = None
    if "--alternatives" in argv:
        i = argv.index("--alternatives")
        alternatives = load(argv[i + 1])
        argv = argv[:i] + argv[i + 2:]
    scipy = load(argv[1])
    esosmc = load(argv[2])
    outdir = argv[3]
    os.makedirs(outdir, exist_ok=True)
    styles = {
        "esosmc RK4": dict(marker="s", color="tab:blue"),
        "esosmc Dormand-Prince 5(4)": dict(marker="o", color="tab:green"),
        "esosmc DOP853": dict(marker="P", color="tab:olive"),
        "esosmc RODAS4 (Rosenbrock)": dict(marker="D", color="tab:purple"),
        "esosmc Dormand-Prince 5(4), all metrics": dict(marker="o", color="tab:green",
                                                        linestyle="--", alpha=0.5,
                                                        fillstyle="none"),
        "scipy RK45": dict(marker="^", color="tab:orange"),
        "scipy DOP853": dict(marker="v", color="tab:red"),
        ALT_NAMES["odeint"]: dict(marker="x", color="tab:brown"),
        ALT_NAMES["odeint_numba"]: dict(marker="*", color="tab:pink"),
        ALT_NAMES["numba_dopri5"]: dict(marker="h", color="tab:cyan"),
    }
    report = {"reference": "scipy DOP853 rtol=atol=1e-13, PIDSMC", "cases": {}}
    worst = math.inf
    worst_python = math.inf
    for case, title in CASES:
        ref, s = series(scipy, esosmc, case, alternatives)
        own = [r for r in esosmc["runs"]
               if r["case"] == case and r["method"] == "dopri5" and r["param"] == 1e-13]
        own_dev = abs(own[0]["mean_abs_error_deg"] - ref) / abs(ref) if own else None
        fig, ax = plt.subplots(figsize=(7.5, 5.6))
        for name, pts in s.items():
            pts = sorted(pts)
            if name.startswith("esosmc Dormand-Prince 5(4)"):
                pts = [p for p in pts if p[2] >= 1e-12]  # 1e-13 is the second reference
            ax.plot([p[0] for p in pts], [max(p[1], FLOOR) for p in pts], label=name,
                    linewidth=1.2, markersize=5, **styles[name])
        # The 300x target: scipy's best time reaching each accuracy, divided by 300.
        scipy_all = [p for n, v in s.items() if n.startswith("scipy") for p in v]
        grid = [10 ** (-3 - 5 * k / 200) for k in range(201)]
        target = [(best_time(scipy_all, eps) / 300, eps) for eps in grid]
        target = [p for p in target if math.isfinite(p[0])]
        ax.plot([p[0] for p in target], [p[1] for p in target], color="grey",
                linestyle=":", linewidth=1.2, label="scipy's best / 300 (target)")
        if alternatives is not None:
            python_all = scipy_all + [p for n, v in s.items() if n in ALT_NAMES.values()
                                      for p in v]
            target = [(best_time(python_all, eps) / 3, eps) for eps in grid]
            target = [p for p in target if math.isfinite(p[0])]
            ax.plot([p[0] for p in target], [p[1] for p in target], color="black",
                    linestyle="-.", linewidth=1.0,
                    label="best Python alternative / 3 (target)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per run (s)")
        ax.set_ylabel("relative error of mean |e|")
        ax.set_title(f"{title}: PIDSMC, T = 10 s, samples every 1 ms")
        ax.grid(True, which="both", alpha=0.3)
        ax.axhspan(1e-8, 1e-3, color="grey", alpha=0.07, lw=0)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=8,
                  frameon=False)
        note = "reference: scipy DOP853, rtol = atol = 1e-13"
        if own_dev is not None:
            note += f"; esosmc Dormand-Prince at 1e-13 differs by {own_dev:.1e}"
        ax.text(0.99, 0.99, note, transform=ax.transAxes, ha="right", va="top", fontsize=7)
        fig.tight_layout()
        path = os.path.join(outdir, f"work_precision_{case}.png")
        fig.savefig(path, dpi=120)
        # No date and fixed element ids: the same data give the same bytes.
        fig.savefig(path[:-len(".png")] + ".svg", metadata={"Date": None})
        plt.close(fig)

        scipy_pts = [p for n, v in s.items() if n.startswith("scipy") for p in v]
        # (Each point also names its method, for the table.)
        ours_pts = [p + (n,) for n, v in s.items() if n in NAMES.values()
                    for p in v if not (n.endswith("5(4)") and p[2] < 1e-12)]
        full_pts = [p for p in s["esosmc Dormand-Prince 5(4), all metrics"] if p[2] >= 1e-12]
        full_pts += [(r["wall_s"], abs(r["mean_abs_error_deg"] - ref) / abs(ref), r["param"])
                     for r in esosmc["runs"]
                     if r["case"] == case and r["method"] in ("rk4", "dop853", "rodas4")]
        # The integration alone (Dormand-Prince with two output samples), at the
        # accuracy of the full run.
        bare_pts = [(r["integration_only_s"],
                     abs(r["mean_abs_error_deg"] - ref) / abs(ref), r["param"])
                    for r in esosmc["runs"]
                    if r["case"] == case and r.get("integration_only_s") and r["param"] >= 1e-12]
        rows = []
        for eps in LEVELS:
            a, b = best_time(scipy_pts, eps), best_time(ours_pts, eps)
            c = best_time(bare_pts, eps)
            d = best_time(full_pts, eps)
            ratio = a / b if math.isfinite(a) and math.isfinite(b) else None
            bare = a / c if math.isfinite(a) and math.isfinite(c) else None
            full = a / d if math.isfinite(a) and math.isfinite(d) else None
            if ratio is not None:
                worst = min(worst, ratio)
            rows.append(dict(level=eps, scipy_best_s=a, esosmc_best_s=b, ratio=ratio,
                             esosmc_best_setting=best_setting(ours_pts, eps),
                             esosmc_all_metrics_s=d, all_metrics_ratio=full,
                             esosmc_integration_only_s=c, integration_only_ratio=bare))
        report["cases"][case] = dict(reference=ref, esosmc_dopri5_1e13_rel_dev=own_dev,
                                     levels=rows, figure=path)
        print(f"{case}: reference mean|e| = {ref!r} deg; esosmc dopri5 rtol 1e-13 differs by "
              f"{own_dev:.2e}" if own_dev is not None else f"{case}: reference {ref!r}")
        print(f"  {'level':>7} {'scipy best':>12} {'esosmc best':>12} {'ratio':>8}"
              f"   {'all metrics':>12} {'ratio':>6}   {'integration only':>16} {'ratio':>6}"
              f"   esosmc best by")
        for r in rows:
            ratio = f"{r['ratio']:8.1f}" if r["ratio"] is not None else "     n/a"
            bare = (f"{r['esosmc_integration_only_s'] * 1e3:14.3f}ms "
                    f"{r['integration_only_ratio']:6.0f}"
                    if r["integration_only_ratio"] is not None else f"{'n/a':>23}")
            full = (f"{r['esosmc_all_metrics_s'] * 1e3:10.3f}ms {r['all_metrics_ratio']:6.0f}"
                    if r["all_metrics_ratio"] is not None else f"{'n/a':>19}")
            print(f"  {r['level']:7.0e} {r['scipy_best_s'] * 1e3:10.3f}ms "
                  f"{r['esosmc_best_s'] * 1e3:10.3f}ms {ratio}   {full}   {bare}"
                  f"   {r['esosmc_best_setting']}")
        if alternatives is not None:
            rows_py = python_table(case, s, ours_pts, scipy_pts)
            report["cases"][case]["best_python"] = rows_py
            report["cases"][case]["same_dopri5_setting"] = same_setting_table(
                case, ref, esosmc, alternatives)
            worst_python = min([worst_python] + [r["ratio"] for r in rows_py
                                                 if r["ratio"] is not None])
    report["worst_ratio"] = worst
    print(f"worst equal-accuracy ratio over cases and levels 1e-3..1e-8: {worst:.1f}x")
    if alternatives is not None:
        report["worst_ratio_best_python"] = worst_python
        print(f"worst ratio against the best Python alternative, cases and levels "
              f"1e-3..1e-8: {worst_python:.2f}x")
    with open(os.path.join(outdir, "ratios.json"), "w") as f:
        json.dump(report, f, indent=1)


if __name__ == "__main__":
    main(sys.argv)
