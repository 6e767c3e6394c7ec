#!/usr/bin/env bash
# The fixed cost of one `esosmc` process: what a single short run costs beyond starting a
# process at all.
#
#   bench/startup.sh [REPEATS]        (default 300; needs perf, from linux-perf)
#
# Side by side, interleaved in rounds of REPEATS/10 calls so that a change of the machine's
# load hits every row, each with `perf stat -r`:
#   hello      a Rust "hello world" (rustc -O): the operating system's part, the baseline;
#   hello-static   the same linked statically (-C target-feature=+crt-static): no dynamic
#              loader, the floor of a static esosmc build (README, "A static binary");
#   --version  `esosmc --version`: loading the binary and parsing the command line;
#   run        `esosmc run case1_1ms.toml --metrics-only --json`: case 1 for 1 ms of
#              simulated time (about 100 RK4 steps per controller, negligible), that is
#              reading and checking the scenario, the thread pool, the two runs, the metrics
#              document, the JSON;
#   run, 1 thread   the same with RAYON_NUM_THREADS=1.
# With BASELINE=path/to/another/esosmc, its `run` and `run1` rows too (base-run, base-run1),
# for a change measured side by side.
# The fixed cost of a run is its wall time minus hello's. Prints the medians over rounds of
# the wall time and the CPU time (task-clock, every thread) per call.
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS=${1:-300}
ROUNDS=10
PER_ROUND=$(( (REPEATS + ROUNDS - 1) / ROUNDS ))
OUT=${OUT:-$PWD/target/bench-startup}
mkdir -p "$OUT"
command -v perf >/dev/null || { echo "needs perf (apt-get install linux-perf)" >&2; exit 2; }

if [ -z "${ESOSMC:-}" ]; then
    cargo build --release -q
    ESOSMC=$PWD/target/release/esosmc
fi
printf 'fn main() { println!("hello"); }\n' > "$OUT/hello.rs"
rustc -O -o "$OUT/hello" "$OUT/hello.rs"
rustc -O -C target-feature=+crt-static -o "$OUT/hello-static" "$OUT/hello.rs"
sed 's/^duration_s = .*/duration_s = 1e-3/' scenarios/paper/case1.toml > "$OUT/case1_1ms.toml"
"$ESOSMC" run "$OUT/case1_1ms.toml" --metrics-only --json > /dev/null

# One `perf stat -r N` of a command: "wall_ms cpu_ms" per call.
measure() {
    perf stat -r "$PER_ROUND" -x, -e task-clock -o "$OUT/stat.txt" -- "$@" > /dev/null 2>&1 \
        || { echo "failed: $*" >&2; exit 1; }
    local cpu_ms
    cpu_ms=$(awk -F, '/task-clock/ {print $1}' "$OUT/stat.txt")
    # perf's CSV mode has no elapsed time: time the same number of calls here.
    local start end
    start=$(date +%s%N)
    for _ in $(seq "$PER_ROUND"); do "$@" > /dev/null 2>&1; done
    end=$(date +%s%N)
    awk -v w="$(( (end - start) / PER_ROUND ))" -v c="$cpu_ms" 'BEGIN { printf "%.4f %.4f\n", w / 1e6, c }'
}

NAMES=(hello hello-static version run run1)
[ -z "${BASELINE:-}" ] || NAMES+=(base-run base-run1)
: > "$OUT/rounds.txt"
for round in $(seq "$ROUNDS"); do
    echo "hello $(measure "$OUT/hello")" >> "$OUT/rounds.txt"
    echo "hello-static $(measure "$OUT/hello-static")" >> "$OUT/rounds.txt"
    echo "version $(measure "$ESOSMC" --version)" >> "$OUT/rounds.txt"
    echo "run $(measure "$ESOSMC" run "$OUT/case1_1ms.toml" --metrics-only --json)" >> "$OUT/rounds.txt"
    echo "run1 $(RAYON_NUM_THREADS=1 measure "$ESOSMC" run "$OUT/case1_1ms.toml" --metrics-only --json)" >> "$OUT/rounds.txt"
    if [ -n "${BASELINE:-}" ]; then
        echo "base-run $(measure "$BASELINE" run "$OUT/case1_1ms.toml" --metrics-only --json)" >> "$OUT/rounds.txt"
        echo "base-run1 $(RAYON_NUM_THREADS=1 measure "$BASELINE" run "$OUT/case1_1ms.toml" --metrics-only --json)" >> "$OUT/rounds.txt"
    fi
done

median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
echo "== fixed cost of one process (medians of $ROUNDS rounds of $PER_ROUND calls; load $(cut -d' ' -f1-3 /proc/loadavg))"
HELLO=$(awk '$1 == "hello" {print $2}' "$OUT/rounds.txt" | median)
printf "%-16s %10s %10s %14s\n" "" "wall ms" "cpu ms" "wall - hello"
for n in "${NAMES[@]}"; do
    w=$(awk -v n="$n" '$1 == n {print $2}' "$OUT/rounds.txt" | median)
    c=$(awk -v n="$n" '$1 == n {print $3}' "$OUT/rounds.txt" | median)
    printf "%-16s %10.3f %10.3f %14.3f\n" "$n" "$w" "$c" "$(awk -v a="$w" -v b="$HELLO" 'BEGIN {print a - b}')"
done
