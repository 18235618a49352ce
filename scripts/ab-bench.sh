#!/usr/bin/env bash
# Times criterion bench binaries built from different commits against each
# other, in turn, so that the machine's drift (10-30 % within minutes on the
# CI machines, see README's Performance section) falls on all of them alike:
#
#   scripts/ab-bench.sh ROUNDS FILTER BINARY...
#
# Each round runs every BINARY once (`--bench --warm-up-time 1
# --measurement-time 3 --noplot --discard-baseline FILTER`), the order
# rotated by one each round. It prints one line per benchmark and run
# (round, binary, benchmark, criterion's point estimate), then the median
# and range of every benchmark for each binary. Criterion's files go to a
# temporary CRITERION_HOME, so target/criterion (what
# `examples/perf_table.rs` reads) is left alone.
#
# Build each binary in a worktree of its commit, then copy it away: the
# bench binary's file name does not depend on the checkout, so the next
# build overwrites it.
#
#   git worktree add /tmp/wt-old <commit>
#   (cd /tmp/wt-old && CARGO_TARGET_DIR=$PWD/target cargo bench --bench samplers --no-run)
#   cp target/release/deps/samplers-<hash> /tmp/samplers-old
#
# Not part of CI.
set -euo pipefail

if [ "$#" -lt 3 ]; then
    echo "usage: $0 ROUNDS FILTER BINARY..." >&2
    exit 2
fi
rounds="$1"
filter="$2"
shift 2
binaries=("$@")
for b in "${binaries[@]}"; do
    if [ ! -x "$b" ]; then
        echo "$0: $b is not an executable bench binary" >&2
        exit 1
    fi
done

CRITERION_HOME="$(mktemp -d)"
export CRITERION_HOME
trap 'rm -rf "$CRITERION_HOME"' EXIT
results="$CRITERION_HOME/results.txt"
count=${#binaries[@]}

for ((round = 0; round < rounds; round++)); do
    for ((j = 0; j < count; j++)); do
        b="${binaries[$(((j + round) % count))]}"
        # criterion prints the benchmark's name, then "time: [low point high]".
        "$b" --bench --warm-up-time 1 --measurement-time 3 --noplot \
            --discard-baseline "$filter" 2>/dev/null |
            awk -v round="$round" -v bin="$b" '
                /^[^ ]/ && !/^(Benchmarking|Found|Gnuplot|WARNING)/ { name = $1 }
                /time:/ {
                    # A short name shares the line: "name time: [...]".
                    for (i = 1; $i != "time:"; i++) {}
                    value = $(i + 3); unit = $(i + 4)
                    scale = (unit == "ns") ? 1e-3 : (unit == "ms") ? 1e3 : (unit == "s") ? 1e6 : 1
                    printf "%d %s %s %.4f µs\n", round, bin, name, value * scale
                    fflush()
                }' | tee -a "$results"
    done
done

echo
echo "median (min-max) over $rounds rounds, µs:"
sort -k3,3 -k2,2 -k4,4g "$results" |
    awk '
        function report() {
            if (n == 0) return
            median = (n % 2) ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2
            printf "%s  %s  %.4f (%.4f-%.4f)\n", key_name, key_bin, median, v[1], v[n]
        }
        {
            if ($3 != key_name || $2 != key_bin) { report(); n = 0; key_name = $3; key_bin = $2 }
            v[++n] = $4
        }
        END { report() }'
