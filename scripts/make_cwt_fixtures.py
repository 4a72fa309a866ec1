#!/usr/bin/env python3
"""Writes the golden CWT fixtures of tests/cwt_golden.rs from PyWavelets.

Usage (from the repository root; needs numpy and PyWavelets):

    python3 scripts/make_cwt_fixtures.py [OUT_DIR]    # default tests/fixtures/cwt

For every case NAME it writes
    NAME.x.npy      float64 [signals, samples]   the input signals
    NAME.scales.npy float64 [scales]             scales in samples
    NAME.coef.npy   float64 [signals, scales, samples]
                    pywt.cwt(x, scales, 'morl')  (method='conv', float64)
    NAME.norm.npy   same shape, of x / x.std(axis=-1, keepdims=True)  (ddof=0)
and too_small.json: for scales near PyWavelets' lower limit, whether
pywt.cwt accepts them (it raises "Selected scale of ... too small" otherwise),
plus meta.json with the package versions.
"""
import json
import os
import sys

import numpy as np
import pywt

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join("tests", "fixtures", "cwt")


def signals(n, count, rng):
    t = np.arange(n, dtype=np.float64)
    out = [
        rng.standard_normal(n),  # white noise
        np.sin(2 * np.pi * (0.01 + 0.2 * t / max(n, 1)) * t) + 0.1 * rng.standard_normal(n),  # chirp
        3.0 + 0.5 * rng.standard_normal(n) + np.where(t > n / 2, 1.0, 0.0),  # offset + step
    ]
    return np.stack(out[:count])


def cwt_batch(x, scales):
    c, _ = pywt.cwt(x, scales, "morl", axis=-1)  # (scales, signals, samples)
    return np.ascontiguousarray(np.transpose(c, (1, 0, 2)))


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(20240601)
    bench = 0.8125 * 100.0 / np.geomspace(0.5, 20.0, 10)
    cases = {
        # signal shorter than every kernel (L = 17 … 641 taps)
        "short": (20, 3, np.array([1.0, 2.5, 10.0, 40.0])),
        # prime length, non-integer scales, scale 1, PyWavelets' smallest scale
        "prime": (257, 3, np.array([0.0625, 0.3, 1.0, 1.37, 3.3, 7.77, 12.5, 31.4])),
        # odd length, log-spaced non-integer scales 1 … 100
        "odd": (999, 2, np.geomspace(1.0, 100.0, 12)),
        # prime length, the benchmark's 0.5–20 Hz at fs = 100 Hz (scales 4.06 … 162.5)
        "bench": (2053, 2, bench),
        # a single sample
        "one": (1, 1, np.array([1.0, 5.0])),
    }
    for name, (n, count, scales) in cases.items():
        x = signals(n, count, rng)
        np.save(os.path.join(OUT, f"{name}.x.npy"), x)
        np.save(os.path.join(OUT, f"{name}.scales.npy"), scales)
        np.save(os.path.join(OUT, f"{name}.coef.npy"), cwt_batch(x, scales))
        if n > 1:
            xn = x / x.std(axis=-1, keepdims=True)
            np.save(os.path.join(OUT, f"{name}.norm.npy"), cwt_batch(xn, scales))
    probe = [0.03, 0.05, 0.06, 0.062, 0.0624, 0.0625, 0.063, 0.07, 0.1, 0.5, 1.0]
    accepted = []
    for a in probe:
        try:
            pywt.cwt(np.ones(8), [a], "morl")
            accepted.append(True)
        except ValueError:
            accepted.append(False)
    with open(os.path.join(OUT, "too_small.json"), "w") as f:
        json.dump({"scale": probe, "accepted": accepted}, f, indent=1)
    with open(os.path.join(OUT, "meta.json"), "w") as f:
        json.dump({"pywt": pywt.__version__, "numpy": np.__version__,
                   "script": "scripts/make_cwt_fixtures.py"}, f, indent=1)


if __name__ == "__main__":
    main()
