#!/usr/bin/env bash
# The worked example of `driveby compare` (docs/compare.md, README "Measured
# data"): writes 10 baseline and 5 current records of the 15 m span (10 %
# damage at L/2, 2 m/s ± 5 % within each crossing) with the engine, then
# compares the measured records and, for reference, the same crossings clean.
# The damage's location is the two-wheel contact-point one (channels
# contact1/contact2, column location_m).
#
# Usage (repository root, after `cargo build --examples` or `cargo test`):
#     bash examples/compare.sh [OUT_DIR] [AMPLITUDE]
# DRIVEBY and EXAMPLE name the two binaries (default target/debug/...).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/compare-example}
amp=${2:-0.05}
driveby=${DRIVEBY:-target/debug/driveby}
example=${EXAMPLE:-target/debug/examples/compare_records}
"$example" "$out/records" "$amp"
# The paper half-car: wheelbase 4.75 m, rigid-ground frequencies 1.49 and
# 2.50 Hz, so the studies' band 0.75 × 1.49 … 1.25 × 2.50 Hz. With its model
# (--vehicle halfcar) the contact points of both wheels are reconstructed
# (channels contact1, contact2) and located together.
common=(--time-column t_s --position-column x_front_m
        --channel axle1_acc --channel axle2_acc:4.75 --vehicle halfcar
        --span 15 --vehicle-length 4.75 --band-hz 1.1175:3.125 --backend cpu)
# Measured: in g, 1 m kept before the entry; cut at the exit (the records
# run 2 m past it, so the cut has samples on both sides).
"$driveby" compare --baseline "$out"/records/measured/baseline_*.csv \
    --current "$out"/records/measured/current_*.csv --out "$out/measured" \
    --units g --margin 1 --margin-after 0 "${common[@]}"
# Clean, cut exactly at entry and exit as the studies cut their crossings.
"$driveby" compare --baseline "$out"/records/clean/baseline_*.csv \
    --current "$out"/records/clean/current_*.csv --out "$out/clean" \
    --margin 0 "${common[@]}"
echo "compare.sh: pictures in $out/measured/pictures/, summaries:"
for s in measured clean; do
    echo "== $s"
    cut -d, -f1,2,4,8,14-19 "$out/$s/summary.csv" | grep -E "comparison|current_mean"
done
