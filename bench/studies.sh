#!/usr/bin/env bash
# The speed targets of `esosmc montecarlo` and `esosmc tune` (BENCHMARKS.md,
# "Studies"): 10 000 Monte Carlo samples of case 2 (both controllers, dopri5,
# tracking metrics) within 2 s, and a tune of one controller on case 2 with
# 2000 evaluations within 5 s, on every core; then the optimiser comparison
# (cargo bench --bench optimiser) and the lanes against the scalar runs
# (cargo bench --bench lanes). Each timing is the best of three; the
# machine may be shared, so samples per second per core are printed too (from
# the CPU time, which other loads do not inflate as much as the wall time).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_INCREMENTAL=0
cargo build --release --quiet
bin=target/release/esosmc
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cores=$(nproc)

best() { # best of three: wall and CPU seconds of "$@"
    local wall=999 cpu=999
    for _ in 1 2 3; do
        /usr/bin/time -f "%e %U %S" -o "$tmp/t" "$@" > /dev/null
        read -r w u s < "$tmp/t"
        c=$(echo "$u + $s" | bc -l)
        if (( $(echo "$w < $wall" | bc -l) )); then wall=$w; cpu=$c; fi
    done
    echo "$wall $cpu"
}

read -r wall cpu < <(best "$bin" montecarlo scenarios/study/case2_uncertain.toml --samples 10000)
echo "montecarlo: 10000 samples × 2 controllers of case 2: ${wall} s wall, ${cpu} s CPU on ${cores} cores"
echo "  $(echo "10000 / $wall" | bc -l | xargs printf '%.0f') samples/s, \
$(echo "10000 / $cpu" | bc -l | xargs printf '%.0f') samples/s per core (CPU time)"

# One controller (ESO-based SMC) of the case 2 tune, a budget of 2000
# evaluations, as the file has it (integrator = "auto") and, side by side,
# with dopri5 alone.
python3 - "$tmp/one.toml" "$tmp/one_dopri5.toml" <<'PY'
import sys
text = open("scenarios/study/case2_tune.toml").read()
head, tail = text.split('[[tune.controller]]\nname = "ESO-based PIDSMC"')
open(sys.argv[1], "w").write(head)
dopri5 = head.replace('integrator = "auto"', 'integrator = "dopri5"')
assert dopri5 != head
open(sys.argv[2], "w").write(dopri5)
PY
for one in one one_dopri5; do
    read -r wall cpu < <(best "$bin" tune "$tmp/$one.toml" --budget 2000)
    evals=$("$bin" tune "$tmp/$one.toml" --budget 2000 | sed -n 's/.* after \([0-9]*\) evaluations/\1/p')
    echo "tune ($one): ESO-based SMC on case 2, budget 2000, $evals evaluations: ${wall} s wall, ${cpu} s CPU on ${cores} cores"
    echo "  $(echo "$evals / $cpu" | bc -l | xargs printf '%.0f') evaluations/s per core (CPU time)"
done

cargo bench --quiet --bench optimiser

# The lockstep lanes against the scalar runs, side by side on one core.
cargo bench --quiet --bench lanes
