#!/usr/bin/env bash
# Sharding overhead: total user+sys CPU time of the N shards (+ merge) of a
# study against one whole run, alternated R times in one session.
# Usage: scripts/shard-overhead.sh [STUDY] [N] [R]   (DRIVEBY=binary)
set -euo pipefail
cd "$(dirname "$0")/.."
STUDY=${1:-studies/montecarlo-roughness.toml}
N=${2:-8}
R=${3:-3}
DRIVEBY=${DRIVEBY:-target/debug/driveby}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
cpu() { # command...: prints user+sys seconds
    /usr/bin/time -f "%U %S" -o "$W/t" "$@" >/dev/null 2>&1
    awk '{print $1 + $2}' "$W/t"
}
for r in $(seq "$R"); do
    rm -rf "$W/one" "$W/sh"
    one=$(cpu "$DRIVEBY" run "$STUDY" --out "$W/one" --backend cpu --jobs 1)
    total=0
    for k in $(seq 0 $((N - 1))); do
        t=$(cpu "$DRIVEBY" run "$STUDY" --out "$W/sh" --backend cpu --jobs 1 --shard "$k/$N")
        total=$(awk -v a="$total" -v b="$t" 'BEGIN{print a + b}')
    done
    m=$(cpu "$DRIVEBY" run "$STUDY" --out "$W/sh" --merge)
    cmp -s "$W/one/summary.csv" "$W/sh/summary.csv" || { echo "summary.csv differs" >&2; exit 1; }
    awk -v r="$r" -v one="$one" -v sh="$total" -v m="$m" -v n="$N" \
        'BEGIN{printf "pair %d: one run %.2f s CPU; %d shards %.2f s + merge %.2f s = %.2f s; ratio %.3f (shards alone %.3f)\n", r, one, n, sh, m, sh + m, (sh + m) / one, sh / one}'
done
