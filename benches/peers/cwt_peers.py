#!/usr/bin/env python3
"""Times the CPU CWT peers and driveby on the same cases, in the same run.

Usage (repository root, after `cargo build --release`):

    python3 benches/peers/cwt_peers.py [--min-time S] [--driveby target/release/driveby]

Peers: pywt.cwt(X, scales, 'morl') with method 'conv' and 'fft' on float32
and float64 input, and ssqueezepy.cwt (its own 'morlet'; same number of scales
and samples, so the same number of coefficients) when it is installed.
Throughput = signals × scales × samples / median seconds. driveby is timed by
`driveby bench cwt --backend cpu --json` (reused and fresh output), three
times: first, between the peers and last (the machine may be shared).
"""
import argparse
import json
import subprocess
import sys
import time

import numpy as np
import pywt

CASES = [(64, 1024, 64), (8, 8192, 128)]
FS = 100.0


def scales_for(count):
    return 0.8125 * FS / np.geomspace(0.5, 20.0, count)


def timed(fn, min_time):
    fn()  # warm-up (FFT plans, numba compilation)
    ts = []
    start = time.perf_counter()
    while len(ts) < 3 or time.perf_counter() - start < min_time:
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
        if len(ts) >= 200:
            break
    ts.sort()
    return ts[len(ts) // 2], ts[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--min-time", type=float, default=2.0)
    ap.add_argument("--driveby", default="target/release/driveby")
    ap.add_argument("--json", action="store_true", help="print one JSON line per case")
    args = ap.parse_args()
    try:
        import ssqueezepy  # noqa: F401
        from ssqueezepy import cwt as ssq_cwt
        ssq_note = f"ssqueezepy {ssqueezepy.__version__}"
    except Exception as e:  # not installed or broken
        ssq_cwt = None
        ssq_note = f"ssqueezepy unavailable ({type(e).__name__}: {e})"
    print(f"# pywt {pywt.__version__}, numpy {np.__version__}, {ssq_note}", flush=True)
    rng = np.random.default_rng(1)
    for b, n, s in CASES:
        coefs = b * n * s
        sc = scales_for(s)
        x64 = rng.uniform(-1.0, 1.0, (b, n))
        x32 = x64.astype(np.float32)
        rates = {}

        def driveby(extra):
            out = subprocess.run(
                [args.driveby, "bench", "cwt", "--signals", str(b), "--samples", str(n),
                 "--scales", str(s), "--min-time", str(args.min_time), "--backend", "cpu",
                 "--json"] + extra,
                check=True, capture_output=True, text=True).stdout
            return json.loads(out)

        runs = []  # driveby f32 is timed three times: first, between the peers, last
        d = driveby([])
        runs.append(d["coefficients_per_second"])
        rates["driveby f32 fresh output"] = d["fresh_output_coefficients_per_second"]
        for method in ["fft", "conv"]:
            for name, x in [("f32", x32), ("f64", x64)]:
                med, _ = timed(lambda: pywt.cwt(x, sc, "morl", method=method, axis=-1),
                               args.min_time)
                rates[f"pywt {method} {name}"] = coefs / med
            if method == "fft":
                runs.append(driveby(["--skip-fresh"])["coefficients_per_second"])
        if ssq_cwt is not None:
            sc32 = sc.astype(np.float32)[::-1].copy()  # ssqueezepy wants ascending scales
            try:
                med, _ = timed(lambda: ssq_cwt(x32, "morlet", scales=sc32, astensor=False),
                               args.min_time)
                rates["ssqueezepy f32"] = coefs / med
            except Exception as e:
                print(f"# ssqueezepy failed: {type(e).__name__}: {e}")
        rates["driveby f64 reused output"] = driveby(["--f64", "--skip-fresh"])["coefficients_per_second"]
        runs.append(driveby(["--skip-fresh"])["coefficients_per_second"])
        for i, r in enumerate(runs):
            rates[f"driveby f32 reused output, run {i + 1}"] = r
        base = rates["pywt fft f32"]
        print(f"\n## {b} signals x {n} samples x {s} scales = {coefs / 1e6:.2f} M coefficients")
        print(f"{'':38s} {'M coef/s':>10s} {'x pywt fft f32':>15s}")
        for k, v in rates.items():
            print(f"{k:38s} {v / 1e6:10.1f} {v / base:15.2f}")
        med = sorted(runs)[1]
        print(f"driveby f32 reused / pywt fft f32: median of 3 runs {med / base:.1f}x "
              f"(min {min(runs) / base:.1f}x, max {max(runs) / base:.1f}x)")
        if args.json:
            print(json.dumps({"case": [b, n, s], "coefficients_per_second": rates}))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
