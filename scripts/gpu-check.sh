#!/usr/bin/env bash
# GPU check: builds driveby, names the adapter, runs the GPU golden tests and
# the naga shader test, then the GPU benchmark for 4096 x 1024 x 64 and
# 256 x 16384 x 128 (issue 14; the transform read back with a read-back
# bandwidth probe of the same size, and the maps reduced on the device),
# writes a JSON summary ($SUMMARY, default gpu-check-summary.json), runs a
# study end to end (GPU vs VBI-only), and prints a short table.
#
# Meant for a machine with a real GPU; budget < 10 minutes (build included
# on a 16-core machine). On a software adapter (lavapipe) it runs too, but
# with SMALL=1 (64 signals) to stay quick, and its figures are only labelled.
#
#   scripts/gpu-check.sh            # real GPU
#   SMALL=1 scripts/gpu-check.sh    # software adapter
#   BIN=target/debug/driveby SKIP_TESTS=1 SKIP_STUDY=1 SMALL=1 scripts/gpu-check.sh   # dry run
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

if [[ -n "${BIN:-}" ]]; then
  bin=$BIN   # a binary built already (e.g. BIN=target/debug/driveby for a dry run)
else
  echo "== build (release)"
  cargo build --release --quiet
  bin=target/release/driveby
fi

echo "== adapter"
"$bin" devices 2>/dev/null | tee "$log/devices.txt"
if grep -q "no GPU adapter" "$log/devices.txt"; then
  echo "gpu-check: no GPU adapter found" >&2
  exit 1
fi

if [[ "${SKIP_TESTS:-0}" != 1 ]]; then
  echo "== golden tests (CI=true: a missing adapter fails)"
  CI=true cargo test --release --quiet --test gpu_vs_cpu --test shaders_naga -- --nocapture --test-threads 1 \
    >"$log/tests.txt" 2>&1 || { cat "$log/tests.txt"; echo "gpu-check: tests FAILED" >&2; exit 1; }
  grep -E "worst rel L2|worst relative peak|bit-identical|rel L2|test result" "$log/tests.txt" | sed 's/^/  /'
fi

echo "== bench (issue 14: transform and maps, two shapes; JSON summary)"
# Each case: the transform with every coefficient read back, and the maps
# reduced on the device (peaks read back); then the host-device read-back
# bandwidth probe of the same byte count (bench --readback-probe).
summary=${SUMMARY:-gpu-check-summary.json}
cases=("$signals 1024 64" "256 16384 128")
[[ "${SMALL:-0}" == 1 ]] && cases=("64 1024 64" "8 16384 128")
run_bench() { # name signals samples scales flag...
  local name=$1 b=$2 n=$3 s=$4; shift 4
  "$bin" bench cwt --backend gpu --signals "$b" --samples "$n" --scales "$s" --json "$@" \
    >"$log/$name.json" 2>"$log/$name.err" || { cat "$log/$name.err" >&2; exit 1; }
}
names=()
for c in "${cases[@]}"; do
  read -r b n s <<<"$c"
  tag="${b}x${n}x${s}"
  run_bench "transform-$tag" "$b" "$n" "$s" --readback-probe
  run_bench "maps-$tag" "$b" "$n" "$s" --maps
  names+=("transform-$tag" "maps-$tag")
done

python3 - "$log" "$summary" "$target" "${names[@]}" <<'PY'
import json, sys
log, out, target, names = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4:]
runs = {n: json.load(open(f"{log}/{n}.json")) for n in names}
first = next(iter(runs.values()))
summary = {"adapter": first["adapter"], "target_maps_coefficients_per_second": target, "runs": runs}
print(f"{'run':28} {'coef/s':>11} {'compute c/s':>12} {'upload':>8} {'compute':>8} {'readback':>8}  methods")
for n, r in runs.items():
    m = ", ".join(f"{g['method']} x{g['scales']}" + (f" M={g['fft_size']} B={g['blocks']}" if g['method'] == 'fft' else "") for g in r["methods"])
    print(f"{n:28} {r['coefficients_per_second']:11.3e} {r['compute_coefficients_per_second']:12.3e} "
          f"{r['upload_s']:8.4f} {r['compute_s']:8.4f} {r['readback_s']:8.4f}  {m}")
    if r.get("readback_bandwidth_bytes_per_second"):
        rate = 4 * r["coefficients"] / r["seconds"]
        bw = r["readback_bandwidth_bytes_per_second"]
        print(f"{'':28} coefficient bytes {rate:.3e} B/s end to end vs read-back bandwidth {bw:.3e} B/s: {rate / bw:.2f} (target >= 0.8)")
        r["coefficient_bytes_per_second_over_bandwidth"] = rate / bw
sw = first["adapter"]["software"]
maps = [r for n, r in runs.items() if n.startswith("maps-") and r["signals"] >= 4096]
if sw or not maps:
    verdict = "not judged (software adapter or SMALL=1)"
else:
    rate = maps[0]["coefficients_per_second"]
    verdict = f"{'MET' if rate >= target else 'NOT MET'} ({rate:.3e})"
summary["target_verdict"] = verdict
print(f"\nadapter: {first['adapter']['name']} (software: {sw})")
print(f"target (>= {target:.0e} coef/s, 4096 x 1024 x 64, maps on device): {verdict}")
json.dump(summary, open(out, "w"), indent=1)
print(f"summary: {out}")
PY

if [[ "${SKIP_STUDY:-0}" == 1 ]]; then
  exit 0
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
