#!/usr/bin/env bash
# GPU check: builds driveby, names the adapter, runs the GPU golden tests and
# the naga shader test, then the GPU benchmark (issue 4's target case,
# 4096 signals x 1024 samples x 64 scales, maps reduced on the device, plus
# the plain transform read back), a study end to end (GPU vs VBI-only), and
# prints a short table.
#
# Meant for a machine with a real GPU; budget < 10 minutes (build included
# on a 16-core machine). On a software adapter (lavapipe) it runs too, but
# with SMALL=1 (64 signals) to stay quick, and its figures are only labelled.
#
#   scripts/gpu-check.sh            # real GPU
#   SMALL=1 scripts/gpu-check.sh    # software adapter
#
# Exit status: non-zero when no adapter is found, a test fails or the bench fails.
set -euo pipefail
cd "$(dirname "$0")/.."

signals=4096
[[ "${SMALL:-0}" == 1 ]] && signals=64
samples=1024
scales=64
target=20e9   # coefficients/s with maps reduced on the device (issue 4, item 6)

log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT

echo "== build (release)"
cargo build --release --quiet
bin=target/release/driveby

echo "== adapter"
"$bin" devices 2>/dev/null | tee "$log/devices.txt"
if grep -q "no GPU adapter" "$log/devices.txt"; then
  echo "gpu-check: no GPU adapter found" >&2
  exit 1
fi

echo "== golden tests (CI=true: a missing adapter fails)"
CI=true cargo test --release --quiet --test gpu_vs_cpu --test shaders_naga -- --nocapture --test-threads 1 \
  >"$log/tests.txt" 2>&1 || { cat "$log/tests.txt"; echo "gpu-check: tests FAILED" >&2; exit 1; }
grep -E "worst rel L2|worst relative peak|bit-identical|test result" "$log/tests.txt" | sed 's/^/  /'

echo "== bench"
run_bench() { # mode flag...
  local name=$1; shift
  "$bin" bench cwt --backend gpu --signals "$signals" --samples "$samples" --scales "$scales" --json "$@" \
    >"$log/$name.json" 2>"$log/$name.err" || { cat "$log/$name.err" >&2; exit 1; }
}
run_bench transform
run_bench maps --maps

key() { # file key -> number
  grep -o "\"$2\": *[-0-9.eE+]*" "$1" | head -1 | sed 's/.*: *//'
}

printf '\n%-10s %14s %12s %10s %10s %10s\n' mode "coef/s" "compute c/s" upload_s compute_s readback_s
for m in transform maps; do
  f="$log/$m.json"
  printf '%-10s %14.3e %12.3e %10.4f %10.4f %10.4f\n' "$m" \
    "$(key "$f" coefficients_per_second)" "$(key "$f" compute_coefficients_per_second)" \
    "$(key "$f" upload_s)" "$(key "$f" compute_s)" "$(key "$f" readback_s)"
done
adapter=$(grep -o '"name": *"[^"]*"' "$log/maps.json" | head -1 | sed 's/.*: *//')
software=$(grep -o '"software": *[a-z]*' "$log/maps.json" | head -1 | sed 's/.*: *//')
echo
echo "adapter: $adapter (software: $software); shape ${signals} x ${samples} x ${scales}"
rate=$(key "$log/maps.json" coefficients_per_second)
if [[ "$software" == true || "${SMALL:-0}" == 1 ]]; then
  echo "target (>= $target coef/s, maps on device): not judged on a software adapter or SMALL=1"
elif awk -v r="$rate" -v t="$target" 'BEGIN { exit !(r >= t) }'; then
  echo "target (>= $target coef/s, maps on device): MET ($rate)"
else
  echo "target (>= $target coef/s, maps on device): NOT MET ($rate)"
fi

echo "== study end to end (montecarlo-roughness: 1200 crossings; GPU vs VBI-only, alternating)"
# With a real GPU the transform should hide behind the crossings: the end-to-end
# rate equals the VBI-only rate within noise (issue 10). SMALL=1 keeps one pair.
pairs=3
[[ "${SMALL:-0}" == 1 ]] && pairs=1
rate_of() { grep -o '[0-9.]* crossings/s' | head -1 | cut -d' ' -f1; }
for i in $(seq "$pairs"); do
  rm -rf "$log/study"
  e2e=$("$bin" run studies/montecarlo-roughness.toml --backend gpu --out "$log/study" 2>&1 | rate_of)
  vbi=$("$bin" run studies/montecarlo-roughness.toml --vbi-only --out "$log/vbi" 2>&1 | rate_of)
  echo "  pair $i: end to end $e2e crossings/s, VBI only $vbi crossings/s"
done
python3 - "$log/study/manifest.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
d, t = m["device"], m["timings_s"]
share = d["bytes_read_back"] / max(d["coefficient_bytes"], 1)
print(f"  backend: {m['backend']}; read back {d['bytes_read_back']} of {d['coefficient_bytes']} coefficient bytes ({100 * share:.2f} %); fallback: {d['fallback']}")
print(f"  wall {t['wall']:.2f} s: crossings {t['vbi']:.2f} s, transform {t['transform']:.2f} s, overlap {t['overlap']:.2f} s, waiting for crossings {t['waiting_for_crossings']:.2f} s")
PY
