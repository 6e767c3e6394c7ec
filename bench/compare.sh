#!/usr/bin/env bash
# Side-by-side performance comparisons of esosmc, in one command, with ratios.
#
#   bench/compare.sh [--quick] [--no-scipy] [--no-alternatives] [--no-criterion]
#                    [--only-precision]
#
# 1. Same algorithm against C: case 1, both controllers, T = 1000 s, dt = 1e-5,
#    `esosmc run FILE --metrics-only --json` against bench/c/case1_loop (gcc -O3).
#    Results must agree to 1e-9 (checked). Two pairings:
#      single thread: RAYON_NUM_THREADS=1 esosmc vs the C loop running both
#                     controllers one after the other (the like-for-like ratio);
#      two threads:   esosmc's default pool (the two controllers in parallel) vs
#                     two C processes in parallel, one per controller.
#    Each timing is the best of REPEATS runs (wall clock, process start included).
# 2. Streaming metrics: peak RSS of `--metrics-only` runs of 10 s and 1000 s,
#    and of `run --out` (the time series streamed to disk) of 10 s and 100 s.
# 3. Equal accuracy against Python: work-precision sweeps, case by case (case 1,
#    case 4, the arm; each case's sides run one after the other, so that a change
#    of the machine's load between cases hits every side), of esosmc (in-process,
#    examples/work_precision.rs), scipy's solve_ivp (bench/python/work_precision.py)
#    and the alternatives a performance-minded Python user would pick
#    (bench/python/alternatives.py: odeint/LSODA with the Python right-hand side,
#    odeint with a numba right-hand side, a numba Dormand-Prince 5(4) loop,
#    bench/python/numba_dopri.py, whose agreement with the reference is checked
#    first); the diagrams (bench/figures/), the speed ratio against solve_ivp and
#    the headline ratio against the best of the Python alternatives, at accuracies
#    1e-3 ... 1e-8.
# 3b. The distance to the limit (needs part 3): per case and level, esosmc's best
#    time over (the fewest evaluations any run of any side took) x (the cost of one
#    evaluation) + the samples x (the cost of one sample), both measured in part 3's
#    esosmc runs (bench/python/limit.py); targets 1.5 (tracking metrics), 2 (every metric).
# 4. Criterion: the controller update (f64, f32), the ESO step, one RK4 step of
#    the closed loop, the libm calls of one evaluation of each problem.
# 5. The evaluation budget of 300x (needs parts 3 and 4): per case and level, the
#    most evaluations a run 300x faster than scipy may take when each costs at
#    least its libm calls and the control law (bench/python/evaluation_budget.py).
# 6. The fixed cost of one process (bench/startup.sh, needs perf): a 1-ms run of case 1
#    against a hello-world process, medians of interleaved rounds.
#
# --quick: T = 100 s for part 1 and one repetition; --no-scipy: reuse
# bench/python/scipy_results.json; --no-alternatives: reuse
# bench/python/alternatives_results.json; --no-criterion: skip parts 4 and 5;
# --only-precision: part 3 alone (with the machine's description and load).
# Python: /tmp/benchenv (created from bench/python/requirements.txt if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

T=1000
REPEATS=3
SCIPY=1
ALTERNATIVES=1
CRITERION=1
ONLY_PRECISION=0
for a in "$@"; do
    case "$a" in
        --quick) T=100; REPEATS=1 ;;
        --no-scipy) SCIPY=0 ;;
        --no-alternatives) ALTERNATIVES=0 ;;
        --no-criterion) CRITERION=0 ;;
        --only-precision) ONLY_PRECISION=1; CRITERION=0 ;;
        *) echo "unknown option $a" >&2; exit 2 ;;
    esac
done
DT=1e-5
OUT=${OUT:-$ROOT/target/bench-compare}
mkdir -p "$OUT"
PY=${PY:-/tmp/benchenv/bin/python}
if [ ! -x "$PY" ]; then
    python3 -m venv /tmp/benchenv
    /tmp/benchenv/bin/pip install -q -r bench/python/requirements.txt
fi
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "needs /usr/bin/time (apt-get install time)" >&2; exit 2; }

echo "== machine"
echo "nproc: $(nproc)"
lscpu | grep -E "Model name|^CPU\(s\)|Thread|MHz" || true
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
rustc --version
gcc --version | head -1

echo "== build"
if [ "$ONLY_PRECISION" = 1 ]; then
    cargo build --release --quiet --example work_precision
else
    cargo build --release --quiet --bin esosmc --example work_precision
    make -C bench/c --quiet
fi
ESOSMC=$ROOT/target/release/esosmc
CLOOP=$ROOT/bench/c/case1_loop
now() { date +%s.%N; }
load() { cut -d' ' -f1-3 /proc/loadavg; }

if [ "$ONLY_PRECISION" = 0 ]; then

# ---------------------------------------------------------------- 1. against C
echo "== 1. case 1, T = $T s, dt = $DT, both controllers: esosmc against C (gcc -O3)"
sed -E -e "s/^duration_s = 10\.0\b.*/duration_s = $T.0/" -e "s/^step_s = 1e-5\b.*/step_s = $DT/" \
    scenarios/paper/case1.toml > "$OUT/case1_long.toml"
grep -q "^duration_s = $T.0$" "$OUT/case1_long.toml" && grep -q "^step_s = $DT$" "$OUT/case1_long.toml"

# Wall time of one run of a command, in seconds.
once() { local t0 t1; t0=$(now); "$@"; t1=$(now); echo "$t1 - $t0" | bc -l; }
rust1() { RAYON_NUM_THREADS=1 "$ESOSMC" run "$OUT/case1_long.toml" --metrics-only --json > "$OUT/esosmc_1t.json"; }
rust2() { "$ESOSMC" run "$OUT/case1_long.toml" --metrics-only --json > "$OUT/esosmc_2t.json"; }
c1() { "$CLOOP" "$DT" "$T" both > "$OUT/c_seq.jsonl" 2> "$OUT/c_seq.err"; }
c2() {
    "$CLOOP" "$DT" "$T" smc > "$OUT/c_smc.jsonl" 2> /dev/null &
    local p=$!
    "$CLOOP" "$DT" "$T" pidsmc > "$OUT/c_pid.jsonl" 2> /dev/null
    wait $p
}
# Interleaved, so that a change in the machine's load hits both sides alike.
RS1=(); CS1=(); RS2=(); CS2=()
for i in $(seq "$REPEATS"); do
    d=$(once rust1); RS1+=("$d"); printf "  run %d: esosmc 1 thread  %7.2f s\n" "$i" "$d"
    d=$(once c1);    CS1+=("$d"); printf "  run %d: C sequential     %7.2f s\n" "$i" "$d"
    d=$(once rust2); RS2+=("$d"); printf "  run %d: esosmc 2 threads %7.2f s\n" "$i" "$d"
    d=$(once c2);    CS2+=("$d"); printf "  run %d: C 2 processes    %7.2f s\n" "$i" "$d"
done
min() { printf '%s\n' "$@" | sort -g | head -1; }
R1=$(min "${RS1[@]}"); C1=$(min "${CS1[@]}"); R2=$(min "${RS2[@]}"); C2=$(min "${CS2[@]}")
cat "$OUT/c_smc.jsonl" "$OUT/c_pid.jsonl" > "$OUT/c_par.jsonl"

"$PY" - "$OUT" <<'EOF'
import json, sys
out = sys.argv[1]
def rust(path):
    d = json.load(open(path))
    return {("eso-smc" if "PIDSMC" not in r["controller"] else "eso-pidsmc"): r["channels"][0]
            for r in d["results"]}
def c(path):
    return {j["controller"]: j for j in map(json.loads, open(path))}
worst = 0.0
for rs, cs in (("esosmc_1t.json", "c_seq.jsonl"), ("esosmc_2t.json", "c_par.jsonl")):
    a, b = rust(f"{out}/{rs}"), c(f"{out}/{cs}")
    for ctrl in ("eso-smc", "eso-pidsmc"):
        for k in ("mean_abs_error_deg", "max_abs_error_deg", "rms_error_deg", "samples"):
            x, y = a[ctrl][k], b[ctrl][k]
            d = abs(x - y) / abs(y) if y else abs(x - y)
            worst = max(worst, d)
print(f"  agreement with C: largest relative difference {worst:.3e} "
      f"({'OK' if worst <= 1e-9 else 'FAILED'}: must be <= 1e-9)")
sys.exit(0 if worst <= 1e-9 else 1)
EOF
RATIO1=$(echo "$R1 / $C1" | bc -l)
RATIO2=$(echo "$R2 / $C2" | bc -l)
printf "  single thread (like for like): esosmc %.2f s, C %.2f s, ratio %.3f\n" "$R1" "$C1" "$RATIO1"
printf "  two threads:                   esosmc %.2f s, C %.2f s, ratio %.3f\n" "$R2" "$C2" "$RATIO2"

# ------------------------------------------------------------ 2. streaming RSS
echo "== 2. --metrics-only peak RSS, case 1, 10 s against 1000 s"
sed -E "s/^duration_s = 10\.0\b.*/duration_s = 1000.0/" scenarios/paper/case1.toml > "$OUT/case1_1000.toml"
grep -q "^duration_s = 1000.0$" "$OUT/case1_1000.toml"
rss() { $TIME -f "%M" "$ESOSMC" run "$1" --metrics-only --json 2>&1 >/dev/null | tail -1; }
RSS10=$(rss scenarios/paper/case1.toml)
RSS1000=$(rss "$OUT/case1_1000.toml")
RSSR=$(echo "$RSS1000 / $RSS10" | bc -l)
printf "  peak RSS: 10 s %d KiB, 1000 s %d KiB, ratio %.3f (target <= 1.10)\n" "$RSS10" "$RSS1000" "$RSSR"
echo "== 2b. run --out (time series streamed to disk) peak RSS, case 1, 10 s against 100 s"
sed -E "s/^duration_s = 10\.0\b.*/duration_s = 100.0/" scenarios/paper/case1.toml > "$OUT/case1_100.toml"
grep -q "^duration_s = 100.0$" "$OUT/case1_100.toml"
rss_out() {
    rm -rf "$OUT/stream_out"
    $TIME -f "%M" "$ESOSMC" run "$1" --out "$OUT/stream_out" 2>&1 >/dev/null | tail -1
    rm -rf "$OUT/stream_out"
}
SRSS10=$(rss_out scenarios/paper/case1.toml)
SRSS100=$(rss_out "$OUT/case1_100.toml")
SRSSR=$(echo "$SRSS100 / $SRSS10" | bc -l)
printf "  peak RSS: 10 s %d KiB, 100 s %d KiB (10x the samples), ratio %.3f (target <= 1.10)\n" "$SRSS10" "$SRSS100" "$SRSSR"

fi # ONLY_PRECISION = 0

# ------------------------------------------------------------ 3. against Python
echo "== 3. equal accuracy against scipy and the Python alternatives (work-precision)"
mkdir -p bench/figures bench/results
SCIPY_JSON=bench/python/scipy_results.json
ALT_JSON=bench/python/alternatives_results.json
ALT_QUICK=()
[ "$REPEATS" = 1 ] && ALT_QUICK=(--quick)
if [ "$ALTERNATIVES" = 1 ]; then
    # The numba Dormand-Prince loop against the reference (exit 1 if off by > 1e-9).
    (cd bench/python && "$PY" numba_dopri.py) | sed 's/^/  /'
fi
T3=$(now)
for case in case1 case4 arm; do
    echo "  $case: load average before: $(load)"
    t0=$(now)
    "$ROOT/target/release/examples/work_precision" --case "$case" > "$OUT/esosmc_$case.json" \
        2> "$OUT/esosmc_$case.log"
    printf "  %s: esosmc sweep done (%d configurations, %.0f s)\n" "$case" \
        "$(grep -c . "$OUT/esosmc_$case.log")" "$(echo "$(now) - $t0" | bc -l)"
    ref="$ROOT/$SCIPY_JSON"
    if [ "$SCIPY" = 1 ]; then
        t0=$(now)
        (cd bench/python && "$PY" work_precision.py --case "$case" --out "$OUT/scipy_$case.json" \
            > "$OUT/scipy_$case.log")
        ref="$OUT/scipy_$case.json"
        printf "  %s: scipy solve_ivp sweep done (%.0f s)\n" "$case" "$(echo "$(now) - $t0" | bc -l)"
    fi
    if [ "$ALTERNATIVES" = 1 ]; then
        t0=$(now)
        (cd bench/python && "$PY" alternatives.py --case "$case" --reference "$ref" \
            --out "$OUT/alternatives_$case.json" "${ALT_QUICK[@]}" > "$OUT/alternatives_$case.log")
        printf "  %s: odeint, odeint+numba, numba Dormand-Prince sweeps done (%.0f s)\n" "$case" \
            "$(echo "$(now) - $t0" | bc -l)"
    fi
done
echo "  load average after part 3: $(load); part 3 took $(printf '%.0f' "$(echo "$(now) - $T3" | bc -l)") s"
"$PY" bench/python/merge_results.py runs bench/results/esosmc_work_precision.json \
    "$OUT"/esosmc_case1.json "$OUT"/esosmc_case4.json "$OUT"/esosmc_arm.json
cp bench/results/esosmc_work_precision.json "$OUT/esosmc_work_precision.json"
if [ "$SCIPY" = 1 ]; then
    "$PY" bench/python/merge_results.py cases "$SCIPY_JSON" \
        "$OUT"/scipy_case1.json "$OUT"/scipy_case4.json "$OUT"/scipy_arm.json
fi
if [ "$ALTERNATIVES" = 1 ]; then
    "$PY" bench/python/merge_results.py cases "$ALT_JSON" \
        "$OUT"/alternatives_case1.json "$OUT"/alternatives_case4.json "$OUT"/alternatives_arm.json
fi
"$PY" bench/python/plot_work_precision.py "$SCIPY_JSON" \
    bench/results/esosmc_work_precision.json bench/figures --alternatives "$ALT_JSON" | sed 's/^/  /'
echo "== 3b. distance to the limit: fewest evaluations x one evaluation + samples x one sample"
"$PY" bench/python/limit.py "$SCIPY_JSON" bench/results/esosmc_work_precision.json "$ALT_JSON" \
    --json bench/results/limit.json | sed 's/^/  /'
LIMIT_T=$("$PY" -c "import json; print(json.load(open('bench/results/limit.json'))['worst_tracking_ratio'])")
LIMIT_F=$("$PY" -c "import json; print(json.load(open('bench/results/limit.json'))['worst_full_ratio'])")
WORST=$("$PY" -c "import json; print(json.load(open('bench/figures/ratios.json'))['worst_ratio'])")
WORST_PY=$("$PY" -c "import json; print(json.load(open('bench/figures/ratios.json'))['worst_ratio_best_python'])")
MISSED_PY=$("$PY" -c "
import json
d = json.load(open('bench/figures/ratios.json'))['cases']
print(', '.join(f\"{c} {r['level']:.0e} ({r['ratio']:.2f}x)\" for c, v in d.items()
                for r in v['best_python'] if r['ratio'] is None or r['ratio'] < 3) or 'none')")

# ---------------------------------------------------------------- 4. criterion
UPDATE_NS=""
if [ "$CRITERION" = 1 ]; then
    echo "== 4. criterion"
    cargo bench --quiet --bench controller --bench closed_loop --bench libm -- \
        --warm-up-time 1 --measurement-time 3 2>/dev/null > "$OUT/criterion.txt"
    grep -E "^[A-Za-z0-9_./-]+ |^[A-Za-z0-9_./-]+$|time:|thrpt:" "$OUT/criterion.txt" | grep -vE "^Found|%\]" \
        | sed -E 's/^ +/    /; s/^([^ ])/  \1/'
    # The middle (point) estimate of criterion's [low estimate high].
    UPDATE_NS=$(grep -E "^pidsmc_update_f64 .*time:" "$OUT/criterion.txt" \
        | sed -E 's/.*\[[0-9.]+ [a-z]+ ([0-9.]+ [a-z]+).*/\1/' || true)

    echo "== 5. the evaluation budget of 300x (floor: libm calls + control law per evaluation)"
    "$PY" bench/python/evaluation_budget.py bench/python/scipy_results.json \
        bench/results/esosmc_work_precision.json "${CARGO_TARGET_DIR:-target}/criterion" \
        --json bench/results/evaluation_budget.json | sed 's/^/  /'
fi

# ------------------------------------------------------------- 6. fixed cost
FIXED_MS=""
if [ "$ONLY_PRECISION" = 0 ] && command -v perf >/dev/null; then
    echo "== 6. the fixed cost of one process (bench/startup.sh)"
    ESOSMC="$ROOT/target/release/esosmc" bench/startup.sh 300 | sed 's/^/  /' | tee "$OUT/startup.txt"
    FIXED_MS=$(awk '$1 == "run" {print $4}' "$OUT/startup.txt")
fi

# ------------------------------------------------------------------- summary
echo "== targets"
verdict() { if [ "$(echo "$1" | bc -l)" = 1 ]; then echo "MET"; else echo "MISSED"; fi; }
if [ "$ONLY_PRECISION" = 0 ]; then
    printf "  fixed-step case 1 within 1.2x of C (single thread): %.3f  %s\n" "$RATIO1" "$(verdict "$RATIO1 <= 1.2")"
    printf "  same, two threads against two C processes:          %.3f  %s\n" "$RATIO2" "$(verdict "$RATIO2 <= 1.2")"
    printf "  --metrics-only RSS 1000 s within 10%% of 10 s:      %.3f  %s\n" "$RSSR" "$(verdict "$RSSR <= 1.1")"
    printf "  run --out RSS 100 s within 10%% of 10 s:            %.3f  %s\n" "$SRSSR" "$(verdict "$SRSSR <= 1.1")"
fi
printf "  >= 300x scipy at every accuracy 1e-3..1e-8 (worst): %.1fx  %s\n" "$WORST" "$(verdict "$WORST >= 300")"
printf "  >= 3x the best Python alternative at every case and accuracy 1e-3..1e-8 (worst): %.2fx  %s\n" \
    "$WORST_PY" "$(verdict "$WORST_PY >= 3")"
echo "    cells under 3x: $MISSED_PY"
printf "  per run at most 1.5x the limit, tracking metrics (worst): %.2f  %s\n" "$LIMIT_T" \
    "$(verdict "$LIMIT_T <= 1.5")"
printf "  per run at most 2x the limit, every metric (worst):        %.2f  %s\n" "$LIMIT_F" \
    "$(verdict "$LIMIT_F <= 2")"
if [ -n "$UPDATE_NS" ]; then
    printf "  f64 controller update under 10 ns (criterion):      %s  %s\n" "$UPDATE_NS" \
        "$(verdict "$(echo "$UPDATE_NS" | sed -E 's/ ns//; s/(.*) (ps|µs)/-1/') < 10")"
fi
if [ -n "$FIXED_MS" ]; then
    printf "  fixed cost of a single run at most 0.5 ms (wall, above a hello-world process): %s ms  %s\n" \
        "$FIXED_MS" "$(verdict "$FIXED_MS <= 0.5")"
fi
[ "$ONLY_PRECISION" = 1 ] || echo "  zero allocations in the loop: cargo test --test alloc"
