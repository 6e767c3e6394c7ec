#!/usr/bin/env bash
# The paper's case 1 with its plant written as an equation
# (scenarios/plants/case1_expression.toml, `5*dq1*cos(q1) + u1 + d1`) against
# the built-in second-order plant (scenarios/paper/case1.toml): both run
# `esosmc run FILE --metrics-only --json` on one thread, interleaved, REPEATS
# times each; prints the best time of each and their ratio (target: at most
# 1.5). The metrics of both agree to 1e-12 (tests/expression_plant.rs).
#
#   bench/expression_vs_builtin.sh [REPEATS]   (default 7)
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS=${1:-7}
cargo build --release --quiet --bin esosmc
ESOSMC=target/release/esosmc
once() {
    local t0 t1
    t0=$(date +%s.%N)
    RAYON_NUM_THREADS=1 "$ESOSMC" run "$1" --metrics-only --json > /dev/null
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc -l
}
best_b=1e9
best_e=1e9
for i in $(seq "$REPEATS"); do
    b=$(once scenarios/paper/case1.toml)
    e=$(once scenarios/plants/case1_expression.toml)
    printf "  run %d: built-in %.3f s, expression %.3f s\n" "$i" "$b" "$e"
    best_b=$(echo "if ($b < $best_b) $b else $best_b" | bc -l)
    best_e=$(echo "if ($e < $best_e) $e else $best_e" | bc -l)
done
printf "best: built-in %.3f s, expression %.3f s, ratio %.3f (target <= 1.5)\n" \
    "$best_b" "$best_e" "$(echo "$best_e / $best_b" | bc -l)"
