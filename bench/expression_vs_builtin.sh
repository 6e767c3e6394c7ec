#!/usr/bin/env bash
# The paper's case 1 with its plant written as an equation
# (scenarios/plants/case1_expression.toml, `5*dq1*cos(q1) + u1 + d1`) against
# the built-in second-order plant (scenarios/paper/case1.toml): both run
# `esosmc run FILE --metrics-only --json` on one thread, interleaved, REPEATS
# times each; prints the best wall-clock and the best CPU (user + system) time
# of each and their ratios (target: at most 1.5). On a loaded machine the CPU
# ratio is the one to read. The metrics of both agree to 1e-12
# (tests/expression_plant.rs).
#
#   bench/expression_vs_builtin.sh [REPEATS]   (default 7)
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS=${1:-7}
cargo build --release --quiet --bin esosmc
ESOSMC=target/release/esosmc
TIMES=$(mktemp)
trap 'rm -f "$TIMES"' EXIT
# Appends "LABEL WALL CPU" for one run of FILE.
once() {
    local label=$1 file=$2 out
    out=$({ RAYON_NUM_THREADS=1 /usr/bin/time -f "%e %U %S" "$ESOSMC" run "$file" \
        --metrics-only --json > /dev/null; } 2>&1)
    awk -v l="$label" '{ printf "%s %s %.3f\n", l, $1, $2 + $3 }' <<< "$out" >> "$TIMES"
}
for i in $(seq "$REPEATS"); do
    once built-in scenarios/paper/case1.toml
    once expression scenarios/plants/case1_expression.toml
    tail -n 2 "$TIMES" | awk -v i="$i" '{ w[NR] = $2; c[NR] = $3 }
        END { printf "  run %d: built-in %.3f s wall %.3f s CPU, expression %.3f s wall %.3f s CPU\n",
              i, w[1], c[1], w[2], c[2] }'
done
awk '{ if (!($1 in w) || $2 < w[$1]) w[$1] = $2; if (!($1 in c) || $3 < c[$1]) c[$1] = $3 }
    END {
        printf "best: built-in %.3f s wall %.3f s CPU, expression %.3f s wall %.3f s CPU\n",
            w["built-in"], c["built-in"], w["expression"], c["expression"]
        printf "ratio: wall %.3f, CPU %.3f (target <= 1.5)\n",
            w["expression"] / w["built-in"], c["expression"] / c["built-in"]
    }' "$TIMES"
