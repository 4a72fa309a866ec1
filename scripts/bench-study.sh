#!/usr/bin/env bash
# Issue 25: a study's crossing rate, old binary against new, alternated in
# one sitting (the machine's load drifts; ratios of neighbouring runs are
# what to read).
#
#     bash scripts/bench-study.sh OLD_BINARY NEW_BINARY [RUNS] [REPEATS] [STUDY]
#
# RUNS defaults to 40, REPEATS to 2, STUDY to studies/detection-roughness.toml.
# Each repeat runs, for OLD then NEW, `--vbi-only` (the crossings alone) and
# the whole study end to end into a fresh folder, and prints the rates the
# program reports, then their new/old ratios.
set -euo pipefail
old=$1 new=$2 runs=${3:-40} reps=${4:-2}
study=${5:-$(dirname "$0")/../studies/detection-roughness.toml}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "study: $study --runs $runs"
rate() { # binary, mode: prints crossings/s
    local out="$work/o" line
    rm -rf "$out"
    if [ "$2" = vbi ]; then
        line=$("$1" run "$study" --runs "$runs" --vbi-only --out "$out" 2>&1 | grep -o '[0-9.]* crossings/s' | tail -1)
    else
        line=$("$1" run "$study" --runs "$runs" --backend cpu --out "$out" 2>&1 >/dev/null | grep -o '[0-9.]* crossings/s' | tail -1)
    fi
    echo "${line%% *}"
}
for r in $(seq "$reps"); do
    for mode in vbi end-to-end; do
        o=$(rate "$old" $mode)
        n=$(rate "$new" $mode)
        echo "repeat $r $mode: old $o, new $n crossings/s, new/old $(python3 -c "print(f'{$n/$o:.3f}')")"
    done
done
