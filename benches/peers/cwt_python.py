#!/usr/bin/env python3
"""Python-level CWT comparison, same run: driveby.cwt vs pywt.cwt(method='fft')
(and ssqueezepy.cwt when installed) on the two benchmark cases of
cwt_peers.py, float32 and float64 input, Python call overhead included.

Usage (an environment with the release wheel: `pip install ./python`, plus
numpy and PyWavelets==1.9.0; optionally ssqueezepy):

    python benches/peers/cwt_python.py [--min-time S] [--json]

Each case: `signals` random signals of `samples` samples (uniform in
[-1, 1], seed 1), `scales` scales of log-spaced 0.5-20 Hz at fs = 100 Hz
(4.06 ... 162.5 samples), morl, default precision (12). driveby is timed
first and last around the peers (the machine may be shared); the ratio
uses the slower of its two medians. Throughput = coefficients / median
seconds, coefficients = signals x scales x samples; output allocated per
call for everyone (as pywt does). pywt 1.9's cwt uses numpy.fft (not
scipy.fft), so whether scipy is installed does not change it; the header
line says whether it is.
"""
import argparse
import importlib.metadata as md
import importlib.util
import json
import os
import platform
import time

import numpy as np
import pywt

import driveby

CASES = [(64, 1024, 64), (8, 8192, 128)]


def scales_for(count):
    return 0.8125 * 100.0 / np.geomspace(0.5, 20.0, count)


def timed(fn, min_time):
    fn()  # warm-up: plans, FFT caches, numba compilation
    ts = []
    start = time.perf_counter()
    while len(ts) < 3 or (time.perf_counter() - start < min_time and len(ts) < 200):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    ts.sort()
    return ts[len(ts) // 2]


def version(name):
    try:
        return md.version(name)
    except md.PackageNotFoundError:
        return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--min-time", type=float, default=2.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    try:
        from ssqueezepy import cwt as ssq_cwt
    except Exception:  # not installed or broken
        ssq_cwt = None
    env = {
        "python": platform.python_version(), "numpy": np.__version__,
        "PyWavelets": version("PyWavelets"), "driveby": driveby.__version__,
        "ssqueezepy": version("ssqueezepy"), "scipy": version("scipy"),
        "scipy_installed": importlib.util.find_spec("scipy") is not None,
        "cpus": os.cpu_count(), "machine": platform.processor() or platform.machine(),
    }
    print("# " + json.dumps(env), flush=True)
    rng = np.random.default_rng(1)
    for b, n, s in CASES:
        sc = scales_for(s)
        x64 = rng.uniform(-1.0, 1.0, (b, n))
        x32 = x64.astype(np.float32)
        coefs = b * n * s
        row = {"signals": b, "samples": n, "scales": s, "coefficients": coefs}
        for name, x in [("f32", x32), ("f64", x64)]:
            first = timed(lambda: driveby.cwt(x, sc, "morl"), args.min_time)
            pw = timed(lambda: pywt.cwt(x, sc, "morl", method="fft"), args.min_time)
            if ssq_cwt is not None:
                # Its own 'morlet', same number of scales and samples; it
                # wants ascending scales. Errors are reported, not fatal.
                asc = sc.astype(x.dtype)[::-1].copy()
                try:
                    row[f"ssqueezepy_{name}_s"] = timed(
                        lambda: ssq_cwt(x, "morlet", scales=asc, astensor=False), args.min_time)
                except Exception as e:
                    print(f"# ssqueezepy {name} failed: {type(e).__name__}: {e}", flush=True)
            last = timed(lambda: driveby.cwt(x, sc, "morl"), args.min_time)
            d = max(first, last)
            row[f"driveby_{name}_s"] = d
            row[f"pywt_fft_{name}_s"] = pw
            row[f"speedup_vs_pywt_fft_{name}"] = pw / d
            if f"ssqueezepy_{name}_s" in row:
                row[f"speedup_vs_ssqueezepy_{name}"] = row[f"ssqueezepy_{name}_s"] / d
        if args.json:
            print(json.dumps(row), flush=True)
        else:
            print(f"{b} x {n} x {s} ({coefs / 1e6:.1f} M coefficients):")
            for name in ["f32", "f64"]:
                line = (f"  {name}: driveby {row[f'driveby_{name}_s'] * 1e3:8.2f} ms "
                        f"({coefs / row[f'driveby_{name}_s'] / 1e6:7.1f} M/s), "
                        f"pywt fft {row[f'pywt_fft_{name}_s'] * 1e3:8.2f} ms -> "
                        f"{row[f'speedup_vs_pywt_fft_{name}']:.1f}x")
                if f"ssqueezepy_{name}_s" in row:
                    line += (f", ssqueezepy {row[f'ssqueezepy_{name}_s'] * 1e3:8.2f} ms -> "
                             f"{row[f'speedup_vs_ssqueezepy_{name}']:.1f}x")
                print(line, flush=True)


if __name__ == "__main__":
    main()
